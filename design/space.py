"""The design space: design fields by dotted path, their bounds, and vector <-> design.

A variable names any numeric field of ``ArmDesign`` by its dotted path
(``counterweight.mass_kg``, ``link2.length_m``, ``drives.elbow.torque_limit_N_m``).
Setting a link's ``mass_kg`` follows the physical scaling rule of
``design.with_link_mass`` (uniform density change), so it works for tube links
too and keeps every inertia valid.

A level variable names an evaluation setting chosen by name (``evaluation.controller``,
``evaluation.schedule``, ``evaluation.profile``) with its ``choices``.  In the case vector
and in cases.csv it is the index of the choice (0, 1, ...), so samplers, the optimiser and
the tables treat it as one more discrete variable; ``DesignSpace.settings`` turns it into
the case's ``EvaluationSettings``.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from dataclasses import dataclass
from typing import Any

import numpy as np

from design.arm import ArmDesign
from design.mass_properties import with_link_mass
from design.schema import Problem, type_hints
from design.settings import EvaluationSettings, repeated, settings_for

#: Evaluation settings a level variable may choose (``evaluation.<name>``).
LEVEL_SETTINGS = ("controller", "schedule", "profile")


@functools.cache
def _field_names(cls: type) -> frozenset[str]:
    """A dataclass's field names, kept per class (every override and variable path of a
    study is resolved through them)."""
    return frozenset(f.name for f in dataclasses.fields(cls))


def _field_type(cls: Any, name: str) -> Any:
    return type_hints(cls)[name]


def _numeric(tp: Any) -> bool:
    if tp is float:
        return True
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return float in typing.get_args(tp)
    return False


def resolve_path(design: ArmDesign, path: str) -> str | None:
    """None when ``path`` names a numeric field of ``design``, else the reason it does not."""
    node: Any = design
    parts = path.split(".")
    for i, part in enumerate(parts):
        if not dataclasses.is_dataclass(node) or part not in _field_names(type(node)):
            where = ".".join(parts[:i]) or "the design"
            return f"{where} has no field {part!r}"
        if i == len(parts) - 1:
            if not _numeric(_field_type(type(node), part)):
                return f"{path} is not a number"
            if path in ("link2.mass_kg", "link3.mass_kg"):
                return None
            if getattr(node, part) is None:
                return f"{path} is not set in the base design (derived from its section)"
            return None
        node = getattr(node, part)
        if node is None:
            return f"{'.'.join(parts[: i + 1])} is not set in the base design"
    return None


def get_field(design: ArmDesign, path: str) -> float:
    """The value at ``path``; link masses are the derived mass for tube links."""
    return float(field_value(design, path))


def field_value(design: ArmDesign, path: str) -> Any:
    """``get_field`` without its float(): a field that carries derivatives (an AutoDiffXd of
    optimisation/sensitivity.py) keeps them."""
    if path in ("link2.mass_kg", "link3.mass_kg"):
        from design.mass_properties import link_mass_properties

        return link_mass_properties(getattr(design, path.split(".")[0])).mass_kg
    node: Any = design
    for part in path.split("."):
        node = getattr(node, part)
    return node


def set_field(design: ArmDesign, path: str, value: float) -> ArmDesign:
    """A copy of ``design`` with ``path`` set to ``value`` (frozen dataclasses all the way)."""
    if path in ("link2.mass_kg", "link3.mass_kg"):
        name = path.split(".")[0]
        return dataclasses.replace(
            design, **{name: with_link_mass(getattr(design, name), float(value))}
        )

    def rec(node: Any, parts: list[str]) -> Any:
        if len(parts) == 1:
            return dataclasses.replace(node, **{parts[0]: float(value)})
        return dataclasses.replace(node, **{parts[0]: rec(getattr(node, parts[0]), parts[1:])})

    return rec(design, path.split("."))


@dataclass(frozen=True, kw_only=True)
class Variable:
    """One study variable: a dotted design path with bounds and optional discrete levels,
    or an evaluation setting (``evaluation.controller``) with its named ``choices``."""

    path: str
    bounds: tuple[float, float] | None = None  # required for a design field
    levels: tuple[float, ...] | None = None  # explicit values (grid sampler and discrete search)
    grid_points: int = 5  # levels of the full-factorial grid when ``levels`` is not given
    choices: tuple[str, ...] | None = None  # a level variable's names, in index order

    @property
    def name(self) -> str:
        """The CSV column name: the dotted path with dots as underscores (it ends in its unit;
        a level variable's column holds the index of its choice)."""
        return self.path.replace(".", "_")

    @property
    def setting(self) -> str | None:
        """The evaluation setting a level variable chooses (``controller``), else None."""
        return self.path.removeprefix("evaluation.") if self.choices is not None else None

    @property
    def span(self) -> tuple[float, float]:
        """The range of the variable's vector entry: its bounds, or 0 to the last choice."""
        if self.choices is not None:
            return (0.0, float(len(self.choices) - 1))
        assert self.bounds is not None  # check_variable refuses a design field without them
        return self.bounds

    def grid(self) -> np.ndarray:
        if self.choices is not None:
            return np.arange(len(self.choices), dtype=float)
        if self.levels is not None:
            return np.array(self.levels, dtype=float)
        return np.linspace(*self.span, self.grid_points)

    def snap(self, x: float) -> float:
        """The nearest allowed value: a choice's index, a level when levels are given, else x
        clipped to the bounds."""
        if self.choices is not None:
            return float(np.clip(np.rint(x), *self.span))
        if self.levels is not None:
            levels = np.array(self.levels)
            return float(levels[np.argmin(np.abs(levels - x))])
        return float(np.clip(x, *self.span))

    def choice(self, x: float) -> str:
        """A level variable's choice at vector entry ``x``."""
        assert self.choices is not None
        return self.choices[int(self.snap(x))]

    def label(self, x: float) -> str:
        """The value as people read it: the choice's name, or the number."""
        return self.choice(x) if self.choices is not None else f"{x:g}"


def plant_error_values(design: ArmDesign, error) -> dict[str, float]:
    """The field values a ``design.settings.PlantError`` gives ``design``: each ``scale``
    path's value times its factor, each ``set`` path's value as given (a scaled field that
    carries derivatives keeps them: d(k x) = k dx)."""
    out = {path: field_value(design, path) * float(k) for path, k in error.scale.items()}
    out.update({path: float(v) for path, v in error.set.items()})
    return out


def with_plant_error(design: ArmDesign, error) -> ArmDesign:
    """``design`` as the simulated arm of ``error`` (a ``PlantError``): its paths set in
    turn (a link mass by ``set_field``'s density rule, so its inertia scales with it)."""
    for path, value in plant_error_values(design, error).items():
        design = set_field(design, path, value)
    return design


def check_variable(
    var: Variable, base: ArmDesign, *, source: str, where: str, max_levels: int
) -> list[Problem]:
    """A variable's path names a numeric field of ``base``, its bounds are ordered, its levels
    (when given) are at least one and lie within them, and its grid has 2 to ``max_levels``
    points (a grid beyond that is a typo no run could finish)."""
    if var.choices is not None or var.path.startswith("evaluation."):
        return _check_level_variable(var, source=source, where=where)
    out: list[Problem] = []
    reason = resolve_path(base, var.path)
    if reason:
        out.append(Problem(source, f"{where}.path", reason))
    if var.bounds is None:
        return [*out, Problem(source, f"{where}.bounds", "a design variable needs [lower, upper]")]
    lo, hi = var.bounds
    if not lo < hi:
        out.append(Problem(source, f"{where}.bounds", f"lower bound {lo} must be below upper {hi}"))
    if var.levels is not None and not var.levels:
        reason = "needs at least one level (or leave levels out to use grid_points)"
        out.append(Problem(source, f"{where}.levels", reason))
    elif var.levels is not None and any(not lo <= x <= hi for x in var.levels):
        reason = f"levels must lie within bounds [{lo}, {hi}]"
        out.append(Problem(source, f"{where}.levels", reason))
    elif var.levels is not None and (twice := repeated(var.levels)):
        reason = f"lists {twice} more than once: a level twice runs the same cases twice"
        out.append(Problem(source, f"{where}.levels", reason))
    if var.grid_points < 2:
        out.append(Problem(source, f"{where}.grid_points", "must be at least 2"))
    elif var.grid_points > max_levels:
        reason = f"must be at most {max_levels:,} (got {var.grid_points:,})"
        out.append(Problem(source, f"{where}.grid_points", reason))
    return out


def _check_level_variable(var: Variable, *, source: str, where: str) -> list[Problem]:
    """A level variable names a choosable evaluation setting and at least one distinct
    choice, and nothing a design field has (the choices' names are checked where they are
    known: the controllers in optimisation/search/cases.py, the others here)."""
    setting = var.path.removeprefix("evaluation.")
    if setting not in LEVEL_SETTINGS:
        known = ", ".join(f"evaluation.{n}" for n in LEVEL_SETTINGS)
        return [Problem(source, f"{where}.path", f"a level variable is one of {known}")]
    if var.choices is None:
        return [Problem(source, f"{where}.choices", f"evaluation.{setting} needs its choices")]
    out = []
    for key, given in (("bounds", var.bounds), ("levels", var.levels)):
        if given is not None:
            out.append(Problem(source, f"{where}.{key}", "a level variable has choices instead"))
    if not var.choices:
        out.append(Problem(source, f"{where}.choices", "needs at least one choice"))
    elif len(set(var.choices)) != len(var.choices):
        out.append(Problem(source, f"{where}.choices", "lists a choice twice"))
    hint = type_hints(EvaluationSettings)[setting]
    allowed = typing.get_args(hint)
    for i, name in enumerate(var.choices):
        if allowed and name not in allowed:
            reason = f"unknown {setting} {name!r}; known: {', '.join(allowed)}"
            out.append(Problem(source, f"{where}.choices[{i}]", reason))
    return out


@dataclass(frozen=True)
class DesignSpace:
    """The variables of a study over a base design."""

    base: ArmDesign
    variables: tuple[Variable, ...]
    # A level variable over evaluation.controller: each chosen law's own keys of the study's
    # controller_settings that the study's own controller lacks (design/study.py loads
    # them), by law; the shared tuning comes from the evaluation's settings.
    law_keys: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)

    @property
    def lower(self) -> np.ndarray:
        return np.array([v.span[0] for v in self.variables])

    @property
    def upper(self) -> np.ndarray:
        return np.array([v.span[1] for v in self.variables])

    def design(self, x) -> ArmDesign:
        """The design at variable vector ``x`` (values snapped to levels / bounds; level
        variables choose settings, not design fields)."""
        design = self.base
        for var, value in zip(self.variables, x, strict=True):
            if var.choices is None:
                design = set_field(design, var.path, var.snap(float(value)))
        return design

    def settings(self, x, base: EvaluationSettings) -> EvaluationSettings:
        """``base`` with each level variable's choice at ``x`` (``base`` itself when none)."""
        chosen = {
            v.setting: v.choice(float(value))
            for v, value in zip(self.variables, x, strict=True)
            if v.choices is not None
        }
        for setting, value in chosen.items():
            base = self.with_choice(base, setting, value)
        return base

    def with_choice(self, base: EvaluationSettings, setting: str, value: str):
        """``base`` with a level variable's ``setting`` at ``value``; a controller gets its
        own settings: the shared tuning of ``base`` and its own keys (``law_keys``)."""
        if setting != "controller":
            return dataclasses.replace(base, **{setting: value})
        own = self.law_keys.get(value, {})
        c = settings_for(value, base.controller_settings, **own)
        return dataclasses.replace(base, controller=value, controller_settings=c)

    def vector(self, design: ArmDesign, settings: EvaluationSettings | None = None) -> np.ndarray:
        """The variable vector of ``design`` run with ``settings``: a level variable's entry
        is the index of the setting's value among its choices (NaN without settings or when
        the value is not a choice)."""
        out = []
        for v in self.variables:
            if v.choices is None:
                out.append(get_field(design, v.path))
                continue
            value = getattr(settings, v.setting) if settings is not None else None
            out.append(float(v.choices.index(value)) if value in v.choices else np.nan)
        return np.array(out)

    @property
    def has_levels(self) -> bool:
        """Whether any variable chooses an evaluation setting."""
        return any(v.choices is not None for v in self.variables)
