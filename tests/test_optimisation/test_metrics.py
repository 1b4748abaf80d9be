"""Metrics against hand calculations and exact limits."""

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import preset

from design import balanced, composite_third_link, link_mass_properties, paper_parameters
from design.mass_properties import tube_second_moment_m4
from design.settings import (
    ControllerSettings,
    EvaluationSettings,
    PdGravityTableSettings,
    SimulationSettings,
)
from design.task import SetPoint, Task
from models import paper
from optimisation.evaluation import evaluate
from optimisation.metrics import METRICS, compute_metrics
from optimisation.metrics.structure import payload_deflection_m


def _hold_task(q, dwell_s=0.5):
    sp = SetPoint(name="hold", joints_rad=tuple(q), dwell_s=dwell_s)
    return Task(name="hold", setpoints=(sp, sp), cyclic=False)


def _evaluate(design, task, **kw):
    settings = EvaluationSettings(
        controller=kw.pop("controller", "computed_torque"),
        payloads_kg=kw.pop("payloads_kg", (0.0,)),
        controller_settings=kw.pop("controller_settings", ControllerSettings()),
        simulation=kw.pop("simulation", SimulationSettings()),
        workspace_grid=kw.pop("workspace_grid", 15),
    )
    return evaluate(design, task, settings)


def test_every_metric_is_documented():
    for name, metric in METRICS.items():
        assert metric.description, name


@pytest.mark.parametrize("actuation", ["parallelogram", "relative"])
def test_counterweight_decouples_only_the_parallelogram_arm(actuation):
    """c3 = 0 makes M diagonal and constant in (theta2, phi): the parallelogram's actuated
    coordinates.  In the relative coordinates (theta2, theta3) I3 still couples them."""
    design = replace(balanced(preset("trallfa"), payload_kg=0.0), elbow_actuation=actuation)
    ev = _evaluate(design, _hold_task((0.0, 0.3, 0.6)))
    m = compute_metrics(
        ev,
        [
            "coupling_index_max",
            "inertia_variation_shoulder",
            "inertia_variation_elbow",
            "decoupling_residual_waist",
        ],
    )
    assert m["decoupling_residual_waist"] < 1e-12
    if actuation == "parallelogram":
        assert m["coupling_index_max"] < 1e-12
        assert m["inertia_variation_shoulder"] < 1e-12
        assert m["inertia_variation_elbow"] < 1e-12
    else:
        p = paper_parameters(design)
        # theta3 coordinate: |M23| / sqrt(M22 M33) = I3 / sqrt((I2 + m3 l2^2 + I3) I3) at c3 = 0.
        expected = p.I3 / np.sqrt((p.I2 + p.m3 * p.l2**2 + p.I3) * p.I3)
        assert m["coupling_index_max"] == pytest.approx(expected, rel=1e-9)


def test_unbalanced_parallelogram_is_coupled():
    design = replace(preset("trallfa"), elbow_actuation="parallelogram")
    ev = _evaluate(design, _hold_task((0.0, 0.3, 0.6)))
    assert compute_metrics(ev, ["coupling_index_max"])["coupling_index_max"] > 0.1


def test_static_hold_loads_by_hand():
    """Held still by exact compensation: the waist carries the whole weight, the shoulder
    the paper's T2s as bending moment, the elbow T3s; nothing moves, no power."""
    design = preset("trallfa")
    q = (0.0, 0.35, 0.9)
    ev = _evaluate(
        design,
        _hold_task(q),
        payloads_kg=(4.0,),
        controller_settings=ControllerSettings(model_payload=4.0),
    )
    assert not ev.failed, ev.reason
    m = compute_metrics(ev)
    g = design.gravity_m_per_s2
    weight = (
        design.waist.mass_kg
        + link_mass_properties(design.link2).mass_kg
        + composite_third_link(design, payload_kg=4.0).mass_kg
    ) * g
    assert m["peak_reaction_force_waist_N"] == pytest.approx(weight, rel=1e-6)
    ts = paper.static_torque(paper_parameters(design, payload_kg=4.0), np.array(q))
    assert m["peak_bending_moment_link3_N_m"] == pytest.approx(abs(ts[2]), rel=1e-6)
    # Link 2's root also carries the elbow's share about the same axis: the full T2s.
    assert m["peak_bending_moment_link2_N_m"] == pytest.approx(abs(ts[1]), rel=1e-6)
    assert m["peak_torque_shoulder_N_m"] == pytest.approx(abs(ts[1]), rel=1e-6)
    assert m["peak_total_power_W"] < 1e-6
    assert m["tool_error_max_mm"] < 1e-3
    section = design.link2.section
    stress = abs(ts[1]) * section.outer_diameter_m / 2 / tube_second_moment_m4(section)
    assert m["peak_bending_stress_link2_Pa"] == pytest.approx(stress, rel=1e-6)


def test_payload_deflection_by_hand():
    """Link 2 horizontal, link 3 hanging (phi = 0): only link 2 bends, as a cantilever
    with the payload's weight at its tip; the elbow's rotation swings the tool inward."""
    design = preset("trallfa")
    ev = _evaluate(
        design,
        _hold_task((0.0, 0.0, 0.0)),
        payloads_kg=(10.0,),
        controller_settings=ControllerSettings(model_payload=10.0),
    )
    run = ev.runs[0]
    d = payload_deflection_m(ev, run)[-1]
    p = 10.0 * design.gravity_m_per_s2
    l2, l3 = design.link2.length_m, design.gripper.tool_distance_m
    ei = design.link2.material.youngs_modulus_Pa * tube_second_moment_m4(design.link2.section)
    np.testing.assert_allclose(
        d, [-p * l2**2 / (2 * ei) * l3, 0.0, -p * l2**3 / (3 * ei)], rtol=1e-6, atol=1e-12
    )


def test_power_and_work_of_a_move():
    """Positive work >= net work, and the net work of the drives equals the energy the arm
    gained plus friction (meter), for a single rising move."""
    design = preset("trallfa")
    task = Task(
        name="lift",
        setpoints=(
            SetPoint(name="a", joints_rad=(0.0, 0.0, 0.5), dwell_s=0.0),
            SetPoint(name="b", joints_rad=(0.0, 0.5, 0.5), dwell_s=0.5),
        ),
        cyclic=False,
    )
    ev = _evaluate(design, task, controller="pd_gravity_table")
    m = compute_metrics(ev)
    work = m["positive_work_waist_J"] + m["positive_work_shoulder_J"] + m["positive_work_elbow_J"]
    assert m["energy_per_cycle_J"] == pytest.approx(work, rel=1e-12)
    p = paper_parameters(design)
    lift = paper.static_torque  # potential energy gained: integral of T2s d theta2
    theta = np.linspace(0.0, 0.5, 2001)
    t2s = lift(p, np.stack([0 * theta, theta, 0.5 + 0 * theta], -1))[:, 1]
    gained = np.trapezoid(t2s, theta)
    assert work >= gained * 0.99


def test_plant_cache_reuse_gives_the_same_metrics(monkeypatch):
    """A worker re-targets one plant per role across cases: the metrics of a design are
    the same whether its plants were reused from another design or built fresh."""
    from models import plant as plants

    base = preset("trallfa")
    other = replace(base, counterweight=replace(base.counterweight, mass_kg=20.0))
    task = _hold_task((0.2, 0.3, 0.6))
    settings = EvaluationSettings(
        fidelity="perfect_tracking", workspace_grid=9, payloads_kg=(0.0, 5.0)
    )
    cache = plants.PlantCache()
    monkeypatch.setattr(plants, "PLANTS", cache)
    first = compute_metrics(evaluate(other, task, settings))
    reused = compute_metrics(evaluate(base, task, settings))
    builds = cache.builds
    again = compute_metrics(evaluate(base, task, settings))
    assert cache.builds == builds  # nothing rebuilt for the next case
    monkeypatch.setattr(plants, "PLANTS", plants.PlantCache())
    fresh = compute_metrics(evaluate(base, task, settings))
    assert reused == fresh == again
    assert first != fresh


def test_gravity_table_error_is_reported_and_falls_with_resolution():
    design = preset("trallfa")
    errors = []
    for resolution in (np.radians(8.0), np.radians(4.0)):
        ev = _evaluate(
            design,
            _hold_task((0.0, 0.3, 0.6)),
            controller="pd_gravity_table",
            controller_settings=PdGravityTableSettings(gravity_resolution_rad=resolution),
        )
        errors.append(
            compute_metrics(ev, ["gravity_table_error_max_N_m"])["gravity_table_error_max_N_m"]
        )
    assert errors[0] > 0.1  # N m: a coarse table is visibly wrong
    assert 3.0 < errors[0] / errors[1] < 5.0  # bilinear: error ~ h^2


def test_every_metric_carries_its_unit_and_family_and_its_name_ends_in_it():
    from optimisation.metrics import FAMILIES
    from optimisation.reporting.units import unit_of

    families = {f.removesuffix("_metrics") for f in FAMILIES}
    for name, metric in METRICS.items():
        assert metric.unit == unit_of(name), (name, metric.unit)
        assert metric.family in families, (name, metric.family)
    assert METRICS["cycle_time_s"].family == "task"
    assert METRICS["gravity_table_error_max_N_m"].family == "controller"
    assert METRICS["peak_torque_shoulder_N_m"].unit == "N m"
    assert METRICS["coupling_index_max"].unit == ""


def test_the_metrics_table_of_docs_studies_md_is_the_registry():
    """docs/studies.md lists every metric with the registry's description (regenerate it
    with `armopt metrics --markdown`)."""
    from design.loader import ROOT
    from optimisation.cli.metrics import markdown_table

    assert markdown_table() in (ROOT / "docs/studies.md").read_text()


def test_worst_of_is_the_worst_item_of_the_values():
    """registry.worst_of (the builtins' max, min, max by |v|) picks the value worst_item
    picks, the first of equals, with None skipped: on ties of signed zeros, NaNs, equal
    magnitudes of both signs and random values."""
    from optimisation.metrics.registry import worst_item, worst_of

    rng = np.random.default_rng(3)
    cases = [[0.0, -0.0], [-0.0, 0.0], [None, 2.0, -2.0], [-2.0, 2.0], [None], []]
    cases += [[float("nan"), 1.0], [1.0, float("nan"), 3.0], [3.0, -3.0, None, 1.0]]
    cases += [list(rng.normal(size=5).round(1)) for _ in range(50)]
    for values in cases:
        for worst in ("max", "min", "abs"):
            found = worst_item(list(enumerate(values)), worst)
            expected = None if found is None else found[1]
            got = worst_of(values, worst)
            assert repr(got) == repr(expected), (values, worst)
