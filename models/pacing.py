"""The drive-limited pace: the fastest traversal of a straight joint-space move that a
design's drives allow (Drake's time-optimal path parameterisation, ``Toppra``).

A move of the schedule is a straight segment q(s) = q0 + s (q1 - q0), s in [0, 1], so
q' = dq, q'' = 0 and the rigid joint torque along it is
tau(s) = M(q(s)) dq s'' + (dq^T C dq)(s) s'^2 + g(q(s)), linear in (s'', s'^2) at each
point: Toppra (Pham and Pham, IEEE T-RO 2018) finds the time-optimal s(t) under those
linear limits by reachability analysis on a grid of s.  The limits, per drive i in its own
(actuated) coordinate y = B^T q, dy = B^T dq:

* speed: |dy_i| s' <= its planning speed (``Drive.planning_speed_rad_per_s``); as the
  planning speed is at most the speed limit, the torque-speed envelope's corner
  (models/drives.py ``TorqueEnvelope``), the full torque limit holds at every planned speed;
* acceleration: |dy_i| s'' <= its acceleration limit;
* torque: the motor torque u = B^-1 (tau + friction) within (1 - margin) of its limit, the
  margin left for the servo's correction of what the plan does not know (an unknown
  payload, the tracking error).  Friction D v + tau_c tanh(v / v_s) is not of Toppra's
  form (it is odd in s', not quadratic), so its largest value along the move,
  D |dq| s'_max + tau_c, is reserved from each drive's torque instead.

On a straight line each drive's speed and acceleration limit is a bound on s' or s'' alone,
so the joint-space boxes Toppra takes, |dq_j| times the tightest bound, are exact.  The
torque box on joint torques is exact for a ``relative`` elbow (B = I); for a
``parallelogram`` elbow (tau2 = u2 + u3, tau3 = u3) it is the box inside the drives'
polytope that gives the elbow drive min(U3, U2 / 2): conservative, never beyond a limit.

The payload is the heaviest the evaluation carries; the servo's margin covers the others.
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np

from design.arm import JOINT_NAMES, ArmDesign, Drives
from models.plant import actuation_matrix, build_arm_plant

#: Grid intervals on s in [0, 1] of each move.  Toppra holds the limits on its grid and
#: switches on a grid point, so its time is a little above the exact optimum, by O(1 / N)
#: (tests/test_models/test_pacing.py measures it against the bang-bang closed form).
GRID_INTERVALS = 200


#: Toppra's forward-pass relaxation (``DrivePacer.timing``).
RELAXATION = 1e-6


@dataclass(frozen=True)
class HoldingDemand:
    """The largest share of its budget a drive needs to hold straight moves still
    (``DrivePacer.holding_demand``): ``ratio`` = (|static torque| + the friction's reserve)
    / the joint's torque budget (1 - margin) U (dimensionless; at 1 or above the pace
    refuses the move: a pose it cannot hold still),
    worst over the moves' grid points and the joints; that ``joint`` (0-2), the pose
    ``q_rad`` (rad), the index of its ``move``, the demand and budget (N m) and the
    ``payload_kg``."""

    ratio: float
    joint: int
    q_rad: np.ndarray
    move: int
    demand_N_m: float
    budget_N_m: float
    payload_kg: float


class PaceInfeasible(ValueError):
    """No time scaling of a move keeps the drives within their torque (less the margin);
    ``demand``: the move's holding demand (a ratio above 1 when holding it still already
    breaks the budget, at most 1 when Toppra found no parameterisation all the same)."""

    def __init__(self, message: str, demand: HoldingDemand):
        super().__init__(message)
        self.demand = demand


@dataclass(frozen=True, eq=False)
class PathTiming:
    """A time scaling s(t) of a move, s from 0 at t = 0 to 1 at t = ``duration_s``:
    piecewise polynomial, segment i on [breaks[i], breaks[i + 1]] with power-basis
    coefficients ``coefficients[i]`` in (t - breaks[i]) (s)."""

    breaks_s: np.ndarray  # (n + 1,)
    coefficients: np.ndarray  # (n, k + 1), lowest degree first

    @property
    def duration_s(self) -> float:
        return float(self.breaks_s[-1])

    def sample(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, s' (1/s) and s'' (1/s^2) at times ``tau`` in [0, duration_s] (clipped)."""
        tau = np.clip(np.asarray(tau, float), 0.0, self.duration_s)
        i = np.clip(
            np.searchsorted(self.breaks_s, tau, side="right") - 1, 0, len(self.coefficients) - 1
        )
        x = tau - self.breaks_s[i]
        c = self.coefficients[i]
        # Horner's rule for the polynomial and its first two derivatives together.
        s, sd, sdd = c[..., -1], np.zeros_like(x), np.zeros_like(x)
        for k in range(c.shape[-1] - 2, -1, -1):
            sdd = sdd * x + 2.0 * sd
            sd = sd * x + s
            s = s * x + c[..., k]
        return s, sd, sdd

    def stretched(self, factor: float) -> PathTiming:
        """The same path ``factor`` (>= 1) times slower: s_c(t) = s(t / factor), so s' falls
        by the factor and s'' by its square (coefficient k over factor^k)."""
        k = np.arange(self.coefficients.shape[-1])
        return PathTiming(self.breaks_s * factor, self.coefficients / float(factor) ** k)


def _rigid(drives: Drives) -> Drives:
    """The drives without viscous friction: Toppra's inverse dynamics must hold the rigid
    torques only, friction being reserved apart (module docstring)."""
    waist, shoulder, elbow = (
        replace(d, viscous_friction_N_m_s_per_rad=0.0) for d in drives.as_tuple()
    )
    return Drives(waist=waist, shoulder=shoulder, elbow=elbow)


def joint_torque_budget_N_m(design: ArmDesign, *, torque_margin: float) -> np.ndarray:
    """Joint-side torque (N m, (3,)) a straight move may use, friction included:
    (1 - margin) U per drive, mapped into a box of joint torques inside the drives'
    limits (exact for a relative elbow; for a parallelogram elbow the elbow gets
    min(U3, U2 / 2) and the shoulder the rest of its drive's U2)."""
    u = (1.0 - torque_margin) * np.array([d.torque_limit_N_m for d in design.drives.as_tuple()])
    if design.elbow_actuation == "parallelogram":
        elbow = min(u[2], 0.5 * u[1])
        return np.array([u[0], u[1] - elbow, elbow])
    return u


@dataclass(frozen=True, eq=False)
class DrivePacer:
    """Time-optimal moves of one design at one payload (kg), within (1 - margin) of its
    drives' torque limits; ``timing`` per straight move, ``stretch`` (>= 1) times slower
    than the fastest (a uniformly slowed time-optimal move stays within the budget: its
    torque g + (tau - g) / stretch^2 lies between the static torque g and the fastest
    move's tau)."""

    design: ArmDesign
    payload_kg: float
    torque_margin: float
    grid_intervals: int = GRID_INTERVALS
    stretch: float = 1.0

    def __post_init__(self) -> None:
        rigid = replace(self.design, drives=_rigid(self.design.drives))
        arm = build_arm_plant(design=rigid, payload_kg=self.payload_kg, clamp_effort=False)
        object.__setattr__(self, "_arm", arm)
        object.__setattr__(self, "_plant", arm.plant)
        object.__setattr__(self, "_context", arm.plant.CreateDefaultContext())
        # (q0, q1) -> the move's fastest timing: it does not depend on the stretch, so the
        # pacers ``slowed`` makes share it.
        object.__setattr__(self, "_fastest", {})

    def slowed(self, stretch: float) -> DrivePacer:
        """This pacer with every move ``stretch`` times slower: the same design, payload,
        margin and grid, sharing the plant and the fastest timings found so far (Toppra
        runs once per move for both)."""
        other = copy.copy(self)
        object.__setattr__(other, "stretch", stretch)
        return other

    def holding_demand(self, paths) -> HoldingDemand:
        """The worst holding demand along the straight moves ``paths`` ((q0, q1) joint
        angles, rad), on the grid Toppra uses: per grid point and joint, |static torque|
        (models/dynamics.static_torque, on the same plant Toppra uses) plus the friction
        reserved on that move (``move_limits``), over the joint's budget (1 - margin) U
        (``joint_torque_budget_N_m``).  At 1 or above some pose of the moves cannot be held
        still within the budget, and the pace refuses them (``timing``)."""
        from models import dynamics as dy

        budget = joint_torque_budget_N_m(self.design, torque_margin=self.torque_margin)
        grid = np.linspace(0.0, 1.0, self.grid_intervals + 1)
        q, demand, move = [], [], []
        for i, (q0, q1) in enumerate(paths):
            q0, dq = np.asarray(q0, float), np.asarray(q1, float) - np.asarray(q0, float)
            reserve = budget - move_limits(self.design, dq, self.torque_margin)[2]
            for qk in q0 + grid[:, None] * dq:
                dy.set_state(self._arm, self._context, qk)
                q.append(qk)
                demand.append(np.abs(dy.static_torque(self._arm, self._context)) + reserve)
                move.append(i)
        demand = np.array(demand)
        k, j = np.unravel_index(np.argmax(demand / budget), demand.shape)
        return HoldingDemand(
            ratio=float(demand[k, j] / budget[j]),
            joint=int(j),
            q_rad=q[k],
            move=move[k],
            demand_N_m=float(demand[k, j]),
            budget_N_m=float(budget[j]),
            payload_kg=self.payload_kg,
        )

    def _check_statics(self, q0, q1) -> None:
        """Raise PaceInfeasible, naming the joint, when holding the move still already
        needs its whole budget somewhere (at rest; no speed can help)."""
        d = self.holding_demand([(q0, q1)])
        if d.ratio >= 1.0:
            raise PaceInfeasible(
                f"holding the {JOINT_NAMES[d.joint]} still at {np.round(d.q_rad, 3).tolist()} "
                f"rad needs {d.demand_N_m:.1f} N m (static torque and the friction's "
                f"reserve), over its budget {d.budget_N_m:.1f} N m "
                f"((1 - {self.torque_margin:g}) of its limit) at payload {self.payload_kg:g} kg",
                d,
            )

    def timing(self, q0: np.ndarray, q1: np.ndarray) -> PathTiming:
        """The fastest s(t) from rest at joint angles q0 to rest at q1 (rad), ``stretch``
        times slower.  Raises PaceInfeasible when no speed keeps the drives within their
        budget."""
        key = (tuple(np.asarray(q0, float).tolist()), tuple(np.asarray(q1, float).tolist()))
        fastest = self._fastest.get(key)
        if fastest is None:
            fastest = self._fastest[key] = self._fastest_timing(q0, q1)
        return fastest if self.stretch == 1.0 else fastest.stretched(self.stretch)

    def _fastest_timing(self, q0: np.ndarray, q1: np.ndarray) -> PathTiming:
        """``timing`` at no stretch: Toppra on the straight move q0 -> q1 (rad)."""
        from pydrake.multibody.optimization import Toppra, ToppraDiscretization
        from pydrake.trajectories import PiecewisePolynomial

        v, a, box = move_limits(
            self.design, np.asarray(q1, float) - np.asarray(q0, float), self.torque_margin
        )
        self._check_statics(q0, q1)  # also a friction reserve that takes the whole budget
        grid = np.linspace(0.0, 1.0, self.grid_intervals + 1)
        path = PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.column_stack([q0, q1]))
        toppra = Toppra(path, self._plant, grid)
        toppra.AddJointVelocityLimit(-v, v)
        toppra.AddJointAccelerationLimit(-a, a)
        # Interpolation, not collocation: the limit holds at both ends of each segment's
        # constant s'', so the torque between grid points stays within it too (collocation
        # held it at the grid points only and overshot by about 3 / N between them).
        toppra.AddJointTorqueLimit(-box, box, ToppraDiscretization.kInterpolation)
        # Where the static torque is close to the budget the backward pass ends on the
        # feasible set's boundary and the forward pass's LP fails by rounding; relaxing its
        # constraints by 1e-6 (N m, rad/s, rad/s^2: far below any limit) lets it through.
        toppra.set_constraint_relaxation(RELAXATION)
        with _quiet_drake():
            s = toppra.SolvePathParameterization()
        if s is None:
            raise PaceInfeasible(
                "Toppra found no speed along the move that keeps the joint torques within "
                f"{box.round(1).tolist()} N m ((1 - {self.torque_margin:g}) of the limits, "
                f"less friction) at payload {self.payload_kg:g} kg",
                self.holding_demand([(q0, q1)]),
            )
        return _power_basis(s)


def move_limits(
    design: ArmDesign, dq: np.ndarray, torque_margin: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Toppra's joint boxes for the straight move dq (rad): speed (rad/s), acceleration
    (rad/s^2) and rigid joint torque (N m), each (3,), from the drives' planning speeds,
    acceleration limits and torque budget less the friction's largest value on the move."""
    dy = np.abs(actuation_matrix(design.elbow_actuation).T @ dq)
    drives = design.drives.as_tuple()
    moving = np.flatnonzero(dy > 0.0)
    sd_max = min(drives[i].planning_speed_rad_per_s / dy[i] for i in moving)
    sdd_max = min(drives[i].acceleration_limit_rad_per_s2 / dy[i] for i in moving)
    speed = np.abs(dq) * sd_max  # each joint's largest rate on the move
    # A joint that does not move has q' = 0: any positive box holds it, and a zero box
    # (0 <= 0) is a degenerate constraint that Toppra's LPs fail on.
    still = np.abs(dq) == 0.0
    v_box = np.where(still, 1.0, speed)
    a_box = np.where(still, 1.0, np.abs(dq) * sdd_max)
    friction = np.array(
        [
            dr.viscous_friction_N_m_s_per_rad * w + dr.coulomb_friction_N_m
            for dr, w in zip(drives, speed)
        ]
    )
    box = joint_torque_budget_N_m(design, torque_margin=torque_margin) - friction
    return v_box, a_box, box


@contextmanager
def _quiet_drake() -> Iterator[None]:
    """Drake's log silenced: a failed Toppra logs an error, which PaceInfeasible reports."""
    log = logging.getLogger("drake")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        log.setLevel(level)


def _power_basis(s) -> PathTiming:
    """A pydrake PiecewisePolynomial (1 x 1) as numpy breaks and power-basis coefficients."""
    breaks = np.asarray(s.get_segment_times(), float)
    degree = max(s.getSegmentPolynomialDegree(i) for i in range(s.get_number_of_segments()))
    rows = []
    for i in range(s.get_number_of_segments()):
        c = np.asarray(s.getPolynomial(i, 0, 0).GetCoefficients(), float)  # lowest first
        rows.append(np.pad(c, (0, degree + 1 - c.size)))
    breaks = breaks - breaks[0]
    return PathTiming(breaks, np.array(rows))
