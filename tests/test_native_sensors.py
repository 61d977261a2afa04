"""The compiled sensor suite (auv_gym/native/sensors.c) against its Python reference.

Both suites see the same truth and draw from generators of the same seed; every navigation
estimate and every raw reading must be the same float (the C is built without contraction and
follows the reference's expressions in their order). Covered: dead reckoning and the external
fix, DVL dropouts, a DVL faster than the control rate (several ensembles per period), the first
measurement (no IMU period) and a tilted, turning vehicle.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401
from auv_gym import native_sensors
from auv_gym.sensors import DvlSpec, ImuSpec, SensorSpec, SensorSuite

pytestmark = pytest.mark.skipif(
    native_sensors.library() is None, reason="needs a C compiler to build the native sensors"
)

SPECS = {
    "bluerov2": SensorSpec("physical"),
    "fix, dropouts": SensorSpec("physical", position="fix", dvl=DvlSpec(rate=5.0, dropout=0.4)),
    "fast DVL": SensorSpec("physical", dvl=DvlSpec(rate=45.0, dropout=0.1), fix_rate=3.0),
    "big biases": SensorSpec("physical", imu=ImuSpec(accel_bias_walk=0.1, gyro_bias_walk=0.05)),
}


def _truth(k: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A tilted vehicle turning at up to 1 rad/s with random velocities (NED / FRD, SI)."""
    t = 0.05 * k
    eta = np.array([np.sin(t), np.cos(0.3 * t), 1 + 0.1 * t, 0.2 * np.sin(t), -0.1, 3.0 * t])
    nu = rng.normal(0.0, 0.3, 6)
    v_world = rng.normal(0.0, 0.3, 3)
    return eta, nu, v_world


@pytest.mark.parametrize("name", list(SPECS))
def test_native_measurement_equals_python_reference(name):
    spec = SPECS[name]
    py = SensorSuite(spec, 9.81, backend="python")
    c = SensorSuite(spec, 9.81, backend="native")
    assert (py.backend, c.backend) == ("python", "native")
    truth = np.random.default_rng(3)
    eta, nu, vw = _truth(0, truth)
    np.testing.assert_array_equal(
        c.reset(np.random.default_rng(11), eta, nu, vw),
        py.reset(np.random.default_rng(11), eta, nu, vw),
    )
    valid = set()
    for k in range(1, 400):
        eta, nu, vw = _truth(k, truth)
        a = py.measure(eta, nu, np.zeros(6), vw, 0.05, 0.05 * k)
        b = c.measure(eta, nu, np.zeros(6), vw, 0.05, 0.05 * k)
        np.testing.assert_array_equal(b, a, err_msg=f"measurement {k}")
        assert c.readings.keys() == py.readings.keys()
        for key, value in py.readings.items():
            np.testing.assert_array_equal(c.readings[key], value, err_msg=f"{key} at {k}")
        valid.add(bool(py.readings["dvl_valid"]))
    assert valid == {True, False}
    # both generators consumed the same draws
    assert py.rng.random() == c.rng.random()


def test_readings_are_fresh_arrays():
    """info["sensors"] keeps its values after later measurements (no shared buffer)."""
    suite = SensorSuite(SPECS["bluerov2"], 9.81, backend="native")
    truth = np.random.default_rng(0)
    suite.reset(np.random.default_rng(0), *_truth(0, truth))
    first = suite.measure(*_truth(1, truth)[:2], np.zeros(6), _truth(1, truth)[2], 0.05, 0.05)
    kept, gyro = first.copy(), suite.readings["gyro"].copy()
    held = suite.readings["gyro"]
    suite.measure(*_truth(2, truth)[:2], np.zeros(6), _truth(2, truth)[2], 0.05, 0.1)
    np.testing.assert_array_equal(first, kept)
    np.testing.assert_array_equal(held, gyro)


def test_env_runs_the_compiled_suite_by_default_and_python_on_request():
    native = gym.make("auv_gym/BlueROV2-v1", sensors="bluerov2").unwrapped
    python = gym.make("auv_gym/BlueROV2-v1", sensors="bluerov2", physics_backend="python")
    assert native._sensors.backend == "native"
    assert python.unwrapped._sensors.backend == "python"
    ideal = gym.make("auv_gym/BlueROV2-v1").unwrapped
    assert ideal._sensors.backend == "python"  # nothing to compile for exact measurements


def test_unknown_backend_is_refused():
    with pytest.raises(ValueError, match="backend"):
        SensorSuite(SPECS["bluerov2"], 9.81, backend="fortran")
