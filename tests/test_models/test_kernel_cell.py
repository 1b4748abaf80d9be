"""The compiled gravity lookup's cell (models/batch/loop._cell) is numpy's floor division
clamped to the grid, also where the rounded quotient's floor is not the exact one."""

import numpy as np

from models.batch.loop import _cell


def _expected(angle: float, origin: float, step: float, size: int) -> int:
    """GravityTables._cell's rule: floor((angle - origin) / step) by floor division,
    clamped to [0, size - 2], NaN in cell 0."""
    cell = np.floor_divide(angle - origin, step)
    return 0 if not cell >= 0 else int(min(cell, size - 2))


def test_cell_is_floor_division_even_where_the_rounded_quotient_rounds_up():
    """1.0 / 0.1 rounds to 10 but 1.0 // 0.1 is 9 (0.1 is slightly more than a tenth):
    at such nodes, and at random and exact node angles, the cell is floor division's."""
    assert np.floor(1.0 / 0.1) == 10.0 and 1.0 // 0.1 == 9.0
    assert _cell(1.0, 0.0, 0.1, 100) == 9
    rng = np.random.default_rng(0)
    step, origin, size = 0.1, -1.3, 40
    nodes = origin + np.arange(size) * step
    angles = np.concatenate(
        [rng.uniform(-2.0, 3.0, 20000), nodes, np.nextafter(nodes, -9), np.nextafter(nodes, 9)]
    )
    assert any(np.floor((a - origin) / step) != (a - origin) // step for a in angles)
    for a in angles:
        assert _cell(a, origin, step, size) == _expected(a, origin, step, size)
    assert _cell(np.nan, origin, step, size) == 0
