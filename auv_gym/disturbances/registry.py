"""The disturbance registry: name -> factory, as Gymnasium registers environments.

:data:`DISTURBANCES` is a read-only view of it; :func:`register_disturbance` adds a
disturbance (then usable by name in :func:`make_disturbance`, in the specs of
:func:`auv_gym.disturbances.from_spec` and as ``gym.make(..., disturbance=name)``).
Installed packages add theirs under the entry-point group :data:`ENTRY_POINT_GROUP`
(``auv_gym.disturbances``), found on first use (:mod:`auv_gym.plugins`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from importlib.metadata import EntryPoint
from types import MappingProxyType

from auv_gym._validation import check_registration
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
from auv_gym.plugins import discover, entry_point_value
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
#: The disturbances that ship with auv_gym, name -> factory (read-only). A name is built in
#: only while it is registered to this very factory (a plugin may override a name).
BUILTIN_DISTURBANCES: Mapping[str, Callable[..., Disturbance]] = MappingProxyType(dict(_FACTORIES))


class _Registry(Mapping[str, Callable[..., Disturbance]]):
    """Read-only view of the factories; the installed plugins join it on first use."""

    _discovered = False

    def discover(self) -> list[str]:
        """Register the installed packages' disturbances (group :data:`ENTRY_POINT_GROUP`)
        not registered yet; returns their names. Runs by itself on first use; call it
        again after installing a plugin into a running process."""
        type(self)._discovered = True

        def add(ep: EntryPoint) -> None:
            register_disturbance(ep.name, ep.load())

        def same(ep: EntryPoint) -> bool:
            return entry_point_value(_FACTORIES[ep.name]) == ep.value

        return discover(ENTRY_POINT_GROUP, _FACTORIES, same, add)

    def _ensure(self) -> None:
        if not self._discovered:
            self.discover()

    def __getitem__(self, name: str) -> Callable[..., Disturbance]:
        if name not in _FACTORIES:
            self._ensure()
        return _FACTORIES[name]

    def __contains__(self, name: object) -> bool:
        if name not in _FACTORIES:
            self._ensure()
        return name in _FACTORIES

    def __iter__(self) -> Iterator[str]:
        self._ensure()
        return iter(list(_FACTORIES))

    def __len__(self) -> int:
        self._ensure()
        return len(_FACTORIES)

    def __repr__(self) -> str:
        return f"DisturbanceRegistry({', '.join(self)})"


#: Disturbance factories by name (see :func:`make_disturbance`): a read-only view of the
#: registry; add to it with :func:`register_disturbance` or a package's entry point.
DISTURBANCES = _Registry()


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
    check_registration("disturbance", name, factory, name in _FACTORIES, override)
    _FACTORIES[name] = factory


def unregister_disturbance(name: str) -> None:
    """Remove the registration of ``name`` (e.g. a test's own disturbance).

    Raises:
        ValueError: ``name`` is not registered.
    """
    if name not in _FACTORIES:
        raise ValueError(f"disturbance {name!r} is not registered")
    del _FACTORIES[name]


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
