"""The one-state laws in Python floats (models/sampled_laws.py, what Drake's SampledController
runs) against their array twins in models/controllers.py, on random states of both
actuations, every law and both sliding-mode variants, memory rates and the bounded
forward-Euler step included."""

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import preset

from design.settings import settings_for
from models import sampled_laws
from models.controllers import CONTROLLERS, build_controller_model, sample_law
from models.drives import TorqueEnvelope

#: Each law, and sliding mode with and without its feed-forward.
CASES = [
    ("pd_gravity_table", {}),
    ("computed_torque", {}),
    ("sliding_mode", {"sliding_feedforward": True, "disturbance_bound_N_m": (40.0, 90.0, 30.0)}),
    ("sliding_mode", {"sliding_feedforward": False}),
    ("mrac", {}),
]


def _model_and_spec(law, changes, actuation):
    design = replace(preset("puma560"), elbow_actuation=actuation)
    settings = settings_for(law, **changes)
    model = build_controller_model(design, settings, q_nominal=np.array([0.1, 0.4, 0.8]))
    return model, CONTROLLERS[law](model, settings)


def _states(rng, n):
    q = rng.uniform([-1.0, -0.5, 0.0], [1.0, 1.0, 1.5], (n, 3))
    v = rng.uniform(-2.0, 2.0, (n, 3))
    ref = np.hstack([q + rng.normal(0, 0.05, (n, 3)), v + rng.normal(0, 0.3, (n, 3))])
    return q, v, np.hstack([ref, rng.uniform(-5.0, 5.0, (n, 3))])


@pytest.mark.parametrize("actuation", ["relative", "parallelogram"])
@pytest.mark.parametrize(("law", "changes"), CASES)
def test_the_one_state_law_is_the_array_law(law, changes, actuation):
    """Torques and memory rates agree to 1e-13 relative (the 3-term sums of the coordinate
    changes may round in another order), the memory after a sample too, and the torques
    both saturate to the same envelope; mrac's memory spread over its bounds so that its
    projection acts on some gains."""
    model, spec = _model_and_spec(law, changes, actuation)
    one = spec.one_state()
    envelope = TorqueEnvelope.of(model.design)
    bounds = None if spec.bounds is None else [b.tolist() for b in spec.bounds]
    rng = np.random.default_rng(11)
    q, v, ref = _states(rng, 200)
    for k in range(200):
        memory = spec.memory0 * rng.choice([0.1, 0.5, 1.0, 3.0, 10.0], spec.memory0.shape)
        x = [*q[k].tolist(), *v[k].tolist()]
        r = ref[k]
        u, rates = spec.law(0.0, q[k], v[k], r[:3], r[3:6], r[6:], memory)
        u_one, rates_one = one(x, r.tolist(), memory.tolist())
        np.testing.assert_allclose(u_one, u, rtol=1e-13, atol=1e-10)
        np.testing.assert_allclose(rates_one, rates, rtol=1e-13, atol=1e-10)
        held, after = sample_law(
            spec, envelope, 0.002, 0.0, (q[k], v[k], r[:3], r[3:6], r[6:]), memory
        )
        u_one, after_one = sampled_laws.sample(one, bounds, 0.002, x, r.tolist(), memory.tolist())
        np.testing.assert_allclose(after_one, after, rtol=1e-13, atol=1e-10)
        np.testing.assert_allclose(
            envelope.saturate_floats(u_one, x[3:]), held, rtol=1e-13, atol=1e-10
        )
    if law == "mrac":  # the projection held some gains at their bounds
        assert np.any(rates == 0.0) or np.any(after == spec.bounds[0])


@pytest.mark.parametrize("actuation", ["relative", "parallelogram"])
def test_the_float_inverse_dynamics_is_the_array_one_bit_for_bit(actuation):
    """ArmDynamics.inverse_dynamics_floats (the one-state laws' model) gives the very floats
    of inverse_dynamics on one state, with and without a friction rate, and on states with
    a non-finite component (where inverse_dynamics carries NaN instead of raising)."""
    model, _ = _model_and_spec("computed_torque", {}, actuation)
    dynamics = model.dynamics
    rng = np.random.default_rng(5)
    q, v, ref = _states(rng, 300)
    a, rate = ref[:, 6:], ref[:, 3:6]
    for k in range(300):
        args = (q[k], v[k], a[k])
        assert dynamics.inverse_dynamics_floats(*(x.tolist() for x in args)) == (
            dynamics.inverse_dynamics(*args).tolist()
        )
        with_rate = dynamics.inverse_dynamics(*args, friction_rate=rate[k]).tolist()
        floats = dynamics.inverse_dynamics_floats(
            *(x.tolist() for x in args), friction_rate=rate[k].tolist()
        )
        assert floats == with_rate
    for bad in (np.nan, np.inf):
        for i in range(3):
            v_bad = v[0].copy()
            v_bad[i] = bad
            with np.errstate(invalid="ignore"):  # inf - inf in the array path: NaN
                expected = dynamics.inverse_dynamics(q[0], v_bad, a[0]).tolist()
                got = dynamics.inverse_dynamics_floats(q[0].tolist(), v_bad.tolist(), a[0].tolist())
            np.testing.assert_array_equal(got, expected)  # NaN where NaN
