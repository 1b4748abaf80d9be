"""Claim 2's max_bandwidth figure: per link-3 mass, the stiffest feasible servo's w and
the unmodelled payload's closed-loop settled error at it (infeasible designs marked)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from optimisation.analyses.common import arm_rows
from optimisation.reporting.figures import footnote

if TYPE_CHECKING:
    from optimisation.analyses.heavy_third_link.result import ArmResult, Result

XLABEL = "link-3 mass (counterweight re-balanced) [kg]"


def w_panel(ax, arm: ArmResult) -> None:
    """The chosen w (rad/s; the fastest drive's) against link-3 mass, one line per payload
    range; an X on the axis where no servo is feasible; dashed, that drive's ceiling (each
    design's own: it falls as the heavier link lowers the resonance)."""
    bw = arm.bandwidth
    x = np.array([arm.link3_mass_kg * f for f in bw.factors])
    for k, (top, s) in enumerate(bw.series.items()):
        w = np.array([np.nan if v is None else v for v in s["w"]], float)
        ok = np.isfinite(w)
        ax.plot(x[ok], w[ok], "o-", color=f"C{k}", label=f"payloads 0-{top:g} kg")
        ax.plot(x[~ok], np.full((~ok).sum(), 1.25 / 1.2**k), "X", color=f"C{k}", ms=7)
        top_c = [np.nan if c is None else max(c) for c in s["ceiling"]]
        ax.plot(x, top_c, "--", color=f"C{k}", lw=0.8)
    ax.axvline(arm.link3_mass_kg, color="0.5", ls=":", lw=1)
    ax.set(
        yscale="log",
        ylim=(0.6, 80.0),
        xlabel=XLABEL,
        ylabel="max_bandwidth servo w [rad/s]",
        title=f"{arm.label}: stiffest servo within the drives (X: none)",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7.5, loc="lower left")


def error_panel(ax, arm: ArmResult) -> None:
    """The closed-loop settled error (mm) with payload P at the design's max_bandwidth
    servo (filled: settled; hollow: not settled), X where no servo is feasible; grey
    dashed: the fixed-bandwidth rule's static figure for the headline payload."""
    bw = arm.bandwidth
    x = np.array([arm.link3_mass_kg * f for f in bw.factors])
    for k, (top, s) in enumerate(bw.series.items()):
        e = np.array(s["settled_error_max_mm"], float)
        ok = np.array([w is not None for w in s["w"]])
        settled = np.array(s["settled"], float) >= 1.0
        ax.plot(x[ok], e[ok], "-", color=f"C{k}", label=f"{top:g} kg")
        ax.plot(x[ok & settled], e[ok & settled], "o", color=f"C{k}")
        ax.plot(x[ok & ~settled], e[ok & ~settled], "o", mfc="none", color=f"C{k}")
        ax.plot(x[~ok], np.full((~ok).sum(), 900.0 / 1.5**k), "X", color=f"C{k}", ms=7)
    p = arm.headline_payload_kg
    if p in arm.tracking["tuned"]:
        static = arm.tracking["tuned"][p]["settled_error_static_mm"]
        ax.plot(arm.masses_kg, static, "--", color="0.4", lw=1, label=f"{p:g} kg, fixed 15 rad/s")
    ax.axvline(arm.link3_mass_kg, color="0.5", ls=":", lw=1)
    ax.set(
        yscale="log",
        ylim=(0.5, 1500.0),
        xlim=(0.0, arm.link3_mass_kg * bw.factors[-1] * 1.05),
        xlabel=XLABEL,
        ylabel="settled error, closed loop [mm]",
        title=f"{arm.label}: payload's settled error at that servo",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7.5, loc="upper left")


def bandwidth_figure(r: Result):
    """bandwidth_vs_link3_mass.png: one row per arm, w and settled error side by side."""
    fig = arm_rows(r.arms, w_panel, error_panel, width_in=13.0, row_height_in=4.4)
    note = (
        "max_bandwidth: per design and payload range the largest w (the fastest drive's, "
        "up to its dashed ceiling, omega_R / r of the design's own resonance) whose closed "
        "loop (batch engine, pd_gravity_table, payload unmodelled)\n"
        "stays within every drive's limits without saturating.  X: no w >= 2 rad/s is "
        "feasible (one row per range).  Hollow: not settled at every stop.  Grey dotted: preset."
    )
    footnote(fig, note, y=0.005, fontsize=7.5, bottom=0.04)
    return fig
