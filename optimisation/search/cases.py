"""A study's cases: where they come from, what a row holds, and how one is evaluated.

A case is a point of the design space (``Case``): the sampler's sweep points
(``sweep_cases``), the optimiser's children (search/nsga2.py) or the baseline.
``columns`` is the cases.csv header; ``evaluate_case`` gives one row and never raises:
an invalid design, an unreachable task or a diverged simulation is a failed row with
its reason.  ``evaluate_cases`` gives the rows of a batch of cases, on the batch engine
from one ``simulate_batch`` call, each row as ``evaluate_case`` would give it.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from design import ConfigError, Problem
from design.schema import did_you_mean
from design.settings import EvaluationSettings, uses_gravity_table
from design.study import Study, StudyFile
from design.validation import check_design
from optimisation.metrics import METRICS, compute_metrics
from optimisation.metrics.registry import compute_metrics_batch, runs_of, worst_of
from optimisation.results.rows import LABEL_COLUMNS, CaseRow

FIXED_COLUMNS = ("case_id", "stage", "generation")
TAIL_COLUMNS = ("feasible", "failed", "reason", "seconds", "dynamics_seconds")


#: Metrics only a closed-loop run defines: a perfect-tracking run has no simulated servo,
#: so these are None for every case at ``fidelity: perfect_tracking`` (optimisation/metrics/
#: error.py and structure.py).  The registry carries no marker for this, so the list is kept
#: here; a test holds it to the metrics that a perfect-tracking evaluation leaves None.
CLOSED_LOOP_ONLY = (
    "tool_error_max_mm",
    "tool_error_rms_mm",
    "settled_error_max_mm",
    "settling_spread_mm",
    "settled",
    "total_error_max_mm",
)
#: Metrics only some controllers define (None for the others, at either fidelity): the
#: static settled pose is the balance of the PD-type laws (sliding mode's switching terms
#: and MRAC's adapted gains set theirs).
CONTROLLER_ONLY = {
    "settled_error_static_mm": ("pd_gravity_table", "computed_torque"),
}
#: Metrics of the gravity table, defined where the law reads one (design.settings.
#: uses_gravity_table): not computed torque, nor sliding mode with its feed-forward.
GRAVITY_TABLE_ONLY = ("gravity_table_error_max_N_m",)


#: Metrics of the max_bandwidth search (optimisation/tuning.py): the design's scale, its
#: bracket, each drive's ceiling and resonance, and the graded violation of a design
#: without a servo.
MAX_BANDWIDTH_ONLY = (
    "bandwidth_scale",
    "bandwidth_scale_low",
    "bandwidth_scale_high",
    "bandwidth_ceiling_waist_rad_per_s",
    "bandwidth_ceiling_shoulder_rad_per_s",
    "bandwidth_ceiling_elbow_rad_per_s",
    "resonance_waist_rad_per_s",
    "resonance_shoulder_rad_per_s",
    "resonance_elbow_rad_per_s",
    "drive_limit_violation",
    "binding_payload_kg",
    "binding_time_s",
)


#: Of those, the graded violation's, which the drive-limited pace also sets
#: (optimisation/evaluation.py ``_pace_infeasible``) under any tuning.
PACE_GRADED = ("drive_limit_violation", "binding_payload_kg", "binding_time_s")


def undefined_metrics(settings: EvaluationSettings) -> dict[str, str]:
    """The metrics that are None for every case run with ``settings``, each with the reason
    (an objective on one fails every case, a constraint on one makes every case infeasible).
    An unknown controller is check_study's to report, not its metrics'."""
    from models.controllers import CONTROLLERS

    out = {}
    if settings.fidelity == "perfect_tracking":
        for name in CLOSED_LOOP_ONLY:
            out[name] = (
                f"{name} is defined only at fidelity: closed_loop "
                "(a perfect_tracking run has no servo error to measure)"
            )
    if settings.controller_settings.tuning != "max_bandwidth":
        for name in MAX_BANDWIDTH_ONLY:
            if settings.pace == "drive_limited" and name in PACE_GRADED:
                continue  # the pace grades a design it cannot time at any tuning
            out[name] = f"{name} is defined only under tuning: max_bandwidth"
    for name, controllers in CONTROLLER_ONLY.items():
        if settings.controller in CONTROLLERS and settings.controller not in controllers:
            out[name] = (
                f"{name} is defined only for the controllers {', '.join(controllers)} "
                f"(not {settings.controller})"
            )
    if settings.controller in CONTROLLERS and not uses_gravity_table(settings.controller_settings):
        for name in GRAVITY_TABLE_ONLY:
            out[name] = (
                f"{name} is defined only for a law that reads the gravity table: "
                "pd_gravity_table, mrac, and sliding_mode with sliding_feedforward: false "
                f"(not {settings.controller}"
                + (" with its feed-forward)" if settings.controller == "sliding_mode" else ")")
            )
    return out


def case_settings(study: Study) -> list[EvaluationSettings]:
    """Every evaluation the study's cases run: its own, and one per choice of each level
    variable (``evaluation.controller: [...]``)."""
    out = [study.spec.evaluation]
    for var in study.space.variables:
        if var.choices is not None:
            choose = study.space.with_choice
            out += [choose(s, var.setting, c) for s in list(out) for c in var.choices]
    unique: list[EvaluationSettings] = []  # settings hold dicts (plant errors): no hash
    for s in out:
        if s not in unique:
            unique.append(s)
    return unique


def _unknown_metric(name: str) -> str:
    return f"unknown metric {name!r}{did_you_mean(name, METRICS)} (see `armopt metrics`)"


def unknown_controller(name: str) -> str:
    """Why ``name`` is no controller: the known ones, and the closest where one is near."""
    from models.controllers import CONTROLLERS

    hint = did_you_mean(name, CONTROLLERS)
    return f"unknown controller {name!r}{hint}; known: {', '.join(CONTROLLERS)}"


def spec_name_problems(spec: StudyFile, source: str) -> list[Problem]:
    """The names a study file gives that only ``optimisation`` knows: each objective's and
    constraint's metric and each controller, with the closest known name where one is near.
    A ``design.study.SpecCheck``, so these are reported in the same pass as the file's
    other problems."""
    from models.controllers import CONTROLLERS

    problems = [
        Problem(source, f"{kind}[{i}].metric", _unknown_metric(item.metric))
        for kind, items in (("objectives", spec.objectives), ("constraints", spec.constraints))
        for i, item in enumerate(items)
        if item.metric not in METRICS
    ]
    if spec.evaluation.controller not in CONTROLLERS:
        reason = unknown_controller(spec.evaluation.controller)
        problems.append(Problem(source, "evaluation.controller", reason))
    for i, var in enumerate(spec.variables):
        for j, name in enumerate(var.choices or () if var.path == "evaluation.controller" else ()):
            if name not in CONTROLLERS:
                where = f"variables[{i}].choices[{j}]"
                problems.append(Problem(source, where, unknown_controller(name)))
    return problems


def _metric_problems(study: Study) -> list[Problem]:
    """Each objective's and constraint's metric is defined for every evaluation the study
    runs (each choice of a level variable too)."""
    src, spec = study.source, study.spec
    undefined: dict[str, str] = {}
    for settings in reversed(case_settings(study)):
        undefined.update(undefined_metrics(settings))
    return [
        Problem(src, f"{kind}[{i}].metric", undefined[item.metric])
        for kind, items in (("objectives", spec.objectives), ("constraints", spec.constraints))
        for i, item in enumerate(items)
        if item.metric in undefined
    ]


def check_study(study: Study) -> None:
    """Metric and controller names exist, and every metric is defined for the study's
    fidelity and controller: checked before any work starts."""
    problems = spec_name_problems(study.spec, study.source)
    problems += _metric_problems(study)
    problems += _search_problems(study)
    problems += _resonance_problems(study)
    if problems:
        raise ConfigError(problems)


def _search_problems(study: Study) -> list[Problem]:
    """A random sampler or the optimiser needs a variable with a range: with every variable
    at one value (level variables of one choice) each of its cases would be the same."""
    spec = study.spec
    if (study.space.lower < study.space.upper).any():
        return []
    reason = "every variable has a single value, so there is nothing to {} (a grid runs it once)"
    out = []
    if spec.sampler is not None and spec.sampler.kind != "grid":
        out.append(Problem(study.source, "sampler.kind", reason.format("sample")))
    if spec.optimiser is not None:
        out.append(Problem(study.source, "optimiser", reason.format("search")))
    return out


def _resonance_problems(study: Study) -> list[Problem]:
    """``tuning: max_bandwidth`` needs each design's first resonances: every drive's
    stiffness (in the base design or a variable), or one ``structural_resonance_rad_per_s``
    for all (design/stiffness.missing_stiffness_keys, the tuning's own rule)."""
    from design.stiffness import missing_stiffness_keys, missing_stiffness_reason

    varied = frozenset(v.path for v in study.space.variables)
    c = study.spec.evaluation.controller_settings
    missing = missing_stiffness_keys(study.space.base, c, varied=varied)
    if not missing:
        return []
    key = "evaluation.controller_settings.structural_resonance_rad_per_s"
    return [Problem(study.source, key, missing_stiffness_reason(missing))]


def margin_column(metric: str) -> str:
    return f"margin_{metric}"


def columns(study: Study) -> list[str]:
    """The cases.csv header: ids, variables, every metric, each plant error's goal metrics,
    constraint margins, status."""
    variables = [v.name for v in study.space.variables]
    margins = [margin_column(c.metric) for c in study.spec.constraints]
    errors = list(error_columns(study))
    return [
        *FIXED_COLUMNS,
        *variables,
        *METRICS,
        *LABEL_COLUMNS,
        *errors,
        *margins,
        *TAIL_COLUMNS,
    ]


def label_values(ev) -> dict[str, str | None]:
    """The word columns (results/rows.LABEL_COLUMNS): what set the servo's bandwidth, and
    what stopped a design without a feasible servo; None where they do not apply."""
    bw, inf = ev.bandwidth, ev.infeasibility
    return {
        "bandwidth_limit": bw.limit if bw is not None and inf is None else None,
        "binding_limit": inf.limit if inf is not None else None,
        "binding_drive": inf.drive if inf is not None else None,
    }


def error_column(error: str, metric: str) -> str:
    """The column of ``metric`` over one plant error's runs: ``error_{name}_{metric}``
    (plain, its unit last, as the metric's)."""
    return f"error_{error}_{metric}"


def error_columns(study: Study) -> dict[str, tuple[str, str]]:
    """Per plant error, the per-run and per-arm metrics of the objectives and constraints:
    column -> (error name, metric).  The metric's own column is the worst over every run
    (payloads x errors) or arm; these give each error case's worst over its payloads, or
    its arm's value.  The controller's and the plan's metrics are one for every error case
    (the controller's model stays nominal), so they have none."""
    goals = [g.metric for g in (*study.spec.objectives, *study.spec.constraints)]
    per_run = [
        m for m in dict.fromkeys(goals) if m in METRICS and (METRICS[m].run_fn or METRICS[m].arm_fn)
    ]
    return {
        error_column(e.name, m): (e.name, m)
        for e in study.spec.evaluation.plant_errors
        for m in per_run
    }


def _error_values(study: Study, ev) -> dict[str, float | None]:
    """Each plant error column's value: the metric's worst over that error's finished runs
    (for a planless metric of a design without a plan, over its cases: ``runs_of``), or its
    value for that error's arm."""
    out: dict[str, float | None] = {}
    for column, (name, metric) in error_columns(study).items():
        m = METRICS[metric]
        if m.arm_fn is not None:
            value = m.arm_fn(ev, ev.error_design(name))
        else:
            runs = [r for r in runs_of(ev, m.planless) if r.extras.get("plant_error") == name]
            value = worst_of([m.run_fn(ev, r) for r in runs], m.worst)
        out[column] = None if value is None else float(value)
    return out


def constraint_margins(study: Study, metrics: dict[str, float]) -> dict[str, float | None]:
    """value - min and max - value (the smaller when both): >= 0 satisfied; None if missing."""
    out: dict[str, float | None] = {}
    for c in study.spec.constraints:
        value = metrics.get(c.metric)
        if value is None:
            out[margin_column(c.metric)] = None
            continue
        margins = []
        if c.min is not None:
            margins.append(value - c.min)
        if c.max is not None:
            margins.append(c.max - value)
        out[margin_column(c.metric)] = min(margins)
    return out


@dataclass(frozen=True)
class Case:
    """A point of the design space (``x``), or a given ``design`` (the baseline)."""

    case_id: str
    stage: str
    generation: int | None  # the optimiser's generation; None for sweep and baseline cases
    x: tuple[float, ...]
    design: object | None = None
    # A max_bandwidth case already tuned (rad/s per drive, or one for every drive): run at
    # this w instead of searching again (the front's verification on Drake runs each
    # design at the batch engine's choice).
    tuned_w: float | tuple[float, float, float] | None = None

    def settings(self, study: Study) -> EvaluationSettings:
        """What this case runs: the study's evaluation with its level variables' choices
        (and, for a case already tuned, the fixed bandwidth it was tuned at)."""
        from optimisation.tuning import as_tuned

        return as_tuned(study.space.settings(self.x, study.spec.evaluation), self.tuned_w)


def evaluate_case(study: Study, case: Case) -> dict:
    """One row of cases.csv for ``case`` (never raises)."""
    return _evaluate_together(study, [case])[0]


def on_engine(study: Study, engine: str | None) -> Study:
    """``study`` with its closed loops run on ``engine`` (None: as the study says)."""
    if engine is None or engine == study.spec.evaluation.engine:
        return study
    evaluation = replace(study.spec.evaluation, engine=engine)
    return replace(study, spec=replace(study.spec, evaluation=evaluation))


def evaluate_cases(study: Study, cases: list[Case], engine: str | None = None) -> list[dict]:
    """The rows of ``cases``, in order (never raises), on ``engine`` if given (the front's
    verification runs a batch study's designs on Drake).  At ``closed_loop`` on the batch
    engine every case's design is built and all their runs (cases x payloads) go to one
    ``simulate_batch`` call; each row is then made as ``evaluate_case`` makes it, and a
    case whose design is invalid or whose task is unreachable is a failed row while the
    others go on.  So too under ``tuning: max_bandwidth`` at any fidelity, whose search
    runs every case's candidates together on the batch engine.  Otherwise each case is
    ``evaluate_case``.  A batch's time is shared evenly among its rows' ``seconds`` and
    ``dynamics_seconds``."""
    from optimisation.evaluation import evaluates_together

    study = on_engine(study, engine)
    if not evaluates_together(study.spec.evaluation):
        return [evaluate_case(study, case) for case in cases]
    return _evaluate_together(study, cases)


def _evaluate_together(study: Study, cases: list[Case]) -> list[dict]:
    """The rows of ``cases`` from one ``evaluate_designs`` call, their time shared evenly."""
    from models import timing

    t0 = time.perf_counter()
    dyn0 = timing.seconds()
    rows = [_row_start(study, case) for case in cases]
    designs = {}
    for i, (case, row) in enumerate(zip(cases, rows)):
        try:
            designs[i] = _case_design(study, case, row)
        except Exception as exc:  # a failed case is a row, never a crashed study
            _fail_row(row, exc)
    # One batch per evaluation setting (a level variable's choice: the batch engine runs
    # one controller per simulate_batch call).
    groups: list[tuple[EvaluationSettings, list[int]]] = []  # settings hold dicts: no hash
    for i in designs:
        settings = cases[i].settings(study)
        group = next((g for s, g in groups if s == settings), None)
        if group is None:
            groups.append((settings, group := []))
        group.append(i)
    for settings, members in groups:
        evaluations = _evaluations(study, [designs[i] for i in members], settings)
        done = [(i, ev) for i, ev in zip(members, evaluations) if not isinstance(ev, Exception)]
        for i, ev in zip(members, evaluations):
            if isinstance(ev, Exception):
                _fail_row(rows[i], ev)
        for (i, ev), metrics in zip(done, _metrics([ev for _, ev in done])):
            try:
                if isinstance(metrics, Exception):
                    raise metrics
                _fill_row(study, rows[i], ev, metrics)
            except Exception as exc:
                _fail_row(rows[i], exc)
    seconds = (time.perf_counter() - t0) / max(len(rows), 1)
    dynamics = (timing.seconds() - dyn0) / max(len(rows), 1)
    for row in rows:
        row["seconds"], row["dynamics_seconds"] = seconds, dynamics
    return rows


def _evaluations(study: Study, designs: list, settings: EvaluationSettings) -> list:
    """Every design's evaluation from one batch; should the batch raise, each design alone,
    so that an error fails only the case that raises it (the error in its place)."""
    from optimisation.evaluation import evaluate_designs

    try:
        return evaluate_designs(designs, study.task, settings, logs=False)
    except Exception as exc:
        if len(designs) == 1:  # nothing to separate: the error is the one design's
            return [exc]
        out: list = []
        for design in designs:
            try:
                out += evaluate_designs([design], study.task, settings, logs=False)
            except Exception as exc:
                out.append(exc)
        return out


def _metrics(evaluations: list) -> list:
    """Every evaluation's metrics from one batched pass (compute_metrics_batch); should it
    raise, each evaluation alone, so that an error fails only the case that raises it."""
    try:
        return compute_metrics_batch(evaluations)
    except Exception:
        out: list = []
        for ev in evaluations:
            try:
                out.append(compute_metrics(ev))
            except Exception as exc:
                out.append(exc)
        return out


def _row_start(study: Study, case: Case) -> dict:
    """A row's ids and the case's variables as sampled (kept if the design cannot be built)."""
    row: dict = {"case_id": case.case_id, "stage": case.stage, "generation": case.generation}
    for var, value in zip(study.space.variables, case.x):
        row[var.name] = var.snap(float(value))
    return row


def _case_design(study: Study, case: Case, row: dict):
    """The case's design, its variables written into ``row``; ValueError if it is invalid."""
    design = case.design if case.design is not None else study.space.design(case.x)
    for var, value in zip(study.space.variables, study.space.vector(design)):
        if var.choices is None:  # a level variable's index stays as _row_start wrote it
            row[var.name] = float(value)
    problems = check_design(design, source=case.case_id)
    if problems:
        raise ValueError("; ".join(f"{p.path}: {p.reason}" for p in problems))
    return design


def _fill_row(study: Study, row: dict, ev, metrics: dict[str, float]) -> None:
    """The metrics (``compute_metrics`` of ``ev``), constraint margins and status of an
    evaluation, into ``row``."""
    row.update(metrics)
    row.update(_error_values(study, ev))
    margins = constraint_margins(study, metrics)
    row.update(margins)
    row.update(label_values(ev))
    objectives_ok = all(metrics.get(o.metric) is not None for o in study.spec.objectives)
    # A design without a feasible servo is infeasible, not failed: its closed-loop
    # objectives are missing because no servo runs, not because a computation broke.
    graded = ev.infeasibility is not None
    row["failed"] = ev.failed or not (objectives_ok or graded)
    reason = ev.reason or ("" if objectives_ok else "an objective could not be computed")
    row["reason"] = reason
    row["feasible"] = not row["failed"] and all(m is not None and m >= 0 for m in margins.values())


def _fail_row(row: dict, exc: Exception) -> None:
    """``row`` as a failed case, with the error as its reason (and, for an error that is
    not a bad design's or a bad run's, the line that raised it)."""
    row["failed"] = True
    row["feasible"] = False
    row["reason"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:500]
    if not isinstance(exc, ValueError | RuntimeError):
        where = traceback.extract_tb(exc.__traceback__)[-1]  # the line that raised
        row["reason"] += f" | {Path(where.filename).name}:{where.lineno} in {where.name}"


# --- case generation ------------------------------------------------------------------------


def salib_problem(study: Study) -> dict:
    """The study's box as SALib's problem: the variables' column names and bounds."""
    variables = study.space.variables
    return {
        "num_vars": len(variables),
        "names": [v.name for v in variables],
        "bounds": [[float(v.bounds[0]), float(v.bounds[1])] for v in variables],
    }


def saltelli_points(study: Study) -> np.ndarray:
    """Saltelli's sample of the box (SALib.sample.sobol, scrambled, seeded, with the
    second-order blocks): ``samples * (2 d + 2)`` points in the order SALib's estimator
    reads them back (optimisation/search/sobol_indices.py)."""
    from SALib.sample import sobol as saltelli

    sampler = study.spec.sampler
    return saltelli.sample(
        salib_problem(study), sampler.samples, calc_second_order=True, seed=sampler.seed
    )


def latin_hypercube(d: int, n: int, seed: int | None) -> np.ndarray:
    """n points of the unit cube [0, 1)^d, scipy.stats.qmc.LatinHypercube(d, seed=seed)'s
    random(n) to the bit (scrambled, strength 1, not optimised), without importing
    scipy.stats, the largest import of a run's start-up: each column a seeded permutation
    of the n strata, each point uniform within its stratum."""
    rng = np.random.default_rng(seed)
    within = rng.uniform(size=(n, d))
    strata = np.tile(np.arange(1, n + 1), (d, 1))
    for i in range(d):
        rng.shuffle(strata[i, :])
    return (strata.T - within) / n


def sweep_cases(study: Study) -> list[Case]:
    """The sampler's cases: the full-factorial grid, Sobol / Latin-hypercube points, or
    Saltelli's sample for Sobol' indices (case ``s<i>`` is the sample's row i)."""
    sampler = study.spec.sampler
    if sampler is None:
        return []
    variables = study.space.variables
    if sampler.kind == "grid":
        grids = np.meshgrid(*[v.grid() for v in variables], indexing="ij")
        points = np.stack([g.ravel() for g in grids], -1)
    elif sampler.kind == "sobol_indices":
        points = saltelli_points(study)
    else:
        d = len(variables)
        if sampler.kind == "sobol":
            from scipy.stats import qmc

            unit = qmc.Sobol(d, scramble=True, seed=sampler.seed).random(sampler.samples)
        else:
            unit = latin_hypercube(d, sampler.samples, sampler.seed)
        # qmc.scale's arithmetic, but a variable of one value (a level variable with one
        # choice) is a constant column instead of "Bounds are not consistent".
        lo, hi = study.space.lower, study.space.upper
        points = unit * (hi - lo) + lo
        for i, var in enumerate(variables):
            if var.choices is not None:  # equal shares of [0, 1) for each choice
                points[:, i] = np.minimum(np.floor(unit[:, i] * len(var.choices)), var.span[1])
    width = max(4, len(str(len(points))))
    return [
        Case(f"s{i:0{width}d}", "sweep", None, tuple(float(v) for v in p))
        for i, p in enumerate(points)
    ]


def objective_matrix(study: Study, rows: Iterable[CaseRow]) -> tuple[np.ndarray, np.ndarray]:
    """(F, feasible): objectives as minimisation (maximised ones negated), one row per case;
    an objective without a value is +inf.  No rows: a (0, objectives) matrix, so what
    reduces over its columns still works."""
    f, ok = [], []
    for row in rows:
        values = []
        for o in study.spec.objectives:
            value = row.values.get(o.metric, math.inf)
            values.append(-value if o.direction == "maximize" else value)
        f.append(values)
        ok.append(row.feasible)
    m = len(study.spec.objectives)
    return np.array(f, dtype=float).reshape(len(f), m), np.array(ok, dtype=bool)
