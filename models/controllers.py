"""Rival controllers (the paper's section 2), each a sampled-data Drake system.

Every controller carries its own model of the arm (a Drake plant built with
the payload it *believes* the arm carries) and runs at ``rate_Hz`` with a
zero-order hold, as a digital servo does; that also keeps the simulation
fast, since the continuous plant is integrated in C++ between samples.
``rate_Hz: None`` evaluates the same law continuously (ContinuousController),
which the exactness tests use.

Batches: every law takes states (..., 3) and works on arrays only, so the same law
function serves one ``ControllerModel`` (SampledController: one state) and a
``models.batch.control.BatchedControllerModel`` whose gains, limits, gravity tables and
model dynamics carry a leading run axis (models/batch/engine.py: many states at once).

Coordinates: the servos act on the actuated coordinates y = B^T q, so a
parallelogram elbow servo controls phi = theta2 + theta3; motor torques are
u = B^-1 tau and saturate at the drives' torque limits.

Gains come from a requested bandwidth w and damping ratio z on the
model's nominal inertia in actuated coordinates, M_y = B^-1 M(q_nom) B^-T:
Kp = M_y,ii w^2, Kd = 2 z w M_y,ii; or fixed gains are given.

Registry ``CONTROLLERS``: name -> law factory.
"""

from __future__ import annotations

from array import array
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from design.arm import ArmDesign
from design.mass_properties import balanced_payload_kg, with_link3_inertia_error
from design.settings import (
    ControllerSettings,
    MracSettings,
    SlidingModeSettings,
    table_resolution_rad,
)
from models import plant as plants
from models import sampled_laws
from models.batch import peaks, scalar
from models.batch.arm import ArmDynamics
from models.drives import TorqueEnvelope
from models.gravity_table import GravityTable, gravity_table_from_design
from models.plant import ArmPlant


def model_payload_kg(design: ArmDesign, settings: ControllerSettings) -> float:
    """The payload mass in the controller's model (kg)."""
    if settings.model_payload == "none":
        return 0.0
    if settings.model_payload == "balanced":
        return balanced_payload_kg(design)
    return float(settings.model_payload)


@dataclass(frozen=True, eq=False)
class ControllerModel:
    """What a controller knows: its plant model, gravity table, gains and limits.

    ``arm``/``context`` is its Drake plant (for callers that query Drake), moved to the
    believed design and payload when first asked for (``controller_plant``); the laws use
    ``dynamics``, the same believed design and payload in closed form (equal to that
    plant to 1e-9), which vectorises over a batch of runs.
    """

    design: ArmDesign
    gravity: GravityTable
    B: np.ndarray
    B_inv: np.ndarray
    torque_limit_N_m: np.ndarray
    nominal_inertia_kg_m2: np.ndarray  # diag of M_y at q_nom
    kp: np.ndarray  # N m/rad, actuated coordinates
    kd: np.ndarray  # N m s/rad
    dynamics: ArmDynamics  # the believed design with the model payload, in closed form
    acceleration_limit_rad_per_s2: np.ndarray  # per drive (mrac's acceleration scale)
    # The tuning's bandwidth w_i per drive (rad/s), shape (3,): per model, so runs of one
    # batch may carry different tunings (optimisation/tuning.py's candidates).
    bandwidth_rad_per_s: np.ndarray
    # sliding_mode's switching torques (U1, U2) per drive, (2, 3), N m (``switching_torques``),
    # and its boundary layer per drive, (3,), rad (``boundary_layers``); zeros for the others.
    switching_torque_N_m: np.ndarray
    boundary_layer_rad: np.ndarray
    believed: ArmDesign  # the design the model believes in (a link 3 inertia error)
    model_payload_kg: float

    @cached_property
    def _drake(self) -> tuple[ArmPlant, object]:
        """The controller's Drake plant and context at its belief (the process's shared
        plant: ``controller_plant``), made on first use: a study's laws and metrics read
        ``dynamics`` and never pay for re-pointing the plant."""
        return plants.PLANTS.get(self.believed, payload_kg=self.model_payload_kg, role="controller")

    @property
    def arm(self) -> ArmPlant:
        return self._drake[0]

    @property
    def context(self):
        return self._drake[1]


def controller_plant(design: ArmDesign, settings: ControllerSettings) -> tuple[ArmPlant, object]:
    """The controller's Drake plant and context (``ControllerModel.arm``/``context``) moved
    back to its belief about ``design``: the plant is the process's shared one
    (models/plant.PLANTS), which holds a model's design only until the next model is
    built, so a caller holding several models (a batch's evaluations) re-points it first."""
    believed = with_link3_inertia_error(design, settings.link3_inertia_error)
    return plants.PLANTS.get(
        believed, payload_kg=model_payload_kg(design, settings), role="controller"
    )


def build_controller_model(
    design: ArmDesign, settings: ControllerSettings, *, q_nominal
) -> ControllerModel:
    """The controller's belief about ``design`` and its tuned gains."""
    believed = with_link3_inertia_error(design, settings.link3_inertia_error)
    payload = model_payload_kg(design, settings)
    shoulder, elbow = design.drives.shoulder, design.drives.elbow
    gravity = gravity_table_from_design(
        believed,
        payload_kg=payload,
        theta2_range_rad=(shoulder.position_min_rad, shoulder.position_max_rad),
        theta3_range_rad=(elbow.position_min_rad, elbow.position_max_rad),
        resolution_rad=table_resolution_rad(settings),
    )
    B = plants.actuation_matrix(believed.elbow_actuation)  # the plant's B
    B_inv = np.linalg.inv(B)
    dynamics = ArmDynamics.of(believed, payload_kg=payload)
    # The nominal inertia from the closed form, not the Drake plant (equal to it to 1e-15).
    m_y = np.diag(B_inv @ dynamics.mass_matrix(np.asarray(q_nominal, float)) @ B_inv.T).copy()
    drives = design.drives.as_tuple()
    limits = np.array([d.torque_limit_N_m for d in drives])
    accel = np.array([d.acceleration_limit_rad_per_s2 for d in drives])
    untuned = ControllerModel(
        design, gravity, B, B_inv, limits, m_y, *(None,) * 2, dynamics, accel, *(None,) * 3,
        believed, payload,
    )  # fmt: skip
    return retuned(untuned, settings)


def retuned(model: ControllerModel, settings: ControllerSettings) -> ControllerModel:
    """``model`` with the gains, bandwidths and (sliding mode) switching that ``settings``
    tune on its nominal inertia and drive limits: what ``build_controller_model`` gives
    for the same design and trajectory under settings that differ from the model's only
    in their bandwidths (the bandwidth search's candidates share the rest)."""
    m_y, limits = model.nominal_inertia_kg_m2, model.torque_limit_N_m
    kp, kd = servo_gains(m_y, settings)
    w = np.array(settings.drive_bandwidths_rad_per_s(), float)
    switching, layer = (
        switching_rule(limits, kp, kd, m_y, settings)
        if isinstance(settings, SlidingModeSettings)
        else (np.zeros((2, 3)), np.zeros(3))  # only sliding mode switches
    )
    return replace(
        model,
        kp=kp,
        kd=kd,
        bandwidth_rad_per_s=w,
        switching_torque_N_m=switching,
        boundary_layer_rad=layer,
    )


def servo_gains(m_y: np.ndarray, settings: ControllerSettings) -> tuple[np.ndarray, np.ndarray]:
    """(Kp, Kd) in actuated coordinates (N m/rad, N m s/rad) from the tuning rule.

    ``fixed_gains``: the given ``kp_N_m_per_rad``/``kd_N_m_s_per_rad``.  ``fixed_bandwidth``
    and ``max_bandwidth``: Kp = M_y,ii w^2, Kd = 2 z w M_y,ii on the model's nominal inertia
    ``m_y`` (kg m^2), with w_i drive i's bandwidth (``drive_bandwidths_rad_per_s``; for
    ``max_bandwidth`` the ones optimisation/tuning.py chose for the design).  Given gains
    still win under ``fixed_bandwidth`` (the rule before ``tuning`` existed, which the
    analyses use).
    """
    w, z = np.array(settings.drive_bandwidths_rad_per_s(), float), settings.damping_ratio
    if settings.tuning == "fixed_gains" and not (
        settings.kp_N_m_per_rad and settings.kd_N_m_s_per_rad
    ):
        raise ValueError("tuning fixed_gains needs kp_N_m_per_rad and kd_N_m_s_per_rad")
    use_given = settings.tuning != "max_bandwidth"
    kp = np.array(settings.kp_N_m_per_rad) if settings.kp_N_m_per_rad and use_given else m_y * w**2
    kd = (
        np.array(settings.kd_N_m_s_per_rad)
        if settings.kd_N_m_s_per_rad and use_given
        else 2.0 * z * w * m_y
    )
    return np.asarray(kp, float), np.asarray(kd, float)


def bandwidth_sets_anything(law: str, settings: ControllerSettings) -> bool:
    """Whether the servo bandwidth w sets anything of ``law`` under ``settings``: the PD
    gains (``servo_gains``) unless both are given (under any tuning but max_bandwidth),
    computed_torque's stiffness and mrac's lambda always, sliding mode's slope C unless
    ``sliding_slope_per_s`` is given.  Where it sets nothing, a reported w would be a
    number the run never read."""
    given = settings.tuning != "max_bandwidth" and bool(
        settings.kp_N_m_per_rad and settings.kd_N_m_s_per_rad
    )
    if not given or law in ("computed_torque", "mrac"):
        return True
    return law == "sliding_mode" and not getattr(settings, "sliding_slope_per_s", None)


def sliding_slope_per_s(settings: SlidingModeSettings, bandwidths=None) -> np.ndarray:
    """sliding_mode's slope C_i of S = -C e + w per drive (1/s), shaped as ``bandwidths``
    (each drive's w_i, rad/s; default the settings' own, (3,)): ``sliding_slope_per_s``
    for every drive, or each drive's bandwidth w_i.  The one rule for the Drake law, the
    switching rule and the compiled loop's parameters (models/batch/loop.py)."""
    w = np.asarray(
        settings.drive_bandwidths_rad_per_s() if bandwidths is None else bandwidths, float
    )
    given = settings.sliding_slope_per_s
    return np.full(w.shape, float(given)) if given else w


def computed_torque_stiffness(B: np.ndarray, B_inv: np.ndarray, w) -> np.ndarray:
    """computed_torque's position gain in joint coordinates, W = B^-T diag(w^2) B^T
    (1/s^2, (..., 3, 3)): its PD acts per drive, on the actuated errors e_y = B^T e, and the
    commanded acceleration a_y = w_i^2 e_y,i + ... maps back as a = B^-T a_y; at rest the
    commanded acceleration is W (q_ref - q).  For one w for every drive, W = w^2 I."""
    w2 = np.asarray(w, float) ** 2
    return np.einsum("...ki,...k,...jk->...ij", B_inv, w2, B)


def _per_drive(matrix: np.ndarray, x: np.ndarray, gain) -> np.ndarray:
    """B^-T (gain * B^T x) in joint coordinates for ``matrix`` = (B, B^-1) and per-drive
    ``gain`` (..., 3): a per-drive rule on actuated coordinates, mapped back to joints."""
    B, B_inv = matrix
    return _tmatvec(B_inv, gain * _tmatvec(B, x))


def switching_rule(
    limits_N_m: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    m_y: np.ndarray,
    settings: SlidingModeSettings,
) -> tuple[np.ndarray, np.ndarray]:
    """sliding_mode's switching torques (U1, U2) = (1/p1, 1/p2) per drive, (2, 3), N m, and
    its boundary layer phi per drive, (3,), rad.

    **Disturbance-bound rule** (``switching_torque_fraction: null``, the default).  D is the
    bound on the torque the law's model leaves out, per drive (``disturbance_bound_N_m``,
    models/disturbance.py: the payload range and the plant errors, static and along the
    planned motion with its inertial and friction torques).  The layer obeys the balance
    condition of Slotine and Li (Applied Nonlinear Control, 1991, sec. 7.2): inside it the
    smoothed switching terms are the servo itself, so the layer's dynamics are the tuned
    servo's and never outrun the sampled controller, whatever the bandwidth:

        phi = max(boundary_layer_rad, k D / (r Kp)),  U1 = r Kp phi,  U2 = -Kd C phi,

    k = ``switching_safety_factor`` (default 1.5), r = ``layer_stiffness_ratio`` (default 1,
    the balance condition; r > 1 gives a thinner layer whose switching spring U1 / phi is r
    times the servo's, for a servo tuned below the sampled ceiling by sqrt r: the switching
    term "with room").  With r = 1, U1 sat(e / phi) = Kp e and
    U2 sat(w / (phi C)) = -Kd w inside the layer, so regions 1 and 2 give the same torque,
    Kp e - Kd w (the PD servo), and the blend between them is exact there.  U1 = Kp phi >= k D:
    a disturbance up to D is held inside the layer at e = d / Kp.  The layer shrinks as
    1 / w^2 with the bandwidth.  Outside it the law is the paper's: region 1 pushes
    toward the reference with U1 and brakes with Kd, region 2 is the spring Kp e with a
    braking switch |U2|, and the state reaches the line S = 0 from either region wherever
    |e| > phi (a double integrator with C = w, z = 1 and no disturbance: in region 1,
    S' has the sign that brings S to 0 iff |e'| > U1 / (M C), i.e. on the line iff |e| > phi;
    in region 2 iff Kp |e| + M C^2 |e| > |U2|, i.e. |e| > phi).  The report leaves the
    sign of p2 open; it is taken braking here so that the two regions agree inside the
    layer (with U2 > 0 the layer is anti-damped where the regions blend at rest, and the
    arm rings or cycles at the stops).  The reaching argument holds near the line (for
    region 2 with e > 0, up to w > -C (e + 2 phi)); far off it the spring and damping of
    the two regions bring the state back.  Without a bound (a model built outside an
    evaluation), D = 0: phi is ``boundary_layer_rad`` and U1, U2 follow from it.

    **Fractions** (f1, f2): U = f x the torque limit, the old rule, kept for comparison; its
    layer is ``boundary_layers``'s.
    """
    if settings.switching_torque_fraction is not None:
        u = np.array([f * limits_N_m for f in settings.switching_torque_fraction], float)
        return u, boundary_layers(u[0], kp, m_y, settings)
    bound = (
        np.zeros(3) if settings.disturbance_bound_N_m is None else settings.disturbance_bound_N_m
    )
    wanted = settings.switching_safety_factor * np.asarray(bound, float)
    stiffness = settings.layer_stiffness_ratio * kp  # the switching spring U1 / phi
    phi = np.maximum(
        settings.boundary_layer_rad,
        np.divide(wanted, stiffness, out=np.zeros(3), where=stiffness > 0),
    )
    return np.stack([stiffness * phi, -kd * sliding_slope_per_s(settings) * phi]), phi


def boundary_layers(
    u1: np.ndarray, kp: np.ndarray, m_y: np.ndarray, settings: SlidingModeSettings
) -> np.ndarray:
    """The fractions rule's boundary layer per drive (rad): ``boundary_layer_rad``, widened
    where the switching term's stiffness inside it would outrun the sampled servo.

    Inside the layer U1 sgn(e) is U1 e / phi, a spring of U1 / phi on top of Kp; the layer is
    widened until that stiffness keeps the bandwidth at the sampled-servo ceiling
    w_c (design/settings.bandwidth_ceiling_rad_per_s): U1 / phi + Kp <= M_y w_c^2, i.e.
    phi = max(boundary_layer_rad, U1 / (M_y w_c^2 - Kp)).  Continuous control: as given.
    Unbounded as Kp reaches M_y w_c^2, which is why the disturbance-bound rule uses the
    balance condition instead (``switching_rule``).
    """
    from design.settings import bandwidth_ceiling_rad_per_s

    phi = np.full(3, settings.boundary_layer_rad)
    if settings.rate_Hz is None:
        return phi
    room = m_y * bandwidth_ceiling_rad_per_s(settings) ** 2 - kp
    wide = np.divide(u1, room, out=np.full(3, np.inf), where=room > 0)
    return np.maximum(phi, np.where(u1 > 0, wide, 0.0))


# A law maps (t, q, v, q_ref, v_ref, a_ref, memory) to (motor torque, d memory / dt); the
# states, reference and memory are (..., k) arrays with the model's leading run axes.
Law = Callable[..., tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True, eq=False)
class LawSpec:
    """A control law with the initial value of its memory (adaptive gains...).

    The law returns the memory's rate of change: a sampled controller integrates it
    with forward Euler over its period, a continuous one as continuous state.  For a
    batched model ``memory0`` and ``bounds`` carry its run axis: (n, k).
    """

    law: Law
    memory0: np.ndarray
    bounds: tuple[np.ndarray, np.ndarray] | None = None
    # The same law for one state in Python floats (models/sampled_laws.py), built on demand
    # (a batched model has none): what SampledController runs.
    one_state: Callable[[], sampled_laws.OneStateLaw] | None = None


def _matvec(matrix: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A x for matrices (..., 3, 3) and vectors (..., 3)."""
    return np.einsum("...ij,...j->...i", matrix, x)


def _tmatvec(matrix: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A^T x for matrices (..., 3, 3) and vectors (..., 3)."""
    return np.einsum("...ji,...j->...i", matrix, x)


def _actuated(model: ControllerModel, q, v, q_ref, v_ref):
    """Errors in actuated coordinates: e = B^T (q_ref - q), e' = B^T (v_ref - v)."""
    return _tmatvec(model.B, q_ref - q), _tmatvec(model.B, v_ref - v)


def _gravity_motor_torque(model: ControllerModel, q) -> np.ndarray:
    """The database's static torque as motor torques, B^-1 G_db(q)."""
    return _matvec(model.B_inv, model.gravity.at(q))


def _one(model: ControllerModel) -> sampled_laws.OneModel:
    """The model as the one-state laws read it (models/sampled_laws.py)."""
    return sampled_laws.OneModel.of(model)


def _memory0(model: ControllerModel, k0: np.ndarray | None = None) -> np.ndarray:
    """A law's initial memory with the model's run axes: k0, or nothing (..., 0)."""
    return np.zeros((*model.kp.shape[:-1], 0)) if k0 is None else k0.copy()


def pd_gravity_table(model: ControllerModel, settings: ControllerSettings) -> LawSpec:
    """Independent-joint PD servos plus the gravity table (the paper's scheme, Fig. 5).

    u = Kp e + Kd e' + B^-1 G_db(q), with the table indexed by the measured pose, so a
    payload the model lacks leaves the static error e = Kp^-1 B^-1 dG(q).
    """

    def law(t, q, v, q_ref, v_ref, a_ref, memory):
        e, ed = _actuated(model, q, v, q_ref, v_ref)
        return scalar.pd(model.kp, model.kd, e, ed, _gravity_motor_torque(model, q)), memory

    return LawSpec(
        law, _memory0(model), one_state=lambda: sampled_laws.pd_gravity_table(_one(model))
    )


def computed_torque(model: ControllerModel, settings: ControllerSettings) -> LawSpec:
    """Inverse dynamics of the controller's model plus PD on the acceleration.

    tau = M^(q) (a_ref + B^-T (w^2 e_y + 2 z w e_y')) + C^(q, v) v + G^(q) + D v, with the
    PD per drive on the actuated errors e_y = B^T e at each drive's w_i (for one w for every
    drive: a_ref + w^2 e + 2 z w e'), on the model's design and payload belief (its
    inertia error included).  The model dynamics are the
    closed form of the believed design (``model.dynamics``), equal to its Drake plant to
    1e-9 (tests/test_models/test_batch_engine.py), so the law vectorises over runs.
    """
    w, z = model.bandwidth_rad_per_s, settings.damping_ratio
    dynamics = model.dynamics

    def law(t, q, v, q_ref, v_ref, a_ref, memory):
        e, ed = _actuated(model, q, v, q_ref, v_ref)
        a_y = scalar.computed_torque_acceleration(0.0, e, ed, w, z)
        a_cmd = a_ref + _tmatvec(model.B_inv, a_y)
        return _matvec(model.B_inv, dynamics.inverse_dynamics(q, v, a_cmd)), memory

    return LawSpec(
        law, _memory0(model), one_state=lambda: sampled_laws.computed_torque(_one(model), w, z)
    )


def sliding_mode(model: ControllerModel, settings: SlidingModeSettings) -> LawSpec:
    """Sliding mode per actuated coordinate: Slotine and Li's law with the model's
    feed-forward (``sliding_feedforward``, the default: ``_slotine_li``), or the
    variable-structure law of the paper's section 2 with the gravity table only:

    Sliding line S = -C e + w with e = y_ref - y and w = y' - y_ref' (the joint rate
    relative to the reference).  Region 1 (e S > 0): u = (1/p1) sgn(e) + y1 w; region 2
    (e S < 0): u = (1/p2) sgn(w) + y2 e, with y1 = -Kd < 0 and y2 = Kp > 0, plus the
    gravity table.  Sampled at the controller rate; sgn and the region switch are
    smoothed over a boundary layer phi per drive, which bounds the chattering: sgn(e) over
    |e| < phi, sgn(w) over |w| < phi C, the region switch over |e S| < phi^2 C.  U1, U2 and
    phi are ``switching_rule``'s: under its disturbance-bound rule (the default) the two
    regions give the PD servo's torque inside the layer, and their switching outside it.
    """
    c = sliding_slope_per_s(settings, model.bandwidth_rad_per_s)
    u1, u2 = model.switching_torque_N_m[..., 0, :], model.switching_torque_N_m[..., 1, :]
    phi = model.boundary_layer_rad
    if settings.sliding_feedforward:
        return _slotine_li(model, c, u1, phi)

    def law(t, q, v, q_ref, v_ref, a_ref, memory):
        e, ed = _actuated(model, q, v, q_ref, v_ref)
        w = -ed
        signs = [np.clip(x, -1.0, 1.0) for x in scalar.sliding_ratios(e, w, c, phi)]
        ff = _gravity_motor_torque(model, q)
        return scalar.sliding_torque(*signs, e, w, u1, u2, model.kp, model.kd, ff), memory

    return LawSpec(
        law,
        _memory0(model),
        one_state=lambda: sampled_laws.sliding_mode(_one(model), c, u1, u2, phi),
    )


def sliding_feedforward_torque(model: ControllerModel, c, q, v, q_ref, v_ref, a_ref):
    """Slotine and Li's u^ as motor torques (N m): B^-1 tau^, the believed design's inverse
    dynamics (``model.dynamics``, the closed form computed_torque uses) with its rigid terms
    M^(q) q_r'' + C^(q, q_r') q_r' + G^(q) at the reference rates q_r' = q_ref' +
    B^-T C B^T (q_ref - q), q_r'' = q_ref'' + B^-T C B^T (q_ref' - q'), C = diag(C_i) per
    drive (for one C for every drive: q_r' = q_ref' + C (q_ref - q); 1991, sec. 7.2; the
    Coriolis terms at
    q_r' rather than C^(q, q') q_r': they differ by C^(q, q_r' - q') q_r', with q_r' - q' the
    sliding variable: nothing on the surface S = 0, nor along the plan D is taken on), and
    the model's friction at the planned rates q_ref' (a feed-forward only: Slotine and Li's
    u^ has none, and a smoothed Coulomb term at q_r' = C e would be, at rest, an extra spring
    of slope tau_c C / v_s that the sampled servo was not tuned for)."""
    matrix = (model.B, model.B_inv)
    v_r = v_ref + _per_drive(matrix, q_ref - q, c)
    a_r = a_ref + _per_drive(matrix, v_ref - v, c)
    tau = model.dynamics.inverse_dynamics(q, v_r, a_r, friction_rate=v_ref)
    return _matvec(model.B_inv, tau)


def _slotine_li(model: ControllerModel, c, u1, phi) -> LawSpec:
    """sliding_mode with ``sliding_feedforward``: u = u^ - U1 sat(S / (C phi)), S = -C e + w
    (Slotine and Li 1991, eq. 7.19 and sec. 7.2).  U1 and phi are ``switching_rule``'s: U1 =
    r Kp phi >= k D with D the model's uncertainty only (models/disturbance.py), so inside the
    layer the switching term is r Kp e + (r Kp / C) e' and, with u^'s M^ C e', the servo's
    stiffness with damping 2 M C at r = 1 (the balance condition).  Outside it the push is
    U1 only: without a bound (a model built outside an evaluation, D = 0), U1 = Kp
    ``boundary_layer_rad`` holds no load the model lacks."""

    def law(t, q, v, q_ref, v_ref, a_ref, memory):
        e, ed = _actuated(model, q, v, q_ref, v_ref)
        sat = np.clip(scalar.sliding_layer_ratio(e, -ed, c, phi), -1.0, 1.0)
        ff = sliding_feedforward_torque(model, c, q, v, q_ref, v_ref, a_ref)
        return scalar.slotine_li_torque(sat, u1, ff), memory

    return LawSpec(
        law, _memory0(model), one_state=lambda: sampled_laws.slotine_li(_one(model), c, u1, phi)
    )


def mrac(model: ControllerModel, settings: MracSettings) -> LawSpec:
    """Model-reference adaptive control after Dubowsky and DesForges (1979).

    Each actuated coordinate follows the reference model's output (the planned,
    rate-limited trajectory y_ref).  u = Kp e + Kd e' + Ka a_ref + B^-1 G_db(q), and the
    gains adapt by steepest descent on the weighted model error s = e' + lam e:
    Kp' = g Kp0 s e / (lam E^2), Kd' = g Kd0 s e' / (lam E)^2, Ka' = g Ka0 s a_ref / (lam E a0),
    with lam = w, E = ``adaptation_error_scale_rad`` and g = ``adaptation_rate_per_s``;
    gains stay within [0.1, 10] times their initial values.  Memory: (Kp, Kd, Ka).
    """
    lam = model.bandwidth_rad_per_s
    g = settings.adaptation_rate_per_s
    scale = settings.adaptation_error_scale_rad
    k0 = np.concatenate([model.kp, model.kd, model.nominal_inertia_kg_m2], axis=-1)
    kp0, kd0, ka0 = k0[..., :3], k0[..., 3:6], k0[..., 6:]
    a0 = model.acceleration_limit_rad_per_s2

    def law(t, q, v, q_ref, v_ref, a_ref, memory):
        kp, kd, ka = memory[..., :3], memory[..., 3:6], memory[..., 6:]
        e, ed = _actuated(model, q, v, q_ref, v_ref)
        a_y = _tmatvec(model.B, a_ref)
        u = scalar.mrac_torque(kp, kd, ka, e, ed, a_y, _gravity_motor_torque(model, q))
        rates = np.concatenate(
            scalar.mrac_rates(g, kp0, kd0, ka0, e, ed, a_y, lam, scale, a0), axis=-1
        )
        # Projection: a gain at its bound stops moving outward.
        rates = np.where((memory <= 0.1 * k0) & (rates < 0), 0.0, rates)
        rates = np.where((memory >= 10.0 * k0) & (rates > 0), 0.0, rates)
        return u, rates

    def one_state():
        return sampled_laws.mrac(_one(model), gain=g, k0=k0, lam=lam, scale=scale, a0=a0)

    return LawSpec(law, _memory0(model, k0), bounds=(0.1 * k0, 10.0 * k0), one_state=one_state)


CONTROLLERS: dict[str, Callable[[ControllerModel, ControllerSettings], LawSpec]] = {
    "pd_gravity_table": pd_gravity_table,
    "computed_torque": computed_torque,
    "sliding_mode": sliding_mode,
    "mrac": mrac,
}


def sample_law(
    spec: LawSpec,
    envelope: TorqueEnvelope,
    period_s: float,
    t_s: float,
    state_and_reference: tuple[np.ndarray, ...],
    memory: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """One sample of a law: the motor torque to hold (N m, saturated at the drives'
    torque-speed envelope at the sampled speed) and the memory after a forward-Euler step
    over the period (clipped to its bounds).

    ``state_and_reference`` is (q, v, q_ref, v_ref, a_ref), each (..., 3).  The one update
    rule of SampledController and of the batched engine (models/batch/engine.py), so both
    saturate identically.  The envelope is applied here, at the sampled speed and held
    over the period, rather than continuously in the plant: a held torque keeps the
    plant's right-hand side smooth within the period (the batch engine's fixed-step
    scheme and Drake's error control both rely on that), and a digital drive's current
    limit is itself set per sample.  Without no-load speeds it is the flat clip at the
    torque limits.
    """
    u, rate = spec.law(t_s, *state_and_reference, memory)
    if memory.shape[-1]:
        memory = memory + period_s * rate
        if spec.bounds is not None:
            memory = np.clip(memory, *spec.bounds)
    return envelope.saturate(u, state_and_reference[1]), memory


class DiscreteLeafSystem(LeafSystem):
    """A Python LeafSystem without continuous state, whose ``DoCalcTimeDerivatives`` is a
    no-op written in Python.

    A Diagram calls every subsystem's ``DoCalcTimeDerivatives`` at each derivative
    evaluation of the integrator.  For a Python system that does not define it, pydrake's
    trampoline finds no override and signals that with a C++ exception before it falls back
    to the C++ default: several microseconds per system and evaluation, a large share of a
    closed loop's run.  The Python override is a plain call and does the same (nothing:
    there are no derivatives to write).
    """

    def DoCalcTimeDerivatives(self, context, derivatives):
        pass


class SampledController(DiscreteLeafSystem):
    """A law run every 1/rate_Hz seconds with a zero-order hold on its motor torques.

    Inputs: ``state`` (q, v) of the arm and ``reference`` (q_ref, v_ref, a_ref).  Each
    update runs the law's one-state twin in Python floats (``LawSpec.one_state``,
    models/sampled_laws.py: ``sample_law``'s rule without numpy's per-call overhead).
    Outputs: ``motor_torque``, saturated at the drives' envelope, and ``memory``, the law's
    memory (mrac's adapted gains), each a discrete state group of its own so that Drake
    serves both ports in C++ (``DeclareStateOutputPort``, no Python call per evaluation).

    Peaks: each update first records the held torque and the sampled joint rates; ``peaks``
    folds the samples of the last run (models/batch/peaks.py's ``fold``, in one vectorised
    call: a maximum is exact, so the same numbers as a fold at every sample), as the batch
    engine's compiled loop folds them, so both engines read their peaks at every controller
    sample.  The record is the system's, reset by the initialization event: one Context
    per run (models/simulation.py builds a diagram per run).

    ``watch`` (period_s, check): a periodic publish event that runs ``check(self, t, x)``
    (an EventStatus) on the sampled state, the closed loop's watchdog
    (models/simulation.py's WatchdogTests), declared here rather than in a system of its
    own, which Drake would call at every derivative evaluation.
    """

    def __init__(self, model: ControllerModel, spec: LawSpec, *, rate_Hz: float, watch=None):
        super().__init__()
        self._model = model
        self._spec = spec
        self._envelope = TorqueEnvelope.of(model.design)
        self._period = 1.0 / rate_Hz
        if spec.one_state is None:
            raise ValueError("SampledController runs a law's one-state twin: LawSpec.one_state")
        self._one_state = spec.one_state()
        self._bounds = None if spec.bounds is None else [b.tolist() for b in spec.bounds]
        self._state_in = self.DeclareVectorInputPort("state", 6)
        self._ref_in = self.DeclareVectorInputPort("reference", 9)
        self._u = self.DeclareDiscreteState(3)
        self._memory = self.DeclareDiscreteState(spec.memory0) if spec.memory0.size else None
        # (held u, sampled v) of every update, flat: floats, no object per sample.
        self._samples = array("d")
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        if watch is not None:  # (period_s, check(system, t, x) -> EventStatus)
            self._watch_check = watch[1]
            self.DeclarePeriodicPublishEvent(watch[0], 0.0, self._watch)
        self.DeclareStateOutputPort("motor_torque", self._u)
        if self._memory is None:  # a law without memory: an empty port nothing logs
            self.DeclareVectorOutputPort("memory", 0, lambda context, output: None)
        else:
            self.DeclareStateOutputPort("memory", self._memory)

    def peaks(self) -> np.ndarray:
        """The peaks (models/batch/peaks.py's columns) over the last run's samples."""
        if not self._samples:
            return np.zeros(peaks.COLUMNS)
        sampled = np.frombuffer(self._samples, float).reshape(-1, 6)
        return peaks.fold(
            np.zeros(peaks.COLUMNS), sampled[:, :3], sampled[:, 3:], self._model.B
        ).max(axis=0)

    def _watch(self, context):
        x = _six_floats(self._state_in.EvalBasicVector(context))
        return self._watch_check(self, context.get_time(), x)

    def _initialize(self, context, discrete_state):
        self._samples = array("d")
        self._update(context, discrete_state)

    def _update(self, context, discrete_state):
        # Python floats throughout (models/sampled_laws.py): the same law as sample_law's.
        # The short vectors read element by element (cheaper than a view and its tolist),
        # the reference as a view (EvalBasicVector: Eval would copy it into an array first).
        x = _six_floats(self._state_in.EvalBasicVector(context))
        ref = self._ref_in.EvalBasicVector(context).get_value().tolist()
        v = x[3:]
        held = context.get_discrete_state(self._u).GetAtIndex
        self._samples.fromlist([held(0), held(1), held(2), *v])
        memory = (
            []
            if self._memory is None
            else context.get_discrete_state(self._memory).get_value().tolist()
        )
        u, memory = sampled_laws.sample(self._one_state, self._bounds, self._period, x, ref, memory)
        _set_floats(
            discrete_state.get_mutable_vector(self._u), self._envelope.saturate_floats(u, v)
        )
        if self._memory is not None:
            _set_floats(discrete_state.get_mutable_vector(self._memory), memory)


def _six_floats(vector: BasicVector) -> list[float]:
    """The 6 values of ``vector`` (the arm's state) as Python floats."""
    at = vector.GetAtIndex
    return [at(0), at(1), at(2), at(3), at(4), at(5)]


def _set_floats(vector: BasicVector, values: list) -> None:
    """``vector.SetFromVector(values)`` for a list of Python floats, element by element: the
    same values, without pybind's conversion of the list to an array (several times the
    cost of a few SetAtIndex calls)."""
    set_at = vector.SetAtIndex
    for i, value in enumerate(values):
        set_at(i, value)


class ContinuousController(LeafSystem):
    """The same laws evaluated continuously (no sampling), for exactness checks.

    The motor torque is a direct function of the inputs; a law's memory is
    continuous state.  Slower to simulate than SampledController.
    """

    def __init__(self, model: ControllerModel, spec: LawSpec):
        super().__init__()
        self._model = model
        self._spec = spec
        self._envelope = TorqueEnvelope.of(model.design)
        self._state_in = self.DeclareVectorInputPort("state", 6)
        self._ref_in = self.DeclareVectorInputPort("reference", 9)
        if spec.memory0.size:
            self.DeclareContinuousState(BasicVector(spec.memory0))
        self._last_key, self._last = None, None  # _evaluate's last inputs and result
        self.DeclareVectorOutputPort("motor_torque", 3, self._output)

    def _memory(self, context) -> np.ndarray:
        if not self._spec.memory0.size:
            return self._spec.memory0
        return context.get_continuous_state_vector().CopyToVector()

    def _evaluate(self, context) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """The state x and the law's (u, rates) at the context's time, state, reference and
        memory.  A law with memory is asked twice per integrator stage with the same inputs
        (the output port, then the derivatives): the law is a function of them alone, so
        the last evaluation's arrays are returned again for equal inputs (bit for bit)."""
        x = self._state_in.Eval(context)
        ref = self._ref_in.Eval(context)
        memory = self._memory(context)
        t = context.get_time()
        if not memory.size:
            return x, self._law(t, x, ref, memory)
        key = (t, x.tobytes(), ref.tobytes(), memory.tobytes())
        if key != self._last_key:
            self._last_key, self._last = key, self._law(t, x, ref, memory)
        return x, self._last

    def _law(self, t, x, ref, memory):
        return self._spec.law(t, x[:3], x[3:], ref[:3], ref[3:6], ref[6:], memory)

    def _output(self, context, output):
        x, (u, _) = self._evaluate(context)
        output.SetFromVector(self._envelope.saturate(u, x[3:]))

    def DoCalcTimeDerivatives(self, context, derivatives):
        # Drake asks every subsystem for its derivatives, even one without continuous
        # state: a law without memory has none, so it is not evaluated a second time.
        if not self._spec.memory0.size:
            return
        _, (_, rate) = self._evaluate(context)
        derivatives.get_mutable_vector().SetFromVector(rate)
