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
* ``lambda-1.0``, ``lambda-0.8``, ``lambda-0.6``: ASGP (eqs. (20)-(23)) with a fixed forgetting
  factor, sigma = 0.1 (authors), inducing points as configured in :data:`ASGP_SETTINGS`.
* ``rl-sac``, ``rl-ppo``: a stable-baselines3 policy (``auv-bench train-rl``), see
  :mod:`controllers.rl`; available when the ``rl`` extra and a trained policy exist.
* ``df-gp``: the three ASGPs sharing data and hyperparameters, combined by the LP (26)
  over N = 20 steps with alpha_i = exp(0.05 (N - i)); ``df-gp-qp``: the same GPs combined
  by the simplex-constrained least squares (a convex combination; not in the paper).

Every MPC builder also takes ``authors``: the authors' implementation choices to apply
instead of ours (:mod:`controllers.authors`; ``paper-sim-authors`` applies them all).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from auv_gym._validation import integer, unit_interval
from controllers import authors as authors_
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
from controllers.mpc import NMPC, MPCConfig, RTISolver
from controllers.pd import PDController
from controllers.registry import DFGP_LAMBDAS, METHODS, MethodSpec, make_method

#: An ``authors`` spec (:func:`controllers.authors.resolve`).
AuthorsSpec = str | Sequence[str] | Mapping[str, Any] | None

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
            (:class:`~controllers.mpc.RTISolver`: ``solve``, ``prepare``, ``reset``, ``f_d``,
            ``N``); default :class:`NMPC`
            (``controllers.acados_mpc.AcadosMPC`` is the other one).
        authors: the authors' switches (:mod:`controllers.authors`) this controller
            applies, through :class:`controllers.authors.Pipeline` (:attr:`pipeline`); the
            estimator's own switches are set by the builders below.
    """

    def __init__(
        self,
        config: MPCConfig | None = None,
        name: str = "mpc",
        estimator: DisturbanceEstimator | None = None,
        solver: Callable[..., RTISolver] | None = None,
        authors: AuthorsSpec = None,
    ) -> None:
        super().__init__()
        #: the authors' switches at work (:class:`controllers.authors.Pipeline`)
        self.pipeline = authors_.Pipeline(authors)
        self.config = self.pipeline.mpc_config(config or MPCConfig())
        self.solver: Callable[..., RTISolver] = solver or NMPC
        estimator = estimator if estimator is not None else NoDisturbance()
        self.estimator = self.pipeline.estimator(estimator)
        self.name = name
        self.mpc: RTISolver | None = None
        self._mpc_key: tuple | None = None
        self._preview: tuple[float, np.ndarray] | None = None

    @property
    def switches(self) -> frozenset[str]:
        """The names of the authors' switches this controller applies."""
        return self.pipeline.switches

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        key = (
            id(context.params),
            context.dt,
            tuple(context.action_low),
            tuple(context.action_high),
        )
        # the MPC's model step: the control period, or the real MPC's 0.01 s (flown-horizon)
        self._model_dt, self._substeps = self.pipeline.model_step(context.dt)
        if self.mpc is None or key != self._mpc_key:  # rebuilding costs ~0.1-1 s
            self.config = self.pipeline.solver_config(self.config, context.dt)
            self.mpc = self.solver(
                context.params,
                self._model_dt,
                context.action_low,
                context.action_high,
                self.config,
            )
            self._mpc_key = key
        self.mpc.reset()
        self.estimator.reset(context.params, context.dt)
        self.pipeline.reset(context)
        self._actions: deque[np.ndarray] = deque(maxlen=64)  # applied wrenches, newest last
        self._measurement: Measurement | None = None
        # the last preview and its start time: prepare() makes the next act()'s preview
        self._preview = None
        # preparations the next solve threw away in a row (a new Delta every step), and the
        # steps to skip before preparing again (see prepare())
        self._discarded, self._skip, self._prepared_last = 0, 0, False

    def _episode(self) -> tuple[RTISolver, ControlContext]:
        """The MPC and the context that :meth:`reset` set."""
        if self.mpc is None or self.context is None:
            raise RuntimeError("call reset(context) before act()")
        return self.mpc, self.context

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
        _, context = self._episode()
        if info["time"] > 0.0:
            self._actions.append(np.asarray(info["action"], dtype=float).copy())
        m = Measurement.from_info(info, context.params, truth=self.estimator.reads_truth)
        m = self.pipeline.measurement(m)  # the authors' measurement switches
        self._measurement = m
        if m.interval_ended or self.estimator.reads_truth:  # no reading before the 1st step
            self.estimator.update(m)
        delta, var = self.estimator.predict()
        return np.where(np.isfinite(delta), delta, 0.0), var

    def wired(self, delta: np.ndarray) -> np.ndarray:
        """The estimate as the MPC's disturbance inputs receive it (N, Nm)
        (:meth:`controllers.authors.Pipeline.wired`: itself, or the real DF-GP runs' wiring
        under ``sway-from-surge``). The step log's ``delta_pred`` is this, like the real
        recordings' GP columns (the topics the MPC read)."""
        return self.pipeline.wired(delta)

    def model_delta(self, delta: np.ndarray) -> np.ndarray:
        """The ``Delta`` (N, Nm) the MPC's model receives for an estimate ``delta``: the
        :meth:`wired` estimate, scaled and zeroed as the authors' switches say
        (:meth:`controllers.authors.Pipeline.model_delta`)."""
        return self.pipeline.model_delta(delta)

    def references(self, t: float) -> np.ndarray:
        """The MPC's references (N + 1, 8) from time ``t`` (s): the trajectory's preview
        (as the authors' switches change it, :meth:`controllers.authors.Pipeline.references`).
        The last one is kept: the
        preparation computes the preview from the next control instant, which the next
        step asks for again (a copy of the same function of the same ``t``)."""
        if self._preview is not None and self._preview[0] == t:
            return self._preview[1].copy()
        mpc, context = self._episode()
        refs = self.pipeline.references(context.trajectory.preview(t, mpc.N, self._model_dt))
        self._preview = (t, refs.copy())
        return refs

    def prepare(self) -> float:
        """The RTI preparation phase for the next step (:meth:`NMPC.prepare`), with the
        estimator's current Delta and the references one control period after this
        measurement: exact whenever the next step's Delta and references turn out the same
        (the nominal MPC), else the next step assembles its QP itself."""
        if self.mpc is None or self._measurement is None or self.context is None:
            return 0.0
        # A preparation is a pure function of its inputs, and a solve whose inputs differ
        # assembles its own QP: skipping one changes no number, only where the time goes.
        # A learner's Delta changes every step, so its preparations are thrown away; after
        # DISCARDED_BEFORE_SKIP of them in a row, prepare only every PREPARE_RETRY-th step
        # (and again every step as soon as one is used).
        if self._prepared_last:
            self._discarded = 0 if self.mpc.used_preparation else self._discarded + 1
        if self._discarded >= DISCARDED_BEFORE_SKIP:
            self._skip = (self._skip + 1) % PREPARE_RETRY
            if self._skip:
                self._prepared_last = False
                return 0.0
        self._prepared_last = True
        delta, _ = self.estimator.predict()
        delta = self.model_delta(np.where(np.isfinite(delta), delta, 0.0))
        dt = self.context.dt
        t_next = (round(self._measurement.time / dt) + 1) * dt  # as the env counts time: k Ts
        return self.mpc.prepare(self.references(t_next), delta)

    def act(self, obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:  # noqa: ARG002
        # the Measurement is built from info (obs[:8] is its measured state, plus features)
        start = time.perf_counter()
        delta, var = self.estimate(info)
        estimator_ms = (time.perf_counter() - start) * 1e3
        if isinstance(self.estimator, NoDisturbance):  # no estimator: no estimator time
            estimator_ms = math.nan
        mpc, _ = self._episode()
        m = self._measurement
        assert m is not None  # estimate() set it
        x = np.asarray(m.state)
        model_delta = self.model_delta(delta)
        # Delay compensation: predict the delayed measurement forward through the wrenches
        # applied since (the model with the current Delta estimate).
        for k in range(min(m.age, len(self._actions)) - 1, -1, -1):
            for _ in range(self._substeps):  # model steps per control period
                x = np.asarray(mpc.f_d(x, self._applied(k), model_delta)).ravel()
        result = mpc.solve(x, self.references(m.time), model_delta)
        self.failures += not result.ok
        self.stats = StepStats(
            mpc_ms=result.solve_ms,
            estimator_ms=estimator_ms,
            qp_iterations=result.qp_iterations,
            status=result.status,
            failed=not result.ok,
            delta_pred=self.wired(delta),
            delta_var=var,
            delta_meas=np.array(m.disturbance),
            extra=self.estimator.diagnostics(),
        )
        return result.u


#: Preparations thrown away in a row before MPCController.prepare skips them ...
DISCARDED_BEFORE_SKIP = 3
#: ... preparing only every this many steps until one is used again.
PREPARE_RETRY = 20


#: ASGP settings shared by the lambda-* and DF-GP methods. The authors' code used the current
#: training inputs as inducing points (``inducing="inputs"``: exact but O(n^3) per step).
#: The default selects up to 30 inducing points dynamically (novelty rule of
#: :mod:`controllers.gp.asgp`): recursive updates between changes of the set, and new
#: disturbance regimes get inducing points. On ``paper-sim-nominal`` a set fixed on D^1 does
#: about as well (``auv-bench study ablations``, ``results/ablations.md``); it needed the
#: jittered Cholesky of eq. (23) to run at all.
ASGP_SETTINGS: dict[str, Any] = {
    "sigma": 0.1,
    "window": 10,
    "inducing": "dynamic",
    "num_inducing": 30,
}


def _asgp(lambdas: tuple[float, ...], **overrides: Any) -> Callable[[SEHyper], Any]:
    def build(hyper: SEHyper) -> ForgettingSparseGP:
        return ForgettingSparseGP(hyper, lambdas=lambdas, **{**ASGP_SETTINGS, **overrides})

    return build


# ---------------------------------------------------------------- builders (the registry's
# entry points, controllers.registry): each returns a fresh controller named ``name``.
# Every one takes ``authors``: the authors' switches to apply (controllers.authors).
def nominal(name: str, authors: AuthorsSpec = None) -> MPCController:
    """The nominal MPC, ``Delta = 0`` (``ideal``, ``no-gp``)."""
    return MPCController(name=name, authors=authors)


def pd(
    name: str,
    kp: Sequence[float] = (4.0, 4.0, 4.0, 4.0),
    kd: Sequence[float] = (4.0, 4.0, 4.0, 4.0),
) -> PDController:
    """The PD baseline (:class:`~controllers.pd.PDController`): options ``kp`` (1/s^2) and
    ``kd`` (1/s) on ``[x, y, z, psi]`` / ``[u, v, w, r]``."""
    controller = PDController(kp=tuple(kp), kd=tuple(kd))
    controller.name = name
    return controller


def oracle(name: str, authors: AuthorsSpec = None) -> MPCController:
    return MPCController(name=name, estimator=Oracle(), authors=authors)


def hold_last(name: str, authors: AuthorsSpec = None) -> MPCController:
    return MPCController(name=name, estimator=HoldLast(), authors=authors)


def mhe(name: str, qp_solver: str = "hpipm", authors: AuthorsSpec = None) -> MPCController:
    """Moving-horizon estimator; option ``qp_solver`` (``"hpipm"`` with OSQP as its
    fallback, or ``"osqp"``) for its QP."""
    return MPCController(name=name, estimator=MHEEstimator(qp_solver=qp_solver), authors=authors)


#: The largest D^2 window of GP-MPC's dense GP -- each step updates an (n, n) Cholesky factor
#: (n = |D^1| + window), O(n^2) time and memory; 2000 samples are 100 s at 20 Hz.
MAX_DENSE_WINDOW = 2000


def gp_mpc(name: str, window: int = 10, authors: AuthorsSpec = None) -> MPCController:
    """Dense GP over D^1 and the last ``window`` samples (option ``window``, >= 1). With a
    ``code_state`` (:data:`controllers.authors.CODE_STATES`) the window is that commit's,
    and at 916ee98, whose node linked the sparse library, the GP is ``lambda-1.0``'s."""
    window = authors_.gp_window(authors, integer("window", window, 1))
    if window > MAX_DENSE_WINDOW:
        raise ValueError(
            f"window must be <= {MAX_DENSE_WINDOW} (the dense GP refactorises an (n, n) "
            f"matrix every step), got {window}"
        )
    state = authors_.code_state(authors)
    if state is not None and state["library"] == "sparse":  # that commit's GP: lambda-1.0's
        overrides = authors_.asgp_options(authors)
        make: Callable[[SEHyper], Any] = _asgp((1.0,), window=window, **overrides)
    else:
        make = lambda h: DenseGP(h, window=window)  # noqa: E731
    estimator = GPEstimator(make, name, **authors_.gp_options(authors))
    return MPCController(name=name, estimator=estimator, authors=authors)


def fast_agp(name: str, lam: float = 0.97, authors: AuthorsSpec = None) -> MPCController:
    """One forgetting sparse GP; option ``lam``: its forgetting factor (eq. (20)). Their
    Fast-AGP was separate code (``gp_estimator_rov@fsgp``): 3-D inputs ``[Delta, velocity,
    control]`` and dynamic inducing points, so ``features`` and the inducing part of
    ``gp-data`` leave it alone."""
    lam = unit_interval("lam", lam, closed_right=True)
    # separate code: the gp_regression node's code states do not apply to it
    options = authors_.gp_options(authors, with_code_state=False)
    options.pop("differences", None)
    estimator = GPEstimator(_asgp((lam,)), name, **options)
    return MPCController(name=name, estimator=estimator, authors=authors)


def fixed_lambda(name: str, lam: float, authors: AuthorsSpec = None) -> MPCController:
    """One forgetting sparse GP (``lambda-*``); at ``code_state = "c9ee287"`` the exact dense
    GP of that commit (lambda = 1 only, see :func:`controllers.authors.dense_library`)."""
    lam = unit_interval("lam", lam, closed_right=True)
    window = authors_.gp_window(authors, ASGP_SETTINGS["window"])
    if authors_.dense_library(authors, name, (lam,)):
        make: Callable[[SEHyper], Any] = lambda h: DenseGP(h, window=window)  # noqa: E731
    else:
        make = _asgp((lam,), window=window, **authors_.asgp_options(authors))
    estimator = GPEstimator(make, name, **authors_.gp_options(authors))
    return MPCController(name=name, estimator=estimator, authors=authors)


def df_gp(
    name: str,
    weights: str,
    lambdas: Sequence[float] = DFGP_LAMBDAS,
    qp_solver: str = "exact",
    authors: AuthorsSpec = None,
) -> MPCController:
    """DF-GP over the forgetting factors ``lambdas`` (option; default 1, 0.8, 0.6); option
    ``qp_solver`` (``"exact"`` or ``"osqp"``) for df-gp-qp's weights."""
    lambdas = tuple(unit_interval("lambdas entry", lam, closed_right=True) for lam in lambdas)
    if not lambdas:
        raise ValueError("lambdas must name at least one forgetting factor")
    authors_.dense_library(authors, name, lambdas)  # no DF-GP at the dense state
    window = authors_.gp_window(authors, ASGP_SETTINGS["window"])
    estimator = DFGPEstimator(
        _asgp(lambdas, window=window, **authors_.asgp_options(authors)),
        name,
        num_models=len(lambdas),
        weights=weights,
        qp_solver=qp_solver,
        **authors_.gp_options(authors),
    )
    return MPCController(name=name, estimator=estimator, authors=authors)
