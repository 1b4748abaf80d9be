"""Ctrl-C and SIGTERM held back while numba compiles.

A signal handler that raises inside numba's compiler leaves it half done: the next call of
that function fails with numba's "no compiled object yet" RuntimeError and a traceback,
instead of the command's one line.  The first run of a fresh clone compiles for tens of
seconds, so a Ctrl-C then is likely.  A handler wrapped by ``deferred_while_compiling``
therefore only notes a signal that arrives while the main thread holds numba's global
compiler lock, and runs when the outermost hold ends: the compile is finished, its
result registered and cached, and the command stops cleanly a moment later.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from numba.core import event

Handler = Callable[[int, object], object]


class _CompilerLockDepth(event.Listener):
    """How deep the main thread holds numba's compiler lock, and a signal held back."""

    def __init__(self) -> None:
        self.depth = 0
        self.pending: tuple[Handler, int] | None = None

    def on_start(self, ev) -> None:
        if threading.current_thread() is threading.main_thread():
            self.depth += 1

    def on_end(self, ev) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        self.depth -= 1
        if self.depth == 0 and self.pending is not None:
            handler, signum = self.pending
            self.pending = None
            handler(signum, None)  # the lock is released: raising here is safe


_LOCK = _CompilerLockDepth()
event.register("numba:compiler_lock", _LOCK)


def deferred_while_compiling(handler: Handler) -> Handler:
    """``handler``, run at once, or once numba's compile in progress ends."""

    def deferring(signum: int, frame) -> object:
        if _LOCK.depth > 0:
            if _LOCK.pending is None:
                _LOCK.pending = (handler, signum)
            return None
        return handler(signum, frame)

    return deferring
