"""RL baseline smoke test (skipped without the rl extra)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip(
    "stable_baselines3", reason="the rl extra (torch, stable-baselines3) is not installed"
)

import auv_gym  # noqa: F401
from benchmarks.runner import run_episode
from benchmarks.train_rl import make_training_env, train
from controllers.rl import RLController


def test_sb3_env_checker_passes():
    from stable_baselines3.common.env_checker import check_env

    check_env(make_training_env(0), warn=False)


def test_sac_smoke_training_and_adapter(tmp_path):
    facts = train("sac", 500, seed=0, envs=1, out=tmp_path, eval_every=10_000)
    assert facts["timesteps"] == 500
    assert (tmp_path / "policy.zip").is_file() and (tmp_path / "vecnormalize.pkl").is_file()
    logs = []
    for _ in range(2):
        env = gym.make("auv_gym/BlueROV2-v0", trajectory_kwargs={"cycles": 0.1})
        logs.append(run_episode(env, RLController("sac", folder=tmp_path), seed=3))
        high = env.unwrapped.action_space.high
        env.close()
    actions = logs[0][["X", "Y", "Z", "Mz"]].to_numpy()
    assert np.all(np.isfinite(actions)) and np.all(np.abs(actions) <= high + 1e-6)
    np.testing.assert_array_equal(actions, logs[1][["X", "Y", "Z", "Mz"]].to_numpy())


def test_missing_policy_says_how_to_train(tmp_path):
    with pytest.raises(FileNotFoundError, match="auv-bench train-rl --algo sac"):
        RLController("sac", folder=tmp_path)


def test_adapter_builds_the_observation_extras_like_the_env():
    """A policy trained with observation_extras, benchmarked in a scenario whose env does not
    set them, gets the same vector the training env would have given (same seed, actions)."""
    from controllers.rl import with_extras

    extras = ("disturbance", "acceleration", "action")
    kwargs = {"disturbance": "paper", "measurement_delay": 1, "sensor_noise": True}
    plain = gym.make("auv_gym/BlueROV2-v0", **kwargs)
    rich = gym.make("auv_gym/BlueROV2-v0", observation_extras=extras, **kwargs)
    obs, info = plain.reset(seed=3)
    expected, _ = rich.reset(seed=3)
    np.testing.assert_array_equal(with_extras(obs, info, extras), expected)
    rng = np.random.default_rng(0)
    for _ in range(50):
        action = rng.uniform(-60, 60, 4)
        obs, *_, info = plain.step(action)
        expected, *_ = rich.step(action)
        np.testing.assert_array_equal(with_extras(obs, info, extras), expected)


def test_rl_summaries_record_which_policy_acted(tmp_path):
    """A run of an RL method names its policy by the SHA-256 of the policy file, so a table
    built from runs of two different policies can be told apart."""
    import hashlib
    import json

    from benchmarks.sweep import run_one
    from controllers.rl import policy_dir

    path = tmp_path / "short.toml"
    path.write_text(
        'name = "short"\n[env]\ntrajectory_kwargs = { cycles = 0.05 }\n'
        'disturbance = "paper"\n[run]\nmethods = ["rl-sac"]\n'
    )
    run_one(str(path), "rl-sac", 0, str(tmp_path / "out"))
    summary = json.loads((tmp_path / "out/runs/rl-sac/seed0/summary.json").read_text())
    digest = hashlib.sha256((policy_dir("sac") / "policy.zip").read_bytes()).hexdigest()
    assert summary["policy_sha256"] == digest[:16]
