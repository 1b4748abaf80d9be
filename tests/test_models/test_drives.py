"""The drives' torque-speed envelope (models/drives.py) by hand, and its use in saturation."""

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import preset

from models.controllers import LawSpec, sample_law
from models.drives import TorqueEnvelope


def _design(actuation="relative"):
    """trallfa (speed limits 1.5/1.2/2.0 rad/s, no-load 1.25 times them, torque limits
    400/700/350 N m) with the given elbow actuation."""
    return replace(preset("trallfa"), elbow_actuation=actuation)


def test_the_envelope_by_hand():
    """Full torque braking at any speed and driving up to the corner speed (the speed
    limit); driving above it, linear to zero at the no-load speed, zero beyond."""
    env = TorqueEnvelope.of(_design())
    limit, corner, w0 = 400.0, 1.5, 1.875
    for w, driving in [
        (0.0, 400.0),
        (1.0, 400.0),
        (corner, 400.0),
        (1.6875, 400.0 * (w0 - 1.6875) / (w0 - corner)),  # half-way: 200 N m
        (w0, 0.0),
        (3.0, 0.0),
    ]:
        for sign in (1.0, -1.0):
            v = np.array([sign * w, 0.0, 0.0])
            lo, hi = env.bounds(v)
            drive, brake = (hi[0], -lo[0]) if sign > 0 else (-lo[0], hi[0])
            assert drive == pytest.approx(driving, rel=1e-12, abs=1e-9), (w, sign)
            assert brake == limit
    assert env.bounds(np.array([1.6875, 0.0, 0.0]))[1][0] == pytest.approx(200.0, rel=1e-12)
    # Saturation keeps a driving torque within the envelope and leaves braking alone.
    u = env.saturate(np.array([350.0, -700.0, 0.0]), np.array([1.6875, 0.5, 0.0]))
    np.testing.assert_allclose(u, [200.0, -700.0, 0.0], rtol=1e-12)
    u = env.saturate(np.array([-450.0, 0.0, 0.0]), np.array([3.0, 0.0, 0.0]))
    assert u[0] == -400.0  # braking at full torque beyond the no-load speed


def test_a_parallelogram_elbow_is_judged_at_phi_rate():
    """The elbow motor turns phi = theta2 + theta3: its envelope reads phi', not theta3'."""
    env = TorqueEnvelope.of(_design("parallelogram"))
    # theta3' = 0 but phi' = 2.25 rad/s: between the corner 2.0 and no-load 2.5 rad/s.
    lo, hi = env.bounds(np.array([0.0, 2.25, 0.0]))
    assert hi[2] == pytest.approx(350.0 * 0.5, rel=1e-12) and lo[2] == -350.0
    relative = TorqueEnvelope.of(_design())
    assert relative.bounds(np.array([0.0, 2.25, 0.0]))[1][2] == 350.0


def test_without_no_load_speeds_the_envelope_is_the_flat_clip():
    base = _design()
    flat = replace(
        base,
        drives=replace(
            base.drives,
            **{
                n: replace(getattr(base.drives, n), no_load_speed_rad_per_s=None)
                for n in ("waist", "shoulder", "elbow")
            },
        ),
    )
    env = TorqueEnvelope.of(flat)
    assert not env.active
    u = np.array([1e4, -1e4, 100.0])
    np.testing.assert_array_equal(env.saturate(u, np.array([9.0, 9.0, 9.0])), [400, -700, 100])


def test_one_state_and_stacked_saturation_are_identical():
    """SampledController's one-state path (Python floats) and the batch engine's stacked
    arrays give the same torques bit for bit, both actuations, speeds on every branch."""
    rng = np.random.default_rng(5)
    for actuation in ("relative", "parallelogram"):
        env = TorqueEnvelope.of(_design(actuation))
        stacked = TorqueEnvelope.stack([env] * 200)
        u = rng.uniform(-800.0, 800.0, (200, 3))
        v = rng.uniform(-3.0, 3.0, (200, 3)) * rng.choice([0.0, 0.5, 1.0], (200, 1))
        batch = stacked.saturate(u, v)
        singles = np.array([env.saturate(u[i], v[i]) for i in range(200)])
        np.testing.assert_array_equal(batch, singles)
        assert (batch != u).any()


def test_sample_law_saturates_at_the_envelope_at_the_sampled_speed():
    """The one update rule both engines share clips the law's torque to the envelope at
    the sampled joint rates."""
    env = TorqueEnvelope.of(_design())
    spec = LawSpec(lambda t, q, v, qr, vr, ar, m: (np.array([1e3, 1e3, -1e3]), m), np.zeros(0))
    v = np.array([1.6875, 0.0, -2.25])
    zeros = np.zeros(3)
    u, _ = sample_law(spec, env, 0.002, 0.0, (zeros, v, zeros, zeros, zeros), np.zeros(0))
    np.testing.assert_allclose(u, [200.0, 700.0, -175.0], rtol=1e-12)


def test_the_actuator_metrics_judge_torque_against_the_envelope():
    """torque_margin reads the envelope at the logged speed: 300 N m driving the waist is
    within its flat 400 N m limit but not at 1.6875 rad/s, where 200 N m are available
    (margin (200 - 300) / 400 = -0.25); braking there has the full limit (margin 0.25).
    Since the corner is the speed limit, within_drive_limits fails such a run for its
    speed as well, and passes a run below the corner."""
    from types import SimpleNamespace

    from optimisation.metrics.actuator import torque_margin, within_drive_limits

    def ev():
        return SimpleNamespace(
            design=_design(), run_design=lambda run: _design(), infeasibility=None, cache={}
        )

    t = np.array([0.0, 0.1])
    v = np.array([[0.5, 0.0, 0.0], [1.6875, 0.0, 0.0]])
    u = np.array([[300.0, 0.0, 0.0], [300.0, 0.0, 0.0]])

    def run(torque, speed):  # a logged run: its summary is its log's (run_summary.of_log)
        return SimpleNamespace(
            t_s=t,
            motor_torque_N_m=torque,
            v_rad_per_s=speed,
            failed=False,
            extras={},
            tool_error_m=np.zeros(len(t)),
            reaction_force_N=np.zeros((len(t), 3, 3)),
            reaction_moment_N_m=np.zeros((len(t), 3, 3)),
        )

    np.testing.assert_allclose(torque_margin(ev(), run(u, v)), [-0.25, 1.0, 1.0], rtol=1e-12)
    np.testing.assert_allclose(torque_margin(ev(), run(-u, v)), [0.25, 1.0, 1.0], rtol=1e-12)
    np.testing.assert_allclose(torque_margin(ev(), run(u, 0.8 * v)), [0.25, 1.0, 1.0], rtol=1e-12)
    assert within_drive_limits(ev(), run(u, v)) == 0.0
    assert within_drive_limits(ev(), run(u, 0.8 * v)) == 1.0


@pytest.mark.parametrize("actuation", ["relative", "parallelogram"])
def test_one_states_saturation_is_the_arrays_bit_for_bit(actuation):
    """SampledController's float saturation (its short cut below the corner speed too)
    gives the numpy envelope's clip exactly, at rates below, at and above each drive's
    corner speed both ways."""
    env = TorqueEnvelope.of(_design(actuation))
    rng = np.random.default_rng(3)
    corner = env.corner_speed_rad_per_s
    for _ in range(400):
        v = rng.choice([-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5], 3) * corner.max() * rng.random()
        u = rng.normal(0.0, 2.0, 3) * env.torque_limit_N_m
        lo, hi = env.bounds(v)
        expected = np.minimum(np.maximum(u, lo), hi)
        floats = env.saturate_floats(u.tolist(), v.tolist())
        assert [repr(float(x)) for x in expected] == [repr(x) for x in floats]
