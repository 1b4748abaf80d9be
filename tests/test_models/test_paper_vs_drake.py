"""The Drake plant against the paper's corrected closed form, at many random states.

Independent check: Drake computes M, C v and gravity by its own recursive
algorithms from body inertias and joint frames; models/paper.py evaluates the
hand-derived closed-form expressions.  They must agree to 1e-9 relative.
"""

import numpy as np
import pytest
from helpers.factories import random_design

from design import paper_parameters
from models import dynamics as dy
from models import paper
from models.plant import build_arm_plant

N_DESIGNS = 24
N_STATES = 50  # per design: 1,200 states in all
RTOL = 1e-9


def _rel(a, b) -> float:
    """Norm-wise relative error, ||a - b||_inf / ||b||_inf."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _states(rng, n):
    q = rng.uniform(-np.pi, np.pi, (n, 3))
    v = rng.uniform(-3, 3, (n, 3))
    vdot = rng.uniform(-10, 10, (n, 3))
    return q, v, vdot


@pytest.mark.parametrize("slender", [True, False], ids=["slender", "with_axial_inertia"])
def test_drake_matches_closed_form(slender):
    rng = np.random.default_rng(20261213 + slender)
    worst = dict.fromkeys(("M", "Cv", "G", "ID", "FD"), 0.0)
    for _ in range(N_DESIGNS):
        design = random_design(rng, slender=slender)
        arm = build_arm_plant(design=design)
        context = arm.plant.CreateDefaultContext()
        p = paper_parameters(design)
        q, v, vdot = _states(rng, N_STATES)
        m_cf = paper.mass_matrix(p, q)
        cv_cf = paper.bias(p, q, v)
        g_cf = paper.static_torque(p, q)
        id_cf = paper.inverse_dynamics(p, q, v, vdot)
        fd_cf = paper.full_dynamics(p, q, v, id_cf)
        for i in range(N_STATES):
            dy.set_state(arm, context, q[i], v[i])
            worst["M"] = max(worst["M"], _rel(dy.mass_matrix(arm, context), m_cf[i]))
            worst["Cv"] = max(worst["Cv"], _rel(dy.bias(arm, context), cv_cf[i]))
            worst["G"] = max(worst["G"], _rel(dy.static_torque(arm, context), g_cf[i]))
            worst["ID"] = max(
                worst["ID"], _rel(dy.inverse_dynamics(arm, context, vdot[i]), id_cf[i])
            )
            # Forward dynamics: the closed form's accelerations under Drake's own torques.
            worst["FD"] = max(worst["FD"], _rel(fd_cf[i], vdot[i]))
    print(f"worst relative error ({'slender' if slender else 'axial'}): {worst}")
    assert max(worst.values()) < RTOL, worst


def test_closed_form_detects_a_wrong_term():
    """The comparison has teeth: eq. (1) read literally as printed, (l2 + m3 l2^2), fails it."""
    rng = np.random.default_rng(1)
    design = random_design(rng)
    arm = build_arm_plant(design=design)
    context = arm.plant.CreateDefaultContext()
    p = paper_parameters(design)
    q = np.array([0.1, 0.7, -0.4])
    dy.set_state(arm, context, q)
    printed = paper.PaperParameters(**{**p.__dict__, "I2": p.l2})  # eq. (1) as printed
    m11_printed = paper.waist_inertia(printed, q)
    assert abs(m11_printed - dy.mass_matrix(arm, context)[0, 0]) > 1e-3


def test_reflected_inertia_adds_to_the_diagonal():
    """Drake's M with rotors equals the closed form plus diag(G^2 J_rotor)."""
    rng = np.random.default_rng(7)
    design = random_design(rng, rotor=True)
    arm = build_arm_plant(design=design)
    context = arm.plant.CreateDefaultContext()
    q = rng.uniform(-1, 1, 3)
    dy.set_state(arm, context, q)
    reflected = np.diag([d.reflected_inertia_kg_m2 for d in design.drives.as_tuple()])
    expected = paper.mass_matrix(paper_parameters(design), q) + reflected
    assert _rel(dy.mass_matrix(arm, context), expected) < RTOL
    assert np.all(np.diag(reflected) > 0)
