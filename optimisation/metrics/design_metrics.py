"""Metrics of the arm itself, with no run: masses, the third link's balance and the
static payload capacity, each of every arm the evaluation simulates (the design and each
plant error's) and reported as the worst of them (``arm_metric``)."""

from __future__ import annotations

import functools

import numpy as np
from numba import vectorize

from design.arm import ArmDesign
from design.mass_properties import (
    composite_third_link,
    total_moving_mass_kg,
)
from models.batch import scalar
from models.batch.compiled import called, inlined, kernel, runtime
from models.batch.kernel import _mass_and_bias
from models.plant import actuation_matrix
from optimisation.evaluation import Evaluation
from optimisation.metrics.registry import arm_metric, batched_arm_metric

#: Poses per axis of the (theta2, theta3) grid that payload_capacity_kg scans before it
#: refines each drive's worst pose (61 x 61: 4.5 deg steps on the Trallfa's elbow range).
CAPACITY_GRID = 61
#: Levels of the zoom that refines each drive's worst grid pose (payload_capacity).
ZOOM_LEVELS = 20


@arm_metric("total_moving_mass_kg", unit="kg")
def moving_mass(ev: Evaluation, arm: ArmDesign) -> float:
    """Links 2 and 3, counterweight and gripper, without payload (kg; the heaviest arm
    under plant errors)."""
    return total_moving_mass_kg(arm, payload_kg=0.0)


@arm_metric("link3_centroid_offset_m", unit="m", worst="abs")
def link3_centroid_offset(ev: Evaluation, arm: ArmDesign) -> float:
    """The composite third link's c3 without payload (m; 0: balanced, eqs. 13-15; under
    plant errors the least balanced arm's, the largest |c3|, its sign kept)."""
    return composite_third_link(arm, payload_kg=0.0).centroid_m


def static_motor_torques_N_m(design: ArmDesign, q) -> tuple[np.ndarray, np.ndarray]:
    """(u0, up), each (..., 3): the drives' static torques are u = u0 + m up for a payload
    of m kg at the tool point (N m and N m/kg).

    u = B^-1 G(q) (tau = B u; the parallelogram's shoulder motor holds T2s - T3s).
    G is the gravity table (T1s, T2s, T3s), Fig. 5 / section 4(a), with the gripper on and
    no payload for u0: the closed form's G (models/batch/scalar.py's ``mass_and_bias`` at
    rest, ArmDynamics' coefficients; equal to models/paper.py's static torques to 1e-9).
    A payload m at the tool distance l3 adds m to m3 and m l3 to m3 c3, so T2s and T3s are
    affine in m with slope Gp = g (0, l2 cos theta2 + l3 sin phi, l3 sin phi): the same G
    with g_c2 = g l2 and g_sp = g l3 (``_static_arrays``).
    """
    q = np.asarray(q, float)
    flat = q.reshape(-1, 3)
    coef, slope, b_inv = _static_arrays([design])
    u0, up = np.empty_like(flat), np.empty_like(flat)
    _static_kernel(coef[0], slope[0], b_inv[0], _c(flat), u0, up)
    return u0.reshape(q.shape), up.reshape(q.shape)


def _static_arrays(designs: list[ArmDesign]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per design the closed form's coefficients at no payload (n, 12), the payload's
    (the same with only g_c2 = g l2 and g_sp = g l3 per kg, the rest 0) and B^-1 (n, 3, 3),
    as the compiled static torques read them."""
    from models.batch.arm import ArmDynamics

    coef = np.array([ArmDynamics.of(d, payload_kg=0.0).coefficients() for d in designs], float)
    slope = np.zeros_like(coef)
    g = np.array([d.gravity_m_per_s2 for d in designs])
    slope[:, _G_C2] = g * np.array([d.link2.length_m for d in designs])
    slope[:, _G_SP] = g * np.array([d.gripper.tool_distance_m for d in designs])
    b_inv = np.stack([np.linalg.inv(actuation_matrix(d.elbow_actuation)) for d in designs])
    return _c(coef), _c(slope), _c(b_inv)


def _c(x) -> np.ndarray:
    return np.ascontiguousarray(x, float)


#: The columns of the gravity coefficients g_c2, g_sp in models/batch/scalar.py's
#: ``COEFFICIENTS``.
_G_C2, _G_SP = scalar.COEFFICIENTS.index("g_c2"), scalar.COEFFICIENTS.index("g_sp")


@called
def _static_pair(c, cp, bi, s2, c2, s3, c3, u0, up):
    """u0 = B^-1 G and up = B^-1 Gp (3,) into u0, up at the pose given by its sines and
    cosines: G is mass_and_bias' bias at rest, with the design's coefficients c and the
    payload's per kg cp."""
    g = _mass_and_bias(c, s2, c2, s3, c3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    gp = _mass_and_bias(cp, s2, c2, s3, c3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for i in range(3):
        u0[i] = bi[i, 0] * g[4] + bi[i, 1] * g[5] + bi[i, 2] * g[6]
        up[i] = bi[i, 0] * gp[4] + bi[i, 1] * gp[5] + bi[i, 2] * gp[6]


@kernel
def _static_kernel(c, cp, bi, q, u0, up):
    """``static_motor_torques_N_m`` of one design at poses q (n, 3) into u0, up (n, 3)."""
    for k in range(q.shape[0]):
        t2, t3 = q[k, 1], q[k, 2]
        _static_pair(c, cp, bi, np.sin(t2), np.cos(t2), np.sin(t3), np.cos(t3), u0[k], up[k])


def _payload_limit(u0, up, limit):
    """payload_limit_kg of one pose and drive (the formula, once: numba compiles it into the
    capacity search and into payload_limit_kg's ufunc)."""
    mag = abs(up)
    if abs(u0) <= limit:  # held at m = 0
        if mag > 0.0:
            return (limit - (1.0 if up > 0.0 else -1.0) * u0) / mag
        return np.inf
    if mag > 0.0:
        return (limit - abs(u0)) / mag
    return -np.inf


_limit = inlined(_payload_limit)


@functools.cache
def _limit_ufunc():
    """payload_limit_kg's ufunc, built at its first call: loading it from numba's cache
    sets up numba's CPU target, which a process that only reads the metric registry
    (`armopt validate`, a refused study) would otherwise pay for at import."""
    return vectorize(["float64(float64, float64, float64)"], cache=True)(_payload_limit)


def payload_limit_kg(u0: np.ndarray, up: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """Per pose and drive, the payload (kg) at which |u0 + m up| reaches the limit L.

    Held at m = 0 (|u0| <= L): m = (L - sign(up) u0) / |up| >= 0, every payload in [0, m]
    is held (|u0 + m up| is monotone on the way to the limit on up's side); +inf where
    the payload does not load that drive (up = 0).  Not held (|u0| > L, the gripper alone
    overloads the drive): m = (L - |u0|) / |up| < 0, whose size is the payload change that
    brings the drive back to its limit (removed from the tool where the payload loads
    the drive further, added where it unloads it); -inf where no payload can (up = 0).
    """
    with np.errstate(divide="ignore", invalid="ignore"):  # the compiled branches: flags only
        return _limit_ufunc()(
            np.asarray(u0, float), np.asarray(up, float), np.asarray(limit, float)
        )


def payload_capacity(
    design: ArmDesign, *, grid: int = CAPACITY_GRID, levels: int = ZOOM_LEVELS
) -> tuple[float, np.ndarray]:
    """(capacity in kg, the worst pose (theta1, theta2, theta3) in rad) of one design:
    ``payload_capacities`` of the batch of one."""
    value, pose = payload_capacities([design], grid=grid, levels=levels)
    return float(value[0]), pose[0]


def payload_capacities(
    designs: list[ArmDesign], *, grid: int = CAPACITY_GRID, levels: int = ZOOM_LEVELS
) -> tuple[np.ndarray, np.ndarray]:
    """(capacity in kg (n,), the worst pose (theta1, theta2, theta3) (n, 3) in rad) of each
    design, compiled (``_capacity_kernel``); see payload_capacity_kg.  theta1 changes no
    static torque, so it is 0.

    Each drive's payload limit is smooth in the pose wherever that drive is loaded, so
    its minimum over the box is an interior stationary point, a point of an edge or a
    corner, within a grid step of the drive's worst grid pose.  The refinement zooms on
    it: an 11 x 11 grid over +-2 steps about the best pose so far, clipped to the box
    (so edges and corners are sampled exactly), the step shrinking 0.4x per level;
    after 20 levels it is 1e-8 of the first grid's, and the value, quadratic near the
    minimum, is within rounding of it.  A drive whose grid minimum is not finite (no
    payload loads it) is not refined."""
    drives = [d.drives for d in designs]
    lo = np.array([[d.shoulder.position_min_rad, d.elbow.position_min_rad] for d in drives])
    hi = np.array([[d.shoulder.position_max_rad, d.elbow.position_max_rad] for d in drives])
    limits = np.array([[dr.torque_limit_N_m for dr in d.as_tuple()] for d in drives])
    value, pose = np.empty(len(designs)), np.zeros((len(designs), 3))
    arrays = (*_static_arrays(designs), _c(lo), _c(hi), _c(limits))
    _capacity_kernel(*arrays, int(grid), int(levels), value, pose)
    return value, pose


@called
def _worst_on_grid(c, cp, bi, limit, a, b, best, at, only):
    """Lower each drive's ``best`` (3,) payload limit, and its pose ``at`` (3, 2), by the
    grid a x b (theta2 x theta3, the first of equals in a-major order); ``only`` >= 0:
    that drive alone."""
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    u0, up = np.empty(3), np.empty(3)
    for i in range(a.size):
        for k in range(b.size):
            _static_pair(c, cp, bi, sa[i], ca[i], sb[k], cb[k], u0, up)
            for j in range(3):
                if only >= 0 and j != only:
                    continue
                m = _limit(u0[j], up[j], limit[j])
                if m < best[j]:
                    best[j], at[j, 0], at[j, 1] = m, a[i], b[k]


@kernel
def _capacity_kernel(coef, slope, b_inv, lo, hi, limits, grid, levels, value, pose):
    """payload_capacities' search, design by design: each drive's worst pose on the grid x
    grid box, then ``levels`` zooms of 11 x 11 about it; the capacity the least of the
    drives' (the first of equals), into value (n,) and pose (n, 3)."""
    for n in range(coef.shape[0]):
        c, cp, bi, limit = coef[n], slope[n], b_inv[n], limits[n]
        a, b = np.linspace(lo[n, 0], hi[n, 0], grid), np.linspace(lo[n, 1], hi[n, 1], grid)
        best, at = np.full(3, np.inf), np.empty((3, 2))
        at[:, 0], at[:, 1] = a[0], b[0]
        _worst_on_grid(c, cp, bi, limit, a, b, best, at, runtime(-1))
        for j in range(3):
            if not np.isfinite(best[j]):
                continue
            s0, s1 = (hi[n, 0] - lo[n, 0]) / (grid - 1), (hi[n, 1] - lo[n, 1]) / (grid - 1)
            for _ in range(levels):
                near_a = np.linspace(
                    max(lo[n, 0], at[j, 0] - 2 * s0), min(hi[n, 0], at[j, 0] + 2 * s0), 11
                )
                near_b = np.linspace(
                    max(lo[n, 1], at[j, 1] - 2 * s1), min(hi[n, 1], at[j, 1] + 2 * s1), 11
                )
                _worst_on_grid(c, cp, bi, limit, near_a, near_b, best, at, j)
                s0, s1 = 0.4 * s0, 0.4 * s1
        value[n], pose[n, 1], pose[n, 2] = np.inf, a[0], b[0]
        for j in range(3):  # the first of equal drives
            if best[j] < value[n]:
                value[n], pose[n, 1], pose[n, 2] = best[j], at[j, 0], at[j, 1]


@batched_arm_metric("payload_capacity_kg", unit="kg", worst="min")
def payload_capacity_kg(arms: list[ArmDesign]) -> list[float | None]:
    """The largest payload at the tool point that every drive holds statically at every
    pose of the joints' ranges, with the gripper on (kg): the datasheet figure, as the
    Robotics Toolbox's ``payload_capacity``.

    Static drive torques are affine in the payload m: u(q, m) = B^-1 (G0(q) + m Gp(q)),
    G the gravity table T2s, T3s (Fig. 5, section 4(a)); per pose and drive the
    largest m with |u| <= torque limit is (L - sign(up) u0) / |up| (payload_limit_kg),
    and the capacity is the minimum over drives and poses.  The poses are the box of the
    shoulder and elbow drives' position ranges (theta2, theta3).  The minimum is found on
    a 61 x 61 grid, then refined per drive by zooming on that drive's worst grid pose
    (a local pattern search bounded by the box, see payload_capacity).  The reported pose
    is a real pose, so the value is never below the true minimum; it is the true minimum
    when the grid samples the worst pose's basin.
    0 kg: a drive is exactly at its limit with the gripper alone.  Negative: the gripper
    alone overloads a drive somewhere, by that many kg of payload at the tool (see
    payload_limit_kg).  None when no payload loads any drive (not a real arm).  Under
    plant errors the least capable arm's."""
    values, _ = payload_capacities(arms)
    return [float(v) if np.isfinite(v) else None for v in values]
