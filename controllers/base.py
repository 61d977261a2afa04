"""The controller interface shared by every method (MPC variants, learners, RL adapter)."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auv_gym.params import VehicleParams
from auv_gym.trajectories import Trajectory

__all__ = ["ControlContext", "Controller", "StepStats"]


@dataclass(frozen=True)
class ControlContext:
    """What a controller needs to know about the task before an episode.

    Attributes:
        trajectory: the reference (NED, see :mod:`auv_gym.trajectories`).
        dt: control period (s).
        action_low, action_high: wrench bounds ``[X, Y, Z, Mz]`` (N, Nm) of the env.
        params: the controller's *model* parameters (may differ from the plant's).
        seed: the episode's seed, for randomness of the controller's own (a simulated
            fault such as ``controllers.authors``' ``flown-noise``); ``None``: not given
            (such a controller then draws from seed 0).
    """

    trajectory: Trajectory
    dt: float
    action_low: np.ndarray
    action_high: np.ndarray
    params: VehicleParams
    seed: int | None = None

    @classmethod
    def from_env(
        cls, env: Any, params: VehicleParams | None = None, seed: int | None = None
    ) -> ControlContext:
        """Context of a :class:`auv_gym.env.BlueROV2Env` (wrapped or not); the model parameters
        default to the plant's."""
        base = env.unwrapped
        return cls(
            trajectory=base.trajectory,
            dt=base.control_period,
            action_low=np.asarray(base.action_space.low, dtype=float),
            action_high=np.asarray(base.action_space.high, dtype=float),
            params=params or base.params,
            seed=seed,
        )


@dataclass
class StepStats:
    """Per-step diagnostics of a controller (the last call of :meth:`Controller.act`).

    Attributes:
        mpc_ms: wall time of the optimisation (ms).
        estimator_ms: wall time of the disturbance estimator (ms), NaN without one.
        qp_iterations: iterations of the QP (or NLP) solver.
        status: solver status text (``"ok"`` on success).
        failed: whether this step fell back to the shifted previous plan.
        delta_pred: the disturbance ``Delta`` (N, N, N, Nm) the model used at the first stage.
        delta_var: its predictive variance (N^2, ...), NaN when not available.
        delta_meas: the measured disturbance the estimator was given this step (N, N, N, Nm;
            eq. (9) as this controller formed it, its switches included: what the authors'
            recorder logged as the feature), NaN for a controller that measures none.
        extra: method-specific values to log (e.g. DF-GP weights ``eta_x_0``...).
    """

    mpc_ms: float = 0.0
    estimator_ms: float = math.nan
    qp_iterations: int = 0
    status: str = "ok"
    failed: bool = False
    delta_pred: np.ndarray = field(default_factory=lambda: np.zeros(4))
    delta_var: np.ndarray = field(default_factory=lambda: np.full(4, math.nan))
    delta_meas: np.ndarray = field(default_factory=lambda: np.full(4, math.nan))
    extra: dict[str, float] = field(default_factory=dict)


class Controller(ABC):
    """Maps the measurement of each step to a wrench in physical units.

    Usage::

        controller.reset(ControlContext.from_env(env))
        obs, info = env.reset(seed=0)
        while not done:
            action = controller.act(obs, info)
            obs, reward, terminated, truncated, info = env.step(action)
    """

    #: Registry name of the method.
    name: str = "controller"

    def __init__(self) -> None:
        self.stats = StepStats()
        self.failures = 0
        self.context: ControlContext | None = None

    def reset(self, context: ControlContext) -> None:
        """Prepare for a new episode."""
        self.context = context
        self.stats = StepStats()
        self.failures = 0

    def _episode_context(self) -> ControlContext:
        """The context :meth:`reset` set; a RuntimeError before the first reset."""
        if self.context is None:
            raise RuntimeError(f"{type(self).__name__}: call reset(context) before act()")
        return self.context

    def prepare(self) -> float:
        """Work for the next step that does not need its measurement (an RTI MPC's
        preparation phase), done after :meth:`act` while the plant moves; returns its wall
        time (ms). Default: nothing to prepare."""
        return 0.0

    @abstractmethod
    def act(self, obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        """Wrench ``[X, Y, Z, Mz]`` (N, Nm) for the measurement in ``obs``/``info`` (the env's
        ``info["measured_state"]`` and ``info["time"]``; oracles may read more of ``info``)."""
