"""Claim 6's settings and result types, at the bottom of its package: every other module
of it may import them, and they import none of it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from models.controllers import CONTROLLERS
from optimisation.analyses.rival_controllers.runs import Adaptation


@dataclass(frozen=True, kw_only=True)
class Parameters:
    """``controllers``: laws of models/controllers.CONTROLLERS (each a max_bandwidth
    variant); ``payloads_kg``: per preset label, or one list (kg);
    ``resonance_ratio`` r and ``structural_resonance_rad_per_s``: each drive's ceiling is
    min(2 pi rate / 20, omega_R,i / r), omega_R,i the preset's own first resonance of drive
    i (models/resonance.py) when the override is None (the default), else that one
    resonance (rad/s; one, or per preset, None for a preset: its own) for every drive;
    ``bandwidth_tolerance``: the search's bracket (None: its steps only); ``*_scales``:
    plant-error factors; ``inertia_errors``: belief errors of the model's link-3 inertia
    (beside); ``sliding_room_fraction``: the sliding-mode variants beside run at this
    fraction of the ceiling (the bound rule's with a layer 1 / fraction^2 thinner);
    ``sliding_fractions``: the old switching fractions; ``adaptation_controllers``: laws
    run ``cycles`` times over; ``drake_check``: laws re-run on Drake at the heaviest
    payload; ``schedule``, ``setpoints`` (0: all), ``dwell_s`` (s; None: the task's),
    ``settle_s`` (s), ``smoothing_s`` (s), ``cycles``, ``log_period_s`` (s)."""

    controllers: tuple[str, ...] = tuple(CONTROLLERS)
    payloads_kg: tuple[float, ...] | dict[str, tuple[float, ...]] = (0.0, 5.0, 10.0)
    resonance_ratio: float = 3.0
    structural_resonance_rad_per_s: float | dict[str, float | None] | None = None
    bandwidth_tolerance: float | None = 0.01
    link3_mass_scales: tuple[float, ...] = (0.8, 1.2)
    friction_scales: tuple[float, ...] = (0.5, 1.5)
    gripper_mass_scales: tuple[float, ...] = (0.8, 1.2)
    inertia_errors: tuple[float, ...] = (-0.2, 0.2)
    sliding_room_fraction: float = 0.7071067811865476
    sliding_fractions: tuple[float, float] = (0.02, 0.005)
    adaptation_controllers: tuple[str, ...] = ("pd_gravity_table", "mrac")
    drake_check: tuple[str, ...] = ("pd_gravity_table", "mrac")
    schedule: Literal["simultaneous", "decoupled_waist", "uncoordinated"] = "decoupled_waist"
    setpoints: int = 0
    dwell_s: float | None = None
    settle_s: float = 0.5
    smoothing_s: float = 0.05
    cycles: int = 2
    log_period_s: float = 0.002


@dataclass(frozen=True)
class DwellTrace:
    """One run's motor torques over its longest dwell: time since arrival (s), torque less
    its mean over the settled part (n, 3; N m) and that mean per drive (N m)."""

    stop_name: str
    t_s: np.ndarray
    torque_N_m: np.ndarray
    settled_mean_N_m: tuple[float, ...]


@dataclass(frozen=True, kw_only=True)
class Gains:
    """One variant's gains as they ran (actuated coordinates, per drive): Kp (N m/rad), Kd
    (N m s/rad), their bandwidth sqrt(Kp / M_y) (rad/s, M_y the model's nominal inertia);
    for sliding mode its switching torque U1 (N m), boundary layer (rad; inf where the
    ceiling leaves the fractions' switching term no stiffness) and disturbance bound D
    (N m; None for the fractions' rule); None for the other laws."""

    kp_N_m_per_rad: tuple[float, ...]
    kd_N_m_s_per_rad: tuple[float, ...]
    bandwidth_rad_per_s: tuple[float, ...]
    switching_torque_N_m: tuple[float, ...] | None = None
    boundary_layer_rad: tuple[float, ...] | None = None
    disturbance_bound_N_m: tuple[float, ...] | None = None


@dataclass(frozen=True, kw_only=True)
class Summary:
    """A variant's summaries over its runs: the growth of the max and the settled error with
    payload (mm/kg, least-squares slopes; NaN with under two finished runs), the largest
    change a plant error makes to them over the payloads (mm; NaN without plant errors),
    that of the max error at the lightest payload relative to the nominal one (-), and
    whether every run (nominal and plant errors) settled and stayed within its drives'
    limits."""

    error_growth_mm_per_kg: float
    settled_error_growth_mm_per_kg: float
    plant_error_change_mm: float
    plant_error_settled_change_mm: float
    plant_error_sensitivity: float
    all_settled: bool
    all_within_drive_limits: bool


@dataclass(frozen=True, kw_only=True)
class VariantResult:
    """One preset and variant: law, tuning (``tuned``: a w within the drives was found),
    w (rad/s), its gains (None without a trajectory), per payload the nominal runs' numbers
    (``rows``, in the arm's payload order), per (plant error, payload) the error runs'
    numbers, the summaries, sliding mode's share of samples outside its boundary layer per
    finished nominal run (payload kg -> fraction), the heaviest payload's dwell trace, the
    belief-error max tool errors (mm, per inertia error), the adaptation (None when not
    run) and failures."""

    variant: str
    law: str
    tuned: bool
    bandwidth_rad_per_s: float
    gains: Gains | None
    rows: tuple[dict, ...]
    error_rows: dict
    summary: Summary
    outside_layer_fraction: dict
    trace: DwellTrace | None
    belief_mm: tuple[float, ...]
    belief_base_mm: float | None
    adaptation: Adaptation | None
    failures: tuple[str, ...]

    @property
    def belief_inertia_error_sensitivity(self) -> float | None:
        """The largest change of the max tool error a belief error makes, relative to the
        nominal run's at the lightest payload (-; None without belief errors)."""
        if not self.belief_mm:
            return None
        return float(
            max(abs(x - self.belief_base_mm) for x in self.belief_mm) / self.belief_base_mm
        )

    @property
    def adaptation_ratio(self) -> float | None:
        """The repeated set-points' worst settled error on the last cycle over the first's
        (-; None when not run)."""
        a = self.adaptation
        return None if a is None else a.last_mm / a.first_mm


@dataclass(frozen=True, kw_only=True)
class MracGains:
    """MRAC's adapted gains on its heaviest-payload nominal run, per drive: final Kp
    (N m/rad) and Kd (N m s/rad), their ratios to the initial ones (-) and the final
    bandwidth sqrt(Kp / M_y) (rad/s)."""

    kp_N_m_per_rad: tuple[float, ...]
    kd_N_m_s_per_rad: tuple[float, ...]
    kp_ratio: tuple[float, ...]
    kd_ratio: tuple[float, ...]
    bandwidth_rad_per_s: tuple[float, ...]


@dataclass(frozen=True, kw_only=True)
class ArmResult:
    """One preset: its payloads (kg), each drive's bandwidth ceiling and the preset's own
    first resonances it is computed from (rad/s; waist, shoulder, elbow), the plant errors'
    names, every variant's result, MRAC's adapted gains (None without MRAC) and the Drake
    re-runs at the heaviest payload (variant -> metric -> value)."""

    label: str
    payloads_kg: tuple[float, ...]
    ceiling_rad_per_s: tuple[float, float, float]
    resonance_rad_per_s: tuple[float, float, float]
    error_names: tuple[str, ...]
    variants: tuple[VariantResult, ...]
    mrac_gains: MracGains | None = None
    drake: dict = field(default_factory=dict)

    def variant(self, name: str) -> VariantResult:
        """The result of the variant ``name``."""
        return next(v for v in self.variants if v.variant == name)

    def row(self, variant: str, payload_kg: float) -> dict:
        """The nominal run's numbers of ``variant`` at ``payload_kg``."""
        return self.variant(variant).rows[self.payloads_kg.index(payload_kg)]


@dataclass(frozen=True)
class Result:
    """The parameters the verdict names, every preset's result and the failures; its
    findings.json numbers (numbers.numbers of the rest)."""

    controllers: tuple[str, ...]
    resonance_ratio: float
    resonance_override: float | dict | None
    inertia_errors: tuple[float, ...]
    settle_s: float
    cycles: int
    arms: tuple[ArmResult, ...]
    failures: tuple[str, ...]
    numbers: dict = field(default_factory=dict)

    def arm(self, label: str) -> ArmResult:
        """The result of the preset ``label``."""
        return next(a for a in self.arms if a.label == label)
