"""Claim 7's step-command experiment: Figure 1's own mechanism beside the planned profile.

The paper's limited-sequence robot hands each joint servo its next set-point at once and
lets it run there: the ``step`` profile of models/trajectory.py (the reference jumps to
the set-point, zero reference velocity and acceleration; the move is given the
trapezoid's time before the dwell starts, so the step and planned cycles are equally
long).  Each joint's PD servo then runs into its drive's torque-speed envelope, and its
gain sets how fast it gets there: "different servo gains for X axis and Y axis will
cause different trajectories".  Beside it, the time-coordinated planned profile (the
analysis's ``profile`` on the ``simultaneous`` schedule: all joints start and arrive
together).  Both run in closed loop on the batch engine (models/batch/) under PD +
gravity table at each uniform bandwidth (tuned as the controllers tune one:
Kp = M_y w^2, damping ratio 1) and each unequal per-axis set.

Measures of one tool path (mm): its largest distance from the tool path of straight-line
joint interpolation (one-sided: how far the tool strays from the coordinated path, a
stalled servo's missing end aside), its distance from the Cartesian straight line (max),
its arrival error at the dwell's end, and whether every drive stayed within its limits
without saturating (models/drive_limits.within_limits; a step-commanded servo saturates
by design, so those numbers are labelled).  How much the path changes with gain: the
Hausdorff distance between the paths at neighbouring gains (the stiff end, the last
pair, is the headline: retuning a servo that already tracks) and at the unequal gains
against the highest uniform gain.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from models.batch.engine import Run, simulate_batch
from models.drive_limits import within_limits
from models.kinematics import tool_position
from models.trajectory import plan
from optimisation.analyses.coordinated_motion.paths import (
    SERVO,
    densified,
    hausdorff_m,
    line_deviation_mm,
    path_change_mm,
    per_joint_gains,
    point_to_polyline_m,
    uniform_gain,
)

KINDS = ("step", "planned")  # step commands; the time-coordinated planned profile


@dataclass(frozen=True, kw_only=True)
class CommandRun:
    """One arm, one kind of command (``step`` or ``planned``): the uniform gains and the
    unequal-gain sets (rad/s), their tool paths ((n, 3), m), and per run (the uniform
    gains', then the unequal sets') its distance from joint interpolation, its largest
    distance from the Cartesian straight line and its arrival error (mm) and whether the
    drives stayed within their limits; the path's change between neighbouring uniform
    gains, over all uniform gains, and of the unequal sets from the highest uniform gain
    (mm, Hausdorff)."""

    kind: str
    gains_rad_per_s: tuple[float, ...]
    mixed_gains_rad_per_s: tuple[tuple[float, float, float], ...]
    uniform_paths_m: tuple[np.ndarray, ...]
    mixed_paths_m: tuple[np.ndarray, ...]
    run_from_joint_interpolation_mm: tuple[float, ...]
    run_line_deviation_max_mm: tuple[float, ...]
    run_arrival_error_mm: tuple[float, ...]
    run_within_limits: tuple[bool, ...]
    neighbour_change_mm: tuple[float, ...]  # between gains i and i + 1
    path_change_with_gain_mm: float
    mixed_gains_path_change_mm: float

    def run_names(self) -> list[str]:
        """Each run's name in findings.json: ``w<gain>``, then ``mixed<i>``."""
        return [f"w{g:g}" for g in self.gains_rad_per_s] + [
            f"mixed{i}" for i in range(len(self.mixed_gains_rad_per_s))
        ]

    def uniform(self, gain_rad_per_s: float) -> int:
        """The run index of a uniform gain."""
        return self.gains_rad_per_s.index(gain_rad_per_s)

    @property
    def from_joint_interpolation_mm(self) -> tuple[float, ...]:
        """Per uniform gain: the distance from joint interpolation (mm)."""
        return self.run_from_joint_interpolation_mm[: len(self.gains_rad_per_s)]

    @property
    def within_limits(self) -> tuple[bool, ...]:
        """Per uniform gain: whether the drives stayed within their limits."""
        return self.run_within_limits[: len(self.gains_rad_per_s)]

    @property
    def stiff_path_change_mm(self) -> float:
        """The change between the two stiffest uniform gains (the last pair; 0 if one)."""
        return self.neighbour_change_mm[-1] if self.neighbour_change_mm else 0.0

    @property
    def runs_within_drive_limits(self) -> int:
        """How many of the runs stayed within the drives' limits."""
        return sum(self.run_within_limits)

    @property
    def runs(self) -> int:
        """How many runs (uniform gains and unequal sets)."""
        return len(self.run_within_limits)


def command_trajectory(move, kind: str, profile: str):
    """The move's trajectory: step commands, or the planned profile on the simultaneous
    schedule (coordinated in time)."""
    chosen = "step" if kind == "step" else profile
    return plan(move.design, move.task, schedule="simultaneous", profile=chosen)


def stray_mm(path: np.ndarray, line: np.ndarray) -> float:
    """The largest distance (mm) of the path's points from the polyline ``line``."""
    return 1e3 * float(point_to_polyline_m(densified(path), line).max())


def measured(move, run, what: str, p) -> tuple[float, float, float, bool]:
    """One run's distance from joint interpolation, from the straight line (max) and its
    arrival error (mm), and whether it stayed within the drives' limits; RuntimeError
    naming ``what`` if it failed."""
    if run.failed:
        raise RuntimeError(f"{what}: {run.reason}")
    path = run.tool_position_m
    arrival = np.linalg.norm(path[-1] - tool_position(move.design, move.q1_rad))
    return (
        stray_mm(path, move.joint_line_m),
        line_deviation_mm(path, move.p0_m, move.p1_m, p.arc_points)[0],
        1e3 * float(arrival),
        within_limits(move.design, run),
    )


def command_run(move, kind: str, p) -> CommandRun:
    """One arm, one kind: every uniform and unequal gain set in one batch."""
    tr = command_trajectory(move, kind, p.profile)
    gains = p.step_gains_rad_per_s
    settings = [uniform_gain(g) for g in gains]
    settings += [per_joint_gains(move.design, tr, w) for w in p.step_mixed_gains_rad_per_s]
    runs = simulate_batch(
        [Run(move.design, tr, p.payload_kg, controller_settings=s) for s in settings],
        controller=SERVO,
    )
    pre = f"{move.label}_{kind}"
    names = [f"{pre}_w{g:g}" for g in gains]
    names += [f"{pre}_mixed{i}" for i in range(len(p.step_mixed_gains_rad_per_s))]
    stray, line, arrival, ok = zip(*(measured(move, r, k, p) for r, k in zip(runs, names)))
    paths = [r.tool_position_m for r in runs]
    uniform, mixed = paths[: len(gains)], paths[len(gains) :]
    top = uniform[int(np.argmax(gains))]
    return CommandRun(
        kind=kind,
        gains_rad_per_s=tuple(gains),
        mixed_gains_rad_per_s=tuple(p.step_mixed_gains_rad_per_s),
        uniform_paths_m=tuple(uniform),
        mixed_paths_m=tuple(mixed),
        run_from_joint_interpolation_mm=stray,
        run_line_deviation_max_mm=line,
        run_arrival_error_mm=arrival,
        run_within_limits=ok,
        neighbour_change_mm=tuple(1e3 * hausdorff_m(a, b) for a, b in itertools.pairwise(uniform)),
        path_change_with_gain_mm=path_change_mm(dict(zip(gains, uniform))),
        mixed_gains_path_change_mm=max((1e3 * hausdorff_m(m, top) for m in mixed), default=0.0),
    )


def command_runs(move, p) -> tuple[CommandRun, ...]:
    """Both kinds (KINDS order) for one arm."""
    return tuple(command_run(move, kind, p) for kind in KINDS)


# --- Figure -----------------------------------------------------------------------------


def draw_arm_row(axes, arm, runs: tuple[CommandRun, ...], p) -> None:
    """One arm's row: top views of the step and planned paths, the distance from joint
    interpolation against gain, the change between neighbouring gains."""
    from matplotlib import colormaps

    gains = p.step_gains_rad_per_s
    colours = colormaps["viridis"](np.linspace(0.0, 0.85, len(gains)))
    move = arm.move
    for ax, run in zip(axes[:2], runs):
        ax.plot(*move.joint_line_m[:, :2].T, ":", color="0.45", lw=1.5, label="joint interp.")
        for g, c, path in zip(gains, colours, run.uniform_paths_m):
            ax.plot(*path[:, :2].T, color=c, lw=1.1, label=f"{g:g} rad/s")
        for w, path in zip(p.step_mixed_gains_rad_per_s, run.mixed_paths_m):
            ax.plot(*path[:, :2].T, "-.", lw=0.9, label="/".join(f"{x:g}" for x in w))
        ax.plot(*np.stack([move.p0_m, move.p1_m])[:, :2].T, "ks", ms=5)
        ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]")
        ax.set_title(f"{move.label}: {run.kind} commands, top view", fontsize=9)
        ax.legend(fontsize=6)
    for run, style in zip(runs, ("-", "--")):
        axes[2].plot(gains, run.from_joint_interpolation_mm, style, marker="o", label=run.kind)
        mids = np.sqrt(np.multiply(gains[:-1], gains[1:]))
        axes[3].plot(mids, run.neighbour_change_mm, style, marker="o", label=run.kind)
        bad = [g for g, ok in zip(gains, run.within_limits) if not ok]
        out = [d for d, ok in zip(run.from_joint_interpolation_mm, run.within_limits) if not ok]
        axes[2].plot(bad, out, "rx", ms=8)
    axes[2].set(xlabel="servo bandwidth [rad/s]", ylabel="max distance [mm]")
    axes[2].set_title("from the joint-interpolated path (x: saturated)", fontsize=9)
    axes[3].set(xlabel="servo bandwidth [rad/s]", ylabel="Hausdorff distance [mm]")
    axes[3].set_title("path change between neighbouring gains", fontsize=9)
    for ax in axes[2:]:
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=7)


def step_figure(arms, runs_per_arm, p):
    """step_commands.png: one row per arm."""
    from matplotlib.figure import Figure

    from optimisation.reporting.figures import footnote, lay_out

    fig = Figure(figsize=(17, 4.6 * len(arms)))
    axes = fig.subplots(len(arms), 4, squeeze=False)
    for row, arm, runs in zip(axes, arms, runs_per_arm):
        draw_arm_row(row, arm, runs, p)
    footnote(
        fig,
        "Step: each servo handed its set-point at once (PD + gravity table, the move given "
        "the trapezoid's time); planned: the time-coordinated (simultaneous) "
        f"{p.profile}.  Dash-dot: unequal waist/shoulder/elbow gains [rad/s].",
        bottom=0.02,
    )
    # Laid out a second time, the note's margin doubled: the top views' equal aspect makes
    # the layout depend on where the first one left their panels.
    lay_out(fig, rect=(0, 0.04, 1, 1))
    return fig
