"""Where episodes run: a small executor interface with inline, local-process and Ray backends.

The harness hands an executor a picklable worker factory and a list of jobs and consumes
``(job, outcome)`` pairs as they finish; an outcome is the worker's result or a
:class:`JobFailed` saying why there is none (the worker process died, or the worker raised).
The driver is the only writer of results, so whatever an executor retries, a job yields
exactly once. Each worker process builds its own simulators (EGL contexts are per process);
processes are started with ``spawn`` so no GL or MuJoCo state is inherited through ``fork``.

:class:`LocalExecutor` runs jobs on a ``concurrent.futures.ProcessPoolExecutor`` with at most
one job in flight per worker. A worker that dies (segfault, ``os._exit``, SIGKILL by the OOM
killer) breaks the pool (``BrokenProcessPool``); the executor finds which job that worker was
running (each worker notes its current job in a scratch file named by its pid) and the
signal or exit code, rebuilds the pool, requeues the other in-flight jobs unchanged and
retries the culprit up to ``max_attempts`` times before yielding it as failed. It never
waits on a dead worker, so a run always ends.

A worker that hangs (a simulator stuck in C code, a deadlock) is stopped by the episode
watchdog: with ``job_timeout`` set, each job arms :func:`faulthandler.dump_traceback_later`,
whose C thread needs no GIL, so it fires even when Python is stuck; it writes the worker's
stack to a scratch file and exits the process. The executor then reports that episode as
``episode_timeout`` with the frame it was stuck in, and does not retry it.
"""

from __future__ import annotations

import contextlib
import faulthandler
import os
import shutil
import signal
import sys
import tempfile
from collections import deque
from collections.abc import Callable, Hashable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

Worker = Callable[[Any], Any]
WorkerFactory = Callable[[], Worker]
JobKey = Callable[[Any], Hashable]

EXECUTORS = ("local", "inline", "ray")


@dataclass(frozen=True)
class JobFailed:
    """No result for a job: why, and how many times it was started."""

    cause: str
    attempts: int = 1
    kind: str = "worker_died"
    """``worker_died`` (the process running it died) or ``harness_error`` (the worker raised)."""


class Executor(Protocol):
    """Runs ``worker(job)`` for every job; yields ``(job, result | JobFailed)`` as each ends."""

    def run(self, factory: WorkerFactory, jobs: Iterable[Any],
            key: JobKey) -> Iterator[tuple[Any, Any]]:
        """Yield one outcome per job, in completion order."""


def safe_call(worker: Worker, job: Any) -> Any:
    """``worker(job)``, turning any exception into a :class:`JobFailed` (the run goes on)."""
    try:
        return worker(job)
    except SystemExit as e:  # sys.exit() in a policy running in the worker's thread
        return JobFailed(f"the episode called sys.exit({e.code!r})", kind="harness_error")
    except Exception as e:  # noqa: BLE001 - a bad episode must not end the run
        return JobFailed(f"{type(e).__name__}: {e}", kind="harness_error")


class InlineExecutor:
    """Runs jobs one by one in this process (``--executor inline``; debugging only).

    A crashing policy or simulator takes the whole run with it.
    """

    def run(self, factory: WorkerFactory, jobs: Iterable[Any],
            key: JobKey) -> Iterator[tuple[Any, Any]]:
        """Yield outcomes in job order."""
        worker = factory()
        try:
            for job in jobs:
                yield job, safe_call(worker, job)
        finally:
            close = getattr(worker, "close", None)
            if close is not None:
                close()


# ---------------------------------------------------------------- local process pool

_worker: Worker | None = None
_factory: WorkerFactory | None = None
_scratch: Path | None = None
_timeout: float | None = None


def _init(factory: WorkerFactory, scratch: str, timeout: float | None = None) -> None:
    from tampnav_bench.harness.isolation import exit_with_parent

    global _factory, _scratch, _timeout
    _factory, _scratch, _timeout = factory, Path(scratch), timeout
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's to handle
    exit_with_parent()  # a driver killed by SIGKILL leaves no orphaned worker behind


def _call(job_key: str, job: Any) -> Any:
    assert _scratch is not None and _factory is not None
    note = _scratch / str(os.getpid())
    note.write_text(job_key)
    try:
        with watchdog(_timeout, _scratch / f"{os.getpid()}.stuck"):
            return _run_job(job)
    finally:
        note.unlink(missing_ok=True)


@contextlib.contextmanager
def watchdog(timeout: float | None, path: Path | None = None) -> Iterator[None]:
    """Exit this process if the block runs longer than ``timeout`` s (None: disarmed).

    Every thread's stack is written first, to ``path`` (removed when the block ends in
    time) or, without one, to standard error (a Ray worker's log).
    """
    if timeout is None:
        yield
        return
    with contextlib.ExitStack() as stack:
        out = sys.stderr if path is None else stack.enter_context(open(path, "w"))
        faulthandler.dump_traceback_later(timeout, repeat=False, file=out, exit=True)
        try:
            yield
        finally:
            faulthandler.cancel_dump_traceback_later()
    if path is not None:
        path.unlink(missing_ok=True)


def stuck_where(dump: str, most: int = 3) -> str:
    """Where each thread was in a faulthandler dump: its innermost ``File …`` line.

    Up to ``most`` threads, "; "-joined (the dump lists the innermost frame first). When the
    innermost frame is in the standard library, the innermost frame outside it follows in
    brackets ("…re/__init__.py", line 166 in match (from "…/policy.py", line 9 in act)).
    """
    import sysconfig

    stdlib = sysconfig.get_paths()["stdlib"]
    blocks = [[ln.strip() for ln in b.splitlines() if ln.strip().startswith("File ")]
              for b in dump.split("Thread 0x")[1:] or [dump]]
    tops = []
    for frames in (b for b in blocks if b):
        own = next((f for f in frames if not f.startswith(f'File "{stdlib}')), frames[0])
        tops.append(frames[0] if own == frames[0] else f"{frames[0]} (from {own})")
    return "; ".join(tops[:most]) if tops else "no Python frame recorded"


def _run_job(job: Any) -> Any:
    """Run one job on this process's worker, building the worker on first use."""
    global _worker
    assert _factory is not None
    if _worker is None:
        try:
            _worker = _factory()
        except Exception as e:  # noqa: BLE001
            return JobFailed(f"worker start failed: {type(e).__name__}: {e}",
                             kind="harness_error")
        # Runs when the pool shuts the worker down: the policy's close() (and the env's).
        close = getattr(_worker, "close", None)
        if callable(close):
            from multiprocessing.util import Finalize

            Finalize(None, close, exitpriority=10)
    return safe_call(_worker, job)


def describe_exit(exitcode: int | None) -> str:
    """``killed by SIGSEGV`` / ``exit code 3``."""
    from tampnav_bench.harness.isolation import describe_exit as d

    return d(exitcode)


class LocalExecutor:
    """Runs jobs on up to ``workers`` local processes, surviving dead workers (see module)."""

    def __init__(self, workers: int, max_attempts: int = 2,
                 job_timeout: float | None = None) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        if max_attempts < 1:
            raise ValueError(f"max_attempts must be >= 1, got {max_attempts}")
        if job_timeout is not None and not job_timeout > 0:
            raise ValueError(f"job_timeout must be > 0 seconds, got {job_timeout}")
        self.workers = workers
        self.max_attempts = max_attempts
        self.job_timeout = job_timeout
        self.pools_started = 0

    def run(self, factory: WorkerFactory, jobs: Iterable[Any],
            key: JobKey) -> Iterator[tuple[Any, Any]]:
        """Yield outcomes in completion order; the pool is rebuilt after each worker death."""
        import multiprocessing as mp

        pending = deque(jobs)
        n = max(1, min(self.workers, len(pending), os.cpu_count() or 1))
        deaths: dict[Hashable, int] = {}
        scratch = Path(tempfile.mkdtemp(prefix="tampnav-pool-"))
        try:
            while pending:
                self.pools_started += 1
                for f in scratch.iterdir():
                    f.unlink()
                pool = ProcessPoolExecutor(n, mp_context=mp.get_context("spawn"),
                                           initializer=_init,
                                           initargs=(factory, str(scratch), self.job_timeout))
                # The pool's own pid → Process map (kept after a break; private but stable
                # since 3.2): it gives the dead worker's exit code. Without it: "unknown".
                procs = getattr(pool, "_processes", None)
                procs = {} if procs is None else procs
                inflight: dict[Any, Any] = {}
                broken = False
                try:
                    while (pending or inflight) and not broken:
                        while pending and len(inflight) < n:
                            job = pending.popleft()
                            try:
                                inflight[pool.submit(_call, str(key(job)), job)] = job
                            except BrokenProcessPool:
                                pending.appendleft(job)
                                broken = True
                                break
                        if broken:
                            break
                        done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                        for fut in done:
                            try:
                                out = fut.result()
                            except BrokenProcessPool:
                                broken = True
                                continue
                            except Exception as e:  # noqa: BLE001 - e.g. an unpicklable result
                                out = JobFailed(f"{type(e).__name__}: {e}", kind="harness_error")
                            job = inflight.pop(fut)
                            if isinstance(out, JobFailed):
                                out = JobFailed(out.cause, deaths.get(key(job), 0) + 1, out.kind)
                            yield job, out
                    if broken:
                        yield from self._after_break(inflight, procs, scratch, pending, deaths,
                                                     key)
                finally:
                    pool.shutdown(wait=True, cancel_futures=True)
        finally:
            shutil.rmtree(scratch, ignore_errors=True)

    def _after_break(self, inflight, procs, scratch, pending, deaths,
                     key) -> Iterator[tuple[Any, Any]]:
        """Blame the job(s) of the dead worker(s); requeue or fail them; requeue the rest."""
        for fut, job in list(inflight.items()):
            if fut.done() and not fut.cancelled() and fut.exception() is None:
                del inflight[fut]  # finished before the break: keep its result
                yield job, fut.result()
        for p in list(procs.values()):
            p.join(5)
        by_key = {str(key(j)): j for j in inflight.values()}
        running, stuck = {}, {}
        for p in list(procs.values()):
            note = scratch / str(p.pid)
            if note.exists():
                running[note.read_text()] = p.exitcode
                dump = scratch / f"{p.pid}.stuck"
                if dump.exists() and dump.stat().st_size:
                    stuck[note.read_text()] = stuck_where(dump.read_text(errors="replace"))
        sigterm = -int(signal.SIGTERM)
        # The pool SIGTERMs the survivors when it breaks: the culprit exited otherwise.
        culprits = {k: c for k, c in running.items() if c != sigterm and k in by_key}
        if not culprits:
            culprits = {k: running.get(k) for k in by_key}
        for k, job in by_key.items():
            if k not in culprits:
                pending.appendleft(job)
                continue
            deaths[key(job)] = deaths.get(key(job), 0) + 1
            if k in stuck:  # the watchdog stopped it: a hang, not a crash; not retried
                yield job, JobFailed(f"episode took longer than {self.job_timeout:g} s; its "
                                     f"worker process was stopped while in {stuck[k]}",
                                     deaths[key(job)], kind="episode_timeout")
                continue
            if deaths[key(job)] >= self.max_attempts:
                code = culprits[k]
                why = describe_exit(code) if code is not None else "exit status unknown"
                yield job, JobFailed(f"worker process died while running this episode "
                                     f"({why}; tried {deaths[key(job)]} times)",
                                     deaths[key(job)])
            else:
                pending.appendleft(job)


def make_executor(kind: str = "local", workers: int = 1, address: str | None = None,
                  max_attempts: int = 2, job_timeout: float | None = None) -> Executor:
    """The executor named by ``--executor`` (``local``, ``inline`` or ``ray``).

    ``job_timeout`` (seconds per episode) arms the watchdog of the local and Ray executors;
    the inline executor runs in the driver and cannot stop a hung episode.
    """
    if kind == "inline":
        return InlineExecutor()
    if kind == "local":
        return LocalExecutor(workers, max_attempts=max_attempts, job_timeout=job_timeout)
    if kind == "ray":
        from tampnav_bench.harness.ray_executor import RayExecutor

        return RayExecutor(address=address, workers=workers, max_attempts=max_attempts,
                           job_timeout=job_timeout)
    from tampnav_bench.errors import RegistryError

    raise RegistryError(f"unknown executor {kind!r} (known: {', '.join(EXECUTORS)})")
