"""The rest-pose Newton step's 3 x 3 solve (models/batch/tracking.py's ``_solve``): LAPACK's
dgesv called directly, as numba's np.linalg.solve calls it, so the step is scipy's dgesv
to the bit, and a singular or non-finite system raises numpy's LinAlgError as
np.linalg.solve does."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import lapack

from models.batch.tracking import _solve


def _step(jac: np.ndarray, r: np.ndarray) -> np.ndarray:
    step = np.empty(3)
    _solve(np.ascontiguousarray(jac.T), r.copy(), np.empty(3, np.int32), step)
    return step


def test_the_step_is_lapacks_dgesv_to_the_bit():
    rng = np.random.default_rng(7)
    for _ in range(200):
        jac, r = rng.normal(size=(3, 3)) * 10.0 ** rng.uniform(-3, 3), rng.normal(size=3)
        _, _, expected, info = lapack.dgesv(jac, r)
        assert info == 0
        assert np.array_equal(_step(jac, r), expected)
        assert np.allclose(jac @ _step(jac, r), r, rtol=1e-9, atol=1e-9 * np.abs(jac).max())


@pytest.mark.parametrize(
    ("jac", "r", "words"),
    [
        (np.array([[1.0, 2, 3], [2, 4, 6], [1, 1, 1]]), np.ones(3), "singular"),
        (np.diag([1.0, np.nan, 1.0]), np.ones(3), "infs or NaNs"),
        (np.eye(3), np.array([1.0, np.inf, 0.0]), "infs or NaNs"),
    ],
)
def test_a_singular_or_non_finite_system_raises_as_numpy_does(jac, r, words):
    with pytest.raises(np.linalg.LinAlgError, match=words):
        _step(jac, r)
