"""The joint reactions of logged samples, compiled: models/reactions.py's Newton-Euler pass
(``reactions_at``, the same source numpy runs) at the acceleration Drake's reaction output
sees, the plant's forward dynamics (models/batch/kernel.py's) under the input B u clamped at
the effort limits, one sample at a time over many runs' logs.

Compiled on first use and cached beside this file.
"""

from __future__ import annotations

import numpy as np

from models.batch.compiled import called, inlined, kernel, runtime
from models.batch.kernel import _rates_at
from models.reactions import add_parts, payload_parts, reactions_at, unloaded_parts

#: Columns of a run's packed bodies (``pack``): per body its mass, first moment (3) and
#: inertia (9, row-major), then l1, l2 (m) and gravity (3, m/s^2).
_BODY, _L1, _L2, _G, WIDTH = 13, 39, 40, 41, 44


def pack(runs) -> np.ndarray:
    """Each (design, payload kg) of ``runs`` as the row (runs, WIDTH) of its bodies
    (models/reactions.py's ``ArmBodies.of``), in plain floats: the unloaded bodies built
    once per design object (a design's payload cases share them)."""
    unloaded: dict[int, tuple] = {}
    rows = []
    for design, payload_kg in runs:
        if id(design) not in unloaded:
            unloaded[id(design)] = unloaded_parts(design)
        link1, link2, link3 = unloaded[id(design)]
        row: list[float] = []
        for m, mc, inertia in (link1, link2, add_parts(link3, payload_parts(design, payload_kg))):
            row += [m, *mc, *inertia]
        row += [design.waist.shoulder_offset_m, design.link2.length_m]
        row += [0.0, 0.0, -design.gravity_m_per_s2]  # ArmBodies.gravity_m_per_s2
        rows.append(row)
    return np.array(rows, float).reshape(len(rows), WIDTH)


@called
def _body(p, o):
    """The body packed at p[o:o + 13] as reactions_at reads it: (m, mc, inertia)."""
    mc = (p[o + 1], p[o + 2], p[o + 3])
    inertia = (
        p[o + 4], p[o + 5], p[o + 6], p[o + 7], p[o + 8], p[o + 9], p[o + 10], p[o + 11], p[o + 12]
    )  # fmt: skip
    return p[o], mc, inertia


@inlined
def packed_bodies(p):
    """The three bodies packed in p (WIDTH,), each ``_body`` (its offset a run-time value,
    so that ``_body`` compiles once)."""
    return _body(p, runtime(0)), _body(p, runtime(_BODY)), _body(p, 2 * _BODY)


@called
def sample_reactions(p, coef, friction, B, limit, q, v, u, tau):
    """The joint reactions of one sample (state q, v, held motor torque u) of a run with
    packed bodies p (WIDTH,), plant ``coef``, ``friction``, B (3, 3) and effort limits
    (3,): ((force, moment) per joint), triples in the child's frame; tau (3,) is
    scratch."""
    trig = (np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1]), np.cos(q[2]), np.sin(q[2]))
    return reactions_of_pose(p, coef, friction, B, limit, trig, v, u, tau)


@inlined
def reactions_of_pose(p, coef, friction, B, limit, trig, v, u, tau):
    """``sample_reactions`` given the pose's (cos, sin) of theta1, theta2, theta3
    (``trig``), which the compiled loop's sample has already taken; tau (3,) is
    scratch."""
    for i in range(3):
        t = B[i, 0] * u[0] + B[i, 1] * u[1] + B[i, 2] * u[2]
        tau[i] = min(max(t, -limit[i]), limit[i])
    c2, s2, c3, s3 = trig[2], trig[3], trig[4], trig[5]
    vdot, _ = _rates_at(coef, friction, s2, c2, s3, c3, v[0], v[1], v[2], tau[0], tau[1], tau[2])
    return reactions_at(
        packed_bodies(p),
        p[_L1],
        p[_L2],
        (p[_G], p[_G + 1], p[_G + 2]),
        trig,
        (v[0], v[1], v[2]),
        vdot,
    )


@kernel
def reactions_kernel(bodies, coef, friction, B, limit, run_of, q, v, u, forces, moments):
    """Sample s of run run_of[s] (logged q, v, held u, (N, 3) each) into forces and
    moments (N, 3, 3) (joint, component in the child's frame); per run: ``bodies`` (runs,
    WIDTH), the plant's ``coef`` and ``friction`` (models/batch/kernel.packed), B (runs, 3,
    3) and the effort limits (runs, 3)."""
    tau = np.empty(3)
    for s in range(q.shape[0]):
        r = run_of[s]
        out = sample_reactions(
            bodies[r], coef[r], friction[r], B[r], limit[r], q[s], v[s], u[s], tau
        )
        for j in range(3):
            f, m = out[j]
            for k in range(3):
                forces[s, j, k] = f[k]
                moments[s, j, k] = m[k]
