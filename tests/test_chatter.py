"""The chatter statistics on a synthetic signal with known std, frequency and onset, and the
calibration target on the authors' recordings."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from benchmarks.studies.chatter import RECORDINGS, score, signal_stats, target


def _signal(amplitude=8.0, hz=2.5, gp_start=8.0, onset=1.0, seed=0):
    t = np.arange(0, 60, 0.1)
    rng = np.random.default_rng(seed)
    slow = 6.0 * np.sin(2 * np.pi * t / 10.0)  # the paper's disturbance, 0.1 Hz
    quiet = rng.normal(0.0, 0.2, t.size)
    chatter = np.where(t >= gp_start + onset, amplitude * np.sin(2 * np.pi * hz * t), 0.0)
    return t, slow + quiet + chatter


def test_known_std_frequency_and_onset():
    t, x = _signal()
    got = signal_stats(t, x, gp_start=8.0)
    # the window (10-30 s) is all chatter: a sine of amplitude A has std A / sqrt(2), the
    # quiet noise adds 0.2 N in quadrature
    assert got["hp_std_N"] == pytest.approx(math.hypot(8.0 / math.sqrt(2), 0.2), rel=0.03)
    assert got["peak_hz"] == pytest.approx(2.5, abs=0.16)  # Welch bins of 10/64 Hz
    assert got["chatters"] and got["quiet_std_N"] == pytest.approx(0.2, rel=0.25)
    assert got["onset_s"] == pytest.approx(1.0, abs=0.5)


def test_a_quiet_run_does_not_chatter():
    t, x = _signal(amplitude=0.0)
    got = signal_stats(t, x, gp_start=8.0)
    assert not got["chatters"] and math.isnan(got["onset_s"])
    assert got["hp_std_N"] == pytest.approx(0.2, rel=0.25)  # the slow disturbance is gone
    assert math.isnan(signal_stats(t, x, gp_start=None)["onset_s"])


def test_the_target_of_the_authors_recordings():
    table = target().set_index(["method", "axis"])
    assert set(table.index.get_level_values(0)) == set(RECORDINGS.values())
    for m in ("lambda-1.0", "lambda-0.8"):  # the 7-13 N at 1.7-2.8 Hz
        assert table.loc[(m, "x"), "chatters"] and 5.0 < table.loc[(m, "x"), "hp_std_N"] < 14.0
        assert 1.7 <= table.loc[(m, "x"), "peak_hz"] <= 2.8
    assert not table.loc[("df-gp", "x"), "chatters"]  # DF-GP's recording is calm
    assert table.loc[("no-gp", "x"), "hp_std_N"] < 0.5
    row = table.loc[("lambda-1.0", "x")]
    assert row.std_lo == pytest.approx(row.hp_std_N / 2) and row.std_hi == pytest.approx(
        2 * row.hp_std_N
    )


def test_score_holds_a_candidate_to_every_band():

    goal = target()
    want = goal.set_index(["method", "axis"]).loc[("lambda-1.0", "x")]
    base = {"method": "lambda-1.0", "axis": "x", "chatters": True}
    on_target = [
        {
            **base,
            "seed": s,
            "hp_std_N": want.hp_std_N,
            "peak_hz": want.peak_hz,
            "onset_s": want.onset_s,
            "quiet_std_N": 0.2,
        }
        for s in range(3)
    ]
    too_big = [{**r, "hp_std_N": 2.5 * want.hp_std_N} for r in on_target]
    too_late = [{**r, "onset_s": want.onset_s + 3.0} for r in on_target]
    calm = [{**r, "chatters": False, "onset_s": float("nan")} for r in on_target]
    for rows, passes in ((on_target, True), (too_big, False), (too_late, False), (calm, False)):
        got = score(pd.DataFrame(rows), goal).iloc[0]
        assert got.passes == passes


def test_stand_in_scores_a_method_against_another_rows_recording() -> None:
    """``--stand-in df-gp-qp=df-gp``: the QP combiner judged by DF-GP's (calm) recording,
    not passed through as an unknown method; the target itself is unchanged."""
    goal = target()
    want = goal.set_index(["method", "axis"]).loc[("df-gp", "x")]
    rows = [
        {
            "method": "df-gp-qp",
            "axis": "x",
            "seed": s,
            "chatters": False,
            "hp_std_N": want.hp_std_N,
            "peak_hz": want.peak_hz,
            "onset_s": float("nan"),
            "quiet_std_N": 0.2,
        }
        for s in range(3)
    ]
    assert score(pd.DataFrame(rows), goal).empty  # not a target row by itself
    got = score(pd.DataFrame(rows), goal, {"df-gp-qp": "df-gp"}).iloc[0]
    assert (got.method, got.row, bool(got.passes)) == ("df-gp-qp", "df-gp", True)
    loud = [{**r, "hp_std_N": 3.0 * want.hp_std_N} for r in rows]
    assert not score(pd.DataFrame(loud), goal, {"df-gp-qp": "df-gp"}).iloc[0].passes
