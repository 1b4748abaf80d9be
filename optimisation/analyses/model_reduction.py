"""Claim 5 (report, section 4): the reduced models "cut down the cost of computer simulation".

The report reduces eqs. (1)-(3) in steps: gravity compensated (4)-(6), Td = T - Ts;
waist decoupled from the arm (7)-(9), exact only when the waist and the arm do not move
at once; the same in the variables X1 = theta1', X2 = theta2', X3 = phi' (10)-(12); and,
with c3 = 0, the balanced model (13)-(15).  Two questions: how wrong is each model, and
how much cheaper is it to evaluate than the Drake plant?

Method.  For each preset, for the design as given ("unbalanced") and with the
counterweight that makes c3 = 0 ("balanced", design.balanced), and for the
decoupled_waist and the simultaneous schedule, a closed-loop Drake run of the task
(pd_gravity_table, logged at the controller's own rate, so the log holds every
zero-order-hold torque) supplies the states and the joint torques.  Each model of
models/paper.MODELS is then driven by those same torques:

* instantaneous accelerations at every logged state, against the Drake plant's time
  derivatives at that state and torque;
* a short-horizon open-loop replay: each stretch of motion (the decoupled schedule's waist
  move and its arm move, or a simultaneous move) is integrated from the Drake state logged
  at its start, with the logged torques held as the controller held them (fixed-step RK4,
  one step per controller period), and compared with the Drake plant replayed by the same
  integrator.  Joint error (rad) and tool-point error (mm) are their largest differences
  over the stretch, reported per phase (waist alone, arm alone, all joints together).

The report's models are the links only; the drives' reflected rotor inertia R and
viscous friction D are not in them.  So that the study measures the reductions and not
that omission, every model is completed as models/closed_form.py completes eqs. (1)-(3):
(A + R) vdot = u - h - D v, with A and h the model's own inertia and bias (A^-1 read from
the model's response to unit torques, exact since every model is affine in the torque).
The model of eqs. (1)-(3) as printed, without the drives, is reported alongside as
``full_without_drives``.  Torques in: T for (1)-(3), Td = T - Ts(q) for the others (Ts of
the true design), per each model's definition; ``reduced`` takes and returns the
X variables, converted from and back to theta rates here.

Cost, measured in the same run: time per derivative evaluation of each model (one state
per numpy call, and vectorised over a batch of states), of the Drake plant (its
EvalTimeDerivatives, and models.dynamics.forward_dynamics), and wall time per simulated
second of the RK4 replay: one trajectory, and a batch of trajectories integrated together
(closed forms only; the Drake plant evaluates one state at a time).  The cost is that of
each model as models/paper.py defines it.

Parameters: payload_kg (payload carried, and balanced by the counterweight), schedules,
controller, setpoints (use only the first n set-points of the task, non-cyclic; 0: the
whole cycle), timing_repeats (derivative evaluations timed per model), batch_states
(states per vectorised call), batch_trajectories (trajectories in the batched replay).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from design import PaperParameters, balanced, paper_parameters
from design.settings import ControllerSettings, SimulationSettings
from models import dynamics as dy
from models import kinematics, paper
from models.closed_form import damping_N_m_s_per_rad, reflected_inertia_kg_m2
from models.plant import build_arm_plant
from models.simulation import simulate
from models.trajectory import plan
from optimisation.analyses import Findings, analysis
from optimisation.reporting.figures import save_figure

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


def _raw_acceleration(name: str, p, q, v, torque) -> np.ndarray:
    """The paper model's joint accelerations (theta1'', theta2'', theta3'') for its own
    torque input; ``reduced`` is fed X = (theta1', theta2', phi') and its X' converted."""
    if name != "reduced":
        return paper.MODELS[name](p, q, v, torque)
    x = np.array(v, dtype=float, copy=True)
    x[..., 2] = x[..., 1] + x[..., 2]
    xd = paper.reduced_dynamics(p, q, x, torque)
    return np.stack([xd[..., 0], xd[..., 1], xd[..., 2] - xd[..., 1]], -1)


def model_torque(name: str, p, q, joint_torque) -> np.ndarray:
    """The torque a model takes: T for eqs. (1)-(3), Td = T - Ts(q) for the others."""
    tau = np.asarray(joint_torque, dtype=float)
    if name in ("full", "full_without_drives"):
        return tau
    return tau - paper.static_torque(p, q)


def model_acceleration(name: str, p, q, v, joint_torque, *, reflected, damping) -> np.ndarray:
    """Joint accelerations (rad/s^2) of model ``name`` under the joint torques, states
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
    """The Drake plant's joint accelerations at (q, v) under joint torques, one state per
    call (its continuous time derivatives, with the actuation input fixed)."""

    def __init__(self, design, payload_kg: float):
        self.arm = build_arm_plant(design=design, payload_kg=payload_kg)
        self.context = self.arm.plant.CreateDefaultContext()
        self._fixed = self.arm.plant.get_actuation_input_port().FixValue(self.context, np.zeros(3))

    def one(self, x: np.ndarray, joint_torque: np.ndarray) -> np.ndarray:
        plant = self.arm.plant
        plant.SetPositionsAndVelocities(self.context, x)
        self._fixed.GetMutableData().get_mutable_value().SetFromVector(joint_torque)
        return plant.EvalTimeDerivatives(self.context).CopyToVector()[3:]

    def __call__(self, q, v, joint_torque) -> np.ndarray:
        x = np.hstack([np.atleast_2d(q), np.atleast_2d(v)])
        tau = np.atleast_2d(joint_torque)
        return np.array([self.one(x[i], tau[i]) for i in range(len(x))])


def rk4_replay(accel, x0: np.ndarray, torques: np.ndarray, h: float) -> np.ndarray:
    """Integrate a batch (B, 6) of states with fixed-step RK4, torques (B, n, 3) held
    constant over each step of h seconds; returns the positions (B, n + 1, 3)."""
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


def motion_segments(trajectory, h: float) -> list[tuple[int, int, str]]:
    """(first, last) log indices and phase of each stretch of motion: the windows that start
    together (the decoupled schedule's waist move, then its arm move; a simultaneous move)."""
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


def segment_batch(runs_segments) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Initial states (S, 6), held torques (S, n, 3) padded with their last value, and the
    lengths of the segments [(run, (k0, k1, phase)), ...].  The log at t_k holds the torque
    applied over [t_(k-1), t_k), so the step from t_k uses the torque logged at t_(k+1)."""
    lengths = [k1 - k0 for _, (k0, k1, _) in runs_segments]
    n = max(lengths)
    x0 = np.array([np.hstack([r.q_rad[k0], r.v_rad_per_s[k0]]) for r, (k0, _, _) in runs_segments])
    u = np.empty((len(runs_segments), n, 3))
    for i, (r, (k0, k1, _)) in enumerate(runs_segments):
        seg = r.joint_torque_N_m[k0 + 1 : k1 + 1]
        u[i, : len(seg)] = seg
        u[i, len(seg) :] = seg[-1]
    return x0, u, lengths


def stack_parameters(params: list) -> PaperParameters:
    """One PaperParameters whose fields are arrays (one entry per batch row): the closed
    forms are elementwise, so they evaluate rows of different designs in one call."""
    return PaperParameters(
        **{k: np.array([getattr(p, k) for p in params]) for k in params[0].__dict__}
    )


def closed_loop_run(design, task, schedule, controller, payload, rate_hz):
    """The planned trajectory and a closed-loop Drake run logged at the controller rate."""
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


def _best_of(fn, blocks: int = 5) -> float:
    """The shortest wall time (s) of ``blocks`` calls of fn(): the least disturbed by other
    load on the machine."""
    best = np.inf
    for _ in range(blocks):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def time_model(name, p, drake, run, segments, h, *, repeats, batch_states, batch_traj, span_s):
    """Cost of one model as models/paper.py defines it (or of the Drake plant): (s per
    single-state call, s per state vectorised, s of wall time per simulated second of an
    RK4 replay of one trajectory, the same per trajectory for batch_traj together).
    Each is the best of five timed blocks."""
    n = len(run.t_s) - 1
    pick = np.linspace(0, n - 1, min(batch_states, n)).astype(int)
    q, v, tau = run.q_rad[pick], run.v_rad_per_s[pick], run.joint_torque_N_m[pick + 1]
    m = min(repeats, len(q))
    if name == "drake":
        x = np.hstack([q, v])

        def singles():
            for i in range(repeats):
                drake.one(x[i % m], tau[i % m])

        single = batched = _best_of(singles) / repeats
        accel = drake
    else:
        model = paper.MODELS[name]
        vv = v if name != "reduced" else np.stack([v[:, 0], v[:, 1], v[:, 1] + v[:, 2]], -1)
        td = model_torque(name, p, q, tau)

        def singles():
            for i in range(repeats):
                model(p, q[i % m], vv[i % m], td[i % m])

        single = _best_of(singles) / repeats
        batched = _best_of(lambda: model(p, q, vv, td)) / len(q)

        def accel(qq, vv_, uu):
            return _raw_acceleration(name, p, qq, vv_, model_torque(name, p, qq, uu))

    k0, k1, phase = max(segments, key=lambda s: s[1] - s[0])
    k1 = min(k1, k0 + max(1, round(span_s / h)))
    x0, u, _ = segment_batch([(run, (k0, k1, phase))])
    span = (k1 - k0) * h
    per_second = _best_of(lambda: rk4_replay(accel, x0, u, h), 3) / span
    if name == "drake":
        return single, batched, per_second, per_second
    rng = np.random.default_rng(0)
    xb = x0 + rng.normal(0.0, 1e-3, (batch_traj, 6))
    ub = np.repeat(u, batch_traj, axis=0)
    per_traj = _best_of(lambda: rk4_replay(accel, xb, ub, h), 3) / span / batch_traj
    return single, batched, per_second, per_traj


def short_task(task, n: int):
    """The task's first n set-points, not cyclic (n <= 0: the task as it is)."""
    if n <= 0 or n >= len(task.setpoints):
        return task
    return replace(task, setpoints=task.setpoints[:n], cyclic=False)


@dataclass(eq=False)
class Condition:
    """One closed-loop run of part (a) and what is derived from it."""

    variant: str
    schedule: str
    design: object
    p: PaperParameters
    drake: DrakeDerivatives
    run: object
    segments: list
    a_drake: np.ndarray  # Drake's accelerations at the logged states and torques
    phases: np.ndarray  # phase of each logged sample


def _accuracy(label, base, task, *, payload, schedules, controller, h, numbers, axes):
    """Part (a) for one preset: fills ``numbers`` and the replay axes; returns the condition
    names, the relative acceleration errors for the bar chart and the conditions."""
    conditions: list[Condition] = []
    for variant in ("unbalanced", "balanced"):
        design = base if variant == "unbalanced" else balanced(base, payload_kg=payload)
        p = paper_parameters(design, payload_kg=payload)
        drake = DrakeDerivatives(design, payload)
        numbers[f"{label}_{variant}_c3_m"] = p.c3
        for schedule in schedules:
            trajectory, run = closed_loop_run(design, task, schedule, controller, payload, 1 / h)
            a_drake = drake(run.q_rad[:-1], run.v_rad_per_s[:-1], run.joint_torque_N_m[1:])
            conditions.append(
                Condition(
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
            )
    for c in conditions:
        # How far the closed loop departs from the report's premise of section 4(b).
        key = f"{label}_{c.variant}_{c.schedule}"
        v = c.run.v_rad_per_s[:-1]
        if (c.phases == "arm_alone").any():
            numbers[f"{key}_arm_alone_waist_rate_max_rad_per_s"] = float(
                np.abs(v[c.phases == "arm_alone", 0]).max()
            )
        if (c.phases == "waist_alone").any():
            numbers[f"{key}_waist_alone_arm_rate_max_rad_per_s"] = float(
                np.abs(v[c.phases == "waist_alone", 1:]).max()
            )
            numbers[f"{key}_waist_alone_waist_rate_max_rad_per_s"] = float(
                np.abs(v[c.phases == "waist_alone", 0]).max()
            )
    reflected = reflected_inertia_kg_m2(base)  # the counterweight leaves the drives alone
    damping = damping_N_m_s_per_rad(base)
    rows = [(c, s) for c in conditions for s in c.segments]
    x0, u, lengths = segment_batch([(c.run, s) for c, s in rows])
    p_rows = stack_parameters([c.p for c, _ in rows])
    # The Drake plant replayed by the same integrator: the reference.
    ref = np.stack(
        [rk4_replay(c.drake, x0[j : j + 1], u[j : j + 1], h)[0] for j, (c, _) in enumerate(rows)]
    )
    tool_ref = np.stack(
        [kinematics.tool_position(c.design, ref[j]) for j, (c, _) in enumerate(rows)]
    )
    for c in conditions:
        numbers[f"{label}_{c.variant}_{c.schedule}_drake_replay_vs_log_rad"] = float(
            max(
                np.abs(ref[j, : lengths[j] + 1] - c.run.q_rad[s[0] : s[0] + lengths[j] + 1]).max()
                for j, (cj, s) in enumerate(rows)
                if cj is c
            )
        )
    acc_rel = {m: [] for m in MODEL_NAMES}
    for name in MODEL_NAMES:

        def accel(qq, vv, uu, name=name):
            return model_acceleration(
                name, p_rows, qq, vv, uu, reflected=reflected, damping=damping
            )

        traj = rk4_replay(accel, x0, u, h)
        tool = np.stack(
            [kinematics.tool_position(c.design, traj[j]) for j, (c, _) in enumerate(rows)]
        )
        joint_err = np.abs(traj - ref).max(-1)
        tool_err = np.linalg.norm(tool - tool_ref, axis=-1) * 1e3
        for c in conditions:
            key = f"{label}_{c.variant}_{c.schedule}_{name}"
            run = c.run
            # Instantaneous accelerations along the logged closed loop.
            q, v, tau = run.q_rad[:-1], run.v_rad_per_s[:-1], run.joint_torque_N_m[1:]
            acc = model_acceleration(name, c.p, q, v, tau, reflected=reflected, damping=damping)
            err = np.abs(acc - c.a_drake)
            rel = float(np.sqrt(np.mean(err**2)) / np.sqrt(np.mean(c.a_drake**2)))
            numbers[f"{key}_acceleration_error_relative"] = rel
            numbers[f"{key}_acceleration_error_max_rad_per_s2"] = float(err.max())
            scale = np.sqrt(np.mean(c.a_drake**2))
            for phase in (*PHASES, "dwell"):
                sel = c.phases == phase
                if sel.any():
                    numbers[f"{key}_{phase}_acceleration_error_max_rad_per_s2"] = float(
                        err[sel].max()
                    )
                    rel_phase = float(np.sqrt(np.mean(err[sel] ** 2)) / scale)
                    numbers[f"{key}_{phase}_acceleration_error_relative"] = rel_phase
                    if phase in {s[2] for s in c.segments}:
                        acc_rel[name].append(rel_phase)
            # Open-loop replay, stretch of motion by stretch.
            mine = [j for j, (cj, _) in enumerate(rows) if cj is c]

            def worst(arr, js):
                return float(max(arr[j, : lengths[j] + 1].max() for j in js))

            numbers[f"{key}_replay_joint_error_max_rad"] = worst(joint_err, mine)
            numbers[f"{key}_replay_tool_error_max_mm"] = worst(tool_err, mine)
            for phase in PHASES:
                js = [j for j in mine if rows[j][1][2] == phase]
                if js:
                    numbers[f"{key}_{phase}_replay_tool_error_max_mm"] = worst(tool_err, js)
            ax = axes[0 if c.variant == "unbalanced" else 1, list(schedules).index(c.schedule)]
            t_parts, e_parts = [], []
            for j in mine:
                k0 = rows[j][1][0]
                t_parts += [run.t_s[k0 : k0 + lengths[j] + 1], [np.nan]]
                e_parts += [np.maximum(tool_err[j, : lengths[j] + 1], 1e-12), [np.nan]]
            ax.semilogy(
                np.concatenate(t_parts),
                np.concatenate(e_parts),
                STYLES[name],
                lw=1.1,
                label=f"{name} {EQUATIONS[name]}",
            )
            if name == MODEL_NAMES[-1]:
                for j in mine:
                    k0, k1, phase = rows[j][1]
                    if phase == "waist_alone":
                        ax.axvspan(run.t_s[k0], run.t_s[k1], color="0.9", zorder=0)
                ax.set(
                    title=f"{label}, {c.variant} (c3 = {c.p.c3:.3f} m), {c.schedule}",
                    ylabel="tool-point error [mm]",
                    ylim=(1e-12, 1e4),
                )
                ax.grid(True, which="major", alpha=0.3)
    groups = [
        f"{c.variant}\n{c.schedule}\n{PHASE_TEXT[ph]}"
        for c in conditions
        for ph in (*PHASES, "dwell")
        if (c.phases == ph).any() and ph in {s[2] for s in c.segments}
    ]
    return groups, acc_rel, conditions


@analysis("model_reduction")
def model_reduction(a, *, quick: bool = False) -> Findings:
    """Parameters: payload_kg, schedules, controller, setpoints, timing_repeats,
    batch_states, batch_trajectories, timing_span_s (see the module docstring)."""
    par = a.parameters(quick=quick)
    payload = float(par.get("payload_kg", 0.0))
    schedules = tuple(par.get("schedules", ["decoupled_waist", "simultaneous"]))
    controller = str(par.get("controller", "pd_gravity_table"))
    n_setpoints = int(par.get("setpoints", 0))
    timing = {
        "repeats": int(par.get("timing_repeats", 4000)),
        "batch_states": int(par.get("batch_states", 4096)),
        "batch_traj": int(par.get("batch_trajectories", 256)),
        "span_s": float(par.get("timing_span_s", 1.0)),
    }
    h = 1.0 / ControllerSettings().rate_Hz

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    numbers: dict = {}
    figures = []
    acc_fig = Figure(figsize=(13, 4.2 * len(a.arms) + 0.8))
    acc_axes = acc_fig.subplots(len(a.arms), 1, squeeze=False)[:, 0]
    rows: dict = {}
    for col, (label, base, task) in enumerate(a.arms):
        task = short_task(task, n_setpoints)
        fig = Figure(figsize=(13, 8.5))
        axes = fig.subplots(2, len(schedules), squeeze=False)
        conditions, acc_rel, tc = _accuracy(
            label,
            base,
            task,
            payload=payload,
            schedules=schedules,
            controller=controller,
            h=h,
            numbers=numbers,
            axes=axes,
        )
        for ax in axes[-1]:
            ax.set_xlabel(
                "time in the cycle [s]; each stretch of motion replayed from its logged start"
            )
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=len(MODEL_NAMES), fontsize=8)
        fig.suptitle(
            f"{label}: open-loop replay under the logged torques, error against the Drake plant "
            "(grey: waist moving alone; 1e-12 mm = exact to rounding)",
            fontsize=10,
        )
        fig.tight_layout(rect=(0, 0.04, 1, 1))
        figures.append(save_figure(fig, a.out_dir / f"replay_error_{label}.png"))
        ax = acc_axes[col]
        width = 0.8 / len(MODEL_NAMES)
        xs = np.arange(len(conditions))
        for i, name in enumerate(MODEL_NAMES):
            ax.bar(
                xs + (i - len(MODEL_NAMES) / 2 + 0.5) * width,
                np.maximum(acc_rel[name], 1e-16),
                width,
                label=f"{name} {EQUATIONS[name]}",
            )
        ax.set_yscale("log")
        ax.set_xticks(xs, conditions, fontsize=8)
        ax.set(
            title=f"{label}: acceleration error at the logged closed-loop states, by phase",
            ylabel="RMS error / RMS |vdot_Drake| [-]",
            ylim=(1e-16, 10),
        )
        ax.grid(True, axis="y", alpha=0.3)
        # (b) cost, on the unbalanced design's first schedule.
        tc = tc[0]  # unbalanced design, first schedule
        for name in (*PAPER_MODELS, "drake"):
            rows[(label, name)] = time_model(name, tc.p, tc.drake, tc.run, tc.segments, h, **timing)
    handles, labels = acc_axes[0].get_legend_handles_labels()
    acc_fig.legend(handles, labels, loc="lower center", ncol=len(MODEL_NAMES), fontsize=8)
    acc_fig.tight_layout(rect=(0, 0.05, 1, 1))
    figures.append(save_figure(acc_fig, a.out_dir / "acceleration_error.png"))

    for label, *_ in a.arms:
        drake_single, _, drake_second, _ = rows[(label, "drake")]
        numbers[f"{label}_drake_derivative_us"] = drake_single * 1e6
        numbers[f"{label}_drake_replay_s_per_simulated_s"] = drake_second
        for name in PAPER_MODELS:
            single, batched, second, per_traj = rows[(label, name)]
            numbers[f"{label}_{name}_derivative_single_us"] = single * 1e6
            numbers[f"{label}_{name}_derivative_vectorised_us_per_state"] = batched * 1e6
            numbers[f"{label}_{name}_speedup_single"] = drake_single / single
            numbers[f"{label}_{name}_speedup_vectorised"] = drake_single / batched
            numbers[f"{label}_{name}_replay_s_per_simulated_s"] = second
            numbers[f"{label}_{name}_replay_batched_s_per_simulated_s_per_trajectory"] = per_traj
            numbers[f"{label}_{name}_replay_speedup_single"] = drake_second / second
            numbers[f"{label}_{name}_replay_speedup_batched"] = drake_second / per_traj
    # Drake forward dynamics through models.dynamics (Python-side solve), for reference.
    label, base, _ = a.arms[0]
    drake = DrakeDerivatives(base, payload)
    reps = timing["repeats"]
    t0 = time.perf_counter()
    for _ in range(reps):
        dy.set_state(drake.arm, drake.context, np.array([0.3, 0.4, 1.2]), np.full(3, 0.1))
        dy.forward_dynamics(drake.arm, drake.context, np.zeros(3))
    numbers[f"{label}_drake_forward_dynamics_python_us"] = (time.perf_counter() - t0) / reps * 1e6
    figures.append(_speed_figure(Figure, a, rows, timing["batch_traj"]))
    verdict = _verdict(numbers, [lbl for lbl, *_ in a.arms], schedules)
    return Findings(numbers=numbers, figures=[f.name for f in figures], verdict=verdict)


def _speed_figure(Figure, a, rows, batch_traj):
    fig = Figure(figsize=(13, 5))
    axes = fig.subplots(1, 2)
    names = (*PAPER_MODELS, "drake")
    xs = np.arange(len(names))
    width = 0.8 / (2 * len(a.arms))
    for j, (label, *_) in enumerate(a.arms):
        vals = np.array([rows[(label, n)] for n in names])
        off = (2 * j - len(a.arms)) * width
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
            label=f"{label}: {batch_traj} together, per trajectory",
        )
    for ax, ylabel, title in (
        (axes[0], "time per derivative evaluation [us]", "Cost of one model evaluation"),
        (axes[1], "wall time per simulated second [s]", "Open-loop RK4 replay at 500 Hz"),
    ):
        ax.set_yscale("log")
        ax.set_xticks(xs, [SHORT[n] for n in names], fontsize=8)
        ax.set(ylabel=ylabel, title=title)
        ax.grid(True, axis="y", alpha=0.3)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi * 30.0)  # room for the legend above the bars
        ax.legend(fontsize=7, loc="upper center", ncol=2)
    fig.text(
        0.01,
        0.01,
        "drake: MultibodyPlant time derivatives, one state per call (its 'vectorised' and "
        "'together' bars repeat the one-state cost).  Closed forms: models/paper.py in numpy.",
        fontsize=8,
    )
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return save_figure(fig, a.out_dir / "speedup.png")


def _verdict(n: dict, labels: list[str], schedules) -> str:
    def worst(metric, model, variants=("unbalanced", "balanced"), schedules=schedules):
        keys = [
            f"{lbl}_{v}_{s}_{model}_{metric}" for lbl in labels for v in variants for s in schedules
        ]
        return max(n[k] for k in keys if k in n)

    parts = [
        "gravity compensation (4)-(6) is exact (replay error <= "
        f"{worst('replay_tool_error_max_mm', 'gravity_compensated'):.1g} mm)"
    ]
    if "decoupled_waist" in schedules:
        dec = ("decoupled_waist",)
        arm = worst("arm_alone_replay_tool_error_max_mm", "decoupled_waist", schedules=dec)
        waist = worst("waist_alone_replay_tool_error_max_mm", "decoupled_waist", schedules=dec)
        b_arm = worst("arm_alone_replay_tool_error_max_mm", "balanced", ("balanced",), dec)
        u_arm = worst("arm_alone_replay_tool_error_max_mm", "balanced", ("unbalanced",), dec)
        w1 = max(
            n[f"{lbl}_{v}_decoupled_waist_arm_alone_waist_rate_max_rad_per_s"]
            for lbl in labels
            for v in ("unbalanced", "balanced")
        )
        parts.append(
            f"the decoupled models (7)-(12) are near-exact while the arm moves alone (<= {arm:.2g} "
            f"mm per move, from the servo's residual waist rate of up to {w1:.2g} rad/s) but not "
            f"while the waist turns alone ({waist:.3g} mm: their arm equations drop the "
            "centrifugal torque -1/2 dM11/dtheta theta1'^2 that the servo holds the arm against)"
        )
        parts.append(
            f"the balanced model (13)-(15) matches them only at c3 = 0 ({b_arm:.2g} mm arm-alone, "
            f"against {u_arm:.3g} mm unbalanced)"
        )
    if "simultaneous" in schedules:
        sim = worst("replay_tool_error_max_mm", "decoupled_waist", schedules=("simultaneous",))
        parts.append(f"under the simultaneous schedule (7)-(12) err by up to {sim:.3g} mm per move")
    fwd = worst("replay_tool_error_max_mm", "full_without_drives")
    parts.append(f"leaving out the drives, as the report does, costs up to {fwd:.3g} mm")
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
    cost += (
        f"; vectorised they are {min(vec):.0f}-{max(vec):.0f} times faster per state, and a "
        f"batched replay {min(batch):.0f}-{max(batch):.0f} times faster per trajectory"
    )
    return "Accuracy: " + "; ".join(parts) + ". " + cost + "."
