"""``spec.max_episode_steps`` of the registered ids follows the trajectory and control period
(issue #39, item 7): the made env's TimeLimit truncates at the step the env itself does."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers the ids)
from auv_gym.trajectories import make_trajectory

HOLD = np.array([0.0, 0.0, 3.918, 0.0])  # about the hover wrench: no excursion in 1-2 s


def _first_k(duration: float, dt: float) -> int:
    """Independent count: the first k with k dt >= duration (to 1e-9 s)."""
    k = 1
    while k * dt < duration - 1e-9:
        k += 1
    return k


@pytest.mark.parametrize(
    ("duration", "dt"), [(1.0, 0.05), (1.0, 0.02), (1.03, 0.05), (2.0, 0.1), (0.999, 0.05)]
)
def test_truncation_step_is_the_specs_limit(duration: float, dt: float) -> None:
    env = gym.make(
        "auv_gym/BlueROV2-v1",
        trajectory="hover",
        trajectory_kwargs={"duration": duration},
        control_period=dt,
    )
    want = _first_k(duration, dt)
    assert env.spec.max_episode_steps == env.unwrapped.episode_steps == want
    env.reset(seed=0)
    for k in range(1, want + 1):
        _, _, terminated, truncated, _ = env.step(HOLD)
        assert not terminated
        assert truncated == (k == want), k
    env.close()


def test_default_ids_and_an_explicit_limit() -> None:
    for env_id, traj, kwargs in (
        ("auv_gym/BlueROV2-v1", "lemniscate", {}),
        ("auv_gym/BlueROV2Pool-v1", "circle", {"depth": 1.0}),
    ):
        env = gym.make(env_id)
        duration = make_trajectory(traj, **kwargs).duration
        assert env.spec.max_episode_steps == math.ceil(duration / 0.05 - 1e-6)
        env.close()
    short = gym.make("auv_gym/BlueROV2-v1", max_episode_steps=7)  # the caller's own limit
    assert short.spec.max_episode_steps == 7
    short.reset(seed=0)
    assert [short.step(HOLD)[3] for _ in range(7)][-1]


def test_the_limit_follows_set_task() -> None:
    env = gym.make("auv_gym/BlueROV2-v1", trajectory="hover", trajectory_kwargs={"duration": 1.0})
    env.unwrapped.set_task(trajectory=make_trajectory("hover", duration=2.0))
    env.reset(seed=0)
    assert env.spec.max_episode_steps == 40
    flags = [env.step(HOLD)[3] for _ in range(40)]
    assert flags[-1] and not any(flags[:-1])
