"""What a level variable's choices do (``evaluation.controller: [...]`` in a study).

Two questions, answered from the recorded rows only (nothing is evaluated here):

* the best design under each choice: for every choice, its feasible cases, the size of its
  own Pareto front, and its best value of each objective with the case that has it;
* whether the best choice changes with the design: the cases are grouped by their design
  (every other variable's value), and for each objective the choice with the best feasible
  value wins the design; a choice that wins some designs and loses others means the best
  controller depends on the design.  Only designs run under at least two choices count
  (a full-factorial grid runs each design under every choice).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from optimisation.reporting.units import with_unit
from optimisation.results.rows import CaseRow
from optimisation.search.pareto import non_dominated


@dataclass(frozen=True)
class ChoiceBest:
    """One choice of a level variable: its cases, feasible cases, own front and best
    value per objective ``(value, case_id)`` (None when it has no feasible case)."""

    choice: str
    cases: int
    feasible: int
    front: int
    best: dict[str, tuple[float, str] | None]


@dataclass(frozen=True)
class Winners:
    """For one objective: over how many designs the choices were compared, and how many
    each choice won."""

    metric: str
    direction: str  # minimize | maximize
    designs: int
    # Per winner: a choice, or choices sharing the best value joined by " = " (sliding mode
    # inside its boundary layer is the PD servo: the two tie rather than one winning on
    # rounding); designs where every choice ties are ``ties``, not wins.
    wins: dict[str, int]
    ties: int = 0  # designs where every choice gives the same value (to TIE_REL)

    @property
    def depends_on_design(self) -> bool:
        """Whether more than one choice is best somewhere."""
        return sum(1 for n in self.wins.values() if n) > 1


@dataclass(frozen=True)
class LevelSummary:
    """What one level variable's choices do."""

    path: str
    choices: list[ChoiceBest]
    winners: list[Winners]


#: Values within this relative difference of the best are the same value.
TIE_REL = 1e-9


def tied(values: list[float]) -> list[int]:
    """Indices of ``values`` (minimised) within TIE_REL of the smallest."""
    best = min(values)
    # v == best first: +inf ties +inf (a missing value on every choice), where inf - inf is NaN.
    return [
        i for i, v in enumerate(values) if v == best or v - best <= TIE_REL * max(abs(best), 1e-300)
    ]


def _minimised(study, row: CaseRow) -> list[float]:
    """The row's objectives as minimisation (+inf where missing)."""
    out = []
    for o in study.spec.objectives:
        value = row.number(o.metric)
        value = math.inf if math.isnan(value) else value
        out.append(-value if o.direction == "maximize" else value)
    return out


def _choice_best(study, var, index: int, rows: list[CaseRow]) -> ChoiceBest:
    mine = [r for r in rows if r.number(var.name) == index]
    feasible = [r for r in mine if r.feasible]
    best: dict[str, tuple[float, str] | None] = {}
    for j, o in enumerate(study.spec.objectives):
        if not feasible:
            best[o.metric] = None
            continue
        row = min(feasible, key=lambda r: _minimised(study, r)[j])
        best[o.metric] = (row.number(o.metric), row.case_id)
    f = np.array([_minimised(study, r) for r in feasible], dtype=float)
    front = int(non_dominated(f).sum()) if len(f) else 0
    return ChoiceBest(var.choices[index], len(mine), len(feasible), front, best)


def _design_key(study, var, row: CaseRow) -> tuple:
    """The row's design: every other variable's value (12 significant digits)."""
    return tuple(
        float(f"{row.number(v.name):.12g}") for v in study.space.variables if v.path != var.path
    )


def _winners(study, var, rows: list[CaseRow]) -> list[Winners]:
    groups: dict[tuple, list[CaseRow]] = {}
    for r in rows:
        if r.feasible:
            groups.setdefault(_design_key(study, var, r), []).append(r)
    compared = [g for g in groups.values() if len({r.number(var.name) for r in g}) >= 2]
    out = []
    for j, o in enumerate(study.spec.objectives):
        wins: Counter = Counter({c: 0 for c in var.choices})
        ties = 0
        for group in compared:
            values = [_minimised(study, r)[j] for r in group]
            best = tied(values)
            if len(best) == len(group):
                ties += 1  # a property of the design, not of the choice: nobody wins
                continue
            names = sorted(group[i].number(var.name) for i in best)
            wins[" = ".join(var.choice(k) for k in names)] += 1
        out.append(Winners(o.metric, o.direction, len(compared), dict(wins), ties))
    return out


def level_summaries(study, rows: list[CaseRow]) -> list[LevelSummary]:
    """One summary per level variable of the study, from its searched rows."""
    searched = [r for r in rows if r.stage != "baseline"]
    out = []
    for var in study.space.variables:
        if var.choices is None:
            continue
        choices = [_choice_best(study, var, i, searched) for i in range(len(var.choices))]
        out.append(LevelSummary(var.path, choices, _winners(study, var, searched)))
    return out


def level_sentences(summary: LevelSummary) -> list[str]:
    """Plain sentences: the best choice per objective, and whether it changes with design."""
    out = []
    for w in summary.winners:
        best = [
            (c.best[w.metric], c.choice) for c in summary.choices if c.best[w.metric] is not None
        ]
        if not best:
            out.append(f"No feasible case, so nothing is known of {w.metric} per choice.")
            continue
        sign = -1.0 if w.direction == "maximize" else 1.0
        first = tied([sign * b[0][0] for b in best])
        (value, case_id), choice = best[first[0]]
        choice = " = ".join(best[i][1] for i in first)
        if w.designs and w.ties == w.designs:
            out.append(
                f"{w.metric}: the best feasible design has {with_unit(value, w.metric)} "
                f"({case_id}); it is the same under every choice on all {w.designs} designs "
                "compared (a property of the design, not of the choice)."
            )
            continue
        text = (
            f"{w.metric}: the best feasible design overall runs {choice} "
            f"({with_unit(value, w.metric)}, {case_id})"
        )
        if w.designs:
            ranked = sorted(
                ((c, n) for c, n in w.wins.items() if n or " = " not in c), key=lambda kv: -kv[1]
            )
            shares = ", ".join(f"{c} {n}" for c, n in ranked)
            verdict = "depends on the design" if w.depends_on_design else "is the same everywhere"
            text += f"; design by design ({w.designs} designs), the best choice {verdict}: {shares}"
            if w.ties:
                text += f" ({w.ties} ties)"
        out.append(text + ".")
    return out
