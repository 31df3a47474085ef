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
from concurrent.futures import Future, ProcessPoolExecutor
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


def executor(jobs: int | None = None) -> Serial | ProcessPoolExecutor:
    """A pool of ``jobs`` worker processes (default :func:`default_jobs`), or :class:`Serial` for 1.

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
    import multiprocessing

    # one BLAS thread per worker: the workers are the parallelism (OpenBLAS's own threads beside them made
    # the report's CPU time 2.3x, and slower than one process); fresh interpreters read it at their import
    for var in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(var, "1")
    return ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))


BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Set to 1 (unless set already) for the workers of a pool."""
