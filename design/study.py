"""Study files: what to vary, what to run, what to optimise (plain data and loading).

A study names a base design (a file, relative to the study file, or inline), fixed
overrides and design variables by dotted path, a task and its evaluation settings,
objectives and constraints by metric name, a sampler and an optimiser.  This
module checks everything it can without the metric registry (which lives in
optimisation/ and checks the metric names before any work starts).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from design.arm import ArmDesign
from design.loader import ROOT, design_from_mapping, resolve_shipped
from design.mass_properties import link_mass_properties, with_link3_inertia_error
from design.schema import (
    ConfigError,
    Problem,
    load_partial,
    parse_yaml,
    read_text,
    read_yaml,
    shown,
    unexplained,
)
from design.settings import (
    MAX_GRAVITY_NODES,
    RENAMED_FIDELITIES,
    STUDY_DEFAULT_ENGINE,
    EvaluationSettings,
    GravityTableSettings,
    check_evaluation,
    gravity_table_nodes,
    key_owners,
    settings_class,
    settings_for,
)
from design.space import (
    LEVEL_SETTINGS,
    DesignSpace,
    Variable,
    check_variable,
    get_field,
    resolve_path,
    set_field,
)
from design.task import Task, task_from_mapping
from design.validation import check_design

#: The most cases one run may ask for: a grid's product of levels, a sampler's samples or
#: the optimiser's population x generations.  A million cases are hours of work even at
#: perfect tracking (`make bench` gives its designs per second), and `finish` reads every
#: row of cases.csv (some 70 values each) into memory, several GB at a million.  A count
#: past it is a typo (grid_points: 1e12) that would only fail after hours: refused up front.
MAX_CASES = 1_000_000
#: NSGA-II's first generation lists all 2^d corners of the design box before drawing from
#: them (optimisation/search/nsga2.py): 2^20 is a million corners, held in memory at once.
MAX_OPTIMISER_VARIABLES = 20
#: A study's name is a folder (results/<name>): letters, digits, _, - and ., not starting
#: with a dot, so never a path, ``..`` or a hidden folder.
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]*")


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
    points of a scrambled ``sobol`` sequence or a ``lhs`` Latin hypercube, seeded; or
    ``sobol_indices``: Saltelli's scheme on ``samples`` (a power of two) base points,
    ``samples * (2 d + 2)`` cases for d variables, from which the first-order and total
    Sobol' indices of each objective are estimated (optimisation/search/sobol_indices.py)."""

    kind: Literal["grid", "sobol", "lhs", "sobol_indices"] = "grid"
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
class Verification:
    """After a search at ``closed_loop`` on the batch engine, which designs to run again
    on the Drake engine (the reference physics): the Pareto ``front``, only its ``knee``,
    or ``none``; with ``front``, at most ``max_designs`` of it (None: all), spread along it
    (optimisation/search/verification.spread_indices: the knee, each objective's best,
    then the design farthest from those chosen), so a long front's check costs a bounded
    number of Drake runs; and the relative difference of an objective above which the
    report says the engines disagree."""

    designs: Literal["front", "knee", "none"] = "front"
    max_designs: int | None = None
    tolerance: float = 0.01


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
    verification: Verification = field(default_factory=Verification)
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


def _not_a_mapping(data: Any) -> str:
    """What a file's top level is, said without quoting the file."""
    if data is None:
        return "it is empty"
    kind = {str: "text", list: "a list"}.get(type(data), type(data).__name__)
    return f"its top level is {kind}, not a mapping"


def load_named_file[T](
    value: str, study_path: Path, folder: str, build: Callable[..., T], *, source: str, key: str
) -> T:
    """The design or task file a study names (``value``, as written: a path relative to the
    study file or a shipped name in studies/<folder>/), built by ``build(data, source=...)``.
    Every problem is reported at the study file's ``key`` with ``value`` as written: the
    resolved path means little to the reader, and the file may not be a design at all."""
    kind = folder.removesuffix("s")  # designs -> design
    if "\0" in value:  # read before the schema's check of strings; pathlib raises on it
        raise ConfigError([Problem(source, key, f"{shown(value)}: a file name holds no NUL byte")])
    path = resolve_shipped(value, study_path, folder)
    if not path.is_file():
        why = "is not a regular file" if path.exists() else "no such file"
        if Path(value).suffix not in (".yaml", ".yml"):  # it may have meant a shipped name
            shipped = ", ".join(sorted(p.stem for p in (ROOT / "studies" / folder).glob("*.yaml")))
            why += f" and no shipped {kind} of that name ({shipped})"
        raise ConfigError([Problem(source, key, f"{value}: {why}")])
    try:
        return _built(build, read_text(path), str(path))
    except ConfigError as exc:
        raise _at_key(exc, source, key, value) from None
    except _NotAMapping as exc:
        reason = f"{value}: not a {kind} file: {_not_a_mapping(exc.data)}"
        raise ConfigError([Problem(source, key, reason)]) from None


class _NotAMapping(Exception):
    """A named file whose top level is not a mapping (``data``: what it is)."""

    def __init__(self, data: Any):
        super().__init__("not a mapping")
        self.data = data


#: The most named files kept built (``_built``).
BUILT_KEPT = 32


@functools.lru_cache(maxsize=BUILT_KEPT)
def _built[T](build: Callable[..., T], text: str, source: str) -> T:
    """``build(data, source=source)`` of the file ``source`` whose text is ``text``, kept by
    the three: one design or task file is named by many studies and analysis cases loaded
    in one process, and what it builds is frozen.  Only a build that
    succeeded is kept; a file's problems are found again each time it is read."""
    data = parse_yaml(text, source=source)
    if not isinstance(data, dict):
        raise _NotAMapping(data)
    return build(data, source=source)


def _at_key(exc: ConfigError, source: str, key: str, value: str) -> ConfigError:
    """The problems of the file ``value`` names, moved to the study file's ``key``."""
    moved = []
    for p in exc.problems:
        inner = f"{p.path}: " if p.path else ""
        moved.append(Problem(source, key, f"{value}: {inner}{p.reason}"))
    return ConfigError(moved)


def _base_design(spec: StudyFile, source: str, path: Path) -> ArmDesign:
    if isinstance(spec.base_design, dict):
        return design_from_mapping(spec.base_design, source=source, path="base_design")
    if isinstance(spec.base_design, str):
        return load_named_file(
            spec.base_design, path, "designs", design_from_mapping, source=source, key="base_design"
        )
    raise ConfigError([Problem(source, "base_design", "must be a design file path or a mapping")])


def _task(spec: StudyFile, source: str, path: Path) -> Task:
    if isinstance(spec.task, dict):
        return task_from_mapping(spec.task, source=source, path="task")
    if isinstance(spec.task, str):
        return load_named_file(
            spec.task, path, "tasks", task_from_mapping, source=source, key="task"
        )
    raise ConfigError(
        [Problem(source, "task", "must be a task file, a shipped task name or a mapping")]
    )


def check_name(name: str, *, source: str, key: str = "name") -> list[Problem]:
    """A study's name becomes a folder (results/<name>, docs/findings/<name>): a plain file
    name, so that no name (``../../x``, ``a/b``, ``..``) writes outside that folder."""
    if NAME_PATTERN.fullmatch(name):
        return []
    reason = (
        f"must be a plain file name: letters, digits, _, - and ., not starting with . "
        f"(got {name!r}); it names the results folder"
    )
    return [Problem(source, key, reason)]


def _override_reason(base: ArmDesign, key: str, value: Any) -> str | None:
    """Why ``value`` cannot be set at the dotted design path ``key`` (None: it can)."""
    reason = resolve_path(base, key)
    if reason:
        return reason
    if isinstance(value, bool) or not isinstance(value, int | float):
        return f"must be a number (got {shown(value)})"
    try:
        finite = math.isfinite(value)
    except OverflowError:  # an integer past the largest float (10**400)
        finite = False
    if not finite:
        return f"must be a finite number (got {shown(value)})"
    return None


def _set_override(design: ArmDesign, key: str, value: float) -> tuple[ArmDesign, str | None]:
    """``design`` with ``key`` set, or the unchanged design and why it cannot be."""
    try:
        changed = set_field(design, key, value)
        result = get_field(changed, key)
    except ArithmeticError as exc:  # a link mass set after its density became 0, ...
        return design, f"cannot be applied: {exc}"
    if not math.isfinite(result):  # a link mass of 1e308 scales the density past a float
        return design, f"gives a design whose {key} is not finite ({result!r})"
    return changed, None


def _culprit(design_path: str, keys: list[str]) -> str | None:
    """The override that a design problem at ``design_path`` comes from: the one sharing the
    longest dotted prefix with it (``link3.mass_kg`` for ``link3.material.density_kg_per_m3``)."""

    def shared(key: str) -> int:
        n = 0
        for a, b in zip(key.split("."), design_path.split(".")):
            if a != b:
                break
            n += 1
        return n

    best = max(keys, key=shared, default=None)
    return best if best is not None and shared(best) > 0 else None


def _design_problems(
    after: ArmDesign, keys: list[str], old: set[tuple[str, str]], *, source: str, where: str
) -> list[Problem]:
    """The physical checks on the overridden design (design.validation), each problem at the
    override it comes from; problems the design before had (``old``: ``_known``) are not
    repeated."""
    out = []
    for p in check_design(after, source=source):
        if (p.path, p.reason) in old:
            continue
        key = _culprit(p.path, keys)
        reason = p.reason if key == p.path else f"makes {p.path} invalid: {p.reason}"
        out.append(Problem(source, _at(where, key) if key else where, reason))
    return out


def _at(where: str, key: str) -> str:
    """The key path of ``key`` under ``where`` (``key`` itself at the top level)."""
    return f"{where}.{key}" if where else key


def with_overrides(
    base: ArmDesign, overrides: dict[str, float], *, source: str, where: str = ""
) -> ArmDesign:
    """``base`` with each dotted design path set to its number, checked as a study's
    ``overrides`` are (the path, the value, the design it gives); ConfigError naming
    ``source`` and the key under ``where`` otherwise."""
    design, problems = _with_overrides(base, overrides, source, where)
    if problems:
        raise ConfigError(problems)
    return design


def _known(design: ArmDesign, source: str) -> set[tuple[str, str]]:
    """The (key path, reason) of each problem ``design`` has, which an override of it does
    not repeat."""
    return {(p.path, p.reason) for p in check_design(design, source=source)}


def _with_overrides(
    base: ArmDesign,
    overrides: Any,
    source: str,
    where: str,
    known: set[tuple[str, str]] | None = None,
) -> tuple[ArmDesign, list[Problem]]:
    """``base`` with dotted-path numbers set, and the problems of the paths, the values and
    the design they give (refused here, not as a failed row in every case).  ``known``:
    ``_known(base, source)`` when the caller has it already (the box checks one design at
    each of its points)."""
    if not isinstance(overrides, dict):
        return base, [Problem(source, where, "must be a mapping of dotted paths to numbers")]
    problems: list[Problem] = []
    design = base
    for key, value in overrides.items():
        key = str(key)
        reason = _override_reason(base, key, value)
        if reason is None:
            design, reason = _set_override(design, key, float(value))
        if reason:
            problems.append(Problem(source, _at(where, key), reason))
    if not problems:  # a design check of half-applied overrides would blame the wrong key
        keys = [str(k) for k in overrides]
        old = _known(base, source) if known is None else known
        problems = _design_problems(design, keys, old, source=source, where=where)
    return design, problems


def _check_variables(spec: StudyFile, base: ArmDesign, source: str) -> list[Problem]:
    """Each variable on its own, each path once, at least one variable."""
    problems = []
    seen = set()
    for i, var in enumerate(spec.variables):
        where = f"variables[{i}]"
        problems += check_variable(var, base, source=source, where=where, max_levels=MAX_CASES)
        if var.path in seen:
            problems.append(Problem(source, f"{where}.path", f"{var.path} is listed twice"))
        seen.add(var.path)
        chosen = getattr(spec.evaluation, var.setting or "", None)
        if var.choices and var.setting in LEVEL_SETTINGS and chosen not in var.choices:
            # The baseline case runs the study's own setting: it must be one of the levels.
            reason = (
                f"{chosen!r} must be one of {where}.choices (the baseline case runs it): "
                f"{', '.join(var.choices)}"
            )
            problems.append(Problem(source, f"evaluation.{var.setting}", reason))
    if not spec.variables:
        problems.append(Problem(source, "variables", "needs at least one design variable"))
    return problems


def _check_goals(spec: StudyFile, source: str) -> list[Problem]:
    """Objectives and constraints: at least one objective, each metric once in each list
    (a second constraint on a metric would replace the first's margin column)."""
    problems = []
    if not spec.objectives:
        problems.append(Problem(source, "objectives", "needs at least one objective"))
    first: dict[str, int] = {}
    for i, o in enumerate(spec.objectives):
        if o.metric in first:
            reason = f"{o.metric} is already objectives[{first[o.metric]}]: list each metric once"
            problems.append(Problem(source, f"objectives[{i}].metric", reason))
        first.setdefault(o.metric, i)
    first = {}
    for i, c in enumerate(spec.constraints):
        if c.min is None and c.max is None:
            problems.append(Problem(source, f"constraints[{i}]", "give min, max or both"))
        elif c.min is not None and c.max is not None and c.min > c.max:
            problems.append(Problem(source, f"constraints[{i}]", "min exceeds max"))
        if c.metric in first:
            reason = (
                f"{c.metric} is already constrained by constraints[{first[c.metric]}]: "
                "give min and max in one constraint"
            )
            problems.append(Problem(source, f"constraints[{i}].metric", reason))
        first.setdefault(c.metric, i)
    return problems


def _too_many(count: int, what: str) -> str:
    """The reason for a product of sizes (``what``) past MAX_CASES."""
    return f"{what} gives {count:,} cases; a run may have at most {MAX_CASES:,}"


def _at_most(count: int) -> str:
    """The reason for a single size past MAX_CASES."""
    return f"must be at most {MAX_CASES:,} (got {count:,}): more cases than a run may have"


def _check_sampler(spec: StudyFile, source: str) -> list[Problem]:
    """The sweep's size and seed."""
    sampler, problems = spec.sampler, []
    if sampler is None:
        return []
    if sampler.samples < 1:
        problems.append(Problem(source, "sampler.samples", "must be at least 1"))
    if sampler.seed < 0:
        problems.append(
            Problem(source, "sampler.seed", f"must not be negative (got {sampler.seed})")
        )
    if sampler.kind == "sobol_indices":
        return problems + _check_saltelli(spec, source) + _sobol_minimum(spec, source)
    if sampler.kind != "grid":
        if sampler.samples > MAX_CASES:
            problems.append(Problem(source, "sampler.samples", _at_most(sampler.samples)))
        return problems
    counts = grid_levels(spec)
    cases = math.prod(counts)
    # A single variable's grid_points past the limit is reported at that variable.
    if cases > MAX_CASES and max(counts, default=0) <= MAX_CASES:
        levels = " x ".join(f"{n:,}" for n in counts)
        problems.append(
            Problem(source, "sampler", _too_many(cases, f"the grid of {levels} levels"))
        )
    return problems


def grid_levels(spec: StudyFile) -> list[int]:
    """Each variable's levels in a full-factorial grid: its choices, levels or grid_points."""
    return [
        len(v.choices)
        if v.choices is not None
        else len(v.levels)
        if v.levels is not None
        else v.grid_points
        for v in spec.variables
    ]


def sweep_case_count(spec: StudyFile) -> int:
    """The cases of the study's sampler (0 without one)."""
    sampler = spec.sampler
    if sampler is None:
        return 0
    if sampler.kind == "grid":
        return math.prod(grid_levels(spec))
    if sampler.kind == "sobol_indices":
        return saltelli_cases(sampler.samples, len(spec.variables))
    return sampler.samples


def saltelli_cases(samples: int, variables: int) -> int:
    """The cases of Saltelli's scheme with second-order terms: N (2 d + 2) for N base
    points and d variables (SALib.sample.sobol)."""
    return samples * (2 * variables + 2)


def _check_saltelli(spec: StudyFile, source: str) -> list[Problem]:
    """``sobol_indices``: a power-of-two base sample (the balance of the Sobol' sequence
    Saltelli's estimator relies on holds only for powers of two; SALib warns otherwise)
    of continuous variables (the indices apportion the variance of a uniform box: a
    variable restricted to levels has no such box), and at most MAX_CASES cases."""
    problems = []
    n = spec.sampler.samples
    if n >= 1 and n & (n - 1):
        lower, upper = 1 << (n.bit_length() - 1), 1 << n.bit_length()
        reason = (
            f"must be a power of two for sobol_indices (got {n}; e.g. {lower} or {upper}): "
            "Saltelli's estimator relies on the balance of a power-of-two Sobol' sample"
        )
        problems.append(Problem(source, "sampler.samples", reason))
    for i, var in enumerate(spec.variables):
        for key in ("levels", "choices"):
            if getattr(var, key) is not None:
                reason = (
                    "sobol_indices needs continuous variables (sampled uniformly within "
                    f"their bounds): leave {key} out, or use sampler kind grid"
                )
                problems.append(Problem(source, f"variables[{i}].{key}", reason))
    cases = saltelli_cases(n, len(spec.variables))
    if n >= 1 and cases > MAX_CASES:
        what = f"sobol_indices with {n:,} samples x (2 x {len(spec.variables)} + 2)"
        problems.append(Problem(source, "sampler.samples", _too_many(cases, what)))
    return problems


#: The fewest base points a ``sobol_indices`` sample may have.  SALib's 95 % intervals are
#: bootstrap resamples of the N base points: at N = 1 every resample is the one point (an
#: interval of 0), at N = 2 there are a handful of distinct resamples, and up to N = 32 the
#: intervals cover the closed-form indices less often than they claim.  Measured over 200
#: seeds (S1 / ST coverage): Ishigami's function 88 / 94 % at 32 and 95 / 97 % at 64,
#: Sobol's G function (a = 0, 1, 4.5, 9) 97 / 93 % at 32 and 99 / 95 % at 64.  So 64, the
#: first power of two at which both hold their 95 %.
SOBOL_MIN_SAMPLES = 64


def _sobol_minimum(spec: StudyFile, source: str) -> list[Problem]:
    """A ``sobol_indices`` sample of fewer than SOBOL_MIN_SAMPLES base points, refused with
    the cases the minimum would cost (the intervals of a smaller one are not 95 % ones)."""
    n = spec.sampler.samples
    if not 1 <= n < SOBOL_MIN_SAMPLES:  # below 1 is the general check's to report
        return []
    cases = saltelli_cases(SOBOL_MIN_SAMPLES, len(spec.variables))
    reason = (
        f"must be at least {SOBOL_MIN_SAMPLES} for sobol_indices (got {n}): SALib's 95 % "
        f"bootstrap intervals need that many base points to hold their level "
        f"({SOBOL_MIN_SAMPLES} samples are {cases:,} cases here)"
    )
    return [Problem(source, "sampler.samples", reason)]


def _check_optimiser(spec: StudyFile, source: str) -> list[Problem]:
    """The search's size and seed, and a design box whose corners can be enumerated."""
    opt, problems = spec.optimiser, []
    if opt is None:
        return []
    if opt.population < 2:
        problems.append(Problem(source, "optimiser.population", "must be at least 2"))
    elif opt.population > MAX_CASES:
        problems.append(Problem(source, "optimiser.population", _at_most(opt.population)))
    if opt.generations < 1:
        problems.append(Problem(source, "optimiser.generations", "must be at least 1"))
    cases = opt.population * opt.generations
    if opt.population <= MAX_CASES and cases > MAX_CASES:
        what = f"population {opt.population:,} x generations {opt.generations:,}"
        problems.append(Problem(source, "optimiser", _too_many(cases, what)))
    if opt.seed < 0:
        problems.append(Problem(source, "optimiser.seed", f"must not be negative (got {opt.seed})"))
    if len(spec.variables) > MAX_OPTIMISER_VARIABLES:
        reason = (
            f"the optimiser takes at most {MAX_OPTIMISER_VARIABLES} variables (got "
            f"{len(spec.variables)}): its first generation draws from the 2^d corners of the "
            "design box; use a sampler for more"
        )
        problems.append(Problem(source, "variables", reason))
    return problems


def _check_space(spec: StudyFile, base: ArmDesign, source: str) -> tuple[ArmDesign, list[Problem]]:
    design, problems = _with_overrides(base, spec.overrides, source, "overrides")
    problems += check_name(spec.name, source=source)
    variable_problems = _check_variables(spec, base, source)
    problems += variable_problems
    if not problems:  # the box is only known once its paths, bounds and overrides are
        problems += _check_box(spec, design, source)
    problems += _check_goals(spec, source)
    if spec.sampler is None and spec.optimiser is None:
        problems.append(Problem(source, "sampler", "give a sampler, an optimiser or both"))
    problems += _check_sampler(spec, source)
    problems += _check_optimiser(spec, source)
    problems += check_evaluation(spec.evaluation, source=source)
    problems += _check_plant_errors(spec, design, source)
    if not spec.verification.tolerance > 0:
        reason = f"must be positive (got {spec.verification.tolerance!r})"
        problems.append(Problem(source, "verification.tolerance", reason))
    cap = spec.verification.max_designs
    if cap is not None and cap < 1:
        reason = f"must be a whole number of at least 1, or null for the whole front (got {cap!r})"
        problems.append(Problem(source, "verification.max_designs", reason))
    return design, problems


#: The box's corners are checked as designs while there are at most this many (six design
#: variables); with more, each variable's two bounds alone (the others at the base design).
MAX_CHECKED_CORNERS = 64


def _box_points(spec: StudyFile) -> list[dict[str, float]]:
    """Design paths -> values where the box is checked: each design variable's lower and
    upper bound alone, then every corner while there are at most MAX_CHECKED_CORNERS (where
    fields interact: a link's length and its centroid, a drive's speed and no-load speed)."""
    box = [v for v in spec.variables if v.choices is None]
    points = [{v.path: x} for v in box for x in v.span]
    if len(box) > 1 and 2 ** len(box) <= MAX_CHECKED_CORNERS:
        points += [
            {v.path: x for v, x in zip(box, corner)}
            for corner in itertools.product(*(v.span for v in box))
        ]
    return points


def _point_text(point: dict[str, float]) -> str:
    return ", ".join(f"{path} = {value:g}" for path, value in point.items())


def _box_designs(
    spec: StudyFile, design: ArmDesign, source: str
) -> tuple[list[tuple[str, ArmDesign]], list[Problem]]:
    """The designs at the box's checked points, each with where it is ("the base design",
    "link3.mass_kg = 5"), and the problems of the points no arm can have, at the variable
    they come from: the same physical checks an override gets, so that no bound makes
    every case there a failed row.  A corner is checked only when every bound alone passed."""
    index = {v.path: i for i, v in enumerate(spec.variables)}
    designs, problems = [("the base design", design)], []
    known = _known(design, source)
    for point in _box_points(spec):
        if problems and len(point) > 1:
            break
        at, found = _with_overrides(design, point, source, "variables", known)
        for p in found:
            key = p.path.removeprefix("variables.")
            where = f"variables[{index[key]}].bounds" if key in index else "variables"
            reason = f"at {_point_text(point)} the design is invalid: {p.reason}"
            problems.append(Problem(source, where, reason))
        if not found:
            designs.append((_point_text(point), at))
    return designs, problems


def _check_box(spec: StudyFile, design: ArmDesign, source: str) -> list[Problem]:
    """The design box (design/study.py's physical checks at its bounds and corners), and
    the evaluation settings that need a design: the controller's belief of link 3 and its
    gravity table, at each of those designs."""
    designs, problems = _box_designs(spec, design, source)
    c = spec.evaluation.controller_settings
    key = "evaluation.controller_settings"
    for check, name in (
        (_inertia_error_reason, "link3_inertia_error"),
        (_gravity_table_reason, "gravity_resolution_rad"),
    ):
        for where, arm in designs:
            reason = check(arm, c)
            if reason:
                problems.append(Problem(source, f"{key}.{name}", f"{reason} (at {where})"))
                break
    return problems


def _inertia_error_reason(design: ArmDesign, c) -> str | None:
    """Why the controller's belief of link 3 ((1 + link3_inertia_error) times its inertia)
    is a body no arm has (Drake refuses to build its model), or None."""
    e = c.link3_inertia_error
    if e == 0.0 or not e > -1:  # check_evaluation reports e <= -1
        return None
    found = check_design(with_link3_inertia_error(design, e), source="")
    if not found:
        return None
    mp = link_mass_properties(design.link3)
    mc2 = mp.mass_kg * mp.centroid_m**2
    transverse = 2 * mp.inertia_kg_m2 - mp.axial_inertia_kg_m2  # > 0 for a valid link
    least = max(mc2 / mp.inertia_kg_m2, 2 * mc2 / transverse if transverse > 0 else 0.0)
    return (
        f"{e:g} gives the controller a link 3 no body has ({found[0].path}: {found[0].reason}): "
        f"must be at least {least - 1:.6g} for this link (I >= m c^2 about the elbow)"
    )


def _gravity_table_reason(design: ArmDesign, c) -> str | None:
    """Why the gravity table at ``gravity_resolution_rad`` over the shoulder and elbow
    ranges would be too large (more than MAX_GRAVITY_NODES nodes), or None."""
    if not isinstance(c, GravityTableSettings):  # computed torque: no table of its own
        return None
    res = c.gravity_resolution_rad
    if not res > 0:  # check_evaluation reports it
        return None
    spans = [
        d.position_max_rad - d.position_min_rad
        for d in (design.drives.shoulder, design.drives.elbow)
    ]
    nodes = [gravity_table_nodes(span, res) for span in spans]
    if nodes[0] * nodes[1] <= MAX_GRAVITY_NODES:
        return None
    finest = math.sqrt(spans[0] * spans[1] / MAX_GRAVITY_NODES)
    return (
        f"{res:g} rad gives a gravity table of {nodes[0]:,} x {nodes[1]:,} nodes over the "
        f"shoulder and elbow ranges; at most {MAX_GRAVITY_NODES:,} (16 MiB of torques a "
        f"design): use at least about {finest:.3g} rad"
    )


def _check_plant_errors(spec: StudyFile, base: ArmDesign, source: str) -> list[Problem]:
    """Each plant error's paths name numeric design fields, and the arm it gives the base
    design (overrides applied) passes the physical checks: refused before any case runs."""
    from design.space import plant_error_values

    problems = []
    for i, error in enumerate(spec.evaluation.plant_errors):
        where = f"evaluation.plant_errors[{i}]"
        bad = [
            Problem(source, f"{where}.{kind}.{key}", reason)
            for kind in ("scale", "set")
            for key in getattr(error, kind)
            if (reason := resolve_path(base, key))
        ]
        if bad:
            problems += bad
            continue
        try:
            values = plant_error_values(base, error)
        except ArithmeticError as exc:
            problems.append(Problem(source, where, f"cannot be applied: {exc}"))
            continue
        kinds = {key: "scale" if key in error.scale else "set" for key in values}
        _, found = _with_overrides(base, values, source, where)
        for p in found:  # name the error's own key (scale.x or set.x)
            key = p.path.removeprefix(f"{where}.")
            kind = kinds.get(key)
            problems.append(Problem(source, f"{where}.{kind}.{key}" if kind else p.path, p.reason))
    return problems


def renamed_fidelity(data: Any, *, source: str) -> list[Problem]:
    """A fidelity spelt the old way (``simulation``, ``model``): refused with its new name."""
    evaluation = data.get("evaluation") if isinstance(data, dict) else None
    value = evaluation.get("fidelity") if isinstance(evaluation, dict) else None
    if isinstance(value, str) and value in RENAMED_FIDELITIES:
        new = RENAMED_FIDELITIES[value]
        reason = f"fidelity {value!r} is now called {new!r}: write fidelity: {new}"
        return [Problem(source, "evaluation.fidelity", reason)]
    return []


def with_default_engine(data: Any) -> Any:
    """The study mapping with ``evaluation.engine`` set to the studies' default (batch)
    when it names none (``EvaluationSettings``' own default, drake, is for code that builds
    settings itself; ``armopt.evaluate``'s keywords come through here, as a study's block).
    Anything not a mapping is left for the typed load to report."""
    if not isinstance(data, dict):
        return data
    evaluation = data.get("evaluation", {})
    if not isinstance(evaluation, dict) or "engine" in evaluation:
        return data
    return {**data, "evaluation": {**evaluation, "engine": STUDY_DEFAULT_ENGINE}}


def _controller_choices(data: dict) -> list[str]:
    """The controllers a level variable over ``evaluation.controller`` chooses (as named)."""
    variables = data.get("variables")
    out: list[str] = []
    for var in variables if isinstance(variables, list) else ():
        choices = var.get("choices") if isinstance(var, dict) else None
        if var.get("path") == "evaluation.controller" and isinstance(choices, list):
            out += [c for c in choices if isinstance(c, str) and c not in out]
    return out


def split_law_keys(data: Any, *, source: str) -> tuple[Any, dict[str, dict], list[Problem]]:
    """Under a level variable over ``evaluation.controller``: the study mapping with
    ``evaluation.controller_settings`` holding the keys of the study's own controller (and
    keys no law has, for the typed load to report); the keys that only the other chosen
    laws have, by law; and a problem for a key of a law no choice runs.  Each choice is
    then run with its own keys only (``DesignSpace.settings``).  Without such a variable the
    mapping is left whole: the typed load names the law of another law's key."""
    evaluation = data.get("evaluation") if isinstance(data, dict) else None
    raw = evaluation.get("controller_settings") if isinstance(evaluation, dict) else None
    laws = _controller_choices(data) if isinstance(raw, dict) else []
    if not laws:
        return data, {}, []
    default = EvaluationSettings.__dataclass_fields__["controller"].default
    own = evaluation.get("controller", default)
    own_fields = {f.name for f in dataclasses.fields(settings_class(str(own)))}
    kept, others, problems = {}, {}, []
    for key, value in raw.items():
        owners = key_owners(str(key))
        users = [law for law in laws if law in owners]
        if key in own_fields or not owners:
            kept[key] = value
        elif users:
            for law in users:
                others.setdefault(law, {})[key] = value
        else:
            reason = (
                f"belongs to {' and '.join(owners)}'s settings, and no controller this study "
                f"runs ({', '.join(laws)}) reads it: remove it (or add {owners[0]} to the "
                "choices of evaluation.controller)"
            )
            problems.append(Problem(source, f"evaluation.controller_settings.{key}", reason))
    data = {**data, "evaluation": {**evaluation, "controller_settings": kept}}
    return data, others, problems


def _law_keys(
    spec: StudyFile, others: dict[str, dict], source: str
) -> tuple[dict[str, dict], list[Problem]]:
    """Each other chosen law's own keys (``split_law_keys``) typed and checked as its
    settings: the values, by law, and their problems."""
    key = "evaluation.controller_settings"
    out, problems = {}, []
    for law, raw in others.items():
        loaded, found = load_partial(settings_class(law), raw, source=source, path=key)
        own = {k: getattr(loaded, k) for k in raw} if loaded is not None else {}
        settings = settings_for(law, spec.evaluation.controller_settings, **own)
        run = dataclasses.replace(spec.evaluation, controller=law, controller_settings=settings)
        found += check_evaluation(run, source=source)
        problems += [p for p in found if p not in problems]
        out[law] = own
    return out, problems


#: A check of a study's spec that a higher layer adds (metric and controller names live in
#: ``optimisation``): it returns the problems it finds, and they are reported with the rest.
SpecCheck = Callable[[StudyFile, str], list[Problem]]


def _problems_of[T](build: Callable[[], T]) -> tuple[T | None, list[Problem]]:
    """``build()``'s value, or None and the problems of the ConfigError it raised."""
    try:
        return build(), []
    except ConfigError as exc:
        return None, exc.problems


def study_from_mapping(
    data: Any,
    *,
    source: str,
    path: Path,
    overrides: dict | None = None,
    checks: tuple[SpecCheck, ...] = (),
) -> Study:
    """Load and check a study from plain data; ``overrides`` are CLI key.path=value pairs
    applied to the file's mapping before loading (so they are checked like the file).

    One pass: the typed load is lenient (an unknown or mistyped key does not stop the checks
    of what did load), and every problem of the file, ``checks``' too, is raised together."""
    if overrides:
        data = apply_overrides(data, overrides, source=source)
    renamed = renamed_fidelity(data, source=source)
    if renamed:
        raise ConfigError(renamed)
    data = with_default_engine(data)
    data, others, refused = split_law_keys(data, source=source)
    spec, problems = load_partial(StudyFile, data, source=source)
    problems = refused + problems
    if spec is None:
        raise ConfigError(problems)
    law_keys, found = _law_keys(spec, others, source)
    problems += unexplained(problems, found)
    base, found = _problems_of(lambda: _base_design(spec, source, path))
    task, more = _problems_of(lambda: _task(spec, source, path))
    found += more
    for check in checks:
        found += check(spec, source)
    problems += unexplained(problems, found)
    if base is None:
        raise ConfigError(problems)
    base, found = _check_space(spec, base, source)
    baseline, more = _with_overrides(base, spec.baseline.overrides, source, "baseline.overrides")
    problems += unexplained(problems, found + more)
    if problems or task is None:
        raise ConfigError(problems)
    space = DesignSpace(base, spec.variables, law_keys)
    return Study(spec=spec, source=source, space=space, task=task, baseline=baseline)


def load_study(
    path: str | Path, *, overrides: dict | None = None, checks: tuple[SpecCheck, ...] = ()
) -> Study:
    """Read a study YAML file; raise ConfigError naming the file, key path and reason of
    every problem it has (``checks``: the higher layers' checks of the spec, reported with
    the file's own)."""
    path = Path(path)
    data = read_yaml(path)
    return study_from_mapping(data, source=str(path), path=path, overrides=overrides, checks=checks)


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


def study_warnings(study: Study) -> list[Problem]:
    """What a study allows that is possible but unusual enough to say before it runs (the
    run goes on): a counterweight further behind the elbow than link 3 is long, a boom
    longer than the forearm it balances (the upper bound of counterweight.distance_m)."""
    l3 = study.space.base.link3.length_m
    out = []
    for i, var in enumerate(study.space.variables):
        if var.path == "counterweight.distance_m" and var.bounds and var.bounds[1] > l3:
            reason = (
                f"the upper bound {var.bounds[1]:g} m puts the counterweight "
                f"{var.bounds[1] / l3:.1f} x link 3's length ({l3:g} m) behind the elbow: "
                "a boom longer than the forearm it balances"
            )
            out.append(Problem(study.source, f"variables[{i}].bounds", reason))
    return out
