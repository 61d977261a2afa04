"""Onboard attitude hold of the 6-DOF vehicle: a PD on roll and pitch toward level.

The real BlueROV2 Heavy is flown by ArduSub, which holds roll and pitch while the pilot (here:
the 4-DOF MPC) commands surge, sway, heave and yaw. ArduSub's stabiliser is a cascade: an
angle P loop ``rate_target = P_angle (angle_target - angle)`` feeding a rate PID whose
normalised output (1 = full stick) goes to the motor mixer. Its Sub defaults (ArduPilot,
``libraries/AC_AttitudeControl/AC_AttitudeControl_Sub.h``) are ``P_angle = 6.0 1/s`` and
rate ``P = 0.135, I = 0.09, IMAX = 0.444, D = 0.0036`` for roll and pitch. With the rate error
``e = -P_angle angle - rate`` (level target) and the tiny D left out::

    moment = u_full (P_rate e + I_state),   d I_state / dt = I_rate e,  |I_state| <= IMAX
           = -kp angle - kd rate + integral,
    kp = u_full P_rate P_angle,  kd = u_full P_rate,  ki = u_full I_rate,  i_max = u_full IMAX

with ``u_full`` the moment of a full normalised output. We take ``u_full`` as the largest pure
roll (pitch) moment the thruster allocation delivers within the T200 limits
(:data:`auv_gym.thrusters.ALLOCATION_PINV`): 35.1 Nm in roll, 19.3 Nm in pitch, which gives
``kp = 28.4 Nm/rad, kd = 4.73 Nm s/rad, ki = 3.15 Nm/rad, i_max = 15.6 Nm`` (roll) and
``kp = 15.6, kd = 2.61, ki = 1.74, i_max = 8.57`` (pitch). With the Table I inertias (rigid +
added) and the 1 cm metacentric height the PD loops have natural frequencies of 8.6 rad/s
(roll) and 6.8 rad/s (pitch) at damping ratios 0.70 and 0.69; the integrator trims a steady
moment (a tether's pull) out over about ``kp / (P_angle ki)`` = 1.5 s.

ArduSub runs this loop at 400 Hz, far above these frequencies, so the plant evaluates the PD
part continuously (at every integrator stage) and advances the slow integrator once per
physics step (explicit Euler), from the true attitude (an AHRS error of a few tenths of a
degree is far below the tilts that matter here). Angles are ZYX Euler roll ``phi`` and pitch
``theta``; rates are the body rates ``p, q``. ``ki = 0`` gives a pure PD.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from auv_gym.thrusters import ALLOCATION_PINV, MAX_FORWARD_THRUST, MAX_REVERSE_THRUST

__all__ = [
    "ARDUSUB_ANGLE_P",
    "ARDUSUB_RATE_I",
    "ARDUSUB_RATE_IMAX",
    "ARDUSUB_RATE_P",
    "AttitudeHold",
    "full_moment",
]

ARDUSUB_ANGLE_P = 6.0  # 1/s, AC_ATC_SUB_ANGLE_P
ARDUSUB_RATE_P = 0.135  # normalised output per rad/s, AC_ATC_SUB_RATE_RP_P
ARDUSUB_RATE_I = 0.090  # normalised output per rad, AC_ATC_SUB_RATE_RP_I
ARDUSUB_RATE_IMAX = 0.444  # normalised output, AC_ATC_SUB_RATE_RP_IMAX


def full_moment(axis: int) -> float:
    """Largest pure moment (Nm) about body ``axis`` (3 = roll, 4 = pitch) that the
    minimum-norm allocation produces with every thruster inside its T200 limits."""
    column = ALLOCATION_PINV[:, axis]
    scale = min(
        MAX_FORWARD_THRUST / c if c > 0 else -MAX_REVERSE_THRUST / c
        for c in column
        if abs(c) > 1e-12
    )
    return float(scale)


@dataclass(frozen=True)
class AttitudeHold:
    """Gains of the roll/pitch hold (Nm with angles in rad, rates in rad/s)::

        K = -kp_roll phi - kd_roll p + I_roll,    dI_roll/dt = ki_roll (-angle_p phi - p)
        M = -kp_pitch theta - kd_pitch q + I_pitch  (likewise), |I| <= i_max_*

    The default (:meth:`ardusub`) is ArduSub's stabiliser; see the module docstring.
    ``ki_* = 0`` makes it a PD.
    """

    kp_roll: float
    kd_roll: float
    kp_pitch: float
    kd_pitch: float
    ki_roll: float = 0.0
    ki_pitch: float = 0.0
    i_max_roll: float = 0.0
    i_max_pitch: float = 0.0
    angle_p: float = ARDUSUB_ANGLE_P

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(
                    f"AttitudeHold.{f.name} must be a finite number >= 0, got {value!r}"
                )

    @property
    def has_integral(self) -> bool:
        return (self.ki_roll > 0 and self.i_max_roll > 0) or (
            self.ki_pitch > 0 and self.i_max_pitch > 0
        )

    @classmethod
    def ardusub(cls, integral: bool = True) -> AttitudeHold:
        """ArduSub's Sub defaults turned into Nm with the thrusters' full moments
        (``integral=False``: the PD part only)."""
        roll, pitch = full_moment(3), full_moment(4)
        i = 1.0 if integral else 0.0
        return cls(
            kp_roll=roll * ARDUSUB_RATE_P * ARDUSUB_ANGLE_P,
            kd_roll=roll * ARDUSUB_RATE_P,
            kp_pitch=pitch * ARDUSUB_RATE_P * ARDUSUB_ANGLE_P,
            kd_pitch=pitch * ARDUSUB_RATE_P,
            ki_roll=i * roll * ARDUSUB_RATE_I,
            ki_pitch=i * pitch * ARDUSUB_RATE_I,
            i_max_roll=i * roll * ARDUSUB_RATE_IMAX,
            i_max_pitch=i * pitch * ARDUSUB_RATE_IMAX,
        )
