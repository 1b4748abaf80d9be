"""The plant's fixed-step integration compiled with numba: integrate.py's loop, fused.

The batch engine spends most of its time in ``integrate``: 3 right-hand sides per step,
each some 40 numpy operations on (n,) arrays, so for a few hundred runs numpy's per-call
overhead, not arithmetic, sets the pace (`make bench`).  This kernel does the same
arithmetic in one compiled loop over runs, stages and substeps: the closed form of
models/batch/arm.py (``ArmDynamics._terms`` and ``forward_dynamics``, term for term and in
the same order), the Runge-Kutta tableau of integrate.py (zero weights skipped, as there)
and the energy meter's two integrals.  Only the elementary functions may differ from
numpy's (to an ulp; here q and v come out bitwise equal, the meter within 1e-18 J):
tests/test_models/test_batch_kernel.py holds the two paths to 1e-12 over a step and to
1e-9 over whole closed-loop runs.

Compiled on first use and cached beside this file (``cache=True``), so a process pays the
compilation (a few seconds) once per machine.
"""

from __future__ import annotations

import weakref

import numpy as np
from numba import njit

from models.batch.arm import ArmDynamics

#: ArmDynamics' scalar coefficients in the kernel's column order.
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


#: Packed coefficients per batched plant (the engine integrates one plant object per step
#: until it drops ended runs).
_PACKED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
#: Dense tableaus by scheme name.
_DENSE: dict[str, tuple[np.ndarray, np.ndarray]] = {}


def integrate_compiled(plant: ArmDynamics, q, v, tau, h, *, scheme: str, substeps: int, work):
    """integrate.py's ``integrate`` through the kernel: new arrays (q, v, work)."""
    from models.batch.integrate import TABLEAUS, dense, integrate

    n = np.shape(q)[0]
    runs = np.shape(plant.damping_N_m_s_per_rad)
    if len(runs) != 2:  # one design broadcast over the states: numpy's path does that
        return integrate(
            plant, q, v, tau, h, scheme=scheme, substeps=substeps, work=work, compiled=False
        )
    if runs[0] != n or np.shape(tau)[0] != n or np.shape(h)[0] != n:
        raise ValueError(f"a plant of {runs[0]} runs, states of {n}: one plant per run")
    if plant not in _PACKED:
        _PACKED[plant] = packed(plant)
    if scheme not in _DENSE:
        _DENSE[scheme] = dense(TABLEAUS[scheme])
    coef, friction = _PACKED[plant]
    a, b = _DENSE[scheme]
    q = np.array(q, dtype=float, order="C")
    v = np.array(v, dtype=float, order="C")
    meter = np.zeros((0, 2)) if work is None else np.array(work, dtype=float, order="C")
    tau = np.ascontiguousarray(tau, dtype=float)
    h = np.ascontiguousarray(h, dtype=float)
    integrate_kernel(coef, friction, q, v, tau, h, a, b, int(substeps), meter)
    return q, v, (None if work is None else meter)


def packed(plant: ArmDynamics) -> tuple[np.ndarray, np.ndarray]:
    """The plant's coefficients as arrays the kernel reads: (n, 12) in ``COEFFICIENTS``'
    order and the friction (n, 9): D, tau_c, v_s per joint."""
    n = np.shape(plant.damping_N_m_s_per_rad)[0]
    coef = np.empty((n, len(COEFFICIENTS)))
    for j, name in enumerate(COEFFICIENTS):
        coef[:, j] = getattr(plant, name)
    friction = np.concatenate(
        [
            np.asarray(plant.damping_N_m_s_per_rad, float),
            np.asarray(plant.coulomb_N_m, float),
            np.asarray(plant.coulomb_smoothing_speed_rad_per_s, float),
        ],
        axis=-1,
    )
    return coef, np.ascontiguousarray(friction)


@njit(cache=True)
def _friction(f, j, w):
    """D w + tau_c tanh(w / v_s) of joint j (ArmDynamics.friction)."""
    return f[j] * w + f[3 + j] * np.tanh(w / f[6 + j])


@njit(cache=True)
def _accelerations(c, f, q, v, tau, out):
    """vdot = M^-1 (tau - C v - G - friction) of one run into ``out`` (3,): ArmDynamics
    ``_terms`` and ``forward_dynamics`` term for term."""
    s2, c2, s3, c3 = np.sin(q[1]), np.cos(q[1]), np.sin(q[2]), np.cos(q[2])
    w1, w2, w3 = v[0], v[1], v[2]
    sp, cp = s2 * c3 + c2 * s3, c2 * c3 - s2 * s3
    m11 = c[0] + (c[1] * sp + c[4]) * sp + (c[2] * c2 + c[3]) * c2 + c[5] * c2 * sp
    ks3 = c[9] * s3
    shared = (2.0 * c[1] * sp + c[4]) * cp
    d3 = shared + c[5] * c2 * cp
    d2 = shared - (2.0 * c[2] * c2 + c[3]) * s2 + c[5] * (c2 * cp - s2 * sp)
    kc3 = c[9] * c3
    g_sp = c[11] * sp
    f1, f2, f3 = _friction(f, 0, w1), _friction(f, 1, w2), _friction(f, 2, w3)
    half_w1_sq = 0.5 * w1 * w1
    h1 = w1 * (d2 * w2 + d3 * w3) + f1
    h2 = kc3 * (2.0 * w2 + w3) * w3 - d2 * half_w1_sq + c[10] * c2 + g_sp + f2
    h3 = -kc3 * w2 * w2 - d3 * half_w1_sq + g_sp + f3
    m22, m23, m33 = c[6] + 2.0 * ks3, c[7] + ks3, c[8]
    r2, r3 = tau[1] - h2, tau[2] - h3
    det = m22 * m33 - m23 * m23
    out[0] = (tau[0] - h1) / m11
    out[1] = (m33 * r2 - m23 * r3) / det
    out[2] = (m22 * r3 - m23 * r2) / det


@njit(cache=True)
def integrate_kernel(coef, friction, q, v, tau, h, a, b, substeps, work):
    """``substeps`` steps of the tableau (a, b) for every run, in place on q, v (n, 3) and,
    when ``work`` has rows, the meter's (actuator work, friction loss) (n, 2)."""
    n, stages = q.shape[0], b.shape[0]
    metered = work.shape[0] == n
    kq = np.empty((stages, 3))
    kv = np.empty((stages, 3))
    qi = np.empty(3)
    vi = np.empty(3)
    for r in range(n):
        dt = h[r] / substeps
        c, f, t = coef[r], friction[r], tau[r]
        for _ in range(substeps):
            for i in range(stages):
                for k in range(3):
                    vi[k] = v[r, k]
                    qi[k] = q[r, k]
                for j in range(i):
                    if a[i, j] != 0.0:
                        for k in range(3):
                            vi[k] = vi[k] + (a[i, j] * dt) * kv[j, k]
                            qi[k] = qi[k] + (a[i, j] * dt) * kq[j, k]
                _accelerations(c, f, qi, vi, t, kv[i])
                for k in range(3):
                    kq[i, k] = vi[k]
            for j in range(stages):
                if b[j] != 0.0:
                    if metered:
                        w = kq[j]
                        power = t[0] * w[0] + t[1] * w[1] + t[2] * w[2]
                        loss = (
                            w[0] * _friction(f, 0, w[0])
                            + w[1] * _friction(f, 1, w[1])
                            + w[2] * _friction(f, 2, w[2])
                        )
                        work[r, 0] = work[r, 0] + (b[j] * dt) * power
                        work[r, 1] = work[r, 1] + (b[j] * dt) * loss
                    for k in range(3):
                        q[r, k] = q[r, k] + (b[j] * dt) * kq[j, k]
                        v[r, k] = v[r, k] + (b[j] * dt) * kv[j, k]
