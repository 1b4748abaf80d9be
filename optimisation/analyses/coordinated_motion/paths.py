"""Claim 7's path geometry and servo tunings, shared by coordinated_motion.py and its
step-command experiment (step.py): distances of a tool path from a
line and between paths (Hausdorff), the planned tool path, and the PD servos' tunings
(uniform, or per axis as Figure 1's X/Y gains)."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np

from design.settings import ControllerSettings
from design.task import Task
from models.controllers import build_controller_model, servo_gains
from models.kinematics import tool_position

DENSE_SPACING_M = 5e-4  # Hausdorff distances are exact to a quarter of a millimetre
SERVO = "pd_gravity_table"  # the paper's independent joint servos


# --- Path geometry (pure) ---------------------------------------------------------------


#: Point-segment pairs per block of ``point_to_polyline_m``'s pass over every pair: its
#: (points, segments, 3) temporaries stay in cache instead of spanning hundreds of megabytes.
POLYLINE_BLOCK_PAIRS = 1 << 15
#: Polylines of more segments than this are searched near each point only (``_near_pairs``).
POLYLINE_SEARCH_SEGMENTS = 32
#: How far (m) beyond the bound a segment is still taken as a candidate: far above the
#: rounding of a distance in metres (1e-15 m), so that no nearest segment is left out.
POLYLINE_SEARCH_SLACK_M = 1e-9


def _squared_distance(points, a, ab, length2) -> np.ndarray:
    """Squared distance (m^2) of points (..., 3) from the segments a -> a + ab (..., 3),
    ``length2`` = |ab|^2, each point with the segment it is broadcast against."""
    rel = points - a
    s = np.clip((rel * ab).sum(-1) / length2, 0.0, 1.0)
    d = rel - s[..., None] * ab
    return (d * d).sum(-1)


def point_to_polyline_m(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance of each point (n, 3) from the polyline through ``line`` (m, 3), m.  Each
    point's distance is the least of its squared distances to the segments, computed
    alone (the same value in any batch), so the points are taken in blocks and, on a
    long polyline of finite points, only the segments that can be nearest are looked at."""
    a, b = line[:-1], line[1:]
    ab = b - a
    length2 = np.maximum((ab * ab).sum(1), 1e-24)
    finite = np.isfinite(points).all() and np.isfinite(line).all()
    if len(a) > POLYLINE_SEARCH_SEGMENTS and finite:
        out = _near_squared_distance(points, a, ab, length2)
    else:
        step = max(1, POLYLINE_BLOCK_PAIRS // len(a))
        out = np.empty(len(points))
        for i in range(0, len(points), step):
            out[i : i + step] = _squared_distance(
                points[i : i + step, None, :], a, ab, length2
            ).min(1)
    # sqrt is correctly rounded and monotonic: the root of the least square is the least
    # of the roots (np.linalg.norm's), taken once per point instead of once per pair.
    return np.sqrt(out)


def _near_squared_distance(points, a, ab, length2) -> np.ndarray:
    """Each point's least squared distance (m^2) to the segments a -> a + ab, over the
    segments that can be nearest only: the distance to the segment of the nearest
    midpoint bounds it above, and a segment of half-length r whose midpoint is d away is
    at least d - r away, so only midpoints within that bound plus the longest half-length
    (plus POLYLINE_SEARCH_SLACK_M) are candidates; the least over them is the least over
    all, the same value."""
    from scipy.spatial import cKDTree

    tree = cKDTree(a + 0.5 * ab)
    nearest = tree.query(points)[1]
    upper = _squared_distance(points, a[nearest], ab[nearest], length2[nearest])
    reach = 0.5 * float(np.sqrt((ab * ab).sum(1)).max()) + POLYLINE_SEARCH_SLACK_M
    near = tree.query_ball_point(points, np.sqrt(upper) + reach)
    counts = np.fromiter(map(len, near), dtype=int, count=len(points))
    if not counts.any():
        return upper
    i = np.repeat(np.arange(len(points)), counts)
    # Each point's run of pairs: reduceat's starts, a point without candidates (none: its
    # nearest midpoint's segment is one) given its neighbour's, then left out.
    starts = np.minimum(np.cumsum(counts) - counts, len(i) - 1)
    j = np.fromiter(itertools.chain.from_iterable(near), dtype=int, count=int(counts.sum()))
    least = np.minimum.reduceat(_squared_distance(points[i], a[j], ab[j], length2[j]), starts)
    return np.where(counts > 0, np.minimum(upper, least), upper)


def densified(path: np.ndarray, spacing_m: float = DENSE_SPACING_M) -> np.ndarray:
    """The polyline resampled along its arc length with at most ``spacing_m`` between points."""
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    return by_arc_length(path, max(2, int(np.ceil(length / spacing_m)) + 1))


def hausdorff_m(p: np.ndarray, q: np.ndarray) -> float:
    """Hausdorff distance between two polylines (m): the largest distance from a point of
    either to the other, i.e. how far apart the two paths are in space (timing aside).
    Both are densified to DENSE_SPACING_M, so the value is within half that spacing."""
    from scipy.spatial import cKDTree

    dp, dq = densified(p), densified(q)
    return float(max(cKDTree(dq).query(dp)[0].max(), cKDTree(dp).query(dq)[0].max()))


def path_change_mm(paths: dict) -> float:
    """The largest Hausdorff distance between two of the paths (mm)."""
    return max(
        (1e3 * hausdorff_m(paths[x], paths[y]) for x, y in itertools.combinations(paths, 2)),
        default=0.0,
    )


def by_arc_length(path: np.ndarray, n: int) -> np.ndarray:
    """The path resampled at ``n`` points equally spaced along its arc length."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    if s[-1] <= 0.0:
        return np.repeat(path[:1], n, axis=0)
    u = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(u, s, path[:, k]) for k in range(3)], -1)


def line_deviation_mm(path: np.ndarray, p0, p1, n: int) -> tuple[float, float]:
    """(max, RMS over arc length) distance of the path from the segment p0-p1, mm."""
    d = point_to_polyline_m(by_arc_length(path, n), np.stack([p0, p1]))
    return 1e3 * float(d.max()), 1e3 * float(np.sqrt(np.mean(d * d)))


def move_task(task: Task, names, settle_s: float | None) -> Task:
    """The two-set-point task of one move, dwelling ``settle_s`` at its end."""
    sp = {s.name: s for s in task.setpoints}
    a, b = (sp[n] for n in names)
    if settle_s is not None:
        b = replace(b, dwell_s=float(settle_s))
    return Task(name=f"{a.name}->{b.name}", setpoints=(a, b), cyclic=False)


def waist_scaled(design, k: float):
    """The design whose waist drive is k times as fast (speed x k, acceleration x k^2)."""
    w = design.drives.waist
    w = replace(
        w,
        speed_limit_rad_per_s=w.speed_limit_rad_per_s * k,
        acceleration_limit_rad_per_s2=w.acceleration_limit_rad_per_s2 * k * k,
    )
    return replace(design, drives=replace(design.drives, waist=w))


def reference_path(design, trajectory, period_s: float = 0.002) -> np.ndarray:
    """The planned tool path (n, 3), m: the trajectory sampled every ``period_s`` s."""
    t = np.arange(0.0, trajectory.duration_s + period_s, period_s)
    return tool_position(design, trajectory.sample(t)[0])


def per_joint_gains(design, trajectory, w: tuple[float, float, float], zeta: float = 1.0):
    """ControllerSettings with bandwidth w_i (rad/s) on drive i, as fixed gains by the
    controllers' own rule (models/controllers.servo_gains: Kp = M_y,ii w_i^2 in N m/rad,
    Kd = 2 z w_i M_y,ii in N m s/rad) on the nominal inertia M_y (kg m^2)."""
    m_y = build_controller_model(
        design, ControllerSettings(), q_nominal=trajectory.q_start
    ).nominal_inertia_kg_m2
    per_drive = ControllerSettings(bandwidth_rad_per_s=tuple(map(float, w)), damping_ratio=zeta)
    kp, kd = servo_gains(m_y, per_drive)
    return ControllerSettings(
        kp_N_m_per_rad=tuple(float(k) for k in kp),
        kd_N_m_s_per_rad=tuple(float(k) for k in kd),
    )


def uniform_gain(g: float) -> ControllerSettings:
    """The controllers' own tuning at servo bandwidth ``g`` (rad/s)."""
    return ControllerSettings(bandwidth_rad_per_s=g)
