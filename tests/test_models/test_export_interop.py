"""The exported URDF loads in urdfdom-based tools (Pinocchio here; ROS, MoveIt and RViz parse
it the same way) with armopt's dynamics, apart from what URDF cannot carry."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers.factories import preset, random_design

from design import paper_parameters
from models import paper
from models.export import export_model


def _relative_error(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.linalg.norm(got - want) / np.linalg.norm(want))


def _design(which: str):
    if which == "random":
        # Axial inertias, a solid counterweight, rotor inertia and friction: the last two are
        # what URDF cannot or does not carry into the rigid-body dynamics.
        return random_design(np.random.default_rng(7), slender=False, rotor=True, friction=True)
    return preset(which)


def _pinocchio_model(urdf: str, gravity: float) -> pin.Model:
    model = pin.buildModelFromXML(urdf)
    model.gravity.linear = np.array([0.0, 0.0, -gravity])  # URDF has no gravity
    return model


@pytest.mark.parametrize("which", ["trallfa", "puma560", "random"])
def test_pinocchio_loads_the_urdf_with_armopt_dynamics(which):
    design = _design(which)
    payload = 3.0
    model = _pinocchio_model(
        export_model(design, fmt="urdf", payload_kg=payload), design.gravity_m_per_s2
    )
    # Pinocchio's q is the three revolute angles in tree order, theta1..theta3 as exported.
    assert list(model.names)[1:] == ["waist", "shoulder", "elbow"]
    assert model.nq == model.nv == 3
    data = model.createData()
    p = paper_parameters(design, payload_kg=payload)  # the closed form without drives
    rng = np.random.default_rng(11)
    for _ in range(25):
        q, v = rng.uniform(-2.5, 2.5, (2, 3))
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
        gravity = pin.computeGeneralizedGravity(model, data, q)
        bias = pin.rnea(model, data, q, v, np.zeros(3)) - gravity
        for name, got, want in (
            ("mass_matrix", mass, paper.mass_matrix(p, q)),
            ("gravity", gravity, paper.static_torque(p, q)),
            ("bias", bias, paper.bias(p, q, v)),
        ):
            error = _relative_error(got, want)
            assert error < 1e-12, (name, q, v, error)


def test_urdf_declares_the_world_link_and_what_it_loses():
    text = export_model(preset("trallfa"), fmt="urdf")
    assert '<link name="world" />' in text
    header = text[text.index("<!--") : text.index("-->")]
    for lost in ("rotor inertia", "gear ratio", "drake:", "friction", "damping"):
        assert lost in header, lost


def test_pinocchio_reads_the_joint_limits_and_damping():
    design = preset("trallfa")
    model = pin.buildModelFromXML(export_model(design, fmt="urdf"))
    drives = design.drives.as_tuple()
    np.testing.assert_array_equal(model.upperPositionLimit, [d.position_max_rad for d in drives])
    np.testing.assert_array_equal(model.lowerPositionLimit, [d.position_min_rad for d in drives])
    np.testing.assert_array_equal(model.velocityLimit, [d.speed_limit_rad_per_s for d in drives])
    np.testing.assert_array_equal(model.damping, [d.viscous_friction_N_m_s_per_rad for d in drives])


def test_pinocchio_reads_the_coulomb_friction():
    design = preset("puma560")
    model = pin.buildModelFromXML(export_model(design, fmt="urdf"))
    coulomb = [d.coulomb_friction_N_m for d in design.drives.as_tuple()]
    assert min(coulomb) > 0.0
    np.testing.assert_array_equal(model.friction, coulomb)
