"""The report's interactive views in a real browser: hover, click and brush."""

import html
import json
import re

import pandas as pd
import pytest
from helpers.browser import dump_dom, find_browser

from optimisation.reporting.interactive import cases_json
from optimisation.reporting.study_results import sort_results
from optimisation.results.rows import read_cases


@pytest.fixture
def smoke(smoke_run):
    return smoke_run


def _self_test(dom: str) -> dict:
    found = re.search(r'<pre id="armopt-test"[^>]*>(.*?)</pre>', dom, re.DOTALL)
    assert found, "no self-test element in the page"
    return json.loads(html.unescape(found.group(1))) if found.group(1) else {}


def test_plotly_is_inlined_once_and_nothing_is_fetched(smoke):
    _, out, _ = smoke
    text = (out / "report.html").read_text(encoding="utf-8")
    assert text.count("* plotly.js v") == 1  # the bundle's banner: inlined once
    assert not re.findall(r"<script[^>]*\bsrc=", text, re.IGNORECASE)
    assert text.count('class="plotly-graph-div"') == 3 + 1  # three pairs and the parcoords
    assert "<noscript>" in text
    tornados = len(list(out.glob("sensitivity_*.png")))  # one per case of sensitivity.csv
    pngs = re.findall(r'<img [^>]*src="data:image/png;base64,', text)
    assert len(pngs) == 6 + tornados  # the PNGs stay


def test_hover_click_and_brush_in_chromium(smoke):
    if find_browser() is None:
        pytest.skip("no Chromium found (chromium, chromium-browser, google-chrome on PATH)")
    study, out, _ = smoke
    seen = _self_test(dump_dom(out / "report.html", fragment="test"))
    front = pd.read_csv(out / "pareto.csv")
    case = seen["hover_case"]
    assert case in set(front["case_id"])  # the front trace's first point
    assert f"case {case}" in seen["hover_text"]  # Plotly's hover label, read from the DOM
    row = front.set_index("case_id").loc[case]
    for var in study.space.variables:  # the label lists the variables with their values
        value = f"{row[var.name]:#.5g}".rstrip(".")  # d3's .5g keeps trailing zeros
        assert f"{var.name} = {value}" in seen["hover_text"], (value, seen["hover_text"])
    assert seen["row_text"].startswith(f"case_id{case}stage")  # the click panel's table
    assert "coupling_index_max" in seen["row_text"]

    cases = pd.read_csv(out / "cases.csv")
    lines = cases[(cases["stage"] != "baseline") & ~cases["failed"]]
    brush = seen["brush"]
    column = brush["label"].split()[0]
    assert column == study.space.variables[0].name
    lo, hi = brush["range"]
    values = lines[column]
    assert lo == pytest.approx(values.min() + 0.25 * (values.max() - values.min()))
    inside = ((values >= lo) & (values <= hi)).sum()
    assert brush["lines"] == len(lines)
    assert brush["kept"] == inside and 0 < inside < len(lines)


def test_without_the_hook_the_page_runs_no_self_test(smoke):
    if find_browser() is None:
        pytest.skip("no Chromium found (chromium, chromium-browser, google-chrome on PATH)")
    _, out, _ = smoke
    dom = dump_dom(out / "report.html")
    assert _self_test(dom) == {}
    assert "Click a point to see its row." in dom  # the script ran without error on load


def test_the_knee_row_links_its_animation_only_when_there_is_one(smoke):
    study, out, _ = smoke
    rows = read_cases(out)
    front = [r for r in rows if r.case_id in set(pd.read_csv(out / "pareto.csv")["case_id"])]
    res = sort_results(study, rows, front)
    knee = res.knee_row.case_id
    data = json.loads(cases_json(res, {knee}))
    assert data["animation"] == {knee: "#knee-animation"}
    assert data["rows"][knee][data["columns"].index("role")] == "knee"
    assert json.loads(cases_json(res, set()))["animation"] == {}
    assert len(data["rows"]) == len(rows)  # every case and the baseline
