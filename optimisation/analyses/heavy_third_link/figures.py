"""Claim 2's figures under the two fixed tunings (error, power and energy, the tube's
deflection) and the CSV files beside them."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from optimisation.analyses.heavy_third_link.result import ArmResult, Result


import numpy as np

from optimisation.analyses.heavy_third_link.bandwidth_figure import bandwidth_figure
from optimisation.analyses.heavy_third_link.relative_figure import relative_figure
from optimisation.analyses.heavy_third_link.runs import GAINS
from optimisation.reporting.figures import footnote, lay_out, save_figure
from optimisation.results.files import write_csv

XLABEL = "link-3 mass (counterweight re-balanced) [kg]"


def split_line(ax, x, y, limit, colour, label=None):
    """Plot y(x) solid up to ``limit`` (the drive-limit mass) and dotted beyond it."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    inside = x <= (limit if limit is not None else -np.inf) + 1e-9
    ax.plot(x[inside], y[inside], "-", color=colour, label=label)
    k = max(int(inside.sum()) - 1, 0)
    ax.plot(x[k:], y[k:], ":", color=colour, lw=1.2, alpha=0.8)


def error_legend(payloads):
    """Legend handles of the error figure: one colour per payload, one marker per kind."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=f"C{k}", label=f"{p:g} kg") for k, p in enumerate(payloads)]
    return [
        *handles,
        Line2D([], [], color="0.3", label="settled, static (dotted: beyond drive limits)"),
        Line2D([], [], color="0.3", marker="o", ls="", label="settled, closed loop"),
        Line2D([], [], color="0.3", marker="^", ls=":", label="max along task, closed loop"),
        Line2D([], [], color="k", marker="x", ls="", label="torque saturated"),
        Line2D([], [], color="0.3", marker="X", ls="", label="run failed (> 1 m)"),
    ]


def power_legend(payloads):
    """Legend handles of the power figure: one colour per payload, one marker per kind."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=f"C{k}", label=f"{p:g} kg") for k, p in enumerate(payloads)]
    return [
        *handles,
        Line2D([], [], color="0.3", label="inverse dynamics (dotted: beyond limits)"),
        Line2D([], [], color="0.3", marker="o", ls="", label="closed loop, tuned gains"),
        Line2D(
            [], [], color="0.3", marker="s", mfc="none", ls="", label="closed loop, fixed gains"
        ),
        Line2D([], [], color="k", marker="x", ls="", label="torque saturated"),
    ]


def mark_limits(ax, arm: ArmResult, p: float, colour: str) -> None:
    """A dashed vertical at payload ``p``'s drive-limit mass, if it is inside the sweep."""
    lim = arm.drive_limit_kg[p]
    if lim is not None and lim < arm.masses_kg[-1]:
        ax.axvline(lim, color=colour, ls="--", lw=0.8, alpha=0.7)


def error_series(ax, arm: ArmResult, g: str, p: float, colour: str) -> None:
    """One payload's errors (mm) against link-3 mass: static settled error (p > 0; the
    empty gripper's is the table's alone, ~0.04 mm), closed-loop settled error and max
    error along the task, saturated and failed runs."""
    if p > 0:
        lim = arm.drive_limit_kg[p]
        split_line(ax, arm.masses_kg, arm.tracking[g][p]["settled_error_static_mm"], lim, colour)
    series = arm.loop[g][p]
    x = arm.loop_masses_kg
    failed = np.array(series["failed"])
    sat = np.array(series["saturated"])
    ok = ~failed
    settled = np.array(series["settled_error_max_mm"], float)
    track = np.array(series["tool_error_max_mm"], float)
    if p > 0:
        ax.plot(x[ok], settled[ok], "o", color=colour, ms=5)
    ax.plot(x[ok], track[ok], "^:", color=colour, ms=5, lw=1)
    ax.plot(x[sat], track[sat], "kx", ms=7)
    if failed.any():
        ax.plot(x[failed], np.full(failed.sum(), 1000.0), "X", color=colour)
    mark_limits(ax, arm, p, colour)


def error_panel(ax, arm: ArmResult, g: str, *, legend: bool) -> None:
    """Tool error against link-3 mass, every payload, one tuning."""
    for k, p in enumerate(arm.payloads_kg):
        error_series(ax, arm, g, p, f"C{k}")
    ax.axvline(arm.link3_mass_kg, color="0.5", ls=":", lw=1)
    rule = " (Kp = M omega^2 per design)" if g == "tuned" else " (base design's Kp, Kd)"
    ax.set(
        yscale="log",
        ylim=(2.0, 1500.0),
        xlabel=XLABEL,
        ylabel="tool error [mm]",
        title=f"{arm.label}: {g} gains" + rule,
    )
    ax.grid(True, which="both", alpha=0.3)
    if legend:
        ax.legend(
            handles=error_legend(arm.payloads_kg),
            fontsize=7.5,
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
        )


def power_series(ax, arm: ArmResult, key: str, p: float, colour: str) -> None:
    """One payload's ``key`` (peak power, W, or energy per cycle, J) against link-3 mass:
    perfect tracking as a line, closed-loop runs as markers."""
    lim = arm.drive_limit_kg[p]
    split_line(ax, arm.masses_kg, arm.tracking["tuned"][p][key], lim, colour, label=f"{p:g} kg")
    x = arm.loop_masses_kg
    for g, marker in (("tuned", "o"), ("fixed", "s")):
        y = np.array(arm.loop[g][p][key], float)
        ok = ~np.array(arm.loop[g][p]["failed"])
        sat = np.array(arm.loop[g][p]["saturated"])
        mfc = "none" if g == "fixed" else colour
        ax.plot(x[ok], y[ok], marker, color=colour, mfc=mfc, ms=5)
        ax.plot(x[sat], y[sat], "kx", ms=7)
    mark_limits(ax, arm, p, colour)


def power_panel(ax, arm: ArmResult, key: str, ylabel: str, *, legend: bool) -> None:
    """Peak power or energy per cycle against link-3 mass, every payload."""
    for k, p in enumerate(arm.payloads_kg):
        power_series(ax, arm, key, p, f"C{k}")
    ax.axvline(arm.link3_mass_kg, color="0.5", ls=":", lw=1)
    ax.set(xlabel=XLABEL, ylabel=ylabel, title=f"{arm.label}: {ylabel.split(' [')[0]}")
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(
            handles=power_legend(arm.payloads_kg),
            fontsize=7.5,
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
        )


def add_note(fig) -> None:
    """The footnote of the error and power figures, and the layout around it."""
    note = (
        "Payload unknown to the controller (model_payload none); counterweight re-balanced "
        "for the empty gripper at every mass.  Dashed verticals: heaviest link whose\n"
        "perfect-tracking torques stay within the drives' limits, per payload (colour); grey "
        "dotted: the preset's link-3 mass."
    )
    footnote(fig, note, y=0.005, fontsize=7.5, bottom=0.035)


def error_figure(r: Result):
    """error_vs_link3_mass.png: one row per arm, tuned and fixed gains side by side."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13.5, 4.2 * len(r.arms)))
    axes = fig.subplots(len(r.arms), 2, squeeze=False)
    for i, arm in enumerate(r.arms):
        for c, g in enumerate(GAINS):
            error_panel(axes[i, c], arm, g, legend=c == 1)
    add_note(fig)
    return fig


def power_figure(r: Result):
    """power_energy_vs_link3_mass.png: one row per arm, peak power and energy per cycle."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13.5, 4.2 * len(r.arms)))
    axes = fig.subplots(len(r.arms), 2, squeeze=False)
    panels = (
        ("peak_total_power_W", "peak total power [W]"),
        ("energy_per_cycle_J", "energy per cycle [J]"),
    )
    for i, arm in enumerate(r.arms):
        for c, (key, ylabel) in enumerate(panels):
            power_panel(axes[i, c], arm, key, ylabel, legend=c == 1)
    add_note(fig)
    return fig


def deflection_figure(r: Result):
    """deflection_vs_link3_mass.png: the payload's tube deflection (mm) against link-3
    mass, denser tube against bigger tube, for the arms with a tube."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5, 4.4))
    ax = fig.subplots()
    for arm in (arm for arm in r.arms if arm.has_tube):
        for k, p in enumerate(arm.payloads_kg):
            if p == 0:
                continue
            ax.plot(
                arm.masses_kg,
                arm.tracking["tuned"][p]["payload_deflection_max_mm"],
                "-",
                color=f"C{k}",
                label=f"{arm.label}, {p:g} kg, denser tube (same section)",
            )
            ax.plot(
                arm.masses_kg,
                arm.deflection_bigger_tube_mm[p],
                "--",
                color=f"C{k}",
                label=f"{arm.label}, {p:g} kg, bigger tube (section x sqrt(mass ratio))",
            )
        ax.axvline(arm.link3_mass_kg, color="0.5", ls=":", lw=1)
    ax.set(
        xlabel=XLABEL,
        ylabel="payload deflection of the tool [mm]",
        title="Structural deflection under the payload",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    lay_out(fig)
    return fig


def csv_header(rows) -> list[str]:
    """Every key of ``rows``, in order of first appearance."""
    return list(dict.fromkeys(k for row in rows for k in row))


def figures(r: Result, out_dir: Path) -> list[Path]:
    """error_vs_link3_mass.png, power_energy_vs_link3_mass.png, (arms with a tube)
    deflection_vs_link3_mass.png, bandwidth_vs_link3_mass.png (max_bandwidth) and
    relative_change_vs_link3_mass.png; sweep.csv, closed_loop.csv, bandwidth.csv and
    relative_change.csv beside them."""
    paths = [
        save_figure(error_figure(r), out_dir / "error_vs_link3_mass.png"),
        save_figure(power_figure(r), out_dir / "power_energy_vs_link3_mass.png"),
    ]
    if any(arm.has_tube for arm in r.arms):
        paths.append(save_figure(deflection_figure(r), out_dir / "deflection_vs_link3_mass.png"))
    paths.append(save_figure(bandwidth_figure(r), out_dir / "bandwidth_vs_link3_mass.png"))
    paths.append(save_figure(relative_figure(r), out_dir / "relative_change_vs_link3_mass.png"))
    for name, attr in (
        ("sweep.csv", "sweep_rows"),
        ("closed_loop.csv", "loop_rows"),
        ("relative_change.csv", "relative_rows"),
    ):
        rows = [row for arm in r.arms for row in getattr(arm, attr)]
        write_csv(out_dir / name, rows, csv_header(rows))
    rows = [row for arm in r.arms for row in arm.bandwidth.rows]
    write_csv(out_dir / "bandwidth.csv", rows, csv_header(rows))
    return paths
