"""Actuator metrics, per drive, from the closed-loop run (and from inverse dynamics of
the reference, for comparison).

Motor torques u (N m, joint side of the gearbox) act on the actuated coordinates
y = B^T q; the motor power is P_i = u_i y_i' (W), and sum_i P_i = tau . q'.
Power counts motoring only, max(P_i, 0): a drive that brakes is not assumed to give the
energy back (no regeneration).  Positive work W+ = integral of max(P_i, 0) dt per cycle
(J); the per-drive peak power is max_t max(P_i, 0) and the total peak power is
max_t sum_i max(P_i, 0), so each per-drive peak is <= the total peak.  That total is
what a DC bus without regeneration (or a variable-pressure pump) delivers; a bus with
regeneration delivers the net sum, peak_net_power_W; a constant-pressure hydraulic supply
delivers more, peak_supply_power_W.
Margins: 1 - peak / limit (negative: infeasible).  Every limit and the actuation are those
of the arm the run simulated (``Evaluation.run_design``: a plant error's run is judged
against that arm's drives).
"""

from __future__ import annotations

import numpy as np

from design.arm import JOINT_NAMES
from models import closed_form
from models.plant import actuation_matrix
from models.run_summary import drive_power_W
from models.run_summary import supply_power_W as summary_supply_power_W
from models.simulation import SimulationResult
from optimisation.evaluation import Evaluation
from optimisation.metrics.registry import add_run_metric, run_metric
from optimisation.metrics.summary import log_summary, run_summary

#: The unit suffix of a metric name and the unit it stands for.
UNIT_OF_SUFFIX = {"N_m": "N m", "W": "W", "J": "J", "": ""}


def motor_power_W(ev: Evaluation, run: SimulationResult) -> np.ndarray:
    """P_i = u_i (B^T v)_i at each sample, (n, 3); W (models/run_summary.drive_power_W)."""
    return drive_power_W(ev.run_design(run), run.motor_torque_N_m, run.v_rad_per_s)


def motoring_power_W(ev: Evaluation, run: SimulationResult) -> np.ndarray:
    """max(P_i, 0) at each sample, (n, 3): the motoring power, braking not regenerated; W
    (cached per run; read by the peak power metrics' fallbacks over the log samples; the work
    and energy metrics read the run's summary)."""
    return ev.cached(
        ("motoring_power", *ev.run_key(run)), lambda: np.maximum(motor_power_W(ev, run), 0.0)
    )


def _integral(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.trapezoid(y, t, axis=0)


def _limits(ev: Evaluation, run: SimulationResult, attr: str) -> np.ndarray:
    """The drives' ``attr`` (3,) of the arm ``run`` simulated."""
    return np.array([getattr(d, attr) for d in ev.run_design(run).drives.as_tuple()])


def _per_joint(name: str, unit: str, fn, doc: str, worst: str = "max") -> None:
    """Register ``fn(ev, run) -> (3,)`` as one metric per drive, ``{name}_{joint}[_{unit}]``
    (``fn`` computed once per run for the three, cached)."""

    def of_run(ev: Evaluation, run: SimulationResult) -> np.ndarray:
        return ev.cached(("per_joint", name, *ev.run_key(run)), lambda: fn(ev, run))

    for j, joint in enumerate(JOINT_NAMES):
        key = f"{name}_{joint}_{unit}" if unit else f"{name}_{joint}"
        add_run_metric(
            key,
            lambda ev, run, j=j: float(of_run(ev, run)[j]),
            doc.format(joint),
            unit=UNIT_OF_SUFFIX[unit],
            worst=worst,
        )


def controller_rate_peak(run: SimulationResult, key: str, logged):
    """The run's peak ``key`` taken at every controller sample (the compiled loop's
    ``controller_rate_peaks``, models/batch/loop.py), else ``logged()``, the peak over the
    log samples, which can miss the controller samples between them."""
    peaks = run.extras.get("controller_rate_peaks")
    return logged() if peaks is None else peaks[key]


def _peak_torque(run: SimulationResult) -> np.ndarray:
    """max |u| per drive (3,) at every controller sample (N m)."""
    return controller_rate_peak(
        run, "motor_torque_N_m", lambda: np.abs(run.motor_torque_N_m).max(0)
    )


_per_joint(
    "peak_torque",
    "N_m",
    lambda ev, r: _peak_torque(r),
    "max |u| of the {0} drive, at every controller sample (N m).",
)
_per_joint(
    "rms_torque",
    "N_m",
    lambda ev, r: run_summary(ev, r).rms_torque_N_m,
    "RMS of u of the {0} drive (N m).",
)
_per_joint(
    "peak_power",
    "W",
    lambda ev, r: controller_rate_peak(r, "motor_power_W", lambda: motoring_power_W(ev, r).max(0)),
    "max over the controller samples of max(u y', 0) of the {0} drive: motoring power "
    "only, braking not regenerated, as peak_total_power_W (W; <= peak_total_power_W).",
)
_per_joint(
    "positive_work",
    "J",
    lambda ev, r: run_summary(ev, r).positive_work_J,
    "integral of max(u y', 0) dt over the cycle, {0} drive (J).",
)


def torque_margin(ev: Evaluation, run) -> np.ndarray:
    """min over the run of (available - |u|) / torque limit per drive (3,): 1 - max|u| /
    limit for a drive without an envelope (or below its corner speed); < 0 infeasible."""
    return run_summary(ev, run).torque_margin


_per_joint(
    "torque_margin",
    "",
    torque_margin,
    "min over the run of (available torque - |u|) / torque limit of the {0} drive, the "
    "available torque being the envelope's at the run's speed (1 - max|u| / limit below "
    "the corner speed; dimensionless; < 0 infeasible).",
    worst="min",
)
_per_joint(
    "speed_margin",
    "",
    lambda ev, r: (
        1.0
        - controller_rate_peak(
            r,
            "drive_speed_rad_per_s",
            lambda: np.abs(r.v_rad_per_s @ actuation_matrix(ev.run_design(r).elbow_actuation)).max(
                0
            ),
        )
        / _limits(ev, r, "speed_limit_rad_per_s")
    ),
    "1 - max|y'| / speed limit of the {0} drive, at every controller sample "
    "(dimensionless; < 0 infeasible).",
    worst="min",
)


@run_metric("peak_total_power_W", unit="W")
def peak_total_power_W(ev: Evaluation, run) -> float:
    """max over the controller samples of sum_i max(u_i y_i', 0): the peak power drawn by
    all drives (W)."""
    return float(
        controller_rate_peak(run, "total_power_W", lambda: motoring_power_W(ev, run).sum(1).max())
    )


@run_metric("peak_net_power_W", unit="W")
def peak_net_power_W(ev: Evaluation, run) -> float:
    """max over the controller samples of max(sum_i u_i y_i', 0): the peak power a shared
    DC bus with regeneration delivers, a braking drive's power returned to the others (W;
    <= peak_total_power_W, the bus without regeneration, at the same samples; drive losses
    left out)."""
    return float(
        controller_rate_peak(
            run, "net_power_W", lambda: max(motor_power_W(ev, run).sum(1).max(initial=0.0), 0.0)
        )
    )


def supply_power_W(ev: Evaluation, run, speeds_rad_per_s: np.ndarray) -> np.ndarray:
    """sum_i L_i |y_i'| at each sample (n,), W, with y' = B^T v the drives' speeds and L_i
    their torque limits (of the arm ``run`` simulated): the power a constant-pressure
    hydraulic supply delivers.

    At constant supply pressure p each actuator draws the flow Q_i = D_i |y_i'| (D_i its
    displacement, whatever its torque; the valve throttles the difference), and p D_i is
    the torque it gives at full pressure, its torque limit L_i.  So the supply power is
    p sum_i Q_i = sum_i L_i |y_i'|, independent of the load; leakage and the pump's own
    efficiency are left out (models/run_summary.supply_power_W)."""
    return summary_supply_power_W(ev.run_design(run), speeds_rad_per_s)


@run_metric("peak_supply_power_W", unit="W")
def peak_supply_power_W(ev: Evaluation, run) -> float:
    """max over the cycle of sum_i L_i |y_i'|: the peak power of a constant-pressure
    hydraulic supply (flow proportional to actuator speed; supply power = pressure x flow
    = torque limit x |speed|), along the run's motion (W; >= peak_total_power_W when the
    torques stay within their limits)."""
    return run_summary(ev, run).peak_supply_power_W


@run_metric("energy_per_cycle_J", unit="J")
def energy_per_cycle_J(ev: Evaluation, run) -> float:
    """Sum over the drives of the positive work per cycle (J)."""
    return float(run_summary(ev, run).positive_work_J.sum())


@run_metric("within_drive_limits", unit="", worst="min")
def within_drive_limits(ev: Evaluation, run) -> float:
    """1 when every drive stays within its torque-speed envelope without saturating (below
    the torque it can deliver at the run's speed at every sample: a servo clipped at its
    limit has lost authority) and within its speed limit on this run (to 1e-9 relative, so
    a profile planned exactly at the speed limit passes), else 0: the test of
    models/drive_limits.within_limits, on the arm the run simulated.  0 for a design
    without a feasible servo (its runs are perfect tracking's, which no servo achieves)."""
    from models.drive_limits import within_limits

    if ev.infeasibility is not None:
        return 0.0
    return float(within_limits(ev.run_design(run), run))


def reference_motor_torques(ev: Evaluation, run) -> np.ndarray:
    """Motor torques that inverse dynamics of the true arm gives along the reference (n, 3); N m."""
    if run.fidelity == "perfect_tracking":
        return run.motor_torque_N_m  # that run already is inverse dynamics of the reference

    def compute():
        tau = closed_form.inverse_dynamics(
            ev.run_design(run),  # a plant error's run: that arm's
            run.q_ref_rad,
            run.v_ref_rad_per_s,
            run.a_ref_rad_per_s2,
            payload_kg=run.payload_kg,
        )
        b = actuation_matrix(ev.run_design(run).elbow_actuation)
        return np.linalg.solve(b, tau.T).T

    return ev.cached(("reference_torques", *ev.run_key(run)), compute)


def reference_peak_torque(ev: Evaluation, run) -> np.ndarray:
    """max |u| per drive (3,) of inverse dynamics along the reference, N m: a
    perfect-tracking run's own peak (it is the reference), the compiled loop's fold of
    the log's samples, or the log's."""
    if run.fidelity == "perfect_tracking":
        return _peak_torque(run)
    folded = log_summary(run)
    if folded is not None:
        return folded.reference_peak_torque_N_m
    return np.abs(reference_motor_torques(ev, run)).max(0)


@run_metric("reference_peak_total_power_W", unit="W")
def reference_peak_total_power_W(ev: Evaluation, run) -> float:
    """The peak total power of inverse dynamics along the reference (perfect tracking), W:
    the closed-loop figure's model-based counterpart."""
    if run.fidelity == "perfect_tracking":  # the run is the reference: its own peak
        return peak_total_power_W(ev, run)
    folded = log_summary(run)
    if folded is not None:
        return folded.reference_peak_total_power_W
    b = actuation_matrix(ev.run_design(run).elbow_actuation)
    p = reference_motor_torques(ev, run) * (run.v_ref_rad_per_s @ b)
    return float(np.maximum(p, 0.0).sum(1).max())


@run_metric("reference_peak_supply_power_W", unit="W")
def reference_peak_supply_power_W(ev: Evaluation, run) -> float:
    """peak_supply_power_W along the reference motion instead of the run's (W): max over
    the cycle of sum_i L_i |y_ref,i'|, constant supply pressure."""
    if run.fidelity == "perfect_tracking":  # the run is the reference: its own peak
        return peak_supply_power_W(ev, run)
    folded = log_summary(run)
    if folded is not None:
        return folded.reference_peak_supply_power_W
    return float(supply_power_W(ev, run, run.v_ref_rad_per_s).max())


@run_metric("reference_energy_per_cycle_J", unit="J")
def reference_energy_per_cycle_J(ev: Evaluation, run) -> float:
    """Positive work per cycle of inverse dynamics along the reference (J)."""
    if run.fidelity == "perfect_tracking":  # the run is the reference: its own work
        return energy_per_cycle_J(ev, run)
    folded = log_summary(run)
    if folded is not None:
        return folded.reference_energy_J
    b = actuation_matrix(ev.run_design(run).elbow_actuation)
    p = reference_motor_torques(ev, run) * (run.v_ref_rad_per_s @ b)
    return float(_integral(np.maximum(p, 0.0), run.t_s).sum())


_per_joint(
    "reference_peak_torque",
    "N_m",
    reference_peak_torque,
    "max |u| of the {0} drive from inverse dynamics of the reference (N m).",
)
