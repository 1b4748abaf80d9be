"""Every numba function of the kernels is compiled in one of models/batch/compiled.py's
roles: LLVM inlines a hot helper or leaves a call, each said explicitly (numba otherwise
inherits ``forceinline`` from whichever caller compiles a function first), and numba's
own IR inlining, which types every copy again and made the compiled loop one huge
function to compile, only where compiled.py says it is needed."""

from __future__ import annotations

import importlib

from numba.core.registry import CPUDispatcher

MODULES = (
    "models.batch.loop",
    "models.batch.log_summary",
    "models.batch.kernel",
    "models.batch.reaction_kernel",
    "models.batch.tracking",
    "optimisation.metrics.controller",
    "optimisation.metrics.coupling",
    "optimisation.metrics.design_metrics",
)

#: Functions given functions as arguments, and the closed loop's one-run body.
IR_INLINED = {"_distance", "_envelope_bounds", "_torque_demand", "_cycle"}


def _dispatchers() -> dict[str, dict]:
    """module.name -> the target options of each numba function the modules define."""
    out = {}
    for module in MODULES:
        for name, value in vars(importlib.import_module(module)).items():
            if isinstance(value, CPUDispatcher):
                out[f"{module}.{name}"] = value.targetoptions
    return out


def test_every_kernel_function_is_compiled_in_a_role():
    found = _dispatchers()
    assert len(found) > 50
    for name, options in found.items():
        assert options.get("cache") is not False and options.get("error_model") == "numpy", name
        if name.rsplit(".", 1)[1] in IR_INLINED:
            assert options.get("inline") == "always", name
        else:
            assert options.get("inline", "never") == "never", name
            assert "forceinline" in options, name
