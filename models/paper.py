"""The paper's closed-form models (Hou, DeSilva and Wright 1980), in corrected form.

Every function takes the paper's symbols (``design.PaperParameters``) and
states as arrays whose last axis is the joint (theta1, theta2, theta3), so a
whole grid or trajectory is evaluated in one call.  Units: rad, rad/s,
rad/s^2, N m.  The misprints of the printed equations, and how each term
below was checked, are in ``docs/paper_errata.md``.

Two generalisations keep the closed form exact for real (non-slender)
links: J2 and J3, the inertias about the links' own centre lines, which the
paper's slender links do not have.  They only enter the waist terms, as
I1 -> I1 + J2 + J3, I2 -> I2 - J2 and I3 -> I3 - J3 (since
I cos^2 + J sin^2 = J + (I - J) cos^2).  With J2 = J3 = 0 every expression
is the paper's.

Equation of motion, in the form Drake uses: M(q) vdot + C(q, v) v + G(q) = T,
with G(q) = (T1s, T2s, T3s) the static holding torques of section 4(a).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property

import numpy as np

from design.mass_properties import PaperParameters


class _Trig:
    """The sines and cosines of theta2, theta3 and phi = theta2 + theta3 of states q
    (..., 3), each computed when a formula first reads it (the gravity terms read two of
    the six)."""

    def __init__(self, q: np.ndarray):
        self._t2, self._t3 = q[..., 1], q[..., 2]

    @cached_property
    def phi(self) -> np.ndarray:
        return self._t2 + self._t3

    @cached_property
    def s2(self) -> np.ndarray:
        return np.sin(self._t2)

    @cached_property
    def c2(self) -> np.ndarray:
        return np.cos(self._t2)

    @cached_property
    def s3(self) -> np.ndarray:
        return np.sin(self._t3)

    @cached_property
    def c3(self) -> np.ndarray:
        return np.cos(self._t3)

    @cached_property
    def sp(self) -> np.ndarray:  # sin(phi)
        return np.sin(self.phi)

    @cached_property
    def cp(self) -> np.ndarray:
        return np.cos(self.phi)


def _trig(q: np.ndarray) -> _Trig:
    return _Trig(np.asarray(q, dtype=float))


def waist_inertia(p: PaperParameters, q: np.ndarray) -> np.ndarray:
    """M11, the left-hand coefficient of eqs. (1), (4), (7), (10); kg m^2.

    I1 + m2 l1^2 + m3 l1^2 + I3 sin^2(phi) + (I2 + m3 l2^2) cos^2(theta2)
    + 2 l1 (m2 c2 + m3 l2) cos(theta2) + 2 m3 l1 c3 sin(phi)
    + 2 m3 l2 c3 cos(theta2) sin(phi).
    """
    return _waist_inertia(p, _trig(q))


def _waist_inertia(p: PaperParameters, t: _Trig) -> np.ndarray:
    """``waist_inertia`` from the state's sines and cosines."""
    i1, i2, i3 = p.I1 + p.J2 + p.J3, p.I2 - p.J2, p.I3 - p.J3
    return (
        i1
        + (p.m2 + p.m3) * p.l1**2
        + i3 * t.sp**2
        + (i2 + p.m3 * p.l2**2) * t.c2**2
        + 2.0 * p.l1 * (p.m2 * p.c2 + p.m3 * p.l2) * t.c2
        + 2.0 * p.m3 * p.l1 * p.c3 * t.sp
        + 2.0 * p.m3 * p.l2 * p.c3 * t.c2 * t.sp
    )


def _waist_inertia_derivatives(p: PaperParameters, t: _Trig) -> tuple[np.ndarray, np.ndarray]:
    """dM11/dtheta2 and dM11/dtheta3: the braces of eq. (1)'s velocity terms (with sign)."""
    i2, i3 = p.I2 - p.J2, p.I3 - p.J3
    m3c3 = p.m3 * p.c3
    d3 = 2.0 * m3c3 * (p.l1 + p.l2 * t.c2) * t.cp + 2.0 * i3 * t.sp * t.cp
    d2 = (
        -2.0 * (p.m2 * p.l1 * p.c2 + p.m3 * p.l1 * p.l2 + (i2 + p.m3 * p.l2**2) * t.c2) * t.s2
        + 2.0 * m3c3 * p.l2 * (t.c2 * t.cp - t.s2 * t.sp)
        + 2.0 * (m3c3 * p.l1 + i3 * t.sp) * t.cp
    )
    return d2, d3


def arm_inertia(p: PaperParameters, q: np.ndarray) -> np.ndarray:
    """The (theta2, theta3) block of the mass matrix, shape (..., 2, 2); kg m^2.

    [[I2 + m3 l2^2 + I3 + 2 m3 l2 c3 sin(theta3), I3 + m3 l2 c3 sin(theta3)],
     [I3 + m3 l2 c3 sin(theta3),                  I3                       ]]
    Its determinant is the paper's (I2 + m3 l2^2) I3 - m3^2 l2^2 c3^2 sin^2(theta3).
    """
    t = _trig(q)
    b = p.m3 * p.l2 * p.c3 * t.s3
    a = p.I2 + p.m3 * p.l2**2
    i3 = np.full_like(b, p.I3)
    return np.stack([np.stack([a + i3 + 2.0 * b, i3 + b], -1), np.stack([i3 + b, i3], -1)], -2)


def mass_matrix(p: PaperParameters, q: np.ndarray) -> np.ndarray:
    """M(q), shape (..., 3, 3).  Block diagonal: the waist couples to the arm only
    through velocity terms (M12 = M13 = 0 for links in one vertical plane)."""
    q = np.asarray(q, dtype=float)
    out = np.zeros((*q.shape[:-1], 3, 3))
    out[..., 0, 0] = waist_inertia(p, q)
    out[..., 1:, 1:] = arm_inertia(p, q)
    return out


def bias(
    p: PaperParameters, q: np.ndarray, v: np.ndarray, *, waist_coupling: bool = True
) -> np.ndarray:
    """C(q, v) v, the Coriolis and centrifugal torques; N m.

    Waist: dM11/dtheta2 w1 w2 + dM11/dtheta3 w1 w3 (eq. 1).  Arm:
    -1/2 dM11/dtheta2 w1^2 + m3 l2 c3 cos(theta3) (2 w2 w3 + w3^2) and
    -1/2 dM11/dtheta3 w1^2 - m3 l2 c3 cos(theta3) w2^2.
    ``waist_coupling=False`` drops every term that needs the waist and the arm to
    move at once, the paper's decoupled schedule of section 4(b).
    """
    return _bias(p, _trig(q), v, waist_coupling=waist_coupling)


def _bias(p: PaperParameters, t: _Trig, v, *, waist_coupling: bool = True) -> np.ndarray:
    """``bias`` from the state's sines and cosines."""
    v = np.asarray(v, dtype=float)
    w1, w2, w3 = v[..., 0], v[..., 1], v[..., 2]
    d2, d3 = _waist_inertia_derivatives(p, t)
    k = p.m3 * p.l2 * p.c3 * t.c3
    on = 1.0 if waist_coupling else 0.0
    return np.stack(
        [
            on * (d2 * w1 * w2 + d3 * w1 * w3),
            -0.5 * d2 * w1**2 + k * (2.0 * w2 * w3 + w3**2),
            -0.5 * d3 * w1**2 - k * w2**2,
        ],
        -1,
    )


def static_torque(p: PaperParameters, q: np.ndarray) -> np.ndarray:
    """The gravity table of section 4(a): (T1s, T2s, T3s); N m.

    T1s = 0, T2s = m3 g (l2 cos theta2 + c3 sin phi) + m2 g c2 cos theta2,
    T3s = m3 c3 g sin phi: the torques that hold the arm still.
    """
    return _static_torque(p, _trig(q))


def trig(q) -> _Trig:
    """The sines and cosines of states q (..., 3) as the formulas here read them, each
    taken when first read and then kept: poses shared by many designs (a gravity table's
    grid) take theirs once."""
    return _trig(q)


def static_torques_at(p: PaperParameters, t: _Trig) -> tuple[np.ndarray, np.ndarray]:
    """(T2s, T3s) of ``static_torque`` at the poses of ``t`` (``trig``); N m."""
    t2s = p.m3 * p.g * (p.l2 * t.c2 + p.c3 * t.sp) + p.m2 * p.g * p.c2 * t.c2
    t3s = p.m3 * p.c3 * p.g * t.sp
    return t2s, t3s


def _static_torque(p: PaperParameters, t: _Trig) -> np.ndarray:
    """``static_torque`` (..., 3) from the state's sines and cosines (``trig``)."""
    t2s, t3s = static_torques_at(p, t)
    return np.stack([np.zeros_like(t2s), t2s, t3s], -1)


def inverse_dynamics(p: PaperParameters, q, v, vdot) -> np.ndarray:
    """T = M vdot + C v + G, the joint torques of eqs. (1)-(3); N m."""
    m = mass_matrix(p, q)
    return (
        np.einsum("...ij,...j->...i", m, np.asarray(vdot, float))
        + bias(p, q, v)
        + static_torque(p, q)
    )


def _solve(p: PaperParameters, t: _Trig, rhs: np.ndarray) -> np.ndarray:
    """Accelerations from M vdot = rhs in the paper's explicit form.

    theta1'' = rhs1 / M11 and, with D = (I2 + m3 l2^2) I3 - m3^2 l2^2 c3^2 sin^2(theta3),
    D theta2'' = I3 rhs2 - (I3 + m3 l2 c3 sin theta3) rhs3,
    D theta3'' = -(I3 + m3 l2 c3 sin theta3) rhs2
                 + (I2 + I3 + m3 l2^2 + 2 m3 l2 c3 sin theta3) rhs3.
    ``t``: the sines and cosines of the state, computed once per model call.
    """
    a = p.I2 + p.m3 * p.l2**2
    b = p.m3 * p.l2 * p.c3 * t.s3
    det = a * p.I3 - b**2
    r1, r2, r3 = rhs[..., 0], rhs[..., 1], rhs[..., 2]
    return np.stack(
        [
            r1 / _waist_inertia(p, t),
            (p.I3 * r2 - (p.I3 + b) * r3) / det,
            (-(p.I3 + b) * r2 + (a + p.I3 + 2.0 * b) * r3) / det,
        ],
        -1,
    )


def full_dynamics(p: PaperParameters, q, v, torque) -> np.ndarray:
    """Eqs. (1)-(3): accelerations under the total joint torques T; rad/s^2."""
    t = _trig(q)
    return _solve(p, t, np.asarray(torque, float) - _bias(p, t, v) - _static_torque(p, t))


def gravity_compensated_dynamics(p: PaperParameters, q, v, dynamic_torque) -> np.ndarray:
    """Eqs. (4)-(6): accelerations under the dynamic torques Td = T - Ts; rad/s^2."""
    t = _trig(q)
    return _solve(p, t, np.asarray(dynamic_torque, float) - _bias(p, t, v))


def decoupled_waist_dynamics(p: PaperParameters, q, v, dynamic_torque) -> np.ndarray:
    """Eqs. (7)-(9): as (4)-(6) with the waist never moving together with the arm.

    The terms in w1 w2, w1 w3 and, in the arm equations, w1^2 are dropped.  Exact
    while theta1' = 0 (the arm moving); while the waist turns alone (theta2' =
    theta3' = 0) only the waist equation (7) stays exact: the arm equations leave
    out the centrifugal torques -1/2 dM11/dtheta2 w1^2 and -1/2 dM11/dtheta3 w1^2
    that the servos hold the arm against (docs/paper_errata.md).
    """
    v = np.asarray(v, dtype=float)
    arm_only = v.copy()
    arm_only[..., 0] = 0.0
    t = _trig(q)
    rhs = np.asarray(dynamic_torque, float) - _bias(p, t, arm_only, waist_coupling=False)
    return _solve(p, t, rhs)


def reduced_dynamics(p: PaperParameters, q, x, dynamic_torque) -> np.ndarray:
    """Eqs. (10)-(12): decoupled waist in X1 = theta1', X2 = theta2', X3 = phi'.

    Returns (X1', X2', X3').  In (theta2, phi) coordinates the arm's inertia is
    [[I2 + m3 l2^2, m3 l2 c3 sin theta3], [m3 l2 c3 sin theta3, I3]], so with D as in _solve
    D X2' = I3 T2d - (I3 + m3 l2 c3 sin theta3) T3d - X2^2 m3^2 l2^2 c3^2 sin theta3 cos theta3
            - X3^2 m3 I3 l2 c3 cos theta3,
    D X3' = -m3 l2 c3 sin theta3 T2d + (I2 + m3 l2^2 + m3 l2 c3 sin theta3) T3d
            + X2^2 m3 l2 c3 (I2 + m3 l2^2) cos theta3 + X3^2 m3^2 l2^2 c3^2 sin theta3 cos theta3.
    """
    t = _trig(q)
    x = np.asarray(x, dtype=float)
    td = np.asarray(dynamic_torque, float)
    x2, x3 = x[..., 1], x[..., 2]
    a = p.I2 + p.m3 * p.l2**2
    k = p.m3 * p.l2 * p.c3
    det = a * p.I3 - (k * t.s3) ** 2
    t2d, t3d = td[..., 1], td[..., 2]
    x2dot = (
        p.I3 * t2d - (p.I3 + k * t.s3) * t3d - x2**2 * k**2 * t.s3 * t.c3 - x3**2 * k * p.I3 * t.c3
    ) / det
    x3dot = (
        -k * t.s3 * t2d + (a + k * t.s3) * t3d + x2**2 * k * a * t.c3 + x3**2 * k**2 * t.s3 * t.c3
    ) / det
    return np.stack([td[..., 0] / _waist_inertia(p, t), x2dot, x3dot], -1)


def balanced_dynamics(p: PaperParameters, q, v, dynamic_torque) -> np.ndarray:
    """Eqs. (13)-(15): the model with c3 = 0 (counterweighted third link).

    (I2 + m3 l2^2) theta2'' = T2d - T3d and
    (I2 + m3 l2^2) I3 theta3'' = -I3 T2d + (I2 + I3 + m3 l2^2) T3d: linear,
    decoupled in (theta2, phi) and constant.  The waist equation keeps its
    configuration-dependent inertia.  Evaluated for a design whose c3 is not
    zero, this is the balanced model's prediction for that design.
    """
    td = np.asarray(dynamic_torque, float)
    a = p.I2 + p.m3 * p.l2**2
    balanced_p = PaperParameters(**{**p.__dict__, "c3": 0.0})
    t2d, t3d = td[..., 1], td[..., 2]
    return np.stack(
        [
            td[..., 0] / waist_inertia(balanced_p, q),
            (t2d - t3d) / a,
            (-p.I3 * t2d + (a + p.I3) * t3d) / (a * p.I3),
        ],
        -1,
    )


#: The paper's models by name, each (params, q, v, torque) -> vdot.  The torque is the
#: total joint torque for ``full`` and the dynamic torque Td = T - Ts for the others
#: (``reduced`` takes and returns the X variables).
MODELS: dict[str, Callable[..., np.ndarray]] = {
    "full": full_dynamics,
    "gravity_compensated": gravity_compensated_dynamics,
    "decoupled_waist": decoupled_waist_dynamics,
    "reduced": reduced_dynamics,
    "balanced": balanced_dynamics,
}
