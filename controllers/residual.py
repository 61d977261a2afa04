"""Residual RL: a policy's bounded correction on top of a base controller's action.

The strong RL baseline against a learned-disturbance MPC is not a policy from scratch but a
*residual* one (Johannink et al., 2019, *Residual reinforcement learning for robot
control*; Silver et al., 2018, *Residual policy learning*): the base controller -- any
registered method, the nominal MPC ``no-gp`` by default -- acts, and the policy adds a
correction. A policy that outputs zero is the base controller, so learning starts where the
MPC is.

The applied wrench (N, Nm, body frame) is ``a = a_base + s * a_max * r`` with the policy's
``r`` in ``[-1, 1]^4`` and :data:`RESIDUAL_SHARE` ``s = 0.25``, then the env clips to its
bounds. A quarter of the thrusters' authority (``a_max`` = 129.7, 129.7, 183.4 N and 34.6 Nm:
32, 32, 46 N and 8.7 Nm) covers every disturbance of the benchmark's scenarios with room to
spare (the paper's profile peaks at 3.6 N, a taut pool tether pulls tens of N) while a
policy at its limits stays a correction: it cannot take more than a quarter of the authority
away from the MPC.

What the policy observes: the env's observation, then the base action over ``a_max`` (4)
and the base action's predicted next-state error (4): the reference at ``t + T`` minus the
one-step prediction of the nominal 4-DOF model (Table I, ``Delta = 0``, RK4 of eq. (9)) from
the measured state under the base action -- position in the body frame of the measured
heading (m), heading wrapped (rad), as the observation's own tracking errors. It tells the
policy what the base expects to miss if the model were right.

:class:`ResidualEnv` is the training env (a Gymnasium wrapper that runs the base controller
inside it); :class:`ResidualController` flies a trained residual policy over its base in the
benchmark harness. Both call the base in the harness's order (``act``, then ``prepare``,
then the env's step), so with a zero residual the episode is the base's, to the bit (tested).
The base's own history is its own actions: a base with delay compensation (a
``measurement_delay``) predicts through them, not through the residual.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from auv_gym.dynamics import rk4, state_derivative
from auv_gym.observer import wrap
from auv_gym.params import get_params
from controllers.base import ControlContext, Controller

__all__ = [
    "RESIDUAL_FEATURES",
    "RESIDUAL_SHARE",
    "ResidualController",
    "ResidualEnv",
    "build",
    "compose",
    "residual_features",
]

#: The residual's bound as a share of the action bounds (see the module docstring).
RESIDUAL_SHARE = 0.25
#: The entries the residual policy's observation adds to the env's.
RESIDUAL_FEATURES = 8
_TABLE_I = get_params("table_i")


def compose(base: np.ndarray, residual: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The wrench (4,) to apply: ``base`` plus ``RESIDUAL_SHARE * high * residual``, the
    residual clipped to ``[-1, 1]`` first (N, Nm; the env clips the sum to its bounds)."""
    r = np.clip(np.asarray(residual, dtype=np.float64), -1.0, 1.0)
    return np.asarray(base, dtype=np.float64) + RESIDUAL_SHARE * np.asarray(high) * r


def residual_features(
    info: Mapping[str, Any], base: np.ndarray, context: ControlContext
) -> np.ndarray:
    """The residual policy's extra inputs (8,): ``base / a_max`` and the base action's
    predicted next-state error (module docstring), from the step's ``info`` (its
    ``measured_state`` and ``measurement_time``, s) and the episode's ``context``."""
    high = np.asarray(context.action_high, dtype=np.float64)
    x = np.asarray(info["measured_state"], dtype=np.float64)
    predicted = rk4(
        lambda xx, uu, dd: state_derivative(xx, uu, dd, _TABLE_I), x, base, None, context.dt
    )
    ref = context.trajectory.reference(float(info["measurement_time"]) + context.dt)
    psi = float(x[6])
    c, s = math.cos(psi), math.sin(psi)
    dx, dy = ref[0] - predicted[0], ref[1] - predicted[1]
    error = [
        c * dx + s * dy,
        c * dy - s * dx,
        ref[2] - predicted[2],
        wrap(ref[6] - predicted[6]),
    ]
    return np.concatenate((np.asarray(base) / high, error))


def _base(base: str | Controller, options: Mapping[str, Any] | None) -> Controller:
    if isinstance(base, Controller):
        return base
    from controllers.registry import make_method

    return make_method(base, **dict(options or {}))


class ResidualEnv(gym.Wrapper):
    """The training env of a residual policy: ``env`` with the base controller inside.

    The action is the residual ``r`` in ``[-1, 1]^4``; the observation is the env's with
    :func:`residual_features` appended. ``info`` gains ``base_action`` and ``residual``
    (N, Nm: what was added before the env's clipping).

    Args:
        env: an ``auv_gym`` env (wrapped or not).
        base: a registered method's name (``"no-gp"``) or a controller.
        base_options: the method's options (a scenario's ``[method.<name>]``).
    """

    def __init__(
        self,
        env: gym.Env,
        base: str | Controller = "no-gp",
        base_options: Mapping[str, Any] | None = None,
    ) -> None:
        super().__init__(env)
        self.base = _base(base, base_options)
        self.action_space = spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
        inner = env.observation_space
        assert isinstance(inner, spaces.Box) and inner.shape is not None
        n = inner.shape[0] + RESIDUAL_FEATURES
        self.observation_space = spaces.Box(-np.inf, np.inf, (n,), dtype=np.float64)
        self._context: ControlContext | None = None
        self._base_action = np.zeros(4)

    def _observe(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The base's action for this measurement (then its preparation), and the policy's
        observation."""
        assert self._context is not None
        self._base_action = np.asarray(self.base.act(obs, info), dtype=np.float64)
        self.base.prepare()
        features = residual_features(info, self._base_action, self._context)
        return np.concatenate((np.asarray(obs, dtype=np.float64), features))

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the env and the base controller on its context; the observation with the
        residual features (:func:`residual_features`)."""
        # the env first: a task wrapper inside may draw a new trajectory at its reset
        obs, info = self.env.reset(seed=seed, options=options)
        self._context = ControlContext.from_env(self.env, seed=seed)
        self.base.reset(self._context)
        return self._observe(obs, info), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply the base controller's wrench plus the bounded residual ``action``
        (:func:`compose`); the base acts again on the new measurement."""
        assert self._context is not None, "reset() first"
        base = self._base_action
        applied = compose(base, action, self._context.action_high)
        obs, reward, terminated, truncated, info = self.env.step(applied)
        info["base_action"] = base
        info["residual"] = applied - base
        # the base acts on the last observation too: SB3 bootstraps a truncated episode's
        # value from it (the harness would not ask; the episode's actions are unchanged)
        return self._observe(obs, info), float(reward), terminated, truncated, info


class ResidualController(Controller):
    """A base controller plus a residual policy, through the controller interface (what the
    harness flies as ``rl-residual-*``).

    Args:
        base: a registered method's name or a controller.
        policy: maps the residual policy's observation (the env's observation with
            :func:`residual_features`) to ``r`` in ``[-1, 1]^4`` (e.g. an
            :class:`~controllers.rl.RLController`'s prediction); None: zero, the base alone.
        base_options: the base method's options.
    """

    def __init__(
        self,
        base: str | Controller = "no-gp",
        policy: Any = None,
        base_options: Mapping[str, Any] | None = None,
        name: str = "residual",
    ) -> None:
        super().__init__()
        self.base = _base(base, base_options)
        self.policy = policy
        self.name = name

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        self.base.reset(context)

    def act(self, obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        """The base's wrench plus the policy's bounded residual (N, Nm)."""
        context = self._episode_context()
        base = np.asarray(self.base.act(obs, info), dtype=np.float64)
        self.stats = self.base.stats
        if self.policy is None:
            return compose(base, np.zeros(4), context.action_high)
        features = residual_features(info, base, context)
        residual = self.policy(np.concatenate((np.asarray(obs, dtype=np.float64), features)))
        return compose(base, residual, context.action_high)

    def prepare(self) -> float:
        """The base's preparation."""
        return self.base.prepare()


def build(name: str, algo: str, policy: str, base: str = "no-gp") -> ResidualController:
    """The registry's entry point for ``rl-residual-<algo>``: the residual policy ``policy``
    (an SB3 folder, :func:`controllers.rl.policy_dir`; loading it unpickles, so the rule of
    :class:`~controllers.rl.RLController` applies) over the method ``base``."""
    from controllers.rl import RLController

    rl = RLController(algo, policy=policy)
    controller = ResidualController(base, policy=rl.predict, name=name)
    #: what acted, for the run summary (as an RLController's)
    controller.policy_sha256 = rl.policy_sha256  # type: ignore[attr-defined]
    controller.policy_files = rl.policy_files  # type: ignore[attr-defined]
    return controller
