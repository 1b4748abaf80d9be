"""The sobol_indices sampler: validation, the estimator's plumbing against known indices,
the refusal when a case failed, and a small real study end to end."""

import csv
import math
import random
from dataclasses import replace

import numpy as np
import pytest
import yaml
from conftest import SMOKE, run_cli

from design import ConfigError
from design.schema import read_yaml
from design.study import load_study, study_from_mapping
from optimisation.reporting.sobol_plots import sobol_section
from optimisation.results.rows import CaseRow
from optimisation.search.cases import sweep_cases
from optimisation.search.sobol_indices import (
    SOBOL_COLUMNS,
    SOBOL_NAME,
    sobol_indices,
    write_sobol_indices,
)

#: Ishigami's function (a = 7, b = 0.1) on [-pi, pi]^3: its indices in closed form
#: (Ishigami and Homma 1990; Saltelli et al. 2008, sec. 4.9).  V = a^2/8 + b pi^4/5
#: + b^2 pi^8/18 + 1/2; V1 = (1 + b pi^4/5)^2 / 2, V2 = a^2/8, V3 = 0,
#: V13 = b^2 pi^8 (1/18 - 1/50).
A, B = 7.0, 0.1
_V1 = 0.5 * (1 + B * math.pi**4 / 5) ** 2
_V2 = A**2 / 8
_V13 = B**2 * math.pi**8 * (1 / 18 - 1 / 50)
_V = _V1 + _V2 + _V13
ISHIGAMI_S1 = [_V1 / _V, _V2 / _V, 0.0]
ISHIGAMI_ST = [(_V1 + _V13) / _V, _V2 / _V, _V13 / _V]


def _ishigami(u: np.ndarray) -> float:
    """Ishigami's function of the unit-box point ``u`` mapped onto [-pi, pi]^3."""
    x = -math.pi + 2 * math.pi * np.asarray(u)
    return math.sin(x[0]) + A * math.sin(x[1]) ** 2 + B * x[2] ** 4 * math.sin(x[0])


def _default_with(**sampler) -> dict:
    """The default study's mapping with a sobol_indices sampler and no optimiser."""
    data = read_yaml(SMOKE.parent / "trallfa_counterweight.yaml")
    data["sampler"] = {"kind": "sobol_indices", **sampler}
    data.pop("optimiser")
    return data


def _study(data: dict):
    path = SMOKE.parent / "trallfa_counterweight.yaml"
    return study_from_mapping(data, source="test.yaml", path=path)


def _rows_from(study, cases, fn, *, failed=()) -> list[CaseRow]:
    """Rows whose objectives are ``fn`` of the case's point scaled to the unit box (each
    objective a different function), in shuffled order, as cases.csv might hold them."""
    lo, hi = study.space.lower, study.space.upper
    objectives = [o.metric for o in study.spec.objectives]
    rows = []
    for case in cases:
        u = (np.array(case.x) - lo) / (hi - lo)
        values = dict(zip([v.name for v in study.space.variables], case.x))
        values.update({m: fn(u, k) for k, m in enumerate(objectives)})
        bad = case.case_id in failed
        rows.append(
            CaseRow(case.case_id, "sweep", None, not bad, bad, "diverged" if bad else "", values)
        )
    random.Random(0).shuffle(rows)
    return rows


def test_the_estimator_recovers_ishigamis_indices_through_the_study():
    study = _study(_default_with(samples=1024, seed=3))
    cases = sweep_cases(study)
    assert len(cases) == 1024 * (2 * 3 + 2)
    for case in cases:  # the sample lies in the study's box
        assert np.all(study.space.lower <= case.x) and np.all(case.x <= study.space.upper)

    def fn(u, k):  # objective k sees the variables rotated by k: its indices rotate too
        return _ishigami(np.roll(u, -k))

    result = sobol_indices(study, _rows_from(study, cases, fn))
    assert result.refused is None and not result.notes
    names = [v.name for v in study.space.variables]
    for k, objective in enumerate(study.spec.objectives):
        mine = {r["variable"]: r for r in result.rows if r["objective"] == objective.metric}
        assert list(mine) == names
        for i, name in enumerate(names):
            j = (i - k) % 3  # the Ishigami input that variable i is for objective k
            row = mine[name]
            assert row["S1"] == pytest.approx(ISHIGAMI_S1[j], abs=0.05), (objective, name)
            assert row["ST"] == pytest.approx(ISHIGAMI_ST[j], abs=0.05), (objective, name)
            assert 0 < row["S1_conf"] < 0.1 and 0 < row["ST_conf"] < 0.1
    # The summary line gives each objective's strongest variable with both intervals.
    top = max((r for r in result.rows if r["objective"] == "coupling_index_max"), key=_st)
    line = result.line()
    assert (
        f"coupling_index_max: {top['variable']} (ST {top['ST']:.2f} ± {top['ST_conf']:.2f}, "
        f"S1 {top['S1']:.2f} ± {top['S1_conf']:.2f})"
    ) in line, line


def _st(row: dict) -> float:
    return row["ST"]


def test_at_the_minimum_sample_the_intervals_hold_their_95_percent():
    """At SOBOL_MIN_SAMPLES base points the 95 % intervals cover Ishigami's closed-form
    indices in at least 90 % of cases over 40 seeds (each index of each variable, three
    objectives per seed with the inputs rotated): the level the minimum is chosen for."""
    from design.study import SOBOL_MIN_SAMPLES

    covered = {"S1": 0, "ST": 0}
    total = 0
    # The study loaded once, its sampler's seed replaced for each of the 40 (the seed is
    # all that differs); np.roll(u, -k) as an index permutation, the same numbers.
    loaded = _study(_default_with(samples=SOBOL_MIN_SAMPLES, seed=0))
    rolled = [np.roll(np.arange(3), -k) for k in range(3)]
    for seed in range(40):
        sampler = replace(loaded.spec.sampler, seed=seed)
        study = replace(loaded, spec=replace(loaded.spec, sampler=sampler))
        rows = _rows_from(study, sweep_cases(study), lambda u, k: _ishigami(u[rolled[k]]))
        result = sobol_indices(study, rows)
        names = [v.name for v in study.space.variables]
        for k, objective in enumerate(study.spec.objectives):
            for row in (r for r in result.rows if r["objective"] == objective.metric):
                j = (names.index(row["variable"]) - k) % 3
                for key, exact in (("S1", ISHIGAMI_S1[j]), ("ST", ISHIGAMI_ST[j])):
                    covered[key] += abs(row[key] - exact) <= row[f"{key}_conf"]
                total += 1
    assert covered["S1"] >= 0.9 * total and covered["ST"] >= 0.9 * total, (covered, total)


def test_a_linear_objective_splits_its_variance_by_the_squares_of_its_slopes():
    study = _study(_default_with(samples=256, seed=0))
    slopes = np.array([1.0, 2.0, 3.0])  # in units of each variable's range
    result = sobol_indices(study, _rows_from(study, sweep_cases(study), lambda u, k: u @ slopes))
    share = slopes**2 / (slopes**2).sum()  # Var(a u) = a^2 / 12 for u uniform on [0, 1]
    first = [r for r in result.rows if r["objective"] == study.spec.objectives[0].metric]
    assert [r["S1"] for r in first] == pytest.approx(share, abs=0.03)
    assert [r["ST"] for r in first] == pytest.approx(share, abs=0.03)


@pytest.mark.parametrize("seed", [0, 7])
def test_the_intervals_are_the_same_on_every_run_of_a_seed(seed):
    """Seed 0 too: SALib seeds its bootstrap only for a truthy seed, so 0 drew from numpy's
    global state; the intervals of one seed are the same whatever that state is."""
    study = _study(_default_with(samples=64, seed=seed))
    rows = _rows_from(study, sweep_cases(study), lambda u, k: u @ [1.0, 2.0, 3.0] + u[0] * u[1])
    runs = []
    for state in (1, 2):
        np.random.seed(state)
        runs.append([(r["S1_conf"], r["ST_conf"]) for r in sobol_indices(study, rows).rows])
    assert runs[0] == runs[1]


def test_a_failed_case_refuses_the_indices_with_its_reason(tmp_path):
    study = _study(_default_with(samples=64))
    cases = sweep_cases(study)
    rows = _rows_from(study, cases, lambda u, k: float(u.sum()), failed={cases[5].case_id})
    result = sobol_indices(study, rows)
    assert result.rows == []
    assert "1 of the 512 cases failed" in result.refused
    assert cases[5].case_id in result.refused and "diverged" in result.refused
    assert result.line().startswith("Sobol' indices not computed")
    section = "".join(sobol_section(result, lambda path: "", tmp_path))  # the report says why
    assert 'id="sobol-refused"' in section and cases[5].case_id in section
    assert '<table id="sobol">' not in section
    write_sobol_indices(tmp_path, result)
    assert not (tmp_path / SOBOL_NAME).exists()  # no numbers on disk either
    missing = sobol_indices(study, rows[:-1])  # an interrupted sweep: not the whole sample
    assert "511 of the sample's 512 cases" in missing.refused


def test_a_constant_objective_gets_a_note_not_numbers():
    study = _study(_default_with(samples=64))
    result = sobol_indices(
        study, _rows_from(study, sweep_cases(study), lambda u, k: 1.0 if k == 0 else u[0])
    )
    first = study.spec.objectives[0].metric
    assert not [r for r in result.rows if r["objective"] == first]
    assert result.notes == (f"{first} is constant over the sample: no indices",)


@pytest.mark.parametrize(
    ("change", "key", "words"),
    [
        ({"sampler": {"kind": "sobol_indices", "samples": 100}}, "sampler.samples", "power of two"),
        ({"sampler": {"kind": "sobol_indices", "samples": 0}}, "sampler.samples", "at least 1"),
        ({"sampler": {"kind": "sobol_indices", "samples": 1}}, "sampler.samples", "at least 64"),
        ({"sampler": {"kind": "sobol_indices", "samples": 2}}, "sampler.samples", "at least 64"),
        ({"sampler": {"kind": "sobol_indices", "samples": 32}}, "sampler.samples", "512 cases"),
        (
            {"sampler": {"kind": "sobol_indices", "samples": 1 << 17}},
            "sampler.samples",
            "at most 1,000,000",
        ),
    ],
)
def test_bad_samples_are_refused(change, key, words):
    data = {**_default_with(samples=64), **change}
    with pytest.raises(ConfigError) as err:
        _study(data)
    assert any(p.path == key and words in p.reason for p in err.value.problems), err.value


def test_the_cli_refuses_too_few_samples_with_exit_2(tmp_path):
    from test_design.test_study_checks import _refused_by_cli
    from test_design.test_study_file import _smoke_data

    data = _smoke_data()
    data["sampler"] = {"kind": "sobol_indices", "samples": 2, "seed": 0}
    _refused_by_cli(tmp_path, data, "sampler.samples", "at least 64", "(got 2)")


def test_a_variable_with_levels_is_refused_at_its_key():
    data = _default_with(samples=64)
    data["variables"][1]["levels"] = [0.1, 0.25, 0.4]
    with pytest.raises(ConfigError) as err:
        _study(data)
    (problem,) = err.value.problems
    assert problem.path == "variables[1].levels" and "continuous" in problem.reason


@pytest.mark.slow  # a real Saltelli sample (some 13 s)
def test_a_small_real_study_writes_its_indices(tmp_path):
    """The smoke design, task and objectives with Saltelli's sample of 64 points (384
    cases), evaluated for real; every case succeeds, so the indices are given."""
    data = read_yaml(SMOKE)
    data["sampler"] = {"kind": "sobol_indices", "samples": 64, "seed": 2}
    data["evaluation"]["payloads_kg"] = [5.0]  # one run a case: the minimum sample's cost
    data.pop("optimiser")
    data["base_design"] = str(SMOKE.parent / data["base_design"])
    path = tmp_path / "sobol.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    out = tmp_path / "out"
    result = run_cli("run", path, "--out", out, "--quiet")
    assert result.code == 0, result.out[-2000:] + result.err[-2000:]
    assert "Sobol' indices (64 samples, 384 cases) in sobol_indices.csv" in result.out
    assert "most influential (± 95 % interval)" in result.out and " ± " in result.out
    with open(out / SOBOL_NAME, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == SOBOL_COLUMNS
    study = load_study(path)
    assert len(rows) == len(study.spec.objectives) * len(study.space.variables)
    for row in rows:
        s1, st = float(row["S1"]), float(row["ST"])
        assert -0.2 < s1 < 1.2 and -0.2 < st < 1.2, row  # within their confidence of [0, 1]
        assert float(row["S1_conf"]) > 0 and float(row["ST_conf"]) > 0
    # Each objective's variance is carried by the two variables together.
    for objective in {r["objective"] for r in rows}:
        total = sum(float(r["ST"]) for r in rows if r["objective"] == objective)
        assert total > 0.8, (objective, total)
    text = (out / "report.html").read_text(encoding="utf-8")
    assert '<table id="sobol">' in text and "sobol_indices.png" in text
    assert 'id="ix-sobol"' in text and "* plotly.js v" not in text  # plotly.js: its sidecar
    assert (out / "plotly.min.js").read_text(encoding="utf-8").count("* plotly.js v") == 1
    assert (out / "sobol_indices.png").stat().st_size > 0
