"""The disturbance profiles: what a disturbance is, and the time-varying ones.

Frames and units
----------------
* World frame: NED -- x north, y east, z down (m, m/s).
* Body frame: FRD -- x forward, y right (starboard), z down.
* A disturbance produces a :class:`DisturbanceSample` per control step:

  - ``wrench``: the body-frame disturbance ``Delta = [X, Y, Z, Mz]`` of the paper's
    eqs. (4)-(8), in N, N, N and N m, applied to the vehicle as an external force and
    yaw moment (not as an acceleration -- divide by the mass yourself if you need one);
  - ``current``: the world-frame (NED) water velocity in m/s.  It does not push the
    vehicle directly; it enters the plant through the velocity relative to the water
    (added mass and drag act on ``nu - nu_c``).

* Some effects are realised by the MuJoCo plant itself rather than by a force we
  compute: a tether (:mod:`auv_gym.tether`) is a chain of bodies built into the model.
  Such disturbances describe themselves through :meth:`Disturbance.tether` (None for all
  others); their ``sample`` is zero.

Timing: zero-order hold
-----------------------
``sample(t, dt)`` is called exactly once per control step, with ``t`` the time (s) since
the start of the episode at the *start* of the step and ``dt`` the control period (s),
in increasing ``t``.  The returned value is held constant over ``[t, t + dt)``.  The
profiles are evaluated at ``t`` (no averaging over the step); stochastic ones draw their
noise once per call.

Randomness
----------
All noise comes from the :class:`numpy.random.Generator` passed to
:meth:`Disturbance.reset` (called at every environment reset); nothing uses numpy's
global random state, so an episode is reproducible from the environment seed.

Profiles
--------
Per-axis amplitudes are 4-vectors ``(aX, aY, aZ, aMz)`` (N, N, N, N m); a scalar is
broadcast onto the mask ``axes`` (default ``(1, 1, 0, 0)``: surge and sway force only).
:class:`PaperDisturbance` is the authors' simulated profile (sine / combined sine /
square wave switching at 30 s and 60 s, see ``docs/authors-implementation.md``); its
noise-free analogue built from the generic profiles is
:func:`auv_gym.disturbances.composition.sine_combined_square`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from auv_gym._validation import finite as _finite
from auv_gym._validation import nonnegative as _nonnegative
from auv_gym._validation import positive as _positive

if TYPE_CHECKING:
    # For annotations only: auv_gym.tether imports this module (Tether and Cable are
    # Disturbances), so importing it at run time would be a cycle.
    from auv_gym.tether import CableSpec, TetherSpec

__all__ = [
    "DEFAULT_AXES",
    "CombinedSine",
    "Disturbance",
    "DisturbanceSample",
    "OceanCurrent",
    "PaperDisturbance",
    "Sine",
    "SquareWave",
    "Zero",
]

_TWO_PI = 2.0 * math.pi

#: Default axis mask for scalar amplitudes -- force on body x and y only.
DEFAULT_AXES: tuple[float, float, float, float] = (1.0, 1.0, 0.0, 0.0)

# Fourier decomposition of the oscillatory part of the authors' 30-60 s profile
#   0.5 sin^4(2 pi t/T) + cos^3(pi t/T) + sin^2(pi t/T) + sin(2 pi t/T)
#   = 11/16 + sum_k w_k sin(2 pi t / (p_k T) + phi_k)
# with y = pi t / T: 3/4 cos y + 1/4 cos 3y + (sin 2y - 1/2 cos 2y) - 1/4 cos 4y
# + 1/16 cos 8y.  Periods are given as multiples p_k of T.
_PAPER_PERIOD_FACTORS = (2.0, 2.0 / 3.0, 1.0, 0.5, 0.25)
_PAPER_WEIGHTS = (0.75, 0.25, 0.5 * math.sqrt(5.0), 0.25, 1.0 / 16.0)
_PAPER_PHASES = (0.5 * math.pi, 0.5 * math.pi, math.atan2(-0.5, 1.0), -0.5 * math.pi, 0.5 * math.pi)
_PAPER_MEAN = 11.0 / 16.0
_PAPER_T = 10.0


# ---------------------------------------------------------------------------- helpers
def _array(name: str, value: object, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as a finite float array (of ``shape`` if given), else ValueError."""
    if (
        type(value) is np.ndarray
        and value.dtype == np.float64
        and (shape is None or value.shape == shape)
    ):  # fast path, once per control step
        if not np.isfinite(value).all():
            raise ValueError(f"{name} must be finite, got {value!r}")
        return value.copy()
    if isinstance(value, bool | np.bool_) or isinstance(value, str | bytes):
        raise ValueError(f"{name} must be numeric, got {value!r}")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    if arr.dtype == object or (shape is not None and arr.shape != shape):
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def _axis_vector(name: str, value: ArrayLike, axes: np.ndarray) -> np.ndarray:
    """A per-axis 4-vector: a scalar is broadcast onto the mask ``axes``."""
    arr = _array(name, value)
    if arr.ndim == 0:
        return float(arr) * axes
    if arr.shape != (4,):
        raise ValueError(f"{name} must be a scalar or have 4 elements, got shape {arr.shape}")
    return arr


def _axes(axes: ArrayLike) -> np.ndarray:
    return _array("axes", axes, (4,))


def _check_step(t: float, dt: float) -> tuple[float, float]:
    """Validate the arguments of :meth:`Disturbance.sample`."""
    t_f = float(t)
    dt_f = float(dt)
    if not math.isfinite(t_f):
        raise ValueError(f"t must be finite, got {t!r}")
    if not (math.isfinite(dt_f) and dt_f > 0.0):
        raise ValueError(f"dt must be finite and positive, got {dt!r}")
    return t_f, dt_f


def _spawn(rng: np.random.Generator, n: int) -> list[np.random.Generator]:
    """``n`` independent child generators derived deterministically from ``rng``."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    try:
        return list(rng.spawn(n))
    except (AttributeError, TypeError, ValueError):
        # Bit generators built without a SeedSequence cannot spawn: derive seeds instead.
        seeds = rng.integers(0, 2**63 - 1, size=(n, 4), dtype=np.int64)
        return [np.random.default_rng(np.random.SeedSequence(s.tolist())) for s in seeds]


def _freeze(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


# ---------------------------------------------------------------------------- data types
@dataclass(frozen=True, eq=False)
class DisturbanceSample:
    """One control step's disturbance (held over ``[t, t + dt)``).

    Attributes:
        wrench: (4,) body-frame FRD ``[X, Y, Z, Mz]`` in N, N, N, N m, applied as an
            external force/moment on the vehicle.
        current: (3,) world-frame NED water velocity in m/s.

    Both arrays are read-only float64 copies.
    """

    wrench: np.ndarray
    current: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "wrench", _freeze(_array("wrench", self.wrench, (4,))))
        object.__setattr__(self, "current", _freeze(_array("current", self.current, (3,))))

    @classmethod
    def zero(cls) -> DisturbanceSample:
        """No wrench, still water (one shared instance: its arrays are read-only)."""
        if cls is DisturbanceSample:
            return _ZERO_SAMPLE
        return cls(np.zeros(4), np.zeros(3))


_ZERO_SAMPLE = DisturbanceSample(np.zeros(4), np.zeros(3))


# ---------------------------------------------------------------------------- base class
class Disturbance(ABC):
    """Abstract disturbance: a body wrench and a world current per control step.

    Subclasses implement :meth:`sample`; stochastic ones draw from ``self._rng``, the
    generator stored by :meth:`reset`.
    """

    _rng: np.random.Generator | None = None

    def reset(self, rng: np.random.Generator) -> None:
        """Start a new episode: store ``rng`` for noise and restart internal state."""
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        self._rng = rng

    @abstractmethod
    def sample(self, t: float, dt: float) -> DisturbanceSample:
        """Disturbance for the control step starting at ``t``.

        Args:
            t: seconds since the start of the episode (start of the control step).
            dt: control period in s; the value is held over ``[t, t + dt)``.
        """

    def tether(self) -> TetherSpec | CableSpec | None:
        """The physical tether to build into the model (a :class:`auv_gym.tether.TetherSpec`
        or :class:`auv_gym.tether.CableSpec`), if any."""
        return None

    def realisation(self) -> dict[str, float]:
        """The parameter values drawn at the last :meth:`reset` (``{}``: nothing is drawn;
        see :class:`auv_gym.disturbances.spec.Randomized`)."""
        return {}

    def _require_rng(self) -> np.random.Generator:
        if self._rng is None:
            raise RuntimeError(f"{type(self).__name__}.reset(rng) must be called before sample")
        return self._rng


# ---------------------------------------------------------------------------- profiles
class Zero(Disturbance):
    """No disturbance: zero wrench, still water."""

    def sample(self, t: float, dt: float) -> DisturbanceSample:
        _check_step(t, dt)
        return DisturbanceSample.zero()


class Sine(Disturbance):
    """``wrench = offset + A sin(2 pi t / period + phase)`` per axis.

    Args:
        amplitude: ``A``, 4-vector (N, N, N, N m) or scalar broadcast onto ``axes``.
        period: s (> 0).
        phase: rad.
        offset: 4-vector or scalar broadcast onto ``axes`` (N / N m).
        axes: 4-vector mask for scalar ``amplitude``/``offset``.
    """

    def __init__(
        self,
        amplitude: ArrayLike,
        period: float,
        phase: float = 0.0,
        offset: ArrayLike = 0.0,
        axes: ArrayLike = DEFAULT_AXES,
    ) -> None:
        mask = _axes(axes)
        self.amplitude = _axis_vector("amplitude", amplitude, mask)
        self.period = _positive("period", period)
        self.phase = _finite("phase", phase)
        self.offset = _axis_vector("offset", offset, mask)

    def sample(self, t: float, dt: float) -> DisturbanceSample:
        t, _ = _check_step(t, dt)
        s = math.sin(_TWO_PI * t / self.period + self.phase)
        return DisturbanceSample(self.offset + self.amplitude * s, np.zeros(3))


class CombinedSine(Disturbance):
    """A sum of sines of different periods (the "combined sine" of the paper's ref. [14]).

    ``wrench = offset + A * sum_k weights[k] sin(2 pi t / periods[k] + phases[k])``.

    With ``periods=None`` the harmonics are those of the authors' 30-60 s profile
    ``0.5 sin^4(2 pi t/T) + cos^3(pi t/T) + sin^2(pi t/T) + sin(2 pi t/T)`` with
    ``T = 10`` s, without its mean 11/16: periods (20, 20/3, 10, 5, 2.5) s, weights
    (3/4, 1/4, sqrt(5)/2, 1/4, 1/16) and phases (pi/2, pi/2, -atan(1/2), -pi/2, pi/2);
    ``weights``/``phases`` then default to those values.  With explicit ``periods``,
    ``weights`` default to ones and ``phases`` to zeros.

    Args:
        amplitude: ``A``, 4-vector (N, N, N, N m) or scalar broadcast onto ``axes``.
        periods: s, each > 0.
        weights: dimensionless, same length as ``periods``.
        phases: rad, same length as ``periods``.
        offset: 4-vector or scalar broadcast onto ``axes`` (N / N m).
        axes: 4-vector mask for scalar ``amplitude``/``offset``.
    """

    def __init__(
        self,
        amplitude: ArrayLike,
        periods: Iterable[float] | None = None,
        weights: Iterable[float] | None = None,
        phases: Iterable[float] | None = None,
        offset: ArrayLike = 0.0,
        axes: ArrayLike = DEFAULT_AXES,
    ) -> None:
        mask = _axes(axes)
        self.amplitude = _axis_vector("amplitude", amplitude, mask)
        self.offset = _axis_vector("offset", offset, mask)
        if periods is None:
            periods = [f * _PAPER_T for f in _PAPER_PERIOD_FACTORS]
            weights = _PAPER_WEIGHTS if weights is None else weights
            phases = _PAPER_PHASES if phases is None else phases
        if isinstance(periods, Iterable) and not isinstance(periods, np.ndarray | str | bytes):
            periods = list(periods)
        p = _array("periods", periods)
        if p.ndim != 1 or p.size == 0:
            raise ValueError(f"periods must be a non-empty 1-D sequence, got shape {p.shape}")
        if np.any(p <= 0.0):
            raise ValueError(f"periods must all be positive, got {p.tolist()}")
        n = p.size
        w = np.ones(n) if weights is None else _array("weights", weights, (n,))
        ph = np.zeros(n) if phases is None else _array("phases", phases, (n,))
        self.periods, self.weights, self.phases = p, w, ph

    def sample(self, t: float, dt: float) -> DisturbanceSample:
        t, _ = _check_step(t, dt)
        s = float(np.sum(self.weights * np.sin(_TWO_PI * t / self.periods + self.phases)))
        return DisturbanceSample(self.offset + self.amplitude * s, np.zeros(3))


class SquareWave(Disturbance):
    """``+A`` for the first ``duty`` fraction of each period, ``-A`` after, plus ``offset``.

    The phase within the period is ``(t / period) mod 1``; the value is ``+A`` for
    phase < duty, so with ``duty = 0.5`` it equals ``A sign(sin(2 pi t / period))``
    away from the edges (at an edge the new level applies).

    Args:
        amplitude: ``A``, 4-vector (N, N, N, N m) or scalar broadcast onto ``axes``.
        period: s (> 0).
        offset: 4-vector or scalar broadcast onto ``axes`` (N / N m).
        duty: fraction of the period at ``+A``, in [0, 1].
        axes: 4-vector mask for scalar ``amplitude``/``offset``.
    """

    def __init__(
        self,
        amplitude: ArrayLike,
        period: float,
        offset: ArrayLike = 0.0,
        duty: float = 0.5,
        axes: ArrayLike = DEFAULT_AXES,
    ) -> None:
        mask = _axes(axes)
        self.amplitude = _axis_vector("amplitude", amplitude, mask)
        self.period = _positive("period", period)
        self.offset = _axis_vector("offset", offset, mask)
        self.duty = _finite("duty", duty)
        if not 0.0 <= self.duty <= 1.0:
            raise ValueError(f"duty must be in [0, 1], got {duty!r}")

    def sample(self, t: float, dt: float) -> DisturbanceSample:
        t, _ = _check_step(t, dt)
        frac = (t / self.period) % 1.0
        level = 1.0 if frac < self.duty else -1.0
        return DisturbanceSample(self.offset + self.amplitude * level, np.zeros(3))


class OceanCurrent(Disturbance):
    """Constant world-frame current plus an optional first-order Gauss-Markov deviation.

    ``current = velocity + c``, where on each NED axis ``dc = -c / tau dt + noise``,
    discretised exactly over each step::

        c_{k+1} = a c_k + sigma sqrt(1 - a^2) n_k,   a = exp(-dt / tau),  n_k ~ N(0, 1)

    so the stationary standard deviation is ``sigma`` and the lag-1 autocorrelation is
    ``a``.  At :meth:`reset` the deviation ``c_0`` is drawn from the stationary
    distribution ``N(0, sigma^2)`` (so the process is stationary from the first step).
    ``sample(t, dt)`` returns ``velocity + c_k`` and then advances to ``c_{k+1}`` with
    that call's ``dt``.  The wrench is zero: the current acts through the vehicle's
    velocity relative to the water.

    Args:
        velocity: (3,) mean world NED current in m/s.
        tau: correlation time in s (> 0; scalar or per axis (3,)); ``None`` for a
            constant current (then ``sigma`` must be 0).
        sigma: stationary std in m/s (>= 0; scalar or per axis (3,)).
    """

    def __init__(
        self,
        velocity: ArrayLike = (0.0, 0.0, 0.0),
        tau: ArrayLike | None = None,
        sigma: ArrayLike = 0.0,
    ) -> None:
        self.velocity = _array("velocity", velocity, (3,))
        sig = _array("sigma", sigma)
        if sig.ndim == 0:
            sig = np.full(3, float(sig))
        if sig.shape != (3,) or np.any(sig < 0.0):
            raise ValueError(f"sigma must be a non-negative scalar or 3-vector, got {sigma!r}")
        self.sigma = sig
        if tau is None:
            if np.any(sig > 0.0):
                raise ValueError("tau must be given (positive) when sigma > 0")
            self.tau: np.ndarray | None = None
        else:
            ta = _array("tau", tau)
            if ta.ndim == 0:
                ta = np.full(3, float(ta))
            if ta.shape != (3,) or np.any(ta <= 0.0):
                raise ValueError(f"tau must be a positive scalar or 3-vector, got {tau!r}")
            self.tau = ta
        self._c = np.zeros(3)

    @property
    def stochastic(self) -> bool:
        """Whether the Gauss-Markov part is active (sigma > 0 on some axis)."""
        return self.tau is not None and bool(np.any(self.sigma > 0.0))

    def reset(self, rng: np.random.Generator) -> None:
        super().reset(rng)
        if self.stochastic:
            self._c = self.sigma * rng.standard_normal(3)
        else:
            self._c = np.zeros(3)

    def sample(self, t: float, dt: float) -> DisturbanceSample:
        t, dt = _check_step(t, dt)
        out = DisturbanceSample(np.zeros(4), self.velocity + self._c)
        if self.stochastic:
            rng = self._require_rng()
            assert self.tau is not None
            a = np.exp(-dt / self.tau)
            self._c = a * self._c + self.sigma * np.sqrt(1.0 - a * a) * rng.standard_normal(3)
        return out


class PaperDisturbance(Disturbance):
    """The authors' simulated disturbance, case 4 of ``src/wind_generation.cpp``.

    Source: the final simulation branch of the authors' code (``mobula_ros1@figure8``),
    as documented in ``docs/authors-implementation.md``, scenario
    ``paper-sim``.  A force in N on body x and y (component vector (1, 1, 0), the same
    value on both), with ``M = max_force``, ``T = period`` and ``t`` from the start::

        t < 30:        2 M sin(2 pi t / T)
        30 <= t < 60:  5 M (0.5 sin^4(2 pi t/T) + cos^3(pi t/T) + sin^2(pi t/T)
                            + sin(2 pi t/T)) + n,    n ~ N(0, noise_std^2)
        t >= 60:       1.0 + 5 M sign(sin(2 pi t / 20))

    The noise ``n`` (N) is drawn once per call and is the same on x and y.  For
    ``t >= 60`` the 1.0 N offset is also applied on z (the authors' code adds it to z);
    otherwise ``Z = 0``.  ``Mz = 0``.  Defaults: M = 3 N, T = 10 s, noise_std = 0.1 N,
    giving +-6 N, about -19.6..35.4 N, and +16 / -14 N in the three phases.  Unlike the
    authors' code (which adds it as an acceleration after dividing by the total mass),
    this is a force.  ``sign(0) = 0`` (numpy's; the notes do not say how the original
    treats 0, which only matters exactly on an edge).  ``noise_std`` is read as a standard
    deviation (the authors write N(0, 0.1)), drawn once per control step and shared by x, y.

    ``phase`` (rad, default 0 = the authors' profile) shifts the periodic content in time by
    ``phase T / (2 pi)`` s, i.e. every ``t`` inside a sine above becomes ``t + phase T/(2 pi)``
    (the square wave's too); the switches at 30 s and 60 s stay.  It is not in the paper:
    it lets a scenario draw realisations of the profile (see
    :class:`auv_gym.disturbances.spec.Randomized`).
    """

    def __init__(
        self,
        max_force: float = 3.0,
        period: float = 10.0,
        noise_std: float = 0.1,
        phase: float = 0.0,
    ) -> None:
        self.max_force = _finite("max_force", max_force)
        self.period = _positive("period", period)
        self.noise_std = _nonnegative("noise_std", noise_std)
        self.phase = _finite("phase", phase)

    def sample(self, t: float, dt: float) -> DisturbanceSample:
        t, _ = _check_step(t, dt)
        m, big_t = self.max_force, self.period
        tp = t + self.phase * big_t / _TWO_PI  # time seen by the periodic terms
        z = 0.0
        if t < 30.0:
            f = 2.0 * m * math.sin(_TWO_PI * tp / big_t)
        elif t < 60.0:
            s2 = math.sin(_TWO_PI * tp / big_t)
            s1 = math.sin(math.pi * tp / big_t)
            c1 = math.cos(math.pi * tp / big_t)
            f = 5.0 * m * (0.5 * s2**4 + c1**3 + s1**2 + s2)
            if self.noise_std > 0.0:
                f += float(self._require_rng().normal(0.0, self.noise_std))
        else:
            f = 1.0 + 5.0 * m * float(np.sign(math.sin(_TWO_PI * tp / 20.0)))
            z = 1.0
        return DisturbanceSample(np.array([f, f, z, 0.0]), np.zeros(3))
