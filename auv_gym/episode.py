"""Where an episode of :class:`~auv_gym.env.BlueROV2Env` starts and why it ends (the env's
*Starting State* and *Episode End*)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["POOL_HALF_EXTENT", "episode_steps", "initial_state", "termination_reason"]

#: Half the pool's inner size (m, x and y; ``assets/pool.xml`` -- walls at 1.5 and 2.5 m, the
#: water from the surface z = 0 down to the floor at z = 4).
POOL_HALF_EXTENT = (1.5, 2.5)


def initial_state(
    state: Any, dofs: int, reference: np.ndarray, noise: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The initial pose and body velocity (6 each; NED, ZYX Euler angles, body rates):
    ``state`` (``options["state"]``: x8 ``[x, y, z, u, v, w, psi, r]``, or with ``dofs=6``
    also the 12-state ``[x, y, z, phi, theta, psi, u, v, w, p, q, r]``), else the reference
    state x8 at t = 0 plus uniform noise of ``+-noise`` on each component.

    Raises:
        ValueError: a ``state`` of another size, or not finite.
    """
    if state is not None:
        x0 = np.asarray(state, dtype=float)
        sizes = (8, 12) if dofs == 6 else (8,)
        if x0.ndim != 1 or x0.size not in sizes or not np.all(np.isfinite(x0)):
            raise ValueError(
                "options['state'] must be 8 finite numbers [x, y, z, u, v, w, psi, r]"
                + (" or 12 [x, y, z, phi, theta, psi, u, v, w, p, q, r]" if dofs == 6 else "")
            )
    else:
        x0 = reference
        if noise > 0:
            x0 = x0 + rng.uniform(-noise, noise, size=8)
    if x0.size == 12:
        return x0[:6], x0[6:]
    eta = np.array([x0[0], x0[1], x0[2], 0.0, 0.0, x0[6]])
    return eta, np.array([x0[3], x0[4], x0[5], 0.0, 0.0, x0[7]])


def episode_steps(control_period: float, duration: float) -> int:
    """The control steps of an episode: the first ``k`` with ``k T >= duration`` (s), by the
    float test that :meth:`~auv_gym.env.BlueROV2Env.step` truncates with."""
    dt, end = control_period, duration - 1e-9
    k = max(1, math.ceil(end / dt))
    while k > 1 and (k - 1) * dt >= end:
        k -= 1
    while k * dt < end:
        k += 1
    return k


def termination_reason(
    failure: str | None,
    state: list[float],
    position_error: float,
    max_position_error: float,
    pool: bool,
) -> str | None:
    """Why the episode must end after this step, or None: the plant's ``failure``, a state
    (x8, true) not finite, in the pool a vehicle out of the water, or a position error (m)
    above ``max_position_error``."""
    if failure is not None:
        return failure
    if not math.isfinite(position_error + state[6]):
        return "state not finite"
    if pool:  # a closed volume: the model holds only inside the water
        x, y, z = state[:3]
        if z < 0.0:
            return (
                f"left the water: depth {z:.3g} m above the surface (z = 0); the "
                "hydrodynamics assume a submerged hull"
            )
        if abs(x) > POOL_HALF_EXTENT[0] or abs(y) > POOL_HALF_EXTENT[1]:
            return (
                f"left the pool: x = {x:.3g} m, y = {y:.3g} m outside |x| <= "
                f"{POOL_HALF_EXTENT[0]:g}, |y| <= {POOL_HALF_EXTENT[1]:g} m"
            )
    if position_error > max_position_error:
        return (
            f"position error {position_error:.4g} m above max_position_error "
            f"{max_position_error:g} m"
        )
    return None
