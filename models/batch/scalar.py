"""The closed form's arithmetic written once, as plain scalar expressions.

Every function here is ordinary arithmetic on its arguments (no numpy calls, no
branches on values), so the same source runs on Python floats, on numpy arrays (one
value per run: models/batch/arm.py's ``ArmDynamics``) and compiled by numba into the
batch engine's loops (models/batch/kernel.py, models/batch/loop.py wrap these functions
with ``njit``).  The elementary functions (sin, cos, tanh) are the caller's, passed in as
values: numpy's for arrays, math's for floats, numba's in the kernels.

The coefficients ``c`` are ArmDynamics' in ``COEFFICIENTS`` order, indexable (a tuple of
floats or arrays, or one run's row of the kernel's packed array).
"""

from __future__ import annotations

#: ArmDynamics' scalar coefficients in the order ``c`` holds them.
COEFFICIENTS = (
    "m11",
    "m11_sp2",
    "m11_c2c2",
    "m11_c2",
    "m11_sp",
    "m11_c2sp",
    "m22",
    "m23",
    "m33",
    "k3",
    "g_c2",
    "g_sp",
)


def friction(damping, coulomb, tanh_ratio, w):
    """D w + tau_c tanh(w / v_s) of one joint at rate w (rad/s), given tanh(w / v_s); N m
    (models/drives.py)."""
    return damping * w + coulomb * tanh_ratio


def mass_and_bias(c, s2, c2, s3, c3, w1, w2, w3, f1, f2, f3):
    """(M11, M22, M23, M33) in kg m^2 and (h1, h2, h3) = C v + G + friction in N m at the
    pose given by s2 = sin theta2, c2, s3, c3 and the rates w (rad/s), with the friction
    torques f (N m) already evaluated: the paper's eq. (1) regrouped (ArmDynamics' docstring
    gives the coefficients)."""
    sp, cp = s2 * c3 + c2 * s3, c2 * c3 - s2 * s3  # phi = theta2 + theta3
    m11 = c[0] + (c[1] * sp + c[4]) * sp + (c[2] * c2 + c[3]) * c2 + c[5] * c2 * sp
    ks3 = c[9] * s3
    # dM11/dtheta3 and dM11/dtheta2, the braces of the paper's eq. (1).
    shared = (2.0 * c[1] * sp + c[4]) * cp
    d3 = shared + c[5] * c2 * cp
    d2 = shared - (2.0 * c[2] * c2 + c[3]) * s2 + c[5] * (c2 * cp - s2 * sp)
    kc3 = c[9] * c3
    g_sp = c[11] * sp
    half_w1_sq = 0.5 * w1 * w1
    h1 = w1 * (d2 * w2 + d3 * w3) + f1
    h2 = kc3 * (2.0 * w2 + w3) * w3 - d2 * half_w1_sq + c[10] * c2 + g_sp + f2
    h3 = -kc3 * w2 * w2 - d3 * half_w1_sq + g_sp + f3
    return m11, c[6] + 2.0 * ks3, c[7] + ks3, c[8], h1, h2, h3


def solve(m11, m22, m23, m33, r1, r2, r3):
    """M^-1 r for the block-diagonal M (waist | shoulder, elbow): explicit."""
    det = m22 * m33 - m23 * m23
    return r1 / m11, (m33 * r2 - m23 * r3) / det, (m22 * r3 - m23 * r2) / det


def tool_offset(l1, l2, l3, c1, s1, c2, s2, s_phi, c_phi):
    """The tool point less the shoulder height (m) from the cosines and sines of theta1,
    theta2 and phi = theta2 + theta3 (models/kinematics.py's tool_position)."""
    r = l1 + l2 * c2 + l3 * s_phi
    return r * c1, r * s1, l2 * s2 - l3 * c_phi


def bilinear(u, w, t00, t10, t01, t11):
    """The bilinear blend of a cell's corner values (i,k) (i+1,k) (i,k+1) (i+1,k+1) at the
    fractions u, w of its two sides (models/gravity_table.py's interpolation)."""
    return (1 - u) * (1 - w) * t00 + u * (1 - w) * t10 + (1 - u) * w * t01 + u * w * t11


def pd(kp, kd, e, e_rate, feedforward):
    """Kp e + Kd e' + feedforward (N m): the PD servo of one actuated coordinate
    (models/controllers.py's pd_gravity_table, with the gravity table's torque)."""
    return kp * e + kd * e_rate + feedforward


def inverse(m11, m22, m23, m33, h1, h2, h3, a1, a2, a3):
    """M a + h for the block-diagonal M: the joint torques of inverse dynamics (N m)."""
    return m11 * a1 + h1, m22 * a2 + m23 * a3 + h2, m23 * a2 + m33 * a3 + h3


def computed_torque_acceleration(a_ref, q_err, v_err, w, z):
    """a_ref + w^2 e + 2 z w e': computed torque's commanded acceleration of one joint
    (rad/s^2) from the errors e = q_ref - q, e' = v_ref - v and the servo's w, z."""
    return a_ref + w**2 * q_err + 2.0 * z * w * v_err


def sliding_ratios(e, w, c, phi):
    """sliding_mode's arguments of its three smoothed signs for one actuated coordinate:
    (e S / (phi^2 C), e / phi, w / (phi C)) with S = -C e + w; each is clipped to [-1, 1]
    by the caller (models/controllers.py)."""
    s = -c * e + w
    return e * s / (phi * phi * c), e / phi, w / (phi * c)


def sliding_torque(region_sign, sign_e, sign_w, e, w, u1, u2, kp, kd, feedforward):
    """sliding_mode's torque from its smoothed signs: region 1's U1 sgn(e) - Kd w blended
    with region 2's U2 sgn(w) + Kp e by the region sign, plus the feedforward (N m)."""
    region1 = 0.5 * (1.0 + region_sign)
    law1 = u1 * sign_e + -kd * w
    law2 = u2 * sign_w + kp * e
    return region1 * law1 + (1.0 - region1) * law2 + feedforward


def sliding_layer_ratio(e, w, c, phi):
    """S / (C phi) with S = -C e + w (= q~' + lambda q~ of Slotine and Li): the argument of
    the feed-forward law's smoothed sign, clipped to [-1, 1] by the caller, for a layer of
    phi (rad) in e, i.e. C phi (rad/s) in S."""
    return (-c * e + w) / (c * phi)


def slotine_li_torque(sat_ratio, u1, model_torque):
    """u = u^ - U1 sat(S / (C phi)) of one actuated coordinate (N m): the model's own
    torque u^ at the reference rates less the switching term (Slotine and Li 1991, eq. 7.19
    with the boundary layer of sec. 7.2)."""
    return model_torque - u1 * sat_ratio


def mrac_torque(kp, kd, ka, e, e_rate, a_y, feedforward):
    """MRAC's torque Kp e + Kd e' + Ka a_ref + feedforward of one actuated coordinate (N m)."""
    return kp * e + kd * e_rate + ka * a_y + feedforward


def mrac_rates(gain, kp0, kd0, ka0, e, e_rate, a_y, lam, scale, a0):
    """MRAC's gain rates (Kp', Kd', Ka') of one actuated coordinate by steepest descent on
    s = e' + lam e, before the projection at the gains' bounds (models/controllers.py)."""
    s = e_rate + lam * e
    return (
        gain * kp0 * s * e / (lam * scale**2),
        gain * kd0 * s * e_rate / (lam * scale) ** 2,
        gain * ka0 * s * a_y / (lam * scale * a0),
    )


def envelope_bounds(limit, corner, slope, w, maximum, minimum):
    """(lowest, highest) motor torque (N m) of one drive turning at w (its actuated
    coordinate's speed, rad/s) under its torque-speed envelope: the torque limit, less when
    driving above the corner speed, linear to 0 at the no-load speed (``slope`` = 1 /
    (no-load - corner) per rad/s, 0 without an envelope); models/drives.py's
    ``TorqueEnvelope``.  Driving is u w > 0, so only the bound on w's side is lowered.
    ``maximum``, ``minimum`` are the caller's (numpy's, or max and min)."""
    hi = limit * minimum(maximum(1.0 - maximum(w - corner, 0.0) * slope, 0.0), 1.0)
    lo = -limit * minimum(maximum(1.0 - maximum(-w - corner, 0.0) * slope, 0.0), 1.0)
    return lo, hi


def below_envelope(u, available, tolerance):
    """Whether a motor torque u (N m) stays below what its envelope gives, |u| <
    available (1 - tolerance): within_limits' torque test (models/drive_limits.py), on
    arrays or, compiled into the loop, one drive's sample (a drive held at its limit is
    saturated)."""
    return abs(u) < available * (1.0 - tolerance)


#: The watchdog's outcomes (models/batch/watchdog.py): finished, or the first test failed;
#: SATURATED: the compiled loop's stop at a drive's envelope (``stop_at_saturation``);
#: LATE: its stop at the wall-clock budget (``max_wall_time_s``).
FINISHED, NON_FINITE, TOO_FAST, STRAYED, SATURATED, LATE = 0, 1, 2, 3, 4, 5


def watchdog_status(finite, w1, w2, w3, s1, s2, s3, error_m, watched, factor, max_error_m):
    """The watchdog's first failing test of one state as a code (``FINISHED`` when none):
    not ``finite`` (q and v), a joint rate |w_i| over ``factor`` times its speed limit
    s_i (rad/s), or the tool ``error_m`` over ``max_error_m`` (m) where the tool is
    ``watched`` (models/simulation.py's ``Watchdog``, in its order).  Flags are 0/1 (or
    bools, or bool arrays)."""
    too_fast = (abs(w1) > factor * s1) + (abs(w2) > factor * s2) + (abs(w3) > factor * s3) > 0
    strayed = (error_m > max_error_m) * watched
    failed = too_fast * TOO_FAST + (1 - too_fast) * strayed * STRAYED
    return (1 - finite) * NON_FINITE + finite * failed


def distance(a, b, sqrt):
    """|a - b| of two 3-vectors given as triples (m); ``sqrt`` the caller's."""
    d0, d1, d2 = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return sqrt(d0 * d0 + d1 * d1 + d2 * d2)


def payload_deflection(p, l2, l3, le, ei2, ei3, c1, s1, c2, s2, s_phi, c_phi):
    """The tool point's deflection (m, world frame) from the payload's weight p (N)
    bending tube links 2 and 3 (flexural rigidities ei2, ei3, N m^2) at the pose given by
    the cosines and sines of theta1, theta2 and phi: cantilever formulas in the arm's
    (r, z) plane (optimisation/metrics/structure.py's payload_deflection_m), link 3's
    tube ending at le <= l3 with a rigid extension to the tool."""
    reach = le**3 / 3.0 + (l3 - le) * le**2 + (l3 - le) ** 2 * le
    # Link 3 along (sin phi, -cos phi), its bending normal (-cos phi, -sin phi): gravity
    # along it is P sin phi.
    delta3 = p * s_phi * reach / ei3
    # Link 2 along (cos t2, sin t2), normal (sin t2, -cos t2): gravity along it P cos t2,
    # with link 3's moment P l3 sin phi at its tip.
    moment = p * l3 * s_phi
    f_perp = p * c2
    delta2 = f_perp * l2**3 / (3.0 * ei2) + moment * l2**2 / (2.0 * ei2)
    rot2 = f_perp * l2**2 / (2.0 * ei2) + moment * l2 / ei2  # clockwise in (r, z)
    # The clockwise rotation rot2 swings the arm l3 (sin phi, -cos phi) by rot2 (-cos, -sin).
    r = delta3 * -c_phi + delta2 * s2 + rot2 * (-l3 * c_phi)
    z = delta3 * -s_phi + delta2 * -c2 + rot2 * (-l3 * s_phi)
    return r * c1, r * s1, z


def torque_demand(u_abs, available, where, inf):
    """|u| over the torque ``available`` from the envelope at that speed (both N m): 0 for
    no torque where none is available, ``inf`` for some; ``where`` is the caller's
    (numpy's, or a scalar select) (models/drive_limits.py)."""
    some = available > 0.0
    return where(some, u_abs / where(some, available, 1.0), where(u_abs == 0.0, 0.0, inf))


def breaks_limits(torque_ratio, speed_ratio, tolerance):
    """Whether a drive's sample breaks a limit of within_limits: its torque at or above
    what the envelope gives (``torque_demand`` >= 1 - tolerance) or its speed over the
    limit (|y'| / limit > 1 + tolerance); 0/1 or bool arrays."""
    return (torque_ratio >= 1.0 - tolerance) + (speed_ratio > 1.0 + tolerance) > 0
