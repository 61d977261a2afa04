"""Settings of the NMPC of eq. (12) (:class:`MPCConfig`) and the problem's sizes."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from auv_gym._validation import choice, finite_array, integer, positive
from controllers.blasfeo import check_choice as check_blasfeo
from controllers.hpipm_qp import ACADOS_MU0

__all__ = ["NU", "NX", "PSI", "MPCConfig"]

NX, NU = 8, 4  # sizes of the state x, eq. (10), and of the control u, eq. (11)
PSI = 6  # index of the heading in the state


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
            (``u_ref``, the authors' cost); see :mod:`controllers.mpc`.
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
