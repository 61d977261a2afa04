"""auv-bench perf reproduce: a sweep's own timings split by hand-computed shares."""

from __future__ import annotations

import json

import pytest

from benchmarks.harness.errors import UsageError
from benchmarks.studies import perf_reproduce


def _run(root, method, seed, wall, act, mpc, est, prep, steps=1000):
    folder = root / "runs" / method / f"seed{seed}"
    folder.mkdir(parents=True)
    timing = {
        "wall_s": wall,
        "act_ms_mean": act,
        "mpc_ms_mean": mpc,
        "estimator_ms_mean": est,
        "prepare_ms_mean": prep,
    }
    (folder / "timing.json").write_text(json.dumps(timing))
    summary = {"method": method, "seed": seed, "steps": steps, "provenance": {"commit": "abc"}}
    (folder / "summary.json").write_text(json.dumps(summary))


def test_shares_and_ratios_by_hand(tmp_path, capsys):
    _run(tmp_path, "no-gp", 0, 2.0, 1.0, 0.8, float("nan"), 0.5)  # act 1 s, prepare 0.5 s
    _run(tmp_path, "no-gp", 1, 4.0, 1.0, 0.8, float("nan"), 0.5)
    _run(tmp_path, "df-gp", 0, 6.0, 3.0, 1.5, 1.2, 0.0)
    means, commits = perf_reproduce.method_rows(tmp_path)
    assert commits == {"abc"}
    assert means["no-gp"]["wall"] == 3.0 and means["no-gp"]["act"] == 1.0
    assert means["no-gp"]["estimator"] == 0.0  # NaN (no estimator) counts as none
    assert means["df-gp"]["mpc"] == 1.5
    assert perf_reproduce.main([str(tmp_path)]) == 0
    text = capsys.readouterr().out
    # df-gp: 6 s = 2x no-gp's 3 s; act 3/6 = 50 % (25 % MPC, 20 % estimator); rest 50 %
    assert "| df-gp | 1 | 6.00 | 2.00 | 50 % (25 % MPC, 20 % estimator) | 0 % | 50 % |" in text
    # no-gp: act 1/3 = 33 %, prepare 0.5/3 = 17 %, rest 1.5/3 = 50 %
    assert "| no-gp | 2 | 3.00 | 1.00 | 33 % (27 % MPC, 0 % estimator) | 17 % | 50 % |" in text


def test_a_folder_without_runs_is_named(tmp_path):
    with pytest.raises(UsageError, match="no runs"):
        perf_reproduce.method_rows(tmp_path)
