"""The paper's models as claim 5 compares them (optimisation/analyses/model_reduction/):
each closed form of models/paper.py completed with the drives, the Drake plant's time
derivatives, the fixed-step RK4 replay they are integrated by, and the batch of stretches
it replays.  Pure functions of arrays; no study logic.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from design import PaperParameters
from models import paper
from models.batch.arm import stack_fields
from models.batch.integrate import integrate
from models.drives import (
    coulomb_friction_N_m,
    coulomb_smoothing_speed_rad_per_s,
    coulomb_torque_N_m,
    friction_torque_of,
)
from models.plant import build_arm_plant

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


def raw_acceleration(name: str, p, q, v, torque) -> np.ndarray:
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


_EYE = np.eye(3)


def model_acceleration(name: str, p, q, v, joint_torque, *, reflected, damping) -> np.ndarray:
    """Joint accelerations (rad/s^2) of model ``name`` under the joint torques (N m), states
    (..., 3).  Every model but ``full_without_drives`` is completed with the drives:
    (A + R) vdot = u - h - tau_f(v), i.e. vdot = (I + A^-1 R)^-1 f(u - tau_f(v)), where f is
    the model, A^-1 its response to unit torques and tau_f the drives' friction: ``damping``
    times v, or ``damping(v)`` when it is a callable (viscous plus Coulomb, models/drives.py)."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    base = "full" if name == "full_without_drives" else name
    u = model_torque(base, p, q, joint_torque)
    if name == "full_without_drives":
        return raw_acceleration(base, p, q, v, u)
    # The drives' friction: viscous D v, or (a callable of v) viscous plus Coulomb.
    u = u - (damping(v) if callable(damping) else damping * v)
    if not np.any(reflected):
        return raw_acceleration(base, p, q, v, u)
    # One call for u and the three unit torques on top of it (the model is affine in u).
    units = _EYE.reshape(3, *([1] * (u.ndim - 1)), 3)
    out = raw_acceleration(base, p, q[None], v[None], np.concatenate([u[None], u + units]))
    a = out[0]
    a_inv = np.moveaxis(out[1:] - a, 0, -1)  # (..., 3, 3): column j the response to unit j
    return np.linalg.solve(_EYE + a_inv * reflected, a[..., None])[..., 0]


class DrakeDerivatives:
    """The Drake plant's joint accelerations (rad/s^2) at (q, v) under joint torques (N m),
    one state per call (its continuous time derivatives, with the actuation input fixed)."""

    def __init__(self, design, payload_kg: float):
        self.arm = build_arm_plant(design=design, payload_kg=payload_kg)
        # The plant carries the viscous friction (joint damping) but not the Coulomb friction,
        # which the closed-loop diagram applies as a force: subtract it from the torque here.
        self._coulomb = coulomb_friction_N_m(design)
        self._smoothing = coulomb_smoothing_speed_rad_per_s(design)
        self.context = self.arm.plant.CreateDefaultContext()
        self._fixed = self.arm.plant.get_actuation_input_port().FixValue(self.context, np.zeros(3))

    def one(self, x: np.ndarray, joint_torque: np.ndarray) -> np.ndarray:
        """Accelerations at one state x = (q, v) (6,)."""
        return self._evaluate(x, joint_torque - self._coulomb_torque(x[3:]))

    def _coulomb_torque(self, v) -> np.ndarray:
        """The Coulomb friction torque (N m) at joint rates v (..., 3), elementwise."""
        return coulomb_torque_N_m(self._coulomb, self._smoothing, v)

    def _evaluate(self, x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The plant's accelerations at state x (6,) under the actuation tau (3,), N m."""
        self.arm.plant.SetPositionsAndVelocities(self.context, x)
        self._fixed.GetMutableData().get_mutable_value().SetFromVector(tau)
        return self.arm.plant.EvalTimeDerivatives(self.context).CopyToVector()[3:]

    def __call__(self, q, v, joint_torque) -> np.ndarray:
        """Accelerations at a batch of states (n, 3), one at a time (the friction, being
        elementwise, for all of them at once)."""
        x = np.hstack([np.atleast_2d(q), np.atleast_2d(v)])
        tau = np.atleast_2d(joint_torque) - self._coulomb_torque(x[:, 3:])
        return np.array([self._evaluate(x[i], tau[i]) for i in range(len(x))])


def rk4_replay(accel, x0: np.ndarray, torques: np.ndarray, h: float) -> np.ndarray:
    """Integrate a batch (B, 6) of states by the batch engine's numpy RK4
    (models/batch/integrate.py, one step per torque), torques (B, n, 3) held constant over
    each step of h seconds, ``accel(q, v, torque)`` the model's accelerations; returns the
    positions (B, n + 1, 3), rad: ``rk4_replay_rows`` with every row the whole length."""
    steps = np.full(np.shape(x0)[0], np.shape(torques)[1])
    return rk4_replay_rows(lambda rows: accel, x0, torques, steps, h)


def rk4_replay_rows(accel_for, x0: np.ndarray, torques: np.ndarray, lengths, h: float):
    """``rk4_replay``'s integration with each row (B) stepped through its own length
    (steps, (B,)) only: a row leaves the batch once replayed, its positions after its end
    NaN (a padded step replayed nothing).  ``accel_for(rows)`` gives the accelerations
    function of the rows ``rows`` (indices, ascending), asked again only when a row
    leaves.  Every operation of a step is elementwise in the rows (a Drake plant takes
    them one at a time), so a row's replay is the same in any batch."""
    lengths = np.asarray(lengths, dtype=int)
    x = np.asarray(x0, dtype=float)
    q, v = x[:, :3], x[:, 3:]
    out = np.full((x.shape[0], torques.shape[1] + 1, 3), np.nan)
    out[:, 0] = q
    rows, model, dt = np.arange(x.shape[0]), None, None
    for k in range(int(lengths.max(initial=0))):
        going = lengths[rows] > k
        if model is None or not going.all():
            rows, q, v = rows[going], q[going], v[going]
            model = SimpleNamespace(forward_dynamics=accel_for(rows))
            dt = np.full(len(rows), float(h))
        q, v, _ = integrate(model, q, v, torques[rows, k], dt, scheme="rk4", substeps=1)
        out[rows, k + 1] = q
    return out


def rows_acceleration(name: str, params: list, reflected: np.ndarray, friction: tuple):
    """``accel_for`` (``rk4_replay_rows``) of model ``name`` completed with the drives
    (``model_acceleration``) on rows of different designs: per row its PaperParameters
    (``params``), reflected inertia (``reflected`` (B, 3), kg m^2) and friction
    coefficients (``friction``: three (B, 3) arrays, models/drives.friction_coefficients),
    each stacked for the rows asked."""

    def accel_for(rows):
        p = stack_parameters([params[i] for i in rows])
        r = reflected[rows][:, None, :]  # (rows, 1, 3): scales A^-1's columns per row
        damping = friction_torque_of(*(c[rows] for c in friction))

        def accel(q, v, torque):
            return model_acceleration(name, p, q, v, torque, reflected=r, damping=damping)

        return accel

    return accel_for


def stack_parameters(params: list) -> PaperParameters:
    """One PaperParameters whose fields are arrays (one entry per batch row): the closed
    forms are elementwise, so they evaluate rows of different designs in one call."""
    return stack_fields(PaperParameters, params)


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
