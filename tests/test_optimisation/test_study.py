"""Running a study: cases.csv and pareto.csv, reproducibility, workers and Dask, kill and
resume, failed cases, incremental rows, and whether the NSGA-II search pays off."""

import csv
import dataclasses
import inspect
import itertools
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import run_cli
from helpers.factories import TRALLFA

from design.loader import ROOT
from design.study import load_study
from optimisation.results.provenance import load_resolved
from optimisation.results.recorder import CaseRecorder, RecorderError
from optimisation.results.rows import read_cases, read_header
from optimisation.search.cases import Case, evaluate_case, objective_matrix
from optimisation.search.executors import Executor, run_cases
from optimisation.search.pareto import hypervolume
from optimisation.study_run import run_study

SMOKE = ROOT / "studies/smoke.yaml"
QUIET = {"outputs.report": False, "outputs.plots": False}
QUIET_ARGS = ["--override", "outputs.report=false", "--override", "outputs.plots=false"]

UNITS = ("_kg", "_m", "_mm", "_N", "_N_m", "_Pa", "_W", "_J", "_s", "_rad", "_rad_per_s", "_Hz")
DIMENSIONLESS = {
    "case_id",
    "stage",
    "generation",
    "feasible",
    "failed",
    "reason",
    "seconds",
    "dynamics_seconds",
    "within_drive_limits",
    "coupling_index_max",
    "coupling_index_mean",
    "velocity_coupling_ratio",
    "waist_velocity_coupling_max",
    "settled",
    "drive_limit_violation",  # demand over what the drive gives, minus 1 (a ratio)
    "bandwidth_scale",  # each drive's w over its ceiling, and its bracket (ratios)
    "bandwidth_scale_low",
    "bandwidth_scale_high",
    "bandwidth_limit",  # words: what set a design's servo, or stopped it
    "binding_limit",
    "binding_drive",
}
DIMENSIONLESS_PREFIXES = ("torque_margin_", "speed_margin_", "inertia_variation_")
DIMENSIONLESS_PREFIXES += ("decoupling_residual_",)


def _timing(column: str) -> bool:
    return column == "seconds" or column.endswith("_seconds")


def _rows(out: Path) -> dict[str, dict]:
    """cases.csv by case id, as text, without the wall-clock columns."""
    rows = read_cases(out)
    ids = [r.case_id for r in rows]
    assert len(ids) == len(set(ids)), "duplicate case ids"
    header = [c for c in read_header(out) if not _timing(c)]
    return {r.case_id: r.cells(header) for r in rows}


def _assert_same_rows(a: Path, b: Path) -> None:
    ra, rb = _rows(a), _rows(b)
    assert sorted(ra) == sorted(rb)
    differ = {k: [c for c in ra[k] if ra[k][c] != rb[k][c]] for k in ra if ra[k] != rb[k]}
    assert not differ, f"rows differ: {dict(list(differ.items())[:3])}"


def _run_smoke(out: Path, *args, study=SMOKE):
    """`armopt run` of the smoke study without plots or report, in this process."""
    result = run_cli("run", study, "--out", out, "--quiet", *QUIET_ARGS, *args)
    assert result.code == 0, result.err
    return result


@pytest.fixture
def serial(smoke_run):
    """The smoke study, run serially in-process once a session (tests/conftest.py)."""
    return smoke_run


# --- 1. the outputs of a serial run ---------------------------------------------------------


def test_serial_run_writes_every_case(serial):
    study, out, summary = serial
    rows = read_cases(out)
    stages = [r.stage for r in rows]
    assert stages.count("baseline") == 1
    assert stages.count("sweep") == 9
    assert stages.count("optimise") == 12
    assert len(rows) == 22 and summary.cases == 21
    ids = [r.case_id for r in rows]
    assert len(set(ids)) == len(ids)
    with open(out / "cases.csv", encoding="utf-8", newline="") as fh:
        for text in csv.DictReader(fh):
            assert text["failed"] in ("true", "false") and text["feasible"] in ("true", "false")
            for column, value in text.items():
                bad = ("nan", "+nan", "-nan", "inf", "-inf", "none")
                assert value.strip().lower() not in bad, (text["case_id"], column, value)
    for r in rows:
        assert isinstance(r.failed, bool) and isinstance(r.feasible, bool)
        assert all(isinstance(v, float) for v in r.values.values())
        if not r.failed:
            for o in study.spec.objectives:
                assert math.isfinite(r.values[o.metric])
    masses = {r.values["counterweight_mass_kg"] for r in rows if r.stage == "sweep"}
    assert masses == {0.0, 20.0, 40.0}


def test_every_column_carries_a_unit(serial):
    _, out, _ = serial
    with open(out / "cases.csv", encoding="utf-8") as fh:
        header = next(csv.reader(fh))
    assert header[:3] == ["case_id", "stage", "generation"]
    assert "counterweight_mass_kg" in header and "link3_mass_kg" in header
    for column in header:
        name = column.removeprefix("margin_")
        ok = (
            name in DIMENSIONLESS or name.endswith(UNITS) or name.startswith(DIMENSIONLESS_PREFIXES)
        )
        assert ok, f"column {column!r} names no unit"


def test_pareto_csv_is_the_non_dominated_feasible_set(serial):
    study, out, summary = serial
    rows = [r for r in read_cases(out) if r.stage != "baseline"]
    sign = [(-1.0 if o.direction == "maximize" else 1.0) for o in study.spec.objectives]
    points = {
        r.case_id: [s * r.values[o.metric] for s, o in zip(sign, study.spec.objectives)]
        for r in rows
        if r.feasible
    }

    def dominated(f):
        return any(
            all(a <= b for a, b in zip(g, f)) and any(a < b for a, b in zip(g, f))
            for g in points.values()
        )

    front = sorted(k for k, f in points.items() if not dominated(f))
    first = {}  # cases with the same objectives are one point: the first case id stands
    for k in front:
        first.setdefault(tuple(points[k]), k)
    expected = sorted(first.values())
    with open(out / "pareto.csv", encoding="utf-8", newline="") as fh:
        front = list(csv.DictReader(fh))
    assert sorted(r["case_id"] for r in front) == expected
    assert summary.pareto == len(expected) > 0
    header = read_header(out)
    by_id = {r.case_id: r.cells(header) for r in rows}
    for r in front:  # whole rows, as recorded
        assert r == by_id[r["case_id"]]


def test_resolved_study_records_versions_and_reloads(serial):
    study, out, _ = serial
    doc = yaml.safe_load((out / "study.resolved.yaml").read_text())
    assert re.fullmatch(r"\d+\.\d+.*", str(doc["versions"]["drake"]))
    assert isinstance(doc["git_commit"], str) and doc["git_commit"]
    assert re.fullmatch(r"[0-9a-f]{40}|unknown", doc["git_commit"])
    assert doc["seeds"] == {"sampler": 0, "optimiser": 1}
    assert isinstance(doc["study"]["base_design"], dict)  # inline
    assert isinstance(doc["study"]["task"], dict)
    reloaded = load_resolved(out)
    assert reloaded.space.base == study.space.base  # the file's overrides applied
    assert reloaded.task == study.task
    assert reloaded.space.variables == study.space.variables
    assert reloaded.baseline == study.baseline
    inline = {"base_design": None, "overrides": None, "task": None}
    assert dataclasses.replace(reloaded.spec, **inline) == dataclasses.replace(study.spec, **inline)


# --- 2, 3. reproducible, and the same on workers and on Dask ----------------------------------


def test_a_second_run_gives_identical_rows(serial, tmp_path):
    _, out, _ = serial
    t0 = time.perf_counter()
    _run_smoke(tmp_path)  # through the CLI this time
    print(f"CLI serial run: {time.perf_counter() - t0:.1f} s")
    _assert_same_rows(out, tmp_path)
    assert (tmp_path / "pareto.csv").exists()


def test_two_workers_give_the_same_rows(serial, tmp_path):
    _, out, _ = serial
    t0 = time.perf_counter()
    _run_smoke(tmp_path, "--workers", "2")
    print(f"--workers 2 run: {time.perf_counter() - t0:.1f} s")
    _assert_same_rows(out, tmp_path)


@pytest.mark.slow  # a LocalCluster starts two processes (about 3 s)
def test_dask_local_cluster_gives_the_same_rows(serial, tmp_path):
    pytest.importorskip("dask.distributed")
    _, out, _ = serial
    t0 = time.perf_counter()
    _run_smoke(tmp_path, "--dask", "local", "--workers", "2")
    print(f"--dask local --workers 2 run: {time.perf_counter() - t0:.1f} s")
    _assert_same_rows(out, tmp_path)


# --- 4. killed and resumed ------------------------------------------------------------------

LONG = {"optimiser.generations": 8}  # 1 + 9 + 48 cases: long enough to kill mid-search
LONG_ARGS = ["--override", "optimiser.generations=8"]


def _data_lines(path: Path) -> int:
    try:
        return max(0, path.read_bytes().count(b"\n") - 1)
    except FileNotFoundError:
        return 0


@pytest.mark.slow  # a reference run, a killed run and its resume (about 5 s)
def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path):
    reference = tmp_path / "reference"
    study = load_study(SMOKE, overrides={**QUIET, **LONG})
    run_study(study, out_dir=reference, progress=False, report=False)
    total = len(read_cases(reference))
    assert total == 1 + 9 + 48

    out = tmp_path / "killed"
    cases = out / "cases.csv"
    cmd = [sys.executable, "-m", "optimisation.cli", "run", str(SMOKE), "--out", str(out)]
    log = tmp_path / "killed.log"
    with open(log, "wb") as err:
        proc = subprocess.Popen(
            [*cmd, "--quiet", *QUIET_ARGS, *LONG_ARGS], cwd=ROOT, stdout=err, stderr=err
        )
        try:
            deadline = time.monotonic() + 60
            while _data_lines(cases) < 14 and proc.poll() is None and time.monotonic() < deadline:
                time.sleep(0.002)
            os.kill(proc.pid, signal.SIGKILL)
        finally:
            proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, f"not killed mid-run: {log.read_text()[-2000:]}"
    done = _data_lines(cases)
    assert 14 <= done < total, done
    assert any(r.stage == "optimise" for r in read_cases(out))  # killed inside the search
    with open(cases, "ab") as fh:  # a torn write: half a row, no newline
        fh.write(b"g000-003,optimise,0,1.23")
    torn = cases.read_bytes()
    resolved = (out / "study.resolved.yaml").read_bytes()

    # Again without --resume (and another payload set): refused, nothing touched, not even
    # the folder's study.resolved.yaml.
    proc = run_cli(
        *cmd[3:], "--quiet", *QUIET_ARGS, *LONG_ARGS, "--override", "evaluation.payloads_kg=[0]"
    )
    assert proc.code == 2 and "--resume" in proc.err
    assert "Traceback" not in proc.err
    assert cases.read_bytes() == torn
    assert (out / "study.resolved.yaml").read_bytes() == resolved

    # A different study (one more constraint: one more column) may not resume here.
    proc = run_cli(
        *cmd[3:],
        "--quiet",
        "--resume",
        *QUIET_ARGS,
        *LONG_ARGS,
        "--override",
        "constraints=[{metric: reference_peak_torque_shoulder_N_m, max: 700.0},"
        " {metric: total_moving_mass_kg, max: 100.0}]",
    )
    assert proc.code == 2 and "different study" in proc.err, proc.err
    assert "Traceback" not in proc.err
    assert cases.read_bytes() == torn

    # Nor one with the same columns but other settings.
    changed = load_study(SMOKE, overrides={**QUIET, **LONG, "evaluation.payloads_kg": [0.0]})
    with pytest.raises(RecorderError, match="different study"):
        run_study(changed, out_dir=out, resume=True, progress=False, report=False)
    assert cases.read_bytes() == torn

    t0 = time.perf_counter()
    proc = run_cli(*cmd[3:], "--quiet", "--resume", *QUIET_ARGS, *LONG_ARGS)
    print(f"killed after {done} of {total} rows; resume took {time.perf_counter() - t0:.1f} s")
    assert proc.code == 0, proc.err
    text = cases.read_text()
    assert text.endswith("\n") and "1.23g" not in text
    assert not any(line.endswith(",1.23") for line in text.splitlines())
    width = len(text.splitlines()[0].split(","))
    assert all(len(row) == width for row in csv.reader(text.splitlines()))
    _assert_same_rows(reference, out)  # also: no duplicate case ids
    assert (out / "pareto.csv").read_text() != ""


def test_recorder_cuts_a_torn_line_and_refuses_other_columns(tmp_path):
    path = tmp_path / "cases.csv"
    columns = ["case_id", "stage", "x_m", "reason", "seconds"]
    with CaseRecorder(path, columns, resume=False) as rec:
        rec.append({"case_id": "a", "stage": "optimise", "x_m": 0.1, "reason": "", "seconds": 1.0})
        rec.append(
            {"case_id": "b", "stage": "optimise", "x_m": 0.2, "reason": "x, y", "seconds": 2}
        )
    good = path.read_bytes()
    with pytest.raises(RecorderError, match="--resume"):
        CaseRecorder(path, columns, resume=False)
    with open(path, "ab") as fh:
        fh.write(b'c,sweep,0.3,"half a quoted')  # torn inside a quoted field
    with CaseRecorder(path, columns, resume=True) as rec:
        assert sorted(rec.done_ids) == ["a", "b"] and sorted(rec.done) == ["a", "b"]
        assert rec.done["b"].reason == "x, y" and rec.done["a"].values["x_m"] == 0.1
        assert path.read_bytes() == good
        rec.append({"case_id": "c", "stage": "sweep", "x_m": 0.3, "reason": "", "seconds": 3})
    assert [r["case_id"] for r in csv.DictReader(path.open())] == ["a", "b", "c"]
    with pytest.raises(RecorderError, match="different study"):
        CaseRecorder(path, [*columns, "y_m"], resume=True)


def _counting_fsyncs(monkeypatch, path: Path) -> list[int]:
    """os.fsync counting the calls on ``path`` (one list item each)."""
    real, calls = os.fsync, []

    def fsync(fd):
        if os.readlink(f"/proc/self/fd/{fd}") == str(path):
            calls.append(fd)
        return real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    return calls


def test_rows_arriving_together_are_on_disk_by_one_fsync_before_the_next_batch(
    tmp_path, monkeypatch
):
    """record_cases appends a batch's rows with one fsync (not one a row), and they are
    whole on disk before the executor is asked for the next batch."""
    from optimisation.search.executors import record_cases

    path = tmp_path / "cases.csv"
    columns = ["case_id", "stage", "x_m"]
    groups = [[f"a{i}" for i in range(3)], ["b0", "b1"]]
    cases = [Case(i, "sweep", None, ()) for g in groups for i in g]
    seen = []

    class Batches:  # an executor whose batches finish as ``groups``
        def map_batches(self, todo):
            for ids in groups:
                seen.append(len(path.read_text().splitlines()) - 1)  # rows on disk so far
                yield [{"case_id": i, "stage": "sweep", "x_m": 0.5} for i in ids]

        def map(self, todo):  # the rows one by one (the recorder's old way)
            for rows in self.map_batches(todo):
                yield from rows

    calls = _counting_fsyncs(monkeypatch, path)
    bar = type("Bar", (), {"update": lambda self, n=1: None})()
    with CaseRecorder(path, columns, resume=False) as rec:
        assert record_cases(cases, rec, Batches(), bar) == 5
    assert seen == [0, 3]
    assert len(calls) == 1 + len(groups)  # the header's, then one per batch
    assert [r["case_id"] for r in csv.DictReader(path.open())] == [c.case_id for c in cases]
    assert rec.done_ids == {c.case_id for c in cases}


def test_a_failed_write_inside_a_batch_keeps_the_whole_rows_before_it(tmp_path, monkeypatch):
    """The disk fills at a batch's second row: the file keeps its header and first row
    (noted as done), the error names the file, and the next run resumes after that row."""
    import errno

    path = tmp_path / "cases.csv"
    columns = ["case_id", "stage", "x_m"]
    real, writes = os.write, []

    def write(fd, data):
        writes.append(data)
        if len(writes) == 2:  # row a, then row b
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    rows = [{"case_id": i, "stage": "sweep", "x_m": 0.5} for i in "abc"]
    with CaseRecorder(path, columns, resume=False) as rec:
        monkeypatch.setattr(os, "write", write)
        with pytest.raises(OSError, match="No space left") as err:
            rec.append_rows(rows)
        monkeypatch.undo()
        assert err.value.filename == str(path)
        assert rec.done_ids == {"a"}
    assert path.read_text() == "case_id,stage,x_m\na,sweep,0.5\n"
    with CaseRecorder(path, columns, resume=True) as rec:
        assert rec.done_ids == {"a"}


# --- 5. failing cases are rows --------------------------------------------------------------


def test_failed_cases_are_recorded_and_the_study_goes_on(tmp_path):
    study = {
        "name": "unreachable",
        "base_design": str(TRALLFA),
        "variables": [{"path": "gripper.tool_distance_m", "bounds": [0.2, 1.0], "grid_points": 5}],
        "task": {
            "name": "two_stops",
            "cyclic": True,
            "setpoints": [
                {"name": "chuck", "position_m": [1.45, -0.35, 0.85], "dwell_s": 0.2},
                {"name": "gauge", "position_m": [0.9, 0.9, 0.8], "dwell_s": 0.2},
            ],
        },
        "evaluation": {"fidelity": "perfect_tracking", "payloads_kg": [0.0], "workspace_grid": 9},
        "objectives": [
            {"metric": "coupling_index_max"},
            {"metric": "reference_peak_total_power_W"},
        ],
        "sampler": {"kind": "grid"},
        "optimiser": {"population": 4, "generations": 2, "seed": 3},
        "outputs": {"report": False, "plots": False, "animation": False},
    }
    path = tmp_path / "unreachable.yaml"
    path.write_text(yaml.safe_dump(study))
    out = tmp_path / "out"
    proc = run_cli("run", path, "--out", out, "--quiet")
    assert proc.code == 0, proc.err
    rows = [r for r in read_cases(out) if r.stage != "baseline"]
    assert len(rows) == 5 + 8
    failed = [r for r in rows if r.failed]
    good = [r for r in rows if not r.failed]
    assert failed and good
    for r in failed:
        assert not r.feasible
        assert "reach" in r.reason, r.reason  # the tool point is out of reach
        assert "coupling_index_max" not in r.values  # no metrics for a failed case
    for r in good:
        assert r.reason == "" and math.isfinite(r.values["coupling_index_max"])
    # the chuck is 1.34 m from the shoulder: short tools fail, long ones reach
    tool = "gripper_tool_distance_m"
    assert max(r.values[tool] for r in failed) < min(r.values[tool] for r in good)
    sweep = [r.failed for r in rows if r.stage == "sweep"]  # 0.2, 0.4 ... 1.0 m
    assert sweep == [True, True, False, False, False]
    front = [r["case_id"] for r in csv.DictReader((out / "pareto.csv").open())]
    assert front and not set(front) & {r.case_id for r in failed}
    assert f"{len(rows)} cases, {len(failed)} failed" in proc.out


def test_a_design_that_cannot_be_built_is_a_failed_row():
    """A tube of zero wall has zero mass: scaling its mass raises inside the design space;
    evaluate_case still returns a row (it never raises).  The loader refuses such a bound
    (design/study.py checks the box), so the space is widened after loading."""
    import dataclasses

    from design.space import DesignSpace

    wall = {"path": "link3.section.wall_thickness_m", "bounds": [0.001, 0.01]}
    mass = {"path": "link3.mass_kg", "bounds": [5.0, 15.0]}
    study = load_study(SMOKE, overrides={"variables": [wall, mass]})
    thin, heavy = study.space.variables
    space = DesignSpace(study.space.base, (dataclasses.replace(thin, bounds=(0.0, 0.01)), heavy))
    study = dataclasses.replace(study, space=space)
    row = evaluate_case(study, Case("bad", "sweep", 0, (0.0, 5.0)))
    assert row["failed"] is True and row["feasible"] is False
    assert row["reason"].startswith("ZeroDivisionError")
    assert "with_link_mass" in row["reason"]  # where it happened
    assert row["link3_section_wall_thickness_m"] == 0.0 and row["link3_mass_kg"] == 5.0


# --- 6. rows are streamed, not collected ----------------------------------------------------


def test_rows_are_yielded_and_recorded_one_by_one(tmp_path, monkeypatch):
    import optimisation.search.cases as runner
    from optimisation.search.cases import columns

    # A study evaluated one case at a time: the Drake closed loop (perfect tracking and the
    # batch engine take their cases in batches, whose rows arrive together).
    study = load_study(
        SMOKE,
        overrides={**QUIET, "evaluation.fidelity": "closed_loop", "evaluation.engine": "drake"},
    )
    path = tmp_path / "cases.csv"
    calls = []

    def fake(study, case):  # records how many rows were on disk when it was called
        calls.append(_data_lines(path))
        return {"case_id": case.case_id, "stage": case.stage, "failed": False}

    monkeypatch.setattr(runner, "evaluate_case", fake)
    cases = [Case(f"c{i}", "sweep", 0, (0.0, 5.0)) for i in range(5)]
    executor = Executor(study)
    rows = executor.map(cases)
    assert inspect.isgenerator(rows) and calls == []  # nothing evaluated up front
    assert next(rows)["case_id"] == "c0" and len(calls) == 1
    rows.close()
    calls.clear()
    with CaseRecorder(path, columns(study), resume=False) as rec:
        run_cases(cases, rec, executor, desc="test", progress=False)
    assert calls == [0, 1, 2, 3, 4]  # each row was on disk before the next case started


def _dies() -> None:
    os._exit(1)


def _worker_start() -> tuple[int, float, object]:
    """A pool worker's parent, the CPU-s it has spent so far, its SIGINT handler."""
    times = os.times()
    return os.getppid(), times.user + times.system, signal.getsignal(signal.SIGINT)


def test_the_pools_of_a_process_fork_their_workers_from_one_server_that_imported_once():
    """Two pools in turn: every worker is forked by one process (not this one) that has
    imported what a worker needs (numpy, numba's engine, pydrake, about 2 CPU-s in a fresh
    interpreter), so a worker has spent a fraction of that by its first task, and it
    ignores Ctrl-C (left to this process)."""
    study = load_study(SMOKE, overrides=QUIET)
    found = []
    for _ in range(2):
        executor = Executor(study, workers=2)
        found += [executor._pool.submit(_worker_start).result() for _ in range(2)]
        executor.close()
    assert len({parent for parent, _, _ in found}) == 1, found
    assert found[0][0] != os.getpid()
    assert all(cpu < 0.5 for _, cpu, _ in found), found
    assert all(handler == signal.SIG_IGN for _, _, handler in found), found


def test_a_pool_that_refuses_new_work_is_an_executor_error(tmp_path):
    """A pool whose worker died refuses the next submit (BrokenProcessPool) before any
    future reports the loss: ``map`` says so in its one-line ExecutorError, as when a
    future does (the CLI prints that line and exits 1, no traceback)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    from optimisation.search.executors import ExecutorError

    study = load_study(SMOKE, overrides=QUIET)
    executor = Executor(study)  # serial: the broken pool is put in by hand
    pool = ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn"))
    with pytest.raises(BrokenProcessPool):
        pool.submit(_dies).result()
    executor._pool = pool
    cases = [Case(f"c{i}", "sweep", 0, (0.0, 5.0)) for i in range(2)]
    with pytest.raises(ExecutorError, match=r"lost its workers \(BrokenProcessPool"):
        list(executor.map(cases))
    executor.close(abort=True)


# --- 7. the search is worth running (cheap version) -----------------------------------------

GRID = 15  # 225 grid cases
POPULATION, GENERATIONS = 8, 20  # 160 NSGA-II cases


@pytest.fixture(scope="module")
def search(tmp_path_factory):
    """A 15 x 15 grid and NSGA-II (population 8, 20 generations) on the smoke study's two
    variables and two of its objectives; the hypervolume ratio of NSGA-II's cases after each
    generation to the grid's, both normalised by the same bounds (the union of the feasible
    cases' objectives)."""
    out = tmp_path_factory.mktemp("search")
    study = load_study(
        SMOKE,
        overrides={
            **QUIET,
            "variables": [
                {"path": "counterweight.mass_kg", "bounds": [0.0, 40.0], "grid_points": GRID},
                {"path": "link3.mass_kg", "bounds": [5.0, 15.0], "grid_points": GRID},
            ],
            "objectives": [
                {"metric": "coupling_index_max"},
                {"metric": "reference_peak_total_power_W"},
            ],
            "optimiser": {"population": POPULATION, "generations": GENERATIONS, "seed": 1},
        },
    )
    t0 = time.perf_counter()
    run_study(study, out_dir=out, progress=False, report=False)
    seconds = time.perf_counter() - t0
    rows = [r for r in read_cases(out) if r.stage != "baseline"]
    f, ok = objective_matrix(study, rows)
    sweep = np.array([r.stage == "sweep" for r in rows])
    gen = np.array([r.generation if r.stage == "optimise" else -1 for r in rows])
    assert sweep.sum() == GRID**2 and (gen >= 0).sum() == POPULATION * GENERATIONS
    lower, upper = f[ok].min(0), f[ok].max(0)
    grid_hv = hypervolume(f[sweep & ok], lower=lower, upper=upper)
    ratios = {}
    for g in range(GENERATIONS):
        upto = (gen >= 0) & (gen <= g) & ok
        ratios[POPULATION * (g + 1)] = hypervolume(f[upto], lower=lower, upper=upper) / grid_hv
    print(
        f"NSGA-II / grid({GRID**2}) hypervolume by evaluations: "
        + ", ".join(f"{k}: {v:.3f}" for k, v in ratios.items())
        + f"; run {seconds:.1f} s"
    )
    return out, grid_hv, ratios


@pytest.mark.slow  # 385 cases (about 7 s)
def test_nsga2_reaches_the_grid_front_with_fewer_evaluations(search):
    out, grid_hv, ratios = search
    assert ratios[80] >= 0.95, ratios  # 36 % of the grid's cases (measured 0.968)
    assert ratios[160] >= 0.99, ratios  # 71 % of the grid's cases (measured 1.002)
    values = list(ratios.values())
    assert all(b >= a - 1e-12 for a, b in itertools.pairwise(values))  # cumulative
    # hypervolume.csv says the same, on the same normalisation
    history = list(csv.DictReader((out / "hypervolume.csv").open()))
    assert history[0]["stage"] == "sweep"
    assert float(history[0]["hypervolume"]) == pytest.approx(grid_hv, rel=1e-9)
    assert [int(h["evaluations"]) for h in history[1:]] == list(ratios)
    for h in history[1:]:
        assert float(h["hypervolume"]) / grid_hv == pytest.approx(
            ratios[int(h["evaluations"])], rel=1e-9
        )


@pytest.mark.slow  # a long sweep (some 5 s)
def test_recorder_memory_does_not_grow_with_sweep_cases(tmp_path):
    """Sweep rows stream to disk: the recorder keeps their ids, not the rows, so memory per
    case is a few bytes whatever the row holds (5,000 wide rows measured)."""
    import tracemalloc

    columns = ["case_id", "stage", *[f"metric_{i}_W" for i in range(60)]]

    def run(n):
        path = tmp_path / f"cases_{n}.csv"
        tracemalloc.start()
        with CaseRecorder(path, columns, resume=False) as rec:
            for i in range(n):
                rec.append(
                    {
                        "case_id": f"s{i:06d}",
                        "stage": "sweep",
                        **{c: 1.0 / (i + 1) for c in columns[2:]},
                    }
                )
            _, peak = tracemalloc.get_traced_memory()
            kept = len(rec.done)
        tracemalloc.stop()
        return peak, kept

    small, kept_small = run(500)
    large, kept_large = run(5_000)
    assert kept_small == kept_large == 0
    # 10x the cases: the peak grows by the ids only (< 200 bytes a case), not by the rows
    # (each about 1.2 kB on disk).
    assert large - small < 200 * 4_500, (small, large)
