"""Independent pieces of work on all cores, or one after another: the same results either way.

:func:`executor` gives something with ``submit(fn, *args) -> future`` (as
:class:`concurrent.futures.Executor`): a process pool of ``jobs`` workers, or,
for ``jobs = 1``, :class:`Serial`, which runs each piece at once in the caller.
The pieces must be module-level functions of picklable arguments; each is
deterministic, so the results do not depend on the number of workers, only
the order of their progress lines does.  The workers are fresh interpreters
(``spawn``) with one BLAS thread each.
"""
from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

from pneu_sim.base.errors import ScenarioError


class Serial:
    """An executor that runs each submitted call at once, in the calling process."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        f: Future = Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - re-raised by result(), as a pool would
            f.set_exception(exc)
        return f

    def __enter__(self) -> Serial:
        return self

    def __exit__(self, *exc: object) -> None:
        return None


JOBS_ENV = "PNEU_JOBS"
"""Environment variable: the default number of worker processes (else one per CPU this process may use)."""


def default_jobs() -> int:
    """:data:`JOBS_ENV` if set (a positive integer), else the CPUs this process may run on.

    Raises
    ------
    ScenarioError
        :data:`JOBS_ENV` is set to something else than a positive integer.
    """
    text = os.environ.get(JOBS_ENV, "")
    if text:
        if not text.isdigit() or int(text) < 1:
            raise ScenarioError(JOBS_ENV, f"must be a positive integer, got {text!r}")
        return int(text)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def one_blas_thread() -> None:
    """Set :data:`BLAS_THREAD_VARIABLES` to 1 (unless set) for the worker processes started after: the workers
    are the parallelism (OpenBLAS's own threads beside them made the report's CPU time 2.3x, and slower than
    one process; two sweep workers with two BLAS threads each gave 1.52x instead of 1.86x on two cores)."""
    for var in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(var, "1")


def local_cluster(workers: int | None = None) -> Any:
    """A ``distributed.LocalCluster`` of ``workers`` single-threaded worker processes (default
    :func:`default_jobs`), each with one BLAS thread (:func:`one_blas_thread`), everything on loopback (its
    dashboard on a free port)."""
    import dask
    from distributed import LocalCluster

    one_blas_thread()
    with dask.config.set(LOCAL_WORKER_CONFIG):
        return LocalCluster(n_workers=workers or default_jobs(), threads_per_worker=1, processes=True,
                            host="127.0.0.1", dashboard_address="127.0.0.1:0")


LOCAL_WORKER_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                       "distributed.worker.profile.enabled": False}
"""Dask settings of a local cluster's workers: glibc's own threshold for giving freed memory back (Dask sets
64 KiB, which made the numerical pieces' system time 9x: 18 s against 2 s for ``report --quick``), and no
statistical profiler (a thread sampling each task's stack every 10 ms)."""


class DaskPool:
    """``submit(fn, *args) -> future`` on Dask: a :func:`local_cluster` of ``jobs`` workers, or the running
    cluster of ``scheduler`` (``tcp://HOST:8786``).  A context manager: leaving it closes the client and the
    local cluster.

    Pieces go to the scheduler in the order they were submitted, only as many at a time as the cluster has
    threads (its workers' ``nthreads``, asked again each time one ends, so workers that join are used): the
    order of a process pool, the longest first when submitted so.  Handed all at once, the scheduler spreads
    pieces of unknown and very different durations blindly; the report took 440 s that way against 367 s
    with a process pool on this machine.  Each call is a task of its own (``pure=False``); a task lost with its
    worker is run again by the scheduler.  The futures are :class:`concurrent.futures.Future`.
    """

    def __init__(self, jobs: int | None = None, scheduler: str | None = None) -> None:
        import threading
        from collections import deque

        from distributed import Client

        self.cluster = None if scheduler else local_cluster(jobs)
        self.client = Client(scheduler, timeout="30s") if scheduler else Client(self.cluster)
        self._lock = threading.Lock()
        self._pending: deque = deque()
        self._running = 0

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        f: Future = Future()
        with self._lock:
            self._pending.append((f, fn, args, kwargs))
            self._pump()
        return f

    def _slots(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def _pump(self) -> None:  # with the lock held
        slots = self._slots() if self._pending else 0
        while self._pending and self._running < slots:
            f, fn, args, kwargs = self._pending.popleft()
            self._running += 1
            task = self.client.submit(fn, *args, pure=False, **kwargs)
            task.add_done_callback(lambda t, f=f: self._done(t, f))

    def _done(self, task: Any, f: Future) -> None:
        try:
            f.set_result(task.result())
        except BaseException as exc:  # noqa: BLE001 - re-raised by the future's result(), as a pool would
            f.set_exception(exc)
        with self._lock:
            self._running -= 1
            self._pump()

    def __enter__(self) -> DaskPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def executor(jobs: int | None = None) -> Serial | DaskPool:
    """A :class:`DaskPool` of ``jobs`` local worker processes (default :func:`default_jobs`), or :class:`Serial`
    for 1.

    Raises
    ------
    ValueError
        ``jobs`` below 1.
    """
    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    if jobs == 1:
        return Serial()
    return DaskPool(jobs)


BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Set to 1 (unless set already) for the workers of a pool."""
