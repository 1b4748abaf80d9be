"""Structural loads: joint reactions, root bending moments, tube stresses, deflection.

Reaction wrenches are Drake's reaction-force output at each joint (the force and
moment the parent exerts on the child, actuation included, expressed in the
child's joint frame, which is the child link's frame).  The bending moment at a
link's root is the part of that moment perpendicular to the link's centre line
(link 2: x axis; link 3: z axis).  For tube links the peak bending stress is
sigma = M r_o / I_area.

Deflection: each tube link is an Euler-Bernoulli cantilever from its joint,
bent in the arm's vertical plane by the payload's weight alone (the gravity sag
of the unloaded arm is taken as calibrated out; the payload's is what the
controller does not know).  Link 3 carries P = m_p g at the tool distance l3:
tool deflection P_perp l3^3 / (3 E I3) when the tube reaches the tool (a rigid
extension beyond the tube's end adds its lever arm).  Link 2 carries at the elbow the force
P and the moment P l3 sin(phi): elbow deflection F_perp l2^3 / (3 E I2) +
M l2^2 / (2 E I2) and rotation F_perp l2^2 / (2 E I2) + M l2 / (E I2), which
swings link 3 rigidly.  Joint and gearbox compliance are not modelled.  Sections,
materials and lengths are those of the arm each run simulated (``Evaluation.run_design``).
"""

from __future__ import annotations

import numpy as np

from design.arm import JOINT_NAMES
from design.mass_properties import tube_second_moment_m4
from models.batch.scalar import payload_deflection
from models.run_summary import deflection_constants
from models.simulation import SimulationResult
from optimisation.evaluation import Evaluation
from optimisation.metrics.registry import add_run_metric, run_metric
from optimisation.metrics.summary import log_summary, run_summary

for _j, _joint in enumerate(JOINT_NAMES):
    add_run_metric(
        f"peak_reaction_force_{_joint}_N",
        lambda ev, run, j=_j: float(run_summary(ev, run).peak_reaction_force_N[j]),
        f"max over the task of |F| transmitted by the {_joint} joint (N).",
        unit="N",
    )
    add_run_metric(
        f"peak_reaction_moment_{_joint}_N_m",
        lambda ev, run, j=_j: float(run_summary(ev, run).peak_reaction_moment_N_m[j]),
        f"max over the task of |M| transmitted by the {_joint} joint, actuation included (N m).",
        unit="N m",
    )


#: The root bending moments' columns of models/run_summary.bending_moments.
_LINKS = {"link2": 0, "link3": 1}


def _peak_bending_N_m(ev: Evaluation, run, link: str) -> float:
    """max over the run of the bending moment at the root of ``link`` (N m)."""
    return float(run_summary(ev, run).peak_bending_moment_N_m[_LINKS[link]])


def _stress(ev: Evaluation, run, link: str) -> float | None:
    section = getattr(ev.run_design(run), link).section
    if section is None:
        return None
    return float(
        _peak_bending_N_m(ev, run, link)
        * section.outer_diameter_m
        / 2.0
        / tube_second_moment_m4(section)
    )


for _link in ("link2", "link3"):
    add_run_metric(
        f"peak_bending_moment_{_link}_N_m",
        lambda ev, run, k=_link: _peak_bending_N_m(ev, run, k),
        f"max over the task of the bending moment at the root of {_link} (N m).",
        unit="N m",
    )
    add_run_metric(
        f"peak_bending_stress_{_link}_Pa",
        lambda ev, run, k=_link: _stress(ev, run, k),
        f"max over the task of M r_o / I at the root of {_link} (Pa; tube sections only).",
        unit="Pa",
    )


def payload_deflection_m(ev: Evaluation, run: SimulationResult) -> np.ndarray | None:
    """Tool-point deflection vector from link bending under the payload, (n, 3) in m,
    world frame, at the logged poses, for the arm the run simulated; None unless both links
    have tube sections."""
    constants = deflection_constants(ev.run_design(run), run.payload_kg)
    if constants is None:
        return None
    q = run.q_rad
    phi = q[:, 1] + q[:, 2]
    d = payload_deflection(
        *constants,
        *(np.cos(q[:, 0]), np.sin(q[:, 0]), np.cos(q[:, 1]), np.sin(q[:, 1])),
        *(np.sin(phi), np.cos(phi)),
    )
    return np.stack(d, -1)


@run_metric("payload_deflection_max_mm", unit="mm")
def payload_deflection_max_mm(ev: Evaluation, run) -> float | None:
    """max over the task of the tool-point deflection caused by the payload bending the tube
    links (mm; tube sections only)."""
    folded = log_summary(run)
    if folded is not None:
        peak = folded.payload_deflection_max_m
        return None if peak is None else peak * 1e3
    d = payload_deflection_m(ev, run)
    return None if d is None else float(np.linalg.norm(d, axis=1).max() * 1e3)


@run_metric("total_error_max_mm", unit="mm")
def total_error_max_mm(ev: Evaluation, run) -> float | None:
    """max over the task of |p_tool - p_ref + deflection|: the servo error and the
    payload's structural deflection together (mm; servo error alone without tube sections)."""
    if run.fidelity == "perfect_tracking":
        return None
    folded = log_summary(run)
    if folded is not None:
        return folded.total_error_max_m * 1e3
    d = payload_deflection_m(ev, run)
    e = run.tool_position_m - run.tool_reference_m
    if d is None:
        return float(run.tool_error_m.max() * 1e3)
    return float(np.linalg.norm(e + d, axis=1).max() * 1e3)
