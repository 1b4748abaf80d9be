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
from design.loader import ROOT, load_design, resolve_shipped
from design.schema import ConfigError, Problem, load_mapping, read_yaml
from design.task import Task, load_task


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


def analysis_from_mapping(data: Any, *, source: str, path: Path) -> Analysis:
    spec = load_mapping(AnalysisFile, data, source=source)
    if not spec.cases:
        raise ConfigError([Problem(source, "cases", "needs at least one case (design and task)")])
    arms = []
    for i, case in enumerate(spec.cases):
        try:
            design = load_design(resolve_shipped(case.design, path, "designs"))
            task = load_task(resolve_shipped(case.task, path, "tasks"))
        except ConfigError as exc:
            raise ConfigError(
                [Problem(source, f"cases[{i}]", str(p)) for p in exc.problems]
            ) from None
        arms.append((Path(case.design).stem, design, task))
    return Analysis(spec=spec, source=source, arms=tuple(arms))


def load_analysis(path: str | Path) -> Analysis:
    path = Path(path)
    return analysis_from_mapping(read_yaml(path), source=str(path), path=path)
