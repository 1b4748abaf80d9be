"""SIGINT and SIGTERM held back while Drake advances a simulation (and while a process
pool's first workers start: optimisation/search/executors.py).

Drake calls the Python systems back from C++; a signal handler that raises there (Ctrl-C's
KeyboardInterrupt) can land inside pybind11's conversion of a callback's argument, which
swallows it (the run goes on as if no signal came) or turns it into a TypeError
("incompatible function arguments") with a traceback.  So while a run advances, a signal
whose handler is Python code is only noted; the handler runs once the advance has
returned, where raising is safe.  A run of the closed loop lasts about a second, so the
command stops that much later.  Outside the main thread, and for signals ignored or left
to the system's default, nothing changes.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

HELD = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Run the block with SIGINT and SIGTERM noted, not handled; the first one noted is
    handled (its own handler called) as the block ends."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in HELD}
    python = {s: h for s, h in previous.items() if callable(h)}
    noted: list[int] = []

    def note(signum, frame) -> None:
        noted.append(signum)

    for signum in python:
        signal.signal(signum, note)
    try:
        yield
    finally:
        for signum, handler in python.items():
            signal.signal(signum, handler)
        if noted:
            python[noted[0]](noted[0], None)
