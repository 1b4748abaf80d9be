"""models/simulation.py's ``Watchdog`` over a batch: the same tests, order and reasons.

A run fails when its state is non-finite, a joint outruns ``max_speed_factor`` times its
speed limit, the tool strays ``max_tool_error_m`` from the reference sample nearest in
time (a step profile's: in its dwells only, ``tool_watched``), or (``max_wall_time_s``)
the wall clock runs out.  The runs of a chunk share the clock, so a run's wall time is
the chunk's elapsed time over its number of runs.
"""

from __future__ import annotations

import numpy as np

from design.settings import SimulationSettings


def tool_offsets(lengths: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Tool points less the shoulder height (m), (n, 3): models.kinematics.tool_position
    with each run's own l1, l2, l3 in ``lengths`` (n, 3); the height cancels in the
    watchdog's distance."""
    l1, l2, l3 = lengths[:, 0], lengths[:, 1], lengths[:, 2]
    t1, t2, phi = q[:, 0], q[:, 1], q[:, 1] + q[:, 2]
    r = l1 + l2 * np.cos(t2) + l3 * np.sin(phi)
    return np.stack([r * np.cos(t1), r * np.sin(t1), l2 * np.sin(t2) - l3 * np.cos(phi)], -1)


def tool_watched(trajectories, t_s: float) -> np.ndarray:
    """(n,) bool: whether each run's tool test applies at t_s (JointTrajectory.tool_watched:
    not inside a step profile's move, where the reference has jumped ahead of the arm)."""
    return np.array(
        [tr.profile != "step" or bool(tr.tool_watched(t_s)[0]) for tr in trajectories], bool
    )


def failures(
    *,
    q: np.ndarray,
    v: np.ndarray,
    q_ref: np.ndarray,
    speed_limit: np.ndarray,
    lengths: np.ndarray,
    settings: SimulationSettings,
    t_s: float,
    wall_share_s: float,
    watched: np.ndarray | None = None,
) -> dict[int, str]:
    """The failing runs (positions in the arrays, (n, 3) each) and their reasons at t_s;
    ``watched`` ((n,) bool, default all): the runs whose tool test applies."""
    finite = np.isfinite(q).all(-1) & np.isfinite(v).all(-1)
    too_fast = (np.abs(v) > settings.max_speed_factor * speed_limit).any(-1)
    error = np.linalg.norm(tool_offsets(lengths, q) - tool_offsets(lengths, q_ref), axis=1)
    strayed = error > settings.max_tool_error_m
    if watched is not None:
        strayed &= watched
    budget = settings.max_wall_time_s
    late = budget is not None and wall_share_s > budget
    out = {}
    for p in np.flatnonzero(~finite | too_fast | strayed) if not late else range(len(q)):
        if not finite[p]:
            out[p] = f"state became non-finite at t = {t_s:.3f} s"
        elif too_fast[p]:
            out[p] = (
                f"joint speed {np.abs(v[p]).round(2).tolist()} rad/s exceeded "
                f"{settings.max_speed_factor} times the speed limits at t = {t_s:.3f} s"
            )
        elif strayed[p]:
            out[p] = f"tool strayed {error[p]:.3f} m from its reference at t = {t_s:.3f} s"
        else:
            out[p] = f"wall-clock budget of {budget} s exhausted at t = {t_s:.3f} s"
    return out
