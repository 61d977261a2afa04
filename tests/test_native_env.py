"""The compiled references, observation and reward (auv_gym/native/env.c) against the env's
Python methods, to the bit.

After every step of a compiled env the Python reference (``_references``, ``_observation``,
``_reward``) is evaluated on the same env state; the step's observation, reward, reward terms,
position error and reference must be the same floats. Cases cover the reference table and the
trajectory's own evaluation (preview times off the control grid, and steps past the table's
end), the observation extras with a measurement delay, the physical sensors, and headings
through +-pi (where the wrapping's floored modulo matters).
"""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

from auv_gym import native_env

pytestmark = pytest.mark.skipif(
    native_env.library() is None, reason="needs a C compiler to build the compiled env part"
)

CASES = {
    "pool, cable, sensors": (
        "auv_gym/BlueROV2Pool-v1",
        dict(sensors="bluerov2", disturbance="cable"),
    ),
    "open water, extras, delay": (
        "auv_gym/BlueROV2-v1",
        dict(observation_extras=("acceleration", "disturbance", "action"), measurement_delay=2),
    ),
    "preview off the grid": (
        "auv_gym/BlueROV2-v1",
        dict(dofs=6, preview_times=(0.03, 0.5, 0.77)),
    ),
    "past the table's end": (
        "auv_gym/BlueROV2-v1",
        dict(trajectory="lemniscate", trajectory_kwargs={"cycles": 0.05}, preview_times=(0.0, 1.0)),
    ),
}


def _check_step(env: gym.Env, action: np.ndarray) -> tuple:
    u = env.unwrapped
    obs, reward, terminated, truncated, info = env.step(action)
    refs = u._references()
    x = info["state"].tolist()
    want_reward, want_terms, want_e_pos = u._reward(x, refs[0].tolist(), info["action"].tolist())
    np.testing.assert_array_equal(obs, u._observation(refs[1:]))
    assert obs.dtype == np.float64 and obs.shape == u.observation_space.shape
    np.testing.assert_array_equal(info["reference"], refs[0])
    assert reward == want_reward and type(reward) is float
    assert info["reward_terms"] == want_terms
    assert info["position_error"] == want_e_pos
    return obs, reward, terminated, truncated, info


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_observation_and_reward_equal_the_python_methods(case):
    env_id, kwargs = CASES[case]
    env = gym.make(env_id, **kwargs)
    assert env.unwrapped._observer is not None
    rng = np.random.default_rng(0)
    space = env.action_space
    env.reset(seed=1)
    steps = 120 if "end" not in case else 80  # a 2.1 s episode: its table ends at step 45
    wrapped = 0
    for _ in range(steps):
        action = 0.3 * rng.uniform(space.low, space.high)
        action[3] = space.high[3]  # a steady yaw moment: the heading crosses +-pi
        _, _, terminated, truncated, info = _check_step(env, action)
        wrapped += abs(info["state"][6]) > np.pi
        if terminated or (truncated and "end" not in case):
            env.reset()
    assert wrapped > 0, "the heading never left [-pi, pi]: the wrapping was not exercised"
    if "end" in case:
        assert env.unwrapped._step_count >= env.unwrapped._ref_end


def test_copies_and_pickles_keep_stepping_alike():
    env = gym.make("auv_gym/BlueROV2-v1", dofs=6)
    env.reset(seed=2)
    action = np.array([10.0, -5.0, 3.0, 1.0])
    for _ in range(5):
        env.step(action)
    twins = [copy.deepcopy(env.unwrapped), pickle.loads(pickle.dumps(env.unwrapped))]
    for _ in range(5):
        obs = env.step(action)[0]
        for twin in twins:
            np.testing.assert_array_equal(twin.step(action)[0], obs)
    for twin in twins:  # the copy reads its own reference table, not the original's
        assert twin._ref_address.value == twin._ref_table.ctypes.data
        assert twin._ref_table is not env.unwrapped._ref_table


def test_python_backend_uses_the_python_methods():
    env = gym.make("auv_gym/BlueROV2-v1", physics_backend="python")
    assert env.unwrapped._observer is None
    env.reset(seed=0)
    _check_step(env, np.zeros(4))


def test_returned_arrays_are_fresh():
    env = gym.make("auv_gym/BlueROV2-v1")
    env.reset(seed=0)
    obs, _, _, _, info = env.step(np.zeros(4))
    table = env.unwrapped._ref_table.copy()
    obs[:] = np.nan
    info["reference"][:] = np.nan
    np.testing.assert_array_equal(env.unwrapped._ref_table, table)
    assert np.isfinite(env.step(np.zeros(4))[0]).all()
