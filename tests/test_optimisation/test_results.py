"""Results on disk: the one atomic writer, and typed rows that format back to the same text."""

import os
import stat

import pytest
from conftest import run_cli
from helpers.factories import TRALLFA

from optimisation.results.files import write_csv, write_text_atomically
from optimisation.results.rows import CaseRow, format_cell, parse_row, row_from_result


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_atomic_writes_follow_the_umask_and_leave_nothing_behind(tmp_path):
    old = os.umask(0o022)
    try:
        path = write_text_atomically(tmp_path / "sub" / "a.txt", "one\n")
        assert path.read_text() == "one\n" and _mode(path) == 0o644  # not mkstemp's 0600
        write_text_atomically(path, "two\n")
        assert path.read_text() == "two\n"
        with pytest.raises(TypeError):
            write_text_atomically(path, None)  # fails while writing
        assert path.read_text() == "two\n"  # untouched
        assert sorted(p.name for p in path.parent.iterdir()) == ["a.txt"]  # no temp file
        write_csv(tmp_path / "t.csv", [{"a": 1, "b": "x, y", "c": 3}], ["a", "b"])
        assert (tmp_path / "t.csv").read_text() == 'a,b\n1,"x, y"\n'
    finally:
        os.umask(old)


def test_an_exported_model_gets_ordinary_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        result = run_cli("export", TRALLFA, "--format", "urdf", "-o", tmp_path / "arm.urdf")
    finally:
        os.umask(old)
    assert result.code == 0, result.err
    assert _mode(tmp_path / "arm.urdf") == 0o644


def test_rows_are_typed_and_format_back_to_the_same_text():
    cells = {
        "case_id": "g001-002",
        "stage": "optimise",
        "generation": "1",
        "x_kg": "0.1",
        "peak_W": "1234.5678901234567",
        "empty_mm": "",
        "feasible": "true",
        "failed": "false",
        "reason": "",
        "seconds": "0.25",
    }
    row = parse_row(cells)
    assert row == CaseRow(
        case_id="g001-002",
        stage="optimise",
        generation=1,
        feasible=True,
        failed=False,
        reason="",
        values={"x_kg": 0.1, "peak_W": 1234.5678901234567, "seconds": 0.25},
    )
    assert row.cells(list(cells)) == cells
    assert row.number("empty_mm") != row.number("empty_mm")  # NaN: no value
    assert row_from_result({**cells, "x_kg": 0.1, "failed": False, "generation": 1}) == row
    assert format_cell(None) == "" and format_cell(True) == "true" and format_cell(0.1) == "0.1"


@pytest.mark.parametrize(
    ("column", "text"), [("peak_W", "lots"), ("feasible", "yes"), ("failed", "TRUE")]
)
def test_a_cell_that_is_not_what_its_column_holds_is_named(column, text):
    cells = {"case_id": "s0001", "stage": "sweep", "generation": "", "peak_W": "1.0"}
    cells |= {"feasible": "true", "failed": "false", "reason": "", column: text}
    with pytest.raises(ValueError, match=column):
        parse_row(cells)
