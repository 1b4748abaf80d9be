"""Positional error of the tool point under the gripper load (mm).

The error is the Cartesian distance between the tool point of the simulated
arm and that of the reference, |p_WT(q) - p_WT(q_ref)|, in the world frame.
Each payload case is a run; the design's value is the worst case.
"""

from __future__ import annotations

import numpy as np

from models import settling
from models.kinematics import tool_position
from models.simulation import SimulationResult
from optimisation.evaluation import Evaluation
from optimisation.metrics.registry import batched_run_metric, run_metric
from optimisation.metrics.summary import log_summary, run_summary


def settled_indices(run: SimulationResult, trajectory) -> list[int]:
    """The log samples at the end of each set-point's dwell (the last before the arm leaves)."""
    return [
        max(0, int(np.searchsorted(run.t_s, s.t_leave_s, side="right")) - 1)
        for s in trajectory.stops
    ]


def settled_errors_m(ev: Evaluation, run: SimulationResult) -> np.ndarray:
    """The tool error at the end of each set-point's dwell, one per stop, m (one sample;
    the analyses use it; settled_error_max_mm averages over the settling window)."""
    return run.tool_error_m[settled_indices(run, ev.trajectory)]


#: The arm has settled at a stop when the spread (max - min) of the tool error over the
#: window is at most SETTLE_SPREAD_ABS_M or SETTLE_SPREAD_REL of the window's mean error.
SETTLE_SPREAD_ABS_M = 5e-5  # 0.05 mm, half a 0.1 mm repeatability class
SETTLE_SPREAD_REL = 0.02


def settling_windows(run: SimulationResult, trajectory) -> list[np.ndarray]:
    """Per set-point, the log samples of its settling window (models/settling.py)."""
    return settling.settling_windows(run.t_s, trajectory.stops)


def settling_stats_m(ev: Evaluation, run: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """(mean, spread) of the tool error over each set-point's settling window, m."""
    folded = log_summary(run)
    if folded is not None:
        return folded.settled_error_mean_m, folded.settling_spread_m
    e = run.tool_error_m
    windows = settling_windows(run, ev.trajectory)
    mean = np.array([e[w].mean() for w in windows])
    spread = np.array([np.ptp(e[w]) for w in windows])
    return mean, spread


def closed_loop(run: SimulationResult) -> bool:
    """True for a simulated run (not the perfect-tracking inverse-dynamics one)."""
    return run.fidelity == "closed_loop"


@run_metric("tool_error_max_mm", unit="mm")
def tool_error_max_mm(ev: Evaluation, run) -> float | None:
    """max over the task of |p_tool - p_tool,ref| (mm; closed-loop runs)."""
    return run_summary(ev, run).tool_error_max_m * 1e3 if closed_loop(run) else None


@run_metric("tool_error_rms_mm", unit="mm")
def tool_error_rms_mm(ev: Evaluation, run) -> float | None:
    """RMS over the task of |p_tool - p_tool,ref| (mm; closed-loop runs)."""
    return run_summary(ev, run).tool_error_rms_m * 1e3 if closed_loop(run) else None


@run_metric("settled_error_max_mm", unit="mm")
def settled_error_max_mm(ev: Evaluation, run) -> float | None:
    """max over the set-points of the mean tool error |p_tool - p_tool,ref| over the
    settling window, the last 25% of the dwell and at most its last 0.5 s (mm;
    closed-loop runs).  Whether the error had settled there is ``settled``."""
    return float(settling_stats_m(ev, run)[0].max() * 1e3) if closed_loop(run) else None


@run_metric("settling_spread_mm", unit="mm")
def settling_spread_mm(ev: Evaluation, run) -> float | None:
    """max over the set-points of the spread (max - min) of the tool error over the
    settling window, the last 25% of the dwell and at most 0.5 s (mm; closed-loop runs;
    0: constant, large: still approaching, or a limit cycle)."""
    return float(settling_stats_m(ev, run)[1].max() * 1e3) if closed_loop(run) else None


@run_metric("settled", unit="", worst="min")
def settled(ev: Evaluation, run) -> float | None:
    """1 when the tool error has settled at every set-point, else 0 (closed-loop runs):
    over each settling window (the last 25% of the dwell, at most 0.5 s) the spread
    max - min of the tool error is at most 0.05 mm or at most 2% of its mean there.  0
    flags an approach still under way at the dwell's end, or a sustained oscillation,
    where settled_error_max_mm is not a settled error."""
    if not closed_loop(run):
        return None
    mean, spread = settling_stats_m(ev, run)
    ok = spread <= np.maximum(SETTLE_SPREAD_ABS_M, SETTLE_SPREAD_REL * mean)
    return float(np.all(ok))


@batched_run_metric("settled_error_static_mm", unit="mm")
def settled_error_static_mm(pairs) -> list[float | None]:
    """max over the set-points of the tool error at the servo's static rest pose carrying
    the payload its model does not know: u_law(q) = B^-1 G_true(q) solved for q (mm).
    The closed loop's settled error without simulating the approach (pd_gravity_table and
    computed_torque only: measured within 2% and 0.1% of the simulated settled error)."""
    out: list[float | None] = [None] * len(pairs)
    groups: dict[tuple, list[int]] = {}  # (evaluation, plant error) -> its pairs
    for k, (ev, run) in enumerate(pairs):
        if _has_static_pose(ev):
            groups.setdefault((id(ev), run.extras.get("plant_error", "")), []).append(k)
    problems = [_balance([pairs[k] for k in members]) for members in groups.values()]
    for members, errors in zip(groups.values(), _static_errors_mm(problems)):
        for k, value in zip(members, errors):
            out[k] = value
    return out


def _has_static_pose(ev: Evaluation) -> bool:
    """Whether the evaluation's servo has a static rest pose to solve for: planned, with a
    servo, and PD-type (sliding mode's switching terms and MRAC's adapted gains set theirs:
    their measured settled errors differ from this balance by up to 10x)."""
    return (
        ev.infeasibility is None
        and ev.trajectory is not None
        and ev.settings.controller in ("pd_gravity_table", "computed_torque")
    )


def _balance(pairs) -> tuple:
    """The static balance of runs of one evaluation on one arm (one plant error case):
    (the evaluation, the true arm, the controller's model with that arm as its true one,
    every run's set-points (k, 3) and their payloads (k,), the runs)."""
    ev, run = pairs[0]
    design, model = ev.design, ev.controller_model
    if run.extras.get("plant_error"):  # a plant error's arm; the controller's model nominal
        from dataclasses import replace

        design = ev.run_design(run)
        model = replace(model, design=design)  # static_settled_poses' true arm
    stops = np.array([stop.q for stop in ev.trajectory.stops])
    q_ref = np.tile(stops, (len(pairs), 1))
    payloads = np.repeat([r.payload_kg for _, r in pairs], len(stops))
    return ev, design, model, q_ref, payloads, len(pairs)


def _static_errors_mm(problems: list[tuple]) -> list[list[float]]:
    """settled_error_static_mm of each ``_balance`` problem's runs: the PD servo's rest
    poses of every problem in one compiled call (models/perfect_tracking.pd_rest_poses),
    computed torque's problem by problem on its Drake plant."""
    from models.perfect_tracking import pd_rest_poses, static_settled_poses

    pd = [k for k, p in enumerate(problems) if p[0].settings.controller != "computed_torque"]
    poses = dict(zip(pd, pd_rest_poses([problems[k][2:5] for k in pd]) if pd else ()))
    out = []
    for k, (ev, design, model, q_ref, payloads, runs) in enumerate(problems):
        if k not in poses:  # computed torque: its balance queries the Drake plant
            from models.controllers import controller_plant

            controller_plant(ev.design, ev.settings.controller_settings)
            cs = ev.settings.controller_settings
            poses[k] = static_settled_poses(
                model, cs, ev.settings.controller, q_ref=q_ref, payload_kg=payloads
            )
        e = np.linalg.norm(tool_position(design, poses[k]) - tool_position(design, q_ref), axis=-1)
        out.append([float(x.max() * 1e3) for x in e.reshape(runs, -1)])
    return out
