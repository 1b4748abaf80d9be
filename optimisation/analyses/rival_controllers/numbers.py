"""Claim 6's numbers for findings.json (optimisation/analyses/rival_controllers/).

Keys, with L the preset label and V the variant (runs.py):
``L_V_payload_{p}kg_{metric}`` the nominal arm's runs; ``L_V_{error}_payload_{p}kg_{metric}``
each plant error's runs; ``L_V_bandwidth_rad_per_s``, ``L_V_tuned`` (1: max_bandwidth
found a w within the drives), ``L_V_kp_{drive}_N_m_per_rad``/``kd``; the summaries below
(``summary``); ``L_V_belief_inertia_{e}_tool_error_max_mm`` the belief errors;
``L_V_cycle1_/cycleN_settled_error_max_mm`` and ``adaptation_ratio``; MRAC's adapted gains
against its initial ones; ``L_V_drake_payload_{p}kg_*`` the Drake re-runs.

The typed parts are taken from the runs once (``gains_of``, ``layer_fractions``,
``summary_of``, ``mrac_gains_of``); the keys are then built from the typed result alone
(``numbers``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from design.arm import JOINT_NAMES
from models.controllers import sliding_slope_per_s
from optimisation.analyses.rival_controllers import runs as runs_
from optimisation.analyses.rival_controllers.result import Gains, MracGains, Summary

if TYPE_CHECKING:
    from optimisation.analyses.rival_controllers.result import ArmResult, Result, VariantResult


def _all_ok(rows, key: str) -> bool:
    """Whether every row's ``key`` is 1."""
    return all(r.get(key, 0.0) == 1.0 for r in rows)


def summary_of(payloads_kg: tuple[float, ...], rows, error_rows: dict) -> Summary:
    """A variant's summaries (``Summary``) from its nominal ``rows`` (one per payload, kg)
    and its plant-error rows."""
    payloads = np.array(payloads_kg)
    growth = []
    for key in ("tool_error_max_mm", "settled_error_max_mm"):
        y = np.array([r[key] for r in rows])
        ok = np.isfinite(y)
        growth.append(float(np.polyfit(payloads[ok], y[ok], 1)[0] if ok.sum() > 1 else np.nan))
    change = []
    for key in ("tool_error_max_mm", "settled_error_max_mm"):
        changes = [
            abs(e[key] - rows[payloads_kg.index(m)][key]) for (_, m), e in error_rows.items()
        ]
        change.append(float(max(changes)) if changes else np.nan)
    light = payloads_kg.index(min(payloads_kg))
    base = rows[light]["tool_error_max_mm"]
    light_changes = [
        abs(e["tool_error_max_mm"] - base)
        for (_, m), e in error_rows.items()
        if m == min(payloads_kg)
    ]
    every = list(rows) + list(error_rows.values())
    return Summary(
        error_growth_mm_per_kg=growth[0],
        settled_error_growth_mm_per_kg=growth[1],
        plant_error_change_mm=change[0],
        plant_error_settled_change_mm=change[1],
        plant_error_sensitivity=float(max(light_changes) / base) if light_changes else np.nan,
        all_settled=_all_ok(every, "settled"),
        all_within_drive_limits=_all_ok(every, "within_drive_limits"),
    )


def gains_of(run: runs_.VariantRun) -> Gains | None:
    """The variant's gains as they ran (None without a trajectory)."""
    if run.ev.trajectory is None:
        return None
    model = run.ev.controller_model
    kp, kd = np.ravel(model.kp), np.ravel(model.kd)
    m_y = np.ravel(model.nominal_inertia_kg_m2)
    n = len(JOINT_NAMES)
    gains = Gains(
        kp_N_m_per_rad=tuple(float(kp[j]) for j in range(n)),
        kd_N_m_s_per_rad=tuple(float(kd[j]) for j in range(n)),
        bandwidth_rad_per_s=tuple(float(np.sqrt(kp[j] / m_y[j])) for j in range(n)),
    )
    if run.law != "sliding_mode":
        return gains
    u1 = np.asarray(model.switching_torque_N_m)[..., 0, :].ravel()
    bound = run.ev.settings.controller_settings.disturbance_bound_N_m
    return Gains(
        kp_N_m_per_rad=gains.kp_N_m_per_rad,
        kd_N_m_s_per_rad=gains.kd_N_m_s_per_rad,
        bandwidth_rad_per_s=gains.bandwidth_rad_per_s,
        switching_torque_N_m=tuple(float(u1[j]) for j in range(n)),
        boundary_layer_rad=tuple(float(x) for x in np.ravel(model.boundary_layer_rad)[:n]),
        disturbance_bound_N_m=None if bound is None else tuple(float(bound[j]) for j in range(n)),
    )


def layer_fractions(run: runs_.VariantRun) -> dict[float, float]:
    """Sliding mode (with a trajectory): per finished nominal run (payload kg), the share
    of logged samples in which some drive's state was outside its boundary layer, where
    the law switches: with the feed-forward (Slotine and Li's law) |S| > C phi,
    S = -C e + w; without it |e| > phi or |w| > C phi (inside it that law with
    layer_stiffness_ratio 1 is the PD servo, models/controllers.switching_rule), with
    e = B^T (q_ref - q) and w = B^T (v - v_ref).  Empty for the other laws."""
    if run.law != "sliding_mode" or run.ev.trajectory is None:
        return {}
    model = run.ev.controller_model
    phi = np.ravel(model.boundary_layer_rad)
    slope = sliding_slope_per_s(run.ev.settings.controller_settings)
    out = {}
    for r in runs_.nominal_runs(run.ev):
        if r.failed:
            continue
        e = (r.q_ref_rad - r.q_rad) @ model.B  # rows: e = B^T (q_ref - q)
        w = (r.v_rad_per_s - r.v_ref_rad_per_s) @ model.B
        if run.ev.settings.controller_settings.sliding_feedforward:  # |S| > C phi, S = -C e + w
            outside = np.any(np.abs(w - slope * e) > slope * phi, axis=-1)
        else:
            outside = np.any((np.abs(e) > phi) | (np.abs(w) > slope * phi), axis=-1)
        out[r.payload_kg] = float(outside.mean())
    return out


def mrac_gains_of(mrac: runs_.VariantRun) -> MracGains:
    """MRAC's final adapted Kp, Kd at the heaviest payload against their initial values."""
    kp, kd, kp0, kd0 = runs_.mrac_final_gains(mrac)
    m_y = np.ravel(mrac.ev.controller_model.nominal_inertia_kg_m2)
    joints = range(len(JOINT_NAMES))
    return MracGains(
        kp_N_m_per_rad=tuple(float(kp[j]) for j in joints),
        kd_N_m_s_per_rad=tuple(float(kd[j]) for j in joints),
        kp_ratio=tuple(float(kp[j] / kp0[j]) for j in joints),
        kd_ratio=tuple(float(kd[j] / kd0[j]) for j in joints),
        bandwidth_rad_per_s=tuple(float(np.sqrt(kp[j] / m_y[j])) for j in joints),
    )


def gain_numbers(key: str, v: VariantResult) -> dict[str, float]:
    """The variant's gains, bandwidths and, for sliding mode, switching torque, boundary
    layer (a flag where unbounded: JSON has no infinity), disturbance bound and the share
    outside the layer per payload."""
    g, n = v.gains, {}
    if g is None:
        return n
    for j, joint in enumerate(JOINT_NAMES):
        n[f"{key}_kp_{joint}_N_m_per_rad"] = g.kp_N_m_per_rad[j]
        n[f"{key}_kd_{joint}_N_m_s_per_rad"] = g.kd_N_m_s_per_rad[j]
        n[f"{key}_bandwidth_{joint}_rad_per_s"] = g.bandwidth_rad_per_s[j]
        if g.switching_torque_N_m is not None:
            n[f"{key}_switching_torque_{joint}_N_m"] = g.switching_torque_N_m[j]
            layer = g.boundary_layer_rad[j]
            n[f"{key}_boundary_layer_unbounded_{joint}"] = float(not np.isfinite(layer))
            if np.isfinite(layer):
                n[f"{key}_boundary_layer_{joint}_rad"] = layer
            if g.disturbance_bound_N_m is not None:
                n[f"{key}_disturbance_bound_{joint}_N_m"] = g.disturbance_bound_N_m[j]
    for m, share in v.outside_layer_fraction.items():
        n[f"{key}_payload_{m:g}kg_outside_layer_fraction"] = share
    return n


def summary_numbers(key: str, s: Summary) -> dict[str, float]:
    """The summaries under ``key`` (the flags as 1 / 0)."""
    return {
        f"{key}_error_growth_mm_per_kg": s.error_growth_mm_per_kg,
        f"{key}_settled_error_growth_mm_per_kg": s.settled_error_growth_mm_per_kg,
        f"{key}_plant_error_change_mm": s.plant_error_change_mm,
        f"{key}_plant_error_settled_change_mm": s.plant_error_settled_change_mm,
        f"{key}_plant_error_sensitivity": s.plant_error_sensitivity,
        f"{key}_all_settled": float(s.all_settled),
        f"{key}_all_within_drive_limits": float(s.all_within_drive_limits),
    }


def variant_numbers(arm: ArmResult, v: VariantResult, r: Result) -> dict[str, float]:
    """Every number of one variant, keyed ``{label}_{variant}_...``."""
    key = f"{arm.label}_{v.variant}"
    n: dict[str, float] = {f"{key}_tuned": float(v.tuned)}
    if np.isfinite(v.bandwidth_rad_per_s):  # fixed gains have none (NaN)
        n[f"{key}_bandwidth_rad_per_s"] = v.bandwidth_rad_per_s
    n.update(gain_numbers(key, v))
    for m, row in zip(arm.payloads_kg, v.rows):
        n.update({f"{key}_payload_{m:g}kg_{name}": x for name, x in row.items()})
    for (error, m), row in v.error_rows.items():
        n.update({f"{key}_{error}_payload_{m:g}kg_{name}": x for name, x in row.items()})
    n.update(summary_numbers(key, v.summary))
    if v.belief_mm:
        for e, x in zip(r.inertia_errors, v.belief_mm):
            n[f"{key}_belief_inertia_{e:+g}_tool_error_max_mm"] = x
        n[f"{key}_belief_inertia_error_sensitivity"] = v.belief_inertia_error_sensitivity
    if v.adaptation is not None:
        n[f"{key}_cycle1_settled_error_max_mm"] = v.adaptation.first_mm
        n[f"{key}_cycle{r.cycles}_settled_error_max_mm"] = v.adaptation.last_mm
        n[f"{key}_adaptation_ratio"] = v.adaptation_ratio
    return n


def mrac_gain_numbers(label: str, g: MracGains) -> dict[str, float]:
    """MRAC's final adapted gains, their ratios to the initial ones and the bandwidth."""
    n = {}
    for j, joint in enumerate(JOINT_NAMES):
        n[f"{label}_mrac_final_kp_{joint}_N_m_per_rad"] = g.kp_N_m_per_rad[j]
        n[f"{label}_mrac_final_kd_{joint}_N_m_s_per_rad"] = g.kd_N_m_s_per_rad[j]
        n[f"{label}_mrac_final_kp_ratio_{joint}"] = g.kp_ratio[j]
        n[f"{label}_mrac_final_kd_ratio_{joint}"] = g.kd_ratio[j]
        n[f"{label}_mrac_final_bandwidth_{joint}_rad_per_s"] = g.bandwidth_rad_per_s[j]
    return n


def arm_numbers(arm: ArmResult, r: Result) -> dict[str, float]:
    """One preset's numbers: every variant's, MRAC's gains, the Drake check."""
    label = arm.label
    n: dict[str, float] = {
        # the fastest drive's ceiling, as a variant's w is the fastest drive's
        f"{label}_bandwidth_ceiling_rad_per_s": max(arm.ceiling_rad_per_s),
        f"{label}_heavy_payload_kg": max(arm.payloads_kg),
        f"{label}_light_payload_kg": min(arm.payloads_kg),
    }
    for j, joint in enumerate(JOINT_NAMES):
        n[f"{label}_bandwidth_ceiling_{joint}_rad_per_s"] = arm.ceiling_rad_per_s[j]
        n[f"{label}_resonance_{joint}_rad_per_s"] = arm.resonance_rad_per_s[j]
    for v in arm.variants:
        n.update(variant_numbers(arm, v, r))
        if v.variant == "mrac":
            n.update(mrac_gain_numbers(label, arm.mrac_gains))
    heavy = max(arm.payloads_kg)
    for variant, drake in arm.drake.items():
        for name, x in drake.items():
            n[f"{label}_{variant}_drake_payload_{heavy:g}kg_{name}"] = x
            batch = arm.row(variant, heavy)[name]
            n[f"{label}_{variant}_batch_minus_drake_payload_{heavy:g}kg_{name}"] = batch - x
    return n


def numbers(r: Result) -> dict[str, float]:
    """findings.json's numbers, from the typed result: every preset's, then the count of
    failed runs."""
    n: dict[str, float] = {}
    for arm in r.arms:
        n.update(arm_numbers(arm, r))
    n["failed_runs"] = len(r.failures)
    return n
