"""Lazy public names of a package (PEP 562): ``import auv_gym`` and ``import controllers``
register or export their names without importing MuJoCo or CasADi; a name is imported from
its module when first used."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_names"]


def lazy_names(
    package: str, homes: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package``: a name of ``homes`` (name -> the
    module defining it) is imported from there at first use and cached in the package; any
    other attribute is a submodule, or an AttributeError naming it."""

    def __getattr__(name: str) -> Any:
        namespace = vars(sys.modules[package])
        if name in homes:
            value = getattr(importlib.import_module(homes[name]), name)
            namespace[name] = value
            return value
        try:
            return importlib.import_module(f"{package}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{package}.{name}":
                raise
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted({*vars(sys.modules[package]), *homes})

    return __getattr__, __dir__
