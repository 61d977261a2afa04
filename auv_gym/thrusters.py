"""Thruster geometry of the BlueROV2 Heavy (8 x Blue Robotics T200) and the wrench bounds.

Thrusters 1-4 are horizontal, vectored at 45 degrees; 5-8 are vertical. Positions (body FRD,
metres from the CG) and thrust directions follow the Heavy model of von Benzon et al.,
J. Mar. Sci. Eng. 2022, 10, 1898 (after Wu, "6-DoF modelling and control of a remotely
operated vehicle", 2018). Per-thruster limits are the T200 bollard thrust at 16 V from the
Blue Robotics data sheet: 5.25 kgf forward (51.5 N) and 4.1 kgf reverse (40.2 N).

The allocation matrix ``B`` (6 x 8) maps thrusts ``f`` (N) to the body wrench
``tau = B f = [X, Y, Z, K, M, N]`` at the CG. The action space of the environment is the
4-DOF wrench ``[X, Y, Z, Mz]``; :func:`wrench_limits` gives, for each axis, the largest pure
wrench the thrusters can produce in both directions while holding every other axis
(roll and pitch included) at zero -- a linear program per axis and direction.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from scipy.optimize import linprog

__all__ = [
    "ALLOCATION",
    "MAX_FORWARD_THRUST",
    "MAX_REVERSE_THRUST",
    "THRUSTER_DIRECTIONS",
    "THRUSTER_POSITIONS",
    "allocate",
    "wrench_limits",
]

MAX_FORWARD_THRUST = 51.5  # N, T200 at 16 V
MAX_REVERSE_THRUST = 40.2  # N, T200 at 16 V

_S = np.sqrt(0.5)
THRUSTER_POSITIONS = np.array([
    [0.156, 0.111, 0.085],
    [0.156, -0.111, 0.085],
    [-0.156, 0.111, 0.085],
    [-0.156, -0.111, 0.085],
    [0.120, 0.218, 0.0],
    [0.120, -0.218, 0.0],
    [-0.120, 0.218, 0.0],
    [-0.120, -0.218, 0.0],
])  # m, body FRD
THRUSTER_DIRECTIONS = np.array([
    [_S, -_S, 0.0],
    [_S, _S, 0.0],
    [-_S, -_S, 0.0],
    [-_S, _S, 0.0],
    [0.0, 0.0, -1.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, -1.0],
])  # unit vectors of positive (forward) thrust, body FRD

#: Allocation matrix (6, 8): column i is ``[d_i, r_i x d_i]``.
ALLOCATION = np.vstack([
    THRUSTER_DIRECTIONS.T,
    np.cross(THRUSTER_POSITIONS, THRUSTER_DIRECTIONS).T,
])

_AXES_4DOF = (0, 1, 2, 5)  # X, Y, Z, N (= Mz) rows of the 6-D wrench


@cache
def _limits() -> tuple[np.ndarray, np.ndarray]:
    bounds = [(-MAX_REVERSE_THRUST, MAX_FORWARD_THRUST)] * ALLOCATION.shape[1]
    upper, lower = np.empty(4), np.empty(4)
    for k, axis in enumerate(_AXES_4DOF):
        others = [i for i in range(6) if i != axis]
        a_eq = ALLOCATION[others]
        for sign, out in ((1.0, upper), (-1.0, lower)):
            res = linprog(-sign * ALLOCATION[axis], A_eq=a_eq, b_eq=np.zeros(5), bounds=bounds,
                          method="highs")
            if not res.success:  # pragma: no cover - geometry is fixed
                raise RuntimeError(f"thruster LP failed on axis {axis}: {res.message}")
            out[k] = ALLOCATION[axis] @ res.x
    return lower, upper


def wrench_limits(symmetric: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis bounds ``(low, high)`` of the 4-DOF wrench ``[X, Y, Z, Mz]`` (N, N, N, Nm).

    With ``symmetric=True`` (the action space) each axis gets ``+-min(|low|, high)``. The box
    is per axis: demanding several maxima at once can exceed what the thrusters deliver.
    """
    lower, upper = _limits()
    if symmetric:
        half = np.minimum(-lower, upper)
        return -half, half.copy()
    return lower.copy(), upper.copy()


def allocate(wrench: np.ndarray) -> np.ndarray:
    """Minimum-norm thrusts (8,) in N for a 6-D body wrench (least squares, unclipped)."""
    return np.linalg.lstsq(ALLOCATION, np.asarray(wrench, dtype=float), rcond=None)[0]
