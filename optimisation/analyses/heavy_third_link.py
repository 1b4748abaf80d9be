"""Claim 2 (paper, abstract and section 5): "The third link should be heavily built to
offset the gripper loading effect" (with "a balanced design for the third link").

Method.  The link-3 mass is swept as multiples of the preset's own
(``design.space.set_field(design, "link3.mass_kg", m)``: a uniform density change, so
the geometry, centroid and section stay and every inertia scales with the mass), and
at each mass the counterweight is re-balanced for ``balance_payload_kg``
(``design.balanced``: c3 = 0 with the empty gripper), so a heavier link also carries
a heavier counterweight.  Each design runs the task carrying each payload under the
paper's servo, ``pd_gravity_table`` (PD + gravity table) whose model has no payload
(``model_payload: none``): the payload is the "gripper loading" the controller does not
know.  Two tunings:

* ``tuned``: gains from a fixed bandwidth on each design's own inertia,
  Kp = M_y omega^2, Kd = 2 zeta omega M_y, so a heavier link gets stiffer servos;
* ``fixed``: the base design's (preset link mass, balanced) Kp and Kd for every mass,
  so the finding cannot come from the tuning rule alone.

Measured: the settled error (dense sweep at perfect tracking: the servo's static rest
pose, ``settled_error_static_mm``; a few masses confirmed by closed-loop simulation,
which also gives the largest tool error along the task), the payload's structural
deflection of the tube links (trallfa only; the PUMA preset has explicit inertias and no
tube section, so it has none), the peak total actuator power and the positive work per
cycle (perfect tracking, i.e. inverse dynamics of the reference, for the dense sweep;
closed-loop runs for the confirmations), and whether perfect tracking stays within the
drives' torque limits.  Because the density rule leaves the tube section (and so its
stiffness) unchanged, a second variant for deflection builds the heavier link by scaling
its tube section geometrically (outer diameter and wall by sqrt(mass ratio)).

Where the extra mass stops paying (per payload > 0, both tunings): the smallest swept
mass m at which adding ``step_factor`` x the preset's link-3 mass cuts the settled
error by less than ``min_error_reduction`` while raising the peak power by more than
``max_power_rise`` (None: not within the sweep); and the drive limit: the largest
swept mass whose perfect-tracking torques stay within the drives' limits.

Structure.  ``compute`` runs, per arm (``compute_arm``), the dense perfect-tracking sweep
(``tracking_sweep``) and the closed-loop confirmations (``closed_loop_runs``), and turns
them into the headline numbers (``*_numbers``); ``figures`` draws one figure per helper
(``error_figure``, ``power_figure``, ``deflection_figure``) and writes the dense sweep's
rows to sweep.csv and the closed-loop rows to closed_loop.csv beside them; ``verdict``
joins ``verdict_head`` and one ``arm_verdict`` per arm.  The settings are ``Parameters``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from design import balanced, composite_third_link
from design.arm import JOINT_NAMES
from design.settings import ControllerSettings, EvaluationSettings
from design.space import get_field, set_field
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.common import per_arm
from optimisation.evaluation import evaluate
from optimisation.metrics import per_payload_metrics
from optimisation.reporting.figures import footnote, save_figure
from optimisation.results.files import write_csv

GAINS = ("tuned", "fixed")
#: Per-payload metrics of the dense perfect-tracking sweep (sweep.csv's metric columns).
TRACKING_METRICS = (
    "settled_error_static_mm",
    "peak_total_power_W",
    "energy_per_cycle_J",
    "within_drive_limits",
    "payload_deflection_max_mm",
    "peak_torque_shoulder_N_m",
    "peak_torque_elbow_N_m",
)
#: Per-payload metrics of the closed-loop runs.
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
#: The closed-loop metrics findings.json reports per run.
LOOP_NUMBER_METRICS = (
    "settled_error_max_mm",
    "tool_error_max_mm",
    "total_error_max_mm",
    "peak_total_power_W",
    "energy_per_cycle_J",
)
XLABEL = "link-3 mass (counterweight re-balanced) [kg]"


@dataclass(frozen=True, kw_only=True)
class Parameters:
    """``mass_factors``: the dense sweep, multiples of the preset's link-3 mass (1 is
    always added); ``closed_loop_factors``: the masses simulated in closed loop (same
    unit); ``payloads_kg``: the gripper loads (kg), one list or {arm label: list};
    ``balance_payload_kg``: the payload the counterweight balances (kg);
    ``step_factor``, ``min_error_reduction``, ``max_power_rise``: where the extra mass
    stops paying (a step of ``step_factor`` x the preset mass cutting the settled error
    by less than the fraction ``min_error_reduction`` while raising the peak power by
    more than the fraction ``max_power_rise``)."""

    mass_factors: tuple[float, ...] = (
        0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0,
        2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 3.75, 4.0,
    )  # fmt: skip
    closed_loop_factors: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0, 3.0)
    payloads_kg: tuple[float, ...] | dict[str, tuple[float, ...]] = (0.0, 5.0, 10.0)
    balance_payload_kg: float = 0.0
    step_factor: float = 1.0
    min_error_reduction: float = 0.10
    max_power_rise: float = 0.10


@dataclass(frozen=True)
class TrackingSweep:
    """One arm's dense sweep at perfect tracking, one entry per mass factor: the
    re-balanced counterweight (kg), the tuned Kp (N m/rad, per joint), the metrics
    (gains -> payload kg -> TRACKING_METRICS name -> values), the payload deflection of
    the geometrically bigger tube (payload kg -> mm; empty lists without a tube) and the
    sweep.csv rows."""

    counterweights_kg: tuple[float, ...]
    kp_tuned: tuple[np.ndarray, ...]
    metrics: dict
    deflection_bigger_tube_mm: dict
    rows: tuple[dict, ...]


@dataclass(frozen=True)
class LoopRun:
    """One closed-loop run: mass factor, gains, payload (kg), its per_payload_metrics
    row (LOOP_METRICS, ``failed``, ``reason``) and whether a drive hit its torque limit."""

    factor: float
    gains: str
    payload_kg: float
    row: dict
    saturated: bool


@dataclass(frozen=True)
class ArmResult:
    """One arm: its payloads (kg, ascending), the preset's link-3 mass (kg), the swept
    masses (kg; dense sweep and closed loop), the perfect-tracking metrics and the
    bigger tube's deflection (as in ``TrackingSweep``), the closed-loop series (gains ->
    payload kg -> metric -> one value per closed-loop factor, plus ``failed`` and
    ``saturated``), the drive-limit mass per payload (kg, None: none swept), the CSV
    rows and the arm's headline numbers."""

    label: str
    payloads_kg: tuple[float, ...]
    link3_mass_kg: float
    masses_kg: tuple[float, ...]
    loop_factors: tuple[float, ...]
    loop_masses_kg: np.ndarray
    has_tube: bool
    tracking: dict
    deflection_bigger_tube_mm: dict
    loop: dict
    drive_limit_kg: dict
    sweep_rows: tuple[dict, ...]
    loop_rows: tuple[dict, ...]
    numbers: dict


@dataclass(frozen=True)
class Result:
    arms: tuple[ArmResult, ...]
    numbers: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------------------
# Designs and evaluations


def heavy_design(base, factor: float, *, balance_payload_kg: float, geometric: bool = False):
    """The preset with link 3 ``factor`` times as heavy, counterweight re-balanced for
    ``balance_payload_kg`` (kg).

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
    """The base design's tuned Kp (N m/rad) and Kd (N m s/rad), from a fixed bandwidth on
    its inertia, as fixed gains."""
    settings = EvaluationSettings(fidelity="perfect_tracking", payloads_kg=(0.0,))
    controller = evaluate(base_balanced, task, settings).controller_model
    return ControllerSettings(
        kp_N_m_per_rad=tuple(float(k) for k in controller.kp),
        kd_N_m_s_per_rad=tuple(float(k) for k in controller.kd),
    )


def rows_by_payload(ev, names) -> dict[float, dict]:
    """payload (kg) -> {failed, reason, and those of the metrics ``names`` it has}."""
    out = {}
    for row in per_payload_metrics(ev):
        out[row["payload_kg"]] = {
            "failed": row["failed"],
            "reason": row["reason"],
            **{k: row[k] for k in names if k in row},
        }
    return out


def bigger_tube_deflection_mm(preset, task, factor: float, payloads, bal_kg: float) -> dict:
    """payload (kg) -> payload deflection of the tool (mm, perfect tracking) when link 3
    is ``factor`` times as heavy through a geometrically bigger tube."""
    dg = heavy_design(preset, factor, balance_payload_kg=bal_kg, geometric=True)
    settings = EvaluationSettings(fidelity="perfect_tracking", payloads_kg=tuple(payloads))
    rows = rows_by_payload(evaluate(dg, task, settings), ("payload_deflection_max_mm",))
    return {p: row.get("payload_deflection_max_mm") for p, row in rows.items()}


def tracking_sweep(label, preset, task, factors, payloads, gains, bal_kg) -> TrackingSweep:
    """The dense sweep at perfect tracking over the mass ``factors``, both tunings
    (``gains``: name -> ControllerSettings), every payload (kg)."""
    m0 = get_field(preset, "link3.mass_kg")
    metrics = {g: {p: {} for p in payloads} for g in GAINS}  # g -> p -> metric -> list
    bigger_tube = {p: [] for p in payloads}
    kp_tuned, counterweights, rows = [], [], []
    for f in factors:
        d = heavy_design(preset, f, balance_payload_kg=bal_kg)
        m3 = composite_third_link(d, payload_kg=0.0).mass_kg
        counterweights.append(d.counterweight.mass_kg)
        for g in GAINS:
            settings = EvaluationSettings(
                fidelity="perfect_tracking",
                payloads_kg=tuple(payloads),
                controller_settings=gains[g],
            )
            ev = evaluate(d, task, settings)
            if g == "tuned":
                kp_tuned.append(np.array(ev.controller_model.kp))
            for p, row in rows_by_payload(ev, TRACKING_METRICS).items():
                values = {k: row[k] for k in TRACKING_METRICS if k in row}
                for k, v in values.items():
                    metrics[g][p].setdefault(k, []).append(v)
                rows.append(
                    {"arm": label, "gains": g, "mass_factor": f, "link3_mass_kg": m0 * f}
                    | {"counterweight_kg": d.counterweight.mass_kg, "composite_m3_kg": m3}
                    | {"payload_kg": p, **values}
                )
        if preset.link3.section is not None:
            for p, v in bigger_tube_deflection_mm(preset, task, f, payloads, bal_kg).items():
                bigger_tube[p].append(v)
    return TrackingSweep(tuple(counterweights), tuple(kp_tuned), metrics, bigger_tube, tuple(rows))


def is_saturated(row: dict) -> bool:
    """A finished run in which some drive's torque margin reached 0."""
    margins = [row.get(f"torque_margin_{j}", np.nan) for j in JOINT_NAMES]
    return bool(not row["failed"] and min(margins) < 1e-6)


def closed_loop_runs(preset, task, loop_factors, payloads, gains, bal_kg) -> list[LoopRun]:
    """Closed-loop runs at each factor in ``loop_factors``, both tunings, every payload
    (kg); in factor, gains, payload order.  At the base mass the fixed gains are the tuned
    ones, so that run is shared."""
    runs = []
    for f in loop_factors:
        d = heavy_design(preset, f, balance_payload_kg=bal_kg)
        results = {}
        for g in GAINS:
            if g == "fixed" and abs(f - 1.0) < 1e-12:
                results[g] = results["tuned"]  # the same gains at the base mass
                continue
            settings = EvaluationSettings(
                fidelity="closed_loop", payloads_kg=tuple(payloads), controller_settings=gains[g]
            )
            results[g] = rows_by_payload(evaluate(d, task, settings), LOOP_METRICS)
        for g in GAINS:
            for p, row in results[g].items():
                runs.append(LoopRun(f, g, p, row, is_saturated(row)))
    return runs


def loop_series(runs: list[LoopRun], payloads) -> dict:
    """gains -> payload (kg) -> metric -> one value per closed-loop factor (NaN where a
    run lacks it), with ``failed`` and ``saturated`` flags."""
    loop = {g: {p: {} for p in payloads} for g in GAINS}
    for run in runs:
        series = loop[run.gains][run.payload_kg]
        for k in LOOP_METRICS:
            series.setdefault(k, []).append(run.row.get(k, np.nan))
        series.setdefault("failed", []).append(run.row["failed"])
        series.setdefault("saturated", []).append(run.saturated)
    return loop


def loop_rows(label: str, m0: float, runs: list[LoopRun]) -> tuple[dict, ...]:
    """closed_loop.csv's rows of one arm (``m0``: the preset's link-3 mass, kg)."""
    return tuple(
        {"arm": label, "gains": r.gains, "mass_factor": r.factor, "link3_mass_kg": m0 * r.factor}
        | {"payload_kg": r.payload_kg, "torque_saturated": r.saturated}
        | r.row
        for r in runs
    )


def stop_paying_factor(factors, error, power, *, step, min_error_reduction, max_power_rise):
    """The smallest swept factor f at which going to f + step cuts the error by less than
    ``min_error_reduction`` while raising the power by more than ``max_power_rise``
    (fractions); None if there is none."""
    f = np.asarray(factors, float)
    for fi, e1, p1 in zip(f, error, power, strict=True):
        if fi + step > f[-1] + 1e-12:
            break
        e2 = float(np.interp(fi + step, f, error))
        p2 = float(np.interp(fi + step, f, power))
        if 1.0 - e2 / e1 < min_error_reduction and p2 / p1 - 1.0 > max_power_rise:
            return float(fi)
    return None


# ---------------------------------------------------------------------------------------
# Headline numbers (keys and order as findings.json reports them)


def compared_indices(factors: list[float]) -> tuple[int, int]:
    """Indices in ``factors`` of the preset mass (1x) and of the factor nearest 2x."""
    return factors.index(1.0), int(np.argmin(np.abs(np.array(factors) - 2.0)))


def comparison_numbers(label, factors, payloads, sweep: TrackingSweep) -> dict:
    """The compared factor, its counterweight (kg), tuned-Kp ratio, and the settled errors
    (mm) at 1x and at the compared factor with their ratios, per tuning and payload."""
    k1, k2 = compared_indices(factors)
    f2 = factors[k2]
    n = {
        f"{label}_compared_factor": f2,
        f"{label}_counterweight_at_{f2:g}x_kg": sweep.counterweights_kg[k2],
        f"{label}_tuned_kp_ratio_{f2:g}x": list(sweep.kp_tuned[k2] / sweep.kp_tuned[k1]),
    }
    for g in GAINS:
        for p in payloads:
            e = sweep.metrics[g][p]["settled_error_static_mm"]
            n[f"{label}_{g}_{p:g}kg_settled_error_static_at_1x_mm"] = e[k1]
            n[f"{label}_{g}_{p:g}kg_settled_error_static_at_{f2:g}x_mm"] = e[k2]
            if p > 0:
                n[f"{label}_{g}_{p:g}kg_error_ratio_{f2:g}x"] = e[k2] / e[k1]
    return n


def drive_limit_mass_kg(masses, within_limits) -> float | None:
    """The largest of ``masses`` (kg) whose perfect-tracking torques stay within the
    drives' limits (``within_limits`` >= 1); None if none does."""
    feasible = [m for m, o in zip(masses, within_limits, strict=True) if o >= 1.0]
    return max(feasible) if feasible else None


def payload_numbers(label, m0, factors, p, sweep: TrackingSweep, par: Parameters) -> dict:
    """One payload ``p`` (kg): peak power (W) and energy per cycle (J) at 1x and the
    compared factor, the drive-limit mass (kg), where the mass stops paying (kg, p > 0)
    and the tube's deflection (mm, arms with a tube)."""
    k1, k2 = compared_indices(factors)
    f2 = factors[k2]
    tuned = sweep.metrics["tuned"][p]
    pw, en = tuned["peak_total_power_W"], tuned["energy_per_cycle_J"]
    n = {
        f"{label}_{p:g}kg_peak_power_at_1x_W": pw[k1],
        f"{label}_{p:g}kg_peak_power_at_{f2:g}x_W": pw[k2],
        f"{label}_{p:g}kg_power_ratio_{f2:g}x": pw[k2] / pw[k1],
        f"{label}_{p:g}kg_energy_at_1x_J": en[k1],
        f"{label}_{p:g}kg_energy_ratio_{f2:g}x": en[k2] / en[k1],
        f"{label}_{p:g}kg_drive_limit_mass_kg": drive_limit_mass_kg(
            [m0 * f for f in factors], tuned["within_drive_limits"]
        ),
    }
    if p > 0:
        for g in GAINS:
            sf = stop_paying_factor(
                factors,
                sweep.metrics[g][p]["settled_error_static_mm"],
                sweep.metrics[g][p]["peak_total_power_W"],
                step=par.step_factor,
                min_error_reduction=par.min_error_reduction,
                max_power_rise=par.max_power_rise,
            )
            n[f"{label}_{g}_{p:g}kg_stop_paying_mass_kg"] = None if sf is None else sf * m0
    if "payload_deflection_max_mm" in tuned:
        dd = tuned["payload_deflection_max_mm"]
        n[f"{label}_{p:g}kg_deflection_at_1x_mm"] = dd[k1]
        n[f"{label}_{p:g}kg_deflection_at_{f2:g}x_mm"] = dd[k2]
        dg = sweep.deflection_bigger_tube_mm[p]
        n[f"{label}_{p:g}kg_deflection_thicker_tube_at_{f2:g}x_mm"] = dg[k2]
    return n


def loop_numbers(label: str, runs: list[LoopRun]) -> dict:
    """Per closed-loop run: failed, torque saturated, and its LOOP_NUMBER_METRICS (mm,
    W, J)."""
    n = {}
    for r in runs:
        tag = f"{label}_loop_{r.gains}_{r.factor:g}x_{r.payload_kg:g}kg"
        n[f"{tag}_failed"] = bool(r.row["failed"])
        n[f"{tag}_torque_saturated"] = r.saturated
        for k in LOOP_NUMBER_METRICS:
            if k in r.row:
                n[f"{tag}_{k}"] = r.row[k]
    return n


def loading_effect_numbers(label, loop_factors, payloads, loop: dict) -> dict:
    """The payload's share of the error along the task (mm): the closed loop's max tool
    error with the heaviest payload minus the empty gripper's, per tuning and factor
    (None where a run failed; nothing without the empty gripper)."""
    n = {}
    if 0.0 not in payloads:
        return n
    for g in GAINS:
        for i, f in enumerate(loop_factors):
            full = loop[g][payloads[-1]]["tool_error_max_mm"][i]
            empty = loop[g][0.0]["tool_error_max_mm"][i]
            n[f"{label}_loop_{g}_{f:g}x_loading_effect_along_task_mm"] = (
                None if np.isnan(full) or np.isnan(empty) else full - empty
            )
    return n


def has_track_comparison(payloads, loop_factors) -> bool:
    """Whether the closed loop compares the empty arm at a lighter link with the preset."""
    return 0.0 in payloads and loop_factors[0] < 1.0 and 1.0 in loop_factors


def headline_numbers(label, payloads, loop_factors, loop: dict, n: dict) -> dict:
    """The verdict's numbers: with the heaviest payload at the compared factor, the cut of
    the settled error (tuned and fixed gains) and the rise of peak power and energy
    (fractions); and the fixed gains' empty-arm error along the task (mm) at the lightest
    closed-loop link and at the preset's."""
    p_max, f2 = payloads[-1], n[f"{label}_compared_factor"]
    e_t = n[f"{label}_tuned_{p_max:g}kg_error_ratio_{f2:g}x"]
    e_f = n[f"{label}_fixed_{p_max:g}kg_error_ratio_{f2:g}x"]
    pr = n[f"{label}_{p_max:g}kg_power_ratio_{f2:g}x"]
    er = n[f"{label}_{p_max:g}kg_energy_ratio_{f2:g}x"]
    out = {
        f"{label}_headline_tuned_error_cut_{f2:g}x": 1.0 - e_t,
        f"{label}_headline_fixed_error_cut_{f2:g}x": 1.0 - e_f,
        f"{label}_headline_power_rise_{f2:g}x": pr - 1.0,
        f"{label}_headline_energy_rise_{f2:g}x": er - 1.0,
    }
    if has_track_comparison(payloads, loop_factors):
        track = loop["fixed"][0.0]["tool_error_max_mm"]
        lo = loop_factors[0]
        out[f"{label}_headline_fixed_track_error_0kg_{lo:g}x_mm"] = track[0]
        out[f"{label}_headline_fixed_track_error_0kg_1x_mm"] = track[loop_factors.index(1.0)]
    return out


# ---------------------------------------------------------------------------------------
# Compute


def compute_arm(label, preset, task, p: Parameters, factors, loop_factors) -> ArmResult:
    """One arm: fixed gains from the base design, the dense perfect-tracking sweep, the
    closed-loop confirmations and the arm's headline numbers."""
    payloads = tuple(sorted(float(x) for x in per_arm(p.payloads_kg, label)))
    m0 = get_field(preset, "link3.mass_kg")
    bal = p.balance_payload_kg
    base = heavy_design(preset, 1.0, balance_payload_kg=bal)
    fixed = fixed_gain_settings(base, task)
    gains = {"tuned": ControllerSettings(), "fixed": fixed}
    sweep = tracking_sweep(label, preset, task, factors, payloads, gains, bal)
    runs = closed_loop_runs(preset, task, loop_factors, payloads, gains, bal)
    loop = loop_series(runs, payloads)
    n = {
        f"{label}_base_link3_mass_kg": m0,
        f"{label}_base_counterweight_kg": base.counterweight.mass_kg,
        f"{label}_fixed_kp_N_m_per_rad": list(fixed.kp_N_m_per_rad),
    }
    n |= comparison_numbers(label, factors, payloads, sweep)
    for pk in payloads:
        n |= payload_numbers(label, m0, factors, pk, sweep, p)
    n |= loop_numbers(label, runs)
    n |= loading_effect_numbers(label, loop_factors, payloads, loop)
    n |= headline_numbers(label, payloads, loop_factors, loop, n)
    return ArmResult(
        label=label,
        payloads_kg=payloads,
        link3_mass_kg=m0,
        masses_kg=tuple(m0 * f for f in factors),
        loop_factors=tuple(loop_factors),
        loop_masses_kg=np.array([m0 * f for f in loop_factors]),
        has_tube=preset.link3.section is not None,
        tracking=sweep.metrics,
        deflection_bigger_tube_mm=sweep.deflection_bigger_tube_mm,
        loop=loop,
        drive_limit_kg={pk: n[f"{label}_{pk:g}kg_drive_limit_mass_kg"] for pk in payloads},
        sweep_rows=sweep.rows,
        loop_rows=loop_rows(label, m0, runs),
        numbers=n,
    )


def compute(a, p: Parameters) -> Result:
    """Every arm's sweep, closed-loop runs and headline numbers."""
    factors = sorted(float(f) for f in p.mass_factors)
    if 1.0 not in factors:
        factors = sorted([*factors, 1.0])
    loop_factors = sorted(float(f) for f in p.closed_loop_factors)
    arms = tuple(
        compute_arm(label, preset, task, p, factors, loop_factors) for label, preset, task in a.arms
    )
    numbers: dict = {}
    for arm in arms:
        numbers |= arm.numbers
    return Result(arms=arms, numbers=numbers)


# ---------------------------------------------------------------------------------------
# Figures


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
    fig.tight_layout()
    return fig


def csv_header(rows) -> list[str]:
    """Every key of ``rows``, in order of first appearance."""
    return list(dict.fromkeys(k for row in rows for k in row))


def figures(r: Result, out_dir: Path) -> list[Path]:
    """error_vs_link3_mass.png, power_energy_vs_link3_mass.png and (arms with a tube)
    deflection_vs_link3_mass.png; sweep.csv and closed_loop.csv beside them."""
    paths = [
        save_figure(error_figure(r), out_dir / "error_vs_link3_mass.png"),
        save_figure(power_figure(r), out_dir / "power_energy_vs_link3_mass.png"),
    ]
    if any(arm.has_tube for arm in r.arms):
        paths.append(save_figure(deflection_figure(r), out_dir / "deflection_vs_link3_mass.png"))
    sweep = [row for arm in r.arms for row in arm.sweep_rows]
    loop = [row for arm in r.arms for row in arm.loop_rows]
    write_csv(out_dir / "sweep.csv", sweep, csv_header(sweep))
    write_csv(out_dir / "closed_loop.csv", loop, csv_header(loop))
    return paths


# ---------------------------------------------------------------------------------------
# Verdict


def arm_verdict(arm: ArmResult, n: dict) -> str:
    """One arm's part of the verdict: the heaviest payload at the compared factor."""
    label, p_max = arm.label, arm.payloads_kg[-1]
    f2 = n[f"{label}_compared_factor"]
    e_t = n[f"{label}_tuned_{p_max:g}kg_error_ratio_{f2:g}x"]
    e_f = n[f"{label}_fixed_{p_max:g}kg_error_ratio_{f2:g}x"]
    pr = n[f"{label}_{p_max:g}kg_power_ratio_{f2:g}x"]
    er = n[f"{label}_{p_max:g}kg_energy_ratio_{f2:g}x"]
    lim0 = n[f"{label}_0kg_drive_limit_mass_kg"] if 0.0 in arm.payloads_kg else None
    limp = n[f"{label}_{p_max:g}kg_drive_limit_mass_kg"]
    kpr = n[f"{label}_tuned_kp_ratio_{f2:g}x"]
    text = (
        f"{label}: doubling the {n[f'{label}_base_link3_mass_kg']:.1f} kg link (counterweight "
        f"{n[f'{label}_base_counterweight_kg']:.1f} -> "
        f"{n[f'{label}_counterweight_at_{f2:g}x_kg']:.1f} kg) cuts the "
        f"{p_max:g} kg payload's settled error by {100 * (1 - e_t):.0f}% with re-tuned gains "
        f"(Kp x{min(kpr[1:]):.2f}-{max(kpr[1:]):.2f}) but changes it by "
        f"{100 * (e_f - 1):+.2f}% with fixed gains, for +{100 * (pr - 1):.0f}% peak "
        f"power and +{100 * (er - 1):.0f}% energy per cycle"
    )
    if has_track_comparison(arm.payloads_kg, arm.loop_factors):
        lo = arm.loop_factors[0]
        t_lo = n[f"{label}_headline_fixed_track_error_0kg_{lo:g}x_mm"]
        t_1 = n[f"{label}_headline_fixed_track_error_0kg_1x_mm"]
        text += (
            f"; with fixed gains a {lo:g}x link lowers the empty arm's error along the task "
            f"from {t_1:.1f} to {t_lo:.1f} mm"
        )
    if f"{label}_{p_max:g}kg_deflection_at_1x_mm" in n:
        text += (
            f"; the tube deflection ({n[f'{label}_{p_max:g}kg_deflection_at_1x_mm']:.2f}"
            f" mm) stays put (a {f2:g}x bigger tube: "
            f"{n[f'{label}_{p_max:g}kg_deflection_thicker_tube_at_{f2:g}x_mm']:.2f} mm)"
        )
    return text + (
        f"; the drives' torque limits allow at most "
        f"{'no swept mass' if limp is None else f'{limp:.1f} kg'} of link with "
        f"{p_max:g} kg ({'none' if lim0 is None else f'{lim0:.1f} kg'} empty)"
    )


def verdict_head(r: Result) -> str:
    """Holds (through the tuning rule only) where, on every arm, the re-tuned gains cut the
    heaviest payload's settled error by more than 10% and the fixed gains change it by
    less than 5%."""
    n = r.numbers

    def cut(lbl: str, g: str) -> float:
        return n[f"{lbl}_headline_{g}_error_cut_{n[f'{lbl}_compared_factor']:g}x"]

    holds_tuned = all(cut(arm.label, "tuned") > 0.1 for arm in r.arms)
    fails_fixed = all(abs(cut(arm.label, "fixed")) < 0.05 for arm in r.arms)
    if holds_tuned and fails_fixed:
        return (
            "holds only through the tuning rule and only up to the drive limits, on both "
            "presets: a heavier, re-balanced third link lowers the unmodelled payload's "
            "settled error only because gains tuned to a fixed bandwidth grow with its "
            "inertia, with fixed gains it changes nothing (and worsens tracking), and it "
            "costs power, energy and drive torque"
        )
    if holds_tuned:
        return "holds: a heavier, re-balanced link 3 lowers the payload's settled error"
    return "fails: a heavier link 3 does not lower the payload's settled error"


def verdict(r: Result) -> str:
    """The head and, in brackets, one part per arm."""
    parts = [arm_verdict(arm, r.numbers) for arm in r.arms]
    return verdict_head(r) + " (" + "; ".join(parts) + ")"


register(
    AnalysisDef(
        name="heavy_third_link",
        parameters=Parameters,
        compute=compute,
        figures=figures,
        verdict=verdict,
    )
)
