"""Disturbance estimators: from measurements to the ``Delta`` the MPC uses next step.

Timing (paper Sec. V-C). At control step k the controller has the measured state ``x_k``, the
IMU's body acceleration ``nu_dot_k`` at the end of the last interval and the wrench
``u_{k-1}`` applied over it. The *measured disturbance* is the residual of the model, eq. (9)::

    Delta_k = M (nu_dot_k - f(x_k, u_{k-1}, 0))          (auv_gym.dynamics.measured_delta)

Each GP axis j in (x, y, z) uses the features of eq. (24) (default H = 1)::

    f_k = [Delta_k_j, nu_k_j, u_{k-1}_j]       a_k = [f_k, ..., f_{k-H+1}]

The authors also appended the first differences ``f_k - f_{k-1}`` (6-D inputs);
``differences=True`` does that. It is off by default: an early version of this pipeline was
far worse with them; with the current one they cost little (``auv-bench study ablations``,
``results/ablations.md``).

Each axis is trained on pairs ``(a_{k-1}, Delta_k_j)`` (target of eq. (25), one step after
the input) and queried at ``a_k`` for ``Delta_{k+1}_j``. Data sets (authors,
``docs/authors-implementation.md``): ``D^1`` = the pairs of the first ``d1_duration = 10 s``,
every ``d1_stride = 2``-th control step (10 Hz; the authors logged 88 samples at 9 Hz), used
once to standardise inputs and targets
and to fit the hyperparameters by 50 CG iterations of eq. (17); ``D^2`` = a FIFO of the latest
``window = 10`` pairs. Until ``D^1`` is complete the estimate is zero (the nominal MPC).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar, Protocol

import numpy as np

from auv_gym.dynamics import measured_delta
from auv_gym.params import VehicleParams
from controllers.gp.kernels import SEHyper, fit_hyperparameters
from controllers.gp.weights import (
    OSQPSimplexLeastSquares,
    horizon_weights,
    lp_weights,
    qp_weights,
)
from controllers.measurement import Measurement
from controllers.registry import AXES

__all__ = [
    "DFGPEstimator",
    "DisturbanceEstimator",
    "GPEstimator",
    "HoldLast",
    "NoDisturbance",
    "Oracle",
    "SampledEstimator",
    "measured_disturbance",
]

AXIS_NAMES = AXES  # the one list of the disturbance's axes (controllers.registry)


def measured_disturbance(
    x: np.ndarray, nu_dot: np.ndarray, u_prev: np.ndarray, params: VehicleParams
) -> np.ndarray:
    """``Delta`` (N, N, N, Nm) implied by the measured acceleration, eq. (9); see module doc."""
    return measured_delta(x, nu_dot, u_prev, params)  # eq. (9) solved for Delta


class DisturbanceEstimator(ABC):
    """Predicts the body-frame ``Delta`` for the next control interval from measurements.

    Every disturbance source of the MPC is one: :class:`NoDisturbance` (the nominal MPC),
    :class:`Oracle`, :class:`HoldLast`, the GPs, DF-GP and the MHE. Per step the controller
    calls :meth:`update` with the step's :class:`~controllers.measurement.Measurement` (only
    once a control interval has ended, except for oracles) and then :meth:`predict`.
    """

    name = "estimator"
    #: True for oracles -- their measurements carry the simulator's truth (never a vehicle's).
    reads_truth: ClassVar[bool] = False
    #: the MPC's model, set by :meth:`reset` (the MHE sets None before it)
    params: VehicleParams | None
    #: the control period (s), set by :meth:`reset`
    dt: float

    def reset(self, params: VehicleParams, dt: float) -> None:
        """Forget everything; ``params`` is the MPC's model, ``dt`` the control period (s)."""
        self.params = params
        self.dt = dt

    @abstractmethod
    def update(self, m: Measurement) -> None:
        """Ingest one step's measurement (its ``disturbance`` is eq. (9)'s ``Delta_k``)."""

    @abstractmethod
    def predict(self) -> tuple[np.ndarray, np.ndarray]:
        """``(Delta, variance)`` (4,) each, for the next interval (variance NaN if unknown)."""

    def diagnostics(self) -> dict[str, float]:
        """Extra per-step values to log (e.g. DF-GP weights)."""
        return {}


class NoDisturbance(DisturbanceEstimator):
    """``Delta = 0`` (variance unknown): the nominal MPC of ``no-gp`` and ``ideal``."""

    name = "zero"

    def update(self, m: Measurement) -> None:
        """Nothing to learn."""

    def predict(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(4), np.full(4, math.nan)


class Oracle(DisturbanceEstimator):
    """The true current ``Delta`` with respect to the MPC's own model (:class:`Truth`), held
    over the horizon: a lower bound no estimator can beat (not in the paper)."""

    name = "oracle"
    reads_truth = True

    def reset(self, params: VehicleParams, dt: float) -> None:
        super().reset(params, dt)
        self._delta = np.zeros(4)

    def update(self, m: Measurement) -> None:
        if m.truth is None:
            raise ValueError("the oracle needs a Measurement built with truth=True")
        self._delta = np.array(m.truth.disturbance)

    def predict(self) -> tuple[np.ndarray, np.ndarray]:
        return self._delta.copy(), np.zeros(4)


class HoldLast(DisturbanceEstimator):
    """The last measured disturbance held (zero-order hold): the naive baseline
    ``last-delta`` the learners must beat (not in the paper)."""

    name = "last-delta"

    def reset(self, params: VehicleParams, dt: float) -> None:
        super().reset(params, dt)
        self._last = np.zeros(4)

    def update(self, m: Measurement) -> None:
        self._last = np.array(m.disturbance)

    def predict(self) -> tuple[np.ndarray, np.ndarray]:
        return self._last.copy(), np.zeros(4)


class Regressor(Protocol):
    """One output: ``fit(A, y)`` on D^1, ``add(a, y)`` into D^2, ``predict(a) -> (mean,
    var)`` with one entry per model (K forgetting factors, or 1)."""

    def fit(self, a: np.ndarray, y: np.ndarray) -> None: ...

    def add(self, a: np.ndarray, y: float) -> None: ...

    def predict(self, a_star: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


class _Axis:
    """Feature history, data sets and regressor of one disturbance axis."""

    def __init__(self, history: int, differences: bool) -> None:
        self.history = history
        self.differences = differences
        self.raw: deque[np.ndarray] = deque(maxlen=history + 1)
        self.prev_features: np.ndarray | None = None
        self.current: np.ndarray | None = None  # a_k, set by update
        self.d1_a: list[np.ndarray] = []
        self.d1_y: list[float] = []
        self.mean_a: np.ndarray | None = None  # standardisation of the inputs, fitted on D^1
        self.std_a: np.ndarray | None = None
        self.mean_y, self.std_y = 0.0, 1.0
        self.model: Regressor | None = None

    def fitted(self, a: np.ndarray) -> tuple[Regressor, np.ndarray]:
        """The regressor and the input ``a`` standardised; only after the fit on D^1."""
        if self.model is None or self.mean_a is None or self.std_a is None:
            raise RuntimeError("the axis' regressor is not fitted yet (D^1 incomplete)")
        return self.model, (a - self.mean_a) / self.std_a

    def features(self) -> np.ndarray | None:
        """``a_k`` of eq. (24) from the raw history, or None until enough samples."""
        need = self.history + (1 if self.differences else 0)
        if len(self.raw) < need:
            return None
        recent = list(self.raw)[::-1]  # newest first
        parts = [recent[h] for h in range(self.history)]
        if self.differences:
            parts += [recent[h] - recent[h + 1] for h in range(self.history)]
        return np.concatenate(parts)  # eq. (24)


class GPEstimator(DisturbanceEstimator):
    """GP disturbance learning on each axis (see the module docstring for data and timing).

    Args:
        make_regressor: builds one axis' regressor from its fitted hyperparameters.
        name: method name.
        axes: which ``Delta`` components to learn (indices into ``[x, y, z, Mz]``).
        history: ``H`` samples of ``f`` in the input; ``differences``: append first
            differences (the authors did; off by default, see the module docstring).
        d1_duration, d1_stride: the static set D^1 (s, control steps).
        d1_rate: if set, D^1 takes a pair whenever ``1 / d1_rate`` s have passed since the
            last one (Hz; the authors' 88 samples in 10 s: ``controllers.authors``) instead
            of every ``d1_stride``-th update.
        fit_iterations: CG iterations on eq. (17) (authors: 50).
        min_noise_std: floor of the fitted noise std (standardised units), see
            :func:`controllers.gp.kernels.fit_hyperparameters`.
        delta_bound: predictions are clipped to +- this (N, Nm), a safety net against a
            GP extrapolating wildly (the MHE uses the same bound).
        hyper: per axis index, hyperparameters to use instead of the fit on D^1 (the
            authors' stored ones, ``controllers.authors.AUTHORS_HYPER``); D^1 still sets
            the standardisation.
    """

    def __init__(
        self,
        make_regressor: Callable[[SEHyper], Regressor],
        name: str,
        axes: Sequence[int] = (0, 1, 2),
        history: int = 1,
        differences: bool = False,
        d1_duration: float = 10.0,
        d1_stride: int = 2,
        d1_rate: float | None = None,
        fit_iterations: int = 50,
        min_noise_std: float = 0.05,
        delta_bound: float = 60.0,
        hyper: Mapping[int, SEHyper] | None = None,
    ) -> None:
        if not set(axes) <= {0, 1, 2, 3}:
            raise ValueError(f"axes must be indices into [x, y, z, Mz], got {axes!r}")
        if history < 1 or d1_stride < 1 or d1_duration <= 0:
            raise ValueError("history and d1_stride must be >= 1, d1_duration > 0")
        if d1_rate is not None and not (math.isfinite(d1_rate) and d1_rate > 0):
            raise ValueError(f"d1_rate must be a rate in Hz > 0, got {d1_rate!r}")
        self.make_regressor = make_regressor
        self.name = name
        self.axes = tuple(axes)
        self.history = history
        self.differences = differences
        self.d1_duration = d1_duration
        self.d1_stride = d1_stride
        self.d1_rate = d1_rate
        self.fit_iterations = fit_iterations
        self.min_noise_std = min_noise_std
        self.delta_bound = delta_bound
        self.hyper = dict(hyper or {})

    def reset(self, params: VehicleParams, dt: float) -> None:
        super().reset(params, dt)
        self._axes = {j: _Axis(self.history, self.differences) for j in self.axes}
        self._steps = 0
        self._next_d1 = -math.inf  # d1_rate: the time from which the next pair is taken
        self._ready = False
        self._prediction = np.zeros(4)
        self._variance = np.full(4, math.nan)

    # velocity component of each axis in the state x of eq. (10): u, v, w, r
    _VEL = (3, 4, 5, 7)

    def update(self, m: Measurement) -> None:
        x, u_prev, delta_meas = m.state, m.applied, m.disturbance
        self._steps += 1
        collecting = m.time <= self.d1_duration + 1e-9
        if self.d1_rate is None:
            take_d1 = self._steps % self.d1_stride == 0
        else:
            take_d1 = m.time >= self._next_d1 - 1e-9
        for j, ax in self._axes.items():
            # eq. (24): one history entry [Delta, velocity, wrench] of this axis
            ax.raw.append(np.array([delta_meas[j], x[self._VEL[j]], u_prev[j]]))
            a_now = ax.features()
            ax.current = a_now
            a_prev, ax.prev_features = ax.prev_features, a_now
            if a_prev is None:
                continue
            target = float(delta_meas[j])  # eq. (25): y = Delta_tau for the input a_{tau-1}
            if not self._ready:
                if collecting and take_d1:  # D^1 of eq. (13)
                    ax.d1_a.append(a_prev)
                    ax.d1_y.append(target)
            else:  # the pair of eqs. (24)-(25) joins D^2 (Algorithm 1, line 6)
                self._add(ax, a_prev, target)
        if self.d1_rate is not None and take_d1 and collecting:  # a grid of 1 / d1_rate
            start = m.time if math.isinf(self._next_d1) else self._next_d1
            self._next_d1 = start + 1.0 / self.d1_rate
        if not self._ready and not collecting:
            self._fit_all()
        self._predict_all()

    def _fit_all(self) -> None:
        for j, ax in self._axes.items():
            a = np.array(ax.d1_a)
            y = np.array(ax.d1_y)
            if len(y) < 5:
                raise RuntimeError("D^1 holds fewer than 5 samples: lengthen d1_duration")
            ax.mean_a = a.mean(axis=0)
            ax.std_a = np.where(a.std(axis=0) > 1e-9, a.std(axis=0), 1.0)
            ax.mean_y = float(y.mean())
            ax.std_y = float(y.std()) if y.std() > 1e-9 else 1.0
            a_s = (a - ax.mean_a) / ax.std_a
            y_s = (y - ax.mean_y) / ax.std_y
            hyper = self.hyper.get(j)
            if hyper is None:
                hyper = fit_hyperparameters(  # eq. (17) on D^1 (Algorithm 1, line 3)
                    a_s, y_s, maxiter=self.fit_iterations, min_noise_std=self.min_noise_std
                )
            elif hyper.lengthscales.size != a_s.shape[1]:
                raise ValueError(
                    f"{self.name}: given hyperparameters have {hyper.lengthscales.size} "
                    f"length scales, the inputs {a_s.shape[1]} dimensions"
                )
            ax.model = self.make_regressor(hyper)
            ax.model.fit(a_s, y_s)
        self._ready = True

    def _add(self, ax: _Axis, a: np.ndarray, y: float) -> None:
        model, a_s = ax.fitted(a)
        model.add(a_s, (y - ax.mean_y) / ax.std_y)

    def _axis_predictions(self, ax: _Axis) -> tuple[np.ndarray, np.ndarray] | None:
        """All models' (mean, var) of one axis in physical units, or None."""
        a = ax.current
        if not self._ready or a is None:
            return None
        model, a_s = ax.fitted(a)
        mean, var = model.predict(a_s)
        mean = np.clip(
            np.atleast_1d(mean) * ax.std_y + ax.mean_y, -self.delta_bound, self.delta_bound
        )
        return mean, np.atleast_1d(var) * ax.std_y**2

    def _predict_all(self) -> None:
        for j, ax in self._axes.items():
            out = self._axis_predictions(ax)
            if out is not None:
                self._prediction[j], self._variance[j] = float(out[0][0]), float(out[1][0])

    def predict(self) -> tuple[np.ndarray, np.ndarray]:
        return self._prediction.copy(), self._variance.copy()


class DFGPEstimator(GPEstimator):
    """DF-GP (Algorithm 1): K forgetting GPs per axis combined by weights ``eta``.

    Args:
        make_regressor: builds a multi-lambda regressor whose ``predict`` returns K means.
        weights: ``"lp"`` (the paper's eq. (26): picks one GP) or ``"qp"`` (a convex
            combination, not in the paper).
        qp_solver: for ``"qp"``: ``"exact"`` (every support's KKT system in one batched
            solve, :func:`~controllers.gp.weights.qp_weights`) or ``"osqp"`` (OSQP,
            warm-started, one workspace per axis).
        horizon: ``N`` past one-step predictions in the weight problem (default 20).
        alpha_rate: ``alpha_i = exp(alpha_rate (N - i))`` of eq. (26a) (paper: 0.05).
    """

    def __init__(
        self,
        make_regressor: Callable[[SEHyper], Regressor],
        name: str,
        num_models: int,
        weights: str = "lp",
        horizon: int = 20,
        alpha_rate: float = 0.05,
        qp_solver: str = "exact",
        **kwargs: Any,
    ) -> None:
        if weights not in ("lp", "qp"):
            raise ValueError(f"weights must be 'lp' or 'qp', got {weights!r}")
        if qp_solver not in ("exact", "osqp"):
            raise ValueError(f"qp_solver must be 'exact' or 'osqp', got {qp_solver!r}")
        self.qp_solver = qp_solver
        super().__init__(make_regressor, name, **kwargs)
        self.num_models = num_models
        self.weights = weights
        self.horizon = horizon
        self.alpha_rate = alpha_rate

    def reset(self, params: VehicleParams, dt: float) -> None:
        super().reset(params, dt)
        k = self.num_models
        # predictions made last step (K,)
        self._pending: dict[int, np.ndarray | None] = {j: None for j in self.axes}
        self._mu_hist: dict[int, deque[np.ndarray]] = {
            j: deque(maxlen=self.horizon) for j in self.axes
        }
        self._target_hist: dict[int, deque[float]] = {
            j: deque(maxlen=self.horizon) for j in self.axes
        }
        self._eta = {j: np.full(k, 1.0 / k) for j in self.axes}
        self._alpha: dict[int, np.ndarray] = {}
        self._solve: dict[int, Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]]
        if self.weights == "lp":
            self._solve = dict.fromkeys(self.axes, lp_weights)
        elif self.qp_solver == "exact":
            self._solve = dict.fromkeys(self.axes, qp_weights)
        else:  # one warm-started OSQP workspace per axis
            self._solve = {j: OSQPSimplexLeastSquares(k) for j in self.axes}

    def update(self, m: Measurement) -> None:
        for j in self.axes:
            pending = self._pending[j]
            if pending is not None:  # score last step's predictions on Delta_k
                self._mu_hist[j].appendleft(pending)
                self._target_hist[j].appendleft(float(m.disturbance[j]))
        super().update(m)

    def _predict_all(self) -> None:
        for j, ax in self._axes.items():
            out = self._axis_predictions(ax)
            if out is None:
                continue
            means, variances = out
            self._pending[j] = means
            mu = np.array(self._mu_hist[j]).reshape(-1, self.num_models)
            target = np.array(self._target_hist[j])
            n = target.size
            if n not in self._alpha:
                self._alpha[n] = horizon_weights(n, self.alpha_rate)  # alpha_i of eq. (26a)
            eta = self._solve[j](mu, target, self._alpha[n])  # eq. (26) ("lp"; "qp" is the variant)
            self._eta[j] = eta
            self._prediction[j] = float(eta @ means)  # eq. (28)
            self._variance[j] = float(eta @ variances)  # eq. (29)

    def diagnostics(self) -> dict[str, float]:
        return {
            f"eta_{AXIS_NAMES[j]}_{i}": float(w)
            for j in self.axes
            for i, w in enumerate(self._eta[j])
        }


class SampledEstimator(DisturbanceEstimator):
    """An estimator run in its own loop at ``rate`` Hz beside the controller (the authors'
    GP node, ``controllers.authors`` switch ``gp-rate``).

    At each of its instants ``tau = j / rate`` (s) it ingests the latest measurement the
    controller had received (the one of the last control step at or before ``tau``) and
    publishes its prediction ``latency`` s later; the controller uses the latest published
    prediction. So the prediction changes at most once per ``1 / rate`` s and is at least
    one control step old. Instants before the first measurement are skipped.
    """

    def __init__(self, inner: DisturbanceEstimator, rate: float, latency: float = 0.0) -> None:
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"rate must be in Hz > 0, got {rate!r}")
        if not (math.isfinite(latency) and latency >= 0):
            raise ValueError(f"latency must be in s >= 0, got {latency!r}")
        if inner.reads_truth:
            raise ValueError("an oracle is not sampled: it reads the simulator's truth")
        self.inner = inner
        self.name = inner.name
        self.rate = rate
        self.latency = latency

    def reset(self, params: VehicleParams, dt: float) -> None:
        super().reset(params, dt)
        self.inner.reset(params, dt)
        self._last: Measurement | None = None
        self._tick = 0  # index of the next instant, at tick / rate s
        self._queue: deque[tuple[float, np.ndarray, np.ndarray]] = deque()
        self._current = (np.zeros(4), np.full(4, math.nan))

    def update(self, m: Measurement) -> None:
        while self._tick / self.rate < m.time - 1e-9:  # the instants since the last reading
            if self._last is not None:
                self.inner.update(self._last)
                delta, var = self.inner.predict()
                self._queue.append((self._tick / self.rate + self.latency, delta, var))
                self._last = None  # a sample is ingested once
            self._tick += 1
        self._last = m
        while self._queue and self._queue[0][0] <= m.time + 1e-9:
            _, delta, var = self._queue.popleft()
            self._current = (delta, var)

    def predict(self) -> tuple[np.ndarray, np.ndarray]:
        return self._current[0].copy(), self._current[1].copy()

    def diagnostics(self) -> dict[str, float]:
        return self.inner.diagnostics()
