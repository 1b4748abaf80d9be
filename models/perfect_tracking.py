"""The ``perfect_tracking`` fidelity: the fast counterpart of a closed-loop run.

``perfect_tracking_run``: the arm follows the reference exactly; its motor torques
are inverse dynamics of the true arm (payload included) and its joint reactions those
the arm transmits at those states and accelerations.  Actuator and structural metrics
computed on it are those of perfect tracking.  Both come from closed forms equal to
the Drake plant to 1e-9: the torques with the drives (models/closed_form.py), the
reactions from a Newton-Euler pass (models/reactions.py), so no Drake plant is needed.

``static_settled_pose``: where a servo with the controller's model really comes
to rest at a set-point while carrying a payload it does not know: the pose q at
which the control law's static torque balances the true gravity torque,
u_law(q; q_ref) = B^-1 G_true(q), solved by Newton's method, every set-point and payload
of a design at once (``static_settled_poses``).  This is the
closed loop's settled error without simulating the approach to it.
"""

from __future__ import annotations

import numpy as np

from design.arm import ArmDesign
from design.mass_properties import paper_parameters, stacked_parameters
from design.settings import ControllerSettings
from models import dynamics as dy
from models import paper
from models.controllers import ControllerModel, computed_torque_stiffness
from models.simulation import SimulationResult
from models.timing import dynamics_call
from models.trajectory import JointTrajectory


def perfect_tracking_run(
    *,
    design: ArmDesign,
    trajectory: JointTrajectory,
    payload_kg: float,
    sample_period_s: float = 0.02,
) -> SimulationResult:
    """A SimulationResult of perfect tracking, sampled every ``sample_period_s``:
    ``perfect_tracking_runs`` of the one run."""
    return perfect_tracking_runs(
        [(design, trajectory, payload_kg)], sample_period_s=sample_period_s
    )[0]


def _same_samples(trajectory: JointTrajectory) -> tuple:
    """What a trajectory's samples are a function of: its start, its windows (a profile's
    compare by value; a paced window, its own time scaling, by identity), its duration and
    its map to the joints.  Designs whose cycles plan alike (a study varying masses only)
    share one sampling."""
    start, to_joint = trajectory.q_start, trajectory.to_joint
    return (start.tobytes(), to_joint.tobytes(), trajectory.windows, trajectory.duration_s)


def _samples(trajectory: JointTrajectory, sample_period_s: float):
    """(t, q, v, a) of a perfect-tracking run of ``trajectory``, read-only (the runs of one
    trajectory share them)."""
    # A regular grid plus the profiles' breakpoints, where the peaks of torque and power sit.
    t = np.arange(0.0, trajectory.duration_s + 0.5 * sample_period_s, sample_period_s)
    # Both sides of each breakpoint: the profile switches there (a peak is its left limit).
    b = trajectory.breakpoints()
    t = np.unique(np.clip(np.concatenate([t, b - 1e-9, b + 1e-9]), 0.0, trajectory.duration_s))
    out = (t, *trajectory.sample(t))
    for x in out:
        x.flags.writeable = False
    return out


def perfect_tracking_runs(
    runs: list[tuple[ArmDesign, JointTrajectory, float]],
    *,
    sample_period_s: float = 0.02,
    reaction_series: bool = True,
    extras: list[dict] | None = None,
) -> list[SimulationResult]:
    """The SimulationResult of perfect tracking of each (design, trajectory, payload kg),
    sampled every ``sample_period_s``: each distinct trajectory sampled once, and every run's
    torques, tool point and joint reactions, with its peaks and RunSummary (what the
    metrics read), in one compiled pass (models/batch/tracking.py).  Without
    ``reaction_series`` the reactions' series are empty (0, 3, 3), as the batch engine's
    without them: their peaks are in the RunSummary, which is all a study's case reads.
    ``extras``: per run, entries added to its ``extras`` (a caller's tags of the run)."""
    if not runs:
        return []
    samples: dict[tuple, tuple] = {}
    for _, trajectory, _ in runs:
        if _same_samples(trajectory) not in samples:
            samples[_same_samples(trajectory)] = _samples(trajectory, sample_period_s)
    states = [samples[_same_samples(trajectory)] for _, trajectory, _ in runs]
    series = _tracked(runs, samples, states, reaction_series)
    for (*_, own), tags in zip(series, extras or ()):
        own.update(tags)
    return [
        SimulationResult(
            t_s=t,
            q_rad=q,
            v_rad_per_s=v,
            q_ref_rad=q,
            v_ref_rad_per_s=v,
            a_ref_rad_per_s2=a,
            motor_torque_N_m=u,
            joint_torque_N_m=tau,
            tool_position_m=tool,
            tool_reference_m=tool,
            reaction_force_N=forces,
            reaction_moment_N_m=moments,
            payload_kg=payload_kg,
            model_payload_kg=payload_kg,
            controller="inverse_dynamics",
            fidelity="perfect_tracking",
            extras=extras,
        )
        for (_, _, payload_kg), (t, q, v, a), (tau, u, tool, forces, moments, extras) in zip(
            runs, states, series
        )
    ]


@dynamics_call
def _tracked(runs, samples: dict[tuple, tuple], states: list[tuple], reactions: bool) -> list:
    """Per run (joint torques, motor torques, tool point (n, 3) each, reaction forces and
    moments (n, 3, 3) each, or (0, 3, 3) without ``reactions``, extras with its
    ``summary`` and ``controller_rate_peaks``), from one call of the compiled pass over
    every run's samples (each trajectory's stacked once)."""
    from models.batch import tracking
    from models.batch.log_summary import uniform_steps
    from models.batch.peaks import COLUMNS, as_extras
    from models.drive_limits import LIMIT_TOLERANCE
    from models.run_summary import RunSummary, empty_accumulators

    offset, first = 0, {}
    for key, (t, *_) in samples.items():
        first[key], offset = offset, offset + len(t)
    stacked = [np.ascontiguousarray(np.concatenate(x)) for x in zip(*samples.values())]
    stacked.append(tracking.trig(stacked[1]))
    counts = np.array([len(t) for t, *_ in states])
    rows = np.concatenate([[0], np.cumsum(counts)[:-1]])
    spans = [[first[_same_samples(tr)] for _, tr, _ in runs], counts, rows]
    spans = np.stack(spans, 1).astype(np.int64)
    n, total = len(runs), int(counts.sum())
    out = (
        *(np.empty((total, 3)) for _ in range(3)),
        *(np.empty((total if reactions else 0, 3, 3)) for _ in range(2)),
        np.zeros((n, COLUMNS)),
        empty_accumulators(n),
    )
    plant, envelope, log = _plant(runs)
    uniform = {key: float(uniform_steps(t)) for key, (t, *_) in samples.items()}
    log = (*log, np.array([uniform[_same_samples(tr)] for _, tr, _ in runs]))
    tracking.tracking_kernel(spans, plant, envelope, tuple(stacked), out, LIMIT_TOLERANCE, log)
    edges = np.cumsum(counts)[:-1]
    series = [np.split(x, edges) for x in out[:3]]
    none = np.zeros((0, 3, 3))
    series += [np.split(x, edges) if reactions else [none] * n for x in out[3:5]]
    extras = [
        {
            "summary": RunSummary.of_accumulators(acc, _settled(trajectory)),
            "controller_rate_peaks": as_extras(peak),
        }
        for acc, peak, (_, trajectory, _) in zip(out[6], out[5], runs)
    ]
    return list(zip(*series, extras))


def _settled(trajectory: JointTrajectory) -> np.ndarray:
    """The settling windows' accumulators of a perfect-tracking run (stops,
    SETTLE_WIDTH): its tool error is 0 at every sample, so each window's mean and spread
    are 0 (models/run_summary.LogSummary)."""
    from models.run_summary import SETTLE_WIDTH

    return np.zeros((len(trajectory.stops), SETTLE_WIDTH))


def _plant(runs) -> tuple[tuple, tuple, tuple]:
    """The kernel's ``plant`` and ``envelope`` tuples and its ``log`` but the runs' even
    steps, for (design, trajectory, payload) runs (models/batch/tracking.py's
    ``tracking_kernel``): what depends on the design alone built once per design object."""
    from models.batch import scalar
    from models.batch.arm import ArmDynamics
    from models.batch.kernel import packed
    from models.batch.log_summary import deflection_rows
    from models.batch.reaction_kernel import pack
    from models.drives import TorqueEnvelope

    arms = [(d, m) for d, _, m in runs]
    designs = {id(d): d for d, _ in arms}
    which = [list(designs).index(id(d)) for d, _ in arms]  # each run's design
    envelopes = [TorqueEnvelope.of(d) for d in designs.values()]
    own = [
        (
            e.B,
            np.linalg.inv(e.B),
            (d.waist.shoulder_offset_m, d.link2.length_m, d.gripper.tool_distance_m,
             d.waist.shoulder_height_m),
            (e.torque_limit_N_m, e.corner_speed_rad_per_s, e.slope_per_rad_per_s),
            [j.speed_limit_rad_per_s for j in d.drives.as_tuple()],
        )
        for d, e in zip(designs.values(), envelopes)
    ]  # fmt: skip
    b, b_inv, lengths, rows, speed = (_c(np.array(x)[which]) for x in zip(*own))
    coef, friction = packed(ArmDynamics.stack([ArmDynamics.of(d, payload_kg=m) for d, m in arms]))
    still = coef.copy()  # gravity's zeroed: the bias is then C v (the coupling's)
    still[:, [scalar.COEFFICIENTS.index("g_c2"), scalar.COEFFICIENTS.index("g_sp")]] = 0.0
    bodies = _c(pack(arms))
    plant = (coef, friction, b, b_inv, lengths, bodies)
    log = (speed, _c(deflection_rows(arms)), _c(still))
    return plant, (rows, any(e.active for e in envelopes)), log


def _c(x) -> np.ndarray:
    """A C-contiguous float array, as the kernel reads it."""
    return np.ascontiguousarray(x, float)


def static_settled_pose(
    model: ControllerModel,
    settings: ControllerSettings,
    controller: str,
    *,
    q_ref,
    payload_kg: float,
) -> np.ndarray:
    """The rest pose of the servo at set-point ``q_ref`` carrying ``payload_kg`` (rad):
    ``static_settled_poses`` of the one set-point."""
    q_ref = np.asarray(q_ref, dtype=float)
    return static_settled_poses(
        model, settings, controller, q_ref=q_ref[None], payload_kg=np.array([payload_kg])
    )[0]


@dynamics_call
def static_settled_poses(
    model: ControllerModel,
    settings: ControllerSettings,
    controller: str,
    *,
    q_ref: np.ndarray,
    payload_kg: np.ndarray,
) -> np.ndarray:
    """The rest poses (k, 3) of the servo at set-points ``q_ref`` (k, 3) carrying
    ``payload_kg`` (k,), all solved together (rad).

    Static balance in motor torques, r(q) = u_law(q) - B^-1 G_true(q) = 0, with
    u_law = Kp B^T (q_ref - q) + B^-1 G_db(q) (pd_gravity_table, sliding_mode's and
    mrac's proportional part at their initial gains) or
    B^-1 [M^(q) W (q_ref - q) + G^(q)] (computed_torque, W = B^-T diag(w_i^2) B^T:
    models/controllers.computed_torque_stiffness).  Newton with a
    finite-difference Jacobian, each set-point stopping at its own convergence; raises
    RuntimeError if one does not converge.
    """
    if controller != "computed_torque":
        return _pd_rest_poses(model, q_ref=q_ref, payload_kg=payload_kg)
    design, k = model.design, len(q_ref)
    # Each Newton step evaluates the residual at q and at q +- h e_i (the central-difference
    # Jacobian) in one call: 7 blocks of k rows, block j offset by OFFSETS[j].
    h = 1e-7
    offsets = np.concatenate([np.zeros((1, 3)), h * np.eye(3), -h * np.eye(3)])
    blocks = len(offsets)
    true_params = stacked_parameters(
        [paper_parameters(design, payload_kg=float(m)) for m in payload_kg] * blocks
    )
    q_ref = np.tile(np.asarray(q_ref, dtype=float), (blocks, 1))
    stiffness = computed_torque_stiffness(
        model.B, model.B_inv, settings.drive_bandwidths_rad_per_s()
    )

    def residual(q):  # (7 k, 3): each row its set-point's, with that row's payload
        g_true = paper.static_torque(true_params, q)  # the closed form: equal to Drake's
        tau = np.empty_like(q)
        for i, qi in enumerate(q):
            dy.set_state(model.arm, model.context, qi)
            m = dy.mass_matrix(model.arm, model.context)
            tau[i] = m @ (stiffness @ (q_ref[i] - qi)) + dy.static_torque(model.arm, model.context)
        return (tau - g_true) @ model.B_inv.T

    q, tol = q_ref[:k].copy(), 1e-9 * (1.0 + np.max(np.abs(model.kp)))
    for _ in range(30):
        r_all = residual((q[None] + offsets[:, None]).reshape(-1, 3)).reshape(blocks, k, 3)
        r = r_all[0]
        moving = np.max(np.abs(r), axis=1) >= tol
        if not moving.any():
            return q
        jac = ((r_all[1:4] - r_all[4:7]) / (2 * h)).transpose(1, 2, 0)  # (k, r_i, q_j)
        step = np.linalg.solve(jac[moving], r[moving][..., None])[..., 0]
        q[moving] = q[moving] - step
    raise RuntimeError("static balance did not converge")


def _pd_rest_poses(model: ControllerModel, *, q_ref, payload_kg) -> np.ndarray:
    """``static_settled_poses`` of the PD-type laws: ``pd_rest_poses`` of the one model."""
    return pd_rest_poses([(model, q_ref, payload_kg)])[0]


@dynamics_call
def pd_rest_poses(items: list[tuple[ControllerModel, np.ndarray, np.ndarray]]) -> list:
    """``static_settled_poses`` of the PD-type laws (the servo's law Kp B^T (q_ref - q) +
    B^-1 G_db(q)) for several (model, set-points q_ref (k, 3), payloads (k,) kg), each its
    rest poses (k, 3) (rad), compiled in one call: models/batch/tracking.py's
    ``rest_poses_of_models``, the true arm (``model.design``) carrying each row's
    payload; RuntimeError if a set-point does not converge."""
    from models.batch import tracking
    from models.batch.arm import ArmDynamics
    from models.batch.gravity import GravityTables
    from models.batch.loop import _gravity_arrays

    rows = [(j, float(m)) for j, (_, _, loads) in enumerate(items) for m in loads]
    models = [model for model, _, _ in items]
    arms: dict[tuple, int] = {}  # each (model, payload) once: its set-points share it
    at = [arms.setdefault(row, len(arms)) for row in rows]
    each = [ArmDynamics.of(models[j].design, payload_kg=m).coefficients() for j, m in arms]
    coef = _c(np.array(each, float)[at])
    q_ref = _c(np.concatenate([np.asarray(q, float) for _, q, _ in items]))
    q = np.empty_like(q_ref)
    tol = _c([1e-9 * (1.0 + np.max(np.abs(model.kp))) for model in models])
    table = _gravity_arrays(GravityTables.stack([model.gravity for model in models]))
    gains = [_c([getattr(model, name) for model in models]) for name in ("kp", "B", "B_inv")]
    which = np.array([j for j, _ in rows], np.int64)
    if not tracking.rest_poses_of_models(coef, table, which, *gains, q_ref, 1e-7, tol, q):
        raise RuntimeError("static balance did not converge")
    return np.split(q, np.cumsum([len(loads) for _, _, loads in items])[:-1])
