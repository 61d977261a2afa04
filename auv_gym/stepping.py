"""What a plant's stepping gives back, shared by its two sides (the reference
:class:`auv_gym.plant.PythonStepping` and the compiled
:class:`auv_gym.native_plant.CompiledStepping`): the :class:`Report` of a step, MuJoCo's
instability warnings and the failure they mean, and the :class:`Stepping` interface."""

from __future__ import annotations

from typing import NamedTuple, Protocol

import mujoco
import numpy as np

__all__ = ["UNSTABLE_WARNINGS", "Report", "Stepping", "unstable_message"]

#: MuJoCo's warnings that mean it reset the state (Plant.failure names them).
UNSTABLE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
)


class Report(NamedTuple):
    """The vehicle's motion and the tether's load after a step
    (:meth:`auv_gym.plant.Plant.report`)."""

    x8: np.ndarray  #: the 4-DOF state of eq. (10) ``[x, y, z, u, v, w, psi, r]``
    eta: np.ndarray  #: NED pose ``[x, y, z, phi, theta, psi]`` (m, rad)
    nu: np.ndarray  #: body FRD velocity ``[u, v, w, p, q, r]`` (m/s, rad/s)
    nu_dot: np.ndarray  #: body acceleration ``d nu / dt`` (m/s^2, rad/s^2)
    velocity_world: np.ndarray  #: world NED velocity of the CG (m/s)
    tether_wrench: np.ndarray  #: the tether's body wrench about the CG (N, Nm); zeros without
    tether_tension: float  #: its tension at the vehicle (N); 0 without
    tether_shape: np.ndarray  #: its points (segments + 1, 3), NED (m); (0, 3) without
    tether_wrench_4dof: np.ndarray  #: ``tether_wrench[[0, 1, 2, 5]]``, ``[X, Y, Z, N]``
    thrust: np.ndarray  #: the thrusts (8,) of the last callback (N)
    thrust_wrench: np.ndarray  #: the wrench they produce ``[X, Y, Z, K, M, N]`` (N, Nm)
    truth: np.ndarray  #: ``eta``, ``nu`` and ``velocity_world`` in one array (15,)


def unstable_message(names: list[str]) -> str:
    """:attr:`Plant.failure` for MuJoCo's instability warnings ``names``."""
    return (
        f"MuJoCo simulation unstable ({', '.join(names)}): it reset the state to the initial pose"
    )


class Stepping(Protocol):
    """One plant's stepping loop and report (:class:`auv_gym.plant.Plant` delegates)."""

    backend: str  #: ``"python"`` or ``"native"``

    def set_damping(self, d_lin: list[float]) -> None:
        """The plant's linear damping (6,) changed (N s/m, N m s/rad)."""

    def step(self, n_substeps: int) -> str | None:
        """``n_substeps`` physics steps and ``mj_forward``; why the state is meaningless
        after them, or None."""

    def forward(self) -> None:
        """``mj_forward`` with the hydrodynamics."""

    def report(self) -> Report:
        """The vehicle's motion and the tether's load as of the last step or forward."""
