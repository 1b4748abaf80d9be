"""Signals held back while Drake advances (models/held_signals.py)."""

from __future__ import annotations

import os
import signal

import pytest

from models.held_signals import signals_held


def test_a_sigint_inside_the_block_is_handled_as_it_ends():
    """A real SIGINT to this process inside the block raises nothing there; the handler
    that was in place (Python's KeyboardInterrupt) runs once, as the block ends, and is
    back in place afterwards."""
    # Python's own handler, as in a command (a test runner's worker may ignore SIGINT).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        reached_the_end_of_the_block = False
        with pytest.raises(KeyboardInterrupt), signals_held():
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGINT)
            sum(range(1000))  # bytecode runs, where a raising handler would have raised
            reached_the_end_of_the_block = True
        assert reached_the_end_of_the_block
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)


def test_an_ignored_signal_stays_ignored():
    previous = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        with signals_held():
            assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGTERM)
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGTERM, previous)
