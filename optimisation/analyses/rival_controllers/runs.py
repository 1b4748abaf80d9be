"""Claim 6's closed loops (optimisation/analyses/rival_controllers/): each controller
variant's evaluation on the batch engine, tuned, with the plant errors, and the numbers of
its runs.

A *variant* is a controller law with its tuning rule (``VARIANTS``):

* ``pd_gravity_table``, ``computed_torque``, ``mrac`` and ``sliding_mode`` (Slotine and
  Li's law with the model's feed-forward, ``sliding_feedforward: true``; switching gain
  from the disturbance bound with the layer's balance condition, the default
  ``switching_torque_fraction: null``, models/controllers.switching_rule): ``max_bandwidth``,
  the largest w up to the ceiling that keeps every drive within its limits for every payload
  and plant error (optimisation/tuning.py), searched per controller; each drive's ceiling
  min(2 pi rate / 20, omega_R,i / r), omega_R,i the preset's own first resonance of that
  drive (models/resonance.py; or one resonance for every drive, the labelled override);
* ``sliding_mode_room``: the disturbance-bound rule with its switching term given room:
  fixed bandwidth at ``sliding_room_fraction`` x the ceiling and ``layer_stiffness_ratio``
  1 / fraction^2, so the layer's switching spring U1 / phi reaches the ceiling's stiffness
  (a layer that many times thinner than the balance condition's, U1 still k D);
* ``sliding_mode_fractions`` (the old fractions of the torque limit without feed-forward,
  "before", a 2 mrad layer: the near-ideal switching the paper's argument assumes): fixed
  bandwidth at ``sliding_room_fraction`` x the ceiling, where the fractions' layer (widened
  to keep the sampled servo's stiffness at the ceiling, ``boundary_layers``) stays finite;
* ``sliding_mode_pd``: the paper's law with the gravity table only
  (``sliding_feedforward: false``, D the whole inertial torque: the PD servo inside its
  layer), ``max_bandwidth``, labelled beside the headline law;
* ``pd_room``: the PD servo at that same fixed bandwidth, the servo both sliding-mode
  variants beside are built on (what their switching adds to it);
* ``pd_mrac_gains``: the PD servo at MRAC's final adapted Kp, Kd (``fixed_gains``, from
  ``run.extras["controller_memory"]`` of MRAC's heaviest-payload nominal run).

A max_bandwidth variant that no w keeps within the drives runs at the ceiling with its
``tuned`` flag 0, so its numbers are labelled as outside the drive limits.

Every variant's evaluation has the payload cases on the nominal arm and then on each plant
error's arm (``plant_errors``: link-3 mass and inertia, friction, gripper mass; the
controller's model nominal, optimisation/evaluation.py), logged at ``log_period_s``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from design.settings import (
    ControllerSettings,
    EvaluationSettings,
    PlantError,
    SimulationSettings,
    drive_ceilings_rad_per_s,
    settings_for,
)
from models.resonance import Resonance, resonance
from models.trajectory import planned_cycle
from optimisation.analyses.common import no_servo as _no_servo
from optimisation.evaluation import Evaluation, evaluate
from optimisation.metrics import METRICS
from optimisation.metrics.error import settled_errors_m

#: Per run: the metric registry's numbers findings.json keeps.
RUN_METRICS = (
    "tool_error_max_mm",
    "tool_error_rms_mm",
    "settled_error_max_mm",
    "settled",
    "settling_spread_mm",
    "within_drive_limits",
    "peak_total_power_W",
    "energy_per_cycle_J",
)
#: Per plant-error run: the numbers findings.json keeps.
ERROR_METRICS = ("tool_error_max_mm", "settled_error_max_mm", "settled", "within_drive_limits")
#: The max_bandwidth variants (law, switching fractions or None for the bound rule).
TUNED = {
    "pd_gravity_table": ("pd_gravity_table", None),
    "computed_torque": ("computed_torque", None),
    "sliding_mode": ("sliding_mode", None),
    "mrac": ("mrac", None),
}
FRICTION_PATHS = tuple(
    f"drives.{d}.{k}"
    for d in ("waist", "shoulder", "elbow")
    for k in ("viscous_friction_N_m_s_per_rad", "coulomb_friction_N_m")
)


def plant_errors(link3: tuple, friction: tuple, gripper: tuple) -> tuple[PlantError, ...]:
    """The simulated arm's errors: link-3 mass (its inertia scales with it), every drive's
    viscous and Coulomb friction, and the gripper's mass, each by the given factors."""
    out = []
    for k in link3:
        out.append(PlantError(name=f"link3_mass_x{k:g}", scale={"link3.mass_kg": k}))
    for k in friction:
        out.append(PlantError(name=f"friction_x{k:g}", scale=dict.fromkeys(FRICTION_PATHS, k)))
    for k in gripper:
        out.append(PlantError(name=f"gripper_mass_x{k:g}", scale={"gripper.mass_kg": k}))
    return tuple(out)


@dataclass(frozen=True, kw_only=True)
class Setup:
    """What every variant of one preset shares: schedule, payloads (kg), the ceiling's rule
    (``resonance_ratio`` r, and ``resonance_rad_per_s``: one resonance for every drive, the
    override, or None: the design's own), the search's ``bandwidth_tolerance``, plant
    errors, log period (s); and, from ``with_ceilings``, each drive's ceiling (rad/s) and
    the design's resonances they come from."""

    schedule: str
    payloads_kg: tuple[float, ...]
    resonance_rad_per_s: float | None
    resonance_ratio: float
    bandwidth_tolerance: float | None
    errors: tuple[PlantError, ...]
    log_period_s: float
    ceiling_rad_per_s: tuple[float, float, float] = (float("inf"),) * 3  # each drive's
    resonance: Resonance | None = None

    def controller(self, law: str = "pd_gravity_table", **kw) -> ControllerSettings:
        """``law``'s settings: model without payload, this ceiling's rule, and ``kw``."""
        rule = {"resonance_ratio": self.resonance_ratio}
        rule |= {"bandwidth_tolerance": self.bandwidth_tolerance}
        return settings_for(
            law,
            model_payload="none",
            structural_resonance_rad_per_s=self.resonance_rad_per_s,
            **rule | kw,
        )

    def settings(
        self, law: str, c: ControllerSettings, *, payloads=None, errors=None, engine="batch"
    ):
        """Evaluation settings of ``law`` with controller settings ``c``."""
        return EvaluationSettings(
            controller=law,
            schedule=self.schedule,
            engine=engine,
            payloads_kg=tuple(self.payloads_kg if payloads is None else payloads),
            controller_settings=c,
            simulation=SimulationSettings(log_period_s=self.log_period_s),
            plant_errors=self.errors if errors is None else errors,
        )


def with_ceilings(s: Setup, design, task) -> Setup:
    """``s`` with each drive's ceiling, min(2 pi rate / N, omega_R,i / r), as the tuning
    search sets it (optimisation/tuning.py): omega_R,i the design's own first resonance of
    drive i on the planned cycle with the heaviest payload (models/resonance.py), or the
    override for every drive.  The variants at a fixed fraction of the ceiling, and a
    max_bandwidth variant that finds no servo, run at these."""
    settings = s.settings("pd_gravity_table", s.controller())
    r = resonance(design, planned_cycle(design, task, settings), s.payloads_kg)
    ceilings, _ = drive_ceilings_rad_per_s(settings.controller_settings, r.omega_rad_per_s)
    return replace(s, ceiling_rad_per_s=ceilings, resonance=r)


@dataclass(frozen=True)
class VariantRun:
    """One variant's evaluation: law, whether its tuning rule found a w within the drives
    (``tuned``; the reason when not), the w it ran at (rad/s), its gains (actuated
    coordinates, N m/rad and N m s/rad) and the evaluation."""

    variant: str
    law: str
    tuned: bool
    reason: str
    bandwidth_rad_per_s: float
    ev: Evaluation


def run_variant(
    variant: str, law: str, c: ControllerSettings, design, task, s: Setup
) -> VariantRun:
    """``law`` under ``c``; a max_bandwidth search that finds nothing runs at the ceiling
    instead, ``tuned`` False."""
    ev = evaluate(design, task, s.settings(law, c))
    tuned, reason = True, ""
    if c.tuning == "max_bandwidth" and _no_servo(ev):
        tuned, reason = False, ev.reason
        fixed = replace(c, tuning="fixed_bandwidth", bandwidth_rad_per_s=s.ceiling_rad_per_s)
        ev = evaluate(design, task, s.settings(law, fixed))
    # the fastest drive's w (each drive's own: Gains.bandwidth_rad_per_s)
    w = max(ev.settings.controller_settings.drive_bandwidths_rad_per_s())
    if c.tuning == "fixed_gains":  # no single w: the gains' own per drive (numbers module)
        w = float("nan")
    return VariantRun(variant, law, tuned, reason, float(w), ev)


def tuned_variant(variant: str, design, task, s: Setup) -> VariantRun:
    """A max_bandwidth variant of ``TUNED``."""
    law, fractions = TUNED[variant]
    own = {} if fractions is None else {"switching_torque_fraction": tuple(fractions)}
    c = s.controller(law, tuning="max_bandwidth", **own)
    return run_variant(variant, law, c, design, task, s)


def sliding_beside(
    variant: str, fractions, room: float, design, task, s: Setup, **controller
) -> VariantRun:
    """Sliding mode at fixed bandwidth room x the ceiling, with the given switching
    fractions (None: the disturbance-bound rule) and any other ``controller`` settings."""
    c = s.controller(
        "sliding_mode",
        bandwidth_rad_per_s=tuple(room * c for c in s.ceiling_rad_per_s),
        switching_torque_fraction=None if fractions is None else tuple(fractions),
        **controller,
    )
    return run_variant(variant, "sliding_mode", c, design, task, s)


def nominal_runs(ev: Evaluation):
    """The runs on the nominal arm, one per payload."""
    return [r for r in ev.runs if not r.extras.get("plant_error")]


def mrac_final_gains(mrac: VariantRun) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """MRAC's (final Kp, final Kd, initial Kp, initial Kd) on its heaviest-payload nominal
    run (actuated coordinates; N m/rad, N m s/rad)."""
    runs = [r for r in nominal_runs(mrac.ev) if not r.failed]
    run = max(runs, key=lambda r: r.payload_kg)
    memory = run.extras["controller_memory"]
    return memory[-1, :3], memory[-1, 3:6], memory[0, :3], memory[0, 3:6]


def pd_at_gains(kp, kd, design, task, s: Setup) -> VariantRun:
    """The PD servo with gravity table at the fixed gains ``kp``, ``kd``."""
    c = s.controller(
        tuning="fixed_gains",
        kp_N_m_per_rad=tuple(float(x) for x in kp),
        kd_N_m_s_per_rad=tuple(float(x) for x in kd),
    )
    return run_variant("pd_mrac_gains", "pd_gravity_table", c, design, task, s)


def run_numbers(ev: Evaluation, run, names=RUN_METRICS) -> dict[str, float]:
    """The metrics ``names`` of one run (NaN for a failed run)."""
    if run.failed:
        return {name: float("nan") for name in names}
    return {name: float(METRICS[name].run_fn(ev, run)) for name in names}


def _fixed(v: VariantRun) -> ControllerSettings:
    """``v``'s controller settings with the w it ran at fixed (its gains as they ran)."""
    c = v.ev.settings.controller_settings
    return replace(c, tuning="fixed_bandwidth") if c.tuning == "max_bandwidth" else c


def belief_error(v: VariantRun, e: float, payload: float, design, task, s: Setup) -> float:
    """Max tool error (mm) of ``v``'s law at its w with the controller's link-3 inertia
    wrong by ``e`` (a belief error: the simulated arm nominal), at ``payload`` (kg)."""
    c = replace(_fixed(v), link3_inertia_error=e)
    ev = evaluate(design, task, s.settings(v.law, c, payloads=[payload], errors=()))
    return run_numbers(ev, ev.runs[0], ("tool_error_max_mm",))["tool_error_max_mm"]


@dataclass(frozen=True)
class Adaptation:
    """The repeated cycle: settled error (mm) at each set-point reached, in order, and the
    worst of the repeated set-points on their first and last visits (mm)."""

    stop_names: tuple[str, ...]
    settled_error_mm: np.ndarray
    first_mm: float
    last_mm: float


def adaptation(v: VariantRun, task, cycles: int, payload: float, design, s: Setup):
    """``v``'s law at its w, the cycle ``cycles`` times over at ``payload`` (kg), nominal
    arm: the Adaptation, or None when the run failed."""
    c = _fixed(v)
    repeated = replace(task, setpoints=task.setpoints * cycles)
    ev = evaluate(design, repeated, s.settings(v.law, c, payloads=[payload], errors=()))
    run = ev.runs[0]
    if run.failed:
        return None
    settled = settled_errors_m(ev, run) * 1e3
    names = [stop.name for stop in ev.trajectory.stops]
    again = {m for m in names if names.count(m) > 1}
    first = max(settled[names.index(m)] for m in again)
    last = max(settled[len(names) - 1 - names[::-1].index(m)] for m in again)
    return Adaptation(tuple(names), settled, float(first), float(last))


def drake_check(v: VariantRun, payload: float, design, task, s: Setup) -> dict[str, float]:
    """``v``'s nominal run at ``payload`` (kg) on the Drake diagram, at the same gains:
    its tool_error_max_mm and settled_error_max_mm."""
    ev = evaluate(
        design, task, s.settings(v.law, _fixed(v), payloads=[payload], errors=(), engine="drake")
    )
    return run_numbers(ev, ev.runs[0], ("tool_error_max_mm", "settled_error_max_mm"))
