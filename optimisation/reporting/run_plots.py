"""Static plots of simulation results and tool paths (PNG, matplotlib Agg).

Small pure functions: each takes data, writes one PNG and returns its Path.
Figures are built with ``matplotlib.figure.Figure`` directly (rendered by the
Agg canvas), so nothing touches pyplot's global state or needs a display.

Units: time s, joint angles deg (the plots) or rad (the data), torques N m,
power W, tool positions m in the data and mm for errors.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from design.arm import JOINT_NAMES
from optimisation.reporting.figures import save_figure

#: Figure sizes (inches): stacked three-panel plots, single-panel plots, path views.
STACKED_SIZE_IN = (8.0, 7.5)
SINGLE_SIZE_IN = (8.0, 4.0)
PATHS_SIZE_IN = (12.0, 5.5)

_JOINT_LABELS = tuple(f"{name} (θ{i + 1})" for i, name in enumerate(JOINT_NAMES))
_JOINT_COLOURS = ("tab:blue", "tab:orange", "tab:green")


def _run_label(result) -> str:
    """'controller, payload m kg (model p kg)' plus a failure note, for titles."""
    label = f"{result.controller}, payload {result.payload_kg:g} kg"
    if result.model_payload_kg != result.payload_kg:
        label += f" (model {result.model_payload_kg:g} kg)"
    if result.failed:
        label += " — FAILED"
    return label


def tool_error_mm(result) -> np.ndarray:
    """Cartesian tool-point error |p - p_ref| (mm) at each logged sample, shape (n,)."""
    return 1e3 * result.tool_error_m


def joint_power_W(result) -> np.ndarray:
    """Mechanical power each joint torque delivers, tau_i * omega_i (W), shape (n, 3).

    Uses the joint-side torques (``joint_torque_N_m`` = B u) and the joint
    velocities, so the row sums are the total actuator power into the arm.
    """
    return result.joint_torque_N_m * result.v_rad_per_s


def plot_joints(result, path: str | Path) -> Path:
    """Three stacked panels: theta_i (deg) and its reference vs time (s)."""
    fig = Figure(figsize=STACKED_SIZE_IN)
    axes = fig.subplots(3, 1, sharex=True)
    q, q_ref = np.degrees(result.q_rad), np.degrees(result.q_ref_rad)
    for j, ax in enumerate(axes):
        ax.plot(result.t_s, q_ref[:, j], "--", color="0.35", lw=1.2, label="reference")
        ax.plot(result.t_s, q[:, j], color=_JOINT_COLOURS[j], lw=1.5, label="simulated")
        ax.set_ylabel(f"θ{j + 1} (deg)")
        ax.set_title(_JOINT_LABELS[j], fontsize="medium", loc="left")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"Joint angles — {_run_label(result)}")
    return save_figure(fig, path, tight_layout=True)


def plot_tool_error(result, path: str | Path) -> Path:
    """Tool-point Cartesian error |p - p_ref| (mm) vs time (s), with its peak marked."""
    fig = Figure(figsize=SINGLE_SIZE_IN)
    ax = fig.subplots()
    err = tool_error_mm(result)
    ax.plot(result.t_s, err, color="tab:red", lw=1.5, label="|p − p_ref|")
    if err.size:
        k = int(np.argmax(err))
        ax.plot(result.t_s[k], err[k], "o", color="k", ms=5, label=f"peak {err[k]:.1f} mm")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tool error (mm)")
    ax.set_ylim(0.0, 1.3 * max(float(err.max()) if err.size else 0.0, 1.0))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize="small", ncol=2)
    ax.set_title(f"Tool-point error — {_run_label(result)}")
    return save_figure(fig, path, tight_layout=True)


def plot_torques(result, path: str | Path, *, torque_limits_N_m: Sequence[float]) -> Path:
    """Three stacked panels: motor torque u_i (N m) vs time (s), ±limit dashed.

    ``torque_limits_N_m`` are the drives' motor torque limits (waist, shoulder,
    elbow), e.g. ``[d.torque_limit_N_m for d in design.drives.as_tuple()]``.
    """
    limits = np.asarray(torque_limits_N_m, dtype=float)
    if limits.shape != (3,):
        raise ValueError(f"torque_limits_N_m needs 3 values, got shape {limits.shape}")
    fig = Figure(figsize=STACKED_SIZE_IN)
    axes = fig.subplots(3, 1, sharex=True)
    u = result.motor_torque_N_m
    for j, ax in enumerate(axes):
        ax.plot(result.t_s, u[:, j], color=_JOINT_COLOURS[j], lw=1.2, label="motor torque")
        ax.axhline(limits[j], ls="--", color="k", lw=1.0, label=f"limit ±{limits[j]:g} N m")
        ax.axhline(-limits[j], ls="--", color="k", lw=1.0)
        peak = float(np.max(np.abs(u[:, j]))) if u.size else 0.0
        span = 1.6 * max(limits[j], peak)  # headroom above the limit line for the legend
        ax.set_ylim(-span, span)
        ax.set_ylabel(f"u{j + 1} (N m)")
        ax.set_title(
            f"{_JOINT_LABELS[j]}: peak |u| {peak:.0f} N m ({100 * peak / limits[j]:.0f}% of limit)",
            fontsize="medium",
            loc="left",
        )
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize="small", ncol=2)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"Motor torques — {_run_label(result)}")
    return save_figure(fig, path, tight_layout=True)


def plot_power(result, path: str | Path) -> Path:
    """Per-joint mechanical power tau_i * omega_i (W) and their total vs time (s)."""
    power = joint_power_W(result)
    fig = Figure(figsize=SINGLE_SIZE_IN)
    ax = fig.subplots()
    # The total underneath, wide and pale, so a joint that carries most of it stays visible.
    ax.plot(result.t_s, power.sum(axis=1), color="k", alpha=0.3, lw=4.0, label="total")
    for j in range(3):
        ax.plot(result.t_s, power[:, j], color=_JOINT_COLOURS[j], lw=1.2, label=_JOINT_LABELS[j])
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("mechanical power (W)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small", ncol=2)
    ax.set_title(f"Joint power τ·ω — {_run_label(result)}")
    return save_figure(fig, path, tight_layout=True)


def plot_tool_paths(
    paths: Mapping[str, np.ndarray],
    path: str | Path,
    *,
    title: str = "Tool paths",
    setpoints: np.ndarray | None = None,
    setpoint_names: Sequence[str] | None = None,
) -> Path:
    """Tool paths (m), one line per entry of ``paths``: top view and side view.

    ``paths`` maps a label (a schedule, a gain set, ...) to tool positions in the
    world frame, shape (n, 3).  Left: top view, y vs x.  Right: side view,
    height z vs the radius sqrt(x^2 + y^2) from the waist axis.  ``setpoints``
    (k, 3) are marked on both views, labelled with ``setpoint_names`` if given.
    """
    if not paths:
        raise ValueError("plot_tool_paths needs at least one path")
    fig = Figure(figsize=PATHS_SIZE_IN)
    top, side = fig.subplots(1, 2)
    for i, (label, p) in enumerate(paths.items()):
        p = np.asarray(p, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"path {label!r} must be (n, 3), got shape {p.shape}")
        colour = f"C{i % 10}"
        top.plot(p[:, 0], p[:, 1], color=colour, lw=1.5, label=label)
        side.plot(np.hypot(p[:, 0], p[:, 1]), p[:, 2], color=colour, lw=1.5, label=label)
    if setpoints is not None:
        sp = np.atleast_2d(np.asarray(setpoints, dtype=float))
        names = list(setpoint_names) if setpoint_names is not None else [None] * len(sp)
        r = np.hypot(sp[:, 0], sp[:, 1])
        for ax, xs, ys in ((top, sp[:, 0], sp[:, 1]), (side, r, sp[:, 2])):
            ax.plot(xs, ys, "k*", ms=11, zorder=5, label="set-points")
            for x, y, name in zip(xs, ys, names):
                if name:
                    ax.annotate(
                        name,
                        (x, y),
                        xytext=(6, 6),
                        textcoords="offset points",
                        fontsize="small",
                    )
    top.plot(0.0, 0.0, "+", color="0.3", ms=12, mew=1.5, label="waist axis")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    top.set_title("Top view")
    top.set_aspect("equal", adjustable="datalim")
    side.set_xlabel("radius √(x² + y²) (m)")
    side.set_ylabel("z (m)")
    side.set_title("Side view (radius vs height)")
    side.set_aspect("equal", adjustable="datalim")
    for ax in (top, side):
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.suptitle(title)
    return save_figure(fig, path, tight_layout=True)
