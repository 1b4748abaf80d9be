"""The figures of claim 5 (optimisation/analyses/model_reduction/), drawn from its
``Result`` alone: the whole-stretch replay errors (one figure per arm; open-loop drift,
context only), the acceleration errors by phase, the decoupled models' errors inside and
outside their assumption, and the costs (like for like against the full model in numpy,
with the Drake plant as context).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from optimisation.analyses.model_reduction.models import MODEL_NAMES, PAPER_MODELS
from optimisation.reporting.figures import footnote, lay_out, save_figure

if TYPE_CHECKING:
    from optimisation.analyses.model_reduction.result import (
        ArmAccuracy,
        ArmResult,
        ReplayPanel,
        Result,
    )

EQUATIONS = {
    "full_without_drives": "(1)-(3), no drives",
    "full": "(1)-(3)",
    "gravity_compensated": "(4)-(6)",
    "decoupled_waist": "(7)-(9)",
    "reduced": "(10)-(12)",
    "balanced": "(13)-(15)",
}
#: Line styles: the models that coincide are drawn so that both stay visible.
STYLES = {
    "full_without_drives": "C0-",
    "full": "C1-",
    "gravity_compensated": "C2--",
    "decoupled_waist": "C3-",
    "reduced": "C4--",
    "balanced": "C5:",
}
SHORT = {
    "full": "full\n(1)-(3)",
    "gravity_compensated": "gravity comp.\n(4)-(6)",
    "decoupled_waist": "decoupled\n(7)-(9)",
    "reduced": "reduced X\n(10)-(12)",
    "balanced": "balanced\n(13)-(15)",
    "drake": "Drake plant\n(C++)",
}


def _draw_replay_panel(ax, label: str, panel: ReplayPanel) -> None:
    """One condition's replay errors, the waist-alone spans shaded grey."""
    for curve in panel.curves:
        ax.semilogy(
            curve.t_s,
            curve.error_mm,
            STYLES[curve.model],
            lw=1.1,
            label=f"{curve.model} {EQUATIONS[curve.model]}",
        )
    for t0, t1 in panel.waist_spans_s:
        ax.axvspan(t0, t1, color="0.9", zorder=0)
    ax.set(
        title=f"{label}, {panel.variant} (c3 = {panel.c3_m:.3f} m), {panel.schedule}",
        ylabel="tool-point error [mm]",
        ylim=(1e-12, 1e4),
    )
    ax.grid(True, which="major", alpha=0.3)


def replay_figure(arm: ArmResult, schedules: tuple[str, ...]):
    """Tool-point error of the open-loop replays against time: variants by row, schedules
    by column."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 8.5))
    axes = fig.subplots(2, len(schedules), squeeze=False)
    for panel in arm.accuracy.panels:
        ax = axes[0 if panel.variant == "unbalanced" else 1, schedules.index(panel.schedule)]
        _draw_replay_panel(ax, arm.label, panel)
    for ax in axes[-1]:
        ax.set_xlabel(
            "time in the cycle [s]; each stretch of motion replayed from its logged start"
        )
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(MODEL_NAMES), fontsize=8)
    fig.suptitle(
        f"{arm.label}: open-loop replay of each whole stretch under the logged torques, error "
        "against the Drake plant: drift, context only (the scored replay is the short one); "
        "grey: waist moving alone; 1e-12 mm = exact to rounding",
        fontsize=10,
    )
    lay_out(fig, rect=(0, 0.04, 1, 1))
    return fig


def _draw_acceleration_bars(ax, label: str, accuracy: ArmAccuracy) -> None:
    """One preset's relative acceleration errors, a bar per model in each group."""
    width = 0.8 / len(MODEL_NAMES)
    xs = np.arange(len(accuracy.groups))
    for i, name in enumerate(MODEL_NAMES):
        ax.bar(
            xs + (i - len(MODEL_NAMES) / 2 + 0.5) * width,
            np.maximum(accuracy.acceleration_error[name], 1e-16),
            width,
            label=f"{name} {EQUATIONS[name]}",
        )
    ax.set_yscale("log")
    ax.set_xticks(xs, accuracy.groups, fontsize=8)
    ax.set(
        title=f"{label}: acceleration error at the logged closed-loop states, by phase",
        ylabel="RMS error / RMS |vdot_Drake| [-]",
        ylim=(1e-16, 10),
    )
    ax.grid(True, axis="y", alpha=0.3)


def acceleration_figure(r: Result):
    """Relative acceleration error by condition and phase, one row per preset."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 4.2 * len(r.arms) + 0.8))
    axes = fig.subplots(len(r.arms), 1, squeeze=False)[:, 0]
    for ax, arm in zip(axes, r.arms, strict=True):
        _draw_acceleration_bars(ax, arm.label, arm.accuracy)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(MODEL_NAMES), fontsize=8)
    lay_out(fig, rect=(0, 0.05, 1, 1))
    return fig


def _draw_cost_bars(axes, r: Result, names: tuple[str, ...]) -> None:
    """Per preset, two bars per model on each axis: per call (us) and per simulated
    second (s)."""
    xs = np.arange(len(names))
    width = 0.8 / (2 * len(r.arms))
    for j, arm in enumerate(r.arms):
        label = arm.label
        vals = np.array([arm.costs[n] for n in names])
        off = (2 * j - len(r.arms)) * width
        axes[0].bar(
            xs + off + 0.5 * width, vals[:, 0] * 1e6, width, label=f"{label}: one state per call"
        )
        axes[0].bar(
            xs + off + 1.5 * width, vals[:, 1] * 1e6, width, label=f"{label}: vectorised, per state"
        )
        axes[1].bar(xs + off + 0.5 * width, vals[:, 2], width, label=f"{label}: one trajectory")
        axes[1].bar(
            xs + off + 1.5 * width,
            vals[:, 3],
            width,
            label=f"{label}: {r.batch_trajectories} together, per trajectory",
        )


def _draw_like_for_like(ax, r: Result) -> None:
    """Per preset, the full model's (1)-(3) cost over each reduced model's, all in numpy:
    one state per call and vectorised (above 1: the reduced model is cheaper)."""
    reduced = PAPER_MODELS[1:]
    xs = np.arange(len(reduced))
    width = 0.8 / (2 * len(r.arms))
    for j, arm in enumerate(r.arms):
        for k, what in enumerate(("single", "vectorised")):
            vals = [arm.cheaper_than_full(m, what) for m in reduced]
            off = (2 * j + k - len(r.arms) + 0.5) * width
            text = "one state per call" if what == "single" else "vectorised, per state"
            ax.bar(xs + off, vals, width, label=f"{arm.label}: {text}")
    ax.axhline(1.0, color="k", lw=1)
    ax.set_xticks(xs, [SHORT[n] for n in reduced], fontsize=8)
    ax.set(
        ylabel="cost of full (1)-(3) / cost of the model [-]",
        title="Like for like: full model against each reduction (numpy)",
    )
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=7)


def speed_figure(r: Result):
    """Cost per derivative evaluation and per simulated second, every model and Drake
    (context), and the like-for-like ratios against the full model."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(17, 5.2))
    axes = fig.subplots(1, 3)
    names = (*PAPER_MODELS, "drake")
    _draw_cost_bars(axes, r, names)
    for ax, ylabel, title in (
        (axes[0], "time per derivative evaluation [us]", "Cost of one model evaluation"),
        (axes[1], "wall time per simulated second [s]", "Open-loop RK4 replay at 500 Hz"),
    ):
        ax.set_yscale("log")
        ax.set_xticks(np.arange(len(names)), [SHORT[n] for n in names], fontsize=8)
        ax.set(ylabel=ylabel, title=title)
        ax.grid(True, axis="y", alpha=0.3)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi * 30.0)  # room for the legend above the bars
        ax.legend(fontsize=7, loc="upper center", ncol=2)
    _draw_like_for_like(axes[2], r)
    footnote(
        fig,
        "Closed forms: models/paper.py in numpy, timed interleaved (best block).  Drake "
        "plant (context only: C++ against numpy measures the implementation, not the model):\n"
        "MultibodyPlant time derivatives, one state per call (its 'vectorised' and 'together' "
        "bars repeat the one-state cost).",
        bottom=0.07,
    )
    return fig


ASSUMING = ("decoupled_waist", "reduced", "balanced")


def _assumption_values(r: Result, label: str, model: str, metric: str) -> tuple[float, float]:
    """The largest inside- and outside-assumption ``metric`` of ``model`` on one preset
    over its variants and schedules (NaN where none is reported)."""
    arm = r.arm(label)
    out = []
    for where in ("inside", "outside"):
        field = f"{where}_assumption_{metric}"
        worst = arm.worst(
            lambda m, f=field: getattr(m, f), model, ("unbalanced", "balanced"), r.schedules
        )
        out.append(np.nan if worst is None else worst)
    return out[0], out[1]


def assumption_figure(r: Result):
    """The reductions' errors inside their assumption (theta1' = 0 while the arm moves
    alone; c3 = 0 too for (13)-(15)) and outside it: relative acceleration error and the
    short replay's tool error, one column per preset."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6 * len(r.arms), 8))
    axes = fig.subplots(2, len(r.arms), squeeze=False)
    xs = np.arange(len(ASSUMING))
    window = r.replay_window_s
    for col, arm in enumerate(r.arms):
        for row, (metric, ylabel) in enumerate(
            (
                ("acceleration_error_relative", "RMS acceleration error / RMS |vdot_Drake| [-]"),
                ("window_replay_tool_error_max_mm", f"max tool error, {window:g} s replay [mm]"),
            )
        ):
            ax = axes[row, col]
            vals = np.array([_assumption_values(r, arm.label, m, metric) for m in ASSUMING])
            ax.bar(xs - 0.2, vals[:, 0], 0.4, label="inside the assumption (headline)")
            ax.bar(xs + 0.2, vals[:, 1], 0.4, label="outside the assumption")
            ax.set_yscale("log")
            ax.set_xticks(xs, [SHORT[m] for m in ASSUMING], fontsize=8)
            ax.set(ylabel=ylabel, title=f"{arm.label}")
            ax.grid(True, axis="y", alpha=0.3)
            lo, hi = ax.get_ylim()
            ax.set_ylim(lo, hi * 30.0)  # room for the legend above the bars
            ax.legend(fontsize=7, loc="upper left")
    footnote(
        fig,
        f"Inside: arm moving alone with |theta1'| <= "
        f"{100 * r.waist_rate_threshold:g}% of the peak planned "
        "waist rate (the whole replay window),\nand c3 = 0 for (13)-(15).  Outside: every "
        "other moving sample or window.  No bar: no sample or window inside.",
        bottom=0.05,
    )
    return fig


def figures(r: Result, out_dir: Path) -> list[Path]:
    """replay_error_{arm}.png per preset, acceleration_error.png, assumption.png,
    speedup.png."""
    paths = [
        save_figure(replay_figure(arm, r.schedules), out_dir / f"replay_error_{arm.label}.png")
        for arm in r.arms
    ]
    paths.append(save_figure(acceleration_figure(r), out_dir / "acceleration_error.png"))
    paths.append(save_figure(assumption_figure(r), out_dir / "assumption.png"))
    paths.append(save_figure(speed_figure(r), out_dir / "speedup.png"))
    return paths
