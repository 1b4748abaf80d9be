"""Sliding mode's switching gain from the disturbance bound (models/controllers.py).

With U1 = 3 sqrt(3) k D (D the payload range's static torque at the worst pose, against
its hand maximum), the 10 kg payload the model does not carry comes to rest inside the
boundary layer, where the smoothed law balances the disturbance by hand: with x = e / phi,
0.5 (1 - x^2) U1 x + 0.5 (1 + x^2) Kp phi x = B^-1 (G_plant(q) - G_db(q)); its error is
far smaller than with the fixed fractions of the torque limit (2%, 0.5%), which stay the
default (on the machining cell's stops the rule cycles: models/controllers.switching_torques).
"""

from __future__ import annotations

import numpy as np
from helpers.factories import preset

from design.mass_properties import paper_parameters
from design.settings import ControllerSettings, EvaluationSettings
from design.task import task_from_mapping
from models import paper
from models.controllers import (
    SWITCHING_PEAK_FACTOR,
    build_controller_model,
    static_disturbance_bound_N_m,
)
from optimisation.evaluation import evaluate

TASK = task_from_mapping(
    {
        "name": "hold",
        "cyclic": False,
        "setpoints": [
            {"name": "a", "position_m": [1.45, -0.35, 0.85], "dwell_s": 0.2},
            {"name": "b", "position_m": [0.9, 0.9, 0.8], "dwell_s": 3.0},
        ],
    },
    source="test",
)


def _evaluation(controller_settings: ControllerSettings):
    settings = EvaluationSettings(
        controller="sliding_mode",
        engine="batch",
        payloads_kg=(0.0, 10.0),
        workspace_grid=5,
        controller_settings=controller_settings,
    )
    return evaluate(preset("trallfa"), TASK, settings)


def test_the_bound_is_the_payload_range_static_torque_at_the_worst_pose():
    design, c = preset("trallfa"), ControllerSettings()
    bound = static_disturbance_bound_N_m(design, c, [(design, 0.0), (design, 10.0)])
    assert bound[0] == 0.0
    # Hand: the payload's T2s, T3s peak at cos theta2 = 1 / sin phi = 1 where the ranges allow.
    p0, p10 = (paper_parameters(design, payload_kg=m) for m in (0.0, 10.0))
    dm3c3 = p10.m3 * p10.c3 - p0.m3 * p0.c3
    assert bound[2] <= 9.81 * dm3c3 * (1 + 1e-9)
    assert bound[1] <= 9.81 * ((p10.m3 - p0.m3) * design.link2.length_m + dm3c3) * (1 + 1e-9)
    assert bound[2] > 0.5 * 9.81 * dm3c3


def test_the_10_kg_payload_settles_in_the_boundary_layer_at_the_hand_balance():
    """The bound rule (fractions null): U1 = 3 sqrt(3) k D, the 10 kg payload comes to rest
    inside the layer where 0.5 (1 - x^2) U1 x + 0.5 (1 + x^2) Kp phi x = B^-1 (G_plant - G_db)."""
    ev = _evaluation(ControllerSettings(switching_torque_fraction=None))
    assert not ev.failed, ev.reason
    c = ev.settings.controller_settings
    assert c.switching_torque_fraction is None and c.disturbance_bound_N_m is not None
    model = ev.controller_model
    u1 = model.switching_torque_N_m[0]
    bound = np.array(c.disturbance_bound_N_m)
    np.testing.assert_allclose(u1, SWITCHING_PEAK_FACTOR * c.switching_safety_factor * bound)
    run = ev.runs[1]
    assert run.payload_kg == 10.0
    q, q_ref = run.q_rad[-1], ev.trajectory.stops[-1].q
    assert np.abs(run.v_rad_per_s[-1]).max() < 1e-8  # at rest
    phi = model.boundary_layer_rad
    x = (model.B.T @ (q_ref - q)) / phi
    assert np.abs(x).max() < 1.0  # inside the layer
    g_plant = paper.static_torque(paper_parameters(ev.design, payload_kg=10.0), q)
    disturbance = model.B_inv @ (g_plant - model.gravity.at(q))
    held = 0.5 * (1 - x**2) * u1 * x + 0.5 * (1 + x**2) * model.kp * phi * x
    np.testing.assert_allclose(held, disturbance, rtol=0, atol=1e-6 * np.abs(disturbance).max())
    # The old fractions of the torque limit leave the 10 kg error outside the layer.
    old = _evaluation(ControllerSettings(switching_torque_fraction=(0.02, 0.005)))
    e_old = np.abs(old.trajectory.stops[-1].q - old.runs[1].q_rad[-1]).max()
    e_new = np.abs(q_ref - q).max()
    assert e_old > 10 * e_new and e_old > phi.max()


def test_the_fractions_stay_the_default():
    """The default fractions give U = f x limit and leave the layer as given; the bound rule
    without a bound (a model built outside an evaluation) has no switching."""
    design = preset("trallfa")
    limits = np.array([d.torque_limit_N_m for d in design.drives.as_tuple()])
    ev = _evaluation(ControllerSettings())
    model = ev.controller_model
    assert ev.settings.controller_settings.disturbance_bound_N_m is None
    np.testing.assert_array_equal(model.switching_torque_N_m, [0.02 * limits, 0.005 * limits])
    np.testing.assert_array_equal(model.boundary_layer_rad, [2e-3] * 3)
    rule = ControllerSettings(switching_torque_fraction=None)
    bare = build_controller_model(design, rule, q_nominal=ev.trajectory.q_start)
    np.testing.assert_array_equal(bare.switching_torque_N_m, np.zeros((2, 3)))


def test_the_bound_rule_runs_the_same_on_drake():
    """Both engines get the evaluation's per-design bound: the same rest pose."""
    from dataclasses import replace

    settings = EvaluationSettings(
        controller="sliding_mode",
        engine="batch",
        payloads_kg=(10.0,),
        workspace_grid=5,
        controller_settings=ControllerSettings(switching_torque_fraction=None),
    )
    batch = evaluate(preset("trallfa"), TASK, settings)
    drake = evaluate(preset("trallfa"), TASK, replace(settings, engine="drake"))
    assert not batch.failed and not drake.failed, (batch.reason, drake.reason)
    np.testing.assert_allclose(batch.runs[0].q_rad[-1], drake.runs[0].q_rad[-1], atol=1e-7)
