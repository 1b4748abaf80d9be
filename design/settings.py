"""Settings of an evaluation: controller tuning, simulation and what to run (plain data).

Kept in design/ because study files carry them; models/ and optimisation/ read them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

#: What an evaluation runs: the closed loop, or perfect tracking of the reference.
Fidelity = Literal["closed_loop", "perfect_tracking"]
#: Fidelity names of earlier versions, and what they are called now.
RENAMED_FIDELITIES = {"simulation": "closed_loop", "model": "perfect_tracking"}
#: What runs a closed loop: the batched numpy engine (models/batch/) or the Drake diagram
#: (models/simulation.py), the reference physics.
Engine = Literal["batch", "drake"]
#: The engine a study file gets when its ``evaluation`` names none (design/study.py); code
#: that builds ``EvaluationSettings`` itself (the analyses, ``armopt evaluate``) keeps Drake.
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
#: case; this bounds that array at 256 MiB.  Measured, a case peaks at about 5 times it (both
#: payloads' arrays are cached, plus the closed form's temporaries): about 1.3 GiB, which an
#: ordinary machine's worker process can hold.  The default grid, 25, is far below.
MAX_WORKSPACE_BYTES = 256 * 2**20
MAX_WORKSPACE_GRID = math.isqrt(MAX_WORKSPACE_BYTES // (3 * 3 * 8))  # 1930 nodes per axis


@dataclass(frozen=True, kw_only=True)
class ControllerSettings:
    """Tuning shared by the controllers, plus each law's own parameters.

    ``model_payload`` is what the controller's model carries: ``none`` (no payload),
    ``balanced`` (the payload the counterweight balances) or a mass in kg.
    """

    natural_frequency_rad_per_s: float = 15.0
    damping_ratio: float = 1.0
    rate_Hz: float | None = 500.0  # None: continuous-time control (for exactness checks)
    kp_N_m_per_rad: tuple[float, float, float] | None = None
    kd_N_m_s_per_rad: tuple[float, float, float] | None = None
    model_payload: str | float = "none"
    gravity_resolution_rad: float = 0.08726646259971647  # 5 deg
    link3_inertia_error: float = 0.0  # relative error of the model's link-3 inertia (robustness)
    # sliding_mode: S = -C e + w; region 1 (e S > 0): u = U1 sgn(e) - kd w;
    # region 2 (e S < 0): u = U2 sgn(w) + kp e; sgn smoothed over a boundary layer.
    sliding_slope_per_s: float | None = None  # C, default the natural frequency
    switching_torque_fraction: tuple[float, float] = (0.02, 0.005)  # U1, U2 (1/p1, 1/p2) / limit
    boundary_layer_rad: float = 2e-3
    # mrac: s = e' + lam e; Kp' = g Kp0 s e / (lam E^2), Kd' = g Kd0 s e' / (lam E)^2, Ka' = ...
    adaptation_rate_per_s: float = 2.0
    adaptation_error_scale_rad: float = 0.01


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
    profile: Literal["trapezoid", "quintic"] = "trapezoid"
    # closed_loop: the simulated servo; perfect_tracking: inverse dynamics of the reference
    # plus the servo's static settled error (fast, for searches)
    fidelity: Fidelity = "closed_loop"
    # batch: many runs in lockstep (models/batch/); drake: the Drake diagram.  Only a
    # closed_loop evaluation reads it.
    engine: Engine = "drake"
    payloads_kg: tuple[float, ...] = (0.0, 5.0, 10.0)
    controller_settings: ControllerSettings = field(default_factory=ControllerSettings)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    workspace_grid: int = 25  # nodes per axis of the (theta2, theta3) coupling grid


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
    """Values a typed load accepts but no run can use: reported before any case runs."""
    from design.schema import Problem

    out = []
    c, s = settings.controller_settings, settings.simulation

    def need(ok: bool, key: str, reason: str) -> None:
        if not ok:
            out.append(Problem(source, f"{path}.{key}", reason))

    need(
        c.natural_frequency_rad_per_s > 0,
        "controller_settings.natural_frequency_rad_per_s",
        "must be positive",
    )
    need(c.damping_ratio > 0, "controller_settings.damping_ratio", "must be positive")
    need(
        c.rate_Hz is None or c.rate_Hz > 0,
        "controller_settings.rate_Hz",
        "must be positive (or null: continuous)",
    )
    mp = c.model_payload
    need(
        _model_payload_ok(mp),
        "controller_settings.model_payload",
        f"must be none, balanced or a finite, non-negative mass in kg (got {mp!r})",
    )
    need(
        c.gravity_resolution_rad > 0,
        "controller_settings.gravity_resolution_rad",
        "must be positive",
    )
    need(c.link3_inertia_error > -1, "controller_settings.link3_inertia_error", "must exceed -1")
    need(c.boundary_layer_rad > 0, "controller_settings.boundary_layer_rad", "must be positive")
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
    need(s.log_period_s > 0, "simulation.log_period_s", "must be positive")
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
    need(
        settings.fidelity != "closed_loop" or settings.engine != "batch" or c.rate_Hz is not None,
        "engine",
        "the batch engine runs sampled controllers only (controller_settings.rate_Hz is "
        "null): write engine: drake for a continuous-time controller",
    )
    need(settings.workspace_grid >= 2, "workspace_grid", "must be at least 2")
    need(
        settings.workspace_grid <= MAX_WORKSPACE_GRID,
        "workspace_grid",
        f"must be at most {MAX_WORKSPACE_GRID} (got {settings.workspace_grid}): its "
        f"{settings.workspace_grid}^2 poses of 3 x 3 inertias would need more than "
        f"{MAX_WORKSPACE_BYTES // 2**20} MiB per payload case",
    )
    need(
        bool(settings.payloads_kg) and all(p >= 0 for p in settings.payloads_kg),
        "payloads_kg",
        "needs non-negative payload masses",
    )
    return out
