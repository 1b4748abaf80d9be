"""Ctrl-C held back while numba compiles (optimisation/cli/interrupts.py)."""

from __future__ import annotations

import signal

import pytest
from numba.core.compiler_lock import global_compiler_lock

from optimisation.cli.interrupts import deferred_while_compiling


def test_a_signal_inside_a_compile_runs_its_handler_once_the_compile_ends():
    """Inside numba's compiler lock (nested, as a compile that compiles its callees) the
    handler only notes the signal; it raises once the outermost hold ends, and once only."""
    handler = deferred_while_compiling(signal.default_int_handler)
    with pytest.raises(KeyboardInterrupt), global_compiler_lock:
        with global_compiler_lock:
            assert handler(signal.SIGINT, None) is None  # held back
            assert handler(signal.SIGINT, None) is None  # a second one: still one
        reached_after_the_inner_hold = True
    assert reached_after_the_inner_hold
    with global_compiler_lock:
        pass  # nothing left pending


def test_a_signal_outside_a_compile_runs_its_handler_at_once():
    handler = deferred_while_compiling(signal.default_int_handler)
    with pytest.raises(KeyboardInterrupt):
        handler(signal.SIGINT, None)


def test_the_command_line_starts_without_numba():
    """Commands that compile nothing (`armopt --help`, `validate`) do not pay numba's
    import: the CLI's start asks for numba's lock only once numba is imported."""
    import subprocess
    import sys

    from design.loader import ROOT

    code = "import sys, optimisation.cli; print(sorted(m for m in sys.modules if 'numba' in m))"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "[]", (out.stdout, out.stderr)
