"""A pytest plugin that records each test's CPU seconds, from which helpers/scheduling.py's
``WEIGHTS`` are made: ``python -m pytest -n 2 -p helpers.cputime`` appends one JSON line a
test (node id; ``self``: the worker's user + system seconds; ``children``: those of its
child processes it waited for; ``wall``) to ``$CPUTIME_OUT.<worker>.jsonl``.  Setup and
teardown count, so a module fixture's build is on the module's first test.  CPU seconds,
unlike wall time, barely move with the machine's load."""

from __future__ import annotations

import json
import os
import resource
import time

import pytest

OUT = os.environ.get("CPUTIME_OUT", "cputime")


def _cpu_s() -> tuple[float, float]:
    """(this process's, its reaped children's) user + system CPU seconds."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime, children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    own0, children0 = _cpu_s()
    wall0 = time.perf_counter()
    yield
    own1, children1 = _cpu_s()
    row = {
        "id": item.nodeid,
        "self": own1 - own0,
        "children": children1 - children0,
        "wall": time.perf_counter() - wall0,
    }
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    with open(f"{OUT}.{worker}.jsonl", "a", encoding="utf-8") as fh:
        fh.write(json.dumps(row) + "\n")
