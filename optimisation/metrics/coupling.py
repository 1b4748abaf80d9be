"""Coupling metrics: how much one actuated coordinate's motion loads another's.

Coordinates: the actuated ones, y = B^T q (theta1, theta2, theta3 for a relative
elbow; theta1, theta2, phi for a parallelogram elbow), where the inertia is
M_y = B^-1 M(q) B^-T, drives' reflected inertia included.  Workspace: a grid of
``workspace_grid`` x ``workspace_grid`` poses over the shoulder and elbow ranges
(theta1 does not change M).  Each payload case is evaluated; the worst is reported.  Each
run's figures are of the arm it simulated (``Evaluation.run_design``: a plant error's run,
that arm's inertia and joint ranges).  The workspace's metrics read no motion, so a design
the drive-limited pace could not plan gets them too (``planless``).
"""

from __future__ import annotations

import numpy as np

from design.arm import JOINT_NAMES
from models.batch import scalar
from models.batch.compiled import called, inlined, kernel
from models.batch.kernel import _mass_and_bias, _solve
from models.batch.loop import _borrowed
from models.plant import actuation_matrix
from optimisation.evaluation import Evaluation
from optimisation.metrics.registry import (
    add_batched_run_metric,
    batch_cached,
    batched_run_metric,
)
from optimisation.metrics.summary import log_summary


def workspace_grid(design, n: int) -> np.ndarray:
    """The n x n (theta2, theta3) grid over the shoulder and elbow ranges, as poses (n^2, 3)
    with theta1 = 0; rad."""
    d = design.drives
    t2 = np.linspace(d.shoulder.position_min_rad, d.shoulder.position_max_rad, n)
    t3 = np.linspace(d.elbow.position_min_rad, d.elbow.position_max_rad, n)
    a, b = np.meshgrid(t2, t3, indexing="ij")
    return np.stack([np.zeros(a.size), a.ravel(), b.ravel()], -1)


def workspace_poses(ev: Evaluation, run) -> np.ndarray:
    """The evaluation's ``workspace_grid`` poses over the joint ranges of the arm ``run``
    simulated (n^2, 3); rad."""
    return workspace_grid(ev.run_design(run), ev.settings.workspace_grid)


def actuated_inertia(design, poses: np.ndarray, payload_kg: float) -> np.ndarray:
    """M_y = B^-1 M(q) B^-T at ``poses`` (n, 3, 3); kg m^2: ``actuated_inertia_of`` the one
    design."""
    return actuated_inertia_of([design], np.asarray(poses)[None], [payload_kg])[0]


def actuated_inertia_of(designs: list, poses: np.ndarray, payloads_kg) -> np.ndarray:
    """M_y = B^-1 M(q) B^-T of several designs, design i carrying ``payloads_kg[i]`` at its
    poses[i]: poses (r, n, 3) give (r, n, 3, 3); kg m^2 (``actuated_inertias_of``)."""
    return actuated_inertias_of(designs, poses, payloads_kg)[0]


def actuated_inertias_of(designs: list, poses: np.ndarray, payloads_kg) -> tuple:
    """(M_y, M_y^-1) of several designs as ``actuated_inertia_of``: (r, n, 3, 3) each, kg
    m^2 and 1 / kg m^2.

    M, with the drives' reflected inertia, is the closed form's block-diagonal mass terms
    (models/batch/scalar.py's ``mass_and_bias``, as models/batch/arm.ArmDynamics; equal to
    the Drake plant to 1e-9), every design's poses in one compiled pass; M_y^-1 = B^T
    M^-1 B, M^-1 by scalar.py's block-diagonal ``solve`` of the unit vectors.
    """
    poses = _c(poses)
    inputs = _workspace_inputs(designs, payloads_kg)
    out = (np.empty((*poses.shape, 3)), np.empty((*poses.shape, 3)))
    _workspace_kernel(*inputs, poses, *out)
    return out


def _workspace_inputs(designs: list, payloads_kg) -> tuple:
    """The workspace kernels' (coefficients (r, 12), B^-1, B^T (r, 3, 3)) of several
    designs, design i carrying ``payloads_kg[i]``."""
    from models.batch.arm import ArmDynamics

    arms = [ArmDynamics.of(d, payload_kg=m) for d, m in zip(designs, payloads_kg)]
    coef = _c([a.coefficients() for a in arms])
    b = np.stack([actuation_matrix(d.elbow_actuation) for d in designs])
    return coef, _c(np.linalg.inv(b)), _c(np.swapaxes(b, -1, -2))


@called
def _block_into(m11, m22, m23, m33, out):
    """The symmetric block-diagonal M (waist | shoulder, elbow) from its terms into out
    (3, 3)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = 0.0
    out[0, 0], out[1, 1], out[2, 2] = m11, m22, m33
    out[1, 2], out[2, 1] = m23, m23


@called
def _sandwich(left, x, lx, out):
    """left x left^T (3, 3) into out: (left x) into the scratch lx first, then times
    left^T."""
    for i in range(3):
        for k in range(3):
            lx[i, k] = left[i, 0] * x[0, k] + left[i, 1] * x[1, k] + left[i, 2] * x[2, k]
    for i in range(3):
        for k in range(3):
            out[i, k] = lx[i, 0] * left[k, 0] + lx[i, 1] * left[k, 1] + lx[i, 2] * left[k, 2]


@inlined
def _pose_inertias(c, t2, t3, b_inv, b_t, m, m_inv, scratch, m_y, m_y_inv):
    """At pose (theta2, theta3) = (t2, t3): M_y = B^-1 M B^-T into m_y and M_y^-1 = B^T
    M^-1 B into m_y_inv (3, 3) each, M the closed form's at rest (coefficients ``c``);
    m, m_inv and scratch (3, 3) are work space."""
    s2, c2, s3, c3 = np.sin(t2), np.cos(t2), np.sin(t3), np.cos(t3)
    _trig_inertias(c, s2, c2, s3, c3, b_inv, b_t, m, m_inv, scratch, m_y, m_y_inv)


@kernel
def _pose_trig(poses, out):
    """sin, cos of theta2 and of theta3 at every pose k of grid g (poses (g, n, 3)) into
    out[g, k] (4,), as ``_pose_inertias`` takes them."""
    for g in range(poses.shape[0]):
        for k in range(poses.shape[1]):
            t2, t3 = poses[g, k, 1], poses[g, k, 2]
            out[g, k, 0], out[g, k, 1] = np.sin(t2), np.cos(t2)
            out[g, k, 2], out[g, k, 3] = np.sin(t3), np.cos(t3)


@inlined
def _trig_inertias(c, s2, c2, s3, c3, b_inv, b_t, m, m_inv, scratch, m_y, m_y_inv):
    """``_pose_inertias`` at the pose of sines and cosines s2, c2 (theta2), s3, c3
    (theta3)."""
    t = _mass_and_bias(c, s2, c2, s3, c3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    _block_into(t[0], t[1], t[2], t[3], m)
    for j in range(3):  # column j of M^-1: M^-1 e_j
        e = (1.0 if j == 0 else 0.0, 1.0 if j == 1 else 0.0, 1.0 if j == 2 else 0.0)
        x = _solve(t[0], t[1], t[2], t[3], e[0], e[1], e[2])
        m_inv[0, j], m_inv[1, j], m_inv[2, j] = x[0], x[1], x[2]
    _sandwich(b_inv, m, scratch, m_y)
    _sandwich(b_t, m_inv, scratch, m_y_inv)


@kernel
def _workspace_kernel(coef, b_inv, b_t, poses, m_y, m_y_inv):
    """At pose k of run r (poses (r, n, 3)): M_y = B^-1 M B^-T into m_y[r, k] and M_y^-1
    = B^T M^-1 B into m_y_inv[r, k], M the closed form's at rest (``coef`` (r, 12))."""
    m, m_inv, scratch = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for r in range(poses.shape[0]):
        for k in range(poses.shape[1]):
            t2, t3 = poses[r, k, 1], poses[r, k, 2]
            _pose_inertias(
                coef[r], t2, t3, b_inv[r], b_t[r], m, m_inv, scratch, m_y[r, k], m_y_inv[r, k]
            )


@kernel
def _figures_kernel(coef, b_inv, b_t, trig, grid_of, pair_max, diagonal, residual, work):
    """``_workspace_kernel``'s M_y and M_y^-1 at pose k of run r reduced to what the
    workspace's metrics read, into pair_max[r, k] the largest coupling index |M_ij| /
    sqrt(M_ii M_jj) over the pairs (``coupling_indices``' arithmetic), diagonal[r, k] the
    M_y,jj (3,) and residual[r, k] the M_y,jj (M_y^-1)_jj - 1 (3,); run r's poses are
    those of grid grid_of[r], given by their ``_pose_trig`` (g, n, 4), which the runs
    sharing a grid share; ``work`` (5, 3, 3) is scratch."""
    # Every array borrowed (models/batch/loop.py's ``_borrowed``: arguments, alive for the
    # call): the views the pose loop binds count no references (an atomic add each).
    work = _borrowed(work)
    m, m_inv, scratch, m_y, m_y_inv = work[0], work[1], work[2], work[3], work[4]
    coef, b_inv, b_t, trig = _borrowed(coef), _borrowed(b_inv), _borrowed(b_t), _borrowed(trig)
    pair_max, diagonal, residual = _borrowed(pair_max), _borrowed(diagonal), _borrowed(residual)
    for r in range(pair_max.shape[0]):
        cr, bir, btr, x = coef[r], b_inv[r], b_t[r], trig[grid_of[r]]
        for k in range(pair_max.shape[1]):
            s2, c2, s3, c3 = x[k, 0], x[k, 1], x[k, 2], x[k, 3]
            _trig_inertias(cr, s2, c2, s3, c3, bir, btr, m, m_inv, scratch, m_y, m_y_inv)
            d0, d1, d2 = np.sqrt(m_y[0, 0]), np.sqrt(m_y[1, 1]), np.sqrt(m_y[2, 2])
            a = np.abs(m_y[0, 1]) / (d0 * d1)
            b = np.abs(m_y[0, 2]) / (d0 * d2)
            c = np.abs(m_y[1, 2]) / (d1 * d2)
            pair_max[r, k] = max(max(a, b), c)
            for j in range(3):
                diagonal[r, k, j] = m_y[j, j]
                residual[r, k, j] = m_y[j, j] * m_y_inv[j, j] - 1.0


def actuated_inertias(ev: Evaluation, run) -> np.ndarray:
    """``actuated_inertia`` at every workspace pose of the arm ``run`` simulated, carrying
    its payload (cached per payload and arm)."""
    return workspace_inertias([(ev, run)])[0][0]


def workspace_inertias(pairs) -> tuple[np.ndarray, np.ndarray]:
    """(M_y, its inverse), (r, n^2, 3, 3) each, over the workspace grid of every (evaluation,
    run) of a batch, of the arm each run simulated carrying its payload, in one stacked
    call; kg m^2 and 1 / kg m^2.  Shared by the batch's coupling metrics (``batch_cached``),
    and a single run's kept in its evaluation's cache (per payload and arm)."""

    def compute(pairs):
        arms = [ev.run_design(run) for ev, run in pairs]
        poses = np.stack([workspace_poses(ev, run) for ev, run in pairs])
        return actuated_inertias_of(arms, poses, [run.payload_kg for _, run in pairs])

    if len(pairs) == 1:
        ev, run = pairs[0]
        return ev.cached(("workspace_inertias", *ev.run_key(run)), lambda: compute(pairs))
    return batch_cached("workspace_inertias", pairs, compute)


def _distinct_poses(pairs) -> tuple[np.ndarray, np.ndarray]:
    """The distinct ``workspace_poses`` grids (joint ranges and size) of the (evaluation,
    run) pairs of a batch, (g, n^2, 3), each built once, and each pair's grid (r,)."""
    grids: dict[tuple, int] = {}
    out, grid_of = [], []
    for ev, run in pairs:
        d, n = ev.run_design(run).drives, ev.settings.workspace_grid
        key = (d.shoulder.position_min_rad, d.shoulder.position_max_rad)
        key += (d.elbow.position_min_rad, d.elbow.position_max_rad, n)
        if key not in grids:
            grids[key] = len(out)
            out.append(workspace_poses(ev, run))
        grid_of.append(grids[key])
    return np.stack(out), np.array(grid_of, np.int64)


def workspace_figures(pairs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Over the workspace grid of every (evaluation, run) of a batch, of the arm each run
    simulated carrying its payload: the largest pairwise coupling index (r, n^2), M_y's
    diagonal (r, n^2, 3) (kg m^2) and M_y,jj (M_y^-1)_jj - 1 (r, n^2, 3), in one compiled
    pass that keeps no M_y (``_figures_kernel``; shared by the batch's coupling metrics,
    ``batch_cached``)."""

    def compute(pairs):
        poses, grid_of = _distinct_poses(pairs)
        trig = np.empty((*poses.shape[:2], 4))
        _pose_trig(_c(poses), trig)  # each grid's sines and cosines once, not once per run
        arms = [ev.run_design(run) for ev, run in pairs]
        inputs = _workspace_inputs(arms, [run.payload_kg for _, run in pairs])
        shape = (len(pairs), poses.shape[1])
        out = (np.empty(shape), np.empty((*shape, 3)), np.empty((*shape, 3)))
        _figures_kernel(*inputs, trig, grid_of, *out, np.empty((5, 3, 3)))
        return out

    if len(pairs) == 1:
        ev, run = pairs[0]
        return ev.cached(("workspace_figures", *ev.run_key(run)), lambda: compute(pairs))
    return batch_cached("workspace_figures", pairs, compute)


def coupling_indices(m: np.ndarray) -> np.ndarray:
    """|M_ij| / sqrt(M_ii M_jj) for the pairs (1,2), (1,3), (2,3): m (..., 3, 3) gives
    (..., 3)."""
    d = np.sqrt(np.einsum("...ii->...i", m))
    pairs = [(0, 1), (0, 2), (1, 2)]
    return np.stack([np.abs(m[..., i, j]) / (d[..., i] * d[..., j]) for i, j in pairs], -1)


def _per_run(values: np.ndarray) -> list[float]:
    return [float(v) for v in values]


@batched_run_metric("coupling_index_max", unit="", planless=True)
def coupling_index_max(pairs) -> list[float]:
    """max over the workspace and the joint pairs of |M_ij| / sqrt(M_ii M_jj), actuated
    coordinates (dimensionless; 0: no inertial coupling, 1: rigidly coupled)."""
    return _per_run(workspace_figures(pairs)[0].max(axis=1))


@batched_run_metric("coupling_index_mean", unit="", planless=True)
def coupling_index_mean(pairs) -> list[float]:
    """Mean over the workspace of the largest pairwise |M_ij| / sqrt(M_ii M_jj) (dimensionless)."""
    return _per_run(workspace_figures(pairs)[0].mean(axis=1))


def inertia_variation(pairs, joint: int) -> list[float]:
    """(max - min) / mean of the diagonal term M_y,jj over the workspace, per run
    (dimensionless)."""
    m = workspace_figures(pairs)[1][..., joint]
    return _per_run((m.max(axis=1) - m.min(axis=1)) / m.mean(axis=1))


def decoupling_residual(pairs, joint: int) -> list[float]:
    """max over the workspace of M_jj (M^-1)_jj - 1, per run (dimensionless; 0 when
    decoupled)."""
    return _per_run(workspace_figures(pairs)[2][..., joint].max(axis=1))


for _j, _name in enumerate(JOINT_NAMES):
    add_batched_run_metric(
        f"inertia_variation_{_name}",
        lambda pairs, j=_j: inertia_variation(pairs, j),
        f"(max - min) / mean over the workspace of the {_name} diagonal term of the actuated "
        "inertia M_y (dimensionless; 0: constant, as eqs. 14-15 with c3 = 0).",
        unit="",
        planless=True,
    )
    add_batched_run_metric(
        f"decoupling_residual_{_name}",
        lambda pairs, j=_j: decoupling_residual(pairs, j),
        f"max over the workspace of M_ii (M^-1)_ii - 1 for the {_name} actuated coordinate "
        "(dimensionless; exactly 0 when it is inertially decoupled from the others).",
        unit="",
        planless=True,
    )


@batched_run_metric("velocity_coupling_ratio", unit="")
def velocity_coupling_ratio(pairs) -> list[float | None]:
    """RMS over the task of |C(q, v) v| over the RMS of |M(q) vdot|, along the logged
    closed-loop motion, joint coordinates (dimensionless): the weight of the Coriolis and
    centrifugal torques against the inertial ones."""
    return _split(pairs, _folded_velocity_ratio, _velocity_ratios)


def _folded_velocity_ratio(summary) -> float | None:
    """velocity_coupling_ratio from the compiled loop's sums over the log's samples."""
    n, (cv, ma) = summary.samples, summary.coupling_sums
    return None if n < 3 else float(np.sqrt(cv / n) / max(np.sqrt(ma / n), 1e-300))


def _velocity_ratios(pairs) -> list[float | None]:
    """velocity_coupling_ratio of logged runs, along their logs (vdot: np.gradient of the
    logged v)."""
    out: list[float | None] = []
    for (_, run), (cv, _, m) in zip(pairs, run_motions(pairs)):
        if len(run.t_s) < 3:
            out.append(None)
            continue
        accel = np.gradient(run.v_rad_per_s, run.t_s, axis=0)
        ma = np.einsum("nij,nj->ni", m, accel)
        rms_cv = np.sqrt(np.mean(np.sum(np.square(cv), 1)))
        rms_ma = np.sqrt(np.mean(np.sum(np.square(ma), 1)))
        out.append(float(rms_cv / max(rms_ma, 1e-300)))
    return out


def _split(pairs, folded, logged) -> list:
    """Per (evaluation, run) of a batch, ``folded(summary)`` of a run the compiled loop
    summarised at its log's samples (models/run_summary.LogSummary), else ``logged`` over
    the other runs together (their logs read); in order."""
    out: list = [None] * len(pairs)
    rest = []
    for k, (_, run) in enumerate(pairs):
        found = log_summary(run)
        if found is None:
            rest.append(k)
        else:
            out[k] = folded(found)
    for k, value in zip(rest, logged([pairs[k] for k in rest]) if rest else ()):
        out[k] = value
    return out


#: Samples of the runs whose motion terms one stacked call computes (``run_motions``): it
#: bounds the call's arrays (about 200 bytes a sample) for a batch of long closed-loop logs.
MOTION_CHUNK_SAMPLES = 50_000


def run_motions(pairs) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per (evaluation, run) of a batch, along the run's logged motion of the arm it
    simulated: (C(q, v) v, C(q, v') v' with v' = v but theta1' = 0, both (n, 3) in N m;
    M(q) (n, 3, 3) in kg m^2, drives' reflected inertia included), all runs in one stacked
    closed-form call (shared by the velocity and waist-rate coupling, ``batch_cached``; a
    single run's kept in its evaluation's cache)."""

    def compute(pairs):
        out, start = [], 0
        while start < len(pairs):  # chunks of at most MOTION_CHUNK_SAMPLES (a run whole)
            stop, rows = start + 1, len(pairs[start][1].t_s)
            while stop < len(pairs) and rows + len(pairs[stop][1].t_s) <= MOTION_CHUNK_SAMPLES:
                rows += len(pairs[stop][1].t_s)
                stop += 1
            out += stacked(pairs[start:stop])
            start = stop
        return out

    def stacked(pairs):
        runs = [run for _, run in pairs]
        q, v = (_c(np.concatenate([getattr(r, k) for r in runs])) for k in ("q_rad", "v_rad_per_s"))
        counts = [len(r.t_s) for r in runs]
        out = (np.empty_like(q), np.empty_like(q), np.empty((len(q), 3, 3)))
        run_of = np.repeat(np.arange(len(runs)), counts)
        _motion_kernel(_inertial_coefficients(pairs), run_of, q, v, *out)
        edges = np.cumsum(counts)[:-1]
        return list(zip(*(np.split(x, edges) for x in out)))

    if len(pairs) == 1:
        ev, run = pairs[0]
        return ev.cached(("run_motions", *ev.run_key(run)), lambda: compute(pairs))
    return batch_cached("run_motions", pairs, compute)


def _inertial_coefficients(pairs) -> np.ndarray:
    """Per (evaluation, run) the closed form's coefficients (runs, 12) of the arm it
    simulated carrying its payload (models/batch/arm.ArmDynamics), gravity's zeroed: its
    bias at rest-free friction is then C(q, v) v alone."""
    from models.batch.arm import ArmDynamics

    arms = [ArmDynamics.of(ev.run_design(run), payload_kg=run.payload_kg) for ev, run in pairs]
    coef = np.array([a.coefficients() for a in arms], float)
    coef[:, [scalar.COEFFICIENTS.index("g_c2"), scalar.COEFFICIENTS.index("g_sp")]] = 0.0
    return _c(coef)


def _c(x) -> np.ndarray:
    return np.ascontiguousarray(x, float)


@kernel
def _motion_kernel(coef, run_of, q, v, cv, cv_still, m):
    """Sample s of run run_of[s] (q, v (N, 3)): C(q, v) v into cv, C(q, v') v' (v' = v with
    theta1' = 0) into cv_still, both (N, 3), and M(q) with the drives' reflected inertia
    into m (N, 3, 3): models/batch/scalar.py's ``mass_and_bias`` without gravity (``coef``,
    ``_inertial_coefficients``) or friction."""
    for s in range(q.shape[0]):
        c = coef[run_of[s]]
        s2, c2, s3, c3 = np.sin(q[s, 1]), np.cos(q[s, 1]), np.sin(q[s, 2]), np.cos(q[s, 2])
        w1, w2, w3 = v[s, 0], v[s, 1], v[s, 2]
        m11, m22, m23, m33, h1, h2, h3 = _mass_and_bias(
            c, s2, c2, s3, c3, w1, w2, w3, 0.0, 0.0, 0.0
        )
        g = _mass_and_bias(c, s2, c2, s3, c3, 0.0, w2, w3, 0.0, 0.0, 0.0)
        cv[s, 0], cv[s, 1], cv[s, 2] = h1, h2, h3
        cv_still[s, 0], cv_still[s, 1], cv_still[s, 2] = g[4], g[5], g[6]
        _block_into(m11, m22, m23, m33, m[s])


def arm_accelerations(run) -> np.ndarray:
    """vdot along the run (n, 3), rad/s^2: the reference's own for a perfect-tracking run
    (its state is the reference), the time derivative of the logged v for a closed loop."""
    if run.fidelity == "perfect_tracking":
        return run.a_ref_rad_per_s2
    return np.gradient(run.v_rad_per_s, run.t_s, axis=0)


def waist_velocity_torques_N_m(ev: Evaluation, run) -> tuple[np.ndarray, np.ndarray]:
    """(delta, inertial), each (n, 3) in the drives' coordinates u = B^-1 tau; N m:
    ``waist_velocity_torques`` of the one run."""
    return waist_velocity_torques([(ev, run)])[0]


def waist_velocity_torques(pairs) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per (evaluation, run) of a batch: (delta, inertial), each (n, 3) in the drives'
    coordinates u = B^-1 tau; N m.

    delta = B^-1 (C(q, v) v - C(q, v') v'), v' = v with theta1' = 0: the torques the
    waist's rate puts on the arm's drives.  In the closed form (eqs. 2-3 as corrected in
    models/paper.py, Appendix B) they are the centrifugal terms -1/2 dM11/dtheta2 theta1'^2
    and -1/2 dM11/dtheta3 theta1'^2, which stay at c3 = 0 (-theta1'^2 I3 sin phi cos phi
    and more).  inertial = B^-1 M(q) vdot, drives' reflected inertia included."""
    out = []
    for (ev, run), (cv, cv_still, m) in zip(pairs, run_motions(pairs)):
        inertial = np.einsum("nij,nj->ni", m, arm_accelerations(run))
        b_inv_t = np.linalg.inv(actuation_matrix(ev.run_design(run).elbow_actuation)).T
        out.append(((cv - cv_still) @ b_inv_t, inertial @ b_inv_t))
    return out


@batched_run_metric("waist_velocity_torque_max_N_m", unit="N m")
def waist_velocity_torque_max_N_m(pairs) -> list[float]:
    """max over the task and the shoulder and elbow drives of |delta|, the torque the
    waist's rate theta1' puts on them: delta = B^-1 (C(q, v) v - C(q, v') v'), v' = v with
    theta1' = 0 (N m; the -1/2 dM11/dtheta theta1'^2 terms of eqs. 2-3; 0 when the waist is
    still).  Inertial coupling (coupling_index_*) is blind to it: it stays at c3 = 0."""
    return [float(num) for num, _ in waist_velocity_peaks(pairs)]


def waist_velocity_peaks(pairs) -> list[tuple[float, float]]:
    """Per (evaluation, run) of a batch: the peaks over the task and the shoulder and elbow
    drives of |delta| and of |inertial| (``waist_velocity_torques``), N m."""

    def logged(pairs):
        return [
            (np.abs(delta[:, 1:]).max(), np.abs(inertial[:, 1:]).max())
            for delta, inertial in waist_velocity_torques(pairs)
        ]

    return _split(pairs, lambda s: (s.waist_torque_max_N_m, s.waist_inertial_max_N_m), logged)


@batched_run_metric("waist_velocity_coupling_max", unit="")
def waist_velocity_coupling_max(pairs) -> list[float]:
    """max over the task and the shoulder and elbow drives of |delta| over the max over
    the task and those drives of |(B^-1 M vdot)|: the waist-rate torques against the arm's
    own inertial torques (dimensionless; pooled over the two drives so that a drive that
    barely accelerates does not blow it up).  delta as waist_velocity_torque_max_N_m; vdot
    is the reference's for a perfect-tracking run, d/dt of the logged v in closed loop.
    Exactly 0 when the waist is still; inf when only the waist moves (no arm inertial
    torque to compare with)."""
    return [_ratio(num, den) for num, den in waist_velocity_peaks(pairs)]


def _ratio(num: float, den: float) -> float:
    """max |delta| / max |inertial| over the shoulder and elbow drives (0 when delta is)."""
    num, den = float(num), float(den)
    if num == 0.0:
        return 0.0
    return num / den if den > 0.0 else float("inf")
