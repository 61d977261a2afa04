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

import dataclasses
import math
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from auv_gym._validation import integer, unit_interval
from auv_gym.dynamics import measured_delta
from controllers import authors as authors_
from controllers.base import ControlContext, Controller, StepStats
from controllers.estimators import (
    DFGPEstimator,
    DisturbanceEstimator,
    GPEstimator,
    HoldLast,
    NoDisturbance,
    Oracle,
    SampledEstimator,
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
        authors: the authors' switches (:mod:`controllers.authors`) this controller applies:
            ``unit-mismatch``, ``zero-z``, ``zero-ref-velocity``, ``hover-cost``,
            ``measured-delta`` and ``gp-rate`` (the last wraps a GP estimator in
            :class:`~controllers.estimators.SampledEstimator`), and the real vehicle's
            ``flown-*``, ``imu-offsets`` and ``sway-from-surge``; the estimator's own
            switches are set by the builders below.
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
        self.switches = authors_.resolve(authors)
        self.authors = authors  # the spec, for the measured-delta lag at reset
        config = config or MPCConfig()
        if "hover-cost" in self.switches:  # their cost: u - (0, 0, 3.95, 0), eq. (12a)
            config = dataclasses.replace(
                config, u_ref_mode="hover", u_ref=(0.0, 0.0, authors_.AUTHORS_HOVER_Z, 0.0)
            )
        self.config = config
        self.solver: Callable[..., RTISolver] = solver or NMPC
        estimator = estimator if estimator is not None else NoDisturbance()
        if "gp-rate" in self.switches and isinstance(estimator, GPEstimator):
            estimator = SampledEstimator(estimator, authors_.GP_RATE, authors_.GP_LATENCY)
        if "flown-gp-rate" in self.switches and isinstance(estimator, GPEstimator):
            estimator = SampledEstimator(
                estimator, authors_.FLOWN_GP_RATE, authors_.FLOWN_GP_LATENCY
            )
        self.estimator = estimator
        self.name = name
        self.mpc: RTISolver | None = None
        self._mpc_key: tuple | None = None
        self._preview: tuple[float, np.ndarray] | None = None

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        key = (
            id(context.params),
            context.dt,
            tuple(context.action_low),
            tuple(context.action_high),
        )
        # the MPC's model step: the control period, or the real MPC's 0.01 s (flown-horizon)
        self._model_dt, self._substeps = context.dt, 1
        if "flown-horizon" in self.switches:
            self._model_dt, self._substeps = _flown_step(context.dt)
        if self.mpc is None or key != self._mpc_key:  # rebuilding costs ~0.1-1 s
            if "mpc-horizon" in self.switches:  # their compiled solver: 0.6 s, tighter bounds
                self.config = dataclasses.replace(
                    self.config,
                    N=max(1, round(authors_.AUTHORS_HORIZON_S / context.dt)),
                    u_bounds=authors_.AUTHORS_U_BOUNDS,
                )
            if "flown-horizon" in self.switches:  # the real MPC: 50 x 0.01 s
                self.config = dataclasses.replace(
                    self.config, N=authors_.FLOWN_HORIZON[0], u_bounds=authors_.FLOWN_U_BOUNDS
                )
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
        # unit-mismatch: the learned Delta / m acts as an acceleration over the inertia M
        self._model_gain = np.ones(4)
        if "unit-mismatch" in self.switches:
            self._model_gain[:3] = np.asarray(context.params.mass_4dof)[:3] / authors_.AUTHORS_MASS
        if "flown-units" in self.switches:  # the real MPC: Delta / 13.4 over 16.0, 31.9 kg
            self._model_gain[:2] = authors_.flown_unit_gain()
        self._actions: deque[np.ndarray] = deque(maxlen=64)  # applied wrenches, newest last
        self._measurement: Measurement | None = None
        # measured-delta: the accelerations of the last lag + 1 readings (+ 1 for a
        # fractional lag), oldest first
        lag, self._lag_fraction = authors_.acceleration_lag_split(self.authors, context.dt)
        self._accelerations: deque[np.ndarray] = deque(maxlen=lag + 1 + (self._lag_fraction > 0))
        # flown-noise: its own stream, from the episode's seed (0 when none is given)
        seed = 0 if context.seed is None else context.seed
        self._noise_rng = np.random.default_rng([seed, 35])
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
        if "measured-delta" in self.switches:
            m = self._stale_acceleration(m)
        if "imu-offsets" in self.switches:
            m = self._add_force(m, authors_.imu_offset_force())
        if "flown-noise" in self.switches:
            noise = self._noise_rng.standard_normal(2)
            m = self._add_force(m, np.asarray(authors_.FLOWN_DELTA_NOISE) * noise)
        if "nominal-noise" in self.switches:
            noise = self._noise_rng.standard_normal(2)
            m = self._add_force(m, np.asarray(authors_.nominal_noise(self.authors)) * noise)
        self._measurement = m
        if m.interval_ended or self.estimator.reads_truth:  # no reading before the 1st step
            self.estimator.update(m)
        delta, var = self.estimator.predict()
        return np.where(np.isfinite(delta), delta, 0.0), var

    def _stale_acceleration(self, m: Measurement) -> Measurement:
        """``measured-delta``: eq. (9) with the acceleration of the reading ``n`` control
        steps back and this reading's state and wrench,
        ``Delta_k = M (a_{k-n} - f(x_k, u_{k-1}, 0))``, ``n`` =
        :func:`~controllers.authors.acceleration_lag_steps` (the default 0.05 s: 1 step at
        20 Hz, 2 at 50 Hz; a spec may set ``acceleration_lag_s``, and with
        ``fractional_lag = true`` a lag of ``n + f`` steps takes
        ``(1 - f) a_{k-n} + f a_{k-n-1}``).

        Their feature generator combined the latest acceleration, velocity and command
        whenever it ran; the simulator's acceleration still reflected earlier commands
        while the new one was in use, so each sample mixed control intervals. The mismatch
        is ``M (a_{k-n} - a_k)`` -- about minus the wrench's change over those steps -- which
        is what their recordings show (``docs/authors-implementation.md``)."""
        self._accelerations.append(np.array(m.acceleration))
        stale = self._accelerations[0]  # the oldest held: lag steps back once filled
        f = self._lag_fraction
        if f > 0 and len(self._accelerations) == self._accelerations.maxlen:
            # n + f steps back: between the readings n and n + 1 steps back
            stale = (1.0 - f) * self._accelerations[1] + f * self._accelerations[0]
        _, context = self._episode()
        return dataclasses.replace(
            m,
            acceleration=stale,
            disturbance=measured_delta(
                np.asarray(m.state), stale, np.asarray(m.applied), context.params
            ),
        )

    def _add_force(self, m: Measurement, xy: Sequence[float]) -> Measurement:
        """The measurement with ``xy`` (N, surge and sway) added to its measured disturbance
        and the acceleration shifted by it over this model's inertia (still eq. (9)):
        ``imu-offsets`` (:func:`~controllers.authors.imu_offset_force`, the real feature
        generator's -0.15 / +0.15 m/s^2) and ``flown-noise``
        (:data:`~controllers.authors.FLOWN_DELTA_NOISE` times a standard normal draw)."""
        _, context = self._episode()
        force = np.zeros(4)
        force[:2] = xy
        inertia = np.asarray(context.params.mass_4dof, dtype=float)
        return dataclasses.replace(
            m,
            acceleration=np.asarray(m.acceleration) + force / inertia,
            disturbance=np.asarray(m.disturbance) + force,
        )

    def wired(self, delta: np.ndarray) -> np.ndarray:
        """The estimate as the MPC's disturbance inputs receive it (N, Nm): the estimate
        itself, or under ``sway-from-surge`` with the surge estimate in the sway input (the
        real DF-GP runs' wiring). The step log's ``delta_pred`` is this, like the real
        recordings' GP columns (the topics the MPC read)."""
        delta = np.array(delta, dtype=float)
        if "sway-from-surge" in self.switches:
            delta[1] = delta[0]
        return delta

    def model_delta(self, delta: np.ndarray) -> np.ndarray:
        """The ``Delta`` (N, Nm) the MPC's model receives for an estimate ``delta``: the
        :meth:`wired` estimate, scaled and zeroed as authors' switches say
        (``unit-mismatch`` scales x, y, z by ``M_ii / m``, ``flown-units`` x, y by
        ``M_ii / 13.4`` of the real MPC, ``zero-z`` zeroes heave)."""
        delta = self.wired(delta) * self._model_gain
        if "zero-z" in self.switches:
            delta[2] = 0.0
        return delta

    def references(self, t: float) -> np.ndarray:
        """The MPC's references (N + 1, 8) from time ``t`` (s): the trajectory's preview,
        with zero velocities under ``zero-ref-velocity``. The last one is kept: the
        preparation computes the preview from the next control instant, which the next
        step asks for again (a copy of the same function of the same ``t``)."""
        if self._preview is not None and self._preview[0] == t:
            return self._preview[1].copy()
        mpc, context = self._episode()
        refs = context.trajectory.preview(t, mpc.N, self._model_dt)
        if "zero-ref-velocity" in self.switches:
            refs[:, [3, 4, 5, 7]] = 0.0  # u, v, w, r
        if "flown-reference" in self.switches:
            refs = _flown_reference(refs)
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


def _flown_step(control_period: float) -> tuple[float, int]:
    """``flown-horizon``'s model step (s) and model steps per control period.

    Raises:
        ValueError: a control period that is not a whole number of 0.01 s steps."""
    step = authors_.FLOWN_HORIZON[1]
    substeps = round(control_period / step)
    if substeps < 1 or abs(substeps * step - control_period) > 1e-9:
        raise ValueError(
            f"flown-horizon: the control period {control_period} s is not a whole number of "
            f"the real MPC's {step} s steps (the pool runs: control_period = 0.02)"
        )
    return step, substeps


def _flown_reference(refs: np.ndarray) -> np.ndarray:
    """``flown-reference``: the first reference (8,) at every stage, its u, v replaced by
    twice the world-frame reference velocity ``R(psi_ref) (u_ref, v_ref)`` (the real
    trajectory node's output, which the MPC read as body-frame u, v)."""
    first = np.array(refs[0], dtype=float)
    c, s = math.cos(first[6]), math.sin(first[6])
    u, v = first[3], first[4]
    first[3], first[4] = 2.0 * (c * u - s * v), 2.0 * (s * u + c * v)
    return np.tile(first, (refs.shape[0], 1))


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


def _gp_options(authors: AuthorsSpec, code_state: bool = True) -> dict[str, Any]:
    """``GPEstimator`` keyword arguments of the authors' estimator switches
    (:mod:`controllers.authors`): ``features`` -> first differences; ``gp-data`` -> D^1 at
    their 9 Hz, no noise floor, no clip; ``gp-rate`` -> every sample the 10 Hz GP loop
    takes joins D^1 (our 10 Hz)."""
    switches = authors_.resolve(authors)
    options: dict[str, Any] = {}
    if "features" in switches:
        options["differences"] = True
    if "gp-rate" in switches:  # every sample of the 10 Hz loop, our D^1 rate
        options.update(d1_stride=1)
    if "gp-data" in switches:
        options.update(d1_rate=authors_.GP_D1_RATE, min_noise_std=0.0, delta_bound=math.inf)
    state = authors_.code_state(authors) if code_state else None
    if state is not None:  # the node's rate while it records D^1 at that commit
        options.update(d1_rate=state["d1_rate"])
    if "gp-hyper" in switches and code_state:  # not Fast-AGP (3-D inputs, own code)
        commit = "916ee98" if state is None else state["commit"]
        options["hyper"] = {
            j: SEHyper.from_theta(np.array(theta))
            for j, theta in authors_.AUTHORS_HYPER[commit].items()
        }
    return options


def _code_state_window(authors: AuthorsSpec, default: int) -> int:
    """The D^2 window of the spec's ``code_state`` (``controllers.authors.CODE_STATES``),
    else ``default``."""
    state = authors_.code_state(authors)
    return default if state is None else int(state["window"])


def _dense_state(authors: AuthorsSpec, name: str, lambdas: Sequence[float]) -> bool:
    """Whether the spec's ``code_state`` linked the dense GP library (c9ee287). There every
    launch file sets lambda = 1, so the dense library's forgetting (``libgp_dense/src/gp.cc:
    404-441``) never acted and is not emulated: other forgetting factors are refused."""
    state = authors_.code_state(authors)
    if state is None or state["library"] != "dense":
        return False
    if any(lam != 1.0 for lam in lambdas) or len(lambdas) != 1:
        raise ValueError(
            f"{name}: code_state {state['commit']} ran one GP with lambda = 1 (its dense "
            f"library's forgetting is not emulated); got lambdas {list(lambdas)}"
        )
    return True


def _inducing(authors: AuthorsSpec) -> dict[str, Any]:
    """ASGP overrides: ``gp-data`` -> inducing points = the current training inputs."""
    return {"inducing": "inputs"} if "gp-data" in authors_.resolve(authors) else {}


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


#: The largest D^2 window of GP-MPC's dense GP: each step updates an (n, n) Cholesky factor
#: (n = |D^1| + window), O(n^2) time and memory; 2000 samples are 100 s at 20 Hz.
MAX_DENSE_WINDOW = 2000


def gp_mpc(name: str, window: int = 10, authors: AuthorsSpec = None) -> MPCController:
    """Dense GP over D^1 and the last ``window`` samples (option ``window``, >= 1). With a
    ``code_state`` (:data:`controllers.authors.CODE_STATES`) the window is that commit's,
    and at 916ee98, whose node linked the sparse library, the GP is ``lambda-1.0``'s."""
    window = _code_state_window(authors, integer("window", window, 1))
    if window > MAX_DENSE_WINDOW:
        raise ValueError(
            f"window must be <= {MAX_DENSE_WINDOW} (the dense GP refactorises an (n, n) "
            f"matrix every step), got {window}"
        )
    state = authors_.code_state(authors)
    if state is not None and state["library"] == "sparse":  # that commit's GP: lambda-1.0's
        make: Callable[[SEHyper], Any] = _asgp((1.0,), window=window, **_inducing(authors))
    else:
        make = lambda h: DenseGP(h, window=window)  # noqa: E731
    estimator = GPEstimator(make, name, **_gp_options(authors))
    return MPCController(name=name, estimator=estimator, authors=authors)


def fast_agp(name: str, lam: float = 0.97, authors: AuthorsSpec = None) -> MPCController:
    """One forgetting sparse GP; option ``lam``: its forgetting factor (eq. (20)). Their
    Fast-AGP was separate code (``gp_estimator_rov@fsgp``): 3-D inputs ``[Delta, velocity,
    control]`` and dynamic inducing points, so ``features`` and the inducing part of
    ``gp-data`` leave it alone."""
    lam = unit_interval("lam", lam, closed_right=True)
    # separate code: the gp_regression node's code states do not apply to it
    options = _gp_options(authors, code_state=False)
    options.pop("differences", None)
    estimator = GPEstimator(_asgp((lam,)), name, **options)
    return MPCController(name=name, estimator=estimator, authors=authors)


def fixed_lambda(name: str, lam: float, authors: AuthorsSpec = None) -> MPCController:
    """One forgetting sparse GP (``lambda-*``); at ``code_state = "c9ee287"`` the exact dense
    GP of that commit (lambda = 1 only, see :func:`_dense_state`)."""
    lam = unit_interval("lam", lam, closed_right=True)
    window = _code_state_window(authors, ASGP_SETTINGS["window"])
    if _dense_state(authors, name, (lam,)):
        make: Callable[[SEHyper], Any] = lambda h: DenseGP(h, window=window)  # noqa: E731
    else:
        make = _asgp((lam,), window=window, **_inducing(authors))
    estimator = GPEstimator(make, name, **_gp_options(authors))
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
    _dense_state(authors, name, lambdas)  # no DF-GP at the dense state
    window = _code_state_window(authors, ASGP_SETTINGS["window"])
    estimator = DFGPEstimator(
        _asgp(lambdas, window=window, **_inducing(authors)),
        name,
        num_models=len(lambdas),
        weights=weights,
        qp_solver=qp_solver,
        **_gp_options(authors),
    )
    return MPCController(name=name, estimator=estimator, authors=authors)
