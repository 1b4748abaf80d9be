"""Claim 4 (report, section 4(a), Figure 5): the static torques T2s, T3s can be
"pre-calculated and stored in the robot control memory, ideally in a data base"; on
motion the database supplies the static torque of the instantaneous pose and the
controller adds the dynamic torque.

Method.  The report's scheme is the ``pd_gravity_table`` servo: independent-joint PD
plus the static torque interpolated bilinearly from a table with nodes every
``resolution`` degrees in (theta2, theta3) (models/gravity_database.py).  It is compared
with *exact* model-based compensation, the same PD servo with the exact static torque of
the controller's model.  That exact law is realised as the same servo with a very fine
table (``exact_resolution_deg``, default 0.1 deg), whose interpolation error is measured
and reported (about 1e-4 N m, a hundred times below the 1 deg table's); the only
difference between a run and its exact twin is then the table's resolution.  The
payload is not in the controller's model (``model_payload: none``) in either, so the
payload's own error is the same in both and the comparison isolates the table.

For each arm, table resolution and payload, closed-loop runs of the task give: the
settled error (tool error at the end of each dwell), the *settled shift* (max over the
set-points of |p_tool,table - p_tool,exact| at the end of the dwell: what the table alone
moves the tool), the largest tool-path difference along the task, the largest
motor-torque difference max_t |u_table - u_exact| and the peak-torque difference per
drive.  The table's interpolation error (max and RMS |T_table - T_exact| over random
poses) comes from ``interpolation_error_N_m`` against the closed-form static torques,
and a dense static curve (``static_settled_pose``: the servo's rest pose, no simulation)
fills in the resolutions between the simulated ones.

Parameters: resolutions_deg (closed-loop table resolutions), static_resolutions_deg
(the dense static curve: [min, max, points], log-spaced), exact_resolution_deg,
payloads_kg (per arm label, or one list for all), model_payload (the controller's
payload belief), samples (random poses for the interpolation error).
"""

from __future__ import annotations

import numpy as np

from design import paper_parameters
from design.settings import ControllerSettings, EvaluationSettings
from models import paper
from models.controllers import build_controller_model, model_payload_kg
from models.gravity_database import interpolation_error_N_m
from models.kinematics import tool_position
from models.perfect_tracking import static_settled_pose
from optimisation.evaluation import evaluate
from optimisation.metrics.error import settled_indices
from optimisation.analyses import Findings, analysis
from optimisation.reporting.figures import save_figure

DRIVES = ("waist", "shoulder", "elbow")


def per_arm(value, label: str):
    """A parameter given either as one value for every arm or as {label: value}."""
    return value[label] if isinstance(value, dict) else value


def compare_runs(table, exact, trajectory) -> dict[str, float]:
    """Differences of a table run against its exact twin (same arm, payload, gains)."""
    n = min(len(table.t_s), len(exact.t_s))
    err_t = np.linalg.norm(table.tool_position_m - table.tool_reference_m, axis=1)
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
    for j, name in enumerate(DRIVES):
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


@analysis("gravity_database")
def gravity_database(a, *, quick: bool = False) -> Findings:
    """Parameters: see the module docstring."""
    par = a.parameters(quick=quick)
    resolutions = [float(r) for r in par.get("resolutions_deg", [1, 2, 5, 10, 20])]
    lo, hi, n_static = par.get("static_resolutions_deg", [0.5, 30.0, 15])
    static_res = np.geomspace(float(lo), float(hi), int(n_static))
    exact_deg = float(par.get("exact_resolution_deg", 0.1))
    model_payload = par.get("model_payload", "none")
    samples = int(par.get("samples", 20_000))

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    numbers: dict = {"exact_resolution_deg": exact_deg}
    n_arms = len(a.arms)
    fig_e = Figure(figsize=(5.2 * n_arms, 4.4))
    ax_e = fig_e.subplots(1, n_arms, squeeze=False)[0]
    fig_t = Figure(figsize=(5.2 * n_arms, 4.4))
    ax_t = fig_t.subplots(1, n_arms, squeeze=False)[0]
    fig_i = Figure(figsize=(6.5, 4.4))
    ax_i = fig_i.subplots()
    verdict_parts = []
    for col, (label, design, task) in enumerate(a.arms):
        payloads = [float(p) for p in per_arm(par.get("payloads_kg", [0.0, 5.0, 10.0]), label)]
        exact_cs = ControllerSettings(
            gravity_resolution_rad=np.radians(exact_deg), model_payload=model_payload
        )
        # The exact twin: one run per payload.
        exact_ev = evaluate(
            design,
            task,
            EvaluationSettings(
                controller="pd_gravity_table",
                payloads_kg=tuple(payloads),
                controller_settings=exact_cs,
            ),
        )
        if exact_ev.failed:
            raise RuntimeError(f"{label}: exact-compensation run failed: {exact_ev.reason}")
        traj = exact_ev.trajectory
        believed = paper_parameters(design, payload_kg=model_payload_kg(design, exact_cs))

        def exact_static(q, p=believed):
            return paper.static_torque(p, q)

        exact_db = exact_ev.controller_model.gravity
        ie = interpolation_error_N_m(exact_db, exact_static, samples=samples)
        numbers[f"{label}_exact_table_max_error_N_m"] = max(
            ie["max_T2s_error_N_m"], ie["max_T3s_error_N_m"]
        )
        for p, run in zip(payloads, exact_ev.runs, strict=True):
            err = np.linalg.norm(run.tool_position_m - run.tool_reference_m, axis=1)
            numbers[f"{label}_exact_{p:g}kg_settled_error_max_mm"] = float(
                err[settled_indices(run, traj)].max() * 1e3
            )

        table_err, rows = {}, {}
        for res in resolutions:
            cs = ControllerSettings(
                gravity_resolution_rad=np.radians(res), model_payload=model_payload
            )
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
                raise RuntimeError(f"{label}, {res:g} deg table: run failed: {ev.reason}")
            ie = interpolation_error_N_m(ev.controller_model.gravity, exact_static, samples=samples)
            table_err[res] = ie
            for key, value in ie.items():
                numbers[f"{label}_{res:g}deg_{key}"] = value
            for p, run, twin in zip(payloads, ev.runs, exact_ev.runs, strict=True):
                row = compare_runs(run, twin, traj)
                rows[(res, p)] = row
                for key, value in row.items():
                    numbers[f"{label}_{res:g}deg_{p:g}kg_{key}"] = value

        # Dense static curve (no simulation) between and beyond the simulated resolutions.
        exact_rest = rest_tool_positions(exact_ev.controller_model, exact_cs, traj, payloads)
        static = {p: [] for p in payloads}
        for r in static_res:
            cs = ControllerSettings(
                gravity_resolution_rad=np.radians(r), model_payload=model_payload
            )
            model = build_controller_model(design, cs, q_nominal=traj.q_start)
            rest = rest_tool_positions(model, cs, traj, payloads)
            for p in payloads:
                shift = np.linalg.norm(rest[p] - exact_rest[p], axis=1).max()
                static[p].append(float(shift * 1e3))
        slope = loglog_slope(static_res, static[payloads[0]])
        numbers[f"{label}_static_shift_order_in_resolution"] = slope

        # Settled error and its shift against resolution.
        ax = ax_e[col]
        for k, p in enumerate(payloads):
            colour = f"C{k}"
            ax.plot(static_res, static[p], "--", color=colour, lw=1, alpha=0.8)
            ax.plot(
                resolutions,
                [rows[(r, p)]["settled_shift_max_mm"] for r in resolutions],
                "o-",
                color=colour,
                label=f"payload {p:g} kg (settled error "
                f"{numbers[f'{label}_exact_{p:g}kg_settled_error_max_mm']:.1f} mm exact)",
            )
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="table resolution [deg]",
            ylabel="settled shift |p_table - p_exact| [mm]",
            title=f"{label}: what the table moves the tool",
        )
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)

        # Torque differences against resolution, with the table's interpolation error.
        ax = ax_t[col]
        for k, p in enumerate(payloads):
            for joint, style in (("shoulder", "o-"), ("elbow", "s:")):
                ax.plot(
                    resolutions,
                    [rows[(r, p)][f"torque_difference_max_{joint}_N_m"] for r in resolutions],
                    style,
                    color=f"C{k}",
                    ms=4,
                    label=f"max |du| {joint}, {p:g} kg",
                )
        ax.plot(
            resolutions,
            [
                max(table_err[r]["max_T2s_error_N_m"], table_err[r]["max_T3s_error_N_m"])
                for r in resolutions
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
            title=f"{label}: torque, table vs exact",
        )
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6, ncol=2)

        for key, style in (("max_T2s_error_N_m", "o-"), ("max_T3s_error_N_m", "s-")):
            ax_i.plot(
                resolutions,
                [table_err[r][key] for r in resolutions],
                style,
                color=f"C{col}",
                label=f"{label}, {'T2s' if 'T2s' in key else 'T3s'} max",
            )
        ax_i.plot(
            resolutions,
            [table_err[r]["rms_T2s_error_N_m"] for r in resolutions],
            ":",
            color=f"C{col}",
            label=f"{label}, T2s RMS",
        )

        # Headline: the report's likely table (5 deg, or the nearest simulated) at the
        # heaviest payload, against the payload's own error.
        r5 = min(resolutions, key=lambda r: abs(r - 5.0))
        p_max = max(payloads)
        shift5 = max(rows[(r5, p)]["settled_shift_max_mm"] for p in payloads)
        r_max = max(resolutions)
        shift_max = max(rows[(r_max, p)]["settled_shift_max_mm"] for p in payloads)
        payload_err = numbers[f"{label}_exact_{p_max:g}kg_settled_error_max_mm"]
        numbers[f"{label}_headline_resolution_deg"] = r5
        numbers[f"{label}_headline_settled_shift_max_mm"] = shift5
        numbers[f"{label}_coarsest_settled_shift_max_mm"] = shift_max
        numbers[f"{label}_headline_torque_difference_max_N_m"] = max(
            rows[(r5, p)][f"torque_difference_max_{j}_N_m"]
            for p in payloads
            for j in ("shoulder", "elbow")
        )
        numbers[f"{label}_headline_payload_error_mm"] = payload_err
        numbers[f"{label}_headline_shift_over_payload_error"] = shift5 / payload_err
        # Does the table's cost depend on the payload?  Spread of the shift across payloads.
        spread = max(
            max(rows[(r, p)]["settled_shift_max_mm"] for p in payloads)
            - min(rows[(r, p)]["settled_shift_max_mm"] for p in payloads)
            for r in resolutions
        )
        numbers[f"{label}_shift_spread_across_payloads_max_mm"] = spread
        verdict_parts.append(
            f"{label}: a {r5:g} deg table moves the settled tool by at most {shift5:.2f} mm "
            f"from exact compensation ({100 * shift5 / payload_err:.2f}% of the "
            f"{payload_err:.1f} mm a {p_max:g} kg unmodelled payload causes; "
            f"{shift_max:.2f} mm at {r_max:g} deg, order h^{slope:.1f})"
        )

    fig_e.text(
        0.01,
        0.01,
        f"Markers: closed-loop runs; dashed: static rest pose (no simulation).  Exact = the "
        f"same PD servo with a {exact_deg:g} deg table.  The payload is unknown to both.",
        fontsize=8,
    )
    fig_e.tight_layout(rect=(0, 0.05, 1, 1))
    fig_t.tight_layout()
    ax_i.set(
        xscale="log",
        yscale="log",
        xlabel="table resolution [deg]",
        ylabel="|T_table - T_exact| [N m]",
        title="Gravity table interpolation error (random poses)",
    )
    ax_i.grid(True, which="both", alpha=0.3)
    ax_i.legend(fontsize=8)
    fig_i.tight_layout()
    figures = [
        save_figure(fig_e, a.out_dir / "settled_error_vs_resolution.png"),
        save_figure(fig_t, a.out_dir / "torque_difference_vs_resolution.png"),
        save_figure(fig_i, a.out_dir / "table_interpolation_error.png"),
    ]
    holds = all(numbers[f"{lbl}_headline_shift_over_payload_error"] < 0.05 for lbl, _, _ in a.arms)
    payload_free = all(
        numbers[f"{lbl}_shift_spread_across_payloads_max_mm"]
        < 0.2 * numbers[f"{lbl}_coarsest_settled_shift_max_mm"]
        for lbl, _, _ in a.arms
    )
    verdict = (
        (
            "holds"
            if holds
            else "holds only partly (the table's own error is not small against the payload's)"
        )
        + (" on both presets: " if n_arms > 1 else ": ")
        + "; ".join(verdict_parts)
        + (
            "; the table's cost is the same for every payload, so what limits accuracy is the "
            "payload the table does not hold, not the table"
            if holds and payload_free
            else ""
        )
    )
    return Findings(numbers=numbers, figures=[f.name for f in figures], verdict=verdict)
