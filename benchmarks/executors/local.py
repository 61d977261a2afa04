"""The local executor: a sweep's runs in this machine's processes.

``jobs <= 1`` runs them one after another in this process; more runs them in a pool of
``jobs`` worker processes, each pinned to one BLAS/OpenMP thread and tied to the parent's
life (a killed sweep leaves no orphan finishing the queue).

Methods registered in this process at run time (``register_method``) reach the workers
whatever the start method: a fork inherits them, and a ``spawn`` or ``forkserver`` worker
(``AUV_GYM_START_METHOD``, or Python's default) registers again each one given by its
``"module:function"`` entry point. One registered as a Python object cannot be sent to such
a worker: the sweep refuses it at submission, in one line.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from benchmarks.executors import Failure, Finished, Job
from benchmarks.executors.registrations import portable_registrations, register_again
from benchmarks.harness.errors import RunFailed, SweepError
from benchmarks.harness.job import pin_threads, run_one

__all__ = ["LocalExecutor"]


class LocalExecutor:
    """Runs jobs here: in this process (``jobs <= 1``) or ``jobs`` worker processes."""

    def __init__(self, jobs: int = 1, address: str | None = None) -> None:
        if address is not None:
            raise SweepError("--address is for --executor ray")
        self.jobs = jobs

    def execute(
        self,
        source: str,
        todo: list[Job],
        out: Path,
        finished: Finished,
        failure: Failure,
        expected_hash: str | None = None,
        timeout_s: float | None = None,
    ) -> None:
        """See :meth:`benchmarks.executors.Executor.execute`."""
        _execute(source, todo, out, self.jobs, finished, failure, expected_hash, timeout_s)


def _execute(
    source: str,
    todo: list[Job],
    out: Path,
    jobs: int,
    finished: Finished,
    failure: Failure,
    expected_hash: str | None = None,
    timeout_s: float | None = None,
) -> None:
    """Run ``todo`` in this process (``jobs <= 1``) or in a pool of ``jobs`` workers,
    reporting each result to ``finished`` and each failure to ``failure`` as it happens
    (``failure`` may raise to stop: queued runs are then cancelled)."""
    if jobs <= 1:
        for job in todo:
            try:
                finished(job, run_one(source, *job, str(out), expected_hash, timeout_s))
            except RunFailed as exc:
                failure(exc)
        return
    context = multiprocessing.get_context(os.environ.get("AUV_GYM_START_METHOD") or None)
    pool = ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=context,
        initializer=_worker_init,
        initargs=(portable_registrations(context.get_start_method()),),
    )
    try:
        futures = {
            pool.submit(run_one, source, m, s, str(out), expected_hash, timeout_s): (m, s)
            for m, s in todo
        }
        for future in as_completed(futures):
            try:
                finished(futures[future], future.result())
            except RunFailed as exc:
                failure(exc)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _worker_init(registrations: list[dict[str, Any]] | None = None) -> None:
    """Sweep worker: die with the parent (Linux ``PR_SET_PDEATHSIG``: no orphans that finish
    the queue when the parent was killed), use one BLAS/OpenMP thread, and register the
    parent's run-time methods again (:func:`portable_registrations`; empty for a fork)."""
    register_again(registrations)
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
        if os.getppid() == 1:  # the parent died before prctl took effect
            os._exit(1)
    pin_threads()
