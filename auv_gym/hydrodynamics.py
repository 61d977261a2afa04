"""The plant's hydrodynamics, Python reference: what MuJoCo's passive-force callback adds.

World frame NED (MuJoCo's gravity is set along +z), body frame FRD with its origin at the CG.
MuJoCo's own fluid model is off; :func:`apply_4dof` and :func:`apply_6dof` add to
``qfrc_passive``, at every integrator stage:

* linear + quadratic damping ``D(nu_r) nu_r`` of the velocity relative to the water,
* buoyancy ``rho V g`` (up) at the centre of buoyancy ``(0, 0, z_b)``; gravity is MuJoCo's,
* the commanded body wrench (thrust + disturbance), re-rotated at each stage,
* added mass, exactly: MuJoCo only knows the rigid inertia ``M_RB``. With ``G`` the rigid-body
  wrench MuJoCo would accelerate with (``M_RB nu_dot = G``) and ``h`` the added-mass Coriolis
  ``C_A(nu_r) nu_r`` plus ``M_A`` times the current's apparent acceleration, the correction
  ``tau_c = -h - K (G - h)``, ``K = M_A (M_RB + M_A)^-1`` makes MuJoCo's acceleration equal
  ``(M_RB + M_A)^-1 (G - h)`` -- the Fossen model -- at every stage, so RK4 stays 4th order.
  (Feeding back ``-M_A`` times the previous acceleration diverges: sway added mass 18.5 kg
  exceeds the rigid 11.4 kg.)

Forces from MuJoCo's constraint solver (wall contacts) come after the passive stage and act
on the rigid inertia only; tether forces are tendon springs, i.e. passive, and do see the
added mass.

In 6-DOF with thrusters, :func:`thrust` allocates the command plus the attitude hold's
roll/pitch moments to the 8 thrusters and saturates them (attitude first), at every stage.

The compiled backend (:mod:`auv_gym.native_plant`) does the same arithmetic in C; the
:class:`auv_gym.plant.Plant` dispatches MuJoCo's process-global callback to these functions
when it runs the Python backend. Also here: the kinematic helpers the plant and the sensors
share (:func:`rotation_matrix`, :func:`cross3`) and the RK4 stability limits of the damping
(:func:`stability_speeds`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from auv_gym.params import VehicleParams
from auv_gym.thrusters import ALLOCATION, ALLOCATION_PINV, prioritise

__all__ = [
    "RK4_STABILITY",
    "Coefficients",
    "apply_4dof",
    "apply_6dof",
    "cross3",
    "rotation_matrix",
    "stability_speeds",
    "thrust",
    "wrench6",
]

#: Stability interval of classical RK4 on the negative real axis -- ``|lambda h| < 2.785``.
RK4_STABILITY = 2.785
_B = ALLOCATION.tolist()
_B_PINV_ROLL = ALLOCATION_PINV[:, 3].tolist()
_B_PINV_PITCH = ALLOCATION_PINV[:, 4].tolist()

#: The views into ``MjData`` the callback reads and writes, for the vehicle's dofs -- its
#: ``xmat`` (9,), ``qvel``, ``qfrc_passive``, ``qfrc_applied`` and ``qfrc_bias`` entries.
Views = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@dataclass(slots=True)
class Coefficients:
    """The per-axis constants of the callback, body FRD, as Python floats (written with
    floats: at 6-vector size several times faster than numpy).

    Attributes:
        m_a: diagonal of ``M_A`` ``[X_udot, ..., N_rdot]`` as added inertia (kg, kg m^2).
        k: diagonal of ``K = M_A (M_RB + M_A)^-1`` (dimensionless).
        d_lin: linear damping ``[X_u, Y_v, Z_w, K_p, M_q, N_r]`` (N s/m, N m s/rad; negative
            opposes the motion relative to the water).
        d_quad: quadratic damping (N s^2/m^2, N m s^2/rad^2; negative opposes the motion).
        mass: rigid-body mass ``m`` (kg).
        buoyancy: ``rho V g`` (N), acting up (-z NED) at the centre of buoyancy.
        z_b: z of the centre of buoyancy in body FRD (m); negative = above the CG.
        weight: ``m g`` (N), along +z (NED); MuJoCo's gravity is ``g`` too.
        inertia: ``(Ixx, Iyy, Izz)`` about the CG (kg m^2).
    """

    m_a: list[float]
    k: list[float]
    d_lin: list[float]
    d_quad: list[float]
    mass: float
    buoyancy: float
    z_b: float
    weight: float
    inertia: tuple[float, float, float]

    @classmethod
    def from_params(cls, params: VehicleParams) -> Coefficients:
        """The constants of ``params``."""
        m_rb = np.diag(params.M_RB)
        m_a = np.diag(params.M_A)
        return cls(
            m_a=m_a.tolist(),
            k=(m_a / (m_rb + m_a)).tolist(),
            d_lin=params.linear_damping.tolist(),
            d_quad=params.quadratic_damping.tolist(),
            mass=params.m,
            buoyancy=params.buoyancy,
            z_b=params.z_b,
            weight=params.m * params.g,
            inertia=(params.Ixx, params.Iyy, params.Izz),
        )


def apply_4dof(c: Coefficients, views: Views, wrench: list[float], current: list[float]) -> None:
    """:func:`apply_6dof` with roll and pitch locked (p = q = 0, R = Rz(psi)): the same
    terms, fewer of them -- this runs five times per control step.

    Args:
        c: the vehicle's constants.
        views: the vehicle's entries of ``MjData`` (:data:`Views`; 4 dofs: world x, y, z
            slides and the yaw hinge); ``qfrc_passive`` is added to in place.
        wrench: body wrench (6,) at the CG, commanded plus disturbance (N, Nm).
        current: world NED water velocity (3,) (m/s).
    """
    xmat, qvel, passive, applied, bias = views
    c_psi, s_psi = xmat[0], xmat[3]  # cos psi, sin psi
    xd, yd, zd, r = qvel.tolist()
    gen0, gen1, gen2, gen3 = (passive + applied - bias).tolist()
    u, v, w = c_psi * xd + s_psi * yd, c_psi * yd - s_psi * xd, zd
    cx, cy, cz = current
    uc, vc, wc = c_psi * cx + s_psi * cy, c_psi * cy - s_psi * cx, cz
    ur, vr, wr = u - uc, v - vc, w - wc
    dl, dq, tq = c.d_lin, c.d_quad, wrench
    # External body wrench: command + damping + buoyancy (vertical: no moment here).
    e0 = tq[0] + (dl[0] + dq[0] * abs(ur)) * ur
    e1 = tq[1] + (dl[1] + dq[1] * abs(vr)) * vr
    e2 = tq[2] + (dl[2] + dq[2] * abs(wr)) * wr - c.buoyancy
    e5 = tq[5] + (dl[5] + dq[5] * abs(r)) * r
    m = c.mass
    # Rigid-body effective wrench G (M_RB nu_dot = G); gen*: MuJoCo's generalised forces.
    G0 = c_psi * gen0 + s_psi * gen1 + e0 + m * r * v
    G1 = c_psi * gen1 - s_psi * gen0 + e1 - m * r * u
    G2 = gen2 + e2
    G5 = gen3 + e5
    # Added-mass Coriolis + apparent current acceleration (h of the module docstring).
    ma, k = c.m_a, c.k
    a0, a1 = ma[0] * ur, ma[1] * vr
    h0 = -r * a1 - ma[0] * r * vc
    h1 = r * a0 + ma[1] * r * uc
    h5 = ur * a1 - vr * a0
    t0 = e0 - h0 - k[0] * (G0 - h0)
    t1 = e1 - h1 - k[1] * (G1 - h1)
    t2 = e2 - k[2] * G2
    t5 = e5 - h5 - k[5] * (G5 - h5)
    passive += [c_psi * t0 - s_psi * t1, s_psi * t0 + c_psi * t1, t2, t5]


def thrust(
    command: list[float],
    f_command: list[float],
    gains: tuple[float, float, float, float] | None,
    integral: list[float],
    f_min: float,
    f_max: float,
    r20: float,
    r21: float,
    r22: float,
    p: float,
    q: float,
) -> tuple[list[float], list[float], bool]:
    """The saturated thrusters for the held command plus the attitude hold at this attitude.

    Args:
        command: the controller's body wrench (6,) (N, Nm).
        f_command: its minimum-norm thrusts ``B^+ command`` (8,) (N).
        gains: the attitude hold's ``(kp_roll, kd_roll, kp_pitch, kd_pitch)`` (Nm/rad,
            Nm s/rad), or None for none.
        integral: the hold's integrator ``[I_roll, I_pitch]`` (Nm).
        f_min, f_max: thrust limits (N; ``f_min < 0`` is the reverse limit).
        r20, r21, r22: the last row of the body-to-NED rotation matrix.
        p, q: body roll and pitch rates (rad/s).

    Returns:
        ``(f, tau, saturated)``: the thrusts (8,) (N), the body wrench (6,) ``B f`` they
        produce (N, Nm), and whether a thruster is at its limit.
    """
    k_att = m_att = 0.0
    if gains is not None:
        kp_r, kd_r, kp_p, kd_p = gains
        phi = math.atan2(r21, r22)
        theta = -math.asin(max(-1.0, min(1.0, r20)))
        i_roll, i_pitch = integral
        k_att = -kp_r * phi - kd_r * p + i_roll
        m_att = -kp_p * theta - kd_p * q + i_pitch
    f = [
        c + k_att * a + m_att * b
        for c, a, b in zip(f_command, _B_PINV_ROLL, _B_PINV_PITCH, strict=True)
    ]
    if max(f) <= f_max and min(f) >= f_min:
        # Inside every limit: B f = B B^+ tau = tau exactly (B has full row rank).
        cmd = command
        tau = [cmd[0], cmd[1], cmd[2], cmd[3] + k_att, cmd[4] + m_att, cmd[5]]
        return f, tau, False
    f_att = [k_att * a + m_att * b for a, b in zip(_B_PINV_ROLL, _B_PINV_PITCH, strict=True)]
    f = prioritise(f_att, f_command, f_min, f_max)[0]
    tau = [sum(b * x for b, x in zip(row, f, strict=True)) for row in _B]
    return f, tau, True


def apply_6dof(
    c: Coefficients,
    views: Views,
    wrench: list[float],
    current: list[float],
    thrusters: Callable[[float, float, float, float, float], list[float]] | None,
) -> None:
    """Add thrust, damping, buoyancy, disturbance and the added-mass correction to
    ``qfrc_passive`` (called by MuJoCo at every integrator stage); 6-DOF, free joint.

    Args:
        c: the vehicle's constants.
        views: the vehicle's entries of ``MjData`` (:data:`Views`; 6 dofs: world linear and
            body angular velocity); ``qfrc_passive`` is added to in place.
        wrench: body wrench (6,) acting directly on the body (N, Nm): the disturbance, plus
            the command when there are no thrusters.
        current: world NED water velocity (3,) (m/s).
        thrusters: ``(r20, r21, r22, p, q) -> B f`` the thrusters' body wrench (6,) (N, Nm)
            at this stage's attitude and rates (see :func:`thrust`), or None for none.

    Written with Python floats: at 6-vector size this is several times faster than numpy.
    """
    xmat, qvel, passive, applied, _bias = views
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = xmat.tolist()
    vx, vy, vz, p, q, r = qvel.tolist()  # world linear, body angular velocity
    # MuJoCo's own generalised forces so far (tether springs, user forces): world force on
    # the CG and body torque. qfrc_bias is not used: MuJoCo computes it *after* the
    # passive callback, so at an RK4 stage it still holds the previous stage's value (that
    # made the integration 1st order). Gravity and -omega x (I omega) are added here.
    gen0, gen1, gen2, gen3, gen4, gen5 = (passive + applied).tolist()
    gen2 += c.weight
    ix, iy, iz = c.inertia
    gen3 -= (iz - iy) * q * r
    gen4 -= (ix - iz) * r * p
    gen5 -= (iy - ix) * p * q
    # Body velocity (R^T v_world) and current in the body frame.
    u = r00 * vx + r10 * vy + r20 * vz
    v = r01 * vx + r11 * vy + r21 * vz
    w = r02 * vx + r12 * vy + r22 * vz
    cx, cy, cz = current
    uc = r00 * cx + r10 * cy + r20 * cz
    vc = r01 * cx + r11 * cy + r21 * cz
    wc = r02 * cx + r12 * cy + r22 * cz
    ur, vr, wr = u - uc, v - vc, w - wc
    nu_r = (ur, vr, wr, p, q, r)

    # External body wrench: thrust + disturbance + damping D(nu_r) nu_r + buoyancy at CB.
    dl, dq, dist = c.d_lin, c.d_quad, wrench
    tau = thrusters(r20, r21, r22, p, q) if thrusters is not None else (0.0,) * 6
    ext = [tau[i] + dist[i] + (dl[i] + dq[i] * abs(nu_r[i])) * nu_r[i] for i in range(6)]
    buoy, zb = c.buoyancy, c.z_b
    fbx, fby, fbz = -buoy * r20, -buoy * r21, -buoy * r22  # R^T (0, 0, -B)
    ext[0] += fbx
    ext[1] += fby
    ext[2] += fbz
    ext[3] -= zb * fby  # (0, 0, z_b) x f_b
    ext[4] += zb * fbx

    # Rigid-body effective wrench G (M_RB nu_dot = G): R^T gen_lin - m omega x v, gen_ang.
    m = c.mass
    G = (
        ext[0] + r00 * gen0 + r10 * gen1 + r20 * gen2 - m * (q * w - r * v),
        ext[1] + r01 * gen0 + r11 * gen1 + r21 * gen2 - m * (r * u - p * w),
        ext[2] + r02 * gen0 + r12 * gen1 + r22 * gen2 - m * (p * v - q * u),
        ext[3] + gen3,
        ext[4] + gen4,
        ext[5] + gen5,
    )

    # h = C_A(nu_r) nu_r + M_A [omega x v_c; 0]  (Fossen's added-mass Coriolis, a = M_A nu_r)
    ma = c.m_a
    a0, a1, a2 = ma[0] * ur, ma[1] * vr, ma[2] * wr
    a3, a4, a5 = ma[3] * p, ma[4] * q, ma[5] * r
    h = (
        q * a2 - r * a1 + ma[0] * (q * wc - r * vc),
        r * a0 - p * a2 + ma[1] * (r * uc - p * wc),
        p * a1 - q * a0 + ma[2] * (p * vc - q * uc),
        vr * a2 - wr * a1 + q * a5 - r * a4,
        wr * a0 - ur * a2 + r * a3 - p * a5,
        ur * a1 - vr * a0 + p * a4 - q * a3,
    )
    k0, k1, k2, k3, k4, k5 = c.k
    h0, h1, h2, h3, h4, h5 = h
    t0 = ext[0] - h0 - k0 * (G[0] - h0)
    t1 = ext[1] - h1 - k1 * (G[1] - h1)
    t2 = ext[2] - h2 - k2 * (G[2] - h2)
    t3 = ext[3] - h3 - k3 * (G[3] - h3)
    t4 = ext[4] - h4 - k4 * (G[4] - h4)
    t5 = ext[5] - h5 - k5 * (G[5] - h5)
    passive += (
        r00 * t0 + r01 * t1 + r02 * t2,  # world force
        r10 * t0 + r11 * t1 + r12 * t2,
        r20 * t0 + r21 * t1 + r22 * t2,
        t3,
        t4,
        t5,  # body torque
    )


def stability_speeds(params: VehicleParams, timestep: float) -> np.ndarray:
    """Per axis ``[u, v, w, p, q, r]``, the speed (m/s, rad/s) above which one RK4 step of
    ``timestep`` s is unstable under the axis' damping: the damping's slope
    ``|D_lin| + 2 |D_quad| |nu|`` divided by the axis' total inertia must stay below
    ``RK4_STABILITY / h``. ``inf`` for an axis without quadratic damping (if its linear part
    is stable), 0 if the linear damping alone is too stiff."""
    mass = np.diag(params.M_RB) + np.diag(params.M_A)
    lin, quad = np.abs(params.linear_damping), np.abs(params.quadratic_damping)
    budget = RK4_STABILITY * mass / timestep - lin
    with np.errstate(divide="ignore", invalid="ignore"):
        limit = np.where(quad > 0, budget / (2.0 * quad), np.inf)
    return np.where(budget > 0, limit, 0.0)


def wrench6(name: str, value: np.ndarray) -> list[float]:
    """A 4-D ``[X, Y, Z, Mz]`` or 6-D body wrench as 6 floats; ValueError naming ``name``."""
    wr = np.asarray(value, dtype=float).ravel()
    if wr.shape == (4,):
        wr = np.array([wr[0], wr[1], wr[2], 0.0, 0.0, wr[3]])
    if wr.shape != (6,) or not np.all(np.isfinite(wr)):
        raise ValueError(f"{name} must be 4 or 6 finite numbers (N, Nm), got {value!r}")
    return wr.tolist()


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of two 3-vectors (the same floats), without its generic-axis overhead."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def rotation_matrix(phi: float, theta: float, psi: float) -> np.ndarray:
    """ZYX Euler angles (rad) -> body-to-NED rotation matrix."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ]
    )
