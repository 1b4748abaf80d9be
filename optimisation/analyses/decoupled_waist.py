"""Claim 3 (report, section 4(b)): decoupling the waist motion "smoothes the load to the
actuator system.  When all the rotary joints are moving simultaneously, a higher power
demand will be required.  Thus the decoupling may produce a smoother load profile such
that the actuator system can be made smaller and cheaper."

Method.  The machining-cell cycle is run in closed loop (``controller``, default the
report's PD servos with the gravity table, at ``natural_frequency_rad_per_s``, carrying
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
the reference (the quantity of the metric reference_peak_total_power_W, here sampled at
both one-sided limits of every profile breakpoint, where the power peaks), confirmed by a
closed-loop run of the scaled design; a sweep of T
(``sweep_fractions``, ``sweep_points``) gives peak power against cycle time, and
bisection on k the shortest cycle each schedule achieves within the decoupled schedule's
nominal peak power.

Parameters: payload_kg (a number, or a mapping preset label -> kg), controller,
natural_frequency_rad_per_s, profile, target_cycle_fractions, sweep_fractions
([shortest, longest]), sweep_points.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from design.settings import ControllerSettings, EvaluationSettings
from models import closed_form
from models.plant import actuation_matrix
from models.trajectory import SCHEDULES, plan
from optimisation.evaluation import evaluate
from optimisation.metrics import compute_metrics
from optimisation.metrics.actuator import JOINTS, motor_power_W
from optimisation.analyses import Findings, analysis
from optimisation.reporting.figures import save_figure

ORDER = ("decoupled_waist", "simultaneous", "uncoordinated")  # the claim's schedule first
SHORT = {"decoupled_waist": "decoupled", "simultaneous": "simult.", "uncoordinated": "uncoord."}
COLOURS = {"decoupled_waist": "tab:blue", "simultaneous": "tab:green", "uncoordinated": "tab:red"}
CLOSED_LOOP = [
    "peak_total_power_W",
    "energy_per_cycle_J",
    "cycle_time_s",
    *(f"rms_torque_{j}_N_m" for j in JOINTS),
    *(f"peak_power_{j}_W" for j in JOINTS),
]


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
    """The k that makes the schedule's cycle last ``cycle_time_s``."""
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


def payload_for(par: dict, label: str) -> float:
    value = par.get("payload_kg", 0.0)
    return float(value[label] if isinstance(value, dict) else value)


def schedule_verdict(numbers: dict, labels: list[str], fractions: list[float]) -> str:
    """One sentence from the numbers: the equal-time ratios (at the first target and over
    the sweep) decide; the nominal saving and the extra cycle time say what it costs."""

    def per_arm(fmt: str, key: str) -> str:
        """The number ``{label}_<key>`` of every arm, formatted, joined with ' / '."""
        return " / ".join(fmt.format(numbers[f"{lbl}_{key}"]) for lbl in labels)

    def span(other: str) -> str:
        return " / ".join(
            f"{numbers[f'{lbl}_sweep_min_decoupled_over_{other}']:.2f}-"
            f"{numbers[f'{lbl}_sweep_max_decoupled_over_{other}']:.2f}x"
            for lbl in labels
        )

    def compare(other: str) -> str:
        below = [
            numbers[f"{lbl}_decoupled_waist_peak_total_power_W"]
            < numbers[f"{lbl}_{other}_peak_total_power_W"]
            for lbl in labels
        ]
        return "below" if all(below) else "above" if not any(below) else "on either side of"

    f0 = fractions[0]
    ratio = f"at_{f0:g}x_decoupled_over"
    lowest = all(
        numbers[f"{lbl}_sweep_max_decoupled_over_{other}"] < 1.0
        and numbers[f"{lbl}_{ratio}_{other}"] < 1.0
        for lbl in labels
        for other in ("simultaneous", "uncoordinated")
    )
    head = "holds" if lowest else "fails as a route to smaller drives"
    if len(labels) > 1:
        head += " on both presets"
    return (
        f"{head} ({' / '.join(labels)}): finishing the cycle in the same time (the "
        f"simultaneous schedule's nominal {per_arm('{:.2f} s', f'cycle_time_at_{f0:g}x_s')}), "
        f"decoupled motion needs {per_arm('{:.2f}x', f'{ratio}_simultaneous')} the peak power "
        f"of time-coordinated simultaneous motion ({span('simultaneous')} over cycles of "
        + " / ".join(
            f"{numbers[f'{lbl}_sweep_cycle_times_s_lo']:.1f}-"
            f"{numbers[f'{lbl}_sweep_cycle_times_s_hi']:.1f} s"
            for lbl in labels
        )
        + ") and "
        f"{per_arm('{:.2f}x', f'{ratio}_uncoordinated')} that of uncoordinated motion "
        f"({span('uncoordinated')}); with the nominal drives its closed-loop peak is "
        f"{compare('uncoordinated')} the uncoordinated one ("
        + per_arm("{:.0f}", "decoupled_waist_peak_total_power_W")
        + " W against "
        + per_arm("{:.0f}", "uncoordinated_peak_total_power_W")
        + " W) on a cycle "
        + per_arm("{:.2f} s", "nominal_extra_cycle_time_s")
        + f" longer, and {compare('simultaneous')} the simultaneous one ("
        + per_arm("{:.0f}", "simultaneous_peak_total_power_W")
        + " W)."
    )


@analysis("decoupled_waist")
def decoupled_waist(a, *, quick: bool = False) -> Findings:
    """See the module docstring for the parameters."""
    par = a.parameters(quick=quick)
    controller = str(par.get("controller", "pd_gravity_table"))
    wn = float(par.get("natural_frequency_rad_per_s", 15.0))
    profile = str(par.get("profile", "trapezoid"))
    fractions = [float(x) for x in par.get("target_cycle_fractions", [1.0, 0.85])]
    sweep_lo, sweep_hi = (float(x) for x in par.get("sweep_fractions", [0.75, 1.3]))
    n_sweep = int(par.get("sweep_points", 23))
    assert set(ORDER) == set(SCHEDULES)

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    n_arms = len(a.arms)
    fig_p = Figure(figsize=(12, 3.6 * n_arms))
    ax_p = fig_p.subplots(n_arms, 2, squeeze=False)
    fig_b = Figure(figsize=(13, 3.4 * n_arms))
    ax_b = fig_b.subplots(n_arms, 4, squeeze=False)
    fig_s = Figure(figsize=(6 * n_arms, 4.6))
    ax_s = fig_s.subplots(1, n_arms, squeeze=False)

    numbers: dict = {}
    for row, (label, design, task) in enumerate(a.arms):
        payload = payload_for(par, label)
        numbers[f"{label}_payload_kg"] = payload
        cs = ControllerSettings(natural_frequency_rad_per_s=wn)

        def closed_loop(d, schedule, task=task, payload=payload, cs=cs):
            ev = evaluate(
                d,
                task,
                EvaluationSettings(
                    controller=controller,
                    schedule=schedule,
                    profile=profile,
                    payloads_kg=(payload,),
                    controller_settings=cs,
                ),
            )
            return ev

        def reference(k, schedule, design=design, task=task, payload=payload):
            d = time_scaled(design, k)
            return reference_load(d, plan(d, task, schedule=schedule, profile=profile), payload)

        # 1. Nominal drives, closed loop (and inverse dynamics of the same reference).
        nominal = {}
        for s in ORDER:
            ev = closed_loop(design, s)
            if ev.failed:
                raise RuntimeError(f"{label} {s}: {ev.reason}")
            m = compute_metrics(ev, CLOSED_LOOP)
            ref = reference(1.0, s)
            m["reference_peak_total_power_W"] = ref["peak_total_power_W"]
            m["reference_energy_per_cycle_J"] = ref["energy_per_cycle_J"]
            nominal[s] = m
            for key, value in m.items():
                numbers[f"{label}_{s}_{key}"] = value
            run = ev.runs[0]
            ax_p[row, 0].plot(run.t_s, total_power_W(ev, run), color=COLOURS[s], lw=1.1, label=s)
        t_nominal = nominal["simultaneous"]["cycle_time_s"]
        ax_p[row, 0].set(
            xlabel="time [s]",
            ylabel="total power sum max(u y', 0) [W]",
            title=f"{label}, {payload:g} kg: nominal drives, closed loop",
        )
        ax_p[row, 0].set_ylim(0, 1.3 * max(m["peak_total_power_W"] for m in nominal.values()))
        ax_p[row, 0].legend(fontsize=8, ncol=3, loc="upper center")

        x = np.arange(len(ORDER))
        short = [SHORT[s] for s in ORDER]
        for col, (key, ylabel) in enumerate(
            (
                ("peak_total_power_W", "peak total power [W]"),
                ("energy_per_cycle_J", "energy per cycle [J]"),
                ("cycle_time_s", "cycle time [s]"),
            )
        ):
            ax = ax_b[row, col]
            ax.bar(x, [nominal[s][key] for s in ORDER], color=[COLOURS[s] for s in ORDER])
            ax.set_xticks(x, short)
            ax.set(ylabel=ylabel, title=f"{label}: {ylabel.split(' [')[0]}")
        ax = ax_b[row, 3]
        width = 0.27
        for i, s in enumerate(ORDER):
            ax.bar(
                np.arange(3) + (i - 1) * width,
                [nominal[s][f"rms_torque_{j}_N_m"] for j in JOINTS],
                width,
                color=COLOURS[s],
                label=short[i],
            )
        ax.set_xticks(np.arange(3), JOINTS)
        ax.set(ylabel="RMS torque [N m]", title=f"{label}: RMS torque per drive")
        ax.legend(fontsize=7)

        # 2. Equal cycle time: each schedule's drives scaled so that its cycle lasts T.
        for frac in fractions:
            target = frac * t_nominal
            numbers[f"{label}_cycle_time_at_{frac:g}x_s"] = target
            for s in ORDER:
                k = speed_scale_for(design, task, s, profile, target)
                fast = time_scaled(design, k)
                tr = plan(fast, task, schedule=s, profile=profile)
                if abs(tr.duration_s - target) > 1e-6:
                    raise RuntimeError(f"time scaling missed: {tr.duration_s} s vs {target} s")
                ref = reference_load(fast, tr, payload)
                pre = f"{label}_{s}_at_{frac:g}x"
                numbers[f"{pre}_speed_scale"] = k
                numbers[f"{pre}_reference_peak_total_power_W"] = ref["peak_total_power_W"]
                numbers[f"{pre}_reference_energy_per_cycle_J"] = ref["energy_per_cycle_J"]
                numbers[f"{pre}_within_drive_limits"] = ref["within_drive_limits"]
                if frac == fractions[0]:
                    ax_p[row, 1].plot(
                        ref["t_s"],
                        ref["total_power_W"],
                        color=COLOURS[s],
                        lw=1.1,
                        label=f"{SHORT[s]}, drives x{k:.2f}",
                    )
                closed = closed_loop(fast, s)
                numbers[f"{pre}_closed_loop_failed"] = float(closed.failed)
                if not closed.failed:
                    numbers[f"{pre}_peak_total_power_W"] = compute_metrics(
                        closed, ["peak_total_power_W"]
                    )["peak_total_power_W"]
        ax_p[row, 1].set(
            xlabel="time [s]",
            ylabel="total power [W]",
            title=f"{label}: every schedule in {fractions[0] * t_nominal:.2f} s (inverse dynamics)",
        )
        ax_p[row, 1].set_ylim(
            0,
            1.3
            * max(
                numbers[f"{label}_{s}_at_{fractions[0]:g}x_reference_peak_total_power_W"]
                for s in ORDER
            ),
        )
        ax_p[row, 1].legend(fontsize=7, ncol=3, loc="upper center")

        # 3. Peak power against cycle time, and the cycle each reaches on a power budget.
        budget = nominal["decoupled_waist"]["reference_peak_total_power_W"]
        numbers[f"{label}_power_budget_W"] = budget
        ax = ax_s[0, row]
        sweep = {}
        for s in ORDER:
            motion, dwell = motion_and_dwell_s(design, task, s, profile)
            times = np.linspace(sweep_lo * t_nominal, sweep_hi * t_nominal, n_sweep)
            times = times[times > dwell + 0.05]
            refs = [reference(motion / (t - dwell), s) for t in times]
            peaks = np.array([r["peak_total_power_W"] for r in refs])
            ok = np.array([r["within_drive_limits"] > 0.5 for r in refs])
            sweep[s] = (times, peaks)
            ax.plot(times, peaks, color=COLOURS[s], label=s)
            ax.plot(times[~ok], peaks[~ok], "x", color=COLOURS[s], ms=5)
            ax.plot(
                nominal[s]["cycle_time_s"],
                nominal[s]["reference_peak_total_power_W"],
                "o",
                color=COLOURS[s],
                mfc="none",
                ms=8,
            )
            lo, hi = 0.05, 20.0
            for _ in range(40):  # the peak power grows with k: bisection for peak = budget
                mid = np.sqrt(lo * hi)
                lo, hi = (
                    (mid, hi) if reference(mid, s)["peak_total_power_W"] < budget else (lo, mid)
                )
            numbers[f"{label}_{s}_cycle_time_at_power_budget_s"] = dwell + motion / lo
        # Over the sweep (the same cycle times for every schedule: the dwells are theirs).
        times = sweep["decoupled_waist"][0]
        for other in ("simultaneous", "uncoordinated"):
            assert np.allclose(sweep[other][0], times)
            r = sweep["decoupled_waist"][1] / sweep[other][1]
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
        ax.axhline(budget, color="0.5", ls=":", lw=1)
        for frac in fractions:
            ax.axvline(frac * t_nominal, color="0.7", ls="--", lw=0.8)
        ax.set(
            xlabel="cycle time [s] (drives' speed x k, acceleration x k^2)",
            ylabel="peak total power, inverse dynamics [W]",
            title=f"{label}, {payload:g} kg payload",
            yscale="log",
        )
        ax.legend(fontsize=8)

        # This arm's findings, for the verdict.
        for f in fractions:
            dec_f, sim_f, unc_f = (
                numbers[f"{label}_{s}_at_{f:g}x_reference_peak_total_power_W"] for s in ORDER
            )
            numbers[f"{label}_at_{f:g}x_decoupled_over_simultaneous"] = dec_f / sim_f
            numbers[f"{label}_at_{f:g}x_decoupled_over_uncoordinated"] = dec_f / unc_f
        numbers[f"{label}_nominal_extra_cycle_time_s"] = (
            nominal["decoupled_waist"]["cycle_time_s"] - t_nominal
        )

    fig_p.text(
        0.01,
        0.005,
        "Total power: sum over the drives of max(u y', 0), the supply a central pump delivers.  "
        "Right: the drives scaled so that every schedule's cycle lasts the same time.",
        fontsize=8,
    )
    fig_p.tight_layout(rect=(0, 0.03, 1, 1))
    fig_b.suptitle("Nominal drives, closed loop: the machining-cell cycle per schedule")
    fig_b.tight_layout()
    fig_s.text(
        0.01,
        0.005,
        "Circles: nominal drives; x: a drive over its torque or (scaled) speed limit; "
        "dotted: the decoupled schedule's nominal peak; dashed: the equal-time targets.",
        fontsize=8,
    )
    fig_s.tight_layout(rect=(0, 0.04, 1, 1))
    figures = [
        save_figure(fig_p, a.out_dir / "total_power_vs_time.png"),
        save_figure(fig_b, a.out_dir / "schedule_metrics.png"),
        save_figure(fig_s, a.out_dir / "peak_power_vs_cycle_time.png"),
    ]
    verdict = schedule_verdict(numbers, [lbl for lbl, _, _ in a.arms], fractions)
    return Findings(numbers=numbers, figures=[f.name for f in figures], verdict=verdict)
