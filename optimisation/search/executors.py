"""Executors: cases to rows, serially, on N local processes or on a Dask cluster.

Each worker loads the study once and keeps its plants; it is handed a batch of cases at
a time (``evaluate_cases``: on the batch engine one ``simulate_batch`` call), and the rows
come back as their batches finish and the main process appends them to the recorder one
by one, so memory stays flat.  Pool workers fork from a forkserver that has imported what
they need (``WORKER_MODULES``) once per main process, so every later pool of that process
starts without paying the imports again.  Pool workers leave Ctrl-C to the main process
(which reports it once) and end with it: ``close(abort=True)`` ends them at once, and a
worker whose parent died without doing so ends itself.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import sys
import threading
from collections.abc import Iterator

from design.study import Study
from models.held_signals import signals_held
from optimisation.results.recorder import CaseRecorder
from optimisation.search.cases import Case, evaluate_cases, on_engine

#: How long to wait for a Dask scheduler to answer: an address that does not answer
#: fails the run in seconds, not after Dask's default of 30.
DASK_CONNECT_SECONDS = 5
#: What a pool worker needs before its first case (numpy, numba's engine, pydrake, scipy,
#: the metrics, through these): imported once in the forkserver that every pool worker of a
#: process forks from, instead of in every worker.
WORKER_MODULES = (
    "optimisation.search.executors",
    "optimisation.search.cases",
    "models.batch.target",
)
#: Cases a worker evaluates together on the batch engine (one ``simulate_batch`` call of
#: cases x payload runs: large enough to amortise numpy's per-step overhead, small enough
#: that a batch's rows arrive often; at perfect tracking, one pass of the batched metrics);
#: every other evaluation takes one case at a time.
BATCH_CASES = 96  # designs/s still rise from 32 to 96 per call (`make bench`, one process)

_WORKER_STUDY: Study | None = None


class ExecutorError(Exception):
    """The executor could not start, or lost its workers (a process killed, a cluster gone)."""


def _init_worker(study: Study) -> None:
    """A pool worker's start: keep the study, ignore Ctrl-C (the terminal sends it to the
    whole process group; only the parent should report it), and watch the parent."""
    global _WORKER_STUDY
    _WORKER_STUDY = study
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    watch = threading.Thread(target=_watch_parent, daemon=True)
    watch.start()


def _watch_parent() -> None:
    """End this worker once the main process is gone (killed without a chance to stop it):
    nobody would read its rows.  The worker's own parent is the forkserver, which lives as
    long as any worker does, so what is watched is multiprocessing's pipe from the main
    process, which ends with it."""
    import multiprocessing as mp

    mp.parent_process().join()
    os._exit(1)


def _worker_evaluate(batch: list[Case], engine: str | None) -> list[dict]:
    assert _WORKER_STUDY is not None
    return evaluate_cases(_WORKER_STUDY, batch, engine)


def default_batch_size(study: Study) -> int:
    """Cases per batch: ``BATCH_CASES`` on the batch engine (or under the max_bandwidth
    search, which runs there) and at perfect tracking (whose metrics are batched over
    designs), else 1."""
    from optimisation.evaluation import evaluates_together

    return BATCH_CASES if evaluates_together(study.spec.evaluation) else 1


def batches(cases: list[Case], size: int, workers: int) -> Iterator[list[Case]]:
    """``cases`` in order, in batches of at most ``size``, smaller when there are too few
    cases to give every worker one (an optimiser's generation on two workers)."""
    per_worker = -(-len(cases) // max(1, workers))
    size = max(1, min(size, per_worker))
    for start in range(0, len(cases), size):
        yield cases[start : start + size]


class Executor:
    """Maps cases to rows: serially, on N local processes, or on a Dask cluster."""

    def __init__(
        self,
        study: Study,
        *,
        workers: int = 1,
        dask: str | None = None,
        batch_size: int | None = None,
    ):
        self.study = study
        self.workers = workers
        self.dask = dask
        self.batch_size = batch_size or default_batch_size(study)
        self._pool = None
        self._client = None
        self._cluster = None
        try:
            if dask:
                self._start_dask(dask)
            elif workers > 1:
                self._start_pool()
        except BaseException as exc:
            self.close(abort=True)
            if dask and isinstance(exc, OSError | ValueError | TimeoutError):
                raise ExecutorError(_dask_failure(dask, exc)) from None
            raise

    def _start_dask(self, dask: str) -> None:
        """Connect to a scheduler (or start a LocalCluster) and send it the study once."""
        from dask.distributed import Client, LocalCluster

        if dask == "local":
            self._cluster = LocalCluster(
                n_workers=max(1, self.workers),
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
            )
            self._client = Client(self._cluster)
        else:
            self._client = Client(dask, timeout=DASK_CONNECT_SECONDS)
        self._study_future = self._client.scatter(self.study, broadcast=True)

    def _start_pool(self) -> None:
        """N processes forked from the forkserver, each loading the study once
        (``_init_worker``)."""
        from concurrent.futures import ProcessPoolExecutor

        self._pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=_forkserver(),
            initializer=_init_worker,
            initargs=(self.study,),
        )

    def map(self, cases: list[Case], engine: str | None = None) -> Iterator[dict]:
        """Rows as their batches finish (not in order), on ``engine`` if given (None: the
        study's): ``map_batches``' rows one by one."""
        for rows in self.map_batches(cases, engine):
            yield from rows

    def map_batches(self, cases: list[Case], engine: str | None = None) -> Iterator[list[dict]]:
        """Each batch's rows as the batch finishes (not in order), on ``engine`` if given
        (None: the study's).  At most a few batches per worker are in flight, so neither
        the futures nor their results pile up as the number of cases grows."""
        size = self.batch_size
        if engine is not None:
            size = default_batch_size(on_engine(self.study, engine))
        pending = batches(cases, size, self.workers)
        if self._client is None and self._pool is None:
            for batch in pending:
                yield evaluate_cases(self.study, batch, engine)
            return
        window = (4 if size == 1 else 2) * max(1, self.workers)
        if self._client is not None:
            yield from self._dask_map(pending, window, engine)
        else:
            yield from self._pool_map(pending, window, engine)

    def _dask_map(
        self, pending: Iterator[list[Case]], window: int, engine: str | None
    ) -> Iterator[list[dict]]:
        """``map_batches`` on the Dask cluster."""
        from dask.distributed import as_completed

        def submit(batch):
            return self._client.submit(
                evaluate_cases, self._study_future, batch, engine, pure=False
            )

        running = as_completed([submit(b) for b in itertools.islice(pending, window)])
        for future in running:
            rows = _result(future)
            future.release()
            nxt = next(pending, None)
            if nxt is not None:
                running.add(submit(nxt))
            yield rows

    def _pool_map(
        self, pending: Iterator[list[Case]], window: int, engine: str | None
    ) -> Iterator[list[dict]]:
        """``map_batches`` on the process pool."""
        from concurrent.futures import FIRST_COMPLETED, wait

        def submit(batch):
            # A pool whose worker died refuses new work (BrokenProcessPool) as soon as it
            # notices, which may be at a submit before any future reports the loss.
            try:
                return self._pool.submit(_worker_evaluate, batch, engine)
            except Exception as exc:
                raise _lost(exc) from None

        # The first submits start the workers: SIGINT/SIGTERM noted and handled once they
        # have (a start cut off halfway leaves a worker its pool does not know, and they
        # wait for the forkserver's imports, so ignoring the signals would lose a Ctrl-C).
        with signals_held():
            running = {submit(b) for b in itertools.islice(pending, window)}
        while running:
            done, running = wait(running, return_when=FIRST_COMPLETED)
            for future in done:
                nxt = next(pending, None)
                if nxt is not None:
                    running.add(submit(nxt))
                yield _result(future)

    def close(self, *, abort: bool = False) -> None:
        """Shut the workers down: after their cases (the run is done), or at once
        (``abort``: an interrupted or failed run, whose unfinished cases a resumed run
        evaluates again)."""
        if self._pool is not None:
            if abort:
                _terminate(self._pool)
            else:
                self._pool.shutdown()
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def _forkserver():
    """The forkserver context, its server running (started once per process, a fresh
    interpreter that imports ``WORKER_MODULES`` and forks each worker of every later pool).
    It starts with SIGINT ignored, which it keeps and hands to every worker it forks (from
    its first instruction), so a Ctrl-C while it imports or while workers start gives no
    traceback from any of them; it ends once the main process and its workers have."""
    import multiprocessing as mp
    from multiprocessing import forkserver

    context = mp.get_context("forkserver")
    context.set_forkserver_preload(list(WORKER_MODULES))
    with _sigint_ignored(), _parent_sys_path():
        forkserver.ensure_running()
    return context


@contextlib.contextmanager
def _parent_sys_path() -> Iterator[None]:
    """PYTHONPATH set to this process's ``sys.path`` while the forkserver starts: Python
    3.12's forkserver imports its preloads with its own path (the one of a fresh ``python
    -c``), where they could resolve to another copy of the package than this process's."""
    previous = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    try:
        yield
    finally:
        if previous is None:
            del os.environ["PYTHONPATH"]
        else:
            os.environ["PYTHONPATH"] = previous


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT while the forkserver starts: it inherits it (and hands it to every
    worker it forks), so a Ctrl-C while it or the workers still import (before
    ``_init_worker`` runs) gives no traceback from any of them.  The parent's own handler is
    back a moment later (starting the server does not wait for its imports)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _result(future) -> list[dict]:
    """A future's rows; ExecutorError if the executor lost them (evaluate_cases never raises,
    so any error here is the executor's: a worker killed, a scheduler gone)."""
    try:
        return future.result()
    except Exception as exc:
        raise _lost(exc) from None


def _lost(exc: Exception) -> ExecutorError:
    """The one-line error of a run whose executor lost its workers."""
    reason = str(exc).splitlines()[0] if str(exc) else ""
    return ExecutorError(f"the run lost its workers ({type(exc).__name__}: {reason})")


def _terminate(pool) -> None:
    """End a process pool's workers now: cancel the cases not started, terminate the
    running ones.  ``_processes`` is private, but the only handle on the workers before
    Python 3.14's ``terminate_workers``."""
    processes = list((pool._processes or {}).values())
    for process in processes:
        process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)
    for process in processes:
        process.join()


def _dask_failure(address: str | None, exc: BaseException) -> str:
    """One line on why the Dask cluster could not be used."""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    where = "a local Dask cluster" if address == "local" else f"the Dask scheduler at {address}"
    return f"cannot start {where}: {text}"


class Progress:
    """A progress bar with rate and ETA on stderr (tqdm), quiet when disabled.

    The first batch also pays each worker's start (imports, numba's compile), so a rate
    from it alone is no forecast (it read 2:03:47 for a two-minute study): until a second
    update the bar shows what is done and the time spent, with no rate or ETA."""

    #: The bar before its second update (tqdm's own fields, its rate and ETA left out).
    WARMING_UP = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}, first batch: no ETA yet]"

    def __init__(self, total: int, desc: str, enabled: bool = True):
        from tqdm import tqdm

        self._bar = tqdm(
            total=total,
            desc=desc,
            unit="case",
            disable=not enabled,
            dynamic_ncols=True,
            bar_format=self.WARMING_UP,
        )
        self._updates = 0

    def update(self, n: int = 1) -> None:
        self._updates += n > 0  # (a resume's count of recorded cases may be 0)
        if self._updates == 2:  # a rate that is not only the warm-up: tqdm's usual line
            self._bar.bar_format = None
        self._bar.update(n)

    def close(self) -> None:
        self._bar.close()


def record_cases(cases: list[Case], recorder: CaseRecorder, executor: Executor, bar) -> int:
    """Evaluate the cases not yet recorded, appending each batch's rows as they arrive
    (``CaseRecorder.append_rows``: on disk before the next batch is asked for) and advancing
    ``bar`` (already-recorded cases count as done); return how many were evaluated now."""
    todo = [c for c in cases if c.case_id not in recorder.done_ids]
    bar.update(len(cases) - len(todo))
    for rows in executor.map_batches(todo):
        recorder.append_rows(rows)
        bar.update(len(rows))
    return len(todo)


def run_cases(
    cases: list[Case],
    recorder: CaseRecorder,
    executor: Executor,
    *,
    desc: str,
    progress: bool,
) -> int:
    """``record_cases`` under its own progress bar."""
    bar = Progress(len(cases), desc, progress)
    try:
        return record_cases(cases, recorder, executor, bar)
    finally:
        bar.close()
