"""Train a stable-baselines3 agent (SAC or PPO) on auv_gym/BlueROV2-v1 with domain
randomisation, so that the policy is not trained on the test episode.

    auv-bench train-rl --algo sac --timesteps 200000 --seed 0 --envs 1 --out results/rl/sac

Every episode draws a new task (:class:`RandomTask`): a lemniscate or circle of random size,
speed and start offset, and a disturbance sequence of random sines, combined sines and square
waves (random amplitudes up to 20 N on x and y, periods, switch times). Episodes last 30 s.
Actions are rescaled to [-1, 1] (``RescaleAction``), observations normalised by
``VecNormalize`` (statistics saved as ``vecnormalize.pkl``). The folder receives
``policy.zip``, ``vecnormalize.pkl``, ``training.csv`` (evaluation returns over time),
``training.png`` and ``train.json`` (command, budget, wall time), and TensorBoard logs in
``tensorboard/`` when tensorboard is installed.

``sensors`` lists the measurement model of each parallel env (cycled): ``"ideal"`` (the
true state, the benchmark's paper-sim) or a preset of :mod:`auv_gym.sensors` (``"bluerov2"``:
IMU, DVL, depth, AHRS and dead reckoning, as in paper-sim-sensors and the pool runs), so one
policy learns from both. ``scenes`` (cycled too) puts an env in open water (``"water"``), in
the pool (``"pool"``: the env of the ``pool-real`` scenario -- 6-DOF through the thrusters
with the attitude hold, the physical cable tether to the wall, BlueROV2 sensors, one-step
delay) or in the pool replica (``"replica"``: the env of ``pool-replica`` -- the same vehicle
and sensors, no cable, and the extra body-frame drag identified on the real runs, drawn anew
by the env at every reset from the per-run fits' range); in both pool scenes on random
circles, with random force sequences on top in half the episodes.

Held out of every training task (:data:`HELD_OUT`), so that the benchmark can score
generalisation apart from fitting: the helix trajectory family (``paper-sim-helix``) and the
water-current disturbance family (``current``).

Hyperparameters (``hyperparams``): PPO uses SB3's defaults (rl-zoo3's ``mujoco-defaults``
for Ant-v3/Swimmer-v3 are SB3's defaults with ``VecNormalize``) with ``n_steps`` 1024 per env
and ``batch_size`` 256. SAC has two sets: ``"sb3"`` (SB3's defaults, 2,000 warm-up steps:
the first committed policy) and ``"rl-zoo3"``: rl-zoo3's tuned ``pybullet-defaults``
(``hyperparams/sac.yml``, HalfCheetahBulletEnv-v0, shared by its Bullet locomotion tasks;
DLR-RM/rl-baselines3-zoo commit 00128b5): learning rate 7.3e-4, buffer 300,000, batch 256,
gamma 0.98, tau 0.02, 10,000 warm-up steps, gSDE exploration (Raffin et al., 2022, *Smooth
exploration for robotic reinforcement learning*) with ``log_std_init`` -3; two deviations,
both for the 2-core budget and both stated in ``train.json``: SB3's default network size
[256, 256] instead of [400, 300], and ``gradient_steps`` per ``train_freq`` as given.
"""

from __future__ import annotations

import csv
import io
import json
import sys
import time
from collections.abc import Callable, Mapping
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401
from auv_gym.disturbances import (
    CombinedSine,
    Disturbance,
    Sequence,
    Sine,
    SquareWave,
    Sum,
    Zero,
)
from auv_gym.trajectories import Circle, Lemniscate, Trajectory
from benchmarks.harness.errors import UsageError
from benchmarks.harness.provenance import provenance
from benchmarks.harness.runner import base_env
from benchmarks.harness.scenarios import load_scenario

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecNormalize

    from benchmarks.rl.conf import TrainConf

__all__ = [
    "HELD_OUT",
    "SCENES",
    "SCENE_SCENARIOS",
    "RandomTask",
    "make_training_env",
    "scene_env_kwargs",
    "train",
]

EPISODE_S = 30.0
#: Scenes a training env can be in (``make_training_env(scene=...)``).
SCENES = ("water", "pool", "replica")
#: The scenario whose env each pool scene is (``[env]`` less its trajectory).
SCENE_SCENARIOS = {"pool": "pool-real", "replica": "pool-replica"}
#: Families no training task draws -- the benchmark's out-of-distribution split.
HELD_OUT = {"trajectory": ("helix",), "disturbance": ("current",)}

#: SAC hyperparameter sets (see the module docstring for their sources).
SAC_HYPERPARAMS: dict[str, dict[str, Any]] = {
    "sb3": {"batch_size": 256},
    "rl-zoo3": {
        "learning_rate": 7.3e-4,
        "buffer_size": 300_000,
        "batch_size": 256,
        "gamma": 0.98,
        "tau": 0.02,
        "learning_starts": 10_000,
        "use_sde": True,
        "policy_kwargs": {"log_std_init": -3.0, "net_arch": [256, 256]},
    },
}


class RandomTask(gym.Wrapper):
    """Draws a new trajectory and disturbance at every reset (from the env's ``np_random``).

    ``alive_bonus`` (per step, added to the env's reward during training only) makes staying
    in the episode worth more than ending it: the env's reward is always negative, so without
    it an on-policy learner can maximise its return by losing the vehicle early (the episode
    terminates at a 2 m error) -- what the first PPO policy did. MuJoCo's locomotion tasks
    use the same device (``healthy_reward``)."""

    def __init__(self, env: gym.Env, alive_bonus: float = 0.0, scene: str = "water") -> None:
        super().__init__(env)
        if scene not in SCENES:
            raise UsageError(f"scene must be one of {', '.join(SCENES)}, got {scene!r}")
        self.alive_bonus = float(alive_bonus)
        self.scene = scene
        #: the env's own disturbance (the pool's cable, or none), kept in every pool task
        self._standing = base_env(env).disturbance

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """The env's step, with ``alive_bonus`` added to the reward (training only)."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, float(reward) + self.alive_bonus, terminated, truncated, info

    def reset(
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Draw this episode's task (trajectory and disturbance of the scene, from the env's
        generator seeded by ``seed``) and reset the env on it."""
        base = base_env(self.env)
        if seed is not None:
            base.reset(seed=seed)  # seed the env's generator before drawing the task
        rng = base.np_random
        if self.scene == "water":
            traj, disturbance = _water_task(rng)
        else:
            traj, disturbance = _pool_task(rng, self._standing)
        base.set_task(trajectory=traj, disturbance=disturbance)
        obs, info = self.env.reset(options=options)
        return obs, info


def _force_sequence(rng: np.random.Generator, max_force: float) -> Sequence:
    """Random sines, combined sines and square waves on x and y (amplitudes up to
    ``max_force`` N, periods 5-25 s), switching every 8-20 s over the episode."""
    segments: list[tuple[float, Disturbance]] = []
    start = 0.0
    while start < EPISODE_S:
        amp = np.zeros(4)
        amp[:2] = rng.uniform(-max_force, max_force, 2)
        kind = rng.integers(3)
        period = rng.uniform(5.0, 25.0)
        d: Disturbance
        if kind == 0:
            d = Sine(amp, period, phase=rng.uniform(0, 2 * np.pi))
        elif kind == 1:
            d = CombinedSine(amp / 2, periods=(period, period / 3), weights=(1.0, 0.5))
        else:
            d = SquareWave(amp / 1.5, period)
        segments.append((start, d))
        start += rng.uniform(8.0, 20.0)
    return Sequence(segments)


def _water_task(rng: np.random.Generator) -> tuple[Trajectory, Disturbance]:
    """Open water: a lemniscate or a circle of random size and speed, forces up to 20 N."""
    cycles = 3.0
    traj: Trajectory
    if rng.random() < 0.5:
        traj = Lemniscate(
            a=rng.uniform(1.0, 2.0),
            b=rng.uniform(0.4, 1.0),
            omega=rng.uniform(0.1, 0.22),
            cx=0.0,
            cycles=cycles,
        )
    else:
        traj = Circle(diameter=rng.uniform(0.6, 3.0), omega=rng.uniform(0.15, 0.4), cycles=cycles)
    return traj, _force_sequence(rng, 20.0)


def _pool_task(rng: np.random.Generator, standing: Disturbance) -> tuple[Trajectory, Disturbance]:
    """The pool: a circle that the 3.1 m cable reaches (diameter 0.6-1.1 m about the pool's
    centre, 0.8-1.2 m deep, either direction, any start angle and constant heading), the
    scene's ``standing`` disturbance (the cable; none in the replica), and in half the
    episodes forces up to 5 N on top."""
    traj = Circle(
        diameter=rng.uniform(0.6, 1.1),
        omega=rng.uniform(0.15, 0.35),
        depth=rng.uniform(0.8, 1.2),
        direction=1 if rng.random() < 0.5 else -1,
        start_angle=rng.uniform(0.0, 2 * np.pi),
        psi0=rng.uniform(-np.pi, np.pi),
        cycles=3.0,
    )
    if rng.random() < 0.5:
        return traj, standing
    forces = _force_sequence(rng, 5.0)
    return traj, forces if isinstance(standing, Zero) else Sum(standing, forces)


def scene_env_kwargs(scene: str) -> dict[str, Any]:
    """``gym.make`` keywords of a pool scene: its scenario's ``[env]``
    (:data:`SCENE_SCENARIOS`; the cable object or the drag ranges included) less the
    trajectory, which every task draws anew."""
    if scene not in SCENE_SCENARIOS:
        raise UsageError(f"scene must be one of {', '.join(SCENE_SCENARIOS)}, got {scene!r}")
    kwargs = load_scenario(SCENE_SCENARIOS[scene]).env_kwargs()
    kwargs.pop("trajectory", None)
    kwargs.pop("trajectory_kwargs", None)
    return kwargs


#: How the parallel training envs step (:func:`train`'s ``vec_env``).
VEC_ENVS = ("dummy", "subproc")


def pinned_env(factory: Callable[[], gym.Env]) -> gym.Env:
    """``factory()`` in a worker process with one BLAS/OpenMP thread (and one torch thread),
    as the main process runs: a subprocess env's estimator would otherwise spread its
    linear algebra over every core and contend with the other workers."""
    from benchmarks.harness.job import pin_threads

    pin_threads()
    return factory()


def vec_env_of(factories: list[Callable[[], gym.Env]], vec_env: str) -> Any:
    """The SB3 vector env of ``factories``: ``"dummy"`` (this process) or ``"subproc"``
    (one pinned worker process each)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if vec_env == "dummy":
        return DummyVecEnv(factories)
    return SubprocVecEnv([partial(pinned_env, f) for f in factories])


def make_training_env(
    seed: int = 0,
    extras: tuple[str, ...] = (),
    alive_bonus: float = 0.0,
    sensors: str = "ideal",
    frame_stack: int = 1,
    dofs: int = 4,
    scene: str = "water",
    residual: str | None = None,
) -> gym.Env:
    """The training env: random tasks, actions in [-1, 1], ``extras`` in the observation,
    the measurements of ``sensors`` (``"ideal"`` or a preset of :mod:`auv_gym.sensors`) and,
    for ``frame_stack`` > 1, the last ``frame_stack`` observations oldest first (Gymnasium's
    ``FrameStackObservation``, padded with the reset observation, flattened); ``dofs=6``:
    the 6-DOF vehicle flown through its thrusters with the attitude hold (as in the pool
    scenarios; the policy's action is the same body wrench). ``scene="pool"`` or
    ``"replica"``: the env of its scenario (:func:`scene_env_kwargs`; its sensors, vehicle,
    tether or drag, delay and reset noise -- ``sensors`` and ``dofs`` are not used there).
    ``residual``: a registered method's name -- the policy's action is then a residual on
    that method's wrench (:class:`controllers.residual.ResidualEnv`, already in [-1, 1]; no
    frame stack)."""
    if isinstance(frame_stack, bool) or not isinstance(frame_stack, int) or frame_stack < 1:
        raise UsageError(f"frame_stack must be an integer >= 1, got {frame_stack!r}")
    if scene not in SCENES:
        raise UsageError(f"scene must be one of {', '.join(SCENES)}, got {scene!r}")
    if scene in SCENE_SCENARIOS:
        kwargs = scene_env_kwargs(scene)
    else:
        kwargs = {"reset_noise_scale": 0.05, "sensors": sensors, "dofs": dofs}
    env = gym.make(
        "auv_gym/BlueROV2-v1",
        max_episode_steps=round(EPISODE_S / 0.05),
        observation_extras=extras,
        **kwargs,
    )
    env = RandomTask(env, alive_bonus, scene)
    if residual is not None:
        if frame_stack > 1:
            raise UsageError("a residual policy observes the base's action: no frame stack")
        from controllers.residual import ResidualEnv

        env = ResidualEnv(env, residual)
        env.reset(seed=seed)
        return env
    if frame_stack > 1:
        env = gym.wrappers.FrameStackObservation(env, frame_stack)
        env = gym.wrappers.FlattenObservation(env)
    # gymnasium annotates the bounds as numpy scalars or arrays; its docstring allows floats
    env = gym.wrappers.RescaleAction(env, -1.0, 1.0)  # type: ignore[arg-type]
    env.reset(seed=seed)
    return env


def _env_layout(
    envs: int, sensors: tuple[str, ...], dofs: tuple[int, ...], scenes: tuple[str, ...]
) -> tuple[list[str], list[int], list[str]]:
    """Each parallel env's sensors, vehicle and scene (each list cycled on its own); a pool
    scene's sensors and vehicle are its scenario's, recorded as such."""
    kinds = [sensors[i % len(sensors)] for i in range(envs)]
    vehicles = [dofs[i % len(dofs)] for i in range(envs)]
    places = [scenes[i % len(scenes)] for i in range(envs)]
    for i, place in enumerate(places):
        if place in SCENE_SCENARIOS:
            kwargs = scene_env_kwargs(place)
            kinds[i], vehicles[i] = kwargs["sensors"], kwargs["dofs"]
    return kinds, vehicles, places


def algo_settings(
    algo: str,
    timesteps: int,
    hyperparams: str = "sb3",
    train_freq: int = 1,
    gradient_steps: int = 1,
) -> dict[str, Any]:
    """The algorithm's constructor arguments of the ``train-rl`` flags: PPO ``n_steps`` 1024
    and ``batch_size`` 256 (the rest SB3's defaults); SAC the set ``hyperparams`` of
    :data:`SAC_HYPERPARAMS` (warm-up at most half the budget) with ``train_freq`` and
    ``gradient_steps``."""
    if algo == "ppo":
        return {"n_steps": 1024, "batch_size": 256}
    settings = {"learning_starts": 2_000, **SAC_HYPERPARAMS[hyperparams]}
    settings["learning_starts"] = min(settings["learning_starts"], timesteps // 2)
    return {**settings, "train_freq": train_freq, "gradient_steps": gradient_steps}


def from_conf(conf: TrainConf) -> dict[str, Any]:
    """:func:`train`'s keyword arguments (all but ``seed`` and ``out``) of a training setup
    read from its file (:func:`benchmarks.rl.conf.load_conf`)."""
    env = conf.env
    return {
        "algo": conf.algo,
        "timesteps": conf.timesteps,
        "envs": conf.envs,
        "frame_stack": conf.frame_stack,
        "norm_reward": conf.norm_reward,
        "extras": tuple(env.get("extras", ())),
        "alive_bonus": float(env.get("alive_bonus", 0.0)),
        "sensors": tuple(env.get("sensors", ("ideal",))),
        "dofs": tuple(env.get("dofs", (4,))),
        "scenes": tuple(env.get("scenes", ("water",))),
        "residual": env.get("residual"),
        "train_freq": int(conf.algo_kwargs.get("train_freq", 1)),
        "gradient_steps": int(conf.algo_kwargs.get("gradient_steps", 1)),
        "algo_kwargs": conf.algo_kwargs,
        "conf": conf,
    }


def train(
    algo: str,
    timesteps: int,
    seed: int,
    envs: int,
    out: Path,
    eval_every: int | None = None,
    extras: tuple[str, ...] = (),
    alive_bonus: float = 0.0,
    train_freq: int = 1,
    gradient_steps: int = 1,
    sensors: tuple[str, ...] = ("ideal",),
    hyperparams: str = "sb3",
    norm_reward: bool = False,
    frame_stack: int = 1,
    dofs: tuple[int, ...] = (4,),
    scenes: tuple[str, ...] = ("water",),
    residual: str | None = None,
    algo_kwargs: Mapping[str, Any] | None = None,
    conf: TrainConf | None = None,
    vec_env: str = "dummy",
) -> dict:
    """Train and save the policy into ``out``; returns the run facts. The ``envs`` parallel
    envs use ``sensors``, ``dofs`` and ``scenes`` in turn (each cycled on its own).
    ``algo_kwargs``: the algorithm's constructor arguments (default :func:`algo_settings`
    of ``hyperparams``, ``train_freq`` and ``gradient_steps``); ``conf``: the file they came
    from, named with its hash in ``train.json`` (:func:`from_conf`). ``vec_env``: how the
    envs step -- ``"dummy"`` (one process) or ``"subproc"`` (one process each, SB3's
    ``SubprocVecEnv``): the same transitions, so the same policy, in less time where each env
    step is dear (a residual env runs its base MPC; ``auv-bench perf rl --residual``)."""
    if hyperparams not in SAC_HYPERPARAMS:
        raise UsageError(
            f"hyperparams must be one of {', '.join(SAC_HYPERPARAMS)}, got {hyperparams!r}"
        )
    if algo not in ("sac", "ppo"):
        raise UsageError(f"algo must be sac or ppo, got {algo!r}")
    if algo == "ppo" and hyperparams != "sb3":
        raise UsageError(f"hyperparams {hyperparams!r} is a SAC set; PPO uses SB3's (sb3)")
    if vec_env not in VEC_ENVS:
        raise UsageError(f"vec_env must be one of {', '.join(VEC_ENVS)}, got {vec_env!r}")
    if not sensors:
        raise UsageError("sensors must name at least one measurement model")
    if not scenes or any(scene not in SCENES for scene in scenes):
        raise UsageError(f"scenes must name one or more of {', '.join(SCENES)}, got {scenes!r}")
    from importlib.util import find_spec

    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)  # small networks: threads only contend with the simulator
    out.mkdir(parents=True, exist_ok=True)
    # about 50 evaluations per run, at least 10,000 steps apart
    every = max(10_000, timesteps // 50) if eval_every is None else eval_every
    kinds, vehicles, places = _env_layout(envs, sensors, dofs, scenes)
    factories: list[Callable[[], gym.Env]] = [
        partial(
            make_training_env,
            seed + i,
            extras,
            alive_bonus,
            kinds[i],
            frame_stack,
            vehicles[i],
            places[i],
            residual,
        )
        for i in range(envs)
    ]
    # One process for all envs by default: the plain env steps at ~8,000/s, so subprocesses
    # only add IPC; a residual env runs an MPC per step, where they pay (perf rl --residual).
    raw = vec_env_of(factories, vec_env)
    # norm_reward: rewards divided by the running std of the discounted return (SB3's
    # VecNormalize; rl-zoo3's ``normalize: true``): the tracking terms are ~1e-4 per step
    # against an alive bonus of 1, a scale that matters to SAC's entropy trade-off.
    settings = dict(
        algo_kwargs
        if algo_kwargs is not None
        else algo_settings(algo, timesteps, hyperparams, train_freq, gradient_steps)
    )
    gamma = settings.get("gamma", 0.99)
    vec = VecNormalize(raw, norm_obs=True, norm_reward=norm_reward, clip_obs=10.0, gamma=gamma)
    tensorboard = str(out / "tensorboard") if find_spec("tensorboard") else None
    algorithm = {"sac": sb3.SAC, "ppo": sb3.PPO}[algo]
    model = algorithm(
        "MlpPolicy",
        vec,
        seed=seed,
        verbose=0,
        device="cpu",
        tensorboard_log=tensorboard,
        **settings,
    )
    history: list[tuple[int, float, float]] = []
    start = time.perf_counter()

    class _Monitor(BaseCallback):
        """Evaluation (deterministic, 3 fixed tasks), checkpoints and a progress bar."""

        def __init__(self) -> None:
            super().__init__()
            from tqdm import tqdm

            self.bar = tqdm(total=timesteps, desc=f"train {algo}", unit="step", mininterval=5.0)
            self.next_eval = every

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            if self.num_timesteps >= self.next_eval:
                self.next_eval += every
                history.append(
                    (
                        self.num_timesteps,
                        evaluate(
                            model, vec, extras=extras, frame_stack=frame_stack, residual=residual
                        ),
                        time.perf_counter() - start,
                    )
                )
                model.save(str(out / "checkpoint.zip"))
                _write_curve(history, out / "training.csv")  # readable while training runs
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    model.learn(total_timesteps=timesteps, callback=_Monitor())
    wall = time.perf_counter() - start
    model.save(str(out / "policy.zip"))
    vec.save(str(out / "vecnormalize.pkl"))
    (out / "checkpoint.zip").unlink(missing_ok=True)
    _write_curve(history, out / "training.csv")
    _plot_curve(history, out / "training.png", algo)
    facts = {
        "command": "auv-bench train-rl " + " ".join(sys.argv[2:]),
        "algo": algo,
        "timesteps": timesteps,
        "seed": seed,
        "envs": envs,
        "vec_env": vec_env,
        "observation_extras": list(extras),
        "frame_stack": frame_stack,
        "alive_bonus": alive_bonus,
        "train_freq": train_freq,
        "gradient_steps": gradient_steps,
        "sensors": kinds,
        "dofs": vehicles,
        "scenes": places,
        "held_out": HELD_OUT,
        "residual": residual,  # the base method of a residual policy (None: from scratch)
        "hyperparams": hyperparams,
        "norm_reward": norm_reward,
        "algo_kwargs": settings,
        "conf_file": (
            None
            if conf is None
            else {"path": str(conf.file), "family": conf.family, "sha256": conf.sha256}
        ),
        "wall_s": wall,
        "final_eval_return": history[-1][1] if history else None,
        "provenance": provenance(),  # commit, versions, command line
    }
    (out / "train.json").write_text(json.dumps(facts, indent=1) + "\n")
    vec.close()
    return facts


def evaluate(
    model: BaseAlgorithm,
    vec: VecNormalize,
    episodes: int = 3,
    extras: tuple[str, ...] = (),
    frame_stack: int = 1,
    sensors: str = "ideal",
    dofs: int = 4,
    scene: str = "water",
    residual: str | None = None,
) -> float:
    """Mean return (the env's reward, no bonus) of the deterministic policy on ``episodes``
    fixed random tasks (seeds 10,000, 10,001, ...), measured by ``sensors``, vehicle
    ``dofs``, in ``scene``; ``vec`` normalises the observations as in training."""
    returns = []
    for k in range(episodes):
        env = make_training_env(
            10_000 + k, extras, 0.0, sensors, frame_stack, dofs, scene, residual
        )
        obs, _ = env.reset(seed=10_000 + k)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(vec.normalize_obs(obs), deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
        env.close()
    return float(np.mean(returns))


def _write_curve(history: list[tuple[int, float, float]], path: Path) -> None:
    """The evaluation history as CSV (timesteps, return, wall s), written atomically."""
    from benchmarks.harness.outputs import write_atomic

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["timesteps", "eval_mean_return", "wall_s"])
    writer.writerows(history)
    write_atomic(path, buf.getvalue())


def _plot_curve(history: list[tuple[int, float, float]], path: Path, algo: str) -> None:
    """Evaluation return against environment steps and against wall time (symlog y: the
    early returns are orders of magnitude below the late ones)."""
    if not history:
        return
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 3.5))
    steps, returns, wall = zip(*history, strict=True)
    for i, (x, label) in enumerate(((steps, "environment steps"), (wall, "wall time [s]"))):
        ax = fig.add_subplot(1, 2, i + 1)
        ax.plot(x, returns, marker="o", ms=3)
        ax.set_xlabel(label)
        ax.set_ylabel("evaluation return (3 tasks)")
        ax.set_yscale("symlog", linthresh=0.1)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{algo.upper()} on auv_gym/BlueROV2-v1 (domain randomised)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
