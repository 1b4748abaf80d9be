"""Claim 3 (paper, section 4(b)): decoupling the waist motion "smoothes the load to the
actuator system.  When all the rotary joints are moving simultaneously, a higher power
demand will be required.  Thus the decoupling may produce a smoother load profile such
that the actuator system can be made smaller and cheaper."

Method.  The machining-cell cycle is run in closed loop (``controller``, default the
paper's PD servos with the gravity table, at ``natural_frequency_rad_per_s``, carrying
``payload_kg``) with the three schedules of models/trajectory.py: ``decoupled_waist``
(the waist alone, then shoulder and elbow together), ``simultaneous`` (all joints start
and arrive together, the faster ones slowed to the slowest) and ``uncoordinated`` (all
joints start together, each at its own fastest profile: "all the rotary joints moving"
at full speed).  Per schedule: peak total power (sum of the drives' positive powers, the
supply a central hydraulic pump must deliver), energy per cycle, RMS torque per drive
and cycle time.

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

Structure.  ``compute`` runs ``analyse_arm`` per arm, which calls, per schedule,
``nominal_schedule`` (nominal drives), ``equal_time_schedule`` (per target cycle),
``sweep_schedule`` and ``cycle_time_at_budget``; the power curves go into an
``ArmResult``, the headline numbers into ``Result.numbers``.  ``figures`` draws the three
PNGs from the result (one helper each) and ``verdict`` the sentence (``schedule_verdict``).
The parameters are the fields of ``Parameters``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from design.arm import JOINT_NAMES
from design.settings import ControllerSettings, EvaluationSettings
from models import closed_form
from models.plant import actuation_matrix
from models.trajectory import SCHEDULES, Profile, plan
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.common import per_arm
from optimisation.evaluation import evaluate
from optimisation.metrics import compute_metrics
from optimisation.metrics.actuator import motor_power_W
from optimisation.reporting.figures import footnote, save_figure

ORDER = ("decoupled_waist", "simultaneous", "uncoordinated")  # the claim's schedule first
OTHERS = ORDER[1:]  # the schedules the decoupled one is compared with
SHORT = {"decoupled_waist": "decoupled", "simultaneous": "simult.", "uncoordinated": "uncoord."}
COLOURS = {"decoupled_waist": "tab:blue", "simultaneous": "tab:green", "uncoordinated": "tab:red"}
CLOSED_LOOP = [
    "peak_total_power_W",
    "energy_per_cycle_J",
    "cycle_time_s",
    *(f"rms_torque_{j}_N_m" for j in JOINT_NAMES),
    *(f"peak_power_{j}_W" for j in JOINT_NAMES),
]


@dataclass(frozen=True, kw_only=True)
class Parameters:
    """``payload_kg``: the workpiece in the gripper (kg; one value, or per arm label);
    ``controller``: the servo (a name of the controller registry);
    ``natural_frequency_rad_per_s``: its tuning (rad/s); ``profile``: the joint profile;
    ``target_cycle_fractions``: equal-time targets, multiples of the simultaneous
    schedule's nominal cycle time; ``sweep_fractions``: (shortest, longest) cycle of the
    sweep, same multiples; ``sweep_points``: cycle times in the sweep."""

    payload_kg: float | dict[str, float] = 0.0
    controller: str = "pd_gravity_table"
    natural_frequency_rad_per_s: float = 15.0
    profile: Profile = "trapezoid"
    target_cycle_fractions: tuple[float, ...] = (1.0, 0.85)
    sweep_fractions: tuple[float, float] = (0.75, 1.3)
    sweep_points: int = 23


@dataclass(frozen=True)
class PowerCurve:
    """Total power (W) against time (s) over one cycle of a schedule, with the drives'
    speed scale k (1 for the nominal drives)."""

    schedule: str
    t_s: np.ndarray
    power_W: np.ndarray
    speed_scale: float = 1.0


@dataclass(frozen=True)
class SweepCurve:
    """One schedule's peak total power of inverse dynamics (W) against cycle time (s),
    and whether every drive stayed within its (scaled) limits at each."""

    schedule: str
    cycle_times_s: np.ndarray
    peak_power_W: np.ndarray
    within_limits: np.ndarray


@dataclass(frozen=True)
class ArmResult:
    """One arm: its payload (kg), the nominal metrics per schedule, the closed-loop power
    curves with the nominal drives, the inverse-dynamics ones at the first equal-time
    target, the target cycle times (s), the power budget (W) and the sweep."""

    label: str
    payload_kg: float
    nominal: dict[str, dict[str, float]]
    nominal_power: tuple[PowerCurve, ...]
    equal_time_power: tuple[PowerCurve, ...]
    target_times_s: tuple[float, ...]
    budget_W: float
    sweep: tuple[SweepCurve, ...]


@dataclass(frozen=True)
class Result:
    arms: tuple[ArmResult, ...]
    fractions: tuple[float, ...]
    numbers: dict = field(default_factory=dict)

    @property
    def labels(self) -> list[str]:
        return [arm.label for arm in self.arms]


# ---------------------------------------------------------------------------- computation


def time_scaled(design, k: float):
    """The design whose drives are k times as fast (speed x k, acceleration x k^2): every
    move of a planned cycle then takes 1/k of its time, on the same joint path."""
    d = design.drives

    def faster(drive):
        return replace(
            drive,
            speed_limit_rad_per_s=drive.speed_limit_rad_per_s * k,
            acceleration_limit_rad_per_s2=drive.acceleration_limit_rad_per_s2 * k * k,
        )

    return replace(
        design,
        drives=replace(
            d, waist=faster(d.waist), shoulder=faster(d.shoulder), elbow=faster(d.elbow)
        ),
    )


def motion_and_dwell_s(design, task, schedule: str, profile: str) -> tuple[float, float]:
    """(time spent moving, time spent dwelling) of the planned cycle, s."""
    tr = plan(design, task, schedule=schedule, profile=profile)
    dwell = sum(s.t_leave_s - s.t_arrive_s for s in tr.stops)
    return tr.duration_s - dwell, dwell


def speed_scale_for(design, task, schedule: str, profile: str, cycle_time_s: float) -> float:
    """The k that makes the schedule's cycle last ``cycle_time_s`` (s)."""
    motion, dwell = motion_and_dwell_s(design, task, schedule, profile)
    if cycle_time_s <= dwell:
        raise ValueError(f"cycle time {cycle_time_s:g} s is not longer than the dwells {dwell:g} s")
    return motion / (cycle_time_s - dwell)


def total_power_W(ev, run) -> np.ndarray:
    """sum_i max(P_i, 0) at each logged sample of a closed-loop run (W)."""
    return np.maximum(motor_power_W(ev, run), 0.0).sum(1)


def reference_load(design, trajectory, payload_kg: float, *, period_s: float = 0.005) -> dict:
    """Inverse dynamics of the true arm along the reference (perfect tracking).

    Sampled on a ``period_s`` grid plus both one-sided limits at every breakpoint of the
    profiles: the total power peaks at the end of an acceleration phase, where the
    acceleration jumps, so its left limit must be sampled (the trajectory evaluates the
    right one exactly at the breakpoint).  Returns t_s, total_power_W (sum_i max(P_i, 0)),
    peak_total_power_W, energy_per_cycle_J (positive work) and within_drive_limits (1.0
    when every |u| and every drive speed stays within the design's limits).
    """
    bp = trajectory.breakpoints()
    eps = 1e-7
    t = np.arange(0.0, trajectory.duration_s + 0.5 * period_s, period_s)
    t = np.unique(np.clip(np.concatenate([t, bp, bp - eps, bp + eps]), 0, trajectory.duration_s))
    q, v, a = trajectory.sample(t)
    b = actuation_matrix(design.elbow_actuation)
    u = np.linalg.solve(b, closed_form.inverse_dynamics(design, q, v, a, payload_kg=payload_kg).T).T
    y_dot = v @ b
    p = np.maximum(u * y_dot, 0.0)
    drives = design.drives.as_tuple()
    tol = 1.0 + 1e-9
    ok = np.all(
        np.abs(u).max(0) <= np.array([d.torque_limit_N_m for d in drives]) * tol
    ) and np.all(np.abs(y_dot).max(0) <= np.array([d.speed_limit_rad_per_s for d in drives]) * tol)
    total = p.sum(1)
    return {
        "t_s": t,
        "total_power_W": total,
        "peak_total_power_W": float(total.max()),
        "energy_per_cycle_J": float(np.trapezoid(p, t, axis=0).sum()),
        "within_drive_limits": float(ok),
    }


def reference(design, task, schedule: str, profile: str, payload_kg: float, k: float) -> dict:
    """``reference_load`` of the design with its drives k times as fast, on its own plan."""
    d = time_scaled(design, k)
    return reference_load(d, plan(d, task, schedule=schedule, profile=profile), payload_kg)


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
            controller_settings=ControllerSettings(
                natural_frequency_rad_per_s=p.natural_frequency_rad_per_s
            ),
        ),
    )


def nominal_schedule(label: str, design, task, schedule: str, p: Parameters, payload_kg: float):
    """Nominal drives: the closed-loop metrics of CLOSED_LOOP plus the inverse-dynamics
    reference_peak_total_power_W (W) and reference_energy_per_cycle_J (J), and the
    closed-loop total power curve."""
    ev = closed_loop(design, task, schedule, p, payload_kg)
    if ev.failed:
        raise RuntimeError(f"{label} {schedule}: {ev.reason}")
    m = compute_metrics(ev, CLOSED_LOOP)
    ref = reference(design, task, schedule, p.profile, payload_kg, 1.0)
    m["reference_peak_total_power_W"] = ref["peak_total_power_W"]
    m["reference_energy_per_cycle_J"] = ref["energy_per_cycle_J"]
    run = ev.runs[0]
    return m, PowerCurve(schedule, run.t_s, total_power_W(ev, run))


def equal_time_schedule(
    label: str,
    design,
    task,
    schedule: str,
    p: Parameters,
    payload_kg: float,
    frac: float,
    target_s: float,
):
    """The drives scaled so that the schedule's cycle lasts ``target_s`` (s, ``frac`` x the
    simultaneous nominal one): its numbers (speed scale, inverse-dynamics peak power W and
    energy J, within limits, closed-loop failure and peak power W) and power curve."""
    k = speed_scale_for(design, task, schedule, p.profile, target_s)
    fast = time_scaled(design, k)
    tr = plan(fast, task, schedule=schedule, profile=p.profile)
    if abs(tr.duration_s - target_s) > 1e-6:
        raise RuntimeError(f"time scaling missed: {tr.duration_s} s vs {target_s} s")
    ref = reference_load(fast, tr, payload_kg)
    pre = f"{label}_{schedule}_at_{frac:g}x"
    numbers = {
        f"{pre}_speed_scale": k,
        f"{pre}_reference_peak_total_power_W": ref["peak_total_power_W"],
        f"{pre}_reference_energy_per_cycle_J": ref["energy_per_cycle_J"],
        f"{pre}_within_drive_limits": ref["within_drive_limits"],
    }
    closed = closed_loop(fast, task, schedule, p, payload_kg)
    numbers[f"{pre}_closed_loop_failed"] = float(closed.failed)
    if not closed.failed:
        numbers[f"{pre}_peak_total_power_W"] = compute_metrics(closed, ["peak_total_power_W"])[
            "peak_total_power_W"
        ]
    return numbers, PowerCurve(schedule, ref["t_s"], ref["total_power_W"], k)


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


def sweep_ratios(label: str, sweep: dict[str, SweepCurve]) -> dict:
    """Decoupled over each other schedule's peak power over the sweep (the same cycle
    times for every schedule: the dwells are theirs): min, max, the cycle time (s) of the
    min, the span of cycle times (s) where decoupling needs less; and the sweep's span."""
    numbers = {}
    times = sweep["decoupled_waist"].cycle_times_s
    for other in OTHERS:
        assert np.allclose(sweep[other].cycle_times_s, times)
        r = sweep["decoupled_waist"].peak_power_W / sweep[other].peak_power_W
        numbers[f"{label}_sweep_min_decoupled_over_{other}"] = float(r.min())
        numbers[f"{label}_sweep_max_decoupled_over_{other}"] = float(r.max())
        numbers[f"{label}_sweep_cycle_time_of_min_decoupled_over_{other}_s"] = float(
            times[np.argmin(r)]
        )
        below = times[r < 1.0]  # the sweep's cycle times where decoupling needs less
        numbers[f"{label}_sweep_decoupled_below_{other}_cycle_times_s"] = (
            [float(below.min()), float(below.max())] if below.size else []
        )
    numbers[f"{label}_sweep_cycle_times_s_lo"] = float(times[0])
    numbers[f"{label}_sweep_cycle_times_s_hi"] = float(times[-1])
    return numbers


def equal_time_ratios(label: str, numbers: dict, fractions) -> dict:
    """At each equal-time target, decoupled over simultaneous and over uncoordinated
    inverse-dynamics peak power (dimensionless)."""
    out = {}
    for f in fractions:
        dec_f, sim_f, unc_f = (
            numbers[f"{label}_{s}_at_{f:g}x_reference_peak_total_power_W"] for s in ORDER
        )
        out[f"{label}_at_{f:g}x_decoupled_over_simultaneous"] = dec_f / sim_f
        out[f"{label}_at_{f:g}x_decoupled_over_uncoordinated"] = dec_f / unc_f
    return out


def analyse_arm(label: str, design, task, p: Parameters) -> tuple[ArmResult, dict]:
    """One arm: nominal drives, equal cycle times, the sweep and the power budget; its
    result and headline numbers (in findings.json order)."""
    payload = float(per_arm(p.payload_kg, label))
    numbers: dict = {f"{label}_payload_kg": payload}
    # 1. Nominal drives, closed loop (and inverse dynamics of the same reference).
    nominal, nominal_power = {}, []
    for s in ORDER:
        m, curve = nominal_schedule(label, design, task, s, p, payload)
        nominal[s] = m
        nominal_power.append(curve)
        numbers.update({f"{label}_{s}_{key}": value for key, value in m.items()})
    t_nominal = nominal["simultaneous"]["cycle_time_s"]
    # 2. Equal cycle time: each schedule's drives scaled so that its cycle lasts T.
    fractions = p.target_cycle_fractions
    targets = tuple(frac * t_nominal for frac in fractions)
    equal_time_power = []
    for frac, target in zip(fractions, targets, strict=True):
        numbers[f"{label}_cycle_time_at_{frac:g}x_s"] = target
        for s in ORDER:
            n, curve = equal_time_schedule(label, design, task, s, p, payload, frac, target)
            numbers.update(n)
            if frac == fractions[0]:
                equal_time_power.append(curve)
    # 3. Peak power against cycle time, and the cycle each reaches on a power budget.
    budget = nominal["decoupled_waist"]["reference_peak_total_power_W"]
    numbers[f"{label}_power_budget_W"] = budget
    sweep = {}
    for s in ORDER:
        sweep[s] = sweep_schedule(design, task, s, p, payload, t_nominal)
        numbers[f"{label}_{s}_cycle_time_at_power_budget_s"] = cycle_time_at_budget(
            design, task, s, p.profile, payload, budget
        )
    numbers.update(sweep_ratios(label, sweep))
    # This arm's findings, for the verdict.
    numbers.update(equal_time_ratios(label, numbers, fractions))
    numbers[f"{label}_nominal_extra_cycle_time_s"] = (
        nominal["decoupled_waist"]["cycle_time_s"] - t_nominal
    )
    arm = ArmResult(
        label=label,
        payload_kg=payload,
        nominal=nominal,
        nominal_power=tuple(nominal_power),
        equal_time_power=tuple(equal_time_power),
        target_times_s=targets,
        budget_W=budget,
        sweep=tuple(sweep[s] for s in ORDER),
    )
    return arm, numbers


def compute(a, p: Parameters) -> Result:
    """Every arm's schedules and the headline numbers."""
    assert set(ORDER) == set(SCHEDULES)
    numbers: dict = {}
    arms = []
    for label, design, task in a.arms:
        arm, arm_numbers = analyse_arm(label, design, task, p)
        arms.append(arm)
        numbers.update(arm_numbers)
    return Result(arms=tuple(arms), fractions=tuple(p.target_cycle_fractions), numbers=numbers)


# ---------------------------------------------------------------------------- figures


def draw_power_curves(ax, curves, *, scaled: bool) -> None:
    """Total power against time per schedule (labels with the drives' scale if
    ``scaled``)."""
    for c in curves:
        label = f"{SHORT[c.schedule]}, drives x{c.speed_scale:.2f}" if scaled else c.schedule
        ax.plot(c.t_s, c.power_W, color=COLOURS[c.schedule], lw=1.1, label=label)


def power_figure(r: Result):
    """Per arm: the closed-loop total power with the nominal drives (left) and the
    inverse-dynamics one with every schedule in the first equal-time target (right)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 3.6 * len(r.arms)))
    axes = fig.subplots(len(r.arms), 2, squeeze=False)
    for row, arm in enumerate(r.arms):
        ax = axes[row, 0]
        draw_power_curves(ax, arm.nominal_power, scaled=False)
        ax.set(
            xlabel="time [s]",
            ylabel="total power sum max(u y', 0) [W]",
            title=f"{arm.label}, {arm.payload_kg:g} kg: nominal drives, closed loop",
        )
        ax.set_ylim(0, 1.3 * max(m["peak_total_power_W"] for m in arm.nominal.values()))
        ax.legend(fontsize=8, ncol=3, loc="upper center")
        ax = axes[row, 1]
        draw_power_curves(ax, arm.equal_time_power, scaled=True)
        ax.set(
            xlabel="time [s]",
            ylabel="total power [W]",
            title=f"{arm.label}: every schedule in {arm.target_times_s[0]:.2f} s "
            "(inverse dynamics)",
        )
        ax.set_ylim(0, 1.3 * max(float(c.power_W.max()) for c in arm.equal_time_power))
        ax.legend(fontsize=7, ncol=3, loc="upper center")
    footnote(
        fig,
        "Total power: sum over the drives of max(u y', 0), the supply a central pump delivers.  "
        "Right: the drives scaled so that every schedule's cycle lasts the same time.",
        y=0.005,
        bottom=0.03,
    )
    return fig


def draw_metric_bars(axes, arm: ArmResult) -> None:
    """One arm's row: peak power, energy and cycle time per schedule, and RMS torque per
    drive and schedule."""
    x = np.arange(len(ORDER))
    short = [SHORT[s] for s in ORDER]
    for col, (key, ylabel) in enumerate(
        (
            ("peak_total_power_W", "peak total power [W]"),
            ("energy_per_cycle_J", "energy per cycle [J]"),
            ("cycle_time_s", "cycle time [s]"),
        )
    ):
        ax = axes[col]
        ax.bar(x, [arm.nominal[s][key] for s in ORDER], color=[COLOURS[s] for s in ORDER])
        ax.set_xticks(x, short)
        ax.set(ylabel=ylabel, title=f"{arm.label}: {ylabel.split(' [')[0]}")
    ax = axes[3]
    width = 0.27
    for i, s in enumerate(ORDER):
        ax.bar(
            np.arange(3) + (i - 1) * width,
            [arm.nominal[s][f"rms_torque_{j}_N_m"] for j in JOINT_NAMES],
            width,
            color=COLOURS[s],
            label=short[i],
        )
    ax.set_xticks(np.arange(3), JOINT_NAMES)
    ax.set(ylabel="RMS torque [N m]", title=f"{arm.label}: RMS torque per drive")
    ax.legend(fontsize=7)


def metrics_figure(r: Result):
    """The nominal closed-loop metrics per schedule, one row per arm."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 3.4 * len(r.arms)))
    axes = fig.subplots(len(r.arms), 4, squeeze=False)
    for row, arm in enumerate(r.arms):
        draw_metric_bars(axes[row], arm)
    fig.suptitle("Nominal drives, closed loop: the machining-cell cycle per schedule")
    fig.tight_layout()
    return fig


def draw_sweep(ax, arm: ArmResult) -> None:
    """One arm: peak power against cycle time per schedule, the nominal points, the
    budget and the equal-time targets."""
    for c in arm.sweep:
        colour = COLOURS[c.schedule]
        ok = c.within_limits
        ax.plot(c.cycle_times_s, c.peak_power_W, color=colour, label=c.schedule)
        ax.plot(c.cycle_times_s[~ok], c.peak_power_W[~ok], "x", color=colour, ms=5)
        m = arm.nominal[c.schedule]
        ax.plot(
            m["cycle_time_s"],
            m["reference_peak_total_power_W"],
            "o",
            color=colour,
            mfc="none",
            ms=8,
        )
    ax.axhline(arm.budget_W, color="0.5", ls=":", lw=1)
    for target in arm.target_times_s:
        ax.axvline(target, color="0.7", ls="--", lw=0.8)
    ax.set(
        xlabel="cycle time [s] (drives' speed x k, acceleration x k^2)",
        ylabel="peak total power, inverse dynamics [W]",
        title=f"{arm.label}, {arm.payload_kg:g} kg payload",
        yscale="log",
    )
    ax.legend(fontsize=8)


def sweep_figure(r: Result):
    """Peak power against cycle time, one panel per arm."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6 * len(r.arms), 4.6))
    axes = fig.subplots(1, len(r.arms), squeeze=False)
    for col, arm in enumerate(r.arms):
        draw_sweep(axes[0, col], arm)
    footnote(
        fig,
        "Circles: nominal drives; x: a drive over its torque or (scaled) speed limit; "
        "dotted: the decoupled schedule's nominal peak; dashed: the equal-time targets.",
        y=0.005,
        bottom=0.04,
    )
    return fig


def figures(r: Result, out_dir: Path) -> list[Path]:
    """total_power_vs_time.png, schedule_metrics.png, peak_power_vs_cycle_time.png."""
    return [
        save_figure(power_figure(r), out_dir / "total_power_vs_time.png"),
        save_figure(metrics_figure(r), out_dir / "schedule_metrics.png"),
        save_figure(sweep_figure(r), out_dir / "peak_power_vs_cycle_time.png"),
    ]


# ---------------------------------------------------------------------------- verdict


def joined(numbers: dict, labels, fmt: str, key: str) -> str:
    """The number ``{label}_<key>`` of every arm, formatted, joined with ' / '."""
    return " / ".join(fmt.format(numbers[f"{lbl}_{key}"]) for lbl in labels)


def sweep_span(numbers: dict, labels, other: str) -> str:
    """Every arm's min-max over the sweep of decoupled over ``other`` peak power."""
    return " / ".join(
        f"{numbers[f'{lbl}_sweep_min_decoupled_over_{other}']:.2f}-"
        f"{numbers[f'{lbl}_sweep_max_decoupled_over_{other}']:.2f}x"
        for lbl in labels
    )


def side_of(numbers: dict, labels, other: str) -> str:
    """Where the decoupled nominal closed-loop peak lies against ``other``'s, every arm."""
    below = [
        numbers[f"{lbl}_decoupled_waist_peak_total_power_W"]
        < numbers[f"{lbl}_{other}_peak_total_power_W"]
        for lbl in labels
    ]
    return "below" if all(below) else "above" if not any(below) else "on either side of"


def lowest_at_equal_time(numbers: dict, labels, f0: float) -> bool:
    """Whether decoupling needs less peak power than both others, at the first target and
    everywhere over the sweep, on every arm: the claim."""
    return all(
        numbers[f"{lbl}_sweep_max_decoupled_over_{other}"] < 1.0
        and numbers[f"{lbl}_at_{f0:g}x_decoupled_over_{other}"] < 1.0
        for lbl in labels
        for other in OTHERS
    )


def equal_time_clause(numbers: dict, labels, f0: float) -> str:
    """The verdict's equal-time part: the ratios at the first target and over the sweep."""
    ratio = f"at_{f0:g}x_decoupled_over"
    cycles = " / ".join(
        f"{numbers[f'{lbl}_sweep_cycle_times_s_lo']:.1f}-"
        f"{numbers[f'{lbl}_sweep_cycle_times_s_hi']:.1f} s"
        for lbl in labels
    )
    return (
        "finishing the cycle in the same time (the simultaneous schedule's nominal "
        f"{joined(numbers, labels, '{:.2f} s', f'cycle_time_at_{f0:g}x_s')}), decoupled motion "
        f"needs {joined(numbers, labels, '{:.2f}x', f'{ratio}_simultaneous')} the peak power "
        f"of time-coordinated simultaneous motion ({sweep_span(numbers, labels, 'simultaneous')}"
        f" over cycles of {cycles}) and "
        f"{joined(numbers, labels, '{:.2f}x', f'{ratio}_uncoordinated')} that of uncoordinated "
        f"motion ({sweep_span(numbers, labels, 'uncoordinated')})"
    )


def nominal_clause(numbers: dict, labels) -> str:
    """The verdict's nominal-drives part: the closed-loop peaks and the extra cycle time."""
    watts = "{:.0f}"
    return (
        f"with the nominal drives its closed-loop peak is "
        f"{side_of(numbers, labels, 'uncoordinated')} the uncoordinated one ("
        f"{joined(numbers, labels, watts, 'decoupled_waist_peak_total_power_W')} W against "
        f"{joined(numbers, labels, watts, 'uncoordinated_peak_total_power_W')} W) on a cycle "
        f"{joined(numbers, labels, '{:.2f} s', 'nominal_extra_cycle_time_s')} longer, and "
        f"{side_of(numbers, labels, 'simultaneous')} the simultaneous one ("
        f"{joined(numbers, labels, watts, 'simultaneous_peak_total_power_W')} W)."
    )


def schedule_verdict(numbers: dict, labels: list[str], fractions) -> str:
    """One sentence from the numbers: the equal-time ratios (at the first target and over
    the sweep) decide; the nominal saving and the extra cycle time say what it costs."""
    f0 = fractions[0]
    head = (
        "holds"
        if lowest_at_equal_time(numbers, labels, f0)
        else "fails as a route to smaller drives"
    )
    if len(labels) > 1:
        head += " on both presets"
    return (
        f"{head} ({' / '.join(labels)}): {equal_time_clause(numbers, labels, f0)}; "
        f"{nominal_clause(numbers, labels)}"
    )


def verdict(r: Result) -> str:
    """The verdict sentence from the result's numbers."""
    return schedule_verdict(r.numbers, r.labels, r.fractions)


register(
    AnalysisDef(
        name="decoupled_waist",
        parameters=Parameters,
        compute=compute,
        figures=figures,
        verdict=verdict,
    )
)
