"""`armopt report RESULTS_DIR`: rebuild pareto.csv, the plots and report.html."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from design import ConfigError
from optimisation.cli.common import add_command, problem


def register(sub) -> None:
    cmd = add_command(
        sub,
        "report",
        help="rebuild plots and report.html from a results folder",
        description="Rebuild pareto.csv, the plots and report.html from the recorded cases, "
        "without evaluating anything.",
        epilog="example:\n  armopt report results/trallfa_counterweight",
    )
    cmd.add_argument("results", metavar="RESULTS_DIR")
    cmd.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from optimisation.cli.study import print_summary
    from optimisation.results.provenance import RESOLVED_NAME, load_resolved
    from optimisation.search.flow import finish

    out = Path(args.results)
    if not (out / "cases.csv").exists() or not (out / RESOLVED_NAME).exists():
        raise ConfigError(
            [problem(str(out), "", "not a results folder (no cases.csv and study.resolved.yaml)")]
        )
    study = load_resolved(out)
    # The command rebuilds both, whatever the study's outputs said at run time.
    outputs = dataclasses.replace(study.spec.outputs, plots=True, report=True)
    study = dataclasses.replace(study, spec=dataclasses.replace(study.spec, outputs=outputs))
    print_summary(finish(study, out))
    return 0
