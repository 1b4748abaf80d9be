"""Shared fixtures: the in-process CLI, one smoke-study run and one default-study run per
session, and the quick version of an analysis study; and the scheduling of the suite on
pytest-xdist's workers (``make test``), which keeps the two cores busy to the end."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from design.loader import ROOT

sys.path.insert(0, str(ROOT / "tests"))
SMOKE = ROOT / "studies" / "smoke.yaml"
DEFAULT_STUDY = ROOT / "studies" / "trallfa_counterweight.yaml"


@dataclass(frozen=True)
class CliResult:
    """What one `armopt` command did: its exit code and what it printed."""

    code: int
    out: str
    err: str


def run_cli(*args: str) -> CliResult:
    """`armopt ARGS` in this process (the console entry point's ``main``): exit code,
    stdout and stderr.  An uncaught exception propagates, so a traceback fails the test."""
    from optimisation.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code if isinstance(exc.code, int) else 1
    return CliResult(code, out.getvalue(), err.getvalue())


@pytest.hookimpl(tryfirst=True, optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    """``--dist loadscope`` with the units weighed, split and shared (helpers/scheduling.py)."""
    if config.getvalue("dist") != "loadscope":
        return None
    from helpers.scheduling import make_scheduler

    return make_scheduler(config, log)


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Mark ``slow`` every test that weighs helpers/scheduling.SLOW_CPU_S or more (its
    measured CPU seconds) or uses a fixture that does, before ``-m "not slow"`` (`make
    test-fast`) leaves them out."""
    from helpers.scheduling import is_slow

    for item in items:
        if is_slow(item.nodeid, tuple(getattr(item, "fixturenames", ()))):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(name="run_cli")
def run_cli_fixture():
    return run_cli


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
    """The smoke study run once per session with its plots and report: (study, results
    folder, summary).  Tests must not change the folder; copy it first."""
    from design.study import load_study
    from optimisation.study_run import run_study

    out = tmp_path_factory.mktemp("smoke")
    study = load_study(SMOKE)
    summary = run_study(study, out_dir=out, progress=False)
    return study, out, summary


def _compile_the_batch_engine() -> None:
    """One short closed loop on the batch engine in this process: numba compiles the kernel
    here once (``cache=True`` keeps it beside models/batch/), so that a study's worker
    processes started next load it, where on a fresh clone each would compile it."""
    from helpers.factories import preset, two_stop_task

    from models.batch.engine import Run, simulate_batch
    from models.trajectory import plan

    design = preset("trallfa")
    task = two_stop_task((1.45, -0.35, 0.85), (0.9, 0.9, 0.8), dwell_a_s=0.1, dwell_b_s=0.1)
    simulate_batch([Run(design, plan(design, task), 0.0)], controller="pd_gravity_table")


@pytest.fixture(scope="session")
def default_study_run(tmp_path_factory):
    """The default study run as `make study` runs it (two workers), its plots and report
    included: (study, results folder, summary).  Once per session for every test that
    reads it (the scheduler below keeps those tests on one worker).  Tests must not change
    the folder; copy it first."""
    from design.study import load_study
    from optimisation.study_run import run_study

    out = tmp_path_factory.mktemp("trallfa_counterweight")
    study = load_study(DEFAULT_STUDY)
    _compile_the_batch_engine()
    summary = run_study(study, out_dir=out, workers=2, progress=False)
    return study, out, summary


def quick_analysis(name: str, out_dir: Path):
    """The quick version of studies/paper/NAME.yaml, written into ``out_dir``: its typed
    ``Result`` (its findings.json numbers are ``.numbers``)."""
    from design.analysis import load_analysis
    from optimisation.analyses import run_analysis

    a = load_analysis(ROOT / "studies" / "paper" / f"{name}.yaml")
    a = dataclasses.replace(a, spec=dataclasses.replace(a.spec, out_dir=str(out_dir)))
    return run_analysis(a, quick=True).result


@pytest.fixture(name="quick_analysis")
def quick_analysis_fixture():
    return quick_analysis
