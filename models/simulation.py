"""Closed-loop simulation of a task with a payload the controller may not know.

Diagram: reference source -> sampled controller (its own model) -> B (motor to
joint torques) -> the simulated arm's continuous plant (carrying the true
payload) -> state back to the controller.  A design with Coulomb friction adds
``coulomb_friction_system`` from the plant's state to its applied generalized force
input (Drake's continuous plant has joint damping but no Coulomb friction).
The log holds joint states, reference, torques, tool position and the joints'
reaction forces (Drake's reaction-force output, evaluated at each logged sample).  A
run that diverges is stopped and returned as failed, with its reason.

What stops a run: the end of the planned cycle; the ``Watchdog`` (a non-finite state, a
joint faster than ``max_speed_factor`` times its limit, the tool ``max_tool_error_m`` off
its reference, in a step profile's dwells only), checked every log period of simulated
time; the integrator giving up (a RuntimeError); and the ``StepGuard``, after every
integrator step: the step budget (``step_budget``), a count and so the same on every
machine, which stops an integrator that crawls (ever smaller error-controlled steps, so
simulated time, and with it the Watchdog, hardly advances), and the optional wall-clock
guard ``max_wall_time_s``.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.symbolic import Variable, tanh
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, EventStatus, LeafSystem
from pydrake.systems.primitives import (
    MatrixGain,
    SymbolicVectorSystem,
    TrajectorySource,
    VectorLogSink,
)
from pydrake.trajectories import PiecewisePolynomial

from design.arm import ArmDesign
from design.settings import MIN_WATCH_PERIOD_S, Fidelity, SimulationSettings, law_settings
from models import drives, floats, kinematics
from models.controllers import (
    CONTROLLERS,
    ContinuousController,
    ControllerSettings,
    DiscreteLeafSystem,
    SampledController,
    build_controller_model,
    model_payload_kg,
)
from models.held_signals import signals_held
from models.plant import ArmPlant, build_arm_plant
from models.timing import dynamics_call, dynamics_time
from models.trajectory import JointTrajectory

#: The integrator steps a run may take per controller period (continuous control: per
#: millisecond, its largest step), over the whole cycle.  A healthy run takes a few (one with
#: the explicit error-controlled schemes, a handful with the implicit ones); 200 leaves a wide
#: margin and still stops a crawling integrator after a bounded amount of work.
MAX_STEPS_PER_PERIOD = 200
#: The least budget, so a very short cycle keeps room for its first steps.
MIN_STEP_BUDGET = 10_000


#: The status of a check that passed: one object, returned by value (Drake copies it).
SUCCEEDED = EventStatus.Succeeded()


def step_budget(duration_s: float, period_s: float) -> int:
    """The integrator steps a run of ``duration_s`` may take at ``period_s`` per period."""
    return max(MIN_STEP_BUDGET, math.ceil(MAX_STEPS_PER_PERIOD * duration_s / period_s))


class ReferenceTable:
    """(q_ref, v_ref, a_ref) of a planned trajectory, sampled once, vectorised, on the grid
    k * ``period_s`` where the sampled controller and the loggers read it; other times are
    evaluated directly."""

    def __init__(self, trajectory: JointTrajectory, *, period_s: float):
        self._trajectory = trajectory
        self._period = period_s
        times = np.arange(0.0, trajectory.duration_s + 2.0 * period_s, period_s)
        q, v, a = trajectory.sample(times)
        self._table = np.hstack([q, v, a])

    def at(self, t: float) -> np.ndarray:
        """(q_ref, v_ref, a_ref) at time t (s)."""
        k = round(t / self._period)
        if abs(t - k * self._period) < 1e-9 and 0 <= k < len(self._table):
            return self._table[k]
        q, v, a = self._trajectory.sample(t)
        return np.concatenate([q[0], v[0], a[0]])

    def nearest(self, t: float) -> np.ndarray:
        """The grid sample nearest to t (for the cheap divergence check)."""
        return self._table[self.nearest_index(t)]

    def nearest_index(self, t: float) -> int:
        """The index of ``nearest``'s grid sample."""
        return floats.clip(round(t / self._period), 0, len(self._table) - 1)

    @functools.cached_property
    def held(self) -> PiecewisePolynomial:
        """The grid samples as a zero-order hold whose k-th sample holds over
        [(k - 1/2) period, (k + 1/2) period): at every time within half a period of the grid
        it is the sample ``at`` gives there (which allows 1e-9), and the last sample after
        the grid.  A C++ TrajectorySource of it feeds a loop read only on the grid."""
        breaks = (np.arange(len(self._table)) - 0.5) * self._period
        return PiecewisePolynomial.ZeroOrderHold(breaks, self._table.T)


class ReferenceSource(DiscreteLeafSystem):
    """Outputs a ReferenceTable's (q_ref, v_ref, a_ref) at the current time, any time."""

    def __init__(self, table: ReferenceTable):
        super().__init__()
        self._table = table
        self.DeclareVectorOutputPort("reference", 9, self._calc, {self.time_ticket()})

    def _calc(self, context, output):
        output.SetFromVector(self._table.at(context.get_time()))


_LAST_TABLE: list = []  # [(trajectory, period_s, ReferenceTable)]: the last one built


def reference_table(trajectory: JointTrajectory, *, period_s: float) -> ReferenceTable:
    """The ReferenceTable of ``trajectory`` at ``period_s``: the last one built when it is
    of the same trajectory object (immutable) and period, as the payload cases of one design
    are, so its sampling and zero-order hold are made once per design, not once per run."""
    if _LAST_TABLE:
        last, period, table = _LAST_TABLE[0]
        if last is trajectory and period == period_s:
            return table
    table = ReferenceTable(trajectory, period_s=period_s)
    _LAST_TABLE[:] = [(trajectory, period_s, table)]
    return table


def _on_grid(period_s: float, grid_s: float) -> bool:
    """Whether ``period_s`` is a whole multiple of ``grid_s`` (to 1e-9 of a grid step)."""
    n = round(period_s / grid_s)
    return n >= 1 and abs(period_s - n * grid_s) < 1e-9 * grid_s


def _reference_system(
    table: ReferenceTable, *, rate_Hz: float | None, log_period_s: float
) -> LeafSystem:
    """The reference's source in the diagram.  A sampled loop logged on the controller's
    grid reads the reference only there (the controller at its samples, the logger at its
    own), so a C++ TrajectorySource of the table's zero-order hold gives the same values
    without a Python call per read or a Python system for every derivative evaluation;
    otherwise (continuous control, a log off the grid) the Python ReferenceSource."""
    if rate_Hz and _on_grid(log_period_s, 1.0 / rate_Hz):
        return TrajectorySource(table.held)
    return ReferenceSource(table)


@dataclass(frozen=True, kw_only=True)
class SimulationResult:
    """The log of one closed-loop run (sampled every log period), SI units.

    Arrays are (n,) for ``t_s`` and (n, 3) otherwise; reaction forces are (n, 3, 3):
    sample, joint (waist, shoulder, elbow), component, of the force and moment that the
    parent exerts on the child at the joint, expressed in the child's joint frame.

    The torque logged at t_k is the controller's held output at t_k, i.e. the one applied
    over [t_k - period, t_k) when the log and controller periods coincide (replaying the
    log open loop needs that one-sample shift).

    ``extras["controller_memory"]`` is the law's memory (mrac's adapted Kp, Kd, Ka per
    drive: (n, 9); (n, 0) for laws without one) at the log samples, held like the torque
    (the value after the update before t_k); a continuous controller logs none.
    """

    t_s: np.ndarray
    q_rad: np.ndarray
    v_rad_per_s: np.ndarray
    q_ref_rad: np.ndarray
    v_ref_rad_per_s: np.ndarray
    a_ref_rad_per_s2: np.ndarray
    motor_torque_N_m: np.ndarray
    joint_torque_N_m: np.ndarray
    tool_position_m: np.ndarray
    tool_reference_m: np.ndarray
    reaction_force_N: np.ndarray
    reaction_moment_N_m: np.ndarray
    payload_kg: float
    model_payload_kg: float
    controller: str
    failed: bool = False
    reason: str = ""
    wall_time_s: float = 0.0
    # closed_loop: the simulated servo; perfect_tracking: inverse dynamics of the reference
    # (models/perfect_tracking.py), whose state is the reference itself.
    fidelity: Fidelity = "closed_loop"
    extras: dict = field(default_factory=dict)

    @property
    def tool_error_m(self) -> np.ndarray:
        """|p_WT(q) - p_WT(q_ref)| at every logged sample, (n,); m."""
        return np.linalg.norm(self.tool_position_m - self.tool_reference_m, axis=1)


def coulomb_friction_system(
    coulomb_N_m: np.ndarray, smoothing_rad_per_s: np.ndarray
) -> SymbolicVectorSystem:
    """The drives' Coulomb joint friction as a generalized force on the plant,
    -tau_c tanh(v / v_s) (N m; models/drives.py), a direct function of the plant's state
    (input: the plant's state (q, v); output: the force for its applied generalized force
    input).

    The plant's state output does not depend on the applied force, so there is no
    algebraic loop, and the integrator sees a smooth right-hand side.  A symbolic system,
    evaluated in C++, so a derivative evaluation makes no Python call for it (a LeafSystem
    would).  Its one state is a dummy held at 0 (Drake's SymbolicVectorSystem integrates
    its dynamics and needs at least one).
    """
    x = [Variable(f"x{i}") for i in range(6)]
    dummy = Variable("unused")
    output = [
        -float(c) * tanh(x[3 + i] / float(s))
        for i, (c, s) in enumerate(zip(coulomb_N_m, smoothing_rad_per_s))
    ]
    return SymbolicVectorSystem(state=[dummy], dynamics=[0.0 * dummy], input=x, output=output)


class EnergyMeter(LeafSystem):
    """Integrates the actuators' work, sum(tau * omega), and the friction loss,
    sum(D omega^2 + tau_c omega tanh(omega / v_s)), as continuous state (J), at the
    integrator's accuracy."""

    def __init__(
        self,
        damping_N_m_s_per_rad: np.ndarray,
        coulomb_N_m: np.ndarray | None = None,
        smoothing_rad_per_s: np.ndarray | None = None,
    ):
        super().__init__()
        self._damping = np.asarray(damping_N_m_s_per_rad, dtype=float)
        self._coulomb = np.zeros(3) if coulomb_N_m is None else np.asarray(coulomb_N_m, float)
        self._scale = 1.0 / (np.ones(3) if smoothing_rad_per_s is None else smoothing_rad_per_s)
        self._tau = self.DeclareVectorInputPort("joint_torque", 3)
        self._x = self.DeclareVectorInputPort("state", 6)
        self.DeclareContinuousState(2)
        self.DeclareVectorOutputPort("work", 2, self._out, {self.all_state_ticket()})

    def DoCalcTimeDerivatives(self, context, derivatives):
        # The inputs' values as views (Eval would copy them); the derivatives set element
        # by element (SetFromVector of a list converts it to an array first).
        w = self._x.EvalBasicVector(context).value()[3:]
        tau = self._tau.EvalBasicVector(context).value()
        friction = self._damping * w + self._coulomb * np.tanh(w * self._scale)
        out = derivatives.get_mutable_vector()
        out.SetAtIndex(0, float(tau @ w))
        out.SetAtIndex(1, float(friction @ w))

    def _out(self, context, output):
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector())


class WatchdogTests:
    """What stops a run that diverges, tested at one state (q, v) at time t: a non-finite
    state, a joint faster than ``max_speed_factor`` times its limit, the tool
    ``max_tool_error_m`` off its reference (nearest grid sample of ``reference``, a
    ReferenceTable; a step profile's dwells only).  ``reason``: the first failure's."""

    def __init__(self, design: ArmDesign, settings, reference, *, trajectory=None):
        # A step profile's reference jumps at each move: its tool test watches the dwells only
        # (JointTrajectory.tool_watched); None: always.
        step = trajectory is not None and trajectory.profile == "step"
        self._trajectory = trajectory if step else None
        self._settings = settings
        self._reference = reference
        # The fastest each joint may turn (rad/s), max_speed_factor times its limit.
        self._fastest = [
            settings.max_speed_factor * d.speed_limit_rad_per_s for d in design.drives.as_tuple()
        ]
        self._lengths = _tool_lengths_m(design)
        self._reference_points: dict[int, tuple] = {}  # grid index -> the tool there (m)
        self.reason = ""

    def check(self, system, t: float, x: list) -> EventStatus:
        """The event status of the tests at time t (s) of the state x (6 floats): a
        termination by ``system`` at the first failure."""
        reason = self._failure(t, x)
        if reason:
            self.reason = reason
            return EventStatus.ReachedTermination(system, reason)
        return SUCCEEDED

    def _failure(self, t: float, x: list) -> str:
        # Python floats: numpy's per-call overhead on a 6-vector is most of this check's cost.
        s, fastest = self._settings, self._fastest
        if not all(map(math.isfinite, x)):
            return f"state became non-finite at t = {t:.3f} s"
        if abs(x[3]) > fastest[0] or abs(x[4]) > fastest[1] or abs(x[5]) > fastest[2]:
            return (
                f"joint speed {np.abs(x[3:]).round(2).tolist()} rad/s exceeded "
                f"{s.max_speed_factor} times the speed limits at t = {t:.3f} s"
            )
        if self._trajectory is None or self._trajectory.tool_watched(t)[0]:
            err = math.dist(_tool_point_m(self._lengths, x), self._reference_point_m(t))
            if err > s.max_tool_error_m:
                return f"tool strayed {err:.3f} m from its reference at t = {t:.3f} s"
        return ""

    def _reference_point_m(self, t: float) -> tuple[float, float, float]:
        """The tool at the reference's grid sample nearest to t, computed once per sample."""
        k = self._reference.nearest_index(t)
        point = self._reference_points.get(k)
        if point is None:
            point = self._reference_points[k] = _tool_point_m(
                self._lengths, self._reference.nearest(t).tolist()
            )
        return point


class Watchdog(DiscreteLeafSystem):
    """Runs WatchdogTests every ``period_s`` on its state input (a periodic publish event
    that returns ReachedTermination), which costs far less than a per-step monitor.  A
    sampled loop has none: its SampledController declares the same event itself (one Python
    system fewer for Drake to call at every derivative evaluation)."""

    def __init__(self, tests: WatchdogTests, *, period_s: float):
        super().__init__()
        self._tests = tests
        self._x = self.DeclareVectorInputPort("state", 6)
        self.DeclarePeriodicPublishEvent(period_s, 0.0, self._check)

    def _check(self, context):
        return self._tests.check(self, context.get_time(), self._x.Eval(context).tolist())


class StepGuard:
    """The simulator's monitor, called after every step: stops the run past its step budget
    or its wall-clock budget (``max_wall_time_s``, when set).  Checked per step, not per log
    period like the Watchdog, because a crawling integrator barely advances simulated time;
    it only reads two counters, so it costs little (one step per controller period)."""

    def __init__(self, simulator, diagram, *, budget: int, max_wall_time_s, wall0: float):
        self._steps_taken = simulator.get_integrator().get_num_steps_taken  # bound once
        self._diagram = diagram
        self._budget = budget
        self._max_wall_time_s = max_wall_time_s
        self._wall0 = wall0
        self.reason = ""

    def __call__(self, root_context) -> EventStatus:
        if self._steps_taken() > self._budget:
            t = root_context.get_time()
            self.reason = (
                f"integrator step budget of {self._budget} steps ({MAX_STEPS_PER_PERIOD} per "
                f"controller period) exhausted at t = {t:.3f} s: the integrator crawled"
            )
        elif (
            self._max_wall_time_s is not None
            and time.perf_counter() - self._wall0 > self._max_wall_time_s
        ):
            t = root_context.get_time()
            self.reason = (
                f"wall-clock budget of {self._max_wall_time_s} s exhausted at t = {t:.3f} s"
            )
        if self.reason:
            return EventStatus.ReachedTermination(self._diagram, self.reason)
        return SUCCEEDED


def _tool_lengths_m(design: ArmDesign) -> tuple[float, float, float]:
    """(l1, l2, l3): the shoulder offset, link 2 and the tool distance (m)."""
    return design.waist.shoulder_offset_m, design.link2.length_m, design.gripper.tool_distance_m


def _tool_point_m(lengths: tuple[float, float, float], a) -> tuple[float, float, float]:
    """p_tool at the joint angles a[:3] (rad), in scalar math (the watchdog's tool test)."""
    l1, l2, l3 = lengths
    r = l1 + l2 * math.cos(a[1]) + l3 * math.sin(a[1] + a[2])
    return (
        r * math.cos(a[0]),
        r * math.sin(a[0]),
        l2 * math.sin(a[1]) - l3 * math.cos(a[1] + a[2]),
    )


@dynamics_call
def reaction_forces(arm, context, q, v, u_joint, applied=None):
    """Drake's reaction forces at the three joints for each logged sample, under the joint
    torques ``u_joint`` and the applied generalized forces ``applied`` (the Coulomb
    friction, (n, 3) N m; None: none)."""
    plant = arm.plant
    port = plant.get_reaction_forces_output_port()
    act = plant.get_actuation_input_port()
    indices = [int(j.index()) for j in arm.joints]
    if len(q) == 0:
        return np.zeros((0, 3, 3)), np.zeros((0, 3, 3))
    # Fix the input once and overwrite its value: FixValue per sample allocates anew.
    fixed = act.FixValue(context, u_joint[0])
    extra = None
    if applied is not None:
        extra = plant.get_applied_generalized_force_input_port().FixValue(context, applied[0])
    x = np.hstack([q, v])
    # Per sample and joint the spatial force's 6 coefficients (moment, then force), one
    # call each, stacked once at the end (two calls and two row writes each cost more).
    coeffs = []
    for k in range(len(q)):
        plant.SetPositionsAndVelocities(context, x[k])
        # GetMutableData() each time: that call is what invalidates the cached results.
        fixed.GetMutableData().get_mutable_value().SetFromVector(u_joint[k])
        if extra is not None:
            extra.GetMutableData().get_mutable_value().SetFromVector(applied[k])
        spatial = port.Eval(context)
        coeffs.append([spatial[index].get_coeffs() for index in indices])
    stacked = np.array(coeffs)  # (n, 3, 6)
    return stacked[..., 3:].copy(), stacked[..., :3].copy()


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """A built closed-loop diagram and the handles a run reads: the arm's plant, the
    reference's source system and its table, the controller, the energy meter (None: not
    metered), the loggers of state ``log_x``, motor torque ``log_u``, reference ``log_r``
    and the law's memory ``log_m`` (None: a law without one, or continuous control), and
    the watchdog."""

    diagram: Diagram
    arm: ArmPlant
    source: LeafSystem
    reference: ReferenceTable
    controller: LeafSystem
    meter: EnergyMeter | None
    log_x: VectorLogSink
    log_u: VectorLogSink
    log_r: VectorLogSink
    log_m: VectorLogSink | None
    watchdog: WatchdogTests


def _controller_period_s(rate_Hz: float | None) -> float:
    """The controller's period (s); continuous control: 1 ms, its largest integrator step."""
    return 1.0 / rate_Hz if rate_Hz else 1e-3


def _add_coulomb_friction(builder: DiagramBuilder, plant, *, design: ArmDesign) -> None:
    """Feed the drives' Coulomb friction back into the plant, if the design has any (only
    then: the system costs a call per derivative evaluation)."""
    if not drives.has_coulomb_friction(design):
        return
    friction = builder.AddSystem(
        coulomb_friction_system(
            drives.coulomb_friction_N_m(design), drives.coulomb_smoothing_speed_rad_per_s(design)
        )
    )
    builder.Connect(plant.get_state_output_port(), friction.get_input_port())
    builder.Connect(friction.get_output_port(), plant.get_applied_generalized_force_input_port())


def _add_energy_meter(builder: DiagramBuilder, plant, gain, *, design: ArmDesign) -> EnergyMeter:
    """An EnergyMeter on the joint torques (the gain's output) and the plant's state."""
    meter = builder.AddSystem(
        EnergyMeter(
            drives.viscous_friction_N_m_s_per_rad(design),
            drives.coulomb_friction_N_m(design),
            drives.coulomb_smoothing_speed_rad_per_s(design),
        )
    )
    builder.Connect(gain.get_output_port(), meter.get_input_port(0))
    builder.Connect(plant.get_state_output_port(), meter.get_input_port(1))
    return meter


def _add_logger(builder: DiagramBuilder, port, *, size: int, period_s: float) -> VectorLogSink:
    """A VectorLogSink of ``size`` sampling ``port`` every ``period_s``."""
    log = builder.AddSystem(VectorLogSink(size, period_s))
    builder.Connect(port, log.get_input_port())
    return log


def _add_controller(builder: DiagramBuilder, plant, model, spec, *, rate_Hz, watch) -> LeafSystem:
    """The law ``spec`` on ``model``: a SampledController at ``rate_Hz`` that runs the
    watchdog's tests itself, or (``rate_Hz`` None) a ContinuousController with a Watchdog
    system on the plant's state; ``watch``: (period_s, WatchdogTests)."""
    period_s, tests = watch
    if rate_Hz:
        return builder.AddSystem(
            SampledController(model, spec, rate_Hz=rate_Hz, watch=(period_s, tests.check))
        )
    controller = builder.AddSystem(ContinuousController(model, spec))
    watchdog = builder.AddSystem(Watchdog(tests, period_s=period_s))
    builder.Connect(plant.get_state_output_port(), watchdog.get_input_port())
    return controller


def build_closed_loop_diagram(
    *,
    design: ArmDesign,
    trajectory: JointTrajectory,
    model,
    spec,
    payload_kg: float,
    rate_Hz: float | None,
    settings: SimulationSettings,
) -> ClosedLoop:
    """The closed loop of the module docstring, built: ``design``'s continuous plant carrying
    ``payload_kg``, under the law ``spec`` on its controller ``model``, sampled at
    ``rate_Hz`` (None: continuous), tracking ``trajectory``; logged every
    ``settings.log_period_s``."""
    builder = DiagramBuilder()
    arm = build_arm_plant(design=design, payload_kg=payload_kg)
    plant = builder.AddSystem(arm.plant)
    reference = reference_table(trajectory, period_s=_controller_period_s(rate_Hz))
    source = builder.AddSystem(
        _reference_system(reference, rate_Hz=rate_Hz, log_period_s=settings.log_period_s)
    )
    watchdog = WatchdogTests(design, settings, reference, trajectory=trajectory)
    watch_s = max(settings.log_period_s, MIN_WATCH_PERIOD_S)  # the batch engine's too
    ctrl = _add_controller(builder, plant, model, spec, rate_Hz=rate_Hz, watch=(watch_s, watchdog))
    gain = builder.AddSystem(MatrixGain(arm.actuation_matrix))
    builder.Connect(plant.get_state_output_port(), ctrl.get_input_port(0))
    builder.Connect(source.get_output_port(0), ctrl.get_input_port(1))
    builder.Connect(ctrl.get_output_port(0), gain.get_input_port())
    builder.Connect(gain.get_output_port(), plant.get_actuation_input_port())
    _add_coulomb_friction(builder, plant, design=design)
    meter = (
        _add_energy_meter(builder, plant, gain, design=design) if settings.meter_energy else None
    )
    period = settings.log_period_s
    log_x = _add_logger(builder, plant.get_state_output_port(), size=6, period_s=period)
    log_u = _add_logger(builder, ctrl.get_output_port(0), size=3, period_s=period)
    log_r = _add_logger(builder, source.get_output_port(0), size=9, period_s=period)
    log_m = None  # the law's memory (mrac's gains), sampled with the log
    if rate_Hz and spec.memory0.size:
        log_m = _add_logger(
            builder, ctrl.GetOutputPort("memory"), size=spec.memory0.size, period_s=period
        )
    return ClosedLoop(
        diagram=builder.Build(),
        arm=arm,
        source=source,
        reference=reference,
        controller=ctrl,
        meter=meter,
        log_x=log_x,
        log_u=log_u,
        log_r=log_r,
        log_m=log_m,
        watchdog=watchdog,
    )


@dataclass(frozen=True, eq=False)
class Run:
    """What running a closed loop left: its simulator (whose context holds the logs), the
    reasons it stopped early (the first is the result's; empty: it finished), the plant's
    mechanical energy at its start (J) and the wall-clock time its integration began and
    ended (s, ``time.perf_counter``)."""

    simulator: Simulator
    failure: tuple[str, ...]
    energy_start_J: float
    t_started: float
    t_advanced: float


def _mechanical_energy_J(plant, plant_context) -> float:
    return plant.CalcKineticEnergy(plant_context) + plant.CalcPotentialEnergy(plant_context)


def run(
    loop: ClosedLoop,
    *,
    q_start,
    duration_s: float,
    rate_Hz: float | None,
    settings: SimulationSettings,
    wall0: float,
) -> Run:
    """Run ``loop`` from rest at ``q_start`` to ``duration_s`` under ``settings``'s integrator,
    watched by the StepGuard (its wall-clock budget counted from ``wall0``) and the Watchdog;
    an integrator that gives up (a RuntimeError) ends the run as failed."""
    simulator = Simulator(loop.diagram)
    plant = loop.arm.plant
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, q_start)
    energy0 = _mechanical_energy_J(plant, plant_context)
    # The largest first step: two controller periods (continuous control: 1 ms).
    ResetIntegratorFromFlags(simulator, settings.integrator, 2.0 / rate_Hz if rate_Hz else 1e-3)
    integrator = simulator.get_mutable_integrator()
    if settings.fixed_step:
        integrator.set_fixed_step_mode(True)
    else:
        integrator.set_target_accuracy(settings.accuracy)
    guard = StepGuard(
        simulator,
        loop.diagram,
        budget=step_budget(duration_s, _controller_period_s(rate_Hz)),
        max_wall_time_s=settings.max_wall_time_s,
        wall0=wall0,
    )
    simulator.set_monitor(guard)

    failure: list[str] = []
    t_started = time.perf_counter()
    try:
        with dynamics_time(), signals_held():  # a Ctrl-C is handled once Drake returns
            simulator.Initialize()
            simulator.AdvanceTo(duration_s)
    except RuntimeError as exc:  # integrator gave up: the run diverged or stiffened
        failure.append(f"simulation error: {str(exc).splitlines()[0]}")
    for reason in (guard.reason, loop.watchdog.reason):  # the watchdog's first, when both
        if reason:
            failure.insert(0, reason)
    return Run(
        simulator=simulator,
        failure=tuple(failure),
        energy_start_J=energy0,
        t_started=t_started,
        t_advanced=time.perf_counter(),
    )


def _logs(loop: ClosedLoop, root) -> tuple[np.ndarray, ...]:
    """The logged (t, x, u, r, memory) at the samples every logger holds."""
    xs = loop.log_x.FindLog(root)
    us = loop.log_u.FindLog(root)
    rs = loop.log_r.FindLog(root)
    n = min(xs.num_samples(), us.num_samples(), rs.num_samples())
    memory = loop.log_m.FindLog(root).data()[:, :n].T if loop.log_m else np.zeros((n, 0))
    return (
        xs.sample_times()[:n],
        xs.data()[:, :n].T,
        us.data()[:, :n].T,
        rs.data()[:, :n].T,
        memory,
    )


def _run_energies(loop: ClosedLoop, root) -> dict[str, float]:
    """The energy meter's actuator work and friction loss (NaN: not metered) and the
    mechanical energy at the run's end (J)."""
    plant = loop.arm.plant
    energy1 = _mechanical_energy_J(plant, plant.GetMyContextFromRoot(root))
    work, friction = (
        loop.meter.get_output_port().Eval(loop.meter.GetMyContextFromRoot(root))
        if loop.meter
        else (np.nan, np.nan)
    )
    return {
        "actuator_work_J": float(work),
        "friction_loss_J": float(friction),
        "energy_end_J": float(energy1),
    }


def _joint_reactions(loop: ClosedLoop, design: ArmDesign, x, u_joint):
    """Drake's reaction forces and moments at the logged states, under the logged joint
    torques and (with Coulomb friction) the friction the plant saw."""
    applied = None
    if drives.has_coulomb_friction(design):
        applied = -drives.design_coulomb_torque_N_m(design, x[:, 3:])
    scratch = loop.arm.plant.CreateDefaultContext()
    return reaction_forces(loop.arm, scratch, x[:, :3], x[:, 3:], u_joint, applied)


def simulate(
    *,
    design: ArmDesign,
    trajectory: JointTrajectory,
    controller: str,
    payload_kg: float,
    controller_settings: ControllerSettings | None = None,
    settings: SimulationSettings | None = None,
    q_initial=None,
    model_design: ArmDesign | None = None,
) -> SimulationResult:
    """Run ``trajectory`` on ``design`` carrying ``payload_kg`` under ``controller``.

    The controller's model is of ``model_design`` (default ``design``; a plant error
    simulates an arm that differs from the one its controller believes in).

    The arm starts at rest at ``q_initial`` (default: the trajectory's start).  Unknown
    controller names raise KeyError; a diverging run returns a result with ``failed``
    set and its ``reason``.  ``extras`` holds the energy meter's final actuator work and
    friction loss and the mechanical energy at start and end (J), and for a sampled
    controller its peaks at every controller sample (``controller_rate_peaks``,
    models/batch/peaks.py), which the peak metrics read.
    """
    controller_settings = law_settings(controller, controller_settings)
    settings = settings or SimulationSettings()
    factory = CONTROLLERS[controller]
    wall0 = time.perf_counter()

    model_design = model_design or design
    model = build_controller_model(model_design, controller_settings, q_nominal=trajectory.q_start)
    spec = factory(model, controller_settings)
    t_model = time.perf_counter()
    rate = controller_settings.rate_Hz
    loop = build_closed_loop_diagram(
        design=design,
        trajectory=trajectory,
        model=model,
        spec=spec,
        payload_kg=payload_kg,
        rate_Hz=rate,
        settings=settings,
    )
    done = run(
        loop,
        q_start=trajectory.q_start if q_initial is None else np.asarray(q_initial, float),
        duration_s=trajectory.duration_s,
        rate_Hz=rate,
        settings=settings,
        wall0=wall0,
    )
    return _simulation_result(
        loop,
        done,
        design=design,
        payload_kg=payload_kg,
        model_payload=model_payload_kg(model_design, controller_settings),
        controller=controller,
        wall0=wall0,
        t_model=t_model,
    )


def _simulation_result(
    loop: ClosedLoop,
    done: Run,
    *,
    design: ArmDesign,
    payload_kg: float,
    model_payload: float,
    controller: str,
    wall0: float,
    t_model: float,
) -> SimulationResult:
    """The SimulationResult of a finished ``run`` of ``loop``: its logs, the reactions at
    them, the energies, and the wall-clock time of each stage (from ``wall0``: the
    controller's model until ``t_model``, the diagram, the integration, this
    post-processing)."""
    root = done.simulator.get_context()
    energies = _run_energies(loop, root)
    t, x, u, r, memory = _logs(loop, root)
    u_joint = u @ loop.arm.actuation_matrix.T
    forces, moments = _joint_reactions(loop, design, x, u_joint)
    return SimulationResult(
        t_s=t,
        q_rad=x[:, :3],
        v_rad_per_s=x[:, 3:],
        q_ref_rad=r[:, :3],
        v_ref_rad_per_s=r[:, 3:6],
        a_ref_rad_per_s2=r[:, 6:],
        motor_torque_N_m=u,
        joint_torque_N_m=u_joint,
        tool_position_m=kinematics.tool_position(design, x[:, :3]),
        tool_reference_m=kinematics.tool_position(design, r[:, :3]),
        reaction_force_N=forces,
        reaction_moment_N_m=moments,
        payload_kg=payload_kg,
        model_payload_kg=model_payload,
        controller=controller,
        failed=bool(done.failure),
        reason=done.failure[0] if done.failure else "",
        wall_time_s=time.perf_counter() - wall0,
        extras={
            "stages_s": {
                "controller_model_s": t_model - wall0,
                "build_diagram_s": done.t_started - t_model,
                "advance_s": done.t_advanced - done.t_started,
                "postprocess_s": time.perf_counter() - done.t_advanced,
            },
            "actuator_work_J": energies["actuator_work_J"],
            "friction_loss_J": energies["friction_loss_J"],
            "energy_start_J": float(done.energy_start_J),
            "energy_end_J": energies["energy_end_J"],
            "t_end_s": float(root.get_time()),
            "controller_memory": memory,
            **_controller_rate_peaks(loop.controller),
        },
    )


def _controller_rate_peaks(controller) -> dict:
    """A sampled controller's peaks at its every sample (models/batch/peaks.py), or none."""
    if not isinstance(controller, SampledController):
        return {}
    from models.batch.peaks import as_extras

    return {"controller_rate_peaks": as_extras(controller.peaks())}
