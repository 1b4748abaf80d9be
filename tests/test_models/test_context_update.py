"""Moving a Context to a new design gives exactly what a rebuilt plant gives."""

import numpy as np
import pytest
from helpers.factories import preset, random_design

from models import dynamics as dy
from models.plant import apply_design, build_arm_plant, set_payload


def _quantities(arm, context, q, v, vdot):
    dy.set_state(arm, context, q, v)
    return np.concatenate(
        [
            dy.mass_matrix(arm, context).ravel(),
            dy.bias(arm, context),
            dy.static_torque(arm, context),
            dy.inverse_dynamics(arm, context, vdot),
            dy.tool_position(arm, context),
            [dy.mechanical_energy(arm, context)],
        ]
    )


@pytest.mark.parametrize("slender", [True, False])
def test_update_equals_rebuild(slender):
    rng = np.random.default_rng(5)
    base = random_design(rng, slender=slender, rotor=True, friction=True)
    arm = build_arm_plant(design=base)
    context = arm.plant.CreateDefaultContext()
    for _ in range(10):
        design = random_design(rng, slender=slender, rotor=True, friction=True)
        apply_design(arm, context, design=design)
        fresh = build_arm_plant(design=design)
        fresh_context = fresh.plant.CreateDefaultContext()
        for _ in range(5):
            q, v, vdot = rng.uniform(-2, 2, (3, 3))
            updated = _quantities(arm, context, q, v, vdot)
            rebuilt = _quantities(fresh, fresh_context, q, v, vdot)
            np.testing.assert_array_equal(updated, rebuilt)


def test_update_changes_the_answer():
    """A guard against an update that silently does nothing."""
    rng = np.random.default_rng(6)
    a, b = random_design(rng), random_design(rng)
    arm = build_arm_plant(design=a)
    context = arm.plant.CreateDefaultContext()
    q = np.array([0.2, 0.5, 0.3])
    before = _quantities(arm, context, q, q, q)
    apply_design(arm, context, design=b)
    assert np.max(np.abs(_quantities(arm, context, q, q, q) - before)) > 1e-3


def test_payload_only_update_matches_rebuild():
    design = preset("trallfa")
    arm = build_arm_plant(design=design, payload_kg=0.0)
    context = arm.plant.CreateDefaultContext()
    set_payload(arm, context, design=design, payload_kg=7.5)
    fresh = build_arm_plant(design=design, payload_kg=7.5)
    q = np.array([0.3, 0.1, 0.9])
    np.testing.assert_array_equal(
        _quantities(arm, context, q, q, q),
        _quantities(fresh, fresh.plant.CreateDefaultContext(), q, q, q),
    )


def test_update_refuses_what_a_context_cannot_hold():
    rng = np.random.default_rng(8)
    design = random_design(rng)
    arm = build_arm_plant(design=design)
    context = arm.plant.CreateDefaultContext()
    other = random_design(rng, elbow_actuation="parallelogram")
    with pytest.raises(ValueError, match="rebuild"):
        apply_design(arm, context, design=other)
