"""The vehicle's sensors and the onboard navigation that turns their readings into the
measured state the controllers see.

Frames: world NED, body FRD at the CG (the IMU sits there). Units SI. Each control period
``T`` the suite reads the true motion and returns the navigation estimate
``[x, y, z, u, v, w, psi, r, u_dot, v_dot, w_dot, r_dot]`` (the env's measured state and
acceleration) plus the raw readings.

Sensors (the ``"bluerov2"`` preset: a BlueROV2 Heavy with the Blue Robotics Navigator, a
Teledyne Wayfinder DVL and a Bar30 depth sensor, as the paper's pool vehicle):

* **IMU** (Navigator's TDK ICM-20602): specific force ``f = R^T (a - g)`` in the body frame
  (gravity through the attitude) and body rates. It is read as a delta-velocity sensor: the
  average specific force over the control period (exact from the velocity change: the mean of
  a sampled-and-averaged IMU), with white noise of density ``N`` giving ``N / sqrt(T)`` on
  the average, plus a bias random walk. Datasheet (DS-000176): accelerometer noise
  100 ug/sqrt(Hz), gyroscope noise 4 mdeg/s/sqrt(Hz). The bias random walks are not in the
  datasheet; the preset uses typical consumer-MEMS values (assumption, documented below).
* **DVL** (Wayfinder): body velocity over the ground at ``rate`` Hz, held between updates,
  white noise, optional dropouts (a missed ping keeps the last value). The guide
  (P/N 95P-6001-00) gives a ping time of ``30 ms + 0.42 ms/m`` of range to the bottom, i.e.
  ~30 Hz at most in a 4 m pool; the preset uses 5 Hz ("a few Hz" ensembles). Noise std
  0.004 m/s: the velocity residual measured on the real pool recording
  (``benchmarks/data/pool-recording``).
* **Depth** (Bar30, TE MS5837-30BA): 0.2 mbar resolution = 2 mm of water (datasheet); white
  noise of 2 mm std.
* **AHRS heading and yaw rate**: heading with white noise (compass fused with the gyro;
  1 deg std, an assumption for a pool, where steel distorts the field), yaw rate = the gyro's
  z with its noise and bias.
* **Position**: dead reckoning -- the DVL velocity rotated by the AHRS heading and integrated
  (drifts as a random walk), depth from the pressure sensor -- or an external fix (e.g. a
  USBL or motion capture) at its own rate, held between fixes.

Presets: ``"ideal"`` (exact; the former ``sensor_noise=False``), ``"white"`` (white noise
added at the control rate to the exact values; the former ``sensor_noise=True``, kept for
comparison), ``"bluerov2"`` (above).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numpy as np

from auv_gym._build import resolve_backend, twin_library
from auv_gym._validation import choice, nonnegative, positive
from auv_gym.native_sensors import NativeSensors
from auv_gym.native_sensors import library as native_library

__all__ = ["PRESETS", "DvlSpec", "ImuSpec", "SensorSpec", "SensorSuite", "make_sensor_spec"]

_G_UG = 9.80665e-6  # m/s^2 per micro-g
#: A suite's measurement: ``(eta, nu, nu_dot, v_world, dt, t, truth) -> estimate (12,)``.
_Measure = Callable[..., np.ndarray]


@dataclass(frozen=True)
class ImuSpec:
    """Accelerometer and gyroscope: white-noise densities (m/s^2/sqrt(Hz), rad/s/sqrt(Hz))
    and bias random walks (m/s^2/sqrt(s), rad/s/sqrt(s))."""

    accel_noise_density: float = 100.0 * _G_UG  # ICM-20602 datasheet
    gyro_noise_density: float = math.radians(4e-3)  # ICM-20602 datasheet
    accel_bias_walk: float = 1e-4  # assumption: typical MEMS in-run drift (~0.1 mg per 10 s)
    gyro_bias_walk: float = 1e-5  # assumption: ~0.03 deg/s per 10 s

    def __post_init__(self) -> None:
        for name in (
            "accel_noise_density",
            "gyro_noise_density",
            "accel_bias_walk",
            "gyro_bias_walk",
        ):
            nonnegative(f"ImuSpec.{name}", getattr(self, name))


@dataclass(frozen=True)
class DvlSpec:
    """Velocity over the ground: update rate (Hz), white-noise std (m/s), dropout
    probability per update."""

    rate: float = 5.0
    noise_std: float = 0.004
    dropout: float = 0.0

    def __post_init__(self) -> None:
        positive("DvlSpec.rate", self.rate)
        nonnegative("DvlSpec.noise_std", self.noise_std)
        if nonnegative("DvlSpec.dropout", self.dropout) > 1.0:
            raise ValueError(f"DvlSpec.dropout is a probability, <= 1: got {self.dropout!r}")


@dataclass(frozen=True)
class SensorSpec:
    """A sensor suite (see the module docstring). ``kind``: ``"ideal"``, ``"white"`` (white
    noise of ``white`` stds added to the exact values) or ``"physical"``.

    Attributes (physical): imu, dvl; ``depth_std`` (m); ``heading_std`` (rad);
    ``position``: ``"dead_reckoning"`` or ``"fix"``; ``fix_rate`` (Hz) and ``fix_std`` (m)
    of the external fix.
    """

    kind: str = "ideal"
    white: dict[str, float] = field(default_factory=dict)
    imu: ImuSpec = field(default_factory=ImuSpec)
    dvl: DvlSpec = field(default_factory=DvlSpec)
    depth_std: float = 0.002
    heading_std: float = math.radians(1.0)
    position: str = "dead_reckoning"
    fix_rate: float = 1.0
    fix_std: float = 0.02

    def __post_init__(self) -> None:
        choice("SensorSpec.kind", self.kind, ("ideal", "white", "physical"))
        if self.position not in ("dead_reckoning", "fix"):
            raise ValueError(
                f"SensorSpec.position must be dead_reckoning or fix, got {self.position!r}"
            )
        nonnegative("SensorSpec.depth_std", self.depth_std)
        nonnegative("SensorSpec.heading_std", self.heading_std)
        positive("SensorSpec.fix_rate", self.fix_rate)
        nonnegative("SensorSpec.fix_std", self.fix_std)
        for key, value in self.white.items():
            nonnegative(f"white[{key!r}]", value)


#: The white-noise stds of the ``"white"`` preset (the former ``DEFAULT_SENSOR_NOISE``) --
#: position (m), DVL velocity (m/s), IMU acceleration (m/s^2), heading (rad), yaw rate (rad/s).
WHITE_NOISE: dict[str, float] = {
    "position": 0.01,
    "velocity": 0.01,
    "acceleration": 0.05,
    "heading": 0.01,
    "yaw_rate": 0.005,
}

PRESETS: dict[str, SensorSpec] = {
    "ideal": SensorSpec("ideal"),
    "white": SensorSpec("white", dict(WHITE_NOISE)),
    "bluerov2": SensorSpec("physical"),
}


def make_sensor_spec(sensors: str | SensorSpec) -> SensorSpec:
    """A preset name (:data:`PRESETS`) or a spec passed through."""
    if isinstance(sensors, SensorSpec):
        return sensors
    try:
        return PRESETS[sensors]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown sensors {sensors!r}; valid: {', '.join(PRESETS)} or a SensorSpec"
        ) from None


def _rotation(phi: float, theta: float, psi: float) -> list[float]:
    """ZYX Euler angles (rad) -> body-to-NED rotation, row-major, as nine floats (the
    entries of :func:`auv_gym.hydrodynamics.rotation_matrix`, through ``math``)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return [
        cp * ct,
        cp * st * sf - sp * cf,
        cp * st * cf + sp * sf,
        sp * ct,
        sp * st * sf + cp * cf,
        sp * st * cf - cp * sf,
        -st,
        ct * sf,
        ct * cf,
    ]


def _keeps_its_state(v_world: list[float], dvl: list[float], position: list[float]) -> None:
    """The Python reference's start: its state is the suite's own attributes, set already."""


class SensorSuite:
    """Runs a :class:`SensorSpec` over an episode (one instance per env).

    Call :meth:`reset` with the initial truth, then :meth:`measure` once per control period
    with the truth at its end. The truth is ``(eta, nu, nu_dot, v_world)``: pose
    ``[x, y, z, phi, theta, psi]``, body velocity ``[u, v, w, p, q, r]``, its derivative, and
    the world-frame velocity (m/s); ``gravity`` is the world gravity (m/s^2, down).

    ``backend``: ``"native"`` runs the physical suite's arithmetic compiled to C
    (:mod:`auv_gym.native_sensors`; the same floats as the Python reference), ``"python"``
    the reference, ``"auto"`` (default) the compiled one when it can be built -- or what
    ``AUV_GYM_PHYSICS_BACKEND`` names, as for the plant. The random draws are the same on
    both: one generator, one order (IMU 12 normals when the period is > 0; per DVL ensemble
    due, a uniform for the dropout and 3 normals; depth and heading; per fix due, 2).
    """

    def __init__(self, spec: SensorSpec, gravity: float, backend: str = "auto") -> None:
        self.spec = spec
        self.g = float(gravity)
        self.readings: dict[str, np.ndarray | float | bool] = {}
        self._native: NativeSensors | None = None
        lib = twin_library(backend, native_library) if spec.kind == "physical" else None
        resolve_backend(backend)  # checked for every suite
        if lib is not None:
            self._native = NativeSensors(lib, spec, self.g)
        #: ``"native"`` or ``"python"`` -- the path the physical suite runs on
        self.backend = "python" if self._native is None else "native"
        # the measurement of this suite's kind, chosen once: ideal, white, or the physical
        # suite as the Python reference or its compiled twin (same floats)
        measures: dict[str, _Measure] = {
            "ideal": self._ideal,
            "white": self._white_noise,
            "physical": self._physical_suite,
        }
        self._measure = measures[spec.kind]
        #: the physical suite's step: the Python reference or its compiled twin
        self._physical_step: Callable[..., np.ndarray] = self._physical
        if self._native is not None:
            self._physical_step = partial(self._native.physical, self)
        #: the episode's first state handed to the compiled suite (the reference keeps it)
        self._start: Callable[[list[float], list[float], list[float]], None] = (
            _keeps_its_state if self._native is None else self._native.start
        )

    @property
    def native(self) -> NativeSensors | None:
        """The compiled suite (its array is what a compiled reader binds to), or None."""
        return self._native

    def reset(
        self,
        rng: np.random.Generator,
        eta: np.ndarray,
        nu: np.ndarray,
        v_world: np.ndarray,
        t: float = 0.0,
    ) -> np.ndarray:
        """Start an episode; returns the first navigation estimate (zero acceleration)."""
        self.rng = rng
        self._accel_bias = [0.0, 0.0, 0.0]
        self._gyro_bias = [0.0, 0.0, 0.0]
        self._v_world = [float(v) for v in v_world]
        self._dvl = [float(v) for v in nu[:3]]
        self._next_dvl = t
        self._fix = [float(v) for v in eta[:2]]
        self._next_fix = t
        self._position = [float(v) for v in eta[:3]]
        self._r_prev: float | None = None
        self.readings = {}
        self._start(self._v_world, self._dvl, self._position)
        return self.measure(eta, nu, np.zeros(6), v_world, 0.0, t)

    def measure(
        self,
        eta: np.ndarray,
        nu: np.ndarray,
        nu_dot: np.ndarray,
        v_world: np.ndarray,
        dt: float,
        t: float,
        truth: np.ndarray | None = None,
    ) -> np.ndarray:
        """Navigation estimate (12,) after a control period of ``dt`` s ending at ``t``;
        ``truth``, optional: ``eta``, ``nu`` and ``v_world`` concatenated (15,) where the
        caller has them so (the compiled suite copies them in one go)."""
        return self._measure(eta, nu, nu_dot, v_world, dt, t, truth)

    @staticmethod
    def _exact(eta: np.ndarray, nu: np.ndarray, nu_dot: np.ndarray) -> np.ndarray:
        return np.concatenate([eta[:3], nu[:3], [eta[5], nu[5]], nu_dot[[0, 1, 2, 5]]])

    def _ideal(self, eta: np.ndarray, nu: np.ndarray, nu_dot: np.ndarray, *_: Any) -> np.ndarray:
        return self._exact(eta, nu, nu_dot)

    def _white_noise(
        self, eta: np.ndarray, nu: np.ndarray, nu_dot: np.ndarray, _v: Any, dt: float, *_: Any
    ) -> np.ndarray:
        return self._white(self._exact(eta, nu, nu_dot), dt > 0)

    def _physical_suite(
        self,
        eta: np.ndarray,
        nu: np.ndarray,
        _nu_dot: np.ndarray,
        v_world: np.ndarray,
        dt: float,
        t: float,
        truth: np.ndarray | None = None,
    ) -> np.ndarray:
        return self._physical_step(eta, nu, v_world, dt, t, truth)

    def _white(self, out: np.ndarray, with_acceleration: bool) -> np.ndarray:
        n, rng = self.spec.white, self.rng
        if not with_acceleration:
            out[8:12] = 0.0
        out[0:3] += n.get("position", 0.0) * rng.standard_normal(3)
        out[3:6] += n.get("velocity", 0.0) * rng.standard_normal(3)
        out[6] += n.get("heading", 0.0) * rng.standard_normal()
        out[7] += n.get("yaw_rate", 0.0) * rng.standard_normal()
        out[8:12] += n.get("acceleration", 0.0) * rng.standard_normal(4)
        return out

    def _dvl_due(self, t: float) -> bool:
        """Whether a DVL ensemble falls due by ``t`` (s)."""
        return t + 1e-9 >= self._next_dvl

    def _draw_dvl(self, t: float) -> np.ndarray | None:
        """The noise of the last DVL ensemble due by ``t`` (None if none fell due or all
        dropped out): a new ensemble every 1/rate s, each a uniform (dropout) and 3 normals."""
        s, rng, noise = self.spec.dvl, self.rng, None
        while self._dvl_due(t):
            self._next_dvl += 1.0 / s.rate
            if rng.random() >= s.dropout:
                noise = rng.standard_normal(3)
        return noise

    def _draw_fix(self, eta: np.ndarray, t: float) -> None:
        """The external fix: a new one every 1/fix_rate s, held in between."""
        s = self.spec
        while t + 1e-9 >= self._next_fix:
            self._next_fix += 1.0 / s.fix_rate
            x, y = eta[:2].tolist()
            nx, ny = self.rng.standard_normal(2).tolist()
            self._fix = [x + s.fix_std * nx, y + s.fix_std * ny]

    def _physical(
        self,
        eta: np.ndarray,
        nu: np.ndarray,
        v_world: np.ndarray,
        dt: float,
        t: float,
        _truth: np.ndarray | None = None,
    ) -> np.ndarray:
        """The reference: every expression in the order ``native/sensors.c`` follows."""
        s, rng, g = self.spec, self.rng, self.g
        _, _, z, phi, theta, psi = (float(v) for v in eta)
        nu_l = [float(v) for v in nu]
        vw = [float(v) for v in v_world]
        r = _rotation(phi, theta, psi)
        ab, gb = self._accel_bias, self._gyro_bias
        # IMU: average specific force over the period (delta-velocity), body frame at its end.
        if dt > 0:
            n = rng.standard_normal(12).tolist()
            sq = math.sqrt(dt)
            w = [(vw[i] - self._v_world[i]) / dt - (g if i == 2 else 0.0) for i in range(3)]
            for i in range(3):
                ab[i] += s.imu.accel_bias_walk * sq * n[i]
            for i in range(3):
                gb[i] += s.imu.gyro_bias_walk * sq * n[3 + i]
            f = [
                r[j] * w[0]
                + r[3 + j] * w[1]
                + r[6 + j] * w[2]
                + ab[j]
                + s.imu.accel_noise_density / sq * n[6 + j]
                for j in range(3)
            ]
            gyro = [
                nu_l[3 + j] + gb[j] + s.imu.gyro_noise_density / sq * n[9 + j] for j in range(3)
            ]
        else:
            f = [-r[6 + j] * g for j in range(3)]
            gyro = nu_l[3:6]
        self._v_world = vw
        # DVL: a new ensemble every 1/rate s (unless it drops out), held in between.
        dvl_noise = self._draw_dvl(t)
        if dvl_noise is not None:
            self._dvl = [nu_l[i] + s.dvl.noise_std * float(dvl_noise[i]) for i in range(3)]
        n_depth, n_heading = rng.standard_normal(2).tolist()
        depth = z + s.depth_std * n_depth
        heading = psi + s.heading_std * n_heading
        # Position: dead reckoning (DVL rotated by the AHRS attitude) or an external fix.
        rh, d, p = _rotation(phi, theta, heading), self._dvl, self._position
        if s.position == "dead_reckoning":
            p[0] += dt * (rh[0] * d[0] + rh[1] * d[1] + rh[2] * d[2])
            p[1] += dt * (rh[3] * d[0] + rh[4] * d[1] + rh[5] * d[2])
        else:
            self._draw_fix(eta, t)
            p[0], p[1] = self._fix
        p[2] = depth
        # Body acceleration d(nu)/dt from the specific force: f + R^T g - omega x v.
        cross = [
            gyro[1] * d[2] - gyro[2] * d[1],
            gyro[2] * d[0] - gyro[0] * d[2],
            gyro[0] * d[1] - gyro[1] * d[0],
        ]
        accel = [f[i] + rh[6 + i] * g - cross[i] if dt > 0 else 0.0 for i in range(3)]
        r_dot = 0.0 if (self._r_prev is None or dt == 0) else (gyro[2] - self._r_prev) / dt
        self._r_prev = gyro[2]
        self.readings = {
            "imu_specific_force": np.array(f),
            "gyro": np.array(gyro),
            "dvl_velocity": np.array(d),
            "dvl_valid": dvl_noise is not None,
            "depth": depth,
            "heading": heading,
        }
        return np.array([*p, *d, heading, gyro[2], *accel, r_dot])
