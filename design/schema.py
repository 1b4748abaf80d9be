"""Typed loading of YAML mappings into frozen dataclasses, with precise errors.

The loader walks a dataclass's fields and type hints, so the dataclass is the
schema: unknown keys, missing fields, wrong types, NaN and infinities are
reported with the file, the dotted key path and the reason.  Every problem in
a file is collected before raising, so one run shows them all.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin, get_type_hints

import yaml

T = TypeVar("T")


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input: where (file, key path) and why."""

    source: str
    path: str
    reason: str

    def __str__(self) -> str:
        where = self.path or "<top level>"
        return f"{self.source}: {where}: {self.reason}"


class ConfigError(Exception):
    """An input file was rejected; ``problems`` lists every reason."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


def _join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _type_name(tp: Any) -> str:
    if tp is float:
        return "a number"
    if tp is int:
        return "an integer"
    if tp is str:
        return "a string"
    if tp is bool:
        return "true or false"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    origin = get_origin(tp)
    if origin is tuple:
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_type_name(args[0]).removeprefix('a ').removeprefix('an ')}s"
        return f"a list of {len(args)} entries"
    if origin is dict:
        return f"a mapping of names to {_type_name(get_args(tp)[1]).removeprefix('a ')}"
    if origin is Literal:
        return "one of " + ", ".join(repr(c) for c in get_args(tp))
    return str(tp)


class _Loader:
    def __init__(self, source: str):
        self.source = source
        self.problems: list[Problem] = []

    def fail(self, path: str, reason: str) -> None:
        self.problems.append(Problem(self.source, path, reason))

    def load(self, tp: Any, value: Any, path: str) -> Any:
        origin = get_origin(tp)
        if origin in (typing.Union, types.UnionType):
            args = [a for a in get_args(tp) if a is not type(None)]
            if value is None:
                if type(None) in get_args(tp):
                    return None
                self.fail(path, "must not be null")
                return None
            return (
                self.load(args[0], value, path)
                if len(args) == 1
                else self._union(args, value, path)
            )
        if origin is Literal:
            choices = get_args(tp)
            if value not in choices:
                options = ", ".join(repr(c) for c in choices)
                self.fail(path, f"must be one of {options} (got {value!r})")
            return value
        if origin is tuple:
            return self._tuple(tp, value, path)
        if origin is dict:
            return self._dict(tp, value, path)
        if dataclasses.is_dataclass(tp):
            return self._dataclass(tp, value, path)
        if tp is float:
            return self._float(value, path)
        if tp is int:
            if isinstance(value, bool) or not isinstance(value, int):
                self.fail(path, f"must be an integer (got {value!r})")
            return value
        if tp is str:
            if not isinstance(value, str):
                self.fail(path, f"must be a string (got {value!r})")
            return value
        if tp is bool:
            if not isinstance(value, bool):
                self.fail(path, f"must be true or false (got {value!r})")
            return value
        return value

    def _union(self, args: tuple, value: Any, path: str) -> Any:
        """The first of ``args`` that ``value`` loads as without a problem."""
        for tp in args:
            trial = _Loader(self.source)
            result = trial.load(tp, value, path)
            if not trial.problems:
                return result
        self.fail(path, f"must be {' or '.join(_type_name(a) for a in args)} (got {value!r})")
        return None

    def _dict(self, tp: Any, value: Any, path: str) -> dict:
        """A mapping of string keys to values of the second type argument."""
        _, value_type = get_args(tp)
        if not isinstance(value, dict):
            self.fail(path, f"must be a mapping (got {value!r})")
            return {}
        return {str(k): self.load(value_type, v, _join(path, str(k))) for k, v in value.items()}

    def _float(self, value: Any, path: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(path, f"must be a number (got {value!r})")
            return math.nan
        if not math.isfinite(value):
            self.fail(path, f"must be a finite number (got {value!r})")
        return float(value)

    def _tuple(self, tp: Any, value: Any, path: str) -> tuple:
        args = get_args(tp)
        if not isinstance(value, list | tuple):
            self.fail(path, f"must be a list (got {value!r})")
            return ()
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(self.load(args[0], v, _join(path, i)) for i, v in enumerate(value))
        if len(value) != len(args):
            self.fail(path, f"must have {len(args)} entries (got {len(value)})")
            return ()
        return tuple(self.load(a, v, _join(path, i)) for i, (a, v) in enumerate(zip(args, value)))

    def _dataclass(self, cls: Any, value: Any, path: str) -> Any:
        if not isinstance(value, dict):
            self.fail(path, f"must be a mapping of keys to values (got {value!r})")
            return None
        before = len(self.problems)
        hints = get_type_hints(cls)
        fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
        for key in value:
            if key not in fields:
                known = ", ".join(sorted(fields))
                self.fail(_join(path, str(key)), f"unknown key (known keys: {known})")
        kwargs = {}
        for name, f in fields.items():
            if name in value:
                kwargs[name] = self.load(hints[name], value[name], _join(path, name))
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                self.fail(_join(path, name), "missing required field")
        if len(self.problems) > before:
            return None
        try:
            return cls(**kwargs)
        except TypeError as exc:  # pragma: no cover - guarded by the checks above
            self.fail(path, str(exc))
            return None


def load_checked[T](
    cls: type[T],
    data: Any,
    *,
    source: str,
    path: str = "",
    check: Callable[..., list[Problem]],
) -> T:
    """``load_mapping`` and then ``check(obj, source=, path=)``; raise on any problem."""
    obj = load_mapping(cls, data, source=source, path=path)
    problems = check(obj, source=source, path=path)
    if problems:
        raise ConfigError(problems)
    return obj


def load_mapping[T](cls: type[T], data: Any, *, source: str, path: str = "") -> T:
    """Build ``cls`` from plain data; raise ConfigError listing every problem."""
    loader = _Loader(source)
    result = loader.load(cls, data, path)
    if loader.problems:
        raise ConfigError(loader.problems)
    return result


class _Yaml12Loader(yaml.SafeLoader):
    """SafeLoader that reads ``2.0e11`` as a float, as YAML 1.2 does (PyYAML's 1.1 needs a sign)."""


_Yaml12Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def parse_yaml(text: str, *, source: str) -> Any:
    """Parse YAML text, turning syntax errors into ConfigError."""
    try:
        return yaml.load(text, Loader=_Yaml12Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError([Problem(source, "", f"invalid YAML{where}: {problem}")]) from None


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file, turning I/O and syntax errors into ConfigError."""
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError([Problem(source, "", f"cannot read file: {exc.strerror}")]) from None
    return parse_yaml(text, source=source)
