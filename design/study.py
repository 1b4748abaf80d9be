"""Study files: what to vary, what to run, what to optimise (plain data and loading).

A study names a base design (a file, relative to the study file, or inline), fixed
overrides and design variables by dotted path, a task and its evaluation settings,
objectives and constraints by metric name, a sampler and an optimiser.  This
module checks everything it can without the metric registry (which lives in
optimisation/ and checks the metric names before any work starts).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from design.arm import ArmDesign
from design.loader import design_from_mapping, load_design, resolve_shipped
from design.schema import ConfigError, Problem, load_mapping, read_yaml
from design.settings import RENAMED_FIDELITIES, EvaluationSettings, check_evaluation
from design.space import DesignSpace, Variable, resolve_path, set_field
from design.task import Task, load_task, task_from_mapping


@dataclass(frozen=True, kw_only=True)
class Objective:
    """A metric to minimise or maximise."""

    metric: str
    direction: Literal["minimize", "maximize"] = "minimize"


@dataclass(frozen=True, kw_only=True)
class Constraint:
    """A metric bound: feasible when min <= value <= max (either may be absent)."""

    metric: str
    min: float | None = None
    max: float | None = None


@dataclass(frozen=True, kw_only=True)
class Sampler:
    """Cases of a sweep: a full-factorial ``grid`` of the variables' levels, or ``samples``
    points of a scrambled ``sobol`` sequence or a ``lhs`` Latin hypercube, seeded."""

    kind: Literal["grid", "sobol", "lhs"] = "grid"
    samples: int = 64
    seed: int = 0


@dataclass(frozen=True, kw_only=True)
class Optimiser:
    """NSGA-II (pymoo): population size, generations, seed, and the distribution indices
    of its simulated-binary crossover and polynomial mutation (pymoo's defaults are 15
    and 20; the smaller 5 spreads children further, which measured better on the
    default study's bound-hugging front: docs/studies.md)."""

    kind: Literal["nsga2"] = "nsga2"
    population: int = 20
    generations: int = 10
    seed: int = 0
    crossover_eta: float = 5.0
    mutation_eta: float = 5.0


@dataclass(frozen=True, kw_only=True)
class Baseline:
    """The reference design marked on every plot and table: the base design with
    ``overrides`` (dotted design paths to numbers; none: the base design unchanged),
    named ``label`` in the report."""

    label: str = "base design"
    overrides: dict = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class Outputs:
    """Where results go (relative to the working directory) and what to draw."""

    dir: str | None = None  # default results/<study name>
    plots: bool = True
    report: bool = True
    animation: bool = True


@dataclass(frozen=True, kw_only=True)
class StudyFile:
    """The study file as written (``base_design`` a path or a mapping)."""

    name: str
    description: str = ""
    base_design: Any
    overrides: dict = field(default_factory=dict)
    variables: tuple[Variable, ...]
    task: Any
    evaluation: EvaluationSettings = field(default_factory=EvaluationSettings)
    objectives: tuple[Objective, ...]
    constraints: tuple[Constraint, ...] = ()
    sampler: Sampler | None = None
    optimiser: Optimiser | None = None
    baseline: Baseline = field(default_factory=Baseline)
    outputs: Outputs = field(default_factory=Outputs)


@dataclass(frozen=True)
class Study:
    """A loaded, checked study: the resolved base design, space and task."""

    spec: StudyFile
    source: str
    space: DesignSpace
    task: Task
    baseline: ArmDesign  # the base design with the baseline's overrides

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def out_dir(self) -> Path:
        return Path(self.spec.outputs.dir or f"results/{self.spec.name}")


def _base_design(spec: StudyFile, source: str, path: Path) -> ArmDesign:
    if isinstance(spec.base_design, dict):
        return design_from_mapping(spec.base_design, source=source, path="base_design")
    if isinstance(spec.base_design, str):
        return load_design(resolve_shipped(spec.base_design, path, "designs"))
    raise ConfigError([Problem(source, "base_design", "must be a design file path or a mapping")])


def _task(spec: StudyFile, source: str, path: Path) -> Task:
    if isinstance(spec.task, dict):
        return task_from_mapping(spec.task, source=source, path="task")
    if isinstance(spec.task, str):
        return load_task(resolve_shipped(spec.task, path, "tasks"))
    raise ConfigError(
        [Problem(source, "task", "must be a task file, a shipped task name or a mapping")]
    )


def _with_overrides(
    base: ArmDesign, overrides: Any, source: str, where: str
) -> tuple[ArmDesign, list[Problem]]:
    """``base`` with dotted-path numbers set, and the problems of the paths and values."""
    if not isinstance(overrides, dict):
        return base, [Problem(source, where, "must be a mapping of dotted paths to numbers")]
    problems: list[Problem] = []
    design = base
    for key, value in overrides.items():
        reason = resolve_path(base, str(key))
        if reason:
            problems.append(Problem(source, f"{where}.{key}", reason))
        elif isinstance(value, bool) or not isinstance(value, int | float):
            problems.append(Problem(source, f"{where}.{key}", f"must be a number (got {value!r})"))
        else:
            design = set_field(design, str(key), float(value))
    return design, problems


def _check_space(spec: StudyFile, base: ArmDesign, source: str) -> tuple[ArmDesign, list[Problem]]:
    design, problems = _with_overrides(base, spec.overrides, source, "overrides")
    seen = set()
    for i, var in enumerate(spec.variables):
        where = f"variables[{i}]"
        reason = resolve_path(base, var.path)
        if reason:
            problems.append(Problem(source, f"{where}.path", reason))
        if var.path in seen:
            problems.append(Problem(source, f"{where}.path", f"{var.path} is listed twice"))
        seen.add(var.path)
        lo, hi = var.bounds
        if not lo < hi:
            problems.append(
                Problem(source, f"{where}.bounds", f"lower bound {lo} must be below upper {hi}")
            )
        if var.levels is not None and any(not lo <= x <= hi for x in var.levels):
            problems.append(
                Problem(source, f"{where}.levels", f"levels must lie within bounds [{lo}, {hi}]")
            )
        if var.grid_points < 2:
            problems.append(Problem(source, f"{where}.grid_points", "must be at least 2"))
    if not spec.variables:
        problems.append(Problem(source, "variables", "needs at least one design variable"))
    if not spec.objectives:
        problems.append(Problem(source, "objectives", "needs at least one objective"))
    for i, c in enumerate(spec.constraints):
        if c.min is None and c.max is None:
            problems.append(Problem(source, f"constraints[{i}]", "give min, max or both"))
        elif c.min is not None and c.max is not None and c.min > c.max:
            problems.append(Problem(source, f"constraints[{i}]", "min exceeds max"))
    if spec.sampler is None and spec.optimiser is None:
        problems.append(Problem(source, "sampler", "give a sampler, an optimiser or both"))
    if spec.sampler is not None and spec.sampler.samples < 1:
        problems.append(Problem(source, "sampler.samples", "must be at least 1"))
    if spec.optimiser is not None:
        if spec.optimiser.population < 2:
            problems.append(Problem(source, "optimiser.population", "must be at least 2"))
        if spec.optimiser.generations < 1:
            problems.append(Problem(source, "optimiser.generations", "must be at least 1"))
    problems += check_evaluation(spec.evaluation, source=source)
    return design, problems


def renamed_fidelity(data: Any, *, source: str) -> list[Problem]:
    """A fidelity spelt the old way (``simulation``, ``model``): refused with its new name."""
    evaluation = data.get("evaluation") if isinstance(data, dict) else None
    value = evaluation.get("fidelity") if isinstance(evaluation, dict) else None
    if isinstance(value, str) and value in RENAMED_FIDELITIES:
        new = RENAMED_FIDELITIES[value]
        reason = f"fidelity {value!r} is now called {new!r}: write fidelity: {new}"
        return [Problem(source, "evaluation.fidelity", reason)]
    return []


def study_from_mapping(
    data: Any, *, source: str, path: Path, overrides: dict | None = None
) -> Study:
    """Load and check a study from plain data; ``overrides`` are CLI key.path=value pairs
    applied to the file's mapping before loading (so they are checked like the file)."""
    if overrides:
        data = apply_overrides(data, overrides, source=source)
    renamed = renamed_fidelity(data, source=source)
    if renamed:
        raise ConfigError(renamed)
    spec = load_mapping(StudyFile, data, source=source)
    base = _base_design(spec, source, path)
    task = _task(spec, source, path)
    base, problems = _check_space(spec, base, source)
    baseline, more = _with_overrides(base, spec.baseline.overrides, source, "baseline.overrides")
    problems += more
    if problems:
        raise ConfigError(problems)
    space = DesignSpace(base, spec.variables)
    return Study(spec=spec, source=source, space=space, task=task, baseline=baseline)


def load_study(path: str | Path, *, overrides: dict | None = None) -> Study:
    """Read a study YAML file; raise ConfigError naming the file, key path and reason."""
    path = Path(path)
    return study_from_mapping(read_yaml(path), source=str(path), path=path, overrides=overrides)


def apply_overrides(data: Any, overrides: dict[str, Any], *, source: str) -> Any:
    """Set ``key.path: value`` pairs inside the study mapping (``--override``)."""
    import copy

    if not isinstance(data, dict):
        return data
    data = copy.deepcopy(data)
    for dotted, value in overrides.items():
        node = data
        parts = dotted.split(".")
        if parts[0] == "overrides" and len(parts) > 1:
            # The study's own overrides are keyed by dotted design paths: keep them whole.
            parts = ["overrides", ".".join(parts[1:])]
        for part in parts[:-1]:
            if not isinstance(node.get(part), dict):
                node[part] = node.get(part, {})
                if not isinstance(node[part], dict):
                    raise ConfigError(
                        [Problem(source, dotted, f"--override: {part} is not a mapping")]
                    )
            node = node[part]
        node[parts[-1]] = value
    return data
