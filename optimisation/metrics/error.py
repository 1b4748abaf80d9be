"""Positional error of the tool point under the gripper load (mm).

The error is the Cartesian distance between the tool point of the simulated
arm and that of the reference, |p_WT(q) - p_WT(q_ref)|, in the world frame.
Each payload case is a run; the design's value is the worst case.
"""

from __future__ import annotations

import numpy as np

from models.kinematics import tool_position
from models.simulation import SimulationResult
from optimisation.evaluation import Evaluation
from optimisation.metrics.registry import run_metric


def settled_indices(run: SimulationResult, trajectory) -> list[int]:
    """The log samples at the end of each set-point's dwell (the last before the arm leaves)."""
    return [
        max(0, int(np.searchsorted(run.t_s, s.t_leave_s, side="right")) - 1)
        for s in trajectory.stops
    ]


def settled_errors_m(ev: Evaluation, run: SimulationResult) -> np.ndarray:
    """The tool error at the end of each set-point's dwell, one per stop, m."""
    return run.tool_error_m[settled_indices(run, ev.trajectory)]


def closed_loop(run: SimulationResult) -> bool:
    """True for a simulated run (not the perfect-tracking inverse-dynamics one)."""
    return run.fidelity == "closed_loop"


@run_metric("tool_error_max_mm", unit="mm")
def tool_error_max_mm(ev: Evaluation, run) -> float | None:
    """max over the task of |p_tool - p_tool,ref| (mm; closed-loop runs)."""
    return float(run.tool_error_m.max() * 1e3) if closed_loop(run) else None


@run_metric("tool_error_rms_mm", unit="mm")
def tool_error_rms_mm(ev: Evaluation, run) -> float | None:
    """RMS over the task of |p_tool - p_tool,ref| (mm; closed-loop runs)."""
    return float(np.sqrt(np.mean(run.tool_error_m**2)) * 1e3) if closed_loop(run) else None


@run_metric("settled_error_max_mm", unit="mm")
def settled_error_max_mm(ev: Evaluation, run) -> float | None:
    """max over the set-points of the tool error at the end of the dwell (mm; closed-loop)."""
    return float(settled_errors_m(ev, run).max() * 1e3) if closed_loop(run) else None


@run_metric("settled_error_static_mm", unit="mm")
def settled_error_static_mm(ev: Evaluation, run) -> float | None:
    """max over the set-points of the tool error at the servo's static rest pose carrying
    the payload its model does not know: u_law(q) = B^-1 G_true(q) solved for q (mm).
    The closed loop's settled error without simulating the approach (pd_gravity_table and
    computed_torque only: measured within 2% and 0.1% of the simulated settled error)."""
    from models.perfect_tracking import static_settled_pose

    if ev.trajectory is None or ev.settings.controller not in (
        "pd_gravity_table",
        "computed_torque",
    ):
        # Sliding mode's switching terms and MRAC's adapted gains set their rest pose
        # (their measured settled errors differ from this balance by up to 10x).
        return None
    design, model = ev.design, ev.controller_model
    if run.extras.get("plant_error"):  # a plant error's arm; the controller's model nominal
        from dataclasses import replace

        design = ev.run_design(run)
        model = replace(model, design=design)  # static_settled_pose's true arm
    errors = []
    for stop in ev.trajectory.stops:
        q = static_settled_pose(
            model,
            ev.settings.controller_settings,
            ev.settings.controller,
            q_ref=stop.q,
            payload_kg=run.payload_kg,
        )
        errors.append(np.linalg.norm(tool_position(design, q) - tool_position(design, stop.q)))
    return float(max(errors) * 1e3)
