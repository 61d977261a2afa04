"""The disturbance registry: name -> factory, as Gymnasium registers environments.

:data:`DISTURBANCES` is a read-only view of it; :func:`register_disturbance` adds a
disturbance (then usable by name in :func:`make_disturbance`, in the specs of
:func:`auv_gym.disturbances.from_spec` and as ``gym.make(..., disturbance=name)``).
Installed packages add theirs under the entry-point group :data:`ENTRY_POINT_GROUP`
(``auv_gym.disturbances``), found on first use (:mod:`auv_gym.plugins`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from auv_gym.disturbances.composition import Sequence, Sum, sine_combined_square
from auv_gym.disturbances.profiles import (
    CombinedSine,
    Disturbance,
    OceanCurrent,
    PaperDisturbance,
    Sine,
    SquareWave,
    Zero,
)
from auv_gym.registry import Registry
from auv_gym.tether import Cable, Tether

__all__ = [
    "BUILTIN_DISTURBANCES",
    "DISTURBANCES",
    "ENTRY_POINT_GROUP",
    "make_disturbance",
    "register_disturbance",
    "unregister_disturbance",
]

#: The entry-point group under which installed packages declare disturbances.
ENTRY_POINT_GROUP = "auv_gym.disturbances"

_FACTORIES: dict[str, Callable[..., Disturbance]] = {
    "zero": Zero,
    "sine": Sine,
    "combined_sine": CombinedSine,
    "square": SquareWave,
    "sequence": Sequence,
    "sum": Sum,
    "current": OceanCurrent,
    "tether": Tether,
    "cable": Cable,
    "paper": PaperDisturbance,
    "sine_combined_square": sine_combined_square,
}
#: Disturbance factories by name (see :func:`make_disturbance`), under the one rule of
#: :class:`auv_gym.registry.Registry`: a read-only mapping; add to it with
#: :func:`register_disturbance` or a package's entry point (group :data:`ENTRY_POINT_GROUP`).
DISTURBANCES: Registry[Callable[..., Disturbance]] = Registry(
    "disturbance", _FACTORIES, ENTRY_POINT_GROUP
)
#: The disturbances that ship with auv_gym, name -> factory (read-only). A name is built in
#: only while it is registered to this very factory (a plugin may override a name).
BUILTIN_DISTURBANCES: Mapping[str, Callable[..., Disturbance]] = DISTURBANCES.builtin


def register_disturbance(
    name: str, factory: Callable[..., Disturbance], *, override: bool = False
) -> None:
    """Register ``factory`` (a :class:`Disturbance` class or a function returning one, called
    with the keyword arguments of the spec) as ``name``.

    Args:
        name: non-empty, lower-case letters, digits, ``_`` and ``-`` only.
        factory: callable returning a :class:`Disturbance`.
        override: replace an existing registration of ``name`` (built-ins included).

    Raises:
        ValueError: ``name`` is not a valid name, ``factory`` is not callable, or ``name``
            is registered already and ``override`` is false.
    """
    DISTURBANCES.register(name, factory, override=override)


def unregister_disturbance(name: str) -> None:
    """Remove the registration of ``name`` (an overridden built-in comes back as shipped).

    Raises:
        ValueError: ``name`` is not registered, or is a built-in as shipped.
    """
    DISTURBANCES.unregister(name)


def make_disturbance(name: str, **kwargs: object) -> Disturbance:
    """Build the disturbance registered as ``name`` with keyword arguments ``kwargs``.

    Raises:
        ValueError: unknown ``name`` (the message lists the valid names) or invalid
            argument values.
        TypeError: unknown keyword arguments for that disturbance.
    """
    try:
        factory = DISTURBANCES[name]
    except (KeyError, TypeError):
        valid = ", ".join(sorted(DISTURBANCES))
        raise ValueError(f"unknown disturbance {name!r}; valid names: {valid}") from None
    return factory(**kwargs)
