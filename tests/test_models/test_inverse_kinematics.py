"""Analytic inverse kinematics against the forward kinematics, on both elbow branches."""

import numpy as np
import pytest
from helpers.factories import preset, random_design

from models.kinematics import Unreachable, inverse_kinematics, tool_position


@pytest.mark.parametrize("elbow", ["up", "down"])
def test_round_trip(elbow):
    rng = np.random.default_rng(4)
    design = random_design(rng)  # joint ranges of +/- pi
    done = 0
    for q in rng.uniform(-1.2, 1.2, (300, 3)):
        target = tool_position(design, q)
        try:
            sol = inverse_kinematics(design, target, elbow=elbow)
        except Unreachable:
            continue
        np.testing.assert_allclose(tool_position(design, sol), target, atol=1e-12)
        done += 1
    assert done > 100


def test_branches_differ_and_up_has_the_elbow_higher():
    design = random_design(np.random.default_rng(5))
    target = tool_position(design, np.array([0.2, 0.1, 1.2]))
    up = inverse_kinematics(design, target, elbow="up")
    down = inverse_kinematics(design, target, elbow="down")
    l2 = design.link2.length_m
    assert l2 * np.sin(up[1]) > l2 * np.sin(down[1])


def test_unreachable_is_reported():
    design = preset("trallfa")
    with pytest.raises(Unreachable, match="reaches"):
        inverse_kinematics(design, (5.0, 0.0, 1.0))
    with pytest.raises(Unreachable, match="outside its range"):
        inverse_kinematics(design, tool_position(design, np.array([0.0, -1.2, 1.0])))
