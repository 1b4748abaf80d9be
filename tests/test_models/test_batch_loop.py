"""The compiled closed loop (models/batch/loop.py) against the engine's stepped loop
(models/batch/engine.py with ``fused=False``: the numpy loop over the compiled plant step,
which tests/test_models/test_batch_engine.py holds to Drake).

Whole runs on both presets (studies/designs/*.yaml) and their payload cases: the logged
trajectories, end states, energy meter, the peaks both loops fold at every controller
sample and every metric equal to 1e-9; those peaks at least the logged ones, and equal to
them when the log samples every controller sample.  Failing runs stop at the same check
with the same reason; without log arrays the kernel gives the same end states and peaks.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import metrics_of_runs, preset, two_stop_task

from design.arm import Material, TubeSection
from design.settings import ControllerSettings, EvaluationSettings, SimulationSettings, settings_for
from models.batch import engine as eng
from models.batch.engine import EngineSettings, Run, simulate_batch
from models.batch.integrate import TABLEAUS, dense
from models.batch.loop import LAWS, PEAK_COLUMNS, run_chunk
from models.batch.results import ChunkLog
from models.controllers import CONTROLLERS, build_controller_model
from models.disturbance import disturbance_bound_N_m
from models.plant import actuation_matrix
from models.run_summary import RunSummary
from models.trajectory import plan

PRESETS = ("trallfa", "puma560")
STOPS = {
    "trallfa": ((1.45, -0.35, 0.85), (0.9, 0.9, 0.8)),
    "puma560": ((0.70, -0.17, 0.45), (0.17, 0.60, 0.40)),
}
STEPPED = EngineSettings(fused=False)


def _task(name: str, dwell_s: float = 0.3):
    a, b = STOPS[name]
    return two_stop_task(a, b, dwell_a_s=dwell_s, dwell_b_s=dwell_s, cyclic=True)


def _runs(name: str, payloads=(0.0, 5.0, 10.0)):
    design = preset(name)
    task = _task(name)
    trajectory = plan(design, task, schedule="decoupled_waist")
    return design, task, trajectory, [Run(design, trajectory, p) for p in payloads]


#: The kernel's laws, sliding mode with its feed-forward (the default) and without.
VARIANTS = [(law, True) for law in LAWS] + [("sliding_mode", False)]


@pytest.fixture(scope="module", params=[(p, *v) for p in PRESETS for v in VARIANTS])
def paired(request):
    """(design, task, trajectory, compiled results, stepped results) of one preset and law."""
    name, law, feedforward = request.param
    design, task, trajectory, runs = _runs(name)
    settings = SimulationSettings(meter_energy=True)
    c = settings_for(law)
    if law == "sliding_mode":  # its own settings: with or without the feed-forward
        c = replace(c, sliding_feedforward=feedforward)
    if law == "sliding_mode":  # the evaluation's bound (with none, U1 holds no payload)
        plants = [(design, r.payload_kg) for r in runs]
        bound = disturbance_bound_N_m(design, c, plants, trajectory)
        c = replace(c, disturbance_bound_N_m=tuple(float(x) for x in bound))
    fused = simulate_batch(runs, controller=law, controller_settings=c, settings=settings)
    stepped = simulate_batch(
        runs, controller=law, controller_settings=c, settings=settings, engine=STEPPED
    )
    return design, task, trajectory, fused, stepped, law


def _close(a, b, *, rel=1e-9):
    """Elementwise within rel of the larger magnitude (an absolute floor of rel at 0)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(np.abs(b).max(initial=0.0), 1.0)
    np.testing.assert_allclose(a, b, rtol=0, atol=rel * scale)


def test_whole_runs_equal_the_stepped_engine(paired):
    """Logs, end states and the energy meter of every run equal the stepped loop's to 1e-9."""
    *_, fused, stepped, _ = paired
    for mine, theirs in zip(fused, stepped):
        assert not mine.failed and not theirs.failed
        np.testing.assert_array_equal(mine.t_s, theirs.t_s)
        for field in ("q_rad", "v_rad_per_s", "motor_torque_N_m", "tool_position_m"):
            _close(getattr(mine, field), getattr(theirs, field))
        _close(mine.reaction_force_N, theirs.reaction_force_N)
        for key in ("actuator_work_J", "friction_loss_J", "energy_end_J", "t_end_s"):
            _close(mine.extras[key], theirs.extras[key])
        assert theirs.extras["actuator_work_J"] != 0.0


def test_every_metric_equals_the_stepped_engine(paired):
    """The metric registry on both loops' runs: equal to 1e-9, the peak metrics included
    (both fold their peaks at every controller sample)."""
    design, task, trajectory, fused, stepped, law = paired
    settings = EvaluationSettings(controller=law)
    values = metrics_of_runs(design, task, settings, trajectory, fused, stepped)
    assert set(values[0]) == set(values[1]) and len(values[0]) > 40
    for name, theirs in values[1].items():
        mine = values[0][name]
        if theirs is None or isinstance(theirs, str):
            assert mine == theirs, name
        else:
            assert abs(mine - theirs) <= 1e-9 * max(abs(theirs), 1.0), name


def test_peaks_at_the_controller_rate_bound_the_logged_ones(paired):
    """The peaks of both loops equal to 1e-9, at least the 10 ms log's maxima (|u|,
    motoring power, |y'|), and above them somewhere: the log misses the 2 ms samples
    between its own."""
    design, *_, fused, stepped, _ = paired
    b = actuation_matrix(design.elbow_actuation)
    raised = 0
    for mine, theirs in zip(fused, stepped):
        peaks, reference = (
            mine.extras["controller_rate_peaks"],
            theirs.extras["controller_rate_peaks"],
        )
        for key, value in peaks.items():
            _close(value, reference[key])
        y = mine.v_rad_per_s @ b
        power = np.maximum(mine.motor_torque_N_m * y, 0.0)
        logged = {
            "motor_torque_N_m": np.abs(mine.motor_torque_N_m).max(0),
            "motor_power_W": power.max(0),
            "total_power_W": power.sum(1).max(),
            "drive_speed_rad_per_s": np.abs(y).max(0),
            "net_power_W": max((mine.motor_torque_N_m * y).sum(1).max(), 0.0),
        }
        for key, value in logged.items():
            assert np.all(np.asarray(peaks[key]) >= value - 1e-12), key
            raised += int(np.any(np.asarray(peaks[key]) > value * (1 + 1e-9)))
    assert raised


def _assert_peaks_are_the_logs(design, result):
    """The run's controller-rate peaks equal the maxima of its log (taken at the controller
    period), the net power with regeneration max(sum_i u_i y_i', 0) among them, and that
    net power at most the total without regeneration."""
    peaks = result.extras["controller_rate_peaks"]
    u, v = result.motor_torque_N_m, result.v_rad_per_s
    y = v @ actuation_matrix(design.elbow_actuation)
    power = np.maximum(u * y, 0.0)
    np.testing.assert_array_equal(peaks["motor_torque_N_m"], np.abs(u).max(0))
    np.testing.assert_allclose(peaks["motor_power_W"], power.max(0), rtol=1e-14)
    assert peaks["total_power_W"] == pytest.approx(power.sum(1).max(), rel=1e-14)
    np.testing.assert_allclose(peaks["drive_speed_rad_per_s"], np.abs(y).max(0), rtol=1e-14)
    assert peaks["net_power_W"] == pytest.approx(max((u * y).sum(1).max(), 0.0), rel=1e-14)
    assert 0.0 < peaks["net_power_W"] <= peaks["total_power_W"]


def test_peaks_equal_the_log_when_it_samples_every_controller_sample():
    """Logged at the controller period (2 ms), the log holds every sample the kernel's peaks
    fold: the peaks equal the log's maxima."""
    design, _, _, runs = _runs("puma560", payloads=(0.0, 4.0))
    settings = SimulationSettings(log_period_s=0.002)
    for result in simulate_batch(runs, controller="pd_gravity_table", settings=settings):
        _assert_peaks_are_the_logs(design, result)


def test_drakes_sampled_controller_folds_the_same_peaks():
    """Drake's SampledController (models/controllers.py) folds the same peaks, the net power
    among them: logged at the controller period they equal the log's maxima."""
    from models.simulation import simulate

    design, _, trajectory, _ = _runs("puma560", payloads=(4.0,))
    result = simulate(
        design=design,
        trajectory=trajectory,
        controller="pd_gravity_table",
        payload_kg=4.0,
        settings=SimulationSettings(log_period_s=0.002),
    )
    assert not result.failed, result.reason
    _assert_peaks_are_the_logs(design, result)


#: RunSummary's fields (models/run_summary.py).
SUMMARY_FIELDS = (
    "samples",
    "rms_torque_N_m",
    "positive_work_J",
    "tool_error_max_m",
    "tool_error_rms_m",
    "peak_supply_power_W",
    "torque_margin",
    "torque_within",
    "peak_reaction_force_N",
    "peak_reaction_moment_N_m",
    "peak_bending_moment_N_m",
)


def _same_summary(mine, theirs):
    for field in SUMMARY_FIELDS:
        _close(getattr(mine, field), getattr(theirs, field))


def test_the_running_summary_equals_the_logs(paired):
    """Folded at the log's samples, the compiled loop's running summary (RMS torque,
    positive work, tool error max and RMS, supply power, torque margin, the envelope
    test, the joints' reaction and bending peaks) equals RunSummary.of_log of its own log
    and of the stepped loop's to 1e-9."""
    design, *_, fused, stepped, _ = paired
    for mine, theirs in zip(fused, stepped):
        found = mine.extras["summary"]
        assert found.samples == len(mine.t_s) and "summary" not in theirs.extras
        _same_summary(found, RunSummary.of_log(design, mine))
        _same_summary(found, RunSummary.of_log(design, theirs))
    assert max(r.extras["summary"].positive_work_J.sum() for r in fused) > 1.0


@pytest.mark.parametrize("name", PRESETS)
def test_a_summary_at_every_controller_sample_is_the_log_at_the_controller_period(name):
    """Folded at every controller sample (summary "control") under the 10 ms log, the
    summary equals RunSummary.of_log of the same runs logged at the 2 ms controller
    period (the log changes no state), and differs from the 10 ms log's own."""
    design, _, _, runs = _runs(name, payloads=(0.0, 10.0))
    every = EngineSettings(summary="control")
    coarse = simulate_batch(runs, controller="pd_gravity_table", engine=every)
    fine = simulate_batch(
        runs, controller="pd_gravity_table", settings=SimulationSettings(log_period_s=0.002)
    )
    for mine, theirs in zip(coarse, fine):
        found = mine.extras["summary"]
        assert found.samples == len(theirs.t_s) > 4 * len(mine.t_s)
        _same_summary(found, RunSummary.of_log(design, theirs))
        logged = RunSummary.of_log(design, mine)
        assert found.tool_error_rms_m != pytest.approx(logged.tool_error_rms_m, rel=1e-9)


def test_without_reaction_series_the_metrics_read_the_summary_s_peaks():
    """EngineSettings(reaction_series=False), as evaluations run the engine: no reaction
    series, and every metric (the structure ones from the summary's peaks) as with them."""
    from optimisation.evaluation import Evaluation
    from optimisation.metrics import compute_metrics

    design, task, trajectory, runs = _runs("puma560", payloads=(0.0, 4.0))
    values = []
    for series in (True, False):
        engine = EngineSettings(reaction_series=series)
        results = simulate_batch(runs, controller="pd_gravity_table", engine=engine)
        assert (results[0].reaction_force_N.shape[0] == 0) != series
        ev = Evaluation(
            design=design,
            task=task,
            settings=EvaluationSettings(controller="pd_gravity_table"),
            trajectory=trajectory,
            runs=tuple(results),
        )
        values.append(compute_metrics(ev))
    assert values[0] == values[1] and values[0]["peak_reaction_force_waist_N"] > 0.0


def _chunk(runs, law: str, settings: SimulationSettings):
    """The engine's chunk, reference table and initial run set for ``runs``."""
    cs = ControllerSettings()
    grid = eng.Grid.of(cs, settings)
    models = {}
    for r in runs:
        models.setdefault(
            r.model_key(), build_controller_model(r.design, cs, q_nominal=r.trajectory.q_start)
        )
    chunk = eng._Chunk(
        runs=runs,
        models=[models[r.model_key()] for r in runs],
        controller=law,
        factory=CONTROLLERS[law],
        controller_settings=cs,
        settings=settings,
        engine=EngineSettings(),
        grid=grid,
    )
    trajectories, table = eng._reference_table(runs, grid)
    return chunk, table, eng._initial_set(chunk, trajectories)


def test_without_log_arrays_the_kernel_logs_nothing_and_ends_the_same():
    """The kernel with and without log arrays: the same end states, work and peaks, bit for
    bit (the logs are outputs only)."""
    _, _, _, runs = _runs("trallfa", payloads=(0.0, 10.0))
    settings = SimulationSettings(meter_energy=True)
    outs = []
    for logged in (True, False):
        chunk, table, active = _chunk(runs, "pd_gravity_table", settings)
        grid = chunk.grid
        log = ChunkLog.empty(len(runs), int(active.last_step.max()) // grid.log_every + 1)
        outs.append(
            run_chunk(
                active,
                law="pd_gravity_table",
                grid=grid,
                settings=settings,
                controller_settings=chunk.controller_settings,
                tableau=(*dense(TABLEAUS["rk3"]), 1),
                table=table,
                watched=eng._watched(runs, active.reference, table.shape[0], grid),
                log=log if logged else None,
            )
        )
        if logged:
            assert np.abs(log.q[:, -1]).max() > 0.1  # written to the end
    assert outs[0].keys() == outs[1].keys()
    for key in outs[0]:
        np.testing.assert_array_equal(outs[0][key], outs[1][key])
    assert outs[0]["peaks"].shape == (2, PEAK_COLUMNS) and outs[0]["peaks"].min() >= 0.0


def _without_envelopes(design):
    from dataclasses import replace

    from design.arm import JOINT_NAMES

    d = design.drives
    flat = {n: replace(getattr(d, n), no_load_speed_rad_per_s=None) for n in JOINT_NAMES}
    return replace(design, drives=replace(d, **flat))


@pytest.mark.parametrize(
    ("gains", "guards", "reason"),
    [
        (((1e9,) * 3, (0.0,) * 3, 50.0), {}, "exceeded"),
        (((-1e3,) * 3, (0.0,) * 3, 500.0), {"max_speed_factor": 1e9}, "tool strayed"),
    ],
)
def test_a_failing_run_stops_where_the_stepped_engine_stops_it(gains, guards, reason):
    """Diverging servos (stiff and undamped at 50 Hz; a negative stiffness): the same check,
    reason and log as the stepped loop, beside a run that finishes."""
    design = _without_envelopes(preset("trallfa"))
    trajectory = plan(design, _task("trallfa", dwell_s=1.0))
    kp, kd, rate = gains
    cs = ControllerSettings(kp_N_m_per_rad=kp, kd_N_m_s_per_rad=kd, rate_Hz=rate)
    ok = ControllerSettings(rate_Hz=rate)
    runs = [Run(design, trajectory, 0.0, controller_settings=cs), Run(design, trajectory, 2.0)]
    kw = dict(controller="pd_gravity_table", controller_settings=ok)
    kw["settings"] = SimulationSettings(**guards)
    fused = simulate_batch(runs, **kw)
    stepped = simulate_batch(runs, engine=STEPPED, **kw)
    assert fused[0].failed and reason in fused[0].reason, fused[0].reason
    assert not fused[1].failed
    for mine, theirs in zip(fused, stepped):
        assert mine.reason == theirs.reason
        assert mine.extras["t_end_s"] == theirs.extras["t_end_s"]
        np.testing.assert_array_equal(mine.t_s, theirs.t_s)
        np.testing.assert_array_equal(mine.q_rad, theirs.q_rad)


def test_a_non_finite_start_fails_at_the_first_check_as_in_the_stepped_engine():
    """A NaN initial pose: the watchdog at t = 0 stops the run with one log sample; the
    run beside it finishes."""
    _, _, trajectory, runs = _runs("puma560", payloads=(1.0,))
    runs.insert(0, Run(runs[0].design, trajectory, 1.0, q_initial=(0.1, np.nan, 0.2)))
    fused = simulate_batch(runs, controller="pd_gravity_table")
    stepped = simulate_batch(runs, controller="pd_gravity_table", engine=STEPPED)
    assert fused[0].failed and "non-finite at t = 0.000 s" in fused[0].reason
    assert len(fused[0].t_s) == 1 and not fused[1].failed
    for mine, theirs in zip(fused, stepped):
        assert mine.reason == theirs.reason
        np.testing.assert_array_equal(mine.t_s, theirs.t_s)
        _close(np.nan_to_num(mine.q_rad), np.nan_to_num(theirs.q_rad))


def test_a_step_profile_is_watched_in_its_dwells_only_as_the_stepped_engine_does():
    """A step-commanded run with a tool bound a tenth of the jump: finishes on both loops
    with the same logs; a servo too slow to arrive fails at the same check."""
    from models.kinematics import tool_position
    from models.trajectory import setpoint_joints

    design, task = preset("trallfa"), _task("trallfa", dwell_s=1.0)
    trajectory = plan(design, task, schedule="simultaneous", profile="step")
    q = setpoint_joints(design, task)
    jump_m = float(np.linalg.norm(tool_position(design, q[1]) - tool_position(design, q[0])))
    settings = SimulationSettings(max_tool_error_m=0.1 * jump_m)
    for w, fails in ((8.0, False), (0.5, True)):
        cs = ControllerSettings(bandwidth_rad_per_s=w)
        kw = dict(controller="pd_gravity_table", controller_settings=cs, settings=settings)
        mine = simulate_batch([Run(design, trajectory, 0.0)], **kw)[0]
        theirs = simulate_batch([Run(design, trajectory, 0.0)], engine=STEPPED, **kw)[0]
        assert mine.failed == theirs.failed == fails
        assert mine.reason == theirs.reason
        _close(mine.q_rad, theirs.q_rad)


def _weaker(design, factor: float):
    """``design`` with every drive's torque limit scaled by ``factor``."""
    from design.arm import JOINT_NAMES

    d = design.drives
    weak = {
        n: replace(getattr(d, n), torque_limit_N_m=getattr(d, n).torque_limit_N_m * factor)
        for n in JOINT_NAMES
    }
    return replace(design, drives=replace(d, **weak))


def _with_and_without_stop(design, payloads):
    """The runs of ``design`` on the trallfa task, without and with stop_at_saturation."""
    trajectory = plan(design, _task("trallfa"), schedule="decoupled_waist")
    runs = [Run(design, trajectory, p) for p in payloads]
    kw = dict(controller="pd_gravity_table", controller_settings=settings_for("pd_gravity_table"))
    stop = EngineSettings(stop_at_saturation=True)
    return simulate_batch(runs, **kw), simulate_batch(runs, engine=stop, **kw)


def test_a_saturating_run_stops_at_its_first_saturated_log_sample():
    """Drives at 0.4 of their torque: the shoulder saturates early with 10 kg; with the
    stop the run ends at that log sample, failed, where within_limits and first_violation
    give what they give of the whole run; its log is the whole run's up to there."""
    from models.drive_limits import first_violation, within_limits

    design = _weaker(preset("trallfa"), 0.4)
    (full,), (short,) = _with_and_without_stop(design, (10.0,))
    assert short.failed and "envelope" in short.reason, short.reason
    assert short.t_s[-1] < full.t_s[-1] and short.t_s[-1] < 0.5
    assert not within_limits(design, full) and not within_limits(design, short)
    assert first_violation(design, short) == first_violation(design, full)
    assert first_violation(design, short).time_s == short.t_s[-1]
    n = short.t_s.size
    np.testing.assert_array_equal(short.motor_torque_N_m, full.motor_torque_N_m[:n])
    np.testing.assert_array_equal(short.v_rad_per_s, full.v_rad_per_s[:n])


def test_a_run_within_its_limits_is_the_same_with_the_stop():
    """The preset's own drives: every run within its limits, bit for bit the same with the
    stop as without."""
    from models.drive_limits import within_limits

    design = preset("trallfa")
    fulls, stopped = _with_and_without_stop(design, (0.0, 10.0))
    for full, short in zip(fulls, stopped):
        assert within_limits(design, full) and not short.failed
        for key in ("t_s", "q_rad", "v_rad_per_s", "motor_torque_N_m"):
            np.testing.assert_array_equal(getattr(short, key), getattr(full, key))
        mine, theirs = short.extras["summary"], full.extras["summary"]
        assert _fields(mine).keys() == _fields(theirs).keys()
        for name, value in _fields(theirs).items():
            np.testing.assert_array_equal(_fields(mine)[name], value)


def _fields(summary) -> dict:
    """A RunSummary's fields, its log-sample part's (LogSummary) among them by name."""
    out = {k: x for k, x in vars(summary).items() if k != "log"}
    for k, x in vars(summary.log).items():
        if k == "first_violation":
            x = () if x is None else (x[0], *x[1], *x[2])
        out[f"log.{k}"] = x
    return out


#: The metrics the compiled loop folds at the log's samples (models/batch/log_summary.py)
#: instead of reading the log.
LOG_METRICS = (
    "settled_error_max_mm",
    "settling_spread_mm",
    "settled",
    "payload_deflection_max_mm",
    "total_error_max_mm",
    "velocity_coupling_ratio",
    "waist_velocity_torque_max_N_m",
    "waist_velocity_coupling_max",
    "reference_peak_total_power_W",
    "reference_peak_supply_power_W",
    "reference_energy_per_cycle_J",
    *(f"reference_peak_torque_{j}_N_m" for j in ("waist", "shoulder", "elbow")),
    "within_drive_limits",
)


def _unsummarised(results):
    """The runs without the compiled loop's summary: their metrics read their logs."""
    return [
        replace(r, extras={k: x for k, x in r.extras.items() if k != "summary"}) for r in results
    ]


def _assert_same_metrics(mine: dict, theirs: dict, names) -> None:
    for name in names:
        a, b = mine.get(name), theirs.get(name)
        if b is None:
            assert a is None, name
        else:
            assert abs(a - b) <= 1e-9 * max(abs(b), 1.0), (name, a, b)


def test_the_log_sample_summary_equals_the_logs(paired):
    """What the compiled loop folds at the log's samples (settling windows, drive limits
    and the first break, the coupling along the motion, inverse dynamics along the
    reference) gives every metric that otherwise reads the log, and within_limits and
    first_violation, as its own log and the stepped loop's give them, to 1e-9."""
    from models.drive_limits import first_violation, within_limits
    from optimisation.evaluation import Evaluation
    from optimisation.metrics.error import settling_stats_m

    design, task, trajectory, fused, stepped, law = paired
    settings = EvaluationSettings(controller=law)
    logged = _unsummarised(fused)
    values = metrics_of_runs(design, task, settings, trajectory, fused, logged, stepped)
    for other in values[1:]:
        _assert_same_metrics(values[0], other, LOG_METRICS)
    assert values[0]["velocity_coupling_ratio"] > 0.01
    assert values[0]["reference_energy_per_cycle_J"] > 1.0
    ev = Evaluation(design=design, task=task, settings=settings, trajectory=trajectory, runs=())
    for mine, theirs in zip(fused, logged):
        assert mine.extras["summary"].log.samples == len(theirs.t_s)
        for a, b in zip(settling_stats_m(ev, mine), settling_stats_m(ev, theirs)):
            assert a.shape == b.shape == (2,)
            _close(a, b)
        assert within_limits(design, mine) == within_limits(design, theirs)
        assert first_violation(design, mine) == first_violation(design, theirs)


def _tubes(design):
    """``design`` with tube sections on links 2 and 3 (link 3's tube ending short of the
    tool), their mass properties as given: the payload's deflection applies."""
    steel = Material(density_kg_per_m3=7850.0, youngs_modulus_Pa=2e11)
    section = TubeSection(outer_diameter_m=0.06, wall_thickness_m=0.004)
    short = 0.8 * design.gripper.tool_distance_m
    return replace(
        design,
        link2=replace(design.link2, section=section, material=steel),
        link3=replace(design.link3, length_m=short, section=section, material=steel),
    )


@pytest.mark.parametrize("name", PRESETS)
def test_a_study_s_runs_need_no_log(name):
    """EngineSettings(log=False), as a study's cases run: the results have no samples and
    every metric (the payload's deflection too, on tube links) is what the logged runs
    give, to 1e-9; the drive-limit verdicts and the first break included."""
    from models.drive_limits import first_violation, within_limits

    design, task, trajectory, runs = _runs(name, payloads=(0.0, 10.0))
    design = _tubes(design)
    runs = [Run(design, trajectory, r.payload_kg) for r in runs]
    settings = EvaluationSettings(controller="pd_gravity_table")
    free = simulate_batch(
        runs,
        controller="pd_gravity_table",
        engine=EngineSettings(log=False, reaction_series=False),
    )
    logged = simulate_batch(
        runs, controller="pd_gravity_table", engine=EngineSettings(summary=None)
    )
    assert all(r.t_s.size == 0 and r.q_rad.shape == (0, 3) for r in free)
    values = metrics_of_runs(design, task, settings, trajectory, free, logged)
    assert set(values[0]) == set(values[1]) and values[1]["payload_deflection_max_mm"] > 0.0
    _assert_same_metrics(values[0], values[1], values[1])
    assert values[1]["total_error_max_mm"] != values[1]["tool_error_max_mm"]
    for mine, theirs in zip(free, logged):
        assert within_limits(design, mine) == within_limits(design, theirs)
        assert first_violation(design, mine) == first_violation(design, theirs)


def test_the_first_break_of_a_weak_arm_is_the_logs():
    """Drives at 0.4 of their torque, run to the end without a log: the first sample that
    breaks a limit (time, drive, limit, overload) is the log's."""
    from models.drive_limits import first_violation, within_limits

    design = _weaker(preset("trallfa"), 0.4)
    _, _, trajectory, runs = _runs("trallfa", payloads=(10.0,))
    runs = [Run(design, trajectory, 10.0)]
    kw = dict(controller="pd_gravity_table", controller_settings=settings_for("pd_gravity_table"))
    (free,) = simulate_batch(runs, engine=EngineSettings(log=False), **kw)
    (logged,) = _unsummarised(simulate_batch(runs, **kw))
    found = first_violation(design, free)
    assert found is not None and found == first_violation(design, logged)
    assert found.time_s < 0.5 and found.overload > -1e-9
    assert not within_limits(design, free) and not within_limits(design, logged)
