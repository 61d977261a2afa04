"""The auv-bench harness end to end on a 5-second scenario."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmarks import cli
from benchmarks.harness.job import run_one
from benchmarks.harness.scenarios import ScenarioError, list_scenarios, load_scenario
from benchmarks.harness.store import pending_runs
from controllers.methods import METHODS

#: the short scenario of these tests: 5 s of lemniscate with the paper disturbance
SHORT = {
    "description": "5 s lemniscate with the paper disturbance",
    "cycles": 0.12,
    "reset_noise_scale": 0.02,
    "methods": ("no-gp", "oracle"),
    "seeds": 2,
}


def _scenario(short_scenario, path: str = "short.toml", **changes) -> Path:
    """SHORT written to ``path`` (in tmp_path), with ``changes`` to the writer's keywords."""
    return short_scenario(path, **{**SHORT, **changes})


def test_cli_end_to_end(tmp_path, short_scenario):
    out = tmp_path / "sweep"
    assert cli.main(["run", str(_scenario(short_scenario)), "--out", str(out), "--jobs", "1"]) == 0
    assert cli.main(["table", str(out)]) == 0
    for method in ("no-gp", "oracle"):
        for seed in (0, 1):
            folder = out / "runs" / method / f"seed{seed}"
            for name in ("steps.csv.gz", "summary.json", "timing.json"):
                assert (folder / name).is_file()
    table = pd.read_csv(out / "table.csv")
    for column in (
        "method",
        "prediction_error",
        "prediction_improvement_pct",
        "trajectory_error",
        "trajectory_improvement_pct",
        "tracking_error",
        "estimator_ms",
        "mpc_ms",
        "paper_trajectory_error",
        "trajectory_error_ci95",
    ):
        assert column in table.columns
    assert list(table.method) == ["no-gp", "oracle"]
    assert table.trajectory_error.notna().all() and (table.trajectory_error > 0).all()
    assert table.set_index("method").trajectory_improvement_pct["no-gp"] == 0.0
    md = (out / "table.md").read_text()
    assert "| no-gp |" in md and "trajectory error [m]" in md
    steps = pd.read_csv(out / "runs" / "oracle" / "seed0" / "steps.csv.gz")
    assert len(steps) == 101 and steps.position_error.notna().all()
    # plot's options: another folder, one seed, another axis (figures need only the logs)
    figures = tmp_path / "figures"
    assert cli.main(["plot", str(out), "--out", str(figures), "--seed", "1", "--axis", "y"]) == 0
    assert (figures / "fig5_trajectories.png").is_file() and not (out / "figures").exists()
    assert cli.main(["plot", str(out), "--axis", "roll"]) == 2


def test_resume_runs_only_missing_and_table_matches(tmp_path, short_scenario):
    scenario = _scenario(short_scenario)
    full, partial = tmp_path / "full", tmp_path / "partial"
    cli.main(["run", str(scenario), "--out", str(full), "--jobs", "1"])
    # An interrupted sweep: only the first run finished; a half-written second run left a
    # step log but no summary.
    run_one(str(scenario), "no-gp", 0, str(partial))
    (partial / "scenario.toml").write_text(scenario.read_text())
    stale = partial / "runs" / "no-gp" / "seed1"
    stale.mkdir(parents=True)
    (stale / "steps.csv.gz").write_bytes(b"partial")
    assert pending_runs(partial, ["no-gp", "oracle"], [0, 1]) == [
        ("no-gp", 1),
        ("oracle", 0),
        ("oracle", 1),
    ]
    before = (partial / "runs" / "no-gp" / "seed0" / "summary.json").stat().st_mtime_ns
    cli.main(["run", str(scenario), "--out", str(partial), "--jobs", "1"])
    after = (partial / "runs" / "no-gp" / "seed0" / "summary.json").stat().st_mtime_ns
    assert before == after  # the finished run was not executed again
    cli.main(["table", str(full)])
    cli.main(["table", str(partial)])
    cols = ["method", "prediction_error", "trajectory_error", "tracking_error", "failures"]
    pd.testing.assert_frame_equal(
        pd.read_csv(full / "table.csv")[cols], pd.read_csv(partial / "table.csv")[cols]
    )


def test_same_seed_gives_byte_identical_summaries(tmp_path, short_scenario):
    scenario = _scenario(short_scenario)
    a, b = tmp_path / "a", tmp_path / "b"
    run_one(str(scenario), "oracle", 1, str(a))
    run_one(str(scenario), "oracle", 1, str(b))
    path = Path("runs") / "oracle" / "seed1" / "summary.json"
    assert (a / path).read_bytes() == (b / path).read_bytes()
    c = tmp_path / "c"
    run_one(str(scenario), "oracle", 0, str(c))
    assert (c / "runs/oracle/seed0/summary.json").read_bytes() != (a / path).read_bytes()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ("colour = 3", "unknown key 'colour'"),
        ("[controller]\nparams = 4", "'params' must be str"),
        ("[paper]\nmagic = { trajectory = 1.0 }", "unknown method 'magic'"),
    ],
)
def test_bad_scenario_files_give_one_line_error_exit_2(tmp_path, extra, message, short_scenario):
    path = _scenario(short_scenario, extra=extra)
    proc = subprocess.run(
        [sys.executable, "-m", "benchmarks.cli", "run", str(path), "--out", str(tmp_path / "x")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_unknown_method_in_scenario_and_cli(short_scenario):
    bad = _scenario(short_scenario, "bad.toml", methods=("no-gp", "lqr"))
    with pytest.raises(ScenarioError, match="unknown method 'lqr'"):
        load_scenario(bad)
    assert cli.main(["run", "no-such-scenario"]) == 2


def test_shipped_scenarios_load_and_cover_table_ii():
    assert {"paper-sim", "pool-tether", "current", "mismatch"} <= set(list_scenarios())
    paper = load_scenario("paper-sim")
    table_ii = [
        "ideal",
        "no-gp",
        "mhe-mpc",
        "gp-mpc",
        "fast-agp",
        "lambda-1.0",
        "lambda-0.8",
        "lambda-0.6",
        "df-gp",
    ]
    assert set([*table_ii, "df-gp-qp", "oracle"]) <= set(paper.methods)
    assert set(paper.methods) <= set(METHODS)
    assert paper.paper["df-gp"]["trajectory"] == 0.0285


# ---------------------------------------------------------------- integrity (issue 11)
def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_sweep_of_another_scenario_version_is_refused_unless_forced(
    tmp_path, capsys, short_scenario
):
    out = tmp_path / "sweep"
    first = _scenario(short_scenario)
    assert cli.main(["run", str(first), "--out", str(out), "--jobs", "1", "--seeds", "1"]) == 0
    edited = tmp_path / "edited.toml"
    edited.write_text(first.read_text().replace('disturbance = "paper"', 'disturbance = "zero"'))
    capsys.readouterr()
    assert cli.main(["run", str(edited), "--out", str(out), "--jobs", "1", "--seeds", "1"]) == 2
    assert "another scenario version" in _one_line_error(capsys)
    assert (out / "scenario.toml").read_text() == first.read_text()  # untouched
    assert (
        cli.main(["run", str(edited), "--out", str(out), "--jobs", "1", "--seeds", "1", "--force"])
        == 0
    )
    assert (out / "scenario.toml").read_text() == edited.read_text()  # the one that ran
    hashes = {
        json.loads(p.read_text())["scenario_hash"] for p in out.glob("runs/*/seed*/summary.json")
    }
    assert len(hashes) == 1


def test_summaries_carry_provenance_and_strict_json(tmp_path, short_scenario):
    out = tmp_path / "sweep"
    run_one(str(_scenario(short_scenario)), "no-gp", 0, str(out))
    text = (out / "runs/no-gp/seed0/summary.json").read_text()
    summary = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON {c}"))
    assert summary["prediction_error"] is None  # NaN -> null (no-gp predicts nothing)
    assert len(summary["scenario_hash"]) == 16
    prov = summary["provenance"]
    assert {"version", "commit", "packages", "command"} <= set(prov)
    assert {"python", "mujoco", "numpy", "casadi", "gymnasium"} <= set(prov["packages"])


def test_unreadable_summary_means_not_done(tmp_path):
    out = tmp_path / "sweep"
    folder = out / "runs" / "no-gp" / "seed0"
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text('{"method": "no-gp", "traj')  # cut off
    assert pending_runs(out, ["no-gp"], [0]) == [("no-gp", 0)]


def test_seed_lists_ranges_and_table_provenance(tmp_path, short_scenario):
    out = tmp_path / "sweep"
    scenario = _scenario(short_scenario)
    assert (
        cli.main(
            [
                "run",
                str(scenario),
                "--out",
                str(out),
                "--jobs",
                "1",
                "--methods",
                "no-gp",
                "--seeds",
                "3,5",
            ]
        )
        == 0
    )
    assert sorted(p.name for p in (out / "runs/no-gp").iterdir()) == ["seed3", "seed5"]
    assert (
        cli.main(
            [
                "run",
                str(scenario),
                "--out",
                str(out),
                "--jobs",
                "1",
                "--methods",
                "no-gp",
                "--seeds",
                "3-4",
            ]
        )
        == 0
    )
    assert sorted(p.name for p in (out / "runs/no-gp").iterdir()) == ["seed3", "seed4", "seed5"]
    assert cli.main(["table", str(out)]) == 0
    assert "Built by `auv-bench table" in (out / "table.md").read_text()
    table = pd.read_csv(out / "table.csv")
    assert {"built_command", "built_commit", "built_date", "built_scenario_hash"} <= set(table)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["run", "paper-sim", "--seed", "1"], "unrecognized arguments: --seed"),
        (["run", "paper-sim", "--seeds", "4-2"], "give a count N"),
        (["run", "paper-sim", "--seeds", "1,1"], "distinct"),
    ],
)
def test_cli_traps_are_one_line_errors(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    assert message in _one_line_error(capsys)


def test_unwritable_output_and_missing_logs_fail_before_running(tmp_path, capsys, short_scenario):
    blocker = tmp_path / "file"
    blocker.write_text("")
    scenario = _scenario(short_scenario)
    assert cli.main(["run", str(scenario), "--out", str(blocker / "sub"), "--jobs", "1"]) == 2
    assert "cannot write into" in _one_line_error(capsys)
    empty = tmp_path / "empty"
    (empty / "runs").mkdir(parents=True)
    (empty / "scenario.toml").write_text(_scenario(short_scenario).read_text())
    assert cli.main(["plot", str(empty)]) == 2
    assert "no step logs" in _one_line_error(capsys)


def test_version_and_thread_pinning(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0 and "auv-bench" in capsys.readouterr().out
    from threadpoolctl import threadpool_info

    from benchmarks.harness.job import pin_threads

    pin_threads()
    assert all(pool["num_threads"] == 1 for pool in threadpool_info())


def test_failing_run_surfaces_with_its_traceback(tmp_path, capsys, monkeypatch, short_scenario):
    from benchmarks.harness import job

    def boom(*_args, **_kwargs):
        raise RuntimeError("boom in the episode")

    monkeypatch.setattr(job, "run_episode", boom)
    scenario, out = _scenario(short_scenario), tmp_path / "sweep"
    assert cli.main(["run", str(scenario), "--out", str(out), "--jobs", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "run no-gp seed 0 failed" in err[-1] and "boom" in err[-1]
    trace = (out / "runs/no-gp/seed0/error.txt").read_text()
    assert "Traceback" in trace and "boom in the episode" in trace
    assert not (out / "runs/oracle/seed0/error.txt").exists()  # stopped at once
    assert cli.main(["run", str(scenario), "--out", str(out), "--jobs", "1", "--keep-going"]) == 2
    assert (out / "runs/oracle/seed1/error.txt").is_file()  # every run was tried
    assert "4 of 4 runs failed" in capsys.readouterr().err


@pytest.mark.parametrize(
    "env_line, message",
    [
        ('trajectory = "lemniscat"', "unknown trajectory 'lemniscat'"),
        ("dofs = 5", "dofs must be the integer 4 or 6"),
        ("control_period = -1.0", "control_period must be finite"),
        ('preview_times = ["a"]', "could not convert"),
    ],
)
def test_bad_env_values_fail_at_load_naming_file_and_table(tmp_path, env_line, message):
    path = tmp_path / "bad.toml"
    path.write_text(f'name = "bad"\n[env]\n{env_line}\n')
    with pytest.raises(ScenarioError, match=r"bad\.toml \[env\]") as exc:
        load_scenario(path)
    assert message in str(exc.value)
    assert cli.main(["check", str(path)]) == 2


def test_unsafe_scenario_names_are_refused(tmp_path):
    path = tmp_path / "evil.toml"
    path.write_text('name = "../../evil"\n')
    with pytest.raises(ScenarioError, match="safe identifier"):
        load_scenario(path)


def test_concurrent_sweeps_run_each_job_once(tmp_path, short_scenario):
    scenario, out = _scenario(short_scenario), tmp_path / "sweep"
    cmd = [
        sys.executable,
        "-m",
        "benchmarks.cli",
        "run",
        str(scenario),
        "--out",
        str(out),
        "--jobs",
        "1",
        "--seeds",
        "3",
    ]
    procs = [
        subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        for _ in range(2)
    ]
    outputs = [p.communicate(timeout=300)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs)
    ran = sum(int(o.split(": ")[1].split(" runs")[0]) for o in outputs)
    assert ran == 6  # 2 methods x 3 seeds, each executed by exactly one of the sweeps
    assert len(list(out.glob("runs/*/seed*/summary.json"))) == 6
    assert not list(out.glob("runs/*/seed*/.lock"))


def test_killing_the_parent_leaves_no_worker_behind(tmp_path, short_scenario):
    import os
    import signal
    import time

    scenario, out = _scenario(short_scenario), tmp_path / "orphans"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "benchmarks.cli",
            "run",
            str(scenario),
            "--out",
            str(out),
            "--jobs",
            "2",
            "--seeds",
            "40",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 120
    while not list(out.glob("runs/*/seed*/summary.json")) and time.time() < deadline:
        time.sleep(0.2)  # the workers are running
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()

    def survivors() -> list[int]:
        found = []
        for entry in Path("/proc").iterdir():
            if entry.name.isdigit():
                try:
                    if str(out).encode() in (entry / "cmdline").read_bytes():
                        found.append(int(entry.name))
                except OSError:
                    pass
        return found

    deadline = time.time() + 10
    while survivors() and time.time() < deadline:
        time.sleep(0.2)
    assert survivors() == []


def test_table_paired_differences_against_a_hand_computed_t_interval(tmp_path, short_scenario):
    from scipy import stats

    out, scenario = tmp_path / "sweep", _scenario(short_scenario)
    assert cli.main(["run", str(scenario), "--out", str(out), "--jobs", "1", "--seeds", "3"]) == 0
    assert cli.main(["table", str(out)]) == 0
    err = {
        m: [
            json.loads((out / f"runs/{m}/seed{s}/summary.json").read_text())["trajectory_error"]
            for s in range(3)
        ]
        for m in ("no-gp", "oracle")
    }
    d = np.array(err["oracle"]) - np.array(err["no-gp"])
    half = stats.t.ppf(0.975, 2) * d.std(ddof=1) / np.sqrt(3)
    row = pd.read_csv(out / "table.csv").set_index("method").loc["oracle"]
    assert row.traj_diff_vs_no_gp == pytest.approx(d.mean(), rel=1e-4)
    assert row.traj_diff_vs_no_gp_ci95 == pytest.approx(half, rel=1e-3)
    assert np.isnan(
        pd.read_csv(out / "table.csv").set_index("method").loc["no-gp"].traj_diff_vs_no_gp
    )
    assert "Δ traj. vs no-gp [m]" in (out / "table.md").read_text()


def test_seeds_draw_the_declared_ranges_and_methods_share_them(tmp_path, short_scenario):
    path = _scenario(
        short_scenario,
        "ranged.toml",
        env="disturbance_kwargs = { max_force = { uniform = [2.0, 4.0] } }",
    )
    out = tmp_path / "sweep"
    assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1", "--seeds", "3"]) == 0
    drawn = {
        (m, s): json.loads((out / f"runs/{m}/seed{s}/summary.json").read_text())[
            "disturbance_realisation"
        ]["max_force"]
        for m in ("no-gp", "oracle")
        for s in range(3)
    }
    assert all(2.0 <= v <= 4.0 for v in drawn.values())
    assert len({drawn["no-gp", s] for s in range(3)}) == 3  # a new realisation per seed
    assert all(drawn["no-gp", s] == drawn["oracle", s] for s in range(3))  # paired
    # the step log's true disturbance is the paper's sine with the amplitude drawn
    for s in range(3):
        log = pd.read_csv(out / f"runs/no-gp/seed{s}/steps.csv.gz")
        t = log.time - 0.05  # the value held over a step is taken at its start
        expected = 2 * drawn["no-gp", s] * np.sin(2 * np.pi * t / 10.0)
        np.testing.assert_allclose(log.delta_x, expected, atol=1e-6)
    assert cli.main(["table", str(out)]) == 0
    assert "Each seed draws max_force in [2, 4]" in (out / "table.md").read_text()


def test_prediction_error_and_figures_divide_by_the_controllers_model_inertia(
    tmp_path, monkeypatch, short_scenario
):
    """Under model mismatch (plant von Benzon 2022, controller Table I) the table's prediction
    error and Fig. 3/4 both use the controller's inertia, not the plant's or a constant."""
    from auv_gym.params import get_params
    from benchmarks.report import figures

    path = _scenario(
        short_scenario,
        "mismatch.toml",
        cycles=0.3,
        env='params = "von_benzon_2022"',
        methods=("last-delta",),
        extra='[controller]\nparams = "table_i"',
    )
    out = tmp_path / "sweep"
    assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1", "--seeds", "1"]) == 0
    model = get_params("table_i").mass_4dof
    assert not np.allclose(model, get_params("von_benzon_2022").mass_4dof)
    summary = json.loads((out / "runs/last-delta/seed0/summary.json").read_text())
    assert summary["model_mass_4dof"] == pytest.approx(model.tolist())
    log = pd.read_csv(out / "runs/last-delta/seed0/steps.csv.gz")
    late = log[log.time > 10.0]
    expected_x = np.mean(np.abs(late.delta_pred_x - late.delta_model_x)) / model[0]
    assert summary["prediction_error_x"] == pytest.approx(expected_x, rel=1e-6)  # csv: 9 digits
    captured = {}
    monkeypatch.setattr(
        figures, "_save", lambda fig, _out_dir, name, *_a: captured.update({name: fig})
    )
    figures.make_figures(out)
    truth_line = captured["fig3_predictions.png"].axes[0].lines[0]
    np.testing.assert_allclose(truth_line.get_ydata(), log.delta_model_x / model[0])


def test_list_shows_disturbances_trajectories_and_plugins(capsys):
    """Issue #39: ``auv-bench list`` showed no disturbances and no trajectories."""
    from auv_gym.disturbances import DISTURBANCES
    from auv_gym.trajectories import TRAJECTORIES
    from controllers.pd import PDController
    from controllers.registry import register_method, unregister_method

    register_method("my-listed-pd", lambda _name: PDController())
    try:
        assert cli.main(["list"]) == 0
    finally:
        unregister_method("my-listed-pd")
    out = capsys.readouterr().out
    assert "disturbances (env keyword disturbance=):" in out
    for name in [*DISTURBANCES, *TRAJECTORIES]:
        assert f"\n  {name} " in out
    assert "my-listed-pd" in out and "(plugin)" in out


def test_a_scenario_with_nothing_random_says_so(tmp_path):
    """Issue #39: a scenario with nothing random gave bit-identical seeds while the table
    and check said 'Each seed draws ... the noise anew'. Each source of randomness is now
    named only when present (a deterministic sine: none; the paper's disturbance: its own
    noise; the BlueROV2 sensors: theirs)."""
    from benchmarks.harness.scenarios import describe_randomness

    def scenario(env: str):
        path = tmp_path / "s.toml"
        path.write_text(f'name = "s"\n[env]\n{env}\n[run]\nmethods = ["no-gp"]\n')
        return load_scenario(path)

    calm = 'disturbance = "sine"\ndisturbance_kwargs = { amplitude = 3.0, period = 10.0 }'
    assert describe_randomness(scenario(calm)).startswith("Nothing in this scenario is random")
    noisy = describe_randomness(scenario('disturbance = "paper"'))
    assert "the disturbance's noise" in noisy and "sensor" not in noisy
    sensed = describe_randomness(scenario(calm + '\nsensors = "bluerov2"'))
    assert sensed == "Each seed draws the sensor noise anew."


def test_a_resumed_sweep_with_nothing_left_says_so(tmp_path, short_scenario, capsys):
    """Issue #39: a resumed sweep printed '0 runs in 0.0 s'."""
    path = short_scenario("short.toml", name="short", methods=("no-gp",), seeds=2)
    out = tmp_path / "o"
    assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1"]) == 0
    capsys.readouterr()
    assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1"]) == 0
    assert "nothing to run, every requested run is done (2 in" in capsys.readouterr().out


def test_help_prints_plain_text_not_rest(capsys):
    """Issue #39: --help printed the docstrings' raw reST (double backticks, :func: roles)."""
    from benchmarks.harness.helptext import plain

    assert plain("see ``x`` and :func:`~a.b.f`, :mod:`m`") == "see x and a.b.f, m"
    assert plain("Usage::\n\n    auv-bench list") == "Usage:\n\n    auv-bench list"
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = capsys.readouterr().out
    assert "``" not in text and ":func:" not in text and "auv-bench run" in text
    assert "Usage:\n" in text and "::" not in text


def test_the_table_says_the_papers_prediction_error_is_another_metric():
    """Issue #39: the table set the paper's prediction error (another metric) beside ours
    with no caveat."""
    from benchmarks.report.tables import to_markdown

    ours = to_markdown(pd.DataFrame(columns=["seeds"]), load_scenario("paper-sim"))
    assert "not the same quantity" in ours
    theirs = to_markdown(pd.DataFrame(columns=["seeds"]), load_scenario("paper-sim-authors"))
    assert "not the same quantity" not in theirs and "as the authors computed" in theirs


def test_a_table_of_copies_prints_no_interval_nor_paired_test(tmp_path, short_scenario):
    """Issue #39, item 2: a deterministic scenario's table printed '0.05033 +- 0' and a
    paired difference 'the seeds resolve'. Two seeds that are copies now give means only."""
    path = short_scenario(
        "calm.toml", name="calm", disturbance=None, methods=("no-gp", "oracle"), seeds=2
    )
    out = tmp_path / "o"
    assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1"]) == 0
    assert cli.main(["table", str(out)]) == 0
    text = (out / "table.md").read_text()
    assert "**1 realisation**: the 2 seeds are copies of one run" in text
    rows = [line for line in text.splitlines() if line.startswith(("| no-gp", "| oracle"))]
    assert len(rows) == 2 and not any("±" in line for line in rows)
    noisy = short_scenario("noisy.toml", name="noisy", methods=("no-gp",), seeds=2)
    out2 = tmp_path / "o2"
    assert cli.main(["run", str(noisy), "--out", str(out2), "--jobs", "1"]) == 0
    assert cli.main(["table", str(out2)]) == 0
    assert "1 realisation" not in (out2 / "table.md").read_text()


def test_list_json_has_every_section_and_marks_plugins(capsys):
    """Issue #39, item 3: ``auv-bench list --json`` (scenarios, methods, disturbances,
    trajectories, executors), plugins marked; the text form shows the executors too."""
    import json

    from controllers.pd import PDController
    from controllers.registry import register_method, unregister_method

    register_method("json-listed-pd", lambda _name: PDController())
    try:
        assert cli.main(["list", "--json"]) == 0
        data = json.loads(capsys.readouterr().out)
    finally:
        unregister_method("json-listed-pd")
    assert set(data) == {"scenarios", "methods", "disturbances", "trajectories", "executors"}
    by_name = {m["name"]: m for m in data["methods"]}
    assert by_name["json-listed-pd"]["origin"] == "plugin"
    assert by_name["df-gp"]["origin"] == "built-in"
    assert {e["name"] for e in data["executors"]} == {"local", "ray"}
    assert {"lemniscate", "hover"} <= {t["name"] for t in data["trajectories"]}
    assert cli.main(["list"]) == 0
    assert "executors (auv-bench run --executor):" in capsys.readouterr().out


def test_the_table_step_column_is_the_harness_timing(tmp_path, short_scenario):
    """Issue #37: the ms columns were the controller's own account. ``act_ms`` in the table
    is the mean of the harness-timed act() of each run's timing.json."""
    import json

    path = short_scenario("t.toml", name="t", methods=("no-gp",), seeds=2)
    out = tmp_path / "o"
    assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1"]) == 0
    assert cli.main(["table", str(out)]) == 0
    timings = [
        json.loads((out / "runs" / "no-gp" / f"seed{s}" / "timing.json").read_text())
        for s in (0, 1)
    ]
    table = pd.read_csv(out / "table.csv").set_index("method")
    want = sum(t["act_ms_mean"] for t in timings) / 2
    assert table.loc["no-gp", "act_ms"] == pytest.approx(want, rel=1e-5)
    assert "| step [ms] |" in (out / "table.md").read_text()
