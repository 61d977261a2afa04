"""The RTI's QP back ends, one interface (:class:`QPBackend`) over three paths:

* :class:`DirectHpipm` -- HPIPM called directly (:mod:`controllers.hpipm_qp`) with partial
  condensing, the QP data and their condensing in a preparation phase, all in C;
* :class:`ConicQP` -- CasADi's ``conic`` interfaces, HPIPM in OCP form without condensing
  and/or OSQP (ADMM), all data through Python;
* the fallback: OSQP takes over a step whose HPIPM QP failed, before the RTI applies the
  shifted previous plan.

A back end solves the QP of one Gauss-Newton step of eq. (12) at the iterate ``(X, U)`` for
the step ``(dX, dU)``: :meth:`QPBackend.prepare` assembles it without the measured state
(the one place x0 enters is the initial-state bound), :meth:`QPBackend.step` embeds x0 and
solves. :func:`qp_backend` picks the back end for an :class:`~controllers.mpc.ocp.OCP`'s
``MPCConfig.qp_solver``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Protocol

import casadi as ca
import numpy as np

from auv_gym._build import build_shared, compiler
from controllers.hpipm_qp import HpipmOcpQP
from controllers.mpc.config import NU, NX
from controllers.mpc.ocp import OCP

__all__ = [
    "ConicQP",
    "DirectHpipm",
    "QPBackend",
    "QPPoint",
    "QPStep",
    "compiled",
    "conic",
    "qp_backend",
]

#: ``(dX (N+1, 8), dU (N, 4), status, QP iterations)`` -- dX and dU both None on failure;
#: status ``"ok"`` (or ``"ok (osqp after <failure>)"``) or the failures, ``"; "``-joined;
#: iterations None when no solver reported any (every one raised).
QPStep = tuple[np.ndarray | None, np.ndarray | None, str, int | None]


@dataclass(frozen=True)
class QPPoint:
    """What one RTI QP's data depend on besides the measured state: the iterate ``X``
    (N+1, 8), ``U`` (N, 4), the disturbance ``D`` (N, 4), the references ``refs`` (N+1, 8)
    and the control references ``urefs`` (N, 4), stage per row (body frame; N, Nm)."""

    X: np.ndarray
    U: np.ndarray
    D: np.ndarray
    refs: np.ndarray
    urefs: np.ndarray

    def stages(self) -> tuple[np.ndarray, ...]:
        """``(X, U, D, refs, urefs)``, in the order the data functions take them."""
        return self.X, self.U, self.D, self.refs, self.urefs


class QPBackend(Protocol):
    """What the RTI loop (:class:`~controllers.mpc.rti.NMPC`) needs of a QP back end."""

    label: str  # the QP path, for tables
    foreign_ms: float  # wall time (ms) inside foreign C calls in the last prepare/step

    def prepare(self, point: QPPoint) -> None:
        """Assemble the QP at ``point``, all but x0; kept for the next :meth:`step` with
        ``prepared=True``."""

    def step(self, x0: np.ndarray, point: QPPoint, prepared: bool) -> QPStep:
        """Embed the measured state ``x0`` (8,) and solve: the QP of :meth:`prepare` when
        ``prepared`` (its point equal to this one to the bit), else assembled here."""


def compiled(fun: ca.Function, tag: str) -> ca.Function:
    """C-compile ``fun`` (cached by content hash, :func:`auv_gym._build.build_shared`) and
    load it; fall back to ``fun`` itself (CasADi's virtual machine) with a warning when there
    is no compiler, the cache is not a private writable folder, or the build fails."""
    if compiler() is None:
        return fun
    generator = ca.CodeGenerator(f"{tag}.c", {"with_header": False})
    generator.add(fun)
    lib = build_shared(generator.dump(), tag, ("-O3",), fallback="CasADi's virtual machine")
    return fun if lib is None else ca.external(fun.name(), str(lib))


def conic(name: str, plugin: str, structure: dict[str, ca.Sparsity], options: dict) -> ca.Function:
    """``ca.conic(name, plugin, structure, options)``, a new one for every NMPC. Not shared,
    though building one is a third of an NMPC's set-up: CasADi's OSQP interface keeps OSQP's
    workspace in the Function, and with it the last solution (primal, dual, step size) that
    warm-starts the next solve, so a shared one would carry one run's QPs into the next
    run's (it did from 12f48af to 46833bc, where a sweep's numbers depended on the order of
    its runs; ``tests/test_mpc.py`` holds it)."""
    return ca.conic(name, plugin, structure, options)


def _sparse_qp_data(ocp: OCP) -> ca.Function:
    """The whole QP at the iterate in the order of ``w`` (linearisation mapped over the
    horizon, cost gradient, gaps, bounds): ``rti_prep(X, U, D, x0, ref, uref) -> (g, a, gap,
    lbx, ubx)``, CasADi's conic form (the Hessian is the constant ``OCP.H``)."""
    N, s = ocp.N, ocp.symbols()
    F, trip = ocp.stage.map(N)(s.X[:, :N], s.U, s.D)  # eq. (12b) with the estimated Delta_k
    a = ca.MX(ocp.a_sparsity, ca.vec(trip)[ocp.a_perm])
    gx, gu = ocp.cost_gradient(s)  # eq. (12a)
    g = ca.vertcat(ca.vec(ca.vertcat(gx[:, :N], gu)), gx[:, N])
    # eq. (12b): A_k dx_k + B_k du_k - dx_{k+1} = -(f_d - x_{k+1})
    gap = -ca.vec(F - s.X[:, 1:])
    inf = ca.DM.inf(NX, N)
    # eq. (12c): u_low <= u_k + du_k <= u_high
    lo = ca.vertcat(-inf, ca.repmat(ca.DM(ocp.u_low), 1, N) - s.U)
    hi = ca.vertcat(inf, ca.repmat(ca.DM(ocp.u_high), 1, N) - s.U)
    dx0 = s.x0 - s.X[:, 0]
    lbx = ca.vertcat(dx0, ca.vec(lo)[NX:], -ca.DM.inf(NX, 1))
    ubx = ca.vertcat(dx0, ca.vec(hi)[NX:], ca.DM.inf(NX, 1))
    return ca.Function("rti_prep", [s.X, s.U, s.D, s.x0, s.ref, s.uref], [g, a, gap, lbx, ubx])


def _stage_qp_data(ocp: OCP) -> ca.Function:
    """The same QP's data in HPIPM's stage layout: ``rti_prep_ocp(X, U, D, ref, uref) ->
    (A, B, b, gx, gu, du_low, du_high)``, each dense, stage after stage (the generated C code
    writes an output's structural nonzeros only)."""
    N, s = ocp.N, ocp.symbols()
    F, A, B = ocp.stage_ab.map(N)(s.X[:, :N], s.U, s.D)  # eq. (12b), A_k B_k side by side
    gx, gu = ocp.cost_gradient(s)  # eq. (12a)
    outputs = [
        ca.vec(A),  # column-major stage blocks, stage after stage
        ca.vec(B),
        ca.vec(F - s.X[:, 1:]),  # b_k: dx_{k+1} = A_k dx_k + B_k du_k + b_k
        ca.vec(gx),
        ca.vec(gu),
        ca.vec(ca.repmat(ca.DM(ocp.u_low), 1, N) - s.U),  # eq. (12c)
        ca.vec(ca.repmat(ca.DM(ocp.u_high), 1, N) - s.U),
    ]
    return ca.Function(
        "rti_prep_ocp", [s.X, s.U, s.D, s.ref, s.uref], [ca.densify(v) for v in outputs]
    )


class ConicQP:
    """The QP through CasADi's ``conic`` interfaces, tried in order (HPIPM then OSQP, or
    OSQP alone), on data assembled by one (C-compiled when possible) function.

    Args:
        ocp: the problem.
        assemble: the data function, :func:`_sparse_qp_data` (possibly compiled).
        conics: the interfaces, first choice first.
        label: the QP path, for tables.
    """

    foreign_ms = 0.0  # everything goes through CasADi

    def __init__(
        self, ocp: OCP, assemble: ca.Function, conics: tuple[ca.Function, ...], label: str
    ) -> None:
        self.ocp, self.assemble, self.conics, self.label = ocp, assemble, conics, label
        self._prepared: tuple | None = None

    def _assemble(self, x0: np.ndarray, point: QPPoint) -> tuple:
        X, U, D, refs, urefs = point.stages()
        return self.assemble(X.T, U.T, D.T, x0, refs.T, urefs.T)

    def prepare(self, point: QPPoint) -> None:
        g, a, gap, lbx, ubx = self._assemble(point.X[0], point)
        self._prepared = (g, a, gap, np.asarray(lbx).ravel(), np.asarray(ubx).ravel())

    def _data(self, x0: np.ndarray, point: QPPoint, prepared: bool) -> tuple:
        """The QP data: :meth:`prepare`'s with x0 embedded when ``prepared``, else
        assembled."""
        if prepared and self._prepared is not None:
            g, a, gap, lbx, ubx = self._prepared
            lbx, ubx = lbx.copy(), ubx.copy()
            lbx[:NX] = ubx[:NX] = x0 - point.X[0]  # dx0: eq. (12) initial-state constraint
            return g, a, gap, lbx, ubx
        return self._assemble(x0, point)

    def step(self, x0: np.ndarray, point: QPPoint, prepared: bool) -> QPStep:
        g, a, gap, lbx, ubx = self._data(x0, point, prepared)
        self._prepared = None
        failures: list[str] = []
        iters: int | None = None
        for qp in self.conics:
            try:
                sol = qp(h=self.ocp.H, g=g, a=a, lba=gap, uba=gap, lbx=lbx, ubx=ubx)
            except RuntimeError as exc:  # e.g. OSQP refusing the update of a diverged QP
                failures.append(f"{qp.name()}: raised {str(exc).splitlines()[-1].strip()}")
                continue
            stats = qp.stats()
            iters = int(stats.get("iter_count", 0))
            dw = np.asarray(sol["x"]).ravel()
            if stats.get("success", False) and math.isfinite(dw.sum()):
                status = "ok" if not failures else f"ok (osqp after {failures[0]})"
                return dw[self.ocp.ix], dw[self.ocp.iu], status, iters
            failures.append(f"{qp.name()}: {stats.get('return_status', 'failed')}")
        return None, None, "; ".join(failures), iters


class DirectHpipm:
    """HPIPM called directly on the QP in its stage layout (:mod:`controllers.hpipm_qp`),
    with ``fallback`` (CasADi's OSQP) taking over a step HPIPM fails.

    Args:
        ocp: the problem.
        hpipm: the wrapper's workspace, built on :attr:`data_function`.
        data_function: :func:`_stage_qp_data` of ``ocp``, evaluated by CasADi (tests).
        fallback: the back end of a failed step.
    """

    def __init__(
        self, ocp: OCP, hpipm: HpipmOcpQP, data_function: ca.Function, fallback: ConicQP
    ) -> None:
        self.ocp, self.hpipm, self.fallback = ocp, hpipm, fallback
        self.data_function = data_function
        cfg = ocp.config
        self.label = (
            f"hpipm (direct, N_cond={min(cfg.qp_cond_n, ocp.N)}"
            + ("" if cfg.blasfeo == "casadi" else f", BLASFEO {cfg.blasfeo}")
            + ")"
        )
        self.foreign_ms = 0.0

    @classmethod
    def create(cls, ocp: OCP, fallback: ConicQP) -> DirectHpipm | None:
        """The direct solver, or None with a warning when the wrapper cannot be built
        (CasADi's HPIPM interface then solves the same QP).

        Raises:
            RuntimeError: a BLASFEO other than casadi's asked for and no wrapper."""
        cfg, N = ocp.config, ocp.N
        data_function = _stage_qp_data(ocp)
        hpipm = HpipmOcpQP.create(
            data_function,
            N,
            NX,
            NU,
            np.concatenate([np.tile(ocp.Q, N), ocp.Q_T]),
            np.tile(ocp.R, N),
            cfg.qp_cond_n,
            cfg.hpipm_mode,
            cfg.hpipm_iter_max,
            cfg.hpipm_mu0,
            cfg.blasfeo,
        )
        if hpipm is None and cfg.blasfeo != "casadi":
            raise RuntimeError(
                f"MPCConfig.blasfeo={cfg.blasfeo!r} needs the direct HPIPM solver, which needs "
                "a C compiler and casadi's HPIPM files"
            )
        if hpipm is None:
            warnings.warn(
                "the direct HPIPM solver needs a C compiler and casadi's HPIPM files: "
                "using CasADi's HPIPM interface (qp_solver='hpipm_casadi')",
                RuntimeWarning,
                stacklevel=5,
            )
            return None
        return cls(ocp, hpipm, data_function, fallback)

    def prepare(self, point: QPPoint) -> None:
        self.hpipm.prepare(*point.stages())
        self.foreign_ms = self.hpipm.c_ms

    def step(self, x0: np.ndarray, point: QPPoint, prepared: bool) -> QPStep:
        foreign = 0.0
        if not prepared:
            self.hpipm.prepare(*point.stages())
            foreign = self.hpipm.c_ms
        dX, dU, code, iters = self.hpipm.feedback(x0 - point.X[0])
        self.foreign_ms = foreign + self.hpipm.c_ms
        if code == 0 and math.isfinite(dX.sum() + dU.sum()):
            return dX, dU, "ok", iters
        failure = f"hpipm: status {code}"
        dX2, dU2, status, iters2 = self.fallback.step(x0, point, prepared=False)
        iters = iters if iters2 is None else iters2
        if dX2 is not None:
            return dX2, dU2, f"ok (osqp after {failure})", iters
        return None, None, f"{failure}; {status}", iters


def qp_backend(ocp: OCP) -> tuple[QPBackend, bool]:
    """The back end for ``ocp.config.qp_solver`` and whether the QP data function runs as
    compiled C (``codegen`` asked for and a compiler found)."""
    cfg, N = ocp.config, ocp.N
    assemble = _sparse_qp_data(ocp)
    codegen_used = False
    if cfg.codegen:
        built = compiled(assemble, f"auv_gym_rti_N{N}")
        codegen_used = built is not assemble
        assemble = built
    structure = {"h": ocp.H.sparsity(), "a": ocp.a_sparsity}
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
    osqp_qp = conic(f"rti_qp_osqp_N{N}", "osqp", structure, osqp)
    if cfg.qp_solver == "osqp":
        return ConicQP(ocp, assemble, (osqp_qp,), "osqp"), codegen_used
    if cfg.qp_solver == "hpipm" and cfg.codegen:  # the direct solver is C, compiled
        fallback = ConicQP(ocp, assemble, (osqp_qp,), "osqp")
        direct = DirectHpipm.create(ocp, fallback)
        if direct is not None:
            return direct, codegen_used
    hpipm_qp = conic(f"rti_qp_{cfg.hpipm_mode}", "hpipm", structure, hpipm)
    return ConicQP(ocp, assemble, (hpipm_qp, osqp_qp), "hpipm_casadi"), codegen_used
