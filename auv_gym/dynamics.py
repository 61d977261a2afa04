"""The paper's 4-DOF BlueROV2 model, eqs. (1)-(8), written once for numpy and CasADi.

State, eq. (10), ``x = [x, y, z, u, v, w, psi, r]``: NED position (m), body FRD velocity
(m/s), heading (rad) and yaw rate (rad/s). Control, eq. (11), ``u = [X, Y, Z, Mz]``: body
wrench (N, N, N, Nm) at the CG. ``Delta = [Delta_x, Delta_y, Delta_z, Delta_M]``: body-frame
disturbance wrench (N, N, N, Nm), the lumped effect of currents, tether and anything
unmodelled.

Deviation from the printed paper: eqs. (4)-(5) print the Coriolis terms as
``(m v + Y_vdot v) r`` and ``-(m u + X_udot u) r``, which inject energy (the model diverges
with Table I values). We use the energy-consistent Fossen form that the authors' code also
uses, surge ``+(m - Y_vdot) v r`` and sway ``-(m - X_udot) u r``; the yaw term of eq. (8) is as
printed. With no thrust, damping or buoyancy offset ``0.5 nu^T (M_RB + M_A) nu`` is conserved.

The same function :func:`rhs` builds both the numpy and the symbolic right-hand side, so the
plant-side disturbance measurement and the MPC model cannot drift apart.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from auv_gym.params import VehicleParams

__all__ = [
    "CONTROL_NAMES",
    "STATE_NAMES",
    "casadi_dynamics",
    "measured_delta",
    "rhs",
    "rk4",
    "state_derivative",
]

STATE_NAMES = ("x", "y", "z", "u", "v", "w", "psi", "r")  # eq. (10)
CONTROL_NAMES = ("X", "Y", "Z", "Mz")  # eq. (11)


def rhs(
    x: Any,
    u: Any,
    delta: Any,
    p: VehicleParams,
    *,
    sin: Callable = np.sin,
    cos: Callable = np.cos,
    abs_: Callable = np.abs,
) -> list:
    """Time derivative of the state, eqs. (1)-(8), as a list of 8 expressions.

    ``x``, ``u``, ``delta`` are indexable (numpy arrays -- a leading axis of size 8/4/4 with
    any trailing batch shape -- or CasADi vectors); the math functions select the backend.
    """
    psi, uu, vv, ww, r = x[6], x[3], x[4], x[5], x[7]
    c, s = cos(psi), sin(psi)
    m = p.m
    mu, mv, mw, mr = p.m - p.X_udot, p.m - p.Y_vdot, p.m - p.Z_wdot, p.Izz - p.N_rdot
    return [
        c * uu - s * vv,  # eq. (1)
        s * uu + c * vv,  # eq. (2)
        ww,  # eq. (3)
        # eq. (4), energy-consistent Coriolis (see the module docstring)
        (u[0] + (m - p.Y_vdot) * vv * r + (p.X_u + p.X_uc * abs_(uu)) * uu + delta[0]) / mu,
        # eq. (5), energy-consistent Coriolis (see the module docstring)
        (u[1] - (m - p.X_udot) * uu * r + (p.Y_v + p.Y_vc * abs_(vv)) * vv + delta[1]) / mv,
        # eq. (6): weight down (+z), buoyancy up
        (u[2] + (p.Z_w + p.Z_wc * abs_(ww)) * ww + p.weight - p.buoyancy + delta[2]) / mw,
        r,  # eq. (7)
        # eq. (8), as printed
        (
            u[3]
            - (m - p.Y_vdot) * uu * vv
            + (m - p.X_udot) * uu * vv
            + (p.N_r + p.N_rc * abs_(r)) * r
            + delta[3]
        )
        / mr,
    ]


def state_derivative(
    x: np.ndarray, u: np.ndarray, delta: np.ndarray | None, p: VehicleParams
) -> np.ndarray:
    """Numeric state derivative, eq. (9): ``x (8,)``, ``u (4,)``, ``delta (4,)`` or None -> (8,).

    Batches are supported with the component on the *first* axis (``x`` of shape (8, n)).
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    delta = np.zeros(4) if delta is None else np.asarray(delta, dtype=float)
    return np.array(rhs(x, u, delta, p))  # eq. (9)


def rk4(fun: Callable, x: Any, u: Any, delta: Any, dt: float) -> Any:
    """One classical Runge-Kutta-4 step of ``x' = fun(x, u, delta)`` with zero-order-hold
    ``u`` and ``delta``: the discretisation ``f_d`` of eq. (12b). Backend-agnostic."""
    # eq. (12b): x_{k+1} = f_d(x_k, u_k, Delta), classical RK4 of eq. (9)
    k1 = fun(x, u, delta)
    k2 = fun(x + 0.5 * dt * k1, u, delta)
    k3 = fun(x + 0.5 * dt * k2, u, delta)
    k4 = fun(x + dt * k3, u, delta)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def casadi_dynamics(p: VehicleParams, *, abs_eps: float = 1e-5) -> ca.Function:
    """Symbolic eq. (9) as ``casadi.Function('f', [x, u, Delta], [xdot])``.

    ``|.|`` is smoothed as ``sqrt(. ** 2 + abs_eps)`` (as the authors did) so the function is
    differentiable at zero velocity; ``abs_eps=0`` gives the exact (non-smooth) model.
    """
    x = ca.SX.sym("x", 8)
    u = ca.SX.sym("u", 4)
    delta = ca.SX.sym("Delta", 4)

    def smooth_abs(a: ca.SX) -> ca.SX:
        return ca.sqrt(a * a + abs_eps) if abs_eps > 0 else ca.fabs(a)

    xdot = ca.vertcat(*rhs(x, u, delta, p, sin=ca.sin, cos=ca.cos, abs_=smooth_abs))  # eq. (9)
    return ca.Function("f", [x, u, delta], [xdot], ["x", "u", "Delta"], ["xdot"])


def measured_delta(
    x: np.ndarray, nu_dot: np.ndarray, u: np.ndarray, p: VehicleParams
) -> np.ndarray:
    """Disturbance implied by a measured body acceleration: ``Delta = M (nu_dot - f(x, u, 0))``,
    i.e. eq. (9) solved for ``Delta`` (the target ``y`` of eq. (25)).

    Args:
        x: state (8,) of eq. (10).
        nu_dot: measured ``[u_dot, v_dot, w_dot, r_dot]`` (m/s^2, rad/s^2), body frame.
        u: applied wrench (4,) (N, Nm).

    Returns:
        ``Delta`` (4,) in N, N, N, Nm -- the target the disturbance learners regress.
    """
    nominal = state_derivative(x, u, None, p)[[3, 4, 5, 7]]
    # eq. (9) solved for Delta: eqs. (4)-(6) and (8) are linear in Delta (gain 1 / mass_4dof)
    return p.mass_4dof * (np.asarray(nu_dot, dtype=float) - nominal)
