"""One job of a sweep: a (scenario, method, seed) episode computed and stored in its run
folder (:mod:`benchmarks.harness.store`). The executors (:mod:`benchmarks.executors`) call
:func:`run_one` where the sweep folder is, or :func:`compute_run` where it is not."""

from __future__ import annotations

import hashlib
import json
import signal
import sys
import threading
import time
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import gymnasium as gym

import auv_gym  # noqa: F401  (registers the environments)
from auv_gym.params import get_params
from benchmarks.harness.constraints import constraint_metrics
from benchmarks.harness.errors import RunTimeout, ScenarioChanged
from benchmarks.harness.metrics import summarise
from benchmarks.harness.provenance import plugin_provenance, provenance
from benchmarks.harness.runner import base_env, run_episode
from benchmarks.harness.scenarios import Scenario, load_scenario_text
from benchmarks.harness.steplog import step_log_gzip
from benchmarks.harness.store import (
    STEPS_SHA256,
    _json,
    begin_run,
    release_run,
    run_dir,
    run_failed,
    store_run,
)
from controllers.base import ControlContext
from controllers.registry import METHODS, make_method

__all__ = ["compute_run", "pin_threads", "run_one"]


def pin_threads() -> None:
    """One BLAS/OpenMP thread (and one torch thread if torch is loaded) in this process: the
    ms columns then measure the method, not contention between parallel workers."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def run_one(
    scenario_path: str,
    method: str,
    seed: int,
    out: str,
    expected_hash: str | None = None,
    timeout_s: float | None = None,
) -> dict | None:
    """Run one (scenario, method, seed) and write its files; returns the summary, or None if
    another sweep is running it (its lock is held) or has just finished it.
    ``expected_hash``: the scenario version the sweep owns the folder for; a run whose
    scenario file no longer has it fails instead of writing another version's numbers.

    Raises:
        RunFailed: the run raised; the traceback is saved to the run's ``error.txt``.
    """
    folder = run_dir(Path(out), method, seed)
    if not begin_run(folder):
        return None
    try:
        return _run_one(scenario_path, method, seed, folder, expected_hash, timeout_s)
    except Exception as exc:
        message = f"{type(exc).__name__}: {exc}"
        raise run_failed(folder, method, seed, message, traceback.format_exc()) from None
    finally:
        release_run(folder)


def _run_one(
    scenario_path: str,
    method: str,
    seed: int,
    folder: Path,
    expected_hash: str | None,
    timeout_s: float | None = None,
) -> dict:
    files = compute_run(scenario_path, method, seed, expected_hash, timeout_s)
    store_run(folder, files, expected_hash)
    return json.loads(files["summary.json"])


def compute_run(
    scenario_path: str,
    method: str,
    seed: int,
    expected_hash: str | None = None,
    timeout_s: float | None = None,
) -> dict[str, bytes]:
    """Run one (scenario, method, seed) episode and return the run folder's files by name
    (``steps.csv.gz``, ``timing.json``, ``summary.json``, in the order they must be
    written); writes nothing, so that it can run where the sweep folder is not (a Ray
    worker on another machine). The scenario file is read once: the episode runs from
    those bytes and the summary records their hash; with ``expected_hash`` a file of
    another version is refused (ScenarioChanged). ``timeout_s`` overrides the scenario's
    ``[run] timeout_s`` (``auv-bench run --timeout``)."""
    scenario = load_scenario_text(Path(scenario_path).read_bytes(), scenario_path)
    if expected_hash is not None and scenario.digest != expected_hash:
        raise ScenarioChanged(
            f"{scenario_path} changed during the sweep (hash {scenario.digest}, the sweep's "
            f"{expected_hash}); rerun the sweep"
        )
    limit = scenario.timeout_s if timeout_s is None else timeout_s
    with time_limit(limit, f"run {method} seed {seed}"):
        return _compute(scenario, method, seed)


@contextmanager
def time_limit(seconds: float | None, what: str) -> Iterator[None]:
    """Raise :class:`RunTimeout` in this (main) thread if the block runs past ``seconds``
    (wall clock, ``SIGALRM``: it interrupts a controller stuck in Python code or a sleep).
    No limit for ``None``, off the main thread or where ``setitimer`` is missing."""
    usable = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if seconds is None or not usable:
        yield
        return

    def expired(_signum: int, _frame: object) -> None:
        raise RunTimeout(
            f"{what} ran past its timeout of {seconds:g} s ([run] timeout_s, or --timeout)"
        )

    previous = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _compute(scenario: Scenario, method: str, seed: int) -> dict[str, bytes]:
    """:func:`compute_run` of a parsed scenario."""
    spec = METHODS[method]
    pin_threads()
    start = time.perf_counter()
    env = gym.make("auv_gym/BlueROV2-v1", **scenario.env_kwargs(spec.disturbance_free))
    params = get_params(scenario.controller_params) if scenario.controller_params else None
    context = ControlContext.from_env(env, params=params)
    controller = make_method(method, **scenario.method_kwargs(method))
    pin_threads()  # again: the method may have loaded torch
    log = run_episode(env, controller, seed=seed, context=context)
    base = base_env(env)
    # the prediction error is an acceleration in the controller's model: Delta / its inertia
    model_mass = context.params.mass_4dof
    metrics, timing = summarise(
        log, base.trajectory, model_mass, scenario.disturbed_axes, six_dof=base.dofs == 6
    )
    metrics.update(constraint_metrics(log, scenario.constraints, base.control_period))
    realisation = base.disturbance.realisation()  # the declared ranges' draws of this seed
    env.close()
    timing["wall_s"] = time.perf_counter() - start
    summary = {
        "scenario": scenario.name,
        "method": method,
        "seed": seed,
        "scenario_hash": scenario.digest,
        **metrics,
        "disturbance_realisation": realisation,
        "model_mass_4dof": [float(v) for v in model_mass],
        # an RL method: which policy file acted
        **(
            {"policy_sha256": controller.policy_sha256, "policy_files": controller.policy_files}
            if hasattr(controller, "policy_sha256") and hasattr(controller, "policy_files")
            else {}
        ),
        "provenance": provenance(),
        # a third-party method: where its code came from
        **(
            {
                "plugin": {
                    **plugin_provenance(spec.entry_point),
                    # so that a table or figure made in another process names it as its
                    # author did (strings: data, never code)
                    "label": spec.label,
                    "colour": spec.colour,
                }
            }
            if method not in METHODS.builtin
            else {}
        ),
    }
    steps = step_log_gzip(log)
    return {
        "steps.csv.gz": steps,
        # its checksum, for plot, video and resume; beside the log, not in the summary: the
        # log holds wall-clock columns, and a seed's summary stays byte-identical
        STEPS_SHA256: (hashlib.sha256(steps).hexdigest() + "\n").encode(),
        "timing.json": _json(timing).encode(),
        "summary.json": _json(summary).encode(),  # last: marks the run finished
    }
