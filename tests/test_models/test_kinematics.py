"""Drake's tool frame against the closed-form kinematics of the paper's conventions."""

import numpy as np
from helpers.factories import preset, random_design

from models import dynamics as dy
from models.kinematics import tool_position
from models.plant import build_arm_plant


def test_tool_position_matches_closed_form():
    rng = np.random.default_rng(9)
    for _ in range(10):
        design = random_design(rng)
        arm = build_arm_plant(design=design)
        context = arm.plant.CreateDefaultContext()
        for q in rng.uniform(-np.pi, np.pi, (20, 3)):
            dy.set_state(arm, context, q)
            np.testing.assert_allclose(
                dy.tool_position(arm, context), tool_position(design, q), atol=1e-14
            )


def test_conventions_at_named_poses():
    """phi = 0 hangs link 3 straight down; theta2 lifts link 2; theta1 turns toward +y."""
    design = preset("trallfa")
    arm = build_arm_plant(design=design)
    context = arm.plant.CreateDefaultContext()
    l1, l2 = design.waist.shoulder_offset_m, design.link2.length_m
    l3, h = design.gripper.tool_distance_m, design.waist.shoulder_height_m
    cases = {
        (0.0, 0.0, 0.0): (l1 + l2, 0.0, h - l3),  # link 2 horizontal, link 3 hanging
        (0.0, np.pi / 2, -np.pi / 2): (l1, 0.0, h + l2 - l3),  # link 2 up, phi = 0
        (0.0, 0.0, np.pi / 2): (l1 + l2 + l3, 0.0, h),  # phi = 90 deg: link 3 straight out
        (np.pi / 2, 0.0, np.pi / 2): (0.0, l1 + l2 + l3, h),
    }
    for q, expected in cases.items():
        dy.set_state(arm, context, q)
        np.testing.assert_allclose(dy.tool_position(arm, context), expected, atol=1e-14)
