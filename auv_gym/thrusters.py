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

In 6-DOF the plant flies the vehicle through its thrusters, as the real one is flown:
the commanded wrench is allocated by the minimum-norm pseudo-inverse
(:data:`ALLOCATION_PINV`), each thrust is held inside its T200 limits, and the plant applies
``B f`` of the thrusts it gets. When a command asks for more than the thrusters give,
:func:`prioritise` keeps the attitude-hold moments first (scaled down only if they alone do
not fit) and scales the rest of the command uniformly into the headroom left, which keeps the
direction of the controller's wrench. ArduSub's vectored-6DOF mixer (ArduPilot,
``libraries/AP_Motors/AP_Motors6DOF.cpp``) also scales rather than clips, but per motor group
(vertical: roll, pitch, throttle; horizontal: yaw, forward, lateral); with the exact
allocation of this module the horizontal thrusters, 8.5 cm below the CG, take part in roll
and pitch, so the groups do not separate and we give attitude strict priority instead.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from scipy.optimize import linprog

__all__ = [
    "ALLOCATION",
    "ALLOCATION_PINV",
    "MAX_FORWARD_THRUST",
    "MAX_REVERSE_THRUST",
    "THRUSTER_DIRECTIONS",
    "THRUSTER_POSITIONS",
    "allocate",
    "mix",
    "prioritise",
    "wrench_limits",
]

MAX_FORWARD_THRUST = 51.5  # N, T200 at 16 V
MAX_REVERSE_THRUST = 40.2  # N, T200 at 16 V

_S = np.sqrt(0.5)
THRUSTER_POSITIONS = np.array(
    [
        [0.156, 0.111, 0.085],
        [0.156, -0.111, 0.085],
        [-0.156, 0.111, 0.085],
        [-0.156, -0.111, 0.085],
        [0.120, 0.218, 0.0],
        [0.120, -0.218, 0.0],
        [-0.120, 0.218, 0.0],
        [-0.120, -0.218, 0.0],
    ]
)  # m, body FRD
THRUSTER_DIRECTIONS = np.array(
    [
        [_S, -_S, 0.0],
        [_S, _S, 0.0],
        [-_S, -_S, 0.0],
        [-_S, _S, 0.0],
        [0.0, 0.0, -1.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ]
)  # unit vectors of positive (forward) thrust, body FRD

#: Allocation matrix (6, 8) -- column i is ``[d_i, r_i x d_i]``.
ALLOCATION = np.vstack(
    [
        THRUSTER_DIRECTIONS.T,
        np.cross(THRUSTER_POSITIONS, THRUSTER_DIRECTIONS).T,
    ]
)

#: Minimum-norm allocation (8, 6) -- ``f = ALLOCATION_PINV tau``; ``ALLOCATION`` has full row
#: rank, so ``ALLOCATION @ ALLOCATION_PINV`` is the identity (to ~1e-14).
ALLOCATION_PINV = np.linalg.pinv(ALLOCATION)

_AXES_4DOF = (0, 1, 2, 5)  # X, Y, Z, N (= Mz) rows of the 6-D wrench


@cache
def _limits() -> tuple[np.ndarray, np.ndarray]:
    bounds = [(-MAX_REVERSE_THRUST, MAX_FORWARD_THRUST)] * ALLOCATION.shape[1]
    upper, lower = np.empty(4), np.empty(4)
    for k, axis in enumerate(_AXES_4DOF):
        others = [i for i in range(6) if i != axis]
        a_eq = ALLOCATION[others]
        for sign, out in ((1.0, upper), (-1.0, lower)):
            res = linprog(
                -sign * ALLOCATION[axis], A_eq=a_eq, b_eq=np.zeros(5), bounds=bounds, method="highs"
            )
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


def _largest_scale(base: list[float], step: list[float], lo: float, hi: float) -> float:
    """Largest ``s`` in [0, 1] with ``lo <= base_i + s step_i <= hi`` for every i (``base``
    inside the limits)."""
    s = 1.0
    for b, d in zip(base, step, strict=True):
        if d > 0.0 and b + d > hi:
            s = min(s, (hi - b) / d)
        elif d < 0.0 and b + d < lo:
            s = min(s, (lo - b) / d)
    return max(s, 0.0)


def prioritise(
    first: list[float],
    rest: list[float],
    lo: float = -MAX_REVERSE_THRUST,
    hi: float = MAX_FORWARD_THRUST,
) -> tuple[list[float], float, float]:
    """Thrusts (N) for ``first + rest`` held inside ``[lo, hi]``, ``first`` with priority.

    Args:
        first: thrusts (8,) of the priority part (the attitude-hold moments).
        rest: thrusts (8,) of the rest of the command (the controller's wrench).
        lo, hi: per-thruster limits (N): reverse (negative) and forward bollard thrust.

    Returns:
        ``(f, s_first, s_rest)``: ``f = s_first first + s_rest rest`` with the largest
        ``s_first`` in [0, 1] for which ``s_first first`` fits alone, then the largest
        ``s_rest`` in [0, 1] that fits beside it.
    """
    zeros = [0.0] * len(first)
    s_first = _largest_scale(zeros, first, lo, hi)
    base = [s_first * f for f in first]
    s_rest = _largest_scale(base, rest, lo, hi)
    return [b + s_rest * r for b, r in zip(base, rest, strict=True)], s_first, s_rest


def mix(
    command: np.ndarray, attitude: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Allocate a 6-D body wrench to saturated thrusts (numpy front end of the plant's mixer).

    Args:
        command: the controller's wrench ``[X, Y, Z, K, M, N]`` (N, Nm) about the CG.
        attitude: the attitude-hold wrench (same layout, usually only K and M), with priority.

    Returns:
        ``(f, tau, saturated)``: thrusts (8,) in N within the T200 limits, the wrench
        ``tau = B f`` they produce (6,), and whether any limit was reached.
    """
    rest = (ALLOCATION_PINV @ np.asarray(command, dtype=float)).tolist()
    first = (
        ALLOCATION_PINV @ (np.zeros(6) if attitude is None else np.asarray(attitude, dtype=float))
    ).tolist()
    f_list, s_first, s_rest = prioritise(first, rest)
    f = np.array(f_list)
    return f, ALLOCATION @ f, bool(s_first < 1.0 or s_rest < 1.0)
