"""The optimal control problem of eq. (12), described once: model, dimensions, cost and
constraints, in acados' order (``AcadosOcp``: model -> dims -> cost -> constraints). It holds
no solver and no iterate; the RTI loop (:mod:`controllers.mpc.rti`), its QP back ends
(:mod:`controllers.mpc.qp`), the IPOPT reference (:mod:`controllers.mpc.ipopt`) and acados
(:mod:`controllers.acados_mpc`) all read it.

Decision variables in the order ``w = [x0, u0, x1, u1, ..., x_{N-1}, u_{N-1}, x_N]``; states
``x`` (8,) and wrenches ``u`` (4,) are in the body frame of eq. (10)-(11) (N, Nm; heading in
rad, world frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from auv_gym.dynamics import casadi_dynamics, rk4
from auv_gym.params import VehicleParams
from controllers.mpc.config import NU, NX, PSI, MPCConfig

__all__ = ["OCP", "Symbols"]


@dataclass(frozen=True)
class Symbols:
    """Symbolic QP inputs: the iterate ``X`` (8, N+1), ``U`` (4, N), the disturbance ``D``
    (4, N), the measured state ``x0`` (8,), the references ``ref`` (8, N+1) and the control
    references ``uref`` (4, N), each stage a column."""

    X: ca.MX
    U: ca.MX
    D: ca.MX
    x0: ca.MX
    ref: ca.MX
    uref: ca.MX


class OCP:
    """eq. (12) for the 4-DOF model at sampling time ``dt``.

    Args:
        params: model parameters.
        dt: sampling time ``Ts`` (s), one stage.
        action_low, action_high: the env's wrench bounds (N, Nm), intersected with the
            config's ``u_bounds``.
        config: see :class:`~controllers.mpc.config.MPCConfig`.
    """

    def __init__(
        self,
        params: VehicleParams,
        dt: float,
        action_low: np.ndarray,
        action_high: np.ndarray,
        config: MPCConfig | None = None,
    ) -> None:
        self.config = config or MPCConfig()
        self.params = params
        self.dt = float(dt)
        self.N = self.config.N
        self._model()
        self._dims()
        self._cost_weights()
        self._constraints(action_low, action_high)

    # ------------------------------------------------------------------ model
    def _model(self) -> None:
        """The discrete dynamics ``f_d`` of eq. (12b) (RK4 of eq. (9)); per stage, ``f_d``
        with the constraint-matrix entries of its linearisation, row by row ``[A_k[i, :],
        B_k[i, :], -1]`` (the -1 multiplies ``dx_{k+1, i}``: :attr:`stage`), and ``f_d`` with
        ``A_k``, ``B_k`` themselves (:attr:`stage_ab`)."""
        cfg = self.config
        f = casadi_dynamics(self.params, abs_eps=cfg.abs_eps)
        x, u, d = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("d", NU)
        h = self.dt / cfg.rk4_steps
        xn = x
        for _ in range(cfg.rk4_steps):
            xn = rk4(lambda a, b, c: f(a, b, c), xn, u, d, h)
        self.f_d = ca.Function("f_d", [x, u, d], [xn])  # eq. (12b)
        # eq. (12b), linearised: A_k = df_d/dx, B_k = df_d/du
        a_k, b_k = ca.jacobian(xn, x), ca.jacobian(xn, u)
        rows_k = ca.horzcat(a_k, b_k, -ca.DM.ones(NX, 1))
        self.stage_ab = ca.Function("stage_ab", [x, u, d], [xn, a_k, b_k])
        self.stage = ca.Function("stage", [x, u, d], [xn, ca.vec(rows_k.T)])

    # ------------------------------------------------------------------ dims
    def _dims(self) -> None:
        """The layout of ``w`` (:attr:`ix`, :attr:`iu`: the indices of each stage's state
        and control), the dynamics constraints' sparsity and the map from its CCS entries to
        the stage rows (:attr:`a_sparsity`, :attr:`a_perm`)."""
        N = self.N
        self.nv = (N + 1) * NX + N * NU
        self.no_delta = np.zeros((N, NU))  # Delta = 0 (read-only, shared)
        self.no_delta.flags.writeable = False
        step = NX + NU
        self.ix = np.array([k * step + np.arange(NX) for k in range(N + 1)])  # (N+1, 8)
        self.iu = np.array([k * step + NX + np.arange(NU) for k in range(N)])  # (N, 4)
        rows, cols = [], []
        for k in range(N):
            for i in range(NX):
                rows += [k * NX + i] * (NX + NU + 1)
                cols += [*self.ix[k], *self.iu[k], self.ix[k + 1][i]]
        order = ca.DM.triplet(rows, cols, ca.DM(np.arange(len(rows), dtype=float)), N * NX, self.nv)
        self.a_sparsity = order.sparsity()
        self.a_perm: list[int] = np.array(order.nonzeros(), dtype=int).tolist()

    # ------------------------------------------------------------------ cost
    def _cost_weights(self) -> None:
        """eq. (12a): the weights Q, R, Q_T, the control reference and the cost itself,
        defined once here for the RTI (its gradient and Hessian) and IPOPT."""
        cfg, N = self.config, self.N
        self.Q = np.asarray(cfg.Q, dtype=float)
        self.R = np.asarray(cfg.R, dtype=float)
        self.Q_T = cfg.terminal_factor * self.Q
        self.u_ref = (
            np.array([0.0, 0.0, self.params.buoyancy - self.params.weight, 0.0])
            if cfg.u_ref is None
            else np.asarray(cfg.u_ref, dtype=float)
        )
        X, U = ca.MX.sym("X", NX, N + 1), ca.MX.sym("U", NU, N)
        refs, urefs = ca.MX.sym("ref", NX, N + 1), ca.MX.sym("uref", NU, N)
        two_pi = 2.0 * math.pi
        # heading references unwrapped per stage to within pi of that stage's heading
        psi_ref = refs[PSI, :] + two_pi * ca.floor((X[PSI, :] - refs[PSI, :]) / two_pi + 0.5)
        ex = X - ca.vertcat(refs[:PSI, :], psi_ref, refs[PSI + 1 :, :])
        eu = U - urefs
        # eq. (12a), halved: stage terms x^T Q x + u^T R u, terminal term x_N^T Q_T x_N
        cost = 0.5 * (
            ca.sum2(ca.sum1(ca.diag(ca.DM(self.Q)) @ ex[:, :N] * ex[:, :N]))
            + ca.sum2(ca.sum1(ca.diag(ca.DM(self.R)) @ eu * eu))
            + ca.dot(self.Q_T * ex[:, N], ex[:, N])
        )
        #: eq. (12a) as a function of ``(X, U, ref, uref)``
        self.cost = ca.Function("cost", [X, U, refs, urefs], [cost])
        # eq. (12a): its (Gauss-Newton = exact) Hessian blkdiag(Q, R, ..., Q, R, Q_T)
        hdiag = np.concatenate([*(np.r_[self.Q, self.R] for _ in range(N)), self.Q_T])
        self.H = ca.DM(ca.Sparsity.diag(self.nv), hdiag)

    def cost_gradient(self, s: Symbols) -> tuple[ca.MX, ca.MX]:
        """eq. (12a): the gradient of the (halved) cost at the iterate, ``(gx (8, N+1),
        gu (4, N))``."""
        cost = self.cost(s.X, s.U, s.ref, s.uref)
        gx = ca.reshape(ca.gradient(cost, s.X), NX, self.N + 1)
        gu = ca.reshape(ca.gradient(cost, s.U), NU, self.N)
        return gx, gu

    def u_refs(self, deltas: np.ndarray) -> np.ndarray:
        """Per-stage control reference (N, 4) for the disturbance ``deltas`` (N, 4):
        ``u_ref - Delta_k`` (``u_ref_mode="equilibrium"``) or ``u_ref`` (``"hover"``)."""
        if self.config.u_ref_mode == "hover":
            return np.broadcast_to(self.u_ref, deltas.shape)
        return self.u_ref - deltas

    # ------------------------------------------------------------------ constraints
    def _constraints(self, action_low: np.ndarray, action_high: np.ndarray) -> None:
        """eq. (12c): control bounds u_{k,l}, u_{k,u} (the env's, intersected with the
        config's)."""
        bound = np.asarray(self.config.u_bounds, dtype=float)
        self.u_low = np.maximum(np.asarray(action_low, dtype=float), -bound)
        self.u_high = np.minimum(np.asarray(action_high, dtype=float), bound)

    # ------------------------------------------------------------------ inputs
    def symbols(self) -> Symbols:
        """Fresh symbolic QP inputs (for a back end's data function)."""
        N = self.N
        return Symbols(
            X=ca.MX.sym("X", NX, N + 1),
            U=ca.MX.sym("U", NU, N),
            D=ca.MX.sym("D", NU, N),
            x0=ca.MX.sym("x0", NX),
            ref=ca.MX.sym("ref", NX, N + 1),
            uref=ca.MX.sym("uref", NU, N),
        )

    def deltas(self, delta: np.ndarray | None) -> np.ndarray:
        """The per-stage disturbance (N, 4) (N, Nm, body frame) for ``delta``: None (zero),
        (4,) held over the horizon, or (N, 4) itself.

        Raises:
            ValueError: another shape."""
        if delta is None:
            return self.no_delta
        delta = np.asarray(delta, dtype=float)
        if delta.shape == (NU,):  # held over the horizon (np.tile's values, without its cost)
            held = np.empty((self.N, NU))
            held[:] = delta
            return held
        if delta.shape != (self.N, NU):
            raise ValueError(f"delta must have shape (4,) or ({self.N}, 4), got {delta.shape}")
        return delta

    def initial_guess(self, x0: np.ndarray, refs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The iterate a solve starts from without a previous one: the references with
        ``x0`` as the first state, and the hover wrench ``u_ref`` at every stage."""
        X = refs.copy()
        X[0] = x0
        return X, np.tile(self.u_ref, (self.N, 1))

    @staticmethod
    def unwrap_to(psi_ref: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """Shift reference headings by multiples of 2 pi to lie within pi of ``psi``."""
        return psi_ref + 2.0 * math.pi * np.round((psi - psi_ref) / (2.0 * math.pi))
