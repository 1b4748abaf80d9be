"""Claim 3 (paper, section 4(b)): decoupling the waist motion "smoothes the load to the
actuator system.  When all the rotary joints are moving simultaneously, a higher power
demand will be required.  Thus the decoupling may produce a smoother load profile such
that the actuator system can be made smaller and cheaper."

Criterion (issue 18).  The report's saving is a smaller supply ("particularly significant
for the hydraulic type actuator systems"), and a smaller supply on a slower cycle is only
the price of time.  So equal cycle time decides, with the drive-limited pace: each
schedule Toppra-paced within the design's own drives, both compared at the slower one's
cycle (the faster slowed uniformly), on the supply the arm's drives draw (``Drive.kind``):
constant-pressure supply power for hydraulic drives, bus power without and with
regeneration for electric ones; the decoupled one lower than simultaneous motion on each
of its arm's criteria for the claim to hold (paced.py).  Beside it: the nominal drives'
peak constant-pressure supply power (peak_supply_power_W, max over the cycle of
sum_i L_i |y_i'|, L_i the torque limits), the decider of issue 11, the mechanical peak
and the equal-cycle-time comparison with the drives sped up.

Method.  The machining-cell cycle is run in closed loop (``controller``, default the
paper's PD servos with the gravity table, at ``bandwidth_rad_per_s``, carrying
``payload_kg``) with the three schedules of models/trajectory.py: ``decoupled_waist``
(the waist alone, then shoulder and elbow together), ``simultaneous`` (all joints start
and arrive together, the faster ones slowed to the slowest) and ``uncoordinated`` (all
joints start together, each at its own fastest profile: "all the rotary joints moving"
at full speed).  Per schedule: peak supply power, peak total (mechanical) power (sum of
the drives' positive powers), energy per cycle, RMS torque per drive and cycle time.

The decoupled schedule is slower, so its lower power may only be the price of time.  To
compare at equal cycle time, every drive's speed limit is scaled by k and its
acceleration limit by k^2 (an exact time scaling of each move; the dwells stay), with k
chosen per schedule so that the planned cycle lasts the target time T exactly; T is a
multiple (``target_cycle_fractions``) of the simultaneous schedule's nominal cycle time.
The peak power each schedule then needs comes from inverse dynamics of the true arm along
the reference (perfect tracking: the quantity of the metric reference_peak_total_power_W,
here sampled at both one-sided limits of every profile breakpoint, where the power peaks),
confirmed by a closed-loop run of the scaled design; a sweep of T (``sweep_fractions``,
``sweep_points``) gives peak power against cycle time, and bisection on k the shortest
cycle each schedule achieves within the decoupled schedule's nominal peak power.

Robustness.  The same rankings (nominal and equal-time, supply and mechanical) on other
tasks and acceleration limits: robustness.py.

Structure.  ``compute`` runs ``analyse_arm`` per arm, which calls, per schedule,
``nominal_schedule`` (nominal drives), ``equal_time_schedule`` (per target cycle),
``sweep_schedule`` and ``cycle_time_at_budget``, then paced.py's ``paced_schedules`` and
the robustness cases, into an ``ArmResult`` (typed: power curves, each schedule at each
equal-time target, the paced comparison, the cases, and the ratios as its methods);
numbers.py builds findings.json's numbers from the arms into ``Result.numbers``.  The load
model (time scaling, inverse dynamics along the reference) is load.py,
the PNGs figures.py, the sentence verdict.py.  The
parameters are the fields of ``Parameters``.
"""

from __future__ import annotations

import numpy as np

from design.arm import JOINT_NAMES
from design.settings import ControllerSettings, EvaluationSettings
from models.trajectory import SCHEDULES, plan
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.common import per_arm
from optimisation.analyses.decoupled_waist.figures import figures
from optimisation.analyses.decoupled_waist.load import (
    ORDER,
    motion_and_dwell_s,
    reference,
    reference_load,
    speed_scale_for,
    time_scaled,
)
from optimisation.analyses.decoupled_waist.numbers import numbers
from optimisation.analyses.decoupled_waist.paced import (
    check_drive_kinds,
    drive_kind,
    paced_curves,
    paced_schedules,
)
from optimisation.analyses.decoupled_waist.result import (
    ArmResult,
    EqualTime,
    Parameters,
    PowerCurve,
    Result,
    SweepCurve,
)
from optimisation.analyses.decoupled_waist.robustness import (
    check_parameters,
    robustness_cases,
)
from optimisation.analyses.decoupled_waist.verdict import schedule_verdict
from optimisation.evaluation import evaluate
from optimisation.metrics import compute_metrics
from optimisation.metrics.actuator import motor_power_W

CLOSED_LOOP = [
    "peak_total_power_W",
    "peak_supply_power_W",
    "reference_peak_supply_power_W",
    "energy_per_cycle_J",
    "cycle_time_s",
    *(f"rms_torque_{j}_N_m" for j in JOINT_NAMES),
    *(f"peak_power_{j}_W" for j in JOINT_NAMES),
]


def total_power_W(ev, run) -> np.ndarray:
    """sum_i max(P_i, 0) at each logged sample of a closed-loop run (W)."""
    return np.maximum(motor_power_W(ev, run), 0.0).sum(1)


def closed_loop(design, task, schedule: str, p: Parameters, payload_kg: float):
    """The closed-loop evaluation of one schedule carrying ``payload_kg`` (kg)."""
    return evaluate(
        design,
        task,
        EvaluationSettings(
            controller=p.controller,
            schedule=schedule,
            profile=p.profile,
            fidelity="closed_loop",
            payloads_kg=(payload_kg,),
            controller_settings=ControllerSettings(bandwidth_rad_per_s=p.bandwidth_rad_per_s),
        ),
    )


def nominal_schedule(label: str, design, task, schedule: str, p: Parameters, payload_kg: float):
    """Nominal drives: the closed-loop metrics of CLOSED_LOOP plus the inverse-dynamics
    reference_peak_total_power_W (W) and reference_energy_per_cycle_J (J), the
    closed-loop total power curve, and the closed-loop evaluation itself."""
    ev = closed_loop(design, task, schedule, p, payload_kg)
    if ev.failed:
        raise RuntimeError(f"{label} {schedule}: {ev.reason}")
    m = compute_metrics(ev, CLOSED_LOOP)
    ref = reference(design, task, schedule, p.profile, payload_kg, 1.0)
    m["reference_peak_total_power_W"] = ref["peak_total_power_W"]
    m["reference_energy_per_cycle_J"] = ref["energy_per_cycle_J"]
    run = ev.runs[0]
    return m, PowerCurve(schedule, run.t_s, total_power_W(ev, run)), ev


def equal_time_schedule(
    label: str,
    design,
    task,
    schedule: str,
    p: Parameters,
    payload_kg: float,
    frac: float,
    target_s: float,
    nominal_ev,
):
    """The drives scaled so that the schedule's cycle lasts ``target_s`` (s, ``frac`` x the
    simultaneous nominal one): its ``EqualTime`` (speed scale, inverse-dynamics peak power
    W and energy J, within limits, closed-loop failure and peak power W) and power curve.
    Drives that come out as the nominal ones (k = 1: a schedule whose nominal cycle is
    the target) take the schedule's nominal closed loop ``nominal_ev``: the same run."""
    k = speed_scale_for(design, task, schedule, p.profile, target_s)
    fast = time_scaled(design, k)
    tr = plan(fast, task, schedule=schedule, profile=p.profile)
    if abs(tr.duration_s - target_s) > 1e-6:
        raise RuntimeError(f"time scaling missed: {tr.duration_s} s vs {target_s} s")
    ref = reference_load(fast, tr, payload_kg)
    closed = nominal_ev if fast == design else closed_loop(fast, task, schedule, p, payload_kg)
    peak = (
        None
        if closed.failed
        else compute_metrics(closed, ["peak_total_power_W"])["peak_total_power_W"]
    )
    row = EqualTime(
        schedule=schedule,
        fraction=frac,
        speed_scale=k,
        reference_peak_total_power_W=ref["peak_total_power_W"],
        reference_energy_per_cycle_J=ref["energy_per_cycle_J"],
        reference_peak_supply_power_W=ref["peak_supply_power_W"],
        within_drive_limits=ref["within_drive_limits"],
        closed_loop_failed=bool(closed.failed),
        peak_total_power_W=peak,
    )
    return row, PowerCurve(schedule, ref["t_s"], ref["total_power_W"], k)


def sweep_schedule(design, task, schedule: str, p: Parameters, payload_kg: float, t_nominal_s):
    """Peak power of inverse dynamics over the sweep's cycle times (``sweep_fractions`` x
    ``t_nominal_s``, those longer than the dwells by 0.05 s), the drives scaled to each."""
    motion, dwell = motion_and_dwell_s(design, task, schedule, p.profile)
    sweep_lo, sweep_hi = p.sweep_fractions
    times = np.linspace(sweep_lo * t_nominal_s, sweep_hi * t_nominal_s, p.sweep_points)
    times = times[times > dwell + 0.05]
    refs = [
        reference(design, task, schedule, p.profile, payload_kg, motion / (t - dwell))
        for t in times
    ]
    peaks = np.array([r["peak_total_power_W"] for r in refs])
    ok = np.array([r["within_drive_limits"] > 0.5 for r in refs])
    return SweepCurve(schedule, times, peaks, ok)


def cycle_time_at_budget(design, task, schedule: str, profile: str, payload_kg, budget_W):
    """The shortest cycle (s) whose inverse-dynamics peak power stays below ``budget_W``:
    the peak grows with k, so 40 bisection steps on k (geometric, in [0.05, 20])."""
    motion, dwell = motion_and_dwell_s(design, task, schedule, profile)
    lo, hi = 0.05, 20.0
    for _ in range(40):
        mid = np.sqrt(lo * hi)
        peak = reference(design, task, schedule, profile, payload_kg, mid)["peak_total_power_W"]
        lo, hi = (mid, hi) if peak < budget_W else (lo, mid)
    return dwell + motion / lo


def analyse_arm(label: str, design, task, p: Parameters) -> ArmResult:
    """One arm: nominal drives, equal cycle times, the sweep and the power budget, the
    drive-limited pace and the robustness cases."""
    payload = float(per_arm(p.payload_kg, label))
    # 1. Nominal drives, closed loop (and inverse dynamics of the same reference).
    nominal, nominal_power, nominal_ev = {}, [], {}
    for s in ORDER:
        nominal[s], curve, nominal_ev[s] = nominal_schedule(label, design, task, s, p, payload)
        nominal_power.append(curve)
    t_nominal = nominal["simultaneous"]["cycle_time_s"]
    # 2. Equal cycle time: each schedule's drives scaled so that its cycle lasts T.
    fractions = tuple(p.target_cycle_fractions)
    targets = tuple(frac * t_nominal for frac in fractions)
    equal_time, equal_time_power = [], []
    for frac, target in zip(fractions, targets, strict=True):
        for s in ORDER:
            row, curve = equal_time_schedule(
                label, design, task, s, p, payload, frac, target, nominal_ev[s]
            )
            equal_time.append(row)
            if frac == fractions[0]:
                equal_time_power.append(curve)
    # 3. Peak power against cycle time, and the cycle each reaches on a power budget.
    budget = nominal["decoupled_waist"]["reference_peak_total_power_W"]
    sweep = tuple(sweep_schedule(design, task, s, p, payload, t_nominal) for s in ORDER)
    at_budget = {
        s: cycle_time_at_budget(design, task, s, p.profile, payload, budget) for s in ORDER
    }
    # 4. The deciding comparison: equal cycle time at the drive-limited pace, on the supply
    # this arm's drives draw (paced.py).
    kind = drive_kind(design)
    paced, loads = paced_schedules(label, design, task, p, payload)
    return ArmResult(
        label=label,
        payload_kg=payload,
        nominal=nominal,
        nominal_power=tuple(nominal_power),
        equal_time_power=tuple(equal_time_power),
        target_times_s=targets,
        budget_W=budget,
        sweep=sweep,
        kind=kind,
        paced_power=paced_curves(kind, loads),
        fractions=fractions,
        equal_time=tuple(equal_time),
        cycle_time_at_budget_s=at_budget,
        paced=paced,
        # 5. The same comparisons on other tasks and acceleration limits.
        robustness=tuple(robustness_cases(label, design, task, p, payload)),
    )


def compute(a, p: Parameters) -> Result:
    """Every arm's schedules and the headline numbers (numbers.py, from the arms)."""
    assert set(ORDER) == set(SCHEDULES)
    check_parameters(a, p)
    check_drive_kinds(a)
    arms = tuple(analyse_arm(label, design, task, p) for label, design, task in a.arms)
    return Result(
        arms=arms,
        fractions=tuple(p.target_cycle_fractions),
        numbers=numbers(arms),
        rules=rules(p),
    )


def rules(p: Parameters) -> str:
    """The rules the verdict holds under: servo, tuning, plant errors, drives."""
    return (
        f"servo {p.controller}, fixed bandwidth {p.bandwidth_rad_per_s:g} rad/s "
        f"(damping {ControllerSettings().damping_ratio:g}); plant errors none; drives as in "
        "the presets; deciding: pace drive_limited (Toppra within each drive's planning "
        f"speed, acceleration and torque less {p.pace_torque_margin:g}, at the payload), "
        "both schedules at the slower one's cycle, the faster slowed uniformly; supply by "
        "drive kind (hydraulic: constant pressure; electric: bus without and with "
        f"regeneration); beside it: {p.profile} profiles"
    )


def verdict(r: Result) -> str:
    """The verdict sentence from the result's typed arms."""
    return schedule_verdict(r.arms, r.fractions, r.rules)


register(
    AnalysisDef(
        name="decoupled_waist",
        parameters=Parameters,
        compute=compute,
        figures=figures,
        verdict=verdict,
    )
)
