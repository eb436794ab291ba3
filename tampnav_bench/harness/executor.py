"""Where episodes run: a small executor interface with in-process and local-process backends.

The harness hands an executor a picklable worker factory and a list of jobs and consumes
results as they finish. A distributed backend (Ray) only has to implement ``Executor``.
Each worker process builds its own simulators (EGL contexts are per process); processes are
started with ``spawn`` so no GL or MuJoCo state is inherited through ``fork``.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Protocol

Worker = Callable[[Any], Any]
WorkerFactory = Callable[[], Worker]

_worker: Worker | None = None


class Executor(Protocol):
    """Runs ``worker(job)`` for every job; yields results in completion order."""

    def run(self, factory: WorkerFactory, jobs: Iterable[Any]) -> Iterator[Any]:
        """Yield one result per job, as each finishes."""


class InlineExecutor:
    """Runs jobs one by one in this process (``--workers 1``; easiest to debug)."""

    def run(self, factory: WorkerFactory, jobs: Iterable[Any]) -> Iterator[Any]:
        """Yield results in job order."""
        worker = factory()
        try:
            for job in jobs:
                yield worker(job)
        finally:
            close = getattr(worker, "close", None)
            if close is not None:
                close()


def _init(factory: WorkerFactory) -> None:
    global _worker
    _worker = factory()


def _call(job: Any) -> Any:
    assert _worker is not None
    return _worker(job)


class ProcessExecutor:
    """Runs jobs on ``workers`` local processes (one simulator cache per process)."""

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = workers

    def run(self, factory: WorkerFactory, jobs: Iterable[Any]) -> Iterator[Any]:
        """Yield results in completion order (a job per task, so long episodes don't block)."""
        ctx = mp.get_context("spawn")
        with ctx.Pool(self.workers, initializer=_init, initargs=(factory,),
                      maxtasksperchild=None) as pool:
            yield from pool.imap_unordered(_call, list(jobs), chunksize=1)


def make_executor(workers: int) -> Executor:
    """Inline for one worker, local processes otherwise."""
    return InlineExecutor() if workers <= 1 else ProcessExecutor(workers)
