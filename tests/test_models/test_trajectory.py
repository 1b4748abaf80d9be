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


def _three_stops() -> Task:
    return Task(
        name="three",
        setpoints=(
            SetPoint(name="a", joints_rad=(-1.0, 0.4, 0.6), dwell_s=0.3),
            SetPoint(name="b", joints_rad=(0.8, 0.7, 0.2), dwell_s=0.5),
            SetPoint(name="c", joints_rad=(0.1, 0.2, 1.0), dwell_s=0.4),
        ),
        cyclic=True,
    )


def test_a_step_reference_is_the_set_points_held_and_dwells_when_the_trapezoid_does():
    """The step profile: the reference is piecewise constant at the set-points' joint
    angles (each from its move's start until the next move), with zero velocity and
    acceleration; its stops (moves given the trapezoid's time) fall at the trapezoid
    plan's times, on every schedule; the watchdog's tool test is off inside the moves."""
    design = preset("trallfa")
    task = _three_stops()
    joints = [np.array(sp.joints_rad) for sp in task.setpoints]
    for schedule in SCHEDULES:
        step = plan(design, task, schedule=schedule, profile="step")
        trap = plan(design, task, schedule=schedule, profile="trapezoid")
        assert step.duration_s == trap.duration_s
        for s, t in zip(step.stops, trap.stops, strict=True):
            assert (s.name, s.t_arrive_s, s.t_leave_s) == (t.name, t.t_arrive_s, t.t_leave_s)
        t = np.linspace(0.0, step.duration_s, 7001)
        q, v, a = step.sample(t)
        assert not v.any() and not a.any()
        starts = [0.0] + [s.t_leave_s for s in step.stops[:-1]]  # each move's start
        targets = [1, 2, 0]
        for i, (t0, target) in enumerate(zip(starts, targets, strict=True)):
            end = starts[i + 1] if i + 1 < len(starts) else step.duration_s + 1.0
            held = (t >= t0) & (t < end)
            if schedule == "decoupled_waist":  # the waist steps first, then the arm
                arm_t0 = min(
                    w.t0
                    for w in step.windows
                    if w.joint != 0 and t0 <= w.t0 < step.stops[i].t_arrive_s
                )
                assert arm_t0 > t0
                np.testing.assert_allclose(q[held, 0], joints[target][0], atol=1e-12)
                early = held & (t < arm_t0)
                previous = joints[targets[i - 1]] if i else joints[0]
                np.testing.assert_allclose(q[early, 1:], np.tile(previous[1:], (early.sum(), 1)))
                held &= t >= arm_t0
            np.testing.assert_allclose(
                q[held], np.tile(joints[target], (held.sum(), 1)), atol=1e-12
            )
        watched = step.tool_watched(t)
        in_dwell = np.zeros_like(watched)
        for s in step.stops:
            in_dwell |= (t >= s.t_arrive_s) & (t <= s.t_leave_s)
        np.testing.assert_array_equal(watched, in_dwell)
        assert trap.tool_watched(t).all()


def test_sample_table_is_each_trajectorys_sample_bit_for_bit():
    """The batch engine's reference table (every trapezoid window of every trajectory in
    one numpy pass, a window's position past its end taken once) holds exactly what each
    trajectory's own ``sample`` gives, at grid times and at unsorted or repeated ones
    (which sample one by one), for every schedule and profile, parallelogram elbow too."""
    from design.loader import ROOT
    from design.task import load_task
    from models.trajectory import sample_table

    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    base = preset("trallfa")
    designs = (base, replace(base, elbow_actuation="parallelogram"))
    trajectories = [
        plan(d, task, schedule=s, profile=p)
        for d in designs
        for s in SCHEDULES
        for p in ("trapezoid", "quintic", "step")
    ]
    end = max(t.duration_s for t in trajectories)
    grid = np.arange(int(end / 0.002) + 8) * 0.002
    rng = np.random.default_rng(0)
    for times in (grid, np.sort(rng.uniform(-1.0, end + 1.0, 500)), rng.uniform(0, end, 50)):
        table = sample_table(trajectories, times)
        for i, trajectory in enumerate(trajectories):
            expected = np.hstack(trajectory.sample(times))
            assert np.array_equal(table[i], expected)
            assert np.array_equal(np.signbit(table[i]), np.signbit(expected))


def _fields(trajectory) -> tuple:
    """Every number and name of a plan, to compare two plans exactly."""
    stops = [(s.name, tuple(s.q), s.t_arrive_s, s.t_leave_s) for s in trajectory.stops]
    return (
        tuple(trajectory.q_start),
        trajectory.windows,
        stops,
        trajectory.duration_s,
        trajectory.schedule,
        trajectory.profile,
        tuple(trajectory.to_joint.ravel()),
    )


def test_designs_differing_only_in_mass_share_one_fixed_pace_plan():
    """At a fixed pace, designs of the counterweight study's grid (masses and the
    counterweight's distance) get one plan, made once and equal to each design's own
    ``plan``; a design differing in what the plan reads (a length, a drive) gets its own,
    and at the drive-limited pace (which reads the masses) no plan is shared."""
    from design.loader import ROOT
    from design.space import set_field
    from design.study import load_study
    from models.trajectory import planned_cycle

    study = load_study(ROOT / "studies/trallfa_counterweight.yaml")
    settings, task = study.spec.evaluation, study.task
    base = preset("trallfa")
    heavy = set_field(set_field(base, "counterweight.mass_kg", 41.0), "link3.mass_kg", 7.5)
    heavy = set_field(heavy, "counterweight.distance_m", 0.33)
    first, second = planned_cycle(base, task, settings), planned_cycle(heavy, task, settings)
    assert second is first
    assert _fields(first) == _fields(plan(heavy, task, schedule=settings.schedule))
    assert not first.q_start.flags.writeable  # shared: no caller may change it
    longer = set_field(base, "link2.length_m", base.link2.length_m * 1.01)
    slower = replace(base, drives=base.drives.with_each(planning_speed_fraction=0.8))
    for other in (longer, slower):
        own = planned_cycle(other, task, settings)
        assert own is not first
        assert _fields(own) == _fields(plan(other, task, schedule=settings.schedule))
        assert _fields(own) != _fields(first)
    paced = replace(settings, pace="drive_limited")
    assert planned_cycle(base, task, paced) is not planned_cycle(base, task, paced)
