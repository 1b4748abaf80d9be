"""The arm's closed form with its drives, coefficients precomputed, over a batch of runs.

The same physics as models/closed_form.py (the paper's corrected M(q), C(q, v) v and
G(q) of models/paper.py, plus the drives' reflected inertia G^2 J on the diagonal and
joint friction D v + tau_c tanh(v / v_s) of models/drives.py), which equals the Drake
plant to 1e-9: ``mass_matrix``, ``bias`` and ``static_torque`` below are models/paper.py's
expressions regrouped by the powers of the same sines and cosines
(tests/test_models/test_batch_engine.py checks them against models/closed_form.py and
Drake).  Why not call models/paper.py: the engine evaluates the
dynamics four times per integration step for every run, and paper.py recomputes the
trigonometry and the design's products in each of its functions; here they are computed
once per state (trigonometry) or once per run (coefficients), which halves the cost.

Every coefficient is a float (one design) or an (n,) array (n runs), so states (..., 3)
with a matching leading axis broadcast against them.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from design.arm import ArmDesign
from design.mass_properties import paper_parameters
from models.batch import scalar
from models.closed_form import damping_N_m_s_per_rad, reflected_inertia_kg_m2
from models.drives import coulomb_friction_N_m, coulomb_smoothing_speed_rad_per_s

#: The closed forms ``ArmDynamics.of`` keeps, the most recently asked for (a batch of
#: designs with their payload and plant-error cases fits many times over).
SHARED_ARMS = 4096
_SHARED: OrderedDict[tuple, tuple] = OrderedDict()
_SHARED_LOCK = threading.Lock()


@dataclass(frozen=True, eq=False)
class ArmDynamics:
    """Coefficients of M(q), C(q, v) v, G(q), the friction D v + tau_c tanh(v / v_s) and
    the potential energy (SI).

    With s2 = sin theta2, c2 = cos theta2, s3, c3 likewise and sp, cp of phi = theta2 +
    theta3 (the paper's symbols p = models/paper.py's ``PaperParameters``, r_i the
    reflected inertias):
    M11 = m11 + m11_sp2 sp^2 + m11_c2c2 c2^2 + m11_c2 c2 + m11_sp sp + m11_c2sp c2 sp,
    M22 = m22 + 2 k3 s3, M23 = m23 + k3 s3, M33 = m33,
    G2 = g_c2 c2 + g_sp sp, G3 = g_sp sp, potential V = v0 + g_c2 s2 - g_sp cp.
    """

    m11: np.ndarray | float  # I1 + J2 + J3 + (m2 + m3) l1^2 + r1
    m11_sp2: np.ndarray | float  # I3 - J3
    m11_c2c2: np.ndarray | float  # I2 - J2 + m3 l2^2
    m11_c2: np.ndarray | float  # 2 l1 (m2 c2 + m3 l2)
    m11_sp: np.ndarray | float  # 2 m3 l1 c3
    m11_c2sp: np.ndarray | float  # 2 m3 l2 c3
    m22: np.ndarray | float  # I2 + m3 l2^2 + I3 + r2
    m23: np.ndarray | float  # I3
    m33: np.ndarray | float  # I3 + r3
    k3: np.ndarray | float  # m3 l2 c3
    g_c2: np.ndarray | float  # g (m2 c2 + m3 l2)
    g_sp: np.ndarray | float  # g m3 c3
    v0: np.ndarray | float  # g h (m1 + m2 + m3): the bodies at the shoulder height
    damping_N_m_s_per_rad: np.ndarray  # (..., 3)
    coulomb_N_m: np.ndarray  # (..., 3): tau_c
    coulomb_smoothing_speed_rad_per_s: np.ndarray  # (..., 3): v_s

    @classmethod
    def of(cls, design: ArmDesign, *, payload_kg: float) -> ArmDynamics:
        """The closed form of ``design`` carrying ``payload_kg`` (kg), built once per design
        object and payload (``_SHARED``: a batch's metrics and its compiled pass each ask
        for the same arms)."""
        if not isinstance(payload_kg, int | float):  # AutoDiffXd (sensitivities): not kept
            return cls._built(design, payload_kg=payload_kg)
        key = (id(design), float(payload_kg))
        with _SHARED_LOCK:  # a threaded executor's workers share the process
            found = _SHARED.get(key)
            if found is not None and found[0] is design:  # held, so its id is not reused
                _SHARED.move_to_end(key)
                return found[1]
        built = cls._built(design, payload_kg=payload_kg)
        with _SHARED_LOCK:
            _SHARED[key] = (design, built)
            if len(_SHARED) > SHARED_ARMS:
                _SHARED.popitem(last=False)
        return built

    @classmethod
    def _built(cls, design: ArmDesign, *, payload_kg) -> ArmDynamics:
        """``of`` computed."""
        p = paper_parameters(design, payload_kg=payload_kg)
        r = reflected_inertia_kg_m2(design)
        a = p.I2 + p.m3 * p.l2**2
        mass = design.waist.mass_kg + p.m2 + p.m3
        return cls(
            m11=p.I1 + p.J2 + p.J3 + (p.m2 + p.m3) * p.l1**2 + r[0],
            m11_sp2=p.I3 - p.J3,
            m11_c2c2=p.I2 - p.J2 + p.m3 * p.l2**2,
            m11_c2=2.0 * p.l1 * (p.m2 * p.c2 + p.m3 * p.l2),
            m11_sp=2.0 * p.m3 * p.l1 * p.c3,
            m11_c2sp=2.0 * p.m3 * p.l2 * p.c3,
            m22=a + p.I3 + r[1],
            m23=p.I3,
            m33=p.I3 + r[2],
            k3=p.m3 * p.l2 * p.c3,
            g_c2=p.g * (p.m2 * p.c2 + p.m3 * p.l2),
            g_sp=p.g * p.m3 * p.c3,
            v0=p.g * design.waist.shoulder_height_m * mass,
            damping_N_m_s_per_rad=damping_N_m_s_per_rad(design),
            coulomb_N_m=coulomb_friction_N_m(design),
            coulomb_smoothing_speed_rad_per_s=coulomb_smoothing_speed_rad_per_s(design),
        )

    @classmethod
    def stack(cls, items: Sequence[ArmDynamics]) -> ArmDynamics:
        """One batch from single-run closed forms: every coefficient an (n,) array."""
        return stack_fields(cls, items)

    def coefficients(self) -> tuple:
        """The scalar coefficients in models/batch/scalar.py's ``COEFFICIENTS`` order (taken
        once: a shared closed form, ``of``, is asked for them by every metric's pass)."""
        return self._coefficients

    @functools.cached_property
    def _coefficients(self) -> tuple:
        return tuple(getattr(self, name) for name in scalar.COEFFICIENTS)

    def _terms(self, q, v, friction_rate=None):
        """(M11, M22, M23, M33) in kg m^2 and the components of C v + G + friction in N m
        at states (..., 3): arrays, or floats for one state (see ``_split``); the friction at
        ``friction_rate`` (rad/s, (..., 3)) if given, else at v."""
        (t2, t3), (w1, w2, w3) = _split(q, 1, 2), _split(v, 0, 1, 2)
        if isinstance(t2, float):
            s2, c2, s3, c3 = math.sin(t2), math.cos(t2), math.sin(t3), math.cos(t3)
        else:
            s2, c2, s3, c3 = np.sin(t2), np.cos(t2), np.sin(t3), np.cos(t3)
        at = (w1, w2, w3) if friction_rate is None else _split(friction_rate, 0, 1, 2)
        f1, f2, f3 = self.friction(*at)
        *m, h1, h2, h3 = scalar.mass_and_bias(
            self.coefficients(), s2, c2, s3, c3, w1, w2, w3, f1, f2, f3
        )
        return tuple(m), (h1, h2, h3)

    def friction(self, w1, w2, w3) -> tuple:
        """The joint friction D w + tau_c tanh(w / v_s) of each joint at rates w1, w2, w3
        (rad/s; arrays, or floats for one state), N m."""
        d = _split(self.damping_N_m_s_per_rad, 0, 1, 2)
        c = _split(self.coulomb_N_m, 0, 1, 2)
        s = _split(self.coulomb_smoothing_speed_rad_per_s, 0, 1, 2)
        return tuple(
            scalar.friction(di, ci, _tanh(w / si), w)
            for di, ci, si, w in zip(d, c, s, (w1, w2, w3))
        )

    def friction_power_W(self, v) -> np.ndarray:
        """v . (D v + tau_c tanh(v / v_s)) >= 0, the power friction dissipates, (...,); W."""
        v = np.asarray(v, float)
        return np.sum(v * np.stack(self.friction(v[..., 0], v[..., 1], v[..., 2]), -1), -1)

    def forward_dynamics(self, q, v, joint_torque) -> np.ndarray:
        """vdot = M(q)^-1 (tau - C v - G - friction), (..., 3); rad/s^2 from N m.

        M is block diagonal (waist | shoulder, elbow), so the solve is explicit."""
        (m11, m22, m23, m33), (h1, h2, h3) = self._terms(q, v)
        t1, t2, t3 = _split(joint_torque, 0, 1, 2)
        return _pack(*scalar.solve(m11, m22, m23, m33, t1 - h1, t2 - h2, t3 - h3))

    def inverse_dynamics(self, q, v, vdot, friction_rate=None) -> np.ndarray:
        """Joint torques M vdot + C v + G + friction, (..., 3); N m, the friction at
        ``friction_rate`` (rad/s) if given, else at v (sliding mode's u^ takes the rigid
        terms at its reference rates and the friction at the planned ones)."""
        (m11, m22, m23, m33), (h1, h2, h3) = self._terms(q, v, friction_rate)
        a1, a2, a3 = _split(vdot, 0, 1, 2)
        return _pack(*scalar.inverse(m11, m22, m23, m33, h1, h2, h3, a1, a2, a3))

    def inverse_dynamics_floats(self, q, v, vdot, friction_rate=None) -> list[float]:
        """``inverse_dynamics`` of one state in Python floats: q, v, vdot (and
        ``friction_rate``) sequences of 3 floats, the joint torques a list of 3 (N m).  The
        same formulas on the same floats as ``_split``'s one-state path, without its array
        round trips (SampledController's laws call it at every sample); a non-finite state
        takes ``inverse_dynamics`` itself, whose arrays carry NaN where math.sin raises."""
        rate = v if friction_rate is None else friction_rate
        if not all(map(math.isfinite, (q[1], q[2], *v, *vdot, *rate))):
            return self.inverse_dynamics(q, v, vdot, friction_rate).tolist()
        t2, t3 = float(q[1]), float(q[2])
        w1, w2, w3 = float(v[0]), float(v[1]), float(v[2])
        r = (w1, w2, w3) if friction_rate is None else [float(x) for x in friction_rate]
        f1, f2, f3 = (
            scalar.friction(d, c, math.tanh(w / s), w)
            for (d, c, s), w in zip(self._friction_floats, r)
        )
        *m, h1, h2, h3 = scalar.mass_and_bias(
            self.coefficients(),
            math.sin(t2), math.cos(t2), math.sin(t3), math.cos(t3),
            w1, w2, w3, f1, f2, f3,
        )  # fmt: skip
        a1, a2, a3 = float(vdot[0]), float(vdot[1]), float(vdot[2])
        return [float(x) for x in scalar.inverse(*m, h1, h2, h3, a1, a2, a3)]

    @functools.cached_property
    def _friction_floats(self) -> tuple:
        """(D, tau_c, v_s) per joint as Python floats (one design), converted once."""
        return tuple(
            zip(
                _split(self.damping_N_m_s_per_rad, 0, 1, 2),
                _split(self.coulomb_N_m, 0, 1, 2),
                _split(self.coulomb_smoothing_speed_rad_per_s, 0, 1, 2),
            )
        )

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) with the reflected inertia, (..., 3, 3); kg m^2."""
        q = np.asarray(q, float)
        (m11, m22, m23, m33), _ = self._terms(q, np.zeros_like(q))
        out = np.zeros((*np.shape(m11), 3, 3))
        out[..., 0, 0], out[..., 1, 1], out[..., 2, 2] = m11, m22, m33
        out[..., 1, 2] = out[..., 2, 1] = m23
        return out

    def mechanical_energy(self, q, v) -> np.ndarray:
        """Kinetic (1/2 v^T M v, rotors' reflected inertia included) plus potential energy
        (zero at the floor, as Drake's), (...,); J."""
        q, v = np.asarray(q, float), np.asarray(v, float)
        m = self.mass_matrix(q)
        kinetic = 0.5 * np.einsum("...i,...ij,...j->...", v, m, v)
        t2, phi = q[..., 1], q[..., 1] + q[..., 2]
        return kinetic + self.v0 + self.g_c2 * np.sin(t2) - self.g_sp * np.cos(phi)


def stack_fields(cls, items: Sequence):
    """One ``cls`` (a dataclass of floats: ``ArmDynamics``, design.PaperParameters) whose
    every field is the (n,) float array of the ``items``' values, for closed forms that
    are elementwise in their coefficients."""
    # np.array of the list: the values of np.stack, without its per-item checks.
    return cls(
        **{
            f.name: np.array([getattr(i, f.name) for i in items], float)
            for f in dataclasses.fields(cls)
        }
    )


def _split(x, *columns: int) -> tuple:
    """The columns of states (..., 3) as arrays; for one state (3,), as Python floats,
    which numpy's 0-d arithmetic is several times slower than (SampledController runs
    computed torque's law on one state 500 times per simulated second)."""
    x = np.asarray(x, float)
    if x.ndim == 1:
        out = tuple(float(x[i]) for i in columns)
        if all(math.isfinite(c) for c in out):  # math.sin(inf) raises; numpy's gives NaN
            return out
    return tuple(x[..., i] for i in columns)


def _tanh(x):
    """tanh of a float (math's, for one state) or of an array."""
    return math.tanh(x) if isinstance(x, float) else np.tanh(x)


def _pack(a, b, c) -> np.ndarray:
    """Three components back into (..., 3)."""
    if isinstance(a, float) and isinstance(b, float) and isinstance(c, float):
        return np.array([a, b, c])
    return np.stack(np.broadcast_arrays(a, b, c), -1)
