"""RL baseline smoke test (skipped without the rl extra)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip(
    "stable_baselines3", reason="the rl extra (torch, stable-baselines3) is not installed"
)

import auv_gym  # noqa: F401
from auv_gym.params import get_params
from benchmarks.harness.errors import UsageError
from benchmarks.harness.runner import run_episode
from benchmarks.harness.scenarios import load_scenario
from benchmarks.rl.train import make_training_env, train
from controllers.base import ControlContext
from controllers.pd import PDController
from controllers.rl import RLController


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"extras": ("disturbance", "acceleration", "action")},
        {"frame_stack": 4},
        {"extras": ("disturbance",), "frame_stack": 2, "sensors": "bluerov2"},
    ],
)
def test_sb3_env_checker_passes_on_every_observation_option(options):
    from stable_baselines3.common.env_checker import check_env

    env = make_training_env(0, **options)
    check_env(env, warn=False)
    base = 24 + 4 * len(options.get("extras", ()))
    assert env.observation_space.shape == (options.get("frame_stack", 1) * base,)


@pytest.mark.slow
def test_sac_smoke_training_and_adapter(tmp_path):
    facts = train("sac", 500, seed=0, envs=1, out=tmp_path, eval_every=10_000)
    assert facts["timesteps"] == 500
    assert (tmp_path / "policy.zip").is_file() and (tmp_path / "vecnormalize.pkl").is_file()
    logs = []
    for _ in range(2):
        env = gym.make("auv_gym/BlueROV2-v1", trajectory_kwargs={"cycles": 0.1})
        logs.append(run_episode(env, RLController("sac", folder=tmp_path, trust=True), seed=3))
        high = env.unwrapped.action_space.high
        env.close()
    actions = logs[0][["X", "Y", "Z", "Mz"]].to_numpy()
    assert np.all(np.isfinite(actions)) and np.all(np.abs(actions) <= high + 1e-6)
    np.testing.assert_array_equal(actions, logs[1][["X", "Y", "Z", "Mz"]].to_numpy())


def test_missing_policy_says_how_to_train(tmp_path):
    with pytest.raises(FileNotFoundError, match="auv-bench train-rl --algo sac"):
        RLController("sac", folder=tmp_path, trust=True)


def test_adapter_builds_the_observation_extras_like_the_env():
    """A policy trained with observation_extras, benchmarked in a scenario whose env does not
    set them, gets the same vector the training env would have given (same seed, actions)."""
    from controllers.rl import with_extras

    extras = ("disturbance", "acceleration", "action")
    kwargs = {"disturbance": "paper", "measurement_delay": 1, "sensors": "white"}
    plain = gym.make("auv_gym/BlueROV2-v1", **kwargs)
    rich = gym.make("auv_gym/BlueROV2-v1", observation_extras=extras, **kwargs)
    obs, info = plain.reset(seed=3)
    expected, _ = rich.reset(seed=3)
    np.testing.assert_array_equal(with_extras(obs, info, extras), expected)
    rng = np.random.default_rng(0)
    for _ in range(50):
        action = rng.uniform(-60, 60, 4)
        obs, *_, info = plain.step(action)
        expected, *_ = rich.step(action)
        np.testing.assert_array_equal(with_extras(obs, info, extras), expected)


def test_rl_summaries_record_which_policy_acted(tmp_path, short_scenario):
    """A run of an RL method names its policy by the SHA-256 of the policy file, so a table
    built from runs of two different policies can be told apart."""
    import hashlib
    import json

    from benchmarks.harness.job import run_one
    from controllers.rl import policy_dir

    path = short_scenario("short.toml", methods=("rl-sac",))
    run_one(str(path), "rl-sac", 0, str(tmp_path / "out"))
    summary = json.loads((tmp_path / "out/runs/rl-sac/seed0/summary.json").read_text())
    digest = hashlib.sha256((policy_dir("sac") / "policy.zip").read_bytes()).hexdigest()
    assert summary["policy_sha256"] == digest[:16]


@pytest.mark.parametrize(
    ("sensors", "scene", "seed"),
    [("ideal", "water", 7), ("bluerov2", "water", 7), (None, "pool", 3), (None, "replica", 4)],
)
def test_training_env_steps_like_the_benchmark_env(sensors, scene, seed):
    """The training env (random task, rescaled actions, alive bonus) is the benchmark env:
    a plain ``gym.make`` env -- what a scenario's run builds: open water with the given
    sensors, or the ``[env]`` of the ``pool-real`` or ``pool-replica`` scenario (the drag
    drawn at the reset alike) -- given the task the training env drew, its random generator
    at the episode's reset (initial offset, sensor noise) and the same actions in N / Nm
    gives the same observations, rewards (less the bonus), terminations and truncation, step
    for step, over a whole 30 s episode."""
    import copy

    extras, bonus = ("disturbance", "acceleration", "action"), 1.0
    train_env = make_training_env(seed, extras, bonus, sensors or "ideal", scene=scene)
    base = train_env.unwrapped
    captured = {}
    inner_reset = base.reset

    def spy(*, seed=None, options=None):  # the episode's reset, after the task draw
        if seed is None:
            captured["rng"] = copy.deepcopy(base.np_random)
        return inner_reset(seed=seed, options=options)

    base.reset = spy
    obs, info = train_env.reset(seed=seed)
    if scene == "pool":  # the scenario's keywords, as the harness passes them to gym.make
        env_kwargs = load_scenario("pool-real").env_kwargs()
        assert base.disturbance.tether() == env_kwargs["disturbance"].tether()  # same cable
        assert base.dofs == 6 and base.measurement_delay == 1
    elif scene == "replica":  # no cable; the drag drawn from the identified range per reset
        env_kwargs = load_scenario("pool-replica").env_kwargs()
        assert base.disturbance.tether() is None and base.dofs == 6
        drag = info["unmodelled_damping"]
        assert -87.48 <= drag["X_u"] <= -45.22 and -138.47 <= drag["Y_v"] <= -59.24
    else:
        env_kwargs = {"sensors": sensors, "reset_noise_scale": 0.05}
    env_kwargs.pop("trajectory_kwargs", None)
    env_kwargs.update(trajectory=base.trajectory, disturbance=base.disturbance)
    bench = gym.make(
        "auv_gym/BlueROV2-v1", observation_extras=extras, max_episode_steps=600, **env_kwargs
    )
    bench.reset(seed=0)
    bench.unwrapped.np_random = captured["rng"]
    expected, bench_info = bench.reset()
    np.testing.assert_array_equal(obs, expected)
    assert bench_info["unmodelled_damping"] == info["unmodelled_damping"]
    low, high = bench.action_space.low, bench.action_space.high
    pilot = PDController(get_params("table_i"))  # keeps the vehicle on the path all episode
    for step in range(1, 1000):
        w = pilot(obs, info["reference"])
        a = np.clip(2.0 * (w - low) / (high - low) - 1.0, -1.0, 1.0).astype(np.float32)
        wrench = train_env.action(a)  # Gymnasium's RescaleAction
        np.testing.assert_allclose(wrench, low + (a + 1.0) * 0.5 * (high - low), atol=1e-4)
        obs, reward, terminated, truncated, info = train_env.step(a)
        b_obs, b_reward, b_terminated, b_truncated, _ = bench.step(wrench)
        np.testing.assert_array_equal(obs, b_obs, err_msg=f"step {step}")
        assert reward - bonus == pytest.approx(b_reward, abs=1e-12)
        assert (terminated, truncated) == (b_terminated, b_truncated)
        if terminated or truncated:
            break
    assert truncated and not terminated and step == 600  # the whole 30 s episode


@pytest.mark.slow
def test_frame_stacked_policy_sees_what_it_was_trained_on(tmp_path):
    """A policy trained with --frame-stack 3 gets, from the adapter, the vector Gymnasium's
    FrameStackObservation gave it in training (reset observation repeated at the start,
    oldest first), and a benchmark episode with it is deterministic."""
    facts = train("sac", 300, seed=0, envs=1, out=tmp_path, eval_every=10_000, frame_stack=3)
    assert facts["frame_stack"] == 3
    controller = RLController("sac", folder=tmp_path, trust=True)
    assert controller.model.observation_space.shape == (3 * 24,)
    env = make_training_env(5, frame_stack=3)
    bench = gym.make("auv_gym/BlueROV2-v1", trajectory_kwargs={"cycles": 0.2})
    controller.reset(ControlContext.from_env(bench))
    stacked, info = env.reset(seed=5)
    np.testing.assert_array_equal(stacked, np.tile(stacked[-24:], 3))  # padded with reset obs
    rng = np.random.default_rng(0)
    for _ in range(20):
        np.testing.assert_array_equal(controller.policy_input(stacked[-24:], info), stacked)
        stacked, _, _, _, info = env.step(rng.uniform(-0.2, 0.2, 4).astype(np.float32))
    logs = [
        run_episode(bench, RLController("sac", folder=tmp_path, trust=True), seed=3)
        for _ in range(2)
    ]
    actions = [log[["X", "Y", "Z", "Mz"]].to_numpy() for log in logs]
    assert np.all(np.isfinite(actions[0]))
    np.testing.assert_array_equal(actions[0], actions[1])


@pytest.mark.parametrize("scene", ["water", "pool", "replica"])
def test_training_tasks_never_draw_the_held_out_families(scene):
    """The out-of-distribution split: over 100 task draws no training episode flies a helix
    or meets a water current (the families of paper-sim-helix and current)."""
    from auv_gym.disturbances import OceanCurrent, Sequence, Sum
    from auv_gym.trajectories import Circle, Helix, Lemniscate
    from benchmarks.rl.train import HELD_OUT

    assert HELD_OUT == {"trajectory": ("helix",), "disturbance": ("current",)}

    def leaves(d):
        if isinstance(d, Sequence):
            return [leaf for child in d.children for leaf in leaves(child)]
        if isinstance(d, Sum):
            return [leaf for part in d.parts for leaf in leaves(part)]
        return [d]

    env = make_training_env(0, scene=scene)
    base = env.unwrapped
    seen = set()
    for _ in range(100):
        env.reset()
        assert isinstance(base.trajectory, (Lemniscate, Circle))
        assert not isinstance(base.trajectory, Helix)
        seen.add(type(base.trajectory).__name__)
        parts = leaves(base.disturbance)
        assert not any(isinstance(d, OceanCurrent) for d in parts)
        assert all(np.allclose(d.sample(t, 0.05).current, 0.0) for d in parts for t in (0, 9))
    assert seen == ({"Lemniscate", "Circle"} if scene == "water" else {"Circle"})


def test_sb3_env_checker_passes_on_the_residual_training_env():
    from stable_baselines3.common.env_checker import check_env

    from controllers.residual import RESIDUAL_FEATURES

    env = make_training_env(0, residual="no-gp")
    check_env(env, warn=False)
    assert env.observation_space.shape == (24 + RESIDUAL_FEATURES,)
    with pytest.raises(Exception, match="no frame stack"):
        make_training_env(0, residual="no-gp", frame_stack=2)


@pytest.mark.slow
def test_residual_ppo_smoke_training_and_method(tmp_path, monkeypatch):
    """A residual PPO trains on no-gp, and rl-residual-ppo flies it over no-gp in the
    harness: every action within a quarter of the bounds of the base's."""
    from controllers.registry import make_method
    from controllers.residual import RESIDUAL_SHARE

    out = tmp_path / "residual-ppo"
    facts = train("ppo", 1024, seed=0, envs=1, out=out, eval_every=100_000, residual="no-gp")
    assert facts["residual"] == "no-gp" and (out / "policy.zip").is_file()
    monkeypatch.setenv("AUV_GYM_RL_DIR", str(tmp_path))
    monkeypatch.setenv("AUV_GYM_TRUST_POLICIES", "1")
    env = gym.make("auv_gym/BlueROV2-v1", disturbance="paper")
    high = env.unwrapped.action_space.high.astype(np.float64)
    log = run_episode(env, make_method("rl-residual-ppo"), seed=0, max_steps=40)
    base = run_episode(
        gym.make("auv_gym/BlueROV2-v1", disturbance="paper"),
        make_method("no-gp"),
        seed=0,
        max_steps=1,
    )
    actions = log[["X", "Y", "Z", "Mz"]].to_numpy()
    first_base = base[["X", "Y", "Z", "Mz"]].to_numpy()[0]
    assert np.all(np.abs(actions[0] - first_base) <= RESIDUAL_SHARE * high + 1e-9)
    assert np.all(np.isfinite(actions))


@pytest.mark.slow
def test_subprocess_envs_train_the_same_policy(tmp_path):
    """vec_env="subproc" steps the same envs in their own processes: the same transitions,
    so PPO learns the same parameters to the bit (here on the residual env, whose MPC makes
    an env step dear), and train.json says how the envs stepped."""
    import torch
    from stable_baselines3 import PPO

    kwargs = dict(eval_every=100_000, residual="no-gp", algo_kwargs={"n_steps": 64})
    params = {}
    for vec_env in ("dummy", "subproc"):
        out = tmp_path / vec_env
        facts = train("ppo", 128, seed=3, envs=2, out=out, vec_env=vec_env, **kwargs)
        assert facts["vec_env"] == vec_env
        params[vec_env] = PPO.load(out / "policy.zip", device="cpu").policy.state_dict()
    assert params["dummy"].keys() == params["subproc"].keys()
    for name, value in params["dummy"].items():
        assert torch.equal(value, params["subproc"][name]), name
    with pytest.raises(UsageError, match="vec_env"):
        train("ppo", 64, seed=0, envs=1, out=tmp_path / "bad", vec_env="threads")
