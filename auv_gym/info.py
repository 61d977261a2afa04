"""The ``info`` dict of :class:`~auv_gym.env.BlueROV2Env`'s ``reset`` and ``step`` (the keys
and their units: the env's *Info* section)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from auv_gym.disturbances import DisturbanceSample
from auv_gym.plant import Plant, Report

__all__ = ["step_info"]


def step_info(
    *,
    time: float,
    step: int,
    control_period: float,
    measurement_delay: int,
    measurements: Sequence[np.ndarray],
    measured_actions: Sequence[np.ndarray],
    readings: Mapping[str, Any],
    plant: Plant,
    kin: Report,
    reference: np.ndarray,
    sample: DisturbanceSample,
    delta: list[float],
    applied: list[float],
    clipped: bool,
) -> dict[str, Any]:
    """A step's ``info``: what the sensors report and the simulator's ground truth.

    Args:
        time: the time after the step (s); ``step`` its control step.
        control_period: s; ``measurement_delay`` in control steps.
        measurements, measured_actions: the env's queues, oldest (the delayed reading and
            the wrench applied over the interval that ended with it) first.
        readings: the sensor suite's raw readings.
        plant, kin: the plant and its report after the step.
        reference: the reference state (8) at ``time``.
        sample: the disturbance held over the step.
        delta: ``Delta`` (N, Nm) and ``Delta / M`` on ``[x, y, z, psi]``
            (:meth:`auv_gym.observer.Observer.delta`).
        applied: the applied (clipped) wrench; ``clipped`` whether the action was clipped.

    Every array is fresh: nothing in it is the env's own state.
    """
    # delta, delta_accel, action, disturbance_wrench, current: views of one fresh array
    v = np.array([*delta, *applied, *sample.wrench.tolist(), *sample.current.tolist()])
    meas = measurements[0].copy()  # measured_state and measured_acceleration
    eta = kin.eta
    info = {
        "time": time,
        "state": kin.x8,
        "eta": eta,
        "nu": kin.nu,
        "nu_dot": kin.nu_dot,
        "measured_state": meas[:8],
        "measurement_time": max(0.0, time - (len(measurements) - 1) * control_period),
        "measured_acceleration": meas[8:12],
        "measured_action": measured_actions[0].copy(),
        "measurement_age": min(step, measurement_delay),
        "sensors": dict(readings),  # fresh arrays at every measurement
        "delta": v[0:4],
        "delta_accel": v[4:8],
        "disturbance_wrench": v[12:16],
        "tether_wrench": kin.tether_wrench_4dof,
        "current": v[16:19],
        "reference": reference,
        "action": v[8:12],
        "action_clipped": clipped,
        "roll": float(eta[3]),
        "pitch": float(eta[4]),
    }
    if plant.thrusters:  # thrusts (8,) in N and the body wrench [X, Y, Z, K, M, N] they
        # produce at the end of the step, and whether any thruster hit its limit in the step
        info["thruster_forces"] = kin.thrust
        info["thrust_wrench"] = kin.thrust_wrench
        info["thrusters_saturated"] = plant.saturated_stages > 0
    if plant.tether_spec is not None:
        info["tether_tension"] = kin.tether_tension
        info["tether_shape"] = kin.tether_shape
    return info
