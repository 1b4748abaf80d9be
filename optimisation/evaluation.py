"""One design fully evaluated: the task planned and run for each payload case.

Fidelity ``closed_loop`` simulates the servo: on the Drake plant (``engine: drake``,
``simulate``) or on the batched engine (``engine: batch``, ``simulate_batch``, every
payload case of every design given in one call); ``perfect_tracking``
takes the perfect-tracking run (models/perfect_tracking.py), whose actuator and
structural metrics are those of exact tracking, and reports the positional error as the
servo's static settled error (``settled_error_static_mm``), which needs no
simulation.

Runs: one per payload case and, for each of ``settings.plant_errors``, one per payload
case of the simulated arm with that error (its controller's model left nominal), in that
order (``run_cases``); a run's error case is ``run.extras["plant_error"]`` ("" nominal),
and the metrics' worst case over runs covers them.  The controller settings of each design
(``Evaluation.settings``) are the study's with, for ``sliding_mode``, the disturbance bound
its switching gain rejects (payload range and plant errors) and, for ``tuning:
max_bandwidth``, the bandwidth optimisation/tuning.py chose.

``evaluate`` composes the models (plan, controller, closed-loop simulation)
and the metric registry; it never raises for a bad run: a simulation that
diverges or a set-point out of reach makes the evaluation ``failed`` with its
reason, and the metrics of the runs that did finish are still computed.  A design for which
``max_bandwidth`` finds no feasible servo is not failed but infeasible: its runs are perfect
tracking's (the metrics that need no servo are computed) and ``infeasibility`` grades it.
So is a design whose drives cannot hold a move of its path still at pace ``drive_limited``
(``_pace_infeasible``): it has no plan and no runs, and its grade is its worst holding
demand over the budget, minus 1.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from design.arm import JOINT_NAMES, ArmDesign
from design.settings import EvaluationSettings, SlidingModeSettings
from design.task import Task
from models.controllers import CONTROLLERS
from models.kinematics import Unreachable
from models.pacing import PaceInfeasible
from models.perfect_tracking import perfect_tracking_runs
from models.simulation import SimulationResult, simulate
from models.trajectory import JointTrajectory, cycle_holding_demand, paced_paths, planned_cycle
from optimisation.tuning import (
    EDGE_VIOLATION,
    Bandwidth,
    Infeasibility,
    TuningCase,
    chosen_runs,
    infeasibility,
    max_bandwidths,
    with_frequency,
)


@dataclass(frozen=True)
class PayloadCase:
    """A run's case without a run: its payload (kg) and plant error's name
    (``extras["plant_error"]``) as a SimulationResult carries them, for the metrics that need
    no motion (the workspace's inertia) of a design the pace could not plan."""

    payload_kg: float
    extras: dict


@dataclass(frozen=True, eq=False)
class Evaluation:
    """The runs of one design (one per payload) and what the metrics need."""

    design: ArmDesign
    task: Task
    settings: EvaluationSettings
    trajectory: JointTrajectory | None
    runs: tuple[SimulationResult, ...]
    failed: bool = False
    reason: str = ""
    stage_seconds: dict = field(default_factory=dict)
    # tuning max_bandwidth: the search's outcome, and for a design without a feasible servo
    # (runs: perfect tracking's) its graded violation
    bandwidth: Bandwidth | None = None
    infeasibility: Infeasibility | None = None
    cache: dict = field(default_factory=dict)  # metric intermediates, shared between metrics

    @cached_property
    def controller_model(self):
        """The controller's model of the design (its belief, gains and gravity table)."""
        from models.controllers import build_controller_model

        return build_controller_model(
            self.design, self.settings.controller_settings, q_nominal=self.trajectory.q_start
        )

    def cached(self, key: tuple, compute):
        """``cache[key]``, computed by ``compute()`` the first time it is asked for."""
        if key not in self.cache:
            self.cache[key] = compute()
        return self.cache[key]

    def run_key(self, run: SimulationResult) -> tuple[float, str]:
        """What tells a run from the others of the evaluation: (payload kg, plant error)."""
        return float(run.payload_kg), run.extras.get("plant_error", "")

    def run_design(self, run: SimulationResult) -> ArmDesign:
        """The arm ``run`` simulated: the design, or its plant error's (``run_cases``)."""
        return self.error_design(run.extras.get("plant_error", ""))

    def error_design(self, name: str) -> ArmDesign:
        """The arm of plant error ``name`` ("": the design itself), built once."""
        from design.space import with_plant_error

        if not name:
            return self.design
        key = ("plant_design", name)
        if key not in self.cache:
            error = next(e for e in self.settings.plant_errors if e.name == name)
            self.cache[key] = with_plant_error(self.design, error)
        return self.cache[key]

    @property
    def arms(self) -> tuple[tuple[str, ArmDesign], ...]:
        """(error name, arm) of every arm the evaluation simulates: ("", the design), then
        each plant error's, in ``settings.plant_errors`` order (planned or not)."""
        names = ("", *(e.name for e in self.settings.plant_errors))
        return tuple((name, self.error_design(name)) for name in names)

    @cached_property
    def finished_runs(self) -> tuple[SimulationResult, ...]:
        """The runs that did not fail (taken once: every run metric asks)."""
        return tuple(r for r in self.runs if not r.failed)

    @property
    def planless_cases(self) -> tuple[PayloadCase, ...]:
        """For an infeasible design without a plan (``_pace_infeasible``), its run cases
        (``run_cases``) without runs; otherwise none.  Cached: the same objects each call,
        so what is cached by case identity (``batch_cached``'s coupling grids) is found
        again by every metric."""
        if self.runs or self.infeasibility is None:
            return ()
        return self.cached(
            ("planless_cases",),
            lambda: tuple(
                PayloadCase(m, {"plant_error": e})
                for _, m, e in run_cases(self.design, self.settings)
            ),
        )


def evaluate(
    design: ArmDesign, task: Task, settings: EvaluationSettings | None = None
) -> Evaluation:
    """Plan ``task`` and simulate it for every payload case."""
    return evaluate_designs([design], task, settings)[0]


def evaluate_designs(
    designs: Sequence[ArmDesign],
    task: Task,
    settings: EvaluationSettings | None = None,
    *,
    logs: bool = True,
) -> list[Evaluation]:
    """``evaluate`` for each design, in order.  On the batch engine at ``closed_loop``
    every design's payload cases run in one ``simulate_batch`` call (chunked by the
    engine); otherwise each design runs alone.  A design whose task is unreachable is a
    failed evaluation and the others go on.  ``logs=False``: the batch engine's runs keep
    no time series, only the compiled loop's summary, which is all the metrics read (a
    study's cases), and perfect tracking's no reaction series (their peaks are in its
    summary); other engines log anyway."""
    settings = settings or EvaluationSettings()
    if settings.controller not in CONTROLLERS:
        raise KeyError(
            f"unknown controller {settings.controller!r}; known: {', '.join(CONTROLLERS)}"
        )
    planned = _tuned([_planned(design, task, settings) for design in designs], settings)
    if uses_batch_engine(settings):
        runnable = [p for p in planned if isinstance(p, _Plan)]
        batched = iter(_batch_runs(runnable, settings, logs=logs))
        return [_evaluation(p, next(batched)) if isinstance(p, _Plan) else p for p in planned]
    if settings.fidelity == "perfect_tracking":
        runnable = [p for p in planned if isinstance(p, _Plan)]
        tracked = iter(_perfect_tracking_runs(runnable, logs=logs))
        return [_evaluation(p, next(tracked)) if isinstance(p, _Plan) else p for p in planned]
    return [
        _evaluation(p, _single_runs(p, settings)) if isinstance(p, _Plan) else p for p in planned
    ]


def uses_batch_engine(settings: EvaluationSettings) -> bool:
    """Whether ``settings`` run their closed loops on the batched engine."""
    return settings.fidelity == "closed_loop" and settings.engine == "batch"


def batches_designs(settings: EvaluationSettings) -> bool:
    """Whether many designs evaluated together share batch-engine calls: closed loops on the
    batch engine, or the max_bandwidth search (which runs on it at any fidelity)."""
    return uses_batch_engine(settings) or settings.controller_settings.tuning == "max_bandwidth"


def evaluates_together(settings: EvaluationSettings) -> bool:
    """Whether a study's cases are best evaluated many at a time: when they share
    batch-engine calls (``batches_designs``) or, at ``perfect_tracking``, the batched
    metrics' stacked arrays (optimisation/metrics/registry.compute_metrics_batch)."""
    return batches_designs(settings) or settings.fidelity == "perfect_tracking"


@dataclass(frozen=True, eq=False)
class _Plan:
    """A design whose task is planned, with the planning's time (s)."""

    design: ArmDesign
    task: Task
    settings: EvaluationSettings
    trajectory: JointTrajectory
    plan_s: float
    cases: tuple[tuple[ArmDesign, float, str], ...] = ()  # (simulated arm, payload, error)
    tune_s: float = 0.0
    bandwidth: Bandwidth | None = None


def run_cases(design: ArmDesign, settings: EvaluationSettings):
    """The runs of ``design``: (simulated design, payload kg, error name), the payload
    cases on the nominal arm ("") and then each plant error's payload cases."""
    from design.space import with_plant_error

    out = [(design, p, "") for p in settings.payloads_kg]
    for error in settings.plant_errors:
        plant = with_plant_error(design, error)
        out += [(plant, p, error.name) for p in settings.payloads_kg]
    return tuple(out)


def _bound_rule(c: SlidingModeSettings) -> bool:
    """Sliding mode's switching gain from the disturbance bound the evaluation computes
    (no fractions, no bound given)."""
    return c.switching_torque_fraction is None and c.disturbance_bound_N_m is None


def _tuned(planned: list, settings: EvaluationSettings) -> list:
    """Each plan with its runs and its own controller settings: sliding mode's disturbance
    bound, and the max_bandwidth bandwidth (a plan with none feasible becomes a
    failed evaluation with the reason)."""
    from models.disturbance import disturbance_bound_N_m

    c = settings.controller_settings
    out = []
    for p in planned:
        if not isinstance(p, _Plan):
            out.append(p)
            continue
        cases = run_cases(p.design, settings)
        if isinstance(c, SlidingModeSettings) and _bound_rule(c):  # a given bound is kept
            plants = [(d, m) for d, m, _ in cases]
            bound = disturbance_bound_N_m(p.design, c, plants, p.trajectory)
            c_design = replace(c, disturbance_bound_N_m=tuple(float(x) for x in bound))
        else:
            c_design = c
        own = replace(settings, controller_settings=c_design)
        out.append(replace(p, settings=own, cases=cases))
    if c.tuning != "max_bandwidth":
        return out
    return _max_bandwidth(out, settings)


def _max_bandwidth(planned: list, settings: EvaluationSettings) -> list:
    """The plans tuned at their largest feasible bandwidth (optimisation/tuning.py)."""
    plans = [p for p in planned if isinstance(p, _Plan)]
    t0 = time.perf_counter()
    chosen = max_bandwidths(
        [
            TuningCase(
                p.design,
                p.trajectory,
                p.settings.controller_settings,
                tuple((d, m) for d, m, _ in p.cases),
            )
            for p in plans
        ],
        settings=settings,
    )
    share = (time.perf_counter() - t0) / max(len(plans), 1)
    tuned = {}
    for p, bw in zip(plans, chosen):
        if bw.bandwidth_rad_per_s is None:
            tuned[id(p)] = _infeasible(p, bw)
            continue
        cs = with_frequency(p.settings.controller_settings, bw.bandwidth_rad_per_s)
        own = replace(p.settings, controller_settings=cs)
        tuned[id(p)] = replace(p, settings=own, tune_s=share, bandwidth=bw)
    return [tuned.get(id(p), p) for p in planned]


def _infeasible(p: _Plan, bw: Bandwidth) -> Evaluation:
    """A planned design without a feasible servo: a constraint violation, not a failure.
    Its runs are perfect tracking's (so the metrics that need no servo, the reference's
    torques and power, coupling, masses, are still computed, and the closed loop's are
    None), with the violation graded (optimisation/tuning.infeasibility)."""
    t0 = time.perf_counter()
    tracked = perfect_tracking_runs([(plant, p.trajectory, m) for plant, m, _ in p.cases])
    runs = [_tagged(run, e) for run, (_, _, e) in zip(tracked, p.cases)]
    graded = infeasibility(bw, [(plant, r) for (plant, _, _), r in zip(p.cases, runs)])
    stages = {"plan_s": p.plan_s, "perfect_tracking_s": time.perf_counter() - t0}
    return Evaluation(
        design=p.design,
        task=p.task,
        settings=replace(p.settings, fidelity="perfect_tracking"),
        trajectory=p.trajectory,
        runs=tuple(runs),
        reason=graded.reason,
        stage_seconds=stages,
        bandwidth=bw,
        infeasibility=graded,
    )


def _planned(design: ArmDesign, task: Task, settings: EvaluationSettings) -> _Plan | Evaluation:
    """The design's planned task; a failed evaluation if a set-point is out of reach, or
    an infeasible one (``_pace_infeasible``) if (pace drive_limited) a move cannot be held
    within the drives' budget."""
    t0 = time.perf_counter()
    try:
        trajectory = planned_cycle(design, task, settings)
    except (Unreachable, PaceInfeasible) as exc:
        failed = Evaluation(
            design=design,
            task=task,
            settings=settings,
            trajectory=None,
            runs=(),
            failed=True,
            reason=f"task: {exc}",
        )
        if isinstance(exc, PaceInfeasible):
            return _pace_infeasible(failed)
        return failed
    return _Plan(design, task, settings, trajectory, time.perf_counter() - t0)


def _pace_infeasible(failed: Evaluation) -> Evaluation:
    """A design whose drives cannot hold its path still within the pace's budget: a graded
    constraint violation, not a failure (it has no plan, so no runs; the metrics that need
    none, masses, balance, coupling, are still computed).

    The grade is the worst holding demand over every move of the cycle
    (models/pacing.HoldingDemand: |static torque| + the friction's reserve over the joint's
    budget (1 - margin) U, at the heaviest payload), minus 1.  It is the pace's own test:
    the pace refuses a path with a pose the drives cannot hold still within the budget (the
    arm must be able to stop anywhere on its path), and above it a timing always exists
    (slow enough, the torque tends to the static torque).  So the grade is positive exactly
    when the pace is infeasible, it is the worst over the whole cycle (not the first move
    refused), and it falls continuously to 0 as the design nears that edge.  A Toppra
    failure with every pose within the budget is numerical, not the design's: failed."""
    d = cycle_holding_demand(failed.design, failed.task, failed.settings)
    if d.ratio < 1.0:
        return failed
    label = paced_paths(failed.design, failed.task, failed.settings.schedule)[d.move][0]
    v = max(d.ratio - 1.0, EDGE_VIOLATION)
    drive = JOINT_NAMES[d.joint]
    reason = (
        f"infeasible: pace drive_limited: holding the {drive} still on the move {label} "
        f"at {np.round(d.q_rad, 3).tolist()} rad needs {d.demand_N_m:.1f} N m (static torque "
        f"and the friction's reserve), over its budget {d.budget_N_m:.1f} N m "
        f"((1 - {failed.settings.pace_torque_margin:g}) of its limit); binding: the {drive} "
        f"drive's pace_torque at {d.payload_kg:g} kg (violation {v:.4g})"
    )
    graded = Infeasibility(v, "pace_torque", drive, d.payload_kg, None, reason)
    return replace(failed, failed=False, reason=reason, infeasibility=graded)


def _perfect_tracking_runs(
    plans: list[_Plan], *, logs: bool
) -> list[tuple[list[SimulationResult], float]]:
    """Every plan's payload cases at perfect tracking from one ``perfect_tracking_runs``
    call (without ``logs`` no reaction series: the structure metrics read their peaks of
    the RunSummary); per plan its results and its share of the call's time (s)."""
    if not plans:
        return []
    t0 = time.perf_counter()
    results = iter(
        perfect_tracking_runs(
            [(plant, p.trajectory, payload) for p in plans for plant, payload, _ in p.cases],
            reaction_series=logs,
            extras=[{"plant_error": error} for p in plans for _, _, error in p.cases],
        )
    )
    share = (time.perf_counter() - t0) / len(plans)
    return [([next(results) for _ in p.cases], share) for p in plans]


def _single_runs(p: _Plan, settings: EvaluationSettings) -> tuple[list[SimulationResult], float]:
    """One design's closed-loop runs on the Drake diagram, one at a time, and the time they
    took (s)."""
    settings = p.settings
    t0 = time.perf_counter()
    runs = []
    for plant, payload, error in p.cases:
        run = simulate(
            design=plant,
            trajectory=p.trajectory,
            controller=settings.controller,
            payload_kg=payload,
            controller_settings=settings.controller_settings,
            settings=settings.simulation,
            model_design=p.design,
        )
        runs.append(_tagged(run, error))
    return runs, time.perf_counter() - t0


def _tagged(run: SimulationResult, error: str) -> SimulationResult:
    """The run with its plant error case's name in ``extras["plant_error"]``."""
    return replace(run, extras={**run.extras, "plant_error": error})


def _batch_runs(
    plans: list[_Plan], settings: EvaluationSettings, *, logs: bool
) -> list[tuple[list[SimulationResult], float]]:
    """Every plan's payload cases in one ``simulate_batch`` call (with time series when
    ``logs``); per plan its results and its share of the batch's time (s).  Without
    ``logs``, a plan the max_bandwidth search tuned takes the search's own runs at the
    chosen w (optimisation/tuning.chosen_runs: the same runs, so not run twice)."""
    kept = {} if logs else {id(p): chosen_runs(p.bandwidth) for p in plans}
    fresh = iter(_simulated([p for p in plans if not kept.get(id(p))], settings, logs=logs))
    out = []
    for p in plans:
        if kept.get(id(p)):
            runs = [_tagged(r, c[2]) for (_, r), c in zip(kept[id(p)], p.cases)]
            out.append((runs, 0.0))
        else:
            out.append(next(fresh))
    return out


def _simulated(
    todo: list[_Plan], settings: EvaluationSettings, *, logs: bool
) -> list[tuple[list[SimulationResult], float]]:
    """``todo``'s payload cases (``_batch_runs``) in one ``simulate_batch`` call."""
    from models.batch.engine import EngineSettings, Run, simulate_batch

    if not todo:
        return []
    # The structure metrics read the reactions' peaks from the compiled loop's summary
    # (models/run_summary.py), and without ``logs`` every metric reads it: no reaction
    # series is built.
    engine = EngineSettings(reaction_series=False, log=logs)
    t0 = time.perf_counter()
    runs = [
        Run(
            plant,
            p.trajectory,
            payload,
            model_design=None if plant is p.design else p.design,
            controller_settings=p.settings.controller_settings,
        )
        for p in todo
        for plant, payload, _ in p.cases
    ]
    results = simulate_batch(
        runs,
        controller=settings.controller,
        controller_settings=settings.controller_settings,
        settings=settings.simulation,
        engine=engine,
    )
    share = (time.perf_counter() - t0) / len(todo)
    out, start = [], 0
    for p in todo:
        done = results[start : start + len(p.cases)]
        out.append(([_tagged(r, c[2]) for r, c in zip(done, p.cases)], share))
        start += len(p.cases)
    return out


def _evaluation(p: _Plan, done: tuple[list[SimulationResult], float]) -> Evaluation:
    """The evaluation of a planned design from its runs and their time (s)."""
    runs, seconds = done
    closed = p.settings.fidelity == "closed_loop"
    stages = {"plan_s": p.plan_s, "simulate_s" if closed else "perfect_tracking_s": seconds}
    if p.tune_s:
        stages["tune_s"] = p.tune_s
    failures = [
        f"payload {r.payload_kg:g} kg{_error_label(r)}: {r.reason}" for r in runs if r.failed
    ]
    return Evaluation(
        design=p.design,
        task=p.task,
        settings=p.settings,
        trajectory=p.trajectory,
        runs=tuple(runs),
        failed=bool(failures),
        reason="; ".join(failures),
        stage_seconds=stages,
        bandwidth=p.bandwidth,
    )


def _error_label(run: SimulationResult) -> str:
    """`` (plant error NAME)`` for a plant error's run, else empty."""
    name = run.extras.get("plant_error", "")
    return f" (plant error {name})" if name else ""
