"""The `armopt` command line: ``main`` and the parser (main.py), the shared argument
types and exit codes (common.py), and one module per command with its arguments and
its run."""

from optimisation.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
