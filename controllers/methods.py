"""MPC-based methods and the method registry (one source of truth for method names).

A method composes a disturbance estimator (:mod:`controllers.estimators`, fed one
:class:`~controllers.measurement.Measurement` per step) with the NMPC of
:mod:`controllers.mpc`. Every learning method learns ``Delta`` on the x, y, z axes (as the
paper) from the measured disturbance, with the data sets and features of
:mod:`controllers.estimators` (D^1 = first 10 s at 10 Hz for standardisation and
hyperparameters, D^2 = FIFO of 10):

* ``ideal``: nominal MPC; the scenario runs *without* its disturbance (best case).
* ``no-gp``: nominal MPC (``Delta = 0``) with the disturbance present.
* ``oracle``: the MPC is given the true current ``Delta`` with respect to its own model
  (:class:`~controllers.measurement.Truth`; ``info["delta"]`` when plant and model agree),
  held over the horizon -- a lower bound no estimator can beat (the paper has no such row).
* ``last-delta``: the last measured ``Delta`` held (zero-order hold; a naive baseline the
  learners must beat; not in the paper).
* ``mhe-mpc``: moving-horizon estimate of the disturbance force (ref. [30]), see
  :mod:`controllers.mhe`.
* ``gp-mpc``: dense GP (ref. [14]) on D^1 + D^2, hyperparameters incl. noise fitted on D^1.
* ``fast-agp``: forgetting sparse GP (ref. [19]) with lambda = 0.97 and dynamic inducing
  points (authors' Fast-AGP settings: inputs ``[Delta, velocity, force]``).
* ``lambda-1.0``, ``lambda-0.8``, ``lambda-0.6``: ASGP (eqs. 20-23) with a fixed forgetting
  factor, sigma = 0.1 (authors), inducing points as configured in :data:`ASGP_SETTINGS`.
* ``rl-sac``, ``rl-ppo``: a stable-baselines3 policy (``auv-bench train-rl``), see
  :mod:`controllers.rl`; available when the ``rl`` extra and a trained policy exist.
* ``df-gp``: the three ASGPs sharing data and hyperparameters, combined by the LP (26)
  over N = 20 steps with alpha_i = exp(0.05 (N - i)); ``df-gp-qp``: the same GPs combined
  by the simplex-constrained least squares (a convex combination; not in the paper).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.base import ControlContext, Controller, StepStats
from controllers.estimators import (
    DFGPEstimator,
    DisturbanceEstimator,
    GPEstimator,
    HoldLast,
    NoDisturbance,
    Oracle,
)
from controllers.gp.asgp import ForgettingSparseGP
from controllers.gp.dense import DenseGP
from controllers.gp.kernels import SEHyper
from controllers.measurement import Measurement
from controllers.mhe import MHEEstimator
from controllers.mpc import NMPC, MPCConfig

__all__ = ["METHODS", "MPCController", "MethodSpec", "make_method"]


class MPCController(Controller):
    """NMPC (RTI) with a disturbance estimator.

    Args:
        config: NMPC settings.
        name: registry name.
        estimator: the source of the ``Delta`` the MPC uses (default :class:`NoDisturbance`,
            the nominal MPC); fed each step's :class:`Measurement` (see
            :mod:`controllers.estimators`).
    """

    def __init__(
        self,
        config: MPCConfig | None = None,
        name: str = "mpc",
        estimator: DisturbanceEstimator | None = None,
    ) -> None:
        super().__init__()
        self.config = config or MPCConfig()
        self.estimator = estimator if estimator is not None else NoDisturbance()
        self.name = name
        self.mpc: NMPC | None = None
        self._mpc_key: tuple | None = None

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        key = (
            id(context.params),
            context.dt,
            tuple(context.action_low),
            tuple(context.action_high),
        )
        if self.mpc is None or key != self._mpc_key:  # rebuilding costs ~0.1-1 s
            self.mpc = NMPC(
                context.params, context.dt, context.action_low, context.action_high, self.config
            )
            self._mpc_key = key
        self.mpc.reset()
        self.estimator.reset(context.params, context.dt)
        self._actions: deque[np.ndarray] = deque(maxlen=64)  # applied wrenches, newest last
        self._measurement: Measurement | None = None

    def _applied(self, steps_back: int) -> np.ndarray:
        """The wrench applied ``steps_back`` steps before the latest one (0 = latest)."""
        if steps_back >= len(self._actions):
            return np.zeros(4)
        return self._actions[-1 - steps_back]

    def estimate(self, info: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """The disturbance half of a control step: record the wrench applied over the last
        step, hand the estimator this step's measurement and return the ``(Delta, variance)``
        (N, Nm; N^2) for this step. :meth:`act` = this + the MPC solve; its
        ``stats.estimator_ms`` times this."""
        if self.mpc is None or self.context is None:
            raise RuntimeError("call reset(context) before act()")
        if info["time"] > 0.0:
            self._actions.append(np.asarray(info["action"], dtype=float).copy())
        m = Measurement.from_info(info, self.context.params, truth=self.estimator.reads_truth)
        self._measurement = m
        if m.interval_ended or self.estimator.reads_truth:  # no reading before the 1st step
            self.estimator.update(m)
        delta, var = self.estimator.predict()
        return np.where(np.isfinite(delta), delta, 0.0), var

    def act(self, obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:  # noqa: ARG002
        # the Measurement is built from info (obs[:8] is its measured state, plus features)
        start = time.perf_counter()
        delta, var = self.estimate(info)
        estimator_ms = (time.perf_counter() - start) * 1e3
        m = self._measurement
        x = np.asarray(m.state)
        # Delay compensation: predict the delayed measurement forward through the wrenches
        # applied since (the model with the current Delta estimate).
        for k in range(min(m.age, len(self._actions)) - 1, -1, -1):
            x = np.asarray(self.mpc.f_d(x, self._applied(k), delta)).ravel()
        refs = self.context.trajectory.preview(m.time, self.mpc.N, self.context.dt)
        result = self.mpc.solve(x, refs, delta)
        self.failures += not result.ok
        self.stats = StepStats(
            mpc_ms=result.solve_ms,
            estimator_ms=estimator_ms,
            qp_iterations=result.qp_iterations,
            status=result.status,
            failed=not result.ok,
            delta_pred=delta,
            delta_var=var,
            extra=self.estimator.diagnostics(),
        )
        return result.u


@dataclass(frozen=True)
class MethodSpec:
    """A registered method.

    Attributes:
        name: registry name (CLI, tables, tests).
        description: one line for tables and ``--help``.
        factory: builds a fresh controller.
        disturbance_free: run the scenario without its disturbance (the ``ideal`` row).
        unavailable: returns why the method cannot run here (e.g. no trained policy), or
            None when it can.
    """

    name: str
    description: str
    factory: Callable[[], Controller]
    disturbance_free: bool = False
    unavailable: Callable[[], str | None] = lambda: None


def _rl_unavailable(algo: str) -> str | None:
    from importlib.util import find_spec

    from controllers.rl import policy_dir

    if find_spec("stable_baselines3") is None:
        return f"rl-{algo} needs the rl extra (pip install '.[rl]')"
    if not (policy_dir(algo) / "policy.zip").is_file():
        return (
            f"rl-{algo}: no policy at {policy_dir(algo) / 'policy.zip'}; train one with: "
            f"auv-bench train-rl --algo {algo} (then AUV_GYM_RL_DIR=results/rl)"
        )
    return None


def _rl(algo: str) -> MethodSpec:
    def build() -> Controller:
        from controllers.rl import RLController

        return RLController(algo)

    return MethodSpec(
        f"rl-{algo}",
        f"stable-baselines3 {algo.upper()} policy (model-free)",
        build,
        unavailable=lambda: _rl_unavailable(algo),
    )


#: ASGP settings shared by the lambda-* and DF-GP methods. The authors' code used the current
#: training inputs as inducing points (``inducing="inputs"``: exact but O(n^3) per step).
#: The default selects up to 30 inducing points dynamically (novelty rule of
#: :mod:`controllers.gp.asgp`): recursive updates between changes of the set, and new
#: disturbance regimes get inducing points (a set fixed on D^1 cannot extrapolate to them:
#: paper scenario, DF-GP 0.094 m with ``"fixed"`` against 0.031 m with ``"dynamic"``).
ASGP_SETTINGS = {"sigma": 0.1, "window": 10, "inducing": "dynamic", "num_inducing": 30}
DFGP_LAMBDAS = (1.0, 0.8, 0.6)


def _asgp(lambdas: tuple[float, ...], **overrides: Any) -> Callable[[SEHyper], Any]:
    def build(hyper: SEHyper) -> ForgettingSparseGP:
        return ForgettingSparseGP(hyper, lambdas=lambdas, **{**ASGP_SETTINGS, **overrides})

    return build


def _mpc(name: str, estimator: Callable[[], DisturbanceEstimator]) -> Callable[[], Controller]:
    return lambda: MPCController(estimator=estimator(), name=name)


def _fixed_lambda(lam: float) -> MethodSpec:
    name = f"lambda-{lam:.1f}"
    return MethodSpec(
        name,
        f"ASGP, fixed forgetting factor {lam}",
        _mpc(name, lambda: GPEstimator(_asgp((lam,)), name)),
    )


METHODS: dict[str, MethodSpec] = {
    spec.name: spec
    for spec in (
        MethodSpec(
            "ideal",
            "nominal MPC on the undisturbed scenario",
            lambda: MPCController(name="ideal"),
            disturbance_free=True,
        ),
        MethodSpec(
            "no-gp",
            "nominal MPC, Delta = 0, disturbance present",
            lambda: MPCController(name="no-gp"),
        ),
        MethodSpec(
            "oracle", "MPC given the true current Delta (lower bound)", _mpc("oracle", Oracle)
        ),
        MethodSpec(
            "last-delta", "last measured Delta held (naive baseline)", _mpc("last-delta", HoldLast)
        ),
        MethodSpec(
            "mhe-mpc", "moving-horizon estimate of Delta [30]", _mpc("mhe-mpc", MHEEstimator)
        ),
        MethodSpec(
            "gp-mpc",
            "dense GP on D1 + D2 [14]",
            _mpc("gp-mpc", lambda: GPEstimator(lambda h: DenseGP(h, window=10), "gp-mpc")),
        ),
        MethodSpec(
            "fast-agp",
            "forgetting sparse GP, lambda 0.97, dynamic inducing [19]",
            _mpc("fast-agp", lambda: GPEstimator(_asgp((0.97,)), "fast-agp")),
        ),
        *(_fixed_lambda(lam) for lam in DFGP_LAMBDAS),
        MethodSpec(
            "df-gp",
            "DF-GP: LP weights (26) over lambdas 1, 0.8, 0.6",
            _mpc(
                "df-gp",
                lambda: DFGPEstimator(_asgp(DFGP_LAMBDAS), "df-gp", num_models=3, weights="lp"),
            ),
        ),
        MethodSpec(
            "df-gp-qp",
            "DF-GP with convex (QP) weights (not in the paper)",
            _mpc(
                "df-gp-qp",
                lambda: DFGPEstimator(_asgp(DFGP_LAMBDAS), "df-gp-qp", num_models=3, weights="qp"),
            ),
        ),
        _rl("sac"),
        _rl("ppo"),
    )
}


def make_method(name: str) -> Controller:
    """A fresh controller for the registered method ``name``."""
    try:
        spec = METHODS[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r}; valid: {', '.join(METHODS)}") from None
    reason = spec.unavailable()
    if reason:
        raise FileNotFoundError(reason)
    return spec.factory()
