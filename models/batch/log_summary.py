"""What the compiled loop folds at the log's samples, so that a study's run needs no log.

models/batch/loop.py calls ``fold_log_sample`` at each log sample of a run (the samples
the log holds, t_s = s * log period) and ``close_log_summary`` when the run ends; they
fold into the run's accumulators (models/run_summary.py's columns from ``LOG_SPEED``)
what the metrics otherwise read of the log, each from the same per-sample formula
(models/batch/scalar.py, models/settling.py):

* the peak drive speeds |y'| and the first sample that breaks a drive limit (its time,
  u and v: models/drive_limits.first_violation recomputes its verdict from them);
* the payload's deflection of the tool (scalar.payload_deflection) and the total error
  |e + d| (optimisation/metrics/structure.py);
* the tool error over each set-point's settling window (sum, min, max, count), the error
  from the pose's sines and cosines the loop took for the sample (its ``_pose``) and the
  reference's taken once per trajectory (``reference_angles``), and returned to the
  loop's summary and watchdog;
* the coupling along the motion (optimisation/metrics/coupling.py): |C v|^2, the waist
  rate's torque B^-1 (C v - C v'), and M vdot with vdot numpy's ``np.gradient`` of the
  samples' v (second-order central differences inside, one-sided at the ends: a ring of
  the last two samples' v and the last M, the last sample's closed at the run's end);
* inverse dynamics along the reference at the samples (the ``reference_*`` metrics).
"""

from __future__ import annotations

import math

import numpy as np

from models import run_summary as col
from models.batch import scalar
from models.batch.compiled import called, inlined, ir_inlined, runtime
from models.batch.kernel import _mass_and_bias, joint_frictions

_inverse = inlined(scalar.inverse)
_tool_offset = inlined(scalar.tool_offset)
_envelope_bounds = ir_inlined(scalar.envelope_bounds)
_deflection = inlined(scalar.payload_deflection)
_torque_demand = ir_inlined(scalar.torque_demand)
_breaks_limits = inlined(scalar.breaks_limits)

_LOG_SPEED, _VIOLATION_T, _VIOLATION_U, _VIOLATION_V = (
    col.LOG_SPEED,
    col.VIOLATION_T,
    col.VIOLATION_U,
    col.VIOLATION_V,
)
_DEFLECTION, _TOTAL_ERROR, _CV2, _MA2 = col.DEFLECTION, col.TOTAL_ERROR, col.CV2, col.MA2
_WAIST_DELTA, _WAIST_INERTIAL = col.WAIST_DELTA, col.WAIST_INERTIAL
_RING_M, _RING_V, _RING_V2, _LOG_COUNT = col.RING_M, col.RING_V, col.RING_V2, col.LOG_COUNT
_REF_TORQUE, _REF_TOTAL_POWER, _REF_SUPPLY, _REF_WORK, _REF_LAST_P = (
    col.REF_TORQUE,
    col.REF_TOTAL_POWER,
    col.REF_SUPPLY,
    col.REF_WORK,
    col.REF_LAST_P,
)
_S_SUM, _S_MIN, _S_MAX, _S_COUNT = col.SETTLE_SUM, col.SETTLE_MIN, col.SETTLE_MAX, col.SETTLE_COUNT

#: The pose's functions the fold reads, in the order of the loop's ``_pose`` (which takes
#: them once per sample for every test): cos, sin of theta1, theta2 and theta3, then sin,
#: cos of phi = theta2 + theta3.
ANGLES = 8

#: Columns of a run's deflection constants (``deflection_inputs``): scalar.payload_deflection's
#: (P, l2, l3, le, E I2, E I3), then 1 with tube links, 0 without.
DEFLECTION_WIDTH = 7


@inlined
def _select(condition, a, b):
    """``a`` where ``condition``, else ``b`` (np.where of one value)."""
    return a if condition else b


@inlined
def available_torque(u_i, w, envelope, i, active):
    """TorqueEnvelope.available_N_m of drive i: the torque (N m) its envelope gives in the
    direction of u_i at its speed w (rad/s, y' = B^T v); ``envelope`` (3, 3) rows: limit,
    corner speed, slope."""
    limit = envelope[0, i]
    lo, hi = -limit, limit
    if active:
        lo, hi = _envelope_bounds(limit, envelope[1, i], envelope[2, i], w, max, min)
    return hi if u_i >= 0.0 else -lo


@inlined
def _limits(acc, t, u, v, B, envelope, active, speed, tolerance):
    """The sample's drive speeds into their peaks, and the sample itself (t, u, v) if it
    is the run's first to break a drive limit (scalar.breaks_limits)."""
    broken = False
    for i in range(3):
        w = B[0, i] * v[0] + B[1, i] * v[1] + B[2, i] * v[2]  # y' = B^T v
        acc[_LOG_SPEED + i] = max(acc[_LOG_SPEED + i], abs(w))
        available = available_torque(u[i], w, envelope, i, active)
        torque = _torque_demand(abs(u[i]), available, _select, math.inf)
        broken = broken or _breaks_limits(torque, abs(w) / speed[i], tolerance)
    if broken and acc[_VIOLATION_T] < 0.0:
        acc[_VIOLATION_T] = t
        for i in range(3):
            acc[_VIOLATION_U + i] = u[i]
            acc[_VIOLATION_V + i] = v[i]


@inlined
def _tool(acc, settle, s, tq, tr, lengths, deflect, windows):
    """The tool error e = p(q) - p(q_ref) at sample s (``ANGLES`` of q and q_ref: tq, tr)
    into the settling windows it falls in, and with the payload's deflection d into the
    peaks of |d| and |e + d|: returns |e| (m), which the loop's summary folds into its max
    and RMS sum as at every other sample."""
    l1, l2, l3 = lengths[0], lengths[1], lengths[2]
    c1, s1, c2, s2, sp, cp = tq[0], tq[1], tq[2], tq[3], tq[6], tq[7]
    a = _tool_offset(l1, l2, l3, c1, s1, c2, s2, sp, cp)
    b = _tool_offset(l1, l2, l3, tr[0], tr[1], tr[2], tr[3], tr[6], tr[7])
    e0, e1, e2 = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    error = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    for k in range(windows.shape[0]):
        if windows[k, 0] <= s < windows[k, 1]:
            settle[k, _S_SUM] += error
            settle[k, _S_MIN] = min(settle[k, _S_MIN], error)
            settle[k, _S_MAX] = max(settle[k, _S_MAX], error)
            settle[k, _S_COUNT] += 1.0
    if deflect[6] == 0.0:  # no tube links: the total error is the servo's alone
        acc[_DEFLECTION] = -1.0
        acc[_TOTAL_ERROR] = max(acc[_TOTAL_ERROR], error)
        return error
    c = deflect
    d = _deflection(c[0], c[1], c[2], c[3], c[4], c[5], c1, s1, c2, s2, sp, cp)
    size = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    t0, t1, t2 = e0 + d[0], e1 + d[1], e2 + d[2]
    acc[_DEFLECTION] = max(acc[_DEFLECTION], size)
    acc[_TOTAL_ERROR] = max(acc[_TOTAL_ERROR], math.sqrt(t0 * t0 + t1 * t1 + t2 * t2))
    return error


@inlined
def _motor(b_inv, x0, x1, x2, i):
    """Component i of B^-1 x."""
    return b_inv[i, 0] * x0 + b_inv[i, 1] * x1 + b_inv[i, 2] * x2


@inlined
def _inertial(acc, b_inv, a0, a1, a2):
    """M vdot of the ring's sample (its M) at acceleration a into |M vdot|^2 and the peak of
    |B^-1 M vdot| over the shoulder and elbow drives."""
    m11, m22, m23, m33 = acc[_RING_M], acc[_RING_M + 1], acc[_RING_M + 2], acc[_RING_M + 3]
    x0, x1, x2 = _inverse(m11, m22, m23, m33, 0.0, 0.0, 0.0, a0, a1, a2)
    acc[_MA2] += x0 * x0 + x1 * x1 + x2 * x2
    for i in (1, 2):
        acc[_WAIST_INERTIAL] = max(acc[_WAIST_INERTIAL], abs(_motor(b_inv, x0, x1, x2, i)))


@inlined
def _coupling(acc, s, period_s, tq, v, coef, b_inv):
    """The sample's C v and waist-rate torque (``ANGLES`` of q: tq), and M vdot of the
    sample before it (vdot np.gradient's: one-sided after the first sample, central after
    later ones)."""
    s2, c2, s3, c3 = tq[3], tq[2], tq[5], tq[4]
    m11, m22, m23, m33, h1, h2, h3 = _mass_and_bias(
        coef, s2, c2, s3, c3, v[0], v[1], v[2], 0.0, 0.0, 0.0
    )
    g = _mass_and_bias(coef, s2, c2, s3, c3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    still = _mass_and_bias(coef, s2, c2, s3, c3, 0.0, v[1], v[2], 0.0, 0.0, 0.0)
    cv0, cv1, cv2 = h1 - g[4], h2 - g[5], h3 - g[6]
    acc[_CV2] += cv0 * cv0 + cv1 * cv1 + cv2 * cv2
    d0, d1, d2 = h1 - still[4], h2 - still[5], h3 - still[6]  # C v - C v', v' = (0, v2, v3)
    for i in (1, 2):
        acc[_WAIST_DELTA] = max(acc[_WAIST_DELTA], abs(_motor(b_inv, d0, d1, d2, i)))
    r, r2 = _RING_V, _RING_V2
    if s == 1:
        dx = s * period_s - (s - 1) * period_s
        _inertial(
            acc, b_inv, (v[0] - acc[r]) / dx, (v[1] - acc[r + 1]) / dx, (v[2] - acc[r + 2]) / dx
        )
    elif s >= 2:  # np.gradient's second-order weights on uneven steps, as it takes them
        dx1 = (s - 1) * period_s - (s - 2) * period_s
        dx2 = s * period_s - (s - 1) * period_s
        ca = -dx2 / (dx1 * (dx1 + dx2))
        cb = (dx2 - dx1) / (dx1 * dx2)
        cc = dx1 / (dx2 * (dx1 + dx2))
        _inertial(
            acc,
            b_inv,
            ca * acc[r2] + cb * acc[r] + cc * v[0],
            ca * acc[r2 + 1] + cb * acc[r + 1] + cc * v[1],
            ca * acc[r2 + 2] + cb * acc[r + 2] + cc * v[2],
        )
    for i in range(3):
        acc[_RING_V2 + i] = acc[_RING_V + i]
        acc[_RING_V + i] = v[i]
    acc[_RING_M], acc[_RING_M + 1], acc[_RING_M + 2], acc[_RING_M + 3] = m11, m22, m23, m33


@inlined
def _reference(acc, ref, k, tr, B, b_inv, envelope, coef, friction):
    """Inverse dynamics of the arm along the reference at the sample (q_ref, v_ref, a_ref
    in row k of the trajectory's table ``ref``, ``ANGLES`` of q_ref: tr): u = B^-1 (M a +
    C v + G + friction) into its peaks, motoring and supply powers and positive work (the
    trapezoid rule)."""
    w1, w2, w3 = ref[k, 3], ref[k, 4], ref[k, 5]
    f1, f2, f3 = joint_frictions(friction, w1, w2, w3)
    s2, c2, s3, c3 = tr[3], tr[2], tr[5], tr[4]
    m11, m22, m23, m33, h1, h2, h3 = _mass_and_bias(coef, s2, c2, s3, c3, w1, w2, w3, f1, f2, f3)
    tau = _inverse(m11, m22, m23, m33, h1, h2, h3, ref[k, 6], ref[k, 7], ref[k, 8])
    total = 0.0
    supply = 0.0
    for i in range(3):
        u = _motor(b_inv, tau[0], tau[1], tau[2], i)
        y = B[0, i] * w1 + B[1, i] * w2 + B[2, i] * w3  # y' = B^T v_ref
        acc[_REF_TORQUE + i] = max(acc[_REF_TORQUE + i], abs(u))
        total += max(u * y, 0.0)
        supply += envelope[0, i] * abs(y)
    acc[_REF_TOTAL_POWER] = max(acc[_REF_TOTAL_POWER], total)
    acc[_REF_SUPPLY] = max(acc[_REF_SUPPLY], supply)
    return total


@inlined
def fold_log_sample(acc, settle, s, k, pose, v, u, ref, run, structure):
    """Log sample s (at t = s * log period, grid step k) of a run, held u, joint rates v,
    the ``ANGLES`` of its pose q (the loop's ``_pose``) and the trajectory's reference
    table ``ref`` (rows of q_ref, v_ref, a_ref), into its accumulators ``acc`` (WIDTH,) and
    settling windows ``settle`` (stops, SETTLE_WIDTH): returns the sample's tool error (m),
    which the loop's summary and watchdog read.  ``run`` is its (B, B^-1, envelope rows,
    envelope active, speed limits, deflection constants, settling windows (stops, 2) as
    [start, end) samples, log period s, ``ANGLES`` of the reference at each log sample
    (samples, 8), lengths, within_limits' tolerance), ``structure`` the loop's (bodies,
    plant coefficients, friction, ...)."""
    B, b_inv, envelope, active, speed, deflect, windows, period_s, angles = run[:9]
    lengths, tolerance = run[9], run[10]
    coef, friction = structure[1], structure[2]
    t = s * period_s
    _limits(acc, t, u, v, B, envelope, active, speed, tolerance)
    tr = angles[s]
    error = _tool(acc, settle, s, pose, tr, lengths, deflect, windows)
    _coupling(acc, s, period_s, pose, v, coef, b_inv)
    total = _reference(acc, ref, k, tr, B, b_inv, envelope, coef, friction)
    if s > 0:
        dt = t - (s - 1) * period_s
        acc[_REF_WORK] += dt * (acc[_REF_LAST_P] + total) / 2.0
    acc[_REF_LAST_P] = total
    acc[_LOG_COUNT] += 1.0
    return error


@called
def close_log_summary(acc, period_s, b_inv):
    """At the run's end: M vdot of its last sample, vdot one-sided (np.gradient's edge)."""
    n = int(acc[_LOG_COUNT])
    if n < 2:
        return
    dx = (n - 1) * period_s - (n - 2) * period_s
    r, r2 = _RING_V, _RING_V2
    _inertial(
        acc,
        b_inv,
        (acc[r] - acc[r2]) / dx,
        (acc[r + 1] - acc[r2 + 1]) / dx,
        (acc[r + 2] - acc[r2 + 2]) / dx,
    )


@inlined
def _tracked_deflection(acc, deflect, x):
    """The payload's deflection at a perfect-tracking sample (``x``: its cos, sin of
    theta1, theta2 and sin, cos of phi) into the peak of |d|, and of the total error |e + d|
    with e = 0 (the run is its reference); -1 and 0 without tube links."""
    if deflect[6] == 0.0:
        acc[_DEFLECTION] = -1.0
        acc[_TOTAL_ERROR] = max(acc[_TOTAL_ERROR], 0.0)
        return
    c = deflect
    d = _deflection(c[0], c[1], c[2], c[3], c[4], c[5], x[0], x[1], x[2], x[3], x[4], x[5])
    size = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    acc[_DEFLECTION] = max(acc[_DEFLECTION], size)
    acc[_TOTAL_ERROR] = max(acc[_TOTAL_ERROR], size)


@inlined
def _gradient(f, t, s, k, n, uniform, i):
    """np.gradient(f[:, i], t) of a run's n samples at its sample k (row s of f and t):
    one-sided at the ends, central inside (its uneven-step weights unless every step is
    the same, ``uniform``), as numpy takes them."""
    if k == 0:
        return (f[s + 1, i] - f[s, i]) / (t[s + 1] - t[s])
    if k == n - 1:
        return (f[s, i] - f[s - 1, i]) / (t[s] - t[s - 1])
    if uniform:
        return (f[s + 1, i] - f[s - 1, i]) / (2.0 * (t[s] - t[s - 1]))
    dx1, dx2 = t[s] - t[s - 1], t[s + 1] - t[s]
    ca = -dx2 / (dx1 * (dx1 + dx2))
    cb = (dx2 - dx1) / (dx1 * dx2)
    cc = dx1 / (dx2 * (dx1 + dx2))
    return ca * f[s - 1, i] + cb * f[s, i] + cc * f[s + 1, i]


@inlined
def _tracked_coupling(acc, coef, b_inv, x, v, a, t, s, k, n, uniform):
    """The coupling along a perfect-tracking run at its sample k (row s): |C v|^2, the
    waist rate's torque B^-1 (C v - C v') (v' = v with theta1' = 0) and the inertial
    B^-1 M a at the reference's acceleration a into their peaks over the shoulder and
    elbow drives, and |M vdot|^2 with vdot np.gradient of v (runs of 3 samples or more),
    as optimisation/metrics/coupling.py reads them of the series; ``coef`` the arm's
    coefficients with gravity's zeroed (its bias is then C v), ``x`` the pose's sin, cos
    of theta2 and theta3."""
    w1, w2, w3 = v[s, 0], v[s, 1], v[s, 2]
    m11, m22, m23, m33, h1, h2, h3 = _mass_and_bias(
        coef, x[0], x[1], x[2], x[3], w1, w2, w3, 0.0, 0.0, 0.0
    )
    still = _mass_and_bias(coef, x[0], x[1], x[2], x[3], 0.0, w2, w3, 0.0, 0.0, 0.0)
    acc[_CV2] += h1 * h1 + h2 * h2 + h3 * h3
    d0, d1, d2 = h1 - still[4], h2 - still[5], h3 - still[6]
    y = _inverse(m11, m22, m23, m33, 0.0, 0.0, 0.0, a[s, 0], a[s, 1], a[s, 2])
    for i in (1, 2):
        acc[_WAIST_DELTA] = max(acc[_WAIST_DELTA], abs(_motor(b_inv, d0, d1, d2, i)))
        acc[_WAIST_INERTIAL] = max(acc[_WAIST_INERTIAL], abs(_motor(b_inv, y[0], y[1], y[2], i)))
    if n >= 3:
        g0 = _gradient(v, t, s, k, n, uniform, runtime(0))
        g1 = _gradient(v, t, s, k, n, uniform, runtime(1))
        g2 = _gradient(v, t, s, k, n, uniform, runtime(2))
        z = _inverse(m11, m22, m23, m33, 0.0, 0.0, 0.0, g0, g1, g2)
        acc[_MA2] += z[0] * z[0] + z[1] * z[1] + z[2] * z[2]


@inlined
def _tracked_reference(acc, u, v, B, envelope, dt, first):
    """A perfect-tracking sample is its reference's: its own u (N m) and v into the
    reference's peak |u|, total and supply powers and positive work (the trapezoid rule,
    ``dt`` s since the sample before, none at the ``first``)."""
    total = 0.0
    supply = 0.0
    for i in range(3):
        y = B[0, i] * v[0] + B[1, i] * v[1] + B[2, i] * v[2]  # y' = B^T v
        acc[_REF_TORQUE + i] = max(acc[_REF_TORQUE + i], abs(u[i]))
        total += max(u[i] * y, 0.0)
        supply += envelope[0, i] * abs(y)
    acc[_REF_TOTAL_POWER] = max(acc[_REF_TOTAL_POWER], total)
    acc[_REF_SUPPLY] = max(acc[_REF_SUPPLY], supply)
    if not first:
        acc[_REF_WORK] += dt * (acc[_REF_LAST_P] + total) / 2.0
    acc[_REF_LAST_P] = total


@inlined
def fold_tracked_sample(acc, k, n, s, series, x, u, run, tolerance):
    """Sample k (row s of ``series`` = (t (N,), v, a (N, 3))) of a perfect-tracking run of
    n samples, motor torques u, into its accumulators' log columns (``acc``, WIDTH): its
    series is its log, so every sample is a log sample (models/batch/tracking.py).  ``x``
    the sample's cos, sin of theta1, sin, cos of theta2 and theta3, sin, cos of phi (the
    kernel's ``trig`` row); ``run`` = (B, B^-1, envelope rows, envelope active, speed
    limits (3,), deflection constants (DEFLECTION_WIDTH,), gravity-free coefficients (12,),
    whether the run's time steps are all equal)."""
    t, v, a = series
    B, b_inv, envelope, active, speed, deflect, coef, uniform = run
    _limits(acc, t[s], u, v[s], B, envelope, active, speed, tolerance)
    _tracked_deflection(acc, deflect, (x[0], x[1], x[3], x[2], x[6], x[7]))
    _tracked_coupling(acc, coef, b_inv, (x[2], x[3], x[4], x[5]), v, a, t, s, k, n, uniform)
    _tracked_reference(acc, u, v[s], B, envelope, t[s] - t[s - 1] if k > 0 else 0.0, k == 0)
    acc[_LOG_COUNT] += 1.0


def uniform_steps(t: np.ndarray) -> bool:
    """Whether the time steps of samples t are all equal, as np.gradient tests them."""
    steps = np.diff(t)
    return bool(steps.size > 0 and (steps == steps[0]).all())


def deflection_rows(arms) -> np.ndarray:
    """The deflection constants (n, DEFLECTION_WIDTH) of (design, payload kg) pairs
    (models/run_summary.deflection_constants; 1s and a 0 flag without tube links)."""
    out = np.ones((len(arms), DEFLECTION_WIDTH))
    for r, (design, payload_kg) in enumerate(arms):
        found = col.deflection_constants(design, payload_kg)
        if found is None:
            out[r, 6] = 0.0
        else:
            out[r, :6] = found
    return out


def reference_angles(table: np.ndarray, log_every: int) -> np.ndarray:
    """(trajectories, log samples, 8): ``ANGLES`` of q_ref at each log sample of the
    engine's reference table (grid steps, trajectories, 9), shared by a trajectory's runs."""
    q = np.swapaxes(table[::log_every, :, :3], 0, 1)
    phi = q[..., 1] + q[..., 2]
    parts = (np.cos(q[..., 0]), np.sin(q[..., 0]), np.cos(q[..., 1]), np.sin(q[..., 1]))
    parts += (np.cos(q[..., 2]), np.sin(q[..., 2]), np.sin(phi), np.cos(phi))
    return np.ascontiguousarray(np.stack(parts, -1))


def deflection_inputs(runs) -> np.ndarray:
    """Each run's deflection constants (n, DEFLECTION_WIDTH) from its design and payload
    (``deflection_rows``)."""
    return deflection_rows([(run.design, run.payload_kg) for run in runs])
