"""The plant's fixed-step step compiled with numba, for the compiled loop (loop.py).

``step_run`` advances one run over a grid step in scalar arithmetic: the closed form of
models/batch/scalar.py (the source models/batch/arm.py's ``ArmDynamics`` runs in numpy),
the Runge-Kutta tableau of integrate.py (zero weights skipped, as there) and the energy
meter's two integrals.  Only the elementary functions may differ from numpy's (to an
ulp): tests/test_models/test_batch_kernel.py holds it to integrate.py's numpy
integrator to 1e-12 over a step.

Compiled on first use and cached beside this file (``cache=True``), so a process pays the
compilation (a few seconds) once per machine.
"""

from __future__ import annotations

import numpy as np

from models.batch import scalar
from models.batch.arm import ArmDynamics
from models.batch.compiled import inlined, inlined_callable, runtime


def packed(plant: ArmDynamics) -> tuple[np.ndarray, np.ndarray]:
    """The plant's coefficients as arrays the kernel reads: (n, 12) in ``COEFFICIENTS``'
    order (models/batch/scalar.py) and the friction (n, 9): D, tau_c, v_s per joint."""
    n = np.shape(plant.damping_N_m_s_per_rad)[0]
    coef = np.empty((n, len(scalar.COEFFICIENTS)))
    for j, value in enumerate(plant.coefficients()):
        coef[:, j] = value
    friction = np.concatenate(
        [
            np.asarray(plant.damping_N_m_s_per_rad, float),
            np.asarray(plant.coulomb_N_m, float),
            np.asarray(plant.coulomb_smoothing_speed_rad_per_s, float),
        ],
        axis=-1,
    )
    return coef, np.ascontiguousarray(friction)


#: models/batch/scalar.py's functions compiled (the same source numpy runs).
_mass_and_bias = inlined(scalar.mass_and_bias)
_solve = inlined(scalar.solve)
_scalar_friction = inlined(scalar.friction)


@inlined
def _friction(f, j, w):
    """D w + tau_c tanh(w / v_s) of joint j (ArmDynamics.friction); without Coulomb
    friction (tau_c = 0, most designs) the tanh, a quarter of a step's cost, is skipped:
    tau_c times it is 0 for any finite w."""
    coulomb = f[3 + j]
    if coulomb == 0.0:
        return _scalar_friction(f[j], coulomb, 0.0, w)
    return _scalar_friction(f[j], coulomb, np.tanh(w / f[6 + j]), w)


@inlined
def joint_frictions(f, w1, w2, w3):
    """The three joints' ``_friction`` at rates w1, w2, w3 (rad/s), each joint index a
    run-time value (compiled.py's ``runtime``), so that ``_friction`` compiles once."""
    return _friction(f, runtime(0), w1), _friction(f, runtime(1), w2), _friction(f, runtime(2), w3)


@inlined
def _rates(c, f, q2, q3, w1, w2, w3, t1, t2, t3):
    """(vdot, friction) of one run at the elbow-side angles q2, q3 (rad), rates w (rad/s)
    and joint torques t (N m), as scalars: vdot = M^-1 (t - C v - G - friction), ArmDynamics'
    ``forward_dynamics`` through the same scalar functions, and the friction torques it
    used (N m), which the energy meter reads at the same rates.  Scalars, not arrays, so the
    compiled step keeps the stage state in registers (no array views to count)."""
    return _rates_at(c, f, np.sin(q2), np.cos(q2), np.sin(q3), np.cos(q3), w1, w2, w3, t1, t2, t3)


@inlined
def _rates_at(c, f, s2, c2, s3, c3, w1, w2, w3, t1, t2, t3):
    """``_rates`` given the sines and cosines of theta2 and theta3 (a sample whose pose's
    are already known)."""
    f1, f2, f3 = joint_frictions(f, w1, w2, w3)
    m11, m22, m23, m33, h1, h2, h3 = _mass_and_bias(c, s2, c2, s3, c3, w1, w2, w3, f1, f2, f3)
    vdot = _solve(m11, m22, m23, m33, t1 - h1, t2 - h2, t3 - h3)
    return vdot, (f1, f2, f3)


@inlined_callable
def step_run(c, f, q, v, t, h, a, b, substeps, metered, work, scratch):
    """One run over ``h`` (s) under the held joint torque ``t``: ``substeps`` steps of the
    tableau (a, b), in place on q, v (3,) and, when ``metered``, ``work`` (2,);
    ``scratch`` (3, stages >= 2, 3) holds the stages' rates (q' = the stage's v, v') and
    friction torques.  Indexed element by element (no views: each would count a
    reference in the step's hot loop)."""
    stages = b.shape[0]
    t1, t2, t3 = t[0], t[1], t[2]
    dt = h / substeps
    for _ in range(substeps):
        for i in range(stages):
            q2, q3 = q[1], q[2]
            w1, w2, w3 = v[0], v[1], v[2]
            for j in range(i):
                if a[i, j] != 0.0:
                    weight = a[i, j] * dt
                    w1 = w1 + weight * scratch[1, j, 0]
                    w2 = w2 + weight * scratch[1, j, 1]
                    w3 = w3 + weight * scratch[1, j, 2]
                    q2 = q2 + weight * scratch[0, j, 1]
                    q3 = q3 + weight * scratch[0, j, 2]
            (d1, d2, d3), (f1, f2, f3) = _rates(c, f, q2, q3, w1, w2, w3, t1, t2, t3)
            scratch[0, i, 0], scratch[0, i, 1], scratch[0, i, 2] = w1, w2, w3
            scratch[1, i, 0], scratch[1, i, 1], scratch[1, i, 2] = d1, d2, d3
            scratch[2, i, 0], scratch[2, i, 1], scratch[2, i, 2] = f1, f2, f3
        for j in range(stages):
            if b[j] != 0.0:
                weight = b[j] * dt
                w1, w2, w3 = scratch[0, j, 0], scratch[0, j, 1], scratch[0, j, 2]
                if metered:
                    # The friction at the stage's rates is the one its right-hand side used.
                    power = t1 * w1 + t2 * w2 + t3 * w3
                    loss = w1 * scratch[2, j, 0] + w2 * scratch[2, j, 1] + w3 * scratch[2, j, 2]
                    work[0] = work[0] + weight * power
                    work[1] = work[1] + weight * loss
                for k in range(3):
                    q[k] = q[k] + weight * scratch[0, j, k]
                    v[k] = v[k] + weight * scratch[1, j, k]
