"""Claim 7 (report, sections 1-2 and Figure 1): a limited-sequence robot's independent joint
servos move point to point "uncoordinated in the sense that the trajectory between
set-point is not controlled.  Further, as the individual servo gains are adjusted, the
path described in space changes"; coordinated motion follows a controlled, predictable
path (a straight line only with the Cartesian transformation; "not a straight line ...
though it is predictable" without it).

Method.  One move of the machining cell (``move``: two set-points of the preset's task,
dwelling ``settle_s`` at the second) is planned with the ``uncoordinated`` schedule (each
joint its own fastest profile from the same start) and the ``simultaneous`` one (all
joints start and arrive together: coordinated in time), and run in closed loop with the
report's independent PD servos plus gravity table (pd_gravity_table, ``payload_kg``) at
each uniform servo natural frequency in ``gains_rad_per_s``.  For every tool path: its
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
dependence comes from: any arm-joint error there is the coupling torques' work.

Parameters: move ([from, to] set-point names), settle_s, payload_kg, profile,
gains_rad_per_s, mixed_gains_rad_per_s, comparison_controller, waist_limit_scales,
arc_points (arc-length resampling for the RMS).
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np

from design.settings import ControllerSettings
from design.task import Task
from models.controllers import build_controller_model
from models.kinematics import tool_position
from models.simulation import simulate
from models.trajectory import plan, setpoint_joints
from optimisation.analyses import Findings, analysis
from optimisation.reporting.figures import save_figure

SCHEDULES = ("uncoordinated", "simultaneous")
STYLE = {"uncoordinated": "-", "simultaneous": "--"}
MIXED_COLOURS = ("tab:orange", "tab:pink", "tab:brown")
DENSE_SPACING_M = 5e-4  # Hausdorff distances are exact to a quarter of a millimetre
ARM_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple")


def point_to_polyline_m(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance of each point (n, 3) from the polyline through ``line`` (m, 3), m."""
    a, b = line[:-1], line[1:]
    ab = b - a
    length2 = np.maximum((ab * ab).sum(1), 1e-24)
    rel = points[:, None, :] - a[None]
    s = np.clip((rel * ab[None]).sum(2) / length2, 0.0, 1.0)
    return np.linalg.norm(rel - s[..., None] * ab[None], axis=2).min(1)


def densified(path: np.ndarray, spacing_m: float = DENSE_SPACING_M) -> np.ndarray:
    """The polyline resampled along its arc length with at most ``spacing_m`` between points."""
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    return by_arc_length(path, max(2, int(np.ceil(length / spacing_m)) + 1))


def hausdorff_m(p: np.ndarray, q: np.ndarray) -> float:
    """Hausdorff distance between two polylines (m): the largest distance from a point of
    either to the other, i.e. how far apart the two paths are in space (timing aside).
    Both are densified to DENSE_SPACING_M, so the value is within half that spacing."""
    from scipy.spatial import cKDTree

    dp, dq = densified(p), densified(q)
    return float(max(cKDTree(dq).query(dp)[0].max(), cKDTree(dp).query(dq)[0].max()))


def path_change_mm(paths: dict) -> float:
    """The largest Hausdorff distance between two of the paths (mm)."""
    return max(
        (1e3 * hausdorff_m(paths[x], paths[y]) for x, y in itertools.combinations(paths, 2)),
        default=0.0,
    )


def by_arc_length(path: np.ndarray, n: int) -> np.ndarray:
    """The path resampled at ``n`` points equally spaced along its arc length."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    if s[-1] <= 0.0:
        return np.repeat(path[:1], n, axis=0)
    u = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(u, s, path[:, k]) for k in range(3)], -1)


def line_deviation_mm(path: np.ndarray, p0, p1, n: int) -> tuple[float, float]:
    """(max, RMS over arc length) distance of the path from the segment p0-p1, mm."""
    d = point_to_polyline_m(by_arc_length(path, n), np.stack([p0, p1]))
    return 1e3 * float(d.max()), 1e3 * float(np.sqrt(np.mean(d * d)))


def move_task(task: Task, names, settle_s: float | None) -> Task:
    """The two-set-point task of one move, dwelling ``settle_s`` at its end."""
    sp = {s.name: s for s in task.setpoints}
    a, b = (sp[n] for n in names)
    if settle_s is not None:
        b = replace(b, dwell_s=float(settle_s))
    return Task(name=f"{a.name}->{b.name}", setpoints=(a, b), cyclic=False)


def waist_scaled(design, k: float):
    """The design whose waist drive is k times as fast (speed x k, acceleration x k^2)."""
    w = design.drives.waist
    w = replace(
        w,
        speed_limit_rad_per_s=w.speed_limit_rad_per_s * k,
        acceleration_limit_rad_per_s2=w.acceleration_limit_rad_per_s2 * k * k,
    )
    return replace(design, drives=replace(design.drives, waist=w))


def reference_path(design, trajectory, period_s: float = 0.002) -> np.ndarray:
    t = np.arange(0.0, trajectory.duration_s + period_s, period_s)
    return tool_position(design, trajectory.sample(t)[0])


def per_joint_gains(design, trajectory, w: tuple[float, float, float], zeta: float = 1.0):
    """ControllerSettings with natural frequency w_i on drive i, tuned as the controllers
    tune a uniform one: Kp = M_y,ii w_i^2, Kd = 2 z w_i M_y,ii on the nominal inertia."""
    m_y = build_controller_model(
        design, ControllerSettings(), q_nominal=trajectory.q_start
    ).nominal_inertia_kg_m2
    w = np.asarray(w, dtype=float)
    return ControllerSettings(
        kp_N_m_per_rad=tuple(float(x) for x in m_y * w**2),
        kd_N_m_s_per_rad=tuple(float(x) for x in 2.0 * zeta * w * m_y),
    )


@analysis("coordinated_motion")
def coordinated_motion(a, *, quick: bool = False) -> Findings:
    """See the module docstring for the parameters."""
    par = a.parameters(quick=quick)
    names = list(par.get("move", ["chuck", "measuring_station"]))
    settle = par.get("settle_s", None)
    payload = float(par.get("payload_kg", 0.0))
    profile = str(par.get("profile", "trapezoid"))
    gains = [float(g) for g in par.get("gains_rad_per_s", [3.0, 6.0, 15.0])]
    mixed = [tuple(float(x) for x in g) for g in par.get("mixed_gains_rad_per_s", [])]
    other = str(par.get("comparison_controller", "computed_torque"))
    waist_scales = [float(k) for k in par.get("waist_limit_scales", [0.5, 2.0])]
    n_arc = int(par.get("arc_points", 400))

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    gain_colours = colormaps["viridis"](np.linspace(0.0, 0.85, len(gains)))
    numbers: dict = {}
    figures = []
    fig_d = Figure(figsize=(15, 4.6))
    ax_d = fig_d.subplots(1, 3)
    fig_c = Figure(figsize=(12, 4.4))
    ax_c = fig_c.subplots(1, len(a.arms), squeeze=False)[0]

    for arm_i, (label, design, full_task) in enumerate(a.arms):
        task = move_task(full_task, names, settle)
        q0, q1 = setpoint_joints(design, task)
        p0, p1 = tool_position(design, q0), tool_position(design, q1)
        numbers[f"{label}_move_length_mm"] = 1e3 * float(np.linalg.norm(p1 - p0))
        joint_line = tool_position(design, q0 + np.linspace(0, 1, 801)[:, None] * (q1 - q0))
        dev = line_deviation_mm(joint_line, p0, p1, n_arc)
        numbers[f"{label}_joint_interpolation_line_deviation_max_mm"] = dev[0]
        # Horizontal unit vector of the chord: the side view looks at its vertical plane.
        chord = p1 - p0
        u_h = np.array([chord[0], chord[1], 0.0]) / np.hypot(chord[0], chord[1])

        def side(path, p0=p0, u_h=u_h):
            return (path - p0) @ u_h, path[:, 2]

        fig = Figure(figsize=(13, 10))
        axes = fig.subplots(2, 2, width_ratios=(1, 1.6))
        colour = ARM_COLOURS[arm_i % len(ARM_COLOURS)]
        for row, schedule in enumerate(SCHEDULES):
            tr = plan(design, task, schedule=schedule, profile=profile)
            ref = reference_path(design, tr)
            pre = f"{label}_{schedule}"
            numbers[f"{pre}_move_time_s"] = tr.stops[0].t_arrive_s
            rmax, rrms = line_deviation_mm(ref, p0, p1, n_arc)
            numbers[f"{pre}_reference_line_deviation_max_mm"] = rmax
            numbers[f"{pre}_reference_line_deviation_rms_mm"] = rrms
            numbers[f"{pre}_reference_from_joint_interpolation_mm"] = 1e3 * hausdorff_m(
                ref, joint_line
            )
            top, sv = axes[row, 0], axes[row, 1]
            for ax, (x, y) in ((top, (ref[:, 0], ref[:, 1])), (sv, side(ref))):
                ax.plot(x, y, "k--", lw=1.3, label="reference (planned)")
            top.plot(*joint_line[:, :2].T, ":", color="0.45", lw=1.3, label="joint interpolation")
            sv.plot(*side(joint_line), ":", color="0.45", lw=1.3)
            line = np.stack([p0, p1])
            top.plot(*line[:, :2].T, "r-", lw=2.0, alpha=0.6, label="Cartesian straight line")
            sv.plot(*side(line), "r-", lw=2.0, alpha=0.6)

            paths, ct_paths = {}, {}
            max_dev, rms_dev, to_ref, ct_to_ref = [], [], [], []
            for g, c in zip(gains, gain_colours, strict=True):
                for ctrl, store in (("pd_gravity_table", paths), (other, ct_paths)):
                    r = simulate(
                        design=design,
                        trajectory=tr,
                        controller=ctrl,
                        payload_kg=payload,
                        controller_settings=ControllerSettings(natural_frequency_rad_per_s=g),
                    )
                    if r.failed:
                        raise RuntimeError(f"{label} {schedule} {ctrl} {g:g} rad/s: {r.reason}")
                    store[g] = r.tool_position_m
                path = paths[g]
                m, s = line_deviation_mm(path, p0, p1, n_arc)
                h = 1e3 * hausdorff_m(path, ref)
                hc = 1e3 * hausdorff_m(ct_paths[g], ref)
                key = f"{pre}_w{g:g}"
                numbers[f"{key}_line_deviation_max_mm"] = m
                numbers[f"{key}_line_deviation_rms_mm"] = s
                numbers[f"{key}_from_reference_mm"] = h
                numbers[f"{key}_{other}_from_reference_mm"] = hc
                numbers[f"{key}_from_joint_interpolation_mm"] = 1e3 * hausdorff_m(path, joint_line)
                max_dev.append(m)
                rms_dev.append(s)
                to_ref.append(h)
                ct_to_ref.append(hc)
                lbl = f"closed loop, {g:g} rad/s"
                top.plot(*path[:, :2].T, color=c, lw=1.2, label=lbl)
                sv.plot(*side(path), color=c, lw=1.2)

            numbers[f"{pre}_path_change_with_gain_mm"] = path_change_mm(paths)
            numbers[f"{pre}_{other}_path_change_with_gain_mm"] = path_change_mm(ct_paths)

            # Unequal gains per joint (Figure 1's X/Y case) against the top uniform gain.
            mixed_change = []
            for i, w in enumerate(mixed):
                r = simulate(
                    design=design,
                    trajectory=tr,
                    controller="pd_gravity_table",
                    payload_kg=payload,
                    controller_settings=per_joint_gains(design, tr, w),
                )
                if r.failed:
                    raise RuntimeError(f"{label} {schedule} gains {w}: {r.reason}")
                path = r.tool_position_m
                h = 1e3 * hausdorff_m(path, paths[max(gains)])
                mixed_change.append(h)
                key = f"{pre}_mixed{i}"
                numbers[f"{key}_gains_rad_per_s"] = list(w)
                numbers[f"{key}_from_uniform_{max(gains):g}_mm"] = h
                numbers[f"{key}_line_deviation_max_mm"] = line_deviation_mm(path, p0, p1, n_arc)[0]
                wl = "/".join(f"{x:g}" for x in w)
                mc = MIXED_COLOURS[i % len(MIXED_COLOURS)]
                top.plot(
                    *path[:, :2].T,
                    "-.",
                    color=mc,
                    lw=1.1,
                    label=f"closed loop, waist/shoulder/elbow {wl} rad/s",
                )
                sv.plot(*side(path), "-.", color=mc, lw=1.1)
            numbers[f"{pre}_mixed_gains_path_change_mm"] = max(mixed_change, default=0.0)

            # The operator's speed setting of one joint moves the planned path itself.
            setting = [
                1e3
                * hausdorff_m(
                    reference_path(
                        design,
                        plan(waist_scaled(design, k), task, schedule=schedule, profile=profile),
                    ),
                    ref,
                )
                for k in waist_scales
            ]
            numbers[f"{pre}_waist_setting_path_change_mm"] = max(setting, default=0.0)

            ax_d[0].plot(
                gains,
                max_dev,
                STYLE[schedule],
                color=colour,
                marker="o",
                label=f"{label}, {schedule}",
            )
            ax_d[1].plot(
                gains,
                rms_dev,
                STYLE[schedule],
                color=colour,
                marker="o",
                label=f"{label}, {schedule}",
            )
            ax_d[2].plot(
                gains,
                to_ref,
                STYLE[schedule],
                color=colour,
                marker="o",
                label=f"{label}, {schedule}, PD + gravity table",
            )
            ax_d[2].plot(
                gains,
                ct_to_ref,
                STYLE[schedule],
                color=colour,
                marker="x",
                alpha=0.5,
                label=f"{label}, {schedule}, {other.replace('_', ' ')}",
            )

            top.plot(*np.stack([p0, p1])[:, :2].T, "ks", ms=6)
            sv.plot(*side(np.stack([p0, p1])), "ks", ms=6)
            top.set(
                xlabel="x [m]",
                ylabel="y [m]",
                aspect="equal",
                title=f"{label}, {schedule}: top view",
            )
            sv.set(
                xlabel="horizontal distance along the straight line [m]",
                ylabel="height z [m]",
                title=f"{label}, {schedule}: side view",
            )
        fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="lower center", ncol=4, fontsize=8)
        fig.suptitle(
            f"{label}: tool paths {names[0]} -> {names[1]} (PD + gravity table, "
            f"{payload:g} kg payload); squares: the set-points"
        )
        fig.tight_layout(rect=(0, 0.07, 1, 1))
        figures.append(save_figure(fig, a.out_dir / f"tool_paths_{label}.png"))

        # Where the gain dependence comes from: the waist alone moves (shoulder and elbow
        # told to stay), so any arm-joint error is the coupling torques' work.
        still = Task(
            name="waist only",
            setpoints=(
                replace(task.setpoints[0], position_m=None, joints_rad=tuple(map(float, q0))),
                replace(
                    task.setpoints[1],
                    position_m=None,
                    joints_rad=(float(q1[0]), float(q0[1]), float(q0[2])),
                ),
            ),
            cyclic=False,
        )
        tr = plan(design, still, schedule="simultaneous", profile=profile)
        ref = reference_path(design, tr)
        waist_paths = {}
        for g in gains:
            r = simulate(
                design=design,
                trajectory=tr,
                controller="pd_gravity_table",
                payload_kg=payload,
                controller_settings=ControllerSettings(natural_frequency_rad_per_s=g),
            )
            if r.failed:
                raise RuntimeError(f"{label} waist-only move {g:g} rad/s: {r.reason}")
            waist_paths[g] = r.tool_position_m
            arm_error = np.abs(r.q_ref_rad - r.q_rad)[:, 1:].max()
            numbers[f"{label}_waist_only_w{g:g}_arm_joint_error_max_rad"] = float(arm_error)
            numbers[f"{label}_waist_only_w{g:g}_from_reference_mm"] = 1e3 * hausdorff_m(
                r.tool_position_m, ref
            )
        numbers[f"{label}_waist_only_path_change_with_gain_mm"] = path_change_mm(waist_paths)

        # Path sensitivity summary.
        ax = ax_c[arm_i]
        kinds = [
            ("path_change_with_gain_mm", "uniform gain\n(PD)"),
            (f"{other}_path_change_with_gain_mm", f"uniform gain\n({other.replace('_', ' ')})"),
            ("mixed_gains_path_change_mm", "unequal gains\n(PD)"),
            ("waist_setting_path_change_mm", "waist speed\nsetting (plan)"),
            ("reference_from_joint_interpolation_mm", "plan vs joint\ninterpolation"),
        ]
        x = np.arange(len(kinds))
        for i, schedule in enumerate(SCHEDULES):
            ax.bar(
                x + (i - 0.5) * 0.38,
                [numbers[f"{label}_{schedule}_{k}"] for k, _ in kinds],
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

    ax_d[0].set(
        xlabel="servo natural frequency [rad/s]",
        ylabel="max distance from straight line [mm]",
        title="Deviation from the Cartesian line (max)",
        xscale="log",
    )
    ax_d[1].set(
        xlabel="servo natural frequency [rad/s]",
        ylabel="RMS distance over arc length [mm]",
        title="Deviation from the Cartesian line (RMS)",
        xscale="log",
    )
    ax_d[2].set(
        xlabel="servo natural frequency [rad/s]",
        ylabel="Hausdorff distance [mm]",
        title="Closed-loop path vs its planned path",
        xscale="log",
    )
    from matplotlib.ticker import NullFormatter

    for ax in ax_d:
        ax.set_xticks(gains, [f"{g:g}" for g in gains])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(bottom=0)
    ax_d[0].legend(fontsize=7)
    ax_d[2].legend(fontsize=6)
    fig_d.text(
        0.01,
        0.01,
        f"Move {names[0]} -> {names[1]}; solid: uncoordinated, dashed: simultaneous.  Right: "
        "the Hausdorff distance of the closed-loop tool path from the planned one; x: "
        f"{other.replace('_', ' ')} at the same natural frequency.",
        fontsize=8,
    )
    fig_d.tight_layout(rect=(0, 0.04, 1, 1))
    fig_c.text(
        0.01,
        0.01,
        "Hausdorff distances: the largest gap between paths at different uniform gains, "
        "between unequal and uniform gains, between plans at other waist speed settings, and "
        "between the plan and straight-line joint interpolation.",
        fontsize=8,
    )
    fig_c.tight_layout(rect=(0, 0.04, 1, 1))
    figures += [
        save_figure(fig_d, a.out_dir / "deviation_vs_gain.png"),
        save_figure(fig_c, a.out_dir / "path_sensitivity.png"),
    ]
    verdict = coordination_verdict(numbers, [lbl for lbl, _, _ in a.arms], gains, other)
    return Findings(numbers=numbers, figures=[f.name for f in figures], verdict=verdict)


def coordination_verdict(numbers: dict, labels: list[str], gains: list[float], other: str) -> str:
    """One sentence from the numbers: the planned path (uncontrolled or predictable) and the
    closed-loop path's dependence on the servo gain decide."""

    def per_arm(key: str, fmt: str = "{:.0f}") -> str:
        return " / ".join(fmt.format(numbers[f"{lbl}_{key}"]) for lbl in labels)

    def every(test) -> bool:
        return all(test(lambda key, lbl=lbl: numbers[f"{lbl}_{key}"]) for lbl in labels)

    g = max(gains)
    unc, sim = "uncoordinated", "simultaneous"
    plan_uncontrolled = every(
        lambda n: (
            n(f"{unc}_reference_from_joint_interpolation_mm")
            > 3.0 * n(f"{sim}_reference_from_joint_interpolation_mm")
            and n(f"{unc}_waist_setting_path_change_mm")
            > 3.0 * n(f"{sim}_waist_setting_path_change_mm")
        )
    )
    gain_alike = every(
        lambda n: n(f"{sim}_path_change_with_gain_mm") > 0.5 * n(f"{unc}_path_change_with_gain_mm")
    )
    coupling = every(
        lambda n: (
            n("waist_only_path_change_with_gain_mm") > 0.5 * n(f"{sim}_path_change_with_gain_mm")
        )
    )
    model_fixes = every(
        lambda n: (
            n(f"{sim}_{other}_path_change_with_gain_mm")
            < 0.1 * n(f"{sim}_path_change_with_gain_mm")
        )
    )
    straight = every(lambda n: n(f"{sim}_w{g:g}_line_deviation_max_mm") < 10.0)
    if plan_uncontrolled and not gain_alike:
        head = "holds"
    elif plan_uncontrolled:
        head = "holds partly"
    else:
        head = "fails"
    out = (
        f"{head} ({' / '.join(labels)}): the uncoordinated plan's tool path leaves the "
        f"joint-interpolated one by {per_arm(f'{unc}_reference_from_joint_interpolation_mm')} mm "
        f"(simultaneous {per_arm(f'{sim}_reference_from_joint_interpolation_mm')} mm) and moves "
        f"{per_arm(f'{unc}_waist_setting_path_change_mm')} mm with the waist's speed setting "
        f"(simultaneous {per_arm(f'{sim}_waist_setting_path_change_mm')} mm); with independent "
        "PD servos the closed-loop path changes with the gain "
        + ("about as much" if gain_alike else "far less")
        + " under the time-coordinated schedule "
        f"({per_arm(f'{sim}_path_change_with_gain_mm')} mm between {min(gains):g} and {g:g} "
        f"rad/s) as under the uncoordinated one ({per_arm(f'{unc}_path_change_with_gain_mm')} mm)"
    )
    if coupling:
        out += (
            ", because the waist's coupling torques bend the arm joints (a waist-only move "
            f"changes {per_arm('waist_only_path_change_with_gain_mm')} mm)"
        )
    if model_fixes:
        out += (
            f", which {other.replace('_', ' ')} removes "
            f"({per_arm(f'{sim}_{other}_path_change_with_gain_mm', '{:.1f}')} mm)"
        )
    out += (
        "; "
        + ("the simultaneous path follows" if straight else "neither schedule comes near")
        + " the Cartesian straight line "
        f"({per_arm(f'{unc}_w{g:g}_line_deviation_max_mm')} mm uncoordinated, "
        f"{per_arm(f'{sim}_w{g:g}_line_deviation_max_mm')} mm simultaneous at {g:g} rad/s, max)."
    )
    return out
