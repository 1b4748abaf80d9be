"""The run's summary the series metrics read (models/run_summary.py): the compiled loop's
own (``extras["summary"]``, folded while it ran) or, for a logged run (Drake, perfect
tracking, the compiled loop without its summary), the same quantities from its log, once per run."""

from __future__ import annotations

from models.run_summary import LogSummary, RunSummary
from models.simulation import SimulationResult
from optimisation.evaluation import Evaluation


def run_summary(ev: Evaluation, run: SimulationResult) -> RunSummary:
    """``run``'s RunSummary, on the arm it simulated (``Evaluation.run_design``)."""
    found = run.extras.get("summary")
    if found is not None:
        return found
    key = ("run_summary", id(run))
    cached = ev.cache.get(key)
    if cached is None or cached[0] is not run:  # the run itself kept: an id is reused
        cached = ev.cache[key] = (run, RunSummary.of_log(ev.run_design(run), run))
    return cached[1]


def log_summary(run: SimulationResult) -> LogSummary | None:
    """What the compiled loop folded of ``run`` at its log's samples (the metrics that
    read a log read this instead, the same formula on the same samples), or None for a
    run whose log is read (Drake, perfect tracking, the loop without its summary)."""
    found = run.extras.get("summary")
    return None if found is None else found.log
