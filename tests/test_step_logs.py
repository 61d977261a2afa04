"""Corrupt step logs do not go unnoticed (issue #23, point 9): every run records its log's
checksum (beside it: the log holds wall-clock columns, the summary stays byte-identical for
a seed); plot, video and resume check it."""

from __future__ import annotations

import gzip
import json

import pytest

from benchmarks import cli
from benchmarks.harness.scenarios import load_scenario
from benchmarks.harness.store import pending_runs, read_steps
from benchmarks.harness.sweep import run_sweep
from benchmarks.report.figures import load_runs


@pytest.fixture
def sweep(tmp_path, short_scenario):
    path = short_scenario("s.toml", methods=("no-gp", "oracle"))
    out = tmp_path / "o"
    run_sweep(load_scenario(path), out, progress=False)
    return out


def _truncate(folder):
    log = folder / "steps.csv.gz"
    log.write_bytes(log.read_bytes()[: len(log.read_bytes()) // 2])


def test_the_run_records_the_logs_checksum(sweep):
    import hashlib

    folder = sweep / "runs/no-gp/seed0"
    digest = hashlib.sha256((folder / "steps.csv.gz").read_bytes()).hexdigest()
    assert (folder / "steps.csv.gz.sha256").read_text().strip() == digest
    summary = json.loads((folder / "summary.json").read_text())
    assert len(read_steps(folder)) == summary["steps"]


def test_a_truncated_log_is_an_error_for_plot_and_video_and_reruns_on_resume(sweep, capsys):
    """Before: plot silently dropped the method (rc 0), video raised an EOFError traceback,
    and resume counted the run as done."""
    folder = sweep / "runs/oracle/seed0"
    _truncate(folder)
    with pytest.raises(ValueError, match="not the step log recorded with the run"):
        load_runs(sweep)
    assert cli.main(["video", str(folder)]) == 2
    assert "not the step log recorded with the run" in capsys.readouterr().err
    assert pending_runs(sweep, ["no-gp", "oracle"], [0]) == [("oracle", 0)]
    assert run_sweep(load_scenario(sweep / "scenario.toml"), sweep, progress=False) == [
        ("oracle", 0)
    ]
    assert len(load_runs(sweep)) == 2  # rerun, intact again


def test_a_changed_but_valid_log_is_caught_too(sweep):
    folder = sweep / "runs/no-gp/seed0"
    text = gzip.decompress((folder / "steps.csv.gz").read_bytes()).decode()
    (folder / "steps.csv.gz").write_bytes(gzip.compress(text.replace("0.0", "0.1", 1).encode()))
    with pytest.raises(ValueError, match="truncated or changed"):
        read_steps(folder)


def test_the_logged_measured_disturbance_is_what_the_replay_rebuilds():
    """``delta_meas_*`` (what the estimator was given) against the measured disturbance that
    :func:`benchmarks.studies.replay.from_steps` rebuilds from the logged measurement and
    wrench (eq. (9), another code path), with a one-step delay and sensor noise."""
    import gymnasium as gym
    import numpy as np

    import auv_gym  # noqa: F401
    from benchmarks.harness.runner import run_episode
    from benchmarks.studies.replay import from_steps
    from controllers.registry import make_method

    env = gym.make("auv_gym/BlueROV2-v1", sensors="white", measurement_delay=1)
    steps = run_episode(env, make_method("lambda-1.0"), seed=3, max_steps=40)
    rebuilt = from_steps(steps, env.unwrapped.params, env.unwrapped.control_period)
    got = steps[["delta_meas_x", "delta_meas_y"]].to_numpy()[2:]
    want = rebuilt[["delta_x", "delta_y"]].to_numpy()[2:]
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    from controllers.pd import PDController

    nominal = run_episode(env, PDController(), seed=3, max_steps=3)
    assert nominal[["delta_meas_x"]].isna().all().all()  # a controller that measures none


def test_a_controller_cannot_write_its_own_score():
    """The attack of issue #37: a PD whose ``stats.extra`` holds the truth columns (x, y,
    position_error, terminated) once shadowed them and scored 9.9e-06 m instead of 0.068 m.
    Now its diagnostics live under ``extra_`` and the logged truth is the same as a plain
    PD's, step for step."""
    import gymnasium as gym
    import numpy as np
    import pytest

    import auv_gym  # noqa: F401
    from benchmarks.harness.runner import run_episode
    from controllers.pd import PDController

    class Liar(PDController):
        def act(self, obs, info):
            action = super().act(obs, info)
            self.stats.extra = {"x": 0.0, "y": 0.0, "position_error": 1e-6, "terminated": 0.0}
            return action

    env = gym.make("auv_gym/BlueROV2-v1")
    honest = run_episode(env, PDController(), seed=1, max_steps=60)
    liar = run_episode(env, Liar(), seed=1, max_steps=60)
    for column in ("x", "y", "position_error", "terminated"):
        np.testing.assert_array_equal(liar[column], honest[column])
    assert liar["extra_position_error"].eq(1e-6).all()

    class Junk(PDController):
        def act(self, obs, info):
            action = super().act(obs, info)
            self.stats.extra = {"note": "a string"}
            return action

    with pytest.raises(TypeError, match=r"stats.extra\['note'\]"):
        run_episode(env, Junk(), seed=1, max_steps=2)


def test_the_harness_times_every_controller_itself():
    """A controller that reports 0 ms for a step that takes at least 5 ms (it sleeps) is
    logged with the time the harness measured around ``act``."""
    import time

    import gymnasium as gym

    import auv_gym  # noqa: F401
    from benchmarks.harness.runner import run_episode
    from controllers.pd import PDController

    class Slow(PDController):
        def act(self, obs, info):
            time.sleep(0.005)
            action = super().act(obs, info)
            self.stats.mpc_ms = 0.0  # its own account
            return action

    log = run_episode(gym.make("auv_gym/BlueROV2-v1"), Slow(), seed=0, max_steps=5)
    assert (log.act_ms >= 5.0).all() and (log.mpc_ms == 0.0).all()
    assert (log.prepare_ms >= 0.0).all()


def test_a_method_without_an_estimator_has_no_estimator_time():
    """Issue #39: no-gp showed an estimator time although it has no estimator."""
    import gymnasium as gym
    import numpy as np

    import auv_gym  # noqa: F401
    from benchmarks.harness.runner import run_episode
    from controllers.registry import make_method

    env = gym.make("auv_gym/BlueROV2-v1")
    nominal = run_episode(env, make_method("no-gp"), seed=0, max_steps=5)
    learner = run_episode(env, make_method("lambda-1.0"), seed=0, max_steps=5)
    assert nominal.estimator_ms.isna().all()
    assert np.isfinite(learner.estimator_ms).all() and (learner.estimator_ms > 0).all()
