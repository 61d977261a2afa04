"""DF-GP (Algorithm 1) against its own parts, and every learning method in closed loop."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401
from auv_gym.params import TABLE_I
from auv_gym.trajectories import Lemniscate
from benchmarks.harness.runner import run_episode
from controllers.estimators import DFGPEstimator, GPEstimator
from controllers.gp.weights import horizon_weights
from controllers.measurement import Measurement
from controllers.methods import DFGP_LAMBDAS, _asgp, make_method

DT = 0.05
LEARNERS = [
    "mhe-mpc",
    "gp-mpc",
    "fast-agp",
    "lambda-1.0",
    "lambda-0.8",
    "lambda-0.6",
    "df-gp",
    "df-gp-qp",
    "last-delta",
]


def _signal() -> tuple[np.ndarray, np.ndarray]:
    """A slow sine that switches to a square wave at 40 s (the paper's kind of change)."""
    t = np.arange(1, 1601) * DT
    rng = np.random.default_rng(0)
    sig = np.where(
        t < 40, 6 * np.sin(2 * np.pi * t / 10), 1 + 15 * np.sign(np.sin(2 * np.pi * t / 20))
    )
    return t, sig + 0.1 * rng.standard_normal(t.size)


def _one_step_predictions(estimator) -> np.ndarray:
    """Feed the signal as the x-axis disturbance (zero velocity and force) and collect the
    prediction made at each step for the next one."""
    t, sig = _signal()
    estimator.reset(TABLE_I, DT)
    preds = []
    for tk, d in zip(t, sig, strict=True):
        estimator.update(Measurement.of(tk, np.zeros(8), np.zeros(4), [d, 0, 0, 0]))
        preds.append(estimator.predict()[0][0])
    return np.array(preds)


@pytest.fixture(scope="module")
def synthetic():
    t, sig = _signal()
    single = {
        lam: _one_step_predictions(GPEstimator(_asgp((lam,)), f"l{lam}", axes=(0,)))
        for lam in DFGP_LAMBDAS
    }
    combined = {
        w: _one_step_predictions(
            DFGPEstimator(_asgp(DFGP_LAMBDAS), w, num_models=3, weights=w, axes=(0,))
        )
        for w in ("lp", "qp")
    }
    return t, sig, single, combined


def test_dfgp_lp_follows_the_gp_with_least_weighted_past_error(synthetic):
    """Algorithm 1 rebuilt here from three independent single-lambda GPs: at every step the
    LP picks the GP whose one-step predictions had the smallest alpha-weighted squared error
    over the last N = 20 steps, and DF-GP predicts what that GP predicts (eqs. (26), (28))."""
    t, sig, single, combined = synthetic
    mu = np.stack([single[lam] for lam in DFGP_LAMBDAS], axis=1)  # (T, K)
    start = np.argmax(~np.isclose(mu[:, 0], 0.0))  # GPs active after D^1
    n = 20
    checked = 0
    for k in range(start + n + 1, len(t)):
        past = mu[k - n : k][::-1]  # predictions made at k-1-i for the step k-i, newest first
        truth = sig[k - n + 1 : k + 1][::-1]
        c = horizon_weights(n) @ (past - truth[:, None]) ** 2
        assert combined["lp"][k] == pytest.approx(mu[k, int(np.argmin(c))], abs=1e-9)
        checked += 1
    assert checked > 1000


def test_dfgp_qp_weights_are_optimal_over_the_simplex(synthetic):
    """The convex combination (df-gp-qp) minimises the alpha-weighted squared past error over
    the simplex, so at every step it is at least as good as each vertex (each single GP, run
    independently here) and as a grid of other convex combinations, and its prediction is
    eta @ mu (eq. (28))."""
    t, sig, single, combined = synthetic
    est = DFGPEstimator(_asgp(DFGP_LAMBDAS), "qp", num_models=3, weights="qp", axes=(0,))
    est.reset(TABLE_I, DT)
    etas = []
    for tk, d in zip(t, sig, strict=True):
        est.update(Measurement.of(tk, np.zeros(8), np.zeros(4), [d, 0, 0, 0]))
        etas.append([est.diagnostics()[f"eta_x_{i}"] for i in range(3)])
    mus = np.stack([single[lam] for lam in DFGP_LAMBDAS], axis=1)  # (T, K)
    etas, preds = np.array(etas), combined["qp"]
    start = int(np.argmax(~np.isclose(mus[:, 0], 0.0)))  # GPs active after D^1
    n = 20
    grid = [
        np.array([a, b, 1 - a - b])
        for a in np.linspace(0, 1, 11)
        for b in np.linspace(0, 1, 11)
        if a + b <= 1 + 1e-12
    ]
    checked = 0
    for k in range(start + n + 1, len(t)):
        past = mus[k - n : k][::-1]  # made at k-1-i for step k-i, newest first
        truth = sig[k - n + 1 : k + 1][::-1]
        w = horizon_weights(n)

        def cost(eta, past=past, truth=truth, w=w):
            return float(w @ (past @ eta - truth) ** 2)

        eta = etas[k]
        assert eta.min() >= -1e-12 and eta.sum() == pytest.approx(1.0, abs=1e-9)
        best = min(cost(e) for e in [*np.eye(3), *grid])
        assert cost(eta) <= best + 1e-9 * max(1.0, best)
        assert preds[k] == pytest.approx(float(eta @ mus[k]), abs=1e-9)
        checked += 1
    assert checked > 1000


@pytest.fixture(scope="module")
def closed_loop_logs():  # ~30 s: the tests using it are marked slow
    logs = {}
    for name in ["no-gp", *LEARNERS]:
        env = gym.make(
            "auv_gym/BlueROV2-v1", disturbance="paper", trajectory_kwargs={"cycles": 0.85}
        )  # 35.6 s: past the 30 s switch
        logs[name] = run_episode(env, make_method(name), seed=0)
        env.close()
    return logs


@pytest.mark.slow
@pytest.mark.parametrize("name", LEARNERS)
def test_learning_methods_finish_with_finite_bounded_actions(closed_loop_logs, name):
    log = closed_loop_logs[name]
    steps = math.ceil(Lemniscate(cycles=0.85).duration / DT - 1e-9)
    assert len(log) == steps and not log.terminated.any()
    actions = log[["X", "Y", "Z", "Mz"]].to_numpy()
    assert np.all(np.isfinite(actions))
    assert log.failed.sum() == 0
    after_d1 = log[log.time > 10.5]
    assert np.all(np.isfinite(after_d1[["delta_pred_x", "delta_pred_y"]].to_numpy()))


@pytest.mark.slow
def test_df_gp_tracks_better_than_no_gp_and_logs_weights(closed_loop_logs):
    late = {k: v[v.time > 10.5].position_error.mean() for k, v in closed_loop_logs.items()}
    assert late["df-gp"] < 0.5 * late["no-gp"]
    eta = closed_loop_logs["df-gp"][[f"extra_eta_x_{i}" for i in range(3)]].to_numpy()
    np.testing.assert_allclose(eta.sum(axis=1), 1.0)
    assert set(np.unique(eta)) <= {0.0, 1.0, 1 / 3}  # LP: vertices (uniform before history)
