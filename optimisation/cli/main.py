"""The `armopt` command line: the parser, built from one module per command.

Exit codes: 0 success, 2 bad input (invalid file, unknown key, bad argument); bad input
prints the reasons, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from design import ConfigError
from optimisation.cli import dynamics, evaluate, export, metrics, report, study, validate
from optimisation.cli.common import EXIT_BAD_INPUT, Parser, join_negative_vectors

DESCRIPTION = """\
armopt: design-optimisation studies for waist-shoulder-elbow robot arms, on Drake.

Angles follow Hou, DeSilva and Wright (1980): theta1 waist about the vertical,
theta2 elevation of link 2 above the horizontal, theta3 elbow relative to link 2
(phi = theta2 + theta3 is link 3's angle from the downward vertical)."""

#: The commands in the order `armopt --help` lists them.
COMMANDS = (dynamics, export, evaluate, study, report, metrics, validate)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="armopt",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example:\n  armopt dynamics studies/designs/trallfa.yaml --q 0,0.3,0.5",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for command in COMMANDS:
        command.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(join_negative_vectors(sys.argv[1:] if argv is None else argv))
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        return args.func(args)
    except ConfigError as exc:
        for p in exc.problems:
            print(f"error: {p}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
