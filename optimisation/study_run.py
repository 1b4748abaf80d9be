"""`armopt run | sweep | optimise | report`: a study from its file to its results folder.

results/<study>/
  cases.csv            one row per case, appended as it finishes (resumable)
  pareto.csv           the non-dominated feasible cases
  hypervolume.csv      the optimiser's hypervolume per generation (and the sweep's)
  study.resolved.yaml  the study with defaults filled in, inline design and task,
                       package versions, git commit and seeds
  verification.csv     the front's designs on drake (a closed-loop search on the batch engine)
  sensitivity.csv      exact d objective / d variable of the knee and each objective's best
  front_limits.csv     the variable bounds and constraints the front presses on
  sobol_indices.csv    first-order and total Sobol' indices (sampler kind sobol_indices)
  *.png, report.html   plots and the report (`armopt report` rebuilds them)

The flow: the baseline case, the sampler's cases, then the NSGA-II generations, each
row recorded as it finishes; on the batch engine the front's designs run again on
drake (search/verification.py); then the front, the hypervolume history and the report,
all from cases.csv (and verification.csv).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from design import ConfigError
from design.study import Study
from optimisation.results.files import write_csv, write_text_atomically
from optimisation.results.provenance import (
    RESOLVED_NAME,
    difference_text,
    read_resolved,
    resolved_document,
    rows_deciding,
)
from optimisation.results.recorder import CaseRecorder, RecorderError, ResultsLock
from optimisation.results.rows import CaseRow, CasesFile, read_cases, read_header
from optimisation.search.cases import check_study, columns, sweep_cases
from optimisation.search.executors import Executor, run_cases
from optimisation.search.fronts import (
    HYPERVOLUME_COLUMNS,
    baseline_case,
    hypervolume_history,
    pareto_rows,
    searched,
)
from optimisation.search.memory import check_memory
from optimisation.search.nsga2 import optimise
from optimisation.search.sobol_indices import sobol_indices, write_sobol_indices
from optimisation.search.verification import (
    VerificationSummary,
    needs_verification,
    read_verification,
    verify_front,
)


def _holds_cases(path: Path) -> bool:
    """Whether cases.csv has anything after its header line."""
    try:
        with open(path, "rb") as fh:
            fh.readline()
            return bool(fh.read(1))
    except FileNotFoundError:
        return False


def _check_resume(out: Path, document: dict) -> None:
    """Refuse to resume into a folder whose study.resolved.yaml is another study's, or
    whose cases cannot be checked against this study (that file missing or broken)."""
    if not (out / RESOLVED_NAME).exists():
        if _holds_cases(out / "cases.csv"):
            raise RecorderError(
                f"{out} holds cases but no {RESOLVED_NAME}, which says what study they are "
                "of, so they cannot be checked against this one; restore it, or choose "
                "another --out folder"
            )
        return
    previous = read_resolved(out)  # ConfigError naming the file if it is broken
    if rows_deciding(previous["study"]) != rows_deciding(document["study"]):
        where = difference_text(previous["study"], document["study"])
        raise RecorderError(
            f"{out} holds results of a different study ({RESOLVED_NAME} there, this run "
            f"here: {where}); choose another --out folder"
        )


def run_study(
    study: Study,
    *,
    mode: str = "run",
    workers: int = 1,
    resume: bool = False,
    dask: str | None = None,
    out_dir: Path | None = None,
    progress: bool = True,
    report: bool = True,
    batch_size: int | None = None,
) -> StudySummary:
    """Sweep and/or optimise as ``mode`` says (run: both the file asks for), holding the
    results folder's lock throughout.  Everything that can refuse the run (the folder, its
    cases, the executor) does so before the first write; an interrupted or failed run ends
    its workers at once and keeps every row written.  ``batch_size``: cases a worker
    evaluates together (default: executors.BATCH_CASES on the batch engine, else 1)."""
    check_study(study)
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    check_memory(study, workers=workers, batch_size=batch_size, dask=dask)  # before any work
    t0 = time.perf_counter()
    out = Path(out_dir) if out_dir else Path(study.out_dir)
    document = resolved_document(study)
    with ResultsLock(out):
        if resume:
            _check_resume(out, document)
        # Reads only: refuses a folder that already holds cases (without --resume) or
        # holds lines armopt did not write, before anything is written.
        recorder = CaseRecorder(out / "cases.csv", columns(study), resume=resume)
        # Fails before any write.
        executor = Executor(study, workers=workers, dask=dask, batch_size=batch_size)
        try:
            with recorder:
                if not (resume and (out / RESOLVED_NAME).exists()):
                    text = yaml.safe_dump(document, sort_keys=False)
                    write_text_atomically(out / RESOLVED_NAME, text)
                _run_stages(study, mode, recorder, executor, progress=progress)
            _verify(study, out, executor, progress=progress)
        except BaseException:
            executor.close(abort=True)
            raise
        executor.close()
        try:
            return finish(study, out, seconds=time.perf_counter() - t0, report=report)
        except OSError as exc:  # every case is recorded: only the outputs are missing
            raise ReportError(exc) from exc


class ReportError(Exception):
    """A run whose cases are all recorded could not write its outputs (pareto.csv, plots,
    report.html): a full disk, say.  ``error`` is the OSError; `armopt report` writes them
    again once it is fixed."""

    def __init__(self, error: OSError):
        super().__init__(str(error))
        self.error = error


def _verify(study: Study, out: Path, executor: Executor, *, progress: bool) -> None:
    """The front's designs on drake, into verification.csv (search/verification.py)."""
    front = pareto_rows(study, read_cases(out)) if needs_verification(study) else []
    verify_front(study, front, executor, out, progress=progress)


def _run_stages(
    study: Study, mode: str, recorder: CaseRecorder, executor: Executor, *, progress: bool
) -> None:
    """The baseline, then the sampler's cases, then the optimiser's, as ``mode`` says."""
    run_cases([baseline_case(study)], recorder, executor, desc="baseline", progress=False)
    if mode in ("run", "sweep") and study.spec.sampler is not None:
        run_cases(sweep_cases(study), recorder, executor, desc="sweep", progress=progress)
    if mode in ("run", "optimise") and study.spec.optimiser is not None:
        optimise(study, recorder, executor, progress=progress)


def kept_cases(out: Path) -> int:
    """How many whole rows ``out``/cases.csv holds (0 if none or unreadable): what an
    interrupted run says it kept."""
    try:
        return sum(1 for _ in CasesFile(Path(out) / "cases.csv").rows())
    except (OSError, ConfigError):
        return 0


def finish(study: Study, out: Path, *, seconds: float = 0.0, report: bool = True) -> StudySummary:
    """pareto.csv, hypervolume.csv and the plots and report the study asks for, from
    cases.csv (``report=False``: neither plots nor report)."""
    # Read first: a verification.csv armopt did not write is refused before any file here
    # is rewritten (and before the plots' seconds of work).
    verification = read_verification(study, out)
    rows = read_cases(out)
    header = read_header(out) if rows else columns(study)
    front = pareto_rows(study, rows)
    write_csv(out / "pareto.csv", [r.cells(header) for r in front], header)
    history = hypervolume_history(study, rows)
    write_csv(out / "hypervolume.csv", history, HYPERVOLUME_COLUMNS)
    # Sensitivities of the knee and each objective's best: exact ones and the closed-loop
    # metrics' finite differences (one batch for all cases).
    from optimisation.reporting.recommendation import recommend
    from optimisation.reporting.study_results import sort_results
    from optimisation.sensitivity import default_cases, write_sensitivities

    write_sensitivities(study, out, default_cases(study, front))
    results = sort_results(study, rows, front)  # once, for the summary and the report
    chosen = recommend(study, results)
    limits, sobol, notes = _front_limits_and_indices(study, out, rows, front, chosen)
    if report and study.spec.outputs.report:
        from optimisation.reporting.study_html import build_report

        build_report(
            study,
            out,
            rows=rows,
            front=front,
            history=history,
            limits=limits,
            sobol=sobol,
            results=results,
            recommendation=chosen,
        )
    elif report and study.spec.outputs.plots:
        from optimisation.reporting.study_plots import write_plots_of

        out.mkdir(parents=True, exist_ok=True)
        write_plots_of(results, out, history)
    cases = searched(rows)
    return StudySummary(
        verification=verification,
        cases=len(cases),
        failed=sum(r.failed for r in cases),
        feasible=sum(r.feasible for r in cases),
        pareto=len(front),
        out_dir=out,
        seconds=seconds,
        hypervolume_history=history,
        notes=notes,
    )


def _front_limits_and_indices(
    study: Study, out: Path, rows: list[CaseRow], front: list[CaseRow], chosen
):
    """front_limits.csv (the bounds and constraints the front presses on) and, for a
    sobol_indices sweep, sobol_indices.csv; both returned for the report, with the
    summary's lines: the recommendation (``chosen``) first, then the limits and the
    indices."""
    from optimisation.reporting.front_limits import front_limits, warnings_of, write_front_limits
    from optimisation.reporting.infeasibility import no_feasible_note

    limits = front_limits(study, front, searched(rows))
    write_front_limits(out, limits)
    sobol = sobol_indices(study, rows)
    write_sobol_indices(out, sobol)
    nothing = no_feasible_note(study, searched(rows))
    notes = ((chosen.line(),) if chosen else ()) + ((nothing,) if nothing else ())
    notes += tuple(warnings_of(limits))
    return limits, sobol, notes + ((sobol.line(),) if sobol else ())


@dataclass(frozen=True)
class StudySummary:
    cases: int
    failed: int
    feasible: int
    pareto: int
    out_dir: Path
    seconds: float
    hypervolume_history: list[dict]
    verification: VerificationSummary | None = None  # the front on drake (batch studies)
    #: Lines after the counts: the recommended design against the baseline
    #: (reporting/recommendation.py), the bounds and constraints limiting the front
    #: (reporting/front_limits.py) and the Sobol' indices' line (search/sobol_indices.py).
    notes: tuple[str, ...] = ()

    def hypervolume_lines(self) -> list[str]:
        """The sweep's front hypervolume and the optimiser's after its last generation,
        both on the same normalisation, and their ratio."""
        sweep = [h for h in self.hypervolume_history if h["stage"] == "sweep"]
        opt = [h for h in self.hypervolume_history if h["stage"] == "optimise"]
        lines = []
        if sweep:
            first = sweep[0]
            lines.append(
                f"sweep front: hypervolume {first['hypervolume']:.4f} "
                f"({first['evaluations']} cases)"
            )
        if opt:
            last = opt[-1]
            text = (
                f"NSGA-II front after {len(opt)} generations: {last['hypervolume']:.4f} "
                f"({last['evaluations']} cases)"
            )
            if sweep and sweep[0]["hypervolume"] > 0:
                text += f", {last['hypervolume'] / sweep[0]['hypervolume']:.1%} of the sweep's"
            lines.append(text)
        return lines
