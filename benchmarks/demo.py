"""A short demonstration episode: the PD baseline flies the paper's lemniscate under the
paper's disturbance and the mean tracking error is printed.

    python -m benchmarks.demo [--dofs 4] [--seed 0]
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401
from controllers.pd import PDController


def run(dofs: int = 4, seed: int = 0) -> dict[str, float]:
    env = gym.make("auv_gym/BlueROV2-v0", dofs=dofs, disturbance="paper")
    base = env.unwrapped
    controller = PDController(base.params)
    obs, info = env.reset(seed=seed)
    errors, clipped = [], 0
    done = False
    while not done:
        action = controller(obs, info["reference"])
        obs, _, terminated, truncated, info = env.step(action)
        errors.append(info["position_error"])
        clipped += info["action_clipped"]
        done = terminated or truncated
    env.close()
    return {"steps": len(errors), "time_s": info["time"], "mean_error_m": float(np.mean(errors)),
            "max_error_m": float(np.max(errors)), "clipped_steps": clipped,
            "terminated": bool(terminated)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.demo", description=__doc__)
    parser.add_argument("--dofs", type=int, default=4, choices=(4, 6))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    r = run(args.dofs, args.seed)
    print(f"PD baseline, lemniscate, paper disturbance, dofs={args.dofs}, seed={args.seed}: "
          f"{r['steps']} steps ({r['time_s']:.1f} s), mean position error "
          f"{r['mean_error_m']:.4f} m, max {r['max_error_m']:.4f} m, "
          f"clipped steps {r['clipped_steps']}, terminated {r['terminated']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
