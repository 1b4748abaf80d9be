"""The vectorised closed form with drives equals the Drake plant (rotors, friction, tubes).

Coulomb friction is not in Drake's plant: the closed form's torques are compared with
Drake's inverse dynamics plus the known term tau_c tanh(v / v_s), and its forward dynamics
with the derivatives of the Drake diagram that carries ``coulomb_friction_system``.
"""

from dataclasses import replace

import numpy as np
from helpers.factories import preset, random_design
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from models import closed_form as cf
from models import drives
from models import dynamics as dy
from models.batch.arm import ArmDynamics
from models.plant import build_arm_plant
from models.simulation import coulomb_friction_system


def _with_coulomb(design, rng):
    """The design with random Coulomb friction (5-40 N m) and smoothing (0.01-0.2 rad/s)."""
    d = design.drives
    return replace(
        design,
        drives=replace(
            d,
            **{
                name: replace(
                    getattr(d, name),
                    coulomb_friction_N_m=float(rng.uniform(5, 40)),
                    coulomb_smoothing_speed_rad_per_s=float(rng.uniform(0.01, 0.2)),
                )
                for name in ("waist", "shoulder", "elbow")
            },
        ),
    )


def test_closed_form_with_drives_matches_drake():
    rng = np.random.default_rng(12)
    designs = [preset("puma560"), preset("trallfa")] + [
        random_design(rng, slender=False, rotor=True, friction=True) for _ in range(8)
    ]
    designs += [_with_coulomb(d, rng) for d in designs[2:5]]
    worst = 0.0
    for design in designs:
        payload = float(rng.uniform(0, 8))
        arm = build_arm_plant(design=design, payload_kg=payload)
        context = arm.plant.CreateDefaultContext()
        q, v, a = rng.uniform(-2, 2, (3, 40, 3))
        m = cf.mass_matrix(design, q, payload_kg=payload)
        cv = cf.bias(design, q, v, payload_kg=payload)
        tau = cf.inverse_dynamics(design, q, v, a, payload_kg=payload)
        coulomb = drives.coulomb_torque_N_m(
            drives.coulomb_friction_N_m(design), drives.coulomb_smoothing_speed_rad_per_s(design), v
        )
        for k in range(len(q)):
            dy.set_state(arm, context, q[k], v[k])
            for ours, theirs in (
                (m[k], dy.mass_matrix(arm, context)),
                (cv[k], dy.bias(arm, context)),
                # Drake's plant has no Coulomb friction: its known term is added.
                (tau[k], dy.inverse_dynamics(arm, context, a[k]) + coulomb[k]),
            ):
                worst = max(worst, np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs)))
    assert worst < 1e-9, worst


def test_coulomb_friction_is_smooth_odd_and_bounded():
    """tau_c tanh(v / v_s): 0 at rest, odd, slope tau_c / v_s there, -> tau_c far from rest."""
    tau = drives.coulomb_torque_N_m(
        np.array([20.0]), np.array([0.05]), np.array([[0.0], [1e-6], [-1e-6], [5.0]])
    )
    assert tau[0, 0] == 0.0 and tau[1, 0] == -tau[2, 0]
    assert abs(tau[1, 0] / 1e-6 - 20.0 / 0.05) < 1e-6 * 400.0
    assert abs(tau[3, 0] - 20.0) < 1e-9 * 20.0


def test_forward_dynamics_with_coulomb_matches_the_drake_diagram():
    """The batch engine's plant vdot (closed form with friction) against the time
    derivatives of a Drake diagram: the plant, its actuation from a constant source and
    ``coulomb_friction_system`` on its applied generalized force, at random states: 1e-9."""
    rng = np.random.default_rng(21)
    designs = [preset("puma560")] + [
        _with_coulomb(random_design(rng, slender=False, rotor=True, friction=True), rng)
        for _ in range(3)
    ]
    for design in designs:
        payload = float(rng.uniform(0, 5))
        arm = build_arm_plant(design=design, payload_kg=payload, clamp_effort=False)
        builder = DiagramBuilder()
        plant = builder.AddSystem(arm.plant)
        tau = rng.uniform(-50.0, 50.0, 3)
        source = builder.AddSystem(ConstantVectorSource(tau))
        friction = builder.AddSystem(
            coulomb_friction_system(
                drives.coulomb_friction_N_m(design),
                drives.coulomb_smoothing_speed_rad_per_s(design),
            )
        )
        builder.Connect(source.get_output_port(), plant.get_actuation_input_port())
        builder.Connect(plant.get_state_output_port(), friction.get_input_port())
        builder.Connect(
            friction.get_output_port(), plant.get_applied_generalized_force_input_port()
        )
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        ours = ArmDynamics.of(design, payload_kg=payload)
        for _ in range(10):
            # Speeds near rest too, where tanh is steep.
            q = rng.uniform(-2.0, 2.0, 3)
            v = rng.uniform(-2.0, 2.0, 3) * rng.choice([1.0, 0.02])
            plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), np.r_[q, v])
            # The plant's state comes first (it was added first); the friction system's one
            # dummy state follows.
            vdot = diagram.EvalTimeDerivatives(context).CopyToVector()[3:6]
            mine = ours.forward_dynamics(q, v, tau)
            np.testing.assert_allclose(mine, vdot, rtol=0, atol=1e-9 * np.abs(vdot).max())
            back = cf.inverse_dynamics(design, q, v, vdot, payload_kg=payload)
            np.testing.assert_allclose(back, tau, rtol=0, atol=1e-9 * np.abs(tau).max())


def test_the_closed_form_is_built_once_per_design_object_and_payload():
    """ArmDynamics.of keeps what it built for a design object and payload (a batch's
    compiled pass and metrics share it): the same object again gives the same closed form,
    an equal design's own object or another payload a new one, of the same coefficients
    as one built afresh."""
    design = preset("trallfa")
    first = ArmDynamics.of(design, payload_kg=5.0)
    assert ArmDynamics.of(design, payload_kg=5.0) is first
    twin = replace(design)
    assert twin is not design
    again = ArmDynamics.of(twin, payload_kg=5.0)
    assert again is not first and again.coefficients() == first.coefficients()
    other = ArmDynamics.of(design, payload_kg=6.0)
    assert other is not first and other.m33 > first.m33
    fresh = ArmDynamics._built(design, payload_kg=5.0)
    assert fresh.coefficients() == first.coefficients()
