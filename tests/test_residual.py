"""Residual RL (controllers.residual): a zero residual is the base controller to the bit,
the residual's bound holds, and the predicted next-state error agrees with the plant when
the model is exact (open water, no disturbance, ideal sensors)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from benchmarks.harness.runner import run_episode
from controllers.base import ControlContext
from controllers.registry import make_method
from controllers.residual import (
    RESIDUAL_FEATURES,
    RESIDUAL_SHARE,
    ResidualController,
    ResidualEnv,
)

CASES = {
    "no-gp, paper disturbance": ("auv_gym/BlueROV2-v1", {"disturbance": "paper"}, "no-gp", 120),
    # past the GP's first fit at t = 10 s (step 200): the learner's own state is exercised
    "lambda-1.0": ("auv_gym/BlueROV2-v1", {"disturbance": "paper"}, "lambda-1.0", 230),
    "pool, 6-DOF": ("auv_gym/BlueROV2Pool-v1", {}, "no-gp", 80),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_zero_residual_flies_the_base_episode_to_the_bit(case):
    env_id, kwargs, base, steps = CASES[case]
    want = run_episode(gym.make(env_id, **kwargs), make_method(base), seed=4, max_steps=steps)
    env = ResidualEnv(gym.make(env_id, **kwargs), base)
    obs, info = env.reset(seed=4)
    assert obs.shape == env.observation_space.shape
    states, actions = [], []
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(np.zeros(4, dtype=np.float32))
        states.append(info["state"])
        actions.append(info["action"])
        assert not (terminated or truncated)
    names = ["x", "y", "z", "u", "v", "w", "psi", "r"]
    np.testing.assert_array_equal(np.array(states), want[names].to_numpy())
    np.testing.assert_array_equal(np.array(actions), want[["X", "Y", "Z", "Mz"]].to_numpy())


def test_the_controller_with_no_policy_is_its_base():
    env_kwargs = {"disturbance": "paper"}
    want = run_episode(
        gym.make("auv_gym/BlueROV2-v1", **env_kwargs), make_method("no-gp"), seed=1, max_steps=60
    )
    got = run_episode(
        gym.make("auv_gym/BlueROV2-v1", **env_kwargs),
        ResidualController("no-gp"),
        seed=1,
        max_steps=60,
    )
    for column in ("x", "y", "psi", "X", "Y", "Mz"):
        np.testing.assert_array_equal(got[column], want[column], err_msg=column)


def test_the_residual_stays_within_its_share_of_the_bounds():
    env = ResidualEnv(gym.make("auv_gym/BlueROV2-v1", disturbance="paper"), "no-gp")
    high = env.unwrapped.action_space.high.astype(np.float64)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    largest = np.zeros(4)
    for _ in range(60):
        r = rng.uniform(-3.0, 3.0, 4)  # beyond [-1, 1]: clipped to it first
        _, _, terminated, _, info = env.step(r)
        residual = info["residual"]
        assert np.all(np.abs(residual) <= RESIDUAL_SHARE * high)
        np.testing.assert_array_equal(
            info["action"], np.clip(info["base_action"] + residual, -high, high)
        )
        largest = np.maximum(largest, np.abs(residual))
        if terminated:
            break
    np.testing.assert_allclose(largest, RESIDUAL_SHARE * high)  # the bound is reached


def test_the_predicted_error_is_the_plants_when_the_model_is_exact():
    """Open water, no disturbance, ideal sensors: the 4-DOF plant is the model of eq. (9), so
    the one-step prediction under the base action is where the vehicle goes; the feature
    is then the reference at t + T minus the next true state, in the body frame."""
    env = ResidualEnv(gym.make("auv_gym/BlueROV2-v1", disturbance="zero"), "no-gp")
    obs, info = env.reset(seed=2)
    context = ControlContext.from_env(env)
    worst = 0.0
    for _ in range(40):
        predicted_error, psi = obs[-4:], info["state"][6]  # in the frame of the heading at t
        base = obs[-RESIDUAL_FEATURES:-4] * context.action_high
        obs, _, _, _, info = env.step(np.zeros(4))
        np.testing.assert_allclose(info["base_action"], base, rtol=1e-12, atol=1e-9)
        x, ref = info["state"], info["reference"]
        c, s = math.cos(psi), math.sin(psi)
        dx, dy = ref[0] - x[0], ref[1] - x[1]
        truth = [c * dx + s * dy, c * dy - s * dx, ref[2] - x[2], ref[6] - x[6]]
        worst = max(worst, float(np.max(np.abs(predicted_error - truth))))
    assert worst < 1e-6, worst
