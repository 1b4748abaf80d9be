"""An unactuated, frictionless arm conserves energy; with friction it only loses it; and a
closed-loop run's actuator work is its energy gain plus its viscous and Coulomb loss."""

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import frictionless, preset, random_design
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

from design.settings import SimulationSettings
from design.task import SetPoint, Task
from models import drives
from models import dynamics as dy
from models.batch.engine import Run, simulate_batch
from models.plant import build_arm_plant
from models.simulation import simulate
from models.trajectory import plan


def _simulate_energy(design, q0, v0, *, duration_s=10.0, samples=200):
    arm = build_arm_plant(design=design)
    plant = arm.plant
    context = plant.CreateDefaultContext()
    plant.get_actuation_input_port().FixValue(context, np.zeros(3))
    dy.set_state(arm, context, q0, v0)
    simulator = Simulator(plant, context)
    # Error-controlled RK5 at 1e-10: energy drift ~1e-8 of the kinetic energy in 10 s.
    ResetIntegratorFromFlags(simulator, "runge_kutta5", 0.01)
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    energy, kinetic = [], []
    for t in np.linspace(0.0, duration_s, samples):
        simulator.AdvanceTo(t)
        energy.append(dy.mechanical_energy(arm, context))
        kinetic.append(plant.CalcKineticEnergy(context))
    return np.array(energy), np.array(kinetic)


@pytest.mark.parametrize("name", ["trallfa", "random"])
def test_energy_is_conserved_without_friction(name):
    rng = np.random.default_rng(11)
    design = preset("trallfa") if name == "trallfa" else random_design(rng, slender=False)
    energy, kinetic = _simulate_energy(
        frictionless(design), np.array([0.0, 0.4, 0.9]), np.array([1.0, -0.5, 2.0])
    )
    # Drift relative to the energy that sloshes between kinetic and potential.
    drift = np.max(np.abs(energy - energy[0])) / np.max(kinetic)
    assert np.max(kinetic) > 1.0  # the arm really swings
    assert drift < 1e-6, drift


def test_friction_only_dissipates():
    energy, _ = _simulate_energy(
        preset("trallfa"), np.array([0.0, 0.4, 0.9]), np.array([1.0, -0.5, 2.0]), duration_s=3.0
    )
    assert energy[-1] < energy[0] - 1.0
    assert np.all(np.diff(energy) <= 1e-9 * np.abs(energy).max())


def _with_coulomb(design, torques_N_m):
    d = design.drives
    return replace(
        design,
        drives=replace(
            d,
            **{
                name: replace(getattr(d, name), coulomb_friction_N_m=t)
                for name, t in zip(("waist", "shoulder", "elbow"), torques_N_m)
            },
        ),
    )


@pytest.mark.parametrize("name", ["puma560", "trallfa"])
def test_work_is_energy_gain_plus_viscous_and_coulomb_loss(name):
    """E(T) - E(0) = actuator work - friction loss along a sampled PD run with Coulomb
    friction on (the PUMA 560's published values; trallfa given 20/30/15 N m), on the Drake
    diagram (coulomb_friction_system + EnergyMeter) and the batch engine.  The residual is held to
    1e-6 of the energy throughput int |tau . omega| dt; the Coulomb loss alone (from the log)
    is over 5% of it, so a meter that left it out would fail by far more."""
    design = preset(name)
    if name == "trallfa":
        design = _with_coulomb(design, (20.0, 30.0, 15.0))
    task = Task(
        name="swing",
        setpoints=(
            SetPoint(name="a", joints_rad=(0.0, 0.3, 0.8), dwell_s=0.2),
            SetPoint(name="b", joints_rad=(0.8, 0.6, 0.4), dwell_s=0.2),
        ),
        cyclic=True,
    )
    trajectory = plan(design, task)
    settings = SimulationSettings(meter_energy=True, accuracy=1e-7, log_period_s=0.002)
    drake = simulate(
        design=design,
        trajectory=trajectory,
        controller="pd_gravity_table",
        payload_kg=1.0,
        settings=settings,
    )
    batch = simulate_batch(
        [Run(design, trajectory, 1.0)], controller="pd_gravity_table", settings=settings
    )[0]
    power = np.einsum("ij,ij->i", drake.joint_torque_N_m, drake.v_rad_per_s)
    throughput = np.trapezoid(np.abs(power), drake.t_s)
    w = drake.v_rad_per_s
    coulomb = drives.coulomb_torque_N_m(
        drives.coulomb_friction_N_m(design), drives.coulomb_smoothing_speed_rad_per_s(design), w
    )
    assert np.trapezoid(np.sum(coulomb * w, 1), drake.t_s) > 0.05 * throughput
    for result in (drake, batch):
        assert not result.failed, result.reason
        x = result.extras
        gain = x["energy_end_J"] - x["energy_start_J"]
        residual = x["actuator_work_J"] - gain - x["friction_loss_J"]
        assert abs(residual) < 1e-6 * throughput, residual / throughput
