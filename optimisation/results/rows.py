"""Typed rows of cases.csv: parsed once, where they are read.

The file holds text (``repr`` of every float, so it round-trips exactly; ``true`` and
``false``; an empty cell where a metric does not apply).  ``CaseRow`` holds numbers as
floats, ``feasible`` and ``failed`` as bools, and formats back to the same text.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

#: Columns that are not numbers: the case's identity and status.
ID_COLUMNS = ("case_id", "stage", "generation")
STATUS_COLUMNS = ("feasible", "failed", "reason")


def format_cell(value) -> str:
    """A value as its cases.csv text: '' for None, true/false, floats by ``repr``."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)  # round-trips exactly
    return str(value)


@dataclass(frozen=True)
class CaseRow:
    """One recorded case.  ``values`` maps every numeric column (variables, metrics,
    margins, seconds) that has a value to a float; a column without one is absent."""

    case_id: str
    stage: str  # baseline | sweep | optimise
    generation: int | None
    feasible: bool
    failed: bool
    reason: str
    values: Mapping[str, float] = field(default_factory=dict)

    def number(self, column: str) -> float:
        """The column's value; NaN when it has none."""
        return self.values.get(column, math.nan)

    def cells(self, columns: list[str]) -> dict[str, str]:
        """The row as cases.csv text, column by column."""
        fixed = {
            "case_id": self.case_id,
            "stage": self.stage,
            "generation": self.generation,
            "feasible": self.feasible,
            "failed": self.failed,
            "reason": self.reason,
        }
        return {c: format_cell(fixed[c] if c in fixed else self.values.get(c)) for c in columns}


def _bool(text: str, column: str) -> bool:
    if text not in ("true", "false"):
        raise ValueError(f"{column} must be true or false, got {text!r}")
    return text == "true"


def parse_row(cells: Mapping[str, str]) -> CaseRow:
    """A CaseRow from one row of cases.csv text; ValueError naming the bad cell."""
    values = {}
    for column, text in cells.items():
        if column in ID_COLUMNS or column in STATUS_COLUMNS or text in ("", None):
            continue
        try:
            values[column] = float(text)
        except ValueError:
            raise ValueError(f"{column} must be a number, got {text!r}") from None
    generation = cells.get("generation", "")
    return CaseRow(
        case_id=cells["case_id"],
        stage=cells["stage"],
        generation=int(generation) if generation not in ("", None) else None,
        feasible=_bool(cells.get("feasible", "false"), "feasible"),
        failed=_bool(cells.get("failed", "false"), "failed"),
        reason=cells.get("reason", "") or "",
        values=values,
    )


def row_from_result(row: Mapping) -> CaseRow:
    """A CaseRow from ``evaluate_case``'s dict, exactly as it reads back from the file."""
    return parse_row({k: format_cell(v) for k, v in row.items()})


def read_header(out_dir: str | Path) -> list[str]:
    """The column names of a results folder's cases.csv."""
    with open(Path(out_dir) / "cases.csv", encoding="utf-8", newline="") as fh:
        return next(csv.reader(fh), [])


def read_cases(out_dir: str | Path) -> list[CaseRow]:
    """Every row of ``out_dir``/cases.csv, typed."""
    with open(Path(out_dir) / "cases.csv", encoding="utf-8", newline="") as fh:
        return [parse_row(r) for r in csv.DictReader(fh)]
