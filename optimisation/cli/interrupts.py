"""Ctrl-C and SIGTERM held back while numba compiles.

A signal handler that raises inside numba's compiler leaves it half done: the next call of
that function fails with numba's "no compiled object yet" RuntimeError and a traceback,
instead of the command's one line.  The first run of a fresh clone compiles for tens of
seconds, so a Ctrl-C then is likely.  A handler wrapped by ``deferred_while_compiling``
therefore only notes a signal that arrives while the main thread holds numba's global
compiler lock, and runs when the outermost hold ends: the compile is finished, its
result registered and cached, and the command stops cleanly a moment later.

Numba is not imported here: a command that never compiles (``armopt validate``) starts
without it.  The lock is asked at the signal (the handler runs in the main thread, so
"held by this thread" is "held by the main thread"); until numba is imported nothing can
be compiling.  The listener that sees the lock's release is registered with numba's event
API at the first signal held back, while the lock is still held.
"""

from __future__ import annotations

import functools
import sys
import threading
from collections.abc import Callable

Handler = Callable[[int, object], object]


def _lock_held() -> bool:
    """Whether this thread holds numba's global compiler lock (False before numba is
    imported: nothing has compiled)."""
    module = sys.modules.get("numba.core.compiler_lock")
    return module is not None and module.global_compiler_lock._lock._is_owned()


@functools.cache
def _release_listener():
    """The listener of numba's compiler lock that runs a held-back handler once the main
    thread's outermost hold has ended, registered once."""
    from numba.core import event

    class Release(event.Listener):
        def __init__(self) -> None:
            self.pending: tuple[Handler, int] | None = None

        def on_start(self, ev) -> None:
            pass

        def on_end(self, ev) -> None:  # numba sends it after releasing the lock
            if self.pending is None or threading.current_thread() is not threading.main_thread():
                return
            if not _lock_held():
                handler, signum = self.pending
                self.pending = None
                handler(signum, None)  # the lock is released: raising here is safe

    listener = Release()
    event.register("numba:compiler_lock", listener)
    return listener


def deferred_while_compiling(handler: Handler) -> Handler:
    """``handler``, run at once, or once numba's compile in progress ends."""

    def deferring(signum: int, frame) -> object:
        if _lock_held():
            listener = _release_listener()
            if listener.pending is None:
                listener.pending = (handler, signum)
            return None
        return handler(signum, frame)

    return deferring
