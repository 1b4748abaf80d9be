"""What the drives add to the arm's mechanics: joint friction and the torque-speed envelope.

Friction (joint side, on the joint coordinates, where Drake puts its joint damping):
tau_f = D v + tau_c tanh(v / v_s), viscous plus Coulomb friction with the regularisation
speed v_s of ``Drive.coulomb_smoothing_speed_rad_per_s``.  tanh keeps the right-hand side
smooth for the integrators (a sign function would make it discontinuous at rest); its
slope at rest tau_c / v_s sets the stiffness the fixed-step batch engine must resolve
(design/arm.py ``Drive`` gives the stability figures).  Its power v . tau_f >= 0 is the
friction loss the energy meters integrate.

Envelope (``TorqueEnvelope``): the motor torque a drive can deliver at its speed w (its
actuated coordinate's, y' = B^T v): the full torque limit when braking (u w <= 0) and when
driving up to the corner speed (the speed limit); above it, driving, the limit falls
linearly to zero at the no-load speed (``Drive`` documents the shape).  A drive without a
no-load speed has the flat limit of before: ``saturate`` is then np.clip.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from design.arm import ArmDesign
from models import floats
from models.batch import scalar
from models.plant import actuation_matrix


def viscous_friction_N_m_s_per_rad(design: ArmDesign) -> np.ndarray:
    """D per joint (N m s/rad)."""
    return np.array([d.viscous_friction_N_m_s_per_rad for d in design.drives.as_tuple()])


def coulomb_friction_N_m(design: ArmDesign) -> np.ndarray:
    """tau_c per joint (N m)."""
    return np.array([d.coulomb_friction_N_m for d in design.drives.as_tuple()])


def coulomb_smoothing_speed_rad_per_s(design: ArmDesign) -> np.ndarray:
    """v_s per joint (rad/s)."""
    return np.array([d.coulomb_smoothing_speed_rad_per_s for d in design.drives.as_tuple()])


def coulomb_torque_N_m(coulomb_N_m, smoothing_rad_per_s, v) -> np.ndarray:
    """tau_c tanh(v / v_s), (..., 3); N m, opposing the motion when subtracted."""
    return np.asarray(coulomb_N_m, float) * np.tanh(np.asarray(v, float) / smoothing_rad_per_s)


def design_coulomb_torque_N_m(design: ArmDesign, v) -> np.ndarray:
    """The design's Coulomb joint friction tau_c tanh(v / v_s) at joint rates v (rad/s),
    (..., 3); N m (what Drake's plant lacks: its joints have damping only)."""
    return coulomb_torque_N_m(
        coulomb_friction_N_m(design), coulomb_smoothing_speed_rad_per_s(design), v
    )


def friction_torque_N_m(design: ArmDesign, v) -> np.ndarray:
    """D v + tau_c tanh(v / v_s) at joint rates v (rad/s), (..., 3); N m."""
    return friction_torque_function(design)(v)


def friction_torque_function(design: ArmDesign) -> Callable[[np.ndarray], np.ndarray]:
    """``friction_torque_N_m`` of one design as a function of v alone, its coefficients
    read from the design once (for a caller that evaluates it at every integrator stage)."""
    return friction_torque_of(*friction_coefficients(design))


def friction_coefficients(design: ArmDesign) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(D in N m s/rad, tau_c in N m, v_s in rad/s) per joint, (3,) each: what
    ``friction_torque_of`` takes."""
    return (
        viscous_friction_N_m_s_per_rad(design),
        coulomb_friction_N_m(design),
        coulomb_smoothing_speed_rad_per_s(design),
    )


def friction_torque_of(viscous, coulomb, smoothing) -> Callable[[np.ndarray], np.ndarray]:
    """D v + tau_c tanh(v / v_s) (N m) as a function of v alone, for coefficients (3,) or
    stacked per state ((n, 3), one row per state of v (n, 3)): elementwise, so a state's
    friction is the same in any stack."""

    def friction(v) -> np.ndarray:
        v = np.asarray(v, float)
        return viscous * v + coulomb_torque_N_m(coulomb, smoothing, v)

    return friction


def has_coulomb_friction(design: ArmDesign) -> bool:
    """Whether any drive has Coulomb friction."""
    return any(d.coulomb_friction_N_m > 0.0 for d in design.drives.as_tuple())


@dataclass(frozen=True, eq=False)
class TorqueEnvelope:
    """The drives' torque-speed envelopes, one design (arrays (3,), B (3, 3)) or stacked
    over runs ((n, 3), (n, 3, 3)).  ``slope_per_rad_per_s`` = 1 / (w0 - corner), 0 for a
    drive without an envelope (w0 = inf)."""

    torque_limit_N_m: np.ndarray
    corner_speed_rad_per_s: np.ndarray
    slope_per_rad_per_s: np.ndarray
    B: np.ndarray
    active: bool  # any drive with a no-load speed

    @classmethod
    def of(cls, design: ArmDesign) -> TorqueEnvelope:
        drives = design.drives.as_tuple()
        w0 = np.array(
            [
                math.inf if d.no_load_speed_rad_per_s is None else d.no_load_speed_rad_per_s
                for d in drives
            ]
        )
        corner = np.array([d.speed_limit_rad_per_s for d in drives])
        return cls(
            torque_limit_N_m=np.array([d.torque_limit_N_m for d in drives]),
            corner_speed_rad_per_s=corner,
            slope_per_rad_per_s=1.0 / (w0 - corner),
            B=actuation_matrix(design.elbow_actuation),
            active=bool(np.isfinite(w0).any()),
        )

    @classmethod
    def stack(cls, items: Sequence[TorqueEnvelope]) -> TorqueEnvelope:
        """One envelope per run, stacked: arrays with a leading run axis."""
        return cls(
            torque_limit_N_m=np.stack([i.torque_limit_N_m for i in items]),
            corner_speed_rad_per_s=np.stack([i.corner_speed_rad_per_s for i in items]),
            slope_per_rad_per_s=np.stack([i.slope_per_rad_per_s for i in items]),
            B=np.stack([i.B for i in items]),
            active=any(i.active for i in items),
        )

    def bounds(self, v) -> tuple[np.ndarray, np.ndarray]:
        """(lowest, highest) motor torque (N m) at joint rates v (rad/s), (..., 3) each
        (models/batch/scalar.py's ``envelope_bounds`` at y' = B^T v)."""
        limit = self.torque_limit_N_m
        if not self.active:
            return -limit, limit
        w = np.einsum("...ji,...j->...i", self.B, np.asarray(v, float))  # y' = B^T v
        return scalar.envelope_bounds(
            limit,
            self.corner_speed_rad_per_s,
            self.slope_per_rad_per_s,
            w,
            np.maximum,
            np.minimum,
        )

    def saturate(self, u, v) -> np.ndarray:
        """The motor torques u (N m) clipped to the envelope at joint rates v (rad/s)."""
        if not self.active:
            return np.clip(u, -self.torque_limit_N_m, self.torque_limit_N_m)
        if np.ndim(u) == 1 and self.B.ndim == 2:
            return self._saturate_one(u, v)
        return np.clip(u, *self.bounds(v))

    def _saturate_one(self, u, v) -> np.ndarray:
        """``saturate`` for one state (``saturate_floats``)."""
        return np.array(
            self.saturate_floats(np.asarray(u, float).tolist(), np.asarray(v, float).tolist())
        )

    def saturate_floats(self, u: list, v: list) -> list[float]:
        """``saturate`` of one design for one state in Python floats (SampledController
        calls it at every sample, where numpy's per-call overhead is eight times the
        arithmetic): the same ``envelope_bounds``, so the same numbers."""
        columns, drives = self._one_design
        if not self.active:
            return [floats.clip(ui, -limit, limit) for ui, (limit, _, _) in zip(u, drives)]
        v0, v1, v2 = v
        out = []
        for ui, (b0, b1, b2), (limit, corner, slope) in zip(u, columns, drives):
            w = b0 * v0 + b1 * v1 + b2 * v2  # y'_i = (B^T v)_i, summed left to right
            lo, hi = scalar.envelope_bounds(limit, corner, slope, w, floats.maximum, floats.minimum)
            out.append(floats.clip(ui, lo, hi))
        return out

    @functools.cached_property
    def _one_design(self) -> tuple[tuple, tuple]:
        """One design's B by columns (the rows of B^T) and (limit, corner, slope) per drive
        as Python floats, converted once (``saturate_floats`` reads them at every sample)."""
        limits = zip(
            self.torque_limit_N_m.tolist(),
            self.corner_speed_rad_per_s.tolist(),
            self.slope_per_rad_per_s.tolist(),
        )
        return tuple(map(tuple, self.B.T.tolist())), tuple(limits)

    def available_N_m(self, u, v) -> np.ndarray:
        """The torque limit in the direction of u at joint rates v (N m): the full limit
        when u brakes or the drive is below its corner speed, less above it."""
        limit = np.broadcast_to(self.torque_limit_N_m, np.shape(u))
        if not self.active:
            return limit
        lo, hi = self.bounds(v)
        return np.where(np.asarray(u) >= 0.0, hi, -lo)
