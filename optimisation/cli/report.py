"""`armopt report RESULTS_DIR`: rebuild pareto.csv, sensitivity.csv, the plots and report.html."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from design import ConfigError
from optimisation.cli.common import add_command, problem
from optimisation.cli.study import STOPPED, Terminated, print_summary, stop_signals


def register(sub) -> None:
    cmd = add_command(
        sub,
        "report",
        help="rebuild plots and report.html from a results folder",
        description="Rebuild pareto.csv, sensitivity.csv, the plots and report.html from the "
        "recorded cases, without running a case again (only the front's sensitivities are "
        "computed afresh).",
        epilog="example:\n  armopt report results/trallfa_counterweight",
    )
    cmd.add_argument("results", metavar="RESULTS_DIR")
    cmd.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Rebuild the folder's outputs holding its lock, so no run appends meanwhile; a failure
    (a full disk) or a signal ends it in one line."""
    from optimisation.results.provenance import RESOLVED_NAME
    from optimisation.results.recorder import RecorderError

    out = Path(args.results)
    if not (out / "cases.csv").is_file() or not (out / RESOLVED_NAME).is_file():
        raise ConfigError(
            [problem(str(out), "", "not a results folder (no cases.csv and study.resolved.yaml)")]
        )
    t0 = time.perf_counter()
    try:
        with stop_signals():
            summary = rebuild(out)
    except RecorderError as exc:
        raise ConfigError([problem(str(out), "", str(exc))]) from None
    except (KeyboardInterrupt, Terminated) as exc:
        what, code = STOPPED[type(exc)]
        print(
            f"{what}: the report of {out} is not rebuilt; cases.csv is untouched", file=sys.stderr
        )
        return code
    # An OSError (a full disk) is main's to report: one line, exit 1.
    summary = dataclasses.replace(summary, seconds=time.perf_counter() - t0)
    print_summary(summary, what="report rebuilt in ")
    return 0


def rebuild(out: Path):
    """pareto.csv, hypervolume.csv, the plots and report.html of a results folder, whatever
    the study's outputs said at run time."""
    from optimisation.results.provenance import load_resolved
    from optimisation.results.recorder import ResultsLock
    from optimisation.study_run import finish

    with ResultsLock(out):
        study = load_resolved(out)
        outputs = dataclasses.replace(study.spec.outputs, plots=True, report=True)
        study = dataclasses.replace(study, spec=dataclasses.replace(study.spec, outputs=outputs))
        return finish(study, out)
