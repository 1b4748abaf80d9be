"""MRAC's adapted gains logged over time (``extras["controller_memory"]``) on both engines.

The memory is the law's (Kp, Kd, Ka) per drive at the log samples, held like the torque;
the batch engine and the Drake diagram give the same history (to 1e-8 of the largest gain;
measured 5.7e-10 on this run, 10 kg on trallfa's two-stop cycle);
it starts at the initial gains (after the initialization update), stays within the
projection bounds, and does move under a payload the model lacks.
"""

from __future__ import annotations

import numpy as np
from helpers.factories import preset
from test_models.test_batch_engine import _two_stop_task

from design.settings import ControllerSettings, SimulationSettings
from models.batch.engine import Run, simulate_batch
from models.controllers import build_controller_model
from models.simulation import simulate
from models.trajectory import plan


def test_mrac_memory_is_logged_and_equal_on_both_engines():
    design, task = preset("trallfa"), _two_stop_task("trallfa")
    trajectory = plan(design, task, schedule="decoupled_waist")
    cs, sim = ControllerSettings(), SimulationSettings()
    drake = simulate(
        design=design,
        trajectory=trajectory,
        controller="mrac",
        payload_kg=10.0,
        controller_settings=cs,
        settings=sim,
    )
    (ours,) = simulate_batch(
        [Run(design, trajectory, 10.0)], controller="mrac", controller_settings=cs, settings=sim
    )
    m_d, m_o = drake.extras["controller_memory"], ours.extras["controller_memory"]
    assert m_d.shape == m_o.shape == (drake.t_s.size, 9)
    scale = np.abs(m_d).max(0)
    np.testing.assert_allclose(m_o, m_d, rtol=0, atol=1e-8 * scale.max())
    model = build_controller_model(design, cs, q_nominal=trajectory.q_start)
    k0 = np.concatenate([model.kp, model.kd, model.nominal_inertia_kg_m2])
    assert np.all(m_o >= 0.1 * k0 - 1e-9) and np.all(m_o <= 10.0 * k0 + 1e-9)
    np.testing.assert_allclose(m_o[0], k0, rtol=1e-3)  # one Euler step from k0 at t = 0
    assert np.abs(m_o[-1] - k0).max() > 1e-3 * k0.max()  # the gains adapted


def test_a_law_without_memory_logs_an_empty_history():
    design, task = preset("trallfa"), _two_stop_task("trallfa")
    trajectory = plan(design, task, schedule="decoupled_waist")
    (ours,) = simulate_batch([Run(design, trajectory, 0.0)], controller="pd_gravity_table")
    assert ours.extras["controller_memory"].shape == (ours.t_s.size, 0)
