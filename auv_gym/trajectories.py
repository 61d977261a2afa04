"""Reference trajectories for the BlueROV2 tracking task.

Frames and units
----------------
* World frame: NED -- x north, y east, z down, all positions in metres.
* Body frame: FRD -- u forward, v right (starboard), w down, velocities in m/s.
* Heading ``psi`` (rad) is the rotation about the world z axis (down), so
  ``psi = 0`` faces north and ``psi = pi/2`` faces east; yaw rate ``r`` in rad/s.
* Time ``t`` is in seconds from the start of the trajectory.

Every trajectory produces the 8-dimensional reference state of the paper (eq. (10))::

    [x, y, z, u, v, w, psi, r]

Roll and pitch of the reference are zero, so the body velocities are the world
velocity rotated by ``-psi`` about z::

    u =  cos(psi) xdot + sin(psi) ydot
    v = -sin(psi) xdot + cos(psi) ydot
    w =  zdot

Heading modes
-------------
``heading="constant"``
    ``psi = psi0`` for all t and ``r = 0``.
``heading="tangent"``
    ``psi`` points along the horizontal velocity, ``psi = atan2(ydot, xdot)``, and
    ``r = (xdot yddot - ydot xddot) / (xdot^2 + ydot^2)``.  The heading is returned
    *continuous in t* (not wrapped) for every t, computed pointwise without any
    time grid: each trajectory supplies an analytic "branch centre" ``c(t)`` that is
    never opposite to the tangent direction, and the heading is taken as
    ``c(t) + wrap(atan2(ydot, xdot) - c(t))`` with ``wrap`` onto ``(-pi, pi]``.
    For the circle and helix ``c(t) = omega t + pi/2`` (the exact heading, so psi
    grows without bound, one 2 pi per lap); for the lemniscate ``c = pi/2`` (the
    figure-eight has zero net winding and its heading never points south), so psi
    stays in ``(-pi/2, 3 pi/2)``.  Where the horizontal speed is below ``1e-9`` m/s
    (e.g. :class:`Hover`) the tangent is undefined; there ``psi = psi0`` and
    ``r = 0``.  Consumers comparing headings should still wrap the heading *error*.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from auv_gym._validation import choice, finite_array, integer
from auv_gym._validation import finite as _finite
from auv_gym._validation import positive as _positive
from auv_gym.registry import Registry

__all__ = [
    "BUILTIN_TRAJECTORIES",
    "HEADING_MODES",
    "TRAJECTORIES",
    "Circle",
    "Helix",
    "Hover",
    "Lemniscate",
    "Trajectory",
    "make_trajectory",
    "register_trajectory",
    "unregister_trajectory",
]

#: Valid values of the ``heading`` keyword.
HEADING_MODES: tuple[str, ...] = ("constant", "tangent")

#: Horizontal speed (m/s) below which the tangent heading is treated as undefined.
_MIN_SPEED = 1e-9

_TWO_PI = 2.0 * math.pi


def _vector(name: str, value: Sequence[float], size: int) -> np.ndarray:
    """Return ``value`` as a finite float array of shape (size,), else ValueError."""
    return finite_array(name, value, (size,))


def _empty3(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration buffers (n, 3), zero-initialised."""
    buf = np.zeros((3, n, 3))
    return buf[0], buf[1], buf[2]


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Wrap angles (rad) onto (-pi, pi]."""
    wrapped = np.mod(angle + math.pi, _TWO_PI) - math.pi
    return np.where(wrapped == -math.pi, math.pi, wrapped)


class Trajectory(ABC):
    """Abstract reference trajectory in the NED world frame.

    Subclasses implement :meth:`position_derivatives` (analytic world-frame
    position, velocity and acceleration, m, m/s, m/s^2) and, for a continuous
    tangent heading, :meth:`_heading_centre`.  The base class turns these into the
    8-state reference ``[x, y, z, u, v, w, psi, r]`` (m, m/s body FRD, rad, rad/s).

    Attributes:
        duration: nominal episode length in seconds.  The reference is defined for
            any finite t (periodic paths simply keep going).
        heading: ``"constant"`` or ``"tangent"`` (see the module docstring).
        psi0: constant heading (rad); also the fallback heading where the
            horizontal speed is zero in tangent mode.
    """

    duration: float

    def __init__(self, *, heading: str = "constant", psi0: float = 0.0) -> None:
        choice("heading", heading, HEADING_MODES)
        self.heading: str = heading
        self.psi0: float = _finite("psi0", psi0)

    # ------------------------------------------------------------------ abstract
    @abstractmethod
    def position_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Analytic world-frame (NED) position, velocity and acceleration.

        Args:
            t: 1-D array of times (s).

        Returns:
            ``(pos, vel, acc)``, each of shape ``(len(t), 3)`` in m, m/s, m/s^2.
        """

    def _heading_centre(self, t: np.ndarray) -> np.ndarray:
        """Branch centre (rad) for the continuous tangent heading at times ``t``.

        Must be continuous in t and never point opposite to the horizontal
        velocity.  The default (zero) yields the heading wrapped onto (-pi, pi];
        subclasses override it to make the heading continuous.
        """
        return np.zeros_like(t)

    # ------------------------------------------------------------------ public
    def reference(self, t: float | np.ndarray) -> np.ndarray:
        """Reference state ``[x, y, z, u, v, w, psi, r]`` at time(s) ``t`` (s).

        Args:
            t: scalar time or array of times in seconds (finite).

        Returns:
            Array of shape ``(8,)`` for scalar ``t``, else ``(n, 8)`` for ``n`` times.
            Position in NED metres, ``u, v, w`` in body FRD m/s, ``psi`` in rad,
            ``r`` in rad/s.
        """
        t_arr = np.asarray(t, dtype=float)
        scalar = t_arr.ndim == 0
        t_flat = np.atleast_1d(t_arr).reshape(-1)
        if not np.isfinite(t_flat).all():
            raise ValueError("t must be finite")
        pos, vel, acc = self.position_derivatives(t_flat)
        xd, yd = vel[:, 0], vel[:, 1]

        out = np.empty((t_flat.size, 8))
        out[:, 0:3] = pos
        out[:, 5] = vel[:, 2]
        if self.heading == "constant":
            psi: np.ndarray | float = self.psi0
            r: np.ndarray | float = 0.0
            c, s = math.cos(self.psi0), math.sin(self.psi0)
        else:
            xdd, ydd = acc[:, 0], acc[:, 1]
            speed2 = xd * xd + yd * yd
            moving = speed2 > _MIN_SPEED**2
            centre = self._heading_centre(t_flat)
            tangent = centre + _wrap(np.arctan2(yd, xd) - centre)
            psi = np.where(moving, tangent, self.psi0)
            safe = np.where(moving, speed2, 1.0)
            r = np.where(moving, (xd * ydd - yd * xdd) / safe, 0.0)
            c, s = np.cos(psi), np.sin(psi)
        out[:, 3] = c * xd + s * yd
        out[:, 4] = -s * xd + c * yd
        out[:, 6] = psi
        out[:, 7] = r
        return out[0] if scalar else out

    def preview(self, t: float, N: int, dt: float) -> np.ndarray:
        """Reference over an MPC horizon: states at ``t + k dt`` for ``k = 0..N``.

        Args:
            t: start time (s), finite.
            N: horizon length (number of steps), integer >= 1.
            dt: step (s), finite and > 0.

        Returns:
            Array of shape ``(N + 1, 8)``.
        """
        t0 = _finite("t", t)
        N = integer("N", N, 1)
        step = _positive("dt", dt)
        times = t0 + step * np.arange(int(N) + 1, dtype=float)
        return self.reference(times)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(duration={self.duration:g}, heading={self.heading!r}, "
            f"psi0={self.psi0:g})"
        )


class Lemniscate(Trajectory):
    """Figure-eight used by the authors (``bluerov2_trajectory`` type 3), NED frame.

    ``x = cx + a cos(th)``, ``y = b sin(2 th)``, ``z = depth`` (m) with
    ``th = omega t`` (rad, omega in rad/s).  Defaults give x in [-3, 0] m,
    y in [-0.75, 0.75] m, starting at the origin, period ``2 pi / omega`` = 41.89 s,
    and ``duration = cycles * period``.
    """

    def __init__(
        self,
        *,
        a: float = 1.5,
        b: float = 0.75,
        cx: float = -1.5,
        omega: float = 0.15,
        depth: float = 0.0,
        cycles: float = 2,
        heading: str = "constant",
        psi0: float = 0.0,
    ) -> None:
        super().__init__(heading=heading, psi0=psi0)
        self.a = _positive("a", a)
        self.b = _positive("b", b)
        self.cx = _finite("cx", cx)
        self.omega = _positive("omega", omega)
        self.depth = _finite("depth", depth)
        self.cycles = _positive("cycles", cycles)
        self.period: float = _TWO_PI / self.omega
        self.duration = self.cycles * self.period

    def position_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float).reshape(-1)
        w, a, b = self.omega, self.a, self.b
        th = w * t
        c1, s1 = np.cos(th), np.sin(th)
        c2, s2 = np.cos(2.0 * th), np.sin(2.0 * th)
        pos, vel, acc = _empty3(t.size)
        pos[:, 0] = self.cx + a * c1
        pos[:, 1] = b * s2
        pos[:, 2] = self.depth
        vel[:, 0] = -a * w * s1
        vel[:, 1] = 2.0 * b * w * c2
        acc[:, 0] = -a * w * w * c1
        acc[:, 1] = -4.0 * b * w * w * s2
        return pos, vel, acc

    def _heading_centre(self, t: np.ndarray) -> np.ndarray:
        # xdot = 0 only at th = k pi, where ydot = 2 b omega > 0: the tangent never
        # points south (-pi/2), so centring the branch on +pi/2 is continuous.
        return np.full_like(t, 0.5 * math.pi)


class Circle(Trajectory):
    """Horizontal circle, counter-clockwise seen from above in NED (north -> east).

    ``x = cx + R cos(omega t)``, ``y = cy + R sin(omega t)``, ``z = depth`` (m),
    ``R = diameter / 2``; starts at angle 0, i.e. at ``(cx + R, cy)``.  Defaults: 1 m
    diameter, ``omega = 0.25`` rad/s (period 25.13 s), ``duration = cycles * period``.
    ``direction = -1`` flies it the other way round (angle ``start_angle - omega t``), and
    ``start_angle`` (rad) sets where it starts: the real pool runs start at ``pi`` and go
    ``-1`` (their angle decreases in the logged x-y frame).
    """

    def __init__(
        self,
        *,
        diameter: float = 1.0,
        omega: float = 0.25,
        centre: Sequence[float] = (0.0, 0.0),
        depth: float = 0.0,
        cycles: float = 2,
        heading: str = "constant",
        psi0: float = 0.0,
        direction: int = 1,
        start_angle: float = 0.0,
    ) -> None:
        super().__init__(heading=heading, psi0=psi0)
        if direction not in (1, -1) or isinstance(direction, bool):
            raise ValueError(f"direction must be 1 or -1, got {direction!r}")
        self.direction = int(direction)
        self.start_angle = _finite("start_angle", start_angle)
        self.diameter = _positive("diameter", diameter)
        self.radius: float = 0.5 * self.diameter
        self.omega = _positive("omega", omega)
        self.centre = _vector("centre", centre, 2)
        self.depth = _finite("depth", depth)
        self.cycles = _positive("cycles", cycles)
        self.period: float = _TWO_PI / self.omega
        self.duration = self.cycles * self.period

    def _vertical(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Down position, velocity, acceleration (m, m/s, m/s^2)."""
        return np.full_like(t, self.depth), np.zeros_like(t), np.zeros_like(t)

    def position_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float).reshape(-1)
        w, rad = self.direction * self.omega, self.radius
        th = self.start_angle + w * t
        c, s = np.cos(th), np.sin(th)
        pos, vel, acc = _empty3(t.size)
        pos[:, 0] = self.centre[0] + rad * c
        pos[:, 1] = self.centre[1] + rad * s
        vel[:, 0] = -rad * w * s
        vel[:, 1] = rad * w * c
        acc[:, 0] = -rad * w * w * c
        acc[:, 1] = -rad * w * w * s
        pos[:, 2], vel[:, 2], acc[:, 2] = self._vertical(t)
        return pos, vel, acc

    def _heading_centre(self, t: np.ndarray) -> np.ndarray:
        # The exact tangent heading: the angle plus (or, flown the other way, minus) pi/2.
        return self.start_angle + self.direction * (self.omega * t + 0.5 * math.pi)


class Helix(Circle):
    """Circle (see :class:`Circle`) with constant vertical speed, NED frame.

    ``z = depth + descent_rate * t`` (m), ``descent_rate`` in m/s, positive down
    (default 0.02 m/s).  Horizontal motion, period and duration as for the circle.
    """

    def __init__(
        self,
        *,
        diameter: float = 1.0,
        omega: float = 0.25,
        centre: Sequence[float] = (0.0, 0.0),
        depth: float = 0.0,
        descent_rate: float = 0.02,
        cycles: float = 2,
        heading: str = "constant",
        psi0: float = 0.0,
    ) -> None:
        super().__init__(
            diameter=diameter,
            omega=omega,
            centre=centre,
            depth=depth,
            cycles=cycles,
            heading=heading,
            psi0=psi0,
        )
        self.descent_rate = _finite("descent_rate", descent_rate)

    def _vertical(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (
            self.depth + self.descent_rate * t,
            np.full_like(t, self.descent_rate),
            np.zeros_like(t),
        )


class Hover(Trajectory):
    """Station keeping at a fixed NED ``position`` (m) for ``duration`` seconds.

    Velocities and accelerations are zero; with ``heading="tangent"`` the heading
    falls back to ``psi0`` (there is no direction of travel).
    """

    def __init__(
        self,
        *,
        position: Sequence[float] = (0.0, 0.0, 0.0),
        duration: float = 60.0,
        heading: str = "constant",
        psi0: float = 0.0,
    ) -> None:
        super().__init__(heading=heading, psi0=psi0)
        self.position = _vector("position", position, 3)
        self.duration = _positive("duration", duration)

    def position_derivatives(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float).reshape(-1)
        pos = np.tile(self.position, (t.size, 1))
        zeros = np.zeros((t.size, 3))
        return pos, zeros, zeros.copy()


#: Trajectory builders by name (a :class:`Trajectory` class or a function returning one,
#: called with the ``trajectory_kwargs``), under the one rule of
#: :class:`auv_gym.registry.Registry`; :func:`register_trajectory` or a package's entry point
#: (group ``auv_gym.trajectories``) adds one.
TRAJECTORIES: Registry[Callable[..., Trajectory]] = Registry(
    "trajectory",
    {"lemniscate": Lemniscate, "circle": Circle, "helix": Helix, "hover": Hover},
    "auv_gym.trajectories",
)
#: The shipped ones (read-only).
BUILTIN_TRAJECTORIES: Mapping[str, Callable[..., Trajectory]] = TRAJECTORIES.builtin


def register_trajectory(
    name: str, factory: Callable[..., Trajectory], *, override: bool = False
) -> None:
    """Register ``factory`` (a :class:`Trajectory` subclass or a function returning one,
    called with the ``trajectory_kwargs``) as ``name``: then ``gym.make(...,
    trajectory=name)`` and a scenario's ``trajectory = "name"`` build it. The same rule as
    :func:`auv_gym.disturbances.register_disturbance` (:class:`auv_gym.registry.Registry`).

    Raises:
        ValueError: ``name`` not of ``[a-z0-9_-]``, ``factory`` not callable, or ``name``
            registered already without ``override``.
    """
    TRAJECTORIES.register(name, factory, override=override)


def unregister_trajectory(name: str) -> None:
    """Remove the registration of ``name`` (an overridden built-in comes back as shipped).

    Raises:
        ValueError: ``name`` is not registered, or is a built-in as shipped.
    """
    TRAJECTORIES.unregister(name)


def make_trajectory(name: str, **kwargs: Any) -> Trajectory:
    """Build the trajectory registered as ``name`` with keyword arguments ``kwargs``.

    Raises:
        ValueError: unknown ``name`` (the message lists the valid names) or invalid
            values (non-positive omega/diameter/duration/cycles, non-finite numbers,
            unknown heading mode).
        TypeError: unknown keyword arguments for that trajectory.
    """
    try:
        factory = TRAJECTORIES[name]
    except (KeyError, TypeError):
        valid = ", ".join(sorted(TRAJECTORIES))
        raise ValueError(f"unknown trajectory {name!r}; valid names: {valid}") from None
    trajectory = factory(**kwargs)
    if not isinstance(trajectory, Trajectory):
        raise TypeError(
            f"trajectory {name!r}: its factory returned {type(trajectory).__name__}, not a "
            "Trajectory"
        )
    return trajectory
