"""The drive-limited pace: Drake's Toppra on a straight joint move against hand cases."""

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import preset

from design.task import SetPoint, Task
from models import closed_form
from models.pacing import GRID_INTERVALS, DrivePacer, PaceInfeasible, joint_torque_budget_N_m
from models.trajectory import plan

Q0 = np.array([0.0, 0.3, -0.5])  # the waist turns alone at this arm pose
MARGIN = 0.3
PAYLOAD_KG = 10.0
# Toppra holds the limits on its grid (200 intervals of s) and switches on a grid point.
# A symmetric bang-bang move at constant J switches at s = 1/2, a grid point, so Toppra's
# time is the optimum up to the forward pass's relaxation of its limits by 1e-6 (measured
# 4e-16 relative without it, 1.2e-9 with it).  A
# trapezoid's switches to and from cruise fall between grid points: measured 9e-3, 1e-3,
# 5e-5 relative above the hand time at 50, 100, 200 intervals.
EXACT = 1e-8
GRID_TOLERANCE = 1e-3


def _waist_only(*, speed_limit: float, no_viscous: bool = True):
    """The trallfa preset with a waist drive bound by its torque (acceleration limit far
    above what the torque gives, no friction) and shoulder and elbow drives that never bind
    (the waist's swing puts centrifugal torques on them)."""
    d = preset("trallfa")
    dr = d.drives
    waist = replace(
        dr.waist,
        acceleration_limit_rad_per_s2=1e3,
        speed_limit_rad_per_s=speed_limit,
        no_load_speed_rad_per_s=None,
        viscous_friction_N_m_s_per_rad=0.0
        if no_viscous
        else dr.waist.viscous_friction_N_m_s_per_rad,
    )
    big = {"torque_limit_N_m": 1e5, "acceleration_limit_rad_per_s2": 1e3}
    return replace(
        d,
        drives=replace(
            dr,
            waist=waist,
            shoulder=replace(dr.shoulder, **big),
            elbow=replace(dr.elbow, **big),
        ),
    )


def _waist_inertia(design) -> float:
    """J: the waist's mass-matrix diagonal at the pose (kg m^2), from the paper's closed
    form, not from Drake; constant along a waist-only move (M does not depend on theta1)."""
    return float(closed_form.mass_matrix(design, Q0, payload_kg=PAYLOAD_KG)[0, 0])


def test_toppra_bang_bang_time_matches_two_sqrt_d_j_over_tau():
    """Torque-bound, never reaching its speed: accelerate at tau / J, then decelerate, so the
    minimum time is 2 sqrt(d J / tau) with tau = (1 - margin) U."""
    design = _waist_only(speed_limit=100.0)
    d = 1.2
    tau = (1.0 - MARGIN) * design.drives.waist.torque_limit_N_m
    hand = 2.0 * np.sqrt(d * _waist_inertia(design) / tau)
    pacer = DrivePacer(design=design, payload_kg=PAYLOAD_KG, torque_margin=MARGIN)
    timing = pacer.timing(Q0, Q0 + np.array([d, 0.0, 0.0]))
    assert GRID_INTERVALS == 200
    assert timing.duration_s == pytest.approx(hand, rel=EXACT)
    # Peak speed of bang-bang: a T / 2 with a = tau / J, and |acceleration| a throughout.
    _, sd, sdd = timing.sample(np.linspace(0.0, timing.duration_s, 4001))
    a = tau / _waist_inertia(design)
    assert sd.max() * d == pytest.approx(a * hand / 2.0, rel=1e-6)
    np.testing.assert_allclose(np.abs(sdd * d), a, rtol=1e-6)


def test_toppra_speed_limited_time_is_the_trapezoid_time():
    """With the planning speed v reached, the time is the trapezoid's d / v + v / a,
    a = tau / J."""
    design = _waist_only(speed_limit=0.8)
    d = 1.5
    tau = (1.0 - MARGIN) * design.drives.waist.torque_limit_N_m
    a = tau / _waist_inertia(design)
    v = design.drives.waist.planning_speed_rad_per_s
    assert v**2 / a < d  # the speed is reached
    hand = d / v + v / a
    pacer = DrivePacer(design=design, payload_kg=PAYLOAD_KG, torque_margin=MARGIN)
    timing = pacer.timing(Q0, Q0 + np.array([d, 0.0, 0.0]))
    assert timing.duration_s == pytest.approx(hand, rel=GRID_TOLERANCE)
    assert timing.duration_s >= hand * (1 - EXACT)  # never faster than the optimum


def test_friction_is_reserved_from_the_torque():
    """Viscous friction at the move's largest planned speed, D v_plan, is taken from the
    budget: the bang-bang time is then 2 sqrt(d J / ((1 - margin) U - D v_plan))."""
    design = _waist_only(speed_limit=10.0, no_viscous=False)
    w = design.drives.waist
    d = 1.2
    tau = (1.0 - MARGIN) * w.torque_limit_N_m - w.viscous_friction_N_m_s_per_rad * (
        w.planning_speed_rad_per_s
    )
    hand = 2.0 * np.sqrt(d * _waist_inertia(design) / tau)
    assert tau / _waist_inertia(design) * hand / 2.0 < w.planning_speed_rad_per_s  # bang-bang
    pacer = DrivePacer(design=design, payload_kg=PAYLOAD_KG, torque_margin=MARGIN)
    timing = pacer.timing(Q0, Q0 + np.array([d, 0.0, 0.0]))
    assert timing.duration_s == pytest.approx(hand, rel=EXACT)


def _cell_task() -> Task:
    return Task(
        name="two_stops",
        setpoints=(
            SetPoint(name="a", joints_rad=(-0.8, 0.2, -0.4), dwell_s=0.5),
            SetPoint(name="b", joints_rad=(0.9, 0.7, -1.3), dwell_s=0.5),
        ),
        cyclic=True,
    )


def _torque_bound():
    """The trallfa preset with acceleration limits far above what its torques give, so the
    torque binds."""
    base = preset("trallfa")
    dr = base.drives
    fast = {"acceleration_limit_rad_per_s2": 50.0}
    return replace(
        base,
        drives=replace(
            dr,
            waist=replace(dr.waist, **fast),
            shoulder=replace(dr.shoulder, **fast),
            elbow=replace(dr.elbow, **fast),
        ),
    )


@pytest.mark.parametrize("schedule", ["simultaneous", "decoupled_waist"])
def test_drive_limited_plan_keeps_each_drive_within_its_budget(schedule):
    """Along the whole paced cycle (sampled exactly from Toppra's s(t)) every drive's motor
    torque, friction included, stays within (1 - margin) U at the payload it was planned
    for, and some drive reaches it (the plan is as fast as the torque allows); it ends at
    each set-point at rest and keeps the dwells."""
    design = _torque_bound()
    pacer = DrivePacer(design=design, payload_kg=PAYLOAD_KG, torque_margin=MARGIN)
    traj = plan(design, _cell_task(), schedule=schedule, pacer=pacer)
    assert traj.profile == "drive_limited"
    t = np.unique(np.concatenate([np.linspace(0, traj.duration_s, 20001), traj.breakpoints()]))
    q, v, a = traj.sample(t)
    u = closed_form.inverse_dynamics(design, q, v, a, payload_kg=PAYLOAD_KG)  # B = I
    budget = joint_torque_budget_N_m(design, torque_margin=MARGIN)
    use = np.abs(u).max(0) / budget
    assert use.max() <= 1 + 1e-6
    assert use.max() >= 0.99
    for stop in traj.stops:
        qs, vs, _ = traj.sample([stop.t_arrive_s, stop.t_leave_s])
        np.testing.assert_allclose(qs, [stop.q, stop.q], atol=1e-9)
        np.testing.assert_allclose(vs, 0.0, atol=1e-9)
    if schedule == "decoupled_waist":  # the arm waits for the waist
        waist = [w for w in traj.windows if w.joint == 0]
        arm = [w for w in traj.windows if w.joint == 1]
        assert arm[0].t0 == pytest.approx(waist[0].t0 + waist[0].duration, abs=1e-12)


def test_a_heavier_payload_or_a_tighter_margin_slows_the_plan():
    """The pace is the design's own: less torque to use means a longer cycle."""
    design = _torque_bound()
    times = [
        plan(
            design,
            _cell_task(),
            schedule="decoupled_waist",
            pacer=DrivePacer(design=design, payload_kg=p, torque_margin=m),
        ).duration_s
        for p, m in [(0.0, 0.3), (10.0, 0.3), (10.0, 0.6)]
    ]
    assert times[0] <= times[1] < times[2]


def test_a_move_the_drives_cannot_hold_is_refused():
    """A shoulder whose budget is below the static torque has no parameterisation."""
    base = preset("trallfa")
    weak = replace(
        base,
        drives=replace(base.drives, shoulder=replace(base.drives.shoulder, torque_limit_N_m=20.0)),
    )
    pacer = DrivePacer(design=weak, payload_kg=PAYLOAD_KG, torque_margin=MARGIN)
    with pytest.raises(PaceInfeasible, match=r"holding the shoulder still .* payload 10 kg"):
        pacer.timing(np.array([0.0, 0.6, -0.5]), np.array([0.0, 0.9, -0.8]))


def test_a_move_near_the_static_limit_is_still_timed():
    """The pace study's design with a 30 kg counterweight at 0.1 m and a 4 kg forearm holds
    its shoulder at 96 % of the budget on the first waist move: feasible (slowly), and
    Toppra's forward pass finds it only with its constraint relaxation; the plan's static
    and moving torques stay within the budget."""
    from design.study import load_study
    from models.trajectory import setpoint_joints

    study = load_study("studies/trallfa_counterweight_pace.yaml")
    design = study.space.design([30.0, 0.1, 4.0])
    a, b = setpoint_joints(design, study.task)[:2]
    q1 = np.array([b[0], a[1], a[2]])  # the waist's leg of decoupled_waist
    pacer = DrivePacer(design=design, payload_kg=PAYLOAD_KG, torque_margin=MARGIN)
    budget = joint_torque_budget_N_m(design, torque_margin=MARGIN)
    demand = pacer.holding_demand([(a, q1)])
    assert demand.joint == 1 and 0.9 < demand.ratio < 1.0
    timing = pacer.timing(a, q1)
    s, sd, sdd = timing.sample(np.linspace(0.0, timing.duration_s, 4001))
    dq = q1 - a
    u = closed_form.inverse_dynamics(
        design, a + s[:, None] * dq, sd[:, None] * dq, sdd[:, None] * dq, payload_kg=PAYLOAD_KG
    )
    assert np.all(np.abs(u) <= budget * (1 + 1e-6))


def test_path_timing_samples_its_polynomials_and_their_derivatives_exactly():
    """PathTiming's Horner evaluation against numpy's polyval and polyder, cubic segments."""
    from models.pacing import PathTiming

    coefficients = np.array([[1.0, 2.0, 3.0, 4.0], [0.5, -1.0, 2.0, -3.0]])  # lowest first
    timing = PathTiming(np.array([0.0, 1.0, 2.0]), coefficients)
    t = np.array([0.0, 0.3, 1.0, 1.7, 2.0])
    s, sd, sdd = timing.sample(t)
    seg = np.array([0, 0, 1, 1, 1])
    for k, (ti, i) in enumerate(zip(t, seg)):
        p = coefficients[i][::-1]
        x = ti - i
        assert s[k] == pytest.approx(np.polyval(p, x), rel=1e-12, abs=1e-12)
        assert sd[k] == pytest.approx(np.polyval(np.polyder(p), x), rel=1e-12, abs=1e-12)
        assert sdd[k] == pytest.approx(np.polyval(np.polyder(p, 2), x), rel=1e-12, abs=1e-12)


def test_a_stretched_timing_is_the_same_path_slower():
    """stretch c: s_c(t) = s(t / c), s_c' = s' / c, s_c'' = s'' / c^2, duration x c."""
    design = _waist_only(speed_limit=100.0)
    fast = DrivePacer(design=design, payload_kg=PAYLOAD_KG, torque_margin=MARGIN)
    slow = DrivePacer(design=design, payload_kg=PAYLOAD_KG, torque_margin=MARGIN, stretch=1.7)
    q1 = Q0 + np.array([1.2, 0.0, 0.0])
    a, b = fast.timing(Q0, q1), slow.timing(Q0, q1)
    assert b.duration_s == pytest.approx(1.7 * a.duration_s, rel=1e-12)
    t = np.linspace(0.0, a.duration_s, 777)
    s, sd, sdd = a.sample(t)
    s_c, sd_c, sdd_c = b.sample(1.7 * t)
    np.testing.assert_allclose(s_c, s, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(sd_c, sd / 1.7, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sdd_c, sdd / 1.7**2, rtol=1e-9, atol=1e-12)


def test_a_slowed_pacer_times_a_move_as_a_stretched_one_and_solves_it_once(monkeypatch):
    """``slowed(c)`` gives the timings of a pacer built with stretch c, to the bit, and
    shares the fastest timings: Toppra runs once per move for the pacer and its slowed
    twin (the stretch scales a move's fastest timing, it does not change it)."""
    design = _waist_only(speed_limit=100.0)
    q1 = Q0 + np.array([1.2, 0.0, 0.0])
    built = DrivePacer(design=design, payload_kg=PAYLOAD_KG, torque_margin=MARGIN, stretch=1.7)
    expected = built.timing(Q0, q1)
    fast = DrivePacer(design=design, payload_kg=PAYLOAD_KG, torque_margin=MARGIN)
    solves = []
    solve = DrivePacer._fastest_timing
    monkeypatch.setattr(
        DrivePacer, "_fastest_timing", lambda self, *q: solves.append(q) or solve(self, *q)
    )
    a = fast.timing(Q0, q1)
    slow = fast.slowed(1.7)
    b = slow.timing(Q0, q1)
    assert (slow.stretch, fast.stretch) == (1.7, 1.0)
    np.testing.assert_array_equal(b.breaks_s, expected.breaks_s)
    np.testing.assert_array_equal(b.coefficients, expected.coefficients)
    assert fast.timing(Q0, q1) is a
    assert len(solves) == 1
