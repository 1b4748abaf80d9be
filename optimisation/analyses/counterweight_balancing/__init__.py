"""Claim 1 (paper, section 5): a counterweight that makes c3 = 0 turns the arm into a
linear, decoupled, constant-coefficient system (eqs. 13-15).

For each arm, the counterweight mass is swept from none to past the balance at a
fixed distance; at each mass, for relative and parallelogram elbow actuation:
the inertial coupling index max |M_ij| / sqrt(M_ii M_jj) and the configuration
variation (max - min) / mean of the arm's diagonal terms over a workspace grid,
in actuated coordinates, and the elbow's peak static torque max |T3s|.  Then, at
the balanced mass, the payload is changed: what a real counterweight leaves.

Balancing only touches the inertia.  The waist's rate still loads the shoulder and the
elbow through the centrifugal terms -1/2 dM11/dtheta theta1'^2 of eqs. 2-3 (at c3 = 0,
-theta1'^2 I3 sin phi cos phi and more), which no coupling index sees.  So the machining
cycle is also run with perfect tracking for the design as given and balanced (relative
and parallelogram elbow), under the ``schedules`` (simultaneous; decoupled_waist: the
waist still while the arm moves), and the metrics waist_velocity_torque_max_N_m and
waist_velocity_coupling_max (optimisation/metrics/coupling.py) are reported beside the
inertial coupling index, with the same waist-rate torque split into the samples where the
arm's drives move and those where they are held.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from design import balancing_counterweight_mass_kg, paper_parameters
from design.settings import EvaluationSettings
from models import paper
from models.plant import actuation_matrix
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.common import as_actuation
from optimisation.analyses.counterweight_balancing.result import (
    ArmSweep,
    Curve,
    Parameters,
    Result,
    WaistVelocity,
)
from optimisation.evaluation import evaluate
from optimisation.metrics import compute_metrics
from optimisation.metrics.coupling import (
    actuated_inertia,
    coupling_indices,
    waist_velocity_torques_N_m,
    workspace_grid,
)
from optimisation.reporting.figures import footnote, lay_out, save_figure

ACTUATIONS = ("relative", "parallelogram")
#: The designs of the waist-velocity check: as given, and balanced with either elbow.
VARIANTS = ("as_given", "balanced_relative", "balanced_parallelogram")
#: The metrics of the waist-velocity check (WaistVelocity's first three numbers).
WAIST_METRICS = [
    "coupling_index_max",
    "waist_velocity_torque_max_N_m",
    "waist_velocity_coupling_max",
]


def coupling_and_variation(design, payload_kg: float, q: np.ndarray) -> tuple[float, float]:
    """(max coupling index, configuration variation of the arm's inertia), actuated
    coordinates of the design's elbow actuation, over the poses q.  The variation is
    max_q ||M_arm(q) - mean M_arm||_F / ||mean M_arm||_F of the (shoulder, elbow) block:
    0 when the arm's inertia is constant, as eqs. 14-15 say it is at c3 = 0."""
    m = actuated_inertia(design, q, payload_kg)
    index = coupling_indices(m).max()
    arm = m[:, 1:, 1:]
    mean = arm.mean(axis=0)
    variation = np.linalg.norm(arm - mean, axis=(1, 2)).max() / np.linalg.norm(mean)
    return float(index), float(variation)


def elbow_static_torque_N_m(design, payload_kg: float, q: np.ndarray) -> float:
    """max over the poses of |T3s| = |m3 c3 g sin phi| (N m)."""
    p = paper_parameters(design, payload_kg=payload_kg)
    return float(np.abs(paper.static_torque(p, q)[:, 2]).max())


def sweep_actuation(label: str, base, actuation: str, masses, payload_kg: float, q) -> Curve:
    """Coupling and variation of ``base`` with ``actuation`` at each counterweight mass."""
    index, variation = [], []
    for mass in masses:
        d = replace(
            as_actuation(base, actuation),
            counterweight=replace(base.counterweight, mass_kg=float(mass)),
        )
        i, v = coupling_and_variation(d, payload_kg, q)
        index.append(i)
        variation.append(v)
    return Curve(label, actuation, tuple(index), tuple(variation))


def sweep_arm(label: str, base, p: Parameters) -> tuple[ArmSweep, list[Curve]]:
    """One arm: both actuations over the counterweight masses, the elbow's static torque,
    and the balanced parallelogram arm under other payloads."""
    q = workspace_grid(base, p.grid)
    m_bal = balancing_counterweight_mass_kg(base, payload_kg=p.balance_payload_kg)
    masses = np.unique(np.append(np.linspace(0.0, p.overshoot * m_bal, p.masses), m_bal))
    curves = [
        sweep_actuation(label, base, actuation, masses, p.balance_payload_kg, q)
        for actuation in ACTUATIONS
    ]
    torques = [
        elbow_static_torque_N_m(
            replace(base, counterweight=replace(base.counterweight, mass_kg=float(m))),
            p.balance_payload_kg,
            q,
        )
        for m in masses
    ]
    # The counterweight balances one payload: change it.
    bal = replace(
        as_actuation(base, "parallelogram"),
        counterweight=replace(base.counterweight, mass_kg=m_bal),
    )
    residual = []
    for dm in p.mismatch_kg:
        i, _ = coupling_and_variation(bal, max(0.0, p.balance_payload_kg + dm), q)
        residual.append(i)
    arm = ArmSweep(
        label, tuple(masses), m_bal, tuple(torques), tuple(p.mismatch_kg), tuple(residual)
    )
    return arm, curves


def variant(base, name: str, balance_payload_kg: float):
    """One design of the waist-velocity check: ``as_given``, or ``balanced_<actuation>``
    (the counterweight that makes c3 = 0 for ``balance_payload_kg``, that elbow actuation)."""
    if name == "as_given":
        return base
    m_bal = balancing_counterweight_mass_kg(base, payload_kg=balance_payload_kg)
    return replace(
        as_actuation(base, name.removeprefix("balanced_")),
        counterweight=replace(base.counterweight, mass_kg=m_bal),
    )


def waist_velocity_split_N_m(ev, run) -> tuple[float, float]:
    """max |waist-rate torque| on the shoulder and elbow drives (N m; delta of
    waist_velocity_torques_N_m) over the samples where an arm drive moves, and over those
    where both are held (0.0 where there are none)."""
    delta, _ = waist_velocity_torques_N_m(ev, run)
    b = actuation_matrix(ev.design.elbow_actuation)
    moving = np.abs((run.v_rad_per_s @ b)[:, 1:]).max(axis=1) > 0.0
    torque = np.abs(delta[:, 1:]).max(axis=1)
    return (
        float(torque[moving].max(initial=0.0)),
        float(torque[~moving].max(initial=0.0)),
    )


def waist_velocity_check(label: str, base, task, p: Parameters) -> list[WaistVelocity]:
    """The waist-velocity checks of one arm: per design variant and schedule, the metrics
    of WAIST_METRICS and the split of waist_velocity_split_N_m, with perfect tracking of
    the planned cycle carrying the balanced payload."""
    checks = []
    for name in VARIANTS:
        design = variant(base, name, p.balance_payload_kg)
        for schedule in p.schedules:
            ev = evaluate(
                design,
                task,
                EvaluationSettings(
                    schedule=schedule,
                    fidelity="perfect_tracking",
                    payloads_kg=(p.balance_payload_kg,),
                ),
            )
            if ev.failed:
                raise RuntimeError(f"{label} {name} {schedule}: {ev.reason}")
            m = compute_metrics(ev, WAIST_METRICS)
            moving, held = waist_velocity_split_N_m(ev, ev.runs[0])
            checks.append(
                WaistVelocity(
                    label=label,
                    variant=name,
                    schedule=schedule,
                    coupling_index_max=m["coupling_index_max"],
                    torque_max_N_m=m["waist_velocity_torque_max_N_m"],
                    coupling_max=m["waist_velocity_coupling_max"],
                    while_arm_moves_max_N_m=moving,
                    while_arm_held_max_N_m=held,
                )
            )
    return checks


def compute(a, p: Parameters) -> Result:
    """Every arm's sweeps, its waist-velocity check, and the headline numbers."""
    arms, curves, waist = [], [], []
    for label, base, task in a.arms:
        arm, arm_curves = sweep_arm(label, base, p)
        waist += waist_velocity_check(label, base, task, p)
        arms.append(arm)
        curves += arm_curves
    return Result(arms=tuple(arms), curves=tuple(curves), waist=tuple(waist))


def coupling_figure(r: Result):
    """Coupling index and configuration variation against counterweight mass."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.8))
    axes = fig.subplots(1, 2, squeeze=False)
    for arm in r.arms:
        for c in (c for c in r.curves if c.label == arm.label):
            axes[0, 0].plot(arm.masses_kg, c.coupling, label=f"{c.label}, {c.actuation}")
            axes[0, 1].plot(arm.masses_kg, c.variation, label=f"{c.label}, {c.actuation}")
        for ax in (axes[0, 0], axes[0, 1]):
            ax.axvline(arm.balancing_mass_kg, color="0.6", ls=":", lw=1)
    axes[0, 0].set(
        xlabel="counterweight mass [kg]", ylabel="max coupling index [-]", title="Inertial coupling"
    )
    axes[0, 1].set(
        xlabel="counterweight mass [kg]",
        ylabel="max ||M_arm - mean|| / ||mean|| [-]",
        title="Configuration variation",
    )
    axes[0, 0].legend(fontsize=8)
    footnote(
        fig,
        "Dotted: the mass that makes c3 = 0 (empty gripper).  Actuated coordinates: relative "
        "(theta1, theta2, theta3), parallelogram (theta1, theta2, phi).",
        bottom=0.05,
    )
    return fig


def figures(r: Result, out_dir: Path) -> list[Path]:
    """coupling_vs_counterweight.png, elbow_static_torque_vs_counterweight.png,
    payload_mismatch.png."""
    from matplotlib.figure import Figure

    fig_t = Figure(figsize=(6, 4))
    ax_t = fig_t.subplots()
    fig_m = Figure(figsize=(7, 4))
    ax_m = fig_m.subplots()
    for arm in r.arms:
        ax_t.plot(arm.masses_kg, arm.elbow_torque_N_m, label=arm.label)
        ax_m.plot(arm.mismatch_kg, arm.mismatch_coupling, "o-", label=arm.label)
    ax_t.set(
        xlabel="counterweight mass [kg]", ylabel="max |T3s| [N m]", title="Elbow static torque"
    )
    ax_t.legend()
    lay_out(fig_t)
    ax_m.set(
        xlabel="payload change from the balanced one [kg]",
        ylabel="max coupling index [-]",
        title="Parallelogram arm at balance, other payloads",
    )
    ax_m.legend()
    lay_out(fig_m)
    return [
        save_figure(coupling_figure(r), out_dir / "coupling_vs_counterweight.png"),
        save_figure(fig_t, out_dir / "elbow_static_torque_vs_counterweight.png"),
        save_figure(fig_m, out_dir / "payload_mismatch.png"),
    ]


def joined(values, fmt: str) -> str:
    """Every arm's value, formatted, joined with ' / '."""
    return " / ".join(fmt.format(v) for v in values)


def waist_clause(r: Result, labels) -> str:
    """The waist-velocity part of the verdict: what balancing leaves, what the
    decoupled-waist schedule removes and what it does not."""
    sim = [r.waist_velocity(lbl, "balanced_parallelogram", "simultaneous") for lbl in labels]
    dec = [r.waist_velocity(lbl, "balanced_parallelogram", "decoupled_waist") for lbl in labels]
    giv = [r.waist_velocity(lbl, "as_given", "simultaneous") for lbl in labels]
    kept = all(w.torque_max_N_m > 1e-6 for w in sim)
    removed = all(w.while_arm_moves_max_N_m == 0.0 for w in dec)
    fmt = "{:.1f}"
    text = (
        "balancing removes the inertial coupling but "
        + ("not" if kept else "also")
        + " the waist's centrifugal coupling: on the machining cycle (simultaneous schedule, "
        f"perfect tracking) the waist's rate puts up to "
        f"{joined((w.torque_max_N_m for w in sim), fmt)} N m on the balanced "
        "parallelogram arm's shoulder and elbow drives ("
        f"{joined((w.coupling_max for w in sim), '{:.2f}')} of their peak "
        f"inertial torque; as given "
        f"{joined((w.torque_max_N_m for w in giv), fmt)} N m, "
        f"{joined((w.coupling_max for w in giv), '{:.2f}')})"
    )
    if removed:
        text += (
            "; the decoupled-waist schedule takes it out of the arm's motion (0 N m while the "
            "arm moves) but not off the drives, which hold up to "
            f"{joined((w.while_arm_held_max_N_m for w in dec), fmt)}"
            " N m while the waist turns (waist_velocity_coupling_max "
            f"{joined((w.coupling_max for w in dec), '{:.2f}')})"
        )
    return text


def verdict(r: Result) -> str:
    """Holds where the parallelogram arm's coupling vanishes at balance on every arm; then
    what the waist's rate leaves."""
    labels = [arm.label for arm in r.arms]
    at_balance = {
        (a.label, act): r.curve(a.label, act).coupling[a.balance_index]
        for a in r.arms
        for act in ACTUATIONS
    }
    holds = all(at_balance[lbl, "parallelogram"] < 1e-9 for lbl in labels)
    partial = all(at_balance[lbl, "relative"] > 0.1 for lbl in labels)
    if not holds:
        return "does not hold: coupling remains at balance"
    return (
        "holds for a parallelogram elbow (coupling and variation vanish at c3 = 0); "
        + (
            "only partly for a relative elbow, where I3 still couples theta2 and theta3; "
            if partial
            else ""
        )
        + "any payload other than the balanced one brings the coupling back; "
        + waist_clause(r, labels)
        + ". Rules: the closed form's inertia and the planned cycle (trapezoid profiles, "
        "perfect tracking, empty gripper); drives as in the presets."
    )


register(
    AnalysisDef(
        name="counterweight_balancing",
        parameters=Parameters,
        compute=compute,
        figures=figures,
        verdict=verdict,
    )
)
