"""What the bandwidth search's rounds share (models/batch/engine.Reuse): every call that
reuses another's reference samples, closed forms, envelopes, bodies and controller
beliefs gives exactly (bit for bit) the results of a call that builds its own."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from helpers.factories import preset, two_stop_task

from design.settings import settings_for
from models.batch.engine import EngineSettings, Reuse, Run, simulate_batch
from models.controllers import build_controller_model, retuned
from models.trajectory import plan

ENGINE = EngineSettings(reaction_series=False, stop_at_saturation=True)


def _arrays(result) -> list:
    """A result's numbers: its series, its summary's and its peaks."""
    summary = result.extras["summary"]
    peaks = result.extras["controller_rate_peaks"]
    return [
        result.q_rad,
        result.v_rad_per_s,
        result.motor_torque_N_m,
        result.q_ref_rad,
        result.tool_reference_m,
        summary.rms_torque_N_m,
        summary.peak_reaction_force_N,
        np.array([summary.tool_error_max_m, result.extras["energy_end_J"]]),
        peaks["motor_torque_N_m"],
        np.array([result.failed]),
    ]


def test_reused_calls_equal_fresh_ones_bit_for_bit():
    """Three rounds of two designs' payload cases at different bandwidths, the law's
    other settings fixed: with one Reuse across the rounds, each round's results equal
    a fresh call's exactly, and the reuse holds one entry per object it shares."""
    base = preset("trallfa")
    designs = [base, replace(base, counterweight=replace(base.counterweight, mass_kg=5.0))]
    task = two_stop_task((1.45, -0.35, 0.85), (0.9, 0.9, 0.8), dwell_a_s=0.3, dwell_b_s=0.3)
    trajectories = [plan(d, task) for d in designs]
    law = "pd_gravity_table"
    reuse = Reuse()
    for w in (12.0, 30.0, 45.0):
        own = settings_for(law, None)
        tuned = replace(own, tuning="max_bandwidth", bandwidth_rad_per_s=w)
        runs = [
            Run(d, t, p, controller_settings=tuned)
            for d, t in zip(designs, trajectories)
            for p in (0.0, 10.0)
        ]
        fresh = simulate_batch(runs, controller=law, controller_settings=own, engine=ENGINE)
        shared = simulate_batch(
            runs, controller=law, controller_settings=own, engine=ENGINE, reuse=reuse
        )
        for a, b in zip(fresh, shared):
            for x, y in zip(_arrays(a), _arrays(b)):
                assert np.array_equal(x, y)
    kinds = [key[0] for key in reuse.entries]
    assert kinds.count("belief") == 2 and kinds.count("reference") == 2
    assert kinds.count("plant") == 4 and kinds.count("bodies") == 4
    assert kinds.count("envelope") == 2


def test_retuned_is_the_model_built_at_that_bandwidth():
    """A model retuned to another bandwidth (gains, bandwidths, sliding mode's switching
    and layer) is field for field the one build_controller_model gives there."""
    design = preset("trallfa")
    q0 = np.array([0.1, 0.4, 0.3])
    for law in ("pd_gravity_table", "sliding_mode", "mrac"):
        at_10 = settings_for(law, None)
        at_10 = replace(at_10, tuning="max_bandwidth", bandwidth_rad_per_s=10.0)
        at_25 = replace(at_10, bandwidth_rad_per_s=(25.0, 20.0, 30.0))
        model = retuned(build_controller_model(design, at_10, q_nominal=q0), at_25)
        built = build_controller_model(design, at_25, q_nominal=q0)
        for name in (
            "kp",
            "kd",
            "bandwidth_rad_per_s",
            "switching_torque_N_m",
            "boundary_layer_rad",
            "nominal_inertia_kg_m2",
            "torque_limit_N_m",
        ):
            assert np.array_equal(getattr(model, name), getattr(built, name)), (law, name)
        assert not np.array_equal(model.kp, build_controller_model(design, at_10, q_nominal=q0).kp)


def test_a_shared_closed_forms_coefficients_are_taken_once():
    """ArmDynamics.of shares one closed form per design object and payload, and its
    coefficients are taken once: every pass that packs them (perfect tracking, the rest
    poses, the workspace's and the table's metrics) reads the same tuple, which is the
    fields in scalar.COEFFICIENTS order."""
    from models.batch import scalar
    from models.batch.arm import ArmDynamics

    design = preset("trallfa")
    arm = ArmDynamics.of(design, payload_kg=3.0)
    first = arm.coefficients()
    assert ArmDynamics.of(design, payload_kg=3.0).coefficients() is first
    assert first == tuple(getattr(arm, name) for name in scalar.COEFFICIENTS)
    other = ArmDynamics.of(design, payload_kg=5.0).coefficients()
    assert other is not first and other != first
