"""Joint reaction forces in closed form, vectorised over states: a Newton-Euler pass.

Drake's reaction-force output (``MultibodyPlant.get_reaction_forces_output_port``) gives,
per joint, the spatial force the parent exerts on the child at the child joint frame's
origin, expressed in that frame, which is the child link's frame (models/plant.py).  It
is what moves the child and everything outboard of it against gravity: joint constraint,
actuation and joint friction together.  This module computes the same from the design's
mass properties, for every state at once:

* kinematics, outward: each link's rotation R_WB, angular velocity w and acceleration
  alpha, and its origin's acceleration a_o, from (q, v, vdot) in the paper's angles;
* per body, about its own origin o (world frame): f = m (a_o + alpha x r + w x (w x r)) - m g
  and n = I_o alpha + w x (I_o w) + r x m (a_o - g), with r = R_WB c its centroid offset and
  I_o its rotational inertia about o;
* inward: the wrench at joint i is body i's plus joint i+1's, its moment shifted by the
  offset between the two origins; then expressed in the child's frame.

Link 3 carries the counterweight, gripper and payload (welded at its origin), so its mass
properties are their sum.  Rotor inertia is not a body: Drake's reactions leave it out, and
so does this pass.  Equal to Drake's output to 1e-9 (tests/test_models/test_reactions.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba.extending import register_jitable

from design.arm import ArmDesign
from design.mass_properties import (
    MassProperties,
    counterweight_mass_properties,
    link_mass_properties,
    point_mass_properties,
)
from models.timing import dynamics_call

_X = np.array([1.0, 0.0, 0.0])
_Y = np.array([0.0, 1.0, 0.0])
_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class BodyInertia:
    """A body's mass (kg), first moment m c about its origin (kg m, body frame) and
    rotational inertia about its origin (kg m^2, body frame)."""

    mass_kg: float
    first_moment_kg_m: np.ndarray
    inertia_kg_m2: np.ndarray

    def __add__(self, other: BodyInertia) -> BodyInertia:
        return BodyInertia(
            self.mass_kg + other.mass_kg,
            self.first_moment_kg_m + other.first_moment_kg_m,
            self.inertia_kg_m2 + other.inertia_kg_m2,
        )


#: A body's mass properties in plain floats, as ``pack`` lays them out: (m (kg), m c (3,
#: kg m), rotational inertia about the origin (9, row-major, kg m^2)), body frame.
Parts = tuple[float, tuple[float, ...], tuple[float, ...]]

_EYE = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
#: Link 2's line and links 3's, as floats: (-0.0, -0.0, -1.0) is -_Z to the sign of zero.
_X_LINE = tuple(float(x) for x in _X)
_DOWN_LINE = tuple(float(x) for x in -_Z)


def line_parts(mp: MassProperties, axis: tuple[float, ...]) -> Parts:
    """``on_line`` in plain floats: mass, m c axis and I (1 - a a^T) + J a a^T, each
    entry the same float operation as numpy's on the arrays."""
    mc = mp.mass_kg * mp.centroid_m
    outer = tuple(a * b for a in axis for b in axis)
    i, j = mp.inertia_kg_m2, mp.axial_inertia_kg_m2
    inertia = tuple(i * (e - o) + j * o for e, o in zip(_EYE, outer))
    return mp.mass_kg, tuple(mc * a for a in axis), inertia


def add_parts(a: Parts, b: Parts) -> Parts:
    """Two bodies' ``Parts`` summed (``BodyInertia.__add__`` in floats)."""
    return (
        a[0] + b[0],
        tuple(x + y for x, y in zip(a[1], b[1])),
        tuple(x + y for x, y in zip(a[2], b[2])),
    )


def _body(parts: Parts) -> BodyInertia:
    m, mc, inertia = parts
    return BodyInertia(m, np.array(mc), np.array(inertia).reshape(3, 3))


def on_line(mp: MassProperties, axis: np.ndarray) -> BodyInertia:
    """An axisymmetric body on the line ``axis`` through its origin: inertia I about every
    perpendicular axis through the origin and J about the line (models/plant.py)."""
    return _body(line_parts(mp, tuple(float(a) for a in axis)))


def body_inertias(design: ArmDesign, *, payload_kg: float) -> tuple[BodyInertia, ...]:
    """Links 1, 2 and the composite link 3 (with counterweight, gripper and payload), as
    the Drake plant carries them."""
    link1, link2, link3 = unloaded_bodies(design)
    return link1, link2, link3 + payload_body(design, payload_kg)


def unloaded_parts(design: ArmDesign) -> tuple[Parts, Parts, Parts]:
    """``unloaded_bodies`` in plain floats (``Parts``)."""
    i1 = design.waist.inertia_kg_m2
    # As in the plant: only I1 enters the dynamics; the horizontal moments are a disc's.
    disc = (i1 / 2, 0.0, 0.0, 0.0, i1 / 2, 0.0, 0.0, 0.0, i1)
    link1 = (design.waist.mass_kg, (0.0, 0.0, 0.0), disc)
    gripper = point_mass_properties(
        mass_kg=design.gripper.mass_kg, distance_m=design.gripper.tool_distance_m
    )
    link3 = add_parts(
        add_parts(
            line_parts(link_mass_properties(design.link3), _DOWN_LINE),
            line_parts(counterweight_mass_properties(design.counterweight), _DOWN_LINE),
        ),
        line_parts(gripper, _DOWN_LINE),
    )
    return link1, line_parts(link_mass_properties(design.link2), _X_LINE), link3


def unloaded_bodies(design: ArmDesign) -> tuple[BodyInertia, ...]:
    """``body_inertias`` without the payload: what a design's payload cases share."""
    return tuple(_body(parts) for parts in unloaded_parts(design))


def payload_parts(design: ArmDesign, payload_kg: float) -> Parts:
    """``payload_body`` in plain floats (``Parts``)."""
    point = point_mass_properties(mass_kg=payload_kg, distance_m=design.gripper.tool_distance_m)
    return line_parts(point, _DOWN_LINE)


def payload_body(design: ArmDesign, payload_kg: float) -> BodyInertia:
    """The payload, a point mass at the tool point on link 3's line (kg)."""
    return _body(payload_parts(design, payload_kg))


# The pass in plain scalar arithmetic on triples (vectors) and row-major 9-tuples
# (rotations), no numpy calls: numpy runs it on arrays (one value per sample,
# ``arm_reactions``) and numba compiles it into the batch engine's kernels
# (models/batch/reaction_kernel.py); register_jitable leaves each a Python function.


@register_jitable
def _cross3(a, b) -> tuple:
    """a x b of two triples."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@register_jitable
def _add3(a, b) -> tuple:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@register_jitable
def _scale3(k, a) -> tuple:
    return (k * a[0], k * a[1], k * a[2])


@register_jitable
def _mul(r, x) -> tuple:
    """R x for a row-major rotation r."""
    return (
        r[0] * x[0] + r[1] * x[1] + r[2] * x[2],
        r[3] * x[0] + r[4] * x[1] + r[5] * x[2],
        r[6] * x[0] + r[7] * x[1] + r[8] * x[2],
    )


@register_jitable
def _mul_t(r, x) -> tuple:
    """R^T x for a row-major rotation r."""
    return (
        r[0] * x[0] + r[3] * x[1] + r[6] * x[2],
        r[1] * x[0] + r[4] * x[1] + r[7] * x[2],
        r[2] * x[0] + r[5] * x[1] + r[8] * x[2],
    )


@register_jitable
def _turn_minus_y(r, c, s) -> tuple:
    """R Ry(-a) for a rotation r and c = cos a, s = sin a (the shoulder and elbow turn
    about -y of their parent)."""
    return (
        r[0] * c + r[2] * s, r[1], r[2] * c - r[0] * s,
        r[3] * c + r[5] * s, r[4], r[5] * c - r[3] * s,
        r[6] * c + r[8] * s, r[7], r[8] * c - r[6] * s,
    )  # fmt: skip


@register_jitable
def wrench_of_body(m, mc, inertia, r, w, al, a_o, g) -> tuple:
    """(force, moment about the body's origin) that moves a body of mass m (kg), first
    moment mc (kg m, body frame) and rotational inertia about its origin ``inertia`` (kg
    m^2, body frame, row-major 9-tuple) against gravity g, world frame: f = m (a_o - g) +
    alpha x h + w x (w x h), n = I_o alpha + w x (I_o w) + h x (a_o - g), h = R m c,
    I_o x = R I (R^T x)."""
    h = _mul(r, mc)
    lin = (a_o[0] - g[0], a_o[1] - g[1], a_o[2] - g[2])
    force = _add3(_add3(_scale3(m, lin), _cross3(al, h)), _cross3(w, _cross3(w, h)))
    i_al = _mul(r, _mul(inertia, _mul_t(r, al)))
    i_w = _mul(r, _mul(inertia, _mul_t(r, w)))
    return force, _add3(_add3(i_al, _cross3(w, i_w)), _cross3(h, lin))


@register_jitable
def reactions_at(bodies, l1, l2, g, trig, v, a) -> tuple:  # long: the pass, one expression each
    """The waist, shoulder and elbow reactions (force, moment) of one state, each a triple
    in its child link's frame: ``bodies`` three (m, mc, inertia) as ``wrench_of_body``
    reads them, l1, l2 the shoulder offset and link 2's length (m), g gravity (triple,
    m/s^2), ``trig`` (cos, sin) of theta1, theta2, theta3 (6), v and a the joint rates
    (rad/s) and accelerations (rad/s^2), triples.  The module's docstring gives the pass."""
    c1, s1, c2, s2, c3, s3 = trig
    zero = 0.0 * c1
    r1 = (c1, -s1, zero, s1, c1, zero, zero, zero, zero + 1.0)
    r2 = _turn_minus_y(r1, c2, s2)
    r3 = _turn_minus_y(r2, c3, s3)
    axis = (s1, -c1, zero)  # -y of link 1: the shoulder and elbow axis, in the world
    w1 = (zero, zero, v[0] + zero)
    w2 = _add3(w1, _scale3(v[1], axis))
    w3 = _add3(w2, _scale3(v[2], axis))
    axis_rate = _cross3(w1, axis)  # it turns with link 1
    al1 = (zero, zero, a[0] + zero)
    al2 = _add3(_add3(al1, _scale3(a[1], axis)), _scale3(v[1], axis_rate))
    al3 = _add3(_add3(al2, _scale3(a[2], axis)), _scale3(v[2], axis_rate))
    d12 = (l1 * r1[0], l1 * r1[3], l1 * r1[6])
    d23 = (l2 * r2[0], l2 * r2[3], l2 * r2[6])
    a1 = (zero, zero, zero)
    a2 = _add3(_cross3(al1, d12), _cross3(w1, _cross3(w1, d12)))
    a3 = _add3(_add3(a2, _cross3(al2, d23)), _cross3(w2, _cross3(w2, d23)))
    (m1, h1, i1), (m2, h2, i2), (m3, h3, i3) = bodies
    f3, n3 = wrench_of_body(m3, h3, i3, r3, w3, al3, a3, g)
    f2, n2 = wrench_of_body(m2, h2, i2, r2, w2, al2, a2, g)
    f1, n1 = wrench_of_body(m1, h1, i1, r1, w1, al1, a1, g)
    # Inward: add the outboard joint's wrench, moved to this origin.
    f2 = _add3(f2, f3)
    n2 = _add3(_add3(n2, n3), _cross3(d23, f3))
    f1 = _add3(f1, f2)
    n1 = _add3(_add3(n1, n2), _cross3(d12, f2))
    return (
        (_mul_t(r1, f1), _mul_t(r1, n1)),
        (_mul_t(r2, f2), _mul_t(r2, n2)),
        (_mul_t(r3, f3), _mul_t(r3, n3)),
    )


@dataclass(frozen=True)
class ArmBodies:
    """What the Newton-Euler pass reads of a design carrying a payload: its three bodies,
    the shoulder offset l1 and link length l2 (m) and gravity (m/s^2, world frame).  One
    design (floats, (3,) and (3, 3)) or one row per sample ((n, 1), (n, 3), (n, 3, 3)):
    many runs' logs in one pass (``repeat``)."""

    bodies: tuple[BodyInertia, ...]
    shoulder_offset_m: float | np.ndarray
    link2_length_m: float | np.ndarray
    gravity_m_per_s2: np.ndarray

    @classmethod
    def of(cls, design: ArmDesign, *, payload_kg: float, unloaded=None) -> ArmBodies:
        """``design`` carrying ``payload_kg``; ``unloaded``: its ``unloaded_bodies`` if
        already at hand (a design's payload cases share them)."""
        link1, link2, link3 = unloaded or unloaded_bodies(design)
        return cls(
            (link1, link2, link3 + payload_body(design, payload_kg)),
            design.waist.shoulder_offset_m,
            design.link2.length_m,
            np.array([0.0, 0.0, -design.gravity_m_per_s2]),
        )

    @classmethod
    def of_runs(cls, runs) -> list[ArmBodies]:
        """``of`` for each (design, payload_kg) of ``runs``, the unloaded bodies built once
        per design object."""
        unloaded: dict[int, tuple] = {}
        out = []
        for design, payload in runs:
            if id(design) not in unloaded:
                unloaded[id(design)] = unloaded_bodies(design)
            out.append(cls.of(design, payload_kg=payload, unloaded=unloaded[id(design)]))
        return out

    @classmethod
    def repeat(cls, items: list[ArmBodies], counts) -> ArmBodies:
        """One row per sample: item i repeated counts[i] times."""

        def rows(values) -> np.ndarray:
            return np.repeat(np.stack([np.asarray(x, float) for x in values]), counts, axis=0)

        bodies = tuple(
            BodyInertia(
                rows([[i.bodies[b].mass_kg] for i in items]),
                rows([i.bodies[b].first_moment_kg_m for i in items]),
                rows([i.bodies[b].inertia_kg_m2 for i in items]),
            )
            for b in range(3)
        )
        return cls(
            bodies,
            rows([[i.shoulder_offset_m] for i in items]),
            rows([[i.link2_length_m] for i in items]),
            rows([i.gravity_m_per_s2 for i in items]),
        )

    def rows(self, index) -> ArmBodies:
        """The samples ``index`` of a per-sample set (``repeat``'s)."""
        return ArmBodies(
            tuple(
                BodyInertia(b.mass_kg[index], b.first_moment_kg_m[index], b.inertia_kg_m2[index])
                for b in self.bodies
            ),
            self.shoulder_offset_m[index],
            self.link2_length_m[index],
            self.gravity_m_per_s2[index],
        )


@dynamics_call
def joint_reactions(design: ArmDesign, q, v, vdot, *, payload_kg: float):
    """Reaction forces (N) and moments (N m) at the waist, shoulder and elbow joints,
    (n, 3, 3) each: sample, joint, component in the child link's frame, as Drake's
    reaction-force output gives them for the state (q, v) accelerating at ``vdot``."""
    return arm_reactions(ArmBodies.of(design, payload_kg=payload_kg), q, v, vdot)


def arm_reactions(arm: ArmBodies, q, v, vdot):
    """``joint_reactions`` of ``arm``: one design, or one row per sample of many
    (``reactions_at`` on arrays, a value per sample)."""
    q, v, a = (np.atleast_2d(np.asarray(x, float)) for x in (q, v, vdot))
    trig = (np.cos(q[:, 0]), np.sin(q[:, 0]), np.cos(q[:, 1]), np.sin(q[:, 1]))
    trig += (np.cos(q[:, 2]), np.sin(q[:, 2]))
    out = reactions_at(
        body_columns(arm),
        _column(arm.shoulder_offset_m),
        _column(arm.link2_length_m),
        tuple(_columns(arm.gravity_m_per_s2, 3)),
        trig,
        tuple(v.T),
        tuple(a.T),
    )
    forces = np.stack([np.stack(f, -1) for f, _ in out], 1)
    moments = np.stack([np.stack(m, -1) for _, m in out], 1)
    return forces, moments


def body_columns(arm: ArmBodies) -> tuple:
    """The three bodies as ``reactions_at`` reads them: (m, mc triple, inertia 9-tuple),
    each entry a float or one value per row."""
    return tuple(
        (
            _column(b.mass_kg),
            tuple(_columns(b.first_moment_kg_m, 3)),
            tuple(_columns(np.reshape(b.inertia_kg_m2, (*np.shape(b.inertia_kg_m2)[:-2], 9)), 9)),
        )
        for b in arm.bodies
    )


def _column(x):
    """A float, or the single column of a per-row (n, 1) array as (n,)."""
    x = np.asarray(x, float)
    return float(x) if x.ndim == 0 else x.reshape(-1)


def _columns(x, k: int) -> list:
    """The k components of (k,) or (n, k) as floats or (n,) arrays."""
    x = np.asarray(x, float)
    return [float(c) for c in x] if x.ndim == 1 else [x[:, i] for i in range(k)]
