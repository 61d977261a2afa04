"""One registry rule for every name -> factory table of the project: disturbances,
trajectories and sweep executors are :class:`Registry` instances; the methods of
:mod:`controllers.registry` hold :class:`~controllers.registry.MethodSpec` records instead
of bare factories and follow the same rule with two differences of their own (a name may
hold ``.``; their built-ins, the paper's rows, are final), and discover their plugins with
the same :func:`auv_gym.plugins.discover`.

The rule:

* a name is a non-empty string of ``[a-z0-9_-]`` (:data:`auv_gym._validation.REGISTRY_NAME`;
  it names files, folders and table rows), a factory is callable;
* registering a taken name needs ``override=True``; a registry may refuse to replace its
  built-ins at all (``builtins_final``: the methods, whose names are the paper's rows);
* unregistering a name removes it, and a built-in that was overridden comes back as shipped
  (a built-in that was not is refused: it cannot go away);
* the installed packages' entry points of the registry's group join it on first use
  (:func:`auv_gym.plugins.discover`: a broken plugin is skipped with a warning).

A registry is a read-only :class:`~collections.abc.Mapping`; change it through
:meth:`Registry.register` and :meth:`Registry.unregister`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from importlib.metadata import EntryPoint
from types import MappingProxyType
from typing import Generic, TypeVar

from auv_gym._validation import check_registration
from auv_gym.plugins import discover, entry_point_value

__all__ = ["Registry"]

T = TypeVar("T")


class Registry(Mapping[str, T], Generic[T]):
    """Factories by name, with the module's rule.

    Args:
        kind: what is registered (``"disturbance"``): the error messages' word.
        builtin: the shipped entries, in their order.
        group: the entry-point group installed packages extend it through (None: none).
        builtins_final: refuse to replace a built-in even with ``override``.
    """

    def __init__(
        self,
        kind: str,
        builtin: Mapping[str, T],
        group: str | None = None,
        builtins_final: bool = False,
    ) -> None:
        self.kind = kind
        self.group = group
        self.builtins_final = builtins_final
        #: the shipped entries (read-only)
        self.builtin: Mapping[str, T] = MappingProxyType(dict(builtin))
        self._entries: dict[str, T] = dict(builtin)
        self._discovered = group is None

    # ------------------------------------------------------------------ the rule
    def register(self, name: str, factory: T, *, override: bool = False) -> None:
        """Register ``factory`` as ``name`` (see the module docstring).

        Raises:
            ValueError: a bad name, a factory that is not callable, a taken name without
                ``override``, or a final built-in.
        """
        check_registration(self.kind, name, factory, name in self._entries, override)
        if self.builtins_final and name in self.builtin:
            raise ValueError(f"{self.kind} {name!r} is built in and cannot be replaced")
        self._entries[name] = factory

    def unregister(self, name: str) -> None:
        """Remove ``name``; an overridden built-in comes back as shipped.

        Raises:
            ValueError: ``name`` is not registered, or is a built-in as shipped.
        """
        if name not in self._entries:
            raise ValueError(f"{self.kind} {name!r} is not registered")
        if name in self.builtin:
            if self._entries[name] is self.builtin[name]:
                raise ValueError(f"{self.kind} {name!r} is built in: it cannot be unregistered")
            self._entries[name] = self.builtin[name]
        else:
            del self._entries[name]

    def is_builtin(self, name: str) -> bool:
        """Whether ``name`` is registered to its shipped factory."""
        return name in self.builtin and self._entries.get(name) is self.builtin[name]

    def discover(self) -> list[str]:
        """Register the installed packages' entry points of :attr:`group` not registered
        yet; returns their names. Runs by itself on first use; call it again after
        installing a plugin into a running process."""
        self._discovered = True
        if self.group is None:
            return []

        def same(ep: EntryPoint) -> bool:
            return entry_point_value(self._entries[ep.name]) == ep.value

        def add(ep: EntryPoint) -> None:
            self.register(ep.name, ep.load())

        return discover(self.group, self._entries, same, add)

    # ------------------------------------------------------------------ the mapping
    def _ensure(self) -> None:
        if not self._discovered:
            self.discover()

    def __getitem__(self, name: str) -> T:
        if name not in self._entries:
            self._ensure()
        return self._entries[name]

    def __contains__(self, name: object) -> bool:
        if name not in self._entries:
            self._ensure()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        self._ensure()
        return iter(list(self._entries))

    def __len__(self) -> int:
        self._ensure()
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry[{self.kind}]({', '.join(self)})"
