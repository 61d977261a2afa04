"""What :class:`~auv_gym.env.BlueROV2Env` computes from each step's state: the reference rows,
the observation, the reward and ``info``'s ground-truth disturbance ``Delta``.

One interface, two sides: :class:`Observer` is the Python reference and
:class:`CompiledObserver` its twin, which does a step's arithmetic in one foreign call
(:mod:`auv_gym.native_env`; the same floats, tests/test_native_env.py). :func:`make_observer`
chooses one, once, for the env's backend (:func:`auv_gym._build.twin_library` owns the
fallback and its message). The observation's extras (``observation_extras``) and the reset
step are Python on both sides.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from auv_gym import native_env
from auv_gym._build import twin_library
from auv_gym.config import OBSERVATION_EXTRAS
from auv_gym.dynamics import measured_delta
from auv_gym.dynamics import rhs as model_rhs
from auv_gym.params import VehicleParams
from auv_gym.trajectories import Trajectory

__all__ = [
    "OBSERVATION_EXTRAS",
    "CompiledObserver",
    "Observed",
    "Observer",
    "ReferenceRows",
    "make_observer",
    "observation_extras",
]

_ZERO4 = (0.0, 0.0, 0.0, 0.0)
#: The most rows a reference table holds (longer episodes evaluate the trajectory per step).
MAX_TABLE_ROWS = 100_000


class Observed(NamedTuple):
    """One step's results (the arrays fresh: nothing in them is the env's own state)."""

    refs: np.ndarray  #: reference states (1 + P, 8) at t and t + preview_times
    obs: np.ndarray  #: the observation without its extras, (8 + 4 P,)
    terms: dict[str, float]  #: the reward's terms (position, heading, effort)
    reward: float
    position_error: float  #: m, true position to the reference at t
    delta: list[float]  #: Delta (N, Nm) and Delta / M (m/s^2, rad/s^2) on [x, y, z, psi]


class ReferenceRows:
    """The reference states at ``t`` and ``t + preview_times``, on the control grid ``k T``:
    evaluated once per trajectory (a table) when every preview time is a multiple of the
    control period ``T``, else per step.

    Args:
        trajectory: the reference.
        preview_times: s ahead, (P,).
        control_period: ``T`` (s).
    """

    def __init__(
        self, trajectory: Trajectory, preview_times: np.ndarray, control_period: float
    ) -> None:
        self.offsets = np.concatenate([[0.0], preview_times])  #: (1 + P,) s from t
        self.control_period = control_period
        self.set_trajectory(trajectory)

    def set_trajectory(self, trajectory: Trajectory) -> None:
        """Evaluate ``trajectory``'s table (if the offsets allow one) and its address."""
        self.trajectory = trajectory
        ratio = self.offsets / self.control_period
        #: the rows' offsets from the current step (1 + P,)
        self.index = np.round(ratio).astype(int)
        n = math.ceil(trajectory.duration / self.control_period) + int(self.index.max()) + 2
        on_grid = not (np.any(np.abs(ratio - self.index) > 1e-9) or np.any(self.index < 0))
        self.table = (
            trajectory.reference(np.arange(n) * self.control_period)
            if on_grid and n <= MAX_TABLE_ROWS
            else None
        )
        self._address()

    def _address(self) -> None:
        table = self.table
        #: the table's address for the compiled observer, or None
        self.address = None if table is None else ctypes.c_void_p(table.ctypes.data)
        #: the first step whose rows the table no longer holds
        self.end = 0 if table is None else table.shape[0] - int(self.index.max())

    def at(self, step: int, time: float) -> np.ndarray:
        """The rows (1 + P, 8) of control step ``step`` at ``time`` (s)."""
        if self.table is not None and step < self.end:
            return self.table[step + self.index]
        return self.trajectory.reference(time + self.offsets)

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "address": None}  # an address: rebuilt on load

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._address()


def wrap(angle: float) -> float:
    """``angle`` (rad) wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class Observer:
    """The Python reference: references, observation, reward and ``Delta`` of a step.

    Args:
        rows: the reference rows.
        weights: the reward weights (position, heading, effort).
        high: the action's upper bounds (4,), the effort's scale.
        params: the plant's own parameters (the 4-DOF model of ``Delta``).
    """

    backend = "python"

    def __init__(
        self,
        rows: ReferenceRows,
        weights: Mapping[str, float],
        high: np.ndarray,
        params: VehicleParams,
    ) -> None:
        self.rows = rows
        self.weights = dict(weights)
        self.params = params
        self._high = np.asarray(high, dtype=float).tolist()
        self._mass = params.mass_4dof.tolist()

    def bind(self, plant: Any, sensors: Any, measurement_delay: int) -> None:
        """Read inputs from the compiled plant's and sensor suite's arrays (the twin)."""

    def observe(
        self,
        step: int,
        time: float,
        applied: list[float],
        meas: np.ndarray,
        x8: list[float],
        nu_dot: np.ndarray,
    ) -> Observed:
        """The step's results from the delayed measurement ``meas`` (12), the true state
        ``x8`` and body acceleration ``nu_dot`` (6) and the applied wrench (4)."""
        refs = self.rows.at(step, time)
        reward, terms, e_pos = self.reward(x8, refs[0].tolist(), applied)
        obs = self.observation(meas, refs[1:])
        return Observed(refs, obs, terms, reward, e_pos, self.delta(x8, applied, nu_dot))

    def reward(
        self, state: list[float], ref: list[float], applied: list[float]
    ) -> tuple[float, dict[str, float], float]:
        """``(reward, its terms, position error in m)`` (the env's *Rewards*): the true
        position and heading errors to the reference and the applied action's effort."""
        x0, x1, x2, *_, psi, _ = state
        r0, r1, r2, *_, rpsi, _ = ref
        e_pos = math.sqrt((r0 - x0) ** 2 + (r1 - x1) ** 2 + (r2 - x2) ** 2)
        e_psi = wrap(rpsi - psi)
        effort = sum((v / hi) ** 2 for v, hi in zip(applied, self._high, strict=True))
        w = self.weights
        terms = {
            "position": -w["position"] * e_pos**2,
            "heading": -w["heading"] * e_psi**2,
            "effort": -w["effort"] * effort,
        }
        return terms["position"] + terms["heading"] + terms["effort"], terms, e_pos

    @staticmethod
    def observation(meas: np.ndarray, refs: np.ndarray) -> np.ndarray:
        """The observation's first ``8 + 4 P`` entries from the measurement and the rows
        ``refs`` (P, 8) at ``t + preview_times``: errors in the body frame."""
        x0, x1, x2, *_, psi, _ = meas[:8].tolist()
        c, s = math.cos(psi), math.sin(psi)
        out = [*meas[:8].tolist()]
        out[6] = wrap(psi)
        for rx, ry, rz, _, _, _, rpsi, _ in refs.tolist():
            dx, dy = rx - x0, ry - x1
            out += (c * dx + s * dy, c * dy - s * dx, rz - x2, wrap(rpsi - psi))
        return np.array(out)

    def delta(self, x: list[float], applied: list[float], nu_dot: np.ndarray) -> list[float]:
        """Ground-truth lumped disturbance ``Delta`` (N, Nm) and ``Delta / M`` (m/s^2,
        rad/s^2) on ``[x, y, z, psi]``: whatever makes the 4-DOF model (with the plant's own
        parameters) reproduce the true acceleration -- applied profile, tether, current,
        roll/pitch coupling (scalar products: numpy's elementwise arithmetic gives the same
        floats)."""
        nominal = model_rhs(x, applied, _ZERO4, self.params, sin=math.sin, cos=math.cos, abs_=abs)
        a0, a1, a2, _, _, a5 = nu_dot.tolist()
        m0, m1, m2, m3 = self._mass
        delta = [
            m0 * (a0 - nominal[3]),
            m1 * (a1 - nominal[4]),
            m2 * (a2 - nominal[5]),
            m3 * (a5 - nominal[7]),
        ]
        return [*delta, delta[0] / m0, delta[1] / m1, delta[2] / m2, delta[3] / m3]


class CompiledObserver(Observer):
    """The compiled twin of :meth:`Observer.observe` (:class:`auv_gym.native_env.
    NativeObserver`); the other methods are the reference's."""

    backend = "native"

    def __init__(
        self,
        lib: ctypes.CDLL,
        rows: ReferenceRows,
        weights: Mapping[str, float],
        high: np.ndarray,
        params: VehicleParams,
    ) -> None:
        super().__init__(rows, weights, high, params)
        w = self.weights
        self.native = native_env.NativeObserver(
            lib, rows.index, (w["position"], w["heading"], w["effort"]), high, params
        )

    def bind(self, plant: Any, sensors: Any, measurement_delay: int) -> None:
        """Read the true state from the compiled plant's array and, without a delay, the
        measurement from the compiled sensor suite's (each when it is compiled)."""
        p, s = plant.native, sensors.native
        self.native.bind(
            (s.par, s.out.start) if s is not None and measurement_delay == 0 else None,
            (p.par, p.report.start, p.report.start + 23) if p is not None else None,
        )

    def observe(
        self,
        step: int,
        time: float,
        applied: list[float],
        meas: np.ndarray,
        x8: list[float],
        nu_dot: np.ndarray,
    ) -> Observed:
        rows, native = self.rows, self.native
        table = rows.address if step < rows.end else None
        if table is None:
            native.refs[:] = rows.trajectory.reference(time + rows.offsets)
        meas_bound, x8_bound = native.bound
        refs, obs, out = native.observe(
            table,
            step,
            applied,
            None if meas_bound else meas,
            None if x8_bound else x8,
            None if x8_bound else nu_dot,
        )
        terms = {"position": out[0], "heading": out[1], "effort": out[2]}
        return Observed(refs, obs, terms, out[3], out[4], out[5:13])


def make_observer(
    backend: str,
    rows: ReferenceRows,
    weights: Mapping[str, float],
    high: np.ndarray,
    params: VehicleParams,
) -> Observer:
    """The compiled observer for ``backend`` ``"native"`` / ``"auto"`` with a compiler, the
    Python reference otherwise (:func:`auv_gym._build.twin_library`)."""
    lib = twin_library(backend, native_env.library)
    if lib is None:
        return Observer(rows, weights, high, params)
    return CompiledObserver(lib, rows, weights, high, params)


def observation_extras(
    extras: Sequence[str],
    meas: np.ndarray,
    measured_action: np.ndarray,
    last_action: np.ndarray,
    nominal: VehicleParams,
) -> list[float]:
    """The ``observation_extras`` features, in their order (the env's *Observation Space*),
    from the delayed measurement (12), the wrench applied over the interval that ended with
    it and the one applied over the last step."""
    out: list[float] = []
    for extra in extras:
        if extra == "acceleration":
            out += meas[8:12].tolist()
        elif extra == "disturbance":  # eq. (9) solved for Delta, with Table I
            out += measured_delta(meas[:8], meas[8:12], measured_action, nominal).tolist()
        else:  # "action": the wrench applied over the last step
            out += last_action.tolist()
    return out
