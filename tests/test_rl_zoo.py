"""rl-zoo3 reruns the shipped training setups (benchmarks/rl/zoo.py): its files are the family
files exported, ``import auv_gym`` registers the training env's id without importing it, an
env takes its layout slot from its first seed, and ``rl_zoo3.train`` trains the policy that
``train-rl`` trains, to the bit, on a short budget."""

from __future__ import annotations

import glob
import os
import pickle
import subprocess
import sys
import warnings
from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="the rl extra is not installed")

import yaml

from auv_gym import plugins
from benchmarks import cli
from benchmarks.harness.errors import UsageError
from benchmarks.rl.conf import HYPERPARAMS, load_conf
from benchmarks.rl.train import from_conf, make_training_env, train
from benchmarks.rl.zoo import ENV_ID, ZOO, LayoutEnv, write_zoo_conf, zoo_hyperparams

#: Every family of the family files, with its algorithm.
FAMILIES = {
    family: algo
    for algo in ("ppo", "sac")
    for family in yaml.safe_load((HYPERPARAMS / f"{algo}.yml").read_text())
}
ROOT = Path(__file__).resolve().parents[1]


def test_there_is_one_zoo_file_per_family():
    assert sorted(p.stem for p in ZOO.glob("*.yml")) == sorted(FAMILIES)


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_a_zoo_file_is_its_family_entry_exported(family, tmp_path):
    conf = load_conf(HYPERPARAMS / f"{FAMILIES[family]}.yml", family)
    fresh = write_zoo_conf(conf, tmp_path / f"{family}.yml")
    committed = ZOO / f"{family}.yml"
    assert committed.read_text() == fresh.read_text()
    # read as rl-zoo3 reads it: the entry of the env id; the settings are the family's
    entry = yaml.safe_load(committed.read_text())[ENV_ID]
    kwargs = from_conf(conf)
    assert entry["n_timesteps"] == kwargs["timesteps"] and entry["n_envs"] == kwargs["envs"]
    assert entry["normalize"] == {"norm_obs": True, "norm_reward": kwargs["norm_reward"]}
    assert "frame_stack" not in entry  # rl-zoo3's VecFrameStack pads with zeros
    assert entry["env_kwargs"]["frame_stack"] == kwargs["frame_stack"]
    assert entry["env_kwargs"]["residual"] == kwargs["residual"]
    assert entry["env_kwargs"]["scenes"] == list(kwargs["scenes"])
    zoo_keys = {"n_timesteps", "n_envs", "policy", "normalize", "env_kwargs"}
    assert {k: v for k, v in entry.items() if k not in zoo_keys} == kwargs["algo_kwargs"]
    assert zoo_hyperparams(conf) == {ENV_ID: entry}


def test_export_zoo_writes_the_file_and_needs_a_conf_file(tmp_path, capsys):
    out = tmp_path / "ppo.yml"
    cli.main(["train-rl", "--conf-file", str(HYPERPARAMS / "ppo.yml"), "--export-zoo", str(out)])
    assert out.read_text() == (ZOO / "ppo.yml").read_text()
    assert f"rl_zoo3.train --algo ppo --env {ENV_ID}" in capsys.readouterr().out
    assert cli.main(["train-rl", "--export-zoo", str(out)]) == 2
    assert "--export-zoo writes a --conf-file entry" in capsys.readouterr().err


def test_import_auv_gym_registers_the_training_id_and_imports_nothing_of_it():
    code = (
        "import sys, gymnasium as gym, auv_gym\n"
        f"spec = gym.spec({ENV_ID!r})\n"
        "print(spec.entry_point)\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('benchmarks', 'mujoco')))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split("\n")
    assert out[0] == "benchmarks.rl.zoo:make_env" and out[1] == "[]"


def test_register_envs_skips_a_malformed_id_and_a_taken_one_with_a_warning(monkeypatch):
    group = plugins.ENV_GROUP
    eps = [
        EntryPoint("not an id", "pkg.mod:make", group),
        EntryPoint("auv_gym/BlueROV2-v1", "pkg.mod:make", group),  # auv_gym's own id
        EntryPoint(ENV_ID, "benchmarks.rl.zoo:make_env", group),  # registered already
        EntryPoint("others/Scene-v0", "pkg.mod:make", group),
    ]
    monkeypatch.setattr(plugins, "installed", lambda g: eps if g == group else [])
    import gymnasium as gym

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            added = plugins.register_envs()
        finally:
            gym.registry.pop("others/Scene-v0", None)
    assert added == ["others/Scene-v0"]
    messages = [str(w.message) for w in caught]
    assert any("not an id" in m and "Malformed" in m for m in messages)
    assert any("auv_gym/BlueROV2-v1" in m and "registered already" in m for m in messages)
    assert not any(ENV_ID in m for m in messages)
    assert gym.spec("auv_gym/BlueROV2-v1").entry_point == "auv_gym.time_limit:make_env"


LAYOUT = {"slots": 4, "scenes": ["water", "water", "pool", "replica"], "alive_bonus": 1.0}


def test_a_layout_env_is_train_rls_env_of_its_slot():
    env = LayoutEnv(**LAYOUT, sensors=["ideal", "bluerov2"])
    assert env.slot is None
    obs, _ = env.reset(seed=102)  # env 2 of seed 100: train-rl's env 2, the pool
    assert env.slot == 2
    twin = make_training_env(102, (), 1.0, "bluerov2", 1, 6, "pool")
    want, _ = twin.reset(seed=102)
    np.testing.assert_array_equal(obs, want)
    action = np.full(env.action_space.shape, 0.3)
    for _ in range(5):
        got, reward, *_ = env.step(action)
        expected, expected_reward, *_ = twin.step(action)
        np.testing.assert_array_equal(got, expected)
        assert reward == expected_reward
    env.reset(seed=7)  # later resets keep the slot
    assert env.slot == 2 and env.unwrapped.config.dofs == 6
    unseeded = LayoutEnv(**LAYOUT)
    unseeded.reset()
    assert unseeded.slot == 0 and unseeded.unwrapped.config.dofs == 4


@pytest.mark.parametrize(
    "kwargs, message",
    [({"slots": 0}, "slots must be a positive integer"), ({"scenes": ["sea"]}, "scenes must")],
)
def test_a_layout_env_refuses_a_bad_layout(kwargs, message):
    with pytest.raises(UsageError, match=message):
        LayoutEnv(**kwargs)


@pytest.mark.parametrize(
    "family, budget, overrides",
    [
        ("ppo", 4096, {}),  # one rollout of 4 x 1024 steps and its update; frame stack 4
        ("residual-sac", 256, {"learning_starts": 128}),  # 64 gradient steps, MPC in the loop
    ],
)
def test_rl_zoo3_trains_the_policy_train_rl_trains(family, budget, overrides, tmp_path):
    pytest.importorskip("rl_zoo3", reason="rl-zoo3 is not installed (the zoo extra)")
    import stable_baselines3 as sb3

    algo, seed = FAMILIES[family], 100
    zoo = [sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", ENV_ID]
    zoo += ["--gym-packages", "auv_gym", "--conf-file", str(ZOO / f"{family}.yml")]
    zoo += ["--seed", str(seed), "--num-threads", "1", "--eval-freq", "-1", "--device", "cpu"]
    zoo += ["-n", str(budget), "-f", str(tmp_path / "zoo")]
    if overrides:
        zoo += ["--hyperparams", *(f"{k}:{v}" for k, v in overrides.items())]
    environ = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    subprocess.run(zoo, cwd=tmp_path, env=environ, check=True, capture_output=True)
    kwargs = from_conf(load_conf(HYPERPARAMS / f"{algo}.yml", family))
    kwargs["timesteps"] = budget
    kwargs["algo_kwargs"] = {**kwargs["algo_kwargs"], **overrides}
    ours = tmp_path / "ours"
    train(seed=seed, out=ours, eval_every=10**9, **kwargs)

    cls = {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]
    (zoo_policy,) = glob.glob(str(tmp_path / "zoo" / algo / "*" / "*.zip"))
    a = cls.load(ours / "policy.zip", device="cpu").policy.state_dict()
    b = cls.load(zoo_policy, device="cpu").policy.state_dict()
    assert a.keys() == b.keys()
    for name in a:
        assert a[name].equal(b[name]), name
    (zoo_norm,) = glob.glob(str(tmp_path / "zoo" / algo / "*" / "*" / "vecnormalize.pkl"))
    with open(ours / "vecnormalize.pkl", "rb") as f, open(zoo_norm, "rb") as g:
        mine, theirs = pickle.load(f), pickle.load(g)  # files this test wrote
    assert mine.obs_rms.count == theirs.obs_rms.count == pytest.approx(budget + 4, abs=1e-3)
    np.testing.assert_array_equal(mine.obs_rms.mean, theirs.obs_rms.mean)
    np.testing.assert_array_equal(mine.obs_rms.var, theirs.obs_rms.var)
