"""The verdict rule of ``auv-bench study table2-verdict`` on paired differences with a known
answer, and the row table's ratios against Table II."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from benchmarks.studies.table2_verdict import pair_verdict, row_table, verdict


def test_rule_needs_both_paired_intervals_on_one_side() -> None:
    better = -0.002 + 0.0002 * np.sin(np.arange(8))  # every seed DF-GP ahead
    assert pair_verdict(better)[0] == "DF-GP better"
    assert pair_verdict(-better)[0] == "DF-GP worse"
    mixed = np.array([-0.003, 0.002, -0.001, 0.0025, -0.002, 0.001, 0.0, -0.0005])
    assert pair_verdict(mixed)[0] == "not resolved"
    # five seeds, all ahead: the t interval excludes 0 but the exact sign-flip cannot
    # (its smallest two-sided p is 2 / 32 > 0.05), so no verdict
    rule, iv = pair_verdict(better[:5])
    assert iv["t"][1] < 0 and rule == "not resolved"


def _results(rows: dict[str, list[float]]) -> pd.DataFrame:
    out = []
    for method, values in rows.items():
        for seed, v in enumerate(values):
            out.append(
                {
                    "method": method,
                    "seed": seed,
                    "trajectory_error": v,
                    "trajectory_error_window": v / 2,
                    "prediction_error": 0.1,
                    "prediction_error_paper": 0.2,
                    "terminated": False,
                }
            )
    return pd.DataFrame(out)


def test_row_ratios_and_pairs_against_table_two() -> None:
    res = _results(
        {
            "df-gp": [0.0285 * 1.2] * 3 + [0.0285 * 1.2 + 1e-5] * 3,
            "lambda-1.0": [0.0519 * 0.5 + 2e-5 * k for k in range(6)],
        }
    )
    paper = {
        "df-gp": {"trajectory": 0.0285, "prediction": 0.289},
        "lambda-1.0": {"trajectory": 0.0519, "prediction": 0.644},
    }
    rows = row_table(res, paper).set_index("method")
    assert rows.loc["df-gp", "trajectory_ratio"] == pytest.approx(1.2, abs=1e-3)
    assert rows.loc["df-gp", "near_paper"] and not rows.loc["lambda-1.0", "near_paper"]
    assert rows.loc["df-gp", "prediction_ratio"] == pytest.approx(0.2 / 0.289)
    pairs = verdict(res, paper).set_index(["pair", "metric"])
    whole = pairs.loc[("df-gp - lambda-1.0", "whole run")]
    assert whole.mean_diff == pytest.approx(0.0285 * 1.2 + 5e-6 - 0.0519 * 0.5 - 5e-5)
    assert whole.verdict == "DF-GP worse"  # +0.0082 m on every seed
    assert whole.paper_diff == pytest.approx(0.0285 - 0.0519) and not whole.paper_inside_t
    assert pairs.loc[("df-gp - lambda-1.0", "window")].mean_diff == pytest.approx(
        whole.mean_diff / 2
    )
