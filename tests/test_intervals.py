"""Small-sample intervals and Welch power against textbook values and reference libraries."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from benchmarks.report.intervals import (
    compare,
    detectable_difference,
    permutation_interval,
    runs_needed,
    welch_interval,
    welch_power,
)

A = np.array([0.0345, 0.0593, 0.0496, 0.0220])
B = np.array([0.0385, 0.0433, 0.0315, 0.0469, 0.0280, 0.0465, 0.0399, 0.0461, 0.0485])


def test_welch_interval_against_the_formula():
    va, vb = A.var(ddof=1) / A.size, B.var(ddof=1) / B.size
    df = (va + vb) ** 2 / (va**2 / (A.size - 1) + vb**2 / (B.size - 1))
    half = stats.t.ppf(0.975, df) * math.sqrt(va + vb)
    lo, hi = welch_interval(A, B)
    d = B.mean() - A.mean()
    assert lo == pytest.approx(d - half) and hi == pytest.approx(d + half)


def _scipy_p(a, b):
    # scipy's exact two-sided permutation test of the difference of means (independent code)
    res = stats.permutation_test(
        (b, a),
        lambda x, y: np.mean(x) - np.mean(y),
        permutation_type="independent",
        n_resamples=np.inf,
        alternative="two-sided",
    )
    return res.pvalue


def test_permutation_interval_inverts_scipys_exact_test():
    lo, hi = permutation_interval(A, B)
    eps = 1e-4 * np.ptp(np.concatenate([A, B]))
    # just inside each bound scipy's exact test does not reject at 5 %; just outside it does
    assert _scipy_p(A, B - (lo + eps)) > 0.05 and _scipy_p(A, B - (hi - eps)) > 0.05
    assert _scipy_p(A, B - (lo - eps)) <= 0.05 and _scipy_p(A, B - (hi + eps)) <= 0.05


def test_permutation_interval_of_tiny_groups_is_unbounded():
    # 3 + 3 values: 20 splits, the most extreme two-sided p is 2/20 = 0.1 > 0.05
    assert permutation_interval([1.0, 2.0, 3.0], [7.0, 8.0, 9.0]) == (-math.inf, math.inf)


def test_permutation_interval_approaches_the_t_interval_for_normal_data():
    rng = np.random.default_rng(3)
    a, b = rng.normal(0.0, 1.0, 30), rng.normal(0.5, 1.0, 30)
    lo, hi = permutation_interval(a, b)  # Monte-Carlo splits (C(60, 30) is huge)
    t_lo, t_hi = welch_interval(a, b)
    assert lo == pytest.approx(t_lo, abs=0.08) and hi == pytest.approx(t_hi, abs=0.08)


@pytest.mark.parametrize(("d", "n"), [(0.5, 64), (0.8, 26)])
def test_runs_needed_matches_cohens_table(d, n):
    # Cohen (1988), Table 2.4.1: two-sided alpha 0.05, power 0.80, equal sd -> n per group
    assert runs_needed(d, 1.0, 1.0) == (n, n)


def test_power_at_the_detectable_difference_is_the_asked_power():
    d = detectable_difference(0.0164, 0.0075, 4, 11)
    assert welch_power(d, 0.0164, 0.0075, 4, 11) == pytest.approx(0.8, abs=1e-6)
    assert welch_power(0.0, 1.0, 1.0, 10, 10) == pytest.approx(0.05, abs=1e-9)  # the size


def test_compare_holds_every_interval_around_the_difference():
    c = compare(A, B)
    assert c.diff == pytest.approx(B.mean() - A.mean())
    for lo, hi in (c.welch, c.permutation, c.bootstrap):
        assert lo < c.diff < hi
    assert c.p == pytest.approx(stats.ttest_ind(B, A, equal_var=False).pvalue)


def test_bad_groups_are_named():
    with pytest.raises(ValueError, match="at least 2"):
        compare([1.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="finite"):
        compare([1.0, np.nan], [1.0, 2.0])
    with pytest.raises(ValueError, match="cannot be detected"):
        runs_needed(0.0, 1.0, 1.0)


def test_paired_permutation_interval_inverts_scipys_sign_flip_test():
    from benchmarks.report.intervals import paired_permutation_interval

    d = np.array([0.012, 0.018, -0.004, 0.025, 0.009, 0.015, 0.021, 0.003, 0.011, 0.017])

    def p(c):
        res = stats.permutation_test(
            (d - c,), np.mean, permutation_type="samples", n_resamples=np.inf
        )
        return res.pvalue

    lo, hi = paired_permutation_interval(d)
    eps = 1e-6
    assert p(lo + eps) > 0.05 and p(hi - eps) > 0.05
    assert p(lo - eps) <= 0.05 and p(hi + eps) <= 0.05
    assert lo < d.mean() < hi


def test_power_command(capsys):
    from benchmarks.cli import main

    assert main(["power", "--sd", "1", "1", "--diff", "0.8"]) == 0
    assert capsys.readouterr().out.rstrip().endswith(": 26 and 26")  # Cohen's table
    assert main(["power", "--sd", "1", "1"]) == 2  # neither --diff nor --n
    assert main(["power", "--sd", "1", "1", "--diff", "0.5", "--power", "1.5"]) == 2
