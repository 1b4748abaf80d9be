"""One design fully evaluated: the task planned and run for each payload case.

Fidelity ``closed_loop`` simulates the servo on the Drake plant; ``perfect_tracking``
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
    settings = settings or EvaluationSettings()
    if settings.controller not in CONTROLLERS:
        raise KeyError(
            f"unknown controller {settings.controller!r}; known: {', '.join(CONTROLLERS)}"
        )
    stages: dict[str, float] = {}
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
    stages["plan_s"] = time.perf_counter() - t0
    runs = []
    t0 = time.perf_counter()
    for payload in settings.payloads_kg:
        if settings.fidelity == "perfect_tracking":
            runs.append(
                perfect_tracking_run(design=design, trajectory=trajectory, payload_kg=payload)
            )
            continue
        runs.append(
            simulate(
                design=design,
                trajectory=trajectory,
                controller=settings.controller,
                payload_kg=payload,
                controller_settings=settings.controller_settings,
                settings=settings.simulation,
            )
        )
    stages["simulate_s" if settings.fidelity == "closed_loop" else "perfect_tracking_s"] = (
        time.perf_counter() - t0
    )
    failures = [f"payload {r.payload_kg:g} kg: {r.reason}" for r in runs if r.failed]
    return Evaluation(
        design=design,
        task=task,
        settings=settings,
        trajectory=trajectory,
        runs=tuple(runs),
        failed=bool(failures),
        reason="; ".join(failures),
        stage_seconds=stages,
    )
