"""The physical sensor suite's arithmetic compiled to C (``native/sensors.c``).

:meth:`auv_gym.sensors.SensorSuite.measure` runs once per control step; with the BlueROV2
suite its Python reference (``SensorSuite._physical``: two rotations, the IMU's delta
velocity, dead reckoning, about thirty small-array operations) was a fifth of a pool step.
The compiled twin does the same arithmetic in the same order -- built without
floating-point contraction, the two agree to the bit, tested per measurement -- in one
foreign call. The random draws stay in Python, from the env's numpy ``Generator`` in the
reference's order, written into the suite's array.

Built at first use with :func:`auv_gym._build.build_shared` (the cache of the compiled plant);
without a C compiler the suite runs the Python reference (``backend="auto"``).

Constants, state, inputs and outputs travel in one float64 array per suite whose layout,
:data:`LAYOUT`, is the single definition: the C offsets are generated from it.
"""

from __future__ import annotations

import ctypes
from functools import cache
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from auv_gym._build import c_defines, layout_slices, load_twin

if TYPE_CHECKING:
    from auv_gym.sensors import SensorSpec, SensorSuite

__all__ = ["LAYOUT", "NativeSensors", "library", "offsets", "suite_constants"]

#: Fields of the per-suite array (name, length); frames as in :mod:`auv_gym.sensors`.
LAYOUT: tuple[tuple[str, int], ...] = (
    # constants (SI)
    ("ACCEL_BIAS_WALK", 1),
    ("GYRO_BIAS_WALK", 1),
    ("ACCEL_NOISE_DENSITY", 1),
    ("GYRO_NOISE_DENSITY", 1),
    ("G", 1),
    ("DVL_STD", 1),
    ("DEPTH_STD", 1),
    ("HEADING_STD", 1),
    ("DEAD_RECKONING", 1),  # 1: dead reckoning, 0: the external fix
    # state carried between measurements
    ("ACCEL_BIAS", 3),
    ("GYRO_BIAS", 3),
    ("V_PREV", 3),
    ("DVL", 3),
    ("POSITION", 3),
    ("R_PREV", 1),
    ("HAS_R_PREV", 1),
    # inputs of one measurement: truth, period, and the normal draws
    ("ETA", 6),
    ("NU", 6),
    ("V_WORLD", 3),
    ("DT", 1),
    ("DVL_UPDATE", 1),
    ("FIX", 2),
    ("N_IMU", 12),  # accel bias walk, gyro bias walk, accel noise, gyro noise (3 each)
    ("N_DEPTH", 1),
    ("N_HEADING", 1),
    ("N_DVL", 3),
    # outputs
    ("F", 3),
    ("GYRO", 3),
    ("DVL_OUT", 3),
    ("OUT", 12),
)


@cache
def offsets() -> dict[str, slice]:
    """Slice of each :data:`LAYOUT` field in the array."""
    # the suite draws depth and heading noise in one call (and the IMU's with them when no
    # DVL ensemble falls due between), and copies readings as one block
    return layout_slices(
        LAYOUT, contiguous=(("N_IMU", "N_DEPTH", "N_HEADING"), ("F", "GYRO", "DVL_OUT"))
    )


def _source() -> str:
    return (
        c_defines("S_", offsets())
        + (resources.files("auv_gym") / "native" / "sensors.c").read_text()
    )


@cache
def library() -> ctypes.CDLL | None:
    """The compiled library (built at first use), or None when it cannot be built."""
    return load_twin(_source(), "auv_gym_sensors", "auv_sensors", 1, fallback="the Python sensors")


def suite_constants(spec: SensorSpec, g: float) -> dict[str, float]:
    """The values of :data:`LAYOUT`'s constant fields for a physical suite ``spec`` with
    gravity ``g`` (m/s^2): the fill-in of the layout, next to it."""
    return {
        "ACCEL_BIAS_WALK": spec.imu.accel_bias_walk,
        "GYRO_BIAS_WALK": spec.imu.gyro_bias_walk,
        "ACCEL_NOISE_DENSITY": spec.imu.accel_noise_density,
        "GYRO_NOISE_DENSITY": spec.imu.gyro_noise_density,
        "G": g,
        "DVL_STD": spec.dvl.noise_std,
        "DEPTH_STD": spec.depth_std,
        "HEADING_STD": spec.heading_std,
        "DEAD_RECKONING": spec.position == "dead_reckoning",
    }


class NativeSensors:
    """One physical suite's array and its foreign call: the compiled twin of
    :meth:`auv_gym.sensors.SensorSuite._physical` (:meth:`physical`), the constants of
    :func:`suite_constants` set once.

    Args:
        lib: the compiled library (:func:`library`).
        spec: the suite's specification; ``g``: gravity (m/s^2).
    """

    def __init__(self, lib: ctypes.CDLL, spec: SensorSpec, g: float) -> None:
        self.par = np.zeros(sum(size for _, size in LAYOUT))
        self._call = lib.auv_sensors
        self._ptr = ctypes.c_void_p(self.par.ctypes.data)
        at, par = offsets(), self.par
        #: views of the per-measurement fields (the truth -- ETA, NU, V_WORLD in one)
        self.truth = par[at["ETA"].start : at["V_WORLD"].stop]
        self.n_imu = par[at["N_IMU"]]
        self.n_dvl = par[at["N_DVL"]]
        self.n_depth_heading = par[at["N_DEPTH"].start : at["N_HEADING"].stop]
        self.n_imu_depth_heading = par[at["N_IMU"].start : at["N_HEADING"].stop]
        self.fix = par[at["FIX"]]
        self.readings = slice(at["F"].start, at["DVL_OUT"].stop)
        self.out = at["OUT"]
        self.dt = at["DT"].start
        self.dvl_update = at["DVL_UPDATE"].start
        for name, value in suite_constants(spec, g).items():
            par[at[name]] = value
        self._args = (spec, g)

    def start(self, v_world: list[float], dvl: list[float], position: list[float]) -> None:
        """An episode's first state: zero biases, the world velocity, DVL and position."""
        par, at = self.par, offsets()
        par[at["ACCEL_BIAS"].start : at["HAS_R_PREV"].stop] = 0.0
        par[at["V_PREV"]] = v_world
        par[at["DVL"]] = dvl
        par[at["POSITION"]] = position

    def measure(self) -> None:
        """One measurement from the inputs in :attr:`par`."""
        self._call(self._ptr)

    def physical(
        self,
        suite: SensorSuite,
        eta: np.ndarray,
        nu: np.ndarray,
        v_world: np.ndarray,
        dt: float,
        t: float,
        truth: np.ndarray | None = None,
    ) -> np.ndarray:
        """``suite``'s measurement through the compiled twin: the draws in Python, from the
        suite's generator in the reference's order, the arithmetic in C."""
        native = self
        par, rng = native.par, suite.rng
        if truth is None:
            truth = np.concatenate((eta, nu, v_world))
        native.truth[:] = truth
        par[native.dt] = dt
        # the draws in the reference's order: IMU, DVL ensembles due, depth and heading
        if dt > 0 and not suite._dvl_due(t):  # none due: the 14 normals are consecutive
            dvl_noise = None
            rng.standard_normal(out=native.n_imu_depth_heading)
        else:
            if dt > 0:
                rng.standard_normal(out=native.n_imu)
            dvl_noise = suite._draw_dvl(t)
            if dvl_noise is not None:
                native.n_dvl[:] = dvl_noise
            rng.standard_normal(out=native.n_depth_heading)
        par[native.dvl_update] = dvl_noise is not None
        if suite.spec.position != "dead_reckoning":
            suite._draw_fix(eta, t)
            native.fix[:] = suite._fix
        native.measure()
        readings = par[native.readings].copy()  # fresh at every call
        out = par[native.out].copy()
        suite.readings = {
            "imu_specific_force": readings[0:3],
            "gyro": readings[3:6],
            "dvl_velocity": readings[6:9],
            "dvl_valid": dvl_noise is not None,
            "depth": out[2].item(),
            "heading": out[6].item(),
        }
        return out

    def __getstate__(self) -> dict:
        """Pickle / deepcopy (vector envs, SB3): the array; the call is rebound on load."""
        return {"par": self.par.copy(), "args": self._args}

    def __setstate__(self, state: dict) -> None:
        lib = library()
        if lib is None:
            raise RuntimeError("unpickling a compiled sensor suite needs the compiled library")
        self.__init__(lib, *state["args"])  # type: ignore[misc]
        self.par[:] = state["par"]
