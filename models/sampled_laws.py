"""The laws of models/controllers.py for one state, in Python floats: what Drake's
SampledController runs at every controller sample.

For a 3-vector numpy's per-call overhead is several times the arithmetic, and a sampled
controller runs its law 500 times per simulated second, one state at a time.  Each law
here composes the same plain-scalar formulas of models/batch/scalar.py as its array twin
in models/controllers.py (which serves batches of models, ContinuousController and the
laws at rest), per actuated coordinate; the model dynamics are the same ``ArmDynamics``
on one state.  The 3-term sums of the coordinate changes (B^T x, B^-1 x) are taken left
to right, which numpy's einsum does not always do, so the two paths agree to rounding
(tests/test_models/test_sampled_laws.py holds them together).

A one-state law maps (x, ref, memory), lists of 6, 9 and k floats (the plant's state
(q, v), the reference (q_ref, v_ref, a_ref), the law's memory), to (u, rates): the motor
torques (3 floats, N m, before the envelope) and the memory's rate of change (k floats).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from models import floats
from models.batch import scalar

OneStateLaw = Callable[[list, list, list], tuple[list, list]]


def _rows(matrix: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(row) for row in np.asarray(matrix, float).tolist())


def _apply(rows, x) -> list[float]:
    """A x for A given by its rows (3 x 3 floats) and x 3 floats, summed left to right."""
    return [r[0] * x[0] + r[1] * x[1] + r[2] * x[2] for r in rows]


def _floats(x) -> tuple[float, ...]:
    return tuple(np.asarray(x, float).tolist())


@dataclass(frozen=True, eq=False)
class OneModel:
    """What the one-state laws read of a ControllerModel (models/controllers.py), as
    Python floats: B^T, B^-1 and B^-T by rows, the PD gains (actuated coordinates), the
    gravity table and the closed-form model dynamics."""

    bt: tuple
    b_inv: tuple
    b_inv_t: tuple
    kp: tuple[float, ...]
    kd: tuple[float, ...]
    gravity: object  # models/gravity_table.GravityTable
    dynamics: object  # models/batch/arm.ArmDynamics

    @classmethod
    def of(cls, model) -> OneModel:
        return cls(
            bt=_rows(np.asarray(model.B).T),
            b_inv=_rows(model.B_inv),
            b_inv_t=_rows(np.asarray(model.B_inv).T),
            kp=_floats(model.kp),
            kd=_floats(model.kd),
            gravity=model.gravity,
            dynamics=model.dynamics,
        )

    def actuated(self, x, ref) -> tuple[list[float], list[float]]:
        """e = B^T (q_ref - q), e' = B^T (v_ref - v)."""
        dq = [ref[0] - x[0], ref[1] - x[1], ref[2] - x[2]]
        dv = [ref[3] - x[3], ref[4] - x[4], ref[5] - x[5]]
        return _apply(self.bt, dq), _apply(self.bt, dv)

    def gravity_motor_torque(self, x) -> list[float]:
        """The gravity table's static torque as motor torques, B^-1 G_db(q)."""
        return _apply(self.b_inv, self.gravity.at_floats(x[1], x[2]))

    def to_motor(self, tau) -> list[float]:
        """Joint torques tau (N m, 3 floats) as motor torques, B^-1 tau."""
        return _apply(self.b_inv, tau)


def _clip_unit(x: float) -> float:
    """x clipped to [-1, 1], NaN kept (as numpy's clip)."""
    return floats.clip(x, -1.0, 1.0)


def pd_gravity_table(m: OneModel) -> OneStateLaw:
    """controllers.pd_gravity_table: u = Kp e + Kd e' + B^-1 G_db(q)."""

    def law(x, ref, memory):
        e, ed = m.actuated(x, ref)
        ff = m.gravity_motor_torque(x)
        return [scalar.pd(m.kp[i], m.kd[i], e[i], ed[i], ff[i]) for i in range(3)], memory

    return law


def computed_torque(m: OneModel, w, z: float) -> OneStateLaw:
    """controllers.computed_torque: B^-1 (M^(q) a_cmd + C^ v + G^ + D v) with a_cmd =
    a_ref + B^-T (w^2 e + 2 z w e') per drive."""
    w = _floats(w)

    def law(x, ref, memory):
        e, ed = m.actuated(x, ref)
        a_y = [scalar.computed_torque_acceleration(0.0, e[i], ed[i], w[i], z) for i in range(3)]
        back = _apply(m.b_inv_t, a_y)
        a_cmd = [ref[6] + back[0], ref[7] + back[1], ref[8] + back[2]]
        return m.to_motor(m.dynamics.inverse_dynamics_floats(x[:3], x[3:], a_cmd)), memory

    return law


def sliding_mode(m: OneModel, c, u1, u2, phi) -> OneStateLaw:
    """controllers.sliding_mode without the feed-forward: the paper's two regions with
    the gravity table."""
    c, u1, u2, phi = _floats(c), _floats(u1), _floats(u2), _floats(phi)

    def law(x, ref, memory):
        e, ed = m.actuated(x, ref)
        ff = m.gravity_motor_torque(x)
        u = []
        for i in range(3):
            w = -ed[i]
            signs = [_clip_unit(r) for r in scalar.sliding_ratios(e[i], w, c[i], phi[i])]
            u.append(scalar.sliding_torque(*signs, e[i], w, u1[i], u2[i], m.kp[i], m.kd[i], ff[i]))
        return u, memory

    return law


def slotine_li(m: OneModel, c, u1, phi) -> OneStateLaw:
    """controllers._slotine_li: u = u^ - U1 sat(S / (C phi)), with u^ the model's inverse
    dynamics at the reference rates (controllers.sliding_feedforward_torque)."""
    c, u1, phi = _floats(c), _floats(u1), _floats(phi)

    def per_drive(x):  # B^-T (C * B^T x)
        y = _apply(m.bt, x)
        return _apply(m.b_inv_t, [c[0] * y[0], c[1] * y[1], c[2] * y[2]])

    def law(x, ref, memory):
        e, ed = m.actuated(x, ref)
        dq = per_drive([ref[0] - x[0], ref[1] - x[1], ref[2] - x[2]])
        dv = per_drive([ref[3] - x[3], ref[4] - x[4], ref[5] - x[5]])
        v_r = [ref[3] + dq[0], ref[4] + dq[1], ref[5] + dq[2]]
        a_r = [ref[6] + dv[0], ref[7] + dv[1], ref[8] + dv[2]]
        tau = m.dynamics.inverse_dynamics_floats(x[:3], v_r, a_r, friction_rate=ref[3:6])
        ff = m.to_motor(tau)
        return [
            scalar.slotine_li_torque(
                _clip_unit(scalar.sliding_layer_ratio(e[i], -ed[i], c[i], phi[i])), u1[i], ff[i]
            )
            for i in range(3)
        ], memory

    return law


def mrac(m: OneModel, *, gain: float, k0, lam, scale: float, a0) -> OneStateLaw:
    """controllers.mrac: u = Kp e + Kd e' + Ka a_y + B^-1 G_db(q) with the adapted gains
    (memory: Kp, Kd, Ka), whose rates stop at the gains' bounds [0.1, 10] k0."""
    k0, lam, a0 = _floats(k0), _floats(lam), _floats(a0)
    lo = _floats(0.1 * np.asarray(k0))
    hi = _floats(10.0 * np.asarray(k0))

    def law(x, ref, memory):
        e, ed = m.actuated(x, ref)
        a_y = _apply(m.bt, ref[6:9])
        ff = m.gravity_motor_torque(x)
        u, rates = [], [0.0] * 9
        for i in range(3):
            kp, kd, ka = memory[i], memory[3 + i], memory[6 + i]
            u.append(scalar.mrac_torque(kp, kd, ka, e[i], ed[i], a_y[i], ff[i]))
            drive = scalar.mrac_rates(
                gain, k0[i], k0[3 + i], k0[6 + i], e[i], ed[i], a_y[i], lam[i], scale, a0[i]
            )
            for j, r in zip((i, 3 + i, 6 + i), drive):
                # Projection: a gain at its bound stops moving outward.
                stopped = (memory[j] <= lo[j] and r < 0) or (memory[j] >= hi[j] and r > 0)
                rates[j] = 0.0 if stopped else r
        return u, rates

    return law


def sample(
    law: OneStateLaw, bounds, period_s: float, x: list, ref: list, memory: list
) -> tuple[list, list]:
    """controllers.sample_law for one state in floats, before the envelope: the law's
    torque and the memory after a forward-Euler step over the period, clipped to
    ``bounds`` ((lowest, highest) lists, or None)."""
    u, rates = law(x, ref, memory)
    if memory:
        memory = [mi + period_s * r for mi, r in zip(memory, rates)]
        if bounds is not None:
            memory = [floats.clip(mi, lo, hi) for mi, lo, hi in zip(memory, *bounds)]
    return u, memory
