"""Training setups as files (benchmarks/rl/hyperparams): each shipped family's entry gives
the setup its policy was trained with -- checked against the policy's own train.json, the
record the training wrote -- and the loader refuses what it would otherwise ignore."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3", reason="the rl extra is not installed")

from benchmarks import cli
from benchmarks.harness.errors import UsageError
from benchmarks.rl.conf import HYPERPARAMS, load_conf
from benchmarks.rl.train import _env_layout, algo_settings, from_conf
from controllers.rl import POLICIES


@pytest.mark.parametrize("family", ["ppo", "sac", "ppo-extras"])
def test_a_shipped_familys_entry_is_the_setup_of_its_policy(family):
    facts = json.loads((POLICIES / family / "train.json").read_text())
    kwargs = from_conf(load_conf(HYPERPARAMS / f"{facts['algo']}.yml", family))
    assert kwargs["algo"] == facts["algo"]
    assert kwargs["timesteps"] == facts["timesteps"] and kwargs["envs"] == facts["envs"]
    assert list(kwargs["extras"]) == facts["observation_extras"]
    assert kwargs["alive_bonus"] == facts["alive_bonus"]
    if "scenes" in facts:  # recorded since the policies of issue #26
        kinds, vehicles, places = _env_layout(
            kwargs["envs"], kwargs["sensors"], kwargs["dofs"], kwargs["scenes"]
        )
        assert (kinds, vehicles, places) == (facts["sensors"], facts["dofs"], facts["scenes"])
        assert kwargs["frame_stack"] == facts["frame_stack"]
        assert kwargs["norm_reward"] == facts["norm_reward"]
        want = algo_settings(
            facts["algo"],
            facts["timesteps"],
            facts["hyperparams"],
            facts["train_freq"],
            facts["gradient_steps"],
        )
        assert kwargs["algo_kwargs"] == want


def _write(tmp_path: Path, text: str, name: str = "ppo.yml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, message",
    [
        ("f:\n  n_timesteps: 10\n  n_step: 64\n", "unknown key.*n_step"),
        ("f:\n  training_env: {scene: [water]}\n", "training_env takes"),
        ("f:\n  normalize: \"{'norm_obs': True}\"\n", "normalize is a table"),
        ("f:\n  policy: CnnPolicy\n", "MlpPolicy"),
        ("f:\n  n_timesteps: -5\n", "positive integer"),
        ("g:\n  n_steps: 64\n", "no entry 'f'"),
    ],
)
def test_the_loader_refuses_what_it_would_ignore(tmp_path, text, message):
    with pytest.raises(UsageError, match=message):
        load_conf(_write(tmp_path, text), "f")


def test_an_algorithm_argument_is_taken_and_the_file_is_named(tmp_path):
    path = _write(tmp_path, "f:\n  n_timesteps: !!float 2e3\n  n_steps: 64\n  ent_coef: 0.01\n")
    conf = load_conf(path, "f")
    assert conf.timesteps == 2000 and conf.algo_kwargs == {"n_steps": 64, "ent_coef": 0.01}
    assert len(conf.sha256) == 64 and conf.file == path
    with pytest.raises(UsageError, match="named for its algorithm"):
        load_conf(_write(tmp_path, "f: {}\n", "other.yml"), "f")


def test_train_rl_with_a_conf_file_refuses_flags_it_sets(tmp_path, capsys):
    code = cli.main(
        [
            "train-rl",
            "--conf-file",
            str(HYPERPARAMS / "ppo.yml"),
            "--timesteps",
            "9",
            "--out",
            str(tmp_path / "x"),
        ]
    )
    assert code == 2 and "drop --timesteps" in capsys.readouterr().err


@pytest.mark.slow
def test_train_rl_from_a_file_records_it(tmp_path):
    conf = _write(
        tmp_path,
        "tiny:\n  n_timesteps: 256\n  n_envs: 1\n  n_steps: 128\n  batch_size: 64\n"
        "  training_env: {alive_bonus: 1.0}\n",
    )
    assert (
        cli.main(
            ["train-rl", "--conf-file", str(conf), "--family", "tiny", "--out", str(tmp_path / "p")]
        )
        == 0
    )
    facts = json.loads((tmp_path / "p" / "train.json").read_text())
    assert facts["conf_file"]["family"] == "tiny"
    assert facts["conf_file"]["sha256"] == load_conf(conf, "tiny").sha256
    assert facts["algo_kwargs"] == {"n_steps": 128, "batch_size": 64}
