"""The RL-over-training-seeds study's bookkeeping: which runs it reads, how it scores a lost
vehicle, and its statistics against hand computations (no policy is trained or flown)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from benchmarks.harness.errors import UsageError
from benchmarks.harness.scenarios import load_scenario
from benchmarks.studies import rl_seeds


def _summary(folder, seed, error, digest, terminated=False):
    folder.mkdir(parents=True)
    method = folder.parent.name
    (folder / "summary.json").write_text(
        json.dumps(
            {
                "method": method,
                "seed": seed,
                "trajectory_error": error,
                "terminated": terminated,
                "scenario_hash": digest,
            }
        )
    )


def test_every_scenario_has_a_split_and_the_held_out_ones_match_training():
    from benchmarks.harness.scenarios import list_scenarios
    from benchmarks.rl.train import HELD_OUT

    assert set(rl_seeds.SPLITS) <= set(list_scenarios())
    held = {s for s, (split, _) in rl_seeds.SPLITS.items() if split == "held out"}
    assert held == {"paper-sim-helix", "current"}
    assert load_scenario("paper-sim-helix").env["trajectory"] in HELD_OUT["trajectory"]
    types = str(load_scenario("current").env["disturbance_kwargs"])
    assert all(family in types for family in HELD_OUT["disturbance"])


def test_discover_finds_seed_folders_and_names_a_missing_family(tmp_path):
    for name in ("ppo-seed0", "ppo-seed100", "sac-seed0", "ppo-notaseed"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "policy.zip").write_bytes(b"")
    (tmp_path / "sac-seed7").mkdir()  # no policy: not a finished training run
    found = rl_seeds.discover(tmp_path, ["ppo", "sac"])
    assert sorted(found["ppo"]) == [0, 100] and sorted(found["sac"]) == [0]
    with pytest.raises(UsageError, match="td3"):
        rl_seeds.discover(tmp_path, ["ppo", "td3"])


def test_a_hyphenated_family_is_its_own(tmp_path):
    for name in ("residual-ppo-seed0", "residual-ppo-seed200", "ppo-seed5"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "policy.zip").write_bytes(b"")
    found = rl_seeds.discover(tmp_path, ["ppo", "residual-ppo"])
    assert sorted(found["residual-ppo"]) == [0, 200] and sorted(found["ppo"]) == [5]


def test_collect_scores_lost_vehicles_as_the_threshold_and_refuses_other_versions(tmp_path):
    digest = load_scenario("paper-sim").digest
    found = {"ppo": {0: tmp_path / "p0", 5: tmp_path / "p5"}}
    out, results = tmp_path / "out", tmp_path / "results"
    for seed, errors in ((0, (0.01, 0.02)), (5, (0.03, 0.5))):
        for k, e in enumerate(errors):
            run = out / "runs" / f"seed{seed}" / "paper-sim" / "runs" / "rl-ppo" / f"seed{k}"
            _summary(run, k, e, digest, terminated=(e == 0.5))
    _summary(results / "paper-sim" / "runs" / "no-gp" / "seed0", 0, 0.1, digest)
    runs = rl_seeds.collect(found, ["paper-sim"], out, results)
    rl = runs[runs.method == "rl-ppo"].sort_values(["train_seed", "eval_seed"])
    assert rl["score"].tolist() == [0.01, 0.02, 0.03, rl_seeds.ENDED_EARLY_SCORE]
    assert rl["ended_early"].tolist() == [False, False, False, True]
    assert runs[runs.method == "no-gp"]["train_seed"].tolist() == [-1]
    _summary(results / "paper-sim" / "runs" / "df-gp" / "seed0", 0, 0.1, "0" * 16)
    with pytest.raises(UsageError, match="scenario version"):
        rl_seeds.collect(found, ["paper-sim"], out, results)


def test_scenario_rows_iqm_by_hand_and_the_no_gp_rule():
    rows = [("rl-ppo", t, e, s) for t in (0, 1) for e, s in enumerate((0.01, 0.02, 0.03, 0.04))]
    rows += [("no-gp", -1, e, s) for e, s in enumerate((0.1, 0.1, 0.2, 0.2))]
    runs = pd.DataFrame(
        [
            {
                "scenario": "paper-sim",
                "method": m,
                "train_seed": t,
                "eval_seed": e,
                "score": s,
                "ended_early": False,
            }
            for m, t, e, s in rows
        ]
    )
    table = rl_seeds.scenario_rows(runs, reps=200).set_index("method")
    # 8 RL scores: the middle four of 0.01 0.01 0.02 0.02 0.03 0.03 0.04 0.04
    assert table.loc["rl-ppo", "iqm"] == pytest.approx((0.02 + 0.02 + 0.03 + 0.03) / 4)
    assert table.loc["rl-ppo", "training_seeds"] == 2 and table.loc["rl-ppo", "runs"] == 8
    assert table.loc["rl-ppo", "ci_high"] <= 0.04 and table.loc["rl-ppo", "beats_no_gp"]
    assert table.loc["no-gp", "no_gp_mean"] == pytest.approx(0.15)
    assert not table.loc["no-gp", "beats_no_gp"]
    assert table.loc["rl-ppo", "vs_learner"] == "-"  # no df-gp rows here
    (line,) = rl_seeds.targets(table.reset_index())
    assert "finishes every episode in 1 of 1" in line and "target met" in line


def test_against_the_learner_only_disjoint_intervals_count():
    base = {"scenario": "s", "training_seeds": 1, "runs": 5, "ended_early": 0, "mean": 0.0}
    table = pd.DataFrame(
        [
            {**base, "method": "df-gp", "ci_low": 0.10, "ci_high": 0.20},
            {**base, "method": "rl-a", "ci_low": 0.01, "ci_high": 0.09},
            {**base, "method": "rl-b", "ci_low": 0.21, "ci_high": 0.30},
            {**base, "method": "rl-c", "ci_low": 0.15, "ci_high": 0.25},
        ]
    )
    verdicts = [rl_seeds._versus(table, row) for _, row in table.iterrows()]
    assert verdicts == ["-", "better", "worse", "overlap"]


def test_aggregate_normalises_by_no_gp_per_scenario_and_stratifies():
    rows = []
    for scenario, nogp in (("paper-sim", 0.1), ("pool-real", 0.02)):
        for e in range(rl_seeds.AGGREGATE_SEEDS + 2):  # seeds past the first 5 are left out
            rows.append((scenario, "no-gp", -1, e, nogp))
            rows.append((scenario, "df-gp", -1, e, nogp / 2 if e < 5 else 99.0))
    runs = pd.DataFrame(
        rows, columns=["scenario", "method", "train_seed", "eval_seed", "score"]
    ).assign(ended_early=False)
    agg = rl_seeds.aggregate_rows(runs, reps=100).set_index("method")
    assert agg.loc["df-gp", "iqm"] == pytest.approx(0.5)
    assert agg.loc["df-gp", "ci_low"] == pytest.approx(0.5)  # every resample: 0.5
    assert agg.loc["no-gp", "iqm"] == pytest.approx(1.0)
    assert agg.loc["df-gp", "scenarios"] == 2 and agg.loc["df-gp", "runs_per_scenario"] == 5
    matrix = rl_seeds._matrix(rl_seeds.normalised(runs).query("method == 'df-gp'"))
    np.testing.assert_allclose(matrix, 0.5)


def test_the_shipped_seed_is_the_median_validation_run():
    from benchmarks.studies.rl_validation import median_run

    assert median_run({"a": -3.0, "b": -1.0, "c": -2.0}) == "c"
    assert median_run({"a": -3.0, "b": -1.0, "c": -2.0, "d": -0.5}) == "c"  # lower middle
    assert median_run({"only": 1.0}) == "only"
    with pytest.raises(ValueError, match="at least one"):
        median_run({})


@pytest.mark.slow
def test_each_training_seed_flies_its_own_policy(tmp_path, short_scenario, monkeypatch):
    """Two policies filed as two training seeds of one family: every run of seed k records
    the SHA-256 of seed k's policy file, and the environment is left as it was. Loading
    them needs the user's opt-in (the study grants none itself)."""
    import hashlib
    import os
    import shutil

    pytest.importorskip("stable_baselines3")
    from controllers.rl import POLICIES

    for seed, shipped in ((0, "ppo"), (1, "ppo-extras")):
        folder = tmp_path / "policies" / f"ppo-seed{seed}"
        folder.mkdir(parents=True)
        for name in ("policy.zip", "vecnormalize.pkl", "train.json"):
            shutil.copy(POLICIES / shipped / name, folder / name)
    path = short_scenario("short.toml", name="short", methods=("rl-ppo",), seeds=2)
    monkeypatch.setenv("AUV_GYM_TRUST_POLICIES", "1")  # the opt-in: we made these folders
    before = {k: os.environ.get(k) for k in ("AUV_GYM_RL_DIR", "AUV_GYM_TRUST_POLICIES")}
    found = rl_seeds.discover(tmp_path / "policies", ["ppo"])
    rl_seeds.evaluate(found, [str(path)], tmp_path / "out", jobs=1)
    assert {k: os.environ.get(k) for k in before} == before
    for seed in (0, 1):
        digest = hashlib.sha256((found["ppo"][seed] / "policy.zip").read_bytes()).hexdigest()
        runs = tmp_path / "out" / "runs" / f"seed{seed}" / "short" / "runs" / "rl-ppo"
        for k in (0, 1):
            summary = json.loads((runs / f"seed{k}" / "summary.json").read_text())
            assert summary["policy_sha256"] == digest[:16]
    table = rl_seeds.collect(found, [str(path)], tmp_path / "out", tmp_path / "results")
    assert len(table) == 4 and set(table.train_seed) == {0, 1}
