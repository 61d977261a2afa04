"""Where RL training time goes: the training env against stable-baselines3's own work.

    auv-bench perf rl [--ppo-steps 20480] [--sac-steps 3000] [--residual METHOD ...]
                      [--out FILE]

Measured in one process with one torch/BLAS thread: (1) the training env of
``auv-bench train-rl`` (random tasks, actions rescaled to [-1, 1]) stepped with random
actions; (2) PPO (``n_steps`` 1024 x 2 environments in one process, batch 256: the settings
of ``benchmarks.rl.train``) learning for ``--ppo-steps``; (3) SAC (batch 256, one gradient
step per env step) learning for ``--sac-steps`` after 500 random steps. For (2) and (3) the
env's share is its step count divided by the rate of (1); the rest is SB3 (rollout
inference, buffers, gradient updates). ``--residual METHOD ...``: the same for the residual
training env of each base method (``train-rl --residual``: the method's controller runs in
the env at every step), PPO only -- what a residual family's training costs per step.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import gymnasium as gym
import numpy as np

from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_report
from benchmarks.rl.train import make_training_env, vec_env_of


def env_rate(steps: int = 6000, seed: int = 0, residual: str | None = None) -> float:
    """Steps per second of the training env (``residual``: on that base method) with uniform
    random actions (resets included)."""
    env = make_training_env(seed, residual=residual)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, size=(steps, 4)).astype(np.float32)
    env.reset(seed=seed)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def learn_rate(
    algo: str, steps: int, seed: int = 0, residual: str | None = None, vec_env: str = "dummy"
) -> float:
    """Environment steps per second of ``algo``'s ``learn`` (SB3 settings of train_rl;
    ``residual``: on that base method; ``vec_env``: the envs in this process or in one
    process each, as ``train-rl --vec-env``)."""
    import stable_baselines3 as sb3
    from stable_baselines3.common.vec_env import VecNormalize

    envs = 2 if algo == "ppo" else 1
    factories: list[Callable[[], gym.Env]] = [
        partial(make_training_env, seed + i, residual=residual) for i in range(envs)
    ]
    vec = VecNormalize(
        vec_env_of(factories, vec_env),
        norm_obs=True,
        norm_reward=False,
        clip_obs=10.0,
    )
    model: sb3.PPO | sb3.SAC
    if algo == "ppo":
        model = sb3.PPO("MlpPolicy", vec, seed=seed, device="cpu", n_steps=1024, batch_size=256)
    else:
        model = sb3.SAC(
            "MlpPolicy", vec, seed=seed, device="cpu", learning_starts=500, batch_size=256
        )
        model.learn(total_timesteps=500)  # the random warm-up, not timed
    start = time.perf_counter()
    model.learn(total_timesteps=steps, reset_num_timesteps=False)
    rate = steps / (time.perf_counter() - start)
    vec.close()
    return rate


@dataclass(frozen=True)
class PerfRLOptions(Options):
    """``auv-bench perf rl``'s options."""

    ppo_steps: int = option(20_480, help="PPO steps timed")
    sac_steps: int = option(3_000, help="SAC steps timed")
    residual: tuple[str, ...] = option(
        (),
        nargs="*",
        metavar="METHOD",
        help="also time the residual training env on these base methods (PPO)",
    )
    out: Path | None = option(None, help="also write the table here")


def run(options: PerfRLOptions) -> int:
    """Time the training env and SB3's learn calls (one process, one thread)."""
    import torch
    from threadpoolctl import threadpool_limits

    torch.set_num_threads(1)
    threadpool_limits(1)
    env = env_rate()
    rows = [f"| training env, random actions | {env:,.0f} | 100 % env |"]
    for algo, steps in (("ppo", options.ppo_steps), ("sac", options.sac_steps)):
        rate = learn_rate(algo, steps)
        share = 100.0 * rate / env  # env time / wall time = (steps / env) / (steps / rate)
        rows.append(
            f"| {algo.upper()} learn ({steps:,} steps) | {rate:,.0f} | "
            f"{share:.0f} % env, {100 - share:.0f} % SB3 |"
        )
    for base in options.residual:
        rate_env = env_rate(2000, residual=base)
        rows.append(
            f"| residual env on {base}, random residuals | {rate_env:,.0f} | "
            f"100 % env ({env / rate_env:.1f}x the plain env's time per step) |"
        )
        rate = learn_rate("ppo", options.ppo_steps, residual=base)
        share = 100.0 * rate / rate_env
        rows.append(
            f"| PPO learn on {base} ({options.ppo_steps:,} steps) | {rate:,.0f} | "
            f"{share:.0f} % env, {100 - share:.0f} % SB3 |"
        )
        parallel = learn_rate("ppo", options.ppo_steps, residual=base, vec_env="subproc")
        rows.append(
            f"| PPO learn on {base}, the 2 envs in subprocesses (`--vec-env subproc`) | "
            f"{parallel:,.0f} | {parallel / rate:.2f}x the one-process rate |"
        )
    write_report(
        "RL training throughput",
        ": one process, one torch/BLAS thread; the env's share of each learn call is its step "
        "count divided by the env's own rate.",
        ["what", "env steps/s", "where the time goes"],
        rows,
        options.out,
        print,
        command=options.command,
    )
    return 0


main = command_line(PerfRLOptions, run, "auv-bench perf rl", __doc__)

if __name__ == "__main__":
    raise SystemExit(main())
