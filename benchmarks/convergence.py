"""Time-step convergence of the plant: the default physics step against a fine reference.

    python -m benchmarks.convergence [--reference-step 0.0005] [--out results/convergence.md]

For each mode (4-DOF; 6-DOF through the thrusters with the attitude hold) the nominal MPC
flies the paper's lemniscate with the paper's disturbance once at the default physics step
(0.05 s in open water); its action sequence is then replayed open loop with the physics step
``--reference-step``. The table gives the largest position and attitude differences between
the two over the 83.8 s run: the discretisation error of the default step.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401  (registers the environments)
from benchmarks.sweep import write_atomic
from controllers.base import ControlContext
from controllers.methods import make_method

MODES = {"dofs=4": {"dofs": 4}, "dofs=6, thrusters + attitude hold": {"dofs": 6}}


def _fly(kwargs: dict, actions: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Poses (T, 6) after each step, and the actions flown (closed loop when ``actions`` is
    None, else replayed)."""
    env = gym.make("auv_gym/BlueROV2-v0", disturbance="paper", max_position_error=1e6, **kwargs)
    controller = make_method("no-gp") if actions is None else None
    if controller is not None:
        controller.reset(ControlContext.from_env(env))
    obs, info = env.reset(seed=0)
    poses, flown = [], []
    for k in range(len(actions) if actions is not None else 10**9):
        action = controller.act(obs, info) if controller is not None else actions[k]
        obs, _, terminated, truncated, info = env.step(action)
        poses.append(info["eta"])
        flown.append(np.asarray(action, dtype=float))
        if terminated or truncated:
            break
    env.close()
    return np.array(poses), np.array(flown)


def run(reference_step: float, out: Path | None) -> list[str]:
    rows = []
    for label, kwargs in MODES.items():
        coarse, actions = _fly(kwargs, None)
        fine, _ = _fly({**kwargs, "physics_timestep": reference_step}, actions)
        n = min(len(coarse), len(fine))
        dpos = np.max(np.linalg.norm(coarse[:n, :3] - fine[:n, :3], axis=1))
        datt = np.max(np.abs(coarse[:n, 3:] - fine[:n, 3:]))
        rows.append(f"| {label} | {n} | {dpos:.2e} | {math.degrees(datt):.2e} |")
    text = (
        "\n".join(
            [
                "# Physics step convergence",
                "",
                "Command: `python -m benchmarks.convergence --reference-step "
                f"{reference_step:g}`. Nominal MPC (no-gp) on the lemniscate with the paper "
                "disturbance at the default 0.05 s physics step; the same actions replayed "
                f"with a {reference_step:g} s step.",
                "",
                "| mode | steps | max position difference [m] | max attitude difference [deg] |",
                "|---|---:|---:|---:|",
                *rows,
            ]
        )
        + "\n"
    )
    print(text)
    if out is not None:
        write_atomic(out, text)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.convergence",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--reference-step", type=float, default=0.0005)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    ratio = 0.05 / args.reference_step if args.reference_step > 0 else 0.0
    if ratio < 1 or abs(ratio - round(ratio)) > 1e-6:
        parser.error("--reference-step must be positive and divide 0.05 s")
    run(args.reference_step, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
