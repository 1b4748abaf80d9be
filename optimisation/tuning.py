"""The ``max_bandwidth`` tuning: per design, the largest servo natural frequency w (rad/s)
that keeps every drive within its limits on the task for every payload (and plant error)
case.

Gains follow Kp = M_y,ii w^2, Kd = 2 z w M_y,ii (models/controllers.servo_gains), so a
faster servo is a stiffer one: its settled error under an unknown payload shrinks as
1/w^2, and its torque and speed demands grow.  The search brackets w in
[w_min, ceiling] (design/settings.bandwidth_ceiling_rad_per_s: min(2 pi rate / N,
resonance / 2)) and bisects on log w: the first step tests both ends (the ceiling feasible:
w = ceiling; w_min infeasible: no tuning), each later step one midpoint.  Every step runs
all designs' candidates x cases in one ``simulate_batch`` call, so a study pays at most
(2 + steps) closed-loop evaluations per design and ends with a bracket of ratio
(ceiling / w_min)^(1 / 2^steps); the feasible end is chosen.  A design infeasible at
both ends can still have a feasible band inside (a slow servo lags into a limit, a stiff
one overshoots into one): SCAN_POINTS log-spaced interior frequencies are tried for it, and
the bisection then refines the band's upper edge.  So the search takes feasibility to change
at most twice over [w_min, ceiling], and a band narrower than the scan's spacing can be
missed.  Feasibility is
models/drive_limits.within_limits, the ``within_drive_limits`` metric's test, on every
run (a failed run is infeasible).

The first step runs the ceiling alone, and w_min only for the designs infeasible there: on
the current laws (which saturate at the torque limits, so only the speed test can fail) a
faster servo overshoots its planned speed less, and most designs are decided by the
ceiling.  Early stop: when every run's elbow is ``relative`` (actuated rates = joint rates)
and the watchdog checks a subset of the log's samples, the search runs the watchdog at
max_speed_factor = 1 + 1e-9, the very speed test of ``within_limits`` on those samples, so
a run that breaks a speed limit stops there (and is infeasible either way); otherwise the
runs go to the end.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from design.arm import ArmDesign
from design.settings import (
    ControllerSettings,
    EvaluationSettings,
    SimulationSettings,
    bandwidth_ceiling_rad_per_s,
)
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
    top = _feasible(cases, [ceiling] * len(cases), settings)
    below = [i for i in range(len(cases)) if not top[i]]
    bottom = [True] * len(cases)
    for i, ok in zip(below, _feasible([cases[i] for i in below], [w_min] * len(below), settings)):
        bottom[i] = ok
    lo = [w_min] * len(cases)
    hi = [ceiling] * len(cases)
    _scan_inside(
        cases, [i for i in below if not bottom[i]], (w_min, ceiling), settings, bottom, lo, hi
    )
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
                f"(tuning max_bandwidth, ceiling {ceiling:.4g} rad/s; both ends and "
                f"{SCAN_POINTS} interior points tried)"
            )
            out.append(Bandwidth(None, (0.0, w_min), reason))
        else:
            out.append(Bandwidth(lo[i], (lo[i], hi[i])))
    return out


#: Interior frequencies tried, log-spaced, for a design infeasible at both ends: a slow
#: servo can lag into a speed or torque limit and a stiff one overshoot into one, leaving a
#: feasible band inside (trallfa's 1x link with 0-10 kg: infeasible at 2 and at 50 rad/s,
#: feasible near 8-20 rad/s; docs/findings/heavy_third_link).
SCAN_POINTS = 4


def _scan_inside(cases, both_fail, span, settings, bottom, lo, hi) -> None:
    """For the designs infeasible at both ends of ``span`` (indices ``both_fail``), try
    SCAN_POINTS log-spaced interior frequencies in one batch; where some are feasible, the
    bracket becomes [highest feasible, next point above] (``lo``/``hi``, and ``bottom``
    set), for the bisection to refine.  A feasible band narrower than the spacing,
    (ceiling / w_min)^(1 / (SCAN_POINTS + 1)), can still be missed."""
    if not both_fail:
        return
    w_min, ceiling = span
    ratio = (ceiling / w_min) ** (1.0 / (SCAN_POINTS + 1))
    points = [w_min * ratio**k for k in range(1, SCAN_POINTS + 1)]
    pairs = [(i, w) for w in points for i in both_fail]
    ok = _feasible([cases[i] for i, _ in pairs], [w for _, w in pairs], settings)
    for (i, w), good in zip(pairs, ok):
        if good and (not bottom[i] or w > lo[i]):
            bottom[i], lo[i] = True, w
            hi[i] = min(w * ratio, ceiling)


def with_frequency(settings: ControllerSettings, w: float) -> ControllerSettings:
    """``settings`` tuned at natural frequency ``w`` (rad/s)."""
    return replace(settings, natural_frequency_rad_per_s=float(w))


def as_tuned(settings: EvaluationSettings, w: float | None) -> EvaluationSettings:
    """A max_bandwidth evaluation already tuned at ``w`` (rad/s) as the fixed bandwidth it
    chose, so that running it again does not search again (the front's verification, the
    sensitivities); ``settings`` itself for any other tuning or without a ``w``."""
    cs = settings.controller_settings
    if w is None or cs.tuning != "max_bandwidth":
        return settings
    fixed = replace(with_frequency(cs, w), tuning="fixed_bandwidth")
    return replace(settings, controller_settings=fixed)


def _early_stop(simulation: SimulationSettings, designs: list[ArmDesign]) -> SimulationSettings:
    """``simulation`` with the watchdog's speed test made ``within_limits``'s (the module
    docstring's conditions), or unchanged where that would not be the same test."""
    from models.drive_limits import LIMIT_TOLERANCE

    log = simulation.log_period_s
    watch = max(log, 0.01)  # the watchdog's period (models/simulation.py, batch/grid.py)
    subset = abs(watch / log - round(watch / log)) < 1e-9
    relative = all(d.elbow_actuation == "relative" for d in designs)
    if not (subset and relative):
        return simulation
    return replace(simulation, max_speed_factor=1.0 + LIMIT_TOLERANCE)


def _feasible(
    cases: Sequence[TuningCase], frequencies: Sequence[float], settings: EvaluationSettings
) -> list[bool]:
    """For each (case, w) pair (``cases`` repeated to the frequencies' length), whether
    every run of the case tuned at w stays within the drive limits: one simulate_batch call."""
    from models.batch.engine import Run, simulate_batch

    if not frequencies:
        return []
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
        settings=_early_stop(settings.simulation, [r.design for r in runs]),
    )
    ok = [True] * len(frequencies)
    for k, run, result in zip(owner, runs, results):
        ok[k] = ok[k] and within_limits(run.design, result)
    return ok
