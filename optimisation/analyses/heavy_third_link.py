"""Claim 2 (report, abstract and section 5): "The third link should be heavily built to
offset the gripper loading effect" (with "a balanced design for the third link").

Method.  The link-3 mass is swept as multiples of the preset's own
(``design.space.set_field(design, "link3.mass_kg", m)``: a uniform density change, so
the geometry, centroid and section stay and every inertia scales with the mass), and
at each mass the counterweight is re-balanced for ``balance_payload_kg``
(``design.balanced``: c3 = 0 with the empty gripper), so a heavier link also carries
a heavier counterweight.  Each design runs the task carrying each payload under the
report's servo, ``pd_gravity_table`` (PD + gravity table) whose model has no payload
(``model_payload: none``): the payload is the "gripper loading" the controller does not
know.  Two tunings:

* ``tuned``: gains from a fixed bandwidth on each design's own inertia,
  Kp = M_y omega^2, Kd = 2 zeta omega M_y, so a heavier link gets stiffer servos;
* ``fixed``: the base design's (preset link mass, balanced) Kp and Kd for every mass,
  so the finding cannot come from the tuning rule alone.

Measured: the settled error (dense sweep: the servo's static rest pose,
``settled_error_static_mm``; a few masses confirmed by closed-loop simulation, which
also gives the largest tool error along the task), the payload's structural deflection
of the tube links (trallfa only; the PUMA preset has explicit inertias and no tube
section, so it has none), the peak total actuator power and the positive work per
cycle (inverse dynamics of the reference for the dense sweep, closed-loop runs for the
confirmations), and whether perfect tracking stays within the drives' torque limits.
Because the density rule leaves the tube section (and so its stiffness) unchanged, a
second variant for deflection builds the heavier link by scaling its tube section
geometrically (outer diameter and wall by sqrt(mass ratio)).

Where the extra mass stops paying (tuned gains, per payload > 0): the smallest swept
mass m at which adding ``step_factor`` x the preset's link-3 mass cuts the settled
error by less than ``min_error_reduction`` while raising the peak power by more than
``max_power_rise`` (None: not within the sweep); and the drive limit: the largest
swept mass whose perfect-tracking torques stay within the drives' limits.

Parameters: mass_factors (dense sweep, multiples of the preset link-3 mass),
closed_loop_factors (the masses simulated in closed loop), payloads_kg (per arm label
or one list), balance_payload_kg, step_factor, min_error_reduction, max_power_rise.
The dense sweep's rows are written to sweep.csv and the closed-loop rows to
closed_loop.csv beside the figures.
"""

from __future__ import annotations

import csv
import math
from dataclasses import replace

import numpy as np

from design import balanced, composite_third_link
from design.settings import ControllerSettings, EvaluationSettings
from design.space import get_field, set_field
from optimisation.evaluation import evaluate
from optimisation.metrics import per_payload_metrics
from optimisation.analyses import Findings, analysis
from optimisation.reporting.figures import save_figure

GAINS = ("tuned", "fixed")
DRIVES = ("waist", "shoulder", "elbow")
MODEL_METRICS = (
    "settled_error_static_mm",
    "peak_total_power_W",
    "energy_per_cycle_J",
    "within_drive_limits",
    "payload_deflection_max_mm",
    "peak_torque_shoulder_N_m",
    "peak_torque_elbow_N_m",
)
LOOP_METRICS = (
    "settled_error_max_mm",
    "tool_error_max_mm",
    "total_error_max_mm",
    "peak_total_power_W",
    "energy_per_cycle_J",
    "torque_margin_waist",
    "torque_margin_shoulder",
    "torque_margin_elbow",
)


def per_arm(value, label: str):
    """A parameter given either as one value for every arm or as {label: value}."""
    return value[label] if isinstance(value, dict) else value


def heavy_design(base, factor: float, *, balance_payload_kg: float, geometric: bool = False):
    """The preset with link 3 ``factor`` times as heavy, counterweight re-balanced.

    ``geometric``: scale the tube section's diameter and wall by sqrt(factor) (a bigger,
    stiffer tube of the same density) instead of its density."""
    if geometric:
        s = math.sqrt(factor)
        sec = base.link3.section
        link = replace(
            base.link3,
            section=replace(
                sec,
                outer_diameter_m=sec.outer_diameter_m * s,
                wall_thickness_m=sec.wall_thickness_m * s,
            ),
        )
        design = replace(base, link3=link)
    else:
        m0 = get_field(base, "link3.mass_kg")
        design = set_field(base, "link3.mass_kg", m0 * factor)
    return balanced(design, payload_kg=balance_payload_kg)


def fixed_gain_settings(base_balanced, task) -> ControllerSettings:
    """The base design's tuned Kp, Kd (fixed bandwidth on its inertia), as fixed gains."""
    ev = evaluate(base_balanced, task, EvaluationSettings(fidelity="perfect_tracking", payloads_kg=(0.0,)))
    model = ev.controller_model
    return ControllerSettings(
        kp_N_m_per_rad=tuple(float(k) for k in model.kp),
        kd_N_m_s_per_rad=tuple(float(k) for k in model.kd),
    )


def rows_by_payload(ev, names) -> dict[float, dict]:
    out = {}
    for row in per_payload_metrics(ev):
        out[row["payload_kg"]] = {
            "failed": row["failed"],
            "reason": row["reason"],
            **{k: row[k] for k in names if k in row},
        }
    return out


def stop_paying_factor(factors, error, power, *, step, min_error_reduction, max_power_rise):
    """The smallest swept factor f at which going to f + step cuts the error by less than
    ``min_error_reduction`` while raising the power by more than ``max_power_rise``."""
    f = np.asarray(factors, float)
    for fi, e1, p1 in zip(f, error, power, strict=True):
        if fi + step > f[-1] + 1e-12:
            break
        e2 = float(np.interp(fi + step, f, error))
        p2 = float(np.interp(fi + step, f, power))
        if 1.0 - e2 / e1 < min_error_reduction and p2 / p1 - 1.0 > max_power_rise:
            return float(fi)
    return None


def split_line(ax, x, y, limit, colour, label=None):
    """Plot y(x) solid up to ``limit`` (the drive-limit mass) and dotted beyond it."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    inside = x <= (limit if limit is not None else -np.inf) + 1e-9
    ax.plot(x[inside], y[inside], "-", color=colour, label=label)
    k = max(int(inside.sum()) - 1, 0)
    ax.plot(x[k:], y[k:], ":", color=colour, lw=1.2, alpha=0.8)


def error_legend(payloads):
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


def write_csv(path, rows: list[dict]) -> None:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


@analysis("heavy_third_link")
def heavy_third_link(a, *, quick: bool = False) -> Findings:
    """Parameters: see the module docstring."""
    par = a.parameters(quick=quick)
    factors = sorted(float(f) for f in par.get("mass_factors", np.linspace(0.25, 4.0, 16)))
    loop_factors = sorted(float(f) for f in par.get("closed_loop_factors", [0.5, 1, 1.5, 2, 3]))
    bal_payload = float(par.get("balance_payload_kg", 0.0))
    step = float(par.get("step_factor", 1.0))
    min_cut = float(par.get("min_error_reduction", 0.10))
    max_rise = float(par.get("max_power_rise", 0.10))
    if 1.0 not in factors:
        factors = sorted([*factors, 1.0])

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    n_arms = len(a.arms)
    fig_e = Figure(figsize=(13.5, 4.2 * n_arms))
    ax_e = fig_e.subplots(n_arms, 2, squeeze=False)
    fig_p = Figure(figsize=(13.5, 4.2 * n_arms))
    ax_p = fig_p.subplots(n_arms, 2, squeeze=False)
    fig_d = Figure(figsize=(6.5, 4.4))
    ax_d = fig_d.subplots()
    has_deflection = False

    numbers: dict = {}
    sweep_rows: list[dict] = []
    loop_rows: list[dict] = []
    verdict_parts = []
    for row_i, (label, preset, task) in enumerate(a.arms):
        payloads = sorted(float(p) for p in per_arm(par.get("payloads_kg", [0, 5, 10]), label))
        p_max = payloads[-1]
        m0 = get_field(preset, "link3.mass_kg")
        base = heavy_design(preset, 1.0, balance_payload_kg=bal_payload)
        fixed = fixed_gain_settings(base, task)
        gains = {"tuned": ControllerSettings(), "fixed": fixed}
        numbers[f"{label}_base_link3_mass_kg"] = m0
        numbers[f"{label}_base_counterweight_kg"] = base.counterweight.mass_kg
        numbers[f"{label}_fixed_kp_N_m_per_rad"] = list(fixed.kp_N_m_per_rad)
        masses = [m0 * f for f in factors]

        # Dense sweep, model fidelity.
        model = {g: {p: {} for p in payloads} for g in GAINS}  # g -> p -> metric -> list
        deflection_geometric = {p: [] for p in payloads}
        kp_tuned: list[np.ndarray] = []
        counterweights: list[float] = []
        for f in factors:
            d = heavy_design(preset, f, balance_payload_kg=bal_payload)
            m3 = composite_third_link(d, payload_kg=0.0).mass_kg
            counterweights.append(d.counterweight.mass_kg)
            for g in GAINS:
                ev = evaluate(
                    d,
                    task,
                    EvaluationSettings(
                        fidelity="perfect_tracking", payloads_kg=tuple(payloads), controller_settings=gains[g]
                    ),
                )
                if g == "tuned":
                    kp_tuned.append(np.array(ev.controller_model.kp))
                for p, row in rows_by_payload(ev, MODEL_METRICS).items():
                    for k in MODEL_METRICS:
                        if k in row:
                            model[g][p].setdefault(k, []).append(row[k])
                    sweep_rows.append(
                        {
                            "arm": label,
                            "gains": g,
                            "mass_factor": f,
                            "link3_mass_kg": m0 * f,
                            "counterweight_kg": d.counterweight.mass_kg,
                            "composite_m3_kg": m3,
                            "payload_kg": p,
                            **{k: row[k] for k in MODEL_METRICS if k in row},
                        }
                    )
            if preset.link3.section is not None:
                dg = heavy_design(preset, f, balance_payload_kg=bal_payload, geometric=True)
                ev = evaluate(
                    dg, task, EvaluationSettings(fidelity="perfect_tracking", payloads_kg=tuple(payloads))
                )
                for p, row in rows_by_payload(ev, ("payload_deflection_max_mm",)).items():
                    deflection_geometric[p].append(row.get("payload_deflection_max_mm"))

        k1 = factors.index(1.0)
        k2 = int(np.argmin(np.abs(np.array(factors) - 2.0)))
        f2 = factors[k2]
        numbers[f"{label}_compared_factor"] = f2
        numbers[f"{label}_counterweight_at_{f2:g}x_kg"] = counterweights[k2]
        numbers[f"{label}_tuned_kp_ratio_{f2:g}x"] = list(kp_tuned[k2] / kp_tuned[k1])
        for g in GAINS:
            for p in payloads:
                e = model[g][p]["settled_error_static_mm"]
                numbers[f"{label}_{g}_{p:g}kg_settled_error_static_at_1x_mm"] = e[k1]
                numbers[f"{label}_{g}_{p:g}kg_settled_error_static_at_{f2:g}x_mm"] = e[k2]
                if p > 0:
                    numbers[f"{label}_{g}_{p:g}kg_error_ratio_{f2:g}x"] = e[k2] / e[k1]
        for p in payloads:
            pw = model["tuned"][p]["peak_total_power_W"]
            en = model["tuned"][p]["energy_per_cycle_J"]
            numbers[f"{label}_{p:g}kg_peak_power_at_1x_W"] = pw[k1]
            numbers[f"{label}_{p:g}kg_peak_power_at_{f2:g}x_W"] = pw[k2]
            numbers[f"{label}_{p:g}kg_power_ratio_{f2:g}x"] = pw[k2] / pw[k1]
            numbers[f"{label}_{p:g}kg_energy_at_1x_J"] = en[k1]
            numbers[f"{label}_{p:g}kg_energy_ratio_{f2:g}x"] = en[k2] / en[k1]
            ok = model["tuned"][p]["within_drive_limits"]
            feasible = [m for m, o in zip(masses, ok, strict=True) if o >= 1.0]
            numbers[f"{label}_{p:g}kg_drive_limit_mass_kg"] = max(feasible) if feasible else None
            if p > 0:
                for g in GAINS:
                    sf = stop_paying_factor(
                        factors,
                        model[g][p]["settled_error_static_mm"],
                        model[g][p]["peak_total_power_W"],
                        step=step,
                        min_error_reduction=min_cut,
                        max_power_rise=max_rise,
                    )
                    numbers[f"{label}_{g}_{p:g}kg_stop_paying_mass_kg"] = (
                        None if sf is None else sf * m0
                    )
            if "payload_deflection_max_mm" in model["tuned"][p]:
                dd = model["tuned"][p]["payload_deflection_max_mm"]
                numbers[f"{label}_{p:g}kg_deflection_at_1x_mm"] = dd[k1]
                numbers[f"{label}_{p:g}kg_deflection_at_{f2:g}x_mm"] = dd[k2]
                dg = deflection_geometric[p]
                numbers[f"{label}_{p:g}kg_deflection_thicker_tube_at_{f2:g}x_mm"] = dg[k2]

        # Closed-loop confirmations.
        loop = {g: {p: {} for p in payloads} for g in GAINS}  # g -> p -> metric -> list
        for f in loop_factors:
            d = heavy_design(preset, f, balance_payload_kg=bal_payload)
            results = {}
            for g in GAINS:
                if g == "fixed" and abs(f - 1.0) < 1e-12:
                    results[g] = results["tuned"]  # the same gains at the base mass
                    continue
                ev = evaluate(
                    d,
                    task,
                    EvaluationSettings(payloads_kg=tuple(payloads), controller_settings=gains[g]),
                )
                results[g] = rows_by_payload(ev, LOOP_METRICS)
            for g in GAINS:
                for p, row in results[g].items():
                    margins = [row.get(f"torque_margin_{j}", np.nan) for j in DRIVES]
                    saturated = bool(not row["failed"] and min(margins) < 1e-6)
                    for k in LOOP_METRICS:
                        loop[g][p].setdefault(k, []).append(row.get(k, np.nan))
                    loop[g][p].setdefault("failed", []).append(row["failed"])
                    loop[g][p].setdefault("saturated", []).append(saturated)
                    loop_rows.append(
                        {"arm": label, "gains": g, "mass_factor": f, "link3_mass_kg": m0 * f}
                        | {"payload_kg": p, "torque_saturated": saturated}
                        | row
                    )
                    tag = f"{label}_loop_{g}_{f:g}x_{p:g}kg"
                    numbers[f"{tag}_failed"] = bool(row["failed"])
                    numbers[f"{tag}_torque_saturated"] = saturated
                    for k in ("settled_error_max_mm", "tool_error_max_mm", "total_error_max_mm"):
                        if k in row:
                            numbers[f"{tag}_{k}"] = row[k]
                    for k in ("peak_total_power_W", "energy_per_cycle_J"):
                        if k in row:
                            numbers[f"{tag}_{k}"] = row[k]
        loop_masses = np.array([m0 * f for f in loop_factors])
        # The payload's share of the error along the task: max error at p_max minus empty.
        if 0.0 in payloads:
            for g in GAINS:
                for i, f in enumerate(loop_factors):
                    full = loop[g][p_max]["tool_error_max_mm"][i]
                    empty = loop[g][0.0]["tool_error_max_mm"][i]
                    numbers[f"{label}_loop_{g}_{f:g}x_loading_effect_along_task_mm"] = (
                        None if np.isnan(full) or np.isnan(empty) else full - empty
                    )

        # Figures: error against mass, per payload, both tunings.
        for c, g in enumerate(GAINS):
            ax = ax_e[row_i, c]
            for k, p in enumerate(payloads):
                colour = f"C{k}"
                lim = numbers[f"{label}_{p:g}kg_drive_limit_mass_kg"]
                if p > 0:  # the empty gripper's settled error is the table's alone (~0.04 mm)
                    split_line(ax, masses, model[g][p]["settled_error_static_mm"], lim, colour)
                failed = np.array(loop[g][p]["failed"])
                sat = np.array(loop[g][p]["saturated"])
                ok = ~failed
                settled = np.array(loop[g][p]["settled_error_max_mm"], float)
                track = np.array(loop[g][p]["tool_error_max_mm"], float)
                if p > 0:
                    ax.plot(loop_masses[ok], settled[ok], "o", color=colour, ms=5)
                ax.plot(loop_masses[ok], track[ok], "^:", color=colour, ms=5, lw=1)
                ax.plot(loop_masses[sat], track[sat], "kx", ms=7)
                if failed.any():
                    ax.plot(loop_masses[failed], np.full(failed.sum(), 1000.0), "X", color=colour)
                if lim is not None and lim < masses[-1]:
                    ax.axvline(lim, color=colour, ls="--", lw=0.8, alpha=0.7)
            ax.axvline(m0, color="0.5", ls=":", lw=1)
            ax.set(
                yscale="log",
                ylim=(2.0, 1500.0),
                xlabel="link-3 mass (counterweight re-balanced) [kg]",
                ylabel="tool error [mm]",
                title=f"{label}: {g} gains"
                + (" (Kp = M omega^2 per design)" if g == "tuned" else " (base design's Kp, Kd)"),
            )
            ax.grid(True, which="both", alpha=0.3)
            if c == 1:
                ax.legend(
                    handles=error_legend(payloads),
                    fontsize=7.5,
                    loc="upper left",
                    bbox_to_anchor=(1.02, 1.0),
                )
        for c, (key, ylabel) in enumerate(
            (
                ("peak_total_power_W", "peak total power [W]"),
                ("energy_per_cycle_J", "energy per cycle [J]"),
            )
        ):
            ax = ax_p[row_i, c]
            for k, p in enumerate(payloads):
                colour = f"C{k}"
                lim = numbers[f"{label}_{p:g}kg_drive_limit_mass_kg"]
                split_line(ax, masses, model["tuned"][p][key], lim, colour, label=f"{p:g} kg")
                for g, marker in (("tuned", "o"), ("fixed", "s")):
                    y = np.array(loop[g][p][key], float)
                    ok = ~np.array(loop[g][p]["failed"])
                    sat = np.array(loop[g][p]["saturated"])
                    ax.plot(
                        loop_masses[ok],
                        y[ok],
                        marker,
                        color=colour,
                        mfc="none" if g == "fixed" else colour,
                        ms=5,
                    )
                    ax.plot(loop_masses[sat], y[sat], "kx", ms=7)
                if lim is not None and lim < masses[-1]:
                    ax.axvline(lim, color=colour, ls="--", lw=0.8, alpha=0.7)
            ax.axvline(m0, color="0.5", ls=":", lw=1)
            ax.set(
                xlabel="link-3 mass (counterweight re-balanced) [kg]",
                ylabel=ylabel,
                title=f"{label}: {ylabel.split(' [')[0]}",
            )
            ax.grid(True, alpha=0.3)
            if c == 1:
                ax.legend(
                    handles=power_legend(payloads),
                    fontsize=7.5,
                    loc="upper left",
                    bbox_to_anchor=(1.02, 1.0),
                )
        if preset.link3.section is not None:
            has_deflection = True
            for k, p in enumerate(payloads):
                if p == 0:
                    continue
                ax_d.plot(
                    masses,
                    model["tuned"][p]["payload_deflection_max_mm"],
                    "-",
                    color=f"C{k}",
                    label=f"{label}, {p:g} kg, denser tube (same section)",
                )
                ax_d.plot(
                    masses,
                    deflection_geometric[p],
                    "--",
                    color=f"C{k}",
                    label=f"{label}, {p:g} kg, bigger tube (section x sqrt(mass ratio))",
                )
            ax_d.axvline(m0, color="0.5", ls=":", lw=1)

        # Verdict for this arm.
        e_t = numbers[f"{label}_tuned_{p_max:g}kg_error_ratio_{f2:g}x"]
        e_f = numbers[f"{label}_fixed_{p_max:g}kg_error_ratio_{f2:g}x"]
        pr = numbers[f"{label}_{p_max:g}kg_power_ratio_{f2:g}x"]
        er = numbers[f"{label}_{p_max:g}kg_energy_ratio_{f2:g}x"]
        lim0 = numbers[f"{label}_0kg_drive_limit_mass_kg"] if 0.0 in payloads else None
        limp = numbers[f"{label}_{p_max:g}kg_drive_limit_mass_kg"]
        kpr = numbers[f"{label}_tuned_kp_ratio_{f2:g}x"]
        numbers[f"{label}_headline_tuned_error_cut_{f2:g}x"] = 1.0 - e_t
        numbers[f"{label}_headline_fixed_error_cut_{f2:g}x"] = 1.0 - e_f
        numbers[f"{label}_headline_power_rise_{f2:g}x"] = pr - 1.0
        numbers[f"{label}_headline_energy_rise_{f2:g}x"] = er - 1.0
        text = (
            f"{label}: doubling the {m0:.1f} kg link (counterweight "
            f"{base.counterweight.mass_kg:.1f} -> {counterweights[k2]:.1f} kg) cuts the "
            f"{p_max:g} kg payload's settled error by {100 * (1 - e_t):.0f}% with re-tuned gains "
            f"(Kp x{min(kpr[1:]):.2f}-{max(kpr[1:]):.2f}) but changes it by "
            f"{100 * (e_f - 1):+.2f}% with fixed gains, for +{100 * (pr - 1):.0f}% peak "
            f"power and +{100 * (er - 1):.0f}% energy per cycle"
        )
        lo = loop_factors[0]
        if 0.0 in payloads and lo < 1.0 and 1.0 in loop_factors:
            i_lo, i_1 = 0, loop_factors.index(1.0)
            t_lo = loop["fixed"][0.0]["tool_error_max_mm"][i_lo]
            t_1 = loop["fixed"][0.0]["tool_error_max_mm"][i_1]
            numbers[f"{label}_headline_fixed_track_error_0kg_{lo:g}x_mm"] = t_lo
            numbers[f"{label}_headline_fixed_track_error_0kg_1x_mm"] = t_1
            text += (
                f"; with fixed gains a {lo:g}x link lowers the empty arm's error along the task "
                f"from {t_1:.1f} to {t_lo:.1f} mm"
            )
        if f"{label}_{p_max:g}kg_deflection_at_1x_mm" in numbers:
            text += (
                f"; the tube deflection ({numbers[f'{label}_{p_max:g}kg_deflection_at_1x_mm']:.2f}"
                f" mm) stays put (a {f2:g}x bigger tube: "
                f"{numbers[f'{label}_{p_max:g}kg_deflection_thicker_tube_at_{f2:g}x_mm']:.2f} mm)"
            )
        text += (
            f"; the drives' torque limits allow at most "
            f"{'no swept mass' if limp is None else f'{limp:.1f} kg'} of link with "
            f"{p_max:g} kg ({'none' if lim0 is None else f'{lim0:.1f} kg'} empty)"
        )
        verdict_parts.append(text)

    note = (
        "Payload unknown to the controller (model_payload none); counterweight re-balanced "
        "for the empty gripper at every mass.  Dashed verticals: heaviest link whose\n"
        "perfect-tracking torques stay within the drives' limits, per payload (colour); grey "
        "dotted: the preset's link-3 mass."
    )
    fig_e.text(0.01, 0.005, note, fontsize=7.5)
    fig_e.tight_layout(rect=(0, 0.035, 1, 1))
    fig_p.text(0.01, 0.005, note, fontsize=7.5)
    fig_p.tight_layout(rect=(0, 0.035, 1, 1))
    figures = [
        save_figure(fig_e, a.out_dir / "error_vs_link3_mass.png"),
        save_figure(fig_p, a.out_dir / "power_energy_vs_link3_mass.png"),
    ]
    if has_deflection:
        ax_d.set(
            xlabel="link-3 mass (counterweight re-balanced) [kg]",
            ylabel="payload deflection of the tool [mm]",
            title="Structural deflection under the payload",
        )
        ax_d.grid(True, alpha=0.3)
        ax_d.legend(fontsize=7)
        fig_d.tight_layout()
        figures.append(save_figure(fig_d, a.out_dir / "deflection_vs_link3_mass.png"))
    a.out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(a.out_dir / "sweep.csv", sweep_rows)
    write_csv(a.out_dir / "closed_loop.csv", loop_rows)

    holds_tuned = all(
        numbers[f"{lbl}_headline_tuned_error_cut_{numbers[f'{lbl}_compared_factor']:g}x"] > 0.1
        for lbl, _, _ in a.arms
    )
    fails_fixed = all(
        abs(numbers[f"{lbl}_headline_fixed_error_cut_{numbers[f'{lbl}_compared_factor']:g}x"])
        < 0.05
        for lbl, _, _ in a.arms
    )
    if holds_tuned and fails_fixed:
        head = (
            "holds only through the tuning rule and only up to the drive limits, on both "
            "presets: a heavier, re-balanced third link lowers the unmodelled payload's "
            "settled error only because gains tuned to a fixed bandwidth grow with its "
            "inertia, with fixed gains it changes nothing (and worsens tracking), and it "
            "costs power, energy and drive torque"
        )
    elif holds_tuned:
        head = "holds: a heavier, re-balanced link 3 lowers the payload's settled error"
    else:
        head = "fails: a heavier link 3 does not lower the payload's settled error"
    verdict = head + " (" + "; ".join(verdict_parts) + ")"
    return Findings(numbers=numbers, figures=[f.name for f in figures], verdict=verdict)
