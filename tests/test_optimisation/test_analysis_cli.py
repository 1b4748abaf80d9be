"""`armopt run` on an analysis study (studies/paper/): its --override reaches the analysis,
checked as the file's own keys, and the options it does not read are refused, not ignored."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
from conftest import run_cli

from design.loader import ROOT

CLAIM = ROOT / "studies" / "paper" / "rival_controllers.yaml"


@pytest.fixture
def analyses(monkeypatch):
    """run_analysis replaced by a recorder: the analyses it was asked to run."""
    import optimisation.analyses as package

    seen = []

    def record(analysis, *, quick=False):
        seen.append(analysis)
        return SimpleNamespace(verdict="recorded", numbers={})

    monkeypatch.setattr(package, "run_analysis", record)
    return seen


def test_an_override_reaches_the_analysis_it_names(analyses, tmp_path):
    r = run_cli("run", CLAIM, "--out", tmp_path, "--override", "parameters.payloads_kg=[0, 5]")
    assert r.code == 0, r.err
    (analysis,) = analyses
    assert analysis.spec.parameters["payloads_kg"] == [0, 5]


def test_a_misspelt_override_exits_2_before_any_work(analyses, tmp_path):
    r = run_cli("run", CLAIM, "--out", tmp_path / "out", "--override", "paramters.x=1")
    assert r.code == 2
    assert f"{CLAIM}: paramters: unknown key" in r.err and "Traceback" not in r.err
    assert analyses == [] and not (tmp_path / "out").exists()


def test_an_override_of_an_unknown_parameter_is_refused_by_the_analysis(tmp_path):
    """The analysis checks its parameters before any work (the real run_analysis)."""
    r = run_cli("run", CLAIM, "--out", tmp_path / "out", "--override", "parameters.no_such=3")
    assert r.code == 2
    assert f"{CLAIM}: parameters.no_such: unknown key" in r.err and "Traceback" not in r.err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "options",
    [["--workers", "2"], ["--resume"], ["--dask", "local"], ["--batch-size", "8"]],
)
def test_options_an_analysis_does_not_read_exit_2(analyses, tmp_path, options):
    r = run_cli("run", CLAIM, "--out", tmp_path / "out", *options)
    assert r.code == 2
    assert r.err.startswith(f"error: {options[0]}: {CLAIM}: an analysis study runs")
    assert analyses == [] and not (tmp_path / "out").exists()
