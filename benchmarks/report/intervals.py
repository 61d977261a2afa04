"""Two-group comparisons for small samples: Welch, permutation and bootstrap intervals of a
difference of means side by side, and the power of Welch's test.

With fewer than about ten runs per group a percentile bootstrap interval is too narrow (it
resamples a handful of values and never sees a spread larger than theirs), so the studies
that compare few runs (the real pool runs, the replica against them) report all three:

- :func:`welch_interval`: Welch's t interval (unequal variances, Welch-Satterthwaite degrees
  of freedom), ``scipy.stats.ttest_ind(..., equal_var=False).confidence_interval``;
- :func:`permutation_interval`: the shifts ``d`` that a two-sided permutation test of
  ``mean(b - d) - mean(a)`` does not reject, by exact test inversion (over every split of
  the pooled values when there are at most :data:`EXACT_SPLITS`, else over a fixed
  Monte-Carlo set of splits);
- :func:`bootstrap_interval`: the percentile bootstrap of each group resampled alone;
- :func:`paired_permutation_interval`: for paired differences (seeds run under two
  settings), the exact sign-flip interval;
- :func:`welch_power`, :func:`runs_needed` and :func:`detectable_difference`: the power of
  the two-sided Welch test from the noncentral t distribution, the runs per group needed
  for a power, and the smallest difference a design detects with it.

Every difference is ``mean(b) - mean(a)``, in the unit of the values.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize, stats

__all__ = [
    "EXACT_SPLITS",
    "Comparison",
    "bootstrap_interval",
    "compare",
    "detectable_difference",
    "paired_intervals",
    "paired_permutation_interval",
    "permutation_interval",
    "runs_needed",
    "welch_interval",
    "welch_power",
]

#: Up to this many splits of the pooled values the permutation test is exact.
EXACT_SPLITS = 20_000
#: Monte-Carlo splits (fixed seed) beyond :data:`EXACT_SPLITS`.
RANDOM_SPLITS = 10_000
N_BOOT = 10_000


def _groups(a: ArrayLike, b: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    if a.size < 2 or b.size < 2:
        raise ValueError(f"each group needs at least 2 values, got {a.size} and {b.size}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("the values must be finite")
    return a, b


def welch_interval(a: ArrayLike, b: ArrayLike, confidence: float = 0.95) -> tuple[float, float]:
    """Welch's t interval of ``mean(b) - mean(a)``."""
    a, b = _groups(a, b)
    ci = stats.ttest_ind(b, a, equal_var=False).confidence_interval(confidence)
    return float(ci.low), float(ci.high)


def bootstrap_interval(
    a: ArrayLike, b: ArrayLike, confidence: float = 0.95, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap interval of ``mean(b) - mean(a)``, each group resampled alone
    (:data:`N_BOOT` draws, ``seed`` fixes them). Too narrow for small groups: report it
    beside :func:`welch_interval` and :func:`permutation_interval`, not alone."""
    a, b = _groups(a, b)
    rng = np.random.default_rng(seed)
    boots = rng.choice(b, size=(N_BOOT, b.size)).mean(axis=1) - rng.choice(
        a, size=(N_BOOT, a.size)
    ).mean(axis=1)
    tail = 50.0 * (1.0 - confidence)
    lo, hi = np.percentile(boots, [tail, 100.0 - tail])
    return float(lo), float(hi)


def _splits(n: int, n_b: int, seed: int) -> np.ndarray:
    """(splits, n) 0/1 matrix: which of the pooled values go to group b in each split."""
    if math.comb(n, n_b) <= EXACT_SPLITS:
        rows = np.zeros((math.comb(n, n_b), n))
        for i, chosen in enumerate(itertools.combinations(range(n), n_b)):
            rows[i, list(chosen)] = 1.0
        return rows
    rng = np.random.default_rng(seed)
    rows = np.zeros((RANDOM_SPLITS, n))
    for i in range(RANDOM_SPLITS):
        rows[i, rng.choice(n, n_b, replace=False)] = 1.0
    return rows


def permutation_interval(
    a: ArrayLike, b: ArrayLike, confidence: float = 0.95, seed: int = 0
) -> tuple[float, float]:
    """The hull of the shifts ``d`` for which the two-sided permutation test of equal means
    of ``a`` and ``b - d`` has p > 1 - confidence (test inversion). The two-sided p is
    twice the smaller one-sided p, as ``scipy.stats.permutation_test`` defines it.

    Exact, not searched: a split ``s`` of the pooled values ``(a, b - d)`` gives the mean
    difference ``c_s - d k_s`` (``k_s``: the share of ``b``'s values that ``s`` keeps in the
    b group, minus the share it moves), the observed one is ``c_0 - d``, so p(d) is a step
    function that changes only where ``c_s - d k_s = c_0 - d``. It is evaluated between
    every pair of those points. Unbounded (``-inf, inf``) when the groups are too small for
    any split to be that rare (3 + 3 values: 20 splits, smallest p 0.1)."""
    a, b = _groups(a, b)
    n_a, n_b = a.size, b.size
    g = _splits(n_a + n_b, n_b, seed)
    weights = g / n_b - (1.0 - g) / n_a  # split -> mean(b group) - mean(a group)
    c = weights @ np.concatenate([a, b])  # each split's difference at d = 0
    k = weights[:, n_a:].sum(axis=1)  # d's coefficient: diff_s(d) = c_s - d k_s
    c0 = b.mean() - a.mean()
    alpha = 1.0 - confidence
    with np.errstate(divide="ignore", invalid="ignore"):
        points = (c0 - c) / (1.0 - k)  # where split s ties the observed difference
    points = np.unique(points[np.isfinite(points)])
    gaps = np.diff(points)
    pad = gaps.max() if gaps.size else 1.0
    mids = np.concatenate([[points[0] - pad], points[:-1] + gaps / 2.0, [points[-1] + pad]])
    accepted = np.zeros(mids.size, dtype=bool)
    tol = 1e-12 * (1.0 + abs(c0))
    for chunk in np.array_split(np.arange(mids.size), max(1, mids.size * c.size // 4_000_000)):
        d = mids[chunk][:, None]
        gap = (c - d * k) - (c0 - d)  # each split's difference minus the observed one
        p = np.minimum(1.0, 2.0 * np.minimum((gap <= tol).mean(axis=1), (gap >= -tol).mean(axis=1)))
        accepted[chunk] = p > alpha
    inside = np.flatnonzero(accepted)
    lo = -math.inf if inside[0] == 0 else float(points[inside[0] - 1])
    hi = math.inf if inside[-1] == mids.size - 1 else float(points[inside[-1]])
    return lo, hi


def paired_permutation_interval(d: ArrayLike, confidence: float = 0.95) -> tuple[float, float]:
    """The hull of the shifts ``c`` for which the exact sign-flip test of ``mean(d - c) = 0``
    (every one of the ``2^n`` sign vectors, ``n <= 16``; two-sided p = twice the smaller
    one-sided p, as ``scipy.stats.permutation_test`` with ``permutation_type="samples"``)
    has p > 1 - confidence. ``d``: paired differences. As :func:`permutation_interval`,
    exact: flip ``s`` gives ``s . d - c s . 1``, which ties the observed ``sum(d) - c n``
    at ``c = (sum(d) - s . d) / (n - s . 1)``; p is evaluated between those points.

    Raises:
        ValueError: fewer than 2 or more than 16 differences, or non-finite ones.
    """
    d = np.asarray(d, dtype=float).ravel()
    n = d.size
    if not 2 <= n <= 16:
        raise ValueError(f"the exact sign-flip interval takes 2 to 16 differences, got {n}")
    if not np.all(np.isfinite(d)):
        raise ValueError("the values must be finite")
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=n)))  # (2^n, n)
    sd, s1, total = signs @ d, signs.sum(axis=1), d.sum()
    with np.errstate(divide="ignore", invalid="ignore"):
        points = (total - sd) / (n - s1)
    points = np.unique(points[np.isfinite(points)])
    gaps = np.diff(points)
    pad = gaps.max() if gaps.size else 1.0
    mids = np.concatenate([[points[0] - pad], points[:-1] + gaps / 2.0, [points[-1] + pad]])
    tol = 1e-12 * (1.0 + np.abs(d).sum())
    gap = (sd[None, :] - mids[:, None] * s1[None, :]) - (total - mids[:, None] * n)
    p = np.minimum(1.0, 2.0 * np.minimum((gap <= tol).mean(axis=1), (gap >= -tol).mean(axis=1)))
    inside = np.flatnonzero(p > 1.0 - confidence)
    if inside.size == 0:
        return math.nan, math.nan
    lo = -math.inf if inside[0] == 0 else float(points[inside[0] - 1])
    hi = math.inf if inside[-1] == mids.size - 1 else float(points[inside[-1]])
    return lo, hi


def paired_intervals(d: np.ndarray) -> dict[str, tuple[float, float]]:
    """95 % intervals of the mean of paired differences ``d`` (m): Student t and the exact
    sign-flip permutation interval
    (:func:`paired_permutation_interval`)."""
    d = np.asarray(d, dtype=float)
    n = d.size
    if n < 2:
        return {"t": (math.nan, math.nan), "permutation": (math.nan, math.nan)}
    half = stats.t.ppf(0.975, n - 1) * d.std(ddof=1) / math.sqrt(n)
    perm = paired_permutation_interval(d) if n <= 16 else (math.nan, math.nan)
    return {"t": (float(d.mean() - half), float(d.mean() + half)), "permutation": perm}


@dataclass(frozen=True)
class Comparison:
    """``mean(b) - mean(a)`` with three 95 % intervals, Welch's test and the smallest
    difference this design detects (two-sided Welch, alpha 0.05, 80 % power, the groups'
    own standard deviations)."""

    n_a: int
    n_b: int
    diff: float
    welch: tuple[float, float]
    permutation: tuple[float, float]
    bootstrap: tuple[float, float]
    t: float
    df: float
    p: float
    detectable: float


def compare(a: ArrayLike, b: ArrayLike) -> Comparison:
    """Every interval of :mod:`benchmarks.report.intervals` for ``mean(b) - mean(a)``."""
    a, b = _groups(a, b)
    test = stats.ttest_ind(b, a, equal_var=False)
    return Comparison(
        n_a=a.size,
        n_b=b.size,
        diff=float(b.mean() - a.mean()),
        welch=welch_interval(a, b),
        permutation=permutation_interval(a, b),
        bootstrap=bootstrap_interval(a, b),
        t=float(test.statistic),
        df=float(test.df),
        p=float(test.pvalue),
        detectable=(
            detectable_difference(a.std(ddof=1), b.std(ddof=1), a.size, b.size)
            if np.ptp(a) + np.ptp(b) > 0
            else math.nan
        ),
    )


def welch_power(
    diff: float, sd_a: float, sd_b: float, n_a: int, n_b: int, alpha: float = 0.05
) -> float:
    """Power of the two-sided Welch test of equal means at a true difference ``diff``:
    ``P(|T| > t_{1-alpha/2, df})`` for ``T`` noncentral t with noncentrality
    ``diff / sqrt(sd_a^2/n_a + sd_b^2/n_b)`` and Welch-Satterthwaite ``df``."""
    if n_a < 2 or n_b < 2:
        raise ValueError(f"each group needs at least 2 runs, got {n_a} and {n_b}")
    if not (sd_a >= 0 and sd_b >= 0 and sd_a + sd_b > 0):
        raise ValueError(f"standard deviations must be >= 0, not both 0; got {sd_a}, {sd_b}")
    va, vb = sd_a**2 / n_a, sd_b**2 / n_b
    df = (va + vb) ** 2 / (va**2 / (n_a - 1) + vb**2 / (n_b - 1))
    ncp = abs(diff) / math.sqrt(va + vb)
    crit = stats.t.ppf(1.0 - alpha / 2.0, df)
    power = float(stats.nct.sf(crit, df, ncp) + stats.nct.cdf(-crit, df, ncp))
    if not math.isfinite(power):  # scipy's nct gives NaN far in the tail: power ~1 there
        return 1.0 if ncp > crit else 0.0
    return power


def runs_needed(
    diff: float,
    sd_a: float,
    sd_b: float,
    power: float = 0.8,
    alpha: float = 0.05,
    ratio: float = 1.0,
    limit: int = 100_000,
) -> tuple[int, int]:
    """The fewest runs ``(n_a, n_b)``, ``n_b = ceil(ratio n_a)``, at which the two-sided
    Welch test detects ``diff`` with at least ``power``.

    Raises:
        ValueError: ``diff`` is 0, or more than ``limit`` runs would be needed.
    """
    if diff == 0:
        raise ValueError("a difference of 0 cannot be detected")
    for n_a in range(2, limit + 1):
        n_b = max(2, math.ceil(ratio * n_a))
        if welch_power(diff, sd_a, sd_b, n_a, n_b, alpha) >= power:
            return n_a, n_b
    raise ValueError(f"more than {limit} runs per group would be needed")


def detectable_difference(
    sd_a: float, sd_b: float, n_a: int, n_b: int, power: float = 0.8, alpha: float = 0.05
) -> float:
    """The smallest ``|mean(b) - mean(a)|`` the two-sided Welch test detects with ``power``
    from ``n_a`` and ``n_b`` runs of standard deviations ``sd_a`` and ``sd_b``."""
    scale = math.sqrt(sd_a**2 / n_a + sd_b**2 / n_b)
    return float(
        optimize.brentq(
            lambda d: welch_power(d, sd_a, sd_b, n_a, n_b, alpha) - power, 1e-9 * scale, 100 * scale
        )
    )
