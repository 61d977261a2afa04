"""The one checked reader of runs (benchmarks.harness.store.finished_runs), attacked the
ways issue #37 found: copied seeds, a FIFO summary, a symlink out of the folder, a mixed
folder, a step log without its run."""

from __future__ import annotations

import json
import os
import shutil
import signal

import pytest

from benchmarks.harness.errors import UsageError
from benchmarks.harness.provenance import scenario_hash
from benchmarks.harness.store import finished_runs
from benchmarks.report.tables import run_summaries

SCENARIO = b'name = "s"\n'


def _run(root, method, seed, **extra):
    d = root / "runs" / method / f"seed{seed}"
    d.mkdir(parents=True)
    summary = {"method": method, "seed": seed, "scenario_hash": scenario_hash(SCENARIO)}
    (d / "summary.json").write_text(json.dumps(summary | extra))
    return d


@pytest.fixture
def sweep(tmp_path):
    (tmp_path / "scenario.toml").write_bytes(SCENARIO)
    for seed in (0, 1):
        _run(tmp_path, "no-gp", seed, trajectory_error=0.04 + 0.01 * seed)
    return tmp_path


def test_copies_of_a_seed_are_not_more_seeds(sweep):
    # seed01 / seed001 / seed1.bak copies of seed1 once turned "0 of 2" into "0 of 4"
    for copy in ("seed01", "seed001", "seed1.bak", "seed-1", "seed+1"):
        shutil.copytree(sweep / "runs/no-gp/seed1", sweep / "runs/no-gp" / copy)
    runs = finished_runs(sweep)
    assert [(r.method, r.seed) for r in runs] == [("no-gp", 0), ("no-gp", 1)]
    assert len(run_summaries(sweep)) == 2


def test_a_fifo_summary_is_refused_without_blocking(sweep):
    fifo = sweep / "runs/no-gp/seed2"
    fifo.mkdir()
    os.mkfifo(fifo / "summary.json")
    signal.signal(signal.SIGALRM, lambda *_: pytest.fail("the reader blocked on a FIFO"))
    signal.alarm(5)
    try:
        with pytest.raises(UsageError, match="not a regular file"):
            finished_runs(sweep)
    finally:
        signal.alarm(0)


def test_a_symlink_out_of_the_folder_is_not_a_run(sweep, tmp_path_factory):
    elsewhere = tmp_path_factory.mktemp("elsewhere")
    outside = _run(elsewhere, "no-gp", 7)
    (sweep / "runs/no-gp/seed7").symlink_to(outside, target_is_directory=True)
    (sweep / "runs/df-gp").symlink_to(elsewhere / "runs/no-gp", target_is_directory=True)
    assert [r.seed for r in finished_runs(sweep)] == [0, 1]


def test_a_mixed_folder_and_a_misnamed_summary_are_errors(sweep):
    _run(sweep, "df-gp", 0)
    summary = sweep / "runs/df-gp/seed0/summary.json"
    data = json.loads(summary.read_text())
    summary.write_text(json.dumps(data | {"scenario_hash": "0123456789abcdef"}))
    with pytest.raises(UsageError, match="would label them with another scenario"):
        finished_runs(sweep)
    summary.write_text(json.dumps(data | {"seed": 3}))
    with pytest.raises(UsageError, match="its folder is df-gp/seed0"):
        finished_runs(sweep)


def test_a_step_log_without_its_run_is_not_a_run(sweep):
    # plot once mapped a seed00 folder holding only a foreign step log to seed 0
    foreign = sweep / "runs/gp-mpc/seed0"
    foreign.mkdir(parents=True)
    (foreign / "steps.csv.gz").write_bytes(b"not a run")
    assert {r.method for r in finished_runs(sweep)} == {"no-gp"}
    from benchmarks.report.figures import load_runs

    assert load_runs(sweep) == {}  # no run has a step log


def test_resume_does_not_skip_a_copied_run(sweep):
    from benchmarks.harness.store import pending_runs

    # a copy of seed0's files into seed2's folder once made resume skip seed 2
    shutil.copytree(sweep / "runs/no-gp/seed0", sweep / "runs/no-gp/seed2")
    assert pending_runs(sweep, ["no-gp"], [0, 1, 2]) == [("no-gp", 2)]


def test_a_force_sweep_does_not_reach_through_a_symlink(tmp_path, short_scenario):
    """A symlinked method folder in a sweep folder once let ``--force`` delete the runs it
    pointed at; a sweep now refuses a folder with a symlink in its runs."""
    from benchmarks.harness.errors import SweepError
    from benchmarks.harness.scenarios import load_scenario
    from benchmarks.harness.sweep import run_sweep

    elsewhere = _run(tmp_path / "elsewhere", "no-gp", 0)
    out = tmp_path / "out"
    (out / "runs").mkdir(parents=True)
    (out / "runs" / "no-gp").symlink_to(elsewhere.parent, target_is_directory=True)
    scenario = load_scenario(short_scenario("short.toml", name="short", methods=("no-gp",)))
    with pytest.raises(SweepError, match="is a symlink"):
        run_sweep(scenario, out, force=True, progress=False)
    assert (elsewhere / "summary.json").is_file()


def test_outputs_follow_the_umask(tmp_path):
    """Atomic writes once left every output 0600 (the temporary file's mode)."""
    import stat

    from benchmarks.harness.outputs import write_atomic

    old = os.umask(0o022)
    try:
        write_atomic(tmp_path / "a.md", "x")
        os.umask(0o077)
        write_atomic(tmp_path / "b.md", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.md").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "b.md").stat().st_mode) == 0o600


def test_train_rl_refuses_a_folder_with_files(tmp_path, capsys):
    from benchmarks import cli

    (tmp_path / "policy.zip").write_bytes(b"someone's policy")
    assert cli.main(["train-rl", "--out", str(tmp_path), "--timesteps", "10"]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert (tmp_path / "policy.zip").read_bytes() == b"someone's policy"


@pytest.mark.parametrize("how", ["scenario", "flag"])
def test_a_hanging_controller_is_a_failed_run_with_its_reason(tmp_path, short_scenario, how):
    """Issue #37: a plugin that hangs in act() stalled the sweep for ever. With
    ``[run] timeout_s = 2`` (or ``auv-bench run --timeout 2``) the run fails after 2 s with a
    reason that says so."""
    import time as _time

    from benchmarks import cli
    from controllers.pd import PDController
    from controllers.registry import register_method, unregister_method

    class Hang(PDController):
        def act(self, obs, info):
            _time.sleep(60)
            return super().act(obs, info)

    register_method("hang-pd", lambda _name: Hang())
    try:
        path = short_scenario("hang.toml", name="hang", methods=("hang-pd",), seeds=1)
        flags = ["--timeout", "2"] if how == "flag" else []
        if how == "scenario":
            path.write_text(path.read_text().replace("[run]\n", "[run]\ntimeout_s = 2\n"))
        start = _time.perf_counter()
        out = tmp_path / "o"
        assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1", *flags]) == 2
        assert _time.perf_counter() - start < 30
        error = (out / "runs" / "hang-pd" / "seed0" / "error.txt").read_text()
        assert "RunTimeout" in error and "timeout of 2 s" in error
    finally:
        unregister_method("hang-pd")


def test_a_bad_timeout_fails_at_load(tmp_path):
    from benchmarks.harness.scenarios import ScenarioError, load_scenario

    for bad in ("0", "-1", "true", "inf"):
        path = tmp_path / "t.toml"
        path.write_text(f'name = "t"\n[run]\ntimeout_s = {bad}\n')
        with pytest.raises(ScenarioError, match="timeout_s"):
            load_scenario(path)


def test_a_run_whose_state_blows_up_ends_early_and_is_counted(tmp_path):
    """Issue #37, item 5: a run whose state went non-finite crashed in the metrics (cKDTree
    on NaN) and was dropped from a table whose header still said 'over N seeds'. It now
    ends early with its reason, is scored on the steps flown, and counted."""
    import numpy as np

    from auv_gym.disturbances import register_disturbance, unregister_disturbance
    from auv_gym.disturbances.profiles import Disturbance, DisturbanceSample
    from benchmarks import cli

    class Blowup(Disturbance):
        def sample(self, t, dt):  # noqa: ARG002 (the interface)
            return DisturbanceSample(np.array([1e300 if t > 0.5 else 0.0, 0, 0, 0]), np.zeros(3))

    register_disturbance("blowup", Blowup)
    try:
        path = tmp_path / "b.toml"
        path.write_text(
            'name = "b"\n[env]\ntrajectory = "hover"\ntrajectory_kwargs = { duration = 2.0 }\n'
            'disturbance = "blowup"\n[run]\nseeds = 2\nmethods = ["no-gp"]\n'
        )
        out = tmp_path / "o"
        assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1"]) == 0
        summary = json.loads((out / "runs" / "no-gp" / "seed0" / "summary.json").read_text())
        assert summary["terminated"] and summary["termination_reason"]
        assert summary["steps"] < 40 and np.isfinite(summary["trajectory_error"])
        assert cli.main(["table", str(out)]) == 0
        assert "| 2 of 2 |" in (out / "table.md").read_text()
    finally:
        unregister_disturbance("blowup")
