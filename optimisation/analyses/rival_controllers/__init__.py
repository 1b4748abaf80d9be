"""Claim 6 (paper, section 2): rival control strategies for the arm.

The paper reviews the alternatives to its independent-joint servo with a gravity
database: a sliding-mode (variable-structure) controller, "intrinsically insensitive to
the unit's parameter variations and interaction effects with other links", and
model-reference adaptive control, which adjusts the feedback gains so that the arm follows
a reference model despite "the inertial properties of the objects being manipulated".
Here the four laws of models/controllers.CONTROLLERS -- pd_gravity_table (the paper's
scheme), computed_torque, sliding_mode and mrac -- run the machining cycle in closed loop
on the batch engine (models/batch/; ``drake_check`` re-runs a subset on the Drake
diagram), each with a model that knows no payload (model_payload "none").

The rules (the review's): every law is tuned by ``max_bandwidth`` within the same drives
(the largest w, each drive up to its ceiling min(2 pi rate / 20, omega_R,i /
``resonance_ratio``), omega_R,i the preset's own first resonance of drive i, or one
``structural_resonance_rad_per_s`` for every drive, the labelled override; at which every
drive stays within its limits for every payload and plant error; searched per controller);
robustness is to errors of the simulated arm with the controller's model nominal
(``evaluation.plant_errors``: link-3 mass and inertia, friction, gripper mass), the old
belief error of the model's link-3 inertia beside it, labelled; sliding mode's switching
gain comes from the disturbance bound (the default ``switching_torque_fraction: null``; its
layer obeys the balance condition, so inside it the law is the PD servo), with the old
fractions beside it ("before", a thin layer); MRAC is set against the PD servo at its final adapted
gains; a run whose error has not settled at a dwell's end (the ``settled`` metric: still
approaching, or a limit cycle) and a run outside its drive limits are listed, not ranked.
The variants and their tuning: optimisation/analyses/rival_controllers/runs.py.

Measured per preset and variant: tool_error_max_mm, settled_error_max_mm, settled,
within_drive_limits, peak_total_power_W and energy_per_cycle_J at each payload and under
each plant error; chattering (RMS torque rate and high-frequency torque in the settled
part of the dwells, largest over the drives); adaptation (the cycle ``cycles`` times over
in one run at the heaviest payload: settled error on the first and last visit of each
set-point).  ``compute`` gathers these into a ``Result``; ``figures`` and ``verdict``
(figures.py, verdict.py) draw and judge from it.

Parameters: controllers, payloads_kg (a list, or a mapping preset label -> list),
resonance_ratio, structural_resonance_rad_per_s (per preset or one; null: each preset's own
resonances), bandwidth_tolerance (the ceiling and the search), link3_mass_scales,
friction_scales, gripper_mass_scales (plant errors), inertia_errors (belief errors),
sliding_room_fraction, sliding_fractions, adaptation_controllers, drake_check, schedule,
setpoints (first n set-points, non-cyclic; 0: the whole cycle), dwell_s (every dwell this
long; null: the task's), settle_s, smoothing_s, cycles, log_period_s.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from design.arm import JOINT_NAMES
from models.controllers import CONTROLLERS
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.common import ceiling_problems, per_arm, refuse, short_task
from optimisation.analyses.rival_controllers import runs as runs_
from optimisation.analyses.rival_controllers.result import (
    ArmResult,
    DwellTrace,
    Parameters,
    Result,
    VariantResult,
)
from optimisation.analyses.rival_controllers.runs import Setup, VariantRun


def dwell_mask(trajectory, t_s: np.ndarray, settle_s: float, margin_s: float = 0.0) -> np.ndarray:
    """Samples inside a dwell, from settle_s after arrival to margin_s before departure (s)."""
    mask = np.zeros(t_s.shape, dtype=bool)
    for stop in trajectory.stops:
        mask |= (t_s >= stop.t_arrive_s + settle_s) & (t_s < stop.t_leave_s - margin_s)
    return mask


def chattering(run, trajectory, *, settle_s: float, smoothing_s: float) -> dict[str, float]:
    """Torque-rate (N m/s) and high-frequency (N m) measures of one run (largest over the
    drives): the RMS rate over the cycle and over the settled dwells, and the RMS of the
    torque less its smoothing_s moving average over the settled dwells."""
    u, t = run.motor_torque_N_m, run.t_s
    rate = np.diff(u, axis=0) / np.diff(t)[:, None]
    dwell = dwell_mask(trajectory, t, settle_s)
    both = dwell[1:] & dwell[:-1]
    inner = dwell_mask(trajectory, t, settle_s, smoothing_s)
    width = max(1, round(smoothing_s / float(np.median(np.diff(t)))))
    kernel = np.ones(width) / width
    smooth = np.stack(
        [
            np.convolve(np.pad(u[:, j], width, mode="edge"), kernel, "same")[width:-width]
            for j in range(3)
        ],
        -1,
    )
    return {
        "torque_rate_rms_N_m_per_s": float(np.sqrt(np.mean(rate**2, axis=0)).max()),
        "dwell_torque_rate_rms_N_m_per_s": float(np.sqrt(np.mean(rate[both] ** 2, axis=0)).max()),
        # Away from the departure, whose torque step the centred average would smear in.
        "dwell_hf_torque_rms_N_m": float(np.sqrt(np.mean((u - smooth)[inner] ** 2, axis=0)).max()),
    }


def ringing_ratio(run, trajectory) -> float:
    """Whether an unsettled stop's oscillation dies out: max over the stops whose tool
    error still spreads over 0.05 mm in the last quarter of the dwell of that spread over
    the third quarter's (about 1: a sustained limit cycle; below 1: a ringing that decays,
    still approaching at departure); 0 when every stop is that still."""
    from optimisation.metrics.error import SETTLE_SPREAD_ABS_M

    e, out = run.tool_error_m, 0.0
    for stop in trajectory.stops:
        seg = e[(run.t_s >= stop.t_arrive_s) & (run.t_s < stop.t_leave_s)]
        q = len(seg) // 4
        if q < 2 or np.ptp(seg[3 * q :]) <= SETTLE_SPREAD_ABS_M:
            continue
        out = max(out, float(np.ptp(seg[3 * q :]) / np.ptp(seg[2 * q : 3 * q])))
    return out


def dwell_trace(run, trajectory, settle_s: float) -> DwellTrace:
    """The run's motor torques over the longest dwell, less their mean over its settled
    part (from settle_s after arrival)."""
    stop = max(trajectory.stops, key=lambda s: s.t_leave_s - s.t_arrive_s)
    sel = (run.t_s >= stop.t_arrive_s) & (run.t_s < stop.t_leave_s)
    settled = sel & (run.t_s >= stop.t_arrive_s + settle_s)
    means = tuple(run.motor_torque_N_m[settled, j].mean() for j in range(len(JOINT_NAMES)))
    torque = np.stack(
        [run.motor_torque_N_m[sel, j] - means[j] for j in range(len(JOINT_NAMES))], -1
    )
    return DwellTrace(stop.name, run.t_s[sel] - stop.t_arrive_s, torque, means)


def _nominal(v: VariantRun, p: Parameters) -> tuple[list[dict], list[str], DwellTrace | None]:
    """Per payload the nominal run's numbers (with chattering), failures, and the heaviest
    payload's dwell trace."""
    rows, failures, trace = [], [], None
    ev = v.ev
    for run in runs_.nominal_runs(ev):
        row = runs_.run_numbers(ev, run)
        if run.failed:
            failures.append(f"payload {run.payload_kg:g} kg: {run.reason}")
        else:
            row.update(
                chattering(run, ev.trajectory, settle_s=p.settle_s, smoothing_s=p.smoothing_s)
            )
            row["ringing_ratio"] = ringing_ratio(run, ev.trajectory)
            trace = dwell_trace(run, ev.trajectory, p.settle_s)  # the last: heaviest
        rows.append(row)
    return rows, failures, trace


def _errors(v: VariantRun) -> tuple[dict, list[str]]:
    """{(plant error, payload kg): numbers} of the plant-error runs, and failures."""
    out, failures = {}, []
    for run in v.ev.runs:
        name = run.extras.get("plant_error", "")
        if not name:
            continue
        out[(name, run.payload_kg)] = runs_.run_numbers(v.ev, run, runs_.ERROR_METRICS)
        if run.failed:
            failures.append(f"{name}, payload {run.payload_kg:g} kg: {run.reason}")
    return out, failures


def variant_result(v: VariantRun, design, task, s: Setup, p: Parameters) -> VariantResult:
    """One variant's numbers: nominal, plant errors, summaries, gains, belief errors,
    adaptation."""
    from optimisation.analyses.rival_controllers.numbers import (
        gains_of,
        layer_fractions,
        summary_of,
    )

    rows, failures, trace = _nominal(v, p)
    error_rows, fail_e = _errors(v)
    belief: tuple[float, ...] = ()
    adapted = None
    light = min(s.payloads_kg)
    if v.variant in p.controllers:
        belief = tuple(runs_.belief_error(v, e, light, design, task, s) for e in p.inertia_errors)
        if v.variant in p.adaptation_controllers and p.cycles > 1:
            adapted = runs_.adaptation(v, task, p.cycles, max(s.payloads_kg), design, s)
            if adapted is None:
                failures.append(f"{p.cycles} cycles at {max(s.payloads_kg):g} kg failed")
    return VariantResult(
        variant=v.variant,
        law=v.law,
        tuned=v.tuned,
        bandwidth_rad_per_s=v.bandwidth_rad_per_s,
        gains=gains_of(v),
        rows=tuple(rows),
        error_rows=error_rows,
        summary=summary_of(s.payloads_kg, rows, error_rows),
        outside_layer_fraction=layer_fractions(v),
        trace=trace,
        belief_mm=belief,
        belief_base_mm=rows[s.payloads_kg.index(light)]["tool_error_max_mm"] if belief else None,
        adaptation=adapted,
        failures=tuple(failures + fail_e),
    )


def variant_runs(design, task, s: Setup, p: Parameters) -> list[VariantRun]:
    """Every variant's evaluation: the tuned laws, sliding mode beside at the room fraction
    of the ceiling (the bound rule with a thinner layer, and the old fractions) with the PD
    servo at that frequency, the PD-equivalent sliding mode without feed-forward (tuned),
    and PD at MRAC's final gains."""
    out = [runs_.tuned_variant(c, design, task, s) for c in p.controllers]
    if "sliding_mode" in p.controllers:
        room = p.sliding_room_fraction
        ratio = 1.0 / room**2  # the switching spring at the ceiling's stiffness
        out.append(
            runs_.sliding_beside(
                "sliding_mode_room", None, room, design, task, s, layer_stiffness_ratio=ratio
            )
        )
        out.append(
            runs_.sliding_beside(
                "sliding_mode_fractions",
                p.sliding_fractions,
                room,
                design,
                task,
                s,
                sliding_feedforward=False,
            )
        )
        # The report's law with the gravity table only (PD-equivalent under the bound rule).
        c = s.controller("sliding_mode", tuning="max_bandwidth", sliding_feedforward=False)
        out.append(runs_.run_variant("sliding_mode_pd", "sliding_mode", c, design, task, s))
        if "pd_gravity_table" in p.controllers:  # the servo the room variants are built on
            c = s.controller(bandwidth_rad_per_s=tuple(room * c for c in s.ceiling_rad_per_s))
            out.append(runs_.run_variant("pd_room", "pd_gravity_table", c, design, task, s))
    mrac = next((v for v in out if v.variant == "mrac"), None)
    if mrac is not None and any(not r.failed for r in runs_.nominal_runs(mrac.ev)):
        kp, kd, _, _ = runs_.mrac_final_gains(mrac)
        out.append(runs_.pd_at_gains(kp, kd, design, task, s))
    return out


def arm_result(label, design, task, p: Parameters) -> ArmResult:
    """One preset: every variant's runs and numbers, MRAC's adapted gains and the Drake
    re-runs at the heaviest payload."""
    from optimisation.analyses.rival_controllers.numbers import mrac_gains_of

    errors = runs_.plant_errors(p.link3_mass_scales, p.friction_scales, p.gripper_mass_scales)
    s = Setup(
        schedule=p.schedule,
        payloads_kg=tuple(per_arm(p.payloads_kg, label)),
        resonance_rad_per_s=per_arm(p.structural_resonance_rad_per_s, label),
        resonance_ratio=p.resonance_ratio,
        bandwidth_tolerance=p.bandwidth_tolerance,
        errors=errors,
        log_period_s=p.log_period_s,
    )
    s = runs_.with_ceilings(s, design, task)
    done = variant_runs(design, task, s, p)
    mrac = next((run for run in done if run.variant == "mrac"), None)
    heavy = max(s.payloads_kg)
    return ArmResult(
        label=label,
        payloads_kg=s.payloads_kg,
        ceiling_rad_per_s=s.ceiling_rad_per_s,
        resonance_rad_per_s=s.resonance.omega_rad_per_s,
        error_names=tuple(e.name for e in errors),
        variants=tuple(variant_result(v, design, task, s, p) for v in done),
        mrac_gains=None if mrac is None else mrac_gains_of(mrac),
        drake={
            v.variant: runs_.drake_check(v, heavy, design, task, s)
            for v in done
            if v.variant in p.drake_check
        },
    )


def _problems(a, p: Parameters) -> list[tuple[str, str]]:
    """(key, reason) for each parameter no run can use."""
    out = []
    unknown = [c for c in p.controllers if c not in CONTROLLERS]
    if not p.controllers or unknown or len(set(p.controllers)) < len(p.controllers):
        known = ", ".join(CONTROLLERS)
        out.append(("controllers", f"needs distinct laws of {known} (got {list(p.controllers)})"))
    for key in ("adaptation_controllers", "drake_check"):
        if not set(getattr(p, key)) <= set(p.controllers):
            out.append((key, "may name only laws listed in controllers"))
    for label, _, _ in a.arms:
        missing = [
            key
            for key in ("payloads_kg",)
            if isinstance(getattr(p, key), dict) and label not in getattr(p, key)
        ]
        out += [(key, f"names no value for the case {label!r}") for key in missing]
        if missing:
            continue
        payloads = per_arm(p.payloads_kg, label)
        if isinstance(payloads, tuple) and (not payloads or min(payloads) < 0):
            out.append(("payloads_kg", f"{label}: needs payloads >= 0 kg"))
    out += ceiling_problems(a.arms, p)
    for key in ("link3_mass_scales", "friction_scales", "gripper_mass_scales"):
        if any(not k > 0 for k in getattr(p, key)):
            out.append((key, "factors must be positive"))
    if any(not e > -1 for e in p.inertia_errors):
        out.append(("inertia_errors", "must exceed -1"))
    if not 0 < p.sliding_room_fraction <= 1:
        out.append(("sliding_room_fraction", "must be in (0, 1]"))
    if min(p.sliding_fractions) < 0:
        out.append(("sliding_fractions", "must not be negative"))
    for key in ("smoothing_s", "log_period_s"):
        if not getattr(p, key) > 0:
            out.append((key, "must be positive"))
    if p.settle_s < 0 or p.setpoints < 0 or p.cycles < 1:
        out.append(("settle_s/setpoints/cycles", "need settle_s >= 0, setpoints >= 0, cycles >= 1"))
    if p.dwell_s is not None and not p.dwell_s > 0:
        out.append(("dwell_s", "must be positive (or null: the task's)"))
    return out


def check_parameters(a, p: Parameters) -> None:
    """ConfigError, before any work, naming each parameter of ``p`` no run can use."""
    refuse(a, _problems(a, p))


def compute(a, p: Parameters) -> Result:
    """Every preset's variants, and the numbers for findings.json (from the typed result)."""
    from optimisation.analyses.rival_controllers.numbers import numbers

    check_parameters(a, p)
    arms, failures = [], []
    for label, design, base_task in a.arms:
        arm = arm_result(label, design, short_task(base_task, p.setpoints, p.dwell_s), p)
        for v in arm.variants:
            failures += [f"{label} {v.variant} {f}" for f in v.failures]
        arms.append(arm)
    result = Result(
        controllers=p.controllers,
        resonance_ratio=p.resonance_ratio,
        resonance_override=p.structural_resonance_rad_per_s,
        inertia_errors=p.inertia_errors,
        settle_s=p.settle_s,
        cycles=p.cycles,
        arms=tuple(arms),
        failures=tuple(failures),
    )
    return replace(result, numbers=numbers(result))


def _figures(r: Result, out_dir):
    from optimisation.analyses.rival_controllers.figures import figures

    return figures(r, out_dir)


def _verdict(r: Result) -> str:
    from optimisation.analyses.rival_controllers.verdict import verdict

    return verdict(r)


register(
    AnalysisDef(
        name="rival_controllers",
        parameters=Parameters,
        compute=compute,
        figures=_figures,
        verdict=_verdict,
    )
)
