"""Where a number came from: the scenario's content hash, the code's version and commit, the
package versions and the command line (recorded in every run summary and table)."""

from __future__ import annotations

import datetime
import hashlib
import platform
import shlex
import subprocess
import sys
from collections.abc import Sequence
from functools import cache
from importlib import metadata
from pathlib import Path

__all__ = [
    "code_version",
    "git_commit",
    "package_versions",
    "plugin_provenance",
    "provenance",
    "report_line",
    "scenario_hash",
    "table_provenance",
]

_ROOT = Path(__file__).resolve().parents[2]
_PACKAGES = ("mujoco", "casadi", "numpy", "scipy", "gymnasium", "osqp", "pandas")


def scenario_hash(text: str | bytes) -> str:
    """SHA-256 (first 16 hex digits) of a scenario file's bytes."""
    data = text.encode() if isinstance(text, str) else text
    return hashlib.sha256(data).hexdigest()[:16]


def code_version() -> str:
    """The project's version, from the one place it is written (``auv_gym.__version__``: an
    editable install's metadata keeps the version it was installed at)."""
    import auv_gym

    return auv_gym.__version__


@cache
def git_commit() -> str | None:
    """``HEAD`` of the source tree (with ``-dirty`` when its code has uncommitted changes), or
    None outside a git checkout."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short=12", "HEAD"],
            cwd=_ROOT,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout
        # Uncommitted changes to the code (not to results/, which runs write) mark it dirty.
        dirty = subprocess.run(
            [
                "git",
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                ".",
                ":(exclude)results",
            ],
            cwd=_ROOT,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return head.strip() + ("-dirty" if dirty.strip() else "")


def cpu_model() -> str:
    """The CPU's model name (Linux ``/proc/cpuinfo``; else what :mod:`platform` knows):
    speed figures mean little without it."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def package_versions() -> dict[str, str]:
    """Python and the key packages' versions (torch only when this process loaded it)."""
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    if "torch" in sys.modules:  # only when this process loaded it (RL methods)
        out["torch"] = getattr(sys.modules["torch"], "__version__", "unknown")
    return out


def provenance(scenario_text: str | bytes | None = None) -> dict[str, object]:
    """Provenance of a run: scenario hash, code version and commit, versions, command and
    the host that ran it (``platform.node()``)."""
    out: dict[str, object] = {
        "version": code_version(),
        "commit": git_commit(),
        "packages": package_versions(),
        "command": " ".join(sys.argv),
        "host": platform.node(),
    }
    if scenario_text is not None:
        out["scenario_hash"] = scenario_hash(scenario_text)
    return out


def plugin_provenance(entry_point: object) -> dict[str, str]:
    """Where a third-party method's code came from: its entry point (``module:function``,
    or the builder's qualified name for one registered as a callable), the installed
    distribution that ships its top-level module and that distribution's version
    (``"-"`` for code from no installed distribution, e.g. a scenario's module on
    ``PYTHONPATH``)."""
    from importlib import metadata

    if callable(entry_point):
        module = getattr(entry_point, "__module__", "") or ""
        name = f"{module}:{getattr(entry_point, '__qualname__', repr(entry_point))}"
    else:
        name = str(entry_point)
        module = name.split(":", 1)[0]
    dists = metadata.packages_distributions().get(module.split(".", 1)[0], [])
    dist = dists[0] if dists else "-"
    try:
        version = metadata.version(dist) if dists else "-"
    except metadata.PackageNotFoundError:
        version = "-"
    return {"entry_point": name, "distribution": dist, "version": version}


def command_text(prog: str, argv: Sequence[str] | None) -> str:
    """The command line a report records: ``prog`` (``"auv-bench study NAME"``) and its
    arguments ``argv`` (default ``sys.argv[1:]``, for ``python -m``), quoted for a shell, so
    that it reruns as written (an argument with spaces stays one)."""
    return shlex.join([*prog.split(), *(sys.argv[1:] if argv is None else argv)])


def table_provenance(command: str) -> dict[str, str]:
    """What a table states about itself: the command, commit and UTC date that built it."""
    return {
        "command": command,
        "commit": git_commit() or "unknown",
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
    }


def report_line(command: str) -> str:
    """One Markdown line a study's report ends with: command, commit, date and versions."""
    built = table_provenance(command or " ".join(sys.argv))
    versions = ", ".join(f"{k} {v}" for k, v in package_versions().items())
    return (
        f"Built by `{built['command']}` on commit {built['commit']}, {built['date']}; {versions}."
    )
