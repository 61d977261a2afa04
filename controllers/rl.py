"""Adapter: a stable-baselines3 policy acting through the common controller interface.

The policy was trained (``auv-bench train-rl``) on ``auv_gym/BlueROV2-v1`` wrapped in
Gymnasium's ``RescaleAction`` to [-1, 1], with observations normalised by SB3's
``VecNormalize`` whose statistics are saved beside the model (``vecnormalize.pkl``). The
adapter applies the same normalisation, predicts deterministically and rescales the action
back to the wrench bounds (N, Nm). Torch and stable-baselines3 are imported lazily (the
``rl`` extra).

Trust: loading a policy unpickles its files (SB3's ``load`` and ``vecnormalize.pkl`` are
pickle-based), which can execute code. So every file of a policy is hashed
(:func:`policy_files`, recorded in each run's summary); a shipped policy must match the
hashes pinned beside it (``SHA256SUMS``); a policy from anywhere else loads only with an
explicit opt-in (``trust=True`` or ``AUV_GYM_TRUST_POLICIES=1``) -- trust it as you would
trust running its author's code.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import time
from collections import deque
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from auv_gym.params import get_params
from controllers.base import ControlContext, Controller, StepStats
from controllers.measurement import Measurement

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

__all__ = [
    "ALGORITHMS",
    "POLICIES",
    "POLICY_FILES",
    "RLController",
    "policy_dir",
    "policy_files",
    "with_extras",
]

ALGORITHMS = ("sac", "ppo")
_TABLE_I = get_params("table_i")
#: The shipped policies (package data, so a wheel install finds them too).
POLICIES = Path(__file__).resolve().parent / "policies"


#: The files of a policy folder that loading reads (and unpickles).
POLICY_FILES = ("policy.zip", "vecnormalize.pkl", "train.json")


def policy_files(folder: Path) -> dict[str, str]:
    """SHA-256 (hex) of each file of :data:`POLICY_FILES` present in ``folder``."""
    return {
        name: hashlib.sha256((folder / name).read_bytes()).hexdigest()
        for name in POLICY_FILES
        if (folder / name).is_file()
    }


def check_policy_trust(folder: Path, trust: bool | None = None) -> None:
    """Refuse to load the policy in ``folder`` unless it is a shipped one matching its
    pinned hashes or the caller opted in (``trust=True``, or ``AUV_GYM_TRUST_POLICIES=1``
    when ``trust`` is None). Every loader of a policy folder calls this first.

    Raises:
        PermissionError: not shipped and not trusted (loading would unpickle its files).
        ValueError: a shipped policy whose files do not match its ``SHA256SUMS``.
    """
    _check_trust(Path(folder), policy_files(Path(folder)), trust)


def _check_trust(folder: Path, files: dict[str, str], trust: bool | None) -> None:
    """A shipped policy must match its pinned ``SHA256SUMS``; any other needs the opt-in."""
    pinned_path = folder / "SHA256SUMS"
    if folder.resolve().parent == POLICIES.resolve() and pinned_path.is_file():
        pinned = {  # sha256sum's lines: "<digest>  <name>"
            name: digest
            for digest, name in (
                line.split() for line in pinned_path.read_text().splitlines() if line
            )
        }
        changed = [n for n in sorted(set(pinned) | set(files)) if pinned.get(n) != files.get(n)]
        if changed:
            raise ValueError(
                f"shipped policy {folder} does not match its pinned hashes ({pinned_path}): "
                f"{', '.join(changed)} changed; reinstall the package"
            )
        return
    if trust is None:
        trust = os.environ.get("AUV_GYM_TRUST_POLICIES") == "1"
    if not trust:
        raise PermissionError(
            f"loading the policy at {folder / 'policy.zip'} unpickles its files (SB3's "
            "loaders and vecnormalize.pkl are pickle-based and can execute code); if you "
            "trust its source, pass trust=True or set AUV_GYM_TRUST_POLICIES=1"
        )


def policy_dir(policy: str) -> Path:
    """Where ``rl-<policy>``'s policy lives: ``$AUV_GYM_RL_DIR/<policy>`` when that variable
    is set (e.g. ``AUV_GYM_RL_DIR=results/rl`` after ``auv-bench train-rl``), else the policy
    shipped in ``controllers/policies/<policy>`` (trained as ``results/rl/README.md`` says)."""
    base = os.environ.get("AUV_GYM_RL_DIR")
    return (Path(base) if base else POLICIES) / policy


def with_extras(obs: np.ndarray, info: Mapping[str, Any], extras: tuple[str, ...]) -> np.ndarray:
    """``obs`` of an env made without ``observation_extras`` extended by ``extras`` as the env
    would have built them (see ``auv_gym.env.OBSERVATION_EXTRAS``) from the same step's
    ``info``: what a policy trained with extras needs in a scenario that does not set them."""
    if not extras:
        return np.asarray(obs, dtype=np.float64)
    parts = [np.asarray(obs, dtype=np.float64)]
    for extra in extras:
        if extra == "acceleration":
            parts.append(np.asarray(info["measured_acceleration"], dtype=np.float64))
        elif extra == "disturbance":  # eq. (9) with Table I, as the env computes it
            parts.append(Measurement.from_info(info, _TABLE_I).disturbance)
        elif extra == "action":
            parts.append(np.asarray(info["action"], dtype=np.float64))
        else:
            raise ValueError(f"unknown observation extra {extra!r}")
    return np.concatenate(parts)


class RLController(Controller):
    """Deterministic SB3 policy; ``stats.estimator_ms`` holds the inference time."""

    def __init__(
        self,
        algo: str = "sac",
        folder: Path | None = None,
        policy: str | None = None,
        trust: bool | None = None,
    ) -> None:
        super().__init__()
        if algo not in ALGORITHMS:
            raise ValueError(f"algo must be one of {', '.join(ALGORITHMS)}, got {algo!r}")
        self.algo = algo
        policy = policy or algo
        self.name = f"rl-{policy}"
        self.folder = Path(folder) if folder is not None else policy_dir(policy)
        model_path = self.folder / "policy.zip"
        if not model_path.is_file():
            raise FileNotFoundError(
                f"no {self.name} policy at {model_path}; train one with: auv-bench train-rl "
                f"--algo {algo} --out {self.folder}"
            )
        #: SHA-256 of every file loading reads (recorded in every run summary)
        self.policy_files = policy_files(self.folder)
        _check_trust(self.folder, self.policy_files, trust)
        import stable_baselines3 as sb3

        #: which policy file acted (recorded in every run summary) -- its SHA-256, 16 hex digits
        self.policy_sha256 = self.policy_files["policy.zip"][:16]
        algorithms: dict[str, type[BaseAlgorithm]] = {"sac": sb3.SAC, "ppo": sb3.PPO}
        self.model = algorithms[algo].load(str(model_path), device="cpu")
        facts_path = self.folder / "train.json"
        facts = json.loads(facts_path.read_text()) if facts_path.is_file() else {}
        self.extras: tuple[str, ...] = tuple(facts.get("observation_extras", ()))
        #: observations the policy sees at once (train-rl --frame-stack), oldest first
        self.frame_stack = int(facts.get("frame_stack", 1))
        self._history: deque[np.ndarray] = deque(maxlen=self.frame_stack)
        norm = self.folder / "vecnormalize.pkl"
        self._obs_rms = None
        if norm.is_file():
            with norm.open("rb") as fh:
                vec = pickle.load(fh)
            self._obs_rms, self._clip, self._eps = vec.obs_rms, vec.clip_obs, vec.epsilon

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        self._history.clear()

    def policy_input(self, obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        """The observation the policy was trained on, before normalisation: ``obs`` with the
        ``observation_extras`` built from ``info`` when the scenario's env does not provide
        them, and the last ``frame_stack`` of them, oldest first, padded at the episode's
        start with the first (as Gymnasium's ``FrameStackObservation``). Call once per step."""
        o = np.asarray(obs, dtype=np.float64)
        shape = self.model.observation_space.shape
        if shape is None:  # SB3's Box observations always have one
            raise ValueError(f"{self.name}: the policy's observation space has no shape")
        size = shape[0] // self.frame_stack
        if self.extras and o.size + 4 * len(self.extras) == size:
            o = with_extras(o, info, self.extras)  # the scenario's env does not add them
        if self.frame_stack == 1:
            return o
        if not self._history:
            self._history.extend([o] * (self.frame_stack - 1))
        self._history.append(o)
        return np.concatenate(self._history)

    def predict(self, o: np.ndarray) -> np.ndarray:
        """The deterministic action in the policy's own units, ``[-1, 1]^4``, for its input
        ``o`` (:meth:`policy_input`; normalised here as in training)."""
        if self._obs_rms is not None:
            o = np.clip(
                (o - self._obs_rms.mean) / np.sqrt(self._obs_rms.var + self._eps),
                -self._clip,
                self._clip,
            )
        scaled, _ = self.model.predict(o.astype(np.float32), deterministic=True)
        return np.asarray(scaled)

    def act(self, obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        """The policy's deterministic action (N, Nm) for this step's ``obs`` and ``info``."""
        start = time.perf_counter()
        scaled = self.predict(self.policy_input(obs, info))
        context = self._episode_context()
        low, high = context.action_low, context.action_high
        action = low + (np.clip(scaled, -1.0, 1.0) + 1.0) * 0.5 * (high - low)
        ms = (time.perf_counter() - start) * 1e3
        self.stats = StepStats(estimator_ms=ms, delta_pred=np.zeros(4))
        return action.astype(np.float64)


def build(name: str, algo: str, policy: str) -> RLController:
    """The registry's entry point for ``rl-<policy>``."""
    controller = RLController(algo, policy=policy)
    controller.name = name
    return controller
