"""`armopt evaluate DESIGN --task T --controller C`: one design in closed loop, its metrics."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from design import ConfigError, load_design
from design.loader import resolve_shipped
from design.settings import (
    CONTROLLER_SETTINGS,
    MAX_RATE_HZ,
    PROFILES,
    SCHEDULES,
    STUDY_DEFAULT_ENGINE,
)
from optimisation.cli.common import (
    EXIT_FAILURE,
    add_command,
    non_negative_kg,
    positive_finite,
    problem,
)

EPILOG = """\
example:
  armopt evaluate studies/designs/trallfa.yaml --task machining_cell \
--controller pd_gravity_table --payload 0 5 10 -o results/trallfa
exit codes: 0 every payload case finished, 1 the evaluation failed (its files are still
written and the reason printed), 2 bad input."""

#: Ceilings of the servo options: far beyond any servo, and below the values at which the
#: gains overflow (the stiffness grows with the bandwidth squared); the rate's is a study
#: file's too (design/settings.py: the reference grid, sampled every 1/rate seconds).
MAX_BANDWIDTH_RAD_PER_S = 1e6
MAX_DAMPING_RATIO = 1e6

#: Files an evaluation writes into -o whatever its payloads (write_outputs; gravity_table.csv
#: unless the controller has no table); a folder in their place would only be found when the
#: run is over.
FIXED_OUTPUTS = ("metrics.json", "metrics.csv", "timeseries.csv", "gravity_table.csv")


def model_payload(text: str):
    """none | balanced | a mass in kg."""
    if text in ("none", "balanced"):
        return text
    return non_negative_kg(text)


def add_servo_arguments(cmd) -> None:
    """The controller's tuning: its model's payload, bandwidth, damping and rate."""
    cmd.add_argument(
        "--model-payload",
        type=model_payload,
        default="none",
        metavar="none|balanced|KG",
        help="payload in the controller's model (default none)",
    )
    cmd.add_argument(
        "--bandwidth",
        type=positive_finite(maximum=MAX_BANDWIDTH_RAD_PER_S),
        default=15.0,
        metavar="RAD_PER_S",
        help="servo bandwidth (default 15)",
    )
    cmd.add_argument(
        "--damping-ratio",
        type=positive_finite(maximum=MAX_DAMPING_RATIO),
        default=1.0,
        help="servo damping ratio (default 1)",
    )
    cmd.add_argument(
        "--rate",
        type=positive_finite(maximum=MAX_RATE_HZ),
        default=500.0,
        metavar="HZ",
        help="controller rate (default 500)",
    )


def register(sub) -> None:
    cmd = add_command(
        sub,
        "evaluate",
        help="simulate a task under a controller and payloads; print and write the metrics",
        description="Plan the task, simulate it with the controller for each payload (which "
        "the controller's model does not know, unless --model-payload says so), and report "
        "coupling, positional error, actuator and structural metrics.",
        epilog=EPILOG,
    )
    cmd.add_argument("design", help="design YAML file")
    cmd.add_argument(
        "--task", required=True, help="task YAML file, or the name of one in studies/tasks/"
    )
    cmd.add_argument("--controller", required=True, choices=sorted(CONTROLLER_SETTINGS))
    cmd.add_argument(
        "--payload",
        type=non_negative_kg,
        nargs="+",
        metavar="KG",
        help="payload cases, kg (default 0 5 10)",
    )
    cmd.add_argument("--schedule", choices=SCHEDULES, default="decoupled_waist")
    cmd.add_argument("--profile", choices=(*PROFILES, "step"), default="trapezoid")
    cmd.add_argument(
        "--engine",
        choices=("batch", "drake"),
        default=STUDY_DEFAULT_ENGINE,
        help="closed-loop engine: the batched engine or the Drake diagram (default "
        f"{STUDY_DEFAULT_ENGINE}, as a study file's and armopt.evaluate's)",
    )
    add_servo_arguments(cmd)
    cmd.add_argument(
        "-o",
        "--output",
        metavar="DIR",
        help="write metrics.json, metrics.csv, timeseries.csv, gravity_table.csv, plots and "
        "animation.html here",
    )
    cmd.add_argument("--no-animation", action="store_true", help="skip the HTML animation")
    cmd.set_defaults(func=run)


def settings_from(args: argparse.Namespace):
    """The evaluation the options describe, checked like a study's."""
    from design.settings import EvaluationSettings, check_evaluation, settings_for

    settings = EvaluationSettings(
        controller=args.controller,
        schedule=args.schedule,
        profile=args.profile,
        engine=args.engine,
        payloads_kg=tuple(args.payload) if args.payload else (0.0, 5.0, 10.0),
        controller_settings=settings_for(
            args.controller,
            model_payload=args.model_payload,
            bandwidth_rad_per_s=args.bandwidth,
            damping_ratio=args.damping_ratio,
            rate_Hz=args.rate,
        ),
    )
    problems = check_evaluation(settings, source="armopt evaluate", path="options")
    if problems:
        raise ConfigError(problems)
    return settings


def _nearest_existing(path: Path) -> Path:
    """``path`` itself or its closest ancestor that exists (the folder mkdir starts from)."""
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return Path.cwd()


def check_output_folder(out: Path) -> None:
    """Refuse, before any work, an -o folder the outputs could not be written to: an
    existing file, a path below a file, a read-only folder, or a folder where one of the
    evaluation's files would go."""
    if out.exists() and not out.is_dir():
        raise ConfigError([problem(str(out), "-o", "exists and is not a folder")])
    base = _nearest_existing(out)
    if not base.is_dir():
        reason = f"is not a folder, so {out} cannot be made"
        raise ConfigError([problem(str(base), "-o", reason)])
    if not os.access(base, os.W_OK | os.X_OK):
        raise ConfigError([problem(str(base), "-o", "is not writable")])
    for name in FIXED_OUTPUTS:
        if (out / name).is_dir():
            reason = "is a folder; the evaluation writes a file there"
            raise ConfigError([problem(str(out / name), "-o", reason)])


def run(args: argparse.Namespace) -> int:
    """Check every input and the output folder, evaluate, print and write; exit 1 if the
    evaluation failed (after writing what it has: a failed case is still a result)."""
    from design.task import load_task
    from optimisation.evaluation import evaluate
    from optimisation.reporting.evaluate_report import (
        metrics_document,
        metrics_table,
        write_outputs,
    )

    design = load_design(args.design)
    # A task file relative to the working directory, or a shipped task's name.
    task = load_task(resolve_shipped(args.task, Path.cwd() / "armopt", "tasks"))
    settings = settings_from(args)
    out = Path(args.output) if args.output else None
    if out is not None:
        check_output_folder(out)
    ev = evaluate(design, task, settings)
    print(
        f"design {design.name!r}, task {task.name!r}, controller {args.controller}, "
        f"schedule {args.schedule}, profile {args.profile}"
    )
    print(metrics_table(metrics_document(ev)))
    if out is not None:
        written = write_outputs(ev, out, animate=not args.no_animation)
        print(f"wrote {len(written)} files to {out}")
    if ev.failed:
        print(f"evaluation failed: {ev.reason}", file=sys.stderr)
        return EXIT_FAILURE
    return 0
