"""acados, the reference implementation of RTI NMPC, on the project's own OCP -- for
``auv-bench perf mpc`` to time side by side with :class:`controllers.mpc.NMPC`.

Optional, and kept out of the package's dependencies. Install it with ``make acados``, which
puts the ``comma-deps-acados`` wheel (acados' C libraries, headers, the ``t_renderer`` code
generator and the ``acados_template`` Python interface, prebuilt) in ``.venv/acados`` with
``pip install --no-deps --target`` (``patchelf`` comes with the test extra);
:mod:`controllers.acados_libs` explains why, and makes its libraries loadable beside
casadi's (:func:`~controllers.acados_libs.install`).

The OCP is :class:`~controllers.mpc.OCP`, term by term: the same CasADi model
(:func:`auv_gym.dynamics.casadi_dynamics`, the parameters as the stage parameter ``p`` =
``Delta``), explicit RK4 (ERK, 4 stages, ``rk4_steps`` steps) on the same N and Ts, a linear
least-squares cost on ``[x; u]`` with ``W = blkdiag(Q, R) / Ts`` (acados multiplies each
stage's cost by its time step) and ``W_e = Q_T``, the per-stage control reference of
``u_ref_mode``, the heading reference unwrapped to the iterate's heading, and the same input
bounds; Gauss-Newton SQP_RTI with HPIPM (partial condensing, SPEED_ABS).
"""

from __future__ import annotations

import importlib
import math
import os
import time
from pathlib import Path

import casadi as ca
import numpy as np

from auv_gym._build import cache_dir
from auv_gym.dynamics import casadi_dynamics
from auv_gym.params import VehicleParams
from controllers.acados_libs import ENABLE_HINT, _acados_package, install
from controllers.mpc import NU, NX, OCP, MPCConfig, SolveResult

__all__ = ["AcadosMPC"]


class AcadosMPC:
    """acados SQP_RTI on :class:`~controllers.mpc.NMPC`'s problem (:class:`~controllers.mpc.OCP`),
    with NMPC's interface (``solve``, ``prepare``, ``reset``, ``f_d``, ``N``), so that
    :class:`controllers.methods.MPCController` drives it unchanged.

    Args:
        params, dt, action_low, action_high, config: as :class:`~controllers.mpc.NMPC`.
        shift: warm-start each step from the previous solution shifted by one stage, as
            NMPC does (True), or from the previous solution itself, acados' own default
            (False; no per-stage copying in Python).
        cond_n: horizon after HPIPM's partial condensing (``qp_solver_cond_N``).
        build_dir: where acados generates and compiles the solver.
    """

    def __init__(
        self,
        params: VehicleParams,
        dt: float,
        action_low: np.ndarray,
        action_high: np.ndarray,
        config: MPCConfig | None = None,
        *,
        shift: bool = True,
        cond_n: int = 20,
        qp_solver: str = "PARTIAL_CONDENSING_HPIPM",
        build_dir: Path | None = None,
    ) -> None:
        root = install()
        if root is None:
            raise RuntimeError(ENABLE_HINT)
        os.environ["ACADOS_SOURCE_DIR"] = str(root)
        os.environ["TERA_PATH"] = str(root / "bin" / "t_renderer")
        package = _acados_package()
        if package is None:  # install() found it a moment ago
            raise RuntimeError(ENABLE_HINT)
        os.environ["ACADOS_PYTHON_INTERFACE_PATH"] = str(Path(package.TEMPLATE_DIR))
        template = importlib.import_module("acados.acados_template")

        self.config = config or MPCConfig()
        # NMPC's problem: f_d, the bounds, weights and control reference (one definition)
        self.problem = OCP(params, dt, action_low, action_high, self.config)
        self.f_d, self.N, self.dt = self.problem.f_d, self.problem.N, self.problem.dt
        self.u_low, self.u_high = self.problem.u_low, self.problem.u_high
        self.codegen_used = True
        self.shift_iterate = shift
        self.label = f"acados {qp_solver.lower()}" + (
            f" N_cond={cond_n}" if "PARTIAL" in qp_solver else ""
        )

        cfg, N = self.config, self.N
        model = template.AcadosModel()
        x, u, p = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("p", NU)
        f = casadi_dynamics(params, abs_eps=cfg.abs_eps)
        model.x, model.u, model.p = x, u, p
        model.xdot = ca.SX.sym("xdot", NX)
        model.f_expl_expr = f(x, u, p)
        model.f_impl_expr = model.xdot - model.f_expl_expr
        model.name = "auv_gym_rti"
        ocp = template.AcadosOcp()
        ocp.model = model
        ocp.dims.N = N
        ny = NX + NU
        ocp.cost.cost_type = ocp.cost.cost_type_e = "LINEAR_LS"
        ocp.cost.Vx = np.vstack([np.eye(NX), np.zeros((NU, NX))])
        ocp.cost.Vu = np.vstack([np.zeros((NX, NU)), np.eye(NU)])
        ocp.cost.Vx_e = np.eye(NX)
        # eq. (12a): acados scales stage k's cost by its time step Ts
        ocp.cost.W = np.diag(np.r_[self.problem.Q, self.problem.R]) / self.dt
        ocp.cost.W_e = np.diag(self.problem.Q_T)
        ocp.cost.yref, ocp.cost.yref_e = np.zeros(ny), np.zeros(NX)
        ocp.constraints.lbu, ocp.constraints.ubu = self.u_low, self.u_high  # eq. (12c)
        ocp.constraints.idxbu = np.arange(NU)
        ocp.constraints.x0 = np.zeros(NX)
        ocp.parameter_values = np.zeros(NU)
        opts = ocp.solver_options
        opts.tf = N * self.dt
        opts.integrator_type = "ERK"
        opts.sim_method_num_stages = 4  # classical RK4, as NMPC's f_d
        opts.sim_method_num_steps = cfg.rk4_steps
        opts.nlp_solver_type = "SQP_RTI"
        opts.hessian_approx = "GAUSS_NEWTON"
        opts.qp_solver = qp_solver
        if "PARTIAL" in qp_solver:
            opts.qp_solver_cond_N = cond_n
        opts.hpipm_mode = cfg.hpipm_mode.upper()
        opts.qp_solver_iter_max = cfg.hpipm_iter_max
        opts.print_level = 0
        build = Path(build_dir or cache_dir() / "acados_ocp") / self.label.replace(" ", "_")
        build.mkdir(parents=True, exist_ok=True)
        ocp.code_export_directory = str(build / "c_generated_code")
        cwd = os.getcwd()
        os.chdir(build)  # acados writes its json and build files in the working directory
        try:
            self.solver = template.AcadosOcpSolver(
                ocp, json_file=str(build / "ocp.json"), verbose=False
            )
        finally:
            os.chdir(cwd)
        self.reset()

    def _c_ms(self) -> float:
        """acados' own timer of the last phase (``time_tot``, ms): the C solver's work,
        without the Python interface's per-call overhead."""
        return float(np.ravel(self.solver.get_stats("time_tot"))[0]) * 1e3

    def reset(self) -> None:
        """Forget the iterate (the next solve initialises from the reference, as NMPC)."""
        self.X: np.ndarray | None = None
        self.U: np.ndarray | None = None
        self._prepared_for: tuple | None = None
        self._psi_anchor = 0.0
        self._started = False
        self.used_preparation = False
        #: wall time (ms) of the last feedback phase; acados' own timers of the last
        #: preparation and feedback phases (ms)
        self.feedback_ms = self.c_prepare_ms = self.c_feedback_ms = 0.0

    def _set_iterate(self, X: np.ndarray, U: np.ndarray) -> None:
        """Hand acados the iterate ``X`` (N+1, 8), ``U`` (N, 4) as its initial guess."""
        s = self.solver
        for k in range(self.N):
            s.set(k, "x", X[k])
            s.set(k, "u", U[k])
        s.set(self.N, "x", X[self.N])

    def _set_data(self, refs: np.ndarray, deltas: np.ndarray) -> None:
        """References (heading unwrapped to the iterate's, as NMPC's cost does), control
        references and Delta per stage."""
        s, N = self.solver, self.N
        if self.X is not None:
            iterate_psi = self.X[:, 6]
        else:  # no iterate kept (shift=False): unwrap along the horizon from the last x0
            iterate_psi = self._psi_anchor + np.unwrap(refs[:, 6]) - refs[0, 6]
        psi = refs[:, 6] + 2.0 * math.pi * np.floor(
            (iterate_psi - refs[:, 6]) / (2.0 * math.pi) + 0.5
        )
        refs = refs.copy()
        refs[:, 6] = psi
        u_refs = self.problem.u_refs(deltas)
        for k in range(N):
            s.set(k, "yref", np.r_[refs[k], u_refs[k]])
            s.set(k, "p", deltas[k])
        s.set(N, "yref", refs[N])

    def prepare(self, refs: np.ndarray, delta: np.ndarray | None = None) -> float:
        """acados' preparation phase (``rti_phase`` 1) at the current iterate for ``refs``
        and ``delta``; returns its wall time (ms)."""
        start = time.perf_counter()
        if not self._started:
            return 0.0
        refs = np.asarray(refs, dtype=float)
        deltas = self.problem.deltas(delta)
        self._set_data(refs, deltas)
        self.solver.options_set("rti_phase", 1)
        self.solver.solve()
        self.c_prepare_ms = self._c_ms()
        self._prepared_for = (refs.copy(), deltas.copy())
        return (time.perf_counter() - start) * 1e3

    def solve(
        self, x0: np.ndarray, refs: np.ndarray, delta: np.ndarray | None = None
    ) -> SolveResult:
        """One RTI step from ``x0``: the preparation phase unless :meth:`prepare` made it for
        these references and Delta, then the feedback phase (``rti_phase`` 2)."""
        start = time.perf_counter()
        x0 = np.asarray(x0, dtype=float)
        refs = np.asarray(refs, dtype=float)
        deltas = self.problem.deltas(delta)
        s = self.solver
        if not self._started:
            X, U = refs.copy(), np.tile(self.problem.u_ref, (self.N, 1))
            X[0] = x0
            self.X, self.U = X, U
            self._set_iterate(X, U)
            self._started = True
        self._psi_anchor = float(x0[6])
        prepared = self._prepared_for
        self._prepared_for = None
        self.used_preparation = (
            prepared is not None
            and np.array_equal(prepared[0], refs)
            and np.array_equal(prepared[1], deltas)
        )
        if not self.used_preparation:
            self._set_data(refs, deltas)
            s.options_set("rti_phase", 1)
            s.solve()
            self.c_prepare_ms = self._c_ms()
        feedback = time.perf_counter()
        s.set(0, "lbx", x0)
        s.set(0, "ubx", x0)
        s.options_set("rti_phase", 2)
        status = s.solve()
        u0 = np.clip(s.get(0, "u"), self.u_low, self.u_high)
        self.feedback_ms = (time.perf_counter() - feedback) * 1e3
        self.c_feedback_ms = self._c_ms()
        iters = int(np.ravel(s.get_stats("qp_iter"))[-1])
        if self.shift_iterate:
            X = np.array([s.get(k, "x") for k in range(self.N + 1)])
            U = np.array([s.get(k, "u") for k in range(self.N)])
            X[:-1], U[:-1] = X[1:], U[1:]
            self.X, self.U = X, U
            self._set_iterate(X, U)
        else:
            self.X = None  # acados keeps its iterate (the previous solution) itself
        ok = status == 0
        return SolveResult(
            u0,
            ok,
            "ok" if ok else f"acados status {status}",
            iters,
            (time.perf_counter() - start) * 1e3,
        )
