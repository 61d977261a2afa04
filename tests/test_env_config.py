"""EnvConfig as a contract (issue #38, item 1): every scalar checked where the config is
made, deeply frozen, hashable, and the env keeps none of the caller's objects."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401
from auv_gym.config import EnvConfig, FrozenDict


@pytest.mark.parametrize(
    ("field", "value", "says"),
    [
        ("dofs", 5, "dofs must be the integer 4 or 6"),
        ("dofs", True, "dofs must be the integer 4 or 6"),
        ("control_period", 0.0, "control_period must be finite and > 0"),
        ("control_period", float("nan"), "control_period"),
        ("max_position_error", -1.0, "max_position_error"),
        ("reset_noise_scale", 5.0, "reset_noise_scale must be <= max_position_error"),
        ("measurement_delay", 10_000, "at most 1000"),
        ("measurement_delay", 1.5, "measurement_delay must be an integer"),
        ("width", 0, "width must be an integer >= 1"),
        ("scene", "lake", "unknown scene 'lake'"),
        ("physics_backend", "gpu", "physics_backend must be one of"),
        ("physics_timestep", -0.01, "physics_timestep"),
    ],
)
def test_bad_scalars_fail_when_the_config_is_made(field, value, says) -> None:
    with pytest.raises(ValueError, match=says):
        EnvConfig(**{field: value})


def test_normalised_and_deeply_frozen() -> None:
    c = EnvConfig(
        control_period=1,
        trajectory_kwargs={"cycles": 3.0, "centre": [0.5, 0.0]},
        disturbance={"type": "sum", "parts": [{"type": "paper"}]},
        preview_times=[0.0, 0.5],
        observation_extras=["disturbance"],
        reward_weights=None,
    )
    assert c.control_period == 1.0 and isinstance(c.control_period, float)
    assert isinstance(c.trajectory_kwargs, FrozenDict)
    assert c.trajectory_kwargs["centre"] == (0.5, 0.0)
    assert c.preview_times == (0.0, 0.5) and c.observation_extras == ("disturbance",)
    with pytest.raises(TypeError, match="EnvConfig is frozen"):
        c.trajectory_kwargs["cycles"] = 5
    with pytest.raises(TypeError, match="EnvConfig is frozen"):
        c.disturbance["parts"][0].update(type="zero")
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.dofs = 6  # type: ignore[misc]
    assert hash(c) == hash(EnvConfig.make(c))
    assert pickle.loads(pickle.dumps(c)) == c == copy.deepcopy(c)


def test_the_env_keeps_no_caller_mapping() -> None:
    """Before: the env kept the caller's dict, so config could say 99 while the env ran 3."""
    kwargs = {"cycles": 0.05}
    env = gym.make("auv_gym/BlueROV2-v1", trajectory_kwargs=kwargs)
    duration = env.unwrapped.trajectory.duration
    kwargs["cycles"] = 99.0
    assert env.unwrapped.config.trajectory_kwargs == {"cycles": 0.05}
    assert env.unwrapped.trajectory.duration == duration
    again = gym.make("auv_gym/BlueROV2-v1", **dataclasses.asdict(env.unwrapped.config))
    assert again.unwrapped.config == env.unwrapped.config
    np.testing.assert_array_equal(again.reset(seed=1)[0], env.reset(seed=1)[0])
