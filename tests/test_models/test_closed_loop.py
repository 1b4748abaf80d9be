"""Closed-loop runs (models/simulation.py, models/controllers.py) against the physics they obey.

Every check compares a simulated quantity with one computed independently: the paper's
closed-form static torques (models/paper.py), Drake's inverse dynamics of a separately
built plant, the energy balance, or the sliding line's own kinematics.
"""

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import ROOT, preset

from design import paper_parameters
from design.arm import JOINT_NAMES as JOINTS
from design.settings import PdGravityTableSettings, SlidingModeSettings
from design.task import SetPoint, Task, load_task
from models import drives as drive_models
from models import dynamics as dy
from models import paper
from models.controllers import ControllerSettings, build_controller_model
from models.plant import build_arm_plant
from models.simulation import SimulationSettings, simulate
from models.trajectory import PROFILES, SCHEDULES, plan

Q_HOLD = (0.3, 0.4, 0.9)  # a pose between the 5-degree gravity-table nodes
Q_A, Q_B = (0.0, 0.3, 0.8), (0.5, 0.6, 0.4)


def _design(name: str, elbow_actuation: str = "relative"):
    return replace(preset(name), elbow_actuation=elbow_actuation)


def _task(qa, qb, dwell_s: float) -> Task:
    """qa -> qb, dwelling ``dwell_s`` at qb (qa == qb: the arm is asked to hold still)."""
    return Task(
        name="test",
        setpoints=(
            SetPoint(name="a", joints_rad=tuple(qa), dwell_s=dwell_s),
            SetPoint(name="b", joints_rad=tuple(qb), dwell_s=dwell_s),
        ),
        cyclic=False,
    )


def _tool_error_m(result) -> np.ndarray:
    return np.linalg.norm(result.tool_position_m - result.tool_reference_m, axis=1)


def _static_torque(design, q, payload_kg):
    """The closed-form static joint torques G(q) of the paper (independent of Drake)."""
    return paper.static_torque(paper_parameters(design, payload_kg=payload_kg), q)


# --- 1. exact compensation holds a set-point; the gravity table's error is real ----------------


@pytest.mark.parametrize("actuation", ["relative", "parallelogram"])
def test_exact_model_settles_on_the_set_point(actuation):
    """Computed torque whose model carries the true (zero) payload: at rest the law's
    equilibrium is e = 0 exactly, so the arm, started 10 mrad off, settles on the set-point."""
    design = _design("trallfa", actuation)
    trajectory = plan(design, _task(Q_HOLD, Q_HOLD, 2.0))
    result = simulate(
        design=design,
        trajectory=trajectory,
        controller="computed_torque",
        payload_kg=0.0,
        controller_settings=ControllerSettings(model_payload=0.0),
        q_initial=np.add(Q_HOLD, [0.01, -0.01, 0.01]),
    )
    assert not result.failed, result.reason
    error = _tool_error_m(result)
    assert error[0] > 5e-3  # it really started off the set-point
    assert error[-1] < 1e-6, error[-1]
    assert np.abs(result.v_rad_per_s[-1]).max() < 1e-6


@pytest.mark.parametrize("actuation", ["relative", "parallelogram"])
def test_gravity_table_error_sets_the_settled_error(actuation):
    """PD plus the (exact-payload) gravity table settles at e_y = Kp^-1 B^-1 (G - G_db)(q):
    the table's bilinear interpolation error, not zero.  Measured: e_y = (0, 2.8e-5, 8.1e-5)
    rad, 1.2e-4 m at the tool, matching the prediction to 2e-11 of it."""
    design = _design("trallfa", actuation)
    trajectory = plan(design, _task(Q_HOLD, Q_HOLD, 3.0))
    settings = ControllerSettings()  # the default 5-degree table, of the unloaded arm
    model = build_controller_model(design, settings, q_nominal=trajectory.q_start)
    result = simulate(
        design=design,
        trajectory=trajectory,
        controller="pd_gravity_table",
        payload_kg=0.0,
        controller_settings=settings,
    )
    assert not result.failed, result.reason
    q = result.q_rad[-1]
    e_y = model.B.T @ (result.q_ref_rad[-1] - q)
    table_error = _static_torque(design, q, 0.0) - model.gravity.at(q)
    expected = np.linalg.solve(model.B, table_error) / model.kp
    # The table error is real: ~1e-4 rad and ~1e-4 m at the tool for this pose.
    assert np.abs(expected).max() > 2e-5
    assert _tool_error_m(result)[-1] > 2e-5
    np.testing.assert_allclose(e_y, expected, rtol=0, atol=1e-6 * np.abs(expected).max())


# --- 2. an unmodelled payload leaves e = Kp^-1 B^-1 dg(q) -----------------------------------


@pytest.mark.parametrize("actuation", ["relative", "parallelogram"])
def test_unmodelled_payload_leaves_the_static_error_of_its_weight(actuation):
    """PD + the unloaded model's database carrying 5 kg: at rest B u = G_true(q) and
    u = Kp e_y + B^-1 G_db(q), so e_y = Kp^-1 B^-1 (G_true - G_db)(q) exactly, and with a
    1-degree table (error < 0.02 N m against dg = 83 and 42 N m) e_y = Kp^-1 B^-1 dg(q)
    within 2%.  Measured: 1.5e-4 off the dg prediction, 1e-9 off the exact one."""
    design = _design("trallfa", actuation)
    payload = 5.0
    trajectory = plan(design, _task(Q_HOLD, Q_HOLD, 4.0))  # the loaded arm rings for ~3 s
    settings = PdGravityTableSettings(model_payload="none", gravity_resolution_rad=np.radians(1.0))
    model = build_controller_model(design, settings, q_nominal=trajectory.q_start)
    result = simulate(
        design=design,
        trajectory=trajectory,
        controller="pd_gravity_table",
        payload_kg=payload,
        controller_settings=settings,
    )
    assert not result.failed, result.reason
    assert np.abs(result.v_rad_per_s[-1]).max() < 1e-7  # settled
    q = result.q_rad[-1]
    e_y = model.B.T @ (result.q_ref_rad[-1] - q)
    true_g = _static_torque(design, q, payload)
    dg = true_g - _static_torque(design, q, 0.0)
    from_dg = np.linalg.solve(model.B, dg) / model.kp
    assert np.abs(from_dg[1:]).min() > 1e-2  # a sag of 10-35 mrad on shoulder and elbow
    np.testing.assert_allclose(e_y, from_dg, rtol=0.02, atol=1e-12)
    with_table = np.linalg.solve(model.B, true_g - model.gravity.at(q)) / model.kp
    np.testing.assert_allclose(e_y, with_table, rtol=0, atol=1e-6 * np.abs(from_dg).max())


# --- 3 and 7. computed torque with the exact model tracks exactly ----------------------------

EXACT_CASES = {
    "trallfa-relative-quintic": ("trallfa", "relative", "quintic", 3.0),
    "trallfa-parallelogram-trapezoid": ("trallfa", "parallelogram", "trapezoid", 3.0),
    "puma560-quintic": ("puma560", "relative", "quintic", 1.0),
}


#: `make test-fast` runs the first case only: each is a Drake run at accuracy 1e-9 (some
#: 7 s); the other two are left to `make test` (marked slow).
EXACT_PARAMS = [
    pytest.param(n, marks=() if i == 0 else pytest.mark.slow, id=n)
    for i, n in enumerate(EXACT_CASES)
]


@pytest.fixture(scope="module", params=EXACT_PARAMS)
def exact_run(request):
    """Continuous computed torque whose model carries the true payload, tight integration."""
    name, actuation, profile, payload = EXACT_CASES[request.param]
    design = _design(name, actuation)
    trajectory = plan(design, _task(Q_A, Q_B, 0.1), profile=profile)
    result = simulate(
        design=design,
        trajectory=trajectory,
        controller="computed_torque",
        payload_kg=payload,
        controller_settings=ControllerSettings(rate_Hz=None, model_payload=payload),
        settings=SimulationSettings(accuracy=1e-9, log_period_s=0.005),
    )
    assert not result.failed, result.reason
    limits = np.array([d.torque_limit_N_m for d in design.drives.as_tuple()])
    assert np.all(np.abs(result.motor_torque_N_m) < limits)  # never saturated
    return design, payload, result


def test_computed_torque_with_the_exact_model_tracks_exactly(exact_run):
    """With M^, C^, G^, D exact and no sampling, e'' + 2 z w e' + w^2 e = 0 from e(0) = 0:
    the error is the integrator's (accuracy 1e-9); measured 3e-11 to 7e-11 m."""
    result = exact_run[2]
    travel = np.linalg.norm(result.tool_reference_m - result.tool_reference_m[0], axis=1)
    assert travel.max() > 0.3  # the tool really moves
    assert _tool_error_m(result).max() < 1e-6, _tool_error_m(result).max()


def test_closed_loop_power_equals_inverse_dynamics_power(exact_run):
    """tau . v logged in the loop equals tau_ID(q_ref, v_ref, a_ref) . v_ref on a plant
    built here with the true payload.  With q, v within ~1e-10 of the reference the power
    differs by 1e-9 to 4e-9 of its peak (measured); 1e-6 leaves a factor 200, while any
    missing term is far above it (the friction power alone peaks at 10-21 W of 74-208 W)."""
    design, payload, result = exact_run
    arm = build_arm_plant(design=design, payload_kg=payload)
    context = arm.plant.CreateDefaultContext()
    reference_power = []
    for q, v, a in zip(result.q_ref_rad, result.v_ref_rad_per_s, result.a_ref_rad_per_s2):
        dy.set_state(arm, context, q, v)
        # Drake's plant lacks the Coulomb friction (the PUMA 560's): its known term is added.
        coulomb = drive_models.coulomb_torque_N_m(
            drive_models.coulomb_friction_N_m(design),
            drive_models.coulomb_smoothing_speed_rad_per_s(design),
            v,
        )
        reference_power.append((dy.inverse_dynamics(arm, context, a) + coulomb) @ v)
    reference_power = np.array(reference_power)
    loop_power = np.einsum("ij,ij->i", result.joint_torque_N_m, result.v_rad_per_s)
    peak = np.abs(reference_power).max()
    assert peak > 10.0
    assert np.abs(loop_power - reference_power).max() < 1e-6 * peak


# --- 4. the energy balance of a closed-loop run -----------------------------------------------


@pytest.mark.parametrize(
    ("name", "actuation"),
    [("trallfa", "relative"), ("trallfa", "parallelogram"), ("puma560", "relative")],
)
def test_actuator_work_is_energy_gain_plus_friction_loss(name, actuation):
    """int tau . omega dt = dE + int D omega^2 dt along a sampled PD run with friction.

    The residual is measured against the gross energy throughput int |tau . omega| dt
    (from the log): the net work can nearly cancel (lifting, then lowering), while the
    integration error grows with the energy that flows.  Measured 2e-9 to 6e-9 of it
    (1e-7 J of 22-63 J) at integrator accuracy 1e-6; the tolerance 1e-6 is 100 times
    tighter than 1e-4 and still 200 times the residual.  Friction (8-30%) and dE (45-70%)
    are each a sizeable share of the throughput, so dropping either term fails.
    """
    design = _design(name, actuation)
    trajectory = plan(design, _task(Q_A, Q_B, 0.2), profile="trapezoid")
    result = simulate(
        design=design,
        trajectory=trajectory,
        controller="pd_gravity_table",
        payload_kg=2.0,
        controller_settings=ControllerSettings(rate_Hz=500.0),
        settings=SimulationSettings(meter_energy=True, accuracy=1e-6, log_period_s=0.002),
    )
    assert not result.failed, result.reason
    x = result.extras
    gain = x["energy_end_J"] - x["energy_start_J"]
    residual = x["actuator_work_J"] - gain - x["friction_loss_J"]
    power = np.einsum("ij,ij->i", result.joint_torque_N_m, result.v_rad_per_s)
    throughput = np.trapezoid(np.abs(power), result.t_s)
    assert x["friction_loss_J"] > 0.05 * throughput
    assert abs(gain) > 0.1 * throughput
    assert abs(residual) < 1e-6 * throughput, residual / throughput


# --- 5. the planner's schedules and limits ----------------------------------------------------


def _cell_plan(schedule, profile):
    design = preset("trallfa")
    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    trajectory = plan(design, task, schedule=schedule, profile=profile)
    # Dense samples plus every window's ends and its analytic peak points.
    times = [np.linspace(0.0, trajectory.duration_s, 40_001)]
    for w in trajectory.windows:
        u = np.array([0.0, 0.5 - np.sqrt(3) / 6, 0.5, 0.5 + np.sqrt(3) / 6, 1.0])
        times.append(w.t0 + u * w.duration)
    t = np.unique(np.concatenate(times))
    return design, trajectory, t, *trajectory.sample(t)


@pytest.mark.parametrize("profile", PROFILES)
def test_decoupled_waist_never_moves_with_the_arm(profile):
    _, trajectory, _, _, v, _ = _cell_plan("decoupled_waist", profile)
    waist_moves = np.abs(v[:, 0]) > 1e-12
    arm_moves = np.abs(v[:, 1:]).max(axis=1) > 1e-12
    assert waist_moves.mean() > 0.05 and arm_moves.mean() > 0.05  # both do move
    assert not np.any(waist_moves & arm_moves)
    for w in trajectory.windows:  # the paper's order: the waist first, then the arm
        if w.joint == 0:
            later = [u for u in trajectory.windows if u.joint > 0 and u.t0 >= w.t0]
            assert all(u.t0 >= w.t0 + w.duration - 1e-12 for u in later)


@pytest.mark.parametrize("profile", PROFILES)
def test_simultaneous_joints_start_and_arrive_together(profile):
    _, trajectory, t, q, v, _ = _cell_plan("simultaneous", profile)
    starts = sorted({w.t0 for w in trajectory.windows})
    assert len(starts) == len(trajectory.stops)  # one start per move
    for t0, stop in zip(starts, trajectory.stops):
        move = [w for w in trajectory.windows if w.t0 == t0]
        assert len(move) == 3  # every joint moves on the machining cell's moves
        for w in move:
            assert w.t0 + w.duration == pytest.approx(stop.t_arrive_s, abs=1e-12)
        # Just before the arrival every joint still moves; at it, all are at the set-point.
        before = np.searchsorted(t, stop.t_arrive_s - 1e-3)
        assert np.all(np.abs(v[before]) > 1e-9)
        at = np.searchsorted(t, stop.t_arrive_s)
        np.testing.assert_allclose(q[at], stop.q, atol=1e-12)
        np.testing.assert_array_less(np.abs(v[at]), 1e-9)


@pytest.mark.parametrize("schedule", SCHEDULES)
@pytest.mark.parametrize("profile", PROFILES)
def test_profiles_respect_the_drive_limits(schedule, profile):
    design, trajectory, t, _, v, a = _cell_plan(schedule, profile)
    drives = design.drives.as_tuple()
    # The planner cruises at the planning speed (the presets keep a 10% margin below the limit).
    v_max = np.array([d.planning_speed_rad_per_s for d in drives])
    assert np.all(v_max <= np.array([d.speed_limit_rad_per_s for d in drives]))
    a_max = np.array([d.acceleration_limit_rad_per_s2 for d in drives])
    assert np.all(np.abs(v).max(axis=0) <= v_max * (1 + 1e-12))
    assert np.all(np.abs(a).max(axis=0) <= a_max * (1 + 1e-12))
    # Each phase of a move (windows starting together) runs the fastest profile of its
    # slowest joint, which therefore reaches its speed or acceleration limit; run
    # uncoordinated, every joint does.
    used = {}
    for w in trajectory.windows:
        inside = (t >= w.t0) & (t <= w.t0 + w.duration)
        used.setdefault(w.t0, []).append(
            max(
                np.abs(v[inside, w.joint]).max() / v_max[w.joint],
                np.abs(a[inside, w.joint]).max() / a_max[w.joint],
            )
        )
    for phase in used.values():
        bound = phase if schedule == "uncoordinated" else [max(phase)]
        np.testing.assert_allclose(bound, 1.0, rtol=0, atol=1e-9)
    # v and a are the derivatives of q (central differences on the dense grid).
    grid = np.linspace(0.0, trajectory.duration_s, 40_001)
    dt = grid[1] - grid[0]
    qg, vg, ag = trajectory.sample(grid)
    np.testing.assert_allclose(np.gradient(qg, dt, axis=0), vg, rtol=0, atol=a_max.max() * dt)
    if profile == "quintic":  # continuous acceleration (the trapezoid's jumps); jerk 60 D/T^3
        jerk = max(60.0 * abs(w.distance) / w.duration**3 for w in trajectory.windows)
        np.testing.assert_allclose(np.gradient(vg, dt, axis=0), ag, rtol=0, atol=jerk * dt)


# --- 6. sliding mode: on S = 0 the error decays as exp(-C t) --------------------------------


@pytest.mark.parametrize(("joint", "offset_rad"), [(0, 0.02), (1, -0.02), (2, 0.02)])
def test_sliding_mode_error_decays_at_the_sliding_slope(joint, offset_rad):
    """The report's law (``sliding_feedforward: false``; Slotine and Li's reaching phase:
    tests/test_models/test_sliding_feedforward.py).
    Regulation from a 20 mrad offset of one joint (no torque saturation).  Once |S| < 5%
    of C |e|, S ~ 0 means e' = -C e, so e(t) = e(t_r) exp(-C (t - t_r)).  Checked until
    that is 15% (two time constants): below |e| ~ U1 / ((m C + D) C) (1-5 mrad here) the
    region-1 term U1 sgn(e) pushes harder toward the reference than the damping brakes,
    and with the region switch's boundary layer the state drifts off the line, so sliding
    ends there, as the paper's law implies.  Tolerance 4% of the initial error: the law is
    sampled at 500 Hz (3% of 1/C per period) and blended over a boundary layer that lets
    S sit up to ~(phi/e)^2 C|e| off the line; measured 1.5-1.9%.  A PD-like decay
    (1 + C t) exp(-C t), or a slope off by 2x, misses by 25-37% of e(t_r)."""
    design = preset("trallfa")
    slope = 15.0
    trajectory = plan(design, _task(Q_HOLD, Q_HOLD, 0.6))
    q0 = np.array(Q_HOLD)
    q0[joint] += offset_rad
    result = simulate(
        design=design,
        trajectory=trajectory,
        controller="sliding_mode",
        payload_kg=0.0,
        controller_settings=SlidingModeSettings(
            sliding_slope_per_s=slope, sliding_feedforward=False
        ),
        settings=SimulationSettings(log_period_s=0.001),
        q_initial=q0,
    )
    assert not result.failed, result.reason
    t = result.t_s
    e = (result.q_ref_rad - result.q_rad)[:, joint]  # B = I: actuated = joint coordinates
    w = (result.v_rad_per_s - result.v_ref_rad_per_s)[:, joint]
    s = -slope * e + w
    on_line = np.abs(s) < 0.05 * slope * np.abs(e)
    assert on_line.any(), "never reached the sliding line"
    k = int(np.argmax(on_line))
    assert t[k] < 0.1  # reached within 1.5 time constants
    predicted = np.exp(-slope * (t - t[k]))
    window = (t >= t[k]) & (predicted >= 0.15)
    assert t[window][-1] - t[k] > 0.12
    # It stays near S = 0: over the first time constant S chatters within ~15% of C|e|
    # (a 2 ms sample switches the law across the line; the other joints ring), and then
    # drifts off where the region-1 offset U1 sgn(e) outweighs the braking.
    first = window & (predicted >= np.exp(-1.0))
    off_line = np.abs(s[first]) / (slope * np.abs(e[first]))
    assert off_line.max() < 0.3, off_line.max()
    deviation = np.abs(e[window] - e[k] * predicted[window]) / abs(offset_rad)
    assert deviation.max() < 0.04, deviation.max()


# --- 8. a diverging run is a failed result, not an exception ---------------------------------


@pytest.mark.parametrize(
    ("gains", "guards", "reason"),
    [
        # Absurd stiffness without damping, sampled at 50 Hz: a speed guard trips.
        (((1e9,) * 3, (0.0,) * 3, 50.0), {}, "speed"),
        # Negative stiffness pushes the arm away; with the speed guard off the tool strays.
        (((-1e3,) * 3, (0.0,) * 3, 500.0), {"max_speed_factor": 1e9}, "tool strayed"),
    ],
)
def test_a_diverging_run_is_reported_as_failed(gains, guards, reason):
    # Without torque-speed envelopes: with them the drives cannot drive the arm past 1.25
    # times their speed limits, and the speed guard (5 times) would never trip.
    base = preset("trallfa")
    flat = {n: replace(getattr(base.drives, n), no_load_speed_rad_per_s=None) for n in JOINTS}
    design = replace(base, drives=replace(base.drives, **flat))
    trajectory = plan(design, _task(Q_A, Q_B, 1.0))
    kp, kd, rate = gains
    result = simulate(
        design=design,
        trajectory=trajectory,
        controller="pd_gravity_table",
        payload_kg=0.0,
        controller_settings=ControllerSettings(
            kp_N_m_per_rad=kp, kd_N_m_s_per_rad=kd, rate_Hz=rate
        ),
        settings=SimulationSettings(**guards),
    )
    assert result.failed
    assert reason in result.reason
    assert result.extras["t_end_s"] < trajectory.duration_s  # stopped early
    n = len(result.t_s)
    assert n > 0 and result.q_rad.shape == (n, 3) and result.motor_torque_N_m.shape == (n, 3)
    assert np.all(np.isfinite(result.q_rad))


# --- the sampled controller's record of its samples ---------------------------------------------


def test_a_rerun_diagram_folds_only_its_own_samples():
    """SampledController records its samples on the system, not in the Context: a second run
    of one built diagram (a new Simulator, so a new initialization event) folds the peaks of
    that run only, equal to those of a diagram built for it alone, although the first,
    longer run went through larger peaks."""
    from design.settings import law_settings
    from models.controllers import CONTROLLERS
    from models.simulation import build_closed_loop_diagram, run

    design = _design("puma560")
    trajectory = plan(design, _task(Q_A, Q_B, 0.3))
    settings = SimulationSettings()
    c = law_settings("pd_gravity_table", None)

    def loop():
        model = build_controller_model(design, c, q_nominal=trajectory.q_start)
        spec = CONTROLLERS["pd_gravity_table"](model, c)
        return build_closed_loop_diagram(
            design=design, trajectory=trajectory, model=model, spec=spec, payload_kg=2.0,
            rate_Hz=c.rate_Hz, settings=settings,
        )  # fmt: skip

    def peaks_after(built, duration_s):
        run(built, q_start=trajectory.q_start, duration_s=duration_s, rate_Hz=c.rate_Hz,
            settings=settings, wall0=0.0)  # fmt: skip
        return built.controller.peaks()

    reused = loop()
    whole = peaks_after(reused, trajectory.duration_s)
    start = peaks_after(reused, 0.05)  # at rest so far: the move has hardly begun
    np.testing.assert_array_equal(start, peaks_after(loop(), 0.05))
    assert np.all(start <= whole) and np.any(start < 0.5 * whole)


def _same_results(a, b):
    for name in (
        "t_s", "q_rad", "v_rad_per_s", "q_ref_rad", "motor_torque_N_m", "reaction_force_N",
    ):  # fmt: skip
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name, value in a.extras["controller_rate_peaks"].items():
        np.testing.assert_array_equal(value, b.extras["controller_rate_peaks"][name])


def test_payload_runs_sharing_a_reference_equal_runs_built_alone():
    """The payload cases of one design share its reference table (models/simulation.py's
    reference_table keeps the last one built for the same trajectory): a run after another
    payload's equals, bit for bit, a run of a freshly planned trajectory, and the table is
    the shared one only for the same trajectory object."""
    from models.simulation import reference_table

    design = _design("puma560")
    task = _task(Q_A, Q_B, 0.2)
    shared = plan(design, task)
    kw = dict(design=design, controller="pd_gravity_table")
    simulate(trajectory=shared, payload_kg=0.0, **kw)
    second = simulate(trajectory=shared, payload_kg=3.0, **kw)
    fresh = plan(design, task)
    alone = simulate(trajectory=fresh, payload_kg=3.0, **kw)
    assert not second.failed
    _same_results(second, alone)
    assert reference_table(fresh, period_s=0.002) is reference_table(fresh, period_s=0.002)
    assert reference_table(shared, period_s=0.002) is not reference_table(fresh, period_s=0.002)


def test_the_held_reference_is_the_table_wherever_the_loop_reads_it():
    """The C++ source's zero-order hold (ReferenceTable.held) gives the table's sample at
    every controller sample k * period and every log sample j * 0.01 s (times computed as
    Drake's periodic events compute them), and anywhere within half a period of one."""
    from models.simulation import ReferenceTable

    design = _design("puma560")
    trajectory = plan(design, _task(Q_A, Q_B, 0.2))
    period = 0.002
    table = ReferenceTable(trajectory, period_s=period)
    held = table.held
    n = round(trajectory.duration_s / period)
    times = [k * period for k in range(n + 1)] + [j * 0.01 for j in range(n // 5 + 1)]
    for t in times:
        np.testing.assert_array_equal(held.value(t).ravel(), table.at(t), err_msg=str(t))
    k = n // 2
    for t in (k * period - 0.49 * period, k * period + 0.49 * period):
        np.testing.assert_array_equal(held.value(t).ravel(), table.at(k * period))
