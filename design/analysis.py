"""Analysis studies: a named analysis of the paper's claims, run on one or more designs.

A study file with a top-level ``analysis`` key is an analysis study (studies/paper/):
``armopt run`` runs the named analysis from the registry in optimisation/analyses/ (one
module per analysis, named like it) instead of a sweep or a search.  Plain data and loading only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from design.arm import ArmDesign
from design.loader import ROOT, design_from_mapping
from design.schema import ConfigError, Problem, load_mapping, read_yaml
from design.study import apply_overrides, check_name, load_named_file
from design.task import Task, task_from_mapping


@dataclass(frozen=True, kw_only=True)
class AnalysisCase:
    """One arm the analysis is run on: a design file or preset name and its task."""

    design: str
    task: str


@dataclass(frozen=True, kw_only=True)
class AnalysisFile:
    """An analysis study as written.  ``parameters`` are the analysis's own settings
    (each analysis documents and checks them); ``quick`` ones replace them for the
    reduced version the tests run."""

    name: str
    description: str = ""
    analysis: str
    cases: tuple[AnalysisCase, ...]
    parameters: dict = field(default_factory=dict)
    quick: dict = field(default_factory=dict)
    out_dir: str | None = None  # default docs/findings/<name>


@dataclass(frozen=True)
class Analysis:
    """A loaded analysis study: the resolved designs and tasks."""

    spec: AnalysisFile
    source: str
    arms: tuple[tuple[str, ArmDesign, Task], ...]  # (label, design, task)

    @property
    def out_dir(self) -> Path:
        return (
            Path(self.spec.out_dir)
            if self.spec.out_dir
            else ROOT / "docs" / "findings" / self.spec.name
        )

    def parameters(self, *, quick: bool = False) -> dict:
        """The analysis's parameters, with the quick overrides when ``quick``."""
        return {**self.spec.parameters, **(self.spec.quick if quick else {})}


def is_analysis_file(data: Any) -> bool:
    return isinstance(data, dict) and "analysis" in data


def _arm(case: AnalysisCase, i: int, *, source: str, path: Path) -> tuple[ArmDesign, Task]:
    """Case ``i``'s design and task, every problem reported at ``cases[i].design`` or
    ``cases[i].task`` with the file as the study writes it."""
    problems: list = []
    loaded = []
    for key, value, folder, build in (
        ("design", case.design, "designs", design_from_mapping),
        ("task", case.task, "tasks", task_from_mapping),
    ):
        try:
            loaded.append(
                load_named_file(value, path, folder, build, source=source, key=f"cases[{i}].{key}")
            )
        except ConfigError as exc:
            problems += exc.problems
    if problems:
        raise ConfigError(problems)
    return loaded[0], loaded[1]


def analysis_from_mapping(data: Any, *, source: str, path: Path) -> Analysis:
    spec = load_mapping(AnalysisFile, data, source=source)
    problems = check_name(spec.name, source=source)
    if not spec.cases:
        problems.append(Problem(source, "cases", "needs at least one case (design and task)"))
    arms = []
    for i, case in enumerate(spec.cases):
        try:
            design, task = _arm(case, i, source=source, path=path)
        except ConfigError as exc:
            problems += exc.problems
            continue
        arms.append((Path(case.design).stem, design, task))
    if problems:
        raise ConfigError(problems)
    return Analysis(spec=spec, source=source, arms=tuple(arms))


def load_analysis(path: str | Path, *, overrides: dict | None = None) -> Analysis:
    """Read an analysis study YAML file, with ``--override`` pairs set inside it as a
    study file takes them (design/study.apply_overrides), and checked as the file's own
    keys: a misspelt key is refused with the file and key path."""
    path = Path(path)
    data = read_yaml(path)
    if overrides:
        data = apply_overrides(data, overrides, source=str(path))
    return analysis_from_mapping(data, source=str(path), path=path)
