"""The vectorised closed form with drives equals the Drake plant (rotors, friction, tubes)."""

import numpy as np
from helpers.factories import preset, random_design

from models import closed_form as cf
from models import dynamics as dy
from models.plant import build_arm_plant


def test_closed_form_with_drives_matches_drake():
    rng = np.random.default_rng(12)
    designs = [preset("puma560"), preset("trallfa")] + [
        random_design(rng, slender=False, rotor=True, friction=True) for _ in range(8)
    ]
    worst = 0.0
    for design in designs:
        payload = float(rng.uniform(0, 8))
        arm = build_arm_plant(design=design, payload_kg=payload)
        context = arm.plant.CreateDefaultContext()
        q, v, a = rng.uniform(-2, 2, (3, 40, 3))
        m = cf.mass_matrix(design, q, payload_kg=payload)
        cv = cf.bias(design, q, v, payload_kg=payload)
        tau = cf.inverse_dynamics(design, q, v, a, payload_kg=payload)
        for k in range(len(q)):
            dy.set_state(arm, context, q[k], v[k])
            for ours, theirs in (
                (m[k], dy.mass_matrix(arm, context)),
                (cv[k], dy.bias(arm, context)),
                (tau[k], dy.inverse_dynamics(arm, context, a[k])),
            ):
                worst = max(worst, np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs)))
    assert worst < 1e-9, worst
