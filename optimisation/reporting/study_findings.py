"""What the front says: one sentence per objective, from the numbers on the front."""

from __future__ import annotations

import math

from optimisation.reporting.study_results import StudyResults, number_of
from optimisation.reporting.units import fmt, unit_of, with_unit


def _change(name: str, before: float, after: float) -> str:
    """'lowers name from a to b unit (-x %)'."""
    unit = unit_of(name)
    if after == before:
        return f"leaves {name} unchanged at {with_unit(before, name)}"
    verb = "lowers" if after < before else "raises"
    text = f"{verb} {name} from {fmt(before)} to {fmt(after)}" + (f" {unit}" if unit else "")
    if before != 0:
        text += f" ({(after - before) / abs(before) * 100:+.0f} %)"
    return text


def _join_clauses(clauses: list[str]) -> str:
    if len(clauses) <= 1:
        return "".join(clauses)
    return ", ".join(clauses[:-1]) + " and " + clauses[-1]


def findings(res: StudyResults) -> list[tuple[str, str]]:
    """One sentence per objective, from the numbers on the front: [(metric, sentence)]."""
    out = []
    knee = res.knee_row
    for metric, direction in res.objectives:
        better = "highest" if direction == "maximize" else "lowest"
        if knee is None:
            out.append((metric, f"No feasible case, so the front says nothing about {metric} yet."))
            continue
        best = res.front[res.best[metric]]
        others = [m for m, _ in res.objectives if m != metric]
        if not others:
            text = (
                f"The {better} {metric} among the feasible cases is "
                f"{with_unit(number_of(best, metric), metric)} ({best.case_id})"
            )
            if res.baseline is not None and math.isfinite(number_of(res.baseline, metric)):
                text += f"; the baseline ({res.baseline_label}) has " + with_unit(
                    number_of(res.baseline, metric), metric
                )
            out.append((metric, text + "."))
        elif len(res.front) == 1:
            out.append(
                (
                    metric,
                    f"The front is a single design ({best.case_id}), best on every objective "
                    f"at once: {metric} = {with_unit(number_of(best, metric), metric)}.",
                )
            )
        elif best is knee:
            values = ", ".join(f"{m} {with_unit(number_of(knee, m), m)}" for m in others)
            out.append(
                (
                    metric,
                    f"The knee ({knee.case_id}) is also the design with the {better} {metric} "
                    f"on the front, {with_unit(number_of(knee, metric), metric)} (with {values}).",
                )
            )
        else:
            first = _change(metric, number_of(knee, metric), number_of(best, metric))
            first = first.replace(f" {metric} ", " it ", 1)
            rest = [_change(m, number_of(knee, m), number_of(best, m)) for m in others]
            out.append(
                (
                    metric,
                    f"Going from the knee ({knee.case_id}) to the best {metric} design "
                    f"({best.case_id}) {_join_clauses([first, *rest])}.",
                )
            )
    return out
