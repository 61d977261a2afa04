"""Speed benchmarks, reported as ratios against a baseline measured in the same run.

    python -m benchmarks.perf env [--steps N] [--repeats R] [--out results/perf_env.md]

``env``: environment steps per second (single process, one core) of auv_gym in open water
(4-DOF and 6-DOF) and in the pool with the tether, against Gymnasium's ``HalfCheetah-v5``.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401  (registers the environments)

ENV_CASES: dict[str, tuple[str, dict]] = {
    "BlueROV2-v0, dofs=4, open water": ("auv_gym/BlueROV2-v0", {}),
    "BlueROV2-v0, dofs=6, open water": ("auv_gym/BlueROV2-v0", {"dofs": 6}),
    "BlueROV2Pool-v0 (6-DOF, tether, noise)": ("auv_gym/BlueROV2Pool-v0", {}),
}
BASELINE = ("HalfCheetah-v5 (baseline)", ("HalfCheetah-v5", {}))


def steps_per_second(env_id: str, kwargs: dict, steps: int, repeats: int, seed: int = 0
                     ) -> float:
    """Median over ``repeats`` of env steps per second with random actions (resets excluded
    from nothing: episodes that end are reset inside the timed loop, as in training)."""
    env = gym.make(env_id, **kwargs)
    rng = np.random.default_rng(seed)
    low, high = env.action_space.low, env.action_space.high
    actions = rng.uniform(low, high, size=(steps, *env.action_space.shape)).astype(
        env.action_space.dtype) * 0.2
    rates = []
    for r in range(repeats):
        env.reset(seed=seed + r)
        start = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        rates.append(steps / (time.perf_counter() - start))
    env.close()
    return statistics.median(rates)


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def run_env(steps: int, repeats: int, out: Path | None, echo: Callable[[str], None] = print
            ) -> dict[str, float]:
    name, (bid, bkw) = BASELINE
    rates = {name: steps_per_second(bid, bkw, steps, repeats)}
    for case, (env_id, kwargs) in ENV_CASES.items():
        rates[case] = steps_per_second(env_id, kwargs, steps, repeats)
    base = rates[name]
    command = "python -m benchmarks.perf env " + " ".join(sys.argv[2:])
    lines = [
        "# Environment speed",
        "",
        f"Command: `{command.strip()}` ({steps} steps x {repeats} repeats, median; "
        f"random actions at 20% of the bounds; one process).",
        f"Machine: {platform.processor() or platform.machine()}, Python "
        f"{platform.python_version()}, {os.cpu_count()} logical cores.",
        "",
        "| environment | steps/s | ratio to HalfCheetah-v5 |",
        "|---|---:|---:|",
    ]
    for case, rate in rates.items():
        lines.append(f"| {case} | {rate:,.0f} | {rate / base:.2f} |")
    text = "\n".join(lines) + "\n"
    echo(text)
    if out is not None:
        _write_atomic(out, text)
    return rates


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.perf", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="what", required=True)
    p_env = sub.add_parser("env", help="environment steps per second vs HalfCheetah-v5")
    p_env.add_argument("--steps", type=int, default=5000)
    p_env.add_argument("--repeats", type=int, default=3)
    p_env.add_argument("--out", type=Path, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    if args.what == "env":
        if args.steps < 1 or args.repeats < 1:
            parser.error("--steps and --repeats must be >= 1")
        run_env(args.steps, args.repeats, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
