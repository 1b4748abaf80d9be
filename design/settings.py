"""Settings of an evaluation: controller tuning, simulation and what to run (plain data).

Kept in design/ because study files carry them; models/ and optimisation/ read them.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field, fields
from typing import ClassVar, Literal

#: What an evaluation runs: the closed loop, or perfect tracking of the reference.
Fidelity = Literal["closed_loop", "perfect_tracking"]
#: Fidelity names of earlier versions, and what they are called now.
RENAMED_FIDELITIES = {"simulation": "closed_loop", "model": "perfect_tracking"}
#: What runs a closed loop: the batched numpy engine (models/batch/) or the Drake diagram
#: (models/simulation.py), the reference physics.
Engine = Literal["batch", "drake"]
#: The pace of the moves (EvaluationSettings.pace): the task's fixed profile, or each move
#: as fast as the design's own drives allow.
Pace = Literal["fixed", "drive_limited"]
#: The engine a study file gets when its ``evaluation`` names none (design/study.py), and so
#: the Python API's ``armopt.evaluate`` and the ``armopt evaluate`` command; code that
#: builds ``EvaluationSettings`` itself (the analyses) keeps Drake.
STUDY_DEFAULT_ENGINE = "batch"
#: Drake's integration schemes, the names ``ResetIntegratorFromFlags`` accepts (pydrake's
#: ``GetIntegrationSchemes()``; a test holds the two together, as design/ never imports pydrake).
Integrator = Literal[
    "bogacki_shampine3",
    "cenic",
    "explicit_euler",
    "implicit_euler",
    "radau1",
    "radau3",
    "runge_kutta2",
    "runge_kutta3",
    "runge_kutta5",
    "semi_explicit_euler",
    "velocity_implicit_euler",
]
#: The schemes without an error estimate: Drake refuses them under error control, so they run
#: only with ``fixed_step: true`` (a test asks Drake which schemes these are).
FIXED_STEP_ONLY = frozenset({"explicit_euler", "runge_kutta2", "semi_explicit_euler"})
#: The coupling metrics hold one 3 x 3 float64 matrix per (theta2, theta3) node and payload
#: case; this bounds that array at 256 MiB.  A case holds several such arrays at once (both
#: payloads' are cached, plus the closed form's temporaries), which must still fit an
#: ordinary worker process (`make bench-memory` measures a sweep's peak).  The default grid,
#: 25, is far below.
MAX_WORKSPACE_BYTES = 256 * 2**20
MAX_WORKSPACE_GRID = math.isqrt(MAX_WORKSPACE_BYTES // (3 * 3 * 8))  # 1930 nodes per axis
#: The fastest controller (Hz), for study files and ``armopt evaluate --rate`` alike: the
#: reference is sampled every 1/rate seconds, so 1e5 Hz over the 11.05 s machining cycle is
#: already a million samples per run; far beyond any servo of an arm.
MAX_RATE_HZ = 1e5
#: The log period's range (s): no finer than the fastest controller's period (a log sample
#: is one more row of every run's arrays), no coarser than a second (the metrics, peaks and
#: each dwell's settling window, are read from the log; coarser, a run logs too few samples).
MIN_LOG_PERIOD_S = 1.0 / MAX_RATE_HZ
MAX_LOG_PERIOD_S = 1.0
#: max_bandwidth's bisections on log w: after 20 the bracket's ratio is (ceiling / min)^(1 /
#: 2^20), within 1.4e-5 of 1 even for a bracket of 1e6; each one more is another closed-loop
#: run of every case, so a larger count only costs time (1e9 would never end).
MAX_BISECTION_STEPS = 20
#: The most payload cases: each is one more run of every case (and of every plant error);
#: 64 resolve any payload range far finer than its worst case needs.
MAX_PAYLOAD_CASES = 64
#: The most nodes of the controller's gravity table over the shoulder and elbow ranges
#: (design/study.py checks it with the design's ranges): 16 MiB of torques per design at
#: 1024 x 1024, and the batch engine stacks one table per design of a chunk.
MAX_GRAVITY_NODES = 2**20
#: The most controller periods a log period may be cut into to share the batch engine's
#: event grid (models/batch/grid.py).
MAX_GRID_DIVISIONS = 1000
#: The watchdog's period (s) is the log period, but never finer than this.
MIN_WATCH_PERIOD_S = 0.01


#: How the servo gains are chosen (models/controllers.servo_gains, optimisation/tuning.py):
#: ``fixed_bandwidth`` Kp = M_y,ii w^2, Kd = 2 z w M_y,ii at the given w (a heavier arm gets
#: a stiffer servo); ``fixed_gains`` the given kp/kd whatever the arm; ``max_bandwidth`` per
#: design the largest w up to the ceiling that keeps every drive within its limits.
Tuning = Literal["fixed_bandwidth", "fixed_gains", "max_bandwidth"]


@dataclass(frozen=True, kw_only=True)
class ControllerSettings:
    """The tuning every controller shares: the base of each law's own settings
    (``CONTROLLER_SETTINGS``), which add only the fields that law reads.

    The servo's **bandwidth** w (rad/s) is the one word for the frequency its gains are set
    from: Kp = M_y,ii w^2, Kd = 2 z w M_y,ii (models/controllers.servo_gains).  It is Slotine
    and Li's lambda (1991, section 7.1: s = e' + lambda e), and for a critically damped
    servo (z = 1) its natural frequency: the error decays as exp(-w t).

    ``model_payload`` is what the controller's model carries: ``none`` (no payload),
    ``balanced`` (the payload the counterweight balances) or a mass in kg.
    """

    #: Keys of earlier versions, and what they are called now (design/schema.py refuses
    #: an old key naming the new one).
    RENAMED_KEYS: ClassVar[dict[str, str]] = {
        "natural_frequency_rad_per_s": "bandwidth_rad_per_s",
        "min_natural_frequency_rad_per_s": "min_bandwidth_rad_per_s",
    }
    #: The controller (models/controllers.CONTROLLERS) these settings are for; the base's
    #: own None: no law (a study naming an unknown controller, reported elsewhere).
    law: ClassVar[str | None] = None

    # w of fixed_bandwidth: one number for every drive, or a list of 3 (waist, shoulder,
    # elbow), each drive's own (``drive_bandwidths_rad_per_s``)
    bandwidth_rad_per_s: float | tuple[float, float, float] = 15.0
    damping_ratio: float = 1.0
    tuning: Tuning = "fixed_bandwidth"
    # max_bandwidth: w in [min, ceiling], the ceiling min(2 pi rate / N, omega_R / r) with
    # omega_R each drive's own first resonance (models/resonance.py) or the override below
    # (optimisation/tuning.py), bisected on log w at least this many times and on until the
    # bracket is within bandwidth_tolerance (null: the steps only).
    min_bandwidth_rad_per_s: float = 2.0
    sampling_ratio: float = 20.0  # N: w <= 2 pi rate_Hz / N
    resonance_ratio: float = 3.0  # r: w <= omega_R / r (Slotine and Li 1991, section 7.3)
    # One resonance for every design (rad/s), instead of each design's own from its drives'
    # stiffness: an explicit, design-independent assumption.
    structural_resonance_rad_per_s: float | None = None
    bisection_steps: int = 6
    bandwidth_tolerance: float | None = 0.01  # the bracket's hi / lo - 1 the search ends at
    rate_Hz: float | None = 500.0  # None: continuous-time control (for exactness checks)
    kp_N_m_per_rad: tuple[float, float, float] | None = None
    kd_N_m_s_per_rad: tuple[float, float, float] | None = None
    model_payload: str | float = "none"
    # Relative error of the model's link-3 inertia: a *belief* error (the controller's model
    # changes, the simulated arm does not; for plant errors see EvaluationSettings.plant_errors).
    link3_inertia_error: float = 0.0

    def drive_bandwidths_rad_per_s(self) -> tuple[float, float, float]:
        """Each drive's bandwidth w_i (rad/s), (waist, shoulder, elbow): the one number
        ``bandwidth_rad_per_s`` gives for every drive, or its three."""
        w = self.bandwidth_rad_per_s
        if isinstance(w, int | float):
            return (float(w),) * 3
        a, b, c = (float(x) for x in w)
        return a, b, c

    @classmethod
    def unknown_key_reason(cls, key: str) -> str | None:
        """Why ``key`` is refused when it is another law's field (the schema loader's
        message for it), or None when no law has it (an ordinary unknown key)."""
        owners = key_owners(key)
        if not owners or cls.law is None:
            return None
        laws = " and ".join(owners)
        return (
            f"belongs to {laws}'s settings, and evaluation.controller is {cls.law}, which "
            f"does not read it: remove it (or set evaluation.controller: {owners[0]})"
        )


#: The spacing of the gravity table that a model without one of its own carries (rad; 5 deg):
#: the batch kernel takes one table per run, and computed torque's law never reads it.
DEFAULT_GRAVITY_RESOLUTION_RAD = 0.08726646259971647


@dataclass(frozen=True, kw_only=True)
class GravityTableSettings(ControllerSettings):
    """The laws whose torque adds the gravity table's static torque (the paper's Fig. 5)."""

    gravity_resolution_rad: float = DEFAULT_GRAVITY_RESOLUTION_RAD


@dataclass(frozen=True, kw_only=True)
class PdGravityTableSettings(GravityTableSettings):
    """pd_gravity_table: the shared tuning and the gravity table's spacing."""

    law: ClassVar[str | None] = "pd_gravity_table"


@dataclass(frozen=True, kw_only=True)
class ComputedTorqueSettings(ControllerSettings):
    """computed_torque: the shared tuning only (its model is the closed form, no table)."""

    law: ClassVar[str | None] = "computed_torque"


@dataclass(frozen=True, kw_only=True)
class SlidingModeSettings(GravityTableSettings):
    """sliding_mode: the sliding line, the switching rule and its boundary layer."""

    law: ClassVar[str | None] = "sliding_mode"

    # sliding_mode: S = -C e + w.  true (the default): Slotine and Li's law (1991, sec. 7.1-7.2)
    # u = u^ - U1 sat(S / (C phi)), u^ the model's inverse dynamics at q_r' = q_ref' + C e,
    # q_r'' = q_ref'' + C e'.  false: the report's law with the gravity table only, region 1
    # (e S > 0): u = U1 sgn(e) - kd w; region 2 (e S < 0): u = U2 sgn(w) + kp e (PD-equivalent
    # under the bound rule); sgn smoothed over a boundary layer.
    sliding_feedforward: bool = True
    sliding_slope_per_s: float | None = None  # C, default each drive's bandwidth w_i
    # sliding_mode's U1, U2 (1/p1, 1/p2): null (the default) from the disturbance bound D with
    # the layer's balance condition, phi = max(boundary_layer_rad, safety x D / Kp),
    # U1 = Kp phi, U2 = -Kd C phi (models/controllers.switching_rule); D (N m per drive: the
    # payload range and plant errors, static and along the planned motion) is filled in per
    # design by optimisation/evaluation.py.  [f1, f2]: fractions of the torque limit, the old rule.
    switching_torque_fraction: tuple[float, float] | None = None
    switching_safety_factor: float = 1.5
    # sliding_mode's switching spring U1 / phi over the servo's Kp (1: the balance condition,
    # inside the layer the law is the PD servo; > 1: a thinner layer, for a servo tuned below
    # the sampled ceiling, so the switching term has room).
    layer_stiffness_ratio: float = 1.0
    disturbance_bound_N_m: tuple[float, float, float] | None = None
    boundary_layer_rad: float = 2e-3


@dataclass(frozen=True, kw_only=True)
class MracSettings(GravityTableSettings):
    """mrac: the adaptation of its gains."""

    law: ClassVar[str | None] = "mrac"

    # mrac: s = e' + lam e; Kp' = g Kp0 s e / (lam E^2), Kd' = g Kd0 s e' / (lam E)^2, Ka' = ...
    adaptation_rate_per_s: float = 2.0
    adaptation_error_scale_rad: float = 0.01


#: The profiles models/trajectory.py plans (a step command plans no motion: tests of
#: profile shapes loop over these) and its schedules, named here so that the command
#: line lists them without importing models/.
PROFILES: tuple[str, ...] = ("trapezoid", "quintic")
SCHEDULES: tuple[str, ...] = ("simultaneous", "decoupled_waist", "uncoordinated")


#: Each controller's settings, in models/controllers.CONTROLLERS' order (a test holds the
#: two together: design/ never imports models/).
CONTROLLER_SETTINGS: dict[str, type[ControllerSettings]] = {
    "pd_gravity_table": PdGravityTableSettings,
    "computed_torque": ComputedTorqueSettings,
    "sliding_mode": SlidingModeSettings,
    "mrac": MracSettings,
}


def _field_names(cls: type) -> frozenset[str]:
    return frozenset(f.name for f in fields(cls) if f.init)


def key_owners(key: str) -> list[str]:
    """The controllers whose settings have the field ``key``, in the registry's order."""
    return [name for name, c in CONTROLLER_SETTINGS.items() if key in _field_names(c)]


def settings_class(controller: str) -> type[ControllerSettings]:
    """The settings of ``controller``; the shared base for a name no law has."""
    return CONTROLLER_SETTINGS.get(controller, ControllerSettings)


def settings_for(
    controller: str, settings: ControllerSettings | None = None, **changes
) -> ControllerSettings:
    """``controller``'s settings: the fields of ``settings`` its class has (the shared
    tuning, and the table's spacing between the laws that have one; another law's own
    fields are left out), then ``changes``."""
    cls = settings_class(controller)
    names = _field_names(cls)
    kept = {n: getattr(settings, n) for n in names if settings is not None and hasattr(settings, n)}
    return cls(**(kept | changes))


def law_settings(controller: str, settings: ControllerSettings | None) -> ControllerSettings:
    """``settings`` as ``controller``'s: its default for None, the shared tuning alone (a
    ``ControllerSettings`` itself) with the law's defaults for its own fields; ValueError
    for another law's settings, whose own fields the law would not read."""
    cls = settings_class(controller)
    if settings is None:
        return cls()
    if type(settings) is ControllerSettings:
        return settings_for(controller, settings)
    if type(settings) is not cls:
        raise ValueError(
            f"controller {controller!r} takes {cls.__name__}, not {type(settings).__name__} "
            "(design.settings.settings_for converts them)"
        )
    return settings


def uses_gravity_table(c: ControllerSettings) -> bool:
    """Whether the law's torque reads its gravity table: pd_gravity_table and mrac do, and
    sliding_mode with ``sliding_feedforward: false`` (with it, the model's inverse dynamics
    stands in); computed torque has its closed-form model."""
    if isinstance(c, SlidingModeSettings):
        return not c.sliding_feedforward
    return isinstance(c, GravityTableSettings)


def table_resolution_rad(c: ControllerSettings) -> float:
    """The spacing of the gravity table of the controller's model (rad): its own, or for a
    law without one (computed torque) the default, a table its law never reads."""
    return (
        c.gravity_resolution_rad
        if isinstance(c, GravityTableSettings)
        else DEFAULT_GRAVITY_RESOLUTION_RAD
    )


def gravity_table_nodes(span_rad: float, resolution_rad: float) -> int:
    """The nodes of a gravity table's axis over a joint range of ``span_rad`` at the
    spacing ``resolution_rad`` (rad): both ends and at least two (models/gravity_table.py
    spaces them evenly, no wider than the resolution)."""
    return max(2, math.ceil(span_rad / resolution_rad) + 1)


@dataclass(frozen=True, kw_only=True)
class SimulationSettings:
    """How to simulate: log period, integrator accuracy and the divergence guards."""

    log_period_s: float = 0.01
    integrator: Integrator = "runge_kutta3"
    accuracy: float = 1e-6
    max_speed_factor: float = 5.0  # fail when |v| exceeds this many times the speed limit
    max_tool_error_m: float = 1.0  # fail when the tool strays this far from its reference
    # A wall-clock guard, checked after every integrator step; None (the default): a result
    # never depends on the machine's speed.  models/simulation.py's step budget stops a run
    # whose integrator crawls whatever this says.
    max_wall_time_s: float | None = None
    fixed_step: bool = False  # one integrator step per controller period, no error control
    meter_energy: bool = False  # integrate actuator work and friction loss (slower: Python)


@dataclass(frozen=True, kw_only=True)
class EvaluationSettings:
    """What to run for one design: controller, schedule, profile and payload cases (kg)."""

    controller: str = "pd_gravity_table"
    schedule: Literal["simultaneous", "decoupled_waist", "uncoordinated"] = "decoupled_waist"
    profile: Literal["trapezoid", "quintic", "step"] = "trapezoid"
    # closed_loop: the simulated servo; perfect_tracking: inverse dynamics of the reference
    # plus the servo's static settled error (fast, for searches)
    fidelity: Fidelity = "closed_loop"
    # batch: many runs in lockstep (models/batch/); drake: the Drake diagram.  Only a
    # closed_loop evaluation reads it.
    engine: Engine = "drake"
    payloads_kg: tuple[float, ...] = (0.0, 5.0, 10.0)
    # The controller's own settings class (CONTROLLER_SETTINGS[controller]); left at a
    # default, it becomes the controller's default (``__post_init__``).
    controller_settings: ControllerSettings = field(default_factory=PdGravityTableSettings)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    workspace_grid: int = 25  # nodes per axis of the (theta2, theta3) coupling grid
    # Errors of the simulated arm (its controller's model stays nominal): extra runs, one per
    # payload and error case, which the worst case over runs covers (optimisation/evaluation.py).
    plant_errors: tuple[PlantError, ...] = ()
    # How fast the schedule's moves run (models/pacing.py): ``fixed`` the task's profile at
    # the drives' planning speed and acceleration limits, the same for every design (the
    # cycle time is the cell's requirement); ``drive_limited`` each move time-optimal within
    # this design's drives at the heaviest payload (Drake's Toppra), so the cycle time
    # is the design's own and an objective can use it.
    pace: Pace = "fixed"
    # drive_limited: the share of each drive's torque limit the plan leaves to the servo,
    # for what the plan does not hold: the other payloads (over a counterweight heavier than
    # the balance the empty arm needs the larger torque), the servo's feedback transients
    # and the plant errors.  0.3 covers the payload range's swing with room for feedback: on
    # the trallfa preset 10 kg at full reach (l2 + l3 = 1.7 m) is 167 N m, 0.24 of the
    # shoulder's 700 N m, and at the elbow 78 N m, 0.22 of its 350 N m.
    pace_torque_margin: float = 0.3

    def __post_init__(self) -> None:
        """Settings of the controller's own class: a default instance of another law's class
        (the field's default, ``replace(s, controller=...)`` of default settings) becomes the
        controller's default; anything else of the wrong class is refused (its fields would
        silently be another law's: ``settings_for`` converts them on purpose)."""
        given = self.controller_settings
        if type(given) is not settings_class(self.controller) and given == type(given)():
            given = None  # a default stands in for the controller's own
        object.__setattr__(self, "controller_settings", law_settings(self.controller, given))

    @classmethod
    def schema_hints(cls, value: dict) -> dict[str, type]:
        """The typed loader's types for a mapping ``value`` of these settings: the
        controller's own settings class for ``controller_settings``."""
        controller = value.get("controller", cls.__dataclass_fields__["controller"].default)
        law = controller if isinstance(controller, str) else ""
        return {"controller_settings": settings_class(law)}


@dataclass(frozen=True, kw_only=True)
class PlantError:
    """A named error of the simulated arm: ``scale`` multiplies, ``set`` replaces design
    fields by dotted path (design/space.py's paths, ``link3.mass_kg``)."""

    name: str
    scale: dict[str, float] = field(default_factory=dict)
    set: dict[str, float] = field(default_factory=dict)


def event_grid(rate_Hz: float, log_period_s: float) -> tuple[int, int, int] | None:
    """The batch engine's event grid (models/batch/grid.py): the smallest m (up to
    MAX_GRID_DIVISIONS) such that the log and watchdog periods are whole multiples of the
    controller period / m, as (m, log_every, watch_every) in steps; None when there is none
    (the periods "share no grid")."""
    period = 1.0 / rate_Hz
    watch = max(log_period_s, MIN_WATCH_PERIOD_S)

    def whole(span: float, step: float) -> int | None:
        k = round(span / step)
        return k if k >= 1 and abs(k * step - span) <= 1e-9 * span else None

    for m in range(1, MAX_GRID_DIVISIONS + 1):
        step = period / m
        log_every, watch_every = whole(log_period_s, step), whole(watch, step)
        if log_every and watch_every:
            return m, log_every, watch_every
    return None


def _model_payload_ok(value: object) -> bool:
    """``none``, ``balanced`` or a finite mass >= 0 (a float the typed load let through)."""
    if value in ("none", "balanced"):
        return True
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    return math.isfinite(value) and value >= 0


def check_evaluation(
    settings: EvaluationSettings, *, source: str, path: str = "evaluation"
) -> list:
    """Values a typed load accepts but no run can use: reported before any case runs.
    Each group of keys has its own check; ``need(ok, key, reason)`` records a problem."""
    from design.schema import Problem

    out = []

    def need(ok: bool, key: str, reason: str) -> None:
        if not ok:
            out.append(Problem(source, f"{path}.{key}", reason))

    _controller_problems(settings.controller_settings, need)
    _tuning_problems(settings.controller_settings, need)
    _pace_problems(settings, need)
    out += _plant_error_problems(settings.plant_errors, source=source, path=path)
    _simulation_problems(settings, need)
    _scope_problems(settings, need)
    return out


def _controller_problems(c: ControllerSettings, need) -> None:
    """The servo's own numbers: positive frequencies and scales, a rate a run can sample at,
    a believed payload and link-3 inertia that are physical."""
    need(
        all(w > 0 for w in c.drive_bandwidths_rad_per_s()),
        "controller_settings.bandwidth_rad_per_s",
        "must be positive (every drive's)",
    )
    need(c.damping_ratio > 0, "controller_settings.damping_ratio", "must be positive")
    need(
        _rate_ok(c.rate_Hz),
        "controller_settings.rate_Hz",
        f"must be in (0, {MAX_RATE_HZ:g}] Hz (or null: continuous; got {c.rate_Hz!r}): the "
        "reference is sampled every 1/rate s, and past that a run's arrays outgrow memory",
    )
    mp = c.model_payload
    need(
        _model_payload_ok(mp),
        "controller_settings.model_payload",
        f"must be none, balanced or a finite, non-negative mass in kg (got {mp!r})",
    )
    need(c.link3_inertia_error > -1, "controller_settings.link3_inertia_error", "must exceed -1")
    if isinstance(c, GravityTableSettings):
        need(
            c.gravity_resolution_rad > 0,
            "controller_settings.gravity_resolution_rad",
            "must be positive",
        )
    if isinstance(c, MracSettings):
        need(
            c.adaptation_rate_per_s >= 0,
            "controller_settings.adaptation_rate_per_s",
            "must not be negative",
        )
        need(
            c.adaptation_error_scale_rad > 0,
            "controller_settings.adaptation_error_scale_rad",
            "must be positive",
        )


def _simulation_problems(settings: EvaluationSettings, need) -> None:
    """The log period (within its range, on the batch engine's grid), the integrator and the
    watchdog's thresholds."""
    s = settings.simulation
    need(
        MIN_LOG_PERIOD_S <= s.log_period_s <= MAX_LOG_PERIOD_S,
        "simulation.log_period_s",
        f"must be in [{MIN_LOG_PERIOD_S:g}, {MAX_LOG_PERIOD_S:g}] s (got {s.log_period_s!r}): "
        "finer than the fastest controller's period only fills memory, and the metrics are "
        "read from the log, which coarser would leave nearly empty",
    )
    need(_shares_grid(settings), "simulation.log_period_s", _no_grid_reason(settings))
    need(s.accuracy > 0, "simulation.accuracy", "must be positive")
    need(s.max_speed_factor > 0, "simulation.max_speed_factor", "must be positive")
    need(s.max_tool_error_m > 0, "simulation.max_tool_error_m", "must be positive")
    need(
        s.max_wall_time_s is None or s.max_wall_time_s > 0,
        "simulation.max_wall_time_s",
        "must be positive (or null: no wall-clock guard)",
    )
    need(
        s.fixed_step or s.integrator not in FIXED_STEP_ONLY,
        "simulation.integrator",
        f"{s.integrator} has no error estimate: Drake runs it only with fixed_step: true "
        "(or choose an error-controlled scheme such as runge_kutta3)",
    )


def _scope_problems(settings: EvaluationSettings, need) -> None:
    """What runs: an engine the controller suits, a profile the fidelity can follow, a
    workspace grid and payload cases that fit in memory."""
    c = settings.controller_settings
    need(
        settings.fidelity != "closed_loop" or settings.engine != "batch" or c.rate_Hz is not None,
        "engine",
        "the batch engine runs sampled controllers only (controller_settings.rate_Hz is "
        "null): write engine: drake for a continuous-time controller",
    )
    need(
        settings.profile != "step" or settings.fidelity != "perfect_tracking",
        "profile",
        "a step reference has no velocity or acceleration, so perfect tracking of it would "
        "be static torques only: run profile: step at fidelity: closed_loop",
    )
    need(settings.workspace_grid >= 2, "workspace_grid", "must be at least 2")
    need(
        settings.workspace_grid <= MAX_WORKSPACE_GRID,
        "workspace_grid",
        f"must be at most {MAX_WORKSPACE_GRID} (got {settings.workspace_grid}): its "
        f"{settings.workspace_grid}^2 poses of 3 x 3 inertias would need more than "
        f"{MAX_WORKSPACE_BYTES // 2**20} MiB per payload case",
    )
    payloads = settings.payloads_kg
    need(
        bool(payloads) and all(p >= 0 for p in payloads),
        "payloads_kg",
        "needs non-negative payload masses",
    )
    need(
        len(payloads) <= MAX_PAYLOAD_CASES,
        "payloads_kg",
        f"lists {len(payloads)} payloads; at most {MAX_PAYLOAD_CASES}: each is one more run "
        "of every case",
    )
    twice = repeated(payloads)
    need(
        not twice,
        "payloads_kg",
        f"lists {twice} kg more than once: a payload twice only runs every case again",
    )


def repeated(values) -> str:
    """The values listed more than once, as text (the first three, then how many more);
    "" when each is listed once."""
    counts = Counter(values)
    twice = [v for v, n in counts.items() if n > 1]
    shown = ", ".join(f"{v:g}" for v in twice[:3])
    return shown + (f" and {len(twice) - 3} more" if len(twice) > 3 else "")


def _rate_ok(rate_Hz: float | None) -> bool:
    """A controller rate (Hz) a run can sample at: None (continuous) or (0, MAX_RATE_HZ]."""
    return rate_Hz is None or 0 < rate_Hz <= MAX_RATE_HZ


def _on_event_grid(settings: EvaluationSettings) -> bool:
    """Whether the batch engine runs this evaluation: its closed loop on engine batch, or
    max_bandwidth's search (which runs there whatever the engine)."""
    c = settings.controller_settings
    closed = settings.fidelity == "closed_loop"
    return closed and (settings.engine == "batch" or c.tuning == "max_bandwidth")


def _shares_grid(settings: EvaluationSettings) -> bool:
    """The batch engine finds an event grid for the controller and log periods (checked
    only when both are valid: their own keys report them otherwise)."""
    rate, log = settings.controller_settings.rate_Hz, settings.simulation.log_period_s
    if not _on_event_grid(settings) or rate is None or not _rate_ok(rate):
        return True
    if not MIN_LOG_PERIOD_S <= log <= MAX_LOG_PERIOD_S:
        return True
    return event_grid(rate, log) is not None


def _no_grid_reason(settings: EvaluationSettings) -> str:
    rate = settings.controller_settings.rate_Hz
    return (
        f"{settings.simulation.log_period_s!r} s is no whole multiple of the controller "
        f"period 1/{rate!r} Hz divided by 1 to {MAX_GRID_DIVISIONS}: the batch engine puts "
        "controller, log and watchdog events on one grid; use a multiple of the controller "
        "period"
    )


def bandwidth_ceiling_rad_per_s(
    c: ControllerSettings, resonances_rad_per_s: tuple[float, ...] = ()
) -> float:
    """max_bandwidth's ceiling (rad/s): min(2 pi rate_Hz / N, omega_R / r).

    A sampled servo keeps close to its continuous design while its sampling frequency is
    some 20 to 30 times its closed-loop bandwidth (Franklin, Powell and Workman, *Digital
    Control of Dynamic Systems*, 3rd ed., section 11.1: "sample rate ... 20 times the
    bandwidth"), N = ``sampling_ratio``.  And a servo whose model leaves out the structure's
    compliance must keep its bandwidth well below the lowest unmodelled resonance: Slotine
    and Li 1991, *Applied Nonlinear Control*, section 7.3 (robustness to unmodelled
    dynamics) put it at a third of it or below, r = ``resonance_ratio``.  omega_R is
    ``structural_resonance_rad_per_s`` when given (one for every design), else the lowest
    of ``resonances_rad_per_s``, the design's own per drive (models/resonance.py)."""
    ceiling = sampling_ceiling_rad_per_s(c)
    given = c.structural_resonance_rad_per_s
    lowest = given if given is not None else min(resonances_rad_per_s, default=math.inf)
    return min(ceiling, lowest / c.resonance_ratio)


def drive_ceilings_rad_per_s(
    c: ControllerSettings, resonances_rad_per_s: tuple[float, float, float]
) -> tuple[tuple[float, float, float], tuple[str, str, str]]:
    """max_bandwidth's ceiling of each drive, c_i = min(2 pi rate_Hz / N, omega_R,i / r)
    (rad/s; ``bandwidth_ceiling_rad_per_s``'s two limits, drive by drive), and what sets
    each, ``sampling`` or ``resonance``.  omega_R,i is drive i's own first resonance
    (models/resonance.py), or ``structural_resonance_rad_per_s`` for every drive when
    given."""
    sampling = sampling_ceiling_rad_per_s(c)
    given = c.structural_resonance_rad_per_s
    own = (given,) * 3 if given is not None else resonances_rad_per_s
    pairs = [
        (r / c.resonance_ratio, "resonance")
        if r / c.resonance_ratio < sampling
        else (sampling, "sampling")
        for r in own
    ]
    (a, la), (b, lb), (d, ld) = pairs
    return (a, b, d), (la, lb, ld)


def sampling_ceiling_rad_per_s(c: ControllerSettings) -> float:
    """The sampling limit of the bandwidth, 2 pi rate_Hz / N (rad/s; inf when continuous)."""
    return 2.0 * math.pi * (c.rate_Hz or math.inf) / c.sampling_ratio


def _tuning_problems(c: ControllerSettings, need) -> None:
    """The tuning's keys: fixed_gains needs its gains, max_bandwidth a bracket to search,
    sliding mode's switching terms their signs."""
    _gain_problems(c, need)
    _bandwidth_problems(c, need)
    if isinstance(c, SlidingModeSettings):
        _switching_problems(c, need)


def _gain_problems(c: ControllerSettings, need) -> None:
    """fixed_gains needs positive gains; max_bandwidth chooses them, so refuses given ones."""
    key = "controller_settings"
    for name in ("kp_N_m_per_rad", "kd_N_m_s_per_rad"):
        given = getattr(c, name)
        need(
            c.tuning != "fixed_gains" or given is not None,
            f"{key}.{name}",
            "tuning fixed_gains needs the gains: give kp_N_m_per_rad and kd_N_m_s_per_rad",
        )
        need(
            given is None or all(g > 0 for g in given),
            f"{key}.{name}",
            "gains must be positive",
        )
        need(
            c.tuning != "max_bandwidth" or given is None,
            f"{key}.{name}",
            "tuning max_bandwidth chooses the gains: remove the given gains "
            "(or use tuning: fixed_gains)",
        )


def _bandwidth_problems(c: ControllerSettings, need) -> None:
    """max_bandwidth's ceiling and bracket: positive ratios, a bounded number of bisections,
    and a lowest frequency below the ceiling."""
    key = "controller_settings"
    need(c.sampling_ratio > 0, f"{key}.sampling_ratio", "must be positive")
    need(
        c.structural_resonance_rad_per_s is None or c.structural_resonance_rad_per_s > 0,
        f"{key}.structural_resonance_rad_per_s",
        "must be positive (or null: no resonance limit)",
    )
    need(
        1 <= c.bisection_steps <= MAX_BISECTION_STEPS,
        f"{key}.bisection_steps",
        f"must be at least 1 and at most {MAX_BISECTION_STEPS} (got {c.bisection_steps}): "
        f"each step runs every case again, and after {MAX_BISECTION_STEPS} the bracket on w "
        "is within 1.4e-5",
    )
    need(c.resonance_ratio > 0, f"{key}.resonance_ratio", "must be positive")
    need(
        c.bandwidth_tolerance is None or c.bandwidth_tolerance > 0,
        f"{key}.bandwidth_tolerance",
        "must be positive (or null: bisection_steps only)",
    )
    need(
        c.min_bandwidth_rad_per_s > 0,
        f"{key}.min_bandwidth_rad_per_s",
        "must be positive",
    )
    resonance = c.structural_resonance_rad_per_s
    ceiling_known = (
        c.sampling_ratio > 0
        and _rate_ok(c.rate_Hz)
        and (resonance or 1) > 0
        and c.resonance_ratio > 0
    )
    if c.tuning == "max_bandwidth" and ceiling_known:  # else its own key says what is wrong
        need(
            c.rate_Hz is not None,
            f"{key}.rate_Hz",
            "tuning max_bandwidth runs sampled servos on the batch engine (rate_Hz is null)",
        )
        ceiling = bandwidth_ceiling_rad_per_s(c)
        need(
            c.min_bandwidth_rad_per_s < ceiling,
            f"{key}.min_bandwidth_rad_per_s",
            f"must be below the bandwidth ceiling {ceiling:.6g} rad/s "
            "(min(2 pi rate_Hz / sampling_ratio, structural_resonance_rad_per_s / "
            "resonance_ratio))",
        )


def _switching_problems(c: SlidingModeSettings, need) -> None:
    """Sliding mode's switching terms: a positive safety factor, a layer no stiffer than the
    servo's, no negative bound or fraction, a positive boundary layer."""
    key = "controller_settings"
    need(c.boundary_layer_rad > 0, f"{key}.boundary_layer_rad", "must be positive")
    need(c.switching_safety_factor > 0, f"{key}.switching_safety_factor", "must be positive")
    need(c.layer_stiffness_ratio >= 1, f"{key}.layer_stiffness_ratio", "must be at least 1")
    need(
        c.disturbance_bound_N_m is None or all(d >= 0 for d in c.disturbance_bound_N_m),
        f"{key}.disturbance_bound_N_m",
        "must not be negative",
    )
    need(
        c.switching_torque_fraction is None or all(f >= 0 for f in c.switching_torque_fraction),
        f"{key}.switching_torque_fraction",
        "must not be negative",
    )


def _pace_problems(settings: EvaluationSettings, need) -> None:
    """drive_limited times one straight joint path per move (per leg of decoupled_waist),
    so it needs a schedule with one, replaces the profile, and needs a margin in [0, 1)."""
    m = settings.pace_torque_margin
    need(
        math.isfinite(m) and 0.0 <= m < 1.0,
        "pace_torque_margin",
        f"must be in [0, 1): the share of each drive's torque left to the servo (got {m!r})",
    )
    if settings.pace != "drive_limited":
        return
    need(
        settings.schedule != "uncoordinated",
        "schedule",
        "pace drive_limited time-scales one straight joint path per move, and uncoordinated "
        "joints run their own profiles on no common path: use simultaneous or decoupled_waist "
        "(or pace: fixed)",
    )
    need(
        settings.profile == "trapezoid",
        "profile",
        f"pace drive_limited plans its own time-optimal profile, so profile {settings.profile} "
        "does not apply: leave profile at trapezoid (or use pace: fixed)",
    )


def _plant_error_problems(errors, *, source: str, path: str) -> list:
    """Names unique and plain, scales positive; paths and the resulting designs are
    design/study.py's to check (they need the base design)."""
    from design.schema import Problem

    out, seen = [], set()
    for i, e in enumerate(errors):
        where = f"{path}.plant_errors[{i}]"
        if not e.name or not e.name.replace("_", "").isalnum() or e.name in seen:
            out.append(
                Problem(
                    source,
                    f"{where}.name",
                    f"needs a unique name of letters, digits and _ (got {e.name!r})",
                )
            )
        seen.add(e.name)
        if not (e.scale or e.set):
            out.append(Problem(source, where, "changes nothing: give scale or set"))
        for key, value in e.scale.items():
            if not value > 0:
                out.append(
                    Problem(source, f"{where}.scale.{key}", f"must be positive (got {value!r})")
                )
        for key in set(e.scale) & set(e.set):
            out.append(Problem(source, f"{where}.set.{key}", "is also scaled: give it once"))
    return out
