"""DF-GP weights: the paper's LP against scipy's HiGHS, the convex combination against a grid."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from controllers.gp.weights import (
    OSQPSimplexLeastSquares,
    horizon_weights,
    lp_cost,
    lp_weights,
    qp_weights,
)


def test_horizon_weights_favour_recent_errors():
    alpha = horizon_weights(20)
    assert alpha[0] == pytest.approx(np.exp(0.05 * 19))  # i = 1, the most recent
    assert alpha[-1] == pytest.approx(1.0)  # i = N
    assert np.all(np.diff(alpha) < 0)


@pytest.mark.parametrize("seed", range(20))
def test_lp_matches_highs(seed):
    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 6))
    mu = rng.standard_normal((20, k))
    delta = rng.standard_normal(20)
    alpha = horizon_weights(20)
    c = lp_cost(mu, delta, alpha)
    res = linprog(c, A_eq=np.ones((1, k)), b_eq=[1.0], bounds=[(0, None)] * k, method="highs")
    assert res.success
    eta = lp_weights(mu, delta, alpha)
    assert c @ eta == pytest.approx(res.fun, rel=1e-12)
    np.testing.assert_allclose(eta, res.x, atol=1e-9)  # unique vertex for random data
    assert np.count_nonzero(eta) == 1


def test_lp_tie_rule_picks_first_model():
    mu = np.array([[1.0, 1.0, 2.0]] * 5)
    eta = lp_weights(mu, np.zeros(5), horizon_weights(5))
    np.testing.assert_array_equal(eta, [1.0, 0.0, 0.0])


@pytest.mark.parametrize("solver", ["exact", "osqp"])
@pytest.mark.parametrize("seed", range(10))
def test_qp_matches_fine_grid_on_the_simplex(seed, solver):
    rng = np.random.default_rng(100 + seed)
    truth = rng.standard_normal(20)
    # Three predictors with different biases/noise: the optimum is often interior.
    mu = truth[:, None] + rng.normal([0.5, -0.4, 0.1], [0.3, 0.3, 0.6], size=(20, 3))
    alpha = horizon_weights(20)

    def cost(eta):
        return alpha @ (mu @ eta - truth) ** 2

    solve = qp_weights if solver == "exact" else OSQPSimplexLeastSquares(3)
    eta = solve(mu, truth, alpha)
    assert eta.sum() == pytest.approx(1.0) and np.all(eta >= 0)
    grid = np.linspace(0.0, 1.0, 401)
    e1, e2 = np.meshgrid(grid, grid)
    inside = e1 + e2 <= 1.0
    pts = np.stack([e1[inside], e2[inside], 1.0 - e1[inside] - e2[inside]], axis=1)
    grid_costs = (mu @ pts.T - truth[:, None]) ** 2
    best_grid = float(np.min(alpha @ grid_costs))
    assert cost(eta) <= best_grid + 1e-12  # no grid point beats it
    assert cost(eta) >= best_grid - 1e-3 * abs(best_grid)  # and it is where the grid says
    # The convex combination is never worse than the LP's vertex.
    assert cost(eta) <= cost(lp_weights(mu, truth, alpha)) + 1e-12


def test_empty_history_gives_uniform_weights_and_bad_input_raises():
    np.testing.assert_allclose(lp_weights(np.zeros((0, 3)), np.zeros(0), np.zeros(0)), 1 / 3)
    np.testing.assert_allclose(qp_weights(np.zeros((0, 3)), np.zeros(0), np.zeros(0)), 1 / 3)
    with pytest.raises(ValueError, match="mu must be"):
        lp_weights(np.zeros((5, 3)), np.zeros(4), np.ones(5))
    with pytest.raises(ValueError, match="finite"):
        qp_weights(np.full((5, 3), np.nan), np.zeros(5), np.ones(5))
