"""Claim 2 (paper, abstract and section 5): "The third link should be heavily built to
offset the gripper loading effect" (with "a balanced design for the third link").

Method.  The link-3 mass is swept as multiples of the preset's own
(``design.space.set_field(design, "link3.mass_kg", m)``: a uniform density change, so
the geometry, centroid and section stay and every inertia scales with the mass), and
at each mass the counterweight is re-balanced for ``balance_payload_kg``
(``design.balanced``: c3 = 0 with the empty gripper), so a heavier link also carries
a heavier counterweight.  Each design runs the task carrying each payload under the
paper's servo, ``pd_gravity_table`` (PD + gravity table) whose model has no payload
(``model_payload: none``): the payload is the "gripper loading" the controller does not
know.

The test (``max_bandwidth``, bandwidth.py): with fixed gains a
balanced link cannot change the payload's static torque, and with a fixed bandwidth the
error falls as 1/Kp whether or not the drives can deliver the stiffer servo, so neither
tests the mass.  Each design, per payload range 0..P, gets its own largest w (each drive
up to its ceiling, min(2 pi rate / 20, omega_R,i / ``resonance_ratio``) with omega_R,i
the design's own first resonance of that drive, models/resonance.py; or one
``structural_resonance_rad_per_s`` for every design, the labelled override) whose
closed loop (batch engine) keeps every drive within its limits, and its
closed-loop settled error with P at that servo is the headline, from feasible designs
only.  The relative reading (relative.py): the payload's relative rise
of each drive's inertia and of the coupling index, closed form.

The confound, shown beside it, two fixed tunings:

* ``tuned``: gains from a fixed bandwidth on each design's own inertia,
  Kp = M_y omega^2, Kd = 2 zeta omega M_y, so a heavier link gets stiffer servos;
* ``fixed``: the base design's (preset link mass, balanced) Kp and Kd for every mass,
  so the finding cannot come from the tuning rule alone.

Measured: the settled error (dense sweep at perfect tracking: the servo's static rest
pose, ``settled_error_static_mm``; a few masses confirmed by closed-loop simulation,
which also gives the largest tool error along the task), the payload's structural
deflection of the tube links (trallfa only; the PUMA preset has explicit inertias and no
tube section, so it has none), the peak total actuator power and the positive work per
cycle (perfect tracking, i.e. inverse dynamics of the reference, for the dense sweep;
closed-loop runs for the confirmations), and whether perfect tracking stays within the
drives' torque limits.  Because the density rule leaves the tube section (and so its
stiffness) unchanged, a second variant for deflection builds the heavier link by scaling
its tube section geometrically (outer diameter and wall by sqrt(mass ratio)).

Where the extra mass stops paying (per payload > 0, both tunings): the smallest swept
mass m at which adding ``step_factor`` x the preset's link-3 mass cuts the settled
error by less than ``min_error_reduction`` while raising the peak power by more than
``max_power_rise`` (None: not within the sweep); and the drive limit: the largest
swept mass whose perfect-tracking torques stay within the drives' limits.

Structure.  ``compute`` runs, per arm (``compute_arm``), the dense perfect-tracking sweep
(``tracking_sweep``), the closed-loop confirmations (``closed_loop_runs``), the
max_bandwidth sweep (``arm_bandwidth``) and the relative reading (``relative_sweep``), and
turns them into the headline numbers (``*_numbers``); ``figures`` draws the figures and
writes sweep.csv, closed_loop.csv, bandwidth.csv and relative_change.csv; ``verdict``
joins the max_bandwidth verdict and the fixed tunings' one.  The settings are
``Parameters``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from design.settings import ControllerSettings
from design.space import get_field
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.common import ceiling_problems, per_arm, refuse
from optimisation.analyses.heavy_third_link.bandwidth import bandwidth_settings, bandwidth_sweep
from optimisation.analyses.heavy_third_link.designs import fixed_gain_settings, heavy_design
from optimisation.analyses.heavy_third_link.figures import figures
from optimisation.analyses.heavy_third_link.numbers import (
    arm_numbers,
    drive_limit_mass_kg,
    numbers,
    stop_paying_masses_kg,
)
from optimisation.analyses.heavy_third_link.relative import relative_sweep
from optimisation.analyses.heavy_third_link.result import (
    ArmResult,
    BandwidthSweep,
    Parameters,
    Result,
)
from optimisation.analyses.heavy_third_link.runs import (
    closed_loop_runs,
    loop_rows,
    loop_series,
    tracking_sweep,
)
from optimisation.analyses.heavy_third_link.verdict import verdict


def arm_bandwidth(label, preset, task, p: Parameters) -> BandwidthSweep:
    """The arm's max_bandwidth sweep (``Parameters``' bandwidth keys): each design's own
    resonances set its ceilings, unless the study gives one resonance for every design."""
    factors = sorted({1.0, *(float(f) for f in p.bandwidth_factors)})
    payloads = per_arm(p.bandwidth_payloads_kg, label)
    controller = bandwidth_settings(
        per_arm(p.structural_resonance_rad_per_s, label),
        resonance_ratio=p.resonance_ratio,
        bandwidth_tolerance=p.bandwidth_tolerance,
    )
    bal = p.balance_payload_kg
    return bandwidth_sweep(label, preset, task, factors, payloads, controller, bal)


def compute_arm(label, preset, task, p: Parameters, factors, loop_factors) -> ArmResult:
    """One arm: fixed gains from the base design, the dense perfect-tracking sweep, the
    closed-loop confirmations, the max_bandwidth sweep, the relative reading and the arm's
    numbers (from the rest)."""
    payloads = tuple(sorted(float(x) for x in per_arm(p.payloads_kg, label)))
    m0 = get_field(preset, "link3.mass_kg")
    bal = p.balance_payload_kg
    base = heavy_design(preset, 1.0, balance_payload_kg=bal)
    fixed = fixed_gain_settings(base, task)
    gains = {"tuned": ControllerSettings(), "fixed": fixed}
    sweep = tracking_sweep(label, preset, task, factors, payloads, gains, bal)
    runs = closed_loop_runs(preset, task, loop_factors, payloads, gains, bal)
    masses = tuple(m0 * f for f in factors)
    within = {pk: sweep.metrics["tuned"][pk]["within_drive_limits"] for pk in payloads}
    rel_kg = float(per_arm(p.relative_payload_kg, label))
    rel, rel_rows = relative_sweep(label, preset, factors, rel_kg, bal, p.relative_grid)
    arm = ArmResult(
        label=label,
        payloads_kg=payloads,
        link3_mass_kg=m0,
        factors=tuple(factors),
        masses_kg=masses,
        loop_factors=tuple(loop_factors),
        loop_masses_kg=np.array([m0 * f for f in loop_factors]),
        has_tube=preset.link3.section is not None,
        base_counterweight_kg=base.counterweight.mass_kg,
        fixed_kp_N_m_per_rad=tuple(fixed.kp_N_m_per_rad),
        sweep=sweep,
        runs=tuple(runs),
        loop=loop_series(runs, payloads),
        drive_limit_kg={pk: drive_limit_mass_kg(list(masses), within[pk]) for pk in payloads},
        stop_paying_mass_kg=stop_paying_masses_kg(m0, factors, payloads, sweep.metrics, p),
        loop_rows=loop_rows(label, m0, runs),
        bandwidth=arm_bandwidth(label, preset, task, p),
        headline_payload_kg=float(per_arm(p.headline_payload_kg, label)),
        relative=rel,
        relative_payload_kg=rel_kg,
        relative_rows=rel_rows,
    )
    return replace(arm, numbers=arm_numbers(arm))


def compute(a, p: Parameters) -> Result:
    """Every arm's sweep, closed-loop runs and headline numbers (the ceiling's parameters
    checked first: common.ceiling_problems)."""
    refuse(a, ceiling_problems(a.arms, p))
    factors = sorted(float(f) for f in p.mass_factors)
    if 1.0 not in factors:
        factors = sorted([*factors, 1.0])
    loop_factors = sorted(float(f) for f in p.closed_loop_factors)
    arms = tuple(
        compute_arm(label, preset, task, p, factors, loop_factors) for label, preset, task in a.arms
    )
    return Result(arms=arms, resonance_ratio=p.resonance_ratio, numbers=numbers(arms))


register(
    AnalysisDef(
        name="heavy_third_link",
        parameters=Parameters,
        compute=compute,
        figures=figures,
        verdict=verdict,
    )
)
