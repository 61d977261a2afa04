"""The run store: a sweep folder's runs, their locks and the one "finished" predicate.

A run lives in ``DIR/runs/<method>/seed<k>/``; its files are written atomically, the
summary last, so a run is finished exactly when its summary is readable and its step log
(if kept) is the one recorded beside it. A run is claimed with an OS lock on its folder's
``.lock`` (``fcntl.flock``), so concurrent sweeps into one folder run each run once and a
killed sweep leaves no lock behind.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from benchmarks.harness.errors import RunFailed, ScenarioChanged, SweepError, UsageError
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import scenario_hash

__all__ = [
    "MAX_SUMMARY_BYTES",
    "SEED_FOLDER",
    "STEPS_SHA256",
    "StoredRun",
    "begin_run",
    "claim",
    "finished_runs",
    "held",
    "pending_runs",
    "read_steps",
    "read_summary",
    "release_run",
    "run_dir",
    "run_failed",
    "run_finished",
    "steps_intact",
    "store_run",
]


def _finite_or_none(obj: object) -> object:
    """NaN/inf -> None (JSON has no NaN), recursively."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite_or_none(v) for v in obj]
    return obj


def _json(obj: dict) -> str:
    return json.dumps(_finite_or_none(obj), indent=1, sort_keys=True, allow_nan=False) + "\n"


#: The file beside a run's step log that holds its SHA-256.
STEPS_SHA256 = "steps.csv.gz.sha256"


#: The largest summary a reader opens (bytes) -- a summary is a few kB.
MAX_SUMMARY_BYTES = 1 << 20
#: A run folder's name -- ``seed<k>``, ``k`` written canonically (no sign, no leading zero),
#: so that a copy ``seed01`` of ``seed1`` is not a second run.
SEED_FOLDER = re.compile(r"seed(0|[1-9][0-9]*)")


def read_summary(path: Path) -> dict | None:
    """A run's summary, or None when it is missing or unreadable (then the run is not done).
    Only a regular file (no symlink, no FIFO or device: a read would block or leave the
    folder) of at most :data:`MAX_SUMMARY_BYTES` is read."""
    try:
        if path.is_symlink() or not path.is_file():
            return None
        if path.stat().st_size > MAX_SUMMARY_BYTES:
            return None
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and "method" in data else None


@dataclass(frozen=True)
class StoredRun:
    """A finished run as the store read it: its ``method``, ``seed``, ``folder`` and the
    ``summary`` (a dict) that names both."""

    method: str
    seed: int
    folder: Path
    summary: dict


def _why_unreadable(path: Path) -> str:
    """Why :func:`read_summary` gave None for an existing ``path`` (one phrase)."""
    if path.is_symlink() or not path.is_file():
        return "not a regular file (a symlink, FIFO or device is not read)"
    if path.stat().st_size > MAX_SUMMARY_BYTES:
        return f"larger than {MAX_SUMMARY_BYTES} bytes: not a summary"
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        return f"unreadable summary ({exc})"
    if not isinstance(data, dict):
        return "a summary must be a JSON object"
    return "a summary must name its method"


def _checked_run(folder: Path, method: str, seed: int, expected: str | None) -> StoredRun | None:
    """:func:`finished_runs`' checks of one run folder (None: not finished)."""
    path = folder / "summary.json"
    if not path.exists() and not path.is_symlink():
        return None
    data = read_summary(path)
    if data is None:
        raise UsageError(f"{path}: {_why_unreadable(path)}")
    if data.get("method") != method or data.get("seed") != seed:
        raise UsageError(
            f"{path}: says method {data.get('method')!r} seed {data.get('seed')!r}, "
            f"but its folder is {method}/seed{seed}"
        )
    found = data.get("scenario_hash")
    if expected is not None and found is not None and found != expected:
        raise UsageError(
            f"{path}: a run of scenario hash {found}, but the folder's scenario.toml has "
            f"{expected}: a reader would label them with another scenario (a mixed folder); "
            "rerun with --force"
        )
    if not steps_intact(folder):
        raise UsageError(f"{folder / 'steps.csv.gz'}: not the step log recorded with the run")
    return StoredRun(method, seed, folder, data)


def finished_runs(sweep: Path, method: str | None = None) -> list[StoredRun]:
    """The one checked reader of a sweep folder's runs (tables, figures, studies).

    A run is ``runs/<method>/seed<k>/`` (:data:`SEED_FOLDER`: ``seed01``, ``seed1.bak`` and
    other copies are not runs), a real folder inside the sweep (no symlink), whose summary
    (:func:`read_summary`) names the same method and seed and, when the sweep holds its
    ``scenario.toml``, the hash of that file; and whose step log, if present, is the one
    recorded with it. ``method`` limits the list to one method.

    Raises:
        UsageError: a summary that contradicts its folder, the sweep's scenario or its step
            log (one line naming the file).
    """
    root = Path(sweep) / "runs"
    if not root.is_dir() or root.is_symlink():
        return []
    scenario = Path(sweep) / "scenario.toml"
    expected = None
    if scenario.is_file() and not scenario.is_symlink():
        expected = scenario_hash(scenario.read_bytes())
    runs = []
    for method_dir in sorted(root.iterdir()):
        if method_dir.is_symlink() or not method_dir.is_dir():
            continue
        if method is not None and method_dir.name != method:
            continue
        for folder in sorted(method_dir.iterdir()):
            match = SEED_FOLDER.fullmatch(folder.name)
            if match is None or folder.is_symlink() or not folder.is_dir():
                continue
            run = _checked_run(folder, method_dir.name, int(match.group(1)), expected)
            if run is not None:
                runs.append(run)
    return runs


#: Run folder -> the open file whose OS lock (``flock``) this process holds for it.
_HELD: dict[Path, int] = {}


def held(folder: Path) -> bool:
    """True while another process holds the run's lock."""
    if not claim(folder):
        return True
    release_run(folder)
    return False


def claim(folder: Path) -> bool:
    """Take the run's lock, or False if another process holds it (another sweep into the
    same folder is running it).

    The lock is an OS lock (``fcntl.flock``) on ``folder/.lock``, held until
    :func:`release_run` or the holder's death (the OS drops it then), so neither a stale
    file nor a pid in it -- a dead process's, a reused one's, ours -- can pass as the owner.
    After locking, the file must still be the one at the path (a releaser may have
    unlinked it meanwhile); else it retries. The file names our pid, for people only."""
    import fcntl

    lock = folder / ".lock"
    for _ in range(20):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            fd = os.open(lock, os.O_CREAT | os.O_RDWR, 0o644)
        except PermissionError as exc:
            raise SweepError(f"{folder}: run folder not writable ({exc.strerror})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return False
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if not same:  # locked a file that was unlinked meanwhile: try the current one
            os.close(fd)
            continue
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        _HELD[folder] = fd
        return True
    return False


def begin_run(folder: Path) -> bool:
    """Take the run's lock and clear a previous failure's ``error.txt``; False (and no lock
    held) when another sweep into the folder is running it or has finished it."""
    if not claim(folder):
        return False
    if run_finished(folder):  # by another sweep
        release_run(folder)
        return False
    (folder / "error.txt").unlink(missing_ok=True)
    return True


def release_run(folder: Path) -> None:
    """Give the run's lock back (after its files, or its error, are written): the file is
    removed while still locked, then the lock dropped."""
    fd = _HELD.pop(folder, None)
    if fd is None:
        return
    (folder / ".lock").unlink(missing_ok=True)
    os.close(fd)


def run_failed(folder: Path, method: str, seed: int, message: str, trace: str) -> RunFailed:
    """Save a failed run's traceback to its ``error.txt``; the error that names both."""
    write_atomic(folder / "error.txt", trace)
    return RunFailed(
        f"run {method} seed {seed} failed: {message} (traceback in {folder / 'error.txt'})"
    )


def store_run(folder: Path, files: dict[str, bytes], expected_hash: str | None = None) -> None:
    """Write a run's files (from :func:`compute_run`) atomically, in their order: the
    summary last, so that it marks the run finished. With ``expected_hash`` (the version
    the run was computed for) the sweep folder's label (``runs/<method>/seed<k>/../../..
    /scenario.toml``) must still hold it: a ``--force`` sweep that replaced the version while
    this run was computed gets no old-version run in its folder.

    Raises:
        ScenarioChanged: the folder is labelled with another version now.
    """
    if expected_hash is not None:
        label = folder.parent.parent.parent / "scenario.toml"
        now = scenario_hash(label.read_bytes()) if label.is_file() else "none"
        if now != expected_hash:
            raise ScenarioChanged(
                f"{label.parent} is now labelled with scenario version {now}, not the "
                f"{expected_hash} this run was computed for (a --force sweep replaced it): "
                "not stored"
            )
    for name, data in files.items():
        write_atomic(folder / name, data)


def steps_intact(folder: Path) -> bool:
    """False when the run's step log exists but is not the one recorded with it (its
    checksum ``steps.csv.gz.sha256``: truncated or changed); True when it matches, or when
    the log or the checksum is absent (logs are not committed; older runs had none)."""
    path, stamp = folder / "steps.csv.gz", folder / STEPS_SHA256
    if not path.is_file() or not stamp.is_file():
        return True
    try:
        recorded = stamp.read_text().strip()
    except (OSError, UnicodeDecodeError):
        return False
    return hashlib.sha256(path.read_bytes()).hexdigest() == recorded


def read_steps(folder: Path, **read_csv: Any) -> pd.DataFrame:
    """A run's step log, checked against its summary's checksum first.

    Raises:
        ValueError: the log is missing, truncated or changed (one line naming the file).
    """
    path = folder / "steps.csv.gz"
    if not path.is_file():
        raise UsageError(f"{path}: no step log (rerun the sweep to make it)")
    if not steps_intact(folder):
        raise UsageError(
            f"{path}: not the step log recorded with the run (truncated or changed); "
            "delete the run folder and rerun the sweep"
        )
    try:
        return pd.read_csv(path, **read_csv)
    except (OSError, EOFError, ValueError, pd.errors.ParserError) as exc:
        raise UsageError(f"{path}: unreadable step log ({type(exc).__name__})") from None


def run_finished(folder: Path) -> bool:
    """A run is done when its summary is readable, names the method and seed of its folder
    (``runs/<method>/seed<k>``: a copied run is not done) and its step log, if any, is the
    one recorded with it (the one predicate of resume, claiming and waiting)."""
    data = read_summary(folder / "summary.json")
    match = SEED_FOLDER.fullmatch(folder.name)
    if data is None or match is None or folder.is_symlink():
        return False
    if data.get("method") != folder.parent.name or data.get("seed") != int(match.group(1)):
        return False
    return steps_intact(folder)


def pending_runs(out: Path, methods: Iterable[str], seeds: Iterable[int]) -> list[tuple[str, int]]:
    """The (method, seed) pairs without a summary in ``out``, or whose step log is not the
    one recorded with it (run again)."""
    return [(m, s) for m in methods for s in seeds if not run_finished(run_dir(out, m, s))]


def run_dir(out: Path, method: str, seed: int) -> Path:
    return out / "runs" / method / f"seed{seed}"
