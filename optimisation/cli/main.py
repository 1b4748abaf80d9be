"""The `armopt` command line: the parser, built from one module per command.

Exit codes: 0 success, 1 a failure during the run, 2 bad input (invalid file, unknown key,
bad argument); bad input prints the reasons, never a traceback.  A reader that closes the
pipe early (`armopt metrics | head`) ends the command quietly with 141, as the shell
reports for a Unix tool stopped by SIGPIPE; Ctrl-C ends any command in one line with 130.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence

from design import ConfigError
from optimisation.cli import (
    dynamics,
    evaluate,
    export,
    init,
    metrics,
    report,
    sensitivity,
    study,
    validate,
)
from optimisation.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_FAILURE,
    Parser,
    join_negative_vectors,
    os_error_text,
)
from optimisation.cli.interrupts import deferred_while_compiling

DESCRIPTION = """\
armopt: design-optimisation studies for waist-shoulder-elbow robot arms, on Drake.

Angles follow Hou, DeSilva and Wright (1980): theta1 waist about the vertical,
theta2 elevation of link 2 above the horizontal, theta3 elbow relative to link 2
(phi = theta2 + theta3 is link 3's angle from the downward vertical)."""

#: 128 + SIGPIPE: what a shell reports for `cat` or `seq` whose reader went away.
EXIT_BROKEN_PIPE = 141

#: The commands in the order `armopt --help` lists them.
COMMANDS = (init, dynamics, export, evaluate, study, report, sensitivity, metrics, validate)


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


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's last flush of what is still buffered
    cannot raise BrokenPipeError again on its way out."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # no file descriptor (stdout replaced in-process)
        pass


def run_command(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    """Run the parsed command; bad input prints its problems and exits 2, a file that
    cannot be written (or read) its name and why, exit 1."""
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        return args.func(args)
    except ConfigError as exc:
        for p in exc.problems:
            print(f"error: {p}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        raise  # a reader gone away: main ends quietly
    except OSError as exc:  # a full disk, a read-only folder, a name too long
        print(f"error: {os_error_text(exc)}", file=sys.stderr)
        return EXIT_FAILURE


def main(argv: Sequence[str] | None = None) -> int:
    """`armopt ARGV`: its exit code."""
    with _interrupts_deferred_while_compiling():
        return _main(argv)


@contextlib.contextmanager
def _interrupts_deferred_while_compiling() -> Iterator[None]:
    """Ctrl-C raises KeyboardInterrupt as usual, but not inside a numba compile
    (optimisation/cli/interrupts.py); outside the main thread, unchanged."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, deferred_while_compiling(signal.default_int_handler))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _main(argv: Sequence[str] | None) -> int:
    try:
        try:
            parser = build_parser()
            args = parser.parse_args(join_negative_vectors(sys.argv[1:] if argv is None else argv))
            return run_command(parser, args)
        finally:
            # Flush here, not at exit (also on argparse's SystemExit for --help), so a closed
            # pipe surfaces where it is caught below.
            sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt:  # a command without its own clean-up (evaluate, export, ...)
        what, code = study.STOPPED[KeyboardInterrupt]
        print(what, file=sys.stderr)
        return code


if __name__ == "__main__":
    sys.exit(main())
