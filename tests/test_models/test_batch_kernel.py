"""The compiled loop's plant step (models/batch/kernel.py's ``step_run``) against the numpy
integrator of the same tableaus (models/batch/integrate.py's ``integrate``): the same
arithmetic, so the same numbers.

Measured on this machine: q and v bitwise equal, the energy meter within 1e-18 J; the
tolerances allow an ulp per elementary function on other machines.  Whole closed-loop
runs are held to Drake in tests/test_models/test_batch_engine.py and test_batch_loop.py."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.factories import preset

from models.batch.arm import ArmDynamics
from models.batch.integrate import TABLEAUS, dense, integrate
from models.batch.kernel import packed, step_run


def _plant(n: int, rng) -> ArmDynamics:
    """n runs mixing both presets (the PUMA with Coulomb friction) and payloads."""
    designs = [preset("trallfa"), preset("puma560")]
    return ArmDynamics.stack(
        [ArmDynamics.of(designs[k % 2], payload_kg=float(rng.uniform(0, 10))) for k in range(n)]
    )


def _stepped(plant, q, v, tau, h, *, scheme: str, substeps: int, work=None):
    """``integrate``'s step through ``step_run``, run by run: new arrays (q, v, work)."""
    coef, friction = packed(plant)
    a, b = dense(TABLEAUS[scheme])
    q, v = np.array(q, float), np.array(v, float)
    meter = np.zeros((len(q), 2)) if work is None else np.array(work, float)
    scratch = np.empty((3, max(len(b), 2), 3))
    for r in range(len(q)):
        args = (coef[r], friction[r], q[r], v[r], tau[r], h[r], a, b, substeps)
        step_run(*args, work is not None, meter[r], scratch)
    return q, v, (None if work is None else meter)


@pytest.mark.parametrize("scheme", sorted(TABLEAUS))
@pytest.mark.parametrize("substeps", [1, 3])
def test_one_step_matches_numpy(scheme, substeps):
    rng = np.random.default_rng(7)
    n = 40
    plant = _plant(n, rng)
    q = rng.uniform(-2, 2, (n, 3))
    v = rng.uniform(-3, 3, (n, 3))
    v[::5] = rng.uniform(-0.05, 0.05, (8, 3))  # inside the Coulomb band
    tau = rng.uniform(-400, 400, (n, 3))
    h = rng.uniform(0.0, 0.004, n)
    h[3] = 0.0  # a run that has ended stays where it is
    work = rng.uniform(-5, 5, (n, 2))
    args = dict(scheme=scheme, substeps=substeps)
    fast = _stepped(plant, q, v, tau, h, work=work, **args)
    slow = integrate(plant, q, v, tau, h, work=work, **args)
    for mine, theirs in zip(fast, slow):
        np.testing.assert_allclose(mine, theirs, rtol=1e-12, atol=1e-12 * np.abs(theirs).max())
    np.testing.assert_array_equal(fast[0][3], q[3])
    no_meter = _stepped(plant, q, v, tau, h, **args)
    np.testing.assert_array_equal(no_meter[0], fast[0])


def test_a_nan_state_stays_nan():
    """A diverged run's NaN propagates as in numpy, for the watchdog to report."""
    rng = np.random.default_rng(1)
    plant = _plant(4, rng)
    q, v = rng.uniform(-1, 1, (4, 3)), rng.uniform(-1, 1, (4, 3))
    q[2, 1] = np.nan
    out = _stepped(plant, q, v, np.zeros((4, 3)), np.full(4, 0.002), scheme="rk3", substeps=1)
    assert np.isnan(out[1][2]).any() and np.isfinite(out[1][[0, 1, 3]]).all()
