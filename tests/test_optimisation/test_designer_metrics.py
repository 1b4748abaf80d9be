"""The metrics a designer asks for (issue 10): static payload capacity, the waist's
velocity coupling, a constant-pressure supply's power, and a settled error that is settled.
Each against a hand calculation, a limit or an identity."""

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import preset
from helpers.synthetic import synthetic_log

from design import balanced, composite_third_link, link_mass_properties, paper_parameters
from design.settings import EvaluationSettings
from design.task import SetPoint, Task
from models import paper
from optimisation.evaluation import evaluate
from optimisation.metrics import METRICS, compute_metrics
from optimisation.metrics.coupling import waist_velocity_torques_N_m
from optimisation.metrics.design_metrics import (
    payload_capacity,
    payload_limit_kg,
    static_motor_torques_N_m,
)
from optimisation.metrics.error import settling_windows


def _task(*qs, dwell_s=0.5):
    """Set-points at the poses ``qs`` (one pose: a hold there for ``dwell_s``)."""
    qs = qs * 2 if len(qs) == 1 else qs
    points = tuple(
        SetPoint(name=f"p{i}", joints_rad=tuple(q), dwell_s=dwell_s) for i, q in enumerate(qs)
    )
    return Task(name="t", setpoints=points, cyclic=False)


def _ev(design, task, **kw):
    kw.setdefault("fidelity", "perfect_tracking")
    kw.setdefault("payloads_kg", (0.0,))
    kw.setdefault("workspace_grid", 9)
    ev = evaluate(design, task, EvaluationSettings(**kw))
    assert not ev.failed, ev.reason
    return ev


def _with_run(ev, run):
    """The evaluation with its runs replaced by ``run`` (a synthetic log), cache cleared."""
    return replace(ev, runs=(run,), cache={})


def _limits(design, shoulder, elbow):
    d = design.drives
    return replace(
        design,
        drives=replace(
            d,
            shoulder=replace(d.shoulder, torque_limit_N_m=shoulder),
            elbow=replace(d.elbow, torque_limit_N_m=elbow),
        ),
    )


# --- payload capacity ------------------------------------------------------------------


@pytest.mark.parametrize("actuation", ["relative", "parallelogram"])
def test_static_torques_are_affine_in_the_payload(actuation):
    """u0 + m up equals B^-1 of the paper's T2s, T3s with the payload in m3 (eq. of Fig. 5)."""
    design = replace(preset("trallfa"), elbow_actuation=actuation)
    q = np.random.default_rng(3).uniform(-2.0, 2.0, (20, 3))
    u0, up = static_motor_torques_N_m(design, q)
    for m in (0.0, 3.0, 17.5):
        g = paper.static_torque(paper_parameters(design, payload_kg=m), q)
        if actuation == "parallelogram":
            g[:, 1] -= g[:, 2]  # tau = B u: the shoulder motor holds T2s - T3s
        np.testing.assert_allclose(u0 + m * up, g, rtol=1e-9, atol=1e-9)


def test_payload_limit_formula_on_each_branch():
    """|u0 + m up| = L at the returned m, on the side the payload pushes; held at 0 kg."""
    u0 = np.array([30.0, 30.0, -30.0, 130.0, -130.0, 50.0, 150.0])
    up = np.array([10.0, -10.0, 10.0, 10.0, 10.0, 0.0, 0.0])
    m = payload_limit_kg(u0, up, np.full(7, 100.0))
    # (100 - 30)/10, (100 + 30)/10, (100 + 30)/10; overloads: (100 - 130)/10 both ways.
    np.testing.assert_array_equal(m, [7.0, 13.0, 13.0, -3.0, -3.0, np.inf, -np.inf])
    np.testing.assert_allclose(np.abs(u0[:4] + m[:4] * up[:4]), 100.0, rtol=1e-12)
    # Back-heavy (the payload unloads the drive): |m| kg added brings it back to the limit.
    assert abs(u0[4] + abs(m[4]) * up[4]) == 100.0


def test_puma560_payload_capacity_by_hand():
    """PUMA 560 (studies/designs/puma560.yaml), its own limits 186.4 / 89.4 N m: the worst
    pose is the stretched horizontal arm, theta2 = 0, phi = 90 deg (both cos theta2 and
    sin phi at 1 are in the ranges), where m_max = (limit - T0) / (g lever)."""
    g, m2, c2, l2 = 9.81, 17.4, 0.068, 0.4318
    m_link3, c_link3, m_gripper, l3 = 6.05, 0.14265289, 0.5, 0.488
    # Shoulder: T0 = g (m2 c2 + (m_link3 + m_gripper) l2 + m_link3 c_link3 + m_gripper l3)
    # = 50.213 N m, lever l2 + l3 = 0.9198 m -> 15.093 kg.
    t0_shoulder = g * (m2 * c2 + (m_link3 + m_gripper) * l2 + m_link3 * c_link3 + m_gripper * l3)
    shoulder = (186.4 - t0_shoulder) / (g * (l2 + l3))
    # Elbow: T0 = g (m_link3 c_link3 + m_gripper l3) = 10.860 N m, lever l3 -> 16.406 kg.
    elbow = (89.4 - g * (m_link3 * c_link3 + m_gripper * l3)) / (g * l3)
    assert shoulder == pytest.approx(15.0929, abs=1e-4)
    assert elbow == pytest.approx(16.4059, abs=1e-4)
    design = preset("puma560")
    value, pose = payload_capacity(design)
    assert value == pytest.approx(min(shoulder, elbow), rel=1e-9)
    np.testing.assert_allclose(pose[1:], [0.0, np.pi / 2], atol=1e-5)
    ev = _ev(design, _task((0.0, 0.3, 1.8)))
    assert compute_metrics(ev, ["payload_capacity_kg"])["payload_capacity_kg"] == value
    assert METRICS["payload_capacity_kg"].unit == "kg"
    assert METRICS["payload_capacity_kg"].family == "design"


@pytest.mark.parametrize("actuation", ["relative", "parallelogram"])
def test_trallfa_payload_capacity_by_hand(actuation):
    """Trallfa, limits 700 / 350 N m, theta2 in [-0.8, 1.4], phi reaching +-90 deg.
    Relative: the shoulder binds at the stretched pose, (700 - g (m2 c2 + m3 l2 + m3 c3))
    / (g (l2 + l3)).  Parallelogram: the shoulder motor holds T2s - T3s
    = g (m2 c2 + m3 l2) cos theta2 only, lever l2; the elbow's (350 - g m3 c3) / (g l3)."""
    design = replace(preset("trallfa"), elbow_actuation=actuation)
    g = design.gravity_m_per_s2
    link2 = link_mass_properties(design.link2)
    third = composite_third_link(design, payload_kg=0.0)  # link 3 + gripper
    l2, l3 = design.link2.length_m, design.gripper.tool_distance_m
    m2c2, m3, m3c3 = (
        link2.mass_kg * link2.centroid_m,
        third.mass_kg,
        third.mass_kg * third.centroid_m,
    )
    elbow = (350.0 - g * m3c3) / (g * l3)
    if actuation == "relative":
        shoulder = (700.0 - g * (m2c2 + m3 * l2 + m3c3)) / (g * (l2 + l3))
    else:
        shoulder = (700.0 - g * (m2c2 + m3 * l2)) / (g * l2)
    value, _ = payload_capacity(design)
    assert value == pytest.approx(min(shoulder, elbow), rel=1e-9)
    expected = {"relative": 25.5169, "parallelogram": 31.3674}[actuation]
    assert value == pytest.approx(expected, abs=1e-4)


def test_payload_capacity_worst_pose_on_an_edge():
    """Shoulder range [0.3, 1.2] rad: the worst pose is on the edge theta2 = 0.3 with
    phi = 90 deg (theta3 = 1.27 rad, off the grid's nodes), where the shoulder's
    m_max = (700 - g ((m2 c2 + m3 l2) cos 0.3 + m3 c3)) / (g (l2 cos 0.3 + l3))."""
    base = preset("trallfa")
    d = base.drives
    design = replace(
        base,
        drives=replace(d, shoulder=replace(d.shoulder, position_min_rad=0.3, position_max_rad=1.2)),
    )
    g = design.gravity_m_per_s2
    link2 = link_mass_properties(design.link2)
    third = composite_third_link(design, payload_kg=0.0)
    l2, l3 = design.link2.length_m, design.gripper.tool_distance_m
    m3c3 = third.mass_kg * third.centroid_m
    c = np.cos(0.3)
    shoulder = (
        700.0 - g * ((link2.mass_kg * link2.centroid_m + third.mass_kg * l2) * c + m3c3)
    ) / (g * (l2 * c + l3))
    value, pose = payload_capacity(design)
    assert value == pytest.approx(min(shoulder, (350.0 - g * m3c3) / (g * l3)), rel=1e-9)
    np.testing.assert_allclose(pose[1:], [0.3, np.pi / 2 - 0.3], atol=1e-5)


def test_payload_capacity_limits():
    """Limits exactly equal to the gripper's worst static torques: 0 kg.  An elbow limit
    half the gripper's torque: -0.5 m3 c3 / l3 kg (that much would have to come off)."""
    design = preset("trallfa")
    g = design.gravity_m_per_s2
    link2 = link_mass_properties(design.link2)
    third = composite_third_link(design, payload_kg=0.0)
    l2, l3 = design.link2.length_m, design.gripper.tool_distance_m
    m3c3 = third.mass_kg * third.centroid_m
    t_shoulder = g * (link2.mass_kg * link2.centroid_m + third.mass_kg * l2 + m3c3)
    assert payload_capacity(_limits(design, t_shoulder, g * m3c3))[0] == pytest.approx(
        0.0, abs=1e-9
    )
    assert payload_capacity(_limits(design, 700.0, g * m3c3))[0] == pytest.approx(0.0, abs=1e-9)
    short = payload_capacity(_limits(design, 700.0, 0.5 * g * m3c3))[0]
    assert short == pytest.approx(-0.5 * m3c3 / l3, rel=1e-9)
    assert short < 0.0


# --- waist velocity coupling -----------------------------------------------------------


def _hand_waist_terms(p, q, v):
    """-1/2 dM11/dtheta2 w1^2 and -1/2 dM11/dtheta3 w1^2, M11 of eq. (1) differentiated by
    hand (i2 = I2 - J2, i3 = I3 - J3 for links with an axial inertia)."""
    t2, phi, w1 = q[1], q[1] + q[2], v[0]
    i2, i3 = p.I2 - p.J2, p.I3 - p.J3
    d3 = 2 * i3 * np.sin(phi) * np.cos(phi) + 2 * p.m3 * p.c3 * (p.l1 + p.l2 * np.cos(t2)) * np.cos(
        phi
    )
    d2 = (
        d3
        - 2 * (i2 + p.m3 * p.l2**2) * np.cos(t2) * np.sin(t2)
        - 2 * p.l1 * (p.m2 * p.c2 + p.m3 * p.l2) * np.sin(t2)
        - 2 * p.m3 * p.l2 * p.c3 * np.sin(t2) * np.sin(phi)
    )
    return np.array([-0.5 * d2 * w1**2, -0.5 * d3 * w1**2])


@pytest.mark.parametrize("balance", [False, True])
@pytest.mark.parametrize("actuation", ["relative", "parallelogram"])
def test_waist_velocity_torques_are_the_hand_derived_centrifugal_terms(balance, actuation):
    design = replace(preset("trallfa"), elbow_actuation=actuation)
    if balance:
        design = balanced(design, payload_kg=0.0)
    ev = _ev(design, _task((0.0, 0.3, 0.9)))
    rng = np.random.default_rng(7)
    q, v = rng.uniform(-1.5, 1.5, (5, 3)), rng.uniform(-1.2, 1.2, (5, 3))
    run = synthetic_log(design, np.arange(5) * 0.01, q, v)
    delta, _ = waist_velocity_torques_N_m(_with_run(ev, run), run)
    p = paper_parameters(design, payload_kg=0.0)
    for k in range(5):
        hand = _hand_waist_terms(p, q[k], v[k])
        # The waist row keeps its own Coriolis terms dM11/dtheta2 w1 w2 + dM11/dtheta3 w1 w3.
        w1, w2, w3 = v[k]
        d2, d3 = -2.0 * _hand_waist_terms(p, q[k], v[k]) / w1**2
        assert delta[k, 0] == pytest.approx(d2 * w1 * w2 + d3 * w1 * w3, rel=1e-9)
        if actuation == "parallelogram":
            hand[0] -= hand[1]  # the shoulder motor: tau2 - tau3
        np.testing.assert_allclose(delta[k, 1:], hand, rtol=1e-9, atol=1e-12)
    m = compute_metrics(_with_run(ev, run), ["waist_velocity_torque_max_N_m"])
    assert m["waist_velocity_torque_max_N_m"] == pytest.approx(np.abs(delta[:, 1:]).max())


@pytest.mark.parametrize("fidelity", ["perfect_tracking", "closed_loop"])
def test_waist_velocity_coupling_is_zero_with_the_waist_still(fidelity):
    design = preset("trallfa")
    ev = _ev(design, _task((0.4, 0.0, 0.5), (0.4, 0.5, 1.2)), fidelity=fidelity)
    m = compute_metrics(ev, ["waist_velocity_torque_max_N_m", "waist_velocity_coupling_max"])
    if fidelity == "perfect_tracking":
        assert np.all(ev.runs[0].v_rad_per_s[:, 0] == 0.0)
        assert m == {"waist_velocity_torque_max_N_m": 0.0, "waist_velocity_coupling_max": 0.0}
    else:  # the servo holds the waist to rounding (~1e-18 rad/s): theta1'^2 terms ~1e-36 N m
        assert np.abs(ev.runs[0].v_rad_per_s[:, 0]).max() < 1e-12
        assert m["waist_velocity_torque_max_N_m"] < 1e-12
        assert m["waist_velocity_coupling_max"] < 1e-12


def test_waist_velocity_coupling_survives_the_counterweight():
    """c3 = 0 on a parallelogram arm: the inertial coupling index is 0 (eqs. 13-15) but the
    waist's turn still loads the shoulder and elbow (the -theta1'^2 I3 sin phi cos phi
    terms), with the waist as the only moving joint and with the arm moving too."""
    design = replace(balanced(preset("trallfa"), payload_kg=0.0), elbow_actuation="parallelogram")
    ev = _ev(design, _task((-0.8, 0.1, 0.6), (0.8, 0.4, 1.0)))
    m = compute_metrics(
        ev, ["coupling_index_max", "waist_velocity_torque_max_N_m", "waist_velocity_coupling_max"]
    )
    assert m["coupling_index_max"] < 1e-12
    assert m["waist_velocity_torque_max_N_m"] > 1.0  # N m
    assert 0.01 < m["waist_velocity_coupling_max"] < np.inf
    waist_only = _ev(design, _task((-0.8, 0.1, 0.6), (0.8, 0.1, 0.6)))
    only = compute_metrics(waist_only, ["waist_velocity_coupling_max"])
    assert only["waist_velocity_coupling_max"] == np.inf  # no arm inertial torque at all


# --- power: supply and sign convention ---------------------------------------------------


def test_per_drive_peak_power_counts_motoring_only_and_stays_below_the_total():
    """A log where the shoulder brakes hard (u y' = -300 W): per-drive peaks count
    max(u y', 0), as the total does, so each is <= the total peak (110 W here)."""
    design = preset("trallfa")  # relative elbow: y' = v
    ev = _ev(design, _task((0.0, 0.3, 0.9)))
    torque = [[50.0, -300.0, 20.0], [10.0, 100.0, -40.0], [-5.0, 60.0, 30.0]]
    run = synthetic_log(design, [0.0, 0.1, 0.2], (0.0, 0.3, 0.9), (1.0, 1.0, 1.0), torque=torque)
    names = [f"peak_power_{j}_W" for j in ("waist", "shoulder", "elbow")] + ["peak_total_power_W"]
    m = compute_metrics(_with_run(ev, run), [*names, "peak_supply_power_W"])
    assert [m[n] for n in names] == [50.0, 100.0, 30.0, 110.0]
    assert all(m[n] <= m["peak_total_power_W"] for n in names)
    # Constant pressure: sum of limit x |speed| = 400 + 700 + 350 W at 1 rad/s each.
    assert m["peak_supply_power_W"] == pytest.approx(1450.0, rel=1e-12)


def test_bus_power_with_and_without_regeneration_by_hand():
    """The braking log above on a DC bus: without regeneration the bus delivers every
    motoring drive's power, max_t sum_i max(u y', 0) = 110 W (peak_total_power_W); with it,
    the braking shoulder's power feeds the others, max_t max(sum_i u y', 0): samples
    50 - 300 + 20 = -230, 10 + 100 - 40 = 70 and -5 + 60 + 30 = 85 W, so 85 W.  A single
    drive at constant speed 2 rad/s against 30 N m: both 60 W (no other drive to feed)."""
    design = preset("trallfa")
    ev = _ev(design, _task((0.0, 0.3, 0.9)))
    torque = [[50.0, -300.0, 20.0], [10.0, 100.0, -40.0], [-5.0, 60.0, 30.0]]
    run = synthetic_log(design, [0.0, 0.1, 0.2], (0.0, 0.3, 0.9), (1.0, 1.0, 1.0), torque=torque)
    m = compute_metrics(_with_run(ev, run), ["peak_total_power_W", "peak_net_power_W"])
    assert m == {"peak_total_power_W": 110.0, "peak_net_power_W": 85.0}
    one = synthetic_log(
        design, [0.0, 0.1], (0.0, 0.3, 0.9), (2.0, 0.0, 0.0), torque=[[30.0, 0.0, 0.0]] * 2
    )
    m = compute_metrics(_with_run(ev, one), ["peak_total_power_W", "peak_net_power_W"])
    assert m == {"peak_total_power_W": 60.0, "peak_net_power_W": 60.0}
    # All braking: the bus delivers nothing (its peak is 0, not the negative sum).
    brake = synthetic_log(
        design, [0.0, 0.1], (0.0, 0.3, 0.9), (2.0, 0.0, 0.0), torque=[[-30.0, 0.0, 0.0]] * 2
    )
    assert compute_metrics(_with_run(ev, brake), ["peak_net_power_W"])["peak_net_power_W"] == 0.0


def test_supply_power_by_hand_on_a_parallelogram():
    """y' = B^T v: the parallelogram's elbow actuator turns at phi' = theta2' + theta3'."""
    design = replace(preset("trallfa"), elbow_actuation="parallelogram")
    ev = _ev(design, _task((0.0, 0.3, 0.9)))
    v = [[0.5, 0.4, -1.0], [-0.2, 0.3, 0.2]]
    v_ref = [[0.1, 0.1, 0.1], [0.0, 0.0, 0.0]]
    run = synthetic_log(design, [0.0, 0.1], (0.0, 0.3, 0.9), v, v_ref=v_ref)
    m = compute_metrics(
        _with_run(ev, run), ["peak_supply_power_W", "reference_peak_supply_power_W"]
    )
    first = 400 * 0.5 + 700 * 0.4 + 350 * abs(0.4 - 1.0)  # 690 W; the second sample: 525 W
    assert m["peak_supply_power_W"] == pytest.approx(first, rel=1e-12)
    assert m["reference_peak_supply_power_W"] == pytest.approx(
        400 * 0.1 + 700 * 0.1 + 350 * 0.2, rel=1e-12
    )


def test_supply_power_bounds_the_drives_power_on_a_real_cycle():
    """Within the torque limits |u y'| <= L |y'|, so the constant-pressure supply's peak is
    >= the drives' total peak, itself >= each drive's peak."""
    design = preset("trallfa")
    ev = _ev(design, _task((-0.5, 0.0, 0.6), (0.6, 0.5, 1.2), (0.0, 0.2, 0.3)))
    m = compute_metrics(ev)
    assert m["within_drive_limits"] == 1.0
    assert m["peak_supply_power_W"] >= m["peak_total_power_W"] > 0.0
    for j in ("waist", "shoulder", "elbow"):
        assert m[f"peak_power_{j}_W"] <= m["peak_total_power_W"]
    assert m["reference_peak_supply_power_W"] == m["peak_supply_power_W"]  # perfect tracking


# --- settled error -----------------------------------------------------------------------


def _hold_log(design, ev, error_of_t):
    stop = ev.trajectory.stops[0]
    t = np.arange(0.0, stop.t_leave_s + 0.005, 0.01)
    return synthetic_log(design, t, stop.q, (0.0, 0.0, 0.0), tool_error_m=error_of_t(t))


_SETTLE = ["settled_error_max_mm", "settling_spread_mm", "settled"]


def test_settling_window_is_the_dwells_last_quarter_at_most_half_a_second():
    design = preset("trallfa")
    for dwell, samples in ((1.0, 26), (4.0, 51)):  # 0.25 s and 0.5 s at 0.01 s, both ends
        ev = _ev(design, _task((0.0, 0.3, 0.9), dwell_s=dwell))
        run = _hold_log(design, ev, lambda t: 0 * t)
        (window,) = settling_windows(run, ev.trajectory)
        assert len(window) == samples
        assert run.t_s[window[-1]] == pytest.approx(dwell)


def test_constant_error_is_settled_exactly():
    design = preset("trallfa")
    ev = _ev(design, _task((0.0, 0.3, 0.9), dwell_s=1.0))
    run = _hold_log(design, ev, lambda t: np.where(t < 0.5, 2e-3, 3e-4))
    m = compute_metrics(_with_run(ev, run), _SETTLE)
    assert m["settled_error_max_mm"] == pytest.approx(0.3, rel=1e-12)
    assert m["settling_spread_mm"] == pytest.approx(0.0, abs=1e-12)
    assert m["settled"] == 1.0


def test_an_approach_still_under_way_is_not_settled():
    """e = 0.2 mm + 2 mm exp(-t / 0.4 s): over the last 0.25 s of a 1 s dwell it falls by
    2 (exp(-1.875) - exp(-2.5)) = 0.14 mm, far above 0.05 mm and 2% of the 0.4 mm mean."""
    design = preset("trallfa")
    ev = _ev(design, _task((0.0, 0.3, 0.9), dwell_s=1.0))
    run = _hold_log(design, ev, lambda t: 2e-4 + 2e-3 * np.exp(-t / 0.4))
    m = compute_metrics(_with_run(ev, run), _SETTLE)
    t = np.arange(0.75, 1.0 + 0.005, 0.01)  # the window's samples, by hand
    assert m["settled_error_max_mm"] == pytest.approx(np.mean(0.2 + 2 * np.exp(-t / 0.4)))
    assert m["settling_spread_mm"] == pytest.approx(
        2 * (np.exp(-0.75 / 0.4) - np.exp(-1.0 / 0.4)), rel=1e-9
    )
    assert m["settled"] == 0.0


def test_a_sustained_oscillation_is_not_settled():
    """e = 0.5 mm + 0.1 mm sin(2 pi 12 t): a limit cycle, spread 0.2 mm over the window
    (three periods, so its mean is 0.5 mm)."""
    design = preset("trallfa")
    ev = _ev(design, _task((0.0, 0.3, 0.9), dwell_s=1.0))
    run = _hold_log(design, ev, lambda t: 5e-4 + 1e-4 * np.sin(2 * np.pi * 12 * t))
    m = compute_metrics(_with_run(ev, run), _SETTLE)
    assert m["settled"] == 0.0
    assert m["settling_spread_mm"] == pytest.approx(0.2, rel=0.03)
    assert m["settled_error_max_mm"] == pytest.approx(0.5, rel=1e-9)


def test_a_real_closed_loop_hold_settles_at_the_static_balance():
    """PD with a gravity table that does not know the 5 kg payload: after a 3 s dwell the
    settled error is the static rest pose's (settled_error_static_mm, solved without
    simulating); after 0.3 s the arm is still moving and the flag says so."""
    design = preset("trallfa")
    names = [*_SETTLE, "settled_error_static_mm"]
    kw = {"fidelity": "closed_loop", "controller": "pd_gravity_table", "payloads_kg": (5.0,)}
    long = compute_metrics(_ev(design, _task((0.0, 0.3, 0.9), dwell_s=3.0), **kw), names)
    assert long["settled"] == 1.0
    assert long["settled_error_max_mm"] == pytest.approx(long["settled_error_static_mm"], rel=1e-4)
    short = compute_metrics(_ev(design, _task((0.0, 0.3, 0.9), dwell_s=0.3), **kw), names)
    assert short["settled"] == 0.0
    assert short["settling_spread_mm"] > 1.0  # mm


def test_reading_the_metric_registry_loads_no_compiled_code():
    """Importing the metrics (what `armopt validate` and a refused study do) leaves numba's
    CPU target bare: setting it up, which loading any compiled function from the cache
    does, waits for the first kernel a process calls."""
    import subprocess
    import sys

    from design.loader import ROOT

    code = (
        "import optimisation.metrics, optimisation.search.cases\n"
        "from numba.core.registry import cpu_target\n"
        "print(len(cpu_target.target_context._registries))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)  # fmt: skip
    assert out.stdout.split() == ["0"], out.stdout
