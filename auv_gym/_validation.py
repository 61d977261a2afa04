"""Argument checks shared by the project (env, disturbances, trajectories, sensors, GPs): each
returns the checked value or raises ValueError naming the argument."""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Iterable

import numpy as np

__all__ = [
    "bounded",
    "choice",
    "finite",
    "finite_array",
    "integer",
    "nonnegative",
    "positive",
    "unit_interval",
]


def finite(name: str, value: object) -> float:
    """``value`` as a float, else ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return out


def positive(name: str, value: object) -> float:
    """``value`` as a float, else ValueError unless finite and > 0."""
    out = finite(name, value)
    if out <= 0.0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return out


def nonnegative(name: str, value: object) -> float:
    """``value`` as a float, else ValueError unless finite and >= 0."""
    out = finite(name, value)
    if out < 0.0:
        raise ValueError(f"{name} must be non-negative, got {value!r}")
    return out


def bounded(name: str, value: object, low: float, inclusive: bool = False) -> float:
    """``value`` as a float, else ValueError unless finite and above ``low`` (or equal, with
    ``inclusive``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out) or out < low or (out == low and not inclusive):
        bound = f">= {low:g}" if inclusive else f"> {low:g}"
        raise ValueError(f"{name} must be finite and {bound}, got {value!r}")
    return out


def integer(name: str, value: object, low: int) -> int:
    """``value`` as an int, else ValueError unless an integer (not a bool) >= ``low``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def choice(name: str, value: object, allowed: Iterable[object]) -> object:
    """``value`` if it is one of ``allowed``, else ValueError listing them."""
    options = tuple(allowed)
    if value not in options:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, options))}, got {value!r}")
    return value


def unit_interval(name: str, value: object, closed_right: bool = False) -> float:
    """``value`` as a float in (0, 1) (or (0, 1] with ``closed_right``), else ValueError."""
    out = finite(name, value)
    if not (0.0 < out < 1.0 or (closed_right and out == 1.0)):
        raise ValueError(f"{name} must be in (0, 1{']' if closed_right else ')'}, got {value!r}")
    return out


def finite_array(name: str, value: object, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a float array of ``shape`` (``None``: any size >= 1 on that axis) with no
    NaN/inf, else ValueError naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real array: {exc}") from exc
    if arr.ndim != len(shape) or any(
        (want is None and got < 1) or (want is not None and got != want)
        for got, want in zip(arr.shape, shape, strict=True)
    ):
        want = (
            "("
            + ", ".join("n" if s is None else str(s) for s in shape)
            + (",)" if len(shape) == 1 else ")")
        )
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN/inf)")
    return arr


#: Names a registry (disturbances, trajectories) accepts.
REGISTRY_NAME = re.compile(r"[a-z0-9_-]+")


def check_registration(
    kind: str, name: object, factory: object, taken: bool, override: bool
) -> None:
    """The one rule of ``register_<kind>``: ``name`` of :data:`REGISTRY_NAME`, ``factory``
    callable, and a name already ``taken`` replaced only with ``override``.

    Raises:
        ValueError: naming the rule that failed.
    """
    if not isinstance(name, str) or not REGISTRY_NAME.fullmatch(name):
        raise ValueError(f"{kind} name must be a non-empty string of [a-z0-9_-], got {name!r}")
    if not callable(factory):
        raise ValueError(f"{kind} factory for {name!r} must be callable, got {factory!r}")
    if taken and not override:
        raise ValueError(f"{kind} {name!r} is registered already; pass override=True to replace it")
