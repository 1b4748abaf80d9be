"""`armopt validate FILE...`: check design files, each on its own."""

from __future__ import annotations

import argparse
import sys

from design import ConfigError, Problem, load_design
from design.schema import SHOWN_CHARS, clip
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


def file_problems(name: str) -> list[Problem]:
    """Why the design file ``name`` is invalid; an empty list means it is valid.

    Any exception is this file's problem, not the command's: a bug that one file triggers
    must not hide the verdict on the files after it, nor print a traceback.
    """
    try:
        load_design(name)
    except ConfigError as exc:
        return exc.problems
    except Exception as exc:  # reported as this file's error line, see above
        message = " ".join(f"{type(exc).__name__}: {exc}".split())  # one line per problem
        return [Problem(name, "", f"unexpected error ({clip(message, 4 * SHOWN_CHARS)})")]
    return []


def run(args: argparse.Namespace) -> int:
    bad = 0
    for name in args.files:
        problems = file_problems(name)
        for p in problems:
            print(f"error: {p}", file=sys.stderr)
        if problems:
            bad += 1
        else:
            print(f"OK {name}")
    return EXIT_BAD_INPUT if bad else 0
