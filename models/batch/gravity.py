"""Controllers' gravity tables stacked over runs, looked up for every run at once.

Each run reads its own table (its design's believed static torques on its own grid).
Runs of one design share one table object, stored once (its payload cases would
otherwise triple the memory the lookup gathers from).  Grids may differ in size, so the
tables are padded to the largest.  The lookup is ``GravityTable.at``'s arithmetic,
operation for operation (floor division for the cell, clamped to the grid, then the same
bilinear sum), so a run's torque equals the single-design controller's bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from models.batch import scalar
from models.gravity_table import GravityTable


@dataclass(frozen=True, eq=False)
class GravityTables:
    """Distinct static-torque tables and which one each of n runs reads.

    ``theta2_rad`` (T, N2) and ``theta3_rad`` (T, N3) are the tables' nodes (rad),
    ``torques_N_m`` (T, N2, N3, 2) their (T2s, T3s) (N m), padded; per run, ``table``
    (n,) its table, ``size`` (n, 2) its grid's node counts, ``origin_rad`` (n, 2) its
    first nodes and ``step_rad`` (n, 2) its node spacing as ``GravityTable.at`` takes it.
    """

    theta2_rad: np.ndarray
    theta3_rad: np.ndarray
    torques_N_m: np.ndarray
    table: np.ndarray
    size: np.ndarray
    origin_rad: np.ndarray
    step_rad: np.ndarray

    @classmethod
    def stack(cls, tables: Sequence[GravityTable]) -> GravityTables:
        """One run per database; the same object repeated is stored once."""
        distinct: dict[int, int] = {}
        for t in tables:
            distinct.setdefault(id(t), len(distinct))
        unique = list({id(t): t for t in tables}.values())
        n2 = max(t.theta2_rad.size for t in unique)
        n3 = max(t.theta3_rad.size for t in unique)
        nodes2 = np.zeros((len(unique), n2))  # padding is never read: cells stop at each
        nodes3 = np.zeros((len(unique), n3))  # grid's own end
        torques = np.zeros((len(unique), n2, n3, 2))
        for j, t in enumerate(unique):
            a, b = t.theta2_rad.size, t.theta3_rad.size
            nodes2[j, :a], nodes3[j, :b] = t.theta2_rad, t.theta3_rad
            torques[j, :a, :b, 0], torques[j, :a, :b, 1] = t.t2s_N_m, t.t3s_N_m
        return cls(
            theta2_rad=nodes2,
            theta3_rad=nodes3,
            torques_N_m=torques,
            table=np.array([distinct[id(t)] for t in tables], dtype=np.intp),
            size=np.array([(t.theta2_rad.size, t.theta3_rad.size) for t in tables]),
            origin_rad=np.array([(t.theta2_rad[0], t.theta3_rad[0]) for t in tables]),
            step_rad=np.array(
                [
                    (t.theta2_rad[1] - t.theta2_rad[0], t.theta3_rad[1] - t.theta3_rad[0])
                    for t in tables
                ]
            ),
        )

    def _cell(self, angle: np.ndarray, axis: int) -> np.ndarray:
        """The cell index of each run's angle on its grid axis (0: theta2, 1: theta3),
        clamped so edge cells extrapolate; fmax/fmin also send a NaN angle to cell 0 (its
        torque stays NaN, which the watchdog reports)."""
        cell = np.floor_divide(angle - self.origin_rad[:, axis], self.step_rad[:, axis])
        return np.fmin(np.fmax(cell, 0.0), self.size[:, axis] - 2).astype(np.intp)

    def at(self, q) -> np.ndarray:
        """Interpolated (T1s, T2s, T3s) of each run at its pose q (n, 3); N m."""
        q = np.asarray(q, float)
        a, b = q[:, 1], q[:, 2]
        _, n2, n3, _ = self.torques_N_m.shape
        i, k = self._cell(a, 0), self._cell(b, 1)
        u = (a - self.theta2_rad.reshape(-1)[self.table * n2 + i]) / self.step_rad[:, 0]
        w = (b - self.theta3_rad.reshape(-1)[self.table * n3 + k]) / self.step_rad[:, 1]
        # Each corner's (T2s, T3s) pair in one gather: (i,k) (i+1,k) (i,k+1) (i+1,k+1).
        flat = self.torques_N_m.reshape(-1, 2)
        base = (self.table * n2 + i) * n3 + k
        t00, t10, t01, t11 = flat[base], flat[base + n3], flat[base + 1], flat[base + n3 + 1]
        out = np.zeros_like(q)
        for j in (0, 1):
            out[:, j + 1] = scalar.bilinear(u, w, t00[:, j], t10[:, j], t01[:, j], t11[:, j])
        return out
