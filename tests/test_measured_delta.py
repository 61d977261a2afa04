"""The measured disturbance (eq. 9 with the IMU) against the env's ground truth."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401
from controllers.estimators import measured_disturbance


def _run(**kwargs):
    env = gym.make("auv_gym/BlueROV2-v0", disturbance="paper", max_position_error=1e6, **kwargs)
    p = env.unwrapped.params
    env.reset(seed=0)
    errors = []
    for k in range(1300):  # crosses the 30 s and 60 s switches
        action = np.array([10 * np.sin(0.05 * k), 8 * np.cos(0.03 * k), 3.9, np.sin(0.1 * k)])
        _, _, _, _, info = env.step(action)
        delta = measured_disturbance(info["measured_state"], info["measured_acceleration"],
                                     info["action"], p)
        errors.append((delta - info["delta"]) / p.mass_4dof)  # m/s^2
    env.close()
    return np.array(errors)


def test_noise_free_measured_delta_equals_truth():
    err = _run()
    assert np.max(np.abs(err)) < 1e-3


def test_sensor_noise_makes_it_noisy_but_unbiased():
    err = _run(sensor_noise=True)
    assert np.all(np.isfinite(err))
    assert np.std(err[:, 0]) > 0.02  # IMU noise 0.05 m/s^2 plus velocity noise
    assert abs(np.mean(err[:, 0])) < 0.01
