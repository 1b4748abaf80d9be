"""Claim 5 (paper, section 4): the reduced models "cut down the cost of computer simulation".

The paper reduces eqs. (1)-(3) in steps: gravity compensated (4)-(6), Td = T - Ts;
waist decoupled from the arm (7)-(9), exact only when the waist and the arm do not move
at once; the same in the variables X1 = theta1', X2 = theta2', X3 = phi' (10)-(12); and,
with c3 = 0, the balanced model (13)-(15).  Two questions: how wrong is each model, and
how much cheaper is it to evaluate than the Drake plant?

Method.  For each preset, for the design as given ("unbalanced") and with the
counterweight that makes c3 = 0 ("balanced", design.balanced), and for the
decoupled_waist and the simultaneous schedule, a closed-loop Drake run of the task
(pd_gravity_table, logged at the controller's own rate, so the log holds every
zero-order-hold torque) supplies the states and the joint torques (``arm_conditions``).
Each model of models/paper.MODELS is then driven by those same torques:

* instantaneous accelerations at every logged state, against the Drake plant's time
  derivatives at that state and torque (``acceleration_numbers``);
* a short-horizon open-loop replay: each stretch of motion (the decoupled schedule's waist
  move and its arm move, or a simultaneous move) is integrated from the Drake state logged
  at its start, with the logged torques held as the controller held them (fixed-step RK4,
  one step per controller period), and compared with the Drake plant replayed by the same
  integrator (``replay_batch``, ``replay_errors``).  Joint error (rad) and tool-point error
  (mm) are their largest differences over the stretch, reported per phase (waist alone,
  arm alone, all joints together).

The paper's models are the links only; the drives' reflected rotor inertia R and
viscous friction D are not in them.  So that the study measures the reductions and not
that omission, every model is completed as models/closed_form.py completes eqs. (1)-(3):
(A + R) vdot = u - h - D v, with A and h the model's own inertia and bias (A^-1 read from
the model's response to unit torques, exact since every model is affine in the torque).
The model of eqs. (1)-(3) as printed, without the drives, is reported alongside as
``full_without_drives``.  Torques in: T for (1)-(3), Td = T - Ts(q) for the others (Ts of
the true design), per each model's definition; ``reduced`` takes and returns the
X variables, converted from and back to theta rates here.

Cost, measured in the same run (``time_model``): time per derivative evaluation of each
model (one state per numpy call, and vectorised over a batch of states), of the Drake plant
(its EvalTimeDerivatives, and models.dynamics.forward_dynamics), and wall time per simulated
second of the RK4 replay: one trajectory, and a batch of trajectories integrated together
(closed forms only; the Drake plant evaluates one state at a time).  The cost is that of
each model as models/paper.py defines it.

Structure: ``compute`` returns a ``Result`` holding the numbers and, per arm, the replay
error curves, the acceleration errors by phase and the costs; ``figures`` draws the replay
errors (one figure per arm), the acceleration errors and the costs from it, and ``verdict``
judges it.  The settings are the fields of ``Parameters``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from design import PaperParameters, balanced, paper_parameters
from design.settings import ControllerSettings, SimulationSettings
from models import dynamics as dy
from models import kinematics, paper
from models.closed_form import damping_N_m_s_per_rad, reflected_inertia_kg_m2
from models.plant import build_arm_plant
from models.simulation import simulate
from models.trajectory import plan
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.common import short_task
from optimisation.reporting.figures import footnote, save_figure

#: The models compared, in order.  All but the first carry the drives' R and D.
MODEL_NAMES = (
    "full_without_drives",
    "full",
    "gravity_compensated",
    "decoupled_waist",
    "reduced",
    "balanced",
)
PAPER_MODELS = ("full", "gravity_compensated", "decoupled_waist", "reduced", "balanced")
EQUATIONS = {
    "full_without_drives": "(1)-(3), no drives",
    "full": "(1)-(3)",
    "gravity_compensated": "(4)-(6)",
    "decoupled_waist": "(7)-(9)",
    "reduced": "(10)-(12)",
    "balanced": "(13)-(15)",
}
#: The designs compared: as given, and with the counterweight that makes c3 = 0.
VARIANTS = ("unbalanced", "balanced")
#: Line styles: the models that coincide are drawn so that both stay visible.
STYLES = {
    "full_without_drives": "C0-",
    "full": "C1-",
    "gravity_compensated": "C2--",
    "decoupled_waist": "C3-",
    "reduced": "C4--",
    "balanced": "C5:",
}
SHORT = {
    "full": "full\n(1)-(3)",
    "gravity_compensated": "gravity comp.\n(4)-(6)",
    "decoupled_waist": "decoupled\n(7)-(9)",
    "reduced": "reduced X\n(10)-(12)",
    "balanced": "balanced\n(13)-(15)",
    "drake": "Drake plant\n(C++)",
}
PHASES = ("waist_alone", "arm_alone", "together")
PHASE_TEXT = {
    "waist_alone": "waist alone",
    "arm_alone": "arm alone",
    "together": "all joints together",
    "dwell": "dwell",
}


@dataclass(frozen=True, kw_only=True)
class Parameters:
    """``payload_kg``: payload carried, and balanced by the counterweight of the balanced
    variant (kg); ``schedules``: the schedules run; ``controller``: the closed loop that
    supplies states and torques; ``setpoints``: use only the first n set-points of the
    task, non-cyclic (0: the whole cycle); ``timing_repeats``: single-state derivative
    evaluations timed per model; ``batch_states``: states per vectorised call;
    ``batch_trajectories``: trajectories in the batched replay; ``timing_span_s``:
    simulated seconds of the timed replays, from the longest move (s)."""

    payload_kg: float = 0.0
    schedules: tuple[str, ...] = ("decoupled_waist", "simultaneous")
    controller: str = "pd_gravity_table"
    setpoints: int = 0
    timing_repeats: int = 4000
    batch_states: int = 4096
    batch_trajectories: int = 256
    timing_span_s: float = 1.0


# --- The models ------------------------------------------------------------------------


def _raw_acceleration(name: str, p, q, v, torque) -> np.ndarray:
    """The paper model's joint accelerations (theta1'', theta2'', theta3'', rad/s^2) for
    its own torque input (N m); ``reduced`` is fed X = (theta1', theta2', phi') and its X'
    converted."""
    if name != "reduced":
        return paper.MODELS[name](p, q, v, torque)
    x = np.array(v, dtype=float, copy=True)
    x[..., 2] = x[..., 1] + x[..., 2]
    xd = paper.reduced_dynamics(p, q, x, torque)
    return np.stack([xd[..., 0], xd[..., 1], xd[..., 2] - xd[..., 1]], -1)


def model_torque(name: str, p, q, joint_torque) -> np.ndarray:
    """The torque a model takes (N m): T for eqs. (1)-(3), Td = T - Ts(q) for the others."""
    tau = np.asarray(joint_torque, dtype=float)
    if name in ("full", "full_without_drives"):
        return tau
    return tau - paper.static_torque(p, q)


def model_acceleration(name: str, p, q, v, joint_torque, *, reflected, damping) -> np.ndarray:
    """Joint accelerations (rad/s^2) of model ``name`` under the joint torques (N m), states
    (..., 3).  Every model but ``full_without_drives`` is completed with the drives:
    (A + R) vdot = u - h - D v, i.e. vdot = (I + A^-1 R)^-1 f(u - D v), where f is the
    model and A^-1 its response to unit torques."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    base = "full" if name == "full_without_drives" else name
    u = model_torque(base, p, q, joint_torque)
    if name == "full_without_drives":
        return _raw_acceleration(base, p, q, v, u)
    u = u - damping * v
    if not np.any(reflected):
        return _raw_acceleration(base, p, q, v, u)
    # One call for u and the three unit torques on top of it (the model is affine in u).
    units = np.eye(3).reshape(3, *([1] * (u.ndim - 1)), 3)
    out = _raw_acceleration(base, p, q[None], v[None], np.concatenate([u[None], u + units]))
    a = out[0]
    a_inv = np.stack([out[i + 1] - a for i in range(3)], -1)
    return np.linalg.solve(np.eye(3) + a_inv * reflected, a[..., None])[..., 0]


class DrakeDerivatives:
    """The Drake plant's joint accelerations (rad/s^2) at (q, v) under joint torques (N m),
    one state per call (its continuous time derivatives, with the actuation input fixed)."""

    def __init__(self, design, payload_kg: float):
        self.arm = build_arm_plant(design=design, payload_kg=payload_kg)
        self.context = self.arm.plant.CreateDefaultContext()
        self._fixed = self.arm.plant.get_actuation_input_port().FixValue(self.context, np.zeros(3))

    def one(self, x: np.ndarray, joint_torque: np.ndarray) -> np.ndarray:
        """Accelerations at one state x = (q, v) (6,)."""
        plant = self.arm.plant
        plant.SetPositionsAndVelocities(self.context, x)
        self._fixed.GetMutableData().get_mutable_value().SetFromVector(joint_torque)
        return plant.EvalTimeDerivatives(self.context).CopyToVector()[3:]

    def __call__(self, q, v, joint_torque) -> np.ndarray:
        """Accelerations at a batch of states (n, 3), one at a time."""
        x = np.hstack([np.atleast_2d(q), np.atleast_2d(v)])
        tau = np.atleast_2d(joint_torque)
        return np.array([self.one(x[i], tau[i]) for i in range(len(x))])


def rk4_replay(accel, x0: np.ndarray, torques: np.ndarray, h: float) -> np.ndarray:
    """Integrate a batch (B, 6) of states with fixed-step RK4, torques (B, n, 3) held
    constant over each step of h seconds; returns the positions (B, n + 1, 3), rad."""
    x = np.array(x0, dtype=float)
    out = np.empty((x.shape[0], torques.shape[1] + 1, 3))
    out[:, 0] = x[:, :3]

    def f(state, u):
        return np.hstack([state[:, 3:], accel(state[:, :3], state[:, 3:], u)])

    for k in range(torques.shape[1]):
        u = torques[:, k]
        k1 = f(x, u)
        k2 = f(x + 0.5 * h * k1, u)
        k3 = f(x + 0.5 * h * k2, u)
        k4 = f(x + h * k3, u)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[:, k + 1] = x[:, :3]
    return out


def stack_parameters(params: list) -> PaperParameters:
    """One PaperParameters whose fields are arrays (one entry per batch row): the closed
    forms are elementwise, so they evaluate rows of different designs in one call."""
    return PaperParameters(
        **{k: np.array([getattr(p, k) for p in params]) for k in params[0].__dict__}
    )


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


def run_condition(label, variant, schedule, design, p, drake, task, par: Parameters, h):
    """The closed-loop run of one design and schedule, logged every ``h`` seconds, with
    the Drake plant's accelerations along it."""
    trajectory, run = closed_loop_run(design, task, schedule, par.controller, par.payload_kg, 1 / h)
    a_drake = drake(run.q_rad[:-1], run.v_rad_per_s[:-1], run.joint_torque_N_m[1:])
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
        sample_phases(run),
    )


def arm_conditions(label, base, task, par: Parameters, h, numbers: dict) -> list[Condition]:
    """Every variant and schedule of one preset, unbalanced first; adds each variant's c3
    (m) to ``numbers``."""
    conditions: list[Condition] = []
    for variant in VARIANTS:
        design = base if variant == "unbalanced" else balanced(base, payload_kg=par.payload_kg)
        p = paper_parameters(design, payload_kg=par.payload_kg)
        drake = DrakeDerivatives(design, par.payload_kg)
        numbers[f"{label}_{variant}_c3_m"] = p.c3
        for schedule in par.schedules:
            conditions.append(
                run_condition(label, variant, schedule, design, p, drake, task, par, h)
            )
    return conditions


def servo_rate_numbers(c: Condition) -> dict[str, float]:
    """How far the closed loop departs from the paper's premise of section 4(b): the
    largest waist rate while the arm moves alone, and the arm's and the waist's while the
    waist moves alone (rad/s)."""
    out: dict[str, float] = {}
    v = c.run.v_rad_per_s[:-1]
    if (c.phases == "arm_alone").any():
        out[f"{c.key}_arm_alone_waist_rate_max_rad_per_s"] = float(
            np.abs(v[c.phases == "arm_alone", 0]).max()
        )
    if (c.phases == "waist_alone").any():
        out[f"{c.key}_waist_alone_arm_rate_max_rad_per_s"] = float(
            np.abs(v[c.phases == "waist_alone", 1:]).max()
        )
        out[f"{c.key}_waist_alone_waist_rate_max_rad_per_s"] = float(
            np.abs(v[c.phases == "waist_alone", 0]).max()
        )
    return out


# --- Part (a): accuracy ----------------------------------------------------------------


def segment_batch(runs_segments) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Initial states (S, 6), held torques (S, n, 3) padded with their last value (N m), and
    the lengths (steps) of the segments [(run, (k0, k1, phase)), ...].  The log at t_k holds
    the torque applied over [t_(k-1), t_k), so the step from t_k uses the torque logged at
    t_(k+1)."""
    lengths = [k1 - k0 for _, (k0, k1, _) in runs_segments]
    n = max(lengths)
    x0 = np.array([np.hstack([r.q_rad[k0], r.v_rad_per_s[k0]]) for r, (k0, _, _) in runs_segments])
    u = np.empty((len(runs_segments), n, 3))
    for i, (r, (k0, k1, _)) in enumerate(runs_segments):
        seg = r.joint_torque_N_m[k0 + 1 : k1 + 1]
        u[i, : len(seg)] = seg
        u[i, len(seg) :] = seg[-1]
    return x0, u, lengths


@dataclass(eq=False)
class ReplayBatch:
    """Every stretch of motion of one preset's conditions, replayed together: ``rows``
    [(condition, (k0, k1, phase))], their initial states ``x0`` (S, 6), held torques ``u``
    (S, n, 3, N m), ``lengths`` (steps), the rows' paper parameters ``p_rows``, and the
    Drake plant's replay: positions ``ref`` (S, n + 1, 3), rad, and tool points
    ``tool_ref`` (S, n + 1, 3), m."""

    rows: list
    x0: np.ndarray
    u: np.ndarray
    lengths: list[int]
    p_rows: PaperParameters
    ref: np.ndarray
    tool_ref: np.ndarray

    def of(self, c: Condition) -> list[int]:
        """The rows of condition ``c``."""
        return [j for j, (cj, _) in enumerate(self.rows) if cj is c]


def replay_batch(conditions: list[Condition], h: float) -> ReplayBatch:
    """The stretches of motion of ``conditions`` and the Drake plant replayed over them by
    the same integrator (step h, s): the reference."""
    rows = [(c, s) for c in conditions for s in c.segments]
    x0, u, lengths = segment_batch([(c.run, s) for c, s in rows])
    p_rows = stack_parameters([c.p for c, _ in rows])
    ref = np.stack(
        [rk4_replay(c.drake, x0[j : j + 1], u[j : j + 1], h)[0] for j, (c, _) in enumerate(rows)]
    )
    tool_ref = np.stack(
        [kinematics.tool_position(c.design, ref[j]) for j, (c, _) in enumerate(rows)]
    )
    return ReplayBatch(rows, x0, u, lengths, p_rows, ref, tool_ref)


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


def replay_errors(name: str, b: ReplayBatch, h: float, *, reflected, damping):
    """Model ``name`` replayed open loop over every row of ``b`` (step h, s): its largest
    joint error per sample (S, n + 1), rad, and its tool-point error (S, n + 1), mm,
    against the Drake plant's replay."""

    def accel(qq, vv, uu):
        return model_acceleration(name, b.p_rows, qq, vv, uu, reflected=reflected, damping=damping)

    traj = rk4_replay(accel, b.x0, b.u, h)
    tool = np.stack(
        [kinematics.tool_position(c.design, traj[j]) for j, (c, _) in enumerate(b.rows)]
    )
    joint_err = np.abs(traj - b.ref).max(-1)
    # Replayed trajectories, not a SimulationResult: the norm is taken here.
    tool_err = np.linalg.norm(tool - b.tool_ref, axis=-1) * 1e3
    return joint_err, tool_err


def acceleration_numbers(name: str, c: Condition, *, reflected, damping):
    """Model ``name``'s instantaneous accelerations along c's logged closed loop against
    Drake's: the numbers (relative RMS error, largest error in rad/s^2, overall and per
    phase) and the relative errors of the phases that hold a stretch of motion, in order
    (the bars of the acceleration figure)."""
    key = f"{c.key}_{name}"
    run = c.run
    q, v, tau = run.q_rad[:-1], run.v_rad_per_s[:-1], run.joint_torque_N_m[1:]
    acc = model_acceleration(name, c.p, q, v, tau, reflected=reflected, damping=damping)
    err = np.abs(acc - c.a_drake)
    rel = float(np.sqrt(np.mean(err**2)) / np.sqrt(np.mean(c.a_drake**2)))
    out = {
        f"{key}_acceleration_error_relative": rel,
        f"{key}_acceleration_error_max_rad_per_s2": float(err.max()),
    }
    scale = np.sqrt(np.mean(c.a_drake**2))
    bars = []
    for phase in (*PHASES, "dwell"):
        sel = c.phases == phase
        if sel.any():
            out[f"{key}_{phase}_acceleration_error_max_rad_per_s2"] = float(err[sel].max())
            rel_phase = float(np.sqrt(np.mean(err[sel] ** 2)) / scale)
            out[f"{key}_{phase}_acceleration_error_relative"] = rel_phase
            if phase in {s[2] for s in c.segments}:
                bars.append(rel_phase)
    return out, bars


def replay_numbers(key: str, b: ReplayBatch, mine: list[int], joint_err, tool_err) -> dict:
    """The largest replay errors over the rows ``mine`` of one condition: joint (rad) and
    tool point (mm), and the tool point's per phase."""

    def worst(arr, js):
        return float(max(arr[j, : b.lengths[j] + 1].max() for j in js))

    out = {
        f"{key}_replay_joint_error_max_rad": worst(joint_err, mine),
        f"{key}_replay_tool_error_max_mm": worst(tool_err, mine),
    }
    for phase in PHASES:
        js = [j for j in mine if b.rows[j][1][2] == phase]
        if js:
            out[f"{key}_{phase}_replay_tool_error_max_mm"] = worst(tool_err, js)
    return out


@dataclass(frozen=True)
class ReplayCurve:
    """One model's tool-point error along one condition's replayed stretches: times (s) and
    errors (mm, floored at 1e-12 for the log axis), NaN between the stretches."""

    model: str
    t_s: np.ndarray
    error_mm: np.ndarray


@dataclass(frozen=True)
class ReplayPanel:
    """One condition of the replay figure: its variant, schedule and c3 (m), the spans
    (s) in which the waist moves alone, and each model's curve."""

    variant: str
    schedule: str
    c3_m: float
    waist_spans_s: tuple[tuple[float, float], ...]
    curves: tuple[ReplayCurve, ...]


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
    stretch of motion, in the order of ``acceleration_numbers``'s bars."""
    return tuple(
        f"{c.variant}\n{c.schedule}\n{PHASE_TEXT[ph]}"
        for c in conditions
        for ph in (*PHASES, "dwell")
        if (c.phases == ph).any() and ph in {s[2] for s in c.segments}
    )


@dataclass(frozen=True)
class ArmAccuracy:
    """Part (a) for one preset: the replay panels (conditions in order), the bar groups and
    each model's relative acceleration errors per group."""

    panels: tuple[ReplayPanel, ...]
    groups: tuple[str, ...]
    acceleration_error: dict[str, tuple[float, ...]]


def model_accuracy(conditions, b: ReplayBatch, h: float, numbers: dict, *, reflected, damping):
    """Every model against Drake on every condition of one preset: the numbers added to
    ``numbers`` (model by model, condition by condition), and per model its bars and its
    replay curve per condition."""
    bars: dict[str, tuple[float, ...]] = {}
    curves: dict[str, list[ReplayCurve]] = {}
    for name in MODEL_NAMES:
        joint_err, tool_err = replay_errors(name, b, h, reflected=reflected, damping=damping)
        model_bars: list[float] = []
        for c in conditions:
            acc, c_bars = acceleration_numbers(name, c, reflected=reflected, damping=damping)
            numbers.update(acc)
            model_bars += c_bars
            mine = b.of(c)
            numbers.update(replay_numbers(f"{c.key}_{name}", b, mine, joint_err, tool_err))
            curves.setdefault(c.key, []).append(replay_curve(name, c, b, mine, tool_err))
        bars[name] = tuple(model_bars)
    return bars, curves


def arm_accuracy(label, base, task, par: Parameters, h: float, numbers: dict):
    """Part (a) for one preset: its numbers added to ``numbers``; returns the ArmAccuracy
    and the condition whose run part (b) times (unbalanced design, first schedule)."""
    conditions = arm_conditions(label, base, task, par, h, numbers)
    for c in conditions:
        numbers.update(servo_rate_numbers(c))
    reflected = reflected_inertia_kg_m2(base)  # the counterweight leaves the drives alone
    damping = damping_N_m_s_per_rad(base)
    b = replay_batch(conditions, h)
    for c in conditions:
        numbers[f"{c.key}_drake_replay_vs_log_rad"] = drake_replay_vs_log_rad(b, c)
    bars, curves = model_accuracy(conditions, b, h, numbers, reflected=reflected, damping=damping)
    panels = tuple(replay_panel(c, b, curves[c.key]) for c in conditions)
    return ArmAccuracy(panels, bar_groups(conditions), bars), conditions[0]


# --- Part (b): cost --------------------------------------------------------------------


def _best_of(fn, blocks: int = 5) -> float:
    """The shortest wall time (s) of ``blocks`` calls of fn(): the least disturbed by other
    load on the machine."""
    best = np.inf
    for _ in range(blocks):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _drake_call_costs(drake: DrakeDerivatives, q, v, tau, repeats: int):
    """The Drake plant: (s per single-state call, the same again for 'vectorised', since
    it evaluates one state at a time, and its acceleration function)."""
    m = min(repeats, len(q))
    x = np.hstack([q, v])

    def singles():
        for i in range(repeats):
            drake.one(x[i % m], tau[i % m])

    single = _best_of(singles) / repeats
    return single, single, drake


def _model_call_costs(name: str, p, q, v, tau, repeats: int):
    """A closed form of models/paper.py in its own variables and torque: (s per
    single-state call, s per state vectorised over all of q, and its acceleration
    function in theta rates and joint torques)."""
    model = paper.MODELS[name]
    m = min(repeats, len(q))
    vv = v if name != "reduced" else np.stack([v[:, 0], v[:, 1], v[:, 1] + v[:, 2]], -1)
    td = model_torque(name, p, q, tau)

    def singles():
        for i in range(repeats):
            model(p, q[i % m], vv[i % m], td[i % m])

    single = _best_of(singles) / repeats
    batched = _best_of(lambda: model(p, q, vv, td)) / len(q)

    def accel(qq, vv_, uu):
        return _raw_acceleration(name, p, qq, vv_, model_torque(name, p, qq, uu))

    return single, batched, accel


def _replay_costs(accel, run, segments, h: float, *, span_s: float, batch_traj: int | None):
    """Wall time (s) per simulated second of an RK4 replay (step h, s) of at most span_s
    seconds of the run's longest stretch: one trajectory, and per trajectory for batch_traj
    slightly perturbed copies together (None: the one-trajectory cost again)."""
    k0, k1, phase = max(segments, key=lambda s: s[1] - s[0])
    k1 = min(k1, k0 + max(1, round(span_s / h)))
    x0, u, _ = segment_batch([(run, (k0, k1, phase))])
    span = (k1 - k0) * h
    per_second = _best_of(lambda: rk4_replay(accel, x0, u, h), 3) / span
    if batch_traj is None:
        return per_second, per_second
    rng = np.random.default_rng(0)
    xb = x0 + rng.normal(0.0, 1e-3, (batch_traj, 6))
    ub = np.repeat(u, batch_traj, axis=0)
    per_traj = _best_of(lambda: rk4_replay(accel, xb, ub, h), 3) / span / batch_traj
    return per_second, per_traj


def time_model(name, c: Condition, h: float, par: Parameters) -> tuple[float, ...]:
    """Cost of one model as models/paper.py defines it (or of the Drake plant, "drake") on
    the run of ``c``: (s per single-state call, s per state vectorised, s of wall time per
    simulated second of an RK4 replay of one trajectory, the same per trajectory for
    batch_trajectories together).  Each is the best of several timed blocks."""
    run = c.run
    n = len(run.t_s) - 1
    pick = np.linspace(0, n - 1, min(par.batch_states, n)).astype(int)
    q, v, tau = run.q_rad[pick], run.v_rad_per_s[pick], run.joint_torque_N_m[pick + 1]
    if name == "drake":
        single, batched, accel = _drake_call_costs(c.drake, q, v, tau, par.timing_repeats)
    else:
        single, batched, accel = _model_call_costs(name, c.p, q, v, tau, par.timing_repeats)
    batch_traj = None if name == "drake" else par.batch_trajectories
    per_second, per_traj = _replay_costs(
        accel, run, c.segments, h, span_s=par.timing_span_s, batch_traj=batch_traj
    )
    return single, batched, per_second, per_traj


def cost_numbers(label: str, costs: dict[str, tuple[float, ...]]) -> dict[str, float]:
    """The cost numbers of one preset (us per derivative, s per simulated second) and the
    speedups over the Drake plant they give."""
    drake_single, _, drake_second, _ = costs["drake"]
    out = {
        f"{label}_drake_derivative_us": drake_single * 1e6,
        f"{label}_drake_replay_s_per_simulated_s": drake_second,
    }
    for name in PAPER_MODELS:
        single, batched, second, per_traj = costs[name]
        out[f"{label}_{name}_derivative_single_us"] = single * 1e6
        out[f"{label}_{name}_derivative_vectorised_us_per_state"] = batched * 1e6
        out[f"{label}_{name}_speedup_single"] = drake_single / single
        out[f"{label}_{name}_speedup_vectorised"] = drake_single / batched
        out[f"{label}_{name}_replay_s_per_simulated_s"] = second
        out[f"{label}_{name}_replay_batched_s_per_simulated_s_per_trajectory"] = per_traj
        out[f"{label}_{name}_replay_speedup_single"] = drake_second / second
        out[f"{label}_{name}_replay_speedup_batched"] = drake_second / per_traj
    return out


def forward_dynamics_python_us(base, payload_kg: float, repeats: int) -> float:
    """Drake forward dynamics through models.dynamics (Python-side solve), for reference:
    us per call, mean of ``repeats``."""
    drake = DrakeDerivatives(base, payload_kg)
    t0 = time.perf_counter()
    for _ in range(repeats):
        dy.set_state(drake.arm, drake.context, np.array([0.3, 0.4, 1.2]), np.full(3, 0.1))
        dy.forward_dynamics(drake.arm, drake.context, np.zeros(3))
    return (time.perf_counter() - t0) / repeats * 1e6


# --- The study -------------------------------------------------------------------------


@dataclass(frozen=True)
class ArmResult:
    """One preset: its label, part (a) and the costs per model and for "drake" (s per
    single call, s per state vectorised, s per simulated second for one trajectory and per
    trajectory batched)."""

    label: str
    accuracy: ArmAccuracy
    costs: dict[str, tuple[float, ...]]


@dataclass(frozen=True)
class Result:
    """Every preset's result, the schedules run, the batch size of the batched replay, and
    the headline numbers."""

    arms: tuple[ArmResult, ...]
    schedules: tuple[str, ...]
    batch_trajectories: int
    numbers: dict = field(default_factory=dict)


def compute(a, p: Parameters) -> Result:
    """Parts (a) and (b) for every preset; the numbers in findings.json's order (every
    preset's accuracy, then every preset's cost, then the Python-side forward dynamics)."""
    h = 1.0 / ControllerSettings().rate_Hz
    numbers: dict = {}
    arms = []
    for label, base, task in a.arms:
        accuracy, timed = arm_accuracy(label, base, short_task(task, p.setpoints), p, h, numbers)
        costs = {name: time_model(name, timed, h, p) for name in (*PAPER_MODELS, "drake")}
        arms.append(ArmResult(label, accuracy, costs))
    for arm in arms:
        numbers.update(cost_numbers(arm.label, arm.costs))
    label, base, _ = a.arms[0]
    numbers[f"{label}_drake_forward_dynamics_python_us"] = forward_dynamics_python_us(
        base, p.payload_kg, p.timing_repeats
    )
    return Result(tuple(arms), tuple(p.schedules), p.batch_trajectories, numbers)


# --- Figures ---------------------------------------------------------------------------


def _draw_replay_panel(ax, label: str, panel: ReplayPanel) -> None:
    """One condition's replay errors, the waist-alone spans shaded grey."""
    for curve in panel.curves:
        ax.semilogy(
            curve.t_s,
            curve.error_mm,
            STYLES[curve.model],
            lw=1.1,
            label=f"{curve.model} {EQUATIONS[curve.model]}",
        )
    for t0, t1 in panel.waist_spans_s:
        ax.axvspan(t0, t1, color="0.9", zorder=0)
    ax.set(
        title=f"{label}, {panel.variant} (c3 = {panel.c3_m:.3f} m), {panel.schedule}",
        ylabel="tool-point error [mm]",
        ylim=(1e-12, 1e4),
    )
    ax.grid(True, which="major", alpha=0.3)


def replay_figure(arm: ArmResult, schedules: tuple[str, ...]):
    """Tool-point error of the open-loop replays against time: variants by row, schedules
    by column."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 8.5))
    axes = fig.subplots(2, len(schedules), squeeze=False)
    for panel in arm.accuracy.panels:
        ax = axes[0 if panel.variant == "unbalanced" else 1, schedules.index(panel.schedule)]
        _draw_replay_panel(ax, arm.label, panel)
    for ax in axes[-1]:
        ax.set_xlabel(
            "time in the cycle [s]; each stretch of motion replayed from its logged start"
        )
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(MODEL_NAMES), fontsize=8)
    fig.suptitle(
        f"{arm.label}: open-loop replay under the logged torques, error against the Drake plant "
        "(grey: waist moving alone; 1e-12 mm = exact to rounding)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def _draw_acceleration_bars(ax, label: str, accuracy: ArmAccuracy) -> None:
    """One preset's relative acceleration errors, a bar per model in each group."""
    width = 0.8 / len(MODEL_NAMES)
    xs = np.arange(len(accuracy.groups))
    for i, name in enumerate(MODEL_NAMES):
        ax.bar(
            xs + (i - len(MODEL_NAMES) / 2 + 0.5) * width,
            np.maximum(accuracy.acceleration_error[name], 1e-16),
            width,
            label=f"{name} {EQUATIONS[name]}",
        )
    ax.set_yscale("log")
    ax.set_xticks(xs, accuracy.groups, fontsize=8)
    ax.set(
        title=f"{label}: acceleration error at the logged closed-loop states, by phase",
        ylabel="RMS error / RMS |vdot_Drake| [-]",
        ylim=(1e-16, 10),
    )
    ax.grid(True, axis="y", alpha=0.3)


def acceleration_figure(r: Result):
    """Relative acceleration error by condition and phase, one row per preset."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 4.2 * len(r.arms) + 0.8))
    axes = fig.subplots(len(r.arms), 1, squeeze=False)[:, 0]
    for ax, arm in zip(axes, r.arms, strict=True):
        _draw_acceleration_bars(ax, arm.label, arm.accuracy)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(MODEL_NAMES), fontsize=8)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def _draw_cost_bars(axes, r: Result, names: tuple[str, ...]) -> None:
    """Per preset, two bars per model on each axis: per call (us) and per simulated
    second (s)."""
    xs = np.arange(len(names))
    width = 0.8 / (2 * len(r.arms))
    for j, arm in enumerate(r.arms):
        label = arm.label
        vals = np.array([arm.costs[n] for n in names])
        off = (2 * j - len(r.arms)) * width
        axes[0].bar(
            xs + off + 0.5 * width, vals[:, 0] * 1e6, width, label=f"{label}: one state per call"
        )
        axes[0].bar(
            xs + off + 1.5 * width, vals[:, 1] * 1e6, width, label=f"{label}: vectorised, per state"
        )
        axes[1].bar(xs + off + 0.5 * width, vals[:, 2], width, label=f"{label}: one trajectory")
        axes[1].bar(
            xs + off + 1.5 * width,
            vals[:, 3],
            width,
            label=f"{label}: {r.batch_trajectories} together, per trajectory",
        )


def speed_figure(r: Result):
    """Cost per derivative evaluation and per simulated second, every model and Drake."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 5))
    axes = fig.subplots(1, 2)
    names = (*PAPER_MODELS, "drake")
    _draw_cost_bars(axes, r, names)
    for ax, ylabel, title in (
        (axes[0], "time per derivative evaluation [us]", "Cost of one model evaluation"),
        (axes[1], "wall time per simulated second [s]", "Open-loop RK4 replay at 500 Hz"),
    ):
        ax.set_yscale("log")
        ax.set_xticks(np.arange(len(names)), [SHORT[n] for n in names], fontsize=8)
        ax.set(ylabel=ylabel, title=title)
        ax.grid(True, axis="y", alpha=0.3)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi * 30.0)  # room for the legend above the bars
        ax.legend(fontsize=7, loc="upper center", ncol=2)
    footnote(
        fig,
        "drake: MultibodyPlant time derivatives, one state per call (its 'vectorised' and "
        "'together' bars repeat the one-state cost).  Closed forms: models/paper.py in numpy.",
        bottom=0.04,
    )
    return fig


def figures(r: Result, out_dir: Path) -> list[Path]:
    """replay_error_{arm}.png per preset, acceleration_error.png, speedup.png."""
    paths = [
        save_figure(replay_figure(arm, r.schedules), out_dir / f"replay_error_{arm.label}.png")
        for arm in r.arms
    ]
    paths.append(save_figure(acceleration_figure(r), out_dir / "acceleration_error.png"))
    paths.append(save_figure(speed_figure(r), out_dir / "speedup.png"))
    return paths


# --- Verdict ---------------------------------------------------------------------------


def _worst(r: Result, metric: str, model: str, variants=VARIANTS, schedules=None) -> float:
    """The largest ``metric`` of ``model`` over the presets, the variants and the schedules
    (default: all run) that report it."""
    schedules = r.schedules if schedules is None else schedules
    keys = [
        f"{arm.label}_{v}_{s}_{model}_{metric}"
        for arm in r.arms
        for v in variants
        for s in schedules
    ]
    return max(r.numbers[k] for k in keys if k in r.numbers)


def _decoupled_parts(r: Result) -> list[str]:
    """The decoupled schedule: (7)-(12) near-exact only while the arm moves alone, and the
    balanced model (13)-(15) only at c3 = 0."""
    dec = ("decoupled_waist",)
    arm = _worst(r, "arm_alone_replay_tool_error_max_mm", "decoupled_waist", schedules=dec)
    waist = _worst(r, "waist_alone_replay_tool_error_max_mm", "decoupled_waist", schedules=dec)
    b_arm = _worst(r, "arm_alone_replay_tool_error_max_mm", "balanced", ("balanced",), dec)
    u_arm = _worst(r, "arm_alone_replay_tool_error_max_mm", "balanced", ("unbalanced",), dec)
    w1 = max(
        r.numbers[f"{a.label}_{v}_decoupled_waist_arm_alone_waist_rate_max_rad_per_s"]
        for a in r.arms
        for v in VARIANTS
    )
    return [
        f"the decoupled models (7)-(12) are near-exact while the arm moves alone (<= {arm:.2g} "
        f"mm per move, from the servo's residual waist rate of up to {w1:.2g} rad/s) but not "
        f"while the waist turns alone ({waist:.3g} mm: their arm equations drop the "
        "centrifugal torque -1/2 dM11/dtheta theta1'^2 that the servo holds the arm against)",
        f"the balanced model (13)-(15) matches them only at c3 = 0 ({b_arm:.2g} mm arm-alone, "
        f"against {u_arm:.3g} mm unbalanced)",
    ]


def _accuracy_text(r: Result) -> str:
    """The accuracy half of the verdict, its parts joined by '; '."""
    parts = [
        "gravity compensation (4)-(6) is exact (replay error <= "
        f"{_worst(r, 'replay_tool_error_max_mm', 'gravity_compensated'):.1g} mm)"
    ]
    if "decoupled_waist" in r.schedules:
        parts += _decoupled_parts(r)
    if "simultaneous" in r.schedules:
        sim = _worst(r, "replay_tool_error_max_mm", "decoupled_waist", schedules=("simultaneous",))
        parts.append(f"under the simultaneous schedule (7)-(12) err by up to {sim:.3g} mm per move")
    fwd = _worst(r, "replay_tool_error_max_mm", "full_without_drives")
    # The wording of the verdict is output, kept as findings.json has it.
    parts.append(f"leaving out the drives, as the paper does, costs up to {fwd:.3g} mm")
    return "; ".join(parts)


def _cost_text(r: Result) -> str:
    """The cost half of the verdict, from the speedups over the Drake plant."""
    n = r.numbers
    labels = [arm.label for arm in r.arms]
    single = [n[f"{lbl}_{m}_speedup_single"] for lbl in labels for m in PAPER_MODELS]
    vec = [n[f"{lbl}_{m}_speedup_vectorised"] for lbl in labels for m in PAPER_MODELS]
    batch = [n[f"{lbl}_{m}_replay_speedup_batched"] for lbl in labels for m in PAPER_MODELS]
    if max(single) < 1.0:
        cost = (
            "On cost the claim holds only vectorised: one state per numpy call the closed forms "
            f"take {1 / max(single):.2g}-{1 / min(single):.2g} times the Drake plant's time"
        )
    else:
        cost = (
            f"On cost: one state per call the closed forms run at {min(single):.2g}-"
            f"{max(single):.2g} times the Drake plant's speed"
        )
    return cost + (
        f"; vectorised they are {min(vec):.0f}-{max(vec):.0f} times faster per state, and a "
        f"batched replay {min(batch):.0f}-{max(batch):.0f} times faster per trajectory"
    )


def verdict(r: Result) -> str:
    """Accuracy of each reduction, then its cost against the Drake plant."""
    return "Accuracy: " + _accuracy_text(r) + ". " + _cost_text(r) + "."


register(
    AnalysisDef(
        name="model_reduction",
        parameters=Parameters,
        compute=compute,
        figures=figures,
        verdict=verdict,
    )
)
