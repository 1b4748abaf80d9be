"""Joint-space motion between set-points: profiles, schedules and the cycle.

Profiles (one joint, distance D, limits v_max, a_max):

* ``trapezoid``: constant acceleration a_max, cruise, constant deceleration.
  Fastest time T = |D|/v_max + v_max/a_max, or 2 sqrt(|D|/a_max) when v_max is
  never reached.  Stretched to a longer T it cruises at
  v = (a T - sqrt(a^2 T^2 - 4 a |D|)) / 2.
* ``quintic``: s = D (10 u^3 - 15 u^4 + 6 u^5), u = t/T, zero velocity and
  acceleration at both ends; peak speed 15 D / (8 T) and peak acceleration
  10 D / (sqrt(3) T^2) set the fastest T.
* ``step``: no profile at all: the set-point handed to each servo at once, as the
  limited-sequence robots of the paper's Figure 1 command their joints.  The reference
  jumps to the next set-point's angles at the move's start (q(t) = q0 + D for t >= t0)
  with zero reference velocity and acceleration, and is held through the move and the
  dwell.  The move time, the servo's allowance before the dwell starts, is the
  trapezoid's fastest time (so a step cycle is as long as the trapezoid one, and the
  dwells start at the same times); how the joints actually get there is the servos'
  business: their gains and the drives' limits (a step-commanded servo saturates).

* ``drive_limited`` (a pace, not a profile one chooses: ``plan(..., pacer=...)``): each
  move's straight joint path traversed as fast as the design's drives allow, the
  time-optimal s(t) of models/pacing.py (Drake's Toppra) shared by the joints that move
  together (``PacedWindow``), sampled exactly from its piecewise polynomial.

Each drive's profile cruises at most at its planning speed,
``planning_speed_fraction`` times its speed limit (design/arm.py ``Drive``), so that the
servo's overshoot of the reference stays within the limit.

Schedules (how the three joints share a move):

* ``simultaneous``: all joints start together and arrive together (each
  stretched to the slowest joint's time);
* ``decoupled_waist``: the paper's section 4(b): the waist moves alone, then
  shoulder and elbow move together with the waist still;
* ``uncoordinated``: each joint runs its own fastest profile from the same
  start, as the limited-sequence robots of the paper's Figure 1; the next
  move starts when the last joint arrives.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from design.arm import ArmDesign
from design.settings import PROFILES as PROFILES  # the planned profiles, named in design/
from design.settings import SCHEDULES as SCHEDULES
from design.settings import EvaluationSettings
from design.task import Task
from models.kinematics import inverse_kinematics
from models.pacing import DrivePacer, HoldingDemand, PathTiming
from models.plant import actuation_matrix

Profile = Literal["trapezoid", "quintic", "step"]
Schedule = Literal["simultaneous", "decoupled_waist", "uncoordinated"]


def fastest_time_s(distance: float, *, v_max: float, a_max: float, profile: Profile) -> float:
    """Shortest duration of a rest-to-rest move of ``distance`` (rad) within the limits;
    for ``step``, the servo's allowance: the trapezoid's fastest time."""
    d = abs(distance)
    if d == 0.0:
        return 0.0
    if profile == "quintic":
        return max(15.0 * d / (8.0 * v_max), np.sqrt(10.0 * d / (np.sqrt(3.0) * a_max)))
    if d >= v_max**2 / a_max:
        return d / v_max + v_max / a_max
    return 2.0 * np.sqrt(d / a_max)


@dataclass(frozen=True)
class Window:
    """One joint moving from ``q0`` by ``distance`` over [t0, t0 + duration] (s, rad)."""

    joint: int
    t0: float
    duration: float
    q0: float
    distance: float
    profile: Profile
    a_max: float

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times ``t`` inside the window."""
        T, d = self.duration, self.distance
        tau = np.clip(t - self.t0, 0.0, T)
        sign = np.sign(d)
        if self.profile == "step":  # the set-point at once from t0 on; no velocity
            zero = np.zeros_like(tau)
            return self.q0 + np.where(t >= self.t0, d, 0.0), zero, zero
        if self.profile == "quintic":
            u = tau / T
            s = d * (10 * u**3 - 15 * u**4 + 6 * u**5)
            sd = d * (30 * u**2 - 60 * u**3 + 30 * u**4) / T
            sdd = d * (60 * u - 180 * u**2 + 120 * u**3) / T**2
            return self.q0 + s, sd, sdd
        return _trapezoid(tau, self.q0, sign, self.a_max, T, *_trapezoid_constants(self))


def _trapezoid_constants(w: Window) -> tuple:
    """A trapezoid window's scalars, as its ``sample`` computes them: the cruise speed v,
    the acceleration phase's length ta, the deceleration's start T - ta (s), a / 2, the
    acceleration phase's distance a ta^2 / 2 and |D|."""
    a, T, d = w.a_max, w.duration, w.distance
    disc = max(a * a * T * T - 4.0 * a * abs(d), 0.0)
    v = (a * T - np.sqrt(disc)) / 2.0
    ta = v / a
    return v, ta, T - ta, 0.5 * a, 0.5 * a * ta**2, abs(d)


def _trapezoid(tau, q0, sign, a, T, v, ta, t_down, half_a, s_a, distance) -> tuple:
    """Position, velocity and acceleration of trapezoid windows at their clocks ``tau``
    (s, clipped to [0, T]), from ``_trapezoid_constants``: one window's (scalars) or one
    value per sample (arrays, many windows at once), the same arithmetic either way."""
    up = tau < ta
    down = tau > t_down
    s = np.where(up, half_a * tau**2, s_a + v * (tau - ta))
    s = np.where(down, distance - half_a * (T - tau) ** 2, s)
    sd = np.where(up, a * tau, np.where(down, a * (T - tau), v))
    sdd = np.where(up, a, np.where(down, -a, 0.0))
    return q0 + sign * s, sign * sd, sign * sdd


@dataclass(frozen=True, eq=False)
class PacedWindow:
    """One drive moving from ``q0`` by ``distance`` over [t0, t0 + duration] (s, rad) on the
    time scaling ``timing`` (s from 0 to 1) that the drives moving with it share:
    q = q0 + distance s(t - t0), so v = distance s', a = distance s''."""

    joint: int
    t0: float
    q0: float
    distance: float
    timing: PathTiming
    profile: str = "drive_limited"

    @property
    def duration(self) -> float:
        return self.timing.duration_s

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times ``t`` inside the window."""
        s, sd, sdd = self.timing.sample(np.asarray(t, float) - self.t0)
        d = self.distance
        return self.q0 + d * s, d * sd, d * sdd


@dataclass(frozen=True)
class Stop:
    """The arm at set-point ``name``: arrives at ``t_arrive_s``, leaves at ``t_leave_s``."""

    name: str
    q: np.ndarray
    t_arrive_s: float
    t_leave_s: float


@dataclass(frozen=True)
class JointTrajectory:
    """A planned cycle: q(t), v(t), a(t) for t in [0, duration_s].

    The profiles run in the drives' own (actuated) coordinates y = B^T q, so each
    drive's speed and acceleration limits bound its own motion (for a parallelogram
    elbow, phi's); ``to_joint`` = B^-T maps them back to joint angles.
    """

    q_start: np.ndarray
    windows: tuple[Window | PacedWindow, ...]
    stops: tuple[Stop, ...]
    duration_s: float
    schedule: str
    profile: str
    to_joint: np.ndarray = field(default_factory=lambda: np.eye(3))

    def breakpoints(self) -> np.ndarray:
        """Times where a profile's acceleration jumps (s): window ends and, for trapezoids,
        the ends of the acceleration phases; peaks of torque and power sit there."""
        out = []
        for w in self.windows:
            out += [w.t0, w.t0 + w.duration]
            if w.profile == "trapezoid":
                a, T, d = w.a_max, w.duration, abs(w.distance)
                v = (a * T - np.sqrt(max(a * a * T * T - 4.0 * a * d, 0.0))) / 2.0
                out += [w.t0 + v / a, w.t0 + T - v / a]
            elif w.profile == "drive_limited":  # s'' changes at every grid segment
                out += list(w.t0 + w.timing.breaks_s)
        return np.unique(np.clip(out, 0.0, self.duration_s))

    @functools.cached_property
    def _y_start(self) -> np.ndarray:
        """The drives' coordinates y = B^T q at the start (rad), solved once per plan."""
        return np.linalg.solve(self.to_joint, self.q_start)

    def tool_watched(self, t) -> np.ndarray:
        """Whether the watchdog's tool test applies at times ``t`` (s): (len(t),) bool.
        Always, except inside a ``step`` move: there the reference has jumped to the next
        set-point, so the tool is far from it by design until the servos arrive, and only
        the dwells (and the speed and finiteness tests) watch the run."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.ones(t.shape, bool)
        for w in self.windows:
            if w.profile == "step":
                out &= ~((t >= w.t0) & (t < w.t0 + w.duration))
        return out

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, v, a) at times ``t`` (s), each shaped (len(t), 3); rad, rad/s, rad/s^2."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        q = np.tile(self._y_start, (t.size, 1))
        v = np.zeros_like(q)
        a = np.zeros_like(q)
        if t.size == 1:  # a continuous loop's one time: the same values, less indexing
            _sample_one(self.windows, t, q, v, a)
            m = self.to_joint.T
            return q @ m, v @ m, a @ m
        for w in self.windows:
            after = np.flatnonzero(t >= w.t0)  # each window sampled from its start only
            if not after.size:
                continue
            qs, vs, as_ = w.sample(t[after])
            inside = t[after] <= w.t0 + w.duration
            q[after, w.joint] = qs
            v[after[inside], w.joint] = vs[inside]
            a[after[inside], w.joint] = as_[inside]
        m = self.to_joint.T
        return q @ m, v @ m, a @ m


def _sample_one(windows, t: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
    """``JointTrajectory.sample``'s loop at one time ``t`` (a 1-element array), filling the
    (1, 3) drive-coordinate rows q, v, a: each window from its start on, its position held
    past its end, its rates only inside it, the later window of a joint winning."""
    now = t[0]
    for w in windows:
        if not now >= w.t0:
            continue
        qs, vs, as_ = w.sample(t)
        q[0, w.joint] = qs[0]
        if now <= w.t0 + w.duration:
            v[0, w.joint] = vs[0]
            a[0, w.joint] = as_[0]


def sample_table(trajectories, t) -> np.ndarray:
    """Each trajectory's ``sample`` at the same sorted times ``t`` (s), stacked:
    (trajectories, len(t), 9) of q, v, a.  The trapezoid windows of every trajectory are
    evaluated in one numpy pass (each window's own arithmetic, so every value is the one
    ``sample`` gives); a trajectory with other windows samples by itself."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.empty((len(trajectories), t.size, 9))
    batched = []
    for i, trajectory in enumerate(trajectories):
        if _trapezoids(trajectory) and bool(np.all(t[1:] >= t[:-1])):
            batched.append(i)
        else:
            out[i] = np.hstack(trajectory.sample(t))
    windows = [w for i in batched for w in trajectories[i].windows]
    # Each window's samples: its times in [t0, t0 + T], then, when there is one, the
    # first time past its end, whose position holds from there on (its clock is clipped).
    lo = np.searchsorted(t, [w.t0 for w in windows], "left")
    hi = np.searchsorted(t, [w.t0 + w.duration for w in windows], "right")
    stop = np.minimum(hi + 1, t.size)
    values = _trapezoid_samples(windows, t, lo, stop)
    start = np.concatenate([[0], np.cumsum(stop - lo)[:-1]]).astype(int)
    at = 0
    for i in batched:
        trajectory = trajectories[i]
        k = slice(at, at + len(trajectory.windows))
        at = k.stop
        spans = zip(trajectory.windows, lo[k], hi[k], start[k])
        for c, x in enumerate(_assembled(trajectory, t.size, spans, values)):
            out[i, :, 3 * c : 3 * c + 3] = x
    return out


def _trapezoids(trajectory: JointTrajectory) -> bool:
    """Whether every window of the trajectory is a trapezoid ``Window``."""
    return all(isinstance(w, Window) and w.profile == "trapezoid" for w in trajectory.windows)


def _trapezoid_samples(windows: list[Window], t, lo, stop) -> tuple:
    """(q, v, a) of each window at its times t[lo:stop], concatenated window by window."""
    counts = stop - lo
    if not counts.sum():
        return np.zeros(0), np.zeros(0), np.zeros(0)
    index = np.concatenate([np.arange(a, b) for a, b in zip(lo, stop)])
    constants = np.array([_trapezoid_constants(w) for w in windows], float).T
    scalars = np.array([(w.t0, w.q0, np.sign(w.distance), w.a_max, w.duration) for w in windows])
    t0, q0, sign, a, T = (np.repeat(x, counts) for x in scalars.T)
    tau = np.clip(t[index] - t0, 0.0, T)
    return _trapezoid(tau, q0, sign, a, T, *(np.repeat(x, counts) for x in constants))


def _assembled(trajectory: JointTrajectory, n: int, spans, values) -> tuple:
    """``sample``'s (q, v, a) at n times from its windows' samples: ``spans`` (window, lo,
    hi, start) say where each window's samples are in ``values`` and in time."""
    q = np.tile(np.linalg.solve(trajectory.to_joint, trajectory.q_start), (n, 1))
    v = np.zeros_like(q)
    a = np.zeros_like(q)
    for w, lo, hi, start in spans:  # in order: a later window overwrites an earlier one
        inside = slice(start, start + hi - lo)
        q[lo:hi, w.joint] = values[0][inside]
        v[lo:hi, w.joint] = values[1][inside]
        a[lo:hi, w.joint] = values[2][inside]
        if hi < n:
            q[hi:, w.joint] = values[0][inside.stop]
    m = trajectory.to_joint.T
    return q @ m, v @ m, a @ m


def _move(
    q0: np.ndarray,
    q1: np.ndarray,
    t0: float,
    design: ArmDesign,
    *,
    schedule: Schedule,
    profile: Profile,
) -> tuple[list[Window], float]:
    """The windows of one move (in actuated coordinates) and its end time."""
    drives = design.drives.as_tuple()
    dist = q1 - q0
    fastest = [
        fastest_time_s(
            dist[j],
            v_max=drives[j].planning_speed_rad_per_s,  # the speed limit less its margin
            a_max=drives[j].acceleration_limit_rad_per_s2,
            profile=profile,  # step: the trapezoid's time, the servo's allowance
        )
        for j in range(3)
    ]
    starts, durations = [t0] * 3, list(fastest)
    if schedule == "simultaneous":
        durations = [max(fastest)] * 3
    elif schedule == "decoupled_waist":
        arm = max(fastest[1], fastest[2])
        starts = [t0, t0 + fastest[0], t0 + fastest[0]]
        durations = [fastest[0], arm, arm]
    windows = [
        Window(
            j,
            starts[j],
            durations[j],
            float(q0[j]),
            float(dist[j]),
            profile,
            drives[j].acceleration_limit_rad_per_s2,
        )
        for j in range(3)
        if durations[j] > 0.0 and dist[j] != 0.0
    ]
    end = max([t0, *(w.t0 + w.duration for w in windows)])
    return windows, end


def _legs(
    y0: np.ndarray, y1: np.ndarray, schedule: Schedule
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The straight legs (actuated coordinates) of one drive-limited move: the whole move
    (``simultaneous``), or the waist's and then the arm's (``decoupled_waist``); legs of
    zero length left out."""
    if schedule == "simultaneous":
        legs = [(y0, y1)]
    elif schedule == "decoupled_waist":
        corner = np.array([y1[0], y0[1], y0[2]])
        legs = [(y0, corner), (corner, y1)]
    else:
        raise ValueError(f"pace drive_limited has no common path for schedule {schedule!r}")
    return [(a, b) for a, b in legs if np.any(b - a != 0.0)]


def _paced_move(
    y0: np.ndarray,
    y1: np.ndarray,
    t0: float,
    design: ArmDesign,
    *,
    schedule: Schedule,
    pacer: DrivePacer,
) -> tuple[list[PacedWindow], float]:
    """The windows of one drive-limited move (actuated coordinates) and its end time: each
    of its ``_legs`` on its time-optimal scaling."""
    to_joint = np.linalg.inv(actuation_matrix(design.elbow_actuation).T)
    windows: list[PacedWindow] = []
    t = t0
    for a, b in _legs(y0, y1, schedule):
        dist = b - a
        timing = pacer.timing(to_joint @ a, to_joint @ b)
        windows += [
            PacedWindow(j, t, float(a[j]), float(dist[j]), timing)
            for j in range(3)
            if dist[j] != 0.0
        ]
        t += timing.duration_s
    return windows, t


def paced_paths(design: ArmDesign, task: Task, schedule: Schedule) -> list[tuple[str, tuple]]:
    """Every straight joint path the drive-limited pace times over the cycle, in order:
    (label "FROM -> TO", (q0, q1) joint angles in rad)."""
    joints = setpoint_joints(design, task)
    b = actuation_matrix(design.elbow_actuation)
    to_joint = np.linalg.inv(b.T)
    order = list(range(len(joints))) + ([0] if task.cyclic else [])
    out = []
    for prev, nxt in itertools.pairwise(order):
        label = f"{task.setpoints[prev].name} -> {task.setpoints[nxt].name}"
        for a, c in _legs(b.T @ joints[prev], b.T @ joints[nxt], schedule):
            out.append((label, (to_joint @ a, to_joint @ c)))
    return out


def setpoint_joints(design: ArmDesign, task: Task) -> list[np.ndarray]:
    """Each set-point's joint angles: given, or by inverse kinematics on its elbow branch."""
    out = []
    for sp in task.setpoints:
        if sp.joints_rad is not None:
            out.append(np.array(sp.joints_rad, dtype=float))
        else:
            out.append(inverse_kinematics(design, sp.position_m, elbow=sp.elbow))
    return out


def plan(
    design: ArmDesign,
    task: Task,
    *,
    schedule: Schedule = "simultaneous",
    profile: Profile = "trapezoid",
    pacer: DrivePacer | None = None,
) -> JointTrajectory:
    """Plan the task's cycle: from rest at the first set-point through each, dwelling at each.

    The cycle returns to the first set-point (and dwells there) when ``task.cyclic``.
    With a ``pacer`` (the ``drive_limited`` pace) each move is time-optimal within the
    design's drives instead of on ``profile``.
    Raises models.kinematics.Unreachable for a set-point the arm cannot reach, and
    models.pacing.PaceInfeasible for a move no speed keeps within the drives.
    """
    joints = setpoint_joints(design, task)
    b = actuation_matrix(design.elbow_actuation)
    actuated = [b.T @ q for q in joints]  # y = B^T q: what each drive turns
    order = list(range(len(joints))) + ([0] if task.cyclic else [])
    windows: list[Window | PacedWindow] = []
    stops: list[Stop] = []
    t = 0.0
    for prev, nxt in itertools.pairwise(order):
        if pacer is not None:
            move, t = _paced_move(
                actuated[prev], actuated[nxt], t, design, schedule=schedule, pacer=pacer
            )
        else:
            move, t = _move(
                actuated[prev], actuated[nxt], t, design, schedule=schedule, profile=profile
            )
        windows += move
        sp = task.setpoints[nxt]
        stops.append(Stop(sp.name, joints[nxt], t, t + sp.dwell_s))
        t += sp.dwell_s
    return JointTrajectory(
        joints[0],
        tuple(windows),
        tuple(stops),
        t,
        schedule,
        "drive_limited" if pacer is not None else profile,
        np.linalg.inv(b.T),
    )


def cycle_pacer(design: ArmDesign, settings: EvaluationSettings) -> DrivePacer:
    """The drive-limited pace's pacer of an evaluation: at the heaviest payload, within its
    torque margin."""
    return DrivePacer(
        design=design,
        payload_kg=max(settings.payloads_kg),
        torque_margin=settings.pace_torque_margin,
    )


def cycle_holding_demand(
    design: ArmDesign, task: Task, settings: EvaluationSettings
) -> HoldingDemand:
    """The worst holding demand (models/pacing.HoldingDemand) over every path of the cycle
    the drive-limited pace would time (``paced_paths``), its ``move`` their index."""
    paths = [qq for _, qq in paced_paths(design, task, settings.schedule)]
    return cycle_pacer(design, settings).holding_demand(paths)


def planned_cycle(design: ArmDesign, task: Task, settings: EvaluationSettings) -> JointTrajectory:
    """The cycle an evaluation runs: ``plan`` on its schedule and profile at its pace
    (``drive_limited``: time-optimal at the heaviest payload within the torque margin).
    At a fixed pace the plan reads only ``fixed_pace_key``'s fields of the design, so
    designs that differ elsewhere (masses, a counterweight) share one plan, made once."""
    if settings.pace == "drive_limited":  # the pacer's torques: the plan depends on masses
        pacer = cycle_pacer(design, settings)
        return plan(design, task, schedule=settings.schedule, profile=settings.profile, pacer=pacer)
    key = (fixed_pace_key(design), task, settings.schedule, settings.profile)
    found = _FIXED_PACE_PLANS.get(key)
    if found is None:
        found = _read_only(plan(design, task, schedule=settings.schedule, profile=settings.profile))
        if len(_FIXED_PACE_PLANS) >= _FIXED_PACE_PLANS_KEPT:
            _FIXED_PACE_PLANS.clear()  # a new study's designs: the old plans are done with
        _FIXED_PACE_PLANS[key] = found
    return found


#: Fixed-pace plans by (``fixed_pace_key``, task, schedule, profile), at most
#: ``_FIXED_PACE_PLANS_KEPT`` of them.
_FIXED_PACE_PLANS: dict[tuple, JointTrajectory] = {}
_FIXED_PACE_PLANS_KEPT = 256


def fixed_pace_key(design: ArmDesign) -> tuple:
    """All that ``plan`` without a pacer reads of a design: the lengths inverse kinematics
    reads (l1, l2, l3, h), the elbow's actuation (B) and the drives (their position ranges,
    planning speeds and acceleration limits)."""
    waist = design.waist
    lengths = (waist.shoulder_offset_m, design.link2.length_m, design.gripper.tool_distance_m)
    return (*lengths, waist.shoulder_height_m, design.elbow_actuation, design.drives)


def _read_only(trajectory: JointTrajectory) -> JointTrajectory:
    """``trajectory`` with its arrays read-only: a shared plan no caller may change."""
    for x in (trajectory.q_start, trajectory.to_joint, *(s.q for s in trajectory.stops)):
        x.flags.writeable = False
    return trajectory
