"""The batch engine's compiled plant step (models/batch/kernel.py) against its numpy
reference (models/batch/integrate.py): the same arithmetic, so the same numbers.

Measured on this machine: q and v bitwise equal, the energy meter within 1e-18 J; the
tolerances allow an ulp per elementary function on other machines."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.factories import preset, two_stop_task

from design.settings import SimulationSettings
from models.batch.arm import ArmDynamics
from models.batch.engine import EngineSettings, Run, simulate_batch
from models.batch.integrate import TABLEAUS, integrate
from models.trajectory import plan


def _plant(n: int, rng) -> ArmDynamics:
    """n runs mixing both presets (the PUMA with Coulomb friction) and payloads."""
    designs = [preset("trallfa"), preset("puma560")]
    return ArmDynamics.stack(
        [ArmDynamics.of(designs[k % 2], payload_kg=float(rng.uniform(0, 10))) for k in range(n)]
    )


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
    fast = integrate(plant, q, v, tau, h, work=work, compiled=True, **args)
    slow = integrate(plant, q, v, tau, h, work=work, compiled=False, **args)
    for mine, theirs in zip(fast, slow):
        np.testing.assert_allclose(mine, theirs, rtol=1e-12, atol=1e-12 * np.abs(theirs).max())
    np.testing.assert_array_equal(fast[0][3], q[3])
    assert not np.shares_memory(fast[0], q)  # new arrays, as numpy's path returns
    no_meter = integrate(plant, q, v, tau, h, work=None, compiled=True, **args)
    assert no_meter[2] is None
    np.testing.assert_array_equal(no_meter[0], fast[0])


def test_shapes_the_kernel_cannot_take_are_refused_or_left_to_numpy():
    """A stacked plant of another run count is a ValueError (the kernel would read past its
    arrays); one unstacked design broadcast over states goes through numpy's path."""
    rng = np.random.default_rng(2)
    q, v = rng.uniform(-1, 1, (6, 3)), rng.uniform(-1, 1, (6, 3))
    tau, h = rng.uniform(-50, 50, (6, 3)), np.full(6, 0.002)
    with pytest.raises(ValueError, match="one plant per run"):
        integrate(_plant(4, rng), q, v, tau, h, scheme="rk3", substeps=1)
    one = ArmDynamics.of(preset("puma560"), payload_kg=1.0)
    fast = integrate(one, q, v, tau, h, scheme="rk3", substeps=1)
    slow = integrate(one, q, v, tau, h, scheme="rk3", substeps=1, compiled=False)
    np.testing.assert_array_equal(fast[1], slow[1])


def test_a_nan_state_stays_nan():
    """A diverged run's NaN propagates as in numpy, for the watchdog to report."""
    rng = np.random.default_rng(1)
    plant = _plant(4, rng)
    q, v = rng.uniform(-1, 1, (4, 3)), rng.uniform(-1, 1, (4, 3))
    q[2, 1] = np.nan
    out = integrate(plant, q, v, np.zeros((4, 3)), np.full(4, 0.002), scheme="rk3", substeps=1)
    assert np.isnan(out[1][2]).any() and np.isfinite(out[1][[0, 1, 3]]).all()


def test_whole_closed_loop_runs_match_numpy():
    """Both presets, 0 and 10 kg, the PD servo over a two-stop task: every logged sample."""
    task = two_stop_task([0.6, -0.2, 0.7], [0.5, 0.4, 0.5], dwell_a_s=0.2, dwell_b_s=0.5)
    runs = []
    for name in ("trallfa", "puma560"):
        design = preset(name)
        trajectory = plan(design, task)
        runs += [Run(design, trajectory, p) for p in (0.0, 10.0 if name == "trallfa" else 4.0)]
    metered = SimulationSettings(meter_energy=True)
    fast = simulate_batch(runs, controller="pd_gravity_table", settings=metered)
    slow = simulate_batch(
        runs,
        controller="pd_gravity_table",
        settings=metered,
        engine=EngineSettings(compiled=False),
    )
    for mine, theirs in zip(fast, slow):
        assert not mine.failed and not theirs.failed
        np.testing.assert_allclose(mine.q_rad, theirs.q_rad, rtol=0, atol=1e-9)
        peak = np.abs(theirs.motor_torque_N_m).max()
        np.testing.assert_allclose(mine.motor_torque_N_m, theirs.motor_torque_N_m, atol=1e-9 * peak)
        for key in ("actuator_work_J", "friction_loss_J"):
            assert mine.extras[key] == pytest.approx(theirs.extras[key], rel=1e-9, abs=1e-9)
        assert theirs.extras["actuator_work_J"] != 0.0
