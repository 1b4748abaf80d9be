"""What every command shares: the parser that exits 2, argument types, and problems.

Exit codes: 0 success, 2 bad input (invalid file, unknown key, bad argument); bad input
prints the reasons, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np

from design import Problem

EXIT_BAD_INPUT = 2
VECTOR_OPTIONS = ("--q", "--v", "--vdot")


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors say what to do, exit 2, and show no traceback."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


def add_command(sub, name: str, *, help: str, description: str, epilog: str) -> Parser:
    """A subcommand with its one-line help, its description and an example epilog."""
    return sub.add_parser(
        name,
        help=help,
        description=description,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=epilog,
    )


def problem(source: str, path: str, reason: str) -> Problem:
    return Problem(source, path, reason)


def vector3(text: str) -> np.ndarray:
    """Parse 'a,b,c' into three finite floats."""
    parts = [p for p in text.replace(" ", "").split(",") if p]
    try:
        values = np.array([float(p) for p in parts])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected three numbers like 0,0.3,-0.5; got {text!r}"
        ) from None
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise argparse.ArgumentTypeError(
            f"expected three finite numbers like 0,0.3,-0.5; got {text!r}"
        )
    return values


def non_negative_kg(text: str) -> float:
    """A finite, non-negative mass in kg."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a mass in kg, got {text!r}") from None
    if not np.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"payload must be a non-negative mass in kg, got {text!r}")
    return value


def join_negative_vectors(argv: Sequence[str]) -> list[str]:
    """Let `--q -0.1,0.2,0.3` work: argparse would read '-0.1,...' as an option."""
    out: list[str] = []
    it = iter(argv)
    for arg in it:
        if arg in VECTOR_OPTIONS:
            nxt = next(it, None)
            out.append(arg if nxt is None else f"{arg}={nxt}")
        else:
            out.append(arg)
    return out
