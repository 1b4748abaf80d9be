"""Whether a run keeps every drive within its limits: the one test of the
``within_drive_limits`` metric (optimisation/metrics/actuator.py) and of the bandwidth
search (optimisation/tuning.py)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from design.arm import ArmDesign
from models.batch.scalar import below_envelope, breaks_limits, torque_demand
from models.drives import TorqueEnvelope
from models.plant import actuation_matrix
from models.simulation import SimulationResult

#: Relative slack of the test, so a profile planned exactly at a speed limit passes.
LIMIT_TOLERANCE = 1e-9


def within_limits(design: ArmDesign, run: SimulationResult) -> bool:
    """True when the run finished and every drive of ``design`` stayed within its
    torque-speed envelope without saturating, |u_i| < the torque it can deliver at that
    sample's speed
    (models/drives.py: the torque limit, less when driving above the corner speed), and its
    speed limit, max |y_i'| <= limit_i with y' = B^T q' (actuated coordinates), each to
    1e-9 relative, at the log's samples (a run of the compiled loop without a log: its
    running summary's, folded at those samples, models/run_summary.py).  A failed run is
    not."""
    if run.failed:
        return False
    drives = design.drives.as_tuple()
    speed = np.array([d.speed_limit_rad_per_s for d in drives]) * (1.0 + LIMIT_TOLERANCE)
    summary = _summary(run)
    if summary is not None:
        peak = summary.log.peak_speed_rad_per_s
        return bool(summary.torque_within and np.all(peak <= speed))
    b = actuation_matrix(design.elbow_actuation)
    available = TorqueEnvelope.of(design).available_N_m(run.motor_torque_N_m, run.v_rad_per_s)
    # A drive held at its limit is saturated: the servo asked for more than the drive has,
    # and the closed loop no longer is what its gains say (the laws clip their torque at
    # the envelope, so a clipped sample sits exactly on it).  So torque must stay below.
    u_ok = below_envelope(run.motor_torque_N_m, available, LIMIT_TOLERANCE)
    w_ok = np.abs(run.v_rad_per_s @ b).max(0) <= speed
    return bool(np.all(u_ok) and np.all(w_ok))


def _summary(run: SimulationResult):
    """The compiled loop's running summary of ``run`` when it folded the log's samples
    (models/run_summary.RunSummary), else None: the log is read."""
    found = run.extras.get("summary")
    return found if found is not None and found.log is not None else None


@dataclass(frozen=True)
class Violation:
    """A break of a drive limit in a run: which limit (``torque``: at the full torque
    limit; ``envelope``: at the envelope above its corner speed, where it gives less than
    the limit; ``speed``: past the speed limit), the drive (0 waist, 1 shoulder, 2 elbow),
    the time (s), the run's payload (kg) and the overload there, demand / what the drive
    gives - 1 (torque over the envelope's torque, or speed over the speed limit)."""

    limit: str
    drive: int
    time_s: float
    payload_kg: float
    overload: float


def demand_ratios(design: ArmDesign, u: np.ndarray, v: np.ndarray) -> tuple:
    """Per sample and drive of motor torques u and joint rates v (n, 3): |u| over the
    torque the envelope gives at that speed (scalar.torque_demand), |y'| over the speed
    limit, and whether the envelope there is below the full torque limit (above the
    corner speed)."""
    drives = design.drives.as_tuple()
    limit = np.array([d.torque_limit_N_m for d in drives])
    speed = np.array([d.speed_limit_rad_per_s for d in drives])
    w = v @ actuation_matrix(design.elbow_actuation)
    available = TorqueEnvelope.of(design).available_N_m(u, v)
    with np.errstate(divide="ignore", invalid="ignore"):
        torque = torque_demand(np.abs(u), available, np.where, np.inf)
    return torque, np.abs(w) / speed, available < limit * (1.0 - LIMIT_TOLERANCE)


def _at(t_s, payload_kg, k: int, j: int, torque, speed, reduced) -> Violation:
    """Drive ``j`` at sample ``k`` (at t_s[k]): its speed over the limit if that ratio is
    the larger, else its torque over the envelope's."""
    t, m = float(t_s[k]), float(payload_kg)
    if speed[k, j] > torque[k, j]:
        return Violation("speed", j, t, m, float(speed[k, j] - 1.0))
    return Violation("envelope" if reduced[k, j] else "torque", j, t, m, float(torque[k, j] - 1.0))


def first_violation(design: ArmDesign, run: SimulationResult) -> Violation | None:
    """The earliest sample of ``run`` (its log, also a failed run's up to its stop, or the
    compiled loop's summary of those samples) at which a drive of ``design`` breaks a limit
    of ``within_limits`` (torque at or above what the envelope gives, speed above its
    limit), at the drive furthest over there; None if none does."""
    summary = _summary(run)
    if summary is not None:
        if summary.log.first_violation is None:
            return None
        t, u, v = summary.log.first_violation
        return _first_of(design, np.array([t]), u[None], v[None], run.payload_kg)
    if run.t_s.size == 0:
        return None
    return _first_of(design, run.t_s, run.motor_torque_N_m, run.v_rad_per_s, run.payload_kg)


def _first_of(design, t_s, u, v, payload_kg) -> Violation | None:
    """``first_violation`` over the samples at t_s of torques u and rates v (n, 3)."""
    torque, speed, reduced = demand_ratios(design, u, v)
    bad = np.flatnonzero(breaks_limits(torque, speed, LIMIT_TOLERANCE).any(axis=1))
    if bad.size == 0:
        return None
    k = int(bad[0])
    j = int(np.argmax(np.maximum(torque[k], speed[k])))
    return _at(t_s, payload_kg, k, j, torque, speed, reduced)


def worst_demand(design: ArmDesign, run: SimulationResult) -> Violation:
    """The sample and drive of ``run`` with the largest demand over what the drive gives
    (torque over its envelope at that speed, or speed over its limit), and that ratio - 1:
    > 0 a limit broken, < 0 the share of the drive left.  Of a perfect-tracking run it
    grades how far the planned motion itself is from the drives' reach."""
    torque, speed, reduced = demand_ratios(design, run.motor_torque_N_m, run.v_rad_per_s)
    worst = np.maximum(torque, speed)
    k, j = np.unravel_index(int(np.argmax(worst)), worst.shape)
    return _at(run.t_s, run.payload_kg, int(k), int(j), torque, speed, reduced)
