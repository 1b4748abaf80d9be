"""Claim 7 (paper, sections 1-2 and Figure 1): a limited-sequence robot's independent joint
servos move point to point "uncoordinated in the sense that the trajectory between
set-point is not controlled.  Further, as the individual servo gains are adjusted, the
path described in space changes"; coordinated motion follows a controlled, predictable
path (a straight line only with the Cartesian transformation; "not a straight line ...
though it is predictable" without it).

Method.  One move of the machining cell (``move``: two set-points of the preset's task,
dwelling ``settle_s`` at the second) is planned with the ``uncoordinated`` schedule (each
joint its own fastest profile from the same start) and the ``simultaneous`` one (all
joints start and arrive together: coordinated in time), and run in closed loop with the
paper's independent PD servos plus gravity table (pd_gravity_table, ``payload_kg``) at
each uniform servo bandwidth in ``gains_rad_per_s``.  For every tool path: its
distance from the Cartesian straight line between the set-points (max, and RMS over the
path's arc length, mm), its Hausdorff distance from the schedule's own reference path
and from the tool path of straight-line joint interpolation (the coordinated path
without the Cartesian transformation), and how much the path changes with gain: the
largest Hausdorff distance between the paths at two gains.  Three further tests of "as
the servo gains are adjusted, the path changes": (1) the same gains under a model-based
controller (``comparison_controller``, computed torque), which separates the servo
lag from the reference path; (2) unequal gains per joint (``mixed_gains_rad_per_s``,
waist/shoulder/elbow natural frequencies, the X-axis/Y-axis case of Figure 1), compared
with the path at the highest uniform gain; (3) the operator's per-joint speed setting:
the waist's speed limit x k and acceleration limit x k^2 (``waist_limit_scales``), which
moves the uncoordinated reference path, compared with the nominal reference path.  A
waist-only move (shoulder and elbow told to stay) at the same gains shows where the gain
dependence comes from: any arm-joint error there is the coupling torques' work.  Beside
it, Figure 1's own mechanism (step.py): step commands, each servo
handed its set-point at once, against the time-coordinated planned profile, at uniform
gains (``step_gains_rad_per_s``) and unequal stiff ones (``step_mixed_gains_rad_per_s``),
on the batch engine, each run labelled within its drive limits or not.

Structure.  ``compute`` runs one arm at a time (``arm_run``): the move's geometry
(``arm_move``), then each schedule (``schedule_run``: the gain sweep, the unequal gains,
the waist's speed setting), then the waist-only move; the path geometry (distances from a
line, Hausdorff distances) is in small pure helpers at the top.  ``figures`` draws one
figure per helper (tool paths per arm, deviation against gain, path sensitivity) and
``verdict`` reads the numbers alone.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from design.arm import JOINT_NAMES
from design.task import Task
from models.kinematics import tool_position
from models.simulation import SimulationResult, simulate
from models.trajectory import plan, setpoint_joints
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.coordinated_motion.paths import (
    SERVO,
    hausdorff_m,
    line_deviation_mm,
    move_task,
    path_change_mm,
    per_joint_gains,
    reference_path,
    uniform_gain,
    waist_scaled,
)
from optimisation.analyses.coordinated_motion.result import (
    ArmRun,
    Move,
    Parameters,
    Result,
    ScheduleRun,
    WaistOnly,
)
from optimisation.analyses.coordinated_motion.step import command_runs, step_figure
from optimisation.reporting.figures import footnote, lay_out, save_figure

SCHEDULES = ("uncoordinated", "simultaneous")
STYLE = {"uncoordinated": "-", "simultaneous": "--"}
MIXED_COLOURS = ("tab:orange", "tab:pink", "tab:brown")
ARM_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple")


# --- Parameters and result --------------------------------------------------------------


# --- Computation ------------------------------------------------------------------------


def closed_loop(move: Move, trajectory, controller: str, p: Parameters, settings, what: str):
    """One closed-loop run of ``trajectory`` on the move's arm -> SimulationResult;
    RuntimeError naming ``what`` if it fails."""
    r: SimulationResult = simulate(
        design=move.design,
        trajectory=trajectory,
        controller=controller,
        payload_kg=p.payload_kg,
        controller_settings=settings,
    )
    if r.failed:
        raise RuntimeError(f"{what}: {r.reason}")
    return r


def arm_move(label: str, design, full_task: Task, p: Parameters) -> Move:
    """The move of ``p.move`` on one arm, with its set-points and joint-interpolated path."""
    task = move_task(full_task, p.move, p.settle_s)
    q0, q1 = setpoint_joints(design, task)
    p0, p1 = tool_position(design, q0), tool_position(design, q1)
    joint_line = tool_position(design, q0 + np.linspace(0, 1, 801)[:, None] * (q1 - q0))
    return Move(label, design, task, q0, q1, p0, p1, joint_line)


def gain_sweep(move: Move, tr, ref: np.ndarray, schedule: str, p: Parameters):
    """The planned move ``tr`` in closed loop at each uniform gain, under PD + gravity
    table and the comparison controller: ({gain: PD tool path}, {gain: comparison tool
    path}, per-gain curves (line max, line RMS, PD from plan, comparison from plan, PD from
    joint interpolation; mm))."""
    other = p.comparison_controller
    paths, ct_paths = {}, {}
    curves: tuple[list, ...] = ([], [], [], [], [])
    for g in p.gains_rad_per_s:
        for ctrl, store in ((SERVO, paths), (other, ct_paths)):
            what = f"{move.label} {schedule} {ctrl} {g:g} rad/s"
            store[g] = closed_loop(move, tr, ctrl, p, uniform_gain(g), what).tool_position_m
        path = paths[g]
        m, s = line_deviation_mm(path, move.p0_m, move.p1_m, p.arc_points)
        h = 1e3 * hausdorff_m(path, ref)
        hc = 1e3 * hausdorff_m(ct_paths[g], ref)
        hj = 1e3 * hausdorff_m(path, move.joint_line_m)
        for curve, x in zip(curves, (m, s, h, hc, hj), strict=True):
            curve.append(x)
    return paths, ct_paths, curves


def mixed_gain_paths(move: Move, tr, top_path: np.ndarray, schedule: str, p: Parameters):
    """Unequal gains per joint (Figure 1's X/Y case) under PD + gravity table: each set's
    tool path (m), its Hausdorff distance from ``top_path`` (the highest uniform gain's)
    and its largest distance from the straight line (mm)."""
    out, change, line = [], [], []
    for w in p.mixed_gains_rad_per_s:
        settings = per_joint_gains(move.design, tr, w)
        what = f"{move.label} {schedule} gains {w}"
        path = closed_loop(move, tr, SERVO, p, settings, what).tool_position_m
        change.append(1e3 * hausdorff_m(path, top_path))
        line.append(line_deviation_mm(path, move.p0_m, move.p1_m, p.arc_points)[0])
        out.append(path)
    return out, change, line


def waist_setting_change_mm(move: Move, schedule: str, ref: np.ndarray, p: Parameters) -> float:
    """The operator's speed setting of one joint moves the planned path itself: the largest
    Hausdorff distance (mm) of the plan with the waist k times as fast from ``ref``."""
    setting = [
        1e3
        * hausdorff_m(
            reference_path(
                move.design,
                plan(waist_scaled(move.design, k), move.task, schedule=schedule, profile=p.profile),
            ),
            ref,
        )
        for k in p.waist_limit_scales
    ]
    return max(setting, default=0.0)


def schedule_run(move: Move, schedule: str, p: Parameters) -> ScheduleRun:
    """One arm, one schedule: the plan against the straight line and joint interpolation,
    the gain sweep, the unequal gains and the waist's speed setting."""
    tr = plan(move.design, move.task, schedule=schedule, profile=p.profile)
    ref = reference_path(move.design, tr)
    rmax, rrms = line_deviation_mm(ref, move.p0_m, move.p1_m, p.arc_points)
    paths, ct_paths, curves = gain_sweep(move, tr, ref, schedule, p)
    top = paths[max(p.gains_rad_per_s)]
    mixed, mixed_change, mixed_line = mixed_gain_paths(move, tr, top, schedule, p)
    line_max, line_rms, from_ref, ct_from_ref, from_joint = (tuple(c) for c in curves)
    return ScheduleRun(
        schedule=schedule,
        move_time_s=tr.stops[0].t_arrive_s,
        reference_m=ref,
        pd_paths_m=tuple(paths[g] for g in p.gains_rad_per_s),
        mixed_paths_m=tuple(mixed),
        reference_line_deviation_max_mm=rmax,
        reference_line_deviation_rms_mm=rrms,
        reference_from_joint_interpolation_mm=1e3 * hausdorff_m(ref, move.joint_line_m),
        line_max_mm=line_max,
        line_rms_mm=line_rms,
        from_reference_mm=from_ref,
        comparison_from_reference_mm=ct_from_ref,
        from_joint_interpolation_mm=from_joint,
        path_change_with_gain_mm=path_change_mm(paths),
        comparison_path_change_with_gain_mm=path_change_mm(ct_paths),
        mixed_gains_rad_per_s=tuple(p.mixed_gains_rad_per_s),
        mixed_from_uniform_mm=tuple(mixed_change),
        mixed_line_deviation_max_mm=tuple(mixed_line),
        waist_setting_path_change_mm=waist_setting_change_mm(move, schedule, ref, p),
    )


def waist_only_task(move: Move) -> Task:
    """The move of the waist alone: shoulder and elbow told to stay at their start."""
    q0, q1 = move.q0_rad, move.q1_rad
    return Task(
        name="waist only",
        setpoints=(
            replace(move.task.setpoints[0], position_m=None, joints_rad=tuple(map(float, q0))),
            replace(
                move.task.setpoints[1],
                position_m=None,
                joints_rad=(float(q1[0]), float(q0[1]), float(q0[2])),
            ),
        ),
        cyclic=False,
    )


def waist_only_move(move: Move, p: Parameters) -> WaistOnly:
    """Where the gain dependence comes from: the waist alone moves, so any arm-joint error
    (rad) is the coupling torques' work; its path's change with gain (mm); the waist's
    dead band at the lowest step-command gain (rad)."""
    tr = plan(move.design, waist_only_task(move), schedule="simultaneous", profile=p.profile)
    ref = reference_path(move.design, tr)
    waist_paths, arm_error, from_ref = {}, [], []
    for g in p.gains_rad_per_s:
        what = f"{move.label} waist-only move {g:g} rad/s"
        r = closed_loop(move, tr, SERVO, p, uniform_gain(g), what)
        waist_paths[g] = r.tool_position_m
        arm_error.append(float(np.abs(r.q_ref_rad - r.q_rad)[:, 1:].max()))
        from_ref.append(1e3 * hausdorff_m(r.tool_position_m, ref))
    g = min(p.step_gains_rad_per_s)
    kp = per_joint_gains(move.design, tr, (g, g, g)).kp_N_m_per_rad[0]
    friction = move.design.drives.waist.coulomb_friction_N_m
    return WaistOnly(
        gains_rad_per_s=tuple(p.gains_rad_per_s),
        arm_joint_error_max_rad=tuple(arm_error),
        from_reference_mm=tuple(from_ref),
        path_change_with_gain_mm=path_change_mm(waist_paths),
        stall_band_gain_rad_per_s=g,
        # The waist's dead band: where its Coulomb friction outweighs the servo's pull Kp e.
        stall_band_rad=friction / kp,
    )


def arm_run(label: str, design, full_task: Task, p: Parameters) -> ArmRun:
    """One arm: the move's length and joint interpolation, both schedules, the waist-only
    move, the step-command experiment."""
    move = arm_move(label, design, full_task, p)
    dev = line_deviation_mm(move.joint_line_m, move.p0_m, move.p1_m, p.arc_points)
    return ArmRun(
        move=move,
        move_length_mm=1e3 * float(np.linalg.norm(move.p1_m - move.p0_m)),
        joint_interpolation_line_deviation_max_mm=dev[0],
        schedules=tuple(schedule_run(move, s, p) for s in SCHEDULES),
        waist_only=waist_only_move(move, p),
        commands=command_runs(move, p),
    )


def compute(a, p: Parameters) -> Result:
    """Every arm's runs and the headline numbers.  ValueError for a ``step`` profile: the
    planned profile is the one the step commands are compared with."""
    if p.profile == "step":
        raise ValueError("parameters.profile: step commands run beside the planned profile")
    arms = tuple(arm_run(label, design, task, p) for label, design, task in a.arms)
    return Result(parameters=p, arms=arms)


# --- Figures ----------------------------------------------------------------------------


def controller_name(controller: str) -> str:
    """The controller's name as text ("computed_torque" -> "computed torque")."""
    return controller.replace("_", " ")


def draw_schedule_paths(top, sv, move: Move, s: ScheduleRun, p: Parameters, gain_colours):
    """One schedule's tool paths on its top view (x, y) and side view axes."""
    ref = s.reference_m
    for ax, (x, y) in ((top, (ref[:, 0], ref[:, 1])), (sv, move.side_view(ref))):
        ax.plot(x, y, "k--", lw=1.3, label="reference (planned)")
    top.plot(*move.joint_line_m[:, :2].T, ":", color="0.45", lw=1.3, label="joint interpolation")
    sv.plot(*move.side_view(move.joint_line_m), ":", color="0.45", lw=1.3)
    line = np.stack([move.p0_m, move.p1_m])
    top.plot(*line[:, :2].T, "r-", lw=2.0, alpha=0.6, label="Cartesian straight line")
    sv.plot(*move.side_view(line), "r-", lw=2.0, alpha=0.6)
    for g, c, path in zip(p.gains_rad_per_s, gain_colours, s.pd_paths_m, strict=True):
        top.plot(*path[:, :2].T, color=c, lw=1.2, label=f"closed loop, {g:g} rad/s")
        sv.plot(*move.side_view(path), color=c, lw=1.2)
    joints = "/".join(JOINT_NAMES)
    for i, (w, path) in enumerate(zip(p.mixed_gains_rad_per_s, s.mixed_paths_m, strict=True)):
        wl = "/".join(f"{x:g}" for x in w)
        mc = MIXED_COLOURS[i % len(MIXED_COLOURS)]
        top.plot(*path[:, :2].T, "-.", color=mc, lw=1.1, label=f"closed loop, {joints} {wl} rad/s")
        sv.plot(*move.side_view(path), "-.", color=mc, lw=1.1)
    top.plot(*line[:, :2].T, "ks", ms=6)
    sv.plot(*move.side_view(line), "ks", ms=6)
    title = f"{move.label}, {s.schedule}"
    top.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title=f"{title}: top view")
    sv.set(
        xlabel="horizontal distance along the straight line [m]",
        ylabel="height z [m]",
        title=f"{title}: side view",
    )


def tool_paths_figure(arm: ArmRun, p: Parameters):
    """tool_paths_LABEL.png: top and side view of every tool path, one row per schedule."""
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    gain_colours = colormaps["viridis"](np.linspace(0.0, 0.85, len(p.gains_rad_per_s)))
    fig = Figure(figsize=(13, 10))
    axes = fig.subplots(2, 2, width_ratios=(1, 1.6))
    for row, s in enumerate(arm.schedules):
        draw_schedule_paths(axes[row, 0], axes[row, 1], arm.move, s, p, gain_colours)
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="lower center", ncol=4, fontsize=8)
    fig.suptitle(
        f"{arm.move.label}: tool paths {p.move[0]} -> {p.move[1]} (PD + gravity table, "
        f"{p.payload_kg:g} kg payload); squares: the set-points"
    )
    lay_out(fig, rect=(0, 0.07, 1, 1))
    return fig


def plot_deviation_curves(ax_d, r: Result) -> None:
    """Each arm's and schedule's distances against gain on the three axes."""
    gains, other = r.parameters.gains_rad_per_s, controller_name(r.parameters.comparison_controller)
    for arm_i, arm in enumerate(r.arms):
        colour = ARM_COLOURS[arm_i % len(ARM_COLOURS)]
        for s in arm.schedules:
            name = f"{arm.move.label}, {s.schedule}"
            style = dict(color=colour, marker="o")
            ax_d[0].plot(gains, s.line_max_mm, STYLE[s.schedule], **style, label=name)
            ax_d[1].plot(gains, s.line_rms_mm, STYLE[s.schedule], **style, label=name)
            ax_d[2].plot(
                gains,
                s.from_reference_mm,
                STYLE[s.schedule],
                **style,
                label=f"{name}, PD + gravity table",
            )
            ax_d[2].plot(
                gains,
                s.comparison_from_reference_mm,
                STYLE[s.schedule],
                color=colour,
                marker="x",
                alpha=0.5,
                label=f"{name}, {other}",
            )


def deviation_figure(r: Result):
    """deviation_vs_gain.png: distance from the straight line (max, RMS) and from the
    planned path against the servo bandwidth."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    p = r.parameters
    fig = Figure(figsize=(15, 4.6))
    ax_d = fig.subplots(1, 3)
    plot_deviation_curves(ax_d, r)
    x = "servo bandwidth [rad/s]"
    ax_d[0].set(xlabel=x, ylabel="max distance from straight line [mm]", xscale="log")
    ax_d[0].set(title="Deviation from the Cartesian line (max)")
    ax_d[1].set(xlabel=x, ylabel="RMS distance over arc length [mm]", xscale="log")
    ax_d[1].set(title="Deviation from the Cartesian line (RMS)")
    ax_d[2].set(xlabel=x, ylabel="Hausdorff distance [mm]", xscale="log")
    ax_d[2].set(title="Closed-loop path vs its planned path")
    for ax in ax_d:
        ax.set_xticks(p.gains_rad_per_s, [f"{g:g}" for g in p.gains_rad_per_s])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(bottom=0)
    ax_d[0].legend(fontsize=7)
    ax_d[2].legend(fontsize=6)
    footnote(
        fig,
        f"Move {p.move[0]} -> {p.move[1]}; solid: uncoordinated, dashed: simultaneous.  "
        "Right: the Hausdorff distance of the closed-loop tool path from the planned one; "
        f"x: {controller_name(p.comparison_controller)} at the same bandwidth.",
        bottom=0.04,
    )
    return fig


def draw_sensitivity_bars(ax, label: str, r: Result) -> None:
    """One arm's bars: how much the path moves under each change, per schedule (mm)."""
    other = r.parameters.comparison_controller
    kinds = [
        ("path_change_with_gain_mm", "uniform gain\n(PD)"),
        ("comparison_path_change_with_gain_mm", f"uniform gain\n({controller_name(other)})"),
        ("mixed_gains_path_change_mm", "unequal gains\n(PD)"),
        ("waist_setting_path_change_mm", "waist speed\nsetting (plan)"),
        ("reference_from_joint_interpolation_mm", "plan vs joint\ninterpolation"),
    ]
    x = np.arange(len(kinds))
    arm = r.arm(label)
    for i, schedule in enumerate(SCHEDULES):
        run = arm.schedule(schedule)
        ax.bar(
            x + (i - 0.5) * 0.38,
            [getattr(run, k) for k, _ in kinds],
            0.38,
            label=schedule,
            color=("tab:red", "tab:green")[i],
        )
    ax.set_xticks(x, [t for _, t in kinds], fontsize=7)
    ax.set(
        ylabel="Hausdorff distance between paths [mm]",
        title=f"{label}: how much the path moves",
    )
    ax.legend(fontsize=8)


def sensitivity_figure(r: Result):
    """path_sensitivity.png: one bar chart per arm."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.4))
    ax_c = fig.subplots(1, len(r.arms), squeeze=False)[0]
    for ax, label in zip(ax_c, r.labels, strict=True):
        draw_sensitivity_bars(ax, label, r)
    footnote(
        fig,
        "Hausdorff distances: the largest gap between paths at different uniform gains, "
        "between unequal and uniform gains, between plans at other waist speed settings, and "
        "between the plan and straight-line joint interpolation.",
        bottom=0.04,
    )
    return fig


def figures(r: Result, out_dir: Path) -> list[Path]:
    """tool_paths_LABEL.png per arm, deviation_vs_gain.png, path_sensitivity.png,
    step_commands.png."""
    paths = [
        save_figure(
            tool_paths_figure(arm, r.parameters), out_dir / f"tool_paths_{arm.move.label}.png"
        )
        for arm in r.arms
    ]
    paths.append(save_figure(deviation_figure(r), out_dir / "deviation_vs_gain.png"))
    paths.append(save_figure(sensitivity_figure(r), out_dir / "path_sensitivity.png"))
    fig = step_figure(r.arms, [arm.commands for arm in r.arms], r.parameters)
    paths.append(save_figure(fig, out_dir / "step_commands.png"))
    return paths


# --- Verdict ----------------------------------------------------------------------------


def each_arm(r: Result, get, fmt: str = "{:.0f}") -> str:
    """``get(arm)`` of every arm, "a / b"."""
    return " / ".join(fmt.format(get(arm)) for arm in r.arms)


def every_arm(r: Result, test) -> bool:
    """Whether ``test(arm)`` holds on every arm."""
    return all(test(arm) for arm in r.arms)


def _unc(arm: ArmRun) -> ScheduleRun:
    return arm.schedule("uncoordinated")


def _sim(arm: ArmRun) -> ScheduleRun:
    return arm.schedule("simultaneous")


def verdict_tests(r: Result) -> dict[str, bool]:
    """The claim's tests on every arm: the uncoordinated plan is uncontrolled (far from
    joint interpolation, moved by the waist's setting); the time-coordinated path changes
    with gain about as much; the waist's coupling explains it; the comparison controller
    removes it; the simultaneous path is near the straight line (< 10 mm)."""
    top = r.parameters.gains_rad_per_s.index(max(r.parameters.gains_rad_per_s))
    low = r.parameters.gains_rad_per_s.index(min(r.parameters.gains_rad_per_s))
    return {
        "plan_uncontrolled": every_arm(
            r,
            lambda a: (
                _unc(a).reference_from_joint_interpolation_mm
                > 3.0 * _sim(a).reference_from_joint_interpolation_mm
                and _unc(a).waist_setting_path_change_mm
                > 3.0 * _sim(a).waist_setting_path_change_mm
            ),
        ),
        "gain_alike": every_arm(
            r,
            lambda a: _sim(a).path_change_with_gain_mm > 0.5 * _unc(a).path_change_with_gain_mm,
        ),
        "coupling": every_arm(
            r,
            lambda a: (
                a.waist_only.path_change_with_gain_mm > 0.5 * _sim(a).path_change_with_gain_mm
                and a.waist_only.arm_joint_error_max_rad[low] > 0.05
            ),
        ),
        "comparison_fixes": every_arm(
            r,
            lambda a: (
                _sim(a).comparison_path_change_with_gain_mm < 0.1 * _sim(a).path_change_with_gain_mm
            ),
        ),
        "straight": every_arm(r, lambda a: _sim(a).line_max_mm[top] < 10.0),
        **step_tests(r),
    }


def step_tests(r: Result) -> dict[str, bool]:
    """The step-command experiment's tests on every arm: between the two stiffest gains and
    under unequal stiff gains the step path moves more than the planned one (1.5x and 1x),
    and at the top gain it strays 1.5x as far from joint interpolation."""
    top = max(r.parameters.step_gains_rad_per_s)

    def strays(a: ArmRun, kind: str) -> float:
        c = a.command(kind)
        return c.from_joint_interpolation_mm[c.uniform(top)]

    return {
        "step_sensitive": every_arm(
            r,
            lambda a: (
                a.command("step").stiff_path_change_mm
                > 1.5 * a.command("planned").stiff_path_change_mm
                and a.command("step").mixed_gains_path_change_mm
                > a.command("planned").mixed_gains_path_change_mm
            ),
        ),
        "step_uncoordinated": every_arm(
            r, lambda a: strays(a, "step") > 1.5 * strays(a, "planned")
        ),
    }


def cause_text(r: Result) -> str:
    """Where the PD path's change with gain comes from, per arm: the waist's coupling
    torques bending the arm joints, or the waist's Coulomb friction stalling it."""
    low = r.parameters.gains_rad_per_s.index(g := min(r.parameters.gains_rad_per_s))
    gs = min(r.parameters.step_gains_rad_per_s)
    out = []
    for arm in r.arms:
        lbl, band = arm.move.label, arm.waist_only.stall_band_rad
        bent = arm.waist_only.arm_joint_error_max_rad[low]
        if band > 0.05:
            planned = arm.command("planned")
            short = planned.run_arrival_error_mm[planned.uniform(gs)]
            out.append(
                f"on {lbl} the waist's Coulomb friction: at {gs:g} rad/s it holds the waist "
                f"anywhere within {band:.2f} rad of its set-point (friction / Kp), and the "
                f"planned move ends {short:.0f} mm short"
            )
        elif bent > 0.05:
            out.append(
                f"on {lbl} the waist's coupling torques, which bend the arm joints by "
                f"{bent:.2f} rad in a waist-only move at {g:g} rad/s"
            )
    return ("; the cause: " + " and ".join(out)) if out else ""


def step_text(r: Result, t: dict[str, bool]) -> str:
    """The verdict's step-command part, with the drive-limit label and the rules."""
    gains = r.parameters.step_gains_rad_per_s
    top, second = sorted(gains)[-1], sorted(gains)[-2]
    verb = "does" if t["step_sensitive"] else "does not"

    def cmd(kind: str, get) -> str:
        return each_arm(r, lambda a: get(a.command(kind)))

    def strays(c) -> float:
        return c.from_joint_interpolation_mm[c.uniform(top)]

    return (
        "; with step commands (Figure 1's mechanism: each servo handed its set-point at once) "
        f"the path {verb} depend on the gains more than the planned profile's: between "
        f"{second:g} and {top:g} rad/s it moves {cmd('step', lambda c: c.stiff_path_change_mm)} "
        f"mm (planned {cmd('planned', lambda c: c.stiff_path_change_mm)} mm), unequal stiff "
        f"gains move it {cmd('step', lambda c: c.mixed_gains_path_change_mm)} mm (planned "
        f"{cmd('planned', lambda c: c.mixed_gains_path_change_mm)} mm), and at {top:g} rad/s "
        f"it strays {cmd('step', strays)} mm from joint interpolation (planned "
        f"{cmd('planned', strays)} mm); the step runs saturate their drives "
        f"({cmd('step', lambda c: c.runs_within_drive_limits)} of "
        f"{cmd('step', lambda c: c.runs)} within limits), the planned ones "
        f"{cmd('planned', lambda c: c.runs_within_drive_limits)} of "
        f"{cmd('planned', lambda c: c.runs)}"
        " (rules: PD + gravity table tuned Kp = M_y w^2, damping ratio 1, uniform or per axis; "
        "no plant errors, empty gripper; drives with torque-speed envelopes, the PUMA's "
        "Coulomb friction)"
    )


def plan_and_gain_text(r: Result, gain_alike: bool) -> str:
    """The verdict's first part: the plans' paths and the PD path's change with gain."""
    gains = r.parameters.gains_rad_per_s

    def unc(get) -> str:
        return each_arm(r, lambda a: get(_unc(a)))

    def sim(get) -> str:
        return each_arm(r, lambda a: get(_sim(a)))

    def from_joint(s: ScheduleRun) -> float:
        return s.reference_from_joint_interpolation_mm

    def setting(s: ScheduleRun) -> float:
        return s.waist_setting_path_change_mm

    def with_gain(s: ScheduleRun) -> float:
        return s.path_change_with_gain_mm

    return (
        f"the uncoordinated plan's tool path leaves the joint-interpolated one by "
        f"{unc(from_joint)} mm (simultaneous {sim(from_joint)} mm) and moves "
        f"{unc(setting)} mm with the waist's speed setting (simultaneous {sim(setting)} mm); "
        "with independent PD servos the closed-loop path changes with the gain "
        + ("about as much" if gain_alike else "far less")
        + " under the time-coordinated schedule "
        f"({sim(with_gain)} mm between {min(gains):g} and {max(gains):g} rad/s) as under the "
        f"uncoordinated one ({unc(with_gain)} mm)"
    )


def verdict(r: Result) -> str:
    """One sentence from the typed result: the planned path (uncontrolled or predictable)
    and the closed-loop path's dependence on the servo gain decide."""
    t = verdict_tests(r)
    other, g = r.parameters.comparison_controller, max(r.parameters.gains_rad_per_s)
    top = r.parameters.gains_rad_per_s.index(g)
    head = "fails"
    if t["plan_uncontrolled"] or t["step_sensitive"]:
        head = "holds partly"
    if t["plan_uncontrolled"] and t["step_sensitive"] and not t["gain_alike"]:
        head = "holds"
    out = f"{head} ({' / '.join(r.labels)}): " + plan_and_gain_text(r, t["gain_alike"])
    if t["coupling"]:
        out += (
            ", because the waist's coupling torques bend the arm joints (a waist-only move "
            f"changes {each_arm(r, lambda a: a.waist_only.path_change_with_gain_mm)} mm)"
        )
    if t["comparison_fixes"]:
        fixed = each_arm(r, lambda a: _sim(a).comparison_path_change_with_gain_mm, "{:.1f}")
        out += f", which {controller_name(other)} removes ({fixed} mm)"
    out += cause_text(r)
    return out + (
        "; "
        + ("the simultaneous path follows" if t["straight"] else "neither schedule comes near")
        + " the Cartesian straight line "
        f"({each_arm(r, lambda a: _unc(a).line_max_mm[top])} mm uncoordinated, "
        f"{each_arm(r, lambda a: _sim(a).line_max_mm[top])} mm simultaneous at "
        f"{g:g} rad/s, max)" + step_text(r, t) + "."
    )


register(
    AnalysisDef(
        name="coordinated_motion",
        parameters=Parameters,
        compute=compute,
        figures=figures,
        verdict=verdict,
    )
)
