"""Studies on the batched closed-loop engine (models/batch/): the ``evaluation.engine``
setting, the batch engine against the Drake diagram for one design, batches of cases
(rows identical whatever the batch size and worker count) and the front's verification
on the Drake engine."""

from dataclasses import replace

import pytest
import yaml
from conftest import SMOKE, run_cli

from design import ConfigError
from design.settings import EvaluationSettings
from design.study import load_study

#: The smoke study as a small closed-loop study: a 2 x 2 grid of the two variables on the
#: short two-stop task, payloads 0 and 5 kg, the tool error among the objectives, no optimiser.
CLOSED_LOOP = {
    "evaluation.fidelity": "closed_loop",
    "variables": [
        {"path": "counterweight.mass_kg", "bounds": [0.0, 40.0], "grid_points": 2},
        {"path": "link3.mass_kg", "bounds": [5.0, 15.0], "grid_points": 2},
    ],
    "objectives": [
        {"metric": "tool_error_max_mm"},
        {"metric": "settled_error_max_mm"},
        {"metric": "peak_total_power_W"},
    ],
    "constraints": [],
    "optimiser": None,
    "outputs.plots": False,
    "outputs.report": False,
}


def closed_loop_study(**more):
    """The small closed-loop study, with more ``--override`` pairs."""
    return load_study(SMOKE, overrides={**CLOSED_LOOP, **more})


def verified_study(**more):
    """The small closed-loop study on its heavier payload alone (5 kg), for the tests of the
    front's verification: each payload is one Drake closed loop per verified design, and the
    front is the same four of the five cases with one payload as with both.  The engines'
    agreement on both payloads: ``test_the_batch_engine_agrees_with_drake_on_the_base_design``."""
    return closed_loop_study(**{"evaluation.payloads_kg": [5.0], **more})


# --- the setting ----------------------------------------------------------------------------


def test_studies_default_to_the_batch_engine_and_settings_to_drake():
    assert EvaluationSettings().engine == "drake"
    assert load_study(SMOKE).spec.evaluation.engine == "batch"
    drake = load_study(SMOKE, overrides={"evaluation.engine": "drake"})
    assert drake.spec.evaluation.engine == "drake"


def test_the_resolved_study_records_the_engine(tmp_path):
    from optimisation.results.provenance import resolved_document

    doc = resolved_document(load_study(SMOKE))
    assert doc["study"]["evaluation"]["engine"] == "batch"


def test_an_unknown_engine_exits_2_naming_the_key(tmp_path):
    with pytest.raises(ConfigError) as info:
        load_study(SMOKE, overrides={"evaluation.engine": "warp"})
    assert any(p.path == "evaluation.engine" for p in info.value.problems)
    data = yaml.safe_load(SMOKE.read_text())
    data["evaluation"]["engine"] = "warp"
    data["base_design"] = str(SMOKE.parent / data["base_design"])
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(data))
    result = run_cli("run", path, "--out", tmp_path / "out", "--quiet")
    assert result.code == 2
    assert f"{path}: evaluation.engine" in result.err and "Traceback" not in result.err


def test_a_continuous_controller_on_the_batch_engine_is_refused():
    with pytest.raises(ConfigError) as info:
        closed_loop_study(**{"evaluation.controller_settings.rate_Hz": None})
    assert any(p.path == "evaluation.engine" for p in info.value.problems)


def test_evaluate_takes_the_engine_option(tmp_path):
    result = run_cli("evaluate", "x.yaml", "--task", "t", "--controller", "mrac", "--engine", "x")
    assert result.code == 2 and "--engine" in result.err


def test_the_batch_engine_agrees_with_drake_on_the_base_design():
    """The smoke study's base design (payloads 0 and 5 kg, the two-stop task) under
    pd_gravity_table: every metric within 1%, tool errors within 0.05 mm."""
    from optimisation.evaluation import evaluate
    from optimisation.metrics import compute_metrics

    study = closed_loop_study()
    settings = study.spec.evaluation
    assert settings.engine == "batch" and settings.controller == "pd_gravity_table"
    batch = evaluate(study.space.base, study.task, settings)
    drake = evaluate(study.space.base, study.task, replace(settings, engine="drake"))
    assert not batch.failed and not drake.failed
    assert "engine" in batch.runs[0].extras and "engine" not in drake.runs[0].extras
    a, b = compute_metrics(batch), compute_metrics(drake)
    assert a.keys() == b.keys()
    for name, expected in b.items():
        got = a[name]
        if not isinstance(expected, float) or isinstance(expected, bool):
            assert got == expected, name
        elif name.endswith("_mm"):
            assert abs(got - expected) <= 0.05, (name, got, expected)
        else:
            assert abs(got - expected) <= 0.01 * abs(expected) + 1e-12, (name, got, expected)


# --- batches of cases -----------------------------------------------------------------------

#: Columns that hold the machine's time, not the case's result.
TIMING = ("seconds", "dynamics_seconds")


def _results(out):
    """cases.csv's rows by case id, as text, without the timing columns."""
    from optimisation.results.rows import read_cases, read_header

    header = [c for c in read_header(out) if c not in TIMING]
    return {r.case_id: r.cells(header) for r in read_cases(out)}


def test_rows_are_identical_whatever_the_batch_size_and_workers(tmp_path):
    """The small closed-loop study with one case per batch, five, and on two workers: every
    row bit for bit the same (floats are written with repr)."""
    from optimisation.study_run import run_study

    study = closed_loop_study(**{"verification.designs": "none"})
    runs = {
        "one": {"batch_size": 1},
        "five": {"batch_size": 5},
        "two_workers": {"workers": 2},
    }
    found = {}
    for name, kwargs in runs.items():
        run_study(study, out_dir=tmp_path / name, progress=False, report=False, **kwargs)
        found[name] = _results(tmp_path / name)
    assert len(found["one"]) == 5 and all(r["failed"] == "false" for r in found["one"].values())
    assert found["one"] == found["five"] == found["two_workers"]


def test_a_bad_case_in_a_batch_fails_alone():
    """An invalid design and an unreachable task in a batch are failed rows with their
    reasons; the other rows are those ``evaluate_case`` gives each case alone."""
    from optimisation.search.cases import Case, evaluate_case, evaluate_cases

    study = closed_loop_study()
    base = study.space.base
    invalid = replace(base, gripper=replace(base.gripper, mass_kg=-1.0))
    short = replace(base, link2=replace(base.link2, length_m=0.2))
    cases = [
        Case("a", "sweep", None, (0.0, 5.0)),
        Case("bad", "sweep", None, tuple(study.space.vector(base)), design=invalid),
        Case("far", "sweep", None, tuple(study.space.vector(base)), design=short),
        Case("b", "sweep", None, (40.0, 15.0)),
    ]
    rows = evaluate_cases(study, cases)
    assert [r["case_id"] for r in rows] == ["a", "bad", "far", "b"]
    assert rows[1]["failed"] and "gripper.mass_kg" in rows[1]["reason"]
    assert rows[2]["failed"] and rows[2]["reason"].startswith("task:")
    for row, case in ((rows[0], cases[0]), (rows[3], cases[3])):
        alone = evaluate_case(study, case)
        assert not row["failed"]
        assert {k: v for k, v in row.items() if k not in TIMING} == {
            k: v for k, v in alone.items() if k not in TIMING
        }


# --- the front's verification on drake ------------------------------------------------------


def _verification(out):
    import csv

    with open(out / "verification.csv", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow  # a closed-loop study and its front on Drake (some 9 s)
def test_the_front_is_verified_on_drake(tmp_path):
    """Every front design on drake: the objectives of both engines, their relative
    difference within the 1% tolerance, in the summary and at the top of the report."""
    from optimisation.study_run import run_study

    study = verified_study(**{"outputs.report": True})
    summary = run_study(study, out_dir=tmp_path, progress=False)
    lines = _verification(tmp_path)
    front = (tmp_path / "pareto.csv").read_text().splitlines()[1:]
    assert len(lines) == summary.pareto == len(front) >= 1
    for line in lines:
        assert line["drake_failed"] == "false"
        for o in study.spec.objectives:
            batch, drake = float(line[f"{o.metric}_batch"]), float(line[f"{o.metric}_drake"])
            difference = float(line[f"{o.metric}_relative_difference"])
            assert difference == pytest.approx(abs(batch - drake) / abs(drake), rel=1e-9)
            assert difference < 0.01
    assert summary.verification.within and summary.verification.designs == len(lines)
    html = (tmp_path / "report.html").read_text()
    assert html.index('id="verification"') < html.index("<h2>Summary</h2>")
    assert "within the tolerance 0.01" in html


def test_the_knee_alone_and_a_tolerance_it_exceeds(tmp_path):
    from optimisation.study_run import run_study

    study = verified_study(**{"verification": {"designs": "knee", "tolerance": 1e-300}})
    summary = run_study(study, out_dir=tmp_path, progress=False, report=False)
    assert len(_verification(tmp_path)) == 1
    assert not summary.verification.within and "EXCEEDS" in summary.verification.line()


def test_a_capped_front_verifies_its_knee_and_ends_in_the_fronts_order(tmp_path):
    """verification.max_designs: at most that many front designs, the knee and each
    objective's best among them, in pareto.csv's order, and the summary says so."""
    import csv

    from optimisation.search.cases import objective_matrix
    from optimisation.search.pareto import knee_index
    from optimisation.study_run import run_study

    study = verified_study(**{"verification": {"designs": "front", "max_designs": 3}})
    summary = run_study(study, out_dir=tmp_path, progress=False, report=False)
    with (tmp_path / "pareto.csv").open(newline="") as fh:
        front = [r["case_id"] for r in csv.DictReader(fh)]
    ids = [line["case_id"] for line in _verification(tmp_path)]
    assert len(front) > 3, "the smoke front must be longer than the cap for this test"
    assert len(ids) == 3 and ids == [i for i in front if i in ids]
    from optimisation.results.rows import read_cases

    rows = {r.case_id: r for r in read_cases(tmp_path)}
    front_rows = [rows[i] for i in front]
    f, _ = objective_matrix(study, front_rows)
    expected = {front[knee_index(f)], *(front[int(k)] for k in f.argmin(0))}
    assert expected <= set(ids)
    assert "(at most 3, spread along the front" in summary.verification.line()


def test_no_verification_for_drake_perfect_tracking_or_none(tmp_path, smoke_run):
    from optimisation.study_run import run_study

    _, out, summary = smoke_run  # perfect_tracking: already the reference physics
    assert summary.verification is None and not (out / "verification.csv").exists()
    study = closed_loop_study(
        **{"verification": {"designs": "none"}, "evaluation.payloads_kg": [0.0]}
    )
    summary = run_study(study, out_dir=tmp_path, progress=False, report=False)
    assert summary.verification is None and not (tmp_path / "verification.csv").exists()


@pytest.mark.parametrize(
    ("value", "key"),
    [
        ({"designs": "all"}, "verification.designs"),
        ({"tolerance": -0.1}, "verification.tolerance"),
        ({"tolerance": 0}, "verification.tolerance"),
        ({"max_designs": 0}, "verification.max_designs"),
        ({"max_designs": 2.5}, "verification.max_designs"),
    ],
)
def test_bad_verification_keys_are_refused(value, key):
    with pytest.raises(ConfigError) as info:
        load_study(SMOKE, overrides={"verification": value})
    assert any(p.path == key for p in info.value.problems), info.value


def test_a_resumed_batch_run_keeps_its_rows_and_gives_the_same_others(tmp_path):
    """A run cut after two rows, resumed with batches of five: the kept rows are not
    evaluated again and every row is that of an uninterrupted run."""
    import shutil

    from optimisation.study_run import run_study

    study = verified_study(**{"verification.designs": "knee"})
    run_study(study, out_dir=tmp_path / "whole", progress=False, report=False, batch_size=1)
    shutil.copytree(tmp_path / "whole", tmp_path / "cut")
    cases = tmp_path / "cut" / "cases.csv"
    kept = cases.read_text().splitlines(keepends=True)[:3]  # the header and two rows
    cases.write_text("".join(kept))
    run_study(
        study, out_dir=tmp_path / "cut", progress=False, report=False, resume=True, batch_size=5
    )
    assert cases.read_text().splitlines(keepends=True)[:3] == kept
    assert _results(tmp_path / "cut") == _results(tmp_path / "whole")


def test_evaluate_runs_on_the_batch_engine_when_asked(tmp_path):
    """`armopt evaluate --engine batch`: the metrics of the Drake engine's evaluation."""
    import json

    from design import load_design
    from design.loader import ROOT
    from design.task import load_task
    from optimisation.evaluation import evaluate
    from optimisation.metrics import compute_metrics

    design, task = ROOT / "studies/designs/trallfa.yaml", tmp_path / "short.yaml"
    task.write_text(
        "name: short\ncyclic: false\nsetpoints:\n"
        "  - {name: a, joints_rad: [0.0, 0.2, 0.8], dwell_s: 0.0}\n"
        "  - {name: b, joints_rad: [0.3, 0.3, 0.7], dwell_s: 0.3}\n"
    )
    # One payload: each is a Drake closed loop below (the engines' agreement over two is
    # test_the_batch_engine_agrees_with_drake_on_the_base_design's); no animation: not read here.
    args = ["--task", task, "--controller", "pd_gravity_table", "--payload", "4", "--no-animation"]
    result = run_cli("evaluate", design, *args, "--engine", "batch", "-o", tmp_path / "o")
    assert result.code == 0, result.err
    got = json.loads((tmp_path / "o" / "metrics.json").read_text())["metrics"]
    settings = EvaluationSettings(payloads_kg=(4.0,))
    expected = compute_metrics(evaluate(load_design(design), load_task(task), settings))
    assert abs(got["tool_error_max_mm"] - expected["tool_error_max_mm"]) < 0.05


def test_a_finished_study_run_again_is_not_verified_again(tmp_path, monkeypatch):
    """--resume on a complete folder rebuilds the report without the Drake runs (issue 21:
    80 of 92 s), unless the front or the file no longer match: then it verifies again."""
    from optimisation.search import verification
    from optimisation.study_run import run_study

    study = verified_study(**{"verification": {"designs": "knee", "tolerance": 0.01}})
    run_study(study, out_dir=tmp_path, progress=False, report=False)
    before = (tmp_path / "verification.csv").read_text()
    calls = []
    real = verification.row_case
    monkeypatch.setattr(verification, "row_case", lambda *a: calls.append(a) or real(*a))
    run_study(study, out_dir=tmp_path, resume=True, progress=False, report=False)
    assert calls == [] and (tmp_path / "verification.csv").read_text() == before
    # A verification.csv that no longer matches the front is not trusted: verified again.
    line = _verification(tmp_path)[0]
    metric = study.spec.objectives[0].metric
    tampered = before.replace(line[f"{metric}_batch"], "1.0", 1)
    (tmp_path / "verification.csv").write_text(tampered)
    run_study(study, out_dir=tmp_path, resume=True, progress=False, report=False)
    assert len(calls) == 1 and (tmp_path / "verification.csv").read_text() == before
