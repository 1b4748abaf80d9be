"""The gravity table (the paper's "gravity database", section 4(a), Figure 5): static
torques on a grid.

The static torques T2s(theta2, theta3) and T3s(theta2, theta3) of the
controller's model are precomputed on a regular grid (on its Drake plant, so
the table holds whatever the model holds) and interpolated bilinearly at run
time, as a 1980 controller's memory would hold them.  T1s = 0 everywhere.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from design.arm import ArmDesign
from design.mass_properties import PaperParameters, paper_parameters
from design.settings import gravity_table_nodes
from models import dynamics as dy
from models import floats, paper
from models.batch.scalar import bilinear
from models.plant import ArmPlant
from models.timing import dynamics_time


@dataclass(frozen=True)
class GravityTable:
    """Static torques (N m) at the nodes theta2_rad x theta3_rad (rad), C-order grids."""

    theta2_rad: np.ndarray
    theta3_rad: np.ndarray
    t2s_N_m: np.ndarray  # shape (len(theta2), len(theta3))
    t3s_N_m: np.ndarray

    @property
    def resolution_rad(self) -> tuple[float, float]:
        return float(self.theta2_rad[1] - self.theta2_rad[0]), float(
            self.theta3_rad[1] - self.theta3_rad[0]
        )

    def at(self, q) -> np.ndarray:
        """Interpolated (T1s, T2s, T3s) at one pose q (3,); N m.  Scalar fast path of __call__."""
        return np.array(self.at_floats(float(q[1]), float(q[2])))

    def at_floats(self, theta2: float, theta3: float) -> tuple[float, float, float]:
        """``at`` of the pose (theta2, theta3) (rad) in Python floats: (T1s, T2s, T3s), N m.
        SampledController calls it at every sample: the grids as Python floats
        (``_float_grids``), since numpy's scalar arithmetic costs several times the same
        IEEE operations on floats, which give the same numbers."""
        g2, g3, t2, t3 = self._float_grids
        a, b = theta2, theta3
        h2, h3 = g2[1] - g2[0], g3[1] - g3[0]
        i = floats.clip(int((a - g2[0]) // h2), 0, len(g2) - 2)
        k = floats.clip(int((b - g3[0]) // h3), 0, len(g3) - 2)
        u = (a - g2[i]) / h2
        w = (b - g3[k]) / h3
        r2, r2n, r3, r3n = t2[i], t2[i + 1], t3[i], t3[i + 1]
        return (
            0.0,
            float(bilinear(u, w, r2[k], r2n[k], r2[k + 1], r2n[k + 1])),
            float(bilinear(u, w, r3[k], r3n[k], r3[k + 1], r3n[k + 1])),
        )

    @functools.cached_property
    def _float_grids(self) -> tuple[list, list, _FloatRows, _FloatRows]:
        """The nodes as lists of Python floats, and the tables' rows as lists of Python
        floats each converted once, when first read (``_FloatRows``)."""
        return (
            self.theta2_rad.tolist(),
            self.theta3_rad.tolist(),
            _FloatRows(self.t2s_N_m),
            _FloatRows(self.t3s_N_m),
        )

    def __call__(self, q) -> np.ndarray:
        """Interpolated (T1s, T2s, T3s) at joint angles q (..., 3); N m.

        Bilinear inside the grid; outside it the edge cell is extrapolated linearly.
        """
        q = np.asarray(q, dtype=float)
        g2, g3 = self.theta2_rad, self.theta3_rad
        i = np.clip(np.searchsorted(g2, q[..., 1]) - 1, 0, g2.size - 2)
        k = np.clip(np.searchsorted(g3, q[..., 2]) - 1, 0, g3.size - 2)
        u = (q[..., 1] - g2[i]) / (g2[i + 1] - g2[i])
        w = (q[..., 2] - g3[k]) / (g3[k + 1] - g3[k])

        def lerp(table):
            return bilinear(
                u, w, table[i, k], table[i + 1, k], table[i, k + 1], table[i + 1, k + 1]
            )

        t2, t3 = lerp(self.t2s_N_m), lerp(self.t3s_N_m)
        return np.stack([np.zeros_like(t2), t2, t3], -1)


class _FloatRows(dict):
    """The rows of a table (2-D array) as lists of Python floats, by row index, each
    converted when first read.  A run reads the few rows near its path: converting a fine
    table whole (millions of nodes for an "exact" 0.1 deg one) would cost more than the run's
    every lookup, and its millions of float objects would slow each garbage collection.  The
    floats are the array's values (``tolist``), so the lookups give the same numbers."""

    __slots__ = ("_table",)

    def __init__(self, table: np.ndarray):
        super().__init__()
        self._table = table

    def __missing__(self, i: int) -> list[float]:
        row = self[i] = self._table[i].tolist()
        return row


def table_axis(span_rad: tuple[float, float], resolution_rad: float) -> np.ndarray:
    """A table axis's nodes over the joint range ``span_rad`` (rad): evenly spaced, both
    ends included, no further apart than ``resolution_rad``."""
    lo, hi = span_rad
    return np.linspace(lo, hi, gravity_table_nodes(hi - lo, resolution_rad))


def build_gravity_table(
    arm: ArmPlant,
    context,
    *,
    theta2_range_rad: tuple[float, float],
    theta3_range_rad: tuple[float, float],
    resolution_rad: float = np.radians(5.0),
) -> GravityTable:
    """Tabulate the static torques of ``arm`` (its Context's parameters) on a grid.

    The grid spans each joint's range (rad) with nodes no further apart than
    ``resolution_rad``.  ``context`` is used as scratch.
    """

    g2 = table_axis(theta2_range_rad, resolution_rad)
    g3 = table_axis(theta3_range_rad, resolution_rad)
    t2s = np.empty((g2.size, g3.size))
    t3s = np.empty_like(t2s)
    for i, a in enumerate(g2):
        for k, b in enumerate(g3):
            dy.set_state(arm, context, [0.0, a, b])
            tau = dy.static_torque(arm, context)
            t2s[i, k], t3s[i, k] = tau[1], tau[2]
    return GravityTable(g2, g3, t2s, t3s)


def gravity_table_from_design(
    design: ArmDesign,
    *,
    payload_kg: float,
    theta2_range_rad: tuple[float, float],
    theta3_range_rad: tuple[float, float],
    resolution_rad: float = np.radians(5.0),
) -> GravityTable:
    """The same table as ``build_gravity_table`` on the design's plant, evaluated in one
    vectorised call of the closed-form static torques (equal at the nodes to 1e-15).  The
    table depends on the design through its paper parameters alone, so the last one built
    is given again to the same parameters, ranges and resolution (``_table_of``)."""
    return _table_of(
        paper_parameters(design, payload_kg=payload_kg),
        tuple(map(float, theta2_range_rad)),
        tuple(map(float, theta3_range_rad)),
        resolution_rad,
    )


@functools.lru_cache(maxsize=1)
def _table_of(p: PaperParameters, theta2_range_rad, theta3_range_rad, resolution_rad: float):
    """``gravity_table_from_design``'s table of the paper parameters ``p``, the last one kept:
    an evaluation's controller model and each of its payload runs' build the same table (a
    fine "exact" one: millions of nodes); its torques are read-only, as every model given
    the table shares them."""
    g2, g3, trig = _table_grid(theta2_range_rad, theta3_range_rad, resolution_rad)
    with dynamics_time():
        t2s, t3s = paper.static_torques_at(p, trig)
    shape = (g2.size, g3.size)
    t2s, t3s = t2s.reshape(shape), t3s.reshape(shape)
    for x in (t2s, t3s):
        x.flags.writeable = False
    return GravityTable(g2, g3, t2s, t3s)


@functools.lru_cache(maxsize=64)
def _table_grid(theta2_range_rad, theta3_range_rad, resolution_rad: float) -> tuple:
    """A table's axes (rad) and the trigonometry of its nodes, theta2-major
    (``paper.trig``): the same for every design whose joints share the ranges, so taken
    once (read-only, shared by their tables)."""
    g2 = table_axis(theta2_range_rad, resolution_rad)
    g3 = table_axis(theta3_range_rad, resolution_rad)
    a, b = np.meshgrid(g2, g3, indexing="ij")
    trig = paper.trig(np.stack([np.zeros(a.size), a.ravel(), b.ravel()], -1))
    for x in (g2, g3, trig.c2, trig.sp):  # the two static_torques_at reads, taken now
        x.flags.writeable = False
    return g2, g3, trig


def interpolation_error_N_m(
    db: GravityTable, exact, *, samples: int = 20_000, seed: int = 0
) -> dict[str, float]:
    """Max and RMS |interpolated - exact| static torque over random poses inside the grid.

    ``exact`` maps q (n, 3) to the exact static torques (n, 3), e.g. the closed form
    ``lambda q: paper.static_torque(p, q)``.
    """
    rng = np.random.default_rng(seed)
    q = np.zeros((samples, 3))
    q[:, 1] = rng.uniform(db.theta2_rad[0], db.theta2_rad[-1], samples)
    q[:, 2] = rng.uniform(db.theta3_rad[0], db.theta3_rad[-1], samples)
    err = np.abs(db(q) - exact(q))[:, 1:]
    return {
        "max_T2s_error_N_m": float(err[:, 0].max()),
        "max_T3s_error_N_m": float(err[:, 1].max()),
        "rms_T2s_error_N_m": float(np.sqrt(np.mean(err[:, 0] ** 2))),
        "rms_T3s_error_N_m": float(np.sqrt(np.mean(err[:, 1] ** 2))),
    }
