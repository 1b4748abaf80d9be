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
    limit = design.drives.elbow.planning_speed_rad_per_s  # the preset keeps a 10% margin
    assert limit == 0.9 * design.drives.elbow.speed_limit_rad_per_s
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


def test_the_planner_cruises_at_the_planning_speed_fraction_of_the_limit():
    """A long waist move cruises at exactly planning_speed_fraction x its speed limit, and a
    fraction of 1 (the default) reaches the limit itself."""
    task = Task(
        name="turn",
        setpoints=(
            SetPoint(name="a", joints_rad=(-2.0, 0.3, 0.9), dwell_s=0.0),
            SetPoint(name="b", joints_rad=(2.0, 0.3, 0.9), dwell_s=0.0),
        ),
        cyclic=False,
    )
    base = preset("trallfa")
    for fraction in (1.0, 0.9, 0.5):
        waist = replace(base.drives.waist, planning_speed_fraction=fraction)
        design = replace(base, drives=replace(base.drives, waist=waist))
        traj = plan(design, task)
        _, v, _ = traj.sample(np.linspace(0.0, traj.duration_s, 20001))
        peak = np.abs(v[:, 0]).max()
        assert abs(peak - fraction * waist.speed_limit_rad_per_s) < 1e-12 * peak, fraction
