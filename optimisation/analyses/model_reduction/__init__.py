"""Claim 5 (paper, section 4): the reduced models "cut down the cost of computer simulation".

The paper reduces eqs. (1)-(3) in steps: gravity compensated (4)-(6), Td = T - Ts;
waist decoupled from the arm (7)-(9), exact only when the waist and the arm do not move
at once; the same in the variables X1 = theta1', X2 = theta2', X3 = phi' (10)-(12); and,
with c3 = 0, the balanced model (13)-(15).  Two questions: how wrong is each model where
its assumptions hold, and is it cheaper than the full model (1)-(3)?

Method.  For each preset, for the design as given ("unbalanced") and with the
counterweight that makes c3 = 0 ("balanced", design.balanced), and for the
decoupled_waist and the simultaneous schedule, a closed-loop Drake run of the task
(pd_gravity_table, logged at the controller's own rate, so the log holds every
zero-order-hold torque) supplies the states and the joint torques (``arm_conditions``).
Each model of models/paper.MODELS is then driven by those same torques:

* (primary) instantaneous accelerations at every logged state, against the Drake plant's
  time derivatives at that state and torque (``acceleration_errors``): relative RMS
  error, overall, per phase and, for the models that assume theta1' = 0, inside and
  outside that assumption;
* a short open-loop replay (``window_rows``, ``window_errors``): windows of
  ``replay_horizon_steps`` controller periods (0.1 s) started every
  ``replay_stride_steps`` through each stretch of motion, each integrated from the Drake
  state logged at its start with the logged torques held as the controller held them
  (fixed-step RK4, one step per controller period) and compared with the Drake plant
  replayed by the same integrator; its largest tool-point error (mm).  Bounded, unlike a
  replay of a whole stretch (seconds), whose error of metres is the open-loop arm's drift
  (``window_rows`` says why); the whole-stretch replay (``replay_errors_max``) is kept as
  context and drawn in the replay figures.

Where the assumption holds (``inside_assumption``): the decoupled models (7)-(12) assume
theta1' = 0 while the arm moves, taken as the samples of the arm-alone phase of the
decoupled_waist schedule where |theta1'| <= ``waist_rate_threshold`` times the task's
peak planned waist rate (``waist_rate_threshold_rad_per_s``); a replay window is inside
when every sample of it is.  The balanced model (13)-(15) also assumes c3 = 0, so it is
inside only on the balanced design.  Their errors elsewhere (waist turning alone, all
joints together, |theta1'| above the threshold) are reported apart, as outside the
assumption, and are not the headline.

The paper's models are the links only; the drives' reflected rotor inertia R and
viscous friction D are not in them.  So that the study measures the reductions and not
that omission, every model is completed as models/closed_form.py completes eqs. (1)-(3):
(A + R) vdot = u - h - D v, with A and h the model's own inertia and bias (A^-1 read from
the model's response to unit torques, exact since every model is affine in the torque).
The model of eqs. (1)-(3) as printed, without the drives, is reported alongside as
``full_without_drives``.  Torques in: T for (1)-(3), Td = T - Ts(q) for the others (Ts of
the true design), per each model's definition; ``reduced`` takes and returns the
X variables, converted from and back to theta rates here (models.py).

Cost (cost.py), like for like: every model in numpy as models/paper.py defines
it, one state per call and vectorised, and the RK4 replay it drives; the finding is the
full model's cost over each reduced model's.  The Drake plant's C++ is timed beside them
as context only (against numpy it measures the implementation, not the model).

Structure: ``compute`` returns a ``Result`` holding the numbers and, per arm, the replay
error curves, the acceleration errors by phase and the costs; ``figures``
(figures.py) draws from it, and ``verdict`` judges it.  The settings are the
fields of ``Parameters``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from design import PaperParameters, balanced, paper_parameters
from design.settings import ControllerSettings, SimulationSettings
from models import kinematics
from models.closed_form import reflected_inertia_kg_m2
from models.drives import friction_coefficients, friction_torque_of
from models.simulation import simulate
from models.trajectory import plan
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.common import short_task
from optimisation.analyses.model_reduction.cost import forward_dynamics_python_us, time_models
from optimisation.analyses.model_reduction.figures import figures
from optimisation.analyses.model_reduction.models import (
    MODEL_NAMES,
    DrakeDerivatives,
    model_acceleration,
    rk4_replay_rows,
    rows_acceleration,
    segment_batch,
)
from optimisation.analyses.model_reduction.numbers import numbers
from optimisation.analyses.model_reduction.result import (
    ArmAccuracy,
    ArmResult,
    ConditionResult,
    ModelAccuracy,
    Parameters,
    ReplayCurve,
    ReplayPanel,
    Result,
)

#: The designs compared: as given, and with the counterweight that makes c3 = 0.
VARIANTS = ("unbalanced", "balanced")
PHASES = ("waist_alone", "arm_alone", "together")
PHASE_TEXT = {
    "waist_alone": "waist alone",
    "arm_alone": "arm alone",
    "together": "all joints together",
    "dwell": "dwell",
}


# --- The closed-loop runs --------------------------------------------------------------


def motion_segments(trajectory, h: float) -> list[tuple[int, int, str]]:
    """(first, last) log indices and phase of each stretch of motion: the windows that start
    together (the decoupled schedule's waist move, then its arm move; a simultaneous move).
    ``h`` is the log period (s)."""
    groups: dict[int, list] = {}
    for w in trajectory.windows:
        groups.setdefault(round(w.t0 / h), []).append(w)
    out = []
    for k0, ws in sorted(groups.items()):
        k1 = round(max(w.t0 + w.duration for w in ws) / h)
        joints = {w.joint for w in ws}
        phase = "waist_alone" if joints == {0} else "arm_alone" if 0 not in joints else "together"
        out.append((k0, k1, phase))
    return out


def sample_phases(run) -> np.ndarray:
    """Phase of every logged sample but the last, from the reference rates."""
    vr = run.v_ref_rad_per_s[:-1]
    waist = vr[:, 0] != 0.0
    arm = np.any(vr[:, 1:] != 0.0, axis=1)
    return np.where(
        waist & arm, "together", np.where(waist, "waist_alone", np.where(arm, "arm_alone", "dwell"))
    )


def waist_rate_threshold_rad_per_s(run, par: Parameters) -> float:
    """The |theta1'| (rad/s) up to which theta1' = 0 counts as holding: the fraction
    ``par.waist_rate_threshold`` of the run's peak planned waist rate.  Relative to the
    waist's own speed scale because the terms (7)-(12) drop go as theta1' theta2' and
    theta1'^2: at 2 % of the peak waist rate they are 2 % and 0.04 % of their size during
    the waist's move."""
    return par.waist_rate_threshold * float(np.abs(run.v_ref_rad_per_s[:, 0]).max())


def inside_assumption(run, phases: np.ndarray, threshold: float) -> np.ndarray:
    """The logged samples (all but the last) where the decoupled models' assumption holds:
    the arm moves alone (the decoupled_waist schedule's arm-alone phase) and the servo's
    residual waist rate |theta1'| is at most ``threshold`` rad/s."""
    return (phases == "arm_alone") & (np.abs(run.v_rad_per_s[:-1, 0]) <= threshold)


#: The models that assume theta1' = 0 while the arm moves; ``balanced`` also c3 = 0.
ASSUMING = ("decoupled_waist", "reduced", "balanced")


def assumption_mask(name: str, c: Condition, mask: np.ndarray) -> np.ndarray:
    """``mask`` where model ``name``'s assumption may hold on c's design: everywhere but
    for the balanced model (13)-(15) on a design with c3 != 0, where it holds nowhere."""
    return mask & (name != "balanced" or c.variant == "balanced")


def closed_loop_run(design, task, schedule, controller, payload, rate_hz):
    """The planned trajectory and a closed-loop Drake run logged at ``rate_hz`` (Hz, the
    controller's rate) with ``payload`` (kg)."""
    trajectory = plan(design, task, schedule=schedule)
    run = simulate(
        design=design,
        trajectory=trajectory,
        controller=controller,
        payload_kg=payload,
        settings=SimulationSettings(log_period_s=1.0 / rate_hz),
    )
    if run.failed:
        raise RuntimeError(f"closed-loop run failed ({schedule}): {run.reason}")
    return trajectory, run


@dataclass(eq=False)
class Condition:
    """One closed-loop run of part (a) and what is derived from it; ``key`` is
    ``{arm}_{variant}_{schedule}``, the prefix of its numbers."""

    key: str
    variant: str
    schedule: str
    design: object
    p: PaperParameters
    drake: DrakeDerivatives
    run: object
    segments: list
    a_drake: np.ndarray  # Drake's accelerations at the logged states and torques, rad/s^2
    phases: np.ndarray  # phase of each logged sample
    inside: np.ndarray  # samples where theta1' = 0 holds while the arm moves alone


def run_condition(label, variant, schedule, design, p, drake, task, par: Parameters, h):
    """The closed-loop run of one design and schedule, logged every ``h`` seconds, with
    the Drake plant's accelerations along it."""
    trajectory, run = closed_loop_run(design, task, schedule, par.controller, par.payload_kg, 1 / h)
    a_drake = drake(run.q_rad[:-1], run.v_rad_per_s[:-1], run.joint_torque_N_m[1:])
    phases = sample_phases(run)
    return Condition(
        f"{label}_{variant}_{schedule}",
        variant,
        schedule,
        design,
        p,
        drake,
        run,
        motion_segments(trajectory, h),
        a_drake,
        phases,
        inside_assumption(run, phases, waist_rate_threshold_rad_per_s(run, par)),
    )


def arm_conditions(label, base, task, par: Parameters, h) -> tuple[list[Condition], dict]:
    """Every variant and schedule of one preset, unbalanced first, and each variant's c3
    (m)."""
    conditions: list[Condition] = []
    c3_m = {}
    for variant in VARIANTS:
        design = base if variant == "unbalanced" else balanced(base, payload_kg=par.payload_kg)
        p = paper_parameters(design, payload_kg=par.payload_kg)
        drake = DrakeDerivatives(design, par.payload_kg)
        c3_m[variant] = p.c3
        for schedule in par.schedules:
            conditions.append(
                run_condition(label, variant, schedule, design, p, drake, task, par, h)
            )
    return conditions, c3_m


def servo_rates(c: Condition) -> dict[str, float]:
    """How far the closed loop departs from the paper's premise of section 4(b): the
    largest waist rate while the arm moves alone (and the share of those samples inside
    the assumption), and the arm's and the waist's while the waist moves alone (rad/s);
    ConditionResult's fields, those of a phase that does not occur left out."""
    out: dict[str, float] = {}
    v = c.run.v_rad_per_s[:-1]
    if (c.phases == "arm_alone").any():
        out["arm_alone_waist_rate_max_rad_per_s"] = float(
            np.abs(v[c.phases == "arm_alone", 0]).max()
        )
        out["arm_alone_inside_assumption_fraction"] = float(
            c.inside.sum() / (c.phases == "arm_alone").sum()
        )
    if (c.phases == "waist_alone").any():
        out["waist_alone_arm_rate_max_rad_per_s"] = float(
            np.abs(v[c.phases == "waist_alone", 1:]).max()
        )
        out["waist_alone_waist_rate_max_rad_per_s"] = float(
            np.abs(v[c.phases == "waist_alone", 0]).max()
        )
    return out


# --- Part (a): accuracy ----------------------------------------------------------------


@dataclass(eq=False)
class ReplayBatch:
    """Every stretch of motion of one preset's conditions, replayed together: ``rows``
    [(condition, (k0, k1, phase))], their initial states ``x0`` (S, 6), held torques ``u``
    (S, n, 3, N m), ``lengths`` (steps), and the Drake plant's replay: positions ``ref``
    (S, n + 1, 3), rad, and tool points ``tool_ref`` (S, n + 1, 3), m."""

    rows: list
    x0: np.ndarray
    u: np.ndarray
    lengths: list[int]
    ref: np.ndarray
    tool_ref: np.ndarray

    def of(self, c: Condition) -> list[int]:
        """The rows of condition ``c``."""
        return [j for j, (cj, _) in enumerate(self.rows) if cj is c]


def replay_batch(rows: list, h: float) -> ReplayBatch:
    """The stretches [(condition, (k0, k1, phase))] and the Drake plant replayed over them
    by the same integrator (step h, s): the reference."""
    x0, u, lengths = segment_batch([(c.run, s) for c, s in rows])
    ref = np.empty((len(rows), u.shape[1] + 1, 3))
    tool_ref = np.empty_like(ref)
    # One replay per condition (its Drake plant evaluates its rows one state at a time, so
    # a row's replay is the same as alone; the numpy RK4 steps once for all of them), each
    # row through its own length only: after it, NaN (nothing reads it).
    steps = np.asarray(lengths)
    for c in {id(c): c for c, _ in rows}.values():
        mine = [j for j, (cj, _) in enumerate(rows) if cj is c]
        ref[mine] = rk4_replay_rows(lambda _, d=c.drake: d, x0[mine], u[mine], steps[mine], h)
        tool_ref[mine] = kinematics.tool_position(c.design, ref[mine])
    return ReplayBatch(rows, x0, u, lengths, ref, tool_ref)


def window_rows(conditions: list[Condition], horizon: int, stride: int) -> list:
    """The scored short replays: windows of ``horizon`` steps started every ``stride``
    steps inside each stretch of motion, [(condition, (k, k + horizon, phase))].

    Why a fixed short horizon: an open-loop replay of a whole stretch (seconds) under
    held torques drifts without bound, since the unservoed arm falls away from the logged
    path, so its error of metres measures that drift, not the model.  Over a fixed
    horizon H from a logged state the error is bounded, about |dvdot| H^2 / 2 for an
    acceleration error dvdot, so it ranks models by the same quality the instantaneous
    acceleration error does (the primary measure), on the scale of the tool position."""
    return [
        (c, (k, k + horizon, phase))
        for c in conditions
        for k0, k1, phase in c.segments
        for k in range(k0, k1 - horizon + 1, stride)
    ]


def window_inside(b: ReplayBatch) -> np.ndarray:
    """Per row of a window batch: the decoupled models' assumption holds all through it
    (every logged sample of the window inside_assumption)."""
    return np.array([c.inside[k0:k1].all() for c, (k0, k1, _) in b.rows], dtype=bool)


def window_errors(name: str, c: Condition, w: ReplayBatch, tool_err, inside) -> dict:
    """The short replays' largest tool-point error (mm) of model ``name`` on condition c:
    overall, per phase and, for the models that assume theta1' = 0, inside and outside
    that assumption (ModelAccuracy's fields; none without windows)."""
    mine = np.array(w.of(c), dtype=int)
    if not len(mine):
        return {}
    err = tool_err[mine].max(axis=1)
    phase = np.array([w.rows[j][1][2] for j in mine])
    out = {
        "window_replay_tool_error_max_mm": float(err.max()),
        "phase_window_replay_tool_error_max_mm": {
            ph: float(err[phase == ph].max()) for ph in PHASES if (phase == ph).any()
        },
    }
    if name in ASSUMING:
        ins = assumption_mask(name, c, inside[mine])
        if ins.any():
            out["inside_assumption_window_replay_tool_error_max_mm"] = float(err[ins].max())
        if (~ins).any():
            out["outside_assumption_window_replay_tool_error_max_mm"] = float(err[~ins].max())
    return out


def drake_replay_vs_log_rad(b: ReplayBatch, c: Condition) -> float:
    """Largest joint difference (rad) between the Drake plant's replay of c's stretches and
    the closed-loop log: how well the replay reproduces the run."""
    return float(
        max(
            np.abs(b.ref[j, : b.lengths[j] + 1] - c.run.q_rad[s[0] : s[0] + b.lengths[j] + 1]).max()
            for j, (cj, s) in enumerate(b.rows)
            if cj is c
        )
    )


def model_replays(setups: list[ArmSetup], h: float) -> list[dict]:
    """Every model replayed open loop (step h, s) over every row of every preset's
    batches, the presets' whole stretches and windows in one time loop per model (each row
    its own design and drives, through its own length): per preset {model: (positions
    over ``b``, over ``w``)}, (S, n + 1, 3) each, rad, NaN after a row's end."""
    batches = [bt for s in setups for bt in (s.b, s.w)]
    n = max(bt.u.shape[1] for bt in batches)
    u = np.zeros((sum(len(bt.rows) for bt in batches), n, 3))
    starts = np.cumsum([0] + [len(bt.rows) for bt in batches])
    for bt, i in zip(batches, starts):
        u[i : i + len(bt.rows), : bt.u.shape[1]] = bt.u
    x0 = np.concatenate([bt.x0 for bt in batches])
    lengths = [k for bt in batches for k in bt.lengths]
    params = [c.p for bt in batches for c, _ in bt.rows]

    def per_row(values) -> np.ndarray:  # a preset's (3,) for each of its rows
        return np.concatenate([np.tile(v, (len(s.b.rows) + len(s.w.rows), 1)) for s, v in values])

    reflected = per_row((s, s.reflected) for s in setups)
    friction = tuple(per_row((s, s.friction[i]) for s in setups) for i in range(3))
    out: list[dict] = [{} for _ in setups]
    for name in MODEL_NAMES:
        accel_for = rows_acceleration(name, params, reflected, friction)
        traj = rk4_replay_rows(accel_for, x0, u, lengths, h)
        for k, s in enumerate(setups):
            (b0, w0), (nb, nw) = starts[2 * k : 2 * k + 2], (s.b.u.shape[1], s.w.u.shape[1])
            # Copies: the padded whole (every row to the longest stretch) is let go.
            out[k][name] = (
                traj[b0 : b0 + len(s.b.rows), : nb + 1].copy(),
                traj[w0 : w0 + len(s.w.rows), : nw + 1].copy(),
            )
    return out


def replay_errors(b: ReplayBatch, traj: np.ndarray):
    """A model's open-loop replay ``traj`` (S, n + 1, 3) of the rows of ``b``: its largest
    joint error per sample (S, n + 1), rad, and its tool-point error (S, n + 1), mm,
    against the Drake plant's replay."""
    tool = np.stack(
        [kinematics.tool_position(c.design, traj[j]) for j, (c, _) in enumerate(b.rows)]
    )
    joint_err = np.abs(traj - b.ref).max(-1)
    # Replayed trajectories, not a SimulationResult: the norm is taken here.
    tool_err = np.linalg.norm(tool - b.tool_ref, axis=-1) * 1e3
    return joint_err, tool_err


def acceleration_errors(name: str, c: Condition, *, reflected, damping):
    """Model ``name``'s instantaneous accelerations along c's logged closed loop against
    Drake's: ModelAccuracy's acceleration fields (relative RMS error, largest error in
    rad/s^2, overall and per phase) and the relative errors of the phases that hold a
    stretch of motion, in order (the bars of the acceleration figure)."""
    run = c.run
    q, v, tau = run.q_rad[:-1], run.v_rad_per_s[:-1], run.joint_torque_N_m[1:]
    acc = model_acceleration(name, c.p, q, v, tau, reflected=reflected, damping=damping)
    err = np.abs(acc - c.a_drake)
    scale = np.sqrt(np.mean(c.a_drake**2))
    out = {
        "acceleration_error_relative": float(np.sqrt(np.mean(err**2)) / scale),
        "acceleration_error_max_rad_per_s2": float(err.max()),
        "phase_acceleration_error_max_rad_per_s2": {},
        "phase_acceleration_error_relative": {},
    }
    bars = []
    for phase in (*PHASES, "dwell"):
        sel = c.phases == phase
        if sel.any():
            out["phase_acceleration_error_max_rad_per_s2"][phase] = float(err[sel].max())
            rel_phase = float(np.sqrt(np.mean(err[sel] ** 2)) / scale)
            out["phase_acceleration_error_relative"][phase] = rel_phase
            if phase in {s[2] for s in c.segments}:
                bars.append(rel_phase)
    if name in ASSUMING:
        ins = assumption_mask(name, c, c.inside)
        for where, sel in (("inside", ins), ("outside", ~ins & (c.phases != "dwell"))):
            if sel.any():
                out[f"{where}_assumption_acceleration_error_relative"] = float(
                    np.sqrt(np.mean(err[sel] ** 2)) / scale
                )
    return out, bars


def replay_errors_max(b: ReplayBatch, mine: list[int], joint_err, tool_err) -> dict:
    """The largest replay errors over the rows ``mine`` of one condition: joint (rad) and
    tool point (mm), and the tool point's per phase (ModelAccuracy's fields)."""

    def worst(arr, js):
        return float(max(arr[j, : b.lengths[j] + 1].max() for j in js))

    phases = {ph: [j for j in mine if b.rows[j][1][2] == ph] for ph in PHASES}
    return {
        "replay_joint_error_max_rad": worst(joint_err, mine),
        "replay_tool_error_max_mm": worst(tool_err, mine),
        "phase_replay_tool_error_max_mm": {
            ph: worst(tool_err, js) for ph, js in phases.items() if js
        },
    }


def replay_curve(name: str, c: Condition, b: ReplayBatch, mine: list[int], tool_err):
    """Model ``name``'s tool-point error over the rows ``mine`` of condition ``c``."""
    t_parts, e_parts = [], []
    for j in mine:
        k0 = b.rows[j][1][0]
        t_parts += [c.run.t_s[k0 : k0 + b.lengths[j] + 1], [np.nan]]
        e_parts += [np.maximum(tool_err[j, : b.lengths[j] + 1], 1e-12), [np.nan]]
    return ReplayCurve(name, np.concatenate(t_parts), np.concatenate(e_parts))


def replay_panel(c: Condition, b: ReplayBatch, curves: list[ReplayCurve]) -> ReplayPanel:
    """The replay figure's panel of condition ``c``."""
    spans = tuple(
        (float(c.run.t_s[k0]), float(c.run.t_s[k1]))
        for k0, k1, phase in (b.rows[j][1] for j in b.of(c))
        if phase == "waist_alone"
    )
    return ReplayPanel(c.variant, c.schedule, float(c.p.c3), spans, tuple(curves))


def bar_groups(conditions: list[Condition]) -> tuple[str, ...]:
    """Labels of the acceleration figure's bar groups: each condition's phases that hold a
    stretch of motion, in the order of ``acceleration_errors``'s bars."""
    return tuple(
        f"{c.variant}\n{c.schedule}\n{PHASE_TEXT[ph]}"
        for c in conditions
        for ph in (*PHASES, "dwell")
        if (c.phases == ph).any() and ph in {s[2] for s in c.segments}
    )


def model_accuracy(conditions, b: ReplayBatch, w: ReplayBatch, replays: dict, **drives):
    """Every model against Drake on every condition of one preset (``drives``: reflected,
    damping): per condition its models' ModelAccuracy (MODEL_NAMES order), and per model
    its bars and its whole-stretch replay curve per condition.  ``b`` holds the whole
    stretches, ``w`` the scored short windows, ``replays`` each model's replays of them
    (``model_replays``)."""
    bars: dict[str, tuple[float, ...]] = {}
    curves: dict[str, list[ReplayCurve]] = {}
    accuracy: dict[str, list[ModelAccuracy]] = {c.key: [] for c in conditions}
    inside = window_inside(w)
    reflected, damping = drives["reflected"], drives["damping"]
    for name in MODEL_NAMES:
        joint_err, tool_err = replay_errors(b, replays[name][0])
        w_tool_err = replay_errors(w, replays[name][1])[1]
        model_bars: list[float] = []
        for c in conditions:
            acc, c_bars = acceleration_errors(name, c, reflected=reflected, damping=damping)
            model_bars += c_bars
            mine = b.of(c)
            accuracy[c.key].append(
                ModelAccuracy(
                    model=name,
                    **acc,
                    **replay_errors_max(b, mine, joint_err, tool_err),
                    **window_errors(name, c, w, w_tool_err, inside),
                )
            )
            curves.setdefault(c.key, []).append(replay_curve(name, c, b, mine, tool_err))
        bars[name] = tuple(model_bars)
    return accuracy, bars, curves


@dataclass(eq=False)
class ArmSetup:
    """One preset's part (a) before its models are replayed: its conditions, each
    variant's c3 (m), its whole stretches ``b`` and scored windows ``w``, and the drives
    every model is completed with: the reflected inertia (3,), kg m^2, and the friction
    coefficients (models/drives.friction_coefficients) of the preset (the counterweight
    leaves the drives alone)."""

    conditions: list[Condition]
    c3_m: dict
    b: ReplayBatch
    w: ReplayBatch
    reflected: np.ndarray
    friction: tuple


def arm_setup(label, base, task, par: Parameters, h: float) -> ArmSetup:
    """One preset's closed-loop conditions and the Drake replays of their stretches and
    windows (step h, s)."""
    conditions, c3_m = arm_conditions(label, base, task, par, h)
    b = replay_batch([(c, s) for c in conditions for s in c.segments], h)
    w = replay_batch(window_rows(conditions, par.replay_horizon_steps, par.replay_stride_steps), h)
    # Viscous plus Coulomb friction (models/drives.py), as the closed loop's plant has it.
    return ArmSetup(
        conditions, c3_m, b, w, reflected_inertia_kg_m2(base), friction_coefficients(base)
    )


def arm_accuracy(setup: ArmSetup, replays: dict, par: Parameters):
    """Part (a) for one preset, its models' replays given (``model_replays``): the
    ArmAccuracy and the condition whose run part (b) times (unbalanced design, first
    schedule)."""
    conditions, c3_m, b, w = setup.conditions, setup.c3_m, setup.b, setup.w
    accuracy, bars, curves = model_accuracy(
        conditions,
        b,
        w,
        replays,
        reflected=setup.reflected,
        damping=friction_torque_of(*setup.friction),
    )
    results = tuple(
        ConditionResult(
            variant=c.variant,
            schedule=c.schedule,
            waist_rate_threshold_rad_per_s=waist_rate_threshold_rad_per_s(c.run, par),
            **servo_rates(c),
            drake_replay_vs_log_rad=drake_replay_vs_log_rad(b, c),
            models=tuple(accuracy[c.key]),
        )
        for c in conditions
    )
    panels = tuple(replay_panel(c, b, curves[c.key]) for c in conditions)
    arm = ArmAccuracy(
        panels,
        bar_groups(conditions),
        bars,
        c3_m=c3_m,
        conditions=results,
        window_replays=len(w.rows),
        inside_assumption_window_replays=int(window_inside(w).sum()),
    )
    return arm, conditions[0]


# --- The study -------------------------------------------------------------------------


def compute(a, p: Parameters) -> Result:
    """Parts (a) and (b) for every preset, and findings.json's numbers from them."""
    h = 1.0 / ControllerSettings().rate_Hz
    setups = [
        arm_setup(label, base, short_task(task, p.setpoints), p, h) for label, base, task in a.arms
    ]
    arms = []
    # Every preset's models replayed together: one time loop per model for all of them.
    for (label, _, _), setup, replays in zip(a.arms, setups, model_replays(setups, h)):
        accuracy, timed = arm_accuracy(setup, replays, p)
        costs = time_models(timed.run, timed.p, timed.drake, timed.segments, h, p)
        arms.append(ArmResult(label, accuracy, costs))
    _, base, _ = a.arms[0]
    result = Result(
        tuple(arms),
        tuple(p.schedules),
        p.batch_trajectories,
        waist_rate_threshold=p.waist_rate_threshold,
        replay_window_s=p.replay_horizon_steps * h,
        drake_forward_dynamics_python_us=forward_dynamics_python_us(
            base, p.payload_kg, p.timing_repeats
        ),
    )
    return replace(result, numbers=numbers(result))


# --- Verdict ---------------------------------------------------------------------------


def _worst(r: Result, metric: str, model: str, variants=VARIANTS, schedules=None) -> float:
    """The largest ModelAccuracy ``metric`` of ``model`` over the presets, the variants and
    the schedules (default: all run) that report it."""
    return r.worst(lambda m: getattr(m, metric), model, variants, schedules)


def _worst_phase(r: Result, phase: str, model: str, variants, schedules) -> float:
    """The largest relative acceleration error of ``model`` in ``phase``, as ``_worst``."""
    return r.worst(
        lambda m: m.phase_acceleration_error_relative.get(phase), model, variants, schedules
    )


def _fractions(r: Result) -> tuple[float, float]:
    """The smallest and largest share of the arm-alone samples inside the assumption."""
    vals = [
        a.accuracy.condition(v, "decoupled_waist").arm_alone_inside_assumption_fraction
        for a in r.arms
        for v in VARIANTS
    ]
    return min(vals), max(vals)


def _decoupled_parts(r: Result) -> list[str]:
    """(7)-(12) and (13)-(15) inside their assumption (the headline), then outside it."""
    dec = ("decoupled_waist",)
    acc_in = _worst(r, "inside_assumption_acceleration_error_relative", "decoupled_waist")
    win_in = _worst(r, "inside_assumption_window_replay_tool_error_max_mm", "decoupled_waist")
    bal_in = _worst(r, "inside_assumption_acceleration_error_relative", "balanced", ("balanced",))
    bal_win = _worst(
        r, "inside_assumption_window_replay_tool_error_max_mm", "balanced", ("balanced",)
    )
    unb = _worst_phase(r, "arm_alone", "balanced", ("unbalanced",), dec)
    acc_out = _worst(r, "outside_assumption_acceleration_error_relative", "decoupled_waist")
    win_out = _worst(r, "outside_assumption_window_replay_tool_error_max_mm", "decoupled_waist")
    lo, hi = _fractions(r)
    window = r.replay_window_s
    none_inside = [a.label for a in r.arms if not a.accuracy.inside_assumption_window_replays]
    no_window = (
        f" (on {' and '.join(none_inside)} no {window:g} s window of the arm's motion stays inside)"
        if none_inside
        else ""
    )
    thresholds = [
        a.accuracy.condition("unbalanced", "decoupled_waist").waist_rate_threshold_rad_per_s
        for a in r.arms
    ]
    thr = " / ".join(f"{x:.2g}" for x in thresholds)
    return [
        # No "|" in the verdict: it goes into a Markdown table (scripts/build_findings.py).
        f"inside their assumption (theta1' = 0, taken as a waist rate within "
        f"{100 * r.waist_rate_threshold:g}% of the peak planned waist "
        f"rate, {thr} rad/s ({' / '.join(a.label for a in r.arms)}), while the arm moves "
        f"alone: {100 * lo:.0f}-{100 * hi:.0f}% of the "
        f"arm-alone samples) the decoupled models "
        f"(7)-(12) err by at most {acc_in:.2g} of the RMS acceleration and {win_in:.2g} mm "
        f"over a {window:g} s open-loop replay{no_window}, and the balanced model (13)-(15) at "
        f"c3 = 0 by "
        f"{bal_in:.2g} and {bal_win:.2g} mm (without the counterweight, outside its assumption, "
        f"{unb:.2g} arm alone)",
        f"outside the assumption (waist turning, all joints together, or a waist rate above "
        f"the threshold; not the headline) (7)-(12) err by up to {acc_out:.2g} of the RMS "
        f"acceleration and {win_out:.3g} mm over {window:g} s",
    ]


def _accuracy_text(r: Result) -> str:
    """The accuracy half of the verdict, its parts joined by '; '."""
    parts = [
        "gravity compensation (4)-(6) is exact (acceleration error <= "
        f"{_worst(r, 'acceleration_error_relative', 'gravity_compensated'):.1g} relative, "
        f"short-replay error <= "
        f"{_worst(r, 'window_replay_tool_error_max_mm', 'gravity_compensated'):.1g} mm)"
    ]
    if "decoupled_waist" in r.schedules:
        parts += _decoupled_parts(r)
    fwd = _worst(r, "acceleration_error_relative", "full_without_drives")
    fwd_w = _worst(r, "window_replay_tool_error_max_mm", "full_without_drives")
    parts.append(
        f"leaving out the drives, as the paper does, costs up to {fwd:.2g} of the RMS "
        f"acceleration ({fwd_w:.3g} mm over {r.replay_window_s:g} s)"
    )
    return "; ".join(parts)


REDUCED = ("gravity_compensated", "decoupled_waist", "reduced", "balanced")


def _ratios(r: Result, what: str, models=REDUCED) -> list[float]:
    """full (1)-(3) cost / model cost in numpy, every preset and model."""
    return [a.cheaper_than_full(m, what) for a in r.arms for m in models]


def _span(values: list[float]) -> str:
    """'lo-hi' of the values, two significant digits."""
    return f"{min(values):.2g}-{max(values):.2g}"


def _cost_text(r: Result) -> str:
    """The cost half of the verdict: like for like against the full model in numpy (the
    finding), then the Drake plant as context."""
    labels = " / ".join(a.label for a in r.arms)
    single, vec = _ratios(r, "single"), _ratios(r, "vectorised")
    holds = min(single) > 1.0 and min(vec) > 1.0
    bal_s = " / ".join(f"{x:.2g}" for x in _ratios(r, "single", ("balanced",)))
    bal_v = " / ".join(f"{x:.2g}" for x in _ratios(r, "vectorised", ("balanced",)))
    ctx = [a.context_speedup_over_drake_single(m) for a in r.arms for m in REDUCED]
    ctx_v = [a.context_speedup_over_drake_vectorised(m) for a in r.arms for m in REDUCED]
    return (
        f"On cost, like for like (every model in numpy from models/paper.py), the claim "
        f"{'holds' if holds else 'holds only in part'}: the full model (1)-(3) costs "
        f"{min(single):.2g}-{max(single):.2g} times as much as a reduced one per state and "
        f"{min(vec):.2g}-{max(vec):.2g} times vectorised (balanced (13)-(15): {bal_s} per "
        f"state, {bal_v} vectorised, {labels}); an RK4 replay driven by the total torque, "
        f"which has to form Td = T - Ts at every step, gains "
        f"{_span(_ratios(r, 'replay', ('reduced', 'balanced')))} times with (10)-(15) but "
        f"{_span(_ratios(r, 'replay', ('gravity_compensated', 'decoupled_waist')))} with "
        f"(4)-(9); context only "
        f"(numpy against Drake's C++, which measures the implementation, not the model): one "
        f"state per call they take {1 / max(ctx):.2g}-{1 / min(ctx):.2g} times the Drake "
        f"plant's time, vectorised {min(ctx_v):.0f}-{max(ctx_v):.0f} times less"
    )


def verdict(r: Result) -> str:
    """The rules the verdict holds under, accuracy (inside the assumptions first), cost
    like for like, and what changed from the previous verdict."""
    holds = min(_ratios(r, "single")) > 1.0 and min(_ratios(r, "vectorised")) > 1.0
    changed = (
        "What changed it: the cost is now compared like for like (numpy full model against "
        "numpy reduced models, not numpy against Drake's C++), so the claim holds per state "
        "as well as vectorised, and the decoupled models are scored inside their assumption "
        "over a bounded replay, not by metres of open-loop drift."
        if holds
        else "What changed it: the decoupled models are scored inside their assumption over a "
        "bounded replay, not by metres of open-loop drift; cost is compared like for like."
    )
    return (
        "Under these rules (each model scored where its assumption holds, open-loop replay "
        f"over {r.replay_window_s:g} s windows, cost like for like in numpy): "
        "Accuracy: " + _accuracy_text(r) + ". " + _cost_text(r) + ". " + changed
    )


register(
    AnalysisDef(
        name="model_reduction",
        parameters=Parameters,
        compute=compute,
        figures=figures,
        verdict=verdict,
    )
)
