"""Sweeps of (scenario, method, seed) runs: resumable, parallel, atomic.

Layout of a sweep directory ``DIR``::

    DIR/scenario.toml                        copy of the scenario that was run
    DIR/runs/<method>/seed<k>/steps.csv.gz   step log (benchmarks.harness.runner columns)
    DIR/runs/<method>/seed<k>/summary.json   deterministic metrics (written last)
    DIR/runs/<method>/seed<k>/timing.json    wall-clock figures (not deterministic)

Every file is written to a temporary name and renamed, and ``summary.json`` is written last,
so a killed sweep leaves no half-written run: a rerun skips exactly the runs that have a
summary and executes the rest.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from benchmarks.executors import make_executor
from benchmarks.harness.errors import RunFailed, SweepError
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import scenario_hash
from benchmarks.harness.scenarios import Scenario, load_scenario
from benchmarks.harness.store import (
    claim,
    held,
    pending_runs,
    read_summary,
    release_run,
    run_dir,
    run_finished,
)
from controllers.registry import METHODS

__all__ = ["run_sweep", "sweep_variants"]


#: How often a sweep looks whether runs another sweep holds are done (s).
_HELD_POLL_S = 0.5


def _finish_skipped(
    out: Path,
    skipped: set[tuple[str, int]],
    execute: Callable[[list[tuple[str, int]]], None],
) -> None:
    """Runs another sweep held: wait until it has finished them (or died: the OS then drops
    its lock) and run what it left, so that a sweep's exit 0 means all its runs are done."""
    while skipped:
        done = {job for job in skipped if run_finished(run_dir(out, *job))}
        skipped -= done
        free = [job for job in sorted(skipped) if not held(run_dir(out, *job))]
        if free:
            skipped -= set(free)
            execute(free)  # a run held again is put back into skipped
        elif skipped:
            time.sleep(_HELD_POLL_S)


def _run_folders(out: Path) -> list[Path]:
    """Every ``runs/<method>/<folder>`` of a sweep folder, refusing a symlink anywhere on
    the way: a sweep writes (and ``--force`` deletes) inside its own folder only.

    Raises:
        SweepError: ``runs`` or something in it is a symlink.
    """
    root = out / "runs"
    if root.is_symlink():
        raise SweepError(f"{root} is a symlink: a sweep folder holds its own runs")
    if not root.is_dir():
        return []
    folders = []
    for method_dir in sorted(root.iterdir()):
        if method_dir.is_symlink():
            raise SweepError(f"{method_dir} is a symlink: a sweep folder holds its own runs")
        if not method_dir.is_dir():
            continue
        for folder in sorted(method_dir.iterdir()):
            if folder.is_symlink():
                raise SweepError(f"{folder} is a symlink: a sweep folder holds its own runs")
            if folder.is_dir():
                folders.append(folder)
    return folders


def _check_folder(out: Path, current_hash: str, force: bool) -> None:
    """Refuse (or with ``force`` remove) runs of another scenario version in ``out``. A
    ``force`` that replaces another version first makes sure no other sweep is running in
    the folder (no run lock held): it would go on writing the old version's runs into a
    folder labelled with the new one."""
    stale = []
    folders = _run_folders(out)
    for folder in folders:
        data = read_summary(folder / "summary.json")
        if data is not None and data.get("scenario_hash") != current_hash:
            stale.append(folder)
    label = out / "scenario.toml"
    replacing = bool(stale) or (
        label.is_file() and scenario_hash(label.read_bytes()) != current_hash
    )
    if force and replacing:
        for folder in folders:
            if not claim(folder):
                raise SweepError(
                    f"{folder} is being run by another sweep (its lock is held): stop that "
                    "sweep before --force replaces the folder's scenario version"
                )
            release_run(folder)
    if not stale:
        return
    if not force:
        first = read_summary(stale[0] / "summary.json") or {}
        found = first.get("scenario_hash") or "none recorded"
        raise SweepError(
            f"{out} holds {len(stale)} runs of another scenario version (hash "
            f"{found}, this one {current_hash}); use --force to remove them, or "
            "another --out"
        )
    for folder in stale:
        shutil.rmtree(folder)


def _prepare_folder(scenario: Scenario, out: Path, force: bool) -> tuple[Path, str]:
    """Check ``out`` for ``scenario`` (writable, no runs of another version unless
    ``force``) and own it: its ``scenario.toml`` (the copy every run executes) and hash."""
    _check_writable(out)
    text = Path(scenario.source).read_bytes()
    digest = scenario_hash(text)
    if scenario.digest and digest != scenario.digest:
        raise SweepError(f"{scenario.source} changed since it was loaded; run the command again")
    _check_folder(out, digest, force)
    return _own_folder(out, text, force), digest


def _own_folder(out: Path, text: bytes, force: bool) -> Path:
    """Write the folder's ``scenario.toml`` exclusively (a hard link of a complete temporary
    file: created whole or not at all, never over another's), or accept it when it holds
    these bytes; a different version is refused -- or replaced with ``force``. Returns it.
    Two sweeps of different versions racing into one empty folder: one creates the file,
    the other is refused here, and every run checks the hash it is claimed under."""
    target = out / "scenario.toml"
    fd, tmp = tempfile.mkstemp(dir=out, prefix=".scenario.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(text)
        try:
            os.link(tmp, target)
            return target
        except FileExistsError:
            pass
        existing = target.read_bytes()
        if existing == text:
            return target
        if not force:
            raise SweepError(
                f"{target} is another version of the scenario (hash "
                f"{scenario_hash(existing)}, this one {scenario_hash(text)}); use --force to "
                "replace it and its runs, or another --out"
            )
        os.replace(tmp, target)
        return target
    finally:
        Path(tmp).unlink(missing_ok=True)


def _check_writable(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
        # a uniquely named file: concurrent sweeps into one folder must not remove each
        # other's probe (a shared name made one of them fail with FileNotFoundError)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise SweepError(f"cannot write into {out}: {exc.strerror or exc}") from None


def run_sweep(
    scenario: Scenario,
    out: Path,
    methods: Iterable[str] | None = None,
    seeds: Iterable[int] | None = None,
    jobs: int = 1,
    progress: bool = True,
    force: bool = False,
    keep_going: bool = False,
    executor: str = "local",
    address: str | None = None,
) -> list[tuple[str, int]]:
    """Run every missing (method, seed) of ``scenario`` into ``out``; returns what ran (runs
    that a concurrent sweep into the same folder took are skipped, each run executes once).

    ``executor="local"`` runs them in ``jobs`` processes here; ``"ray"`` as tasks on a Ray
    cluster (``address``: ``"auto"``, ``"ray://host:10001"``, or None to start a local one
    with ``jobs`` CPUs), this process writing every returned run into ``out`` -- the folder,
    resume, tables and figures are the same either way.

    A failing run stops the sweep at once (queued runs are cancelled) unless ``keep_going``;
    either way its traceback is in its folder's ``error.txt`` and a SweepError names it.

    Raises:
        SweepError: if ``out`` is not writable, or holds runs of another version of the
            scenario (its content hash differs) and ``force`` is off; with ``force`` those
            runs are removed first.
    """
    runner = make_executor(executor, jobs=jobs, address=address)  # refuses before any work
    methods = _available(methods or scenario.methods)
    seeds = list(range(scenario.seeds) if seeds is None else seeds)
    copy, digest = _prepare_folder(scenario, out, force)
    todo = pending_runs(out, methods, seeds)
    if not todo:
        return []
    track = _Progress(len(todo), scenario.name if progress else None, keep_going)

    def execute(jobs_now: list[tuple[str, int]]) -> None:
        runner.execute(
            str(copy), jobs_now, out, track.finished, track.failure, digest, scenario.timeout_s
        )

    try:
        execute(todo)
        _finish_skipped(out, track.skipped, execute)
    finally:
        track.close()
    if track.failed:
        raise SweepError(
            f"{len(track.failed)} of {len(todo)} runs failed; first: {track.failed[0]}"
        )
    return track.ran


class _Progress:
    """What a sweep's runs came to: ran, failed, skipped (another sweep held them), and the
    progress bar (``desc`` None: no bar)."""

    def __init__(self, total: int, desc: str | None, keep_going: bool) -> None:
        self.ran: list[tuple[str, int]] = []
        self.failed: list[str] = []
        self.skipped: set[tuple[str, int]] = set()
        self.keep_going = keep_going
        self.bar = None
        if desc is not None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=desc, unit="run")

    def finished(self, job: tuple[str, int], result: dict | None) -> None:
        if result is None:  # another sweep holds it or has just finished it
            self.skipped.add(job)
            return
        self.ran.append(job)
        self.skipped.discard(job)
        if self.bar:
            self.bar.update()

    def failure(self, exc: RunFailed) -> None:
        self.failed.append(str(exc))
        if self.bar:
            self.bar.write(str(exc))
        if not self.keep_going:
            raise SweepError(str(exc))

    def close(self) -> None:
        if self.bar:
            self.bar.close()


def _available(methods: Iterable[str]) -> list[str]:
    """The methods that can run here; says why each other one is skipped."""
    out = []
    for m in methods:
        reason = METHODS[m].unavailable()
        if reason:
            print(f"skipping {reason}")
        else:
            out.append(m)
    return out


def sweep_variants(
    out: Path, variants: Iterable[tuple[str, str]], jobs: int = 1, force: bool = False
) -> None:
    """Sweep each ``(name, scenario text)`` into ``out / name`` (a study's variants of a
    scenario, e.g. an ablation): the text is written as ``scenario.toml`` when it is new or
    changed, then :func:`run_sweep` runs what is missing (resumable).

    Raises:
        SweepError: a folder holds runs of another text and ``force`` is not set.
    """
    for name, text in variants:
        path = out / name / "scenario.toml"
        if not path.is_file() or path.read_text() != text:
            if path.is_file() and not force and (path.parent / "runs").is_dir():
                raise SweepError(
                    f"{path} holds runs of another ablation setting; use --force or another --out"
                )
            write_atomic(path, text)
        run_sweep(load_scenario(path), path.parent, jobs=jobs, force=force)
