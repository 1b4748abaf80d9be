"""The report's recommendation, labels and display units (reporting/recommendation.py,
metrics/labels.py, reporting/units.py), and the figures it inlines."""

import dataclasses
import math

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from optimisation.metrics import METRICS
from optimisation.reporting.figures import PALETTE_COLOURS, save_figure
from optimisation.reporting.recommendation import (
    _servo,
    balance_of,
    recommend,
)
from optimisation.reporting.sensitivity_plots import drawn_metrics, sensitivity_section, underived
from optimisation.reporting.study_results import sort_results
from optimisation.reporting.units import display_unit, label_of, shown
from optimisation.results.rows import BANDWIDTH_COLUMNS, CaseRow, read_cases
from optimisation.search.fronts import pareto_rows


def test_every_metric_has_a_readable_label_and_the_column_names_stay():
    for name, metric in METRICS.items():
        assert metric.name == name
        assert metric.label and "_" not in metric.label, name
        assert metric.label[0].isupper(), name
    assert label_of("settled_error_max_mm") == "Settled error at the stops, mm"
    assert label_of("coupling_index_max") == "Worst-pose inertial coupling"  # dimensionless
    assert label_of("counterweight_distance_m", path="counterweight.distance_m") == (
        "Counterweight distance, m"
    )


def test_stresses_are_shown_in_MPa():
    name = "peak_bending_stress_link3_Pa"
    assert METRICS[name].unit == "Pa"  # the column keeps its SI unit
    assert label_of(name) == "Peak bending stress at the root of link 3, MPa"
    assert display_unit(name) == ("MPa", 1e-6)
    assert shown(123.4e6, name) == pytest.approx(123.4, rel=1e-12)
    assert shown(5.0, "settled_error_max_mm") == 5.0


@pytest.fixture
def smoke(smoke_run):
    study, out, summary = smoke_run
    rows = read_cases(out)
    return study, rows, sort_results(study, rows, pareto_rows(study, rows)), summary


def test_the_balanced_payload_inverts_the_recorded_c3(smoke):
    """The payload a design's counterweight balances, against the hand inversion of the
    recorded c3 (eqs. 13-15): the composite third link (link 3, gripper, counterweight) of
    mass M has M c3 = m3 c3_link + m_g l3 - m_cw d_cw, and a payload p at the tool point
    brings it to 0 when p l3 = -M c3."""
    study, rows, _, _ = smoke
    base = study.space.base
    l3, gripper = base.gripper.tool_distance_m, base.gripper.mass_kg
    d_cw = base.counterweight.distance_m
    balancing = 0
    for row in rows:
        c3, payload = balance_of(study, row)
        m_cw, m3 = row.number("counterweight_mass_kg"), row.number("link3_mass_kg")
        if math.isnan(m_cw):  # the baseline row: its design's own values
            continue
        assert d_cw > 0
        hand = max(0.0, -c3 * (m3 + gripper + m_cw) / l3)
        assert payload == pytest.approx(hand, rel=1e-9, abs=1e-9), row.case_id
        balancing += payload > 0
    assert balancing >= 2  # some designs carry more counterweight than balances link 3


def test_the_recommendation_is_the_knee_against_the_baseline(smoke):
    study, _, res, summary = smoke
    rec = recommend(study, res)
    assert rec.case_id == res.knee_row.case_id
    assert "the study's (tuning fixed_bandwidth)" in rec.servo  # the smoke study's servo
    assert summary.notes[0] == rec.line()


def _max_bandwidth(study, **changes):
    ev = study.spec.evaluation
    cs = dataclasses.replace(ev.controller_settings, tuning="max_bandwidth", **changes)
    spec = dataclasses.replace(
        study.spec, evaluation=dataclasses.replace(ev, controller_settings=cs)
    )
    return dataclasses.replace(study, spec=spec)


def _with(row: CaseRow, **values) -> CaseRow:
    return dataclasses.replace(row, values={**row.values, **values})


def test_the_servo_says_whether_w_sits_at_the_ceiling(smoke):
    """Under max_bandwidth, w at min(2 pi rate / N, resonance / 2) is the ceiling's; below,
    the drives' limits set it."""
    study, _, res, _ = smoke
    study = _max_bandwidth(study)
    cs = study.spec.evaluation.controller_settings
    ceiling = 2 * np.pi * cs.rate_Hz / cs.sampling_ratio
    if cs.structural_resonance_rad_per_s is not None:
        ceiling = min(ceiling, cs.structural_resonance_rad_per_s / 2)
    knee = res.knee_row
    at = _servo(study, _with(knee, **dict.fromkeys(BANDWIDTH_COLUMNS, ceiling)), None)
    assert "at the tuning's ceiling" in at and f"{ceiling:.3g}" in at
    below = _servo(study, _with(knee, **dict.fromkeys(BANDWIDTH_COLUMNS, 0.5 * ceiling)), None)
    assert "the drives' limits set it" in below


def test_the_recommendation_lists_the_bounds_the_design_sits_on(smoke):
    study, _, res, _ = smoke
    lo_var, hi_var = study.space.variables[0], study.space.variables[-1]
    knee = _with(res.knee_row, **{lo_var.name: lo_var.bounds[0], hi_var.name: hi_var.bounds[1]})
    res = dataclasses.replace(res, front=[knee], knee=0)
    bounds = recommend(study, res).bounds
    assert bounds == (
        f"{lo_var.path} at its lower bound {lo_var.bounds[0]:g} kg",
        f"{hi_var.path} at its upper bound {hi_var.bounds[1]:g} kg",
    )


def _sensitivity_rows():
    rows = []
    for metric, derivative, status in (
        ("coupling_index_max", "-0.01", "exact"),
        ("settled_error_max_mm", "", "not supported: no exact derivative for this metric"),
        ("peak_total_power_W", "", "not supported: a closed-loop simulation metric"),
    ):
        for variable in ("counterweight.mass_kg", "link3.mass_kg"):
            rows.append(
                dict(
                    case_id="s1",
                    role="knee",
                    metric=metric,
                    metric_unit="",
                    value="1",
                    variable=variable,
                    variable_unit="kg",
                    derivative=derivative,
                    derivative_unit="1/kg",
                    status=status,
                )
            )
    return rows


def test_a_metric_without_a_derivative_is_listed_not_drawn(tmp_path, smoke):
    import csv

    study = smoke[0]
    rows = _sensitivity_rows()
    assert drawn_metrics(rows) == ["coupling_index_max"]
    assert list(underived(rows)) == ["settled_error_max_mm", "peak_total_power_W"]
    with open(tmp_path / "sensitivity.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    html = "\n".join(sensitivity_section(study, tmp_path, lambda title, path: f"<img {title}>"))
    assert html.count("<img ") == 1  # the one case, drawn for its one derivable metric
    assert "Without a derivative, so not drawn: Settled error at the stops" in html
    assert "a closed-loop simulation metric" in html


def test_report_figures_are_palette_pngs(tmp_path):
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    x = np.linspace(0, 10, 400)
    for k in range(20):
        ax.plot(x, np.sin(x + k / 3), alpha=0.5)
    full = save_figure(fig, tmp_path / "full.png")
    small = save_figure(fig, tmp_path / "small.png", palette=True)
    with Image.open(full) as a, Image.open(small) as b:
        assert b.mode == "P" and a.size == b.size
        assert len(b.getcolors(256)) <= PALETTE_COLOURS
    assert small.stat().st_size < 0.6 * full.stat().st_size


@dataclasses.dataclass(frozen=True)
class _Worded(CaseRow):
    """A row with cases.csv's columns of words (bandwidth_limit, binding_drive, ...)."""

    labels: dict = dataclasses.field(default_factory=dict)


def test_a_recorded_bandwidth_limit_and_binding_drive_are_named(smoke):
    from optimisation.reporting.recommendation import _violations

    study, _, res, _ = smoke
    knee = _Worded(**{f.name: getattr(res.knee_row, f.name) for f in dataclasses.fields(CaseRow)})
    limited = dataclasses.replace(knee, labels={"bandwidth_limit": "drive_limits"})
    assert "set by the drives' torque and speed limits" in _servo(study, limited, None)
    failed = dataclasses.replace(
        knee,
        failed=True,
        reason="no feasible servo",
        labels={"binding_drive": "shoulder", "binding_limit": "torque"},
    )
    assert _violations(res, failed) == "no feasible servo (binding: shoulder torque)"


def test_the_servo_names_the_resonance_rule_its_ratio_and_source(smoke):
    """What set w says whose resonance sets the ceiling (each design's own, or one assumed
    for every design), r, and r's source: Craig's half for r = 2, Slotine and Li's third for
    r = 3; and, where the drives' limits set it, the share alpha of each drive's ceiling."""
    study, _, res, _ = smoke
    knee = _Worded(**{f.name: getattr(res.knee_row, f.name) for f in dataclasses.fields(CaseRow)})
    knee = _with(knee, bandwidth_scale=0.74)
    at = dataclasses.replace(knee, labels={"bandwidth_limit": "resonance"})
    below = dataclasses.replace(knee, labels={"bandwidth_limit": "drive_limits"})
    own = _servo(_max_bandwidth(study, resonance_ratio=2.0), at, None)
    assert "set by the resonance: every drive at its ceiling" in own
    assert "every drive at its ceiling min(2 pi rate / N, omega_R / r)" in own
    assert "omega_R its own first resonance" in own and "r = 2 (Craig 2005" in own
    assert "section 9.9" in own and "assumed" not in own
    strict = _servo(_max_bandwidth(study, resonance_ratio=3.0), below, None)
    assert "set by the drives' torque and speed limits, at 0.740 of each drive's ceiling" in strict
    assert "r = 3 (Slotine and Li 1991" in strict
    assumed = _max_bandwidth(study, resonance_ratio=2.0, structural_resonance_rad_per_s=100.0)
    text = _servo(assumed, at, None)
    assert "omega_R one resonance assumed for every design, 100 rad/s, r = 2" in text
    assert "own first resonance" not in text
    assert "the study's own ratio" in _servo(_max_bandwidth(study, resonance_ratio=2.5), at, None)


def test_tables_show_labels_with_units_and_stresses_in_MPa(smoke):
    """The Pareto table's headers are the columns' labels (the column name as tooltip),
    a stress objective's cells in MPa."""
    import re

    from optimisation.reporting.study_html import _pareto_table

    _, _, res, _ = smoke
    stress = "peak_bending_stress_link3_Pa"
    res = dataclasses.replace(res, objectives=[*res.objectives, (stress, "minimize")])
    table = _pareto_table(res)
    assert f'<th title="{stress}">Peak bending stress at the root of link 3, MPa</th>' in table
    assert '<th title="settled_error_static_mm">Static settled error at the stops, mm</th>' in table
    cells = re.findall(r"<tr[^>]*>(.*?)</tr>", table.split("<tbody>")[1])
    k = len(res.variables) + len(res.objectives) - 1  # the stress: the last objective
    values = [float(re.findall(r"<td>([^<]+)</td>", c)[k]) for c in cells]
    stresses = [r.number(stress) for r in res.front]
    assert values == pytest.approx([s * 1e-6 for s in stresses], rel=1e-3)  # 4 digits shown
    assert all(1 < v < 100 for v in values)  # MPa, not Pa


def test_the_animation_is_a_linked_sidecar_not_inlined(smoke):
    from optimisation.reporting.study_html import ANIMATION_NAME, _animation_section

    study, _, res, _ = smoke
    html = "".join(_animation_section(study, res, ANIMATION_NAME))
    assert f'href="{ANIMATION_NAME}"' in html and "srcdoc" not in html
    assert f'data-src="{ANIMATION_NAME}"' in html  # the button opens it in the page


def test_the_nearest_infeasible_neighbours_are_counted_by_what_binds(smoke):
    """The nearest infeasible design is named, and the NEIGHBOURS nearest are counted by
    their binding drive and limit (an infeasible design without a servo records them too),
    or by the constraint they violate."""
    from optimisation.reporting.recommendation import NEIGHBOURS, _neighbour

    study, _, res, _ = smoke
    knee = _Worded(**{f.name: getattr(res.knee_row, f.name) for f in dataclasses.fields(CaseRow)})
    x = {v.name: knee.number(v.name) for v in study.space.variables}
    span = {
        v.name: float(u - lo)
        for v, lo, u in zip(study.space.variables, study.space.lower, study.space.upper)
    }

    def near(i: int, **labels):  # i-th nearest: 1 % of each span further per step
        values = {**knee.values, **{k: v + 0.01 * (i + 1) * span[k] for k, v in x.items()}}
        return dataclasses.replace(
            knee, case_id=f"n{i}", feasible=False, values=values, labels=labels
        )

    torque = {"binding_drive": "shoulder", "binding_limit": "torque"}
    speed = {"binding_drive": "waist", "binding_limit": "speed"}
    others = [near(0, **torque), near(1, **torque), near(2, **speed), near(3, **torque), near(4)]
    others.append(near(9, **speed))  # beyond the NEIGHBOURS nearest: not counted
    assert NEIGHBOURS == 5
    res = dataclasses.replace(res, infeasible=others, failed=[])
    text = _neighbour(study, res, knee)
    assert text.startswith("n0 (") and "(binding: shoulder torque)" in text
    assert text.endswith(
        "of the 5 nearest infeasible designs, 3 bound by shoulder torque, "
        "1 bound by waist speed, 1 infeasible"
    )
