"""The Ray executor against the local one, on a local Ray cluster started by the tests."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from benchmarks import cli
from benchmarks.harness import runner

#: the short scenario of these tests: 5 s of lemniscate with the paper disturbance
SHORT = {
    "description": "5 s lemniscate with the paper disturbance",
    "cycles": 0.12,
    "reset_noise_scale": 0.02,
    "methods": ("no-gp", "oracle"),
    "seeds": 2,
}
#: wall-clock columns of a step log (not deterministic, like a summary's provenance)
TIMING_COLUMNS = list(runner.TIMING_COLUMNS)


def test_without_the_extra_the_ray_executor_says_how_to_install_it(
    tmp_path, monkeypatch, capsys, short_scenario
):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    path = _scenario(short_scenario)
    argv = ["run", str(path), "--executor", "ray", "--out", str(tmp_path / "s")]
    assert cli.main(argv) == 2
    assert "pip install -e '.[ray]'" in capsys.readouterr().err
    assert not (tmp_path / "s" / "runs").exists()  # refused before any work


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A local 2-CPU Ray cluster for the module (skips without the ray extra); its workers
    read RL policies from a folder whose SAC policy file is corrupt (how the failing-run
    test makes a run fail remotely). Starting it takes ~10 s: the tests using it are slow."""
    ray = pytest.importorskip("ray", reason="the ray extra is not installed")
    bad = tmp_path_factory.mktemp("bad-policies")
    (bad / "sac").mkdir()
    (bad / "sac" / "policy.zip").write_bytes(b"not a zip file")
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        object_store_memory=128 * 1024**2,
        runtime_env={"env_vars": {"AUV_GYM_RL_DIR": str(bad), "AUV_GYM_TRUST_POLICIES": "1"}},
    )
    yield {"address": ray.get_runtime_context().gcs_address, "bad_policies": bad}
    ray.shutdown()


def _scenario(short_scenario, methods: tuple[str, ...] = SHORT["methods"]) -> Path:
    return short_scenario("short.toml", **{**SHORT, "methods": methods})


def _runs(out: Path) -> dict[str, tuple[dict, pd.DataFrame]]:
    runs = {}
    for summary in sorted(out.glob("runs/*/seed*/summary.json")):
        data = json.loads(summary.read_text())
        data.pop("provenance")
        steps = pd.read_csv(summary.parent / "steps.csv.gz").drop(columns=TIMING_COLUMNS)
        runs[str(summary.parent.relative_to(out))] = (data, steps)
    return runs


@pytest.mark.slow
def test_ray_sweep_gives_the_local_sweeps_results(
    tmp_path,
    cluster,  # noqa: ARG001 (starts the local cluster)
    short_scenario,
):
    scenario = _scenario(short_scenario)
    local, remote = tmp_path / "local", tmp_path / "ray"
    assert cli.main(["run", str(scenario), "--out", str(local), "--jobs", "1"]) == 0
    assert cli.main(["run", str(scenario), "--out", str(remote), "--executor", "ray"]) == 0
    a, b = _runs(local), _runs(remote)
    assert sorted(a) == sorted(b) and len(a) == 4
    for key, (summary, steps) in a.items():
        assert b[key][0] == summary, key  # every metric, the realisation, the hash
        pd.testing.assert_frame_equal(b[key][1], steps, check_exact=True)
    assert not list(remote.glob("runs/*/seed*/.lock"))
    assert cli.main(["table", str(remote)]) == 0 and cli.main(["table", str(local)]) == 0
    tables = [pd.read_csv(folder / "table.csv") for folder in (local, remote)]
    timing = [c for c in tables[0] if "_ms" in c or c in ("built_command", "built_date")]
    pd.testing.assert_frame_equal(tables[0].drop(columns=timing), tables[1].drop(columns=timing))


@pytest.mark.slow
def test_killed_ray_sweep_resumes(tmp_path, cluster, short_scenario):
    """SIGKILL the driver (a second process on the same cluster) after its first finished
    run; a rerun executes only the runs without a summary and leaves the finished ones."""
    scenario, out = _scenario(short_scenario), tmp_path / "sweep"
    cmd = [sys.executable, "-m", "benchmarks.cli", "run", str(scenario), "--out", str(out)]
    cmd += ["--executor", "ray", "--address", cluster["address"], "--seeds", "4"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 240
    while not list(out.glob("runs/*/seed*/summary.json")) and time.time() < deadline:
        time.sleep(0.1)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = {p: p.stat().st_mtime_ns for p in out.glob("runs/*/seed*/summary.json")}
    assert 1 <= len(done) < 8, "the sweep was not killed midway"
    rerun = ["run", str(scenario), "--out", str(out), "--executor", "ray", "--seeds", "4"]
    assert cli.main(rerun) == 0
    assert len(list(out.glob("runs/*/seed*/summary.json"))) == 8
    assert all(p.stat().st_mtime_ns == t for p, t in done.items())  # not run again
    assert not list(out.glob("runs/*/seed*/.lock"))


@pytest.mark.slow
def test_failing_ray_run_is_reported_with_its_traceback(
    tmp_path, cluster, monkeypatch, capsys, short_scenario
):
    """The workers' rl-sac policy file is corrupt: the run fails on the worker, the driver
    writes its traceback into the run folder and exits 2 naming the run."""
    pytest.importorskip("stable_baselines3", reason="rl-sac needs the rl extra")
    monkeypatch.setenv("AUV_GYM_RL_DIR", str(cluster["bad_policies"]))
    monkeypatch.setenv("AUV_GYM_TRUST_POLICIES", "1")  # trusted, but corrupt
    scenario, out = _scenario(short_scenario, ("rl-sac",)), tmp_path / "sweep"
    argv = ["run", str(scenario), "--out", str(out), "--executor", "ray", "--seeds", "1"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "run rl-sac seed 0 failed" in err and "error.txt" in err
    trace = (out / "runs/rl-sac/seed0/error.txt").read_text()
    assert "Traceback" in trace and "policy.zip" in trace
    assert not (out / "runs/rl-sac/seed0/summary.json").exists()
    assert not list(out.glob("runs/*/seed*/.lock"))


@pytest.mark.slow
def test_a_grid_on_ray_fills_the_folders_a_local_grid_does(
    tmp_path,
    cluster,  # noqa: ARG001 (starts the local cluster)
    short_scenario,
):
    scenario = _scenario(short_scenario, ("no-gp",))
    grid = ["--grid", 'env.sensors=["ideal","white"]', "--seeds", "1"]
    for name, extra in (("local", ["--jobs", "1"]), ("ray", ["--executor", "ray"])):
        assert cli.main(["run", str(scenario), "--out", str(tmp_path / name), *grid, *extra]) == 0
    variants = sorted(p.parent.name for p in (tmp_path / "ray").glob("*/scenario.toml"))
    assert variants == ["sensors-ideal", "sensors-white"]
    for variant in variants:
        a, b = _runs(tmp_path / "local" / variant), _runs(tmp_path / "ray" / variant)
        assert a.keys() == b.keys() and all(a[k][0] == b[k][0] for k in a)
    assert cli.main(["table", str(tmp_path / "ray")]) == 0
    assert len(pd.read_csv(tmp_path / "ray" / "table.csv")) == 2


@pytest.mark.slow
def test_run_time_registered_methods_reach_ray_workers(
    tmp_path,
    cluster,  # noqa: ARG001 (starts the local cluster)
    short_scenario,
):
    """Issue #37: a method registered in the driver was unknown on a Ray node (a bare
    KeyError there). Its string form travels with each task and is registered again; one
    registered as a Python object is refused before any task, in one line."""
    from tests.test_plugins import check_registrations_travel

    path = short_scenario(
        "ray-pd.toml", name="ray-pd", cycles=0.03, methods=("spawned-pd",), seeds=2
    )
    check_registrations_travel(path, tmp_path, ["--executor", "ray"], {"executor": "ray"})
