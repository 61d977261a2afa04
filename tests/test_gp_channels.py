"""The per-axis check of what a GP fed the MPC, on synthetic logs with a known wiring."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from benchmarks.studies.gp_channels import channels, verdict
from benchmarks.studies.pool_recording import RECDATA_MASS
from benchmarks.studies.real_runs import report
from tests.test_pool_recording import synthetic_log


def _log(path, *, crossed: bool, n: int = 900):
    """A circle run whose measured surge and sway disturbances (N, body) are independent
    sinusoids; the sway prediction (column 26) is 0.9 x the measured surge one if
    ``crossed``, else 0.9 x the sway one; the surge prediction (27) is always its own."""
    synthetic_log(path, n=n, gp=True, weights_change=True)
    table = np.loadtxt(path, delimiter=",", usecols=range(30))
    t = np.arange(n) * 0.1
    surge = 10.0 * np.sin(0.25 * t)  # N
    sway = 8.0 * np.sin(0.61 * t + 1.0)
    table[:, 28], table[:, 29] = surge / RECDATA_MASS, sway / RECDATA_MASS
    rng = np.random.default_rng(0)
    table[:, 27] = (0.9 * surge + rng.normal(0, 0.3, n)) / RECDATA_MASS
    table[:, 26] = (0.9 * (surge if crossed else sway) + rng.normal(0, 0.3, n)) / RECDATA_MASS
    path.write_text("\n".join(",".join(f"{v:.8g}" for v in row) + "," for row in table) + "\n")


def test_a_crossed_sway_channel_is_flagged_and_a_correct_one_is_not(tmp_path):
    _log(tmp_path / "crossed.txt", crossed=True)
    _log(tmp_path / "wired.txt", crossed=False)
    table = channels([tmp_path / "crossed.txt", tmp_path / "wired.txt"])
    got = table.set_index(["run", "axis"])
    assert got.loc[("crossed", "sway"), "verdict"] == "crossed"
    assert got.loc[("crossed", "surge"), "verdict"] == "own"
    assert got.loc[("wired", "sway"), "verdict"] == "own"
    assert got.loc[("wired", "surge"), "verdict"] == "own"
    # the known gains come back (unitless: the 13.4 kg of the log cancels)
    assert got.loc[("crossed", "sway"), "gain_other"] == pytest.approx(0.9, abs=0.01)
    assert got.loc[("crossed", "sway"), "gain_own"] == pytest.approx(0.0, abs=0.01)
    assert got.loc[("wired", "sway"), "gain_own"] == pytest.approx(0.9, abs=0.01)
    # one step ahead against the other axis is the better match only when crossed
    c = got.loc[("crossed", "sway")]
    assert c.rmse_next_other_N < c.rmse_next_own_N


def test_nominal_runs_have_no_channel_rows(tmp_path):
    synthetic_log(tmp_path / "nom.txt")
    assert channels([tmp_path / "nom.txt"]).empty


def test_verdict_rule():
    assert verdict(0.95, 0.0) == "own"
    assert verdict(0.0, 0.93) == "crossed"
    assert verdict(0.6, 0.6) == "unclear" and verdict(0.1, 0.1) == "unclear"


def test_report_writes_the_channel_section_and_figure(tmp_path):
    for i in range(2):
        synthetic_log(tmp_path / f"n{i}.txt", offset=0.03 + 0.01 * i)
    _log(tmp_path / "crossed.txt", crossed=True)
    _log(tmp_path / "wired.txt", crossed=False)
    report(sorted(tmp_path.glob("*.txt")), tmp_path / "out")
    text = (tmp_path / "out" / "report.md").read_text()
    assert "What the GP fed the MPC" in text and "**crossed**" in text
    assert (tmp_path / "out" / "channels.png").is_file()
    verdicts = pd.read_csv(tmp_path / "out" / "channels.csv").verdict
    assert sorted(verdicts) == ["crossed", "own", "own", "own"]
