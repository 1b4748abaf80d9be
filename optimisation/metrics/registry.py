"""The metric registry: studies and the CLI name metrics by these keys.

A metric is a documented pure function of an Evaluation.  It carries its SI unit as
a field (``"W"``, ``"N m"``, ``""`` when dimensionless), and its name ends in that unit
(``peak_total_power_W``; a test holds the two together).  Its family is the module that
registers it (coupling, error, actuator, structure, design, controller, task).
Per-payload metrics are written for one run and reported for the design as the worst
case over the payload cases.  Arm metrics (masses, balance, static capacity) are written for
one arm and reported as the worst over the arms the evaluation simulates: the design and
each plant error's (``Evaluation.arms``), so that every metric of a plant error's case is
that arm's.

A batched metric (``batched_run_metric``, ``batched_arm_metric``) is written once for a
whole batch of designs: its function takes every run (or arm) of the batch and computes
them as stacked arrays; one design is the batch of one, so the formula is not repeated.
``compute_metrics_batch`` gives every design's metrics of a batch at once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from design.arm import ArmDesign
from models.simulation import SimulationResult
from optimisation.evaluation import Evaluation
from optimisation.metrics.labels import label_for


@dataclass(frozen=True)
class Metric:
    """``fn(evaluation)`` gives the design's value (None where not applicable, e.g. a
    stress without a tube section); ``run_fn(evaluation, run)``, when set, gives the value
    of one payload case, ``arm_fn(evaluation, arm)`` that of one simulated arm.  ``worst``
    is how runs (or arms) combine: ``max``, ``min`` or ``abs`` (the largest magnitude, its
    sign kept).  ``label`` is its readable name without the unit ("Settled error at the
    stops"; labels.py), for axes and table headers; the name stays the column's.
    ``batch_fn(evaluations)``, when set, gives the values of a whole batch of designs in
    one pass (``fn`` is then its batch of one).  ``planless``: ``run_fn`` reads only the
    run's payload and plant error, so it is taken over ``Evaluation.planless_cases`` of a
    design without a plan (``runs_of``)."""

    name: str
    description: str
    unit: str  # SI unit as printed ("N m", "W", "mm"); "" when dimensionless
    family: str  # the metrics module that registers it
    fn: Callable[[Evaluation], float | None]
    run_fn: Callable[[Evaluation, SimulationResult], float] | None = None
    worst: str = "max"
    arm_fn: Callable[[Evaluation, ArmDesign], float | None] | None = None
    label: str = ""  # "" at construction: labels.label_for(name)
    batch_fn: Callable[[Sequence[Evaluation]], list[float | None]] | None = None
    planless: bool = False

    def __post_init__(self) -> None:
        if not self.label:  # frozen: set once, here, from the one table of labels
            object.__setattr__(self, "label", label_for(self.name))


#: How ``Metric.worst`` ranks values: the worst is the one with the largest score.
_SCORES = {"max": lambda v: v, "min": lambda v: -v, "abs": abs}


def worst_item(items: list[tuple], worst: str) -> tuple | None:
    """The (key, value) pair of ``items`` whose value is the worst by ``Metric.worst`` (the
    first of equals; None values skipped; None when no value is left)."""
    items = [(k, v) for k, v in items if v is not None]
    if not items:
        return None
    score = _SCORES[worst]
    return max(items, key=lambda kv: score(kv[1]))


def worst_of(values: list[float], worst: str) -> float | None:
    """The worst of ``values`` by ``Metric.worst`` (None for no value): ``worst_item``'s
    pick (the first of equals), by the builtins that rank the same way."""
    values = [v for v in values if v is not None]
    if not values:
        return None
    if worst == "max":
        return max(values)
    return min(values) if worst == "min" else max(values, key=abs)


METRICS: dict[str, Metric] = {}


def _doc(fn) -> str:
    return (fn.__doc__ or "").strip()


def _family(fn) -> str:
    """The registering module's name: optimisation.metrics.coupling -> coupling."""
    return fn.__module__.rsplit(".", 1)[-1].removesuffix("_metrics")


def design_metric(name: str, *, unit: str):
    """Register ``fn(evaluation) -> float | None`` as metric ``name`` in ``unit``."""

    def wrap(fn):
        METRICS[name] = Metric(name, _doc(fn), unit, _family(fn), fn)
        return fn

    return wrap


def batched_design_metric(name: str, *, unit: str):
    """Register ``fn(evaluations) -> list[float | None]`` as metric ``name`` in ``unit``,
    vectorised over a batch: one value per evaluation of the batch, in order; one
    design's (``fn``) is the batch of that one.  The docstring is the description."""

    def wrap(fn):
        METRICS[name] = Metric(
            name, _doc(fn), unit, _family(fn), lambda ev: fn([ev])[0], batch_fn=fn
        )
        return fn

    return wrap


def add_run_metric(
    name: str, fn, description: str, *, unit: str, worst: str = "max", planless: bool = False
) -> None:
    """Register ``fn(evaluation, run) -> float`` as per-payload metric ``name`` in ``unit``;
    the design's value is the worst over the finished runs.  ``planless``: ``fn`` reads only
    the run's payload and plant error (no motion), so a design without a plan gets it over
    its cases all the same (``Evaluation.planless_cases``)."""

    def over_runs(ev: Evaluation) -> float | None:
        return worst_of([fn(ev, r) for r in runs_of(ev, planless)], worst)

    METRICS[name] = Metric(
        name, description, unit, _family(fn), over_runs, fn, worst, planless=planless
    )


def runs_of(ev: Evaluation, planless: bool) -> tuple:
    """The runs a per-payload metric is taken over: the finished ones, or for a ``planless``
    metric of a design without a plan its run cases (``Evaluation.planless_cases``)."""
    return ev.finished_runs or (ev.planless_cases if planless else ())


def run_metric(name: str, *, unit: str, worst: str = "max", planless: bool = False):
    """Decorator form of ``add_run_metric``; the docstring is the description."""

    def wrap(fn):
        add_run_metric(name, fn, _doc(fn), unit=unit, worst=worst, planless=planless)
        return fn

    return wrap


def arm_metric(name: str, *, unit: str, worst: str = "max"):
    """Register ``fn(evaluation, arm) -> float | None`` as metric ``name`` in ``unit``, a
    property of the arm with no run: the design's value is the worst over
    ``evaluation.arms`` (the design and each plant error's arm)."""

    def wrap(fn):
        def over_arms(ev: Evaluation) -> float | None:
            return worst_of([fn(ev, arm) for _, arm in ev.arms], worst)

        METRICS[name] = Metric(name, _doc(fn), unit, _family(fn), over_arms, None, worst, fn)
        return fn

    return wrap


def _register_batched(name: str, fn, unit: str, worst: str, items, description: str) -> None:
    """Register batched ``fn`` as metric ``name``: ``items(ev)`` are the things ``fn`` takes
    of one evaluation (its runs as (evaluation, run) pairs, or its arms), and ``fn`` is
    called once on the items of a whole batch; a design's value is the worst of its own."""

    def over_batch(evs: Sequence[Evaluation]) -> list[float | None]:
        groups = [items(ev) for ev in evs]
        every = [item for group in groups for item in group]
        values = iter(fn(every) if every else ())  # no run at all: nothing to stack
        return [worst_of([next(values) for _ in group], worst) for group in groups]

    per_arm = items is _arms
    METRICS[name] = Metric(
        name,
        description,
        unit,
        _family(fn),
        lambda ev: over_batch([ev])[0],
        None if per_arm else (lambda ev, run: fn([(ev, run)])[0]),
        worst,
        (lambda ev, arm: fn([arm])[0]) if per_arm else None,
        batch_fn=over_batch,
        planless=items is _planless_runs,
    )


def _runs(ev: Evaluation) -> list[tuple[Evaluation, SimulationResult]]:
    return [(ev, r) for r in ev.finished_runs]


def _planless_runs(ev: Evaluation) -> list:
    """``_runs``, or for a design without a plan its run cases (``add_run_metric``'s
    ``planless``)."""
    return [(ev, r) for r in runs_of(ev, True)]


def _arms(ev: Evaluation) -> list[ArmDesign]:
    return [arm for _, arm in ev.arms]


def add_batched_run_metric(
    name: str, fn, description: str, *, unit: str, worst: str = "max", planless: bool = False
) -> None:
    """``batched_run_metric`` with its description given (as ``add_run_metric``)."""
    items = _planless_runs if planless else _runs
    _register_batched(name, fn, unit, worst, items, description)


def batched_run_metric(name: str, *, unit: str, worst: str = "max", planless: bool = False):
    """Register ``fn(pairs) -> list[float | None]`` as per-payload metric ``name`` in
    ``unit``, vectorised over a batch: ``pairs`` is every (evaluation, finished run) of the
    batch, and the list holds one value per pair.  The design's value is the worst over its
    runs; a single run's (``run_fn``) is the batch of that one run.  ``planless`` as
    ``add_run_metric``'s.  The docstring is the description."""

    def wrap(fn):
        add_batched_run_metric(name, fn, _doc(fn), unit=unit, worst=worst, planless=planless)
        return fn

    return wrap


def batched_arm_metric(name: str, *, unit: str, worst: str = "max"):
    """Register ``fn(arms) -> list[float | None]`` as arm metric ``name`` in ``unit``,
    vectorised over a batch: ``arms`` is every arm of every evaluation of the batch (the
    design and each plant error's), and the list holds one value per arm.  The design's
    value is the worst over its arms; one arm's (``arm_fn``) is the batch of that arm."""

    def wrap(fn):
        _register_batched(name, fn, unit, worst, _arms, _doc(fn))
        return fn

    return wrap


#: The stacked arrays of the last batch, by name: (the pairs' ids, the pairs, the value).
_BATCH_ARRAYS: dict[str, tuple] = {}


def batch_cached(name: str, pairs: list, compute):
    """``compute(pairs)`` once per batch of (evaluation, run) pairs: the batched metrics of
    one batch that read the same stacked arrays share them.  The last batch's are kept,
    with its pairs (so that their ids stay theirs)."""
    ids = tuple((id(ev), id(run)) for ev, run in pairs)
    kept = _BATCH_ARRAYS.get(name)
    if kept is None or kept[0] != ids:
        _BATCH_ARRAYS[name] = kept = (ids, list(pairs), compute(pairs))
    return kept[2]


def compute_metrics_batch(
    evs: Sequence[Evaluation], names: list[str] | None = None
) -> list[dict[str, float]]:
    """``compute_metrics`` of each evaluation of a batch, in order: batched metrics in one
    pass over the whole batch, the others design by design."""
    out: list[dict[str, float]] = [{} for _ in evs]
    try:
        for name in names or list(METRICS):
            metric = METRICS[name]
            values = metric.batch_fn(evs) if metric.batch_fn else [metric.fn(ev) for ev in evs]
            for row, value in zip(out, values):
                if value is not None:
                    row[name] = float(value)
    finally:  # the batch's stacked arrays go with it (a worker's next batch needs room)
        _BATCH_ARRAYS.clear()
    return out


def compute_metrics(ev: Evaluation, names: list[str] | None = None) -> dict[str, float]:
    """Every (or the named) metric of an evaluation; inapplicable ones are left out."""
    return compute_metrics_batch([ev], names)[0]


def per_payload_metrics(ev: Evaluation) -> list[dict[str, float]]:
    """One row per payload case of every per-payload metric (failed runs keep their reason)."""
    rows = []
    for run in ev.runs:
        row: dict = {"payload_kg": run.payload_kg, "failed": run.failed, "reason": run.reason}
        if not run.failed:
            for metric in METRICS.values():
                if metric.run_fn is not None:
                    value = metric.run_fn(ev, run)
                    if value is not None:
                        row[metric.name] = float(value)
        rows.append(row)
    return rows
