"""Closed-form forward kinematics in the paper's conventions (no Drake)."""

from __future__ import annotations

import numpy as np

from design.arm import ArmDesign
from models.batch import scalar


def tool_position(design: ArmDesign, q) -> np.ndarray:
    """Tool point in the world frame, m, for joint angles q (..., 3) in rad.

    In the waist's vertical plane the tool sits at radius
    r = l1 + l2 cos theta2 + l3 sin phi and height z = h + l2 sin theta2 - l3 cos phi
    (phi = theta2 + theta3, from the downward vertical); theta1 turns that plane.
    """
    return tool_points(tool_lengths(design), q)


def tool_lengths(design: ArmDesign) -> tuple[float, float, float, float]:
    """(l1, l2, l3, h) of ``tool_position``: shoulder offset, link 2, the tool's distance
    along link 3 and the shoulder's height (m)."""
    l1, l2 = design.waist.shoulder_offset_m, design.link2.length_m
    return l1, l2, design.gripper.tool_distance_m, design.waist.shoulder_height_m


def tool_points(lengths, q) -> np.ndarray:
    """``tool_position`` from the ``tool_lengths`` (l1, l2, l3, h): floats, or arrays
    broadcasting against q[..., 0] (many designs' logs in one pass), m."""
    q = np.asarray(q, dtype=float)
    t1, t2, phi = q[..., 0], q[..., 1], q[..., 1] + q[..., 2]
    l1, l2, l3, h = lengths
    trig = (np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2), np.sin(phi), np.cos(phi))
    x, y, z = scalar.tool_offset(l1, l2, l3, *trig)  # models/batch/scalar.py: written once
    return np.stack([x, y, h + z], -1)


class Unreachable(ValueError):
    """A Cartesian set-point the arm cannot reach, or only outside its joint range."""


def wrap_angle(a: float) -> float:
    """The same angle in (-pi, pi]."""
    return float(-((-a + np.pi) % (2.0 * np.pi) - np.pi))


def inverse_kinematics(design: ArmDesign, p_WT_W, *, elbow: str = "up") -> np.ndarray:
    """Joint angles (theta1, theta2, theta3) that put the tool point at ``p_WT_W`` (m).

    theta1 = atan2(y, x) faces the target.  In the waist's plane, with
    r = hypot(x, y) - l1, z' = z - h and link 3's elevation psi = phi - pi/2, the tool is
    l2 (cos theta2, sin theta2) + l3 (cos psi, sin psi); the elbow angle
    delta = psi - theta2 has cos delta = (r^2 + z'^2 - l2^2 - l3^2) / (2 l2 l3), negative on
    the ``up`` branch (elbow above the shoulder-tool line), and theta3 = delta + pi/2.
    Raises Unreachable outside the annulus |l2 - l3| <= D <= l2 + l3 or the joint ranges.
    """
    x, y, z = (float(c) for c in p_WT_W)
    l1, l2 = design.waist.shoulder_offset_m, design.link2.length_m
    l3, h = design.gripper.tool_distance_m, design.waist.shoulder_height_m
    t1 = float(np.arctan2(y, x))
    r, zr = float(np.hypot(x, y)) - l1, z - h
    dist2 = r * r + zr * zr
    cos_delta = (dist2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
    if abs(cos_delta) > 1.0:
        raise Unreachable(
            f"tool point {tuple(round(c, 4) for c in (x, y, z))} m is {np.sqrt(dist2):.4f} m from "
            f"the shoulder; the arm reaches {abs(l2 - l3):.4f} to {l2 + l3:.4f} m"
        )
    delta = float(np.arccos(cos_delta)) * (-1.0 if elbow == "up" else 1.0)
    t2 = float(np.arctan2(zr, r) - np.arctan2(l3 * np.sin(delta), l2 + l3 * np.cos(delta)))
    q = np.array([t1, wrap_angle(t2), wrap_angle(delta + np.pi / 2.0)])
    for name, angle, drive in zip(("theta1", "theta2", "theta3"), q, design.drives.as_tuple()):
        if not drive.position_min_rad <= angle <= drive.position_max_rad:
            raise Unreachable(
                f"{name} = {angle:.4f} rad is outside its range "
                f"[{drive.position_min_rad}, {drive.position_max_rad}] rad on the {elbow} branch"
            )
    return q
