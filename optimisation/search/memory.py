"""A run's memory, estimated before it starts, and refused when it cannot fit.

design/study.py bounds the number of cases; this bounds what they hold at once.  The
estimate follows the arrays a worker keeps for one batch of cases (its runs are the
batch's cases x payloads x (1 + plant errors)):

* every run's logged result until its row is written: per run and log sample some 460 B
  measured (the engine's q, v, u logs, the ``SimulationResult``'s 49 columns and the metrics'
  temporaries), counted as ``RESULT_BYTES``;
* the batch engine's reference table: 72 B per design and grid step (9 floats), the grid
  being the controller period cut to share the log's events (models/batch/grid.py);
* the controllers' gravity tables: per design its nodes, stored in the controller model
  and again in the engine's stacked tables (``GRAVITY_BYTES`` a node);
* the coupling metrics' workspace grid: 72 B a node and payload case, about 5 times that
  at its peak (design/settings.py);
* each process's own baseline: Python, numpy, Drake and the study (``PROCESS_BYTES``),
  and numba's compiled engine where the batch engine runs (``BATCH_ENGINE_BYTES``); a
  process pool's forkserver (the workers' imports, no arrays) counts as one more baseline;
* the main process's rows of cases.csv, all read back by ``finish`` (``ROW_VALUE_BYTES``
  a value).

The duration of a run is the baseline design's planned cycle.  The limit is the memory the
machine has available now (``MemAvailable`` in /proc/meminfo, else psutil's).
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from pathlib import Path

from design import ConfigError, Problem
from design.settings import event_grid, gravity_table_nodes, table_resolution_rad
from design.study import Study, sweep_case_count

MiB = 2**20
#: Peak resident memory of one process beyond its arrays (smoke study; `make bench-memory`
#: measures a sweep): about 130 MiB after a perfect-tracking or Drake case, and where the
#: batch engine runs, numba's compiled closed loop and LLVM on top, highest when the cache is
#: cold (a fresh checkout, or a change to models/batch/) and the loop is compiled: the
#: closed loop with its log-sample folds and the perfect-tracking pass, a cold worker's peak
#: about 570 MiB in all (tests/test_optimisation/test_run_memory.py measures it; the closed
#: loop compiled without reference counting, models/batch/compiled.py, made it leaner).
PROCESS_BYTES = 140 * MiB
BATCH_ENGINE_BYTES = 430 * MiB
#: Per run and log sample (measured 460 B on the smoke study's closed loop at 0.2 and 0.5 ms).
RESULT_BYTES = 512
#: Per gravity-table node: (T2s, T3s) in the controller model and in the stacked tables,
#: and the nodes' angles.
GRAVITY_BYTES = 40
#: Per workspace node and payload case: a 3 x 3 float64 inertia, about 5 times at the peak.
WORKSPACE_BYTES = 5 * 72
#: Per value of a cases.csv row read back as a typed row (a float and its dict slot).
ROW_VALUE_BYTES = 100


@dataclass(frozen=True)
class MemoryEstimate:
    """Bytes by part (each with the study key that sets it) and their total."""

    parts: dict[str, tuple[str, int]]  # label -> (key path, bytes)

    @property
    def total(self) -> int:
        return sum(b for _, b in self.parts.values())

    def largest(self) -> tuple[str, str, int]:
        """(label, key path, bytes) of the largest part."""
        label, (key, size) = max(self.parts.items(), key=lambda kv: kv[1][1])
        return label, key, size


def available_bytes() -> int | None:
    """The memory the machine can give a new run without swapping (bytes), or None when it
    cannot be read (no /proc/meminfo and no psutil)."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        import psutil
    except ImportError:
        return None
    return int(psutil.virtual_memory().available)


def _duration_s(study: Study) -> float:
    """The baseline design's planned cycle (s); 0 when it cannot be planned (its cases
    then fail as rows, holding no logs)."""
    from models.kinematics import Unreachable
    from models.trajectory import plan

    ev = study.spec.evaluation
    try:
        return plan(study.baseline, study.task, schedule=ev.schedule, profile=ev.profile).duration_s
    except Unreachable:
        return 0.0


def _gravity_nodes(study: Study) -> int:
    design = study.baseline
    res = table_resolution_rad(study.spec.evaluation.controller_settings)
    spans = [
        d.position_max_rad - d.position_min_rad
        for d in (design.drives.shoulder, design.drives.elbow)
    ]
    return math.prod(gravity_table_nodes(span, res) for span in spans)


def _stage_cases(study: Study) -> tuple[int, int]:
    """(the largest stage's cases, every case of the run)."""
    opt = study.spec.optimiser
    sweep = sweep_case_count(study.spec)
    population = opt.population if opt else 0
    total = 1 + sweep + (opt.population * opt.generations if opt else 0)
    return max(sweep, population, 1), total


def _log_samples(study: Study, duration_s: float) -> int:
    """Log samples of one run: the closed loop's log, or perfect tracking's own samples."""
    from models.perfect_tracking import perfect_tracking_run

    ev = study.spec.evaluation
    if ev.fidelity == "closed_loop":
        period = ev.simulation.log_period_s
    else:
        period = inspect.signature(perfect_tracking_run).parameters["sample_period_s"].default
    return int(duration_s / period) + 2


def estimate(
    study: Study, *, workers: int, batch_size: int | None, dask: str | None = None
) -> MemoryEstimate:
    """The run's peak memory on this machine by part: ``workers`` processes each holding
    one batch of ``batch_size`` cases (default the executor's), plus the main process when
    the workers are apart from it (a process pool, a local Dask cluster) and a process pool's
    forkserver; on a remote Dask cluster (``dask`` an address) only the main process is here."""
    from optimisation.evaluation import batches_designs
    from optimisation.search.cases import columns
    from optimisation.search.executors import default_batch_size

    ev = study.spec.evaluation
    c = ev.controller_settings
    largest, total_cases = _stage_cases(study)
    designs = min(batch_size or default_batch_size(study), -(-largest // workers))
    runs = designs * len(ev.payloads_kg) * (1 + len(ev.plant_errors))
    duration = _duration_s(study)
    batch = batches_designs(ev)
    here = 0 if dask not in (None, "local") else workers  # workers on this machine
    processes = here + (1 if here != 1 or dask else 0)  # and the main process, if apart
    forkserver = PROCESS_BYTES if dask is None and workers > 1 else 0  # a pool forks from it
    per_process = PROCESS_BYTES + (BATCH_ENGINE_BYTES if batch else 0)
    key = "evaluation.controller_settings"
    parts = {
        "logged runs": (
            "evaluation.simulation.log_period_s",
            here * runs * _log_samples(study, duration) * RESULT_BYTES,
        ),
        "gravity tables": (
            f"{key}.gravity_resolution_rad",
            here * designs * _gravity_nodes(study) * GRAVITY_BYTES,
        ),
        "workspace grids": (
            "evaluation.workspace_grid",
            here * ev.workspace_grid**2 * len(ev.payloads_kg) * WORKSPACE_BYTES,
        ),
        "processes": ("--workers", processes * per_process + forkserver),
        "cases.csv rows": ("sampler", total_cases * len(columns(study)) * ROW_VALUE_BYTES),
    }
    if batch and c.rate_Hz:
        grid = event_grid(c.rate_Hz, ev.simulation.log_period_s)
        steps = duration * c.rate_Hz * (grid[0] if grid else 1) + 2
        parts["reference tables"] = (f"{key}.rate_Hz", int(here * designs * steps * 72))
    return MemoryEstimate(parts)


def _size(size: int) -> str:
    """Bytes as people read them: GiB from one GiB up, else MiB."""
    return f"{size / 2**30:.3g} GiB" if size >= 2**30 else f"{size / MiB:.3g} MiB"


def check_memory(
    study: Study, *, workers: int, batch_size: int | None, dask: str | None = None
) -> MemoryEstimate | None:
    """Refuse (ConfigError at the key of the largest part) a run whose estimate exceeds the
    memory available; the estimate, or None when the machine's memory cannot be read."""
    limit = available_bytes()
    if limit is None:
        return None
    found = estimate(study, workers=workers, batch_size=batch_size, dask=dask)
    if found.total <= limit:
        return found
    label, key, size = found.largest()
    shown = ", ".join(f"{name} {_size(b)}" for name, (_, b) in found.parts.items())
    reason = (
        f"the run would need about {_size(found.total)} of memory ({shown}), more than the "
        f"{_size(limit)} this machine has available; the largest part, {label} "
        f"({_size(size)}), is set here: fewer payloads, cases per batch (--batch-size), "
        "workers or a coarser setting"
    )
    raise ConfigError([Problem(study.source, key, reason)])
