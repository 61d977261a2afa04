"""The harness's errors, and the one type the CLI turns into "bad input, exit 2".

:class:`UsageError` means the user asked for something that cannot be done as asked (a
scenario key that is wrong, a folder that holds another version, a missing file); the CLI
prints its first line and exits with code 2. Every other exception is a bug or a failure
of the machine and keeps its traceback. It subclasses :class:`ValueError` so that code
catching bad values keeps working.
"""

from __future__ import annotations

__all__ = ["RunFailed", "RunTimeout", "ScenarioChanged", "SweepError", "UsageError"]


class UsageError(ValueError):
    """Bad input from the user: the CLI prints the message's first line and exits 2."""


class SweepError(UsageError):
    """A sweep cannot start (e.g. the folder holds runs of another scenario version)."""


class ScenarioChanged(SweepError):
    """A run's scenario file is not the version its sweep owns the folder for."""


class RunTimeout(RuntimeError):
    """A run ran past its scenario's ``[run] timeout_s`` (a failed run, with this reason)."""


class RunFailed(RuntimeError):
    """A run raised; its traceback is in the run folder's ``error.txt``."""
