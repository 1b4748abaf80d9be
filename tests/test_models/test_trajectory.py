"""Planned profiles respect each drive's limits in its own coordinates."""

from dataclasses import replace

import numpy as np
from helpers.factories import preset

from design.task import SetPoint, Task
from models.trajectory import SCHEDULES, plan


def test_parallelogram_elbow_speed_is_phi_rate():
    """A parallelogram elbow motor turns phi: phi' (not theta3') must stay within its limit."""
    design = replace(preset("trallfa"), elbow_actuation="parallelogram")
    task = Task(
        name="swing",
        setpoints=(
            SetPoint(name="a", joints_rad=(0.0, -0.5, -1.2), dwell_s=0.0),
            SetPoint(name="b", joints_rad=(0.0, 0.5, 1.2), dwell_s=0.0),
        ),
        cyclic=False,
    )
    limit = design.drives.elbow.speed_limit_rad_per_s
    for schedule in SCHEDULES:
        traj = plan(design, task, schedule=schedule)
        t = np.unique(np.concatenate([np.linspace(0, traj.duration_s, 20001), traj.breakpoints()]))
        _, v, a = traj.sample(t)
        phi_rate = v[:, 1] + v[:, 2]
        assert np.abs(phi_rate).max() <= limit * (1 + 1e-12)
        assert np.abs(phi_rate).max() >= 0.999 * limit  # the elbow drive is the slow one here
        assert np.abs(
            a[:, 1] + a[:, 2]
        ).max() <= design.drives.elbow.acceleration_limit_rad_per_s2 * (1 + 1e-12)
        q_end, _, _ = traj.sample(traj.duration_s)
        np.testing.assert_allclose(q_end[0], (0.0, 0.5, 1.2), atol=1e-12)
