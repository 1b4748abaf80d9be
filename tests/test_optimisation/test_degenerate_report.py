"""Every plot and the HTML report on degenerate sets of cases (no simulation: synthetic
rows of the smoke study): no case, no feasible case, one, two, all on the front, an
objective constant over the feasible cases.  Each must draw and say what it has."""

import re

import pytest
from conftest import SMOKE
from helpers.synthetic import synthetic_case_row
from PIL import Image

from design.study import load_study
from optimisation.reporting.study_html import build_report
from optimisation.search.fronts import hypervolume_history, pareto_rows


@pytest.fixture(scope="module")
def study():
    return load_study(SMOKE)


def _row(study, case_id, f, **kw):
    return synthetic_case_row(study, case_id, f, **kw)


def _sets(study) -> dict:
    """Named sets of rows: objectives (coupling, settled error mm, power W), all minimised."""
    base = _row(study, "baseline", (0.5, 2.0, 900.0), stage="baseline")
    infeasible = _row(study, "s0090", (0.1, 0.1, 100.0), feasible=False)
    failed = _row(study, "s0091", (), failed=True)
    trade = [
        _row(study, f"s{k:04d}", (0.2 + 0.1 * k, 3.0 - 0.5 * k, 500.0 + 10 * k), variables=(k, 5))
        for k in range(5)
    ]
    return {
        "no case": [base],
        "no case, no baseline": [],
        "no feasible case": [base, infeasible, failed],
        "one feasible": [base, infeasible, trade[0]],
        "one feasible, no baseline": [trade[0]],
        "two feasible, both on the front": [base, trade[0], trade[1]],
        "two feasible, one dominated": [
            base,
            trade[0],
            _row(study, "s0009", (0.9, 9.0, 990.0), variables=(7, 7)),
        ],
        "all on the front": [base, failed, infeasible, *trade],
        "one objective constant": [
            base,
            *(
                _row(study, f"s{k:04d}", (0.3, 3.0 - 0.5 * k, 500.0 + 10 * k), variables=(k, 6))
                for k in range(4)
            ),
        ],
        "every objective constant": [
            base,
            *(_row(study, f"s{k:04d}", (0.3, 1.0, 500.0), variables=(k, 6)) for k in range(3)),
        ],
        "optimiser only, all on the front": [
            base,
            *(
                _row(
                    study,
                    f"g{k}",
                    (0.2 + 0.1 * k, 3.0 - 0.5 * k, 500.0),
                    stage="optimise",
                    generation=k // 2,
                    variables=(k, 5),
                )
                for k in range(4)
            ),
        ],
    }


#: The sets `make test-fast` draws (none, no front, a whole front): each set's report draws
#: all seven plots (some 4 s), so the other sets are left to `make test` (marked slow).
FAST = ("no case, no baseline", "no feasible case", "all on the front")
NAMES = [
    pytest.param(name, marks=() if name in FAST else pytest.mark.slow, id=name)
    for name in _sets(load_study(SMOKE))
]


@pytest.fixture(scope="module", params=NAMES)
def report(request, study, tmp_path_factory):
    """(set name, front, folder, report path) of one set's report, built once for both
    tests below: build_report draws every plot into the folder (write_plots_of, what
    `armopt run` and `armopt report` call), then inlines them."""
    name = request.param
    rows = _sets(study)[name]
    front = pareto_rows(study, rows)
    out = tmp_path_factory.mktemp("degenerate")
    path = build_report(
        study, out, rows=rows, front=front, history=hypervolume_history(study, rows)
    )
    return name, front, out, path


def _check_png(path):
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG" and min(im.size) > 200, (path.name, im.size)


def test_every_plot_draws_a_degenerate_set(report):
    _, _, out, _ = report
    plots = sorted(out.glob("*.png"))
    # three pairs, parallel coordinates, scatter matrix, hypervolume, feasibility map
    assert len(plots) == 7, [p.name for p in plots]
    for path in plots:
        _check_png(path)


def test_the_report_is_written_for_a_degenerate_set(report):
    _, front, out, path = report
    text = path.read_text(encoding="utf-8")
    assert text.rstrip().endswith("</html>")
    images = re.findall(r'<img [^>]*src="data:image/png;base64,', text)
    assert len(images) == 7  # every plot drawn, inlined
    if front:
        table = re.search(r'<table id="pareto">.*?<tbody>(.*?)</tbody>', text, re.DOTALL)
        assert table.group(1).count("<tr") == len(front)
    else:
        assert "there is no Pareto front" in text
    assert not list(out.glob(".*.tmp"))


def test_the_degenerate_fronts_are_what_the_rows_say(study):
    """The sets test what they are named for."""
    sets = _sets(study)
    assert pareto_rows(study, sets["no feasible case"]) == []
    assert [r.case_id for r in pareto_rows(study, sets["one feasible"])] == ["s0000"]
    assert len(pareto_rows(study, sets["two feasible, both on the front"])) == 2
    assert len(pareto_rows(study, sets["two feasible, one dominated"])) == 1
    assert len(pareto_rows(study, sets["all on the front"])) == 5
    assert len(pareto_rows(study, sets["every objective constant"])) == 1
    assert hypervolume_history(study, sets["no case"]) == []
    assert hypervolume_history(study, []) == []


def test_armopt_report_on_a_header_only_cases_file(study, tmp_path, run_cli):
    """A run killed before its baseline row leaves cases.csv with its header only: the
    report is rebuilt and says there are no cases."""
    import yaml

    from optimisation.results.files import write_csv
    from optimisation.results.provenance import RESOLVED_NAME, resolved_document
    from optimisation.search.cases import columns

    (tmp_path / RESOLVED_NAME).write_text(yaml.safe_dump(resolved_document(study)))
    write_csv(tmp_path / "cases.csv", [], columns(study))
    result = run_cli("report", tmp_path)
    assert result.code == 0, result.err
    assert result.out.startswith("0 cases, 0 failed, 0 feasible, Pareto front of 0")
    text = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert "0 (0 sweep, 0 optimiser)" in text and "there is no Pareto front" in text
    assert (
        tmp_path / "hypervolume.csv"
    ).read_text() == "stage,generation,evaluations,hypervolume\n"
