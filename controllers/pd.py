"""A PD tracking controller with model feed-forward: the classical baseline.

The wrench is computed in the body frame from the observation of
:class:`auv_gym.env.BlueROV2Env` (measured state and body-frame tracking error):

    tau = M (Kp e + Kd (nu_ref - nu)) - D(nu_ref) nu_ref - (W - B) e_z

with ``M`` the 4-DOF total inertia ``m - X_udot, ...`` (so the gains are accelerations per
metre), ``D`` the model's damping (feed-forward of the drag at the reference velocity) and the
net weight compensated in heave.
"""

from __future__ import annotations

import numpy as np

from auv_gym.params import VehicleParams

__all__ = ["PDController"]


class PDController:
    """Body-frame PD + feed-forward.

    Args:
        params: model parameters (inertia, damping, hydrostatics) for the feed-forward.
        kp: proportional gains (1/s^2) for ``[x, y, z, psi]``.
        kd: derivative gains (1/s) for ``[u, v, w, r]``.
    """

    def __init__(
        self,
        params: VehicleParams,
        kp: tuple[float, ...] = (4.0, 4.0, 4.0, 4.0),
        kd: tuple[float, ...] = (4.0, 4.0, 4.0, 4.0),
    ) -> None:
        self.params = params
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)

    def reset(self) -> None:
        """No internal state."""

    def __call__(self, obs: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """Wrench ``[X, Y, Z, Mz]`` (N, Nm) from an observation and the reference state (8,)."""
        p = self.params
        e = obs[8:12]  # body-frame position error and heading error at t (preview 0)
        psi_err = e[3]
        c, s = np.cos(psi_err), np.sin(psi_err)
        # Reference body velocity expressed in the vehicle's body frame.
        u_ref = np.array(
            [
                c * reference[3] - s * reference[4],
                s * reference[3] + c * reference[4],
                reference[5],
                reference[7],
            ]
        )
        nu = obs[[3, 4, 5, 7]]
        accel = self.kp * e + self.kd * (u_ref - nu)
        lin = np.array([p.X_u, p.Y_v, p.Z_w, p.N_r])
        quad = np.array([p.X_uc, p.Y_vc, p.Z_wc, p.N_rc])
        drag = (lin + quad * np.abs(u_ref)) * u_ref
        tau = p.mass_4dof * accel - drag
        tau[2] -= p.weight - p.buoyancy
        return tau
