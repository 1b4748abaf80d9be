"""The ``max_bandwidth`` tuning: per design, the fastest servo that keeps every drive within
its limits on the task for every payload (and plant error) case, each drive up to its own
ceiling.

Gains follow Kp = M_y,ii w_i^2, Kd = 2 z w_i M_y,ii (models/controllers.servo_gains) with
each drive's own bandwidth w_i, so a faster servo is a stiffer one: its settled error under
an unknown payload shrinks as 1/w^2, and its torque and speed demands grow.

**Each drive's ceiling** is c_i = min(2 pi rate / N, omega_R,i / r)
(design/settings.drive_ceilings_rad_per_s): the sampling limit, and a third (r =
``resonance_ratio``; Slotine and Li 1991, section 7.3) of the drive's own first resonance
omega_R,i on the task (models/resonance.py: its stiffness in series with the link's bending,
over the largest inertia it moves with the heaviest payload), or of the study's one
``structural_resonance_rad_per_s`` for every drive.  So each design's own resonances set its
servo: a heavier link lowers the resonance of the drives that move it, and so their ceiling.

**The search is on one scale** alpha in (0, 1]: w_i = alpha c_i, every drive at the same
fraction of its own ceiling.  A drive's limits are met first by the servo's transients,
which grow with every drive's w together (the axes are coupled), so one scale keeps the
search one-dimensional and its result well defined; each drive keeps the ratio of its
ceiling to the others' (the resonance rule's own proportions), and alpha = 1 is every drive
at its ceiling.  The floor is every drive at w_i >= ``min_bandwidth_rad_per_s`` (w_min):
alpha_min = w_min / min_i c_i.  A design whose lowest ceiling is at or below w_min has no
servo (graded by ``infeasibility``: w_min over that ceiling, minus 1).

The search (``search_scales``) brackets alpha in [alpha_min, 1] and bisects on log alpha:
the first step tests alpha = 1 (feasible: every drive at its ceiling), then alpha_min for
the designs infeasible there (infeasible: no tuning, unless the interior scan below finds a
band), each later step one midpoint.  Every step runs all designs' candidates x cases in
one ``simulate_batch`` call.  The bisection takes ``bisection_steps`` steps and, by default,
more until the bracket [lo, hi] is within ``bandwidth_tolerance`` (hi / lo <= 1.01: the
chosen alpha, the bracket's feasible end, is then within 1 % below the feasible edge, and so
is every drive's w); the bracket is kept (``Bandwidth``).  A design infeasible at both ends
can still have a feasible band inside (a slow servo lags into a limit, a stiff one
overshoots into one): its interior is scanned on log alpha, coarse to fine (SCAN_POINTS
scales, then each level the midpoints, in one batch a level), until a scale is feasible or
neighbouring scales are at most SCAN_SPACING apart, and the bisection then refines the
band's upper edge.  So the search takes feasibility to change at most twice over
[alpha_min, 1]: a band whose ends' ratio is at least SCAN_SPACING is found wherever it lies,
a narrower one can be missed.

Feasibility is models/drive_limits.within_limits, the ``within_drive_limits`` metric's
test, on every run (a failed run is infeasible): any drive at or above the torque its
envelope gives at its speed (the laws clip there, so a drive held at its full torque limit
or at its envelope above the corner speed fails), or past its speed limit.  So a design's
servo is infeasible for its torque or speed demands as well as for its speed alone.  A
design without a feasible servo is infeasible, not failed: its runs at alpha_min and at
alpha = 1 are kept, and ``infeasibility`` grades how far it is from feasibility and names
the binding limit, drive, payload and time.

What set w (``Bandwidth.limit``): ``drive_limits`` when alpha < 1 (the bisection's feasible
edge); at alpha = 1, ``resonance`` when some drive's ceiling is its resonance's, else
``sampling``.

Early stop: when every run's elbow is ``relative`` (actuated rates = joint rates) and the
watchdog checks a subset of the log's samples, the search runs the watchdog at
max_speed_factor = 1 + 1e-9, the very speed test of ``within_limits`` on those samples, so
a run that breaks a speed limit stops there (and is infeasible either way); otherwise the
runs go to the end.  Likewise a run stops at its first log sample where a drive fails
``within_limits``' torque test (EngineSettings.stop_at_saturation: the same test on the
same samples, whatever the actuation, since y' = B^T v with B of 0s and 1s is exact), so
the verdicts, and the first break ``infeasibility`` reads, are those of the full runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

from design.arm import JOINT_NAMES, ArmDesign
from design.settings import (
    ControllerSettings,
    EvaluationSettings,
    SimulationSettings,
    drive_ceilings_rad_per_s,
)
from design.stiffness import missing_stiffness_keys, missing_stiffness_reason
from models.drive_limits import within_limits
from models.resonance import Resonance, resonance
from models.trajectory import JointTrajectory

Vector3 = tuple[float, float, float]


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
    """The tuning of one design: each drive's chosen w (rad/s; None: none feasible), the
    chosen scale alpha (w_i = alpha c_i; None: none feasible) and the final bracket [lo, hi]
    on alpha, each drive's ceiling c_i (rad/s) and what sets it, the floor w_min (rad/s), the
    drives' resonances (models/resonance.py), the limit that set w (the module docstring)
    and, when none is feasible, the reason and the runs at alpha_min and at alpha = 1 as
    (simulated design, result) (empty when the lowest ceiling is below w_min).
    ``runs_at_choice``: a tuned design's runs at the chosen w as (simulated design,
    result), the search's own feasible probe there, run to its end (``chosen_runs``)."""

    bandwidth_rad_per_s: Vector3 | None
    scale: float | None
    bracket: tuple[float, float]
    reason: str = ""
    limit: str = ""
    ceiling_rad_per_s: Vector3 = (math.inf,) * 3
    ceiling_limits: tuple[str, str, str] = ("sampling",) * 3
    floor_rad_per_s: float = 0.0
    resonance: Resonance | None = None
    runs_at_min: tuple = ()
    runs_at_ceiling: tuple = ()
    runs_at_choice: tuple = field(default=(), compare=False, repr=False)


def _resonance(case: TuningCase) -> Resonance:
    """The case's drives' first resonances on its task with its heaviest payload."""
    return resonance(case.design, case.trajectory, [m for _, m in case.runs])


def _ceilings(c: ControllerSettings, design: ArmDesign, r: Resonance):
    """Each drive's ceiling (rad/s) and what sets it (design/settings.drive_ceilings_rad_per_s);
    a design with drives without a stiffness is refused unless the override is given
    (design/stiffness.missing_stiffness_keys, the study's own check)."""
    missing = missing_stiffness_keys(design, c)
    if missing:
        raise ValueError(missing_stiffness_reason(missing))
    return drive_ceilings_rad_per_s(c, r.omega_rad_per_s)


@dataclass(frozen=True)
class Scale:
    """One design's outcome of ``search_scales``: the chosen alpha (None: none feasible),
    its final bracket [lo, hi], and whether the search ran at all (False: alpha_min >= 1)
    and found alpha = 1 feasible."""

    alpha: float | None
    bracket: tuple[float, float]
    searched: bool
    at_top: bool


#: ``probe(pairs, keep)``: for each (design index, alpha) pair whether the design is
#: feasible at that scale, all pairs in one batch; ``keep`` asks it to keep the runs.
Probe = Callable[[list[tuple[int, float]], bool], list[bool]]


def search_scales(floors: Sequence[float], probe: Probe, c: ControllerSettings) -> list[Scale]:
    """The module docstring's search on alpha for designs with floors alpha_min ``floors``
    (a floor at or above 1: no servo), feasibility by ``probe``."""
    n = len(floors)
    live = [i for i in range(n) if floors[i] < 1.0]
    top = dict(zip(live, probe([(i, 1.0) for i in live], True) if live else []))
    below = [i for i in live if not top[i]]
    low = probe([(i, floors[i]) for i in below], True) if below else []
    bottom = dict(zip(below, low))
    lo, hi = list(floors), [1.0] * n
    _scan_inside([i for i in below if not bottom[i]], probe, bottom, lo, hi)
    _bisect([i for i in below if bottom[i]], probe, c, lo, hi)
    out = []
    for i in range(n):
        if top.get(i):
            out.append(Scale(1.0, (1.0, 1.0), True, True))
        elif i not in top or not bottom[i]:
            out.append(Scale(None, (0.0, min(floors[i], 1.0)), i in top, False))
        else:
            out.append(Scale(lo[i], (lo[i], hi[i]), True, False))
    return out


def max_bandwidths(cases: Sequence[TuningCase], *, settings: EvaluationSettings) -> list[Bandwidth]:
    """The ``max_bandwidth`` tuning of each case, in order (the module docstring's search)."""
    if not cases:
        return []
    c = cases[0].controller_settings
    w_min = c.min_bandwidth_rad_per_s
    res = [_resonance(case) for case in cases]
    ceilings = [_ceilings(c, case.design, r) for case, r in zip(cases, res)]
    floors = [w_min / min(ceil) for ceil, _ in ceilings]
    kept: dict[tuple[int, float], list] = {}
    best: dict[int, tuple[float, list]] = {}  # each design's highest feasible scale's runs
    reuse = _reuse()  # the rounds simulate the same designs and trajectories

    def probe(pairs: list[tuple[int, float]], keep: bool) -> list[bool]:
        ws = [tuple(a * x for x in ceilings[i][0]) for i, a in pairs]
        runs = _simulate([cases[i] for i, _ in pairs], ws, settings, reuse=reuse)
        if keep:
            kept.update(zip(pairs, runs))
        verdicts = [_verdict(r) for r in runs]
        for (i, a), r, good in zip(pairs, runs, verdicts):
            if good and a >= best.get(i, (-math.inf,))[0]:
                best[i] = (a, r)
        return verdicts

    out = []
    for i, found in enumerate(search_scales(floors, probe, c)):
        (ceiling, limits), floor = ceilings[i], floors[i]
        common = {
            "ceiling_rad_per_s": ceiling,
            "ceiling_limits": limits,
            "floor_rad_per_s": w_min,
            "resonance": res[i],
        }
        if found.alpha is None:
            reason = _no_tuning_reason(w_min, ceiling, limits, found.searched, floor)
            runs = {
                "runs_at_min": tuple(kept.get((i, floor), ())),
                "runs_at_ceiling": tuple(kept.get((i, 1.0), ())),
            }
            out.append(Bandwidth(None, None, found.bracket, reason, "", **runs, **common))
            continue
        w = tuple(found.alpha * x for x in ceiling)
        by = "drive_limits" if not found.at_top else _ceiling_limit(limits)
        scale, runs = best.get(i, (None, ()))
        chosen = tuple(runs) if scale == found.alpha else ()
        out.append(
            Bandwidth(w, found.alpha, found.bracket, limit=by, runs_at_choice=chosen, **common)
        )
    return out


def chosen_runs(bandwidth: Bandwidth | None) -> tuple:
    """A tuned design's runs at its chosen w, (simulated design, result) in its cases'
    order, or () when the search kept none.  They are the final runs themselves, with no
    log: the probe that found the scale feasible ran at the same gains, and a feasible
    probe is one neither early stop cut (the watchdog's speed test at ``within_limits``'
    own limit, the stop at a saturated drive: ``_simulate``), so it ran every step of the
    final run's arithmetic (every batched operation is per run: its batch does not matter)."""
    return () if bandwidth is None else bandwidth.runs_at_choice


def _ceiling_limit(limits: tuple[str, str, str]) -> str:
    """What set w with every drive at its ceiling: ``resonance`` when some drive's is its
    resonance's, else ``sampling``."""
    return "resonance" if "resonance" in limits else "sampling"


def _no_tuning_reason(w_min: float, ceiling: Vector3, limits, searched: bool, floor) -> str:
    """Why a design has no servo: its lowest ceiling below w_min, or no scale within its
    drives (from the floor alpha_min ``floor`` to 1)."""
    j = min(range(3), key=lambda k: ceiling[k])
    if not searched:
        return (
            f"the {JOINT_NAMES[j]} drive's {limits[j]} ceiling {ceiling[j]:.4g} rad/s is below "
            f"w_min = {w_min:g} rad/s (tuning max_bandwidth)"
        )
    shown = ", ".join(f"{x:.4g}" for x in ceiling)
    return (
        f"no servo between every drive at w_min = {w_min:g} rad/s and every drive at its "
        f"ceiling ({shown} rad/s) keeps the drives within limits (tuning max_bandwidth; both "
        f"ends and {scan_scales(floor, 1.0)} interior scales, neighbours at most "
        f"{SCAN_SPACING:g} apart, tried)"
    )


#: The most bisection steps a search takes, whatever the tolerance asks (2^-40 of a bracket).
MAX_BISECTION_STEPS = 40


def bisection_steps(c: ControllerSettings, lo: float, hi: float) -> int:
    """How many halvings of log [lo, hi] the search takes: ``bisection_steps``, and more
    until hi / lo <= 1 + ``bandwidth_tolerance`` (the bracket's ratio after n steps is
    (hi / lo)^(1 / 2^n))."""
    n = c.bisection_steps
    tol = c.bandwidth_tolerance
    if tol is not None and hi > lo * (1.0 + tol):
        n = max(n, math.ceil(math.log2(math.log(hi / lo) / math.log1p(tol))))
    return min(n, MAX_BISECTION_STEPS)


def _bisect(open_: list[int], probe: Probe, c, lo: list[float], hi: list[float]) -> None:
    """Halve each open design's bracket [lo, hi] on log alpha, all designs' midpoints in one
    batch a step, until each has taken its ``bisection_steps``; ``lo`` stays feasible."""
    steps = {i: bisection_steps(c, lo[i], hi[i]) for i in open_}
    for step in range(max(steps.values(), default=0)):
        now = [i for i in open_ if step < steps[i]]
        mids = [math.sqrt(lo[i] * hi[i]) for i in now]
        for i, a, good in zip(now, mids, probe(list(zip(now, mids)), False)):
            if good:
                lo[i] = a
            else:
                hi[i] = a


#: The interior scan's first level: this many log-spaced interior scales for a design
#: infeasible at both ends: a slow servo can lag into a speed or torque limit and a stiff one
#: overshoot into one, leaving a feasible band inside (trallfa's 1x link with 0-10 kg:
#: infeasible at 2 and at 50 rad/s, feasible near 8-20 rad/s;
#: docs/findings/heavy_third_link).
SCAN_POINTS = 4
#: The interior scan's finest spacing, the largest ratio of neighbouring scales it leaves:
#: a feasible band [a, b] with b / a >= SCAN_SPACING always holds one of its scales.
SCAN_SPACING = 1.1


def scan_levels(lo: float, hi: float) -> int:
    """How many times the interior scan of [lo, hi] halves its first level's log spacing,
    (hi / lo)^(1 / (SCAN_POINTS + 1)), for it to be at most SCAN_SPACING."""
    intervals = math.log(hi / lo) / math.log(SCAN_SPACING) / (SCAN_POINTS + 1)
    return math.ceil(math.log2(intervals)) if intervals > 1 else 0


def scan_scales(lo: float, hi: float) -> int:
    """How many interior scales the scan of [lo, hi] tries when it finds none feasible."""
    return (SCAN_POINTS + 1) * 2 ** scan_levels(lo, hi) - 1


def _scan_inside(both_fail, probe: Probe, bottom, lo, hi) -> None:
    """For the designs infeasible at both ends of [lo[i], hi[i]] (indices ``both_fail``),
    scan the interior on log alpha, coarse to fine: first SCAN_POINTS log-spaced scales,
    then at each level the midpoints of the last level's intervals, all designs' scales of a
    level in one batch, until a design has a feasible scale or its spacing is at most
    SCAN_SPACING (``scan_levels``).  Where a level finds one, the bracket becomes [highest
    feasible, next scale above] (``lo``/``hi``, and ``bottom`` set), for the bisection to
    refine.  So a feasible band is found wherever it lies if its scales' ratio is at least
    SCAN_SPACING, and may be missed if narrower (a band at the top, say at 0.8-0.9 of the
    ceiling, is found as one at the bottom)."""
    top = {i: hi[i] for i in both_fail}
    floor = {i: lo[i] for i in both_fail}
    last = {i: scan_levels(floor[i], top[i]) for i in both_fail}
    open_, level = list(both_fail), 0
    while open_:
        n = (SCAN_POINTS + 1) * 2**level  # intervals at this level; new scales: odd k
        new = range(1, n) if level == 0 else range(1, n, 2)
        pairs = [(i, floor[i] * (top[i] / floor[i]) ** (k / n)) for k in new for i in open_]
        for (i, a), good in zip(pairs, probe(pairs, False)):
            if good and (not bottom[i] or a > lo[i]):
                bottom[i], lo[i] = True, a
                hi[i] = min(a * (top[i] / floor[i]) ** (1 / n), top[i])
        open_ = [i for i in open_ if not bottom[i] and level < last[i]]
        level += 1


def with_frequency(settings: ControllerSettings, w: float | Sequence[float]) -> ControllerSettings:
    """``settings`` tuned at bandwidth ``w`` (rad/s): one for every drive, or each drive's."""
    if isinstance(w, int | float):
        return replace(settings, bandwidth_rad_per_s=float(w))
    a, b, c = (float(x) for x in w)
    return replace(settings, bandwidth_rad_per_s=(a, b, c))


def as_tuned(settings: EvaluationSettings, w: float | Sequence[float] | None) -> EvaluationSettings:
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


def _verdict(runs) -> bool:
    """Whether every (simulated design, result) of ``runs`` is within the drive limits."""
    return all(within_limits(d, r) for d, r in runs)


def _reuse():
    """What the search's simulate_batch calls share (models/batch/engine.Reuse): every
    round runs the same design, trajectory and payload objects, only the gains change."""
    from models.batch.engine import Reuse

    return Reuse()


def _simulate(
    cases: Sequence[TuningCase],
    frequencies: Sequence[Vector3],
    settings: EvaluationSettings,
    reuse=None,
) -> list[list[tuple[ArmDesign, object]]]:
    """For each (case, w) pair, its runs tuned at w (rad/s per drive) as (simulated design,
    result): one simulate_batch call (sharing ``reuse``, models/batch/engine.Reuse, with
    the search's other calls)."""
    from models.batch.engine import EngineSettings, Run, simulate_batch

    if not frequencies:
        return []
    runs, owner = [], []
    for k, w in enumerate(frequencies):
        case = cases[k]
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
        # The verdict reads no reactions and no log (within_limits and first_violation read
        # the summary's log samples); a run that saturates a drive at a log sample fails
        # within_limits there, so it stops there.
        engine=EngineSettings(reaction_series=False, stop_at_saturation=True, log=False),
        reuse=reuse,
    )
    out: list[list] = [[] for _ in frequencies]
    for k, run, result in zip(owner, runs, results):
        out[k].append((run.design, result))
    return out


#: The violation given to a design whose plan is within its drives and whose servo at w_min
#: only holds a drive at its envelope (a ratio of exactly 1): at the edge, graded just past
#: it, since the optimiser (pymoo) takes a violation of 0 as feasible.
EDGE_VIOLATION = 1e-3


@dataclass(frozen=True)
class Infeasibility:
    """Why a design has no feasible servo, graded: ``violation`` > 0 (dimensionless, the
    ``drive_limit_violation`` column: 0 would be the edge of feasibility), the binding
    limit (``torque``, ``envelope``, ``speed``, ``resonance``, ``watchdog``, or
    ``pace_torque``: the drive-limited pace cannot hold a move still within its budget,
    optimisation/evaluation.py), drive, payload (kg) and time (s; None for ``pace_torque``,
    which has no plan to time), and the reason that names them."""

    violation: float
    limit: str
    drive: str
    payload_kg: float
    time_s: float | None
    reason: str


def infeasibility(bandwidth: Bandwidth, reference_runs: Sequence[tuple[ArmDesign, object]]):
    """The graded violation of a design without a feasible servo (``bandwidth`` found none;
    ``reference_runs``: its perfect-tracking runs as (simulated design, result)).

    The measure: the worst drive's demand over what it gives, minus 1, at perfect tracking
    (models/drive_limits.worst_demand: torque over the envelope's torque at that speed, or
    speed over the limit).  Perfect tracking, not the servo at w_min, because it is the part
    no servo can avoid: any servo that tracks the plan delivers at least the plan's inverse
    dynamics, so a plan beyond the envelope is infeasible at every w, and its excess falls
    continuously as the design moves towards feasibility.  At w_min the laws clip at the
    envelope, so the closed loop's torque ratio is 1 whatever the excess and cannot grade.
    When the plan is within the drives (the servo's own transients break a limit), the
    closed loop grades instead: the first limit its runs at the ceiling break (the stiffest
    servo tried, whose overshoot meets the limits first), else its runs at w_min; its speed
    excess there, at least EDGE_VIOLATION.  Runs that the watchdog stopped before any limit
    broke (a servo so soft that the payload drags the tool away) are named ``watchdog``, at
    EDGE_VIOLATION: the drive, payload and time are then the plan's closest approach.  A
    design whose lowest drive ceiling is below w_min is graded w_min / that ceiling - 1
    (``resonance``, at that drive, where its inertia is largest)."""
    from models.drive_limits import LIMIT_TOLERANCE, worst_demand

    if not bandwidth.runs_at_min:
        r, ceiling = bandwidth.resonance, bandwidth.ceiling_rad_per_s
        j = int(min(range(3), key=lambda i: ceiling[i]))
        v = bandwidth.floor_rad_per_s / ceiling[j] - 1.0
        return _named(v, "resonance", JOINT_NAMES[j], r.payload_kg, r.time_s[j], bandwidth)
    plan = max((worst_demand(d, run) for d, run in reference_runs), key=lambda v: v.overload)
    if plan.overload > LIMIT_TOLERANCE:  # a plan exactly at a limit is within it
        binding, v = plan, plan.overload
    else:
        binding = _first_break(bandwidth.runs_at_ceiling) or _first_break(bandwidth.runs_at_min)
        if binding is None:  # runs stopped by the watchdog (a diverged servo) before a limit
            return _named(
                EDGE_VIOLATION,
                "watchdog",
                JOINT_NAMES[plan.drive],
                plan.payload_kg,
                plan.time_s,
                bandwidth,
            )
        v = max(binding.overload, EDGE_VIOLATION)
    name = JOINT_NAMES[binding.drive]
    return _named(v, binding.limit, name, binding.payload_kg, binding.time_s, bandwidth)


def _first_break(runs):
    """The earliest drive-limit break over ``runs`` (simulated design, result), or None."""
    from models.drive_limits import first_violation

    found = [f for f in (first_violation(d, r) for d, r in runs) if f is not None]
    return min(found, key=lambda f: f.time_s) if found else None


def _named(v, limit, drive, payload, time, bandwidth) -> Infeasibility:
    """The Infeasibility with its reason: the search's and the binding limit's."""
    reason = (
        f"infeasible: {bandwidth.reason}; binding: the {drive} drive's {limit} at "
        f"{payload:g} kg, t = {time:.3f} s (violation {v:.4g})"
    )
    return Infeasibility(float(v), limit, drive, float(payload), float(time), reason)
