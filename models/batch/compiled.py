"""How the batch engine's numba functions are compiled: three decorators, one per role.

A cold numba cache (a fresh clone, or a change to models/batch/) compiles every kernel
before the first case, so what a decorator asks of the compiler is paid by every study
and test run that starts cold.  Numba's own inlining (``inline="always"``) copies the
callee's IR into each call site and types every copy again, so a loop built of inlined
helpers compiles as one huge function.  Here a helper is compiled once per signature and
LLVM inlines it (``forceinline``: the ``alwaysinline`` attribute), which gives the loop
the same machine code: views that are ``_borrowed`` (models/batch/loop.py) count no
references in either case, and without fastmath LLVM keeps every floating-point
operation as written, so the results are the same to the bit.

* ``kernel``: an entry point, called from Python (and a helper a test calls directly).
* ``unreferenced_kernel``: an entry point that allocates nothing, compiled without
  numba's reference counting (its definition says when that is safe).
* ``inlined``: a helper of a hot loop, inlined into each caller, with no Python wrapper.
* ``called``: a helper off the hot path (a law's own function, a failed run's test, the
  end of a run), left a call, with no Python wrapper.
* ``ir_inlined``: numba's own inlining, for a scalar function given functions as
  arguments (``max``, ``math.sqrt``: numba cannot cache a specialisation on a function's
  type; small, so each copy is cheap) and for a kernel's body called at one place
  (loop.py's ``_cycle``: compiled on its own, its machine code would be optimised and
  emitted twice, alone and again inside the kernel).  Not for the loop's thin one-call
  helpers (``_summarise``): their cold compile is a little cheaper so, the loop's code a
  little slower.

A constant argument is typed as a literal (``Literal[int](0)``), so a helper called with a
constant at one place and a variable at another compiles twice; ``runtime(constant)``
passes the constant as a run-time value, and the helper compiles once.

``forceinline`` is set either way: numba otherwise inherits it from the caller that
first compiles a function.  Every function is cached beside its module (``cache=True``)
and divides as numpy does (``error_model="numpy"``: no zero-division checks).
"""

from __future__ import annotations

from numba import njit, types
from numba.extending import intrinsic

_COMMON = {"cache": True, "error_model": "numpy"}
_NO_WRAPPERS = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}

kernel = njit(**_COMMON, forceinline=False)
inlined = njit(**_COMMON, **_NO_WRAPPERS, forceinline=True)
called = njit(**_COMMON, **_NO_WRAPPERS, forceinline=False)
#: ``kernel`` without numba's reference counting (NRT): for a kernel that allocates
#: nothing (the caller passes its buffers) and whose helpers return no array but a
#: ``_borrowed`` view (models/batch/loop.py), as loop.py's closed loop.  Numba otherwise
#: counts a reference on every array of every tuple at each binding, which is most of
#: such a kernel's code before LLVM removes it; its helpers, compiled from it, inherit
#: the flag.  Called from Python only, it needs no C-callable wrapper either.
unreferenced_kernel = njit(**_COMMON, forceinline=False, _nrt=False, no_cfunc_wrapper=True)
#: ``inlined`` with its Python wrapper, for a helper a test calls from Python.
inlined_callable = njit(**_COMMON, forceinline=True)
ir_inlined = njit(**_COMMON, inline="always")


@intrinsic
def runtime(typingctx, value):
    """``value`` typed as a run-time value (int64, bool), not a literal (the module's
    docstring says why)."""
    general = types.unliteral(value)

    def codegen(context, builder, signature, args):
        return args[0]

    return general(general), codegen
