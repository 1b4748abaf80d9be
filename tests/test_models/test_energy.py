"""An unactuated, frictionless arm conserves energy; with friction it only loses it."""

import numpy as np
import pytest
from helpers.factories import frictionless, preset, random_design
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

from models import dynamics as dy
from models.plant import build_arm_plant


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
