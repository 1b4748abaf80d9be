"""Typed loading of YAML mappings into frozen dataclasses, with precise errors.

The loader walks a dataclass's fields and type hints, so the dataclass is the
schema: unknown keys, missing fields, wrong types, NaN and infinities are
reported with the file, the dotted key path and the reason.  Every problem in
a file is collected before raising, so one run shows them all.

Reading is guarded too, because a study names files that its author may not
have written: only regular files of at most ``MAX_FILE_BYTES`` are read, the
text must be UTF-8, duplicate keys are refused, and a document may not expand
(through its aliases) past ``MAX_NODES`` nodes or nest past ``MAX_DEPTH``
levels.  Messages show at most ``SHOWN_CHARS`` characters of any value.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import functools
import math
import os
import re
import reprlib
import stat
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NoReturn, TypeVar, get_args, get_origin, get_type_hints

import yaml
from yaml.constructor import ConstructorError
from yaml.events import AliasEvent
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode
from yaml.reader import ReaderError

T = TypeVar("T")

#: The largest input file read.  Shipped designs, tasks and studies are a few kilobytes (the
#: largest, puma560.yaml, 17 kB of mostly comments); 1 MiB leaves room for any hand-written file
#: and keeps a wrong one (a log, an image, a disk) from being read into memory and parsed.
MAX_FILE_BYTES = 1 << 20
#: The most nodes (values, keys, lists, mappings) a document may hold, counting what its aliases
#: repeat.  A shipped file holds at most 121 and a task of a thousand set-points about 7000;
#: a 300-byte "billion laughs" document (nine levels of nine aliases) expands to 9^9.  Counted
#: while composing too, since PyYAML spends time and memory on every node: a 1 MiB file can hold
#: 500 000 of them.
MAX_NODES = 20_000
#: The deepest nesting accepted.  The schemas nest four levels; this keeps every recursive walk
#: (PyYAML's composer, the typed load, repr) far from Python's recursion limit.
MAX_DEPTH = 50
#: The most characters of a value that a message shows: enough to recognise it, never a
#: whole document pasted into a terminal.
SHOWN_CHARS = 60

# Bounded at every level, so showing a value costs little however large it is.
_REPR = reprlib.Repr(
    maxlevel=3,
    maxtuple=6,
    maxlist=6,
    maxdict=4,
    maxset=6,
    maxfrozenset=6,
    maxstring=SHOWN_CHARS,
    maxlong=SHOWN_CHARS,
    maxother=SHOWN_CHARS,
)


def shown(value: Any) -> str:
    """``repr(value)`` cut to ``SHOWN_CHARS`` characters (an ellipsis marks the cut)."""
    try:
        text = _REPR.repr(value)
    except ValueError:  # an int past Python's 4300-digit str() limit
        text = f"<{type(value).__name__}>"
    return text if len(text) <= SHOWN_CHARS else text[: SHOWN_CHARS - 1] + "…"


def clip(text: str, limit: int = SHOWN_CHARS) -> str:
    """``text`` cut to ``limit`` characters, for keys and messages that may quote the file."""
    return text if len(text) <= limit else text[: limit - 1] + "…"


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input: where (file, key path) and why."""

    source: str
    path: str
    reason: str

    def __str__(self) -> str:
        # A problem of the whole file (no key path) reads "file: reason".
        return (
            f"{self.source}: {self.path}: {self.reason}"
            if self.path
            else (f"{self.source}: {self.reason}")
        )


class ConfigError(Exception):
    """An input file was rejected; ``problems`` lists every reason."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


def did_you_mean(word: str, known: typing.Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the known name closest to a mistyped ``word``, or ''.

    difflib's ratio with cutoff 0.6 (its default) catches a dropped, doubled or swapped
    letter and a missing word part (``settled_error_mm`` -> ``settled_error_max_mm``)
    without proposing an unrelated name."""
    close = difflib.get_close_matches(str(word), [str(k) for k in known], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _join(path: str, key: str | int) -> str:
    """The key path of ``key`` inside ``path`` (a key is clipped: it came from the file)."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    key = clip(key)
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


@functools.cache
def type_hints(cls: type) -> dict[str, Any]:
    """``get_type_hints(cls)``, kept per class: resolving a class's annotations evaluates
    every one of them, and a study's load and checks walk the same classes for every file
    and every design path.  Callers must not change the dict (read it or merge it into a
    new one)."""
    return get_type_hints(cls)


@functools.cache
def _init_fields(cls: type) -> dict[str, dataclasses.Field]:
    """A dataclass's fields that ``__init__`` takes, by name, kept per class (read only)."""
    return {f.name: f for f in dataclasses.fields(cls) if f.init}


class _Loader:
    """Walks a value against a type, collecting problems.  ``lenient``: a dataclass is still
    built past an unknown key or a bad field that has a default (the default stands in), so
    the checks after the typed load can run too and one pass reports every mistake."""

    def __init__(self, source: str, *, lenient: bool = False):
        self.source = source
        self.lenient = lenient
        self.problems: list[Problem] = []
        self.hard = 0  # problems that leave a value unbuildable (an unknown key does not)

    def fail(self, path: str, reason: str, *, soft: bool = False) -> None:
        self.problems.append(Problem(self.source, path, reason))
        self.hard += not soft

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
                hint = did_you_mean(value, choices) if isinstance(value, str) else ""
                self.fail(path, f"must be one of {options} (got {shown(value)}){hint}")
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
                self.fail(path, f"must be an integer (got {shown(value)})")
            return value
        if tp is str:
            if not isinstance(value, str):
                self.fail(path, f"must be a string (got {shown(value)})")
            elif "\0" in value:  # no file name, CSV cell or page carries it
                self.fail(path, f"must not hold a NUL byte (got {shown(value)})")
            return value
        if tp is bool:
            if not isinstance(value, bool):
                self.fail(path, f"must be true or false (got {shown(value)})")
            return value
        return value

    def _union(self, args: tuple, value: Any, path: str) -> Any:
        """The first of ``args`` that ``value`` loads as without a problem."""
        for tp in args:
            trial = _Loader(self.source)
            result = trial.load(tp, value, path)
            if not trial.problems:
                return result
        self.fail(path, f"must be {' or '.join(_type_name(a) for a in args)} (got {shown(value)})")
        return None

    def _dict(self, tp: Any, value: Any, path: str) -> dict:
        """A mapping of string keys to values of the second type argument."""
        _, value_type = get_args(tp)
        if not isinstance(value, dict):
            self.fail(path, f"must be a mapping (got {shown(value)})")
            return {}
        return {str(k): self.load(value_type, v, _join(path, str(k))) for k, v in value.items()}

    def _float(self, value: Any, path: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(path, f"must be a number (got {shown(value)})")
            return math.nan
        try:
            number = float(value)
        except OverflowError:  # an integer literal past 1.8e308, the largest float
            self.fail(path, f"is out of range for a number (got {shown(value)})")
            return math.nan
        if not math.isfinite(number):
            self.fail(path, f"must be a finite number (got {shown(value)})")
        return number

    def _tuple(self, tp: Any, value: Any, path: str) -> tuple:
        args = get_args(tp)
        if not isinstance(value, list | tuple):
            self.fail(path, f"must be a list (got {shown(value)})")
            return ()
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(self.load(args[0], v, _join(path, i)) for i, v in enumerate(value))
        if len(value) != len(args):
            self.fail(path, f"must have {len(args)} entries (got {len(value)})")
            return ()
        return tuple(self.load(a, v, _join(path, i)) for i, (a, v) in enumerate(zip(args, value)))

    def _dataclass(self, cls: Any, value: Any, path: str) -> Any:
        if not isinstance(value, dict):
            self.fail(path, f"must be a mapping of keys to values (got {shown(value)})")
            return None
        before = len(self.problems)
        # A class may choose a field's type by the mapping's other keys (``schema_hints``:
        # the evaluation's controller picks its settings class) and say why a key it lacks
        # is refused (``unknown_key_reason``: another law's key).
        chosen = cls.schema_hints(value) if hasattr(cls, "schema_hints") else {}
        hints = type_hints(cls) | chosen
        fields = _init_fields(cls)
        renamed = getattr(cls, "RENAMED_KEYS", {})
        for key in value:
            if key in renamed:
                new = renamed[key]
                self.fail(_join(path, str(key)), f"is now called {new!r}: write {new}", soft=True)
            elif key not in fields:
                known = ", ".join(sorted(fields))
                hint = did_you_mean(key, fields)
                why = getattr(cls, "unknown_key_reason", lambda _: None)(str(key))
                reason = why or f"unknown key{hint} (known keys: {known})"
                self.fail(_join(path, str(key)), reason, soft=True)
        kwargs = {}
        hard = self.hard
        for name, f in fields.items():
            has_default = not (
                f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
            )
            if name in value:
                at = self.hard
                kwargs[name] = self.load(hints[name], value[name], _join(path, name))
                if self.hard > at and has_default:  # leniently, its default stands in
                    kwargs.pop(name)
                    self.hard = at  # (the problem itself is kept)
            elif not has_default:
                self.fail(_join(path, name), "missing required field")
        if self.hard > hard or (len(self.problems) > before and not self.lenient):
            return None
        try:
            return cls(**kwargs)
        except TypeError as exc:  # pragma: no cover - guarded by the checks above
            self.fail(path, str(exc))
            return None


def related_paths(a: str, b: str) -> bool:
    """Key paths ``a`` and ``b`` are one and the same or one holds the other."""
    return a == b or a.startswith((b + ".", b + "[")) or b.startswith((a + ".", a + "["))


def unexplained(earlier: list[Problem], later: list[Problem]) -> list[Problem]:
    """``later`` problems that no ``earlier`` one explains: a later stage's problem at the
    key path of an earlier one, or inside or around it, only repeats it (a bad entry of
    ``objectives`` leaves the list at its default, and "needs at least one objective"
    would say the same thing again)."""
    return [p for p in later if not any(related_paths(p.path, q.path) for q in earlier)]


def load_checked[T](
    cls: type[T],
    data: Any,
    *,
    source: str,
    path: str = "",
    check: Callable[..., list[Problem]],
) -> T:
    """``load_partial`` and then ``check(obj, source=, path=)`` on what loaded; raise
    ConfigError with every problem of both."""
    obj, problems = load_partial(cls, data, source=source, path=path)
    if obj is not None:
        problems += unexplained(problems, check(obj, source=source, path=path))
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


def load_partial[T](
    cls: type[T], data: Any, *, source: str, path: str = ""
) -> tuple[T | None, list[Problem]]:
    """``cls`` built leniently from plain data, and every problem found: the object is None
    only when a field without a default cannot be built.  For loaders that go on checking
    what did load, so a file's independent mistakes are all reported in one run."""
    loader = _Loader(source, lenient=True)
    result = loader.load(cls, data, path)
    return result, loader.problems


class _ShapeError(Exception):
    """A document too large, too deep or recursive, found before it is constructed."""

    def __init__(self, path: str, reason: str):
        super().__init__(reason)
        self.path = clip(path, 2 * SHOWN_CHARS)  # a path fifty levels deep is long
        self.reason = reason


class _DuplicateKey(ConstructorError):
    """A mapping names a key twice; ``path`` is the key's path in the document."""

    def __init__(self, path: str, problem: str, mark: Any):
        super().__init__(None, None, problem, mark)
        self.path = path


def _line(node: Node) -> int:
    """The 1-based line a node starts on."""
    return node.start_mark.line + 1


def _children(node: Node, path: str) -> list[tuple[Node, str]]:
    """A node's child nodes (keys and values of a mapping) with their key paths."""
    if isinstance(node, SequenceNode):
        return [(child, _join(path, i)) for i, child in enumerate(node.value)]
    if isinstance(node, MappingNode):
        out = []
        for key, value in node.value:
            name = str(key.value) if isinstance(key, ScalarNode) else "?"
            out += [(key, path), (value, _join(path, name))]
        return out
    return []


def _mapping_paths(root: Node) -> dict[int, str]:
    """Check a composed document's shape; the key path of each mapping node, by ``id``.

    Raises ``_ShapeError`` if the document refers to itself through an alias, or, counting
    what its aliases repeat, holds more than ``MAX_NODES`` nodes or nests deeper than
    ``MAX_DEPTH`` levels.  PyYAML shares an aliased node, so each node's (count, height) is
    memoised: the walk costs the file's size, not its expansion's.
    """
    shapes: dict[int, tuple[int, int]] = {}
    paths: dict[int, str] = {}
    open_nodes: set[int] = set()

    def shape(node: Node, path: str, depth: int) -> tuple[int, int]:
        if id(node) in open_nodes:
            raise _ShapeError(
                path, f"recursive alias at line {_line(node)}: a value contains itself"
            )
        if id(node) in shapes:
            return shapes[id(node)]
        if depth > MAX_DEPTH:  # bounds this walk's own recursion, before the heights below
            raise _ShapeError(path, f"nested more than {MAX_DEPTH} levels deep")
        if isinstance(node, MappingNode):
            paths[id(node)] = path
        open_nodes.add(id(node))
        children = [shape(child, where, depth + 1) for child, where in _children(node, path)]
        open_nodes.discard(id(node))
        count = 1 + sum(c for c, _ in children)
        height = 1 + max((h for _, h in children), default=0)
        if count > MAX_NODES:
            raise _ShapeError(
                path,
                f"expands to more than {MAX_NODES} values (an alias repeats what it refers to); "
                "no input file needs so many",
            )
        if height > MAX_DEPTH:  # aliases nested inside aliases: deeper than the text shows
            raise _ShapeError(path, f"nested more than {MAX_DEPTH} levels deep through aliases")
        shapes[id(node)] = (count, height)
        return count, height

    shape(root, "", 0)
    return paths


class _Yaml12Loader(yaml.SafeLoader):
    """SafeLoader that reads ``2.0e11`` as a float, as YAML 1.2 does (PyYAML's 1.1 needs a sign),
    refuses duplicate keys (YAML forbids them; PyYAML keeps the last) and reports a value that
    cannot be constructed (``2024-13-45``, ``!!int x``) with its line instead of raising."""

    def __init__(self, stream: str):
        super().__init__(stream)
        self.paths: dict[int, str] = {}  # key path of each mapping node, from _mapping_paths
        self.composed = 0  # nodes composed so far, aliases not counted (they add no node)

    def compose_node(self, parent: Node | None, index: Any) -> Node:
        if not self.check_event(AliasEvent):
            self.composed += 1
            if self.composed > MAX_NODES:
                line = self.peek_event().start_mark.line + 1
                raise _ShapeError("", f"holds more than {MAX_NODES} values (at line {line})")
        return super().compose_node(parent, index)

    def construct_object(self, node: Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep=deep)
        except (ValueError, TypeError, OverflowError) as exc:
            tag = str(node.tag).rsplit(":", 1)[-1]
            raise ConstructorError(
                None,
                None,
                f"cannot read {shown(node.value)} as {tag} ({clip(str(exc))})",
                node.start_mark,
            ) from None

    def construct_mapping(self, node: Node, deep: bool = False) -> dict:
        if isinstance(node, MappingNode):
            self._refuse_duplicate_keys(node)
        return super().construct_mapping(node, deep=deep)

    def _refuse_duplicate_keys(self, node: MappingNode) -> None:
        """Raise ``_DuplicateKey`` for the second occurrence of a key in ``node``.

        Runs before merge keys (``<<``) are flattened, so a key may still override a merged one.
        """
        first_line: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(key_node, ScalarNode):
                continue  # merges are YAML's overriding; a complex key is refused as unhashable
            key = self.construct_object(key_node)
            if key in first_line:
                path = _join(self.paths.get(id(node), ""), str(key))
                raise _DuplicateKey(
                    path,
                    f"duplicate key {shown(key)} at line {_line(key_node)} "
                    f"(first at line {first_line[key]}); each key may appear once",
                    key_node.start_mark,
                )
            first_line[key] = _line(key_node)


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


def _refuse(source: str, reason: str, path: str = "") -> NoReturn:
    raise ConfigError([Problem(source, path, reason)])


#: The most parsed documents kept by their text (``_parsed``), and the longest text kept.
PARSED_KEPT = 32
PARSED_KEPT_CHARS = 1 << 16


def _load_document(text: str) -> Any:
    """``yaml.load`` with the shape checked between composing and constructing; a text
    parsed before (a study's design and task files, loaded for every study that names
    them, and a study file read twice by ``armopt run``) is not parsed again: its data is
    copied, so no caller sees another's changes."""
    if len(text) > PARSED_KEPT_CHARS:
        return _composed_and_constructed(text)
    return copy.deepcopy(_parsed(text))


@functools.lru_cache(maxsize=PARSED_KEPT)
def _parsed(text: str) -> Any:
    """``text``'s document, kept by the text (only a parse that succeeded is kept: an error
    propagates uncached, so a bad file is parsed, and refused, each time it is read)."""
    return _composed_and_constructed(text)


def _composed_and_constructed(text: str) -> Any:
    """``yaml.load`` with the shape checked between composing and constructing."""
    loader = _Yaml12Loader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            return None
        loader.paths = _mapping_paths(root)
        return loader.construct_document(root)
    finally:
        loader.dispose()


def parse_yaml(text: str, *, source: str) -> Any:
    """Parse YAML text, turning syntax errors, duplicate keys and bombs into ConfigError."""
    try:
        return _load_document(text)
    except _ShapeError as exc:
        _refuse(source, exc.reason, exc.path)
    except _DuplicateKey as exc:
        _refuse(source, str(exc.problem), exc.path)
    except ReaderError as exc:
        # Its message spans two lines and names "<unicode string>"; say where in the file.
        line = text.count("\n", 0, exc.position) + 1
        _refuse(
            source, f"invalid YAML at line {line}: character #x{exc.character:04x} is not allowed"
        )
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        problem = " ".join(str(problem).split())  # one line, as every message is
        _refuse(source, f"invalid YAML{where}: {clip(problem, 4 * SHOWN_CHARS)}")
    except RecursionError:
        # PyYAML composes recursively: brackets nested some hundreds deep exhaust the stack
        # before _mapping_paths can count the levels.
        _refuse(source, f"invalid YAML: nested more than {MAX_DEPTH} levels deep")


def _file_kind(mode: int) -> str:
    """What a file that is not a regular file is, for the message that refuses it."""
    kinds = {
        stat.S_ISDIR: "a directory",
        stat.S_ISFIFO: "a FIFO",
        stat.S_ISCHR: "a character device",
        stat.S_ISBLK: "a block device",
        stat.S_ISSOCK: "a socket",
    }
    return next((kind for test, kind in kinds.items() if test(mode)), "not a regular file")


def _read_bytes(path: Path, source: str) -> bytes:
    """At most ``MAX_FILE_BYTES`` of a regular file; anything else is refused unread.

    A FIFO would block the open and /dev/zero never ends, so the kind is checked before
    opening; the open is non-blocking and the kind checked again on the open file, so a path
    swapped for a FIFO in between cannot hang the read either.
    """
    too_large = f"is larger than {MAX_FILE_BYTES // (1 << 20)} MiB, the most an input file may be"
    try:
        mode = os.stat(path).st_mode
        if not stat.S_ISREG(mode):
            _refuse(source, f"is not a regular file ({_file_kind(mode)})")
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with open(fd, "rb") as f:
            info = os.fstat(f.fileno())
            if not stat.S_ISREG(info.st_mode):
                _refuse(source, f"is not a regular file ({_file_kind(info.st_mode)})")
            if info.st_size > MAX_FILE_BYTES:
                _refuse(source, too_large)
            data = f.read(MAX_FILE_BYTES + 1)  # one byte more tells a file that grew
    except OSError as exc:
        _refuse(source, f"cannot read file: {exc.strerror or exc}")
    except ValueError as exc:  # a path with a NUL byte in it, e.g. from a study file
        _refuse(source, f"cannot read file: {exc}")
    if len(data) > MAX_FILE_BYTES:
        _refuse(source, too_large)
    return data


def _decode_utf8(data: bytes, source: str) -> str:
    """The file's text; a byte that is not UTF-8 is refused with its offset and line."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        _refuse(
            source,
            f"is not UTF-8 text: byte {exc.start} (0x{data[exc.start]:02x}, line {line}) "
            "cannot be decoded; save the file as UTF-8",
        )


def read_text(path: str | Path) -> str:
    """A file's UTF-8 text, read as ``read_yaml`` reads it (only a regular file of at most
    ``MAX_FILE_BYTES``); ConfigError naming the file otherwise."""
    source = str(path)
    return _decode_utf8(_read_bytes(Path(path), source), source)


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file, turning I/O, encoding and syntax errors into ConfigError."""
    return parse_yaml(read_text(path), source=str(path))
