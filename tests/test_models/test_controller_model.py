"""The controller's model without its Drake plant: nominal inertia and gains from the
closed form, and the Drake plant moved to the model's belief only when asked for."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.factories import random_design

from design.mass_properties import with_link3_inertia_error
from design.settings import ControllerSettings
from models import dynamics as dy
from models import plant as plants
from models.controllers import build_controller_model, model_payload_kg

SETTINGS = ControllerSettings(link3_inertia_error=0.2, model_payload=3.0)


def _drake_nominal_inertia(design, settings, q) -> np.ndarray:
    """diag(B^-1 M(q) B^-T) on a Drake plant built from the believed design (kg m^2)."""
    believed = with_link3_inertia_error(design, settings.link3_inertia_error)
    arm = plants.build_arm_plant(design=believed, payload_kg=model_payload_kg(design, settings))
    context = arm.plant.CreateDefaultContext()
    dy.set_state(arm, context, q)
    b_inv = np.linalg.inv(arm.actuation_matrix)
    return np.diag(b_inv @ dy.mass_matrix(arm, context) @ b_inv.T)


@pytest.mark.parametrize("actuation", ["relative", "parallelogram"])
def test_nominal_inertia_and_gains_equal_a_drake_plants(actuation):
    """The model's nominal inertia (the closed form's) equals a Drake plant's of the
    believed design and payload to 1e-15 relative, so its gains Kp = M_y w^2 too."""
    rng = np.random.default_rng(19)
    for _ in range(4):
        design = random_design(rng, slender=False, rotor=True, elbow_actuation=actuation)
        q = rng.uniform(-1.0, 1.0, 3)
        model = build_controller_model(design, SETTINGS, q_nominal=q)
        drake = _drake_nominal_inertia(design, SETTINGS, q)
        np.testing.assert_allclose(model.nominal_inertia_kg_m2, drake, rtol=1e-15, atol=0)
        w = np.array(SETTINGS.drive_bandwidths_rad_per_s())
        np.testing.assert_allclose(model.kp, drake * w**2, rtol=1e-15, atol=0)
        np.testing.assert_array_equal(model.B, plants.actuation_matrix(actuation))


def test_the_drake_plant_is_moved_to_the_belief_only_when_asked_for(monkeypatch):
    """Building a model leaves the shared Drake plant alone; its ``arm``/``context``, asked
    for after another model was built, are at its own belief (mass matrix equal to the
    closed form's to 1e-12)."""
    rng = np.random.default_rng(7)
    first, second = (random_design(rng, slender=False) for _ in range(2))
    q = np.array([0.2, 0.5, -0.3])
    moves = []
    real = plants.apply_design
    monkeypatch.setattr(plants, "apply_design", lambda *a, **k: moves.append(1) or real(*a, **k))
    plants.PLANTS.get(first, payload_kg=0.0, role="controller")  # the role's plant built
    before = plants.PLANTS.builds
    models = [build_controller_model(d, SETTINGS, q_nominal=q) for d in (first, second)]
    assert moves == [] and plants.PLANTS.builds == before
    model = models[0]
    dy.set_state(model.arm, model.context, q)
    m = dy.mass_matrix(model.arm, model.context)
    assert len(moves) == 1
    expected = model.dynamics.mass_matrix(q)
    np.testing.assert_allclose(m, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
