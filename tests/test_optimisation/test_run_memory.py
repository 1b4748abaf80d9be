"""A run's memory (optimisation/search/memory.py): estimated before any work from the
arrays its workers hold, checked against a measured run, and a run that cannot fit in the
machine's available memory refused with exit 2, its estimate and the limit."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from test_design.test_study_checks import _refused_by_cli
from test_design.test_study_file import _smoke_data, _write
from test_design.test_study_limits import CS, _closed_loop, _set

from design import ConfigError
from design.loader import ROOT
from design.settings import MAX_RATE_HZ
from design.study import load_study


def _huge(data: dict) -> dict:
    """A closed loop logged at 1e-5 s with 64 payloads on a 10 x 10 grid: each worker's
    batch of 96 designs x 64 payloads logs some 400 000 samples a run, about a terabyte."""
    data = _closed_loop(data)
    for var in data["variables"]:
        var["grid_points"] = 10
    _set(data, f"{CS}.rate_Hz", MAX_RATE_HZ)
    _set(data, "evaluation.simulation.log_period_s", 1.0 / MAX_RATE_HZ)
    return _set(data, "evaluation.payloads_kg", [float(i) for i in range(64)])


def test_a_run_that_cannot_fit_in_memory_is_refused_with_its_estimate(tmp_path):
    data = _huge(_smoke_data())
    err = _refused_by_cli(tmp_path, data, "evaluation.simulation.log_period_s",
                          "would need about", "GiB", "available",
                          "logged runs")  # fmt: skip
    assert "Traceback" not in err


def test_the_memory_limit_is_the_machines_available_memory(tmp_path, monkeypatch):
    """With 64 MiB available, the smoke study's closed loop (some 300 MiB: its process and
    numba's compiled engine) is refused at --workers, the largest part; with plenty it runs."""
    from optimisation.search import memory

    data = _closed_loop(_smoke_data())
    monkeypatch.setattr(memory, "available_bytes", lambda: 64 * memory.MiB)
    err = _refused_by_cli(tmp_path, data, "--workers", "64 MiB this machine has available")
    estimate = memory.estimate(load_study(_write(tmp_path, data)), workers=1, batch_size=None)
    assert f"{estimate.total / memory.MiB:.3g} MiB" in err
    monkeypatch.setattr(memory, "available_bytes", lambda: None)  # unknown: no refusal
    study = load_study(_write(tmp_path, data))
    assert memory.check_memory(study, workers=1, batch_size=None) is None


def test_available_memory_is_read_from_proc_meminfo():
    from optimisation.search.memory import available_bytes

    with open("/proc/meminfo") as f:
        kib = next(int(line.split()[1]) for line in f if line.startswith("MemAvailable:"))
    assert abs(available_bytes() - kib * 1024) < 0.2 * kib * 1024  # it moves meanwhile


#: The child's own peak: VmHWM (reset by exec), not getrusage's ru_maxrss, which Linux
#: carries over from the parent at fork, so under pytest-xdist it read the worker's 0.9 GB.
#: And what its cold compile compiled: each numba function's compiles, by name.
MEASURE = """
import collections, json, sys
from numba.core import event
compiles = collections.Counter()
class Compiles(event.Listener):
    def on_start(self, ev):
        pass
    def on_end(self, ev):
        compiles[getattr(ev.data["dispatcher"].py_func, "__qualname__", "?")] += 1
event.register("numba:compile", Compiles())
from design.study import load_study
from optimisation.search.cases import evaluate_cases, sweep_cases
study = load_study(sys.argv[1])
evaluate_cases(study, sweep_cases(study), None)
status = open("/proc/self/status").read().split("VmHWM:")[1].split()
print(json.dumps({"peak": int(status[0]) * 1024, "compiles": compiles}))
"""

#: Helpers the closed loop and the metrics call with a constant at one place and a variable
#: at another: compiled once (models/batch/compiled.py's ``runtime``), not again for the
#: literal.
ONCE = ("_sample_tests", "_take", "_record", "_worst_on_grid")


def _cold_cache_env(tmp_path) -> dict[str, str]:
    """The environment of a process whose numba cache is cold: this one's when the closed
    loop's kernel has never been cached here (a fresh checkout: that process's compile is
    then the one every later process loads; helpers/scheduling.py hands this test out
    first, so no other process compiles it meanwhile), else its own empty
    NUMBA_CACHE_DIR."""
    import os

    from models.batch.loop import closed_loop_kernel

    try:
        index = closed_loop_kernel._cache._cache_file._index_path  # numba's own file name
    except AttributeError:  # another numba: assume warm, compile in a cache of its own
        index = None
    if index is not None and not os.path.exists(index):
        return dict(os.environ)
    return {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba_cache")}


@pytest.mark.slow  # a real batch of closed loops in its own process, numba compiling
def test_the_memory_estimate_covers_a_measured_run(tmp_path):
    """A worker's batch of 4 closed-loop designs x 2 payloads logged every 0.25 ms, in a
    process whose numba cache is cold (``_cold_cache_env``: the compile a fresh checkout
    pays, which the estimate covers): the estimate is at least the process's measured
    peak, and not above twice it.  The compile is the one a fresh checkout pays once, so
    it stays lean: numba's shape-mismatch message (and with it numba's string machinery),
    which any slice assignment of an array compiles, is not in it, and ``ONCE``'s helpers
    compile once each."""
    from optimisation.search.memory import estimate

    data = _set(_closed_loop(_smoke_data()), "evaluation.simulation.log_period_s", 0.00025)
    path = _write(tmp_path, data)
    env = _cold_cache_env(tmp_path)
    out = subprocess.run([sys.executable, "-c", MEASURE, str(path)], capture_output=True,
                         text=True, check=True, cwd=ROOT, env=env)  # fmt: skip
    found = json.loads(out.stdout.strip().splitlines()[-1])
    peak, compiles = found["peak"], found["compiles"]
    predicted = estimate(load_study(path), workers=1, batch_size=None).total
    assert peak <= predicted <= 2 * peak, (peak, predicted)
    assert compiles.get("closed_loop_kernel") == 1, compiles  # the compile was cold
    assert not [name for name in compiles if "raise_with_shape_context" in name], compiles
    assert {name: compiles.get(name) for name in ONCE} == dict.fromkeys(ONCE, 1), compiles


def test_a_study_within_memory_passes_the_check():
    from optimisation.search.memory import check_memory

    study = load_study(ROOT / "studies/smoke.yaml")
    found = check_memory(study, workers=1, batch_size=None)
    assert found is None or found.total < 1 * 2**30


def test_config_error_is_what_the_memory_check_raises(monkeypatch):
    from optimisation.search import memory

    monkeypatch.setattr(memory, "available_bytes", lambda: 1)
    with pytest.raises(ConfigError) as info:
        memory.check_memory(load_study(ROOT / "studies/smoke.yaml"), workers=1, batch_size=None)
    assert info.value.problems[0].path == "--workers"


def test_the_estimate_counts_the_processes_on_this_machine(tmp_path):
    """Serial: one process holds everything; a pool of 3: three workers and the main
    process, each worker with its batch, and the forkserver the workers fork from (its
    imports only); a remote Dask cluster: only the main process here."""
    from optimisation.search.memory import BATCH_ENGINE_BYTES, PROCESS_BYTES, estimate

    study = load_study(_write(tmp_path, _closed_loop(_smoke_data())))
    one = PROCESS_BYTES + BATCH_ENGINE_BYTES
    serial = estimate(study, workers=1, batch_size=1)
    pool = estimate(study, workers=3, batch_size=1)
    remote = estimate(study, workers=3, batch_size=1, dask="tcp://cluster:8786")
    assert serial.parts["processes"][1] == one
    assert pool.parts["processes"][1] == 4 * one + PROCESS_BYTES
    assert pool.parts["logged runs"][1] == 3 * serial.parts["logged runs"][1] > 0
    assert remote.parts["processes"][1] == one and remote.parts["logged runs"][1] == 0
