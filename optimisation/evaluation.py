"""One design fully evaluated: the task planned and run for each payload case.

Fidelity ``closed_loop`` simulates the servo: on the Drake plant (``engine: drake``,
``simulate``) or on the batched engine (``engine: batch``, ``simulate_batch``, every
payload case of every design given in one call); ``perfect_tracking``
takes the perfect-tracking run (models/perfect_tracking.py), whose actuator and
structural metrics are those of exact tracking, and reports the positional error as the
servo's static settled error (``settled_error_static_mm``), which needs no
simulation.

``evaluate`` composes the models (plan, controller, closed-loop simulation)
and the metric registry; it never raises for a bad run: a simulation that
diverges or a set-point out of reach makes the evaluation ``failed`` with its
reason, and the metrics of the runs that did finish are still computed.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

from design.arm import ArmDesign
from design.settings import EvaluationSettings
from design.task import Task
from models.controllers import CONTROLLERS
from models.kinematics import Unreachable
from models.perfect_tracking import perfect_tracking_run
from models.simulation import SimulationResult, simulate
from models.trajectory import JointTrajectory, plan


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
    cache: dict = field(default_factory=dict)  # metric intermediates, shared between metrics

    @cached_property
    def controller_model(self):
        """The controller's model of the design (its belief, gains and gravity table)."""
        from models.controllers import build_controller_model

        return build_controller_model(
            self.design, self.settings.controller_settings, q_nominal=self.trajectory.q_start
        )

    @property
    def finished_runs(self) -> tuple[SimulationResult, ...]:
        return tuple(r for r in self.runs if not r.failed)


def evaluate(
    design: ArmDesign, task: Task, settings: EvaluationSettings | None = None
) -> Evaluation:
    """Plan ``task`` and simulate it for every payload case."""
    return evaluate_designs([design], task, settings)[0]


def evaluate_designs(
    designs: Sequence[ArmDesign], task: Task, settings: EvaluationSettings | None = None
) -> list[Evaluation]:
    """``evaluate`` for each design, in order.  On the batch engine at ``closed_loop``
    every design's payload cases run in one ``simulate_batch`` call (chunked by the
    engine); otherwise each design runs alone.  A design whose task is unreachable is a
    failed evaluation and the others go on."""
    settings = settings or EvaluationSettings()
    if settings.controller not in CONTROLLERS:
        raise KeyError(
            f"unknown controller {settings.controller!r}; known: {', '.join(CONTROLLERS)}"
        )
    planned = [_planned(design, task, settings) for design in designs]
    if uses_batch_engine(settings):
        runnable = [p for p in planned if isinstance(p, _Plan)]
        batched = iter(_batch_runs(runnable, settings))
        return [_evaluation(p, next(batched)) if isinstance(p, _Plan) else p for p in planned]
    return [
        _evaluation(p, _single_runs(p, settings)) if isinstance(p, _Plan) else p for p in planned
    ]


def uses_batch_engine(settings: EvaluationSettings) -> bool:
    """Whether ``settings`` run their closed loops on the batched engine."""
    return settings.fidelity == "closed_loop" and settings.engine == "batch"


@dataclass(frozen=True, eq=False)
class _Plan:
    """A design whose task is planned, with the planning's time (s)."""

    design: ArmDesign
    task: Task
    settings: EvaluationSettings
    trajectory: JointTrajectory
    plan_s: float


def _planned(design: ArmDesign, task: Task, settings: EvaluationSettings) -> _Plan | Evaluation:
    """The design's planned task, or a failed evaluation if a set-point is out of reach."""
    t0 = time.perf_counter()
    try:
        trajectory = plan(design, task, schedule=settings.schedule, profile=settings.profile)
    except Unreachable as exc:
        return Evaluation(
            design=design,
            task=task,
            settings=settings,
            trajectory=None,
            runs=(),
            failed=True,
            reason=f"task: {exc}",
        )
    return _Plan(design, task, settings, trajectory, time.perf_counter() - t0)


def _single_runs(p: _Plan, settings: EvaluationSettings) -> tuple[list[SimulationResult], float]:
    """One design's payload cases, one at a time (perfect tracking or the Drake diagram),
    and the time they took (s)."""
    t0 = time.perf_counter()
    runs = []
    for payload in settings.payloads_kg:
        if settings.fidelity == "perfect_tracking":
            runs.append(
                perfect_tracking_run(design=p.design, trajectory=p.trajectory, payload_kg=payload)
            )
            continue
        runs.append(
            simulate(
                design=p.design,
                trajectory=p.trajectory,
                controller=settings.controller,
                payload_kg=payload,
                controller_settings=settings.controller_settings,
                settings=settings.simulation,
            )
        )
    return runs, time.perf_counter() - t0


def _batch_runs(
    plans: list[_Plan], settings: EvaluationSettings
) -> list[tuple[list[SimulationResult], float]]:
    """Every plan's payload cases in one ``simulate_batch`` call; per plan its results and
    its share of the batch's time (s)."""
    from models.batch.engine import Run, simulate_batch

    if not plans:
        return []
    t0 = time.perf_counter()
    runs = [Run(p.design, p.trajectory, payload) for p in plans for payload in settings.payloads_kg]
    results = simulate_batch(
        runs,
        controller=settings.controller,
        controller_settings=settings.controller_settings,
        settings=settings.simulation,
    )
    share = (time.perf_counter() - t0) / len(plans)
    n = len(settings.payloads_kg)
    return [(results[i * n : (i + 1) * n], share) for i in range(len(plans))]


def _evaluation(p: _Plan, done: tuple[list[SimulationResult], float]) -> Evaluation:
    """The evaluation of a planned design from its runs and their time (s)."""
    runs, seconds = done
    closed = p.settings.fidelity == "closed_loop"
    stages = {"plan_s": p.plan_s, "simulate_s" if closed else "perfect_tracking_s": seconds}
    failures = [f"payload {r.payload_kg:g} kg: {r.reason}" for r in runs if r.failed]
    return Evaluation(
        design=p.design,
        task=p.task,
        settings=p.settings,
        trajectory=p.trajectory,
        runs=tuple(runs),
        failed=bool(failures),
        reason="; ".join(failures),
        stage_seconds=stages,
    )
