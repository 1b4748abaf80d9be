"""Pareto filtering, the knee point and the hypervolume, on minimisation objectives.

Objectives to maximise are negated before they reach these functions.
"""

from __future__ import annotations

import numpy as np


def non_dominated(f: np.ndarray) -> np.ndarray:
    """Boolean mask of the rows of ``f`` (n, m) that no other row dominates (all <=, one <)."""
    f = np.asarray(f, dtype=float)
    keep = np.ones(len(f), dtype=bool)
    for i in range(len(f)):
        if not keep[i]:
            continue
        dominated = np.all(f <= f[i], axis=1) & np.any(f < f[i], axis=1)
        if np.any(dominated):
            keep[i] = False
    return keep


def normalise(f: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(f - lower) / (upper - lower), with a zero span treated as 1."""
    span = np.where(upper - lower > 0, upper - lower, 1.0)
    return (np.asarray(f, float) - lower) / span


def knee_index(front: np.ndarray) -> int:
    """The front's knee: the point nearest the ideal point in objectives normalised to
    the front's own range (the balanced compromise)."""
    front = np.asarray(front, float)
    z = normalise(front, front.min(0), front.max(0))
    return int(np.argmin(np.linalg.norm(z, axis=1)))


def hypervolume(f: np.ndarray, *, lower: np.ndarray, upper: np.ndarray, ref: float = 1.1) -> float:
    """Hypervolume of the points ``f`` normalised by (lower, upper), against the reference
    point (ref, ..., ref); pymoo's exact algorithm."""
    from pymoo.indicators.hv import HV

    z = normalise(f, lower, upper)
    z = z[np.all(z <= ref, axis=1)]
    if len(z) == 0:
        return 0.0
    return float(HV(ref_point=np.full(z.shape[1], ref))(z))
