"""Metrics of the controller's model of the design: its tuning (natural frequency and gains,
the ones ``tuning: max_bandwidth`` chose) and what its gravity database costs."""

from __future__ import annotations

import numpy as np

from optimisation.evaluation import Evaluation
from optimisation.metrics.registry import design_metric


@design_metric("gravity_table_error_max_N_m", unit="N m")
def gravity_table_error(ev: Evaluation) -> float | None:
    """max |interpolated - exact| static torque (T2s or T3s) of the controller's gravity
    database at the centres of its cells and of their edges (where bilinear interpolation
    errs most), against the closed-form static torques of the same model (N m): what the
    table's resolution costs."""
    from design.mass_properties import paper_parameters
    from models import paper
    from models.controllers import model_payload_kg

    if ev.trajectory is None or ev.settings.controller == "computed_torque":
        return None
    model = ev.controller_model
    p = paper_parameters(
        model.design, payload_kg=model_payload_kg(ev.design, ev.settings.controller_settings)
    )
    db = model.gravity
    g2 = np.concatenate([db.theta2_rad, 0.5 * (db.theta2_rad[1:] + db.theta2_rad[:-1])])
    g3 = np.concatenate([db.theta3_rad, 0.5 * (db.theta3_rad[1:] + db.theta3_rad[:-1])])
    a, b = np.meshgrid(g2, g3, indexing="ij")
    q = np.stack([np.zeros(a.size), a.ravel(), b.ravel()], -1)
    return float(np.abs(db(q) - paper.static_torque(p, q))[:, 1:].max())


@design_metric("natural_frequency_rad_per_s", unit="rad/s")
def natural_frequency(ev: Evaluation) -> float | None:
    """The servo's natural frequency w (rad/s): the study's, or under ``tuning:
    max_bandwidth`` the largest feasible one found for this design (optimisation/tuning.py);
    None when that search found none."""
    if not _tuned(ev):
        return None
    return float(ev.settings.controller_settings.natural_frequency_rad_per_s)


def _tuned(ev: Evaluation) -> bool:
    """Whether the design has a tuning: planned, and under max_bandwidth one was found (a
    design the search fails has no runs)."""
    tuning = ev.settings.controller_settings.tuning
    return ev.trajectory is not None and (tuning != "max_bandwidth" or bool(ev.runs))


def _gain(ev: Evaluation, name: str, j: int) -> float | None:
    if not _tuned(ev):
        return None
    return float(getattr(ev.controller_model, name)[j])


def _register_gains() -> None:
    """kp_{drive}_N_m_per_rad and kd_{drive}_N_m_s_per_rad: the servo gains in actuated
    coordinates (models/controllers.servo_gains)."""
    from design.arm import JOINT_NAMES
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
