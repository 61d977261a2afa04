"""The RTI loop of eq. (12): one Gauss-Newton SQP iteration per control step (Diehl's
real-time iteration) over an :class:`~controllers.mpc.ocp.OCP` and one QP back end
(:mod:`controllers.mpc.qp`), with acados' preparation / feedback split; the IPOPT reference
(:mod:`controllers.mpc.ipopt`) on request.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Protocol

import casadi as ca
import numpy as np

from auv_gym.params import VehicleParams
from controllers.hpipm_qp import HpipmOcpQP
from controllers.mpc.config import MPCConfig
from controllers.mpc.ipopt import IpoptReference
from controllers.mpc.ocp import OCP
from controllers.mpc.qp import DirectHpipm, QPPoint, QPStep, qp_backend

__all__ = ["NMPC", "RTISolver", "SolveResult"]


@dataclass
class SolveResult:
    """Outcome of one RTI step."""

    u: np.ndarray
    ok: bool
    status: str
    qp_iterations: int
    solve_ms: float


class RTISolver(Protocol):
    """The RTI solver interface :class:`controllers.methods.MPCController` drives:
    :class:`NMPC`'s (``controllers.acados_mpc.AcadosMPC`` has it too)."""

    N: int  # horizon (stages)
    f_d: ca.Function  # the discrete dynamics of eq. (12b)
    used_preparation: bool  # whether the last solve used the data of prepare()

    def reset(self) -> None: ...

    def solve(
        self, x0: np.ndarray, refs: np.ndarray, delta: np.ndarray | None = None
    ) -> SolveResult: ...

    def prepare(self, refs: np.ndarray, delta: np.ndarray | None = None) -> float: ...


class NMPC:
    """RTI solver of the OCP, eq. (12), for the 4-DOF model: the iterate, its warm start and
    the fallbacks; the problem is :attr:`ocp`, the QP back end :attr:`qp`.

    Args:
        params: model parameters.
        dt: sampling time ``Ts`` (s).
        action_low, action_high: the env's wrench bounds (intersected with the config's).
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
        #: the problem -- model, dims, cost and constraints
        self.ocp = ocp = OCP(params, dt, action_low, action_high, config)
        self.config, self.params, self.dt, self.N = ocp.config, params, ocp.dt, ocp.N
        self.f_d = ocp.f_d  # eq. (12b)
        self.u_low, self.u_high, self.u_ref = ocp.u_low, ocp.u_high, ocp.u_ref
        #: the QP back end, and whether its data function runs as compiled C
        self.qp, self.codegen_used = qp_backend(ocp)
        #: the QP path in use, for tables
        self.qp_backend = self.qp.label
        self._reference: IpoptReference | None = None
        self.reset()

    @property
    def hpipm(self) -> HpipmOcpQP | None:
        """The direct HPIPM workspace when that is the back end, else None."""
        return self.qp.hpipm if isinstance(self.qp, DirectHpipm) else None

    # ------------------------------------------------------------------ iterate handling
    def reset(self) -> None:
        """Forget the iterate (the next solve initialises from the reference)."""
        self.X: np.ndarray | None = None
        self.U: np.ndarray | None = None
        self._prepared_key: tuple | None = None
        #: whether the last RTI step used the data of :meth:`prepare` (its feedback phase
        #: only embedded x0 and solved the QP)
        self.used_preparation = False
        #: with the direct HPIPM solver, the wall time (ms) inside its foreign calls in the
        #: last :meth:`prepare` and the last :meth:`solve` (perf acados: ours C to C)
        self.foreign_prepare_ms = self.foreign_feedback_ms = 0.0

    def _init(self, x0: np.ndarray, refs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Initialise the iterate from the references (its first state ``x0``); returns it."""
        self.X, self.U = self.ocp.initial_guess(x0, refs)
        return self.X, self.U

    def _iterate(self) -> tuple[np.ndarray, np.ndarray]:
        """The iterate ``(X, U)``, the arrays themselves (updated in place)."""
        if self.X is None or self.U is None:
            raise RuntimeError("NMPC has no iterate yet: solve() or converge() makes one")
        return self.X, self.U

    def shift(self) -> None:
        """Shift the iterate one stage (warm start of the next RTI step); the last state and
        control are repeated (the next linearisation closes the gap)."""
        X, U = self._iterate()
        X[:-1] = X[1:]
        U[:-1] = U[1:]

    # ------------------------------------------------------------------ RTI step
    def solve(
        self,
        x0: np.ndarray,
        refs: np.ndarray,
        delta: np.ndarray | None = None,
    ) -> SolveResult:
        """One Gauss-Newton RTI step from state ``x0`` (8,) with references ``refs`` (N+1, 8)
        and disturbance ``delta`` ((4,) held over the horizon, or (N, 4) per stage).

        On success the iterate is updated and shifted; on failure (non-finite data, QP status
        not success) the shifted previous plan is applied and the result says so.
        """
        start = time.perf_counter()
        x0 = np.asarray(x0, dtype=float)
        refs = np.array(refs, dtype=float)
        deltas = self.ocp.deltas(delta)
        if self.X is None:
            if not np.all(np.isfinite(x0)):
                self._init(refs[0], refs)
            else:
                self._init(x0, refs)
        # one sum: a NaN or inf anywhere makes it non-finite (finite data cannot overflow it)
        if not math.isfinite(x0.sum() + refs.sum() + deltas.sum()):
            return self._fallback("non-finite measurement or data", 0, start)
        dX, dU, status, iters = self._step(x0, refs, deltas)
        if dX is None or dU is None:  # both or neither
            return self._fallback("qp: " + status, iters or 0, start)
        X, U = self._iterate()
        X += dX
        U += dU
        u0 = np.minimum(np.maximum(U[0], self.u_low), self.u_high)
        self.shift()
        return SolveResult(u0, True, status, iters or 0, (time.perf_counter() - start) * 1e3)

    def prepare(self, refs: np.ndarray, delta: np.ndarray | None = None) -> float:
        """RTI preparation phase (acados' split), before the next measurement: linearise and
        assemble the QP at the shifted iterate for references ``refs`` (N+1, 8) and
        disturbance ``delta``; the next :meth:`solve` with the same references and
        disturbance then only embeds its x0 (the initial-state bound, the one place x0 enters
        the QP) and solves -- the same QP, so the same step, bit for bit. A solve with other
        data (the estimator's new Delta, other references) assembles as usual. Returns the
        phase's wall time (ms); nothing is prepared before the first solve."""
        start = time.perf_counter()
        self._prepared_key = None
        self.foreign_prepare_ms = 0.0
        refs = np.array(refs, dtype=float)
        deltas = self.ocp.deltas(delta)
        # one sum, as in solve: a NaN or inf anywhere makes it non-finite
        if self.X is None or not math.isfinite(refs.sum() + deltas.sum()):
            return 0.0
        self.qp.prepare(self._point(refs, deltas))
        self.foreign_prepare_ms = self.qp.foreign_ms
        self._prepared_key = self._inputs_key(refs, deltas)
        return (time.perf_counter() - start) * 1e3

    def _point(self, refs: np.ndarray, deltas: np.ndarray) -> QPPoint:
        """The QP's inputs besides x0 at the current iterate."""
        X, U = self._iterate()
        return QPPoint(X, U, deltas, refs, self.ocp.u_refs(deltas))

    def _inputs_key(self, refs: np.ndarray, deltas: np.ndarray) -> tuple:
        """What the QP data depend on besides x0 -- the iterate, ``refs`` and ``deltas`` --
        as their bytes (and shapes): equal keys mean the same inputs to the bit, so the
        same QP (one copy and one comparison per array, cheaper than ``array_equal``)."""
        X, U = self._iterate()
        return tuple((a.shape, a.tobytes()) for a in (X, U, refs, deltas))

    def _step(self, x0: np.ndarray, refs: np.ndarray, deltas: np.ndarray) -> QPStep:
        """The QP step at the iterate (:data:`~controllers.mpc.qp.QPStep`), from
        :meth:`prepare`'s data when they were made for it (consumed either way)."""
        key, self._prepared_key = self._prepared_key, None
        prepared = key is not None and key == self._inputs_key(refs, deltas)
        self.used_preparation = prepared
        step = self.qp.step(x0, self._point(refs, deltas), prepared)
        self.foreign_feedback_ms = self.qp.foreign_ms
        return step

    def _qp_step(
        self, x0: np.ndarray, refs: np.ndarray, deltas: np.ndarray
    ) -> tuple[np.ndarray | None, str, int]:
        """One QP step as one vector in the order of ``w`` (None on failure), its status and
        QP iterations."""
        dX, dU, status, iters = self._step(x0, refs, deltas)
        if dX is None or dU is None:  # both or neither
            return None, "qp: " + status, iters or 0
        dw = np.empty(self.ocp.nv)
        dw[self.ocp.ix] = dX
        dw[self.ocp.iu] = dU
        return dw, status, iters or 0

    def _fallback(self, status: str, iters: int, start: float) -> SolveResult:
        _, U = self._iterate()
        u0 = np.minimum(np.maximum(U[0], self.u_low), self.u_high)
        self.shift()
        return SolveResult(u0, False, status, iters, (time.perf_counter() - start) * 1e3)

    # ------------------------------------------------------------------ convergence / IPOPT
    def converge(
        self,
        x0: np.ndarray,
        refs: np.ndarray,
        delta: np.ndarray | None = None,
        max_iter: int = 500,
        tol: float = 1e-10,
    ) -> np.ndarray:
        """Iterate Gauss-Newton SQP at a fixed state until the step is below ``tol``; returns
        the control sequence (N, 4). The iterate is left unshifted. (Gauss-Newton converges
        linearly, slowly far from the reference where the residuals are large.)"""
        x0 = np.asarray(x0, dtype=float)
        refs = np.array(refs, dtype=float)
        deltas = self.ocp.deltas(delta)
        X, U = self._init(x0, refs) if self.X is None else self._iterate()
        for _ in range(max_iter):
            dw, status, _ = self._qp_step(x0, refs, deltas)
            if dw is None:
                raise RuntimeError(f"QP failed while converging: {status}")
            X += dw[self.ocp.ix]
            U += dw[self.ocp.iu]
            if np.max(np.abs(dw)) < tol:
                break
        return U.copy()

    def reference_solve(
        self, x0: np.ndarray, refs: np.ndarray, delta: np.ndarray | None = None
    ) -> tuple[np.ndarray, dict]:
        """Solve the same OCP to convergence with IPOPT (exact Hessian,
        :class:`~controllers.mpc.ipopt.IpoptReference`, built at first use). Returns the
        control sequence (N, 4) and IPOPT's stats."""
        if self._reference is None:
            self._reference = IpoptReference(self.ocp)
        return self._reference.solve(x0, refs, delta)
