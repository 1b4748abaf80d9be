"""What a study's metrics read of a closed-loop run's time series, as one typed summary.

The metrics of optimisation/metrics/ that reduce a run's series to a number (RMS torque,
positive work, the tool error's maximum and RMS, the supply power's peak, the torque
margin and whether every torque stayed below its envelope) read a ``RunSummary``.  It
comes either from a logged run (``RunSummary.of_log``: Drake's ``simulate``, ``evaluate``'s
runs, the batch engine with logs) or from the compiled loop's running accumulators
(models/batch/loop.py folds ``fold``'s quantities at the same samples without writing a
series; ``RunSummary.of_accumulators`` reads them), and the two agree to 1e-9
(tests/test_models/test_batch_loop.py).  The per-sample quantities are written once: the
motoring power max(u y', 0) and the envelope's available torque (models/batch/scalar.py's
``envelope_bounds``) here and in the kernel alike.

Accumulator columns of a run (``WIDTH``): sum u^2 (3), positive work by the trapezoid
rule (3, J), max tool error (m), sum of its squares, max supply power sum_i L_i |y_i'|
(W), min torque margin (3), whether every |u| < available (1 - LIMIT_TOLERANCE) (1 or 0),
the sample count, the last sample's motoring powers (3) and time (s) for the
trapezoid, and the structural peaks: |F| and |M| of each joint's reaction (N, N m) and
the bending moment at the roots of links 2 and 3 (N m; ``bending_moments`` below: the
moment's components across each link's centre line).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from design.arm import ArmDesign
from design.mass_properties import tube_second_moment_m4
from models.drive_limits import LIMIT_TOLERANCE
from models.drives import TorqueEnvelope
from models.plant import actuation_matrix

SUM_U2, WORK, TOOL_MAX, TOOL_SUM2, SUPPLY_MAX, MARGIN, WITHIN, COUNT, LAST_P, LAST_T = (
    0,
    3,
    6,
    7,
    8,
    9,
    12,
    13,
    14,
    17,
)
#: Then the peak |F| and |M| each joint transmits (3 each) and the root bending moments
#: of links 2 and 3 (2).
FORCE, MOMENT, BENDING = 18, 21, 24
#: Then, folded at the log's samples only (models/batch/log_summary.py): the peak drive
#: speeds |y'| (3, rad/s); the first sample breaking a drive limit (time, s, or -1: none;
#: its u (3) and v (3)); the peak payload deflection |d| and total error |e + d| (m);
#: the coupling's sums of |C v|^2 and |M vdot|^2 (vdot: np.gradient of the samples' v),
#: the peaks over the shoulder and elbow drives of the waist rate's torque |B^-1 (C v -
#: C v')| and of the inertial |B^-1 M vdot| (N m), the last two samples' v and the last
#: sample's M (M11, M22, M23, M33: the ring for vdot's central difference); the log
#: samples folded; along the reference, inverse dynamics' peak |u| (3), peak total and
#: supply power (W), positive work (J) and the last sample's total motoring power (W).
LOG_SPEED, VIOLATION_T, VIOLATION_U, VIOLATION_V = 26, 29, 30, 33
DEFLECTION, TOTAL_ERROR = 36, 37
CV2, MA2, WAIST_DELTA, WAIST_INERTIAL, RING_M, RING_V, RING_V2, LOG_COUNT = (
    38,
    39,
    40,
    41,
    42,
    46,
    49,
    52,
)
REF_TORQUE, REF_TOTAL_POWER, REF_SUPPLY, REF_WORK, REF_LAST_P = 53, 56, 57, 58, 59
WIDTH = 60
#: The settling windows' columns (models/batch/log_summary.py): sum, min and max of the
#: tool error (m) and the samples folded, per set-point.
SETTLE_SUM, SETTLE_MIN, SETTLE_MAX, SETTLE_COUNT, SETTLE_WIDTH = 0, 1, 2, 3, 4


def empty_accumulators(n: int) -> np.ndarray:
    """(n, WIDTH) accumulators before the first sample."""
    out = np.zeros((n, WIDTH))
    out[:, MARGIN : MARGIN + 3] = np.inf
    out[:, WITHIN] = 1.0
    out[:, VIOLATION_T] = -1.0
    return out


def empty_settling(n: int, stops: int) -> np.ndarray:
    """(n, stops, SETTLE_WIDTH) settling windows' accumulators before the first sample."""
    out = np.zeros((n, stops, SETTLE_WIDTH))
    out[:, :, SETTLE_MIN] = np.inf
    out[:, :, SETTLE_MAX] = -np.inf
    return out


@dataclass(frozen=True)
class RunSummary:
    """A run's series reduced: RMS motor torque (3,) (N m), positive work per drive (3,)
    (J, the trapezoid rule over the samples), the tool error's max and RMS (m), the peak
    supply power sum_i L_i |y_i'| (W), the torque margin min (available - |u|) / limit
    (3,) and whether every sample's |u| < available (1 - LIMIT_TOLERANCE), over
    ``samples`` samples; the structural peaks: max |F| (3,) (N) and |M| (3,) (N m) of each
    joint's reaction and the root bending moments of links 2 and 3 (2,) (N m)."""

    samples: int
    rms_torque_N_m: np.ndarray
    positive_work_J: np.ndarray
    tool_error_max_m: float
    tool_error_rms_m: float
    peak_supply_power_W: float
    torque_margin: np.ndarray
    torque_within: bool
    peak_reaction_force_N: np.ndarray
    peak_reaction_moment_N_m: np.ndarray
    peak_bending_moment_N_m: np.ndarray
    # The compiled loop's own, folded at the log's samples (models/batch/log_summary.py);
    # None from a log, whose metrics read the log itself (the same per-sample formulas).
    log: LogSummary | None = None

    @classmethod
    def of_log(cls, design: ArmDesign, run) -> RunSummary:
        """From a logged run (a ``SimulationResult``) of ``design`` (the arm it simulated)."""
        u, v, t = run.motor_torque_N_m, run.v_rad_per_s, run.t_s
        envelope = TorqueEnvelope.of(design)
        limit = envelope.torque_limit_N_m
        available = envelope.available_N_m(u, v)
        e = run.tool_error_m
        n = len(t)
        return cls(
            samples=n,
            rms_torque_N_m=np.sqrt(np.mean(u**2, 0)),
            positive_work_J=np.trapezoid(np.maximum(drive_power_W(design, u, v), 0.0), t, axis=0),
            tool_error_max_m=float(e.max()),
            tool_error_rms_m=float(np.sqrt(np.mean(e**2))),
            peak_supply_power_W=float(supply_power_W(design, v).max()),
            torque_margin=((available - np.abs(u)) / limit).min(0) if n else np.ones(3),
            torque_within=bool(np.all(np.abs(u) < available * (1.0 - LIMIT_TOLERANCE))),
            peak_reaction_force_N=np.linalg.norm(run.reaction_force_N, axis=2).max(0),
            peak_reaction_moment_N_m=np.linalg.norm(run.reaction_moment_N_m, axis=2).max(0),
            peak_bending_moment_N_m=bending_moments(run.reaction_moment_N_m).max(0),
        )

    @classmethod
    def of_accumulators(cls, row: np.ndarray, settling: np.ndarray | None = None) -> RunSummary:
        """From a run's accumulators (WIDTH,) (models/batch/loop.py's) and its settling
        windows' (stops, SETTLE_WIDTH); without them (None: perfect tracking's kernel,
        models/batch/tracking.py, which folds no log samples and keeps its log) no
        ``log``, so the metrics read the log."""
        n = int(row[COUNT])
        return cls(
            samples=n,
            rms_torque_N_m=np.sqrt(row[SUM_U2 : SUM_U2 + 3] / n),
            positive_work_J=row[WORK : WORK + 3].copy(),
            tool_error_max_m=float(row[TOOL_MAX]),
            tool_error_rms_m=float(np.sqrt(row[TOOL_SUM2] / n)),
            peak_supply_power_W=float(row[SUPPLY_MAX]),
            torque_margin=row[MARGIN : MARGIN + 3].copy(),
            torque_within=bool(row[WITHIN]),
            peak_reaction_force_N=row[FORCE : FORCE + 3].copy(),
            peak_reaction_moment_N_m=row[MOMENT : MOMENT + 3].copy(),
            peak_bending_moment_N_m=row[BENDING : BENDING + 2].copy(),
            log=None if settling is None else LogSummary.of_accumulators(row, settling),
        )


@dataclass(frozen=True)
class LogSummary:
    """What the compiled loop folds at the log's samples for the metrics that read them:
    the peak drive speeds |y'| (3,) (rad/s); the first sample breaking a drive limit as
    (t (s), u (3,), v (3,)), or None; the peak payload deflection and total tool error
    (m; deflection None without tube links); the coupling's sums of |C v|^2 and |M vdot|^2
    over ``samples`` samples; the peaks over the shoulder and elbow drives of the waist
    rate's torque and of the inertial torque (N m); along the reference, inverse
    dynamics' peak |u| (3,) (N m), peak total and supply power (W) and positive work (J);
    per set-point, the tool error's mean and spread (max - min) over its settling window
    (m; models/settling.py)."""

    samples: int
    peak_speed_rad_per_s: np.ndarray
    first_violation: tuple | None
    payload_deflection_max_m: float | None
    total_error_max_m: float
    coupling_sums: tuple[float, float]
    waist_torque_max_N_m: float
    waist_inertial_max_N_m: float
    reference_peak_torque_N_m: np.ndarray
    reference_peak_total_power_W: float
    reference_peak_supply_power_W: float
    reference_energy_J: float
    settled_error_mean_m: np.ndarray
    settling_spread_m: np.ndarray

    @classmethod
    def of_accumulators(cls, row: np.ndarray, settling: np.ndarray) -> LogSummary:
        """From a run's accumulators (WIDTH,) and settling windows (stops, SETTLE_WIDTH)."""
        window = settling
        count = window[:, SETTLE_COUNT]
        violation = None
        if row[VIOLATION_T] >= 0.0:
            u, v = row[VIOLATION_U : VIOLATION_U + 3], row[VIOLATION_V : VIOLATION_V + 3]
            violation = (float(row[VIOLATION_T]), u.copy(), v.copy())
        return cls(
            samples=int(row[LOG_COUNT]),
            peak_speed_rad_per_s=row[LOG_SPEED : LOG_SPEED + 3].copy(),
            first_violation=violation,
            payload_deflection_max_m=None if row[DEFLECTION] < 0.0 else float(row[DEFLECTION]),
            total_error_max_m=float(row[TOTAL_ERROR]),
            coupling_sums=(float(row[CV2]), float(row[MA2])),
            waist_torque_max_N_m=float(row[WAIST_DELTA]),
            waist_inertial_max_N_m=float(row[WAIST_INERTIAL]),
            reference_peak_torque_N_m=row[REF_TORQUE : REF_TORQUE + 3].copy(),
            reference_peak_total_power_W=float(row[REF_TOTAL_POWER]),
            reference_peak_supply_power_W=float(row[REF_SUPPLY]),
            reference_energy_J=float(row[REF_WORK]),
            settled_error_mean_m=window[:, SETTLE_SUM] / np.maximum(count, 1.0),
            settling_spread_m=window[:, SETTLE_MAX] - window[:, SETTLE_MIN],
        )


def drive_power_W(design: ArmDesign, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """P_i = u_i y_i' at each sample, (n, 3), W: the drives' motor torques u (N m) times
    their speeds y' = B^T v (v the joint rates, rad/s); < 0 braking."""
    return u * (v @ actuation_matrix(design.elbow_actuation))


def supply_power_W(design: ArmDesign, v: np.ndarray) -> np.ndarray:
    """sum_i L_i |y_i'| at each sample (n,), W, with y' = B^T v the drives' speeds at joint
    rates v (rad/s) and L_i their torque limits: the power a constant-pressure hydraulic
    supply delivers (optimisation/metrics/actuator.py's peak_supply_power_W says why)."""
    speeds = np.abs(v @ actuation_matrix(design.elbow_actuation))
    return (speeds * np.array([d.torque_limit_N_m for d in design.drives.as_tuple()])).sum(1)


def bending_moments(moments: np.ndarray) -> np.ndarray:
    """The bending moments at the roots of link 2 (across its x axis: the shoulder
    reaction's y, z components) and link 3 (across its z axis: the elbow's x, y), (n, 2),
    N m, from the reaction moments (n, 3, 3) (joint, component in the child's frame)."""
    return np.stack(
        [
            np.hypot(moments[:, 1, 1], moments[:, 1, 2]),
            np.hypot(moments[:, 2, 0], moments[:, 2, 1]),
        ],
        -1,
    )


def _flexural_rigidity(arm: ArmDesign, link: str) -> float | None:
    """E I of a tube link (N m^2), None without a section and material."""
    spec = getattr(arm, link)
    if spec.section is None or spec.material is None:
        return None
    return spec.material.youngs_modulus_Pa * tube_second_moment_m4(spec.section)


def deflection_constants(arm: ArmDesign, payload_kg: float) -> tuple | None:
    """(P, l2, l3, tube length of link 3, E I2, E I3) of scalar.payload_deflection (N, m,
    N m^2) for ``arm`` carrying ``payload_kg``; None unless both links have tube
    sections."""
    ei2, ei3 = _flexural_rigidity(arm, "link2"), _flexural_rigidity(arm, "link3")
    if ei2 is None or ei3 is None:
        return None
    l3 = arm.gripper.tool_distance_m
    le = min(arm.link3.length_m, l3)
    return payload_kg * arm.gravity_m_per_s2, arm.link2.length_m, l3, le, ei2, ei3
