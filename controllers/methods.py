"""MPC-based methods and the method registry (one source of truth for method names).

A method composes a disturbance *source* with the NMPC of :mod:`controllers.mpc`:

* ``ideal``: nominal MPC; the scenario runs *without* its disturbance (best case).
* ``no-gp``: nominal MPC (``Delta = 0``) with the disturbance present.
* ``oracle``: the MPC is given the true current ``Delta`` (``info["delta"]``), held over the
  horizon -- a lower bound no estimator can beat (the paper has no such row).

Later issues register the learning methods (GP-MPC, Fast-AGP, fixed-lambda GPs, MHE, DF-GP).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.base import ControlContext, Controller, StepStats
from controllers.estimators import DisturbanceEstimator, measured_disturbance
from controllers.mpc import NMPC, MPCConfig

__all__ = ["METHODS", "MPCController", "MethodSpec", "make_method"]


class MPCController(Controller):
    """NMPC (RTI) with a disturbance source.

    Args:
        config: NMPC settings.
        delta_source: ``"zero"``, ``"oracle"`` (reads ``info["delta"]``) or ``"estimator"``.
        estimator: the disturbance estimator (with ``delta_source="estimator"``); it is fed
            the measured disturbance of every step (eq. 9, see :mod:`controllers.estimators`).
    """

    def __init__(self, config: MPCConfig | None = None, delta_source: str = "zero",
                 name: str = "mpc", estimator: DisturbanceEstimator | None = None) -> None:
        super().__init__()
        if delta_source not in ("zero", "oracle", "estimator"):
            raise ValueError("delta_source must be 'zero', 'oracle' or 'estimator', got "
                             f"{delta_source!r}")
        if (delta_source == "estimator") != (estimator is not None):
            raise ValueError("pass an estimator exactly when delta_source='estimator'")
        self.config = config or MPCConfig()
        self.delta_source = delta_source
        self.estimator = estimator
        self.name = name
        self.mpc: NMPC | None = None
        self._mpc_key: tuple | None = None

    def reset(self, context: ControlContext) -> None:
        super().reset(context)
        key = (id(context.params), context.dt, tuple(context.action_low),
               tuple(context.action_high))
        if self.mpc is None or key != self._mpc_key:  # rebuilding costs ~0.1-1 s
            self.mpc = NMPC(context.params, context.dt, context.action_low,
                            context.action_high, self.config)
            self._mpc_key = key
        self.mpc.reset()
        if self.estimator is not None:
            self.estimator.reset(context.params, context.dt)

    def predict_delta(self, obs: np.ndarray, info: Mapping[str, Any]) -> tuple[np.ndarray,
                                                                                np.ndarray]:
        """``(Delta, variance)`` (N, Nm; N^2) the MPC uses this step."""
        if self.delta_source == "oracle":
            return np.asarray(info["delta"], dtype=float), np.zeros(4)
        if self.estimator is None:
            return np.zeros(4), np.full(4, np.nan)
        if info["time"] > 0.0:  # no acceleration reading before the first step
            x = np.asarray(info["measured_state"], dtype=float)
            nu_dot = np.asarray(info["measured_acceleration"], dtype=float)
            u_prev = np.asarray(info["action"], dtype=float)
            delta_meas = measured_disturbance(x, nu_dot, u_prev, self.context.params)
            self.estimator.update(float(info["time"]), x, nu_dot, u_prev, delta_meas)
        delta, var = self.estimator.predict()
        return np.where(np.isfinite(delta), delta, 0.0), var

    def act(self, obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        if self.mpc is None or self.context is None:
            raise RuntimeError("call reset(context) before act()")
        start = time.perf_counter()
        delta, var = self.predict_delta(obs, info)
        estimator_ms = (time.perf_counter() - start) * 1e3
        x = np.asarray(info["measured_state"], dtype=float)
        t = float(info["time"])
        refs = self.context.trajectory.preview(t, self.mpc.N, self.context.dt)
        result = self.mpc.solve(x, refs, delta)
        self.failures += not result.ok
        extra = self.estimator.diagnostics() if self.estimator is not None else {}
        self.stats = StepStats(mpc_ms=result.solve_ms, estimator_ms=estimator_ms,
                               qp_iterations=result.qp_iterations, status=result.status,
                               failed=not result.ok, delta_pred=delta, delta_var=var,
                               extra=extra)
        return result.u


@dataclass(frozen=True)
class MethodSpec:
    """A registered method.

    Attributes:
        name: registry name (CLI, tables, tests).
        description: one line for tables and ``--help``.
        factory: builds a fresh controller.
        disturbance_free: run the scenario without its disturbance (the ``ideal`` row).
    """

    name: str
    description: str
    factory: Callable[[], Controller]
    disturbance_free: bool = False


METHODS: dict[str, MethodSpec] = {
    spec.name: spec
    for spec in (
        MethodSpec("ideal", "nominal MPC on the undisturbed scenario",
                   lambda: MPCController(name="ideal"), disturbance_free=True),
        MethodSpec("no-gp", "nominal MPC, Delta = 0, disturbance present",
                   lambda: MPCController(name="no-gp")),
        MethodSpec("oracle", "MPC given the true current Delta (lower bound)",
                   lambda: MPCController(delta_source="oracle", name="oracle")),
    )
}


def make_method(name: str) -> Controller:
    """A fresh controller for the registered method ``name``."""
    try:
        spec = METHODS[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r}; valid: {', '.join(METHODS)}") from None
    return spec.factory()
