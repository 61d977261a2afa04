"""Run-time registered methods, carried to workers that do not inherit them.

A method registered in the sweeping process (``register_method``) exists in a forked
worker, but not in a ``spawn`` / ``forkserver`` worker nor on a Ray node: those import the
code afresh. :func:`portable_registrations` lists each such method in its string form (an
entry point ``"module:function"`` and its options) for the worker to register again with
:func:`register_again`; a method registered as a Python object cannot travel, and the sweep
refuses it before any run starts, in one line.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from benchmarks.harness.errors import SweepError

__all__ = ["portable_registrations", "register_again"]


def portable_registrations(start_method: str) -> list[dict[str, Any]]:
    """The run-time registered methods a worker started by ``start_method`` must register
    again (none for ``fork``: it inherits them).

    Raises:
        SweepError: such a method is a Python object, which the worker cannot import.
    """
    from controllers.registry import METHODS

    if start_method == "fork":
        return []
    out, objects = [], []
    for name, spec in METHODS.items():
        if name in METHODS.builtin:
            continue
        if not isinstance(spec.entry_point, str):
            objects.append(name)
            continue
        out.append(
            {
                "name": name,
                "entry_point": spec.entry_point,
                "label": spec.label,
                "colour": spec.colour,
                "description": spec.description,
                "kwargs": dict(spec.kwargs),
                "group": spec.group,
                "disturbance_free": spec.disturbance_free,
            }
        )
    if objects:
        raise SweepError(
            f"method(s) {', '.join(objects)} are registered as Python objects, which "
            f"{start_method} workers cannot import: register them by 'module:function', or "
            "run with --jobs 1"
        )
    return out


def register_again(registrations: Iterable[dict[str, Any]] | None) -> None:
    """In a worker: register each of :func:`portable_registrations`' methods not known
    here yet."""
    from controllers.registry import METHODS, register_method

    for item in registrations or ():
        item = dict(item)
        if item["name"] not in METHODS:
            register_method(item.pop("name"), item.pop("entry_point"), **item)
