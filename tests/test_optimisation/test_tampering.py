"""A results folder edited by hand is refused, naming the file and the line: a cases.csv
row without a case id (a resume would run it again), a row recorded twice, a
verification.csv that armopt did not write (read as an infinite difference before)."""

from __future__ import annotations

import shutil

import pytest
from conftest import SMOKE, run_cli

from optimisation.results.rows import CasesError, CasesFile
from optimisation.search.verification import verification_columns


@pytest.fixture
def folder(smoke_run, tmp_path):
    out = tmp_path / "smoke"
    shutil.copytree(smoke_run[1], out)
    return out


def _lines(path) -> list[str]:
    return path.read_text(encoding="utf-8").splitlines(keepends=True)


def _refused(result, *texts: str) -> None:
    assert result.code == 2 and "Traceback" not in result.err, (result.code, result.err)
    for text in texts:
        assert text in result.err, (text, result.err)


def _refused_by_report(folder, text: str) -> None:
    """`armopt report` refuses the folder before any work: no file of it rewritten."""
    written = {p.name: p.stat().st_mtime_ns for p in folder.iterdir() if p.is_file()}
    _refused(run_cli("report", folder), text)
    assert {p.name: p.stat().st_mtime_ns for p in folder.iterdir() if p.is_file()} == written


def _resume(folder):
    return run_cli("run", SMOKE, "--out", folder, "--resume", "--quiet")


def test_a_row_without_a_case_id_is_refused_on_resume(folder):
    cases = folder / "cases.csv"
    lines = _lines(cases)
    lines[3] = "," + lines[3].split(",", 1)[1]  # line 4: the id blanked
    cases.write_text("".join(lines), encoding="utf-8")
    before = cases.read_bytes()
    _refused(_resume(folder), f"{cases}: line 4: case_id is empty")
    assert cases.read_bytes() == before


def test_a_row_recorded_twice_is_refused(folder):
    cases = folder / "cases.csv"
    lines = _lines(cases)
    case_id = lines[2].split(",", 1)[0]
    cases.write_text("".join([*lines, lines[2]]), encoding="utf-8")
    before = cases.read_bytes()
    again = f"{cases}: line {len(lines) + 1}: case {case_id!r} again (first at line 3)"
    _refused(_resume(folder), again)
    _refused(run_cli("report", folder), again)
    assert cases.read_bytes() == before


def test_ids_blank_or_twice_by_hand(tmp_path):
    path = tmp_path / "cases.csv"
    header = "case_id,stage,generation,x_m,feasible,failed,reason\n"
    row = "a,sweep,,1.0,true,false,\n"
    path.write_text(header + row + " ,sweep,,2.0,true,false,\n")
    with pytest.raises(CasesError, match="case_id is empty") as err:
        list(CasesFile(path).rows())
    assert err.value.line == 3
    path.write_text(header + row + "b,sweep,,2.0,true,false,\n" + row)
    with pytest.raises(CasesError, match=r"case 'a' again \(first at line 2\)") as err:
        list(CasesFile(path).rows())
    assert err.value.line == 4


def _verification_line(differences=("0.0", "0.0", "0.0"), case_id="s0001") -> str:
    """A verification.csv line of the smoke study (three objectives)."""
    cells = [case_id]
    for d in differences:
        cells += ["1.0", "1.0", d]
    return ",".join([*cells, "false", ""])


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        (
            _verification_line(("garbage", "0.0", "0.0")),
            "line 3: coupling_index_max_relative_difference must be a number >= 0 or inf, "
            "got 'garbage'",
        ),
        (_verification_line(("0.0", "nan", "0.0")), "line 3: settled_error_static_mm_relative"),
        (
            _verification_line(("0.0", "0.0", "-1.0")),
            "line 3: reference_peak_total_power_W_relative_difference must be a number >= 0 "
            "or inf, got '-1.0'",
        ),
        ("s0001,1.0,1.0,0.0", "line 3: has 4 fields, the header 12"),
        (_verification_line(case_id=" "), "line 3: case_id is empty"),
    ],
)
def test_a_verification_file_armopt_did_not_write_is_refused(folder, smoke_run, line, expected):
    study = smoke_run[0]
    header = ",".join(verification_columns(study))
    path = folder / "verification.csv"
    path.write_text(f"{header}\n{_verification_line()}\n{line}\n", encoding="utf-8")
    _refused_by_report(folder, f"{path}: {expected}")


def test_a_verification_file_with_another_header_is_refused(folder):
    path = folder / "verification.csv"
    path.write_text("what,is,this\n1,2,3\n", encoding="utf-8")
    _refused_by_report(folder, f"{path}: line 1: is not the header")


def test_a_verification_file_armopt_wrote_is_read(folder, smoke_run):
    """An infinite difference (a run missing) is armopt's own: read, and reported."""
    study = smoke_run[0]
    header = ",".join(verification_columns(study))
    path = folder / "verification.csv"
    path.write_text(f"{header}\n{_verification_line(('0.0', '0.5', 'inf'))}\n")
    result = run_cli("report", folder)
    assert result.code == 0, result.err
    assert "largest relative difference inf (reference_peak_total_power_W of s0001)" in result.out
