"""Claim 6's figures (optimisation/analyses/rival_controllers/), from its Result alone:
error_vs_payload.png, robustness.png, chattering.png and, with more than one cycle,
adaptation.png."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from design.arm import JOINT_NAMES
from optimisation.analyses.common import arm_panels
from optimisation.reporting.figures import lay_out, save_figure

COLOURS = {
    "pd_gravity_table": "C0",
    "computed_torque": "C1",
    "sliding_mode": "C2",
    "mrac": "C3",
    "sliding_mode_room": "C4",
    "sliding_mode_fractions": "C5",
    "pd_room": "C6",
    "pd_mrac_gains": "C7",
    "sliding_mode_pd": "C8",
}


def _ok(row: dict) -> bool:
    """A run that settled within its drive limits (rankable)."""
    return row.get("settled") == 1.0 and row.get("within_drive_limits") == 1.0


def draw_error_vs_payload(ax, arm) -> None:
    """Settled (solid) and max (dashed) tool error (mm) against payload (kg), each variant;
    an open marker where the run did not settle or left its drive limits."""
    for v in arm.variants:
        colour = COLOURS.get(v.variant)
        settled = [r["settled_error_max_mm"] for r in v.rows]
        w = v.bandwidth_rad_per_s
        # w: the fastest drive's (each drive at its own share of its own ceiling)
        label = f"{v.variant} (w up to {w:.3g} rad/s{'' if v.tuned else ', untuned'})"
        if w != w:  # fixed gains: no single w
            label = f"{v.variant} (fixed gains)"
        ax.plot(arm.payloads_kg, settled, "-", color=colour, label=label)
        ax.plot(arm.payloads_kg, [r["tool_error_max_mm"] for r in v.rows], ":", color=colour)
        for m, r, y in zip(arm.payloads_kg, v.rows, settled):
            face = colour if _ok(r) else "none"
            ax.plot([m], [y], "o", color=colour, markerfacecolor=face)
    ax.set(
        xlabel="payload [kg] (the controllers' models carry none)",
        ylabel="tool-point error [mm]",
        title=f"{arm.label}: settled (solid) and max (dotted) error; open: not settled or "
        "outside drive limits",
    )
    ax.title.set_fontsize(9)
    ax.set_yscale("log")
    ax.set_ylim(bottom=1e-3)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)


def draw_robustness(ax, arm) -> None:
    """Change of the settled error (mm) at the heaviest payload under each plant error,
    each variant (hatched: a run that did not settle or left its drive limits)."""
    heavy = max(arm.payloads_kg)
    i_heavy = arm.payloads_kg.index(heavy)
    names = [v.variant for v in arm.variants]
    xs = np.arange(len(names))
    width = 0.8 / max(len(arm.error_names), 1)
    for i, error in enumerate(arm.error_names):
        vals, hatch = [], []
        for v in arm.variants:
            row = v.error_rows.get((error, heavy), {})
            base = v.rows[i_heavy]["settled_error_max_mm"]
            vals.append(row.get("settled_error_max_mm", np.nan) - base)
            hatch.append(not (_ok(row) and _ok(v.rows[i_heavy])))
        bars = ax.bar(xs + (i - len(arm.error_names) / 2 + 0.5) * width, vals, width, label=error)
        for bar, h in zip(bars, hatch):
            if h:
                bar.set_hatch("//")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xticks(xs, names, fontsize=7, rotation=20)
    ax.set(
        ylabel="settled error change [mm]",
        title=f"{arm.label}: plant errors (model nominal), {heavy:g} kg; hatched: not "
        "settled or outside limits",
    )
    ax.title.set_fontsize(9)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)


def draw_traces(axes, arm, settle_s: float) -> None:
    """Each variant's motor torques over the longest dwell at the heaviest payload, less
    their mean over its settled part (from settle_s after arrival, shaded)."""
    heavy = max(arm.payloads_kg)
    for ax, v in zip(axes, arm.variants):
        tr = v.trace
        if tr is None:
            continue
        for j, joint in enumerate(JOINT_NAMES):
            ax.plot(
                tr.t_s,
                tr.torque_N_m[:, j],
                lw=0.8,
                label=f"{joint} (settled mean {tr.settled_mean_N_m[j]:.1f} N m)",
            )
        ax.axvspan(settle_s, tr.t_s[-1], color="0.93", zorder=0)
        ax.set(
            ylabel="u - mean [N m]", title=f"{arm.label}, {v.variant}, {heavy:g} kg, {tr.stop_name}"
        )
        ax.title.set_fontsize(8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6, loc="lower right")
    axes[-1].set_xlabel("time since arrival [s] (shaded: settled part of the dwell)")


def chattering_figure(r):
    """chattering.png: one row per variant, one column per preset."""
    from matplotlib.figure import Figure

    rows = max(len(arm.variants) for arm in r.arms)
    fig = Figure(figsize=(6.2 * len(r.arms), 1.9 * rows + 1.0))
    axes = fig.subplots(rows, len(r.arms), squeeze=False, sharex="col")
    for col, arm in enumerate(r.arms):
        draw_traces(axes[:, col], arm, r.settle_s)
    fig.suptitle(
        "Motor torques at the heaviest payload over a dwell: once settled, an ideal servo "
        "holds them constant",
        fontsize=10,
    )
    lay_out(fig)
    return fig


def draw_adaptation(ax, arm, cycles: int) -> None:
    """Settled error (mm) at each set-point reached over the repeated cycles."""
    stop_names: tuple[str, ...] = ()
    for v in arm.variants:
        if v.adaptation is None:
            continue
        s = v.adaptation.settled_error_mm
        ax.plot(np.arange(1, len(s) + 1), s, "o-", color=COLOURS.get(v.variant), label=v.variant)
        stop_names = v.adaptation.stop_names
    if stop_names:
        ax.set_xticks(np.arange(1, len(stop_names) + 1), stop_names, rotation=20, fontsize=7)
    ax.set(
        xlabel=f"set-point reached, in order ({cycles} cycles in one run)",
        ylabel="tool error at the dwell's end [mm]",
        title=f"{arm.label}: {max(arm.payloads_kg):g} kg, cycle after cycle",
    )
    ax.set_yscale("log")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=7)


def _panels(r, draw, height: float):
    fig = arm_panels(r.arms, draw, panel_width_in=6.6, height_in=height)
    lay_out(fig)
    return fig


def figures(r, out_dir: Path) -> list[Path]:
    """The study's PNGs in ``out_dir``."""
    paths = [
        save_figure(_panels(r, draw_error_vs_payload, 5.0), out_dir / "error_vs_payload.png"),
        save_figure(_panels(r, draw_robustness, 4.8), out_dir / "robustness.png"),
        save_figure(chattering_figure(r), out_dir / "chattering.png"),
    ]
    if r.cycles > 1:
        fig = _panels(r, lambda ax, arm: draw_adaptation(ax, arm, r.cycles), 4.6)
        paths.append(save_figure(fig, out_dir / "adaptation.png"))
    return paths
