"""DF-GP (Algorithm 1) against its own parts, and every learning method in closed loop."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401
from auv_gym.params import TABLE_I
from auv_gym.trajectories import Lemniscate
from benchmarks.runner import run_episode
from controllers.estimators import DFGPEstimator, GPEstimator
from controllers.gp.weights import horizon_weights
from controllers.measurement import Measurement
from controllers.methods import DFGP_LAMBDAS, METHODS, _asgp, make_method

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
    over the last N = 20 steps, and DF-GP predicts what that GP predicts (eqs. 26, 28)."""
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


def test_dfgp_against_fixed_lambdas_on_a_switching_signal(synthetic):
    """The paper's central claim, measured honestly on this signal. It does NOT hold for the
    paper's LP weights here: mean one-step errors (N) after D^1 are lambda = 1.0: 0.279,
    0.8: 0.252, 0.6: 0.316, DF-GP (LP): 0.292, DF-GP (QP): 0.260 -- the LP lands between the
    fixed factors (it switches to a GP only after that GP has been best over the horizon),
    the convex combination is within a few percent of the best fixed factor and is the best
    of all after the switch to the square wave. Asserted: what does hold."""
    t, sig, single, combined = synthetic
    active = t[:-1] > 11.0
    err = {k: np.mean(np.abs(p[:-1] - sig[1:])[active]) for k, p in {**single, **combined}.items()}
    best = min(err[lam] for lam in DFGP_LAMBDAS)
    worst = max(err[lam] for lam in DFGP_LAMBDAS)
    assert err["lp"] < worst
    assert err["qp"] < err["lp"]
    assert err["qp"] <= 1.1 * best
    square = t[:-1] > 40.0
    err_square = {
        k: np.mean(np.abs(p[:-1] - sig[1:])[square]) for k, p in {**single, **combined}.items()
    }
    assert err_square["qp"] < min(err_square[lam] for lam in DFGP_LAMBDAS)


@pytest.fixture(scope="module")
def closed_loop_logs():
    logs = {}
    for name in ["no-gp", *LEARNERS]:
        env = gym.make(
            "auv_gym/BlueROV2-v0", disturbance="paper", trajectory_kwargs={"cycles": 0.85}
        )  # 35.6 s: past the 30 s switch
        logs[name] = run_episode(env, make_method(name), seed=0)
        env.close()
    return logs


@pytest.mark.parametrize("name", LEARNERS)
def test_learning_methods_finish_with_finite_bounded_actions(closed_loop_logs, name):
    log = closed_loop_logs[name]
    assert METHODS[name].name == name
    steps = math.ceil(Lemniscate(cycles=0.85).duration / DT - 1e-9)
    assert len(log) == steps and not log.terminated.any()
    actions = log[["X", "Y", "Z", "Mz"]].to_numpy()
    assert np.all(np.isfinite(actions))
    assert log.failed.sum() == 0
    after_d1 = log[log.time > 10.5]
    assert np.all(np.isfinite(after_d1[["delta_pred_x", "delta_pred_y"]].to_numpy()))


def test_df_gp_tracks_better_than_no_gp_and_logs_weights(closed_loop_logs):
    late = {k: v[v.time > 10.5].position_error.mean() for k, v in closed_loop_logs.items()}
    assert late["df-gp"] < 0.5 * late["no-gp"]
    eta = closed_loop_logs["df-gp"][[f"eta_x_{i}" for i in range(3)]].to_numpy()
    np.testing.assert_allclose(eta.sum(axis=1), 1.0)
    assert set(np.unique(eta)) <= {0.0, 1.0, 1 / 3}  # LP: vertices (uniform before history)
