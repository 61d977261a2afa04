"""The MPC-based methods: the MPC controller and the builders the registry points to.

The registry itself (names, labels, colours, descriptions) is :mod:`controllers.registry`.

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
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from auv_gym._validation import unit_interval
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
from controllers.registry import DFGP_LAMBDAS, METHODS, MethodSpec, make_method

__all__ = ["ASGP_SETTINGS", "METHODS", "MPCController", "MethodSpec", "make_method"]


class MPCController(Controller):
    """NMPC (RTI) with a disturbance estimator.

    Args:
        config: NMPC settings.
        name: registry name.
        estimator: the source of the ``Delta`` the MPC uses (default :class:`NoDisturbance`,
            the nominal MPC); fed each step's :class:`Measurement` (see
            :mod:`controllers.estimators`).
        solver: factory of the RTI solver, with :class:`NMPC`'s signature and interface
            (``solve``, ``prepare``, ``reset``, ``f_d``, ``N``); default :class:`NMPC`
            (``benchmarks.acados_mpc.AcadosMPC`` is the other one).
    """

    def __init__(
        self,
        config: MPCConfig | None = None,
        name: str = "mpc",
        estimator: DisturbanceEstimator | None = None,
        solver: Callable[..., NMPC] | None = None,
    ) -> None:
        super().__init__()
        self.config = config or MPCConfig()
        self.solver = solver or NMPC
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
            self.mpc = self.solver(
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

    def prepare(self) -> float:
        """The RTI preparation phase for the next step (:meth:`NMPC.prepare`), with the
        estimator's current Delta and the references one control period after this
        measurement: exact whenever the next step's Delta and references turn out the same
        (the nominal MPC), else the next step assembles its QP itself."""
        if self.mpc is None or self._measurement is None or self.context is None:
            return 0.0
        delta, _ = self.estimator.predict()
        delta = np.where(np.isfinite(delta), delta, 0.0)
        dt = self.context.dt
        t_next = (round(self._measurement.time / dt) + 1) * dt  # as the env counts time: k Ts
        refs = self.context.trajectory.preview(t_next, self.mpc.N, self.context.dt)
        return self.mpc.prepare(refs, delta)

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


#: ASGP settings shared by the lambda-* and DF-GP methods. The authors' code used the current
#: training inputs as inducing points (``inducing="inputs"``: exact but O(n^3) per step).
#: The default selects up to 30 inducing points dynamically (novelty rule of
#: :mod:`controllers.gp.asgp`): recursive updates between changes of the set, and new
#: disturbance regimes get inducing points. On ``paper-sim-nominal`` a set fixed on D^1 does
#: about as well (DF-GP 0.0086 against 0.0084 m, ``python -m benchmarks.ablations``,
#: ``results/ablations.md``); it needed the jittered Cholesky of eq. (23) to run at all.
ASGP_SETTINGS = {"sigma": 0.1, "window": 10, "inducing": "dynamic", "num_inducing": 30}


def _asgp(lambdas: tuple[float, ...], **overrides: Any) -> Callable[[SEHyper], Any]:
    def build(hyper: SEHyper) -> ForgettingSparseGP:
        return ForgettingSparseGP(hyper, lambdas=lambdas, **{**ASGP_SETTINGS, **overrides})

    return build


# ---------------------------------------------------------------- builders (the registry's
# entry points, controllers.registry): each returns a fresh controller named ``name``.
def nominal(name: str) -> MPCController:
    """The nominal MPC, ``Delta = 0`` (``ideal``, ``no-gp``)."""
    return MPCController(name=name)


def oracle(name: str) -> MPCController:
    return MPCController(name=name, estimator=Oracle())


def hold_last(name: str) -> MPCController:
    return MPCController(name=name, estimator=HoldLast())


def mhe(name: str, qp_solver: str = "hpipm") -> MPCController:
    """Moving-horizon estimator; option ``qp_solver`` (``"hpipm"`` with OSQP as its
    fallback, or ``"osqp"``) for its QP."""
    return MPCController(name=name, estimator=MHEEstimator(qp_solver=qp_solver))


def gp_mpc(name: str, window: int = 10) -> MPCController:
    """Dense GP over the last ``window`` samples (option ``window``)."""
    return MPCController(
        name=name, estimator=GPEstimator(lambda h: DenseGP(h, window=window), name)
    )


def fast_agp(name: str, lam: float = 0.97) -> MPCController:
    """One forgetting sparse GP; option ``lam``: its forgetting factor (eq. (20))."""
    return MPCController(
        name=name,
        estimator=GPEstimator(_asgp((unit_interval("lam", lam, closed_right=True),)), name),
    )


def fixed_lambda(name: str, lam: float) -> MPCController:
    return MPCController(
        name=name,
        estimator=GPEstimator(_asgp((unit_interval("lam", lam, closed_right=True),)), name),
    )


def df_gp(
    name: str, weights: str, lambdas: Sequence[float] = DFGP_LAMBDAS, qp_solver: str = "exact"
) -> MPCController:
    """DF-GP over the forgetting factors ``lambdas`` (option; default 1, 0.8, 0.6); option
    ``qp_solver`` (``"exact"`` or ``"osqp"``) for df-gp-qp's weights."""
    lambdas = tuple(unit_interval("lambdas entry", lam, closed_right=True) for lam in lambdas)
    if not lambdas:
        raise ValueError("lambdas must name at least one forgetting factor")
    estimator = DFGPEstimator(
        _asgp(lambdas), name, num_models=len(lambdas), weights=weights, qp_solver=qp_solver
    )
    return MPCController(name=name, estimator=estimator)
