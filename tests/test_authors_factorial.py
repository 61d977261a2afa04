"""The factorial study's design and effects against a response with known coefficients."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from benchmarks.studies.authors_factorial import FACTORS, design, effects


def test_design_is_the_resolution_six_half_fraction() -> None:
    d = design()
    x = d[list(FACTORS)].to_numpy(dtype=float)
    assert x.shape == (32, 6) and len(set(d.name)) == 32
    np.testing.assert_array_equal(x.T @ x, 32 * np.eye(6))  # orthogonal main effects
    np.testing.assert_array_equal(np.prod(x, axis=1), np.ones(32))  # I = ABCDEF
    assert (x > 0).all(axis=1).any()  # the authors' pipeline itself is a configuration
    pairs = np.column_stack([x[:, i] * x[:, j] for i in range(6) for j in range(i + 1, 6)])
    full = np.column_stack([x, pairs])
    np.testing.assert_array_equal(full.T @ full, 32 * np.eye(21))  # 2fi clear of each other


def test_effects_recover_known_main_effects_and_interactions() -> None:
    """y = 1 + 0.5 A - 0.25 C + 0.2 A B + noise: effects (twice the coefficients) 1.0, -0.5
    and 0.4, the rest 0 within their intervals; the interval shrinks like 1 / sqrt(seeds)."""
    rng = np.random.default_rng(7)
    d = design()
    a, b, c = (d[FACTORS[i]].to_numpy() for i in range(3))
    rows = []
    for seed in range(4):
        y = 1 + 0.5 * a - 0.25 * c + 0.2 * a * b + rng.normal(0, 0.01, a.size)
        rows.append(d.assign(seed=seed, y=y))
    got = effects(pd.concat(rows), "y").set_index("term")
    assert got.loc[FACTORS[0], "effect"] == pytest.approx(1.0, abs=0.01)
    assert got.loc[FACTORS[2], "effect"] == pytest.approx(-0.5, abs=0.01)
    assert got.loc[f"{FACTORS[0]} x {FACTORS[1]}", "effect"] == pytest.approx(0.4, abs=0.01)
    others = got.drop([FACTORS[0], FACTORS[2], f"{FACTORS[0]} x {FACTORS[1]}"])
    assert (others.effect.abs() < 3 * others.ci95).all()
    assert got.loc[FACTORS[0], "significant"] and not got.loc[FACTORS[3], "significant"]
    # 2 s / sqrt(N) with s = 0.01 and N = 128, t(96) ~ 1.985
    assert got.ci95.iloc[0] == pytest.approx(1.985 * 2 * 0.01 / np.sqrt(128), rel=0.25)
