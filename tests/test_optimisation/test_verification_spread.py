"""verification.max_designs' choice of front designs (spread_indices), by hand."""

from __future__ import annotations

import numpy as np

from optimisation.search.verification import spread_indices


def test_the_knee_then_each_objectives_best_then_the_farthest():
    # A two-objective front on f2 = 1 - f1, its knee (nearest the ideal point after
    # normalising) at f1 = 0.5: index 2 of these five.
    f1 = np.array([0.0, 0.25, 0.5, 0.8, 1.0])
    front = np.column_stack([f1, 1.0 - f1])
    assert spread_indices(front, 1) == [2]
    assert spread_indices(front, 3) == [2, 0, 4]
    # The fourth is the point farthest from {0.5, 0, 1}: 0.8 (0.2 * sqrt 2 from 1.0)
    # against 0.25 (0.25 * sqrt 2 from both 0 and 0.5): 0.25 wins.
    assert spread_indices(front, 4) == [2, 0, 4, 1]
    assert sorted(spread_indices(front, 5)) == [0, 1, 2, 3, 4]
    assert sorted(spread_indices(front, 50)) == [0, 1, 2, 3, 4]


def test_a_cap_below_the_ends_keeps_the_knee_first():
    front = np.array([[0.0, 1.0, 0.5], [1.0, 0.0, 0.5], [0.5, 0.5, 0.0], [0.4, 0.4, 0.4]])
    # Normalised to the front's range (the third objective's is 0.5): the points'
    # distances from the ideal point are sqrt 2, sqrt 2, 0.71 and 0.98, so the knee is 2;
    # then the first objective's best, 0; the cap leaves out the second's, 1.
    assert spread_indices(front, 2) == [2, 0]
    assert spread_indices(front, 3) == [2, 0, 1]
