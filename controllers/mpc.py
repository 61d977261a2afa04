"""Nonlinear MPC of eq. (12) with Gauss-Newton real-time iteration (RTI).

The optimal control problem, eq. (12)::

    min  sum_k ||x_k - x_k^ref||_Q^2 + ||u_k - u^ref||_R^2
         + ||x_N - x_N^ref||_{Q_T}^2                          # eq. (12a)
    s.t. x_{k+1} = f_d(x_k, u_k, Delta_k),  k = 0..N-1        # eq. (12b)
         u_low <= u_k <= u_high                               # eq. (12c)
         x_0 = measured state                                 # initial condition (not numbered)

is discretised by multiple shooting; ``f_d`` is RK4 (one or more steps per interval) of the
project's CasADi model :func:`auv_gym.dynamics.casadi_dynamics`. Each control step performs
one Gauss-Newton SQP iteration (the cost is a linear least-squares, so its Hessian is the
constant ``blkdiag(Q, R, ..., Q_T)``): the dynamics are linearised at the shifted previous
solution and the resulting QP, in the OCP structure, is solved by HPIPM (called directly with
partial condensing, :mod:`controllers.hpipm_qp`; CasADi's HPIPM or OSQP interfaces on request,
``MPCConfig.qp_solver``, and OSQP as the fallback).
Control reference ``u^ref`` (the printed eq. (12a) penalises ``u_k`` itself). The authors
penalise the wrench's deviation from the hover wrench ``(0, 0, B - W, 0)`` (their
``Z = 3.95 N``): the equilibrium input for the one disturbance they know, the net buoyancy.
We extend that to the disturbance the MPC is given: by default (``u_ref_mode="equilibrium"``)
stage k penalises ``u_k - (u_hover - Delta_k)``, so a known disturbance is compensated
without an effort penalty; otherwise a perfectly predicted ``Delta`` would still leave the
steady offset the ``R`` weight buys (with Table I weights a 15 N force costs 4 mm of
tracking). ``u_ref_mode="hover"`` gives the authors' cost, with our model's ``B - W``
(3.92 N with Table I) instead of their literal 3.95 N.

:meth:`NMPC.reference_solve` solves the same OCP to convergence with IPOPT.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from dataclasses import dataclass
from typing import Any, Protocol

import casadi as ca
import numpy as np

from auv_gym._build import build_shared, compiler
from auv_gym._validation import choice, finite_array, integer, positive
from auv_gym.dynamics import casadi_dynamics, rk4
from auv_gym.params import VehicleParams
from controllers.blasfeo import check_choice as check_blasfeo
from controllers.hpipm_qp import ACADOS_MU0, HpipmOcpQP

__all__ = ["NMPC", "MPCConfig", "RTISolver", "SolveResult"]

NX, NU = 8, 4  # sizes of the state x, eq. (10), and of the control u, eq. (11)
_PSI = 6  # index of the heading in the state


@dataclass(frozen=True)
class MPCConfig:
    """Settings of the NMPC; defaults are the authors' (``docs/authors-implementation.md``).

    Attributes:
        N: horizon length (stages).  rk4_steps: RK4 steps per stage.
        Q, R: diagonal stage weights on ``x - x_ref`` and ``u - u_ref``.
        terminal_factor: ``Q_T = terminal_factor * Q``.
        u_bounds: symmetric wrench bounds ``(X, Y, Z, Mz)`` (N, Nm), intersected with the
            env's thruster bounds.
        u_ref: hover control reference; None for ``(0, 0, B - W, 0)`` of the model.
        u_ref_mode: ``"equilibrium"`` (``u_ref - Delta_k`` per stage) or ``"hover"``
            (``u_ref``, the authors' cost); see the module docstring.
        hpipm_mode: HPIPM preset (``speed_abs``, ``speed``, ``balance``, ``robust``).
        qp_solver: ``"hpipm"`` (the default: HPIPM's structure-exploiting interior point
            called directly, :mod:`controllers.hpipm_qp`, with partial condensing to
            ``qp_cond_n`` stages, the QP data and the condensing of its matrices in the
            preparation phase, all in C, as acados does; CasADi's interface when the wrapper
            cannot be built), ``"hpipm_casadi"`` (the same QP through CasADi's HPIPM
            interface, in OCP form without condensing, all data through Python) or
            ``"osqp"`` (ADMM, through CasADi's OSQP interface); with HPIPM, OSQP is also the
            fallback when HPIPM reports failure, before the shifted previous plan.
        qp_cond_n: ``hpipm``: horizon after partial condensing (``N``: none; 20 as acados'
            examples; ``auv-bench perf acados`` compares acados at 5, 20 and full).
        hpipm_iter_max: HPIPM's iteration limit.
        hpipm_mu0: ``hpipm``: the IPM's initial barrier parameter, in place of the preset's
            (10 for ``speed_abs``); 1, as acados sets it after every preset
            (:data:`controllers.hpipm_qp.ACADOS_MU0`, where it is cited), makes the QPs of
            ``paper-sim`` take acados' 2 iterations. CasADi's interface keeps the preset's.
        blasfeo: ``hpipm``: the BLASFEO build HPIPM runs on (:mod:`controllers.blasfeo`) --
            ``"casadi"`` (casadi's generic C build: portable, and every committed table's),
            ``"acados"`` (the acados extra's AVX2/FMA build, ``make acados``: the linear
            algebra acados uses, about twice as fast here; the same QP, other rounding) or
            the path of a BLASFEO shared library. An error, not a fallback, when it cannot
            be served.
        codegen: compile the linearisation to C when a compiler exists (else CasADi's VM).
        abs_eps: smoothing of ``|.|`` in the model, ``sqrt(.^2 + abs_eps)``.
    """

    N: int = 100
    rk4_steps: int = 1
    Q: tuple[float, ...] = (100.0, 100.0, 50.0, 5.0, 5.0, 1.0, 40.0, 1.0)
    R: tuple[float, ...] = (0.01, 0.01, 0.05, 1.0)
    terminal_factor: float = 20.0
    u_bounds: tuple[float, ...] = (80.0, 80.0, 160.0, 160.0)
    u_ref: tuple[float, ...] | None = None
    u_ref_mode: str = "equilibrium"
    hpipm_mode: str = "speed_abs"
    qp_solver: str = "hpipm"
    qp_cond_n: int = 20
    hpipm_iter_max: int = 30
    hpipm_mu0: float = ACADOS_MU0
    blasfeo: str = "casadi"
    codegen: bool = True
    abs_eps: float = 1e-5

    def __post_init__(self) -> None:
        integer("MPCConfig.N", self.N, 1)
        integer("MPCConfig.rk4_steps", self.rk4_steps, 1)
        for name, size in (("Q", NX), ("R", NU), ("u_bounds", NU)):
            if np.any(finite_array(f"MPCConfig.{name}", getattr(self, name), (size,)) < 0):
                raise ValueError(f"MPCConfig.{name} must be {size} finite numbers >= 0")
        if np.any(np.asarray(self.R) <= 0):
            raise ValueError("MPCConfig.R must be positive definite (all entries > 0)")
        choice("MPCConfig.u_ref_mode", self.u_ref_mode, ("equilibrium", "hover"))
        choice("MPCConfig.hpipm_mode", self.hpipm_mode, ("speed_abs", "speed", "balance", "robust"))
        choice("MPCConfig.qp_solver", self.qp_solver, ("hpipm", "hpipm_casadi", "osqp"))
        integer("MPCConfig.qp_cond_n", self.qp_cond_n, 1)
        integer("MPCConfig.hpipm_iter_max", self.hpipm_iter_max, 1)
        positive("MPCConfig.hpipm_mu0", self.hpipm_mu0)
        if isinstance(self.blasfeo, os.PathLike):  # a path: kept as the string it names
            object.__setattr__(self, "blasfeo", os.fspath(self.blasfeo))
        check_blasfeo("MPCConfig.blasfeo", self.blasfeo)
        if self.blasfeo != "casadi" and (self.qp_solver != "hpipm" or not self.codegen):
            raise ValueError(
                f"MPCConfig.blasfeo={self.blasfeo!r} needs the direct solver (qp_solver="
                f"'hpipm', codegen=True), got qp_solver={self.qp_solver!r}, "
                f"codegen={self.codegen}"
            )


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


def _compile(fun: ca.Function, tag: str) -> ca.Function:
    """C-compile ``fun`` (cached by content hash, :func:`auv_gym._build.build_shared`) and
    load it; fall back to ``fun`` itself (CasADi's virtual machine) with a warning when there
    is no compiler, the cache is not a private writable folder, or the build fails."""
    if compiler() is None:
        return fun
    generator = ca.CodeGenerator(f"{tag}.c", {"with_header": False})
    generator.add(fun)
    lib = build_shared(generator.dump(), tag, ("-O3",), fallback="CasADi's virtual machine")
    return fun if lib is None else ca.external(fun.name(), str(lib))


#: CasADi's QP interfaces built in this process, by their definition (see :func:`_conic`).
_CONICS: dict[tuple[str, ...], ca.Function] = {}


def _conic(name: str, plugin: str, structure: dict[str, ca.Sparsity], options: dict) -> ca.Function:
    """``ca.conic(name, plugin, structure, options)``, built once per process: a conic keeps
    no state between calls (every input is passed), so the NMPCs of a sweep worker's runs
    can share one (building one took a third of an NMPC's set-up)."""
    key = (
        name,
        plugin,
        repr(sorted(options.items())),
        *(structure[k].serialize() for k in sorted(structure)),
    )
    if key not in _CONICS:
        _CONICS[key] = ca.conic(name, plugin, structure, options)
    return _CONICS[key]


class NMPC:
    """RTI solver of the OCP, eq. (12), for the 4-DOF model.

    Args:
        params: model parameters.
        dt: sampling time ``Ts`` (s).
        action_low, action_high: the env's wrench bounds (intersected with the config's).
        config: see :class:`MPCConfig`.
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
        # In acados' order: model -> dims -> cost -> constraints -> solver.
        stage = self._model()
        a_sparsity, a_perm = self._dims()
        self._cost_weights()
        self._constraints(action_low, action_high)
        self._solver(stage, a_sparsity, a_perm)
        self._nlp: ca.Function | None = None
        self.reset()

    # ------------------------------------------------------------------ set-up steps
    def _model(self) -> ca.Function:
        """The discrete dynamics ``f_d`` of eq. (12b) (RK4 of eq. (9)) and, per stage, ``f_d``
        with the constraint-matrix entries of its linearisation, row by row ``[A_k[i, :],
        B_k[i, :], -1]`` (the -1 multiplies ``dx_{k+1, i}``)."""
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
        self._stage_ab = ca.Function("stage_ab", [x, u, d], [xn, a_k, b_k])
        return ca.Function("stage", [x, u, d], [xn, ca.vec(rows_k.T)])

    def _dims(self) -> tuple[ca.Sparsity, list[int]]:
        """QP structure: ``w = [x0, u0, x1, u1, ..., x_{N-1}, u_{N-1}, x_N]``; the dynamics
        constraints' sparsity and the map from its CCS entries to the stage rows."""
        N = self.N
        self.nv = (N + 1) * NX + N * NU
        self._no_delta = np.zeros((N, NU))  # Delta = 0 (read-only, shared)
        self._no_delta.flags.writeable = False
        step = NX + NU
        self._ix = np.array([k * step + np.arange(NX) for k in range(N + 1)])  # (N+1, 8)
        self._iu = np.array([k * step + NX + np.arange(NU) for k in range(N)])  # (N, 4)
        rows, cols = [], []
        for k in range(N):
            for i in range(NX):
                rows += [k * NX + i] * (NX + NU + 1)
                cols += [*self._ix[k], *self._iu[k], self._ix[k + 1][i]]
        order = ca.DM.triplet(rows, cols, ca.DM(np.arange(len(rows), dtype=float)), N * NX, self.nv)
        return order.sparsity(), np.array(order.nonzeros(), dtype=int).tolist()

    def _cost_weights(self) -> None:
        """eq. (12a): the weights Q, R, Q_T, the control reference and the cost itself,
        defined once here for both the RTI (its gradient and Hessian) and IPOPT."""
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
        psi_ref = refs[_PSI, :] + two_pi * ca.floor((X[_PSI, :] - refs[_PSI, :]) / two_pi + 0.5)
        ex = X - ca.vertcat(refs[:_PSI, :], psi_ref, refs[_PSI + 1 :, :])
        eu = U - urefs
        # eq. (12a), halved: stage terms x^T Q x + u^T R u, terminal term x_N^T Q_T x_N
        cost = 0.5 * (
            ca.sum2(ca.sum1(ca.diag(ca.DM(self.Q)) @ ex[:, :N] * ex[:, :N]))
            + ca.sum2(ca.sum1(ca.diag(ca.DM(self.R)) @ eu * eu))
            + ca.dot(self.Q_T * ex[:, N], ex[:, N])
        )
        self._cost = ca.Function("cost", [X, U, refs, urefs], [cost])
        # eq. (12a): its (Gauss-Newton = exact) Hessian blkdiag(Q, R, ..., Q, R, Q_T)
        hdiag = np.concatenate([*(np.r_[self.Q, self.R] for _ in range(N)), self.Q_T])
        self._H = ca.DM(ca.Sparsity.diag(self.nv), hdiag)

    def _constraints(self, action_low: np.ndarray, action_high: np.ndarray) -> None:
        """eq. (12c): control bounds u_{k,l}, u_{k,u} (the env's, intersected with the
        config's)."""
        bound = np.asarray(self.config.u_bounds, dtype=float)
        self.u_low = np.maximum(np.asarray(action_low, dtype=float), -bound)
        self.u_high = np.minimum(np.asarray(action_high, dtype=float), bound)

    def _solver(self, stage: ca.Function, a_sparsity: ca.Sparsity, a_perm: list[int]) -> None:
        """One function assembles the whole QP at the current iterate (linearisation mapped
        over the horizon, cost gradient, gaps, bounds; C-compiled when possible), and
        HPIPM solves it in OCP form."""
        cfg, N = self.config, self.N
        Xs, Us = ca.MX.sym("X", NX, N + 1), ca.MX.sym("U", NU, N)
        Ds, x0s, refs = ca.MX.sym("D", NU, N), ca.MX.sym("x0", NX), ca.MX.sym("ref", NX, N + 1)
        urefs = ca.MX.sym("uref", NU, N)
        F, trip = stage.map(N)(Xs[:, :N], Us, Ds)  # eq. (12b) with the estimated Delta_k
        a = ca.MX(a_sparsity, ca.vec(trip)[a_perm])
        # eq. (12a): gradient of the (halved) cost at the iterate, in the order of w
        cost = self._cost(Xs, Us, refs, urefs)
        gx = ca.reshape(ca.gradient(cost, Xs), NX, N + 1)
        gu = ca.reshape(ca.gradient(cost, Us), NU, N)
        g = ca.vertcat(ca.vec(ca.vertcat(gx[:, :N], gu)), gx[:, N])
        # eq. (12b): A_k dx_k + B_k du_k - dx_{k+1} = -(f_d - x_{k+1})
        gap = -ca.vec(F - Xs[:, 1:])
        inf = ca.DM.inf(NX, N)
        # eq. (12c): u_low <= u_k + du_k <= u_high
        lo = ca.vertcat(-inf, ca.repmat(ca.DM(self.u_low), 1, N) - Us)
        hi = ca.vertcat(inf, ca.repmat(ca.DM(self.u_high), 1, N) - Us)
        dx0 = x0s - Xs[:, 0]
        lbx = ca.vertcat(dx0, ca.vec(lo)[NX:], -ca.DM.inf(NX, 1))
        ubx = ca.vertcat(dx0, ca.vec(hi)[NX:], ca.DM.inf(NX, 1))
        prep = ca.Function("rti_prep", [Xs, Us, Ds, x0s, refs, urefs], [g, a, gap, lbx, ubx])
        self.codegen_used = False
        if cfg.codegen:
            compiled = _compile(prep, f"auv_gym_rti_N{N}")
            self.codegen_used = compiled is not prep
            prep = compiled
        self._prep = prep
        self._direct: HpipmOcpQP | None = None
        if cfg.qp_solver == "hpipm" and cfg.codegen:  # the direct solver is C, compiled
            self._direct = self._direct_solver(Xs, Us, Ds, refs, urefs, gx, gu)
        #: the QP path in use
        self.qp_backend = (
            f"hpipm (direct, N_cond={min(cfg.qp_cond_n, N)}"
            + ("" if cfg.blasfeo == "casadi" else f", BLASFEO {cfg.blasfeo}")
            + ")"
            if self._direct is not None
            else ("osqp" if cfg.qp_solver == "osqp" else "hpipm_casadi")
        )
        structure = {"h": self._H.sparsity(), "a": a_sparsity}
        hpipm: dict[str, Any] = {
            "N": N,
            "nx": [NX] * (N + 1),
            "nu": [NU] * N + [0],
            "ng": [0] * (N + 1),
            "error_on_fail": False,
            "hpipm": {"mode": cfg.hpipm_mode, "iter_max": cfg.hpipm_iter_max},
        }
        # OSQP: tolerances tight enough that its step agrees with HPIPM's to ~1e-6
        osqp: dict[str, Any] = {
            "error_on_fail": False,
            "warm_start_primal": True,
            "osqp": {
                "verbose": False,
                "eps_abs": 1e-9,
                "eps_rel": 1e-9,
                "max_iter": 20000,
                "polish": True,
            },
        }
        self._osqp = _conic(f"rti_qp_osqp_N{N}", "osqp", structure, osqp)
        self._qp = (
            self._osqp
            if cfg.qp_solver == "osqp"
            else _conic(f"rti_qp_{cfg.hpipm_mode}", "hpipm", structure, hpipm)
        )

    def _direct_solver(
        self,
        Xs: ca.MX,
        Us: ca.MX,
        Ds: ca.MX,
        refs: ca.MX,
        urefs: ca.MX,
        gx: ca.MX,
        gu: ca.MX,
    ) -> HpipmOcpQP | None:
        """``qp_solver="hpipm"``: the QP data in HPIPM's stage layout, generated as C and built
        with the HPIPM wrapper, and its workspace; None, with a warning, when the wrapper
        cannot be built (CasADi's HPIPM interface then solves the same QP)."""
        cfg, N = self.config, self.N
        F, A, B = self._stage_ab.map(N)(Xs[:, :N], Us, Ds)  # eq. (12b), A_k B_k side by side
        outputs = [
            ca.vec(A),  # column-major stage blocks, stage after stage
            ca.vec(B),
            ca.vec(F - Xs[:, 1:]),  # b_k: dx_{k+1} = A_k dx_k + B_k du_k + b_k
            ca.vec(gx),
            ca.vec(gu),
            ca.vec(ca.repmat(ca.DM(self.u_low), 1, N) - Us),  # eq. (12c)
            ca.vec(ca.repmat(ca.DM(self.u_high), 1, N) - Us),
        ]
        # dense: the generated C code writes an output's structural nonzeros only
        prep = ca.Function(
            "rti_prep_ocp", [Xs, Us, Ds, refs, urefs], [ca.densify(v) for v in outputs]
        )
        self._prep_ocp = prep  # the same data evaluated by CasADi (tests)
        qp = HpipmOcpQP.create(
            prep,
            N,
            NX,
            NU,
            np.concatenate([np.tile(self.Q, N), self.Q_T]),
            np.tile(self.R, N),
            cfg.qp_cond_n,
            cfg.hpipm_mode,
            cfg.hpipm_iter_max,
            cfg.hpipm_mu0,
            cfg.blasfeo,
        )
        if qp is None and cfg.blasfeo != "casadi":
            raise RuntimeError(
                f"MPCConfig.blasfeo={cfg.blasfeo!r} needs the direct HPIPM solver, which needs "
                "a C compiler and casadi's HPIPM files"
            )
        if qp is None:
            warnings.warn(
                "the direct HPIPM solver needs a C compiler and casadi's HPIPM files: "
                "using CasADi's HPIPM interface (qp_solver='hpipm_casadi')",
                RuntimeWarning,
                stacklevel=4,
            )
        return qp

    # ------------------------------------------------------------------ iterate handling
    def reset(self) -> None:
        """Forget the iterate (the next solve initialises from the reference)."""
        self.X: np.ndarray | None = None
        self.U: np.ndarray | None = None
        self._prepared: tuple | None = None
        #: whether the last RTI step used the data of :meth:`prepare` (its feedback phase
        #: only embedded x0 and solved the QP)
        self.used_preparation = False
        #: with the direct HPIPM solver, the wall time (ms) inside its foreign calls in the
        #: last :meth:`prepare` and the last :meth:`solve` (perf acados: ours C to C)
        self.foreign_prepare_ms = self.foreign_feedback_ms = 0.0

    def _init(self, x0: np.ndarray, refs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Initialise the iterate from the references (its first state ``x0``); returns it."""
        self.X = X = refs.copy()
        X[0] = x0
        self.U = U = np.tile(self.u_ref, (self.N, 1))
        return X, U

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

    @staticmethod
    def _unwrap_to(psi_ref: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """Shift reference headings by multiples of 2 pi to lie within pi of ``psi``."""
        return psi_ref + 2.0 * math.pi * np.round((psi - psi_ref) / (2.0 * math.pi))

    def _u_refs(self, deltas: np.ndarray) -> np.ndarray:
        """Per-stage control reference (N, 4), see ``u_ref_mode``."""
        if self.config.u_ref_mode == "hover":
            return np.broadcast_to(self.u_ref, deltas.shape)
        return self.u_ref - deltas

    def _deltas(self, delta: np.ndarray | None) -> np.ndarray:
        if delta is None:
            return self._no_delta
        delta = np.asarray(delta, dtype=float)
        if delta.shape == (NU,):  # held over the horizon (np.tile's values, without its cost)
            held = np.empty((self.N, NU))
            held[:] = delta
            return held
        if delta.shape != (self.N, NU):
            raise ValueError(f"delta must have shape (4,) or ({self.N}, 4), got {delta.shape}")
        return delta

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
        deltas = self._deltas(delta)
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
            return self._fallback(status, iters, start)
        X, U = self._iterate()
        X += dX
        U += dU
        u0 = np.minimum(np.maximum(U[0], self.u_low), self.u_high)
        self.shift()
        return SolveResult(u0, True, status, iters, (time.perf_counter() - start) * 1e3)

    def prepare(self, refs: np.ndarray, delta: np.ndarray | None = None) -> float:
        """RTI preparation phase (acados' split), before the next measurement: linearise and
        assemble the QP at the shifted iterate for references ``refs`` (N+1, 8) and
        disturbance ``delta``; the next :meth:`solve` with the same references and
        disturbance then only embeds its x0 (the initial-state bound, the one place x0 enters
        the QP) and solves -- the same QP, so the same step, bit for bit. A solve with other
        data (the estimator's new Delta, other references) assembles as usual. Returns the
        phase's wall time (ms); nothing is prepared before the first solve."""
        start = time.perf_counter()
        self._prepared = None
        self.foreign_prepare_ms = 0.0
        refs = np.array(refs, dtype=float)
        deltas = self._deltas(delta)
        # one sum, as in solve: a NaN or inf anywhere makes it non-finite
        if self.X is None or not math.isfinite(refs.sum() + deltas.sum()):
            return 0.0
        X, U = self._iterate()
        key = self._inputs_key(refs, deltas)
        if self._direct is not None:
            self._prepare_direct(self._direct, refs, deltas)
            self.foreign_prepare_ms = self._direct.c_ms
            self._prepared = (key,)
            return (time.perf_counter() - start) * 1e3
        g, a, gap, lbx, ubx = self._prep(X.T, U.T, deltas.T, X[0], refs.T, self._u_refs(deltas).T)
        self._prepared = (key, g, a, gap, np.asarray(lbx).ravel(), np.asarray(ubx).ravel())
        return (time.perf_counter() - start) * 1e3

    def _prepare_direct(self, direct: HpipmOcpQP, refs: np.ndarray, deltas: np.ndarray) -> None:
        """The direct HPIPM solver's preparation: the stage data at the iterate, handed to
        HPIPM, which condenses the matrices (one C call)."""
        X, U = self._iterate()
        direct.prepare(X, U, deltas, refs, self._u_refs(deltas))

    def _inputs_key(self, refs: np.ndarray, deltas: np.ndarray) -> tuple:
        """What the QP data depend on besides x0 -- the iterate, ``refs`` and ``deltas`` --
        as their bytes (and shapes): equal keys mean the same inputs to the bit, so the
        same QP (one copy and one comparison per array, cheaper than ``array_equal``)."""
        X, U = self._iterate()
        return tuple((a.shape, a.tobytes()) for a in (X, U, refs, deltas))

    def _prepared_for(self, refs: np.ndarray, deltas: np.ndarray) -> tuple | None:
        """:meth:`prepare`'s data if it was made for the current iterate, ``refs`` and
        ``deltas`` (consumed), else None."""
        prepared, self._prepared = self._prepared, None
        if prepared is None:
            return None
        return prepared if prepared[0] == self._inputs_key(refs, deltas) else None

    def _assemble(
        self, x0: np.ndarray, refs: np.ndarray, deltas: np.ndarray, prepared: tuple | None
    ) -> tuple:
        """The QP data for CasADi's interfaces at the current iterate: ``prepared`` (from
        :meth:`prepare`, then only x0 is embedded) if given, else assembled."""
        X, U = self._iterate()
        if prepared is not None and len(prepared) > 1:
            _, g, a, gap, lbx, ubx = prepared
            lbx, ubx = lbx.copy(), ubx.copy()
            lbx[:NX] = ubx[:NX] = x0 - X[0]  # dx0: eq. (12) initial-state constraint
            return g, a, gap, lbx, ubx
        return self._prep(X.T, U.T, deltas.T, x0, refs.T, self._u_refs(deltas).T)

    def _qp_step(
        self, x0: np.ndarray, refs: np.ndarray, deltas: np.ndarray
    ) -> tuple[np.ndarray | None, str, int]:
        """One QP step as one vector in the order of ``w`` (None on failure), its status and
        QP iterations."""
        dX, dU, status, iters = self._step(x0, refs, deltas)
        if dX is None or dU is None:  # both or neither
            return None, status, iters
        dw = np.empty(self.nv)
        dw[self._ix] = dX
        dw[self._iu] = dU
        return dw, status, iters

    def _step(
        self, x0: np.ndarray, refs: np.ndarray, deltas: np.ndarray
    ) -> tuple[np.ndarray | None, np.ndarray | None, str, int]:
        """The QP step ``(dX (N+1, 8), dU (N, 4), status, iterations)`` at the iterate, from
        :meth:`prepare`'s data when they were made for it; dX is None on failure."""
        prepared = self._prepared_for(refs, deltas)
        self.used_preparation = prepared is not None
        failures: list[str] = []
        iters = 0
        solvers: tuple[ca.Function, ...]
        if self._direct is not None:
            foreign = 0.0
            if prepared is None:
                self._prepare_direct(self._direct, refs, deltas)
                foreign = self._direct.c_ms
            X, _ = self._iterate()
            dX, dU, code, iters = self._direct.feedback(x0 - X[0])
            self.foreign_feedback_ms = foreign + self._direct.c_ms
            if code == 0 and math.isfinite(dX.sum() + dU.sum()):
                return dX, dU, "ok", iters
            failures.append(f"hpipm: status {code}")
            prepared = None  # CasADi's fallbacks need their own assembly
            solvers = (self._osqp,)
        else:
            solvers = (self._qp, self._osqp) if self._qp is not self._osqp else (self._qp,)
        g, a, gap, lbx, ubx = self._assemble(x0, refs, deltas, prepared)
        for qp in solvers:
            try:
                sol = qp(h=self._H, g=g, a=a, lba=gap, uba=gap, lbx=lbx, ubx=ubx)
            except RuntimeError as exc:  # e.g. OSQP refusing the update of a diverged QP
                failures.append(f"{qp.name()}: raised {str(exc).splitlines()[-1].strip()}")
                continue
            stats = qp.stats()
            iters = int(stats.get("iter_count", 0))
            dw = np.asarray(sol["x"]).ravel()
            if stats.get("success", False) and math.isfinite(dw.sum()):
                status = "ok" if not failures else f"ok (osqp after {failures[0]})"
                return dw[self._ix], dw[self._iu], status, iters
            failures.append(f"{qp.name()}: {stats.get('return_status', 'failed')}")
        return None, None, "qp: " + "; ".join(failures), iters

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
        deltas = self._deltas(delta)
        X, U = self._init(x0, refs) if self.X is None else self._iterate()
        for _ in range(max_iter):
            dw, status, _ = self._qp_step(x0, refs, deltas)
            if dw is None:
                raise RuntimeError(f"QP failed while converging: {status}")
            X += dw[self._ix]
            U += dw[self._iu]
            if np.max(np.abs(dw)) < tol:
                break
        return U.copy()

    def reference_solve(
        self, x0: np.ndarray, refs: np.ndarray, delta: np.ndarray | None = None
    ) -> tuple[np.ndarray, dict]:
        """Solve the same OCP to convergence with IPOPT (exact Hessian). Returns the control
        sequence (N, 4) and IPOPT's stats."""
        N = self.N
        if self._nlp is None:
            w = ca.MX.sym("w", self.nv)
            p_x0 = ca.MX.sym("x0", NX)
            p_ref = ca.MX.sym("ref", NX, N + 1)
            p_d = ca.MX.sym("d", NU, N)
            p_uref = ca.MX.sym("uref", NU, N)
            Xs = [w[self._ix[k].tolist()] for k in range(N + 1)]
            Us = [w[self._iu[k].tolist()] for k in range(N)]
            g = [Xs[0] - p_x0]
            for k in range(N):
                g.append(self.f_d(Xs[k], Us[k], p_d[:, k]) - Xs[k + 1])  # eq. (12b)
            nlp = {
                "x": w,
                "p": ca.vertcat(p_x0, ca.vec(p_ref), ca.vec(p_d), ca.vec(p_uref)),
                # eq. (12a): the RTI's cost, the same function
                "f": self._cost(ca.horzcat(*Xs), ca.horzcat(*Us), p_ref, p_uref),
                "g": ca.vertcat(*g),
            }
            self._nlp = ca.nlpsol(
                "ref",
                "ipopt",
                nlp,
                {
                    "ipopt": {"print_level": 0, "tol": 1e-12, "acceptable_tol": 1e-12},
                    "print_time": False,
                },
            )
        x0 = np.asarray(x0, dtype=float)
        refs = np.array(refs, dtype=float)
        refs[:, _PSI] = self._unwrap_to(refs[:, _PSI], np.full(N + 1, x0[_PSI]))
        deltas = self._deltas(delta)
        lbx = np.full(self.nv, -np.inf)
        ubx = np.full(self.nv, np.inf)
        # eq. (12c)
        lbx[self._iu] = np.tile(self.u_low, (N, 1))
        ubx[self._iu] = np.tile(self.u_high, (N, 1))
        w0 = np.zeros(self.nv)
        w0[self._ix] = refs
        w0[self._iu] = self.u_ref
        p = np.concatenate([x0, refs.ravel(), deltas.ravel(), self._u_refs(deltas).ravel()])
        sol = self._nlp(x0=w0, p=p, lbx=lbx, ubx=ubx, lbg=0, ubg=0)
        w_opt = np.asarray(sol["x"]).ravel()
        return w_opt[self._iu], dict(self._nlp.stats())
