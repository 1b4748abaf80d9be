"""`armopt validate FILE...`: check design files, each on its own."""

from __future__ import annotations

import argparse
import sys

from design import ConfigError, load_design
from optimisation.cli.common import EXIT_BAD_INPUT, add_command


def register(sub) -> None:
    cmd = add_command(
        sub,
        "validate",
        help="check design files",
        description="Check design files: prints OK per valid file, or every error with its file, "
        "key path and reason. Exit 0 if all are valid, 2 otherwise.",
        epilog="example:\n  armopt validate studies/designs/*.yaml",
    )
    cmd.add_argument("files", nargs="+", metavar="FILE")
    cmd.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    bad = 0
    for name in args.files:
        try:
            load_design(name)
        except ConfigError as exc:
            bad += 1
            for p in exc.problems:
                print(f"error: {p}", file=sys.stderr)
        else:
            print(f"OK {name}")
    return EXIT_BAD_INPUT if bad else 0
