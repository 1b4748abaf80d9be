"""Metrics of the controller's model of the design: its tuning (bandwidth and gains,
the ones ``tuning: max_bandwidth`` chose) and what its gravity table costs."""

from __future__ import annotations

import numpy as np

from design.arm import JOINT_NAMES
from models.batch.compiled import kernel, runtime
from models.batch.gravity import GravityTables
from models.batch.kernel import _mass_and_bias
from models.batch.loop import _gravity_arrays, gravity_axis, gravity_blend
from optimisation.evaluation import Evaluation
from optimisation.metrics.registry import batched_design_metric, design_metric
from optimisation.results.rows import BANDWIDTH_COLUMNS


@batched_design_metric("gravity_table_error_max_N_m", unit="N m")
def gravity_table_error(evs) -> list[float | None]:
    """max |interpolated - exact| static torque (T2s or T3s) of the controller's gravity
    table at the centres of its cells and of their edges (where bilinear interpolation
    errs most), against the closed-form static torques of the same model (N m): what the
    table's resolution costs; None for a law that does not read its table."""
    from design.settings import uses_gravity_table
    from models.batch.arm import ArmDynamics
    from models.controllers import model_payload_kg

    out: list[float | None] = [None] * len(evs)
    which = [
        k
        for k, ev in enumerate(evs)
        if ev.trajectory is not None and uses_gravity_table(ev.settings.controller_settings)
    ]
    if not which:
        return out
    models = [evs[k].controller_model for k in which]
    payloads = [model_payload_kg(evs[k].design, evs[k].settings.controller_settings) for k in which]
    coef = [ArmDynamics.of(m.design, payload_kg=p).coefficients() for m, p in zip(models, payloads)]
    axes = (
        [_probes(m.gravity.theta2_rad) for m in models],
        [_probes(m.gravity.theta3_rad) for m in models],
    )
    a, b = (_padded(x) for x in axes)
    # Built row by row, so C order whatever the number of designs (a transpose is F order
    # from two rows on: one more compile of the kernel for the same arithmetic).
    counts = np.array([[x2.size, x3.size] for x2, x3 in zip(*axes)], np.int64)
    table = _gravity_arrays(GravityTables.stack([m.gravity for m in models]))
    for k, value in zip(which, _table_errors(table, np.array(coef, float), a, b, counts)):
        out[k] = float(value)
    return out


def _probes(nodes: np.ndarray) -> np.ndarray:
    """A table axis's nodes and the midpoints between them (rad)."""
    return np.concatenate([nodes, 0.5 * (nodes[1:] + nodes[:-1])])


def _padded(rows: list[np.ndarray]) -> np.ndarray:
    """Rows of different lengths as one (n, longest) array, zeros after each row's end."""
    out = np.zeros((len(rows), max(x.size for x in rows)))
    for r, x in enumerate(rows):
        out[r, : x.size] = x
    return out


@kernel
def _table_errors(table, coef, a, b, counts):
    """Per design r: max over the poses a[r] x b[r] (theta2, theta3; rad; its first
    counts[r] of each) of |T2s, T3s looked up - G| (N m): its table looked up as the
    compiled closed loop looks it up (models/batch/loop.py's ``_gravity``: each axis's
    cell and fraction, ``gravity_axis``, taken once per probe angle, then the blend), G
    the closed form at rest (scalar.py's ``mass_and_bias``, coefficients coef[r])."""
    out = np.empty(coef.shape[0])
    looked_up = np.empty(3)
    for r in range(coef.shape[0]):
        ar, br = a[r, : counts[r, 0]], b[r, : counts[r, 1]]
        sa, ca, sb, cb = np.sin(ar), np.cos(ar), np.sin(br), np.cos(br)
        cell_a, frac_a = np.empty(ar.size, np.int64), np.empty(ar.size)
        cell_b, frac_b = np.empty(br.size, np.int64), np.empty(br.size)
        for x in range(ar.size):
            cell_a[x], frac_a[x] = gravity_axis(table, r, runtime(0), ar[x])
        for y in range(br.size):
            cell_b[y], frac_b[y] = gravity_axis(table, r, runtime(1), br[y])
        worst = 0.0
        for x in range(ar.size):
            for y in range(br.size):
                gravity_blend(table, r, cell_a[x], cell_b[y], frac_a[x], frac_b[y], looked_up)
                g = _mass_and_bias(
                    coef[r], sa[x], ca[x], sb[y], cb[y], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
                )
                worst = max(worst, abs(looked_up[1] - g[5]), abs(looked_up[2] - g[6]))
        out[r] = worst
    return out


def bandwidth(ev: Evaluation, j: int) -> float | None:
    """Drive j's servo bandwidth w_j (rad/s): the study's, or under ``tuning:
    max_bandwidth`` the one found for this design (optimisation/tuning.py); None when that
    search found none, and where w sets nothing (given gains of a law that reads w only
    through them: models/controllers.bandwidth_sets_anything)."""
    from models.controllers import bandwidth_sets_anything

    cs = ev.settings.controller_settings
    if not _tuned(ev) or not bandwidth_sets_anything(ev.settings.controller, cs):
        return None
    return cs.drive_bandwidths_rad_per_s()[j]


def _tuned(ev: Evaluation) -> bool:
    """Whether the design has a tuning: planned, and under max_bandwidth one was found (a
    design without a feasible servo has its infeasibility instead)."""
    tuning = ev.settings.controller_settings.tuning
    found = ev.infeasibility is None and bool(ev.runs)
    return ev.trajectory is not None and (tuning != "max_bandwidth" or found)


@design_metric("bandwidth_scale", unit="")
def bandwidth_scale(ev: Evaluation) -> float | None:
    """max_bandwidth's scale alpha in (0, 1]: every drive's w is alpha times its own
    ceiling (optimisation/tuning.py); None without a feasible servo or under another
    tuning."""
    if ev.bandwidth is None or ev.infeasibility is not None:
        return None
    return ev.bandwidth.scale


@design_metric("bandwidth_scale_low", unit="")
def scale_low(ev: Evaluation) -> float | None:
    """The low (feasible) end of max_bandwidth's final bracket on alpha: the chosen alpha
    (1 when every drive at its ceiling is feasible); None without a feasible servo."""
    if ev.bandwidth is None or ev.infeasibility is not None:
        return None
    return float(ev.bandwidth.bracket[0])


@design_metric("bandwidth_scale_high", unit="")
def scale_high(ev: Evaluation) -> float | None:
    """The high end of max_bandwidth's final bracket on alpha: the lowest scale found
    infeasible above the chosen one (1 when that is feasible); the edge of feasibility
    lies in [low, high]."""
    if ev.bandwidth is None or ev.infeasibility is not None:
        return None
    return float(ev.bandwidth.bracket[1])


@design_metric("drive_limit_violation", unit="")
def drive_limit_violation(ev: Evaluation) -> float | None:
    """A design without a feasible servo: how far it is from feasibility, > 0
    (optimisation/tuning.infeasibility: the worst drive's demand over what it gives, minus
    1, at perfect tracking; or the servo's at w_min; or w_min over the resonance ceiling,
    minus 1).  None for a design with a servo."""
    return None if ev.infeasibility is None else ev.infeasibility.violation


@design_metric("binding_payload_kg", unit="kg")
def binding_payload(ev: Evaluation) -> float | None:
    """The payload (kg) of the run whose drive limit stopped a design without a feasible
    servo (``binding_limit``, ``binding_drive``)."""
    return None if ev.infeasibility is None else ev.infeasibility.payload_kg


@design_metric("binding_time_s", unit="s")
def binding_time(ev: Evaluation) -> float | None:
    """The time in the cycle (s) at which the binding limit is met."""
    return None if ev.infeasibility is None else ev.infeasibility.time_s


def _gain(ev: Evaluation, name: str, j: int) -> float | None:
    if not _tuned(ev):
        return None
    return float(getattr(ev.controller_model, name)[j])


def _register_gains() -> None:
    """kp_{drive}_N_m_per_rad and kd_{drive}_N_m_s_per_rad: the servo gains in actuated
    coordinates (models/controllers.servo_gains)."""
    from optimisation.metrics.registry import METRICS, Metric

    for j, joint in enumerate(JOINT_NAMES):
        for name, unit, suffix, what in (
            ("kp", "N m/rad", "N_m_per_rad", "proportional"),
            ("kd", "N m s/rad", "N_m_s_per_rad", "derivative"),
        ):
            key = f"{name}_{joint}_{suffix}"
            doc = f"The {joint} drive's {what} gain {name.upper()} ({unit}, actuated coordinates)."
            METRICS[key] = Metric(
                key, doc, unit, "controller", lambda ev, n=name, j=j: _gain(ev, n, j)
            )


_register_gains()


def _register_resonances() -> None:
    """Per drive: bandwidth_{drive}_rad_per_s (``bandwidth``), resonance_{drive}_rad_per_s,
    its first resonance on the task, sqrt(k / J) (models/resonance.py; None for a rigid
    axis or another tuning), and bandwidth_ceiling_{drive}_rad_per_s, the ceiling it sets."""
    from optimisation.metrics.registry import METRICS, Metric

    def value(ev: Evaluation, j: int) -> float | None:
        r = ev.bandwidth.resonance if ev.bandwidth is not None else None
        w = None if r is None else r.omega_rad_per_s[j]
        return None if w is None or not np.isfinite(w) else float(w)

    def ceiling(ev: Evaluation, j: int) -> float | None:
        return None if ev.bandwidth is None else float(ev.bandwidth.ceiling_rad_per_s[j])

    docs = (
        (
            bandwidth,
            "The {joint} drive's servo bandwidth w (rad/s; Kp = M_y w^2): the study's, or "
            "under ``tuning: max_bandwidth`` the one found for this design "
            "(optimisation/tuning.py); None when that search found none, and where w sets "
            "nothing (given gains of a law that reads w only through them).",
        ),
        (
            ceiling,
            "max_bandwidth's ceiling of the {joint} drive, min(2 pi rate / N, omega_R / r) "
            "(rad/s; design/settings.drive_ceilings_rad_per_s, omega_R its own first "
            "resonance or the study's override); None under another tuning.",
        ),
        (
            value,
            "The {joint} drive's first resonance sqrt(k / J) (rad/s): its stiffness in series "
            "with the link's bending, over its largest inertia on the task with the heaviest "
            "payload (models/resonance.py).",
        ),
    )
    for j, joint in enumerate(JOINT_NAMES):
        keys = (BANDWIDTH_COLUMNS[j], f"bandwidth_ceiling_{joint}_rad_per_s")
        for key, (fn, doc) in zip((*keys, f"resonance_{joint}_rad_per_s"), docs):
            METRICS[key] = Metric(
                key, doc.format(joint=joint), "rad/s", "controller", lambda ev, f=fn, j=j: f(ev, j)
            )


_register_resonances()
