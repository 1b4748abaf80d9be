"""`armopt init` writes a commented study that validates and runs as written, with at least one
feasible design on both presets (issue 21, "a starting point")."""

from __future__ import annotations

import csv
import shutil

import pytest
import yaml

from design.loader import ROOT
from design.study import load_study
from optimisation.results.rows import read_cases
from optimisation.search.cases import objective_matrix
from optimisation.search.fronts import pareto_rows
from optimisation.search.pareto import knee_index
from optimisation.search.verification import read_verification

PRESETS = ("trallfa", "puma560")


@pytest.mark.parametrize("preset", PRESETS)
def test_init_writes_a_study_that_validates(tmp_path, run_cli, preset):
    out = tmp_path / f"{preset}.yaml"
    result = run_cli("init", "--design", preset, "-o", out)
    assert result.code == 0, result
    text = out.read_text(encoding="utf-8")
    assert text.startswith("# A first counterweight study of")
    data = yaml.safe_load(text)
    default = yaml.safe_load((ROOT / "studies" / "trallfa_counterweight.yaml").read_text())
    servo = default["evaluation"]["controller_settings"]
    assert data["evaluation"]["controller_settings"] == servo  # the default study's servo
    assert data["task"] == ("machining_cell_puma560" if preset == "puma560" else "machining_cell")
    check = run_cli("validate", out)
    assert check.code == 0, check


def test_init_from_a_design_file_writes_paths_relative_to_the_study(tmp_path, run_cli):
    design = tmp_path / "arms" / "my_arm.yaml"
    design.parent.mkdir()
    shutil.copy(ROOT / "studies" / "designs" / "puma560.yaml", design)
    task = tmp_path / "arms" / "cell.yaml"
    shutil.copy(ROOT / "studies" / "tasks" / "machining_cell_puma560.yaml", task)
    out = tmp_path / "studies" / "mine.yaml"
    out.parent.mkdir()
    result = run_cli("init", "--design", design, "--task", task, "-o", out, "--payload-max", "2")
    assert result.code == 0, result
    data = yaml.safe_load(out.read_text(encoding="utf-8"))
    assert data["base_design"] == "../arms/my_arm.yaml" and data["task"] == "../arms/cell.yaml"
    assert data["evaluation"]["payloads_kg"] == [0.0, 1.0, 2.0]
    assert run_cli("validate", out).code == 0


def test_init_refuses_to_overwrite_and_bad_arguments(tmp_path, run_cli):
    out = tmp_path / "s.yaml"
    out.write_text("keep me", encoding="utf-8")
    result = run_cli("init", "--design", "trallfa", "-o", out)
    assert result.code == 2 and "--force" in result.err and "Traceback" not in result.err
    assert out.read_text(encoding="utf-8") == "keep me"
    assert run_cli("init", "--design", "nonesuch", "-o", tmp_path / "n.yaml").code == 2
    bad = run_cli("init", "--design", "trallfa", "-o", tmp_path / "b.yaml", "--payload-max", "-1")
    assert bad.code == 2 and "--payload-max" in bad.err
    assert run_cli("init", "--design", "trallfa", "-o", out, "--force").code == 0


@pytest.mark.slow
@pytest.mark.parametrize("preset", PRESETS)
def test_init_study_runs_as_written_with_a_feasible_design(tmp_path, run_cli, preset):
    study = tmp_path / f"{preset}.yaml"
    assert run_cli("init", "--design", preset, "-o", study).code == 0
    result = run_cli("run", study, "--workers", "1", "--out", tmp_path / "out", "--quiet")
    assert result.code == 0, result
    rows = read_cases(tmp_path / "out")
    assert sum(r.feasible for r in rows if r.stage != "baseline") >= 1
    # Drake re-runs the recommended design, the knee, alone, and agrees with the batch engine.
    spec = load_study(study)
    front = pareto_rows(spec, rows)
    knee = front[knee_index(objective_matrix(spec, front)[0])].case_id
    with (tmp_path / "out" / "verification.csv").open(newline="", encoding="utf-8") as f:
        assert [r["case_id"] for r in csv.DictReader(f)] == [knee]
    summary = read_verification(spec, tmp_path / "out")
    assert summary.designs == 1 and summary.within, summary
