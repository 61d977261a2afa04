"""The reference solution of eq. (12): the same OCP (:class:`~controllers.mpc.ocp.OCP`, its
cost function and ``f_d``) solved to convergence by IPOPT with the exact Hessian, against
which the RTI's and acados' steps are checked (``tests/test_mpc.py``)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from controllers.mpc.config import NU, NX, PSI
from controllers.mpc.ocp import OCP

__all__ = ["IpoptReference"]


class IpoptReference:
    """IPOPT on ``ocp``, the NLP built once.

    Args:
        ocp: the problem.
    """

    def __init__(self, ocp: OCP) -> None:
        self.ocp = ocp
        N = ocp.N
        w = ca.MX.sym("w", ocp.nv)
        p_x0 = ca.MX.sym("x0", NX)
        p_ref = ca.MX.sym("ref", NX, N + 1)
        p_d = ca.MX.sym("d", NU, N)
        p_uref = ca.MX.sym("uref", NU, N)
        Xs = [w[ocp.ix[k].tolist()] for k in range(N + 1)]
        Us = [w[ocp.iu[k].tolist()] for k in range(N)]
        g = [Xs[0] - p_x0]
        for k in range(N):
            g.append(ocp.f_d(Xs[k], Us[k], p_d[:, k]) - Xs[k + 1])  # eq. (12b)
        nlp = {
            "x": w,
            "p": ca.vertcat(p_x0, ca.vec(p_ref), ca.vec(p_d), ca.vec(p_uref)),
            # eq. (12a): the RTI's cost, the same function
            "f": ocp.cost(ca.horzcat(*Xs), ca.horzcat(*Us), p_ref, p_uref),
            "g": ca.vertcat(*g),
        }
        self.nlp = ca.nlpsol(
            "ref",
            "ipopt",
            nlp,
            {
                "ipopt": {"print_level": 0, "tol": 1e-12, "acceptable_tol": 1e-12},
                "print_time": False,
            },
        )

    def solve(
        self, x0: np.ndarray, refs: np.ndarray, delta: np.ndarray | None = None
    ) -> tuple[np.ndarray, dict]:
        """The optimal control sequence (N, 4) from state ``x0`` (8,) with references
        ``refs`` (N+1, 8) and disturbance ``delta`` ((4,) or (N, 4)), and IPOPT's stats."""
        ocp, N = self.ocp, self.ocp.N
        x0 = np.asarray(x0, dtype=float)
        refs = np.array(refs, dtype=float)
        refs[:, PSI] = ocp.unwrap_to(refs[:, PSI], np.full(N + 1, x0[PSI]))
        deltas = ocp.deltas(delta)
        lbx = np.full(ocp.nv, -np.inf)
        ubx = np.full(ocp.nv, np.inf)
        # eq. (12c)
        lbx[ocp.iu] = np.tile(ocp.u_low, (N, 1))
        ubx[ocp.iu] = np.tile(ocp.u_high, (N, 1))
        w0 = np.zeros(ocp.nv)
        w0[ocp.ix] = refs
        w0[ocp.iu] = ocp.u_ref
        p = np.concatenate([x0, refs.ravel(), deltas.ravel(), ocp.u_refs(deltas).ravel()])
        sol = self.nlp(x0=w0, p=p, lbx=lbx, ubx=ubx, lbg=0, ubg=0)
        w_opt = np.asarray(sol["x"]).ravel()
        return w_opt[ocp.iu], dict(self.nlp.stats())
