"""Perfect tracking's per-sample arithmetic compiled: one numba pass over every run's samples.

A perfect-tracking run (models/perfect_tracking.py) follows its reference exactly, so each
sample's joint torques are the true arm's inverse dynamics there and its motor torques
u = B^-1 tau.  This kernel computes, for a batch of runs (each with its own design and
payload, reading its trajectory's samples), at every sample:

* the joint torques M a + C v + G + friction through models/batch/scalar.py's
  ``mass_and_bias`` and ``inverse`` (the closed form with the drives, as the batch
  engine's ``ArmDynamics``; equal to models/closed_form.py to 1e-9), and u = B^-1 tau;
* the tool point (scalar.py's ``tool_offset``, as models/kinematics.tool_position);
* the joint reactions, models/reactions.py's ``reactions_at`` at the reference's
  acceleration;
* the run's peaks (models/batch/peaks.py's columns, loop.py's ``_peaks``) and its
  RunSummary accumulators (models/run_summary.py's columns, loop.py's ``fold_series`` and
  ``fold_reaction_peaks``), the very folds of the compiled closed loop, so the metrics
  read them as they read a closed loop's, not its series;
* its log summary (models/batch/log_summary.py's ``fold_tracked_sample``): its series is
  its log, so every sample is folded as the closed loop folds its log's samples (drive
  speeds and the first break of a limit, the payload's deflection, the coupling along the
  motion, the reference's peaks and work).

Every formula is one of those modules'; this one only walks the samples.  Compiled on
first use and cached beside this file.
"""

from __future__ import annotations

import numpy as np
from numba import types
from numba.np.linalg import _LAPACK

from models.batch import scalar
from models.batch.compiled import called, inlined, kernel, unreferenced_kernel
from models.batch.kernel import _mass_and_bias, joint_frictions
from models.batch.log_summary import fold_tracked_sample
from models.batch.loop import _borrowed, _gravity, _peaks, fold_reaction_peaks, fold_series
from models.batch.reaction_kernel import _G, _L1, _L2, packed_bodies
from models.reactions import reactions_at

_inverse = inlined(scalar.inverse)
_tool_offset = inlined(scalar.tool_offset)

#: Columns of a run's geometry (``tracking_kernel``'s ``lengths``): l1, l2, l3 and the
#: shoulder height h (m).
L1, L2, L3, HEIGHT, LENGTHS = 0, 1, 2, 3, 4


#: Columns of the samples' trigonometry (``trig``): cos and sin of theta1, sin and cos of
#: theta2 and theta3, and sin and cos of phi = theta2 + theta3.
C1, S1, S2, C2, S3, C3, SP, CP, TRIG = 0, 1, 2, 3, 4, 5, 6, 7, 8


def trig(q: np.ndarray) -> np.ndarray:
    """The trigonometry (n, TRIG) of poses q (n, 3) (rad), which every run of a trajectory
    shares."""
    phi = q[:, 1] + q[:, 2]
    columns = (np.cos(q[:, 0]), np.sin(q[:, 0]), np.sin(q[:, 1]), np.cos(q[:, 1]))
    columns += (np.sin(q[:, 2]), np.cos(q[:, 2]), np.sin(phi), np.cos(phi))
    return np.ascontiguousarray(np.stack(columns, 1))


@unreferenced_kernel
def tracking_kernel(
    spans, plant, envelope, samples, out, tolerance, log
):  # long: one sample's quantities, in order
    """Every run's samples: run r reads samples spans[r, 0] to spans[r, 0] + spans[r, 1]
    of ``samples`` = (t (N,), q, v, a (N, 3), their ``trig`` (N, TRIG)) and writes its
    rows spans[r, 2] onward of ``out`` = (tau, u, tool (M, 3), forces, moments (M, 3, 3)
    or (0, 3, 3) to keep no reaction series,
    peaks (runs, peaks.COLUMNS), accumulators (runs, run_summary.WIDTH), the latter two
    at their initial values).  ``plant`` = (coef (runs, 12), friction (runs, 9) as
    models/batch/kernel.packed gives them, B, B^-1 (runs, 3, 3), lengths (runs,
    LENGTHS), packed bodies (runs, reaction_kernel.WIDTH)); ``envelope`` = (limit /
    corner / slope rows (runs, 3, 3), whether any is active); ``tolerance`` within_limits'
    (models/drive_limits.LIMIT_TOLERANCE); ``log`` = (speed limits (runs, 3), deflection
    constants (runs, log_summary.DEFLECTION_WIDTH), the coefficients with gravity's zeroed
    (runs, 12), 1.0 where a run's time steps are all equal (runs,)), what
    ``fold_tracked_sample`` reads.  The tool error is 0: the run is its reference."""
    # Every array borrowed (loop.py's ``_borrowed``): the views the loop takes of them
    # count no references, which would otherwise cost an atomic add at each binding.
    coef, friction, B = _borrowed(plant[0]), _borrowed(plant[1]), _borrowed(plant[2])
    B_inv, lengths, bodies = _borrowed(plant[3]), _borrowed(plant[4]), _borrowed(plant[5])
    env, active, spans = _borrowed(envelope[0]), envelope[1], _borrowed(spans)
    t, v, a = _borrowed(samples[0]), _borrowed(samples[2]), _borrowed(samples[3])
    tr, tau, u = _borrowed(samples[4]), _borrowed(out[0]), _borrowed(out[1])
    tool, forces, moments = _borrowed(out[2]), _borrowed(out[3]), _borrowed(out[4])
    peaks, acc, speed = _borrowed(out[5]), _borrowed(out[6]), _borrowed(log[0])
    deflect, still, uniform = _borrowed(log[1]), _borrowed(log[2]), _borrowed(log[3])
    for r in range(spans.shape[0]):
        cr, fr, Br, Bi, lr, p = coef[r], friction[r], B[r], B_inv[r], lengths[r], bodies[r]
        run = (Br, Bi, env[r], active, speed[r], deflect[r], still[r], uniform[r] != 0.0)
        body = packed_bodies(p)
        g = (p[_G], p[_G + 1], p[_G + 2])
        for k in range(spans[r, 1]):
            s, o = spans[r, 0] + k, spans[r, 2] + k
            vs, acs, x = v[s], a[s], tr[s]
            c1, s1, s2, c2, s3, c3 = x[C1], x[S1], x[S2], x[C2], x[S3], x[C3]
            w1, w2, w3 = vs[0], vs[1], vs[2]
            f1, f2, f3 = joint_frictions(fr, w1, w2, w3)
            m11, m22, m23, m33, h1, h2, h3 = _mass_and_bias(
                cr, s2, c2, s3, c3, w1, w2, w3, f1, f2, f3
            )
            t1, t2, t3 = _inverse(m11, m22, m23, m33, h1, h2, h3, acs[0], acs[1], acs[2])
            tau[o, 0], tau[o, 1], tau[o, 2] = t1, t2, t3
            for i in range(3):
                u[o, i] = Bi[i, 0] * t1 + Bi[i, 1] * t2 + Bi[i, 2] * t3
            x0, y0, z0 = _tool_offset(lr[L1], lr[L2], lr[L3], c1, s1, c2, s2, x[SP], x[CP])
            tool[o, 0], tool[o, 1], tool[o, 2] = x0, y0, lr[HEIGHT] + z0
            joints = reactions_at(
                body,
                p[_L1],
                p[_L2],
                g,
                (c1, s1, c2, s2, c3, s3),
                (w1, w2, w3),
                (acs[0], acs[1], acs[2]),
            )
            for j in range(3 if forces.shape[0] else 0):  # none: no reaction series
                f, m = joints[j]
                for i in range(3):
                    forces[o, j, i] = f[i]
                    moments[o, j, i] = m[i]
            _peaks(u[o], vs, Br, peaks[r])
            fold_series(acc[r], u[o], vs, Br, env[r], active, 0.0, t[s], tolerance)
            fold_reaction_peaks(acc[r], joints)
            fold_tracked_sample(acc[r], k, spans[r, 1], s, (t, v, a), x, u[o], run, tolerance)


#: Newton iterations of the rest-pose solve (``rest_poses_of_models``) before it gives up.
REST_ITERATIONS = 30


@called
def _rest_residual(coef, table, r, kp, B, B_inv, q_ref, q, looked_up, out):
    """r(q) = Kp B^T (q_ref - q) + B^-1 G_db(q) - B^-1 G_true(q) (N m, motor torques) into
    ``out``: G_db the gravity table of model r looked up as the closed loop does (loop.py's
    ``_gravity``), G_true the true arm's closed form at rest (``coef``, scalar.py's
    ``mass_and_bias``)."""
    s2, c2, s3, c3 = np.sin(q[1]), np.cos(q[1]), np.sin(q[2]), np.cos(q[2])
    g = _mass_and_bias(coef, s2, c2, s3, c3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    _gravity(table, r, q, looked_up)
    for i in range(3):
        e = (q_ref[0] - q[0]) * B[0, i] + (q_ref[1] - q[1]) * B[1, i] + (q_ref[2] - q[2]) * B[2, i]
        db = looked_up[0] * B_inv[i, 0] + looked_up[1] * B_inv[i, 1] + looked_up[2] * B_inv[i, 2]
        true = g[4] * B_inv[i, 0] + g[5] * B_inv[i, 1] + g[6] * B_inv[i, 2]
        out[i] = (kp[i] * e + db) - true


#: LAPACK's dgesv as numba's ``np.linalg.solve`` calls it (numba's C helper, which calls
#: scipy's LAPACK), called here directly: ``np.linalg.solve`` copies its right-hand side
#: by slice assignment, whose shape-mismatch message (numba's f-string of both shapes)
#: compiles numba's string machinery, most of this kernel's cold compile.  The same
#: routine on the same arguments gives the same solution to the bit.
_XGESV = _LAPACK().numba_xgesv(types.float64)
_DOUBLE = ord("d")  # LAPACK's kind: float64


@kernel  # a test calls it
def _solve(jac_t, r, pivots, step):
    """step = J^-1 r for the 3 x 3 Jacobian J given transposed (``jac_t[i, m]`` =
    J[m, i]: J in LAPACK's column order), which dgesv overwrites with its LU factors;
    ``pivots`` (3,) int32 its workspace.  Raises numpy's LinAlgError as np.linalg.solve
    does, for a non-finite system or a singular J."""
    for i in range(3):
        step[i] = r[i]
        for m in range(3):
            if not np.isfinite(jac_t[i, m]):
                raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
        if not np.isfinite(r[i]):
            raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
    if _XGESV(_DOUBLE, 3, 1, jac_t.ctypes, 3, pivots.ctypes, step.ctypes, 3) != 0:
        raise np.linalg.LinAlgError("Matrix is singular to machine precision.")


@kernel
def rest_poses_of_models(coef, table, model, kp, B, B_inv, q_ref, h, tol, q):
    """The PD servo's rest pose of each set-point q_ref[s] (k, 3) into q (k, 3), for
    set-points of several models: set-point s is model model[s]'s (its gravity table, run
    model[s] of ``table``, gains kp, B, B^-1 (models, 3), (models, 3, 3) and tolerance tol
    (models,)), its true arm's coefficients coef[s].  Newton on ``_rest_residual`` from
    q_ref, with the central-difference Jacobian of step h (rad), until max |r| < tol[model]
    (N m); False if a set-point takes over REST_ITERATIONS.  Vectors are copied element by
    element: a slice assignment compiles numba's shape-mismatch message (``_solve``)."""
    r, plus, minus, x, looked_up = np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    jac_t, pivots, step = np.empty((3, 3)), np.empty(3, np.int32), np.empty(3)
    converged = True
    for s in range(q_ref.shape[0]):
        qs, c, j = q[s], coef[s], model[s]
        kj, bj, bij = kp[j], B[j], B_inv[j]
        for i in range(3):
            qs[i] = q_ref[s, i]
        done = False
        for _ in range(REST_ITERATIONS):
            _rest_residual(c, table, j, kj, bj, bij, q_ref[s], qs, looked_up, r)
            if max(abs(r[0]), abs(r[1]), abs(r[2])) < tol[j]:
                done = True
                break
            for i in range(3):
                for m in range(3):
                    x[m] = qs[m]
                x[i] = qs[i] + h
                _rest_residual(c, table, j, kj, bj, bij, q_ref[s], x, looked_up, plus)
                x[i] = qs[i] + -h
                _rest_residual(c, table, j, kj, bj, bij, q_ref[s], x, looked_up, minus)
                for m in range(3):
                    jac_t[i, m] = (plus[m] - minus[m]) / (2 * h)
            _solve(jac_t, r, pivots, step)
            for i in range(3):
                qs[i] = qs[i] - step[i]
        converged = converged and done
    return converged
