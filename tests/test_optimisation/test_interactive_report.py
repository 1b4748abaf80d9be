"""The report's interactive views in a real browser: hover, click and brush."""

import html
import json
import re

import pandas as pd
import pytest
from helpers.browser import dump_dom, find_browser

from optimisation.reporting.interactive import cases_json
from optimisation.reporting.study_results import sort_results
from optimisation.reporting.units import label_of
from optimisation.results.rows import read_cases


@pytest.fixture
def smoke(smoke_run):
    return smoke_run


def _self_test(dom: str) -> dict:
    found = re.search(r'<pre id="armopt-test"[^>]*>(.*?)</pre>', dom, re.DOTALL)
    assert found, "no self-test element in the page"
    return json.loads(html.unescape(found.group(1))) if found.group(1) else {}


def test_plotly_is_a_sidecar_loaded_once_and_nothing_is_fetched(smoke):
    _, out, _ = smoke
    text = (out / "report.html").read_text(encoding="utf-8")
    assert "* plotly.js v" not in text  # the bundle's banner: not in the page
    assert (out / "plotly.min.js").read_text(encoding="utf-8").count("* plotly.js v") == 1
    assert re.findall(r'data-src="([^"]+)"', text) == ["plotly.min.js"]  # loaded once
    assert not re.findall(r"<script[^>]*\bsrc=", text, re.IGNORECASE)
    assert text.count('class="plotly-graph-div armopt-figure"') == 3 + 1  # pairs, parcoords
    assert "<noscript>" in text
    tornados = len(list(out.glob("sensitivity_*.png")))  # one per case of sensitivity.csv
    pngs = re.findall(r'<img [^>]*src="data:image/png;base64,', text)
    assert len(pngs) == 7 + tornados  # the PNGs stay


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
    first = study.space.variables[0]
    assert brush["label"] == label_of(first.name, path=first.path)  # "Counterweight mass, kg"
    lo, hi = brush["range"]
    values = lines[first.name]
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


# --- issue 21: the recommendation, infeasible designs, labels, size and load time -----------

#: A failure reason shared by two cases, as a max_bandwidth study records it.
_REASON = "no bandwidth >= w_min = 10 rad/s keeps the drives within limits"


@pytest.fixture(scope="module")
def tight(smoke_run, tmp_path_factory):
    """The smoke study's results with its shoulder-torque limit lowered to the cases'
    median (study.resolved.yaml, each row's margin and feasibility rewritten to match)
    and two cases turned into failures with one reason and no results, its report
    rebuilt: a report with infeasible and failed designs.  (study, folder, summary)."""
    import shutil

    import yaml

    from optimisation.cli.report import rebuild
    from optimisation.results.files import write_csv
    from optimisation.results.provenance import load_resolved
    from optimisation.results.rows import read_header

    _, results, _ = smoke_run
    out = tmp_path_factory.mktemp("tight")
    shutil.copytree(results, out, dirs_exist_ok=True)
    doc = yaml.safe_load((out / "study.resolved.yaml").read_text(encoding="utf-8"))
    (constraint,) = doc["study"]["constraints"]
    metric = constraint["metric"]
    rows = read_cases(out)
    limit = float(pd.Series([r.number(metric) for r in rows]).median())
    constraint["max"] = limit
    (out / "study.resolved.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    header = read_header(out)
    variables = [c for c in header if c.endswith("_kg")][:2]
    cells = []
    for k, r in enumerate(rows):
        row = r.cells(header)
        margin = limit - r.number(metric)
        row[f"margin_{metric}"] = repr(margin)
        row["feasible"] = "true" if margin >= 0 else "false"
        if r.stage == "sweep" and k in (2, 3):  # failed: the variables stay, no results
            row = {
                c: (v if c in ("case_id", "stage", "generation", *variables) else "")
                for c, v in row.items()
            }
            row.update(failed="true", feasible="false", reason=_REASON)
        cells.append(row)
    write_csv(out / "cases.csv", cells, header)
    for stale in ("pareto.csv", "report.html", "sensitivity.csv"):
        (out / stale).unlink(missing_ok=True)
    summary = rebuild(out)
    return load_resolved(out), out, summary


def _results(study, out):
    rows = read_cases(out)
    ids = set(pd.read_csv(out / "pareto.csv")["case_id"])
    return sort_results(study, rows, [r for r in rows if r.case_id in ids])


def test_the_tight_fixture_has_infeasible_and_failed_cases(tight):
    study, out, summary = tight
    res = _results(study, out)
    assert len(res.failed) == 2 and len(res.infeasible) >= 3 and len(res.feasible) >= 3
    assert summary.failed == 2


def test_recommendation_block_and_summary_line(tight):
    """The top of the page names the knee and compares it with the baseline in numbers;
    the run's summary says the same in its first note."""
    if find_browser() is None:
        pytest.skip("no Chromium found (chromium, chromium-browser, google-chrome on PATH)")
    from optimisation.reporting.units import fmt

    study, out, summary = tight
    res = _results(study, out)
    knee, base = res.knee_row, res.baseline
    dom = dump_dom(out / "report.html", fragment="test")
    block = re.search(r'<section id="recommendation".*?</section>', dom, re.DOTALL)
    assert block, "no recommendation block"
    assert dom.index('id="recommendation"') < dom.index("<h2>Summary</h2>")  # at the top
    text = html.unescape(re.sub(r"<[^>]+>", " ", block.group(0)))
    assert f"Recommended design: {knee.case_id}" in text
    for part in ("Balance:", "Servo:", "Bounds it sits on:", "Nearest infeasible design:", "Why:"):
        assert part in text, part
    c3 = knee.number("link3_centroid_offset_m")
    assert f"c3 = {fmt(c3)} m" in text
    for metric, _ in res.objectives:  # each objective, baseline -> knee, in the why
        before, after = base.number(metric), knee.number(metric)
        assert f"{fmt(before)} -> {fmt(after)}" in text, metric
        assert f"{(after - before) / abs(before) * 100:+.0f} %" in text, metric
    # The nearest infeasible design is one of the infeasible or failed cases.
    near = re.search(r"Nearest infeasible design: (\S+) \(", text).group(1)
    assert near in {r.case_id for r in res.infeasible + res.failed}
    line = summary.notes[0]
    assert line.startswith(f"recommended: {knee.case_id} (the knee)")
    assert f"{fmt(base.number(res.objectives[0][0]))} -> " in line and "\n" not in line


def test_infeasible_points_greyed_axes_labelled_and_clipped(tight):
    """Each objective pair draws the infeasible cases in grey, titles its axes with the
    metric's label and unit, and shows the front's window, naming the points left out."""
    if find_browser() is None:
        pytest.skip("no Chromium found (chromium, chromium-browser, google-chrome on PATH)")
    from optimisation.metrics import METRICS

    study, out, _ = tight
    res = _results(study, out)
    seen = _self_test(dump_dom(out / "report.html", fragment="test"))
    assert len(seen["pairs"]) == 3
    better = {"minimize": "lower is better", "maximize": "higher is better"}
    for pair in seen["pairs"]:
        i, j = (int(k) for k in pair["id"].split("-")[-2:])
        (a, da), (b, db) = res.objectives[i], res.objectives[j]
        for title, metric, direction in ((pair["x"], a, da), (pair["y"], b, db)):
            unit = METRICS[metric].unit
            expected = METRICS[metric].label + (f", {unit}" if unit else "")
            assert title == f"{expected} ({better[direction]})"
            assert "_" not in title  # no raw identifier
        infeasible = pair["traces"]["infeasible"]
        assert infeasible["n"] == len(res.infeasible) > 0
        assert infeasible["color"] == "#a8a8a8"  # grey
        assert "failed" not in pair["traces"]  # the failed cases have no values
        assert "2 failed cases without values" in pair["title"]
        # The window: the front and the baseline, 15 % of their range either side.
        shown = [*res.front, res.baseline]
        for axis, metric in (("x_range", a), ("y_range", b)):
            v = [r.number(metric) for r in shown]
            lo, hi = min(v), max(v)
            assert pair[axis] == pytest.approx([lo - 0.15 * (hi - lo), hi + 0.15 * (hi - lo)])
        (x0, x1), (y0, y1) = pair["x_range"], pair["y_range"]
        left_out = sum(
            not (x0 <= r.number(a) <= x1 and y0 <= r.number(b) <= y1)
            for r in res.feasible + res.infeasible
        )
        note = f"{left_out} points outside the front's window"
        assert (note in pair["title"]) == (left_out > 0), (note, pair["title"])


def test_repeated_reasons_are_grouped_with_their_counts(tight):
    _, out, _ = tight
    text = (out / "report.html").read_text(encoding="utf-8")
    table = re.search(r'<table id="failed">.*?<tbody>(.*?)</tbody>', text, re.DOTALL).group(1)
    assert table.count(html.escape(_REASON, quote=True)) == 1  # once, not once a case
    row = re.search(r"<tr><td[^>]*>failed</td><td>(\d+)</td>", table)
    assert row and row.group(1) == "2"
    assert "feasibility_map.png" in text


#: Openings of a page ``_load_ms`` makes at most, and the load time it stops at.
LOAD_OPENINGS = 3
LOAD_LIMIT_MS = 2000.0


def _load_ms(page) -> float:
    """The page's load event (ms from navigation, its own performance timing), on the real
    clock: the best of up to three openings, so another process's burst does not count.
    It stops at the first opening within LOAD_LIMIT_MS: the best of three is within the
    limit exactly when one of them is, and each opening is a browser's 5 CPU-s."""
    times = []
    while len(times) < LOAD_OPENINGS and not (times and min(times) <= LOAD_LIMIT_MS):
        dom = dump_dom(page, virtual_time_ms=None)
        found = re.search(r'id="armopt-plots-status" data-load-ms="([0-9.]+)"', dom)
        assert found, "the page recorded no load time"
        times.append(float(found.group(1)))
    return min(times)


def test_report_size_and_load_time(tight):
    """report.html is at most 2.5 MB (plotly.js and the animation are sidecar files beside
    it, counted apart) and reaches its load event within 2 s in headless Chromium."""
    if find_browser() is None:
        pytest.skip("no Chromium found (chromium, chromium-browser, google-chrome on PATH)")
    _, out, _ = tight
    page = out / "report.html"
    size = page.stat().st_size
    sidecars = {p.name: p.stat().st_size for p in out.glob("*") if p.suffix in (".js", ".html")}
    sidecars.pop("report.html")
    print(f"report.html {size / 1e6:.2f} MB; sidecars {sidecars}")
    assert size <= 2.5e6
    assert set(sidecars) <= {"plotly.min.js", "knee_animation.html"}
    load = _load_ms(page)
    print(f"load event {load:.0f} ms")
    assert load <= LOAD_LIMIT_MS
