"""Whether a run keeps every drive within its limits: the one test of the
``within_drive_limits`` metric (optimisation/metrics/actuator.py) and of the bandwidth
search (optimisation/tuning.py)."""

from __future__ import annotations

import numpy as np

from design.arm import ArmDesign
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
    1e-9 relative.  A failed run is not."""
    if run.failed:
        return False
    drives = design.drives.as_tuple()
    tol = 1.0 + LIMIT_TOLERANCE
    speed = np.array([d.speed_limit_rad_per_s for d in drives])
    b = actuation_matrix(design.elbow_actuation)
    available = TorqueEnvelope.of(design).available_N_m(run.motor_torque_N_m, run.v_rad_per_s)
    # A drive held at its limit is saturated: the servo asked for more than the drive has,
    # and the closed loop no longer is what its gains say (the laws clip their torque at
    # the envelope, so a clipped sample sits exactly on it).  So torque must stay below.
    u_ok = np.abs(run.motor_torque_N_m) < available * (1.0 - LIMIT_TOLERANCE)
    w_ok = np.abs(run.v_rad_per_s @ b).max(0) <= speed * tol
    return bool(np.all(u_ok) and np.all(w_ok))
