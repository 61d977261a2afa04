"""Entry-point discovery, shared by the registries that installed packages extend.

A package declares what it adds in its ``pyproject.toml``::

    [project.entry-points."auv_gym.disturbances"]
    gusts = "my_pkg.gusts:Gusts"

    [project.entry-points."auv_gym.methods"]
    my-mpc = "my_pkg.methods:build"

    [project.entry-points."auv_gym.envs"]
    "my_pkg/MyScene-v0" = "my_pkg.envs:make_env"

and the registry (:mod:`auv_gym.disturbances.registry`, :mod:`controllers.registry`) loads
them on first use. The ``auv_gym.envs`` group is Gymnasium ids: ``import auv_gym``
registers each (:func:`register_envs`; the name is the id, the value its entry point, not
imported until the env is made), so ``--gym-packages auv_gym`` (rl-zoo3) or ``import
auv_gym`` finds them. A plugin that fails to load, or whose name another one holds, is skipped
with a warning: one broken package must not stop the rest.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Container
from importlib.metadata import EntryPoint, entry_points

__all__ = ["ENV_GROUP", "discover", "entry_point_value", "installed", "register_envs"]

#: The entry-point group of Gymnasium ids that installed packages add.
ENV_GROUP = "auv_gym.envs"


def installed(group: str) -> list[EntryPoint]:
    """The installed distributions' entry points of ``group``, by name."""
    return sorted(entry_points(group=group), key=lambda ep: ep.name)


def entry_point_value(obj: object) -> str | None:
    """``"module:qualname"`` of a function or class (what an entry point names), else None."""
    module, name = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    return f"{module}:{name}" if module and name else None


def discover(
    group: str,
    taken: Container[str],
    same: Callable[[EntryPoint], bool],
    add: Callable[[EntryPoint], None],
) -> list[str]:
    """Offer every entry point of ``group`` to ``add``; returns the names added.

    A name in ``taken`` is skipped: silently when ``same(ep)`` (it is this entry point,
    registered before), with a warning otherwise. ``add`` raising skips that entry point
    with a warning naming the error.
    """
    added = []
    for ep in installed(group):
        if ep.name in taken:
            if not same(ep):
                warnings.warn(
                    f"entry point {ep.name} = {ep.value!r} ({group}) skipped: the name is "
                    "registered already",
                    stacklevel=3,
                )
            continue
        try:
            add(ep)
        except Exception as exc:  # a broken plugin is reported, not fatal
            warnings.warn(
                f"entry point {ep.name} = {ep.value!r} ({group}) skipped: "
                f"{type(exc).__name__}: {exc}",
                stacklevel=3,
            )
            continue
        added.append(ep.name)
    return added


def register_envs() -> list[str]:
    """Register every installed :data:`ENV_GROUP` entry point as a Gymnasium id (its name)
    whose entry point is its value; nothing is imported. Returns the ids added; an id
    registered already is skipped (with a warning when another entry point holds it), and
    one Gymnasium refuses (a malformed id) is skipped with a warning naming why."""
    from gymnasium.envs.registration import register, registry

    def same(ep: EntryPoint) -> bool:
        return registry[ep.name].entry_point == ep.value

    def add(ep: EntryPoint) -> None:
        register(id=ep.name, entry_point=ep.value)

    return discover(ENV_GROUP, registry, same, add)
