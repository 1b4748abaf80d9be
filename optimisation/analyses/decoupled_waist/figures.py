"""Claim 3's figures: the drive-limited schedules' supply against time at equal cycle time,
total power against time, the nominal metrics per schedule, and peak power against cycle
time (decoupled_waist.py's ``figures``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from design.arm import JOINT_NAMES
from optimisation.analyses.decoupled_waist.load import COLOURS, ORDER, SHORT
from optimisation.reporting.figures import footnote, lay_out, save_figure

if TYPE_CHECKING:
    from optimisation.analyses.decoupled_waist.result import ArmResult, Result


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
    lay_out(fig)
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


#: The robustness criteria drawn, with their legend labels.
CRITERIA_DRAWN = {
    "nominal_supply": "nominal drives, supply",
    "nominal_mechanical": "nominal drives, mechanical",
    "equal_time_supply": "equal cycle time, supply",
    "equal_time_mechanical": "equal cycle time, mechanical",
}


def draw_robustness(ax, label: str, cases) -> None:
    """One arm: per case (task, acceleration scale) and criterion, the decoupled peak over
    the lower of the other two schedules' (below 1: decoupling ranks first)."""
    x = np.arange(len(cases))
    width = 0.2
    for i, (crit, name) in enumerate(CRITERIA_DRAWN.items()):
        ratio = [c.peaks_W[crit][0] / min(c.peaks_W[crit][1:]) for c in cases]
        ax.bar(x + (i - 1.5) * width, ratio, width, label=name)
    ax.axhline(1.0, color="0.3", lw=1)
    names = [
        c.task.removeprefix("generated_") if c.task.startswith("generated_") else "shipped"
        for c in cases
    ]
    scales = [f"{c.acceleration_scale:g}x" for c in cases]
    ax.set_xticks(x, [f"{n}\n{s}" for n, s in zip(names, scales, strict=True)], fontsize=7)
    ax.set(ylabel="decoupled / best other [-]", title=f"{label}: tasks x acceleration limits")
    ax.legend(fontsize=7)


def robustness_figure(r: Result):
    """The robustness check, one panel per arm."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7 * len(r.arms), 4.4))
    axes = fig.subplots(1, len(r.arms), squeeze=False)[0]
    for ax, arm in zip(axes, r.arms, strict=True):
        draw_robustness(ax, arm.label, arm.robustness)
    footnote(
        fig,
        "Shipped: the preset's machining cell; seedN: generated set-points.  Perfect tracking; "
        "acceleration limits x 0.5, 1, 2 (speeds kept); supply: "
        "constant pressure, max sum L_i |y_i'|; mechanical: max sum max(u_i y_i', 0).",
        y=0.005,
        bottom=0.08,
    )
    return fig


#: How the paced figure names each supply criterion (paced.CRITERIA).
CRITERION_LABELS = {
    "constant_pressure_supply": "constant-pressure supply sum L |y'| [W]",
    "bus_without_regeneration": "bus, no regeneration sum max(u y', 0) [W]",
    "bus_with_regeneration": "bus, regeneration max(sum u y', 0) [W]",
}


def paced_figure(r: Result):
    """Per arm and supply criterion of its drives: the power against time of both
    drive-limited schedules at equal cycle time (inverse dynamics along the reference)."""
    from matplotlib.figure import Figure

    cols = max(len(arm.paced_power) for arm in r.arms)
    fig = Figure(figsize=(6 * cols, 3.6 * len(r.arms)))
    axes = fig.subplots(len(r.arms), cols, squeeze=False)
    for row, arm in enumerate(r.arms):
        for col in range(cols):
            ax = axes[row, col]
            if col >= len(arm.paced_power):
                ax.set_axis_off()
                continue
            name, curves = list(arm.paced_power.items())[col]
            draw_power_curves(ax, curves, scaled=False)
            ax.set(
                xlabel="time [s]",
                ylabel=CRITERION_LABELS[name],
                title=f"{arm.label} ({arm.kind}), {arm.payload_kg:g} kg: drive-limited, "
                f"{arm.paced.equal_cycle_time_s:.2f} s",
            )
            ax.set_ylim(0, 1.3 * max(float(c.power_W.max()) for c in curves))
            ax.legend(fontsize=8, ncol=2, loc="upper center")
    footnote(
        fig,
        "Both schedules Toppra-paced within the drives (torque margin left to the servo) and "
        "run in the slower one's cycle, the faster slowed uniformly; the supply of each arm's "
        "drive kind.",
        y=0.005,
        bottom=0.03,
    )
    return fig


def figures(r: Result, out_dir: Path) -> list[Path]:
    """paced_supply_vs_time.png (the deciding comparison), total_power_vs_time.png,
    schedule_metrics.png, peak_power_vs_cycle_time.png, robustness.png."""
    return [
        save_figure(paced_figure(r), out_dir / "paced_supply_vs_time.png"),
        save_figure(power_figure(r), out_dir / "total_power_vs_time.png"),
        save_figure(metrics_figure(r), out_dir / "schedule_metrics.png"),
        save_figure(sweep_figure(r), out_dir / "peak_power_vs_cycle_time.png"),
        save_figure(robustness_figure(r), out_dir / "robustness.png"),
    ]
