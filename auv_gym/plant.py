"""The MuJoCo plant: BlueROV2 Heavy rigid body plus hydrodynamics applied at every RK4 stage.

World frame NED (MuJoCo's gravity is set along +z), body frame FRD with its origin at the CG.
:class:`Plant` holds the compiled model and its state, steps it and reads the vehicle's motion
back; the other parts live beside it:

* the model -- the MJCF scene, the vehicle's joints, the tether chain or cable -- is built by
  :mod:`auv_gym.scene`;
* the forces MuJoCo does not know -- damping, buoyancy, the commanded and disturbance
  wrenches, the exact added-mass correction -- are added inside MuJoCo's passive-force
  callback, at every integrator stage, by :mod:`auv_gym.hydrodynamics` (the Python
  reference) or by the compiled stepper of :mod:`auv_gym.native_plant` (the same arithmetic
  in C, with the stepping loop);
* stepping and the report are one interface with two sides, chosen once when the plant is
  built (:func:`auv_gym._build.twin_library` owns the fallback): :class:`PythonStepping`
  here, the reference, and :class:`auv_gym.native_plant.CompiledStepping`, its twin, whose
  layout's fill-in (:func:`auv_gym.native_plant.plant_constants`) sits next to the layout.

Joints. ``dofs=4``: slides along world x, y, z and a hinge about z (yaw), roll and pitch
locked -- a vector space, on which MuJoCo's RK4 is 4th order. ``dofs=6``: a free joint
(position and a unit quaternion), so no attitude is singular (ZYX Euler hinges break down at
+-90 deg pitch). MuJoCo's RK4 integrates the quaternion on the rotation group with the stage
angular velocities in the body frame; ``tests/test_attitude.py`` measures its order against a
fine-step quaternion RK4 written in the test (4th order in attitude and velocity).

Actuation. ``dofs=4`` applies the commanded wrench at the CG (the paper's model). ``dofs=6``
flies the vehicle like the real one: the commanded ``[X, Y, Z, Mz]`` plus the roll/pitch
moments of the onboard attitude hold (:mod:`auv_gym.autopilot`, optional) are allocated to the
8 thrusters, saturated at the T200 limits with attitude first
(:func:`auv_gym.thrusters.prioritise`), and the wrench ``B f`` of the saturated thrusts is
applied -- at every integrator stage, as ArduSub's 400 Hz loop is continuous at this scale.
Disturbance wrenches act directly on the body.

Failures. MuJoCo resets the state to the model's initial pose when it detects an
instability (bad qacc, qpos or qvel); :meth:`Plant.step` notices the warning and records a
reason in :attr:`Plant.failure` so that the environment ends the episode instead of
continuing from a silently teleported state.

The MuJoCo callback is process-global: plants register themselves in a table keyed by their
``MjModel`` and the callback dispatches, so any number of plants in one process step
independently; it is installed only for the duration of a plant's own MuJoCo calls
(:meth:`Plant.step`, :meth:`Plant.forward`), so other MuJoCo models in the process (e.g.
Gymnasium's) neither see it nor pay for it.

``asset_path``, ``SCENES`` (:mod:`auv_gym.scene`), ``RK4_STABILITY``, ``stability_speeds``,
``cross3`` and ``rotation_matrix`` (:mod:`auv_gym.hydrodynamics`) are importable from here too.
"""

from __future__ import annotations

import copy
import math
import weakref

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from auv_gym import hydrodynamics
from auv_gym._build import BACKENDS, twin_library
from auv_gym._validation import choice, finite_array, positive
from auv_gym.autopilot import AttitudeHold
from auv_gym.hydrodynamics import (
    RK4_STABILITY,
    Coefficients,
    cross3,
    rotation_matrix,
    stability_speeds,
    wrench6,
)
from auv_gym.native_plant import CompiledStepping, NativeStepper
from auv_gym.native_plant import library as native_library
from auv_gym.params import VehicleParams
from auv_gym.scene import SCENES, TetherIndices, asset_path, build_spec, tether_indices
from auv_gym.stepping import UNSTABLE_WARNINGS, Report, Stepping, unstable_message
from auv_gym.tether import CableSpec, TetherSpec
from auv_gym.thrusters import (
    ALLOCATION_PINV,
    MAX_FORWARD_THRUST,
    MAX_REVERSE_THRUST,
)

__all__ = [
    "BACKENDS",
    "RK4_STABILITY",
    "SCENES",
    "Plant",
    "asset_path",
    "cross3",
    "rotation_matrix",
    "stability_speeds",
]

_DOFS = (4, 6)
#: Interval (s) over which the cable's drag is held (see Plant._cable_drag).
CABLE_DRAG_HOLD = 0.01


# Process-wide dispatch table: id(MjModel) -> plant. Weak values: a dropped plant unregisters.
_PLANTS: weakref.WeakValueDictionary[int, Plant] = weakref.WeakValueDictionary()


def _passive_callback(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    plant = _PLANTS.get(id(model))
    if plant is not None and plant.model is model:
        plant._callback(data)


class Plant:
    """BlueROV2 Heavy in MuJoCo with exact added mass (see :mod:`auv_gym.hydrodynamics`).

    Args:
        params: vehicle parameters (mass, inertia, added mass, damping, hydrostatics).
        dofs: 4 (roll/pitch locked) or 6.
        scene: ``"open_water"`` or ``"pool"`` (3 x 5 x 4 m, walls and floor).
        timestep: physics step (s) of MuJoCo's RK4 integrator.
        tether: a tether to build from its anchor to the vehicle's stern: the spring chain
            (:class:`TetherSpec`), the physical cable (:class:`CableSpec`), or None.
        thrusters: fly through the 8 saturated thrusters (default: ``dofs == 6``; 6-DOF only)
            instead of applying the commanded wrench at the CG.
        attitude_hold: roll/pitch PD of the onboard autopilot (needs ``thrusters``), or None
            for a passive vehicle.
        backend: ``"native"``: the hydrodynamics and the stepping loop compiled to C
            (:mod:`auv_gym.native_plant`, built at first use; the same arithmetic as the
            Python code, tested to agree per step); ``"python"``: the Python reference;
            ``"auto"`` (default): the environment variable ``AUV_GYM_PHYSICS_BACKEND``
            (``native`` or ``python``) when set, else native when it can be built, else
            Python with a warning.
    """

    def __init__(
        self,
        params: VehicleParams,
        *,
        dofs: int = 4,
        scene: str = "open_water",
        timestep: float = 0.05,
        tether: TetherSpec | CableSpec | None = None,
        thrusters: bool | None = None,
        attitude_hold: AttitudeHold | None = None,
        backend: str = "auto",
    ) -> None:
        choice("dofs", dofs, _DOFS)
        choice("backend", backend, BACKENDS)
        thrusters = dofs == 6 if thrusters is None else bool(thrusters)
        if thrusters and dofs != 6:
            raise ValueError(
                "thruster-level actuation needs dofs=6 (dofs=4 applies the "
                "wrench at the CG, as the paper's model does)"
            )
        if attitude_hold is not None and not thrusters:
            raise ValueError("attitude_hold acts through the thrusters: it needs thrusters=True")
        if attitude_hold is not None and not isinstance(attitude_hold, AttitudeHold):
            raise ValueError(
                f"attitude_hold must be an AttitudeHold or None, got {attitude_hold!r}"
            )
        choice("scene", scene, SCENES)
        positive("timestep", timestep)
        self.params = params
        self.dofs = dofs
        self.scene = scene
        self.spec = build_spec(params, dofs, scene, timestep, tether)
        # The callback is off outside this plant's own MuJoCo calls (step, forward), also
        # while compiling: mj_setConst's passive call could not be dispatched anyway.
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        # the instability warnings' counters, looked up once (name, live view into data)
        self._unstable = [
            (mujoco.mjtWarning(w).name.removeprefix("mjWARN_"), self.data.warning[w])
            for w in UNSTABLE_WARNINGS
        ]
        self._rov = self.model.body("rov").id
        self._imu = self.model.site("imu").id
        self._qpos_adr = self.model.jnt_qposadr[self.model.body_jntadr[self._rov]]
        self._dof_adr = self.model.body_dofadr[self._rov]
        self._ndof = dofs  # x, y, z, yaw | x, y, z and the body rates p, q, r
        # live views of the vehicle's rows of data (each property access of MjData builds a
        # new array object: looked up once, read at every step)
        j = self._dof_adr
        self._v_xmat = self.data.xmat[self._rov]
        self._v_xpos = self.data.xpos[self._rov]
        self._v_qvel = self.data.qvel[j : j + dofs]
        self._v_qacc = self.data.qacc[j : j + dofs]
        self.tether_spec = tether
        self._tether: TetherIndices | None = (
            tether_indices(self.model, tether, params.rho) if tether is not None else None
        )

        # Per-axis constants of the hydrodynamics, in body FRD (K = M_A (M_RB + M_A)^-1, ...).
        self._coefficients = Coefficients.from_params(params)
        # Inputs held over a control step (see set_inputs), kept as floats for the callback.
        self._wrench = [0.0] * 6  # applied at the CG (4-DOF: thrust + disturbance)
        self._current = [0.0] * 3
        self.thrusters = thrusters
        self.attitude_hold = attitude_hold
        self._command = [0.0] * 6  # controller's wrench, through the thrusters (6-DOF)
        self._f_command = [0.0] * 8  # its minimum-norm thrusts
        self._gains = (
            (
                attitude_hold.kp_roll,
                attitude_hold.kd_roll,
                attitude_hold.kp_pitch,
                attitude_hold.kd_pitch,
            )
            if attitude_hold is not None
            else None
        )
        self._integral = attitude_hold is not None and attitude_hold.has_integral
        self.attitude_integral = [0.0, 0.0]  # the hold's integrator [I_roll, I_pitch] (Nm)
        self.thrust = [0.0] * 8  # thrusts of the last callback (N)
        self.thrust_wrench = [0.0] * 6  # the wrench they produce (N, Nm)
        self.saturated_stages = 0  # callbacks with a thruster at its limit since the last step
        self.failure: str | None = None  # why the last step failed (MuJoCo instability)
        self._psi = 0.0  # last reported heading, to keep psi continuous in 6-DOF
        self._f_min, self._f_max = -MAX_REVERSE_THRUST, MAX_FORWARD_THRUST
        self.speed_limits = stability_speeds(params, timestep)
        axes = (0, 1, 2, 5) if dofs == 4 else range(6)
        self._v_limit = float(min(self.speed_limits[:3]))
        self._w_limit = float(min(self.speed_limits[i] for i in axes if i >= 3))
        self._views = self._data_views(self.data)
        self._callback = self._apply_hydrodynamics_4dof if dofs == 4 else self._apply_hydrodynamics
        self._cable = isinstance(tether, CableSpec)
        if self._cable:
            self._drag_every = max(1, round(CABLE_DRAG_HOLD / timestep))
        self._backend_request = backend
        lib = twin_library(backend, native_library)
        #: the stepping loop and report: the Python reference or its compiled twin
        self._stepping: Stepping = (
            PythonStepping(self) if lib is None else CompiledStepping(lib, self)
        )
        #: ``"native"`` or ``"python"`` -- the stepping in use
        self.backend = self._stepping.backend
        _PLANTS[id(self.model)] = self

    def set_extra_damping(self, linear: np.ndarray) -> None:
        """Add body-frame linear damping ``linear`` (6,) N s/m (N m s/rad) to the plant's own
        ``[X_u, Y_v, Z_w, K_p, M_q, N_r]`` (negative opposes the motion relative to the water),
        acting at every integrator stage; zeros restore the parameters' damping. The
        controller's model is not told: it is an unmodelled force, seen in ``info["delta"]``."""
        extra = np.asarray(linear, dtype=float).reshape(-1)
        if extra.shape != (6,) or not np.all(np.isfinite(extra)):
            raise ValueError(f"extra damping must be 6 finite numbers, got {linear!r}")
        self._coefficients.d_lin = (self.params.linear_damping + extra).tolist()
        self._stepping.set_damping(self._coefficients.d_lin)

    def _cable_drag(self) -> None:
        """Quadratic drag on the cable's vertices (see :class:`CableSpec`): across and along
        the local tangent, from the velocity through the water.

        Set into ``qfrc_applied`` and held over :data:`CABLE_DRAG_HOLD` s of physics steps (a
        first-order hold): the drag on a 7.6 mm cable is ~0.01-0.1 N per vertex, its damping
        rate ``rho d l cd |v| / m_vertex`` ~100/s at 1 m/s stays well inside the hold's
        stability, and evaluating it at every RK4 stage in Python would halve the pool's speed.
        """
        t, d = self._tether, self.data
        if t is None:
            raise RuntimeError("Plant._cable_drag runs only with a cable (self._tether is set)")
        pts = self.tether_shape()
        tangent = pts[2:] - pts[:-2]
        tangent /= np.sqrt(np.einsum("ij,ij->i", tangent, tangent))[:, None]
        vel = d.qvel[t.vertex_dofs].reshape(-1, 3) - self._current
        along = np.einsum("ij,ij->i", vel, tangent)
        v_n = vel - along[:, None] * tangent
        k_n, k_t = t.drag
        speed_n = np.sqrt(np.einsum("ij,ij->i", v_n, v_n))
        force = -(k_n * speed_n)[:, None] * v_n - (k_t * np.abs(along) * along)[:, None] * tangent
        d.qfrc_applied[t.vertex_dofs] = force.ravel()

    # ------------------------------------------------------------------ state access
    def set_state(self, eta: ArrayLike, nu: ArrayLike) -> None:
        """Set pose and velocity and recompute everything (``mj_forward``).

        Args:
            eta: ``[x, y, z, phi, theta, psi]`` NED position (m) and ZYX Euler angles (rad);
                roll and pitch must be zero when ``dofs=4``.
            nu: ``[u, v, w, p, q, r]`` body FRD velocity (m/s, rad/s).

        Raises:
            ValueError: for values that are not finite, or roll/pitch in 4-DOF mode.
        """
        eta = np.asarray(eta, dtype=float)
        nu = np.asarray(nu, dtype=float)
        if (
            eta.shape != (6,)
            or nu.shape != (6,)
            or not (np.all(np.isfinite(eta)) and np.all(np.isfinite(nu)))
        ):
            raise ValueError("set_state needs eta and nu of 6 finite numbers each")
        d, a, j = self.data, self._qpos_adr, self._dof_adr
        mujoco.mj_resetData(self.model, d)  # no passive call
        rot = rotation_matrix(eta[3], eta[4], eta[5])
        if self.dofs == 4:
            if abs(eta[3]) > 0 or abs(eta[4]) > 0 or abs(nu[3]) > 0 or abs(nu[4]) > 0:
                raise ValueError("dofs=4 locks roll and pitch: phi, theta, p, q must be zero")
            d.qpos[a : a + 3] = eta[:3] - self.model.body_pos[self._rov]
            d.qvel[j : j + 3] = rot @ nu[:3]
            d.qpos[a + 3] = eta[5]
            d.qvel[j + 3] = nu[5]
        else:
            d.qpos[a : a + 3] = eta[:3]  # a free joint's position is absolute
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, rot.ravel())
            d.qpos[a + 3 : a + 7] = quat
            d.qvel[j : j + 3] = rot @ nu[:3]  # world-frame linear velocity
            d.qvel[j + 3 : j + 6] = nu[3:]  # body-frame angular velocity
        self._psi = float(eta[5])
        self.failure = None
        self.attitude_integral = [0.0, 0.0]
        if self._tether is not None:
            self._lay_tether(eta[:3] + rot @ self.model.site_pos[self._tether.attach_site])
        self.forward()

    def _lay_tether(self, attach: np.ndarray) -> None:
        """Place the tether vertices on the straight line from the anchor to ``attach``.

        Raises:
            ValueError: if ``attach`` is more than twice the tether's length from the anchor
                (the vehicle would start far out of the tether's reach).
        """
        tether = self._tether
        if tether is None:
            raise RuntimeError("Plant._lay_tether runs only with a tether (self._tether is set)")
        t = tether.spec
        reach = float(np.linalg.norm(attach - t.anchor))
        if reach > 2.0 * t.length:
            raise ValueError(
                f"the tether attachment starts {reach:.3g} m from the anchor "
                f"{t.anchor.tolist()}, more than twice the tether's length "
                f"{t.length:g} m: move the anchor or the start"
            )
        for i in range(t.segments - 1):
            body = self.model.body(f"tether_v{i}")
            adr = self.model.jnt_qposadr[body.jntadr[0]]
            frac = (i + 1) / t.segments
            target = (1 - frac) * t.anchor + frac * attach
            self.data.qpos[adr : adr + 3] = target - self.model.body_pos[body.id]

    @property
    def native(self) -> NativeStepper | None:
        """The compiled stepper (its array is what a compiled reader binds to), or None."""
        return getattr(self._stepping, "native", None)

    @property
    def rotation(self) -> np.ndarray:
        """Body-to-world rotation matrix (3, 3)."""
        return self.data.xmat[self._rov].reshape(3, 3)

    @property
    def position(self) -> np.ndarray:
        """NED position of the CG (m), shape (3,)."""
        return self.data.xpos[self._rov].copy()

    @property
    def velocity_world(self) -> np.ndarray:
        """World NED velocity of the CG (m/s), shape (3,)."""
        return self.data.qvel[self._dof_adr : self._dof_adr + 3].copy()

    @property
    def nu(self) -> np.ndarray:
        """Body FRD velocity ``[u, v, w, p, q, r]`` (m/s, rad/s)."""
        return self.kinematics()[2]

    @property
    def euler(self) -> np.ndarray:
        """ZYX Euler angles ``[phi, theta, psi]`` (rad), psi continuous in 4-DOF mode."""
        return self.kinematics()[1][3:]

    def state8(self) -> np.ndarray:
        """The paper's 4-DOF state (eq. (10)) ``[x, y, z, u, v, w, psi, r]``."""
        return self.kinematics()[0]

    def nu_dot(self) -> np.ndarray:
        """Body acceleration ``d nu / dt`` (6,) at the current state and inputs."""
        return self.kinematics()[3]

    def kinematics(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Everything about the vehicle's motion at once (needs ``mj_forward`` to have run, as
        :meth:`step` and :meth:`set_state` do).

        Returns:
            ``(x8, eta, nu, nu_dot)``: the 4-DOF state of eq. (10); pose ``[x, y, z, phi,
            theta, psi]`` (m, rad, ZYX Euler, psi continuous in 4-DOF mode); body velocity
            ``[u, v, w, p, q, r]``; body acceleration ``d nu / dt`` (m/s^2, rad/s^2).
        """
        d, n = self.data, self._ndof
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._v_xmat.tolist()
        x, y, z = self._v_xpos.tolist()
        qv = self._v_qvel.tolist()
        qa = self._v_qacc.tolist()
        if n == 6:
            p, q, r = qv[3:]  # a free joint's angular velocity is in the body frame
            pd, qd, rd = qa[3:]
            phi = math.atan2(r21, r22)
            theta = -math.asin(max(-1.0, min(1.0, r20)))
            # Heading continuous across +-pi (as the 4-DOF yaw hinge is): nearest branch to
            # the last reported heading (calls between two steps return the same value).
            psi = math.atan2(r10, r00)
            psi += 2.0 * math.pi * round((self._psi - psi) / (2.0 * math.pi))
            self._psi = psi
        else:
            p = q = pd = qd = 0.0
            r, rd = qv[3], qa[3]
            phi = theta = 0.0
            psi = float(d.qpos[self._qpos_adr + 3])
        u = r00 * qv[0] + r10 * qv[1] + r20 * qv[2]
        v = r01 * qv[0] + r11 * qv[1] + r21 * qv[2]
        w = r02 * qv[0] + r12 * qv[1] + r22 * qv[2]
        # d/dt (R^T v_world) = R^T a_world - omega x (R^T v_world)
        ud = r00 * qa[0] + r10 * qa[1] + r20 * qa[2] - (q * w - r * v)
        vd = r01 * qa[0] + r11 * qa[1] + r21 * qa[2] - (r * u - p * w)
        wd = r02 * qa[0] + r12 * qa[1] + r22 * qa[2] - (p * v - q * u)
        return (
            np.array([x, y, z, u, v, w, psi, r]),
            np.array([x, y, z, phi, theta, psi]),
            np.array([u, v, w, p, q, r]),
            np.array([ud, vd, wd, pd, qd, rd]),
        )

    def report(self) -> Report:
        """Everything the env reads after a step, at once: :meth:`kinematics`,
        :attr:`velocity_world`, :meth:`tether_load` and :meth:`tether_shape` (the same
        values, the heading's branch advanced as :meth:`kinematics` advances it), as of the
        last :meth:`step` or :meth:`forward`; the compiled plant computes them inside those
        calls. The arrays are fresh (views into one new array, none shared with the plant)."""
        return self._stepping.report()

    def _tether_pull_world(self) -> np.ndarray:
        """World force (3,) of the tether's tendons on the attachment (N)."""
        d, m, t = self.data, self.model, self._tether
        if t is None:
            raise RuntimeError(
                "Plant._tether_pull_world runs only with a tether (self._tether is set)"
            )
        sx, sy, sz = d.site_xpos[t.attach_site].tolist()
        fx = fy = fz = 0.0
        for tendon, far in t.pulls:
            stretch = float(d.ten_length[tendon] - m.tendon_lengthspring[tendon, 1])
            x, y, z = d.site_xpos[far].tolist()
            vx, vy, vz = x - sx, y - sy, z - sz
            dist = math.sqrt(vx * vx + vy * vy + vz * vz)
            if stretch > 0.0 and dist > 0.0:
                k = float(m.tendon_stiffness[tendon]) * stretch
                fx += k * vx / dist
                fy += k * vy / dist
                fz += k * vz / dist
        return np.array([fx, fy, fz])

    def tether_load(self) -> tuple[np.ndarray, float]:
        """:meth:`tether_wrench` and :meth:`tether_tension` from one evaluation of the pull
        (written with floats: this runs at every step of the pool env)."""
        if self._tether is None:
            return np.zeros(6), 0.0
        d = self.data
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = d.xmat[self._rov].tolist()
        fx, fy, fz = self._tether_pull_world().tolist()
        ax, ay, az = (d.site_xpos[self._tether.attach_site] - d.xpos[self._rov]).tolist()
        # body frame: R^T (force), R^T (arm), then the moment arm x force about the CG
        f0, f1, f2 = (
            r00 * fx + r10 * fy + r20 * fz,
            r01 * fx + r11 * fy + r21 * fz,
            r02 * fx + r12 * fy + r22 * fz,
        )
        a0, a1, a2 = (
            r00 * ax + r10 * ay + r20 * az,
            r01 * ax + r11 * ay + r21 * az,
            r02 * ax + r12 * ay + r22 * az,
        )
        wrench = np.array([f0, f1, f2, a1 * f2 - a2 * f1, a2 * f0 - a0 * f2, a0 * f1 - a1 * f0])
        return wrench, math.sqrt(fx * fx + fy * fy + fz * fz)

    def tether_wrench(self) -> np.ndarray:
        """Ground-truth pull of the tether on the vehicle as a body wrench ``[X, Y, Z, K, M, N]``
        (N, Nm) about the CG; zeros without a tether."""
        return self.tether_load()[0]

    def tether_tension(self) -> float:
        """Tension of the tether at the vehicle (N); 0 without a tether."""
        return self.tether_load()[1]

    def tether_shape(self) -> np.ndarray:
        """Points (segments + 1, 3) of the tether from the anchor to the attachment (m, NED);
        empty without a tether."""
        if self._tether is None:
            return np.zeros((0, 3))
        t, d = self._tether, self.data
        return np.concatenate(
            (t.spec.anchor[None], d.xpos[t.vertex_bodies], d.site_xpos[t.attach_site][None])
        )

    # ------------------------------------------------------------------ stepping
    def set_inputs(
        self,
        wrench: np.ndarray,
        current: np.ndarray | None = None,
        disturbance: np.ndarray | None = None,
    ) -> None:
        """Hold a commanded body wrench, a water current and a disturbance until the next call.

        Args:
            wrench: ``[X, Y, Z, Mz]`` or ``[X, Y, Z, K, M, N]`` body FRD wrench about the CG
                (N, Nm) commanded by the controller: applied at the CG, or through the
                saturated thrusters (plus the attitude hold) when ``thrusters`` is on.
                Re-rotated at every stage.
            current: world NED water velocity (m/s), or None for still water.
            disturbance: ``[X, Y, Z, Mz]`` or 6-D body wrench (N, Nm) acting on the body
                directly (not through the thrusters), or None.
        """
        wr = wrench6("wrench", wrench)
        dist = [0.0] * 6 if disturbance is None else wrench6("disturbance", disturbance)
        if current is not None:
            cur = finite_array("current (m/s)", np.ravel(current), (3,))
            self._current = cur.tolist()
        self._hold6(wr, dist)

    def hold(
        self, wrench4: list[float], current: list[float], disturbance4: list[float] | None = None
    ) -> None:
        """Unchecked :meth:`set_inputs` for callers that validated already (the env's hot
        path): ``wrench4 = [X, Y, Z, Mz]`` commanded (N, Nm), ``current`` world NED (m/s),
        ``disturbance4`` the same layout as ``wrench4``, acting on the body directly."""
        self._current = current
        x, y, z, mz = wrench4
        dx, dy, dz, dmz = disturbance4 or (0.0, 0.0, 0.0, 0.0)
        self._hold6([x, y, z, 0.0, 0.0, mz], [dx, dy, dz, 0.0, 0.0, dmz])

    def _hold6(self, command: list[float], disturbance: list[float]) -> None:
        if not self.thrusters:  # the sum is the same float as numpy's (applied + wrench)
            self._wrench = [a + b for a, b in zip(command, disturbance, strict=True)]
            return
        self._command = command
        self._f_command = ALLOCATION_PINV.dot(command).tolist()  # BLAS gemv, as ``@``
        self._wrench = disturbance

    def step(self, n_substeps: int = 1) -> None:
        """Advance ``n_substeps`` physics steps holding the inputs of :meth:`set_inputs`,
        then ``mj_forward`` so that sensors and :meth:`nu_dot` refer to the new state.

        If MuJoCo reports an instability (it then resets the state to the model's initial
        pose), :attr:`failure` names it; the state is then meaningless.

        The compiled step starts its first physics step from MuJoCo's velocity stage when the
        qpos is the one its last ``mj_forward`` saw (the position stage would give the same
        floats); after editing position-dependent *model* fields between steps, call
        :meth:`forward`.
        """
        self.saturated_stages = 0
        self.failure = self._stepping.step(n_substeps)

    def _step_python(self, n_substeps: int) -> None:
        """The reference stepping loop: the Python callback at every integrator stage."""
        mujoco.set_mjcb_passive(_passive_callback)
        try:
            if self._integral or self._cable:  # once per physics step: integrator, drag
                for k in range(n_substeps):
                    if self._cable and k % self._drag_every == 0:
                        self._cable_drag()
                    mujoco.mj_step(self.model, self.data)
                    if self._integral:
                        self._advance_integral()
            else:
                mujoco.mj_step(self.model, self.data, nstep=n_substeps)
            mujoco.mj_forward(self.model, self.data)
        finally:
            mujoco.set_mjcb_passive(None)

    def _advance_integral(self) -> None:
        """Explicit Euler step of the attitude hold's integrator (ArduSub's rate-loop I term,
        clamped to its IMAX) from the attitude and rates at the end of a physics step."""
        d, a, j, hold = self.data, self._qpos_adr, self._dof_adr, self.attitude_hold
        if hold is None:
            raise RuntimeError(
                "Plant._advance_integral runs only with an integrating attitude hold "
                "(self._integral)"
            )
        qw, qx, qy, qz = d.qpos[a + 3 : a + 7].tolist()
        p, q = d.qvel[j + 3 : j + 5].tolist()
        phi = math.atan2(2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy))
        theta = -math.asin(max(-1.0, min(1.0, 2.0 * (qx * qz - qw * qy))))
        h = self.model.opt.timestep
        i_roll, i_pitch = self.attitude_integral
        i_roll += h * hold.ki_roll * (-hold.angle_p * phi - p)
        i_pitch += h * hold.ki_pitch * (-hold.angle_p * theta - q)
        self.attitude_integral = [
            max(-hold.i_max_roll, min(hold.i_max_roll, i_roll)),
            max(-hold.i_max_pitch, min(hold.i_max_pitch, i_pitch)),
        ]

    def divergence(self, current: list[float] | None = None) -> str | None:
        """Why the state is beyond what the integrator can follow, or None.

        Quadratic damping makes the dynamics stiffer with speed: the RK4 step of size ``h``
        is unstable once ``h |d(force)/d(speed)| / mass`` leaves RK4's stability interval
        (:func:`stability_speeds`; at 0.05 s, about 8 m/s in sway). Beyond it the simulation
        is numerical noise, so it is reported here (speed relative to the water ``current``,
        world NED m/s, and body rates).
        """
        vx, vy, vz, *rates = self._v_qvel.tolist()
        cx, cy, cz = current or (0.0, 0.0, 0.0)
        speed = math.sqrt((vx - cx) ** 2 + (vy - cy) ** 2 + (vz - cz) ** 2)
        rate = math.sqrt(sum(w * w for w in rates))
        return self._beyond_limits(speed, rate)

    def _beyond_limits(self, speed: float, rate: float) -> str | None:
        """:meth:`divergence` for a speed through the water (m/s) and a body-rate norm
        (rad/s)."""
        if not (math.isfinite(speed) and math.isfinite(rate)):
            return "state not finite"
        if speed > self._v_limit:
            return (
                f"speed through the water {speed:.3g} m/s beyond {self._v_limit:.3g} m/s, "
                f"where the {self.model.opt.timestep:g} s RK4 step becomes unstable"
            )
        if rate > self._w_limit:
            return (
                f"angular rate {rate:.3g} rad/s beyond {self._w_limit:.3g} rad/s, where the "
                f"{self.model.opt.timestep:g} s RK4 step becomes unstable"
            )
        return None

    def forward(self) -> None:
        """Recompute everything at the current state and inputs (``mj_forward``, with the
        hydrodynamics). Use this, not ``mujoco.mj_forward``: the plant's MuJoCo callback is
        installed only during its own calls, so other models in the process run at full
        speed and never see it."""
        self._stepping.forward()

    # ------------------------------------------------------------------ copying
    _STATE_FIELDS = (
        "_wrench",
        "_current",
        "_command",
        "_f_command",
        "thrust",
        "thrust_wrench",
        "saturated_stages",
        "failure",
        "_psi",
        "attitude_integral",
    )

    def __getstate__(self) -> dict:
        """Pickle / deepcopy: the constructor's arguments and the simulation state (the
        compiled model and its registration in the callback table are rebuilt on load)."""
        d = self.data
        return {
            "args": dict(
                params=self.params,
                dofs=self.dofs,
                scene=self.scene,
                timestep=float(self.model.opt.timestep),
                tether=self.tether_spec,
                thrusters=self.thrusters,
                attitude_hold=self.attitude_hold,
                backend=self._backend_request,
            ),
            "data": {
                name: getattr(d, name).copy()
                for name in ("qpos", "qvel", "act", "qfrc_applied", "qacc_warmstart")
            },
            "time": float(d.time),
            "fields": {name: copy.deepcopy(getattr(self, name)) for name in self._STATE_FIELDS},
        }

    def __setstate__(self, state: dict) -> None:
        type(self).__init__(self, **state["args"])
        for name, value in state["data"].items():
            getattr(self.data, name)[:] = value
        self.data.time = state["time"]
        for name, value in state["fields"].items():
            setattr(self, name, value)
        self.forward()

    def close(self) -> None:
        """Unregister from the callback table."""
        _PLANTS.pop(id(self.model), None)

    # ------------------------------------------------------------------ hydrodynamics
    def _data_views(self, d: mujoco.MjData) -> hydrodynamics.Views:
        """Views into ``d`` used by the callback: xmat of the vehicle, and its qvel,
        qfrc_passive, qfrc_applied, qfrc_bias entries (valid as long as ``d`` lives)."""
        j, n = self._dof_adr, self._ndof
        return (
            d.xmat[self._rov],
            d.qvel[j : j + n],
            d.qfrc_passive[j : j + n],
            d.qfrc_applied[j : j + n],
            d.qfrc_bias[j : j + n],
        )

    def _apply_hydrodynamics_4dof(self, d: mujoco.MjData) -> None:
        """The passive callback, 4-DOF: :func:`auv_gym.hydrodynamics.apply_4dof` with the
        held wrench and current."""
        views = self._views if d is self.data else self._data_views(d)
        hydrodynamics.apply_4dof(self._coefficients, views, self._wrench, self._current)

    def _apply_hydrodynamics(self, d: mujoco.MjData) -> None:
        """The passive callback, 6-DOF: :func:`auv_gym.hydrodynamics.apply_6dof` with the held
        disturbance, current and (``thrusters``) the saturated thrusters."""
        views = self._views if d is self.data else self._data_views(d)
        hydrodynamics.apply_6dof(
            self._coefficients,
            views,
            self._wrench,
            self._current,
            self._thrust if self.thrusters else None,
        )

    def _thrust(self, r20: float, r21: float, r22: float, p: float, q: float) -> list[float]:
        """Body wrench (6) of the saturated thrusters for the held command plus the attitude
        hold at this attitude and body rates (:func:`auv_gym.hydrodynamics.thrust`); records
        the thrusts."""
        f, tau, saturated = hydrodynamics.thrust(
            self._command,
            self._f_command,
            self._gains,
            self.attitude_integral,
            self._f_min,
            self._f_max,
            r20,
            r21,
            r22,
            p,
            q,
        )
        if saturated:
            self.saturated_stages += 1
        self.thrust = f
        self.thrust_wrench = tau
        return tau


class PythonStepping:
    """The reference stepping of a :class:`Plant`: MuJoCo's ``mj_step`` with the Python
    hydrodynamics as its passive callback (:mod:`auv_gym.hydrodynamics`), the report
    computed from ``MjData``. :class:`auv_gym.native_plant.CompiledStepping` is its twin."""

    backend = "python"

    def __init__(self, plant: Plant) -> None:
        self.plant = plant

    def set_damping(self, d_lin: list[float]) -> None:
        """The callback reads the plant's coefficients: nothing to hand over."""

    def step(self, n_substeps: int) -> str | None:
        """``n_substeps`` physics steps and ``mj_forward``; why the state is meaningless
        after them (MuJoCo's instability warnings, a speed past the RK4 limit), or None."""
        p = self.plant
        for _, counter in p._unstable:  # mj_resetData zeroes them too, then counts anew
            counter.number = 0
        p._step_python(n_substeps)
        bad = [name for name, counter in p._unstable if counter.number]
        return unstable_message(bad) if bad else p.divergence(p._current)

    def forward(self) -> None:
        """``mj_forward`` with the hydrodynamics."""
        mujoco.set_mjcb_passive(_passive_callback)
        try:
            mujoco.mj_forward(self.plant.model, self.plant.data)
        finally:
            mujoco.set_mjcb_passive(None)

    def report(self) -> Report:
        """:meth:`Plant.report` from the plant's properties."""
        p = self.plant
        x8, eta, nu, nu_dot = p.kinematics()
        wrench, tension = p.tether_load()
        return Report(
            x8,
            eta,
            nu,
            nu_dot,
            p.velocity_world,
            wrench,
            tension,
            p.tether_shape(),
            wrench[[0, 1, 2, 5]],
            np.array(p.thrust),
            np.array(p.thrust_wrench),
            np.concatenate((eta, nu, p.velocity_world)),
        )
