"""The ``max_bandwidth`` tuning: per design, the largest servo natural frequency w (rad/s)
that keeps every drive within its limits on the task for every payload (and plant error)
case.

Gains follow Kp = M_y,ii w^2, Kd = 2 z w M_y,ii (models/controllers.servo_gains), so a
faster servo is a stiffer one: its settled error under an unknown payload shrinks as
1/w^2, and its torque and speed demands grow.  The search brackets w in
[w_min, ceiling] (design/settings.bandwidth_ceiling_rad_per_s: min(2 pi rate / N,
resonance / 2)) and bisects on log w: the first step runs both ends (the ceiling feasible:
w = ceiling; w_min infeasible: no tuning), each later step one midpoint.  Every step runs
all designs' candidates x cases in one ``simulate_batch`` call, so a study pays
(2 + steps) closed-loop evaluations per design and ends with a bracket of ratio
(ceiling / w_min)^(1 / 2^steps); the feasible end is chosen.  Feasibility is
models/drive_limits.within_limits, the ``within_drive_limits`` metric's test, on every
run (a failed run is infeasible).  Runs are not stopped early: the watchdog's speed test
is on joint rates, the drive limit on actuated ones (a parallelogram elbow differs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from design.arm import ArmDesign
from design.settings import ControllerSettings, EvaluationSettings, bandwidth_ceiling_rad_per_s
from models.drive_limits import within_limits
from models.trajectory import JointTrajectory


@dataclass(frozen=True)
class TuningCase:
    """One design to tune: its nominal ``design`` (the controller's model), its
    ``trajectory``, its controller settings and its runs as (simulated design, payload kg)."""

    design: ArmDesign
    trajectory: JointTrajectory
    controller_settings: ControllerSettings
    runs: tuple[tuple[ArmDesign, float], ...]


@dataclass(frozen=True)
class Bandwidth:
    """The chosen w (rad/s; None: none feasible), the final bracket [lo, hi] (rad/s) and,
    when none is feasible, the reason."""

    natural_frequency_rad_per_s: float | None
    bracket_rad_per_s: tuple[float, float]
    reason: str = ""


def max_bandwidths(cases: Sequence[TuningCase], *, settings: EvaluationSettings) -> list[Bandwidth]:
    """The ``max_bandwidth`` tuning of each case, in order (the module docstring's search)."""
    if not cases:
        return []
    c = cases[0].controller_settings
    w_min, ceiling = c.min_natural_frequency_rad_per_s, bandwidth_ceiling_rad_per_s(c)
    ends = _feasible(cases, [ceiling] * len(cases) + [w_min] * len(cases), settings)
    top, bottom = ends[: len(cases)], ends[len(cases) :]
    lo = [w_min] * len(cases)
    hi = [ceiling] * len(cases)
    open_ = [i for i in range(len(cases)) if bottom[i] and not top[i]]
    for _ in range(c.bisection_steps):
        if not open_:
            break
        mids = [math.sqrt(lo[i] * hi[i]) for i in open_]
        ok = _feasible([cases[i] for i in open_], mids, settings)
        for i, w, good in zip(open_, mids, ok):
            if good:
                lo[i] = w
            else:
                hi[i] = w
    out = []
    for i in range(len(cases)):
        if top[i]:
            out.append(Bandwidth(ceiling, (ceiling, ceiling)))
        elif not bottom[i]:
            reason = (
                f"no bandwidth >= w_min = {w_min:g} rad/s keeps the drives within limits "
                f"(tuning max_bandwidth, ceiling {ceiling:.4g} rad/s)"
            )
            out.append(Bandwidth(None, (0.0, w_min), reason))
        else:
            out.append(Bandwidth(lo[i], (lo[i], hi[i])))
    return out


def with_frequency(settings: ControllerSettings, w: float) -> ControllerSettings:
    """``settings`` tuned at natural frequency ``w`` (rad/s)."""
    return replace(settings, natural_frequency_rad_per_s=float(w))


def _feasible(
    cases: Sequence[TuningCase], frequencies: Sequence[float], settings: EvaluationSettings
) -> list[bool]:
    """For each (case, w) pair (``cases`` repeated to the frequencies' length), whether
    every run of the case tuned at w stays within the drive limits: one simulate_batch call."""
    from models.batch.engine import Run, simulate_batch

    runs, owner = [], []
    for k, w in enumerate(frequencies):
        case = cases[k % len(cases)]
        tuned = with_frequency(case.controller_settings, w)
        for design, payload in case.runs:
            model = None if design is case.design else case.design
            runs.append(
                Run(design, case.trajectory, payload, model_design=model, controller_settings=tuned)
            )
            owner.append(k)
    results = simulate_batch(
        runs,
        controller=settings.controller,
        controller_settings=cases[0].controller_settings,
        settings=settings.simulation,
    )
    ok = [True] * len(frequencies)
    for k, run, result in zip(owner, runs, results):
        ok[k] = ok[k] and within_limits(run.design, result)
    return ok
