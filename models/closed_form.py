"""The whole arm in closed form, vectorised over states: the paper's corrected
equations (models/paper.py) plus what the drives add, reflected rotor inertia on
the diagonal (G^2 J_rotor) and joint friction, viscous and Coulomb
(D v + tau_c tanh(v / v_s), models/drives.py).

Equal to the Drake plant to machine precision (tests/test_models/test_closed_form.py);
metrics that sweep a whole workspace grid or trajectory use it to evaluate every
state in one call.
"""

from __future__ import annotations

import numpy as np

from design.arm import ArmDesign
from design.mass_properties import paper_parameters, stacked_parameters
from models import paper
from models.drives import friction_torque_N_m, viscous_friction_N_m_s_per_rad
from models.timing import dynamics_call


def reflected_inertia_kg_m2(design: ArmDesign) -> np.ndarray:
    """diag(G^2 J_rotor) per joint (kg m^2)."""
    return np.array([d.reflected_inertia_kg_m2 for d in design.drives.as_tuple()])


def damping_N_m_s_per_rad(design: ArmDesign) -> np.ndarray:
    """D per joint, the viscous friction (N m s/rad)."""
    return viscous_friction_N_m_s_per_rad(design)


@dynamics_call
def mass_matrix(design: ArmDesign, q, *, payload_kg: float) -> np.ndarray:
    """M(q) with the drives' reflected inertia, (..., 3, 3); kg m^2: ``mass_matrices`` of
    the one design."""
    return mass_matrices([design], np.asarray(q, float)[None], payloads_kg=[payload_kg])[0]


@dynamics_call
def mass_matrices(designs: list[ArmDesign], q, *, payloads_kg) -> np.ndarray:
    """M(q) with the drives' reflected inertia of several designs at once, design i
    (carrying ``payloads_kg[i]``) at its own states q[i]: q (n, ..., 3) gives
    (n, ..., 3, 3); kg m^2."""
    q = np.asarray(q, float)
    trailing = (1,) * (q.ndim - 2)  # each design's symbols broadcast over its states
    params = [paper_parameters(d, payload_kg=m) for d, m in zip(designs, payloads_kg)]
    m = paper.mass_matrix(stacked_parameters(params, trailing=trailing), q)
    reflected = np.stack([reflected_inertia_kg_m2(d) for d in designs])
    return _with_rotors(m, reflected.reshape(-1, *trailing, 3))


def _with_rotors(m: np.ndarray, reflected: np.ndarray) -> np.ndarray:
    """M plus diag(G^2 J_rotor), the drives' reflected inertia (..., 3) on the diagonal."""
    return m + reflected[..., None] * np.eye(3)


@dynamics_call
def bias(design: ArmDesign, q, v, *, payload_kg: float) -> np.ndarray:
    """C(q, v) v, (..., 3); N m."""
    return paper.bias(paper_parameters(design, payload_kg=payload_kg), q, v)


@dynamics_call
def inverse_dynamics(design: ArmDesign, q, v, vdot, *, payload_kg: float) -> np.ndarray:
    """Joint torques M vdot + C v + G + D v + tau_c tanh(v / v_s), (..., 3); N m."""
    p = paper_parameters(design, payload_kg=payload_kg)
    vdot = np.asarray(vdot, float)
    return (
        paper.inverse_dynamics(p, q, v, vdot)
        + reflected_inertia_kg_m2(design) * vdot
        + friction_torque_N_m(design, v)
    )
