"""Writing the project's outputs: files written atomically, figures, Markdown reports.

Every writer of ``runs/`` and ``results/`` goes through these, so that a killed process
never leaves a partial file (a temporary file in the same folder, then a rename).
"""

from __future__ import annotations

import os
import platform
import shlex
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from benchmarks.harness.provenance import code_version, cpu_model, git_commit, package_versions

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["save_figure_atomic", "write_atomic", "write_report"]


def _umask() -> int:
    """This process' umask (read by setting it and putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_atomic(path: Path, data: bytes | str) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename. The
    file gets the permissions any new file gets (``0666`` less the umask), not the
    temporary file's ``0600``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
            os.fchmod(fh.fileno(), 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_figure_atomic(fig: Figure, path: Path, dpi: int = 120) -> None:
    """Save a matplotlib figure to ``path`` via a temporary file and a rename; closes it."""
    import matplotlib.pyplot as plt

    tmp = path.with_name(f".{path.name}.tmp{path.suffix}")
    fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    tmp.replace(path)


def write_report(
    title: str,
    command_note: str,
    header: list[str],
    rows: list[str],
    out: Path | None,
    echo: Callable[[str], None],
    command: str | None = None,
) -> None:
    """Print a Markdown report (command, machine, code, table) and write it atomically to
    ``out``; ``command`` defaults to this process' ``auv-bench perf ...``."""
    if command is None:  # how this process was started
        launcher = Path(sys.argv[0]).name
        command = shlex.join(
            ["auv-bench", *sys.argv[1:]] if launcher == "auv-bench" else ["python", *sys.argv]
        )
    versions = ", ".join(f"{name} {version}" for name, version in package_versions().items())
    lines = [
        f"# {title}",
        "",
        f"Command: `{command.strip()}`{command_note}",
        f"Machine: {cpu_model()} ({platform.machine()}), Python "
        f"{platform.python_version()}, {os.cpu_count()} logical cores. Code: auv-gym "
        f"{code_version()}, commit {git_commit() or 'unknown'}; {versions}; "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
        "",
        "| " + " | ".join(header) + " |",
        "|---|" + "---:|" * (len(header) - 1),
        *rows,
    ]
    text = "\n".join(lines) + "\n"
    echo(text)
    if out is not None:
        write_atomic(out, text)
