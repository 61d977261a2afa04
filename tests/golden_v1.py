"""The golden v1 rollouts (issue #38): a fixed action sequence on each registered id and
physics backend, recorded once from the code of commit 4bb27da and checked to the bit by
``tests/test_env_golden.py``. A change that moves any of these numbers changes v1's
behaviour and needs a new id (Gymnasium's rule: ``test_identical_behaviour_v45``).

    python -m tests.golden_v1    # rewrite tests/data/golden_v1.npz (only with a new id)
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401  (registers the ids)

PATH = Path(__file__).with_name("data") / "golden_v1.npz"
IDS = {"open": "auv_gym/BlueROV2-v1", "pool": "auv_gym/BlueROV2Pool-v1"}
BACKENDS = ("python", "native")
STEPS = 300


def actions(n: int = STEPS) -> np.ndarray:
    """A deterministic wrench sequence (N, Nm): slow sines on every axis, within bounds."""
    t = np.arange(n)[:, None] * 0.05
    amp = np.array([8.0, 6.0, 4.0, 1.5])
    return amp * np.sin(t * np.array([0.7, 1.1, 0.5, 0.9])) + np.array([0.0, 0.0, 3.9, 0.0])


def rollout(env_id: str, backend: str) -> dict[str, np.ndarray]:
    """Observations, rewards, true states and the lumped disturbance of :func:`actions`."""
    open_water = env_id.endswith("BlueROV2-v1")
    kwargs = {"disturbance": "paper", "max_position_error": 20.0} if open_water else {}
    env = gym.make(env_id, physics_backend=backend, reset_noise_scale=0.02, **kwargs)
    obs, info = env.reset(seed=3)
    out: dict[str, list] = {"obs": [obs], "reward": [], "state": [info["state"]], "delta": []}
    for a in actions():
        obs, reward, terminated, truncated, info = env.step(a)
        out["obs"].append(obs)
        out["reward"].append(reward)
        out["state"].append(info["state"])
        out["delta"].append(info["delta"])
        if terminated or truncated:
            break
    env.close()
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def record() -> dict[str, np.ndarray]:
    return {
        f"{key}_{backend}_{field}": value
        for key, env_id in IDS.items()
        for backend in BACKENDS
        for field, value in rollout(env_id, backend).items()
    }


if __name__ == "__main__":
    np.savez_compressed(PATH, **record())
    print(f"wrote {PATH}")
