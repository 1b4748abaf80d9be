"""Hostile input files are refused before any work: file, key path and reason, exit 2, no
traceback (non-UTF-8 text, overflowing values, duplicate keys, YAML bombs, files that are not
files), and one bad file never stops `armopt validate` from checking the others.

Nothing here is timed.  The tests that could hang or exhaust memory on a regression (a FIFO,
/dev/zero) run the CLI in a subprocess with a timeout and a memory cap instead.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
import os
import subprocess
import sys
import tempfile
import typing
from pathlib import Path

import pytest
import yaml
from helpers.factories import TRALLFA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from design import ArmDesign, ConfigError, load_design
from design.loader import ROOT
from design.schema import parse_yaml, read_yaml
from design.validation import check_design

SMOKE = ROOT / "studies" / "smoke.yaml"
ONE_MIB = 1 << 20


def _trallfa() -> dict:
    return yaml.safe_load(TRALLFA.read_text(encoding="utf-8"))


def _write(path: Path, data: dict | str | bytes) -> Path:
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data if isinstance(data, str) else yaml.safe_dump(data), encoding="utf-8")
    return path


def _refused(tmp_path: Path, text: str | bytes) -> ConfigError:
    """The ConfigError that reading ``text`` as a file raises; every problem names the file."""
    path = _write(tmp_path / "bad.yaml", text)
    with pytest.raises(ConfigError) as info:
        read_yaml(path)
    assert all(p.source == str(path) for p in info.value.problems)
    return info.value


def _assert_refused_cleanly(result, path: Path) -> None:
    """Exit 2, no traceback, and every error line starts with the file's name."""
    assert result.code == 2, result
    assert "Traceback" not in result.err
    lines = result.err.splitlines()
    assert lines, result
    assert all(line.startswith(f"error: {path}: ") for line in lines), result.err


def _cli_subprocess(*args: str, memory_bytes: int = 2 << 30) -> subprocess.CompletedProcess:
    """`armopt ARGS` in a child with a timeout and a memory cap, so that a regression (a read
    that blocks on a FIFO, or that never ends on /dev/zero) fails the test instead of hanging
    or starving the machine.  The timeout is a guard only: no test asserts on durations."""

    def cap_memory() -> None:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))

    return subprocess.run(
        [sys.executable, "-m", "optimisation.cli", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=20,
        preexec_fn=cap_memory,
        check=False,
    )


# 1. Non-UTF-8 text --------------------------------------------------------------------------


def test_non_utf8_file_is_refused_naming_the_byte_offset(tmp_path):
    problems = _refused(tmp_path, b"name: trallfa\nwaist: caf\xe9\n").problems
    assert len(problems) == 1
    assert "UTF-8" in problems[0].reason
    assert "byte 24" in problems[0].reason
    assert "line 2" in problems[0].reason


@pytest.mark.parametrize(
    "command",
    [
        ["validate"],
        ["dynamics", "--q", "0,0.3,0.5"],
        ["export", "--format", "urdf", "-o", "{tmp}/out.urdf"],
        ["run", "--out", "{tmp}/out"],
    ],
)
def test_non_utf8_file_exits_2_in_every_command(tmp_path, run_cli, command):
    path = _write(tmp_path / "latin1.yaml", b"name: caf\xe9\n")
    options = [arg.format(tmp=tmp_path) for arg in command[1:]]
    result = run_cli(command[0], path, *options)
    _assert_refused_cleanly(result, path)
    assert "UTF-8" in result.err


# 2. Values that overflow --------------------------------------------------------------------


def test_huge_link_length_is_out_of_range(tmp_path, run_cli):
    data = _trallfa()
    data["link2"]["length_m"] = 1.0e300
    path = _write(tmp_path / "huge.yaml", data)
    result = run_cli("validate", path)
    _assert_refused_cleanly(result, path)
    assert f"error: {path}: link2.length_m: " in result.err
    assert "out of range" in result.err


def test_integer_too_large_for_a_float_is_refused(tmp_path):
    data = _trallfa()
    data["waist"]["mass_kg"] = 10**400
    path = _write(tmp_path / "huge_int.yaml", data)
    with pytest.raises(ConfigError) as info:
        load_design(path)
    assert [p.path for p in info.value.problems] == ["waist.mass_kg"]
    assert "out of range" in info.value.problems[0].reason


def test_derived_tube_mass_out_of_range_names_the_link(tmp_path):
    # Every input is within its own bound, but the tube they describe (a solid rod 1 km
    # across and 100 km long of a 1e5 kg/m^3 material) weighs about 8e15 kg.
    data = _trallfa()
    data["link2"]["length_m"] = 1.0e5
    data["link2"]["section"] = {"outer_diameter_m": 1.0e3, "wall_thickness_m": 5.0e2}
    data["link2"]["material"]["density_kg_per_m3"] = 1.0e5
    path = _write(tmp_path / "heavy.yaml", data)
    with pytest.raises(ConfigError) as info:
        load_design(path)
    reasons = {p.path: p.reason for p in info.value.problems}
    assert "link2" in reasons, reasons
    assert "out of range" in reasons["link2"]
    assert "mass" in reasons["link2"]


def test_check_design_reports_overflow_instead_of_raising():
    # A design built in code, past every bound: the checks must say so, not raise
    # OverflowError (optimisation/search/cases.py checks designs made by a search).
    design = load_design(TRALLFA)
    design = dataclasses.replace(design, link2=dataclasses.replace(design.link2, length_m=1e300))
    problems = check_design(design, source="case-1")
    assert "link2.length_m" in {p.path for p in problems}


def test_a_searchs_designs_walk_only_the_parts_not_checked_before(monkeypatch):
    """Designs of a search share their unchanged parts: a part found within range is not
    walked again, while a new part out of range is still found (at its path, in every
    design that has it), and a mutable part is walked every time (it could change)."""
    from design import validation

    walked = []
    real = validation.check_ranges

    def counting(obj, **kw):
        walked.append(kw.get("path", ""))
        return real(obj, **kw)

    monkeypatch.setattr(validation, "check_ranges", counting)
    base = load_design(TRALLFA)
    assert check_design(base, source="a") == []
    heavy = dataclasses.replace(
        base, counterweight=dataclasses.replace(base.counterweight, mass_kg=31.0)
    )
    walked.clear()
    assert check_design(heavy, source="b") == []
    assert walked == ["", "counterweight"]  # the design itself and its one new part
    bad = dataclasses.replace(base.counterweight, mass_kg=math.nan)
    for _ in range(2):
        problems = check_design(dataclasses.replace(heavy, counterweight=bad), source="c")
        assert [p.path for p in problems] == ["counterweight.mass_kg"]

    @dataclasses.dataclass
    class Mutable:
        mass_kg: float

    @dataclasses.dataclass(frozen=True)
    class Holder:
        part: Mutable

    part = Mutable(1.0)
    assert validation.check_ranges(Holder(part), source="d") == []
    holder = Holder(part)
    part.mass_kg = math.inf
    assert [p.path for p in validation.check_ranges(holder, source="d")] == ["part.mass_kg"]


def test_derived_properties_are_finite_even_when_inputs_slip_past_their_bounds():
    from design.validation import check_derived

    design = load_design(TRALLFA)
    design = dataclasses.replace(design, link2=dataclasses.replace(design.link2, length_m=1e300))
    problems = check_derived(design, source="case-1")
    assert [p.path for p in problems] == ["link2"]
    assert "out of range" in problems[0].reason


def test_a_mass_too_small_for_its_inertia_is_refused(tmp_path, run_cli):
    # Positive, so it passed "must be positive"; but the plant's I / m overflows (Drake then
    # refuses the spatial inertia with a traceback).
    data = _trallfa()
    data["waist"]["mass_kg"] = 5e-324
    path = _write(tmp_path / "tiny.yaml", data)
    result = run_cli("validate", path)
    _assert_refused_cleanly(result, path)
    assert f"error: {path}: waist: is out of range" in result.err
    assert "radius of gyration" in result.err


def test_every_number_of_a_design_has_a_bound():
    from design.validation import limit_for

    def float_fields(cls) -> list[str]:
        hints = typing.get_type_hints(cls)
        out = []
        for f in dataclasses.fields(cls):
            args = typing.get_args(hints[f.name]) or (hints[f.name],)
            out += [f.name] if float in args else []
            out += [g for a in args if dataclasses.is_dataclass(a) for g in float_fields(a)]
        return out

    names = float_fields(ArmDesign)
    assert len(names) > 30
    assert [n for n in names if limit_for(n) is None] == []
    assert limit_for("torque_limit_N_m")[1] == "N m"  # the longest suffix wins over "_m"


def test_nan_in_a_design_built_in_code_is_refused():
    # A search builds designs without the typed load; a NaN height passed every check before.
    design = load_design(TRALLFA)
    waist = dataclasses.replace(design.waist, shoulder_height_m=math.nan)
    problems = check_design(dataclasses.replace(design, waist=waist), source="case-1")
    assert [p.path for p in problems] == ["waist.shoulder_height_m"]


# 3. One bad file never stops a multi-file validate -------------------------------------------


def test_validate_reports_every_file_even_after_one_crashes(tmp_path, run_cli, monkeypatch):
    from optimisation.cli import validate

    crash = _write(tmp_path / "crash.yaml", _trallfa())
    real = validate.load_design

    def load_or_crash(name):
        if Path(name) == crash:
            raise RuntimeError("a bug in a loader")
        return real(name)

    monkeypatch.setattr(validate, "load_design", load_or_crash)
    result = run_cli("validate", TRALLFA, crash, TRALLFA)
    assert result.code == 2
    assert "Traceback" not in result.err
    assert result.out.splitlines() == [f"OK {TRALLFA} (design)", f"OK {TRALLFA} (design)"]
    assert result.err.splitlines() == [
        f"error: {crash}: unexpected error (RuntimeError: a bug in a loader)"
    ]


def test_validate_checks_each_file_on_its_own(tmp_path, run_cli):
    huge = _trallfa()
    huge["link2"]["length_m"] = 1.0e300
    huge = _write(tmp_path / "huge.yaml", huge)
    latin1 = _write(tmp_path / "latin1.yaml", b"name: caf\xe9\n")
    result = run_cli("validate", huge, TRALLFA, latin1, TRALLFA)
    assert result.code == 2
    assert "Traceback" not in result.err
    assert result.out.splitlines() == [f"OK {TRALLFA} (design)", f"OK {TRALLFA} (design)"]
    assert {line.split(": ")[1] for line in result.err.splitlines()} == {str(huge), str(latin1)}


# 4. Duplicate keys --------------------------------------------------------------------------


def test_duplicate_key_is_refused_naming_line_and_key(tmp_path):
    text = TRALLFA.read_text(encoding="utf-8").replace(
        "  mass_kg: 60.0 ", "  mass_kg: 60.0\n  mass_kg: 6.0 ", 1
    )
    line = next(n for n, t in enumerate(text.splitlines(), 1) if t.startswith("  mass_kg: 6.0 "))
    problems = _refused(tmp_path, text).problems
    assert len(problems) == 1
    assert problems[0].path == "waist.mass_kg"
    assert f"duplicate key 'mass_kg' at line {line}" in problems[0].reason
    assert f"first at line {line - 1}" in problems[0].reason


def test_duplicate_top_level_key_is_refused(tmp_path):
    problems = _refused(tmp_path, "name: a\npayload_kg: 1\nname: b\n").problems
    assert problems[0].path == "name"
    assert "duplicate key 'name' at line 3" in problems[0].reason


def test_merge_keys_may_still_be_overridden():
    data = parse_yaml("a: &a {x: 1, y: 2}\nb: {<<: *a, x: 3}\n", source="x")
    assert data["b"] == {"x": 3, "y": 2}


# 5. YAML bombs and long values --------------------------------------------------------------


def _billion_laughs() -> str:
    """Nine levels of nine aliases each: 9^9 'x's once expanded, from about 300 bytes."""
    names = "abcdefghi"
    lines = ["a: &a [x, x, x, x, x, x, x, x, x]"]
    for prev, name in itertools.pairwise(names):
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_billion_laughs_is_refused_before_it_expands(tmp_path):
    # PyYAML shares aliased values, so parsing alone is cheap even on a regression.
    problems = _refused(tmp_path, _billion_laughs()).problems
    assert "alias" in problems[0].reason


def test_billion_laughs_exits_2_with_a_short_message(tmp_path):
    # In a child with a memory cap: before the fix, printing the value took 2.9 GB.
    path = _write(tmp_path / "bomb.yaml", _billion_laughs() + "name: *i\n")
    result = _cli_subprocess("validate", str(path))
    assert result.returncode == 2, result.stderr[:500]
    assert "Traceback" not in result.stderr
    assert result.stderr.startswith(f"error: {path}: ")
    assert "alias" in result.stderr
    assert len(result.stderr) < 1000


def test_a_document_of_too_many_values_is_refused_while_composing(tmp_path):
    # 60 kB, well within the size limit, but 30 000 values cost PyYAML about a second and
    # 30 MB; a 1 MiB file of them, 15 s and half a gigabyte.
    text = "name: [" + ", ".join(["0"] * 30_000) + "]\n"
    assert "holds more than" in _refused(tmp_path, text).problems[0].reason


def test_recursive_alias_is_refused(tmp_path):
    assert "recursive" in _refused(tmp_path, "name: &a [*a]\n").problems[0].reason


def test_deep_nesting_is_refused(tmp_path):
    assert "nested" in _refused(tmp_path, "[" * 5000 + "]" * 5000).problems[0].reason


def test_oversized_file_is_refused(tmp_path):
    padding = "#" * 100 + "\n"
    text = TRALLFA.read_text(encoding="utf-8") + padding * (ONE_MIB // len(padding) + 1)
    assert "larger than" in _refused(tmp_path, text).problems[0].reason


@pytest.mark.parametrize(
    "text",
    ["when: 2024-13-45\n", "count: !!int 'x'\n", "count: " + "9" * 5000 + "\n"],
    ids=["bad-date", "bad-int-tag", "int-too-long"],
)
def test_values_yaml_cannot_construct_are_invalid_yaml(tmp_path, text):
    assert "invalid YAML" in _refused(tmp_path, text).problems[0].reason


@pytest.mark.parametrize(
    ("key", "value"),
    [("name", [0] * 5000), ("waist.mass_kg", "x" * 10_000), ("elbow_actuation", "y" * 10_000)],
)
def test_a_long_value_is_never_printed_whole(tmp_path, run_cli, key, value):
    data = _trallfa()
    node = data
    *parents, leaf = key.split(".")
    for part in parents:
        node = node[part]
    node[leaf] = value
    path = _write(tmp_path / "long.yaml", data)
    result = run_cli("validate", path)
    _assert_refused_cleanly(result, path)
    assert f": {key}: " in result.err
    assert all(len(line) < len(str(path)) + 250 for line in result.err.splitlines()), result.err


# 6. Files that are not files ----------------------------------------------------------------


@pytest.mark.parametrize("what", ["fifo", "directory", "/dev/null"])
def test_only_regular_files_are_read(tmp_path, what):
    if what == "fifo":
        path = tmp_path / "design.yaml"
        os.mkfifo(path)
        # Checked in a child process: on a regression, opening a FIFO blocks for ever.
        result = _cli_subprocess("validate", str(path))
    else:
        path = tmp_path if what == "directory" else Path(what)
        result = _cli_subprocess("validate", str(path))
    assert result.returncode == 2, result
    assert "Traceback" not in result.stderr
    assert result.stderr.startswith(f"error: {path}: is not a regular file")
    assert len(result.stderr.splitlines()) == 1


def test_dev_zero_is_refused_before_it_is_read():
    result = _cli_subprocess("validate", "/dev/zero")
    assert result.returncode == 2, result
    assert "Traceback" not in result.stderr
    assert "is not a regular file" in result.stderr


@pytest.mark.parametrize(
    "loader", ["design.loader:load_design", "design.task:load_task", "design.study:load_study"]
)
def test_every_loader_refuses_a_fifo(tmp_path, loader):
    fifo = tmp_path / "input.yaml"
    os.mkfifo(fifo)
    module, name = loader.split(":")
    script = (
        f"from design import ConfigError\nfrom {module} import {name}\n"
        f"try:\n    {name}({str(fifo)!r})\nexcept ConfigError as exc:\n    print(exc)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", script],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=20,  # a guard against a regression that blocks, not a measurement
        check=False,
    )
    assert result.returncode == 0, result
    assert result.stdout.startswith(f"{fifo}: is not a regular file")


def test_a_study_naming_a_fifo_as_its_task_is_refused(tmp_path):
    fifo = tmp_path / "task.yaml"
    os.mkfifo(fifo)
    study = yaml.safe_load(SMOKE.read_text(encoding="utf-8"))
    study["task"] = str(fifo)
    study["base_design"] = str(TRALLFA)
    path = _write(tmp_path / "study.yaml", study)
    result = _cli_subprocess("run", str(path), "--out", str(tmp_path / "out"))
    assert result.returncode == 2, result
    assert "Traceback" not in result.stderr
    # The study may name the task's key path as well; either way the FIFO is named and refused.
    assert str(fifo) in result.stderr
    assert "is not a regular file" in result.stderr
    assert not (tmp_path / "out").exists()


# Fuzzing the shipped design leaf by leaf ----------------------------------------------------


def _leaf_paths(node, prefix: tuple = ()) -> list[tuple]:
    """Every key path of ``node`` that ends at a value that is not a mapping."""
    if not isinstance(node, dict):
        return [prefix]
    return [p for key, value in node.items() for p in _leaf_paths(value, (*prefix, key))]


TRALLFA_DATA = _trallfa()
LEAVES = _leaf_paths(TRALLFA_DATA)
BAD_VALUES = st.one_of(
    st.text(max_size=20),
    st.none(),
    st.booleans(),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 0.0, -1, -1.0, -1e-300, 1e300, -1e300, 10**400, math.nan, math.inf]),
    st.lists(st.one_of(st.integers(), st.floats(), st.text(max_size=5)), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=3),
)


@settings(
    max_examples=150,
    deadline=None,
    database=None,  # no .hypothesis/ folder in the shared working tree
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(leaf=st.sampled_from(LEAVES), value=BAD_VALUES)
def test_fuzz_a_leaf_of_the_shipped_design(run_cli, leaf, value):
    data = copy.deepcopy(TRALLFA_DATA)
    node = data
    for key in leaf[:-1]:
        node = node[key]
    node[leaf[-1]] = value
    with tempfile.TemporaryDirectory() as folder:
        path = _write(Path(folder) / "mutated.yaml", data)
        result = run_cli("validate", path)
    assert result.code in (0, 2), result
    assert "Traceback" not in result.err
    if result.code == 2:
        _assert_refused_cleanly(result, path)
        assert len(result.err) < 5000
    else:
        assert result.out == f"OK {path} (design)\n"


@pytest.mark.parametrize("key", ["base_design", "task", "outputs.dir"])
def test_a_nul_byte_in_a_file_name_is_refused_at_its_key(tmp_path, run_cli, key):
    """A NUL byte, which no file system takes (pathlib raises ValueError on it), in a file a
    study names or the folder it writes: exit 2 at that key, no traceback.  The fuzzer found
    it in an analysis case's ``design``."""
    data = yaml.safe_load((ROOT / "studies" / "smoke.yaml").read_text())
    data["base_design"] = str(ROOT / "studies" / "designs" / "trallfa.yaml")
    head, _, leaf = key.rpartition(".")
    (data[head] if head else data)[leaf] = "a\0b"
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(data))
    result = run_cli("run", path, "--quiet", "--quick")
    assert result.code == 2, result.err
    assert f"error: {path}: {key}: " in result.err and "NUL byte" in result.err
    assert "Traceback" not in result.err
