"""Executors: cases to rows, serially, on N local processes or on a Dask cluster.

Each worker loads the study once and keeps its plants; rows come back as they finish
and the main process appends them to the recorder, so memory stays flat.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

from design.study import Study
from optimisation.results.recorder import CaseRecorder
from optimisation.search.cases import Case, evaluate_case

_WORKER_STUDY: Study | None = None


def _init_worker(study: Study) -> None:
    global _WORKER_STUDY
    _WORKER_STUDY = study


def _worker_evaluate(case: Case) -> dict:
    assert _WORKER_STUDY is not None
    return evaluate_case(_WORKER_STUDY, case)


class Executor:
    """Maps cases to rows: serially, on N local processes, or on a Dask cluster."""

    def __init__(self, study: Study, *, workers: int = 1, dask: str | None = None):
        self.study = study
        self.workers = workers
        self.dask = dask
        self._pool = None
        self._client = None
        self._cluster = None
        if dask:
            from dask.distributed import Client, LocalCluster

            if dask == "local":
                self._cluster = LocalCluster(
                    n_workers=max(1, workers),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                )
                self._client = Client(self._cluster)
            else:
                self._client = Client(dask)
            self._study_future = self._client.scatter(study, broadcast=True)
        elif workers > 1:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            self._pool = ProcessPoolExecutor(
                max_workers=workers,
                mp_context=mp.get_context("spawn"),
                initializer=_init_worker,
                initargs=(study,),
            )

    def map(self, cases: list[Case]) -> Iterator[dict]:
        """Rows as they finish (not in order).  At most a few cases per worker are in flight,
        so neither the futures nor their results pile up as the number of cases grows."""
        if self._client is None and self._pool is None:
            for case in cases:
                yield evaluate_case(self.study, case)
            return
        window = 4 * max(1, self.workers)
        pending = iter(cases)
        if self._client is not None:
            from dask.distributed import as_completed

            def submit(case):
                return self._client.submit(evaluate_case, self._study_future, case, pure=False)

            running = as_completed([submit(c) for c in itertools.islice(pending, window)])
            for future in running:
                row = future.result()
                future.release()
                nxt = next(pending, None)
                if nxt is not None:
                    running.add(submit(nxt))
                yield row
            return
        from concurrent.futures import FIRST_COMPLETED, wait

        running = {
            self._pool.submit(_worker_evaluate, c) for c in itertools.islice(pending, window)
        }
        while running:
            done, running = wait(running, return_when=FIRST_COMPLETED)
            for future in done:
                nxt = next(pending, None)
                if nxt is not None:
                    running.add(self._pool.submit(_worker_evaluate, nxt))
                yield future.result()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()


class Progress:
    """A progress bar with rate and ETA on stderr (tqdm), quiet when disabled."""

    def __init__(self, total: int, desc: str, enabled: bool = True):
        from tqdm import tqdm

        self._bar = tqdm(
            total=total, desc=desc, unit="case", disable=not enabled, dynamic_ncols=True
        )

    def update(self, n: int = 1) -> None:
        self._bar.update(n)

    def close(self) -> None:
        self._bar.close()


def record_cases(cases: list[Case], recorder: CaseRecorder, executor: Executor, bar) -> int:
    """Evaluate the cases not yet recorded, appending each row as it arrives and advancing
    ``bar`` (already-recorded cases count as done); return how many were evaluated now."""
    todo = [c for c in cases if c.case_id not in recorder.done_ids]
    bar.update(len(cases) - len(todo))
    for row in executor.map(todo):
        recorder.append(row)
        bar.update()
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
