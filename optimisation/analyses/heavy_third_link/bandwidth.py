"""Claim 2 under ``max_bandwidth`` tuning: per link-3 mass, the stiffest servo the drives
allow, and the unmodelled payload's closed-loop error at that servo.

With fixed gains the payload's static torque (and so its settled error) does not depend
on a balanced link's mass; with a fixed bandwidth the error scales as 1/Kp = 1/(M w^2),
so a heavier link "wins" by being given stiffer gains, whether or not its drives can
deliver them.  Here each design gets its own largest feasible w (optimisation/tuning.py:
the closed loop within every drive's limits, without saturating, for every payload of
the range it is tuned for), each drive up to its ceiling min(2 pi rate / sampling_ratio,
omega_R,i / r), omega_R,i the design's own first resonance of that drive with the range's
heaviest payload (models/resonance.py; or one resonance for every design, the labelled
override).  So a heavier link lowers its own ceiling (more inertia on the same drive
stiffness), and at the ceiling Kp = M_y w^2 is bounded by the drive's stiffness, not
given free by the mass.  A heavier link may still allow a stiffer servo (more inertia to
divide the payload by) or forbid one (its own torques use up the drives): the sweep
measures which.

Each payload range 0..P (the study's payloads up to P) is tuned separately, since a servo
is tuned for the loads it must carry; the errors reported are those with payload P.
Closed loops on the batch engine, ``pd_gravity_table`` with ``model_payload: none``.
"""

from __future__ import annotations

import numpy as np

from design.settings import ControllerSettings, EvaluationSettings
from design.space import get_field
from optimisation.analyses.common import no_servo as _no_servo
from optimisation.analyses.heavy_third_link.designs import heavy_design
from optimisation.analyses.heavy_third_link.result import BandwidthSweep
from optimisation.evaluation import evaluate_designs
from optimisation.metrics import per_payload_metrics

#: The closed-loop metrics kept per (design, payload) run at the chosen servo.
BANDWIDTH_METRICS = (
    "settled_error_max_mm",
    "settled",
    "tool_error_max_mm",
    "within_drive_limits",
    "peak_total_power_W",
)


def bandwidth_settings(
    resonance_rad_per_s: float | None = None,
    *,
    resonance_ratio: float,
    bandwidth_tolerance: float | None,
) -> ControllerSettings:
    """The ``max_bandwidth`` servo settings: each drive's ceiling a ``resonance_ratio``-th
    of its own first resonance, or of ``resonance_rad_per_s`` for every design when given
    (the override); the rest the project's defaults (500 Hz, sampling ratio 20, w_min
    2 rad/s, 6 bisection steps)."""
    return ControllerSettings(
        tuning="max_bandwidth",
        structural_resonance_rad_per_s=resonance_rad_per_s,
        resonance_ratio=resonance_ratio,
        bandwidth_tolerance=bandwidth_tolerance,
    )


def payload_ranges(payloads) -> dict[float, tuple[float, ...]]:
    """top P (kg) -> the payloads (kg) up to P, for every P > 0 of ``payloads``."""
    ps = sorted(float(p) for p in payloads)
    return {p: tuple(q for q in ps if q <= p) for p in ps if p > 0}


def design_gains(ev) -> tuple[list | None, list | None, list | None]:
    """(each drive's w rad/s, Kp, Kd) of a tuned evaluation; Nones when no servo was
    feasible."""
    if _no_servo(ev):
        return None, None, None
    model = ev.controller_model
    w = list(ev.settings.controller_settings.drive_bandwidths_rad_per_s())
    return w, [float(k) for k in model.kp], [float(k) for k in model.kd]


def design_ceiling(ev) -> dict:
    """What the tuning search found a design's ceiling to be: each drive's ceiling and
    first resonance (rad/s) and what set w (optimisation/tuning.Bandwidth); Nones when the
    design was not planned (no search)."""
    bw = ev.bandwidth
    if bw is None:
        return {"ceiling": None, "resonance": None, "limit": None}
    omega = None if bw.resonance is None else list(bw.resonance.omega_rad_per_s)
    return {"ceiling": list(bw.ceiling_rad_per_s), "resonance": omega, "limit": bw.limit or None}


def range_series(label, m0, factors, top, evs) -> tuple[dict, list[dict]]:
    """One payload range's series (as ``BandwidthSweep.series[top]``) and CSV rows
    (``evs``: the tuned evaluations; one without runs has no servo, and its reason is the
    tuning search's)."""
    keys = ("w", "w_drives", "ceiling", "resonance", "limit", "kp", "kd", "reason")
    series: dict = {k: [] for k in (*keys, *BANDWIDTH_METRICS)}
    rows = []
    for f, ev in zip(factors, evs, strict=True):
        wd, kp, kd = design_gains(ev)
        w = None if wd is None else max(wd)  # the fastest drive's
        values = {"w": w, "w_drives": wd, "kp": kp, "kd": kd, "reason": ev.reason}
        values |= design_ceiling(ev)
        for k in keys:
            series[k].append(values[k])
        by_p = {row["payload_kg"]: row for row in per_payload_metrics(ev)} if ev.runs else {}
        at_top = by_p.get(top, {})
        for k in BANDWIDTH_METRICS:
            series[k].append(float(at_top.get(k, np.nan)))
        base = {"arm": label, "payload_range_top_kg": top, "mass_factor": f}
        base |= {"link3_mass_kg": m0 * f, "bandwidth_rad_per_s": w}
        base |= {"feasible": w is not None, "bandwidth_limit": values["limit"]}
        base |= {"reason": ev.reason}
        for j, name in enumerate(("waist", "shoulder", "elbow")):
            for key, column in (
                ("w_drives", f"bandwidth_{name}_rad_per_s"),
                ("ceiling", f"ceiling_{name}_rad_per_s"),
                ("resonance", f"resonance_{name}_rad_per_s"),
                ("kp", f"kp_{name}_N_m_per_rad"),
            ):
                base[column] = None if values[key] is None else values[key][j]
        for p, row in by_p.items() if by_p else [(None, {})]:
            rows.append(base | {"payload_kg": p} | {k: row.get(k) for k in BANDWIDTH_METRICS})
    return series, rows


def tuned_range(designs, task, payloads, controller) -> list:
    """One payload range's max_bandwidth evaluations, one ``evaluate_designs`` call on the
    batch engine: optimisation/tuning.py's search (its interior scan finds a feasible band
    between infeasible ends) gives each design its w, or no servo and the reason."""
    settings = EvaluationSettings(
        fidelity="closed_loop",
        engine="batch",
        payloads_kg=tuple(payloads),
        controller_settings=controller,
    )
    return evaluate_designs(designs, task, settings)


def bandwidth_sweep(label, preset, task, factors, payloads, controller, bal_kg):
    """Every mass factor's max_bandwidth servo per payload range (``payload_ranges``,
    ``tuned_range``; ``controller``: ``bandwidth_settings``) and its closed-loop metrics,
    as a ``BandwidthSweep``."""
    m0 = get_field(preset, "link3.mass_kg")
    designs = [heavy_design(preset, f, balance_payload_kg=bal_kg) for f in factors]
    series, rows = {}, []
    for top, ps in payload_ranges(payloads).items():
        evs = tuned_range(designs, task, ps, controller)
        series[top], r = range_series(label, m0, factors, top, evs)
        rows += r
    override = controller.structural_resonance_rad_per_s
    return BandwidthSweep(tuple(factors), override, series, tuple(rows))


def monotone(values, *, rising: bool) -> bool | None:
    """Whether the finite ``values`` never fall (``rising``) or never rise; None with
    fewer than two."""
    v = np.array([x for x in values if x is not None and np.isfinite(x)], float)
    if v.size < 2:
        return None
    d = np.diff(v)
    return bool(np.all(d >= -1e-9) if rising else np.all(d <= 1e-9))


def bandwidth_numbers(label: str, sweep: BandwidthSweep, headline_kg: float) -> dict:
    """Per payload range and factor the chosen w, gains, feasibility and the errors at P
    (mm; None where infeasible); per range the heaviest feasible factor and whether w
    falls with mass; the headline range's feasible settled errors and their direction."""
    n: dict = {f"{label}_bw_structural_resonance_override_rad_per_s": sweep.override_rad_per_s}
    for top, s in sweep.series.items():
        for i, f in enumerate(sweep.factors):
            tag = f"{label}_bw_0-{top:g}kg_{f:g}x"
            n[f"{tag}_feasible"] = s["w"][i] is not None
            n[f"{tag}_bandwidth_rad_per_s"] = s["w"][i]
            n[f"{tag}_drive_bandwidths_rad_per_s"] = s["w_drives"][i]
            n[f"{tag}_ceilings_rad_per_s"] = s["ceiling"][i]
            n[f"{tag}_resonances_rad_per_s"] = s["resonance"][i]
            n[f"{tag}_bandwidth_limit"] = s["limit"][i]
            n[f"{tag}_kp_N_m_per_rad"] = s["kp"][i]
            for k in BANDWIDTH_METRICS:
                n[f"{tag}_{k}"] = sweep.value(top, k, i)
        n[f"{label}_bw_0-{top:g}kg_heaviest_feasible_factor"] = sweep.heaviest_feasible_factor(top)
        n[f"{label}_bw_0-{top:g}kg_w_falls_with_mass"] = monotone(s["w"], rising=False)
        best = sweep.best(top)
        n[f"{label}_bw_0-{top:g}kg_best_factor"] = None if best is None else best[0]
        n[f"{label}_bw_0-{top:g}kg_best_settled_error_mm"] = None if best is None else best[1]
    s = sweep.series[headline_kg]
    ok = [w is not None for w in s["w"]]
    err = [e for e, o in zip(s["settled_error_max_mm"], ok) if o]
    n[f"{label}_bw_headline_payload_kg"] = headline_kg
    n[f"{label}_bw_headline_feasible_factors"] = [f for f, o in zip(sweep.factors, ok) if o]
    n[f"{label}_bw_headline_settled_error_mm"] = err
    n[f"{label}_bw_headline_error_rises_with_mass"] = monotone(err, rising=True)
    return n
