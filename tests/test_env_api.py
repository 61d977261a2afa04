"""Gymnasium API conformance, bad input, seeding and independence of environments."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import auv_gym  # noqa: F401
from auv_gym import TABLE_I, VON_BENZON_2022

IDS = ["auv_gym/BlueROV2-v1", "auv_gym/BlueROV2Pool-v1"]


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("env_id", IDS)
def test_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_spaces_and_observation_layout():
    env = gym.make("auv_gym/BlueROV2-v1").unwrapped
    obs, info = env.reset(seed=0)
    assert env.action_space.shape == (4,)
    np.testing.assert_allclose(env.action_space.high, [129.68, 129.68, 183.4, 34.63], atol=0.01)
    assert obs.shape == env.observation_space.shape == (24,)
    # At the start the vehicle sits on the reference: zero tracking error at preview 0.
    np.testing.assert_allclose(obs[:8], info["reference"], atol=1e-12)
    np.testing.assert_allclose(obs[8:12], 0.0, atol=1e-12)
    # Preview error at +0.5 s: reference displacement expressed in the body frame.
    ref = env.trajectory.reference(0.5)
    np.testing.assert_allclose(obs[12:15], ref[:3] - info["state"][:3], atol=1e-12)
    env.close()


@pytest.mark.parametrize(
    ("action", "message"),
    [
        ([np.nan, 0, 0, 0], "finite"),
        ([np.inf, 0, 0, 0], "finite"),
        ([0, 0, 0], "shape"),
        (np.zeros((2, 4)), "shape"),
    ],
)
def test_bad_actions_raise(action, message):
    env = gym.make("auv_gym/BlueROV2-v1").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(np.asarray(action, dtype=float))
    env.close()


def test_out_of_bounds_action_is_clipped_and_flagged():
    env = gym.make("auv_gym/BlueROV2-v1").unwrapped
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1e4, -1e4, 0.0, 0.0]))
    assert info["action_clipped"]
    np.testing.assert_allclose(
        info["action"][:2], [env.action_space.high[0], env.action_space.low[1]], rtol=1e-6
    )
    _, _, _, _, info = env.step(np.zeros(4))
    assert not info["action_clipped"]
    env.close()


@pytest.mark.filterwarnings("ignore:.*render_mode:UserWarning")
@pytest.mark.parametrize(
    ("kwargs", "names"),
    [
        ({"trajectory": "spiral"}, "lemniscate"),
        ({"disturbance": "storm"}, "paper"),
        ({"params": "bluerov3"}, "table_i"),
        ({"scene": "lake"}, "pool"),
        ({"dofs": 5}, "4"),
        ({"render_mode": "video"}, "rgb_array"),
        ({"sensors": "sonar"}, "bluerov2"),
        ({"physics_timestep": 0.03}, "divide"),
        ({"reward_weights": {"speed": 1}}, "effort"),
    ],
)
def test_unknown_keyword_values_list_valid_ones(kwargs, names):
    with pytest.raises(ValueError, match=names):
        gym.make("auv_gym/BlueROV2-v1", **kwargs)


def _rollout(env: gym.Env, seed: int, n: int = 60) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    rows = [obs]
    for k in range(n):
        obs, reward, *_ = env.step(np.array([5 * np.sin(0.1 * k), 2.0, 3.0, 0.2]))
        rows.append(np.append(obs, reward))
    return np.concatenate(rows)


def test_same_seed_same_episode_different_seed_different_noise():
    kwargs = {"disturbance": "paper", "sensors": "white", "reset_noise_scale": 0.05}
    a = _rollout(gym.make("auv_gym/BlueROV2-v1", **kwargs), seed=3, n=700)
    b = _rollout(gym.make("auv_gym/BlueROV2-v1", **kwargs), seed=3, n=700)
    c = _rollout(gym.make("auv_gym/BlueROV2-v1", **kwargs), seed=4, n=700)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_vector_env_matches_single_envs():
    configs = [
        {"params": TABLE_I},
        {"params": VON_BENZON_2022, "disturbance": "paper"},
        {"params": TABLE_I, "dofs": 6, "disturbance": "sine_combined_square"},
        {"params": VON_BENZON_2022, "trajectory": "circle", "sensors": "white"},
    ]
    seeds = [0, 1, 2, 3]
    vec = gym.vector.SyncVectorEnv(
        [lambda c=c: gym.make("auv_gym/BlueROV2-v1", **c) for c in configs],
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
    )
    obs, _ = vec.reset(seed=seeds)
    actions = np.array([[3.0, -2.0, 4.0, 0.1]] * 4)
    vec_obs = [obs]
    for _ in range(50):
        obs, *_ = vec.step(actions)
        vec_obs.append(obs)
    vec_obs = np.stack(vec_obs)
    for i, c in enumerate(configs):
        env = gym.make("auv_gym/BlueROV2-v1", **c)
        obs, _ = env.reset(seed=seeds[i])
        single = [obs]
        for _ in range(50):
            obs, *_ = env.step(actions[i])
            single.append(obs)
        np.testing.assert_array_equal(vec_obs[:, i], np.stack(single))
        env.close()
    vec.close()


def test_truncated_at_trajectory_end_and_terminated_on_excursion():
    env = gym.make(
        "auv_gym/BlueROV2-v1", trajectory="hover", trajectory_kwargs={"duration": 1.0}
    ).unwrapped
    env.reset(seed=0)
    hold = np.array([0.0, 0.0, 3.918, 0.0])
    flags = [env.step(hold)[2:4] for _ in range(20)]
    assert flags[-1] == (False, True) and all(f == (False, False) for f in flags[:-1])

    env = gym.make("auv_gym/BlueROV2-v1", trajectory="hover", max_position_error=0.1).unwrapped
    env.reset(seed=0)
    for _ in range(100):
        _, _, terminated, truncated, info = env.step(np.array([100.0, 0, 0, 0]))
        if terminated:
            break
    assert terminated and not truncated and info["position_error"] > 0.1


def test_measurement_delay_shifts_observations():
    base = gym.make("auv_gym/BlueROV2-v1").unwrapped
    late = gym.make("auv_gym/BlueROV2-v1", measurement_delay=3).unwrapped
    base.reset(seed=0)
    late.reset(seed=0)
    states = []
    for k in range(10):
        action = np.array([10.0, 5.0 * np.cos(k), 3.9, 1.0])
        *_, info = base.step(action)
        obs, *_ = late.step(action)
        truth = info["state"].copy()  # no sensor noise: the measurement is the true state
        truth[6] = (truth[6] + np.pi) % (2 * np.pi) - np.pi  # heading wrapped, as observed
        states.append(truth)
        if k >= 3:  # three steps late: the true state of three steps ago
            np.testing.assert_allclose(obs[:8], states[k - 3], atol=1e-12)


def test_reward_terms_sum_to_reward():
    env = gym.make("auv_gym/BlueROV2-v1").unwrapped
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([10.0, 0, 0, 0]))
    terms = info["reward_terms"]
    assert reward == pytest.approx(sum(terms.values()))
    assert terms["position"] == pytest.approx(-(info["position_error"] ** 2))


def test_set_task_swaps_reference_and_disturbance_between_episodes():
    from auv_gym.disturbances import Sine, Tether
    from auv_gym.trajectories import Circle

    env = gym.make("auv_gym/BlueROV2-v1").unwrapped
    circle = Circle(diameter=2.0, centre=(5.0, 0.0))
    env.set_task(trajectory=circle, disturbance=Sine(amplitude=3.0, period=4.0))
    _, info = env.reset(seed=0)
    np.testing.assert_allclose(info["state"][:3], [6.0, 0.0, 0.0])  # circle start
    _, _, _, _, info = env.step(np.zeros(4))
    np.testing.assert_allclose(info["reference"], circle.reference(0.05))
    assert info["disturbance_wrench"][0] == 0.0  # sin(0)
    _, _, _, _, info = env.step(np.zeros(4))
    assert info["disturbance_wrench"][0] == pytest.approx(3.0 * np.sin(2 * np.pi * 0.05 / 4))
    with pytest.raises(ValueError, match="tether"):
        env.set_task(disturbance=Tether())


# ---------------------------------------------------------------- no silent failure
@pytest.mark.parametrize(
    "kwargs, options, message",
    [
        ({"dofs": 6}, {"state": [0, 0, 0, 1e6, 0, 0, 0, 0]}, "speed through the water"),
        ({"dofs": 4}, {"state": [0, 0, 0, 0, 30.0, 0, 0, 0]}, "RK4 step becomes unstable"),
        (
            {"dofs": 6, "disturbance": "current", "disturbance_kwargs": {"velocity": [100, 0, 0]}},
            None,
            "100 m/s",
        ),
        ({"dofs": 6}, {"state": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1e3]}, "angular rate"),
    ],
)
def test_absurd_initial_states_raise(kwargs, options, message):
    env = gym.make("auv_gym/BlueROV2-v1", **kwargs).unwrapped
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options=options)
    env.close()


def test_tether_anchored_out_of_reach_raises():
    env = gym.make(
        "auv_gym/BlueROV2Pool-v1",
        tether={"type": "tether", "anchor": [100.0, 0.0, 1.0], "length": 2.5},
    ).unwrapped
    with pytest.raises(ValueError, match="twice the tether's length"):
        env.reset(seed=0)
    env.close()


@pytest.mark.parametrize("dofs", [4, 6])
def test_mujoco_instability_terminates_with_reason_instead_of_resetting(dofs):
    env = gym.make("auv_gym/BlueROV2-v1", dofs=dofs).unwrapped
    env.reset(seed=0, options={"state": [1.0, 2.0, 3.0, 0, 0, 0, 0, 0]})
    env.plant.data.qvel[0] = np.nan  # what a blow-up leaves behind
    _, _, terminated, _, info = env.step(np.zeros(4))
    assert terminated
    assert "MuJoCo simulation unstable" in info["termination_reason"]


def test_divergence_terminates_with_reason():
    env = gym.make("auv_gym/BlueROV2-v1", dofs=6).unwrapped
    env.reset(seed=0)
    env.plant.data.qvel[1] = 40.0  # m/s: far beyond the RK4 stability limit at 0.05 s
    _, _, terminated, _, info = env.step(np.zeros(4))
    assert terminated
    assert "becomes unstable" in info["termination_reason"]
    # A healthy episode carries no reason.
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.zeros(4))
    assert not terminated and "termination_reason" not in info


def test_six_dof_info_reports_thrusters_and_attitude():
    env = gym.make("auv_gym/BlueROV2-v1", dofs=6).unwrapped
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([20.0, 0.0, 5.0, 1.0]))
    assert info["thruster_forces"].shape == (8,)
    assert not info["thrusters_saturated"]
    # Unsaturated: the thrusters produce the action plus the attitude hold's K, M.
    np.testing.assert_allclose(
        info["thrust_wrench"][[0, 1, 2, 5]], [20.0, 0.0, 5.0, 1.0], atol=1e-9
    )
    assert abs(info["roll"]) < 0.1 and abs(info["pitch"]) < 0.1
    _, _, _, _, info = env.step(env.action_space.high)
    assert info["thrusters_saturated"]
    assert np.all(info["thruster_forces"] <= 51.5 + 1e-9)
    assert np.all(info["thruster_forces"] >= -40.2 - 1e-9)
    env.close()


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"max_position_error": float("nan")}, "max_position_error"),
        ({"max_position_error": -1.0}, "max_position_error"),
        ({"reset_noise_scale": -0.1}, "reset_noise_scale"),
        ({"dofs": 4.0}, "dofs"),
        ({"sensors": 3}, "sensors"),
        ({"width": 0}, "width"),
        ({"measurement_delay": True}, "measurement_delay"),
        ({"reward_weights": {"position": float("inf")}}, "reward_weights"),
        ({"control_period": float("nan")}, "control_period"),
    ],
)
def test_bad_numeric_keywords_raise_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        gym.make("auv_gym/BlueROV2-v1", **kwargs)


def test_step_after_close_raises_and_render_fps_follows_the_control_period():
    env = gym.make("auv_gym/BlueROV2-v1", control_period=0.1).unwrapped
    assert env.metadata["render_fps"] == 10
    env.reset(seed=0)
    env.close()
    with pytest.raises(RuntimeError, match="after close"):
        env.step(np.zeros(4))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"disturbance": "paper"},
        {"dofs": 6, "sensors": "bluerov2", "disturbance": "paper"},
        {"scene": "pool", "dofs": 6, "trajectory": "circle", "disturbance": "cable"},
    ],
)
def test_pickle_and_deepcopy_round_trips_step_identically(kwargs):
    import copy
    import pickle

    env = gym.make("auv_gym/BlueROV2-v1", **kwargs)
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.full(4, 3.0, dtype=np.float32))
    clones = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    actions = np.random.default_rng(1).uniform(-20, 20, (40, 4)).astype(np.float32)
    runs = [np.array([e.step(a)[0] for a in actions]) for e in (env, *clones)]
    for other in runs[1:]:
        np.testing.assert_array_equal(runs[0], other)
    for e in (env, *clones):
        e.close()


def test_vector_envs_do_not_share_a_disturbance_object():
    from auv_gym.disturbances import PaperDisturbance

    shared = PaperDisturbance()  # random noise term: state per episode
    vec = gym.make_vec(
        "auv_gym/BlueROV2-v1",
        num_envs=2,
        vectorization_mode="sync",
        disturbance=shared,
        max_position_error=1e6,
    )
    vec.reset(seed=[3, 4])
    actions = np.zeros((2, 4), dtype=np.float32)
    vec_obs = np.array([vec.step(actions)[0] for _ in range(700)])  # noise after 30 s
    for k, seed in enumerate((3, 4)):
        single = gym.make(
            "auv_gym/BlueROV2-v1", disturbance=PaperDisturbance(), max_position_error=1e6
        )
        single.reset(seed=seed)
        obs = np.array([single.step(actions[k])[0] for _ in range(700)])
        np.testing.assert_array_equal(vec_obs[:, k], obs)
        single.close()
    vec.close()


def test_hydrodynamics_callback_is_installed_only_while_a_plant_steps():
    import mujoco

    env = gym.make("auv_gym/BlueROV2-v1").unwrapped
    env.reset(seed=0)
    env.step(np.zeros(4))
    assert mujoco.get_mjcb_passive() is None  # other MuJoCo models run untouched
    # ... and the plant still gets its hydrodynamics: it floats up at the terminal speed
    for _ in range(200):
        _, _, _, _, info = env.step(np.zeros(4))
    assert info["nu"][2] < -0.1
    env.close()


@pytest.mark.parametrize(
    "extras",
    [
        (),
        ("acceleration",),
        ("disturbance",),
        ("action",),
        ("disturbance", "acceleration", "action"),
    ],
)
def test_observation_extras_pass_sb3_check_and_carry_what_they_say(extras):
    """Each option passes stable-baselines3's env checker; without sensor noise the
    acceleration extra is the true body acceleration, the disturbance extra the true lumped
    disturbance (Table I plant = Table I model) and the action extra the clipped wrench."""
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make("auv_gym/BlueROV2-v1", disturbance="paper", observation_extras=extras)
    sb3_checker.check_env(env.unwrapped, warn=False)
    obs, _ = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape == (24 + 4 * len(extras),)
    action = np.array([500.0, -20.0, 3.9, 1.0])  # X beyond its bound: clipped
    for _ in range(40):
        obs, _, _, _, info = env.step(action)
    for i, extra in enumerate(extras):
        part = obs[24 + 4 * i : 28 + 4 * i]
        if extra == "acceleration":
            np.testing.assert_allclose(part, info["nu_dot"][[0, 1, 2, 5]], atol=1e-9)
        elif extra == "disturbance":
            mass = env.unwrapped.params.mass_4dof
            assert np.max(np.abs((part - info["delta"]) / mass)) < 1e-3  # m/s^2
        else:
            np.testing.assert_array_equal(part, info["action"])
            assert part[0] < 500.0 and info["action_clipped"]
    with pytest.raises(ValueError, match="observation_extras"):
        gym.make("auv_gym/BlueROV2-v1", observation_extras=("jerk",))
