"""The compiled references, observation, reward and info's disturbance (auv_gym/native/env.c)
against the env's Python methods, to the bit.

After every step of a compiled env the Python reference (:class:`auv_gym.observer.Observer`:
the 4-DOF model of auv_gym.dynamics in Python floats) is evaluated on the same env state;
the step's observation, reward, reward terms, position error, reference and ``delta`` /
``delta_accel`` must be the same floats. Cases cover the reference table and the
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
from auv_gym.observer import Observer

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


def _reference(env: gym.Env) -> Observer:
    """The Python reference of the env's compiled observer, on the same reference rows."""
    u = env.unwrapped
    high = u.action_space.high.astype(np.float64)
    return Observer(u._observer.rows, u.reward_weights, high, u.params)


def _check_step(env: gym.Env, action: np.ndarray) -> tuple:
    u = env.unwrapped
    obs, reward, terminated, truncated, info = env.step(action)
    meas = np.concatenate((info["measured_state"], info["measured_acceleration"]))
    x, applied = info["state"].tolist(), info["action"].tolist()
    want = _reference(env).observe(u._step_count, u.time, applied, meas, x, info["nu_dot"])
    np.testing.assert_array_equal(obs, u._with_extras(want.obs))
    assert obs.dtype == np.float64 and obs.shape == u.observation_space.shape
    np.testing.assert_array_equal(info["reference"], want.refs[0])
    assert reward == want.reward and type(reward) is float
    assert info["reward_terms"] == want.terms
    assert info["position_error"] == want.position_error
    np.testing.assert_array_equal(np.concatenate((info["delta"], info["delta_accel"])), want.delta)
    return obs, reward, terminated, truncated, info


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_observation_and_reward_equal_the_python_methods(case):
    env_id, kwargs = CASES[case]
    env = gym.make(env_id, **kwargs)
    assert env.unwrapped._observer.backend == "native"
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
        assert env.unwrapped._step_count >= env.unwrapped._observer.rows.end


@pytest.mark.parametrize("sensors", ["ideal", "bluerov2"])
def test_copies_and_pickles_keep_stepping_alike(sensors):
    """A copy reads its own plant's and sensor suite's arrays (bound anew on load)."""
    env = gym.make("auv_gym/BlueROV2-v1", dofs=6, sensors=sensors)
    env.reset(seed=2)
    action = np.array([10.0, -5.0, 3.0, 1.0])
    for _ in range(5):
        env.step(action)
    twins = [copy.deepcopy(env.unwrapped), pickle.loads(pickle.dumps(env.unwrapped))]
    for _ in range(5):
        obs, _, _, _, info = env.step(action)
        for twin in twins:
            twin_obs, _, _, _, twin_info = twin.step(action)
            np.testing.assert_array_equal(twin_obs, obs)
            np.testing.assert_array_equal(twin_info["delta"], info["delta"])
    for twin in twins:  # the copy reads its own reference table, not the original's
        rows = twin._observer.rows
        assert rows.address.value == rows.table.ctypes.data
        assert rows.table is not env.unwrapped._observer.rows.table


def test_python_backend_uses_the_python_methods():
    env = gym.make("auv_gym/BlueROV2-v1", physics_backend="python")
    assert env.unwrapped._observer.backend == "python"
    env.reset(seed=0)
    _check_step(env, np.zeros(4))


def test_returned_arrays_are_fresh():
    env = gym.make("auv_gym/BlueROV2-v1")
    env.reset(seed=0)
    obs, _, _, _, info = env.step(np.zeros(4))
    table = env.unwrapped._observer.rows.table.copy()
    obs[:] = np.nan
    info["reference"][:] = np.nan
    np.testing.assert_array_equal(env.unwrapped._observer.rows.table, table)
    assert np.isfinite(env.step(np.zeros(4))[0]).all()


def test_the_model_in_c_is_the_python_model():
    """CasADi's C of dynamics.rhs, with the parameters as inputs, gives Python's floats for
    random states and wrenches and for every published parameter set (through info's
    Delta, which is M (nu_dot - f(x, u, 0)) on [x, y, z, psi])."""
    from auv_gym.params import PARAMETER_SETS

    rng = np.random.default_rng(11)
    for name in PARAMETER_SETS:
        env = gym.make("auv_gym/BlueROV2-v1", params=name).unwrapped
        observer, python = env._observer.native, _reference(env)
        observer.bind(None, None)  # every input through the observer's own fields
        env.reset(seed=0)
        for _ in range(200):
            x = (rng.normal(0.0, 1.0, 8) * rng.choice([1e-3, 1.0, 5.0])).tolist()
            nu_dot = rng.normal(0.0, 1.0, 6)
            applied = rng.normal(0.0, 40.0, 4).tolist()
            meas = rng.normal(0.0, 1.0, 12)
            *_, out = observer.observe(env._observer.rows.address, 0, applied, meas, x, nu_dot)
            assert out[5:13] == python.delta(x, applied, nu_dot), name
