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


def _numpy_on_line(mp, axis) -> tuple:
    """An axisymmetric body on ``axis`` by numpy's arrays, as the pass read it before its
    bodies were packed in plain floats: (m, m c axis, I (1 - a a^T) + J a a^T)."""
    outer = np.outer(axis, axis)
    inertia = mp.inertia_kg_m2 * (np.eye(3) - outer) + mp.axial_inertia_kg_m2 * outer
    return mp.mass_kg, mp.mass_kg * mp.centroid_m * axis, inertia


def _numpy_row(design, payload_kg) -> np.ndarray:
    """A run's packed bodies (reaction_kernel.WIDTH) by numpy, body by body."""
    from design.mass_properties import (
        counterweight_mass_properties,
        link_mass_properties,
        point_mass_properties,
    )

    down, l3 = -np.array([0.0, 0.0, 1.0]), design.gripper.tool_distance_m
    i1 = design.waist.inertia_kg_m2
    link1 = (design.waist.mass_kg, np.zeros(3), np.diag([i1 / 2, i1 / 2, i1]))
    link2 = _numpy_on_line(link_mass_properties(design.link2), np.array([1.0, 0.0, 0.0]))
    parts = [
        _numpy_on_line(link_mass_properties(design.link3), down),
        _numpy_on_line(counterweight_mass_properties(design.counterweight), down),
        _numpy_on_line(point_mass_properties(mass_kg=design.gripper.mass_kg, distance_m=l3), down),
        _numpy_on_line(point_mass_properties(mass_kg=payload_kg, distance_m=l3), down),
    ]
    link3 = parts[0]
    for p in parts[1:]:  # summed in this order: link 3, counterweight, gripper, payload
        link3 = tuple(a + b for a, b in zip(link3, p))
    row = []
    for m, mc, inertia in (link1, link2, link3):
        row += [m, *np.ravel(mc), *np.ravel(inertia)]
    row += [design.waist.shoulder_offset_m, design.link2.length_m, 0.0, 0.0]
    return np.array([*row, -design.gravity_m_per_s2])


@pytest.mark.parametrize(
    ("label", "design"), list(_designs()), ids=lambda x: x if isinstance(x, str) else ""
)
def test_packed_bodies_are_numpys_to_the_bit(label, design):
    """reaction_kernel.pack builds each run's bodies in plain floats, every entry the float
    operation numpy's arrays take, so the compiled passes read the very bits they read of
    numpy's bodies, signed zeros included (a payload of -0.0 kg, a centroid behind the
    joint)."""
    from models.batch.reaction_kernel import WIDTH, pack

    runs = [(design, m) for m in (0.0, -0.0, 2.5, 7.0)]
    ours = pack(runs)
    expected = np.stack([_numpy_row(d, m) for d, m in runs])
    assert ours.shape == (len(runs), WIDTH)
    assert (ours.view(np.int64) == expected.view(np.int64)).all()
