"""The default study's own report (`make study`) in a real browser: the recommendation at its
top, the infeasible designs drawn, axis titles with their units, at most 2.5 MB, its load event
within 2 s (issue 21's "done when", checked on the report it is about, not a smaller one); and
the servo it reports: each design's own resonance over r = 2 sets its ceiling (issue 18)."""

from __future__ import annotations

import html
import math
import re

import pytest
from helpers.browser import dump_dom, find_browser
from test_optimisation.test_interactive_report import LOAD_LIMIT_MS, _load_ms, _results, _self_test

from optimisation.metrics import METRICS
from optimisation.reporting.recommendation import LIMIT_WORDS, recommend


@pytest.fixture(scope="module")
def default_study(default_study_run):
    """The default study run as `make study` runs it (two workers), its report included:
    conftest's one run per session, which test_front_limits reads too."""
    return default_study_run


def _browser() -> None:
    if find_browser() is None:
        pytest.skip("no Chromium found (chromium, chromium-browser, google-chrome on PATH)")


@pytest.mark.slow
def test_the_recommendation_is_at_the_top_and_in_the_summary(default_study):
    _browser()
    study, out, summary = default_study
    res = _results(study, out)
    dom = dump_dom(out / "report.html", fragment="test")
    block = re.search(r'<section id="recommendation".*?</section>', dom, re.DOTALL)
    assert block, "no recommendation block"
    assert dom.index('id="recommendation"') < dom.index("<h2>Summary</h2>")
    text = html.unescape(re.sub(r"<[^>]+>", " ", block.group(0)))
    assert f"Recommended design: {res.knee_row.case_id}" in text
    for part in ("Balance:", "Servo:", "Bounds it sits on:", "Nearest infeasible design:", "Why:"):
        assert part in text, part
    assert summary.notes[0].startswith(f"recommended: {res.knee_row.case_id} (the knee)")
    assert summary.failed == 0  # a design without a servo is infeasible, not failed


@pytest.mark.slow
def test_infeasible_designs_are_drawn_and_axes_carry_units(default_study):
    _browser()
    study, out, _ = default_study
    res = _results(study, out)
    assert len(res.infeasible) > 0
    seen = _self_test(dump_dom(out / "report.html", fragment="test"))
    assert len(seen["pairs"]) == 3
    for pair in seen["pairs"]:
        i, j = (int(k) for k in pair["id"].split("-")[-2:])
        # An infeasible design is drawn where it has both objectives: one without a servo
        # has no closed-loop error or power (its perfect-tracking metrics are in cases.csv),
        # and it is on the feasibility map over the variables instead.
        pair_metrics = (res.objectives[i][0], res.objectives[j][0])
        placed = [
            r for r in res.infeasible if all(math.isfinite(r.number(m)) for m in pair_metrics)
        ]
        assert pair["traces"]["infeasible"]["n"] == len(placed)
        unplaced = len(res.infeasible) - len(placed)
        if unplaced:
            assert f"{unplaced} infeasible designs without these values" in pair["title"]
        for title, (metric, _) in ((pair["x"], res.objectives[i]), (pair["y"], res.objectives[j])):
            unit = METRICS[metric].unit
            assert title.startswith(METRICS[metric].label + (f", {unit}" if unit else ""))
            assert "_" not in title  # no raw identifier
    assert "feasibility_map.png" in (out / "report.html").read_text(encoding="utf-8")


@pytest.mark.slow
def test_the_report_is_small_and_loads_quickly(default_study):
    _browser()
    _, out, _ = default_study
    page = out / "report.html"
    assert page.stat().st_size <= 2.5e6
    assert _load_ms(page) <= LOAD_LIMIT_MS


@pytest.mark.slow
def test_each_designs_own_resonance_sets_its_servo(default_study):
    """No resonance the same for every design: every drive's ceiling is min(2 pi 500 / 20,
    omega_R,i / 2) with omega_R,i its own recorded resonance (Craig's half), its w at most
    that; a heavier arm has the lower waist resonance (each step up the grid's counterweight
    or link-3 mass, the others held), so no stiffer servo; the knee's servo sentence names
    the rule, its source and the limit that set its w."""
    study, out, _ = default_study
    cs = study.spec.evaluation.controller_settings
    assert cs.structural_resonance_rad_per_s is None and cs.resonance_ratio == 2.0
    res = _results(study, out)
    rows = [r for r in res.cases if not r.failed]
    sampling = 2 * math.pi * 500.0 / 20.0
    tuned = 0
    for row in rows:
        w = row.bandwidths()
        for k, drive in enumerate(("waist", "shoulder", "elbow")):
            omega = row.number(f"resonance_{drive}_rad_per_s")
            ceiling = row.number(f"bandwidth_ceiling_{drive}_rad_per_s")
            assert ceiling == pytest.approx(min(sampling, omega / 2.0), rel=1e-12)
            if w is not None:
                assert w[k] <= ceiling * (1 + 1e-12)
        tuned += w is not None
    assert tuned > 0
    grid = {
        (
            r.number("counterweight_mass_kg"),
            r.number("counterweight_distance_m"),
            r.number("link3_mass_kg"),
        ): r.number("resonance_waist_rad_per_s")
        for r in rows
        if r.stage == "sweep"
    }
    levels = [sorted({key[i] for key in grid}) for i in range(3)]
    for axis in (0, 2):  # the counterweight's mass, link 3's mass
        for key in grid:
            i = levels[axis].index(key[axis])
            if i + 1 < len(levels[axis]):
                up = list(key)
                up[axis] = levels[axis][i + 1]
                assert grid[tuple(up)] < grid[key], (key, axis)
    rec = recommend(study, res)
    assert "omega_R its own first resonance" in rec.servo and "r = 2 (Craig 2005" in rec.servo
    knee_limit = res.knee_row.labels["bandwidth_limit"]
    assert f"set by {LIMIT_WORDS[knee_limit]}" in rec.servo
    assert "assumed" not in rec.servo
