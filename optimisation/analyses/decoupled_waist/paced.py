"""Claim 3 at equal cycle time with the drive-limited pace, on the supply each arm's drives
draw (the deciding comparison since issue 18).

Pace.  Each schedule that moves on straight joint paths (``decoupled_waist``: the waist's
leg, then the arm's; ``simultaneous``: one leg per move) is planned at the fastest its own
drives allow: Drake's Toppra on every leg within each drive's planning speed, acceleration
limit and torque less ``pace_torque_margin``, at the payload (models/pacing.py; the
evaluation setting ``pace: drive_limited``).  ``uncoordinated`` has no common path per move,
so no drive-limited pace, and is left out here.

Equal cycle time.  Both schedules are compared at the slower one's cycle T (the fastest
both can make within the same drives): the faster one's moves are each slowed uniformly by
one factor c = (T - dwells) / its own motion time (``DrivePacer.stretch``), which keeps
every torque between the static torque and its fastest move's, so within the budget; the
dwells stay.  Neither schedule gets faster drives than the design has, and neither is run
faster than its drives allow.  The schedules' own fastest cycles are reported beside.

Supply by drive type (``Drive.kind``, the same for the three drives of an arm):

* ``hydraulic``: a constant-pressure supply, peak_supply_power_W = max_t sum_i L_i |y_i'|
  (pressure x the flow the actuators draw, L_i = p_s D_i their torque limits);
* ``electric``: a DC bus, without regeneration peak_total_power_W = max_t sum_i
  max(u_i y_i', 0) (braking dissipated in each drive), and with it peak_net_power_W =
  max_t max(sum_i u_i y_i', 0) (braking returned to the bus); drive losses left out.

Each is measured in closed loop (the claim's servo) and along the reference by inverse
dynamics of the true arm (perfect tracking, ``load.reference_load``).
"""

from __future__ import annotations

from design.schema import ConfigError, Problem
from design.settings import ControllerSettings, EvaluationSettings
from models.pacing import DrivePacer
from models.simulation import simulate
from models.trajectory import plan
from optimisation.analyses.decoupled_waist.load import reference_load
from optimisation.analyses.decoupled_waist.result import Paced, PacedSchedule, PowerCurve
from optimisation.evaluation import Evaluation
from optimisation.metrics import compute_metrics

#: The schedules with a drive-limited pace, the claim's first.
PACED = ("decoupled_waist", "simultaneous")

#: The metrics of each supply criterion, by drive kind (module docstring).
CRITERIA = {
    "hydraulic": {"constant_pressure_supply": "peak_supply_power_W"},
    "electric": {
        "bus_without_regeneration": "peak_total_power_W",
        "bus_with_regeneration": "peak_net_power_W",
    },
}
#: The power curve of each criterion's metric in ``load.reference_load``.
CURVE_OF = {
    "peak_supply_power_W": "supply_power_W",
    "peak_total_power_W": "total_power_W",
    "peak_net_power_W": "net_power_W",
}
#: Every criterion's metric, for the numbers of every arm whatever its kind.
ALL_CRITERIA = {name: metric for group in CRITERIA.values() for name, metric in group.items()}


def drive_kind(design) -> str:
    """The arm's drive type, ``hydraulic`` or ``electric``: its three drives' ``kind``.
    ValueError when one is not stated or they differ (no one supply sizes them)."""
    kinds = {d.kind for d in design.drives.as_tuple()}
    if len(kinds) != 1 or None in kinds:
        raise ValueError(
            "claim 3 judges each arm on its drives' supply: drives.{waist,shoulder,elbow}.kind "
            f"must be the same, hydraulic or electric (got {sorted(map(str, kinds))})"
        )
    return kinds.pop()


def check_drive_kinds(a) -> None:
    """ConfigError, before any work, for each arm of the analysis ``a`` whose drives do not
    state one kind (``drive_kind``), naming its case."""
    problems = []
    for i, (label, design, _) in enumerate(a.arms):
        try:
            drive_kind(design)
        except ValueError as exc:
            problems.append(Problem(a.source, f"cases[{i}].design ({label})", str(exc)))
    if problems:
        raise ConfigError(problems)


def _motion_and_dwell_s(trajectory) -> tuple[float, float]:
    dwell = sum(s.t_leave_s - s.t_arrive_s for s in trajectory.stops)
    return trajectory.duration_s - dwell, dwell


def closed_loop_metrics(design, task, trajectory, schedule: str, p, payload_kg: float) -> dict:
    """The claim's servo (``controller`` at ``bandwidth_rad_per_s``) tracking
    ``trajectory`` on the Drake plant: every criterion's metric, and the cycle time."""
    cs = ControllerSettings(bandwidth_rad_per_s=p.bandwidth_rad_per_s)
    settings = EvaluationSettings(
        controller=p.controller,
        schedule=schedule,
        fidelity="closed_loop",
        payloads_kg=(payload_kg,),
        controller_settings=cs,
    )
    run = simulate(
        design=design,
        trajectory=trajectory,
        controller=p.controller,
        payload_kg=payload_kg,
        controller_settings=cs,
        settings=settings.simulation,
    )
    if run.failed:
        raise RuntimeError(f"{schedule} at the drive-limited pace: {run.reason}")
    ev = Evaluation(design, task, settings, trajectory, (run,))
    return compute_metrics(ev, [*ALL_CRITERIA.values(), "cycle_time_s"])


def paced_schedules(label: str, design, task, p, payload_kg: float) -> tuple[Paced, dict]:
    """Both paced schedules at their own fastest and at equal cycle time (``label`` names
    the arm in errors) and, per schedule, the equal-time reference load (its power curve
    for the figures)."""
    pacer = DrivePacer(design=design, payload_kg=payload_kg, torque_margin=p.pace_torque_margin)
    own = {s: plan(design, task, schedule=s, pacer=pacer) for s in PACED}
    equal_s = max(tr.duration_s for tr in own.values())
    schedules, loads = {}, {}
    for s in PACED:
        motion, dwell = _motion_and_dwell_s(own[s])
        stretch = (equal_s - dwell) / motion
        tr = own[s]
        if stretch != 1.0:
            tr = plan(design, task, schedule=s, pacer=pacer.slowed(stretch))
        if abs(tr.duration_s - equal_s) > 1e-6:
            raise RuntimeError(f"{label} {s}: paced cycle {tr.duration_s} s, not {equal_s} s")
        closed = closed_loop_metrics(design, task, tr, s, p, payload_kg)
        loads[s] = reference_load(design, tr, payload_kg)
        schedules[s] = PacedSchedule(
            schedule=s,
            own_cycle_time_s=own[s].duration_s,
            stretch=stretch,
            within_drive_limits=loads[s]["within_drive_limits"],
            closed={metric: closed[metric] for metric in ALL_CRITERIA.values()},
            reference={metric: loads[s][metric] for metric in ALL_CRITERIA.values()},
        )
    return Paced(equal_cycle_time_s=equal_s, schedules=schedules), loads


def paced_numbers(label: str, paced: Paced) -> dict:
    """findings.json's ``{label}_paced_...`` numbers of the drive-limited comparison."""
    numbers: dict = {f"{label}_paced_equal_cycle_time_s": paced.equal_cycle_time_s}
    for s, sch in paced.schedules.items():
        pre = f"{label}_paced_{s}"
        numbers[f"{pre}_own_cycle_time_s"] = sch.own_cycle_time_s
        numbers[f"{pre}_stretch"] = sch.stretch
        numbers[f"{pre}_within_drive_limits"] = sch.within_drive_limits
        for metric in ALL_CRITERIA.values():
            numbers[f"{pre}_{metric}"] = sch.closed[metric]
            numbers[f"{pre}_reference_{metric}"] = sch.reference[metric]
    for name, metric in ALL_CRITERIA.items():
        for ref in ("", "reference_"):
            ratio = paced.ratio(metric, reference=bool(ref))
            numbers[f"{label}_paced_{ref}{name}_decoupled_over_simultaneous"] = ratio
    return numbers


def paced_curves(kind: str, loads: dict) -> dict[str, tuple[PowerCurve, ...]]:
    """Per criterion of the drive ``kind``, both schedules' power against time at equal cycle
    time (``paced_schedules``' reference loads)."""
    return {
        name: tuple(PowerCurve(s, loads[s]["t_s"], loads[s][CURVE_OF[metric]]) for s in PACED)
        for name, metric in CRITERIA[kind].items()
    }
