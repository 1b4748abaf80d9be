"""`armopt run | sweep | optimise STUDY`: a study, or an analysis study (studies/paper/)."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import re
import signal
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

from design import ConfigError
from optimisation.cli.common import add_command, os_error_text, problem
from optimisation.cli.interrupts import deferred_while_compiling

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
            "--workers",
            type=worker_processes,
            default=1,
            metavar="N",
            help=f"worker processes (default 1, at most {max_workers()}: "
            f"{WORKERS_PER_CPU} per CPU core)",
        )
        cmd.add_argument(
            "--batch-size",
            type=worker_count,
            default=None,
            metavar="N",
            help=(
                "cases a worker evaluates together (default 96 on the batch engine and at "
                "perfect tracking, else 1)"
            ),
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
    """--override key.path=value pairs, values parsed as YAML 1.2 like the study file
    (numbers, lists, names), with the same guards (duplicate keys, size, aliases)."""
    from design.schema import parse_yaml

    out = {}
    for pair in pairs or []:
        if "=" not in pair:
            raise ConfigError([problem("--override", pair, "expected key.path=value")])
        key, _, text = pair.partition("=")
        try:
            out[key.strip()] = parse_yaml(text, source="--override")
        except ConfigError as exc:
            reasons = "; ".join(p.reason for p in exc.problems)
            raise ConfigError([problem("--override", key.strip(), reasons)]) from None
    return out


def print_summary(summary, *, what: str = "") -> None:
    """The summary lines; ``what`` names the time when it is not the run's (a report's
    rebuild: its time alone, not the run's, which is not recorded)."""
    print(
        f"{summary.cases} cases, {summary.failed} failed, {summary.feasible} feasible, "
        f"Pareto front of {summary.pareto}; {what}{summary.seconds:.1f} s"
    )
    if summary.verification is not None:
        print(summary.verification.line())
    for line in summary.notes:  # the recommendation, the bounds limiting the front, Sobol'
        print(line)
    for line in summary.hypervolume_lines():
        print(line)
    written = [
        n
        for n in ("cases.csv", "pareto.csv", "report.html", "plotly.min.js", "knee_animation.html")
        if (summary.out_dir / n).exists()
    ]
    print(f"results in {summary.out_dir}/ ({', '.join(written)})")


def run_analysis_study(args: argparse.Namespace) -> int:
    """An analysis study (studies/paper/): run the named analysis, print its numbers."""
    from design.analysis import load_analysis
    from optimisation.analyses import run_analysis

    unread = analysis_unread_options(args)
    if unread:
        reason = "an analysis study runs in this process in one pass and does not read it"
        raise ConfigError([problem(option, "", f"{args.study}: {reason}") for option in unread])
    a = load_analysis(args.study, overrides=parse_overrides(args.override))
    if args.out:
        a = dataclasses.replace(a, spec=dataclasses.replace(a.spec, out_dir=args.out))
    findings = run_analysis(a, quick=args.quick)
    print(f"{a.spec.name}: {findings.verdict}")
    for key, value in findings.numbers.items():
        print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}")
    print(f"figures and findings.json in {a.out_dir}/")
    return 0


def analysis_unread_options(args: argparse.Namespace) -> list[str]:
    """The options given that an analysis study does not read (it runs its own grid in
    this process, from scratch): refused rather than silently ignored."""
    given = {
        "--workers": args.workers != 1,
        "--batch-size": args.batch_size is not None,
        "--resume": args.resume,
        "--dask": args.dask is not None,
    }
    return [option for option, set_ in given.items() if set_]


class Terminated(BaseException):
    """SIGTERM (what `timeout` and batch schedulers send), raised in the main thread so the
    run unwinds as for Ctrl-C: workers ended, rows kept, one line.  A BaseException, so
    the handlers that turn a failed case into a row do not catch it."""


#: Exit codes of a run stopped by a signal: 128 + its number, as a shell reports it.
STOPPED = {KeyboardInterrupt: ("interrupted (Ctrl-C)", 130), Terminated: ("terminated", 143)}


def worker_count(text: str) -> int:
    """--workers: a whole number of processes, at least 1 (1 runs in this process)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


#: Worker processes per CPU core at most: the work is CPU-bound, so more only wait for the
#: cores, and each holds its own Python, Drake and plants (about 130 MB, 600 MB with the
#: batch engine's compiled kernels: optimisation/search/memory.py).
WORKERS_PER_CPU = 4


def max_workers() -> int:
    """The most --workers: WORKERS_PER_CPU per core this process may run on."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return WORKERS_PER_CPU * max(1, cores)


def worker_processes(text: str) -> int:
    """--workers: a whole number of processes from 1 (this process) to max_workers()."""
    value = worker_count(text)
    limit = max_workers()
    if value > limit:
        raise argparse.ArgumentTypeError(
            f"must be at most {limit} ({WORKERS_PER_CPU} per CPU core of this machine: more "
            f"only wait for the cores, each holding some 130-600 MB), got {value}"
        )
    return value


DASK_ADDRESS = re.compile(r"((tcp|tls|ws|wss|ucx)://)?([\w.-]+|\[[0-9a-fA-F:.]+\]):(\d{1,5})")


def check_dask(address: str | None) -> None:
    """--dask is `local` or a scheduler address (`tcp://host:8786`), and dask is installed;
    ConfigError before anything runs otherwise."""
    import importlib.util

    if address is None:
        return
    match = DASK_ADDRESS.fullmatch(address)
    if address != "local" and (match is None or not 0 < int(match.group(4)) < 65536):
        reason = f"{address!r} is not local or a scheduler address like tcp://host:8786"
        raise ConfigError([problem("--dask", "", reason)])
    if importlib.util.find_spec("distributed") is None:
        reason = "needs dask.distributed: pip install 'dask[distributed]'"
        raise ConfigError([problem("--dask", "", reason)])


@contextlib.contextmanager
def stop_signals() -> Iterator[None]:
    """While a run lasts: SIGTERM raises Terminated and SIGINT KeyboardInterrupt in the main
    thread, and after the first of either both are ignored, so the clean-up that ends the
    workers is not cut short by a second signal.  Outside the main thread: unchanged."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()

    stop = deferred_while_compiling(stop)  # numba's compile is not cut short
    previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def stopped(exc: BaseException, out: Path | None) -> int:
    """One line for a run stopped by a signal: what it kept and how to go on."""
    what, code = STOPPED[type(exc)]
    if out is None:  # before a study's run began (or an analysis study)
        print(what, file=sys.stderr)
        return code
    from optimisation.study_run import kept_cases

    print(
        f"{what}: {kept_cases(out)} cases kept in {out / 'cases.csv'}; "
        "run the same command with --resume to continue",
        file=sys.stderr,
    )
    return code


def failed(exc: BaseException, out: Path) -> int:
    """One line for a run that failed midway (a full disk, a cluster gone), exit 1."""
    from optimisation.study_run import kept_cases

    reason = os_error_text(exc) if isinstance(exc, OSError) else str(exc)
    # os.path.exists: False, not an OSError, for a folder name too long to look up.
    if not os.path.exists(out / "cases.csv"):  # failed before its first write
        print(f"error: {reason}; nothing was written", file=sys.stderr)
        return 1
    print(
        f"error: {reason}; {kept_cases(out)} cases kept in {out / 'cases.csv'}, "
        "run the same command with --resume to continue",
        file=sys.stderr,
    )
    return 1


def report_failed(exc: OSError, out: Path) -> int:
    """One line for a run whose cases are all recorded but whose report could not be
    written, exit 1: nothing to resume, the report to rebuild."""
    from optimisation.study_run import kept_cases

    print(
        f"error: the report failed: {os_error_text(exc)}; the run is complete "
        f"({kept_cases(out)} cases in {out / 'cases.csv'}): run `armopt report {out}` "
        "to write it again",
        file=sys.stderr,
    )
    return 1


def run(args: argparse.Namespace) -> int:
    """A study (or an analysis study), with Ctrl-C and SIGTERM ending it in one line."""
    try:
        with stop_signals():
            return run_study_command(args)
    except (KeyboardInterrupt, Terminated) as exc:
        return stopped(exc, None)


def run_study_command(args: argparse.Namespace) -> int:
    """A study from its file to its results folder: bad input exits 2 before anything
    runs, a failure midway exits 1, each in one line."""
    from design.analysis import is_analysis_file
    from design.schema import read_yaml
    from design.study import load_study, study_warnings
    from optimisation.results.recorder import RecorderError
    from optimisation.search.cases import spec_name_problems
    from optimisation.search.executors import ExecutorError
    from optimisation.study_run import ReportError, run_study

    if args.command == "run" and is_analysis_file(read_yaml(args.study)):
        return run_analysis_study(args)
    check_dask(args.dask)
    overrides = parse_overrides(args.override)
    study = load_study(args.study, overrides=overrides, checks=(spec_name_problems,))
    for warning in study_warnings(study):
        print(f"warning: {warning}", file=sys.stderr)
    out = Path(args.out) if args.out else Path(study.out_dir)
    try:
        summary = run_study(
            study,
            mode=args.command,
            workers=args.workers,
            batch_size=args.batch_size,
            resume=args.resume,
            dask=args.dask,
            out_dir=out,
            progress=not args.quiet,
        )
    except RecorderError as exc:
        raise ConfigError([problem(str(out), "", str(exc))]) from None
    except (KeyboardInterrupt, Terminated) as exc:
        return stopped(exc, out)
    except ReportError as exc:
        return report_failed(exc.error, out)
    except (ExecutorError, OSError) as exc:
        return failed(exc, out)
    print_summary(summary)
    return 0
