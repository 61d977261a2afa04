"""ForgettingSparseGP (ASGP, eqs. (20)-(23)) against batch formulas written out here.

The reference recomputes everything from the window it fed in (D^1 then the last ``window``
adds, oldest first), with an explicit ``Lambda = diag(lambda^(n-1), ..., lambda^0)``
(eq. (22)) and its own kernel (eq. (16), written with explicit differences), so none of the
module's bookkeeping is trusted.
"""

from __future__ import annotations

import numpy as np
import pytest

from controllers.gp.asgp import ForgettingSparseGP
from controllers.gp.kernels import SEHyper

DIM = 6
SIGMA = 0.1
JITTER = 1e-8  # documented: K_ss + 1e-8 sf^2 I


def kernel(a: np.ndarray, b: np.ndarray, hyper: SEHyper) -> np.ndarray:
    """eq. (16) by explicit differences (independent of the module's kernel code)."""
    diff = (np.atleast_2d(a)[:, None, :] - np.atleast_2d(b)[None, :, :]) / hyper.lengthscales
    return hyper.signal_std**2 * np.exp(-0.5 * np.sum(diff**2, axis=-1))


def lambda_matrix(lam: float, n: int) -> np.ndarray:
    """eq. (22): diag(lam^(n-1), ..., lam^0), oldest point first."""
    return np.diag([lam ** (n - 1 - i) for i in range(n)])


def batch_asgp(
    s: np.ndarray,
    a: np.ndarray,
    y: np.ndarray,
    lam: float,
    a_star: np.ndarray,
    hyper: SEHyper,
    jitter: float = JITTER,
) -> dict[str, np.ndarray | float]:
    """eqs. (20)-(23) verbatim for one lambda and one test point."""
    sf2 = hyper.signal_std**2
    k_ss = kernel(s, s, hyper) + jitter * sf2 * np.eye(len(s))
    k_sa = kernel(s, a, hyper)
    lam_mat = lambda_matrix(lam, len(a))
    s_acc = k_sa @ lam_mat @ k_sa.T
    w_acc = k_sa @ lam_mat @ y
    b = np.linalg.inv(k_ss + s_acc / SIGMA**2)  # eq. (23)
    k_s = kernel(s, a_star, hyper)[:, 0]
    mu = k_s @ b @ w_acc / SIGMA**2  # eq. (20)
    var = sf2 + k_s @ (b - np.linalg.inv(k_ss)) @ k_s  # eq. (21)
    return {"S": s_acc, "w": w_acc, "mu": float(mu), "var": float(var)}


def assert_rel(actual: np.ndarray, expected: np.ndarray, tol: float = 1e-8) -> None:
    """Max-norm relative error (entries may be tiny after forgetting)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    scale = max(float(np.max(np.abs(expected))), 1e-300)
    err = float(np.max(np.abs(actual - expected))) / scale
    assert err <= tol, f"relative error {err:.3e} > {tol:.1e}"


def target(a: np.ndarray) -> np.ndarray:
    return np.sin(np.atleast_2d(a) @ np.linspace(0.3, 1.0, DIM))


@pytest.fixture
def hyper() -> SEHyper:
    return SEHyper(np.full(DIM, 1.5), 1.3, 0.2)


def check_against_batch(
    gp: ForgettingSparseGP,
    lams: tuple[float, ...],
    a: np.ndarray,
    y: np.ndarray,
    tests: np.ndarray,
    hyper: SEHyper,
    s: np.ndarray | None = None,
) -> None:
    s = gp.inducing_points if s is None else s
    for a_star in tests:
        mean, var = gp.predict(a_star)
        for j, lam in enumerate(lams):
            ref = batch_asgp(s, a, y, lam, a_star, hyper)
            assert_rel(mean[j], ref["mu"])
            floor = 1e-4 * hyper.signal_std**2  # relative 1e-8 down to var = 1e-4 sf^2
            assert abs(var[j] - ref["var"]) <= 1e-8 * max(abs(ref["var"]), floor)
    for j, lam in enumerate(lams):
        ref = batch_asgp(s, a, y, lam, tests[0], hyper)
        assert_rel(gp.S[j], ref["S"])
        assert_rel(gp.w[j], ref["w"])


@pytest.mark.parametrize("lams", [(1.0, 0.8, 0.6), (1.0,), (0.8,), (0.6,)])
def test_recursive_equals_batch(hyper: SEHyper, lams: tuple[float, ...]) -> None:
    rng = np.random.default_rng(0)
    x1 = rng.normal(size=(100, DIM))
    y1 = target(x1) + 0.05 * rng.normal(size=100)
    gp = ForgettingSparseGP(hyper, lambdas=lams, sigma=SIGMA, window=10, num_inducing=30)
    gp.fit(x1, y1)
    assert gp.inducing_points.shape == (30, DIM)
    x_new = rng.normal(size=(1000, DIM))
    y_new = target(x_new) + 0.05 * rng.normal(size=1000)
    tests = rng.normal(size=(4, DIM))
    checkpoints = {0, 1, 4, 10, 11, 23, 1000}
    for t in range(1001):
        if t in checkpoints:
            lo = max(0, t - 10)
            a = np.vstack([x1, x_new[lo:t]])
            y = np.concatenate([y1, y_new[lo:t]])
            np.testing.assert_array_equal(gp.training_inputs, a)
            np.testing.assert_allclose(
                gp.weights, [np.diag(lambda_matrix(lam, len(a))) for lam in lams], rtol=1e-14
            )
            check_against_batch(gp, lams, a, y, tests, hyper)
        if t < 1000:
            gp.add(x_new[t], y_new[t])


def test_joint_equals_separate(hyper: SEHyper) -> None:
    rng = np.random.default_rng(1)
    x1, x_new = rng.normal(size=(100, DIM)), rng.normal(size=(200, DIM))
    lams = (1.0, 0.8, 0.6)
    joint = ForgettingSparseGP(hyper, lambdas=lams, window=10)
    single = [ForgettingSparseGP(hyper, lambdas=(lam,), window=10) for lam in lams]
    for gp in (joint, *single):
        gp.fit(x1, target(x1))
        for x in x_new:
            gp.add(x, float(target(x)[0]))
    a_star = rng.normal(size=DIM)
    mean, var = joint.predict(a_star)
    for j, gp in enumerate(single):
        np.testing.assert_array_equal(gp.inducing_points, joint.inducing_points)
        m1, v1 = gp.predict(a_star)
        assert_rel(m1[0], mean[j], 1e-12)
        assert_rel(v1[0], var[j], 1e-12)
        assert_rel(gp.S[0], joint.S[j], 1e-12)


def test_inputs_lambda_one_is_dense_gp(hyper: SEHyper) -> None:
    rng = np.random.default_rng(2)
    x1 = rng.normal(size=(60, DIM))
    x_new = rng.normal(size=(25, DIM))
    gp = ForgettingSparseGP(hyper, lambdas=(1.0,), sigma=SIGMA, window=10, inducing="inputs")
    gp.fit(x1, target(x1))
    for step in range(len(x_new) + 1):
        if step:
            gp.add(x_new[step - 1], float(target(x_new[step - 1])[0]) + 0.3)
        if step not in (0, 3, 10, 25):
            continue
        a = np.vstack([x1, x_new[max(0, step - 10) : step]])
        y = np.concatenate([target(x1), target(x_new[max(0, step - 10) : step]) + 0.3])
        np.testing.assert_array_equal(gp.inducing_points, a)
        k_y = kernel(a, a, hyper) + SIGMA**2 * np.eye(len(a))
        for a_star in rng.normal(size=(3, DIM)):
            k_star = kernel(a, a_star, hyper)[:, 0]
            mu = k_star @ np.linalg.solve(k_y, y)
            var = hyper.signal_std**2 - k_star @ np.linalg.solve(k_y, k_star)
            mean, variance = gp.predict(a_star)
            assert_rel(mean[0], mu)
            assert_rel(variance[0], var)


def test_inputs_forgetting_equals_eqs_20_23(hyper: SEHyper) -> None:
    rng = np.random.default_rng(3)
    x1, x_new = rng.normal(size=(30, DIM)), rng.normal(size=(17, DIM))
    lams = (0.9, 0.6)
    gp = ForgettingSparseGP(hyper, lambdas=lams, window=10, inducing="inputs")
    gp.fit(x1, target(x1))
    for x in x_new:
        gp.add(x, float(target(x)[0]) - 0.5)
    a = np.vstack([x1, x_new[-10:]])
    y = np.concatenate([target(x1), target(x_new[-10:]) - 0.5])
    assert np.linalg.cond(kernel(a, a, hyper)) < 1e4  # literal eq. (21) is then accurate
    for a_star in rng.normal(size=(3, DIM)):
        mean, var = gp.predict(a_star)
        for j, lam in enumerate(lams):
            ref = batch_asgp(a, a, y, lam, a_star, hyper, jitter=0.0)
            assert_rel(mean[j], ref["mu"], 1e-8)
            assert abs(var[j] - ref["var"]) <= 1e-8 * hyper.signal_std**2
            assert_rel(gp.S[j], ref["S"])
            assert_rel(gp.w[j], ref["w"])


def test_dynamic_inducing_rule_and_batch(hyper: SEHyper) -> None:
    rng = np.random.default_rng(4)
    x1 = 0.3 * rng.normal(size=(40, DIM))
    lams = (1.0, 0.8, 0.6)
    novelty, cap = 0.1, 24
    gp = ForgettingSparseGP(
        hyper, lambdas=lams, window=10, inducing="dynamic", num_inducing=cap, novelty=novelty
    )
    gp.fit(x1, target(x1))
    s0 = gp.inducing_points
    sf2 = hyper.signal_std**2

    def nystrom_residual(x, s):
        """k(x, x) - k_s^T K_ss^-1 k_s, computed here with a plain solve."""
        k_s = kernel(np.atleast_2d(x), s, hyper)
        kss = kernel(s, s, hyper) + 1e-8 * sf2 * np.eye(len(s))
        return sf2 - np.einsum("ij,ij->i", k_s, np.linalg.solve(kss, k_s.T).T)

    # fit: every D^1 input is represented at the novelty level (or the cap is reached)
    assert len(s0) == cap or np.all(nystrom_residual(x1, s0) <= novelty * sf2 + 1e-9)
    # an online path drifting away from D^1 forces insertions, then replacements
    path = np.cumsum(0.35 * rng.normal(size=(120, DIM)) + 0.05, axis=0)
    appended = replaced = 0
    for t, x in enumerate(path):
        s_before = gp.inducing_points
        y_t = float(target(x)[0])
        gp.add(x, y_t)
        lo = max(0, t + 1 - 10)
        a = np.vstack([x1, path[lo : t + 1]])
        y = np.concatenate([target(x1), target(path[lo : t + 1])])
        novel = nystrom_residual(x, s_before)[0] > novelty * sf2
        s_after = gp.inducing_points
        if not novel:
            np.testing.assert_array_equal(s_after, s_before)
        elif len(s_before) < cap:
            appended += 1
            np.testing.assert_array_equal(s_after, np.vstack([s_before, x]))
        else:
            replaced += 1
            k_sa = kernel(s_before, a, hyper)
            support = np.max(
                [np.diag(k_sa @ lambda_matrix(lam, len(a)) @ k_sa.T) for lam in lams], axis=0
            )
            expected = s_before.copy()
            expected[int(np.argmin(support))] = x
            np.testing.assert_array_equal(s_after, expected)
        check_against_batch(gp, lams, a, y, rng.normal(size=(2, DIM)) + x, hyper)
    assert appended > 0 and replaced > 5
    assert len(gp.inducing_points) == cap


def test_smaller_lambda_reacts_faster() -> None:
    hyper = SEHyper(np.full(DIM, 2.0), 1.0, 0.1)
    rng = np.random.default_rng(5)
    x1 = rng.normal(size=(100, DIM))
    gp = ForgettingSparseGP(hyper, lambdas=(1.0, 0.6), window=10)
    gp.fit(x1, np.zeros(100))
    for x in x1[:5] + 0.05 * rng.normal(size=(5, DIM)):
        gp.add(x, 1.0)
    mean, _ = gp.predict(x1[4])
    assert abs(mean[1] - 1.0) < abs(mean[0] - 1.0)
    assert mean[1] > 0.8 and mean[0] < 0.7


def test_prior_before_fit_and_add_needs_fit(hyper: SEHyper) -> None:
    gp = ForgettingSparseGP(hyper, lambdas=(1.0, 0.6))
    mean, var = gp.predict(np.zeros(DIM))
    np.testing.assert_array_equal(mean, [0.0, 0.0])
    np.testing.assert_allclose(var, hyper.signal_std**2)
    with pytest.raises(RuntimeError):
        gp.add(np.zeros(DIM), 0.0)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"lambdas": (1.0, 0.0)}, "lambdas"),
        ({"lambdas": (1.2,)}, "lambdas"),
        ({"lambdas": (-0.5,)}, "lambdas"),
        ({"lambdas": (float("nan"),)}, "lambdas"),
        ({"lambdas": ()}, "lambdas"),
        ({"sigma": 0.0}, "sigma"),
        ({"sigma": float("nan")}, "sigma"),
        ({"window": 0}, "window"),
        ({"inducing": "random"}, "inducing"),
        ({"num_inducing": 0}, "num_inducing"),
        ({"novelty": 1.0}, "novelty"),
    ],
)
def test_bad_constructor_arguments(hyper: SEHyper, kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        ForgettingSparseGP(hyper, **kwargs)


def test_bad_data_arguments(hyper: SEHyper) -> None:
    rng = np.random.default_rng(6)
    x1 = rng.normal(size=(20, DIM))
    gp = ForgettingSparseGP(hyper)
    with pytest.raises(ValueError, match="a must"):
        gp.fit(x1[:, :4], np.zeros(20))
    with pytest.raises(ValueError, match="a must"):
        gp.fit(x1[0], np.zeros(1))
    bad = x1.copy()
    bad[3, 2] = np.nan
    with pytest.raises(ValueError, match="a must"):
        gp.fit(bad, np.zeros(20))
    with pytest.raises(ValueError, match="y must"):
        gp.fit(x1, np.zeros(19))
    with pytest.raises(ValueError, match="y must"):
        gp.fit(x1, np.full(20, np.nan))
    gp.fit(x1, np.zeros(20))
    with pytest.raises(ValueError, match="a must"):
        gp.add(np.zeros(DIM + 1), 0.0)
    with pytest.raises(ValueError, match="a must"):
        gp.add(np.full(DIM, np.nan), 0.0)
    with pytest.raises(ValueError, match="y must"):
        gp.add(np.zeros(DIM), float("nan"))
    with pytest.raises(ValueError, match="y must"):
        gp.add(np.zeros(DIM), np.zeros(2))
    with pytest.raises(ValueError, match="a_star"):
        gp.predict(np.zeros((1, DIM)))
    with pytest.raises(ValueError, match="a_star"):
        gp.predict(np.full(DIM, np.inf))
    assert gp.n2 == 0  # rejected samples left no trace


def test_periodic_rebuild_and_refit(hyper: SEHyper, monkeypatch: pytest.MonkeyPatch) -> None:
    import controllers.gp.asgp as asgp

    rng = np.random.default_rng(7)
    x1, x_new = rng.normal(size=(50, DIM)), rng.normal(size=(57, DIM))
    lams = (1.0, 0.7)
    monkeypatch.setattr(asgp, "REBUILD_EVERY", 7)
    gp = ForgettingSparseGP(hyper, lambdas=lams, window=10, num_inducing=20)
    gp.fit(x1, target(x1))
    for x in x_new:
        gp.add(x, float(target(x)[0]))
    a = np.vstack([x1, x_new[-10:]])
    y = np.concatenate([target(x1), target(x_new[-10:])])
    check_against_batch(gp, lams, a, y, rng.normal(size=(2, DIM)), hyper)
    # fit again: D^2 emptied, same state as a fresh object
    gp.fit(x1, target(x1))
    fresh = ForgettingSparseGP(hyper, lambdas=lams, window=10, num_inducing=20)
    fresh.fit(x1, target(x1))
    assert gp.n2 == 0 and gp.n == 50
    a_star = rng.normal(size=DIM)
    np.testing.assert_array_equal(gp.inducing_points, fresh.inducing_points)
    np.testing.assert_allclose(gp.predict(a_star), fresh.predict(a_star), rtol=1e-14)


def test_fixed_inducing_selection(hyper: SEHyper) -> None:
    rng = np.random.default_rng(8)
    x1 = rng.normal(size=(40, DIM))
    gp = ForgettingSparseGP(hyper, num_inducing=15)
    gp.fit(x1, target(x1))
    s = gp.inducing_points
    # a deterministic subset of distinct D^1 rows
    rows = [int(np.flatnonzero((x1 == p).all(axis=1))[0]) for p in s]
    assert len(set(rows)) == 15
    gp.fit(x1, target(x1))
    np.testing.assert_array_equal(gp.inducing_points, s)
    # farthest point: each chosen point is the least covered by the ones before it
    corr = kernel(x1, x1, hyper) / hyper.signal_std**2
    for t in range(1, 15):
        cover = corr[:, rows[:t]].max(axis=1)
        assert cover[rows[t]] == pytest.approx(cover.min(), abs=1e-12)
    # fewer D^1 points than num_inducing: all of them (duplicates dropped)
    small = np.vstack([x1[:5], x1[:2]])
    gp.fit(small, target(small))
    assert len(gp.inducing_points) == 5


def test_cholesky_falls_back_to_jitter_only_when_needed():
    """A positive semi-definite but singular matrix (a rank-1 Gram matrix, which dpotrf
    rejects) is factored with the smallest diagonal jitter that works, and the factor
    reproduces the matrix to that jitter; a well-conditioned matrix is factored exactly; an
    indefinite one still raises."""
    from scipy.linalg import cholesky

    from controllers.gp.asgp import _positive_definite_factor

    v = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    gram = np.outer(v, v)
    factor = _positive_definite_factor(gram)
    residual = np.abs(factor @ factor.T - gram).max()
    assert 0.0 < residual <= 1e-5 * np.mean(np.diag(gram)) * 1.01
    spd = np.array([[4.0, 1.0], [1.0, 3.0]])
    np.testing.assert_array_equal(_positive_definite_factor(spd), cholesky(spd, lower=True))
    with pytest.raises(np.linalg.LinAlgError):
        _positive_definite_factor(np.diag([1.0, -1.0]))
