"""The paper's reduced models (4)-(15) against the Drake plant, where each is exact."""

import numpy as np
import pytest
from helpers.factories import random_design

from design import balanced, composite_third_link, paper_parameters
from models import dynamics as dy
from models import paper
from models.plant import build_arm_plant

# theta = J (theta1, theta2, phi): the change to the paper's (theta2, phi) arm coordinates.
J_PHI = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 1.0]])
J_PHI_INV = np.linalg.inv(J_PHI)


def _drake_dynamic_accel(arm, context, q, v, td):
    """Drake's accelerations under T = Td + Ts (gravity-database compensation)."""
    dy.set_state(arm, context, q, v)
    return dy.forward_dynamics(arm, context, td + dy.static_torque(arm, context))


@pytest.fixture(params=range(4))
def balanced_arm(request):
    rng = np.random.default_rng(100 + request.param)
    design = balanced(random_design(rng))
    arm = build_arm_plant(design=design)
    return design, arm, arm.plant.CreateDefaultContext(), rng


def test_balancing_counterweight_zeroes_c3(balanced_arm):
    design, *_ = balanced_arm
    link3 = composite_third_link(design)
    assert abs(link3.centroid_m) < 1e-12 * design.gripper.tool_distance_m


def test_balanced_mass_matrix_is_diagonal_and_constant_in_theta2_phi(balanced_arm):
    design, arm, context, rng = balanced_arm
    p = paper_parameters(design)
    expected = np.diag([p.I2 + p.m3 * p.l2**2, p.I3])
    for q in rng.uniform(-np.pi, np.pi, (200, 3)):
        dy.set_state(arm, context, q)
        m_phi = J_PHI.T @ dy.mass_matrix(arm, context) @ J_PHI
        np.testing.assert_allclose(m_phi[1:, 1:], expected, rtol=1e-12, atol=1e-12 * expected.max())
        assert abs(m_phi[0, 1]) + abs(m_phi[0, 2]) < 1e-12 * m_phi[0, 0]


def test_balanced_elbow_needs_no_static_torque(balanced_arm):
    _design, arm, context, rng = balanced_arm
    for q in rng.uniform(-np.pi, np.pi, (50, 3)):
        dy.set_state(arm, context, q)
        t = dy.static_torque(arm, context)
        assert abs(t[2]) < 1e-12 * (abs(t[1]) + 1.0)


def test_balanced_model_is_exact_for_the_decoupled_schedule(balanced_arm):
    """Eqs. (13)-(15): exact while the arm moves with the waist still; while the waist
    moves alone, eq. (13) stays exact but the arm sees centrifugal torques (errata)."""
    design, arm, context, rng = balanced_arm
    p = paper_parameters(design)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 3)
        td = rng.normal(0, 50, 3)
        arm_moving = np.array([0.0, *rng.uniform(-3, 3, 2)])
        expected = paper.balanced_dynamics(p, q, arm_moving, td)
        got = _drake_dynamic_accel(arm, context, q, arm_moving, td)
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
        waist_moving = np.array([rng.uniform(-3, 3), 0.0, 0.0])
        got = _drake_dynamic_accel(arm, context, q, waist_moving, td)
        expected = paper.balanced_dynamics(p, q, waist_moving, td)
        assert got[0] == pytest.approx(expected[0], rel=1e-9)


def test_balanced_model_is_not_exact_for_an_unbalanced_arm():
    rng = np.random.default_rng(3)
    design = random_design(rng)
    p = paper_parameters(design)
    assert abs(p.c3) > 0.01
    arm = build_arm_plant(design=design)
    context = arm.plant.CreateDefaultContext()
    q, v, td = np.array([0.0, 0.4, 0.6]), np.array([0.0, 1.0, -1.0]), np.array([0.0, 30.0, 10.0])
    got = _drake_dynamic_accel(arm, context, q, v, td)
    assert np.max(np.abs(got - paper.balanced_dynamics(p, q, v, td))) > 1e-3


@pytest.fixture(params=range(6))
def unbalanced_arm(request):
    rng = np.random.default_rng(200 + request.param)
    design = random_design(rng, slender=request.param % 2 == 0)
    arm = build_arm_plant(design=design)
    return paper_parameters(design), arm, arm.plant.CreateDefaultContext(), rng


def test_gravity_compensated_model_equals_full_model_with_the_database(unbalanced_arm):
    """Eqs. (4)-(6) are eqs. (1)-(3) with T = Td + Ts, at any state."""
    p, arm, context, rng = unbalanced_arm
    q, v, td = rng.uniform(-3, 3, (3, 100, 3))
    full = paper.full_dynamics(p, q, v, td + paper.static_torque(p, q))
    np.testing.assert_allclose(
        paper.gravity_compensated_dynamics(p, q, v, td), full, rtol=1e-12, atol=1e-9
    )
    for i in range(10):
        drake = _drake_dynamic_accel(arm, context, q[i], v[i], td[i])
        np.testing.assert_allclose(drake, full[i], rtol=1e-9, atol=1e-9 * np.abs(full[i]).max())


def test_decoupled_and_reduced_models_are_exact_with_the_waist_still(unbalanced_arm):
    """Eqs. (7)-(9) and (10)-(12) (in X1, X2, X3 = phi') when theta1' = 0."""
    p, arm, context, rng = unbalanced_arm
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 3)
        v = np.array([0.0, *rng.uniform(-3, 3, 2)])
        td = rng.normal(0, 50, 3)
        drake = _drake_dynamic_accel(arm, context, q, v, td)
        scale = np.abs(drake).max()
        np.testing.assert_allclose(
            paper.decoupled_waist_dynamics(p, q, v, td), drake, rtol=1e-9, atol=1e-9 * scale
        )
        x = np.array([v[0], v[1], v[1] + v[2]])
        xdot = paper.reduced_dynamics(p, q, x, td)
        np.testing.assert_allclose(xdot, J_PHI_INV @ drake, rtol=1e-9, atol=1e-9 * scale)


def test_decoupled_waist_equation_is_exact_with_the_arm_still(unbalanced_arm):
    """Eq. (7): theta1'' = T1d / M11 while theta2' = theta3' = 0."""
    p, arm, context, rng = unbalanced_arm
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 3)
        v = np.array([rng.uniform(-3, 3), 0.0, 0.0])
        td = rng.normal(0, 50, 3)
        drake = _drake_dynamic_accel(arm, context, q, v, td)
        assert paper.decoupled_waist_dynamics(p, q, v, td)[0] == pytest.approx(drake[0], rel=1e-9)


def test_decoupled_model_is_not_exact_when_all_joints_move(unbalanced_arm):
    p, arm, context, _rng = unbalanced_arm
    q, v, td = np.array([0.0, 0.4, 0.6]), np.array([2.0, 1.0, -1.0]), np.array([0.0, 30.0, 10.0])
    drake = _drake_dynamic_accel(arm, context, q, v, td)
    assert np.max(np.abs(drake - paper.decoupled_waist_dynamics(p, q, v, td))) > 1e-3
