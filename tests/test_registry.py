"""The one registry rule (auv_gym.registry.Registry), on a registry of its own and on the
three that use it (disturbances, trajectories, executors)."""

from __future__ import annotations

import pytest

from auv_gym.disturbances import DISTURBANCES
from auv_gym.registry import Registry
from auv_gym.trajectories import TRAJECTORIES
from benchmarks.executors import EXECUTORS


def one() -> int:
    return 1


def two() -> int:
    return 2


def test_the_rule():
    reg: Registry = Registry("widget", {"a": one})
    assert dict(reg) == {"a": one} and reg.is_builtin("a")
    reg.register("b", two)
    with pytest.raises(ValueError, match="registered already"):
        reg.register("b", one)
    with pytest.raises(ValueError, match=r"\[a-z0-9_-\]"):
        reg.register("B!", one)
    with pytest.raises(ValueError, match="callable"):
        reg.register("c", 3)
    reg.register("a", two, override=True)
    assert reg["a"] is two and not reg.is_builtin("a")
    reg.unregister("a")  # the built-in comes back as shipped
    assert reg["a"] is one and reg.is_builtin("a")
    with pytest.raises(ValueError, match="built in: it cannot be unregistered"):
        reg.unregister("a")
    reg.unregister("b")
    with pytest.raises(ValueError, match="not registered"):
        reg.unregister("b")
    with pytest.raises(TypeError):
        reg["z"] = one  # type: ignore[index]  (read-only: register() only)


def test_final_builtins_stay():
    reg: Registry = Registry("method", {"a": one}, builtins_final=True)
    with pytest.raises(ValueError, match="built in and cannot be replaced"):
        reg.register("a", two, override=True)


@pytest.mark.parametrize("registry", [DISTURBANCES, TRAJECTORIES, EXECUTORS])
def test_the_three_registries_follow_it(registry):
    assert isinstance(registry, Registry) and registry.group.startswith("auv_gym.")
    name = next(iter(registry.builtin))
    with pytest.raises(ValueError, match="registered already"):
        registry.register(name, one)
    registry.register("test-own", one)
    try:
        assert registry["test-own"] is one and not registry.is_builtin("test-own")
    finally:
        registry.unregister("test-own")
    assert "test-own" not in registry
