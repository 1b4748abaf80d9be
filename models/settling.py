"""The settling windows of a run's set-points: where the settled-error metrics look.

Per set-point, the log samples of the last SETTLE_FRACTION of its dwell (at most
SETTLE_WINDOW_MAX_S), ending at the last sample before the arm leaves.  A dwell shorter
than one log period (or none: a pass-through set-point) has a one-sample window, that
last sample.  Planned once here from the log's times, so that the metrics on a logged run
(optimisation/metrics/error.py) and the compiled loop's running summary (its windows'
sums, minima and maxima, models/batch/log_summary.py) read the same samples.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: The settling window: the last SETTLE_FRACTION of each dwell, at most SETTLE_WINDOW_MAX_S.
SETTLE_FRACTION = 0.25
SETTLE_WINDOW_MAX_S = 0.5


def window_bounds(t_s: np.ndarray, stops: Sequence) -> np.ndarray:
    """(stops, 2) int: each set-point's window as [start, end) in the samples at times
    ``t_s`` (s), for the ``stops`` of a JointTrajectory (t_arrive_s, t_leave_s)."""
    out = np.zeros((len(stops), 2), np.int64)
    for k, s in enumerate(stops):
        width = min(SETTLE_FRACTION * (s.t_leave_s - s.t_arrive_s), SETTLE_WINDOW_MAX_S)
        end = max(1, int(np.searchsorted(t_s, s.t_leave_s + 1e-9, side="right")))
        start = int(np.searchsorted(t_s, s.t_leave_s - width - 1e-9, side="left"))
        out[k] = min(start, end - 1), end
    return out


def settling_windows(t_s: np.ndarray, stops: Sequence) -> list[np.ndarray]:
    """``window_bounds`` as each window's sample indices."""
    return [np.arange(a, b) for a, b in window_bounds(t_s, stops)]
