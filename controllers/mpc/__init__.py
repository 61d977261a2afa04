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

The package, in acados' split of problem and solver:

* :mod:`controllers.mpc.config` -- :class:`MPCConfig`, the settings (validated);
* :mod:`controllers.mpc.ocp` -- :class:`~controllers.mpc.ocp.OCP`, the problem: model,
  dimensions, cost and constraints (acados' ``AcadosOcp``);
* :mod:`controllers.mpc.qp` -- the QP back ends behind one interface: HPIPM called directly,
  CasADi's HPIPM and OSQP, OSQP as the fallback;
* :mod:`controllers.mpc.rti` -- :class:`NMPC`, the RTI loop over one back end (acados'
  ``AcadosOcpSolver``), with the preparation / feedback split;
* :mod:`controllers.mpc.ipopt` -- the same OCP solved to convergence by IPOPT
  (:meth:`NMPC.reference_solve`).
"""

from controllers.mpc.config import NU, NX, MPCConfig
from controllers.mpc.ocp import OCP
from controllers.mpc.rti import NMPC, RTISolver, SolveResult

__all__ = ["NMPC", "NU", "NX", "OCP", "MPCConfig", "RTISolver", "SolveResult"]
