"""Controller models stacked over runs: what each run's controller knows, as arrays.

A ``BatchedControllerModel`` has the attributes the laws of models/controllers.py read
from a ``ControllerModel`` (B, B^-1, limits, nominal inertia, gains, acceleration limits,
the gravity table's ``at`` and the believed ``dynamics``), each with a leading run axis,
so ``CONTROLLERS[name](batch, settings)`` gives the same law over n runs at once.  Gains
and tables differ per run: runs may mix designs and their payload cases.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from models.batch.arm import ArmDynamics
from models.batch.gravity import GravityTables
from models.controllers import ControllerModel


@dataclass(frozen=True, eq=False)
class BatchedControllerModel:
    """n runs' controller models: arrays (n, 3) and (n, 3, 3), tables and dynamics of n."""

    gravity: GravityTables
    B: np.ndarray
    B_inv: np.ndarray
    torque_limit_N_m: np.ndarray
    nominal_inertia_kg_m2: np.ndarray  # diag of M_y at q_nom, kg m^2
    kp: np.ndarray  # N m/rad, actuated coordinates
    kd: np.ndarray  # N m s/rad
    dynamics: ArmDynamics
    acceleration_limit_rad_per_s2: np.ndarray
    bandwidth_rad_per_s: np.ndarray  # (n, 3), rad/s per drive
    switching_torque_N_m: np.ndarray  # (n, 2, 3): sliding mode's U1, U2 per drive
    boundary_layer_rad: np.ndarray  # (n, 3): sliding mode's boundary layer per drive

    @classmethod
    def stack(cls, models: Sequence[ControllerModel]) -> BatchedControllerModel:
        """One run per model (a design's model repeats for each of its payload cases)."""

        def arrays(name: str) -> np.ndarray:
            return np.array([getattr(m, name) for m in models], float)  # np.stack's values

        return cls(
            gravity=GravityTables.stack([m.gravity for m in models]),
            B=arrays("B"),
            B_inv=arrays("B_inv"),
            torque_limit_N_m=arrays("torque_limit_N_m"),
            nominal_inertia_kg_m2=arrays("nominal_inertia_kg_m2"),
            kp=arrays("kp"),
            kd=arrays("kd"),
            dynamics=ArmDynamics.stack([m.dynamics for m in models]),
            acceleration_limit_rad_per_s2=arrays("acceleration_limit_rad_per_s2"),
            bandwidth_rad_per_s=arrays("bandwidth_rad_per_s"),
            switching_torque_N_m=arrays("switching_torque_N_m"),
            boundary_layer_rad=arrays("boundary_layer_rad"),
        )
