"""Identification recovers known coefficients of synthetic recordings within its CIs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from benchmarks.cli import main
from benchmarks.studies.identify import MODELS, identify, select
from benchmarks.studies.pool_recording import RECDATA_MASS, rotate, write_recdata


def _drag_run(path, b, c, seed, n=900):
    """Circle at heading 2.1 rad; body-frame Delta = c + b v + noise (N), AR(1) noise so the
    block bootstrap has something to do."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.1
    th = np.pi - 0.25 * t
    pos = np.column_stack([0.5 * np.cos(th), 0.5 * np.sin(th)])
    vel = np.column_stack([0.125 * np.sin(th), -0.125 * np.cos(th)])
    twist = np.round(rotate(vel, -2.1), 3)
    noise = np.zeros((n, 2))
    for k in range(1, n):
        noise[k] = 0.8 * noise[k - 1] + rng.normal(0.0, 0.6, 2)
    delta = np.asarray(c) + np.asarray(b) * twist + noise
    write_recdata(
        path,
        {
            0: pos[:, 0],
            1: pos[:, 1],
            3: pos[:, 0],
            4: pos[:, 1],
            12: twist[:, 0],
            13: twist[:, 1],
            28: delta[:, 0] / RECDATA_MASS,
            29: delta[:, 1] / RECDATA_MASS,
        },
        n,
    )


def test_known_linear_drag_is_recovered_within_its_cis(tmp_path):
    b, c = (-70.0, -110.0), (-1.0, -3.5)
    paths = []
    for i in range(3):
        paths.append(tmp_path / f"run{i}.txt")
        _drag_run(paths[-1], b, c, seed=i)
    result = identify(paths, tmp_path / "out")
    coef = result["coefficients"]
    lin = coef[coef.model == "linear"].set_index(["axis", "coefficient"])
    for axis, k in (("surge", 0), ("sway", 1)):
        row = lin.loc[(axis, "b")]
        assert row.block_lo <= b[k] <= row.block_hi
        assert row.value == pytest.approx(b[k], rel=0.05)
        # the intercept is the noise's mean: within 4 of its standard errors (0.06 N here)
        assert lin.loc[(axis, "c"), "value"] == pytest.approx(c[k], abs=0.25)
    # The pre-stated rule picks a linear-drag model on synthetic linear drag.
    assert all(MODELS[m].hypothesis == "drag" for m in result["chosen"].values())
    assert (tmp_path / "out" / "report.md").is_file() and (
        tmp_path / "out" / "identify.png"
    ).is_file()


def test_selection_rule_prefers_the_simpler_model_within_two_percent():
    loro = pd.DataFrame(
        {"surge": [1.00, 0.99, 1.5, 0.985, 2.0], "sway": [1.0, 0.9, 1.5, 0.95, 2.0]},
        index=list(MODELS),
    )
    chosen, verdict = select(loro)
    assert chosen["surge"] == "linear"  # 1.00 within 2 % of 0.985, two coefficients
    assert chosen["sway"] == "linear_quadratic"  # 0.9: the others more than 2 % worse
    assert verdict == "the data favour drag"  # 0.9 / 0.985 <= 0.9 * 2.0 on both axes
    loro.loc["thrust_shortfall"] = [0.99, 0.92]
    assert select(loro)[1] == "the data cannot tell drag from a thrust shortfall"


def test_identify_cli_on_a_bad_log(tmp_path, capsys):
    bad = tmp_path / "bad.txt"
    bad.write_text("1,2\n")
    assert main(["identify", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and err.count("\n") == 1


def test_collinearity_on_a_circle_with_a_known_drag(tmp_path):
    """Constant heading, a world force of -14 N along the travel at speed R |omega|: the body
    velocity is a function of the position on the circle (R^2 1) and Delta = b v with
    b = -14 / (R |omega|) N s/m on each body axis."""
    from benchmarks.studies.identify import collinearity
    from benchmarks.studies.pool_recording import load_recording
    from tests.test_pool_recording import OMEGA, RADIUS, synthetic_log

    synthetic_log(tmp_path / "c.txt", psi=lambda t: np.full_like(t, 2.1))
    table = collinearity([load_recording(tmp_path / "c.txt")]).set_index("axis")
    b = -14.0 / (RADIUS * abs(OMEGA))
    for axis in ("surge", "sway"):
        assert table.loc[axis, "r2_v_on_position"] > 0.99
        assert table.loc[axis, "b_linear"] == pytest.approx(b, rel=0.02)
