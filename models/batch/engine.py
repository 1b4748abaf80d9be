"""The batched closed-loop engine: many runs (designs x payload cases) in one kernel call.

The loop of models/simulation.py's Drake diagram, as arrays over runs:

* plant: the closed form with the drives (models/batch/arm.py, equal to Drake to 1e-9),
  vdot = M^-1 (tau - C v - G - D v - tau_c tanh(v / v_s)) with tau = B u clamped at the
  joints' effort limits as Drake clamps its actuation input (a parallelogram shoulder
  joint at u2 + u3 limits; the controller has already saturated u at the drive limits,
  so this never binds);
* controller: each law of models/controllers.py as the kernel compiles it (its arithmetic
  in models/batch/scalar.py, the source the Drake diagram's laws run too), sampled every
  1/rate_Hz as ``sample_law`` samples it (saturation at the drives' torque-speed envelope
  at the sampled speed, forward-Euler memory) and held;
* integration: a fixed-step scheme (models/batch/integrate.py's tableaus, default rk3)
  over each grid step, where the held torque is constant;
* events in Drake's order: at t = 0 the initialization update, the publishes (log sample
  0, watchdog), then the periodic update at t = 0 (the law runs twice at t = 0, as in
  Drake); at each later event time the publishes see the state and the torque held over
  the period just ended, then the update runs.  The last step is cut at the trajectory's
  end, where Drake's AdvanceTo stops;
* watchdog: models/simulation.py's tests and reasons at its period (watchdog.py), and
  its wall-clock budget (``max_wall_time_s``: each run's own time in the kernel plus its
  share of the chunk's setup, read every loop.CLOCK_WATCHES watchdog samples); a failed
  run stops there, its log ending at the failing check, and the others go on.

The loop is models/batch/loop.py's compiled kernel, one call per chunk, peaks at every
controller sample; this module builds its inputs and the results.

Runs are simulated in chunks of ``EngineSettings.chunk_runs``: memory is the logs (72 B
per run and log sample: 80 kB per run for the 10.8 s machining cycle; none with
``EngineSettings.log`` False, as a study's cases run) and the reference
table (72 B per distinct trajectory and grid step: 0.4 MB for that cycle at 500 Hz).
Results (models/batch/results.py) are the ``SimulationResult`` ``simulate`` returns.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from design.arm import ArmDesign
from design.settings import ControllerSettings, SimulationSettings, law_settings
from models.batch.arm import ArmDynamics
from models.batch.control import BatchedControllerModel
from models.batch.grid import Grid
from models.batch.log_summary import deflection_inputs
from models.batch.results import ChunkLog, Outcome, assemble_results
from models.batch.watchdog import reason as failure_reason
from models.controllers import CONTROLLERS, ControllerModel, build_controller_model, retuned
from models.drives import TorqueEnvelope

# The plant's own effort limits (one truth with the Drake plant's actuators).
from models.plant import _joint_effort_limits, actuation_matrix
from models.simulation import SimulationResult
from models.timing import dynamics_time
from models.trajectory import JointTrajectory, sample_table


@dataclass(frozen=True, eq=False)
class Run:
    """One closed-loop run: ``design`` carrying ``payload_kg`` (kg) along ``trajectory``,
    from rest at ``q_initial`` (rad; default the trajectory's start).  The controller's
    model is of ``model_design`` (default ``design``: a plant error leaves it nominal),
    tuned by ``controller_settings`` (default the call's: per-run tunings, for the
    bandwidth search)."""

    design: ArmDesign
    trajectory: JointTrajectory
    payload_kg: float
    q_initial: tuple[float, float, float] | None = None
    model_design: ArmDesign | None = None
    controller_settings: ControllerSettings | None = None

    def model_key(self) -> tuple[int, int, int]:
        """The objects its controller model is built from: runs sharing them share it."""
        return (
            id(self.model_design or self.design),
            id(self.trajectory),
            id(self.controller_settings),
        )


@dataclass(frozen=True, kw_only=True)
class EngineSettings:
    """How the engine integrates and how many runs it holds in memory at once."""

    scheme: str = "rk3"  # of models/batch/integrate.py's TABLEAUS: rk3 matches Drake's accuracy
    substeps: int = 1  # scheme steps per grid step (the controller period at 500 Hz)
    chunk_runs: int = 600  # runs per kernel call: the memory of their logs and arrays
    # The compiled loop's running summary (models/run_summary.py) in each result's
    # extras["summary"]: folded at the log's samples ("log", what the log gives to 1e-9),
    # at every controller sample too ("control"), or none (None).
    summary: str | None = "log"
    # The results' reaction series (reaction_force_N, reaction_moment_N_m); False leaves
    # them empty, (0, 3, 3), where the summary holds their peaks (the compiled loop with a
    # summary), which is all a study's metrics read of them.
    reaction_series: bool = True
    # The compiled loop stops a run at its first log sample where a drive fails
    # models/drive_limits.within_limits' torque test (a failed run, which that test fails
    # anyway): the bandwidth search's probes only.
    stop_at_saturation: bool = False
    # The time series: False writes none (with a summary, whose log-sample part holds all
    # a study's metrics read of them: models/run_summary.py), and each result's series
    # then have no samples.
    log: bool = True


@dataclass(eq=False)
class Reuse:
    """What repeated ``simulate_batch`` calls on the same design, trajectory and payload
    objects share, the bandwidth search's rounds (only the gains change): each
    trajectory's reference samples, each run's closed form, envelope and bodies, and each
    controller model's belief (its gravity table, nominal inertia and closed form;
    controllers.retuned gives a round's gains).  Keyed by the objects' identities: it
    holds the objects, so no other object takes an identity while it lives."""

    entries: dict = field(default_factory=dict)

    def get(self, kind: str, objects: tuple, extra, build: Callable[[], object]):
        """The value of ``kind`` for ``objects`` and the hashable ``extra``, built once."""
        key = (kind, tuple(id(o) for o in objects), extra)
        if key not in self.entries:
            self.entries[key] = (objects, build())
        return self.entries[key][1]


def simulate_batch(
    runs: Sequence[Run],
    *,
    controller: str,
    controller_settings: ControllerSettings | None = None,
    settings: SimulationSettings | None = None,
    engine: EngineSettings | None = None,
    reuse: Reuse | None = None,
) -> list[SimulationResult]:
    """Every run under ``controller`` as ``simulate`` runs it; one result per run, in order.

    A controller the kernel does not compile (models/batch/loop.py's ``LAWS``) raises
    KeyError and a continuous controller (rate_Hz None) ValueError; a diverging run is a
    failed result with its reason.  Controller models are built once per (design,
    trajectory) object pair: pass a design's payload cases with the same two objects.
    ``reuse`` carries what another call on the same objects built.
    """
    from models.batch.loop import LAWS

    if controller not in LAWS:
        raise KeyError(f"the batch engine runs {sorted(LAWS)}, not {controller!r}")
    controller_settings = law_settings(controller, controller_settings)
    settings = settings or SimulationSettings()
    engine = engine or EngineSettings()
    grid = Grid.of(controller_settings, settings)
    t0 = time.perf_counter()
    models: dict[tuple[int, int, int], ControllerModel] = {}
    for r in runs:
        key = r.model_key()
        if key not in models:
            own = law_settings(controller, r.controller_settings or controller_settings)
            models[key] = _controller_model(r, own, reuse)
    models_s = (time.perf_counter() - t0) / max(len(runs), 1)
    results: list[SimulationResult] = []
    for start in range(0, len(runs), engine.chunk_runs):
        chunk = list(runs[start : start + engine.chunk_runs])
        context = _Chunk(
            runs=chunk,
            models=[models[r.model_key()] for r in chunk],
            controller=controller,
            controller_settings=controller_settings,
            settings=settings,
            engine=engine,
            grid=grid,
            reuse=reuse,
        )
        results += _simulate_chunk(context, models_s)
    return results


def _controller_model(run: Run, settings: ControllerSettings, reuse: Reuse | None):
    """The run's controller model under ``settings``; with ``reuse``, its belief built
    once for every bandwidth (the settings' other fields its key)."""
    design = run.model_design or run.design

    def build(s: ControllerSettings) -> ControllerModel:
        return build_controller_model(design, s, q_nominal=run.trajectory.q_start)

    try:
        rest = replace(settings, bandwidth_rad_per_s=1.0)
        hash(rest)
    except TypeError:  # settings with an unhashable field: no key
        rest = None
    if reuse is None or rest is None:
        return build(settings)
    belief = reuse.get("belief", (design, run.trajectory), rest, lambda: build(rest))
    return retuned(belief, settings)


@dataclass(frozen=True, eq=False)
class _Chunk:
    """What stays fixed while a chunk runs."""

    runs: list[Run]
    models: list[ControllerModel]
    controller: str
    controller_settings: ControllerSettings
    settings: SimulationSettings
    engine: EngineSettings
    grid: Grid
    reuse: Reuse | None = None


@dataclass(frozen=True, eq=False)
class _RunArrays:
    """A chunk's runs as the kernel reads them, at rest before any event (``run_chunk``
    copies what it advances)."""

    index: np.ndarray  # the chunk's runs, in order
    q: np.ndarray  # rad
    v: np.ndarray  # rad/s
    memory: np.ndarray  # the law's initial memory (mrac's gains)
    B: np.ndarray  # (n, 3, 3): joint torque = B u
    joint_limit: np.ndarray  # the plant's effort limits, N m
    speed_limit: np.ndarray  # rad/s
    lengths: np.ndarray  # (n, 3): l1, l2, l3 (m), for the watchdog's tool distance
    reference: np.ndarray  # each run's trajectory in the chunk's reference table
    last_step: np.ndarray  # each run's last grid step at or before its end
    duration_s: np.ndarray
    plant: ArmDynamics
    envelope: TorqueEnvelope  # the drives' torque-speed envelopes, the saturation
    model: BatchedControllerModel


def _simulate_chunk(chunk: _Chunk, models_s: float) -> list[SimulationResult]:
    """One chunk: set up, run the kernel to its last run's end, assemble the results."""
    wall0 = time.perf_counter()
    grid, n = chunk.grid, len(chunk.runs)
    trajectories, table = _reference_table(chunk.runs, grid, chunk.reuse)
    active = _initial_set(chunk, trajectories)
    last = int(active.last_step.max())
    unlogged = chunk.engine.summary and not chunk.engine.log
    samples = 0 if unlogged else last // grid.log_every + 1
    log = ChunkLog.empty(n, samples, active.memory.shape[1])
    windows = _settling_windows(chunk.runs, trajectories, active.last_step, grid)
    outcome = Outcome.empty(
        active.last_step // grid.log_every + 1, active.duration_s, windows.shape[1]
    )
    energy0 = active.plant.mechanical_energy(active.q, active.v)
    t_setup = time.perf_counter()
    budget = chunk.settings.max_wall_time_s
    # A run's wall time: its own in the kernel and its share of the chunk's setup.
    budget_s = math.inf if budget is None else budget - (t_setup - wall0) / n
    with dynamics_time(), np.errstate(all="ignore"):  # a diverging run may overflow
        _run(active, table, chunk, None if unlogged else log, outcome, windows, budget_s)
    t_advanced = time.perf_counter()
    if not chunk.settings.meter_energy:
        outcome.work[:] = np.nan
    series = not unlogged and (chunk.engine.reaction_series or not chunk.engine.summary)
    results = assemble_results(
        chunk, table, trajectories, log, outcome, energy0, active, reactions=series
    )
    stages = {
        "controller_model_s": models_s,
        "setup_s": (t_setup - wall0) / n,
        "advance_s": (t_advanced - t_setup) / n,
        "postprocess_s": (time.perf_counter() - t_advanced) / n,
    }
    return [_with_stages(r, stages, n, chunk.engine) for r in results]


def _run(active: _RunArrays, table, chunk: _Chunk, log, outcome, windows, budget_s) -> None:
    """The loop in models/batch/loop.py's kernel: fills ``log`` (None: no log) and
    ``outcome``, with the summary's settling ``windows`` (``_settling_windows``) and each
    run's wall-clock ``budget_s`` in the kernel (s, inf: none)."""
    from models.batch.integrate import TABLEAUS, dense
    from models.batch.loop import run_chunk
    from models.batch.watchdog import TESTS

    grid = chunk.grid
    a, b = dense(TABLEAUS[chunk.engine.scheme])
    out = run_chunk(
        active,
        law=chunk.controller,
        grid=grid,
        settings=chunk.settings,
        controller_settings=chunk.controller_settings,
        tableau=(a, b, chunk.engine.substeps),
        table=table,
        watched=_watched(chunk.runs, active.reference, table.shape[0], grid),
        log=log,
        summary=chunk.engine.summary,
        bodies=_bodies(chunk.runs, chunk.reuse) if chunk.engine.summary else None,
        stop_at_saturation=chunk.engine.stop_at_saturation,
        windows=windows,
        deflection=deflection_inputs(chunk.runs) if chunk.engine.summary else None,
        budget_s=budget_s,
    )
    if "summary" in out:
        outcome.summary[:] = out["summary"]
        outcome.settling[:] = out["settling"]
    outcome.x_end[:] = np.concatenate([out["q"], out["v"]], axis=1)
    outcome.work[:] = out["work"]
    outcome.peaks[:] = out["peaks"]
    for r in np.flatnonzero(out["status"]):
        k = int(out["fail_step"][r])
        outcome.reasons[r] = failure_reason(
            TESTS[int(out["status"][r])],
            v=out["v"][r],
            error_m=float(out["fail_error_m"][r]),
            t_s=k * grid.step_s,
            settings=chunk.settings,
        )
        outcome.t_end_s[r] = k * grid.step_s
        outcome.n_log[r] = k // grid.log_every + 1


def _settling_windows(runs: list[Run], trajectories, last_step, grid: Grid) -> np.ndarray:
    """(trajectories, stops, 2) int: each trajectory's settling windows as [start, end) in
    its log samples (models/settling.window_bounds), padded with empty ones to the most
    stops of a trajectory."""
    from models.settling import window_bounds

    planned: dict[int, np.ndarray] = {}
    for run, j, last in zip(runs, trajectories, last_step):
        if int(j) not in planned:
            t = np.arange(int(last) // grid.log_every + 1) * grid.log_period_s
            planned[int(j)] = window_bounds(t, run.trajectory.stops)
    out = np.zeros((max(planned) + 1, max(len(w) for w in planned.values()), 2), np.int64)
    for j, w in planned.items():
        out[j, : len(w)] = w
    return out


def _bodies(runs: list[Run], reuse: Reuse | None = None) -> np.ndarray:
    """Each run's bodies carrying its payload, packed (models/batch/reaction_kernel.py)."""
    from models.batch.reaction_kernel import pack

    if reuse is None:
        return pack([(r.design, r.payload_kg) for r in runs])

    def row(r: Run) -> np.ndarray:
        return reuse.get(
            "bodies",
            (r.design,),
            r.payload_kg,
            lambda: pack([(r.design, r.payload_kg)])[0],
        )

    return np.array([row(r) for r in runs])


def _reused(reuse: Reuse | None, kind: str, objects: tuple, extra, build: Callable[[], object]):
    """``build()``, or with ``reuse`` the value another call built (``Reuse.get``)."""
    return build() if reuse is None else reuse.get(kind, objects, extra, build)


def _watched(runs: list[Run], trajectories: np.ndarray, rows: int, grid: Grid) -> np.ndarray:
    """(rows, trajectories) bool: whether the watchdog's tool test applies to each
    trajectory of the reference table at each grid time (``tool_watched``)."""
    out = np.ones((rows, int(trajectories.max()) + 1), bool)
    times = np.arange(rows) * grid.step_s
    planned: set[int] = set()  # once per distinct trajectory, not per run
    for run, j in zip(runs, trajectories):
        if run.trajectory.profile == "step" and j not in planned:
            planned.add(j)
            out[:, j] = run.trajectory.tool_watched(times)
    return out


def _with_stages(result: SimulationResult, stages: dict, n: int, engine: EngineSettings):
    """The result with its share of the chunk's time (s) in ``wall_time_s`` and extras."""
    extras = {
        **result.extras,
        "stages_s": stages,
        "engine": {"runs_in_chunk": n, "scheme": engine.scheme, "substeps": engine.substeps},
    }
    return replace(result, wall_time_s=sum(stages.values()), extras=extras)


def _reference_table(
    runs: list[Run], grid: Grid, reuse: Reuse | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Each run's trajectory index and the table (steps, trajectories, 9) of (q_ref,
    v_ref, a_ref) at k * step_s, as ReferenceSource samples it, past the last run's end
    by a controller period (the watchdog's nearest sample may round up); with ``reuse``,
    each trajectory's samples taken once for a grid and length."""
    index: dict[int, int] = {}
    unique: list[JointTrajectory] = []
    for r in runs:
        if id(r.trajectory) not in index:
            index[id(r.trajectory)] = len(unique)
            unique.append(r.trajectory)
    last = max(grid.last_step(t.duration_s) for t in unique)
    times = np.arange(last + grid.control_every + 1) * grid.step_s
    # Laid out as the compiled loop reads it, each trajectory's rows contiguous, and
    # indexed (steps, trajectories, 9) as the results read it: no transposed copy.
    if reuse is None:
        table = sample_table(unique, times)
    else:
        table = np.empty((len(unique), times.size, 9))
        for i, t in enumerate(unique):
            extra = (grid.step_s, times.size)
            table[i] = reuse.get("reference", (t,), extra, lambda t=t: sample_table([t], times)[0])
    return np.array([index[id(r.trajectory)] for r in runs]), table.transpose(1, 0, 2)


def _initial_set(chunk: _Chunk, trajectories: np.ndarray) -> _RunArrays:
    """Every run of the chunk at rest at its initial pose, before any event."""
    runs, n = chunk.runs, len(chunk.runs)
    designs = [r.design for r in runs]
    model = BatchedControllerModel.stack(chunk.models)
    # The law over the stacked models gives each run's initial memory.
    memory0 = CONTROLLERS[chunk.controller](model, chunk.controller_settings).memory0
    q0 = [r.trajectory.q_start if r.q_initial is None else r.q_initial for r in runs]
    drives = [d.drives.as_tuple() for d in designs]
    return _RunArrays(
        index=np.arange(n),
        q=np.array(q0, float),
        v=np.zeros((n, 3)),
        memory=np.array(memory0, float),
        B=np.stack([actuation_matrix(d.elbow_actuation) for d in designs]),
        joint_limit=np.array([_joint_effort_limits(d) for d in designs], float),
        speed_limit=np.array([[x.speed_limit_rad_per_s for x in ds] for ds in drives]),
        lengths=np.array(
            [
                (d.waist.shoulder_offset_m, d.link2.length_m, d.gripper.tool_distance_m)
                for d in designs
            ]
        ),
        reference=trajectories,
        last_step=np.array([chunk.grid.last_step(r.trajectory.duration_s) for r in runs]),
        duration_s=np.array([r.trajectory.duration_s for r in runs]),
        plant=ArmDynamics.stack([_plant(r, chunk.reuse) for r in runs]),
        envelope=TorqueEnvelope.stack([_envelope(d, chunk.reuse) for d in designs]),
        model=model,
    )


def _envelope(design: ArmDesign, reuse: Reuse | None) -> TorqueEnvelope:
    """The design's drives' torque-speed envelopes."""
    return _reused(reuse, "envelope", (design,), None, lambda: TorqueEnvelope.of(design))


def _plant(run: Run, reuse: Reuse | None) -> ArmDynamics:
    """The closed form of the run's design carrying its payload."""
    return _reused(
        reuse,
        "plant",
        (run.design,),
        run.payload_kg,
        lambda: ArmDynamics.of(run.design, payload_kg=run.payload_kg),
    )
