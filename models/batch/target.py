"""numba's CPU target, set up when this module is imported: by a process that forks
workers (the pool's forkserver imports it), so that every worker starts with the target's
registries loaded, which loading any compiled function from numba's cache needs, instead of
each loading them at its first kernel."""

from numba.core.registry import cpu_target

cpu_target.target_context.refresh()
