"""Executors: where the runs of a sweep execute.

An executor takes the sweep's list of ``(method, seed)`` jobs and runs each into the sweep
folder's store (:mod:`benchmarks.harness.store`), reporting every result and failure as it
comes. The sweep (:func:`benchmarks.harness.sweep.run_sweep`) picks one by name:

- ``local``: this machine's processes (:class:`~benchmarks.executors.local.LocalExecutor`);
- ``ray``: tasks on a Ray cluster (:class:`~benchmarks.executors.ray.RayExecutor`, the
  ``ray`` extra).

Both keep the same folder, resume, locking and tables. An executor's module is imported only
when it is asked for, so this package imports neither Ray nor the harness.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from auv_gym.registry import Registry

if TYPE_CHECKING:
    from benchmarks.harness.errors import RunFailed

__all__ = ["EXECUTORS", "Executor", "Failure", "Finished", "Job", "make_executor"]

#: One run of a sweep -- ``(method, seed)``.
Job = tuple[str, int]
#: Called with each job and its summary as it finishes (None when another sweep ran it).
Finished = Callable[[Job, "dict | None"], None]
#: Called with each failed job's error; it may raise to stop the executor.
Failure = Callable[["RunFailed"], None]


def _local(jobs: int, address: str | None) -> Executor:
    """This machine's worker processes (LocalExecutor)."""
    from benchmarks.executors.local import LocalExecutor

    return LocalExecutor(jobs=jobs, address=address)


def _ray(jobs: int, address: str | None) -> Executor:
    """Tasks on a Ray cluster (RayExecutor; the ray extra)."""
    from benchmarks.executors.ray import RayExecutor  # imports ray only when chosen

    return RayExecutor(jobs=jobs, address=address)


#: Sweep executors by name, under the one rule of :class:`auv_gym.registry.Registry` -- a
#: factory ``(jobs, address) -> Executor``; a package adds one through the entry-point group
#: ``auv_gym.executors`` (or ``EXECUTORS.register``).
EXECUTORS: Registry[Callable[[int, str | None], Executor]] = Registry(
    "executor", {"local": _local, "ray": _ray}, "auv_gym.executors"
)


class Executor(Protocol):
    """What a sweep needs of an executor.

    Built as ``Class(jobs=..., address=...)``; the constructor refuses what cannot work
    (e.g. Ray not installed) before any run starts.
    """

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
        """Run every job of ``todo`` of the scenario file ``source`` into the sweep folder
        ``out``, calling ``finished`` and ``failure`` as each completes. A job whose lock
        another sweep holds is reported to ``finished`` with None. ``expected_hash``: the
        scenario version the folder is owned for (a run of another version fails);
        ``timeout_s``: each run's wall-clock limit (None: the scenario file's)."""


def make_executor(name: str, *, jobs: int = 1, address: str | None = None) -> Executor:
    """The executor registered as ``name``, with ``jobs`` workers (local processes, or the
    CPUs of a Ray instance it starts) and the Ray ``address`` (``"auto"``,
    ``"ray://host:10001"``; only for ``ray``).

    Raises:
        SweepError: unknown name, ``jobs`` not a whole number >= 1, ``address`` for an
            executor that takes none, or an executor whose extra is not installed (the
            message says how to install it).
    """
    from benchmarks.harness.errors import SweepError

    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise SweepError(f"jobs must be a whole number >= 1 (worker processes), got {jobs!r}")
    if name not in EXECUTORS:
        raise SweepError(f"executor must be one of {', '.join(EXECUTORS)}, got {name!r}")
    return EXECUTORS[name](jobs, address)
