"""models/simulation.py's ``Watchdog`` and ``StepGuard`` reasons for the compiled loop.

A run fails when its state is non-finite, a joint outruns ``max_speed_factor`` times its
speed limit, the tool strays ``max_tool_error_m`` from the reference sample nearest in
time (a step profile's: in its dwells only), or (``max_wall_time_s``) its wall clock runs
out.  models/batch/loop.py runs the tests (models/batch/scalar.py's ``watchdog_status``)
and stops a failing run with a status code; ``TESTS`` names the codes and ``reason``
words them as the Drake diagram does.
"""

from __future__ import annotations

import numpy as np

from models.batch import scalar

#: The tests' names by the compiled loop's status codes (scalar.py's).
TESTS = {
    scalar.NON_FINITE: "non_finite",
    scalar.TOO_FAST: "too_fast",
    scalar.STRAYED: "strayed",
    scalar.SATURATED: "saturated",
    scalar.LATE: "late",
}


def reason(test: str, *, v: np.ndarray, error_m: float, t_s: float, settings) -> str:
    """The failure reason of the watchdog's ``test`` ("non_finite", "too_fast", "strayed",
    "saturated", "late") at t_s, for a run at joint rates v (rad/s) with tool error
    ``error_m`` (m)."""
    if test == "non_finite":
        return f"state became non-finite at t = {t_s:.3f} s"
    if test == "too_fast":
        return (
            f"joint speed {np.abs(v).round(2).tolist()} rad/s exceeded "
            f"{settings.max_speed_factor} times the speed limits at t = {t_s:.3f} s"
        )
    if test == "strayed":
        return f"tool strayed {error_m:.3f} m from its reference at t = {t_s:.3f} s"
    if test == "saturated":
        return f"a drive reached its torque-speed envelope at t = {t_s:.3f} s (stopped there)"
    return f"wall-clock budget of {settings.max_wall_time_s} s exhausted at t = {t_s:.3f} s"
