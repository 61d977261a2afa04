"""Dense GP (eqs. (18), (19)) and SE-ARD marginal likelihood (eq. (17)) against independent truth.

scikit-learn's ``GaussianProcessRegressor`` with ``ConstantKernel(sf^2) * RBF(l)`` (fixed) and
``alpha = sn^2`` is the reference posterior; ``numpy.linalg.cholesky`` is the reference
factor; central finite differences check the analytic NLL gradient.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel

from controllers.gp.dense import JITTER, DenseGP, chol_update
from controllers.gp.kernels import (
    SEHyper,
    fit_hyperparameters,
    neg_log_marginal_likelihood,
    se_ard,
)

TOL = 1e-8


def _hyper(rng: np.random.Generator, dim: int, noise: float = 0.1) -> SEHyper:
    return SEHyper(rng.uniform(0.6, 2.0, dim), float(rng.uniform(0.8, 1.5)), noise)


def _sklearn(
    hyper: SEHyper, a: np.ndarray, y: np.ndarray, alpha: float | None = None
) -> GaussianProcessRegressor:
    kernel = ConstantKernel(hyper.signal_std**2, constant_value_bounds="fixed") * RBF(
        hyper.lengthscales, length_scale_bounds="fixed"
    )
    gpr = GaussianProcessRegressor(
        kernel=kernel,
        alpha=hyper.noise_std**2 if alpha is None else alpha,
        optimizer=None,
        normalize_y=False,
    )
    return gpr.fit(a, y)


def _assert_matches_sklearn(gp: DenseGP, a: np.ndarray, y: np.ndarray, a_star: np.ndarray) -> None:
    mean, var = gp.predict(a_star)
    ref_mean, ref_std = _sklearn(gp.hyper, a, y).predict(a_star, return_std=True)
    assert mean.shape == var.shape == (a_star.shape[0],)
    np.testing.assert_allclose(mean, ref_mean, rtol=0, atol=TOL)
    np.testing.assert_allclose(var, ref_std**2, rtol=0, atol=TOL)
    np.testing.assert_allclose(np.sqrt(var), ref_std, rtol=0, atol=TOL)


def _k_y(gp: DenseGP) -> np.ndarray:
    a = gp.inputs
    return se_ard(a, a, gp.hyper) + (gp.hyper.noise_std**2 + gp.jitter) * np.eye(gp.n)


def test_fit_matches_sklearn() -> None:
    rng = np.random.default_rng(0)
    dim = 4
    hyper = _hyper(rng, dim)
    a, y = rng.normal(size=(40, dim)), rng.normal(size=40)
    gp = DenseGP(hyper, window=5)
    gp.fit(a, y)
    assert (gp.n, gp.n1, gp.n2) == (40, 40, 0)
    a_star = np.vstack([rng.normal(size=(20, dim)), a[:5]])  # far and at training points
    _assert_matches_sklearn(gp, a, y, a_star)
    np.testing.assert_allclose(gp.alpha, np.linalg.solve(_k_y(gp), y), rtol=0, atol=TOL)


def test_sliding_window_matches_sklearn() -> None:
    rng = np.random.default_rng(1)
    dim, n1, window = 6, 30, 7
    hyper = _hyper(rng, dim, noise=0.2)
    a1, y1 = rng.normal(size=(n1, dim)), rng.normal(size=n1)
    gp = DenseGP(hyper, window=window)
    gp.fit(a1, y1)
    d2: deque[tuple[np.ndarray, float]] = deque(maxlen=window)  # independent FIFO
    a_star = rng.normal(size=(15, dim))
    for step in range(4 * window + 3):  # slides past capacity several times
        a_new, y_new = rng.normal(size=dim), float(rng.normal())
        gp.add(a_new, y_new)
        d2.append((a_new, y_new))
        a_ref = np.vstack([a1] + [p[0] for p in d2])
        y_ref = np.concatenate([y1, [p[1] for p in d2]])
        assert gp.n == n1 + min(step + 1, window) and gp.n1 == n1
        np.testing.assert_array_equal(gp.inputs, a_ref)
        np.testing.assert_array_equal(gp.targets, y_ref)
        if step % 3 == 0 or step >= 3 * window:
            _assert_matches_sklearn(gp, a_ref, y_ref, a_star)
    assert gp.refactorisations == 0


def test_pure_window_without_fit_and_prior() -> None:
    rng = np.random.default_rng(2)
    hyper = _hyper(rng, 3)
    gp = DenseGP(hyper, window=4)
    mean, var = gp.predict(np.zeros(3))
    assert gp.n == 0 and mean.shape == (1,)
    np.testing.assert_array_equal(mean, [0.0])
    np.testing.assert_allclose(var, [hyper.signal_std**2])
    points = [(rng.normal(size=3), float(rng.normal())) for _ in range(9)]
    for a_new, y_new in points:
        gp.add(a_new[None, :], y_new)  # (1, d) accepted too
    a_ref = np.array([p[0] for p in points[-4:]])
    y_ref = np.array([p[1] for p in points[-4:]])
    _assert_matches_sklearn(gp, a_ref, y_ref, rng.normal(size=(6, 3)))


def test_incremental_cholesky_after_200_adds() -> None:
    rng = np.random.default_rng(3)
    dim = 6
    hyper = _hyper(rng, dim)
    gp = DenseGP(hyper, window=10)
    gp.fit(rng.normal(size=(100, dim)), rng.normal(size=100))
    for _ in range(200):
        gp.add(rng.normal(size=dim), float(rng.normal()))
    assert gp.n == 110 and gp.refactorisations == 0  # only incremental updates were used
    k_y = _k_y(gp)
    np.testing.assert_allclose(gp.cholesky, np.linalg.cholesky(k_y), rtol=0, atol=TOL)
    np.testing.assert_allclose(gp.alpha, np.linalg.solve(k_y, gp.targets), rtol=0, atol=TOL)


def test_chol_update_rank_one_and_rotated_rhs() -> None:
    rng = np.random.default_rng(4)
    m = 12
    b = rng.normal(size=(m, m))
    lower = np.linalg.cholesky(b @ b.T + m * np.eye(m))
    x, z, zeta = rng.normal(size=m), rng.normal(size=m), 0.7
    new, x_work, z_new = lower.copy(), x.copy(), z.copy()
    chol_update(new, x_work, z_new, zeta)
    np.testing.assert_allclose(new @ new.T, lower @ lower.T + np.outer(x, x), atol=1e-12)
    np.testing.assert_array_equal(np.triu(new, 1), 0.0)
    assert np.all(np.diag(new) > 0)
    np.testing.assert_allclose(new @ z_new, lower @ z + x * zeta, atol=1e-12)


def test_fit_resets_window_and_fallback_refactorisation(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(5)
    dim = 3
    hyper = _hyper(rng, dim)
    gp = DenseGP(hyper, window=3)
    a1, y1 = rng.normal(size=(10, dim)), rng.normal(size=10)
    gp.fit(a1, y1)
    for _ in range(5):
        gp.add(rng.normal(size=dim), float(rng.normal()))
    # a failed incremental update (simulated) -> refactorise from scratch and continue
    original = gp._append

    def broken(a: np.ndarray, y: float) -> bool:
        original(a, y)
        return False

    monkeypatch.setattr(gp, "_append", broken)
    gp.add(rng.normal(size=dim), float(rng.normal()))
    monkeypatch.undo()
    assert gp.refactorisations == 1 and gp.n == 13
    np.testing.assert_allclose(gp.cholesky, np.linalg.cholesky(_k_y(gp)), rtol=0, atol=TOL)
    _assert_matches_sklearn(gp, gp.inputs, gp.targets, rng.normal(size=(5, dim)))
    gp.add(rng.normal(size=dim), float(rng.normal()))  # incremental again afterwards
    _assert_matches_sklearn(gp, gp.inputs, gp.targets, rng.normal(size=(5, dim)))
    gp.fit(a1, y1)
    assert (gp.n, gp.n2) == (10, 0)
    _assert_matches_sklearn(gp, a1, y1, rng.normal(size=(5, dim)))


def test_non_pd_factorisation_raises_jitter_and_continues() -> None:
    # exact duplicates, no noise, sf^2 = 1e6: K_y = 1e6 * ones + 1e-10 I is not numerically
    # PD, so the factorisation must raise the jitter (x10 steps) and the GP must keep working
    hyper = SEHyper(np.ones(2), 1e3, 0.0)
    gp = DenseGP(hyper, window=6)
    gp.fit(np.zeros((20, 2)), np.ones(20))
    assert gp.jitter > JITTER
    for _ in range(15):
        gp.add(np.zeros(2), 1.0)
    assert gp.n == 26
    mean, var = gp.predict(np.zeros((3, 2)))
    np.testing.assert_allclose(mean, 1.0, atol=1e-6)
    np.testing.assert_allclose(var, 0.0, atol=1e-6)
    chol = gp.cholesky
    assert np.all(np.isfinite(chol)) and np.all(np.diag(chol) > 0)
    np.testing.assert_allclose(chol @ chol.T, _k_y(gp), rtol=0, atol=1e-12 * hyper.signal_std**2)


def test_nll_gradient_matches_finite_differences() -> None:
    rng = np.random.default_rng(7)
    n, dim = 30, 3
    a, y = rng.normal(size=(n, dim)), rng.normal(size=n)
    theta = np.concatenate([np.log(rng.uniform(0.5, 2.0, dim)), [0.2, np.log(0.3)]])
    _, grad = neg_log_marginal_likelihood(theta, a, y)
    h = 1e-5
    fd = np.empty_like(theta)
    for j in range(theta.size):
        e = np.zeros_like(theta)
        e[j] = h
        fd[j] = (
            neg_log_marginal_likelihood(theta + e, a, y)[0]
            - neg_log_marginal_likelihood(theta - e, a, y)[0]
        ) / (2 * h)
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-8)


def test_fit_hyperparameters_lowers_nll_and_matches_sklearn_lml() -> None:
    rng = np.random.default_rng(8)
    n, dim = 40, 2
    a = rng.uniform(-2.0, 2.0, size=(n, dim))
    y = np.sin(2.0 * a[:, 0]) + 0.3 * a[:, 1] ** 2 + 0.05 * rng.normal(size=n)
    start = SEHyper.default(dim)
    best = fit_hyperparameters(a, y, initial=start, maxiter=50)
    nll_start = neg_log_marginal_likelihood(start.theta, a, y)[0]
    nll_best = neg_log_marginal_likelihood(best.theta, a, y)[0]
    assert nll_best < nll_start
    # sklearn returns +log p(y | a); kernels.py adds the same 1e-10 jitter to sn^2
    for hyper, nll in ((best, nll_best), (start, nll_start)):
        lml = _sklearn(
            hyper, a, y, alpha=hyper.noise_std**2 + JITTER
        ).log_marginal_likelihood_value_
        np.testing.assert_allclose(-lml, nll, rtol=1e-9)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda gp: gp.fit(np.zeros((5, 2)), np.zeros(5)), "a"),
        (lambda gp: gp.fit(np.zeros(3), np.zeros(3)), "a"),
        (lambda gp: gp.fit(np.full((5, 3), np.nan), np.zeros(5)), "a"),
        (lambda gp: gp.fit(np.zeros((5, 3)), np.zeros(4)), "y"),
        (lambda gp: gp.fit(np.zeros((5, 3)), np.array([0, 0, np.inf, 0, 0])), "y"),
        (lambda gp: gp.add(np.zeros(4), 0.0), "a"),
        (lambda gp: gp.add(np.zeros((2, 3)), 0.0), "a"),
        (lambda gp: gp.add(np.array([0.0, np.nan, 0.0]), 0.0), "a"),
        (lambda gp: gp.add(np.zeros(3), float("nan")), "y"),
        (lambda gp: gp.add(np.zeros(3), np.zeros(2)), "y"),
        (lambda gp: gp.predict(np.zeros((4, 2))), "a_star"),
        (lambda gp: gp.predict(np.array([[np.nan, 0.0, 0.0]])), "a_star"),
        (lambda _gp: DenseGP(SEHyper(np.ones(3), 1.0, 0.1), window=0), "window"),
        (lambda _gp: DenseGP(SEHyper(np.array([1.0, -1.0]), 1.0, 0.1)), "hyper.lengthscales"),
        (lambda _gp: DenseGP(SEHyper(np.ones(2), float("nan"), 0.1)), "hyper.signal_std"),
    ],
)
def test_bad_input_raises_value_error_naming_argument(call, name: str) -> None:
    gp = DenseGP(SEHyper(np.ones(3), 1.0, 0.1), window=4)
    gp.fit(np.zeros((2, 3)) + np.arange(2)[:, None], np.zeros(2))
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        call(gp)
    assert gp.n == 2  # state untouched by the rejected call
