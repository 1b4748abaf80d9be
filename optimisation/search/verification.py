"""The front's verification: a batch-engine search's Pareto designs run again on Drake.

A study that searched at ``closed_loop`` on the batch engine (models/batch/) re-runs the
designs its ``verification.designs`` names (the front, or only its knee) on the Drake
engine, the reference physics, and writes ``verification.csv``: per design its case id,
each objective from both engines and their relative difference, |batch - drake| / |drake|
(0 when both are equal, inf when either is missing, as for a failed run).  The largest
difference goes into the summary and at the top of report.html, which say when it
exceeds ``verification.tolerance``.  A perfect-tracking front is already the reference
physics and is not verified.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from design import ConfigError, Problem
from design.study import Study
from optimisation.results.files import write_csv
from optimisation.results.rows import CaseRow, format_cell
from optimisation.search.cases import Case, objective_matrix
from optimisation.search.executors import Executor, Progress
from optimisation.search.pareto import knee_index, normalise

VERIFICATION_NAME = "verification.csv"
#: The engine the front is verified on.
REFERENCE_ENGINE = "drake"


def needs_verification(study: Study) -> bool:
    """Whether the study's front is verified: a closed-loop search on the batch engine
    whose ``verification.designs`` is not ``none``."""
    from optimisation.evaluation import uses_batch_engine

    return uses_batch_engine(study.spec.evaluation) and study.spec.verification.designs != "none"


def verified_rows(study: Study, front: list[CaseRow]) -> list[CaseRow]:
    """The front's rows to verify: all of them, at most ``max_designs`` of them spread
    along it (``spread_indices``, in the front's order), or only the knee."""
    v = study.spec.verification
    whole = v.max_designs is None or len(front) <= v.max_designs
    if not front or (v.designs == "front" and whole):
        return list(front)
    f, _ = objective_matrix(study, front)
    if v.designs == "knee":
        return [front[knee_index(f)]]
    return [front[i] for i in sorted(spread_indices(f, v.max_designs))]


def spread_indices(front: np.ndarray, count: int) -> list[int]:
    """``count`` indices of the front's points (n x objectives, minimised) spread along it:
    the knee first, then each objective's best (the front's ends), then greedily the point
    farthest, in objectives normalised to the front's range, from every point chosen (the
    farthest-point rule, a maximin design), the first of equals.  Deterministic, and the
    whole front when count >= n."""
    f = np.asarray(front, float)
    z = normalise(f, f.min(0), f.max(0))
    chosen = [knee_index(f)]
    for j in range(f.shape[1]):
        best = int(np.argmin(f[:, j]))
        if best not in chosen:
            chosen.append(best)
    chosen = chosen[:count]
    gap = np.min(np.linalg.norm(z[:, None, :] - z[None, chosen, :], axis=2), axis=1)
    while len(chosen) < min(count, len(f)):
        k = int(np.argmax(gap))
        chosen.append(k)
        gap = np.minimum(gap, np.linalg.norm(z - z[k], axis=1))
    return chosen


def row_case(study: Study, row: CaseRow) -> Case:
    """The case a recorded row is of (its design from the recorded variables), at the servo
    the batch engine's max_bandwidth search chose for it: the engines are compared on the
    same gains, and Drake does not repeat the search."""
    x = tuple(row.number(v.name) for v in study.space.variables)
    return Case(row.case_id, row.stage, row.generation, x, tuned_w=row.bandwidths())


def relative_difference(value: float | None, reference: float | None) -> float:
    """|value - reference| / |reference|; 0 when equal, inf when either is missing."""
    if value is None or reference is None or not math.isfinite(value):
        return math.inf
    if value == reference:
        return 0.0
    return abs(value - reference) / abs(reference) if reference != 0 else math.inf


def verification_columns(study: Study) -> list[str]:
    """verification.csv's header."""
    names = ["case_id"]
    for o in study.spec.objectives:
        names += [f"{o.metric}_batch", f"{o.metric}_drake", f"{o.metric}_relative_difference"]
    return [*names, "drake_failed", "drake_reason"]


def verify_front(
    study: Study, front: list[CaseRow], executor: Executor, out: Path, *, progress: bool = False
) -> None:
    """Run the designs to verify on Drake and write verification.csv (or remove a stale one
    when this study is not verified)."""
    path = Path(out) / VERIFICATION_NAME
    if not needs_verification(study):
        path.unlink(missing_ok=True)
        return
    rows = verified_rows(study, front)
    if _already_verified(study, rows, path):
        return  # a finished study run again: its front and verification are as they were
    drake = {}
    bar = Progress(len(rows), "verify on drake", progress)
    try:
        for row in executor.map([row_case(study, r) for r in rows], REFERENCE_ENGINE):
            drake[row["case_id"]] = row
            bar.update()
    finally:
        bar.close()
    records = [_record(study, row, drake[row.case_id]) for row in rows]
    cells = [{k: format_cell(v) for k, v in r.items()} for r in records]
    write_csv(path, cells, verification_columns(study))


def _already_verified(study: Study, rows: list[CaseRow], path: Path) -> bool:
    """Whether ``path`` holds exactly these rows' verification: the same case ids in the same
    order, each objective's batch value as the row records it (written with repr, so text
    equality is value equality), under this study's header.  Anything else, an unreadable
    file too, is verified again."""
    try:
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            old = list(reader)
            header = reader.fieldnames
    except (OSError, UnicodeDecodeError, csv.Error):
        return False
    if header != verification_columns(study) or [r["case_id"] for r in old] != [
        r.case_id for r in rows
    ]:
        return False
    return all(
        o[f"{m.metric}_batch"] == format_cell(r.values.get(m.metric))
        for o, r in zip(old, rows)
        for m in study.spec.objectives
    )


def _record(study: Study, row: CaseRow, drake: dict) -> dict:
    """One line of verification.csv: the objectives of both engines and their difference."""
    out: dict = {"case_id": row.case_id}
    for o in study.spec.objectives:
        batch, reference = row.values.get(o.metric), drake.get(o.metric)
        out[f"{o.metric}_batch"] = batch
        out[f"{o.metric}_drake"] = reference
        out[f"{o.metric}_relative_difference"] = relative_difference(batch, reference)
    out["drake_failed"] = bool(drake.get("failed"))
    out["drake_reason"] = drake.get("reason", "")
    return out


@dataclass(frozen=True)
class VerificationSummary:
    """The largest relative difference of verification.csv, where it is, and the tolerance;
    ``cap``: the study's verification.max_designs (None: the whole front is verified)."""

    designs: int
    largest: float
    case_id: str
    metric: str
    tolerance: float
    cap: int | None = None

    @property
    def within(self) -> bool:
        return self.largest <= self.tolerance

    def line(self) -> str:
        """One sentence for the summary and the report."""
        if not self.designs:
            return "verification on drake: no front design to verify (the front is empty)"
        verdict = "within" if self.within else "EXCEEDS"
        where = f" ({self.metric} of {self.case_id})" if self.case_id else ""
        spread = ""
        if self.cap is not None and self.designs >= self.cap:
            spread = f" (at most {self.cap}, spread along the front: verification.max_designs)"
        return (
            f"verification on drake of {self.designs} front design"
            f"{'s' if self.designs > 1 else ''}{spread}: largest relative "
            f"difference {self.largest:.2g}{where}, {verdict} the tolerance {self.tolerance:g}"
        )


def _refused(path: Path, line: int | None, reason: str) -> ConfigError:
    """verification.csv holds what armopt did not write: the file, the line and why."""
    return ConfigError([Problem(str(path), f"line {line}" if line else "", reason)])


def _difference(path: Path, line: int, column: str, text: str) -> float:
    """A relative difference as armopt writes it: a number >= 0, or inf (a run missing)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not value >= 0:  # NaN, a negative or a word: not a difference armopt wrote
        raise _refused(path, line, f"{column} must be a number >= 0 or inf, got {text!r}")
    return value


def _verification_lines(study: Study, path: Path) -> list[dict[str, str]] | None:
    """verification.csv's lines under its header (None when there is no file); ConfigError
    naming the line for a header or line armopt did not write."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            records = list(csv.reader(fh))
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise _refused(path, None, f"cannot read file: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise _refused(path, None, "is not UTF-8 text") from None
    except csv.Error as exc:
        raise _refused(path, None, f"is not CSV: {exc}") from None
    header = verification_columns(study)
    if not records or records[0] != header:
        raise _refused(path, 1, "is not the header of this study's verification.csv")
    lines = []
    for number, fields in enumerate(records[1:], start=2):
        if len(fields) != len(header):
            reason = f"has {len(fields)} fields, the header {len(header)}"
            raise _refused(path, number, reason)
        lines.append(dict(zip(header, fields)))
    return lines


def read_verification(study: Study, out: Path) -> VerificationSummary | None:
    """verification.csv's summary, or None when the folder holds none.  A file armopt did
    not write (another header, a torn line, a difference that is not a number) is refused,
    naming its line: read as an infinite difference it would flag a front falsely."""
    path = Path(out) / VERIFICATION_NAME
    lines = _verification_lines(study, path)
    if lines is None:
        return None
    largest, case_id, metric = 0.0, "", ""
    for number, line in enumerate(lines, start=2):
        if not line["case_id"].strip():
            raise _refused(path, number, "case_id is empty")
        for o in study.spec.objectives:
            column = f"{o.metric}_relative_difference"
            value = _difference(path, number, column, line[column])
            if value > largest or not case_id:
                largest, case_id, metric = value, line["case_id"], o.metric
    v = study.spec.verification
    cap = v.max_designs if v.designs == "front" else None
    return VerificationSummary(len(lines), largest, case_id, metric, v.tolerance, cap)
