"""The Ray executor of a sweep: each (scenario, method, seed) run is one Ray task.

    auv-bench run paper-sim --executor ray                   # a local Ray instance, --jobs CPUs
    auv-bench run paper-sim --executor ray --address auto    # the cluster `ray start` joined

A task gets the scenario's text (not its path: a worker on another machine does not see this
one's files), runs the episode with one thread (``num_cpus=1``, BLAS/torch pinned) and
returns the run's files; this process -- the driver -- keeps the store: it claims each run's
lock before submitting it, writes what comes back atomically into the sweep folder (the
summary last) and releases the lock, so the folder, resuming a killed sweep, concurrent
sweeps, tables and figures behave exactly as with the local executor. The nodes of a cluster
need the same auv-gym installed (``pip install 'auv-gym[ray]'`` of the same commit; each
summary's ``provenance`` names the commit and host that ran it).
"""

from __future__ import annotations

import json
import tempfile
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType

from benchmarks.executors import Failure, Finished, Job
from benchmarks.executors.registrations import portable_registrations, register_again
from benchmarks.harness.errors import SweepError
from benchmarks.harness.job import compute_run
from benchmarks.harness.store import begin_run, release_run, run_dir, run_failed, store_run

__all__ = ["INSTALL_HINT", "RayExecutor", "execute_on_ray", "ray_session", "require_ray"]

INSTALL_HINT = "--executor ray needs the ray extra: pip install -e '.[ray]'"
#: The object store of a Ray instance this executor starts: runs return a few hundred kB.
_LOCAL_OBJECT_STORE_BYTES = 128 * 1024**2


def require_ray() -> ModuleType:
    """The ``ray`` module, or a SweepError (exit 2 in the CLI) that says how to install it."""
    try:
        import ray
    except ImportError:
        raise SweepError(INSTALL_HINT) from None
    return ray


@contextmanager
def ray_session(address: str | None = None, jobs: int = 1) -> Iterator[None]:
    """Ray connected for the ``with`` block: to ``address`` (``"auto"``, ``"ray://..."``),
    or a local instance with ``jobs`` CPUs when None; left as it was if already initialised
    (so sweeps of several grid variants share one cluster connection)."""
    ray = require_ray()
    if ray.is_initialized():
        yield
        return
    local = {} if address else {"num_cpus": jobs, "object_store_memory": _LOCAL_OBJECT_STORE_BYTES}
    ray.init(address=address, include_dashboard=False, log_to_driver=False, **local)
    try:
        yield
    finally:
        ray.shutdown()


class RayExecutor:
    """Runs jobs as Ray tasks: on the cluster at ``address``, or on a local Ray instance
    with ``jobs`` CPUs that it starts (and stops) when none is connected. Refuses at
    construction when the ``ray`` extra is not installed."""

    def __init__(self, jobs: int = 1, address: str | None = None) -> None:
        require_ray()
        self.jobs, self.address = jobs, address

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
        execute_on_ray(
            source, todo, out, self.jobs, finished, failure, self.address, expected_hash, timeout_s
        )


def _task(
    text: bytes,
    file_name: str,
    method: str,
    seed: int,
    expected_hash: str | None = None,
    timeout_s: float | None = None,
    registrations: list[dict] | None = None,
) -> tuple[str, object]:
    """One run on a Ray worker: ``("ok", files)`` or ``("error", (message, traceback))``;
    ``registrations``: the sweeping process's run-time methods, registered here first
    (:mod:`benchmarks.executors.registrations`)."""
    try:
        register_again(registrations)
        with tempfile.TemporaryDirectory(prefix="auv-bench-") as tmp:
            path = Path(tmp) / file_name
            path.write_bytes(text)
            return "ok", compute_run(str(path), method, seed, expected_hash, timeout_s)
    except Exception as exc:
        return "error", (f"{type(exc).__name__}: {exc}", traceback.format_exc())


def execute_on_ray(
    source: str,
    todo: list[Job],
    out: Path,
    jobs: int,
    finished: Finished,
    failure: Failure,
    address: str | None = None,
    expected_hash: str | None = None,
    timeout_s: float | None = None,
) -> None:
    """Run ``todo`` as Ray tasks, reporting each result to ``finished`` and each failure to
    ``failure`` as it completes (``failure`` may raise to stop: the tasks still queued are
    cancelled and their locks released). Connects to ``address`` or, when None and no Ray
    instance is running in this process, starts a local one with ``jobs`` CPUs (and shuts it
    down afterwards)."""
    ray = require_ray()
    registrations = portable_registrations("spawn")  # a Ray node imports afresh; refuses objects
    started = not ray.is_initialized()
    if started:
        local = (
            {} if address else {"num_cpus": jobs, "object_store_memory": _LOCAL_OBJECT_STORE_BYTES}
        )
        ray.init(address=address, include_dashboard=False, log_to_driver=False, **local)
    task = ray.remote(num_cpus=1, max_retries=0)(_task)
    text, file_name = Path(source).read_bytes(), Path(source).name
    pending: dict[object, Job] = {}
    try:
        for job in todo:
            if not begin_run(run_dir(out, *job)):  # another sweep runs it or has run it
                finished(job, None)
                continue
            pending[task.remote(text, file_name, *job, expected_hash, timeout_s, registrations)] = (
                job
            )
        while pending:
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            job = pending.pop(ref)
            folder = run_dir(out, *job)
            try:
                status, payload = ray.get(ref)
            except ray.exceptions.RayError as exc:  # the worker died (OOM, node lost)
                status, payload = "error", (f"{type(exc).__name__}: {exc}", str(exc))
            try:
                if status == "ok":
                    store_run(folder, payload, expected_hash)
                    summary = json.loads(payload["summary.json"])
                else:
                    error = run_failed(folder, *job, *payload)
            finally:
                release_run(folder)
            if status == "ok":
                finished(job, summary)
            else:
                failure(error)
    finally:
        for ref, job in pending.items():
            ray.cancel(ref, force=True)
            release_run(run_dir(out, *job))
