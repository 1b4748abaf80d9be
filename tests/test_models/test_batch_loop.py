"""The compiled closed loop (models/batch/loop.py, the batch engine's only loop) against
the Drake diagram (models/simulation.py), and against its own logs.

Whole runs on both presets (studies/designs/*.yaml) with no payload and the heaviest,
every law (sliding mode with its feed-forward and without): the logged trajectories, end
states, energy meter, the peaks both fold at every controller sample and every metric
agree with Drake at the tolerances tests/test_models/test_batch_engine.py measured
(``_pointwise``: 1e-5 of the peak, 2.5e-4 with Coulomb friction); those peaks at least the
logged ones, and equal to them when the log samples every controller sample; the
running summaries equal what their own logs give to 1e-9.  Failing runs stop at Drake's
check with Drake's reason, the run beside them unchanged; without log arrays the kernel
gives the same end states and peaks; a wall-clock budget stops a run as a failed one.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import metrics_of_runs, preset, two_stop_task
from test_models.test_batch_engine import _pointwise

from design.arm import Material, TubeSection
from design.settings import ControllerSettings, EvaluationSettings, SimulationSettings, settings_for
from models.batch import engine as eng
from models.batch.engine import EngineSettings, Run, simulate_batch
from models.batch.integrate import TABLEAUS, dense
from models.batch.loop import LAWS, PEAK_COLUMNS, run_chunk
from models.batch.results import ChunkLog
from models.controllers import build_controller_model
from models.disturbance import disturbance_bound_N_m
from models.drives import has_coulomb_friction
from models.plant import actuation_matrix
from models.run_summary import RunSummary
from models.simulation import simulate
from models.trajectory import plan

PRESETS = ("trallfa", "puma560")
STOPS = {
    "trallfa": ((1.45, -0.35, 0.85), (0.9, 0.9, 0.8)),
    "puma560": ((0.70, -0.17, 0.45), (0.17, 0.60, 0.40)),
}
#: The payload cases: none and the heaviest (an intermediate payload runs the same code).
PAYLOADS = (0.0, 10.0)


def _task(name: str, dwell_s: float = 0.3):
    a, b = STOPS[name]
    return two_stop_task(a, b, dwell_a_s=dwell_s, dwell_b_s=dwell_s, cyclic=True)


def _runs(name: str, payloads=PAYLOADS):
    design = preset(name)
    task = _task(name)
    trajectory = plan(design, task, schedule="decoupled_waist")
    return design, task, trajectory, [Run(design, trajectory, p) for p in payloads]


#: The kernel's laws, sliding mode with its feed-forward (the default) and without.
VARIANTS = [(law, True) for law in LAWS] + [("sliding_mode", False)]
CELLS = [(p, *v) for p in PRESETS for v in VARIANTS]
#: Each cell's Drake pairing is 1 closed loop: `make test-fast` pairs the default law on
#: trallfa only, the others are left to `make test` (marked slow).
PAIRED_CELLS = [
    pytest.param(c, marks=() if c == ("trallfa", "pd_gravity_table", True) else pytest.mark.slow)
    for c in CELLS
]
#: The payload each law pairs with Drake on each preset (its batch runs both): none for the
#: default law and for sliding mode with its feed-forward, the heaviest where the law meets
#: an unmodelled payload (computed torque, MRAC, sliding mode without the feed-forward).
#: The payload is a number the same code runs with (no branch on it), and each pairing is a
#: Drake closed loop.
PAIRED_PAYLOAD_KG = {
    ("pd_gravity_table", True): 0.0,
    ("computed_torque", True): 10.0,
    ("sliding_mode", True): 0.0,
    ("mrac", True): 10.0,
    ("sliding_mode", False): 10.0,
}
_COMPILED: dict = {}


def _compiled(cell):
    """(design, task, trajectory, compiled results, law, controller settings, simulation
    settings) of one preset and law, computed once per module."""
    if cell not in _COMPILED:
        name, law, feedforward = cell
        design, task, trajectory, runs = _runs(name)
        settings = SimulationSettings(meter_energy=True)
        c = settings_for(law)
        if law == "sliding_mode":  # its own settings: with or without the feed-forward
            c = replace(c, sliding_feedforward=feedforward)
        if law == "sliding_mode":  # the evaluation's bound (with none, U1 holds no payload)
            plants = [(design, r.payload_kg) for r in runs]
            bound = disturbance_bound_N_m(design, c, plants, trajectory)
            c = replace(c, disturbance_bound_N_m=tuple(float(x) for x in bound))
        ours = simulate_batch(runs, controller=law, controller_settings=c, settings=settings)
        _COMPILED[cell] = design, task, trajectory, ours, law, c, settings
    return _COMPILED[cell]


@pytest.fixture(scope="module", params=CELLS)
def compiled(request):
    """(design, task, trajectory, compiled results, law) of one preset and law."""
    return _compiled(request.param)[:5]


@pytest.fixture(scope="module", params=PAIRED_CELLS)
def paired(request):
    """(design, task, trajectory, compiled results, Drake's results, law) of one preset
    and law: the same runs by ``simulate``."""
    design, task, trajectory, ours, law, c, settings = _compiled(request.param)
    ours = [r for r in ours if r.payload_kg == PAIRED_PAYLOAD_KG[request.param[1:]]]
    drake = [
        simulate(
            design=design,
            trajectory=trajectory,
            controller=law,
            payload_kg=r.payload_kg,
            controller_settings=c,
            settings=settings,
        )
        for r in ours
    ]
    return design, task, trajectory, ours, drake, law


def _close(a, b, *, rel: float = 1e-9):
    """Elementwise within rel of the larger magnitude (an absolute floor of rel at 0)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(np.abs(b).max(initial=0.0), 1.0)
    np.testing.assert_allclose(a, b, rtol=0, atol=rel * scale)


def test_whole_runs_agree_with_drake(paired):
    """Logs (angles, rates, held torques, tool points, reactions) within ``_pointwise`` of
    their peaks (measured: 1.2e-8 on trallfa, 6.6e-5 on the PUMA 560 with its Coulomb
    friction), the same log times and end time, and the energy meter and end energy
    within 1e-6 of the work, as Drake's EnergyMeter and plant give them (measured 1.5e-7)."""
    design, *_, ours, drake, _ = paired
    tolerance = _pointwise(design)
    for mine, theirs in zip(ours, drake):
        assert not mine.failed and not theirs.failed, (mine.reason, theirs.reason)
        np.testing.assert_allclose(mine.t_s, theirs.t_s, rtol=0, atol=1e-12)
        for field in ("q_rad", "v_rad_per_s", "motor_torque_N_m", "tool_position_m"):
            _close(getattr(mine, field), getattr(theirs, field), rel=tolerance)
        _close(mine.reaction_force_N, theirs.reaction_force_N, rel=tolerance)
        assert mine.extras["t_end_s"] == theirs.extras["t_end_s"]
        scale = abs(theirs.extras["actuator_work_J"]) + theirs.extras["friction_loss_J"]
        for key in ("actuator_work_J", "friction_loss_J", "energy_end_J"):
            assert abs(mine.extras[key] - theirs.extras[key]) < 1e-6 * scale, key
        assert theirs.extras["actuator_work_J"] != 0.0


def test_every_metric_agrees_with_drake(paired):
    """The metric registry on both engines' runs, the peak metrics included (both fold
    their peaks at every controller sample): within 1e-6 relative (test_batch_engine's
    registry test), 2.5e-4 with Coulomb friction (``_pointwise``'s); measured 5e-8 on
    trallfa, 1.1e-5 on the PUMA 560."""
    design, task, trajectory, ours, drake, law = paired
    tolerance = 2.5e-4 if has_coulomb_friction(design) else 1e-6
    settings = EvaluationSettings(controller=law)
    values = metrics_of_runs(design, task, settings, trajectory, ours, drake)
    assert set(values[0]) == set(values[1]) and len(values[0]) > 40
    for name, theirs in values[1].items():
        mine = values[0][name]
        if theirs is None or isinstance(theirs, str):
            assert mine == theirs, name
        else:
            assert abs(mine - theirs) <= tolerance * max(abs(theirs), 1.0), (name, mine, theirs)


def test_peaks_at_the_controller_rate_agree_with_drake(paired):
    """The kernel's peaks within ``_pointwise`` of those Drake's SampledController folds
    (measured: 1.6e-8 on trallfa, 3.9e-5 on the PUMA 560)."""
    design, *_, ours, drake, _ = paired
    for mine, theirs in zip(ours, drake):
        reference = theirs.extras["controller_rate_peaks"]
        for key, value in mine.extras["controller_rate_peaks"].items():
            np.testing.assert_allclose(value, reference[key], rtol=_pointwise(design), atol=0)


def test_peaks_at_the_controller_rate_bound_the_logged_ones(compiled):
    """The kernel's peaks at least the 10 ms log's maxima (|u|, motoring power, |y'|), and
    above them somewhere: the log misses the 2 ms samples between its own."""
    design, *_, ours, _ = compiled
    b = actuation_matrix(design.elbow_actuation)
    raised = 0
    for mine in ours:
        peaks = mine.extras["controller_rate_peaks"]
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


def test_the_running_summary_equals_the_logs(compiled):
    """Folded at the log's samples, the compiled loop's running summary (RMS torque,
    positive work, tool error max and RMS, supply power, torque margin, the envelope
    test, the joints' reaction and bending peaks) equals RunSummary.of_log of its own log
    to 1e-9."""
    design, *_, ours, _ = compiled
    for mine in ours:
        found = mine.extras["summary"]
        assert found.samples == len(mine.t_s)
        _same_summary(found, RunSummary.of_log(design, mine))
    assert max(r.extras["summary"].positive_work_J.sum() for r in ours) > 1.0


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
def test_a_failing_run_stops_where_drake_stops_it(gains, guards, reason):
    """Diverging servos (stiff and undamped at 50 Hz; a negative stiffness): Drake's check,
    reason and log times, beside a run that finishes as it finishes alone."""
    design = _without_envelopes(preset("trallfa"))
    trajectory = plan(design, _task("trallfa", dwell_s=1.0))
    kp, kd, rate = gains
    cs = ControllerSettings(kp_N_m_per_rad=kp, kd_N_m_s_per_rad=kd, rate_Hz=rate)
    ok = ControllerSettings(rate_Hz=rate)
    runs = [Run(design, trajectory, 0.0, controller_settings=cs), Run(design, trajectory, 2.0)]
    kw = dict(controller="pd_gravity_table", controller_settings=ok)
    kw["settings"] = SimulationSettings(**guards)
    ours = simulate_batch(runs, **kw)
    drake = simulate(
        design=design,
        trajectory=trajectory,
        controller="pd_gravity_table",
        payload_kg=0.0,
        controller_settings=cs,
        settings=kw["settings"],
    )
    assert ours[0].failed and reason in ours[0].reason, ours[0].reason
    assert ours[0].reason == drake.reason
    assert ours[0].extras["t_end_s"] == drake.extras["t_end_s"] < trajectory.duration_s
    np.testing.assert_allclose(ours[0].t_s, drake.t_s, rtol=0, atol=1e-12)
    _assert_same_runs(ours[1:], simulate_batch(runs[1:], **kw))


def _assert_same_runs(mine, theirs) -> None:
    """Two lists of results bit for bit the same: reasons, logs and end states."""
    for a, b in zip(mine, theirs, strict=True):
        assert a.failed == b.failed and a.reason == b.reason
        for field in ("t_s", "q_rad", "v_rad_per_s", "motor_torque_N_m"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
        for key in ("t_end_s", "energy_end_J"):
            assert a.extras[key] == b.extras[key]
        peaks = b.extras["controller_rate_peaks"]
        for key, value in a.extras["controller_rate_peaks"].items():
            np.testing.assert_array_equal(value, peaks[key])
        if "summary" in b.extras:
            theirs = _fields(b.extras["summary"])
            for name, value in _fields(a.extras["summary"]).items():
                np.testing.assert_array_equal(value, theirs[name])


def test_a_non_finite_start_fails_at_the_first_check():
    """A NaN initial pose (which Drake's plant refuses outright): the watchdog at t = 0
    stops the run with its one log sample, the pose it was given; the run beside it
    finishes as it finishes alone."""
    _, _, trajectory, runs = _runs("puma560", payloads=(1.0,))
    q0 = (0.1, np.nan, 0.2)
    runs.insert(0, Run(runs[0].design, trajectory, 1.0, q_initial=q0))
    ours = simulate_batch(runs, controller="pd_gravity_table")
    assert ours[0].failed and ours[0].reason == "state became non-finite at t = 0.000 s"
    assert ours[0].t_s.tolist() == [0.0] and ours[0].extras["t_end_s"] == 0.0
    np.testing.assert_array_equal(ours[0].q_rad, [q0])
    assert not ours[1].failed
    _assert_same_runs(ours[1:], simulate_batch(runs[1:], controller="pd_gravity_table"))


def test_the_kernel_s_clock_is_the_monotonic_clock():
    """What the kernel reads for the wall-clock budget (loop._monotonic_s, libc's
    clock_gettime) advances as time.perf_counter does over a 50 ms sleep, to 5 ms."""
    import time

    from numba import njit

    from models.batch.loop import _monotonic_s

    clock = njit(lambda: _monotonic_s())
    clock()
    a, t0 = clock(), time.perf_counter()
    time.sleep(0.05)
    b, t1 = clock(), time.perf_counter()
    assert b - a >= 0.05 and abs((b - a) - (t1 - t0)) < 0.005


def test_a_run_past_its_wall_clock_budget_is_a_failed_row_with_its_reason():
    """max_wall_time_s spent before the first check (1 ns): every payload case fails there
    with the reason the Drake diagram's StepGuard gives, and the evaluation (a study's
    row) fails with it; its log is the one sample at t = 0."""
    from optimisation.evaluation import evaluate

    design, task = preset("trallfa"), _task("trallfa")
    late = SimulationSettings(max_wall_time_s=1e-9)
    ev = evaluate(design, task, EvaluationSettings(engine="batch", simulation=late))
    reason = "wall-clock budget of 1e-09 s exhausted at t = 0.000 s"
    assert ev.failed and len(ev.runs) == 3
    for run in ev.runs:
        assert run.failed and run.reason == reason and run.t_s.tolist() == [0.0]
    assert ev.reason == "; ".join(f"payload {p:g} kg: {reason}" for p in (0.0, 5.0, 10.0))


def test_a_generous_wall_clock_budget_changes_nothing():
    """A budget no run reaches (1e6 s) reads the clock and changes no number: every run
    bit for bit as without a budget."""
    _, _, _, runs = _runs("puma560")
    kw = dict(controller="mrac", settings=SimulationSettings(meter_energy=True))
    free = simulate_batch(runs, **kw)
    kw["settings"] = SimulationSettings(meter_energy=True, max_wall_time_s=1e6)
    _assert_same_runs(simulate_batch(runs, **kw), free)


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


def test_the_log_sample_summary_equals_the_logs(compiled):
    """What the compiled loop folds at the log's samples (settling windows, drive limits
    and the first break, the coupling along the motion, inverse dynamics along the
    reference) gives every metric that otherwise reads the log, and within_limits and
    first_violation, as its own log gives them, to 1e-9."""
    from models.drive_limits import first_violation, within_limits
    from optimisation.evaluation import Evaluation
    from optimisation.metrics.error import settling_stats_m

    design, task, trajectory, ours, law = compiled
    settings = EvaluationSettings(controller=law)
    logged = _unsummarised(ours)
    values = metrics_of_runs(design, task, settings, trajectory, ours, logged)
    _assert_same_metrics(values[0], values[1], LOG_METRICS)
    assert values[0]["velocity_coupling_ratio"] > 0.01
    assert values[0]["reference_energy_per_cycle_J"] > 1.0
    ev = Evaluation(design=design, task=task, settings=settings, trajectory=trajectory, runs=())
    for mine, theirs in zip(ours, logged):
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
