"""The closed-form Newton-Euler joint reactions against Drake's reaction-force output."""

import numpy as np
import pytest
from helpers.factories import preset, random_design

from models import closed_form, drives
from models.plant import build_arm_plant
from models.reactions import joint_reactions
from models.simulation import reaction_forces


def _designs():
    rng = np.random.default_rng(7)
    yield "trallfa", preset("trallfa")
    yield "puma560", preset("puma560")
    for i in range(4):
        yield f"random{i}", random_design(rng, slender=bool(i % 2))


@pytest.mark.parametrize(
    ("label", "design"), list(_designs()), ids=lambda x: x if isinstance(x, str) else ""
)
def test_reactions_equal_drakes_at_random_states(label, design):
    """Random states, rates and accelerations; Drake is given the inverse-dynamics torques
    of those accelerations (so its forward dynamics reproduce them)."""
    rng = np.random.default_rng(abs(hash(label)) % 2**32)
    n, payload = 40, 3.5
    q = rng.uniform(-1.5, 1.5, (n, 3))
    v = rng.uniform(-2.0, 2.0, (n, 3))
    a = rng.uniform(-5.0, 5.0, (n, 3))
    tau = closed_form.inverse_dynamics(design, q, v, a, payload_kg=payload)
    arm = build_arm_plant(design=design, payload_kg=payload, clamp_effort=False)
    # Drake's plant has no Coulomb friction: it gets it as the applied generalized force,
    # as the closed-loop diagram's coulomb_friction_system gives it (the PUMA 560 has it).
    coulomb = drives.coulomb_torque_N_m(
        drives.coulomb_friction_N_m(design), drives.coulomb_smoothing_speed_rad_per_s(design), v
    )
    context = arm.plant.CreateDefaultContext()
    forces, moments = reaction_forces(arm, context, q, v, tau, -coulomb)
    f, m = joint_reactions(design, q, v, a, payload_kg=payload)
    for ours, drakes in ((f, forces), (m, moments)):
        scale = np.abs(drakes).max()
        assert scale > 1.0
        assert np.abs(ours - drakes).max() <= 1e-9 * scale, np.abs(ours - drakes).max() / scale


def test_at_rest_the_reactions_carry_the_weight_by_hand():
    """Static balance, by hand: at rest the waist carries the whole arm's weight along its
    vertical axis, and the elbow's moment about its axis is T3s = m3 g c3 sin(phi)."""
    from design import composite_third_link, link_mass_properties

    design = preset("trallfa")
    q = np.array([[0.3, 0.4, 0.9]])
    zero = np.zeros((1, 3))
    f, m = joint_reactions(design, q, zero, zero, payload_kg=2.0)
    g = design.gravity_m_per_s2
    link3 = composite_third_link(design, payload_kg=2.0)
    moving = design.waist.mass_kg + link_mass_properties(design.link2).mass_kg + link3.mass_kg
    np.testing.assert_allclose(f[0, 0], [0.0, 0.0, moving * g], atol=1e-9)
    phi = q[0, 1] + q[0, 2]
    t3s = link3.mass_kg * g * link3.centroid_m * np.sin(phi)
    # The elbow axis is -y of link 3's frame: the parent holds the link with -T3s about y.
    assert m[0, 2, 1] == pytest.approx(-t3s, rel=1e-12, abs=1e-12)
