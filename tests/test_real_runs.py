"""Evidence table, two-sample statistics and the replica prediction on known inputs."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from benchmarks.cli import main
from benchmarks.report.intervals import compare
from benchmarks.studies.real_runs import evidence, prediction
from tests.test_pool_recording import synthetic_log


def test_welch_against_the_formula():
    a = np.array([0.059, 0.035, 0.050, 0.022])
    b = np.array([0.03, 0.04, 0.05, 0.045, 0.038, 0.051])
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    t = (b.mean() - a.mean()) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    out = compare(a, b)
    assert out.t == pytest.approx(t) and out.df == pytest.approx(df)
    assert out.bootstrap[0] < out.diff < out.bootstrap[1]


def _fake_sweep(root, errors):
    for method, values in errors.items():
        for seed, e in enumerate(values):
            d = root / "runs" / method / f"seed{seed}"
            d.mkdir(parents=True)
            summary = {"method": method, "seed": seed, "trajectory_error": e}
            (d / "summary.json").write_text(json.dumps(summary))


def test_prediction_of_a_known_sweep(tmp_path):
    _fake_sweep(tmp_path, {"no-gp": [0.04, 0.05, 0.06], "df-gp": [0.02, 0.025, 0.03]})
    table = prediction(tmp_path, tmp_path)
    assert table.loc["df-gp", "mean"] == pytest.approx(0.025)
    assert table.loc["df-gp", "improvement_pct"] == pytest.approx(50.0)
    # paired differences 0.02, 0.025, 0.03: every bootstrap mean lies in [0.02, 0.03]
    assert 40.0 - 1e-9 <= table.loc["df-gp", "improvement_lo_pct"] <= 50.0
    assert 50.0 <= table.loc["df-gp", "improvement_hi_pct"] <= 60.0 + 1e-9
    assert "df-gp" in (tmp_path / "prediction.md").read_text()


def test_evidence_of_synthetic_runs(tmp_path):
    synthetic_log(tmp_path / "nom.txt", offset=0.04)
    synthetic_log(tmp_path / "gp.txt", offset=0.02, gp=True, weights_change=True)
    table = evidence([tmp_path / "nom.txt", tmp_path / "gp.txt"]).set_index("run")
    assert table.loc["nom", "method"] == "nominal" and table.loc["gp", "method"] == "df-gp"
    assert table.loc["nom", "closest_point_error"] == pytest.approx(0.04, abs=3e-4)
    assert table.loc["nom", "heading_deg"] == pytest.approx(np.degrees(2.1), abs=7.0)
    assert table.loc["nom", "force_along_track_N"] == pytest.approx(-14.0, abs=0.3)


def test_real_runs_cli(tmp_path):
    for i, off in enumerate((0.03, 0.05)):
        synthetic_log(tmp_path / f"n{i}.txt", offset=off)
        synthetic_log(tmp_path / f"g{i}.txt", offset=off / 2, gp=True, weights_change=True)
    logs = [str(p) for p in sorted(tmp_path.glob("*.txt"))]
    assert main(["real-runs", *logs, "--out", str(tmp_path / "o")]) == 0
    report = (tmp_path / "o" / "report.md").read_text()
    assert "Welch" in report and (tmp_path / "o" / "real_runs.png").is_file()
    assert "on commit" in report and "mujoco" in report  # traceable: commit and versions


def test_the_seventeen_shipped_runs():
    # The recording README's facts: 4 nominal (mean 0.041), 11 DF-GP (mean 0.043), 2 single
    # GP; Welch p = 0.88; the paper's pair is the worst nominal run against one DF-GP run.
    from benchmarks.studies.real_runs import default_paths

    table = evidence(default_paths())
    counts = table.method.value_counts()
    assert (counts["nominal"], counts["df-gp"], counts["single-gp"]) == (4, 11, 2)
    nominal = table.loc[table.method == "nominal", "closest_point_error"].to_numpy()
    dfgp = table.loc[table.method == "df-gp", "closest_point_error"].to_numpy()
    assert nominal.mean() == pytest.approx(0.041, abs=1e-3)
    assert dfgp.mean() == pytest.approx(0.043, abs=1e-3)
    assert compare(nominal, dfgp).p == pytest.approx(0.88, abs=0.01)
    paper = table.set_index("run").loc[["real_nogp1", "23"], "closest_point_error"]
    assert paper.iloc[0] == nominal.max()
    assert paper.iloc[1] == pytest.approx(0.0386, abs=5e-4)


def test_a_post_hoc_replica_is_compared_not_predicted(tmp_path):
    from benchmarks.harness.scenarios import SCENARIO_DIR
    from benchmarks.studies.real_runs import report

    for i, off in enumerate((0.03, 0.05)):
        synthetic_log(tmp_path / f"n{i}.txt", offset=off)
    sweep = tmp_path / "sweep"
    _fake_sweep(sweep, {"no-gp": [0.04, 0.05, 0.06]})
    for name, expect in (("pool-replica", "## Predicted by"), ("pool-replica-flown", "post hoc")):
        (sweep / "scenario.toml").write_text((SCENARIO_DIR / f"{name}.toml").read_text())
        report(sorted(tmp_path.glob("*.txt")), tmp_path / name, sweep)
        text = (tmp_path / name / "report.md").read_text()
        assert expect in text
        assert ("| replica no-gp |" in text) == (name == "pool-replica-flown")
