"""Moving-horizon estimation (MHE) of the body-frame disturbance: the "MHE-MPC" baseline [30].

The paper's MHE-MPC row combines the NMPC with a disturbance observer by moving-horizon
estimation (ref. [30]; the authors' ``MHE_ACADO_ROS2``, see
``docs/authors-implementation.md``, section "MHE baseline"). Their estimator: states
``[u, v, w, Fx, Fy, Fz]``, disturbance model ``dF/dt = 0`` (a random walk through process
noise), velocity measurements, horizon 40 steps of 0.01 s, ``|F| <= 6``, weights
``W = diag(1e3, 1e2, 1e4, 1e5, 1e4, 1e4)``, arrival cost on (an ACADO MHE, judging by the
repository's name; its solver settings are not in our notes). This module
follows that structure at our 20 Hz control rate.

Every choice and its source -- the estimator's state and model, the least-squares problem,
the weights mapped from the authors' ``W``, the arrival cost, horizon, bounds, solver,
start-up and prediction -- is written out in ``docs/equations.md`` (*MHE: the problem and
its choices*).
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from auv_gym._validation import choice, finite_array, integer, positive
from auv_gym.dynamics import casadi_dynamics, rk4
from auv_gym.params import VehicleParams
from controllers.estimators import DisturbanceEstimator
from controllers.measurement import Measurement

__all__ = ["MHEEstimator", "MHEWeights"]

_ABS_EPS = 1e-5  # smoothing of |.| (the authors' value, as in the MPC)


def _weights4(name: str, value: tuple[float, ...]) -> tuple[float, ...]:
    arr = finite_array(f"MHEWeights.{name}", value, (4,))
    if np.any(arr <= 0):
        raise ValueError(f"MHEWeights.{name} must be 4 finite numbers > 0, got {value!r}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class MHEWeights:
    """Least-squares weights of the MHE, per axis ``(x, y, z, yaw)`` (see the module doc).

    Attributes:
        measurement: weights of the measured ``u, v, w, r`` per ``reference_dt`` sample
            ((m/s)^-2, (rad/s)^-2); the authors' ``1e3, 1e2, 1e4`` plus ``1e4`` for ``r``.
            Rescaled by ``dt / reference_dt``.
        force_walk: weights of the disturbance's random-walk increment per
            ``reference_dt`` (N^-2, (Nm)^-2); the authors' ``1e5, 1e4, 1e4`` plus ``1e5``.
            Rescaled by ``reference_dt / dt``.
        velocity_process: weights of the force-equivalent white process noise on the
            velocity equations per ``reference_dt`` (N^-2, (Nm)^-2); rescaled by
            ``dt / reference_dt`` and by ``(m_i / dt)^2`` into velocity units.
        initial_force: weight of the first prior ``F = 0`` (N^-2, (Nm)^-2), after
            :meth:`MHEEstimator.reset` or a gap.
        reference_dt: the sampling period the weights are given at (s); the authors' 0.01.
    """

    measurement: tuple[float, ...] = (1e3, 1e2, 1e4, 1e4)
    force_walk: tuple[float, ...] = (1e5, 1e4, 1e4, 1e5)
    velocity_process: tuple[float, ...] = (1e5, 1e4, 1e4, 1e5)
    initial_force: float = 1e-2
    reference_dt: float = 0.01

    def __post_init__(self) -> None:
        for name in ("measurement", "force_walk", "velocity_process"):
            object.__setattr__(self, name, _weights4(name, getattr(self, name)))
        for name in ("initial_force", "reference_dt"):
            positive(f"MHEWeights.{name}", getattr(self, name))


@dataclass
class _Window:
    """The QP assembly function and the QP solvers of a window of ``n`` intervals: the
    selected one first, then OSQP as the fallback (when HPIPM is selected)."""

    prep: ca.Function
    solvers: tuple[ca.Function, ...]
    i_s: np.ndarray  # (n + 1, ns) indices of the node states in the QP variable


class MHEEstimator(DisturbanceEstimator):
    """Moving-horizon estimator of the body-frame disturbance ``Delta`` (N, N, N, Nm).

    Args:
        horizon: window length ``N_e`` in control intervals (integer >= 1).
        weights: least-squares weights, see :class:`MHEWeights` and the module doc.
        delta_bound: bound on the estimated ``|F|`` (N; Nm for yaw), > 0.
        axes: estimated disturbance axes, a non-empty subset of ``0, 1, 2, 3``
            (x, y, z, yaw); the others are 0. With 3 the yaw rate becomes an estimated state.
        qp_solver: ``"hpipm"`` (interior point, in OCP form; OSQP takes over when it reports
            failure) or ``"osqp"`` (ADMM), both through CasADi.

    Call :meth:`reset` before the first :meth:`update`; :meth:`update` after every control
    step, :meth:`predict` for the next interval's ``Delta``.
    """

    name = "mhe"
    gn_iterations: int = 1  # Gauss-Newton iterations per update (1 = real-time iteration)
    hpipm_iter_max: int = 50  # HPIPM's iteration limit (set before reset)

    def __init__(
        self,
        horizon: int = 20,
        weights: MHEWeights | None = None,
        delta_bound: float = 60.0,
        axes: tuple[int, ...] = (0, 1, 2),
        qp_solver: str = "hpipm",
    ) -> None:
        horizon = integer("horizon", horizon, 1)
        choice("qp_solver", qp_solver, ("hpipm", "osqp"))
        self.qp_solver = qp_solver
        if weights is None:
            weights = MHEWeights()
        if not isinstance(weights, MHEWeights):
            raise ValueError(f"weights must be an MHEWeights, got {type(weights).__name__}")
        delta_bound = positive("delta_bound", delta_bound)
        try:
            axes_t = tuple(sorted(axes))
        except TypeError:
            raise ValueError(f"axes must be a subset of (0, 1, 2, 3), got {axes!r}") from None
        if (
            not axes_t
            or len(set(axes_t)) != len(axes_t)
            or any(
                isinstance(a, bool) or not isinstance(a, int | np.integer) or not 0 <= a <= 3
                for a in axes_t
            )
        ):
            raise ValueError(f"axes must be a non-empty subset of (0, 1, 2, 3), got {axes!r}")
        self.horizon = int(horizon)
        self.weights = weights
        self.delta_bound = float(delta_bound)
        self.axes = tuple(int(a) for a in axes_t)
        self.yaw = 3 in self.axes
        self.n_nu = 4 if self.yaw else 3  # estimated velocities [u, v, w(, r)]
        self.n_f = len(self.axes)
        self.ns = self.n_nu + self.n_f
        self._model_key: tuple | None = None
        self.params = None

    # ------------------------------------------------------------------ construction
    def reset(self, params: VehicleParams, dt: float) -> None:
        """Forget the data and the estimate; build the model for ``params`` and the control
        period ``dt`` (s) (cached while both are unchanged)."""
        if not isinstance(params, VehicleParams):
            raise ValueError(f"params must be a VehicleParams, got {type(params).__name__}")
        dt = positive("dt", dt)
        super().reset(params, float(dt))
        key = (params, float(dt))
        if key != self._model_key:
            self._build_model(params, float(dt))
            self._model_key = key
        self._clear(np.zeros(self.n_f))
        self._updates = 0
        self._last_ms = math.nan
        self._last_iterations = 0
        self._qp_failures = 0
        self._osqp_takeovers = 0
        self._restarts = 0

    def _build_model(self, p: VehicleParams, dt: float) -> None:
        w = self.weights
        n_nu, ns = self.n_nu, self.ns
        f = casadi_dynamics(p, abs_eps=_ABS_EPS)  # eq. (9)
        s = ca.SX.sym("s", ns)
        uu = ca.SX.sym("u", 4)
        r01 = ca.SX.sym("r01", 2)  # measured yaw rate at the interval's start and end
        delta_parts = [ca.SX(0.0)] * 4
        for i, a in enumerate(self.axes):
            delta_parts[a] = s[n_nu + i]
        delta = ca.vertcat(*delta_parts)
        slope = (r01[1] - r01[0]) / dt

        def nu_rhs(z: ca.SX, u: ca.SX, d: ca.SX) -> ca.SX:
            # z = [u, v, w, r]; without yaw estimation r follows the measured ramp.
            x8 = ca.vertcat(0.0, 0.0, 0.0, z[0], z[1], z[2], 0.0, z[3])  # x of eq. (10)
            xdot = f(x8, u, d)  # rows 3, 4, 5, 7: eqs. (4), (5), (6), (8)
            return ca.vertcat(xdot[3], xdot[4], xdot[5], xdot[7] if self.yaw else slope)

        z0 = s[:4] if self.yaw else ca.vertcat(s[:3], r01[0])
        z1 = rk4(nu_rhs, z0, uu, delta, dt)
        s_next = ca.vertcat(z1[:n_nu], s[n_nu:])
        jac = ca.jacobian(s_next, s)
        self._fd = ca.Function("mhe_fd", [s, uu, r01], [s_next, jac])
        # Constraint-matrix entries per interval, row by row: [A[i, :], 1 (w_i), -1 (s_next_i)]
        rows = ca.horzcat(jac, ca.DM.ones(ns, 1), -ca.DM.ones(ns, 1))
        self._stage = ca.Function("mhe_stage", [s, uu, r01], [s_next, ca.vec(rows.T)])

        nu_idx = list(range(n_nu))
        masses = p.mass_4dof[[0, 1, 2, 3][:n_nu]]
        scale = dt / w.reference_dt
        self._R = np.asarray(w.measurement)[nu_idx] * scale
        q_nu = np.asarray(w.velocity_process)[nu_idx] * scale * (masses / dt) ** 2
        q_f = np.asarray(w.force_walk)[list(self.axes)] / scale
        self._Q = np.concatenate([q_nu, q_f])
        self._Qcov = np.diag(1.0 / self._Q)
        self._Rcov = np.diag(1.0 / self._R)
        self._C = np.eye(n_nu, ns)
        self._windows: dict[int, _Window] = {}
        for n in range(1, self.horizon + 1):  # build every window length now (~5 ms each)
            self._window(n)

    def _window(self, n: int) -> _Window:
        """QP data of a window with ``n`` intervals (built on first use, then cached)."""
        if n in self._windows:
            return self._windows[n]
        ns, n_nu = self.ns, self.n_nu
        step = 2 * ns
        i_s = np.array([k * step + np.arange(ns) for k in range(n + 1)])
        i_w = np.array([k * step + ns + np.arange(ns) for k in range(n)])
        nv = (n + 1) * ns + n * ns
        t_rows, t_cols = [], []
        for k in range(n):
            for i in range(ns):
                t_rows += [k * ns + i] * (ns + 2)
                t_cols += [*i_s[k], i_w[k][i], i_s[k + 1][i]]
        order = ca.DM.triplet(
            t_rows, t_cols, ca.DM(np.arange(len(t_rows), dtype=float)), n * ns, nv
        )
        a_sparsity = order.sparsity()
        a_perm = np.array(order.nonzeros(), dtype=int).tolist()

        S = ca.MX.sym("S", ns, n + 1)
        U = ca.MX.sym("U", 4, n)
        Rr = ca.MX.sym("Rr", 2, n)
        Y = ca.MX.sym("Y", n_nu, n + 1)
        prior = ca.MX.sym("prior", ns)
        P_arr = ca.MX.sym("P_arr", ns, ns)
        F, trip = self._stage.map(n)(S[:, :n], U, Rr)
        a = ca.MX(a_sparsity, ca.vec(trip)[a_perm])
        W = S[:, 1:] - F  # process noise making the iterate feasible
        R = ca.DM(self._R)
        Q = ca.DM(self._Q)
        g_meas = ca.vertcat(ca.repmat(R, 1, n + 1) * (S[:n_nu, :] - Y), ca.MX(self.n_f, n + 1))
        g_arr = ca.mtimes(P_arr, S[:, 0] - prior)
        g_s = ca.horzcat(g_meas[:, 0] + g_arr, g_meas[:, 1:])
        g_w = ca.repmat(Q, 1, n) * W
        g = ca.vertcat(ca.vec(ca.vertcat(g_s[:, :n], g_w)), g_s[:, n])
        h_node = ca.DM(np.concatenate([self._R, np.zeros(self.n_f)]))
        blocks: list[ca.MX | ca.DM] = [P_arr + ca.diag(h_node)]
        for _ in range(n):
            blocks += [ca.diag(ca.DM(self._Q)), ca.diag(h_node)]
        H = ca.diagcat(*[ca.MX(b) for b in blocks])
        b = self.delta_bound
        lo_s = ca.vertcat(-ca.DM.inf(n_nu, n + 1), -b - S[n_nu:, :])
        hi_s = ca.vertcat(ca.DM.inf(n_nu, n + 1), b - S[n_nu:, :])
        inf_w = ca.DM.inf(ns, n)
        lbx = ca.vertcat(ca.vec(ca.vertcat(lo_s[:, :n], -inf_w)), lo_s[:, n])
        ubx = ca.vertcat(ca.vec(ca.vertcat(hi_s[:, :n], inf_w)), hi_s[:, n])
        prep = ca.Function(f"mhe_prep_{n}", [S, U, Rr, Y, prior, P_arr], [H, g, a, lbx, ubx])
        opts: dict[str, Any] = {
            "N": n,
            "nx": [ns] * (n + 1),
            "nu": [ns] * n + [0],
            "ng": [0] * (n + 1),
            "error_on_fail": False,
            "print_problem": False,
            "print_time": False,
            "hpipm": {"mode": "robust", "iter_max": int(self.hpipm_iter_max)},
        }
        structure = {"h": prep.sparsity_out(0), "a": a_sparsity}
        osqp = ca.conic(
            f"mhe_qp_osqp_{n}",
            "osqp",
            structure,
            {
                "error_on_fail": False,
                "osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9, "polish": True},
            },
        )
        solvers = (
            (ca.conic(f"mhe_qp_{n}", "hpipm", structure, opts), osqp)
            if self.qp_solver == "hpipm"
            else (osqp,)
        )
        window = _Window(prep, solvers, i_s)
        self._windows[n] = window
        return window

    # ------------------------------------------------------------------ data handling
    def _clear(self, force: np.ndarray) -> None:
        """Empty the window; the next sample starts a new one with the force prior ``force``."""
        self._y: deque[np.ndarray] = deque()
        self._r: deque[float] = deque()
        self._u: deque[np.ndarray] = deque()
        self._priors: deque[tuple[np.ndarray, np.ndarray]] = deque()  # (s^-, P^-) per node
        self._S: np.ndarray | None = None  # iterate (n + 1, ns)
        self._P_post: np.ndarray | None = None  # EKF covariance of the newest node
        self._t_last: float | None = None
        self._force_prior = np.clip(force, -self.delta_bound, self.delta_bound)

    def _start(self, t: float, y: np.ndarray, r: float) -> None:
        """First node of a new window: the prior ``[y, F_prior]``, no interval yet."""
        s0 = np.concatenate([y, self._force_prior])
        P0 = np.diag(
            np.concatenate([1.0 / self._R, np.full(self.n_f, 1.0 / self.weights.initial_force)])
        )
        self._y.append(y)
        self._r.append(r)
        self._priors.append((s0, P0))
        self._S = s0[None, :].copy()
        self._P_post = self._measurement_update(P0)
        self._t_last = t

    def _measurement_update(self, P_prior: np.ndarray) -> np.ndarray:
        """EKF covariance after measuring the velocities (Joseph form)."""
        C = self._C
        K = np.linalg.solve(C @ P_prior @ C.T + self._Rcov, C @ P_prior).T
        I_KC = np.eye(self.ns) - K @ C
        P = I_KC @ P_prior @ I_KC.T + K @ self._Rcov @ K.T
        return 0.5 * (P + P.T)

    # ------------------------------------------------------------------ public API
    def update(self, m: Measurement) -> None:
        """Ingest the measurement at the end of a control interval: its time (s), the
        measured ``u, v, w, r`` of its state, eq. (10) (body FRD, m/s and rad/s), and the wrench
        ``[X, Y, Z, Mz]`` (N, Nm) applied over the interval just ended. The measured
        acceleration and disturbance are not used (a velocity-based, classical MHE).

        Non-finite values make the sample a gap (the window restarts at the next one).
        """
        if self.params is None:
            raise RuntimeError("call reset(params, dt) before update()")
        t, x, u_prev = m.time, m.state, m.applied
        start = time.perf_counter()
        self._updates += 1
        y = x[[3, 4, 5, 7]] if self.yaw else x[3:6].copy()  # measured [u, v, w(, r)] of eq. (10)
        r = float(x[7])
        if not (
            math.isfinite(t)
            and np.all(np.isfinite(y))
            and math.isfinite(r)
            and np.all(np.isfinite(u_prev))
        ):
            self._gap()
            self._last_ms = (time.perf_counter() - start) * 1e3
            return
        dt = self.dt
        if self._t_last is None or abs(t - self._t_last - dt) > 1e-6 + 1e-3 * dt:
            if self._t_last is not None:
                self._gap()
            self._start(t, y, r)
            self._last_iterations = 0
            self._last_ms = (time.perf_counter() - start) * 1e3
            return

        # A window is open: _start set its iterate and covariance with _t_last.
        assert self._S is not None and self._P_post is not None
        # Prediction of the new node and its covariance (EKF time update at the estimate).
        r01 = [self._r[-1], r]
        s_next, jac = self._fd(self._S[-1], u_prev, r01)
        s_pred = np.asarray(s_next).ravel()
        A = np.asarray(jac)
        P_pred = A @ self._P_post @ A.T + self._Qcov
        self._y.append(y)
        self._r.append(r)
        self._u.append(u_prev.copy())
        self._priors.append((s_pred, P_pred))
        self._S = np.vstack([self._S, s_pred])
        if len(self._u) > self.horizon:  # slide: drop the oldest node
            self._y.popleft()
            self._r.popleft()
            self._u.popleft()
            self._priors.popleft()
            self._S = self._S[1:]
        self._solve()
        self._P_post = self._measurement_update(P_pred)
        self._t_last = t
        self._last_ms = (time.perf_counter() - start) * 1e3

    def _gap(self) -> None:
        force = self._S[-1, self.n_nu :] if self._S is not None else self._force_prior
        self._clear(np.asarray(force, dtype=float).copy())
        self._restarts += 1

    def _solve(self) -> None:
        n = len(self._u)
        win = self._window(n)
        prior, P_prior = self._priors[0]
        P_arr = np.linalg.inv(P_prior)
        P_arr = 0.5 * (P_arr + P_arr.T)
        U = np.array(self._u).T
        r = np.array(self._r)
        Rr = np.vstack([r[:-1], r[1:]])
        Y = np.array(self._y).T
        S = self._S
        assert S is not None  # update() solves an open window only
        iterations = 0
        for _ in range(max(1, int(self.gn_iterations))):
            H, g, a, lbx, ubx = win.prep(S.T, U, Rr, Y, prior, P_arr)
            dw = None
            for k, qp in enumerate(win.solvers):  # the selected solver, then OSQP
                sol = qp(h=H, g=g, a=a, lba=0, uba=0, lbx=lbx, ubx=ubx)
                stats = qp.stats()
                iterations += int(stats.get("iter_count", 0))
                step = np.asarray(sol["x"]).ravel()
                if stats.get("success", False) and np.all(np.isfinite(step)):
                    dw = step
                    self._osqp_takeovers += k > 0
                    break
            if dw is None:
                self._qp_failures += 1
                break
            self._S = S = S + dw[win.i_s]
        S[:, self.n_nu :] = np.clip(S[:, self.n_nu :], -self.delta_bound, self.delta_bound)
        self._last_iterations = iterations

    def predict(self) -> tuple[np.ndarray, np.ndarray]:
        """``(Delta, variance)``, each (4,): the latest force estimate (N, N, N, Nm), held
        for the next interval, and its variance (N^2, (Nm)^2; NaN where not estimated or
        before the first update)."""
        delta = np.zeros(4)
        var = np.full(4, math.nan)
        if self.params is None or self._S is None or self._P_post is None:
            return delta, var
        delta[list(self.axes)] = self._S[-1, self.n_nu :]
        P_f = np.diag(self._P_post)[self.n_nu :] + 1.0 / self._Q[self.n_nu :]
        var[list(self.axes)] = P_f
        return delta, var

    def diagnostics(self) -> dict[str, float]:
        """Per-update values to log: wall time of the last update (ms), QP iterations,
        window length (intervals), counts of QP failures (both solvers failed), of OSQP
        taking over from HPIPM, and of window restarts."""
        if self.params is None:
            return {}
        return {
            "mhe_ms": float(self._last_ms),
            "mhe_qp_iterations": float(self._last_iterations),
            "mhe_window": float(len(self._u)),
            "mhe_qp_failures": float(self._qp_failures),
            "mhe_osqp_takeovers": float(self._osqp_takeovers),
            "mhe_restarts": float(self._restarts),
        }
