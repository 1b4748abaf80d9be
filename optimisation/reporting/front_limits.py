"""What the front says about the study's box: the bounds and constraints it presses on.

A front whose designs sit at a variable's bound is shaped by the box, not by the
physics: the objectives would improve past it.  For each variable and side, the share
of front designs within ``TOLERANCE`` of the range from the bound; over half, the run's
summary and the top of report.html say so.  For each constraint and side (min, max),
the front designs whose margin is within ``TOLERANCE`` of the bound's size (of the
metric's spread over the evaluated cases for a bound of 0), and the margins' minimum
and median.  A pass/fail metric (every evaluated value 0 or 1) is satisfied at equality
by every design that passes, so its margin cannot say whether it binds: it is listed
with a note and no count.

front_limits.csv: one row per variable side and constraint side.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from optimisation.reporting.units import fmt, unit_of, with_unit
from optimisation.results.files import write_csv
from optimisation.results.rows import CaseRow

LIMITS_NAME = "front_limits.csv"
LIMITS_COLUMNS = [
    "kind",
    "name",
    "side",
    "bound",
    "tolerance",
    "front_designs",
    "at_bound",
    "share",
    "margin_min",
    "margin_median",
    "limits_front",
    "note",
]
#: "At the bound": within 1 % of the variable's range (of the constraint's bound).  NSGA-II's
#: polynomial mutation approaches a bound without landing on it: on the default study's
#: front 19 of 49 designs lie within 1e-3 of link3.mass_kg's range of its lower bound, 42
#: within 1e-2 (0.16 kg of 4-20 kg), so 1e-3 would call a front pressed on a bound free.
TOLERANCE = 0.01
_SYMBOL = {"lower": ">=", "upper": "<=", "min": ">=", "max": "<="}


@dataclass(frozen=True)
class Limit:
    """One side of a variable's bounds or of a constraint, against the front."""

    kind: str  # "variable" | "constraint"
    name: str  # the variable's dotted path, or the constraint's metric
    side: str  # "lower" | "upper" (a variable), "min" | "max" (a constraint)
    bound: float
    tolerance: float  # absolute, in the variable's or metric's unit
    front_designs: int
    at_bound: int | None  # None: a pass/fail metric, whose margin says nothing
    margin_min: float  # distance of the front designs from the bound (>= 0 inside)
    margin_median: float
    unit_name: str  # the column whose suffix gives the unit
    note: str = ""

    @property
    def share(self) -> float:
        if self.at_bound is None or self.front_designs == 0:
            return math.nan
        return self.at_bound / self.front_designs

    @property
    def limits_front(self) -> bool:
        """Over half of the front at this bound (a variable) or active on it (a constraint)."""
        return self.at_bound is not None and 2 * self.at_bound > self.front_designs

    def sentence(self) -> str:
        """The warning for the summary and the report."""
        unit = unit_of(self.unit_name)
        bound = f"`{self.name}` {_SYMBOL[self.side]} {self.bound:g}" + (f" {unit}" if unit else "")
        counts = f"{self.at_bound} of {self.front_designs} front designs"
        if self.kind == "variable":
            return (
                f"the front is limited by {bound} ({counts} within {TOLERANCE:.0%} of the "
                "range from it): widen the bound or make it a constraint"
            )
        margins = (
            f"margin min {with_unit(self.margin_min, self.unit_name)}, "
            f"median {with_unit(self.margin_median, self.unit_name)}"
        )
        if self.limits_front:
            return f"the front is limited by constraint {bound}: active on {counts} ({margins})"
        return f"constraint {bound} is active on {counts} ({margins})"

    def csv_row(self) -> dict:
        row = asdict(self)
        del row["unit_name"]
        row["share"] = "" if math.isnan(self.share) else self.share
        row["at_bound"] = "" if self.at_bound is None else self.at_bound
        row["limits_front"] = self.limits_front
        return row


def _margins(values: np.ndarray) -> tuple[float, float]:
    values = values[np.isfinite(values)]
    if not len(values):
        return math.nan, math.nan
    return float(values.min()), float(np.median(values))


def variable_limits(study, front: list[CaseRow]) -> list[Limit]:
    """Each variable's lower and upper bound against the front's designs."""
    out = []
    for var in study.space.variables:
        if var.choices is not None:  # a choice by name has no bounds to press on
            continue
        lo, hi = var.bounds
        x = np.array([r.number(var.name) for r in front], float)
        tol = TOLERANCE * (hi - lo)
        for side, margin, bound in (("lower", x - lo, lo), ("upper", hi - x, hi)):
            at = _at_bound(margin, tol)
            out.append(_limit("variable", var.path, side, bound, tol, margin, at, var.name))
    return out


def _at_bound(margin: np.ndarray, tol: float) -> int:
    """How many front designs lie within ``tol`` of the bound."""
    return int(np.sum(np.isfinite(margin) & (margin <= tol)))


def _limit(kind, name, side, bound, tol, margin, at, unit_name, note="") -> Limit:
    """One side's Limit from the front's margins to it."""
    low, median = _margins(margin)
    return Limit(
        kind=kind,
        name=name,
        side=side,
        bound=float(bound),
        tolerance=tol,
        front_designs=len(margin),
        at_bound=at,
        margin_min=low,
        margin_median=median,
        unit_name=unit_name,
        note=note,
    )


def _evaluated(cases: list[CaseRow], metric: str) -> np.ndarray:
    """The finite values of ``metric`` over the cases that were evaluated."""
    values = np.array([r.number(metric) for r in cases if not r.failed], float)
    return values[np.isfinite(values)]


def _is_flag(cases: list[CaseRow], metric: str) -> bool:
    """Every evaluated value of ``metric`` is 0 or 1 (a pass/fail metric)."""
    values = _evaluated(cases, metric)
    return bool(len(values)) and bool(np.isin(values, (0.0, 1.0)).all())


def _scale(cases: list[CaseRow], metric: str, bound: float) -> float:
    """The size the constraint's tolerance is relative to: |bound|, or for a bound of 0
    the metric's spread over the evaluated cases."""
    if bound != 0:
        return abs(bound)
    values = _evaluated(cases, metric)
    return float(np.ptp(values)) if len(values) else 0.0


def constraint_limits(study, front: list[CaseRow], cases: list[CaseRow]) -> list[Limit]:
    """Each constraint's min and max against the front's designs (``cases``: every
    evaluated row, for the tolerance's scale and to recognise a pass/fail metric)."""
    out = []
    for c in study.spec.constraints:
        value = np.array([r.number(c.metric) for r in front], float)
        flag = _is_flag(cases, c.metric)
        for side, bound in (("min", c.min), ("max", c.max)):
            if bound is None:
                continue
            margin = value - bound if side == "min" else bound - value
            tol = TOLERANCE * _scale(cases, c.metric, bound)
            at = None if flag else _at_bound(margin, tol)
            note = "a pass/fail metric (0 or 1): its margin cannot say whether it binds"
            out.append(
                _limit(
                    "constraint",
                    c.metric,
                    side,
                    bound,
                    tol,
                    margin,
                    at,
                    c.metric,
                    note if flag else "",
                )
            )
    return out


def front_limits(study, front: list[CaseRow], cases: list[CaseRow]) -> list[Limit]:
    """Every variable side, then every constraint side (none without a front)."""
    if not front:
        return []
    return variable_limits(study, front) + constraint_limits(study, front, cases)


def warnings_of(limits: list[Limit]) -> list[str]:
    """The sentences to show: variables with over half the front at a bound, constraints
    active on any front design."""
    shown = [
        lim
        for lim in limits
        if (lim.limits_front if lim.kind == "variable" else bool(lim.at_bound))
    ]
    return [lim.sentence() for lim in shown]


def write_front_limits(out: Path, limits: list[Limit]) -> Path:
    return write_csv(Path(out) / LIMITS_NAME, [lim.csv_row() for lim in limits], LIMITS_COLUMNS)


def limits_table_cells(limit: Limit) -> list[str]:
    """A row of the report's table: numbers as text."""
    share = "—" if math.isnan(limit.share) else f"{limit.share:.0%}"
    at = "—" if limit.at_bound is None else f"{limit.at_bound} / {limit.front_designs}"
    return [
        limit.kind,
        limit.name,
        f"{_SYMBOL[limit.side]} {fmt(limit.bound, 4)}",
        at,
        share,
        fmt(limit.margin_min, 4),
        fmt(limit.margin_median, 4),
        limit.note,
    ]
