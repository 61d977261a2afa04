"""The authors' two GP code states (issue #36, ``controllers.authors.CODE_STATES``): each
setting against what the commit's files say, read off by hand (report of the GP node at
c9ee287 and 916ee98: ``gp_regression/launch/common_params.xml:16,18``,
``CMakeLists.txt:62``, ``gp_initial_*.dat`` row counts 78 / 88)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import authors
from controllers.estimators import GPEstimator
from controllers.gp.asgp import ForgettingSparseGP
from controllers.gp.dense import DenseGP
from controllers.gp.kernels import SEHyper
from controllers.registry import make_method


def _gp(method: str, state: str | None) -> GPEstimator:
    spec = (
        {"switches": ["gp-data"]}
        if state is None
        else {"switches": ["gp-data"], "code_state": state}
    )
    est = make_method(method, authors=spec).estimator
    assert isinstance(est, GPEstimator)
    return est


def _regressor(est: GPEstimator):
    return est.make_regressor(SEHyper(np.ones(3), 1.0, 0.1))


def test_c9ee287_is_an_exact_gp_on_78_plus_5_samples() -> None:
    for method in ("gp-mpc", "lambda-1.0"):
        est = _gp(method, "c9ee287")
        reg = _regressor(est)
        assert isinstance(reg, DenseGP) and reg.window == 5
        assert est.d1_rate == 8.0  # rec_rate_factor 0.8 x ros_loop_rate 10 Hz
        assert 10.0 * est.d1_rate - 2 == 78  # the stored file's rows: 10 s, first 2 skipped


def test_916ee98_is_the_sparse_library_on_88_plus_10() -> None:
    for method in ("gp-mpc", "lambda-1.0", "lambda-0.6"):
        est = _gp(method, "916ee98")
        reg = _regressor(est)
        assert isinstance(reg, ForgettingSparseGP) and reg.window == 10
        assert reg.sigma == pytest.approx(0.1)  # libgp_sparse/src/gp.cc:177
        assert est.d1_rate == 9.0 and 10.0 * est.d1_rate - 2 == 88
    # without a code state, gp-mpc stays the dense GP of the committed pipeline
    assert isinstance(_regressor(_gp("gp-mpc", None)), DenseGP)


def test_dense_state_refuses_what_it_never_ran() -> None:
    for method in ("lambda-0.8", "df-gp", "df-gp-qp"):
        with pytest.raises(ValueError, match="lambda = 1"):
            make_method(method, authors={"switches": "all", "code_state": "c9ee287"})
    with pytest.raises(ValueError, match="code_state must be one of"):
        authors.resolve({"switches": "all", "code_state": "HEAD"})


def test_fast_agp_is_separate_code() -> None:
    est = _gp("fast-agp", "c9ee287")
    assert est.d1_rate == authors.GP_D1_RATE  # gp-data's rate, not the node's state


def test_nominal_noise_floor_and_its_override() -> None:
    """The floor's arithmetic from the two committed std (module constant's comment)."""
    want = (np.sqrt(0.330**2 - 0.270**2) / 0.857, np.sqrt(0.284**2 - 0.259**2) / 0.857)
    assert np.allclose(authors.NOMINAL_DELTA_NOISE, want, atol=2e-3)
    assert authors.nominal_noise({"switches": "all", "nominal_noise_N": [0.3, 0.26]}) == (0.3, 0.26)
    for bad in ([0.3], [-1, 0], "0.3", [True, 0.1]):
        with pytest.raises(ValueError, match="nominal_noise_N"):
            authors.resolve({"switches": "all", "nominal_noise_N": bad})
    assert "nominal-noise" not in authors.resolve("all")  # a candidate: named, never implied


def test_nominal_noise_has_its_std_and_follows_the_episode_seed() -> None:
    from tests.test_flown import _controller, _info

    def draws(spec, seed, n=4000):
        ctrl = _controller(spec, seed=seed)
        out = []
        for k in range(1, n + 1):
            ctrl.estimate(_info(0.02 * k))
            out.append(ctrl._measurement.disturbance[:2].copy())
        return np.array(out)

    a, again = draws(["nominal-noise"], 3), draws(["nominal-noise"], 3)
    np.testing.assert_array_equal(a, again)
    np.testing.assert_allclose(a.std(axis=0), [0.220, 0.135], rtol=0.05)
    table = {"switches": ["nominal-noise"], "nominal_noise_N": [0.5, 0.0]}
    np.testing.assert_allclose(draws(table, 3).std(axis=0), [0.5, 0.0], rtol=0.05, atol=1e-12)


def test_gp_hyper_uses_the_stored_line_instead_of_a_fit() -> None:
    """Line 10 of gp_initial_x.dat at 916ee98, read by hand: log l_1 = 1.003758351, log sn =
    -3.013819324 (l_1 = 2.729, sn = 0.0491)."""
    est = _gp("lambda-1.0", None)
    assert est.hyper == {}
    est = make_method("lambda-1.0", authors=["features", "gp-data", "gp-hyper"]).estimator
    assert est.hyper[0].lengthscales[0] == pytest.approx(2.729, abs=1e-3)
    assert est.hyper[0].noise_std == pytest.approx(0.0491, abs=1e-4)
    c9 = make_method(
        "gp-mpc", authors={"switches": ["features", "gp-data", "gp-hyper"], "code_state": "c9ee287"}
    ).estimator
    assert c9.hyper[1].lengthscales[1] == pytest.approx(np.exp(-0.1529949785))

    seen: list[SEHyper] = []

    def capture(h: SEHyper) -> DenseGP:
        seen.append(h)
        return DenseGP(h, window=5)

    given = {0: SEHyper(np.full(3, 7.0), 2.0, 0.3)}
    gp = GPEstimator(capture, "probe", axes=(0,), d1_duration=0.5, d1_stride=1, hyper=given)
    from auv_gym.params import TABLE_I
    from controllers.measurement import Measurement

    gp.reset(TABLE_I, 0.05)
    rng = np.random.default_rng(0)
    for k in range(1, 20):
        gp.update(
            Measurement(
                time=0.05 * k,
                age=0,
                state=rng.normal(size=8),
                applied=rng.normal(size=4),
                disturbance=rng.normal(size=4),
                acceleration=np.zeros(4),
                interval_ended=True,
            )
        )
    assert seen and seen[0] is given[0]  # not refitted
