"""First-order and total Sobol' indices of each objective, from a ``sobol_indices`` sweep.

The sampler (``cases.saltelli_points``) lays out Saltelli's sample of the design box,
case ``s<i>`` its row i; here the sweep's rows are read back in that order and SALib's
estimator (``SALib.analyze.sobol.analyze``, with bootstrap confidence intervals at 95 %)
apportions the variance of each objective among the variables.  The estimator needs
every case of the sample: a failed case (or an objective without a finite value) leaves
a hole no estimator of this scheme can fill, so the indices are then refused with the
reason, not imputed.  An objective that does not vary over the sample has no variance
to apportion and gets no indices either (its note says so).

sobol_indices.csv: objective, variable, S1, S1_conf, ST, ST_conf (one row per pair).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from design.study import Study, saltelli_cases
from optimisation.results.files import write_csv
from optimisation.results.rows import CaseRow
from optimisation.search.cases import salib_problem

SOBOL_NAME = "sobol_indices.csv"
SOBOL_COLUMNS = ["objective", "variable", "S1", "S1_conf", "ST", "ST_conf"]
#: Bootstrap resamples of SALib's confidence intervals, and their level.
RESAMPLES = 100
CONFIDENCE = 0.95


@dataclass(frozen=True)
class SobolIndices:
    """The indices of a ``sobol_indices`` study: ``rows`` as in sobol_indices.csv, or
    ``refused``, why none were computed; ``notes``, objectives left out and why."""

    samples: int
    cases: int
    rows: list[dict] = field(default_factory=list)
    refused: str | None = None
    notes: tuple[str, ...] = ()

    def line(self) -> str:
        """One line for the run's summary."""
        if self.refused:
            return f"Sobol' indices not computed: {self.refused}"
        text = f"Sobol' indices ({self.samples} samples, {self.cases} cases) in {SOBOL_NAME}"
        strongest = []
        for objective in dict.fromkeys(r["objective"] for r in self.rows):
            mine = [r for r in self.rows if r["objective"] == objective]
            top = max(mine, key=lambda r: r["ST"])
            strongest.append(f"{objective}: {top['variable']} ({_with_interval(top)})")
        if strongest:
            text += "; most influential (± 95 % interval) " + ", ".join(strongest)
        return text + "".join(f"; {n}" for n in self.notes)


def _with_interval(row: dict) -> str:
    """``ST 0.52 ± 0.08, S1 0.41 ± 0.06``: a row's indices, each with its interval."""
    return ", ".join(f"{k} {row[k]:.2f} ± {row[k + '_conf']:.2f}" for k in ("ST", "S1"))


def uses_sobol_indices(study: Study) -> bool:
    sampler = study.spec.sampler
    return sampler is not None and sampler.kind == "sobol_indices"


def _sample_index(row: CaseRow) -> int | None:
    """i of a sweep case ``s<i>`` (None for another id)."""
    digits = row.case_id[1:]
    return int(digits) if row.case_id.startswith("s") and digits.isdigit() else None


def _sample_rows(study: Study, rows: list[CaseRow]) -> tuple[list[CaseRow], str | None]:
    """The sweep rows in the sample's order, or why they are not Saltelli's whole sample."""
    expected = saltelli_cases(study.spec.sampler.samples, len(study.space.variables))
    sweep = {_sample_index(r): r for r in rows if r.stage == "sweep"}
    missing = [i for i in range(expected) if i not in sweep]
    if missing or len(sweep) != expected:
        return [], (
            f"the sweep holds {len(sweep)} of the sample's {expected} cases "
            f"(first missing: s{missing[0] if missing else '?'}); run the sweep to its end "
            "(armopt run or sweep, --resume to continue)"
        )
    ordered = [sweep[i] for i in range(expected)]
    failed = [r for r in ordered if r.failed]
    if failed:
        first = failed[0]
        return [], (
            f"{len(failed)} of the {expected} cases failed (first {first.case_id}: "
            f"{first.reason or 'no reason recorded'}); Saltelli's estimator needs every case "
            "of its sample and an imputed value would bias it, so no indices are given"
        )
    return ordered, None


def _objective_values(study: Study, ordered: list[CaseRow]) -> tuple[np.ndarray, str | None]:
    """(cases, objectives) values, or why one is not finite somewhere."""
    y = np.array([[r.number(o.metric) for o in study.spec.objectives] for r in ordered], float)
    bad = ~np.isfinite(y)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        metric = study.spec.objectives[j].metric
        return y, (
            f"{int(bad.any(axis=1).sum())} cases have no finite value of an objective "
            f"(first {ordered[i].case_id}: {metric}); Saltelli's estimator needs them all"
        )
    return y, None


def sobol_indices(study: Study, rows: list[CaseRow]) -> SobolIndices | None:
    """The study's Sobol' indices from its recorded rows (None: not a sobol_indices study)."""
    if not uses_sobol_indices(study):
        return None
    sampler = study.spec.sampler
    expected = saltelli_cases(sampler.samples, len(study.space.variables))
    ordered, why = _sample_rows(study, rows)
    if why is None:
        y, why = _objective_values(study, ordered)
    if why is not None:
        return SobolIndices(samples=sampler.samples, cases=expected, refused=why)
    out, notes = [], []
    for j, objective in enumerate(study.spec.objectives):
        if np.ptp(y[:, j]) == 0:
            notes.append(f"{objective.metric} is constant over the sample: no indices")
            continue
        out += _indices_of(study, objective.metric, y[:, j])
    return SobolIndices(samples=sampler.samples, cases=expected, rows=out, notes=tuple(notes))


def _indices_of(study: Study, metric: str, y: np.ndarray) -> list[dict]:
    """SALib's first-order and total indices of one objective, one row per variable."""
    from SALib.analyze import sobol

    problem = salib_problem(study)
    with warnings.catch_warnings():  # SALib's own notes on sample sizes go to the report
        warnings.simplefilter("ignore")
        si = sobol.analyze(
            problem,
            y,
            calc_second_order=True,
            num_resamples=RESAMPLES,
            conf_level=CONFIDENCE,
            # A Generator, not the int: SALib seeds its bootstrap only `if seed:`, so seed 0
            # (the default) drew the intervals from numpy's global state, different each run.
            # default_rng of a Generator is that Generator: any other seed draws as before.
            seed=np.random.default_rng(study.spec.sampler.seed),
        )
    return [
        {
            "objective": metric,
            "variable": name,
            "S1": float(si["S1"][k]),
            "S1_conf": float(si["S1_conf"][k]),
            "ST": float(si["ST"][k]),
            "ST_conf": float(si["ST_conf"][k]),
        }
        for k, name in enumerate(problem["names"])
    ]


def write_sobol_indices(out: Path, result: SobolIndices | None) -> None:
    """sobol_indices.csv when there are indices; otherwise no such file (a stale one from
    an earlier rebuild is removed, so no number outlives the rows it came from)."""
    path = Path(out) / SOBOL_NAME
    if result is None or result.refused or not result.rows:
        path.unlink(missing_ok=True)
        return
    write_csv(path, result.rows, SOBOL_COLUMNS)
