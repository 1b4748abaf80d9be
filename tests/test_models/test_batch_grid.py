"""The batch engine's event grid."""

import numpy as np

from models.batch.grid import Grid


def test_nearest_controls_round_half_to_even_as_python_does():
    """The vectorised nearest controller sample is Python's round (half to even) of
    k step / period, at halfway steps too (grids of 2, 4 and 3 steps a period)."""
    for grid in (
        Grid(0.001, 2, 10, 10, 0.002, 0.01),
        Grid(0.0005, 4, 20, 20, 0.002, 0.01),
        Grid(1 / 3000, 3, 7, 7, 0.001, 7 / 3000),
    ):
        k = np.arange(5000)
        expected = [
            round(int(x) * grid.step_s / grid.control_period_s) * grid.control_every for x in k
        ]
        assert grid.nearest_controls(k).tolist() == expected
        assert grid.nearest_control(1) == expected[1] and grid.nearest_control(3) == expected[3]
