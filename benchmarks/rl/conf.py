"""Training setups as files: ``benchmarks/rl/hyperparams/<algo>.yml``, one entry per family.

The layout is rl-zoo3's (``hyperparams/<algo>.yml`` of DLR-RM/rl-baselines3-zoo): its own
keys (``n_timesteps``, ``n_envs``, ``policy``, ``normalize``, ``frame_stack``), then the
stable-baselines3 algorithm's constructor arguments; a ``training_env`` table holds the
training env's layout, which only ``auv-bench train-rl`` knows (:func:`benchmarks.rl.train.
train`'s ``scenes``, ``sensors``, ``dofs``, ``extras``, ``alive_bonus``, ``residual``).
Differences from rl-zoo3, each refused rather than guessed: ``normalize`` is a table (rl-zoo3
also takes a Python expression as a string, which would be evaluated), ``policy`` is
``MlpPolicy``, and the observation normalisation is always on with ``clip_obs`` 10 (what every
shipped policy used). A key the file should not hold -- a typo, an argument the algorithm
does not take -- is an error naming it: a silently ignored setting would train something else
than the file says.
"""

from __future__ import annotations

import hashlib
import inspect
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from benchmarks.harness.errors import UsageError

__all__ = ["HYPERPARAMS", "TrainConf", "load_conf"]

#: The shipped families' files.
HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"
#: rl-zoo3's own keys of an entry (the rest are the algorithm's arguments).
ZOO_KEYS = ("n_timesteps", "n_envs", "policy", "normalize", "frame_stack", "training_env")
#: The training env's keys (``train``'s arguments of the same names).
ENV_KEYS = ("scenes", "sensors", "dofs", "extras", "alive_bonus", "residual")
#: The constructor arguments ``train`` sets itself.
_SET_BY_TRAIN = {"policy", "env", "seed", "verbose", "device", "tensorboard_log"}


@dataclass(frozen=True)
class TrainConf:
    """One family's training setup, read from its file.

    Attributes:
        file: the file; ``family``: its entry; ``sha256``: the file's hash (hex).
        algo: ``"ppo"`` or ``"sac"`` (the file's name).
        timesteps, envs, frame_stack: rl-zoo3's ``n_timesteps``, ``n_envs``, ``frame_stack``.
        norm_reward: ``normalize.norm_reward``.
        algo_kwargs: the algorithm's constructor arguments.
        env: the training env's layout (:data:`ENV_KEYS`).
    """

    file: Path
    family: str
    sha256: str
    algo: str
    timesteps: int
    envs: int
    frame_stack: int
    norm_reward: bool
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    env: dict[str, Any] = field(default_factory=dict)


def _algorithm_arguments(algo: str) -> set[str]:
    import stable_baselines3 as sb3

    cls: type = {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]
    return set(inspect.signature(cls).parameters) - {"_init_setup_model"}


def _positive_int(entry: Mapping[str, Any], key: str, default: int, where: str) -> int:
    value = entry.get(key, default)
    if isinstance(value, float) and value.is_integer():
        value = int(value)  # rl-zoo3 writes !!float 1e6
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise UsageError(f"{where}: {key} must be a positive integer, got {value!r}")
    return value


def load_conf(path: str | Path, family: str) -> TrainConf:
    """The entry ``family`` of the file ``path`` (``ppo.yml`` or ``sac.yml``).

    Raises:
        UsageError: no such file or entry, an unknown key (named), or a value of the wrong
            kind.
    """
    import yaml

    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise UsageError(f"--conf-file {path}: {exc.strerror or exc}") from None
    algo = path.stem
    if algo not in ("ppo", "sac"):
        raise UsageError(f"{path}: the file is named for its algorithm: ppo.yml or sac.yml")
    data = yaml.safe_load(raw)
    if not isinstance(data, dict) or family not in data:
        known = ", ".join(sorted(data)) if isinstance(data, dict) else "none"
        raise UsageError(f"{path}: no entry {family!r} (entries: {known})")
    entry, where = data[family], f"{path} [{family}]"
    if not isinstance(entry, dict):
        raise UsageError(f"{where}: an entry is a table of settings")
    allowed = (set(ZOO_KEYS) | _algorithm_arguments(algo)) - _SET_BY_TRAIN
    unknown = sorted(set(entry) - allowed - {"policy"})
    if unknown:
        raise UsageError(
            f"{where}: unknown key(s) {', '.join(unknown)} (rl-zoo3's keys, {algo.upper()}'s "
            "arguments or training_env)"
        )
    if entry.get("policy", "MlpPolicy") != "MlpPolicy":
        raise UsageError(f"{where}: policy must be MlpPolicy, got {entry['policy']!r}")
    normalize = entry.get("normalize", {"norm_obs": True, "norm_reward": False})
    if (
        not isinstance(normalize, dict)
        or set(normalize) - {"norm_obs", "norm_reward", "clip_obs"}
        or normalize.get("norm_obs", True) is not True
        or normalize.get("clip_obs", 10.0) != 10.0
        or not isinstance(normalize.get("norm_reward", False), bool)
    ):
        raise UsageError(
            f"{where}: normalize is a table {{norm_obs: true, norm_reward: true|false}} "
            f"(observations are always normalised, clipped at 10), got {normalize!r}"
        )
    env = entry.get("training_env", {})
    if not isinstance(env, dict) or set(env) - set(ENV_KEYS):
        extra = sorted(set(env) - set(ENV_KEYS)) if isinstance(env, dict) else env
        raise UsageError(f"{where}: training_env takes {', '.join(ENV_KEYS)}; unknown: {extra}")
    return TrainConf(
        file=path,
        family=family,
        sha256=hashlib.sha256(raw).hexdigest(),
        algo=algo,
        timesteps=_positive_int(entry, "n_timesteps", 100_000, where),
        envs=_positive_int(entry, "n_envs", 1, where),
        frame_stack=_positive_int(entry, "frame_stack", 1, where),
        norm_reward=bool(normalize.get("norm_reward", False)),
        algo_kwargs={k: v for k, v in entry.items() if k not in ZOO_KEYS},
        env=dict(env),
    )
