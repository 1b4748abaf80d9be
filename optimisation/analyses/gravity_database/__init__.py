"""Claim 4 (paper, section 4(a), Figure 5): the static torques T2s, T3s can be
"pre-calculated and stored in the robot control memory, ideally in a data base"; on
motion the database supplies the static torque of the instantaneous pose and the
controller adds the dynamic torque.

Method.  The paper's scheme is the ``pd_gravity_table`` servo: independent-joint PD
plus the static torque interpolated bilinearly from a table with nodes every
``resolution`` degrees in (theta2, theta3) (models/gravity_table.py).  It is compared
with *exact* model-based compensation, the same PD servo with the exact static torque of
the controller's model.  That exact law is realised as the same servo with a very fine
table (``exact_resolution_deg``, default 0.1 deg), whose interpolation error is measured
and reported (about 1e-4 N m, a hundred times below the 1 deg table's); the only
difference between a run and its exact twin is then the table's resolution.  The
payload is not in the controller's model (``model_payload: none``) in either, so the
payload's own error is the same in both and the comparison isolates the table.

The paper's Figure 5 scheme also compensates the gripper load, so the table is also built
*with* the payload (``compute_included``): the controller's ``model_payload`` is the
carried payload (``included_payload_kg``, per arm), for the exact twin and every table.
The exact twin then settles on the set-point (to the servo's own residual), so the
settled error of a table run is the table's resolution alone; it is reported per
resolution beside the error an unmodelled payload of the same mass causes.

For each arm (``compute_arm``), table resolution and payload, closed-loop runs of the
task give (``compare_runs``): the settled error (tool error at the end of each dwell),
the *settled shift* (max over the set-points of |p_tool,table - p_tool,exact| at the end
of the dwell: what the table alone moves the tool), the largest tool-path difference
along the task, the largest motor-torque difference max_t |u_table - u_exact| and the
peak-torque difference per drive.  The table's interpolation error (max and RMS
|T_table - T_exact| over random poses) comes from ``interpolation_error_N_m`` against the
closed-form static torques, and a dense static curve (``static_curve``: the servo's rest
pose from ``static_settled_pose``, no simulation) fills in the resolutions between the
simulated ones.  ``compute`` gathers the arms into a ``Result``; ``figures`` and
``verdict`` draw and judge from it alone.

Parameters: resolutions_deg (closed-loop table resolutions), static_resolutions_deg
(the dense static curve: [min, max, points], log-spaced), exact_resolution_deg,
payloads_kg (per arm label, or one list for all), model_payload (the controller's
payload belief: none, balanced or kg), included_payload_kg (the payload carried and held
by the table in the included-payload runs, per arm), samples (random poses for the
interpolation error).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from design import paper_parameters
from design.arm import JOINT_NAMES
from design.schema import ConfigError, Problem
from design.settings import ControllerSettings, EvaluationSettings, PdGravityTableSettings
from models import paper
from models.controllers import build_controller_model, model_payload_kg
from models.gravity_table import interpolation_error_N_m
from models.kinematics import tool_position
from models.perfect_tracking import static_settled_pose
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.common import arm_panels, per_arm
from optimisation.analyses.gravity_database.result import (
    ArmResult,
    Headline,
    IncludedPayload,
    Parameters,
    Result,
)
from optimisation.evaluation import evaluate
from optimisation.metrics.error import settled_errors_m, settled_indices
from optimisation.reporting.figures import footnote, lay_out, save_figure

#: The closed-loop table resolution the headline numbers are taken at (or the nearest
#: simulated one), deg: the paper's likely table.
HEADLINE_RESOLUTION_DEG = 5.0


def compare_runs(table, exact, trajectory) -> dict[str, float]:
    """Differences of a table run against its exact twin (same arm, payload, gains): tool
    errors, settled shift and path difference (mm), torque differences per drive (N m)."""
    n = min(len(table.t_s), len(exact.t_s))
    err_t = table.tool_error_m
    idx = settled_indices(table, trajectory)
    shift = np.linalg.norm(table.tool_position_m[idx] - exact.tool_position_m[idx], axis=1)
    du = np.abs(table.motor_torque_N_m[:n] - exact.motor_torque_N_m[:n]).max(axis=0)
    peak_t = np.abs(table.motor_torque_N_m).max(axis=0)
    peak_e = np.abs(exact.motor_torque_N_m).max(axis=0)
    out = {
        "settled_error_max_mm": float(err_t[idx].max() * 1e3),
        "tool_error_max_mm": float(err_t.max() * 1e3),
        "settled_shift_max_mm": float(shift.max() * 1e3),
        "path_difference_max_mm": float(
            np.linalg.norm(table.tool_position_m[:n] - exact.tool_position_m[:n], axis=1).max()
            * 1e3
        ),
    }
    for j, name in enumerate(JOINT_NAMES):
        if name == "waist":  # T1s = 0: the table never acts on the waist
            continue
        out[f"torque_difference_max_{name}_N_m"] = float(du[j])
        out[f"peak_torque_difference_{name}_N_m"] = float(peak_t[j] - peak_e[j])
    return out


def rest_tool_positions(model, settings, trajectory, payloads) -> dict[float, np.ndarray]:
    """Tool positions (m) at the servo's static rest pose at every set-point, per payload."""
    return {
        p: np.array(
            [
                tool_position(
                    model.design,
                    static_settled_pose(
                        model, settings, "pd_gravity_table", q_ref=stop.q, payload_kg=p
                    ),
                )
                for stop in trajectory.stops
            ]
        )
        for p in payloads
    }


def loglog_slope(x, y) -> float:
    """Least-squares slope of log y against log x (the order of the error in h)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = y > 0
    return float(np.polyfit(np.log(x[keep]), np.log(y[keep]), 1)[0])


def table_settings(resolution_deg: float, model_payload) -> PdGravityTableSettings:
    """The servo's settings with a gravity table every ``resolution_deg`` degrees."""
    return PdGravityTableSettings(
        gravity_resolution_rad=np.radians(resolution_deg), model_payload=model_payload
    )


def table_evaluation(design, task, payloads, cs: ControllerSettings, what: str):
    """Closed-loop runs of the pd_gravity_table servo, one per payload (kg); RuntimeError
    naming ``what`` if the evaluation fails."""
    ev = evaluate(
        design,
        task,
        EvaluationSettings(
            controller="pd_gravity_table",
            payloads_kg=tuple(payloads),
            controller_settings=cs,
        ),
    )
    if ev.failed:
        raise RuntimeError(f"{what}: run failed: {ev.reason}")
    return ev


def static_torque_of(design, cs: ControllerSettings):
    """q (n, 3) -> the exact static torques (n, 3; N m) of the controller's model."""
    believed = paper_parameters(design, payload_kg=model_payload_kg(design, cs))

    def exact_static(q, p=believed):
        return paper.static_torque(p, q)

    return exact_static


def static_curve(design, exact_ev, exact_cs, payloads, static_res, model_payload):
    """Per payload, the settled shift (mm) of the static rest pose (no simulation) with a
    table at each of ``static_res`` (deg) against the exact twin's."""
    traj = exact_ev.trajectory
    exact_rest = rest_tool_positions(exact_ev.controller_model, exact_cs, traj, payloads)
    static = {p: [] for p in payloads}
    for r in static_res:
        cs = table_settings(r, model_payload)
        model = build_controller_model(design, cs, q_nominal=traj.q_start)
        rest = rest_tool_positions(model, cs, traj, payloads)
        for p in payloads:
            shift = np.linalg.norm(rest[p] - exact_rest[p], axis=1).max()
            static[p].append(float(shift * 1e3))
    return {p: tuple(v) for p, v in static.items()}


def headline(resolutions, payloads, rows, exact_settled_mm) -> Headline:
    """The headline at the table nearest 5 deg and the coarsest, heaviest payload."""
    r5 = min(resolutions, key=lambda r: abs(r - HEADLINE_RESOLUTION_DEG))
    p_max = max(payloads)
    r_max = max(resolutions)
    # Does the table's cost depend on the payload?  Spread of the shift across payloads.
    spread = max(
        max(rows[(r, p)]["settled_shift_max_mm"] for p in payloads)
        - min(rows[(r, p)]["settled_shift_max_mm"] for p in payloads)
        for r in resolutions
    )
    return Headline(
        resolution_deg=r5,
        settled_shift_max_mm=max(rows[(r5, p)]["settled_shift_max_mm"] for p in payloads),
        coarsest_resolution_deg=r_max,
        coarsest_settled_shift_max_mm=max(
            rows[(r_max, p)]["settled_shift_max_mm"] for p in payloads
        ),
        torque_difference_max_N_m=max(
            rows[(r5, p)][f"torque_difference_max_{j}_N_m"]
            for p in payloads
            for j in ("shoulder", "elbow")
        ),
        heaviest_payload_kg=p_max,
        payload_error_mm=exact_settled_mm[payloads.index(p_max)],
        shift_spread_across_payloads_max_mm=spread,
    )


def compute_included(label: str, design, task, p: Parameters, static_res) -> IncludedPayload:
    """The included-payload runs of one arm: the exact twin and every table resolution,
    each with the controller's model carrying the payload it carries."""
    load = float(per_arm(p.included_payload_kg, label))
    exact_cs = table_settings(p.exact_resolution_deg, load)
    what = f"{label}: exact compensation, {load:g} kg in the model"
    exact_ev = table_evaluation(design, task, (load,), exact_cs, what)
    exact_static = static_torque_of(design, exact_cs)
    table_err, rows = {}, {}
    for res in p.resolutions_deg:
        cs = table_settings(res, load)
        ev = table_evaluation(design, task, (load,), cs, f"{label}, {res:g} deg table, {load:g} kg")
        table_err[res] = interpolation_error_N_m(
            ev.controller_model.gravity, exact_static, samples=p.samples
        )
        rows[res] = compare_runs(ev.runs[0], exact_ev.runs[0], exact_ev.trajectory)
    static = static_curve(design, exact_ev, exact_cs, (load,), static_res, load)[load]
    return IncludedPayload(
        payload_kg=load,
        exact_settled_error_max_mm=float(settled_errors_m(exact_ev, exact_ev.runs[0]).max() * 1e3),
        table_error=table_err,
        rows=rows,
        static_shift_mm=static,
        static_order=loglog_slope(static_res, static),
    )


def compute_arm(label: str, design, task, p: Parameters) -> ArmResult:
    """One arm: the exact twin, every table resolution against it, the static curve."""
    payloads = per_arm(p.payloads_kg, label)
    exact_cs = table_settings(p.exact_resolution_deg, p.model_payload)
    exact_ev = table_evaluation(design, task, payloads, exact_cs, f"{label}: exact-compensation")
    traj = exact_ev.trajectory
    exact_static = static_torque_of(design, exact_cs)
    exact_ie = interpolation_error_N_m(
        exact_ev.controller_model.gravity, exact_static, samples=p.samples
    )
    exact_settled = tuple(
        float(settled_errors_m(exact_ev, run).max() * 1e3) for run in exact_ev.runs
    )
    table_err, rows = {}, {}
    for res in p.resolutions_deg:
        cs = table_settings(res, p.model_payload)
        ev = table_evaluation(design, task, payloads, cs, f"{label}, {res:g} deg table")
        table_err[res] = interpolation_error_N_m(
            ev.controller_model.gravity, exact_static, samples=p.samples
        )
        for pl, run, twin in zip(payloads, ev.runs, exact_ev.runs, strict=True):
            rows[(res, pl)] = compare_runs(run, twin, traj)
    lo, hi, n_static = p.static_resolutions_deg
    static_res = np.geomspace(float(lo), float(hi), int(n_static))
    static = static_curve(design, exact_ev, exact_cs, payloads, static_res, p.model_payload)
    return ArmResult(
        label=label,
        payloads_kg=payloads,
        resolutions_deg=p.resolutions_deg,
        exact_table_error=exact_ie,
        exact_settled_error_max_mm=exact_settled,
        table_error=table_err,
        rows=rows,
        static_resolutions_deg=tuple(static_res),
        static_shift_mm=static,
        static_order=loglog_slope(static_res, static[payloads[0]]),
        headline=headline(p.resolutions_deg, payloads, rows, exact_settled),
        included=compute_included(label, design, task, p, static_res),
    )


def arm_numbers(arm: ArmResult) -> dict:
    """The arm's headline numbers for findings.json, keys prefixed with its label."""
    lbl, h = arm.label, arm.headline
    ie = arm.exact_table_error
    out: dict = {
        f"{lbl}_exact_table_max_error_N_m": max(ie["max_T2s_error_N_m"], ie["max_T3s_error_N_m"])
    }
    for pl, err in zip(arm.payloads_kg, arm.exact_settled_error_max_mm, strict=True):
        out[f"{lbl}_exact_{pl:g}kg_settled_error_max_mm"] = err
    for res in arm.resolutions_deg:
        for key, value in arm.table_error[res].items():
            out[f"{lbl}_{res:g}deg_{key}"] = value
        for pl in arm.payloads_kg:
            for key, value in arm.rows[(res, pl)].items():
                out[f"{lbl}_{res:g}deg_{pl:g}kg_{key}"] = value
    out[f"{lbl}_static_shift_order_in_resolution"] = arm.static_order
    out[f"{lbl}_headline_resolution_deg"] = h.resolution_deg
    out[f"{lbl}_headline_settled_shift_max_mm"] = h.settled_shift_max_mm
    out[f"{lbl}_coarsest_settled_shift_max_mm"] = h.coarsest_settled_shift_max_mm
    out[f"{lbl}_headline_torque_difference_max_N_m"] = h.torque_difference_max_N_m
    out[f"{lbl}_headline_payload_error_mm"] = h.payload_error_mm
    out[f"{lbl}_headline_shift_over_payload_error"] = h.shift_over_payload_error
    out[f"{lbl}_shift_spread_across_payloads_max_mm"] = h.shift_spread_across_payloads_max_mm
    out.update(included_numbers(arm))
    return out


def included_numbers(arm: ArmResult) -> dict:
    """The included-payload runs' numbers, keys ``{arm}_included_{P}kg_...``: the exact
    twin's settled error, per resolution the table's error and the run's settled error and
    shift (mm), the static order, and at the headline resolution the table's settled
    error against the error the same payload causes unmodelled."""
    inc = arm.included
    pre = f"{arm.label}_included_{inc.payload_kg:g}kg"
    out: dict = {f"{pre}_exact_settled_error_max_mm": inc.exact_settled_error_max_mm}
    for res in arm.resolutions_deg:
        out[f"{pre}_{res:g}deg_table_max_error_N_m"] = max(
            inc.table_error[res]["max_T2s_error_N_m"], inc.table_error[res]["max_T3s_error_N_m"]
        )
        for key in ("settled_error_max_mm", "settled_shift_max_mm", "tool_error_max_mm"):
            out[f"{pre}_{res:g}deg_{key}"] = inc.rows[res][key]
    out[f"{pre}_static_shift_order_in_resolution"] = inc.static_order
    if (unmodelled := arm.included_unmodelled_settled_error_max_mm) is not None:
        out[f"{pre}_unmodelled_settled_error_max_mm"] = unmodelled
        ratio = arm.included_settled_error_over_unmodelled
        out[f"{pre}_headline_settled_error_over_unmodelled"] = ratio
    return out


def check_model_payload(a, value) -> None:
    """ConfigError at parameters.model_payload unless none, balanced or a mass >= 0 kg."""
    if value in ("none", "balanced") or (isinstance(value, float) and value >= 0):
        return
    reason = f"must be none, balanced or a non-negative mass in kg (got {value!r})"
    raise ConfigError([Problem(a.source, "parameters.model_payload", reason)])


def without_coulomb_friction(design):
    """``design`` whose drives have no Coulomb friction.  The table is judged by where the
    servo comes to rest; with Coulomb friction a PD servo stops anywhere in a band of about
    tau_c / Kp around its balance (the PUMA's waist: 26 N m), so the friction, not the
    table, would set the stop.  That confound is removed, and its size is reported."""
    from dataclasses import replace

    return replace(design, drives=design.drives.with_each(coulomb_friction_N_m=0.0))


def numbers(r: Result) -> dict:
    """findings.json's numbers, from the typed result: the exact twin's resolution, then
    per arm the Coulomb friction left out and its numbers (``arm_numbers``)."""
    n: dict = {"exact_resolution_deg": r.exact_resolution_deg}
    for arm in r.arms:
        n[f"{arm.label}_coulomb_friction_left_out_max_N_m"] = arm.coulomb_friction_left_out_max_N_m
        n.update(arm_numbers(arm))
    return n


def compute(a, p: Parameters) -> Result:
    """Every arm's runs and static curve, and the headline numbers, on each arm without its
    drives' Coulomb friction (``without_coulomb_friction``)."""
    from dataclasses import replace

    check_model_payload(a, p.model_payload)
    arms = []
    for label, design, task in a.arms:
        coulomb = max(d.coulomb_friction_N_m for d in design.drives.as_tuple())
        arm = compute_arm(label, without_coulomb_friction(design), task, p)
        arms.append(replace(arm, coulomb_friction_left_out_max_N_m=coulomb))
    result = Result(exact_resolution_deg=p.exact_resolution_deg, arms=tuple(arms))
    return replace(result, numbers=numbers(result))


def draw_settled_shift(ax, arm: ArmResult) -> None:
    """Settled shift (mm) against resolution: closed-loop markers, static dashed."""
    for k, (pl, exact_mm) in enumerate(zip(arm.payloads_kg, arm.exact_settled_error_max_mm)):
        colour = f"C{k}"
        ax.plot(
            arm.static_resolutions_deg, arm.static_shift_mm[pl], "--", color=colour, lw=1, alpha=0.8
        )
        ax.plot(
            arm.resolutions_deg,
            [arm.rows[(r, pl)]["settled_shift_max_mm"] for r in arm.resolutions_deg],
            "o-",
            color=colour,
            label=f"payload {pl:g} kg (settled error {exact_mm:.1f} mm exact)",
        )
    inc = arm.included
    ax.plot(
        arm.resolutions_deg,
        [inc.rows[r]["settled_error_max_mm"] for r in arm.resolutions_deg],
        "ks-",
        label=f"{inc.payload_kg:g} kg in the table: settled error (exact twin "
        f"{inc.exact_settled_error_max_mm:.3f} mm)",
    )
    ax.plot(arm.static_resolutions_deg, inc.static_shift_mm, "k--", lw=1, alpha=0.8)
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="table resolution [deg]",
        ylabel="settled shift |p_table - p_exact|; settled error [mm]",
        title=f"{arm.label}: what the table moves the tool",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)


def settled_shift_figure(r: Result):
    """settled_error_vs_resolution.png: one panel per arm."""
    fig = arm_panels(r.arms, draw_settled_shift, panel_width_in=5.2, height_in=4.4)
    footnote(
        fig,
        f"Markers: closed-loop runs; dashed: static rest pose (no simulation).  Exact = the "
        f"same PD servo with a {r.exact_resolution_deg:g} deg table.\nColoured: the payload is "
        "unknown to both; black: the payload is in the table (and the exact twin).",
        bottom=0.08,
    )
    return fig


def draw_torque_difference(ax, arm: ArmResult) -> None:
    """Motor-torque differences (N m) against resolution, with the interpolation error."""
    res = arm.resolutions_deg
    for k, pl in enumerate(arm.payloads_kg):
        for joint, style in (("shoulder", "o-"), ("elbow", "s:")):
            ax.plot(
                res,
                [arm.rows[(r, pl)][f"torque_difference_max_{joint}_N_m"] for r in res],
                style,
                color=f"C{k}",
                ms=4,
                label=f"max |du| {joint}, {pl:g} kg",
            )
    ax.plot(
        res,
        [
            max(arm.table_error[r]["max_T2s_error_N_m"], arm.table_error[r]["max_T3s_error_N_m"])
            for r in res
        ],
        "k--",
        lw=1.5,
        label="table interpolation error (max)",
    )
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="table resolution [deg]",
        ylabel="motor torque difference vs exact [N m]",
        title=f"{arm.label}: torque, table vs exact",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)


def torque_difference_figure(r: Result):
    """torque_difference_vs_resolution.png: one panel per arm."""
    fig = arm_panels(r.arms, draw_torque_difference, panel_width_in=5.2, height_in=4.4)
    lay_out(fig)
    return fig


def interpolation_figure(r: Result):
    """table_interpolation_error.png: max and RMS interpolation error (N m), every arm."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.5, 4.4))
    ax = fig.subplots()
    for col, arm in enumerate(r.arms):
        res, err = arm.resolutions_deg, arm.table_error
        for key, style in (("max_T2s_error_N_m", "o-"), ("max_T3s_error_N_m", "s-")):
            ax.plot(
                res,
                [err[x][key] for x in res],
                style,
                color=f"C{col}",
                label=f"{arm.label}, {'T2s' if 'T2s' in key else 'T3s'} max",
            )
        ax.plot(
            res,
            [err[x]["rms_T2s_error_N_m"] for x in res],
            ":",
            color=f"C{col}",
            label=f"{arm.label}, T2s RMS",
        )
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="table resolution [deg]",
        ylabel="|T_table - T_exact| [N m]",
        title="Gravity table interpolation error (random poses)",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    lay_out(fig)
    return fig


def figures(r: Result, out_dir: Path) -> list[Path]:
    """settled_error_vs_resolution.png, torque_difference_vs_resolution.png,
    table_interpolation_error.png."""
    return [
        save_figure(settled_shift_figure(r), out_dir / "settled_error_vs_resolution.png"),
        save_figure(torque_difference_figure(r), out_dir / "torque_difference_vs_resolution.png"),
        save_figure(interpolation_figure(r), out_dir / "table_interpolation_error.png"),
    ]


def arm_verdict(arm: ArmResult) -> str:
    """What the headline table moves the settled tool, against the payload's error."""
    h = arm.headline
    shift, payload_err = h.settled_shift_max_mm, h.payload_error_mm
    return (
        f"{arm.label}: a {h.resolution_deg:g} deg table moves the settled tool by at most "
        f"{shift:.2f} mm from exact compensation ({100 * shift / payload_err:.2f}% of the "
        f"{payload_err:.1f} mm a {h.heaviest_payload_kg:g} kg unmodelled payload causes; "
        f"{h.coarsest_settled_shift_max_mm:.2f} mm at {h.coarsest_resolution_deg:g} deg, "
        f"order h^{arm.static_order:.1f})"
    )


def included_verdict(arm: ArmResult) -> str:
    """With the payload in the table: the settled error per the headline and the coarsest
    resolution, against the same payload unmodelled."""
    inc, h = arm.included, arm.headline
    r5, rc = h.resolution_deg, h.coarsest_resolution_deg
    unmodelled = arm.included_unmodelled_settled_error_max_mm
    return (
        f"{arm.label}: {inc.rows[r5]['settled_error_max_mm']:.2f} mm at {r5:g} deg "
        f"({inc.rows[rc]['settled_error_max_mm']:.2f} mm at {rc:g} deg, order "
        f"h^{inc.static_order:.1f}; exact twin {inc.exact_settled_error_max_mm:.3f} mm) against "
        f"{unmodelled:.1f} mm with the {inc.payload_kg:g} kg unmodelled"
    )


def verdict(r: Result) -> str:
    """Holds where the headline table's shift is under 5 % of the payload's error on every
    arm and, with the payload in the table, the headline table's settled error is under
    5 % of that payload's unmodelled error; the table's cost is payload-free where its
    spread is under 20 % of the coarsest."""
    holds = all(arm.headline.shift_over_payload_error < 0.05 for arm in r.arms)
    included = [arm for arm in r.arms if arm.included.payload_kg in arm.payloads_kg]
    holds = holds and all(a.included_settled_error_over_unmodelled < 0.05 for a in included)
    payload_free = all(
        arm.headline.shift_spread_across_payloads_max_mm
        < 0.2 * arm.headline.coarsest_settled_shift_max_mm
        for arm in r.arms
    )
    return (
        (
            "holds"
            if holds
            else "holds only partly (the table's own error is not small against the payload's)"
        )
        + (" on both presets: " if len(r.arms) > 1 else ": ")
        + "; ".join(arm_verdict(arm) for arm in r.arms)
        + (
            "; the table's cost is the same for every payload, so with the payload left out "
            "what limits accuracy is the payload the table does not hold, not the table"
            if holds and payload_free
            else ""
        )
        + (
            ". With the payload in the table (the paper's Fig. 5 scheme) the table's "
            "resolution is the only error left, and it sets the accuracy: "
            + "; ".join(included_verdict(a) for a in included)
            if included
            else ""
        )
    )


register(
    AnalysisDef(
        name="gravity_database",
        parameters=Parameters,
        compute=compute,
        figures=figures,
        verdict=verdict,
    )
)
