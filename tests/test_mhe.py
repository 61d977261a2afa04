"""Moving-horizon disturbance estimator: accuracy against the env's ground truth, step
tracking, bounds, gaps and argument checking."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401
from auv_gym.disturbances import Sequence, Sine
from auv_gym.dynamics import rk4, state_derivative
from auv_gym.params import TABLE_I
from controllers.measurement import Measurement
from controllers.mhe import MHEEstimator, MHEWeights

CONSTANT = (12.0, -8.0, 3.0, 0.0)
STEP_TO = (2.0, 4.0, -3.0, 0.0)
STEP_AT = 10.0  # s
#: Documented in controllers/mhe.py: a step is tracked to 5% within 200 control steps.
STEP_SETTLE_STEPS = 200


def _constant(offset: tuple[float, ...]) -> Sine:
    return Sine(amplitude=(0, 0, 0, 0), period=1.0, offset=offset)


def _wrench(t: float) -> np.ndarray:
    """A time-varying open-loop wrench of a few N (and a small yaw moment)."""
    return np.array(
        [
            4.0 * math.sin(0.7 * t),
            3.0 * math.sin(1.1 * t + 1.0),
            2.0 * math.sin(0.9 * t + 2.0),
            0.3 * math.sin(0.5 * t),
        ]
    )


def _run(disturbance, estimator: MHEEstimator, duration: float) -> tuple[np.ndarray, ...]:
    """Drive the hover env open loop; returns times, true Delta, estimates, variances."""
    env = gym.make(
        "auv_gym/BlueROV2-v1",
        disturbance=disturbance,
        trajectory="hover",
        trajectory_kwargs={"duration": 30.0},
        max_position_error=1e6,
    )
    base = env.unwrapped
    estimator.reset(base.params, base.control_period)
    env.reset(seed=0)
    times, truth, est, var = [], [], [], []
    for k in range(round(duration / base.control_period)):
        *_, info = env.step(_wrench((k + 1) * base.control_period))
        estimator.update(Measurement.from_info(info, base.params))
        d, v = estimator.predict()
        times.append(info["time"])
        truth.append(info["delta"])
        est.append(d)
        var.append(v)
    env.close()
    return np.array(times), np.array(truth), np.array(est), np.array(var)


@pytest.fixture(scope="module")
def constant_run() -> tuple[np.ndarray, ...]:
    return _run(_constant(CONSTANT), MHEEstimator(), 15.0)


def test_constant_disturbance_is_estimated_within_2_percent(constant_run):
    t, truth, est, var = constant_run
    # The env's ground truth is the applied constant force.
    np.testing.assert_allclose(truth, np.tile(CONSTANT, (len(t), 1)), atol=1e-6)
    late = t > 14.0
    rel = np.abs(est[late, :3] - truth[late, :3]) / np.abs(truth[late, :3])
    assert np.max(rel) < 0.02
    assert np.all(est[:, 3] == 0.0)  # yaw not estimated: Mz held at 0
    assert np.all(np.isfinite(var[:, :3])) and np.all(var[:, :3] > 0)
    assert np.all(np.isnan(var[:, 3]))
    # It converges from the zero prior, and quickly on the well-measured x and z axes.
    early = t > 2.0
    assert np.all(np.abs(est[early][:, [0, 2]] - truth[early][:, [0, 2]]) < 0.02 * 12.0)


def test_step_change_is_tracked_within_documented_steps():
    disturbance = Sequence([(0.0, _constant(CONSTANT)), (STEP_AT, _constant(STEP_TO))])
    t, truth, est, _ = _run(disturbance, MHEEstimator(), STEP_AT + 15.0)
    k0 = int(np.argmax(t > STEP_AT + 1e-9))  # first estimate after the step
    np.testing.assert_allclose(truth[k0:], np.tile(STEP_TO, (len(t) - k0, 1)), atol=1e-6)
    step = np.abs(np.subtract(STEP_TO, CONSTANT)[:3])
    err = np.abs(est[k0:, :3] - truth[k0:, :3]) / step
    for axis in range(3):
        outside = np.nonzero(err[:, axis] >= 0.05)[0]
        settle = int(outside[-1]) + 1 if len(outside) else 0
        assert settle <= STEP_SETTLE_STEPS, (axis, settle)
    # Before the step it had converged; 15 s after it, within 2% again.
    before = np.abs(est[k0 - 1, :3] - truth[k0 - 1, :3]) / np.abs(CONSTANT[:3])
    assert np.max(before) < 0.02
    assert np.max(err[-1] * step / np.abs(STEP_TO[:3])) < 0.02


def test_yaw_estimation_and_bounds():
    disturbance = _constant((12.0, -8.0, 3.0, 0.5))
    _, truth, est, var = _run(disturbance, MHEEstimator(axes=(0, 1, 2, 3)), 10.0)
    np.testing.assert_allclose(est[-1], truth[-1], rtol=0.02)
    assert np.all(np.isfinite(var[-1]))
    # A bound below the true force is respected on every update.
    mhe = MHEEstimator(delta_bound=5.0, axes=(0,))
    _, _, est, var = _run(disturbance, mhe, 3.0)
    assert np.all(np.abs(est[:, 0]) <= 5.0 + 1e-9) and est[-1, 0] == pytest.approx(5.0)
    assert np.all(est[:, 1:] == 0.0) and np.all(np.isnan(var[:, 1:]))


def test_gaps_restart_the_window_and_keep_the_estimate():
    # Data from the model itself (RK4 of eqs. (1)-(8)) with a constant surge force of 1.5 N.
    mhe = MHEEstimator(horizon=5, axes=(0,))
    mhe.reset(TABLE_I, 0.05)
    assert np.all(mhe.predict()[0] == 0.0) and np.all(np.isnan(mhe.predict()[1]))
    delta = np.array([1.5, 0.0, 0.0, 0.0])
    u = np.array([0.0, 0.0, TABLE_I.buoyancy - TABLE_I.weight, 0.0])  # hover wrench

    def model(x, u, d):
        return state_derivative(x, u, d, TABLE_I)

    x = np.zeros(8)
    for k in range(200):
        x = rk4(model, x, u, delta, 0.05)
        mhe.update(Measurement.of(0.05 * (k + 1), x, u, np.zeros(4)))
    assert mhe.diagnostics()["mhe_window"] == 5
    np.testing.assert_allclose(mhe.predict()[0], delta, atol=1e-3)
    mhe.update(Measurement.of(10.05, np.full(8, np.nan), u, np.zeros(4)))  # a lost sample
    assert mhe.diagnostics()["mhe_restarts"] == 1
    assert np.all(mhe.predict()[0] == 0.0)  # nothing until the next valid sample
    mhe.update(Measurement.of(10.10, x, u, np.zeros(4)))  # new window, force prior kept
    assert mhe.diagnostics()["mhe_window"] == 0
    assert mhe.predict()[0][0] == pytest.approx(1.5, abs=1e-3)
    mhe.update(Measurement.of(10.20, x, u, np.zeros(4)))  # a skipped step also restarts
    assert mhe.diagnostics()["mhe_restarts"] == 2
    mhe.reset(TABLE_I, 0.05)
    assert np.all(mhe.predict()[0] == 0.0) and mhe.diagnostics()["mhe_restarts"] == 0


def _model_data(mhe: MHEEstimator, steps: int = 120) -> np.ndarray:
    """Feed ``mhe`` data from the model itself (RK4 of eqs. (1)-(8)) under a constant wrench
    disturbance; returns its estimates (steps, 4)."""
    delta = np.array([1.5, -2.0, 0.8, 0.0])
    u = np.array([0.0, 0.0, TABLE_I.buoyancy - TABLE_I.weight, 0.0])
    x, out = np.zeros(8), []
    for k in range(steps):
        x = rk4(lambda x, u, d: state_derivative(x, u, d, TABLE_I), x, u, delta, 0.05)
        mhe.update(Measurement.of(0.05 * (k + 1), x, u, np.zeros(4)))
        out.append(mhe.predict()[0])
    return np.array(out)


def test_osqp_solves_the_mhe_qp_and_takes_over_when_hpipm_fails():
    """The same window QPs through HPIPM (interior point) and OSQP (ADMM) give the same
    estimates (to 1 mN on forces of 1-2 N; measured: 9e-5 N, the full window's arrival cost
    limits ADMM's accuracy); HPIPM stopped after one iteration fails and OSQP's step is taken
    instead of dropping the update (counted in the diagnostics)."""
    runs = {}
    for label, qp_solver, iter_max in (
        ("hpipm", "hpipm", 50),
        ("osqp", "osqp", 50),
        ("fallback", "hpipm", 1),
    ):
        mhe = MHEEstimator(horizon=8, qp_solver=qp_solver)
        mhe.hpipm_iter_max = iter_max
        mhe.reset(TABLE_I, 0.05)
        runs[label] = (_model_data(mhe), mhe.diagnostics())
    reference = runs["hpipm"][0]
    for label in ("osqp", "fallback"):
        np.testing.assert_allclose(runs[label][0], reference, atol=1e-3, err_msg=label)
    assert runs["hpipm"][1]["mhe_osqp_takeovers"] == 0
    assert runs["fallback"][1]["mhe_osqp_takeovers"] > 100  # every update
    assert runs["fallback"][1]["mhe_qp_failures"] == 0
    with pytest.raises(ValueError, match="qp_solver"):
        MHEEstimator(qp_solver="qpoases")


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"horizon": 0}, "horizon"),
        ({"horizon": 2.5}, "horizon"),
        ({"horizon": True}, "horizon"),
        ({"weights": "authors"}, "weights"),
        ({"delta_bound": 0.0}, "delta_bound"),
        ({"delta_bound": math.nan}, "delta_bound"),
        ({"axes": ()}, "axes"),
        ({"axes": (0, 4)}, "axes"),
        ({"axes": (1, 1)}, "axes"),
        ({"axes": 2}, "axes"),
    ],
)
def test_bad_constructor_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        MHEEstimator(**kwargs)


def test_bad_weights_and_call_arguments():
    with pytest.raises(ValueError, match="measurement"):
        MHEWeights(measurement=(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="force_walk"):
        MHEWeights(force_walk=(1.0, 0.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="reference_dt"):
        MHEWeights(reference_dt=-0.01)
    mhe = MHEEstimator()
    with pytest.raises(RuntimeError, match="reset"):
        mhe.update(Measurement.of(0.05, np.zeros(8), np.zeros(4), np.zeros(4)))
    with pytest.raises(ValueError, match="dt"):
        mhe.reset(TABLE_I, 0.0)
    with pytest.raises(ValueError, match="params"):
        mhe.reset("table_i", 0.05)
    mhe.reset(TABLE_I, 0.05)
    with pytest.raises(ValueError, match="state must"):
        mhe.update(Measurement.of(0.05, np.zeros(6), np.zeros(4), np.zeros(4)))
    with pytest.raises(ValueError, match="applied must"):
        mhe.update(Measurement.of(0.05, np.zeros(8), np.zeros(3), np.zeros(4)))
