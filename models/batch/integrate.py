"""Fixed-step explicit Runge-Kutta schemes for the plant within a controller period.

The held motor torque is constant over a period, so the plant's right-hand side is
smooth there and a fixed-step scheme converges at its order.  Measured on the two-stop
tasks against Drake at accuracy 1e-11 (500 Hz, one step per period): rk4 4e-12 rad,
rk3 3e-9 rad (Drake's own default, RK3 at accuracy 1e-6, is 3e-9 to 7e-9 rad off), rk2
1e-6 to 3e-6 rad; each halving of the step divides the error by 2^order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.batch.arm import ArmDynamics


@dataclass(frozen=True)
class Tableau:
    """An explicit scheme: stage weights ``a`` (row i weighs the stages before i) and the
    final weights ``b``; zero weights are skipped."""

    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]


#: Classical RK4, and Ralston's third- and second-order methods (least error bound of
#: their orders among two- and three-stage schemes).
TABLEAUS = {
    "rk4": Tableau(((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)), (1 / 6, 1 / 3, 1 / 3, 1 / 6)),
    "rk3": Tableau(((), (0.5,), (0.0, 0.75)), (2 / 9, 1 / 3, 4 / 9)),
    "rk2": Tableau(((), (2 / 3,)), (0.25, 0.75)),
}


def _combine(x: np.ndarray, dt: np.ndarray, weights, rates: list[np.ndarray]) -> np.ndarray:
    """x + dt sum_j w_j rates_j, skipping zero weights."""
    out = x
    for w, r in zip(weights, rates):
        if w:
            out = out + (w * dt) * r
    return out


def dense(tableau: Tableau) -> tuple[np.ndarray, np.ndarray]:
    """The tableau as arrays: a (s, s), lower triangular with zeros where row i weighs no
    stage, and b (s,)."""
    s = len(tableau.b)
    a = np.zeros((s, s))
    for i, row in enumerate(tableau.a):
        a[i, : len(row)] = row
    return a, np.array(tableau.b, float)


def integrate(
    plant: ArmDynamics,
    q,
    v,
    tau,
    h,
    *,
    scheme: str,
    substeps: int,
    work=None,
):
    """``substeps`` steps of ``scheme`` (TABLEAUS) of the plant under the held joint torque
    ``tau`` (N m, (n, 3)) over each run's span ``h`` (s, (n,)), in numpy.  With ``work``
    (n, 2) the actuator work int tau . v dt and the friction loss int v . (D v + tau_c
    tanh(v / v_s)) dt are integrated alongside (J), as models/simulation.py's EnergyMeter
    does.  Returns (q, v, work).  The compiled loop's step (models/batch/kernel.py's
    ``step_run``) is the same arithmetic, run by run."""
    tableau = TABLEAUS[scheme]
    dt = (h / substeps)[:, None]

    def power(w):
        return np.stack([np.sum(tau * w, -1), plant.friction_power_W(w)], -1)

    for _ in range(substeps):
        rates_q, rates_v = [], []
        for row in tableau.a:
            vi = _combine(v, dt, row, rates_v)
            rates_v.append(plant.forward_dynamics(_combine(q, dt, row, rates_q), vi, tau))
            rates_q.append(vi)
        if work is not None:
            work = _combine(work, dt, tableau.b, [power(w) for w in rates_q])
        q = _combine(q, dt, tableau.b, rates_q)
        v = _combine(v, dt, tableau.b, rates_v)
    return q, v, work
