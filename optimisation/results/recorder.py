"""The case recorder: cases.csv, one row per evaluated case, appended as it finishes.

Every row is written with a single ``write`` of a whole line, flushed and
fsync'ed, so a run killed at any moment (even by SIGKILL) leaves complete rows
and at most one half-written last line.  ``open`` with ``resume`` reads the
rows already there, cuts a half-written last line off, and tells the runner
which case ids are done; a fresh open refuses to overwrite an existing file.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from optimisation.results.rows import CaseRow, format_cell, parse_row


class RecorderError(Exception):
    """The results folder holds cases that do not belong to this run."""


class CaseRecorder:
    """Append-only CSV with a fixed header."""

    def __init__(self, path: Path, columns: list[str], *, resume: bool):
        self.path = Path(path)
        self.columns = list(columns)
        # Ids of every recorded case; whole rows only of optimiser cases, which the search
        # reads back per generation (sweep rows are not kept: memory stays flat).
        self.done_ids: set[str] = set()
        self.done: dict[str, CaseRow] = {}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists() and self.path.stat().st_size > 0:
            if not resume:
                raise RecorderError(
                    f"{self.path} already holds cases: pass --resume to continue it, "
                    "or choose another --out folder"
                )
            self._recover()
        else:
            self._write(self._line(self.columns))
        self._fh = open(self.path, "a", encoding="utf-8", newline="")  # noqa: SIM115

    @staticmethod
    def _line(values: list[str]) -> str:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(values)
        return buf.getvalue()

    def _write(self, text: str) -> None:
        with open(self.path, "a", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())

    def _recover(self) -> None:
        """Read complete rows; truncate a half-written last line."""
        raw = self.path.read_bytes()
        keep = raw.rfind(b"\n") + 1  # everything after the last newline is a torn row
        text = raw[:keep].decode("utf-8", errors="replace")
        rows = list(csv.reader(io.StringIO(text)))
        if not rows or rows[0] != self.columns:
            raise RecorderError(
                f"{self.path} has other columns than this run writes (a different study, or "
                "an armopt version with another metric set); choose another --out folder"
            )
        good = len(self.columns)
        lines = text.splitlines(keepends=True)
        # A row with the wrong number of fields is torn too (e.g. cut inside a quoted field).
        valid = [lines[0]]
        for line, row in zip(lines[1:], rows[1:]):
            if len(row) != good:
                break
            valid.append(line)
            self._remember(dict(zip(self.columns, row)))
        clean = len("".join(valid).encode("utf-8"))
        if clean != len(raw):
            with open(self.path, "r+b") as fh:
                fh.truncate(clean)
                fh.flush()
                os.fsync(fh.fileno())

    def append(self, row: dict) -> None:
        """Write one case as soon as it finishes."""
        cells = {c: format_cell(row.get(c)) for c in self.columns}
        self._fh.write(self._line(list(cells.values())))
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._remember(cells)

    def _remember(self, cells: dict[str, str]) -> None:
        self.done_ids.add(cells["case_id"])
        if cells.get("stage") == "optimise":
            self.done[cells["case_id"]] = parse_row(cells)

    def close(self) -> None:
        self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
