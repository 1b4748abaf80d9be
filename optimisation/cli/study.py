"""`armopt run | sweep | optimise STUDY`: a study, or an analysis study (studies/paper/)."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from design import ConfigError
from optimisation.cli.common import add_command, problem

MODES = (
    ("run", "sweep and optimise, as the study file says"),
    ("sweep", "evaluate the study's sampler cases only"),
    ("optimise", "run the study's NSGA-II search only"),
)


def register(sub) -> None:
    for name, what in MODES:
        cmd = add_command(
            sub,
            name,
            help=what,
            description=f"Study: {what}. Cases are appended to cases.csv as they finish; "
            "pareto.csv, plots and report.html follow.",
            epilog=f"example:\n  armopt {name} studies/trallfa_counterweight.yaml --workers 2",
        )
        cmd.add_argument("study", help="study YAML file")
        cmd.add_argument(
            "--workers", type=int, default=1, metavar="N", help="worker processes (default 1)"
        )
        cmd.add_argument(
            "--resume", action="store_true", help="continue an interrupted run in --out"
        )
        cmd.add_argument(
            "--out", metavar="DIR", help="results folder (default results/<study name>)"
        )
        cmd.add_argument(
            "--override",
            action="append",
            metavar="KEY.PATH=VALUE",
            help="change a study key (repeatable)",
        )
        cmd.add_argument(
            "--dask", metavar="local|ADDRESS", help="run on a Dask cluster (local: a LocalCluster)"
        )
        cmd.add_argument("--quiet", action="store_true", help="no progress bar")
        if name == "run":
            cmd.add_argument(
                "--quick",
                action="store_true",
                help="analysis studies: the reduced version the tests run",
            )
        cmd.set_defaults(func=run)


def parse_overrides(pairs: list[str] | None) -> dict:
    """--override key.path=value pairs, values parsed as YAML (numbers, lists, names)."""
    import yaml

    out = {}
    for pair in pairs or []:
        if "=" not in pair:
            raise ConfigError([problem("--override", pair, "expected key.path=value")])
        key, _, text = pair.partition("=")
        try:
            out[key.strip()] = yaml.safe_load(text)
        except yaml.YAMLError:
            raise ConfigError(
                [problem("--override", key, f"value {text!r} is not valid YAML")]
            ) from None
    return out


def print_summary(summary) -> None:
    print(
        f"{summary.cases} cases, {summary.failed} failed, {summary.feasible} feasible, "
        f"Pareto front of {summary.pareto}; {summary.seconds:.1f} s"
    )
    for line in summary.hypervolume_lines():
        print(line)
    print(f"results in {summary.out_dir}/ (cases.csv, pareto.csv, report.html)")


def run_analysis_study(args: argparse.Namespace) -> int:
    """An analysis study (studies/paper/): run the named analysis, print its numbers."""
    from design.analysis import load_analysis
    from optimisation.analyses import run_analysis

    a = load_analysis(args.study)
    if args.out:
        a = dataclasses.replace(a, spec=dataclasses.replace(a.spec, out_dir=args.out))
    findings = run_analysis(a, quick=args.quick)
    print(f"{a.spec.name}: {findings.verdict}")
    for key, value in findings.numbers.items():
        print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}")
    print(f"figures and findings.json in {a.out_dir}/")
    return 0


def run(args: argparse.Namespace) -> int:
    from design.analysis import is_analysis_file
    from design.schema import read_yaml
    from design.study import load_study
    from optimisation.results.recorder import RecorderError
    from optimisation.search.flow import run_study

    if args.command == "run" and is_analysis_file(read_yaml(args.study)):
        return run_analysis_study(args)
    study = load_study(args.study, overrides=parse_overrides(args.override))
    if args.dask and args.workers < 1:
        raise ConfigError([problem("--workers", "", "must be at least 1")])
    try:
        summary = run_study(
            study,
            mode=args.command,
            workers=args.workers,
            resume=args.resume,
            dask=args.dask,
            out_dir=Path(args.out) if args.out else None,
            progress=not args.quiet,
        )
    except RecorderError as exc:
        raise ConfigError([problem(str(args.out or study.out_dir), "", str(exc))]) from None
    print_summary(summary)
    return 0
