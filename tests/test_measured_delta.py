"""The measured disturbance (eq. (9) with the IMU) and the controller's Measurement against the
env's ground truth."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401
from benchmarks.harness.runner import run_episode
from controllers.estimators import HoldLast, Oracle, measured_disturbance
from controllers.measurement import Measurement, Truth
from controllers.methods import MPCController


def _run(**kwargs):
    env = gym.make("auv_gym/BlueROV2-v1", disturbance="paper", max_position_error=1e6, **kwargs)
    p = env.unwrapped.params
    env.reset(seed=0)
    errors = []
    for k in range(1300):  # crosses the 30 s and 60 s switches
        action = np.array([10 * np.sin(0.05 * k), 8 * np.cos(0.03 * k), 3.9, np.sin(0.1 * k)])
        _, _, _, _, info = env.step(action)
        delta = measured_disturbance(
            info["measured_state"], info["measured_acceleration"], info["action"], p
        )
        errors.append((delta - info["delta"]) / p.mass_4dof)  # m/s^2
    env.close()
    return np.array(errors)


def test_noise_free_measured_delta_equals_truth():
    err = _run()
    assert np.max(np.abs(err)) < 1e-3


def test_sensor_noise_makes_it_noisy_but_unbiased():
    err = _run(sensors="white")
    assert np.all(np.isfinite(err))
    assert np.std(err[:, 0]) > 0.02  # IMU noise 0.05 m/s^2 plus velocity noise
    assert abs(np.mean(err[:, 0])) < 0.01


def test_measurement_carries_the_delayed_reading_its_wrench_and_its_age():
    """With a 2-step delay the reading is the one of two steps ago, paired with the wrench
    that was applied over the interval ending then (our own action sequence), and the
    disturbance computed from that pair equals the truth of that time."""
    env = gym.make("auv_gym/BlueROV2-v1", disturbance="paper", measurement_delay=2)
    p = env.unwrapped.params
    _, info = env.reset(seed=0)
    m = Measurement.from_info(info, p)
    assert m.age == 0 and not m.interval_ended and np.all(m.applied == 0.0)
    actions, truths, states = [], [], []
    for k in range(40):
        action = np.array([20 * np.sin(0.2 * k), -15.0, 3.9, 0.5])
        _, _, _, _, info = env.step(action)
        actions.append(action)
        truths.append(info["delta"])
        states.append(info["state"])
        m = Measurement.from_info(info, p)
        assert m.time == info["time"] and m.age == min(k + 1, 2)
        if k >= 2:
            np.testing.assert_array_equal(m.applied, actions[k - 2])
            np.testing.assert_allclose(m.state, states[k - 2], atol=1e-12)
            err = (m.disturbance - truths[k - 2]) / p.mass_4dof  # m/s^2, as the test above
            assert np.max(np.abs(err)) < 1e-3
        else:
            assert np.all(m.applied == 0.0)  # still the reset reading
        assert m.truth is None
        assert Truth.from_info(info, p).disturbance == pytest.approx(info["delta"], abs=1e-6)
    env.close()


def test_only_oracles_are_handed_the_truth():
    seen = {}

    class Spy(HoldLast):
        reads_truth = False

        def update(self, m):
            seen.setdefault("learner", []).append(m.truth)
            super().update(m)

    class OracleSpy(Oracle):
        def update(self, m):
            seen.setdefault("oracle", []).append(m.truth)
            super().update(m)

    for estimator in (Spy(), OracleSpy()):
        env = gym.make(
            "auv_gym/BlueROV2-v1", disturbance="paper", trajectory_kwargs={"cycles": 0.02}
        )
        run_episode(env, MPCController(estimator=estimator), seed=0)
    assert seen["learner"] and all(t is None for t in seen["learner"])
    assert seen["oracle"] and all(isinstance(t, Truth) for t in seen["oracle"])
    # the learner sees no reading before the first interval ended; the oracle sees t = 0 too
    assert len(seen["oracle"]) == len(seen["learner"]) + 1
