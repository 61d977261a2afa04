"""Gymnasium environment: BlueROV2 Heavy trajectory tracking under disturbances (MuJoCo).

The env composes parts with one job each: its configuration (:mod:`auv_gym.config`, which
checks every keyword), the MuJoCo plant (:mod:`auv_gym.plant`), the sensor suite
(:mod:`auv_gym.sensors`), the observation, reward and ground truth of each step
(:mod:`auv_gym.observer`), the step's ``info`` (:mod:`auv_gym.info`) and rendering
(:mod:`auv_gym.rendering`), the episode's start and end (:mod:`auv_gym.episode`). What
stays here is the Gymnasium API: spaces, ``reset``, ``step``, ``set_task`` and pickling.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from auv_gym.config import DAMPING_NAMES, OBSERVATION_EXTRAS, RENDER_MODES, EnvConfig
from auv_gym.disturbances import Disturbance
from auv_gym.episode import POOL_HALF_EXTENT, episode_steps, initial_state, termination_reason
from auv_gym.info import step_info
from auv_gym.observer import ReferenceRows, make_observer, observation_extras
from auv_gym.params import get_params
from auv_gym.plant import Plant
from auv_gym.rendering import Renderer
from auv_gym.sensors import SensorSuite, make_sensor_spec
from auv_gym.thrusters import wrench_limits
from auv_gym.trajectories import Trajectory

__all__ = ["OBSERVATION_EXTRAS", "POOL_HALF_EXTENT", "BlueROV2Env", "EnvConfig"]


class BlueROV2Env(gym.Env):
    """BlueROV2 Heavy tracking a reference trajectory in MuJoCo, with disturbances.

    .. rubric:: Description

    A MuJoCo model of the Blue Robotics BlueROV2 Heavy (8 thrusters) with the hydrodynamics of
    the paper's Table I: exact anisotropic added mass, linear + quadratic damping, buoyancy
    above the centre of gravity, Coriolis of rigid body and added mass (see
    :mod:`auv_gym.plant`). The task is to follow a reference trajectory (lemniscate, circle,
    helix, hover) while a disturbance (sine, combined sine, square wave, their sequence, ocean
    current, physical tether, the paper's profile) acts on the vehicle. World frame NED
    (z down), body frame FRD. With ``dofs=4`` roll and pitch are locked and the plant agrees
    with the paper's eqs. (1)-(8) and the action is applied at the CG. With ``dofs=6`` the
    vehicle is flown like the real one: roll and pitch are free (restoring moment from the
    1 cm CB-above-CG offset, quaternion attitude), the action goes through the 8 saturated
    T200 thrusters, and an onboard attitude hold (ArduSub's roll/pitch stabiliser,
    :mod:`auv_gym.autopilot`) keeps the vehicle level unless ``attitude_hold=False``.

    .. rubric:: Action Space

    ``Box(-a_max, a_max, (4,), float32)``: the body wrench ``[X, Y, Z, Mz]`` about the CG, in
    N, N, N, Nm, held for one control period. ``a_max`` (:func:`auv_gym.thrusters.wrench_limits`)
    is what the 8 T200 thrusters produce per axis: about 129.7, 129.7, 183.4 N and 34.6 Nm.
    Out-of-bounds actions are clipped (``info["action_clipped"]``); NaN/inf or a wrong shape
    raise ``ValueError``. RL agents usually wrap the env in ``gymnasium.wrappers.RescaleAction``.
    In 6-DOF the box is what the thrusters give per axis with an LP allocation; the plant's
    minimum-norm allocation with attitude priority may deliver less when saturated
    (``info["thrusters_saturated"]``, ``info["thrust_wrench"]`` = what was produced).

    .. rubric:: Observation Space

    ``Box(-inf, inf, (8 + 4 P + 4 E,), float64)``, measured (noise, delay) quantities, with
    ``P = len(preview_times)`` and ``E = len(observation_extras)``:

    ================== =========================================================== ==============
    index              quantity                                                    unit
    ================== =========================================================== ==============
    0-2                NED position ``x, y, z``                                    m
    3-5                body velocity ``u, v, w`` (DVL)                             m/s
    6                  heading ``psi``, wrapped to [-pi, pi)                       rad
    7                  yaw rate ``r``                                              rad/s
    8+4k .. 10+4k      reference minus position at ``t + preview_times[k]`` (body) m
    11+4k              reference heading minus heading there, wrapped              rad
    ``"acceleration"`` extra: body ``u_dot, v_dot, w_dot, r_dot`` (IMU)            m/s^2, rad/s^2
    ``"disturbance"``  extra: measured ``Delta``, eq. (9), Table I model           N, Nm
    ``"action"``       extra: the wrench applied over the last step (clipped)      N, Nm
    ================== =========================================================== ==============

    A history of observations is Gymnasium's ``FrameStackObservation`` (+
    ``FlattenObservation``), not an env keyword: ``auv-bench train-rl --frame-stack N``
    trains with the last N, and the RL adapter (``controllers.rl``) stacks them alike.

    .. rubric:: Info

    What the vehicle's sensors report (all a real controller could use): ``measured_state``
    (8, the observation's first 8 entries), ``measured_acceleration`` (4, body ``u_dot, v_dot,
    w_dot, r_dot``), ``measurement_time`` (s, when taken), ``measurement_age`` (control steps
    since then), ``measured_action`` (4, the wrench applied over the interval that ended when
    it was taken; zeros for the reset reading) and ``sensors`` (the raw readings). The
    simulator's ground truth: ``time``, ``state`` (8), ``eta``, ``nu``, ``nu_dot`` (6 each),
    ``delta`` (4, N/Nm, the lumped disturbance w.r.t. the plant's 4-DOF model) and
    ``delta_accel``, ``disturbance_wrench``, ``tether_wrench``, ``current``, ``reference``,
    ``action`` (applied, clipped), ``action_clipped``, ``roll``, ``pitch``, ``position_error``,
    ``reward_terms``; in 6-DOF the thruster keys, in the pool the tether's.
    ``controllers.measurement`` turns these into a controller's ``Measurement`` and ``Truth``.

    .. rubric:: Rewards

    ``reward = -(w_p |e_p|^2 + w_psi e_psi^2 + w_u |a / a_max|^2)`` with the true position error
    ``e_p`` (m) and heading error ``e_psi`` (rad) after the step, and the applied (clipped)
    action ``a``; defaults ``w_p = 1, w_psi = 0.1, w_u = 1e-3`` (``reward_weights``). The terms
    are in ``info["reward_terms"]``.

    .. rubric:: Starting State

    The reference state at ``t = 0`` (position, body velocity, heading, yaw rate), plus uniform
    noise of ``+-reset_noise_scale`` (m, m/s, rad) on each component; ``options={"state": x8}``
    sets the 4-DOF state ``[x, y, z, u, v, w, psi, r]`` instead; with ``dofs=6`` it may also
    be the 6-DOF state ``[x, y, z, phi, theta, psi, u, v, w, p, q, r]`` (ZYX Euler angles,
    body rates).

    .. rubric:: Episode End

    Terminated when the state is not finite, MuJoCo reports an unstable simulation (it would
    otherwise reset the vehicle silently), the position error exceeds
    ``max_position_error`` (m), or, in the pool, the vehicle's centre leaves the water (above
    the surface z = 0, or over a wall: the model has no free surface, so it holds only
    submerged); ``info["termination_reason"]`` says which. Truncated when
    ``t`` reaches the trajectory's duration.

    .. rubric:: Arguments

    ====================== ================ ========================================================
    argument               default          meaning
    ====================== ================ ========================================================
    ``trajectory``         ``"lemniscate"`` name in ``TRAJECTORIES`` or a ``Trajectory``
    ``trajectory_kwargs``  ``{}``           passed to the trajectory class
    ``disturbance``        ``"zero"``       name in ``DISTURBANCES``, a spec dict, a ``Disturbance``
    ``disturbance_kwargs`` ``{}``           to the factory, over a spec's keys; ranges allowed
    ``tether``             None             the scene's tether or cable spec, added to it
    ``params``             ``"table_i"``    plant: a name in ``PARAMETER_SETS`` or a dataclass
    ``unmodelled_damping`` None             body-frame linear damping added to the plant (below)
    ``dofs``               4                4 (roll/pitch locked) or 6
    ``attitude_hold``      True             6-DOF: True (ArduSub), False (passive), ``AttitudeHold``
    ``scene``              ``"open_water"`` or ``"pool"`` (3 x 5 x 4 m, walls)
    ``sensors``            ``"ideal"``      ``"ideal"``, ``"white"``, ``"bluerov2"``, ``SensorSpec``
    ``measurement_delay``  0                observation delay in control steps
    ``control_period``     0.05             s
    ``physics_timestep``   None             s; None: 0.05 open water, 0.01 pool; at most the period
    ``physics_backend``    ``"auto"``       ``"native"`` (compiled step), ``"python"``
    ``preview_times``      (0, 0.5, 1, 1.5) s ahead for the tracking-error features
    ``reward_weights``     see Rewards      dict with keys position, heading, effort
    ``max_position_error`` 2.0              m
    ``reset_noise_scale``  0.0              see Starting State
    ``observation_extras`` ()               of ``"acceleration"``, ``"disturbance"``, ``"action"``
    ``render_mode``        None             ``"rgb_array"`` or ``"human"``
    ``width``, ``height``  640, 480         image size (px)
    ====================== ================ ========================================================

    ``unmodelled_damping`` maps damping derivatives ``X_u, Y_v, Z_w, K_p, M_q, N_r`` to a
    value added to the plant's own (N s/m or N m s/rad, negative opposes the body-frame
    velocity relative to the water; at every integrator stage) or a declared range
    ``{"uniform": [low, high]}`` drawn at every reset (from a generator spawned from the
    reset's seed). The controllers' model does not have it: it is part of ``info["delta"]``.
    The reset ``info["unmodelled_damping"]`` gives the values in force. It stands for an
    unmodelled force opposing the motion identified on real runs (``pool-replica``).

    .. rubric:: Version History

    * v1 (2026-12-18): today's behaviour, held to the bit by golden rollouts
      (``tests/data/golden_v1.npz``, both backends). ``auv_gym/BlueROV2-v0`` and
      ``BlueROV2Pool-v0`` are retired (Gymnasium refuses them, naming v1). What changed
      within each id, and when: the *Version history* of the environment's documentation.
    """

    # An instance attribute with a class default, as gymnasium.Env declares it and its MuJoCo
    # envs use it: __init__ sets the env's own frame rate. Hence not a ClassVar (RUF012).
    metadata: dict[str, Any] = {  # noqa: RUF012
        "render_modes": list(RENDER_MODES),
        "render_fps": 20,
    }

    def __init__(self, config: EnvConfig | None = None, /, **kwargs: Any) -> None:
        """Build from ``config`` (an :class:`~auv_gym.config.EnvConfig`) and/or the keywords
        of the *Arguments* table (which replace the config's values)."""
        self.config = c = EnvConfig.make(config, **kwargs)  # checks every keyword
        self.trajectory = c.build_trajectory()
        self.disturbance = c.build_disturbance()
        self.params = get_params(c.params)
        self.unmodelled_damping = c.damping()
        self.sensor_spec = make_sensor_spec(c.sensors)
        self.reward_weights = c.weights()
        self.observation_extras = tuple(c.observation_extras)
        self.preview_times = np.asarray(c.preview_times, dtype=float)
        self.dofs, self.scene = c.dofs, c.scene
        self.control_period = c.control_period
        timestep, self.n_substeps = c.physics_step()
        self.measurement_delay = c.measurement_delay
        self.max_position_error = c.max_position_error
        self.reset_noise_scale = c.reset_noise_scale
        self.plant = Plant(
            self.params,
            dofs=c.dofs,
            scene=c.scene,
            timestep=timestep,
            tether=self.disturbance.tether(),
            attitude_hold=c.attitude_law(),
            backend=c.physics_backend,
        )
        low, high = wrench_limits()
        self.action_space = spaces.Box(
            low.astype(np.float32), high.astype(np.float32), dtype=np.float32
        )
        # Bounds as the float32 values the space holds, so an action at the bound is not clipped.
        self._bounds = (
            self.action_space.low.astype(np.float64).tolist(),
            self.action_space.high.astype(np.float64).tolist(),
        )
        n_obs = 8 + 4 * self.preview_times.size + 4 * len(self.observation_extras)
        self.observation_space = spaces.Box(-np.inf, np.inf, (n_obs,), dtype=np.float64)
        # One frame per control step, at its exact rate (a float: 0.5 for T = 2 s), in this
        # env's own metadata (the class default says 20 fps, T = 0.05 s).
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.control_period}
        self.render_mode = c.render_mode
        self.width, self.height = c.width, c.height
        self._renderer = Renderer(c.render_mode, c.width, c.height, self.trajectory)
        self.time = 0.0
        self._step_count = 0
        self._closed = False
        self._measurements: deque[np.ndarray] = deque(maxlen=c.measurement_delay + 1)
        # the wrench applied over the interval that ended with each reading in _measurements
        self._measured_actions: deque[np.ndarray] = deque(maxlen=c.measurement_delay + 1)
        self._sensors = SensorSuite(self.sensor_spec, self.params.g, c.physics_backend)
        self._nominal = get_params("table_i")  # the model of the 'disturbance' extra
        rows = ReferenceRows(self.trajectory, self.preview_times, self.control_period)
        high64 = self.action_space.high.astype(np.float64)
        self._observer = make_observer(
            c.physics_backend, rows, self.reward_weights, high64, self.params
        )
        self._observer.bind(self.plant, self._sensors, self.measurement_delay)

    @property
    def episode_steps(self) -> int:
        """Control steps after which :meth:`step` truncates the episode -- the first ``k`` with
        ``k * control_period >= trajectory.duration`` (the registered ids' ``TimeLimit``,
        :class:`TrajectoryTimeLimit`, follows it)."""
        return episode_steps(self.control_period, self.trajectory.duration)

    def set_task(
        self, trajectory: Trajectory | None = None, disturbance: Disturbance | None = None
    ) -> None:
        """Swap the reference and/or the disturbance between episodes (e.g. for domain
        randomisation); effective from the next :meth:`reset`. A disturbance with a physical
        tether changes the MuJoCo model, so it must match the current one."""
        if disturbance is not None:
            if disturbance.tether() != self.disturbance.tether():
                raise ValueError(
                    "set_task cannot change the tether (it is part of the model); "
                    "make a new environment instead"
                )
            self.disturbance = disturbance
        if trajectory is not None:
            if not isinstance(trajectory, Trajectory):
                raise ValueError(f"trajectory must be a Trajectory, got {type(trajectory)!r}")
            self.trajectory = trajectory
            self._observer.rows.set_trajectory(trajectory)
            self._renderer.set_trajectory(trajectory)

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: the state of *Starting State* (``options={"state": x}`` sets
        it), the disturbance, damping ranges and sensors drawn from ``seed``'s generator.
        Returns the first observation and ``info`` (see *Info*)."""
        super().reset(seed=seed)
        dist_rng, noise_rng = self.np_random.spawn(2)
        self.disturbance.reset(dist_rng)
        damping = self._draw_damping()
        self.time = 0.0
        self._step_count = 0
        state = (options or {}).get("state")
        reference = self.trajectory.reference(0.0)
        self.plant.set_state(
            *initial_state(state, self.dofs, reference, self.reset_noise_scale, self.np_random)
        )
        # The disturbance acting over the first step is already there at t = 0: the reset
        # measurement (and info["delta"]) see it, with zero thrust.
        self._sample = self.disturbance.sample(0.0, self.control_period)
        self.plant.hold(
            [0.0, 0.0, 0.0, 0.0], self._sample.current.tolist(), self._sample.wrench.tolist()
        )
        problem = self.plant.divergence(self._sample.current.tolist())
        if problem is not None:
            raise ValueError(
                f"the initial state (options['state'] or the reference) in the "
                f"initial current cannot be simulated: {problem}; a smaller "
                "physics_timestep raises the limit"
            )
        self.plant.forward()
        kin = self.plant.report()
        self._measurements.clear()
        self._measured_actions.clear()
        meas = self._sensors.reset(noise_rng, kin.eta, kin.nu, kin.velocity_world)
        for _ in range(self.measurement_delay + 1):
            self._measurements.append(meas)
            self._measured_actions.append(np.zeros(4))
        observer, zero = self._observer, [0.0] * 4  # the reset is the reference's, both sides
        refs = observer.rows.at(0, 0.0)
        delta = observer.delta(kin.x8.tolist(), zero, kin.nu_dot)
        info = self._info(zero, False, kin, refs[0], delta)
        info["disturbance_realisation"] = self.disturbance.realisation()
        info["unmodelled_damping"] = damping
        obs = self._with_extras(observer.observation(self._measurements[0], refs[1:]))
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` over one control period and advance the simulation.

        Args:
            action: the body-frame (FRD) wrench ``[X, Y, Z, Mz]`` about the CG, in N, N, N and
                N m, held over the control period (``dofs=6``: through the saturated
                thrusters, see *Action Space*). Values outside :attr:`action_space` are clipped
                to it, flagged in ``info["action_clipped"]``; ``info["action"]`` is the wrench
                applied.

        Returns:
            Gymnasium's ``(observation, reward, terminated, truncated, info)``. The observation
            is measured (*Observation Space*), the reward is that of *Rewards*; ``info`` holds
            what the sensors report (``measured_state``, ``measured_acceleration``,
            ``sensors``, ...) and the simulator's ground truth (``state``, ``eta``, ``nu``,
            ``delta``, ...; see *Info*), and ``info["termination_reason"]`` says why an
            episode terminated (*Episode End*).

        Raises:
            ValueError: an action not of shape (4,), or not finite.
            RuntimeError: after :meth:`close`.
        """
        if self._closed:
            raise RuntimeError("step() after close(): make a new environment")
        # float32 / float64 arrays as they are (their values are exact as Python floats)
        fast = type(action) is np.ndarray and action.dtype.char in "fd"
        a = action if fast else np.asarray(action, dtype=float)
        if a.shape != (4,):
            raise ValueError(f"action must have shape (4,) [X, Y, Z, Mz], got {a.shape}")
        a_list = a.tolist()
        if not all(map(math.isfinite, a_list)):  # each: a sum of huge values overflows
            raise ValueError(f"action must be finite, got {a_list}")
        low, high = self._bounds  # min(max(v, lo), hi), in conditionals
        applied = [
            hi if v > hi else (lo if v < lo else v)
            for v, lo, hi in zip(a_list, low, high, strict=True)
        ]
        sample = self._sample  # drawn for [t, t + T) at the end of the previous step / reset
        self.plant.hold(applied, sample.current.tolist(), sample.wrench.tolist())
        self.plant.step(self.n_substeps)
        self._step_count += 1
        self.time = self._step_count * self.control_period
        kin = self.plant.report()
        self._measurements.append(
            self._sensors.measure(
                kin.eta,
                kin.nu,
                kin.nu_dot,
                kin.velocity_world,
                self.control_period,
                self.time,
                kin.truth,
            )
        )
        self._measured_actions.append(np.array(applied))
        x = kin.x8.tolist()
        out = self._observer.observe(
            self._step_count, self.time, applied, self._measurements[0], x, kin.nu_dot
        )
        info = self._info(applied, applied != a_list, kin, out.refs[0], out.delta)
        self._sample = self.disturbance.sample(self.time, self.control_period)
        info["reward_terms"] = out.terms
        info["position_error"] = out.position_error
        reason = termination_reason(
            self.plant.failure,
            x,
            out.position_error,
            self.max_position_error,
            self.scene == "pool",
        )
        terminated = reason is not None
        if terminated:
            info["termination_reason"] = reason
        truncated = (
            not terminated
        ) and self.time >= self.trajectory.duration - 1e-9  # episode_steps
        if self.render_mode == "human":
            self.render()
        return self._with_extras(out.obs), out.reward, terminated, truncated, info

    # ------------------------------------------------------------------ parts of a step
    def _draw_damping(self) -> dict[str, float]:
        """The ``unmodelled_damping`` of this episode, set on the plant."""
        if not self.unmodelled_damping:
            return {}
        rng = self.np_random.spawn(1)[0]
        values = {
            name: float(rng.uniform(*v)) if isinstance(v, tuple) else v
            for name, v in self.unmodelled_damping.items()
        }
        self.plant.set_extra_damping(np.array([values.get(name, 0.0) for name in DAMPING_NAMES]))
        return values

    def _with_extras(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` with the ``observation_extras`` appended (see *Observation Space*)."""
        if not self.observation_extras:
            return obs
        extras = observation_extras(
            self.observation_extras,
            self._measurements[0],  # oldest = delayed by measurement_delay steps
            self._measured_actions[0],
            self._measured_actions[-1],  # newest: the last step's
            self._nominal,
        )
        return np.concatenate((obs, extras))

    def _info(
        self, applied: list[float], clipped: bool, kin: Any, ref: np.ndarray, delta: list[float]
    ) -> dict[str, Any]:
        return step_info(
            time=self.time,
            step=self._step_count,
            control_period=self.control_period,
            measurement_delay=self.measurement_delay,
            measurements=self._measurements,
            measured_actions=self._measured_actions,
            readings=self._sensors.readings,
            plant=self.plant,
            kin=kin,
            reference=ref,
            sample=self._sample,
            delta=delta,
            applied=applied,
            clipped=clipped,
        )

    # ------------------------------------------------------------------ rendering, pickling
    def render(self) -> np.ndarray | None:
        """The frame of ``render_mode``: an RGB image (H, W, 3) for ``"rgb_array"``, None
        for ``"human"`` (drawn in MuJoCo's viewer) and without a render mode."""
        return self._renderer.render(self.plant.model, self.plant.data, self.time)

    def draw_reference(self, scene: mujoco.MjvScene) -> None:
        """Draw the reference path (line strip) and the reference point at ``self.time`` into
        ``scene`` (what :meth:`render` adds to MuJoCo's scene; public for custom renderers,
        e.g. ``auv-bench video``)."""
        self._renderer.draw(scene, self.time)

    def __setstate__(self, state: dict) -> None:
        """Unpickle / deepcopy (vector envs, SB3): the observer reads the new plant's and
        sensor suite's arrays (the renderer was dropped: :class:`~auv_gym.rendering.
        Renderer`)."""
        self.__dict__.update(state)
        self._observer.bind(self.plant, self._sensors, self.measurement_delay)

    def close(self) -> None:
        """Free the renderer, the viewer and the compiled plant; the env is unusable after."""
        self._closed = True
        self._renderer.close()
        self.plant.close()
