"""Claim 2's settings and result types, at the bottom of its package: every other module
of it may import them, and they import none of it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, kw_only=True)
class Parameters:
    """``mass_factors``: the dense sweep, multiples of the preset's link-3 mass (1 is
    always added); ``closed_loop_factors``: the masses simulated in closed loop (same
    unit); ``payloads_kg``: the gripper loads (kg), one list or {arm label: list};
    ``balance_payload_kg``: the payload the counterweight balances (kg);
    ``step_factor``, ``min_error_reduction``, ``max_power_rise``: where the extra mass
    stops paying (a step of ``step_factor`` x the preset mass cutting the settled error
    by less than the fraction ``min_error_reduction`` while raising the peak power by
    more than the fraction ``max_power_rise``).

    The ``max_bandwidth`` test: ``bandwidth_factors`` (the masses, multiples of the
    preset's; 1 is always added), ``bandwidth_payloads_kg`` (kg; each range 0..P tuned
    on its own), ``headline_payload_kg`` (the range whose settled error vs mass is the
    headline), ``resonance_ratio`` r and ``structural_resonance_rad_per_s``: each drive's
    ceiling is min(2 pi 500 Hz / 20, omega_R,i / r), omega_R,i each design's own first
    resonance of drive i (models/resonance.py, with the range's heaviest payload) when the
    override is None (the default), else that one resonance (rad/s; one, or per arm label,
    None for an arm: its designs' own) for every design and drive; ``bandwidth_tolerance``:
    the search's bracket (design/settings.ControllerSettings; None: its steps only).  The
    relative reading:
    ``relative_payload_kg`` (kg) on the ``relative_grid`` x ``relative_grid`` workspace,
    over ``mass_factors``."""

    mass_factors: tuple[float, ...] = (
        0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0,
        2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 3.75, 4.0,
    )  # fmt: skip
    closed_loop_factors: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0, 3.0)
    payloads_kg: tuple[float, ...] | dict[str, tuple[float, ...]] = (0.0, 5.0, 10.0)
    balance_payload_kg: float = 0.0
    step_factor: float = 1.0
    min_error_reduction: float = 0.10
    max_power_rise: float = 0.10
    bandwidth_factors: tuple[float, ...] = (0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5)
    bandwidth_payloads_kg: tuple[float, ...] | dict[str, tuple[float, ...]] = (0.0, 5.0, 10.0)
    headline_payload_kg: float | dict[str, float] = 10.0
    resonance_ratio: float = 3.0
    structural_resonance_rad_per_s: float | dict[str, float | None] | None = None
    bandwidth_tolerance: float | None = 0.01
    relative_payload_kg: float | dict[str, float] = 10.0
    relative_grid: int = 25


@dataclass(frozen=True)
class BandwidthSweep:
    """One arm's max_bandwidth sweep: the mass factors, the one resonance every design was
    given (rad/s; None: each design's own), and per payload-range top P (kg) a series:
    ``w`` (the fastest drive's, rad/s, None: no feasible servo), ``w_drives`` (each
    drive's, rad/s; None), ``ceiling`` (each drive's ceiling, rad/s; None when not
    planned), ``resonance`` (each drive's omega_R, rad/s; None), ``limit`` (what set w:
    optimisation/tuning.Bandwidth.limit), ``kp`` and ``kd`` (per drive, N m/rad and
    N m s/rad; None), ``reason`` (the tuning search's) and, at payload P,
    BANDWIDTH_METRICS (NaN where infeasible); the CSV rows (every payload of every
    range)."""

    factors: tuple[float, ...]
    override_rad_per_s: float | None
    series: dict
    rows: tuple[dict, ...]

    def value(self, top: float, key: str, i: int) -> float | None:
        """Range ``top``'s ``key`` at factor index ``i``, None where NaN (infeasible)."""
        x = self.series[top][key][i]
        return None if x is None or not np.isfinite(x) else float(x)

    def ceilings(self, top: float, i: int) -> tuple[float, float, float] | None:
        """Each drive's ceiling (rad/s) of range ``top`` at factor index ``i`` (None: not
        planned)."""
        return self.series[top]["ceiling"][i]

    def feasible_factors(self, top: float) -> list[float]:
        """The factors with a feasible servo for range ``top``, lightest first."""
        return [f for f, w in zip(self.factors, self.series[top]["w"]) if w is not None]

    def heaviest_feasible_factor(self, top: float) -> float | None:
        """The heaviest factor with a feasible servo for range ``top``; None: none."""
        return max(self.feasible_factors(top), default=None)

    def best(self, top: float) -> tuple[float, float] | None:
        """(factor, settled error mm) of range ``top``'s feasible, settled design with the
        smallest settled error at payload P; None if there is none."""
        s = self.series[top]
        ok = [
            (e, f)
            for f, w, e, st in zip(self.factors, s["w"], s["settled_error_max_mm"], s["settled"])
            if w is not None and st >= 1.0
        ]
        return None if not ok else (min(ok)[1], min(ok)[0])


@dataclass(frozen=True)
class TrackingSweep:
    """One arm's dense sweep at perfect tracking, one entry per mass factor: the
    re-balanced counterweight (kg), the tuned Kp (N m/rad, per joint), the metrics
    (gains -> payload kg -> TRACKING_METRICS name -> values), the payload deflection of
    the geometrically bigger tube (payload kg -> mm; empty lists without a tube) and the
    sweep.csv rows."""

    counterweights_kg: tuple[float, ...]
    kp_tuned: tuple[np.ndarray, ...]
    metrics: dict
    deflection_bigger_tube_mm: dict
    rows: tuple[dict, ...]


@dataclass(frozen=True)
class LoopRun:
    """One closed-loop run: mass factor, gains, payload (kg), its per_payload_metrics
    row (LOOP_METRICS, ``failed``, ``reason``) and whether a drive hit its torque limit."""

    factor: float
    gains: str
    payload_kg: float
    row: dict
    saturated: bool


@dataclass(frozen=True)
class ArmResult:
    """One arm: its payloads (kg, ascending), the preset's link-3 mass (kg), the dense
    sweep's mass factors (multiples of it) and masses (kg; dense sweep and closed loop),
    the base design's counterweight (kg) and fixed Kp (N m/rad per drive), the
    perfect-tracking sweep (``sweep``: counterweights, tuned Kp, metrics) and the bigger
    tube's deflection, the closed-loop runs and their series (gains -> payload kg ->
    metric -> one value per closed-loop factor, plus ``failed`` and ``saturated``), the
    drive-limit mass per payload (kg, None: none swept), where the extra mass stops paying
    ((gains, payload kg) -> kg, None: nowhere; payloads above 0), the CSV rows, the
    max_bandwidth sweep and its headline payload (kg), the relative reading (quantity ->
    one value per ``masses_kg``) at its payload (kg) and its rows, and the arm's
    findings.json numbers (numbers.arm_numbers of the rest)."""

    label: str
    payloads_kg: tuple[float, ...]
    link3_mass_kg: float
    factors: tuple[float, ...]
    masses_kg: tuple[float, ...]
    loop_factors: tuple[float, ...]
    loop_masses_kg: np.ndarray
    has_tube: bool
    base_counterweight_kg: float
    fixed_kp_N_m_per_rad: tuple[float, ...]
    sweep: TrackingSweep
    runs: tuple[LoopRun, ...]
    loop: dict
    drive_limit_kg: dict
    stop_paying_mass_kg: dict
    loop_rows: tuple[dict, ...]
    bandwidth: BandwidthSweep
    headline_payload_kg: float
    relative: dict
    relative_payload_kg: float
    relative_rows: tuple[dict, ...]
    numbers: dict = field(default_factory=dict)

    @property
    def tracking(self) -> dict:
        """The perfect-tracking metrics: gains -> payload kg -> metric -> one per factor."""
        return self.sweep.metrics

    @property
    def deflection_bigger_tube_mm(self) -> dict:
        """The bigger tube's payload deflection: payload kg -> mm per factor."""
        return self.sweep.deflection_bigger_tube_mm

    @property
    def sweep_rows(self) -> tuple[dict, ...]:
        """sweep.csv's rows of this arm."""
        return self.sweep.rows

    @property
    def compared_indices(self) -> tuple[int, int]:
        """Indices in ``factors`` of the preset mass (1x) and of the factor nearest 2x."""
        f = self.factors
        return f.index(1.0), int(np.argmin(np.abs(np.array(f) - 2.0)))

    @property
    def compared_factor(self) -> float:
        """The swept factor nearest 2x, compared with the preset's mass."""
        return self.factors[self.compared_indices[1]]

    def _at_compared(self, values) -> tuple[float, float]:
        k1, k2 = self.compared_indices
        return values[k1], values[k2]

    def settled_error_static_mm(self, gains: str, payload_kg: float) -> tuple[float, float]:
        """The static settled error (mm) at 1x and at the compared factor."""
        return self._at_compared(self.tracking[gains][payload_kg]["settled_error_static_mm"])

    def error_ratio(self, gains: str, payload_kg: float) -> float:
        """The static settled error at the compared factor over that at 1x (-)."""
        e1, e2 = self.settled_error_static_mm(gains, payload_kg)
        return e2 / e1

    def peak_power_W(self, payload_kg: float) -> tuple[float, float]:
        """Re-tuned gains' peak power (W) at 1x and at the compared factor."""
        return self._at_compared(self.tracking["tuned"][payload_kg]["peak_total_power_W"])

    def power_ratio(self, payload_kg: float) -> float:
        """Re-tuned gains' peak power at the compared factor over that at 1x (-)."""
        p1, p2 = self.peak_power_W(payload_kg)
        return p2 / p1

    def energy_J(self, payload_kg: float) -> tuple[float, float]:
        """Re-tuned gains' energy per cycle (J) at 1x and at the compared factor."""
        return self._at_compared(self.tracking["tuned"][payload_kg]["energy_per_cycle_J"])

    def energy_ratio(self, payload_kg: float) -> float:
        """Re-tuned gains' energy per cycle at the compared factor over that at 1x (-)."""
        e1, e2 = self.energy_J(payload_kg)
        return e2 / e1

    @property
    def tuned_kp_ratio(self) -> list[float]:
        """The re-tuned Kp at the compared factor over that at 1x, per drive (-)."""
        k1, k2 = self.compared_indices
        return list(self.sweep.kp_tuned[k2] / self.sweep.kp_tuned[k1])

    def deflection_mm(self, payload_kg: float) -> tuple[float, float] | None:
        """The tube's payload deflection (mm) at 1x and at the compared factor (None
        without a tube)."""
        tuned = self.tracking["tuned"][payload_kg]
        if "payload_deflection_max_mm" not in tuned:
            return None
        return self._at_compared(tuned["payload_deflection_max_mm"])

    def thicker_tube_deflection_mm(self, payload_kg: float) -> float:
        """The geometrically bigger tube's payload deflection at the compared factor (mm)."""
        return self.deflection_bigger_tube_mm[payload_kg][self.compared_indices[1]]

    def relative_at_compared(self, quantity: str) -> tuple[float, float]:
        """The relative reading's ``quantity`` at 1x and at the compared factor."""
        return self._at_compared(self.relative[quantity])

    def relative_falls_with_mass(self, quantity: str) -> bool:
        """Whether the relative reading's ``quantity`` never rises with link mass."""
        return bool(np.all(np.diff(self.relative[quantity]) <= 1e-12))

    def loop_run(self, gains: str, factor: float, payload_kg: float) -> LoopRun:
        """The closed-loop run with these gains, mass factor and payload (kg)."""
        key = (gains, factor, payload_kg)
        return next(r for r in self.runs if (r.gains, r.factor, r.payload_kg) == key)


@dataclass(frozen=True)
class Result:
    """Every arm's result, the max_bandwidth ceiling's ``resonance_ratio`` r, and
    findings.json's numbers (numbers.numbers of the arms)."""

    arms: tuple[ArmResult, ...]
    resonance_ratio: float
    numbers: dict = field(default_factory=dict)
