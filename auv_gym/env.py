"""Gymnasium environment: BlueROV2 Heavy trajectory tracking under disturbances (MuJoCo)."""

from __future__ import annotations

import copy
import ctypes
import itertools
import math
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from auv_gym import native_env
from auv_gym._build import resolve_backend
from auv_gym._validation import bounded, choice
from auv_gym.autopilot import AttitudeHold
from auv_gym.config import EnvConfig
from auv_gym.disturbances import (
    RANGE_KEY,
    Disturbance,
    DisturbanceSample,
    from_spec,
)
from auv_gym.dynamics import measured_delta
from auv_gym.dynamics import rhs as model_rhs
from auv_gym.native_env import NativeObserver
from auv_gym.params import get_params
from auv_gym.plant import SCENES, Plant, Report
from auv_gym.sensors import SensorSuite, make_sensor_spec
from auv_gym.thrusters import wrench_limits
from auv_gym.trajectories import Trajectory, make_trajectory

__all__ = ["OBSERVATION_EXTRAS", "BlueROV2Env", "EnvConfig"]


# Default physics steps (s). Pool: the largest step at which both tethers are accurate, from
# the accuracy study `auv-bench study convergence --scenario pool-tether pool-real`
# (results/physics_step.md): against a 0.5 ms reference the spring chain is within 35 um
# at 10 ms and unstable at 12.5 ms (its vertex mode, omega h = 2.3); the cable stays at its
# 1 ms floor (0.85 mm RMS at 10 ms, 1.1 mm at 1 ms), the closed-loop trajectory error within
# 0.8 % at every step from 1 to 25 ms.
def _nonpositive(name: str, value: object) -> float:
    """A damping derivative: a finite number <= 0 (a positive one would add energy)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if value > 0:
        raise ValueError(f"{name} must be <= 0 (damping opposes the motion), got {value!r}")
    return float(value)


#: The damping derivatives ``unmodelled_damping`` may add to, in the plant's 6-DOF order.
_DAMPING_NAMES = ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r")
_SCENE_TIMESTEP = {"open_water": 0.05, "pool": 0.01}
#: Half the pool's inner size (m, x and y; ``assets/pool.xml``: walls at 1.5 and 2.5 m, the
#: water from the surface z = 0 down to the floor at z = 4).
POOL_HALF_EXTENT = (1.5, 2.5)
#: Bounds that keep a valid-looking value from overflowing the stepper or memory.
MAX_SUBSTEPS = 100_000
_ZERO4 = (0.0, 0.0, 0.0, 0.0)
_REWARD_WEIGHTS = {"position": 1.0, "heading": 0.1, "effort": 1e-3}
#: Optional observation entries (``observation_extras``), 4 numbers each.
OBSERVATION_EXTRAS = ("acceleration", "disturbance", "action")


class BlueROV2Env(gym.Env):
    """BlueROV2 Heavy tracking a reference trajectory in MuJoCo, with disturbances.

    ## Description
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

    ## Action Space
    ``Box(-a_max, a_max, (4,), float32)``: the body wrench ``[X, Y, Z, Mz]`` about the CG, in
    N, N, N, Nm, held for one control period. ``a_max`` (:func:`auv_gym.thrusters.wrench_limits`)
    is what the 8 T200 thrusters produce per axis: about 129.7, 129.7, 183.4 N and 34.6 Nm.
    Out-of-bounds actions are clipped (``info["action_clipped"]``); NaN/inf or a wrong shape
    raise ``ValueError``. RL agents usually wrap the env in ``gymnasium.wrappers.RescaleAction``.
    In 6-DOF the box is what the thrusters give per axis with an LP allocation; the plant's
    minimum-norm allocation with attitude priority may deliver less when saturated
    (``info["thrusters_saturated"]``, ``info["thrust_wrench"]`` = what was produced).

    ## Observation Space
    ``Box(-inf, inf, (8 + 4 P + 4 E,), float64)``, measured (noise, delay) quantities, with
    ``P = len(preview_times)`` and ``E = len(observation_extras)``:

    | index | quantity | unit |
    |---|---|---|
    | 0-2 | NED position ``x, y, z`` | m |
    | 3-5 | body velocity ``u, v, w`` (DVL) | m/s |
    | 6 | heading ``psi``, wrapped to [-pi, pi) | rad |
    | 7 | yaw rate ``r`` | rad/s |
    | 8+4k .. 10+4k | reference minus position at ``t + preview_times[k]``, body frame | m |
    | 11+4k | reference heading minus heading there, wrapped | rad |
    | then, per ``observation_extras`` entry in its order: | | |
    | ``"acceleration"`` | measured body ``u_dot, v_dot, w_dot, r_dot`` (IMU) | m/s^2, rad/s^2 |
    | ``"disturbance"`` | measured ``Delta``: eq. (9), Table I model (the learners') | N, Nm |
    | ``"action"`` | the wrench applied over the last step (clipped) | N, Nm |

    A history of observations is Gymnasium's ``FrameStackObservation`` (+
    ``FlattenObservation``), not an env keyword: ``auv-bench train-rl --frame-stack N``
    trains with the last N, and the RL adapter (``controllers.rl``) stacks them alike.

    ## Info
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

    ## Rewards
    ``reward = -(w_p |e_p|^2 + w_psi e_psi^2 + w_u |a / a_max|^2)`` with the true position error
    ``e_p`` (m) and heading error ``e_psi`` (rad) after the step, and the applied (clipped)
    action ``a``; defaults ``w_p = 1, w_psi = 0.1, w_u = 1e-3`` (``reward_weights``). The terms
    are in ``info["reward_terms"]``.

    ## Starting State
    The reference state at ``t = 0`` (position, body velocity, heading, yaw rate), plus uniform
    noise of ``+-reset_noise_scale`` (m, m/s, rad) on each component; ``options={"state": x8}``
    sets the 4-DOF state ``[x, y, z, u, v, w, psi, r]`` instead; with ``dofs=6`` it may also
    be the 6-DOF state ``[x, y, z, phi, theta, psi, u, v, w, p, q, r]`` (ZYX Euler angles,
    body rates).

    ## Episode End
    Terminated when the state is not finite, MuJoCo reports an unstable simulation (it would
    otherwise reset the vehicle silently), the position error exceeds
    ``max_position_error`` (m), or, in the pool, the vehicle's centre leaves the water (above
    the surface z = 0, or over a wall: the model has no free surface, so it holds only
    submerged); ``info["termination_reason"]`` says which. Truncated when
    ``t`` reaches the trajectory's duration.

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``trajectory`` | ``"lemniscate"`` | name in ``TRAJECTORIES`` or a ``Trajectory`` |
    | ``trajectory_kwargs`` | ``{}`` | passed to the trajectory class |
    | ``disturbance`` | ``"zero"`` | name in ``DISTURBANCES``, a spec dict or a ``Disturbance`` |
    | ``disturbance_kwargs`` | ``{}`` | to the factory, over a spec's keys; may be ranges (below) |
    | ``params`` | ``"table_i"`` | plant parameters: name in ``PARAMETER_SETS`` or dataclass |
    | ``unmodelled_damping`` | None | body-frame linear damping added to the plant (below) |
    | ``dofs`` | 4 | 4 (roll/pitch locked) or 6 |
    | ``attitude_hold`` | True | 6-DOF: True (ArduSub gains), False (passive), an ``AttitudeHold`` |
    | ``scene`` | ``"open_water"`` | or ``"pool"`` (3 x 5 x 4 m, walls) |
    | ``sensors`` | ``"ideal"`` | ``"ideal"``, ``"white"``, ``"bluerov2"`` or a ``SensorSpec`` |
    | ``measurement_delay`` | 0 | observation delay in control steps |
    | ``control_period`` | 0.05 | s |
    | ``physics_timestep`` | None | s; None: 0.05 open water, 0.01 pool; at most the period |
    | ``physics_backend`` | ``"auto"`` | ``"native"`` (compiled step), ``"python"`` |
    | ``preview_times`` | (0, 0.5, 1, 1.5) | s ahead for the tracking-error features |
    | ``reward_weights`` | see Rewards | dict with keys position, heading, effort |
    | ``max_position_error`` | 2.0 | m |
    | ``reset_noise_scale`` | 0.0 | see Starting State |
    | ``observation_extras`` | () | any of ``"acceleration"``, ``"disturbance"``, ``"action"`` |
    | ``render_mode`` | None | ``"rgb_array"`` or ``"human"`` |
    | ``width``, ``height`` | 640, 480 | image size (px) |

    ``unmodelled_damping`` maps damping derivatives ``X_u, Y_v, Z_w, K_p, M_q, N_r`` to a
    value added to the plant's own (N s/m or N m s/rad, negative opposes the body-frame
    velocity relative to the water; at every integrator stage) or a declared range
    ``{"uniform": [low, high]}`` drawn at every reset (from a generator spawned from the
    reset's seed). The controllers' model does not have it: it is part of ``info["delta"]``.
    The reset ``info["unmodelled_damping"]`` gives the values in force. It stands for an
    unmodelled force opposing the motion identified on real runs (``pool-replica``).

    ## Version History
    * v1 (2026-12-18): the behaviour of today, under a new id because v0 changed in place
      (below). Keywords are one frozen schema, :class:`~auv_gym.config.EnvConfig` (also
      accepted whole: ``BlueROV2Env(config)``); ``sensors`` defaults to ``"ideal"``; the
      legacy ``sensor_noise`` keyword is gone (``sensors="white"`` is what it did:
      ``BlueROV2Pool-v1`` uses it, bit-identical to the v0 pool); the pool terminates when
      the vehicle leaves the water; actions are checked (NaN/inf raise, huge finite values
      are clipped and flagged). ``auv_gym/BlueROV2-v0`` and ``BlueROV2Pool-v0`` are no
      longer registered: Gymnasium refuses them naming v1 (``DeprecatedEnv``); their first
      behaviour (a passive 6-DOF vehicle, a 5 ms pool step, no sensors) cannot be restored
      without the code of that time, and results made with them name their commit.
      Since 2026-12-22 the ids' entry point adds a ``TimeLimit`` at :attr:`episode_steps`
      (``auv_gym.time_limit``): ``spec.max_episode_steps`` is set; the episodes end at the
      same step as before, so v1's behaviour is unchanged.
      Since 2026-12-21 ``BlueROV2Pool-v1`` registers its tether as one ``disturbance`` spec
      instead of a name plus ``disturbance_kwargs`` (the same tether; a caller's
      ``disturbance="paper"`` no longer inherits the tether's anchor and fails;
      ``disturbance_kwargs`` override the spec's keys, so ``disturbance_kwargs={"length":
      3.0}`` keeps the registered anchor, where it used to drop it).
    * v0: initial release. Since 2026-12-15 the 6-DOF mode is flown through the thrusters with
      the attitude hold (``attitude_hold=False`` for the former passive vehicle, now with a
      quaternion attitude and saturated thrusters); the 4-DOF mode is unchanged. Since
      2026-12-15 also: ``observation_extras`` (off by default: the observation is unchanged),
      info ``measured_action``/``measurement_age``/``disturbance_realisation``, and
      disturbance specs with declared ranges. Since 2026-12-17: the pool's default physics
      step is 10 ms (was 5 ms; chosen by an accuracy study) and the plant is compiled
      (``physics_backend``; the Python reference agrees to rounding). Since 2026-12-18:
      the physical sensor suite is compiled too (the same floats as its Python reference,
      whose small products are now in a fixed order instead of BLAS's: measurements moved
      by <= 1 ulp-level rounding, 4.4e-16 m on dead reckoning); and so are the plant's
      report, the references, the observation, the reward and ``info["delta"]``, with no
      change to any value (``auv_gym.native_env``).
    """

    # An instance attribute with a class default, as gymnasium.Env declares it and its MuJoCo
    # envs use it: _rendering sets the env's own frame rate. Hence not a ClassVar (RUF012).
    metadata: dict[str, Any] = {  # noqa: RUF012
        "render_modes": ["rgb_array", "human"],
        "render_fps": 20,
    }

    def __init__(self, config: EnvConfig | None = None, /, **kwargs: Any) -> None:
        """Build from ``config`` (an :class:`~auv_gym.config.EnvConfig`) and/or the keywords
        of the *Arguments* table (which replace the config's values)."""
        self.config = EnvConfig.make(config, **kwargs)
        c = self.config
        trajectory = c.trajectory
        trajectory_kwargs = c.trajectory_kwargs
        disturbance = c.disturbance
        disturbance_kwargs = c.disturbance_kwargs
        params = c.params
        unmodelled_damping = c.unmodelled_damping
        dofs = c.dofs
        attitude_hold = c.attitude_hold
        scene = c.scene
        sensors = c.sensors
        measurement_delay = c.measurement_delay
        control_period = c.control_period
        physics_timestep = c.physics_timestep
        physics_backend = c.physics_backend
        preview_times = c.preview_times
        reward_weights = c.reward_weights
        max_position_error = c.max_position_error
        reset_noise_scale = c.reset_noise_scale
        observation_extras = c.observation_extras
        render_mode = c.render_mode
        width = c.width
        height = c.height
        # every scalar is checked and normalised by EnvConfig.__post_init__ (auv_gym.config)
        self.trajectory = self._make_trajectory(trajectory, trajectory_kwargs)
        self.disturbance = self._make_disturbance(disturbance, disturbance_kwargs)
        self.params = get_params(params)
        self.unmodelled_damping = self._damping_spec(unmodelled_damping)
        self._mass_4dof_list = self.params.mass_4dof.tolist()
        timestep, n_sub = self._physics_step(scene, control_period, physics_timestep)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; valid: "
                f"{', '.join(self.metadata['render_modes'])} or None"
            )
        self.sensor_spec = make_sensor_spec(sensors)
        self.reward_weights = self._reward_weights(reward_weights)
        self.observation_extras = self._extras(observation_extras)
        self._nominal = get_params("table_i")  # the model of the 'disturbance' extra
        self.preview_times = np.asarray(preview_times, dtype=float)
        if self.preview_times.ndim != 1 or not np.all(np.isfinite(self.preview_times)):
            raise ValueError("preview_times must be a 1-D sequence of finite times (s)")

        self.dofs = dofs
        self.scene = scene
        self.control_period = float(control_period)
        self.n_substeps = n_sub
        self.measurement_delay = measurement_delay
        self.max_position_error = float(max_position_error)
        self.reset_noise_scale = float(reset_noise_scale)
        hold = self._attitude_hold(attitude_hold)
        self.plant = Plant(
            self.params,
            dofs=dofs,
            scene=scene,
            timestep=timestep,
            tether=self.disturbance.tether(),
            attitude_hold=hold if dofs == 6 else None,
            backend=physics_backend,
        )

        self._spaces()
        self._rendering(render_mode, width, height)
        self.time = 0.0
        self._step_count = 0
        self._closed = False
        self._measurements: deque[np.ndarray] = deque(maxlen=measurement_delay + 1)
        # the wrench applied over the interval that ended with each reading in _measurements
        self._measured_actions: deque[np.ndarray] = deque(maxlen=measurement_delay + 1)
        self._sensors = SensorSuite(self.sensor_spec, self.params.g, physics_backend)
        self._observer = self._native_observer(physics_backend)
        self._bind_observer()

    # ------------------------------------------------------------------ construction helpers
    def _bind_observer(self) -> None:
        """Let the compiled observation read the true state from the compiled plant's array
        and, without a delay, the measurement from the compiled sensor suite's."""
        if self._observer is None:
            return
        plant, sensors = self.plant._native, self._sensors._native
        self._observer.bind(
            (sensors.par, sensors.out.start)
            if sensors is not None and self.measurement_delay == 0
            else None,
            (plant.par, plant.report.start, plant.report.start + 23) if plant is not None else None,
        )

    def _native_observer(self, backend: str) -> NativeObserver | None:
        """The compiled references, observation and reward (:mod:`auv_gym.native_env`), or
        None for the Python methods (backend ``"python"``, or no compiler with ``"auto"``)."""
        if resolve_backend(backend) == "python":
            return None
        lib = native_env.library()
        if lib is None:
            if resolve_backend(backend) == "native":
                raise RuntimeError(
                    "physics_backend='native' needs a C compiler and a writable build cache; "
                    "use physics_backend='python' or 'auto'"
                )
            return None
        w = self.reward_weights
        weights = (w["position"], w["heading"], w["effort"])
        return NativeObserver(lib, self._ref_index, weights, self._a_high, self.params)

    @staticmethod
    def _damping_spec(spec: Mapping[str, Any] | None) -> dict[str, float | tuple[float, float]]:
        """Validated ``unmodelled_damping``: name -> value or (low, high)."""
        if spec is None:
            return {}
        if not isinstance(spec, Mapping):
            raise ValueError(f"unmodelled_damping must be a table, got {type(spec).__name__}")
        out: dict[str, float | tuple[float, float]] = {}
        for name, value in spec.items():
            if name not in _DAMPING_NAMES:
                raise ValueError(
                    f"unmodelled_damping: unknown {name!r}; valid: {', '.join(_DAMPING_NAMES)}"
                )
            if isinstance(value, Mapping):
                bounds = value.get(RANGE_KEY)
                if (
                    set(value) != {RANGE_KEY}
                    or not isinstance(bounds, list | tuple)
                    or len(bounds) != 2
                ):
                    raise ValueError(
                        f"unmodelled_damping.{name}: a range is {{{RANGE_KEY} = [low, high]}}"
                    )
                low, high = (_nonpositive(f"unmodelled_damping.{name}", b) for b in bounds)
                if low > high:
                    raise ValueError(f"unmodelled_damping.{name}: low > high ({low} > {high})")
                out[name] = (low, high)
            else:
                out[name] = _nonpositive(f"unmodelled_damping.{name}", value)
        return out

    def _draw_damping(self) -> dict[str, float]:
        """The ``unmodelled_damping`` of this episode, set on the plant."""
        if not self.unmodelled_damping:
            return {}
        rng = self.np_random.spawn(1)[0]
        values = {
            name: float(rng.uniform(*v)) if isinstance(v, tuple) else v
            for name, v in self.unmodelled_damping.items()
        }
        self.plant.set_extra_damping(np.array([values.get(name, 0.0) for name in _DAMPING_NAMES]))
        return values

    @staticmethod
    def _make_trajectory(trajectory: str | Trajectory, kwargs: Mapping | None) -> Trajectory:
        if isinstance(trajectory, Trajectory):
            return copy.deepcopy(trajectory)  # own copy: vector envs must not share state
        return make_trajectory(trajectory, **dict(kwargs or {}))  # ValueError lists names

    @staticmethod
    def _physics_step(
        scene: str, control_period: float, physics_timestep: float | None
    ) -> tuple[float, int]:
        """The physics step (s) of ``scene`` and the substeps per control period."""
        if scene not in SCENES:
            raise ValueError(f"unknown scene {scene!r}; valid scenes: {', '.join(SCENES)}")
        if physics_timestep is None:  # the scene's step, or one step per shorter period
            timestep = min(_SCENE_TIMESTEP[scene], control_period)
        else:
            timestep = physics_timestep
        if not (math.isfinite(timestep) and 0 < timestep <= control_period):
            raise ValueError(
                f"physics_timestep must be in (0, control_period], got {physics_timestep!r}"
            )
        n_sub = round(control_period / timestep)
        if n_sub > MAX_SUBSTEPS:
            raise ValueError(
                f"control_period {control_period} s needs {n_sub} physics steps of {timestep} s; "
                f"at most {MAX_SUBSTEPS} per control period"
            )
        if abs(n_sub * timestep - control_period) > 1e-9 * control_period:
            raise ValueError(
                f"physics_timestep {timestep} must divide control_period {control_period}"
            )
        return timestep, n_sub

    def _spaces(self) -> None:
        """Action space (the thrusters' wrench limits), observation space, reference table."""
        low, high = wrench_limits()
        self.action_space = spaces.Box(
            low.astype(np.float32), high.astype(np.float32), dtype=np.float32
        )
        # Bounds as the float32 values the space holds, so an action at the bound is not clipped.
        self._a_low = self.action_space.low.astype(np.float64)
        self._a_high = self.action_space.high.astype(np.float64)
        self._bounds = (self._a_low.tolist(), self._a_high.tolist())
        self._ref_offsets = np.concatenate([[0.0], self.preview_times])
        self._set_reference_table()
        n_obs = 8 + 4 * self.preview_times.size + 4 * len(self.observation_extras)
        self.observation_space = spaces.Box(-np.inf, np.inf, (n_obs,), dtype=np.float64)

    def _rendering(self, render_mode: str | None, width: int, height: int) -> None:
        # One frame per control step, at its exact rate (a float: 0.5 for T = 2 s), in this
        # env's own metadata (the class default says 20 fps, T = 0.05 s).
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.control_period}
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        self._renderer: mujoco.Renderer | None = None
        self._viewer: Any = None
        self._path = self.trajectory.reference(np.linspace(0.0, self.trajectory.duration, 300))[
            :, :3
        ]

    @staticmethod
    def _extras(extras: Sequence[str]) -> tuple[str, ...]:
        out = tuple(extras)
        for extra in out:
            choice("observation_extras entry", extra, OBSERVATION_EXTRAS)
        if len(set(out)) != len(out):
            raise ValueError(f"observation_extras repeats an entry: {extras!r}")
        return out

    @staticmethod
    def _reward_weights(weights: Mapping[str, float] | None) -> dict[str, float]:
        out = dict(_REWARD_WEIGHTS)
        for key, value in (weights or {}).items():
            if key not in _REWARD_WEIGHTS:
                raise ValueError(
                    f"unknown reward weight {key!r}; valid: {', '.join(_REWARD_WEIGHTS)}"
                )
            out[key] = bounded(f"reward_weights[{key!r}]", value, low=0.0, inclusive=True)
        return out

    @staticmethod
    def _attitude_hold(attitude_hold: bool | AttitudeHold) -> AttitudeHold | None:
        if isinstance(attitude_hold, AttitudeHold):
            return attitude_hold
        if isinstance(attitude_hold, bool):
            return AttitudeHold.ardusub() if attitude_hold else None
        raise ValueError(
            f"attitude_hold must be True, False or an AttitudeHold, got {attitude_hold!r}"
        )

    @staticmethod
    def _make_disturbance(
        disturbance: str | Mapping | Disturbance, kwargs: Mapping | None
    ) -> Disturbance:
        if isinstance(disturbance, Disturbance):
            if kwargs:
                raise ValueError(
                    "disturbance_kwargs apply to a disturbance given by name, "
                    "not to a Disturbance object"
                )
            return copy.deepcopy(disturbance)  # own copy: vector envs must not share state
        if isinstance(disturbance, Mapping):
            # disturbance_kwargs override the spec's own keys (BlueROV2Pool-v1's tether:
            # disturbance_kwargs={"length": 3.0} keeps the registered anchor)
            return from_spec({**dict(disturbance), **dict(kwargs or {})})
        if not isinstance(disturbance, str):
            raise ValueError(
                "disturbance must be a name, a spec {type = name, ...} or a "
                f"Disturbance, got {type(disturbance).__name__}"
            )
        # by name; kwargs may declare ranges ({"uniform": [lo, hi]}); ValueError lists names
        return from_spec({"type": disturbance, **dict(kwargs or {})})

    @property
    def episode_steps(self) -> int:
        """Control steps after which :meth:`step` truncates the episode: the first ``k`` with
        ``k * control_period >= trajectory.duration`` (the registered ids' ``TimeLimit``,
        :class:`TrajectoryTimeLimit`, follows it)."""
        dt, end = self.control_period, self.trajectory.duration - 1e-9
        k = max(1, math.ceil(end / dt))
        while k > 1 and (k - 1) * dt >= end:  # the same float test as step()
            k -= 1
        while k * dt < end:
            k += 1
        return k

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
            self._set_reference_table()
            self._path = trajectory.reference(np.linspace(0.0, trajectory.duration, 300))[:, :3]

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        dist_rng, noise_rng = self.np_random.spawn(2)
        self.disturbance.reset(dist_rng)
        damping = self._draw_damping()
        self.time = 0.0
        self._step_count = 0
        options = options or {}
        sizes = (8, 12) if self.dofs == 6 else (8,)
        if "state" in options:
            x0 = np.asarray(options["state"], dtype=float)
            if x0.ndim != 1 or x0.size not in sizes or not np.all(np.isfinite(x0)):
                raise ValueError(
                    "options['state'] must be 8 finite numbers [x, y, z, u, v, w, psi, r]"
                    + (
                        " or 12 [x, y, z, phi, theta, psi, u, v, w, p, q, r]"
                        if self.dofs == 6
                        else ""
                    )
                )
        else:
            x0 = self.trajectory.reference(0.0)
            s = self.reset_noise_scale
            if s > 0:
                x0 = x0 + self.np_random.uniform(-s, s, size=8)
        if x0.size == 12:
            self.plant.set_state(x0[:6], x0[6:])
        else:
            self.plant.set_state(
                [x0[0], x0[1], x0[2], 0.0, 0.0, x0[6]], [x0[3], x0[4], x0[5], 0.0, 0.0, x0[7]]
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
        refs = self._references()
        self._measurements.clear()
        self._measured_actions.clear()
        meas = self._sensors.reset(noise_rng, kin.eta, kin.nu, kin.velocity_world)
        for _ in range(self.measurement_delay + 1):
            self._measurements.append(meas)
            self._measured_actions.append(np.zeros(4))
        zero = [0.0] * 4
        delta = self._delta(kin.x8.tolist(), zero, kin.nu_dot)
        info = self._info(zero, False, kin, refs[0], self._sample, delta)
        info["disturbance_realisation"] = self.disturbance.realisation()
        info["unmodelled_damping"] = damping
        if self.render_mode == "human":
            self.render()
        return self._observation(refs[1:]), info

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
        applied_list = [
            hi if v > hi else (lo if v < lo else v)
            for v, lo, hi in zip(a_list, low, high, strict=True)
        ]
        clipped = applied_list != a_list
        applied = np.array(applied_list)

        sample = self._sample  # drawn for [t, t + T) at the end of the previous step / reset
        self.plant.hold(applied_list, sample.current.tolist(), sample.wrench.tolist())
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
        self._measured_actions.append(applied)
        x = kin.x8.tolist()
        if self._observer is not None:  # compiled: references, observation, reward, Delta
            refs, obs, terms, reward, e_pos, delta = self._observe_native(
                x, applied_list, kin.nu_dot
            )
        else:
            refs = self._references()
            reward, terms, e_pos = self._reward(x, refs[0].tolist(), applied_list)
            obs = self._observation(refs[1:])
            delta = self._delta(x, applied_list, kin.nu_dot)
        info = self._info(applied_list, clipped, kin, refs[0], sample, delta)
        self._sample = self.disturbance.sample(self.time, self.control_period)
        info["reward_terms"] = terms
        info["position_error"] = e_pos
        reason = self._termination_reason(e_pos + x[6], e_pos, x)
        terminated = reason is not None
        if terminated:
            info["termination_reason"] = reason
        truncated = (
            not terminated
        ) and self.time >= self.trajectory.duration - 1e-9  # episode_steps
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def _observe_native(
        self, x: list[float], applied: list[float], nu_dot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, dict[str, float], float, float, list[float]]:
        """``(references, observation, reward terms, reward, position error, Delta and
        Delta / M)`` of the step through the compiled twin of :meth:`_references`,
        :meth:`_observation`, :meth:`_reward` and :meth:`_delta` (the true state ``x`` and
        the applied wrench as lists, the true body acceleration)."""
        observer, k = self._observer, self._step_count
        assert observer is not None
        table = self._ref_address if k < self._ref_end else None
        if table is None:
            observer.refs[:] = self.trajectory.reference(self.time + self._ref_offsets)
        meas_bound, x8_bound = observer.bound
        refs, obs, out = observer.observe(
            table,
            k,
            applied,
            None if meas_bound else self._measurements[0],
            None if x8_bound else x,
            None if x8_bound else nu_dot,
        )
        if self.observation_extras:
            obs = np.concatenate((obs, self._observation_extras()))
        terms = {"position": out[0], "heading": out[1], "effort": out[2]}
        return refs, obs, terms, out[3], out[4], out[5:13]

    def _reward(
        self, state: list[float], ref: list[float], applied: list[float]
    ) -> tuple[float, dict[str, float], float]:
        """``(reward, its terms, position error in m)`` after a step (see *Rewards*): the true
        position and heading errors to the reference and the applied action's effort (the
        true state x8, the reference and the applied wrench as lists)."""
        x0, x1, x2, *_, psi, _ = state
        r0, r1, r2, *_, rpsi, _ = ref
        e_pos = math.sqrt((r0 - x0) ** 2 + (r1 - x1) ** 2 + (r2 - x2) ** 2)
        e_psi = (rpsi - psi + math.pi) % (2.0 * math.pi) - math.pi
        effort = sum((v / hi) ** 2 for v, hi in zip(applied, self._bounds[1], strict=True))
        w = self.reward_weights
        terms = {
            "position": -w["position"] * e_pos**2,
            "heading": -w["heading"] * e_psi**2,
            "effort": -w["effort"] * effort,
        }
        return terms["position"] + terms["heading"] + terms["effort"], terms, e_pos

    def _termination_reason(self, state_sum: float, e_pos: float, state: list[float]) -> str | None:
        """Why the episode must end after this step, or None (the true state x8 as a list)."""
        if self.plant.failure is not None:
            return self.plant.failure
        if not math.isfinite(state_sum):
            return "state not finite"
        if self.scene == "pool":  # a closed volume: the model holds only inside the water
            x, y, z = state[:3]
            if z < 0.0:
                return (
                    f"left the water: depth {z:.3g} m above the surface (z = 0); the "
                    "hydrodynamics assume a submerged hull"
                )
            if abs(x) > POOL_HALF_EXTENT[0] or abs(y) > POOL_HALF_EXTENT[1]:
                return (
                    f"left the pool: x = {x:.3g} m, y = {y:.3g} m outside |x| <= "
                    f"{POOL_HALF_EXTENT[0]:g}, |y| <= {POOL_HALF_EXTENT[1]:g} m"
                )
        if e_pos > self.max_position_error:
            return (
                f"position error {e_pos:.4g} m above max_position_error "
                f"{self.max_position_error:g} m"
            )
        return None

    # ------------------------------------------------------------------ observations
    def _reference_table(self) -> tuple[np.ndarray | None, np.ndarray]:
        """Reference states on the control grid ``k T`` for the whole episode, evaluated once,
        when every preview time is a multiple of the control period (else None)."""
        ratio = self._ref_offsets / self.control_period
        index = np.round(ratio).astype(int)
        n = math.ceil(self.trajectory.duration / self.control_period) + int(index.max()) + 2
        if np.any(np.abs(ratio - index) > 1e-9) or np.any(index < 0) or n > 100_000:
            return None, index
        return self.trajectory.reference(np.arange(n) * self.control_period), index

    def _set_reference_table(self) -> None:
        """The reference table of the current trajectory, its address for the compiled
        observation, and the first step whose rows it no longer holds."""
        self._ref_table, self._ref_index = self._reference_table()
        table = self._ref_table
        self._ref_address = None if table is None else ctypes.c_void_p(table.ctypes.data)
        self._ref_end = 0 if table is None else table.shape[0] - int(self._ref_index.max())

    def _references(self) -> np.ndarray:
        """Reference states (1 + P, 8) at ``t`` and ``t + preview_times``."""
        table = self._ref_table
        if table is not None and self._step_count < self._ref_end:
            return table[self._step_count + self._ref_index]
        return self.trajectory.reference(self.time + self._ref_offsets)

    def _observation(self, refs: np.ndarray) -> np.ndarray:
        """Observation from the delayed measurement and the references ``refs`` (P, 8) at
        ``t + preview_times``."""
        meas = self._measurements[0]  # oldest = delayed by measurement_delay steps
        x0, x1, x2, *_, psi, _ = meas[:8].tolist()
        c, s = math.cos(psi), math.sin(psi)
        out = [*meas[:8].tolist()]
        out[6] = (psi + math.pi) % (2.0 * math.pi) - math.pi
        for rx, ry, rz, _, _, _, rpsi, _ in refs.tolist():
            dx, dy = rx - x0, ry - x1
            out += (
                c * dx + s * dy,
                c * dy - s * dx,
                rz - x2,
                (rpsi - psi + math.pi) % (2.0 * math.pi) - math.pi,
            )
        return np.array(out + self._observation_extras())

    def _observation_extras(self) -> list[float]:
        """The ``observation_extras`` features, in their order (see *Observation Space*)."""
        meas, out = self._measurements[0], []
        for extra in self.observation_extras:
            if extra == "acceleration":
                out += meas[8:12].tolist()
            elif extra == "disturbance":  # eq. (9) solved for Delta, with Table I
                applied = self._measured_actions[0]
                out += measured_delta(meas[:8], meas[8:12], applied, self._nominal).tolist()
            else:  # "action": the wrench applied over the last step
                out += self._measured_actions[-1].tolist()  # newest: the last step's
        return out

    def _delta(self, x: list[float], applied: list[float], nu_dot: np.ndarray) -> list[float]:
        """Ground-truth lumped disturbance ``Delta`` (N, Nm) and ``Delta / M`` (m/s^2,
        rad/s^2) on ``[x, y, z, psi]``: whatever makes the 4-DOF model (with the plant's own
        parameters) reproduce the true acceleration -- applied profile, tether, current,
        roll/pitch coupling (the true state x8 and the applied wrench as lists; scalar
        products: numpy's elementwise arithmetic gives the same floats)."""
        nominal = model_rhs(x, applied, _ZERO4, self.params, sin=math.sin, cos=math.cos, abs_=abs)
        a0, a1, a2, _, _, a5 = nu_dot.tolist()
        m0, m1, m2, m3 = self._mass_4dof_list
        delta = [
            m0 * (a0 - nominal[3]),
            m1 * (a1 - nominal[4]),
            m2 * (a2 - nominal[5]),
            m3 * (a5 - nominal[7]),
        ]
        return [*delta, delta[0] / m0, delta[1] / m1, delta[2] / m2, delta[3] / m3]

    def _info(
        self,
        applied: list[float],
        clipped: bool,
        kin: Report,
        ref: np.ndarray,
        sample: DisturbanceSample,
        delta: list[float],
    ) -> dict[str, Any]:
        """The step's ``info`` (see *Info*) from the applied wrench, the plant's report
        ``kin``, the reference at ``t``, the sample held over the step and :meth:`_delta`'s
        values. Every array is fresh: nothing in it is the env's own state."""
        p = self.plant
        # delta, delta_accel, action, disturbance_wrench, current: views of one fresh array
        v = np.array([*delta, *applied, *sample.wrench.tolist(), *sample.current.tolist()])
        meas = self._measurements[0].copy()  # measured_state and measured_acceleration
        eta = kin.eta
        info = {
            "time": self.time,
            "state": kin.x8,
            "eta": eta,
            "nu": kin.nu,
            "nu_dot": kin.nu_dot,
            "measured_state": meas[:8],
            "measurement_time": max(
                0.0, self.time - (len(self._measurements) - 1) * self.control_period
            ),
            "measured_acceleration": meas[8:12],
            "measured_action": self._measured_actions[0].copy(),
            "measurement_age": min(self._step_count, self.measurement_delay),
            "sensors": dict(self._sensors.readings),  # fresh arrays at every measurement
            "delta": v[0:4],
            "delta_accel": v[4:8],
            "disturbance_wrench": v[12:16],
            "tether_wrench": kin.tether_wrench_4dof,
            "current": v[16:19],
            "reference": ref,
            "action": v[8:12],
            "action_clipped": clipped,
            "roll": float(eta[3]),
            "pitch": float(eta[4]),
        }
        if p.thrusters:  # thrusts (8,) in N and the body wrench [X, Y, Z, K, M, N] they produce
            # at the end of the step, and whether any thruster hit its limit during the step
            info["thruster_forces"] = kin.thrust
            info["thrust_wrench"] = kin.thrust_wrench
            info["thrusters_saturated"] = p.saturated_stages > 0
        if p.tether_spec is not None:
            info["tether_tension"] = kin.tether_tension
            info["tether_shape"] = kin.tether_shape
        return info

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(self.plant.model, self.height, self.width)
            self._renderer.update_scene(self.plant.data, camera="chase")
            self.draw_reference(self._renderer.scene)
            return self._renderer.render().copy()
        if self.render_mode == "human":
            from mujoco import viewer

            if self._viewer is None:
                self._viewer = viewer.launch_passive(self.plant.model, self.plant.data)
                self._viewer.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
                self._viewer.cam.fixedcamid = self.plant.model.camera("chase").id
            with self._viewer.lock():
                self._viewer.user_scn.ngeom = 0
                self.draw_reference(self._viewer.user_scn)
            self._viewer.sync()
        return None

    def draw_reference(self, scene: mujoco.MjvScene) -> None:
        """Draw the reference path (line strip) and the reference point at ``self.time`` into
        ``scene`` (what :meth:`render` adds to MuJoCo's scene; public for custom renderers,
        e.g. ``auv-bench video``)."""
        rgba = np.array([0.1, 0.9, 0.3, 0.9], dtype=np.float32)
        pts = self._path
        for a, b in itertools.pairwise(pts):
            if scene.ngeom >= scene.maxgeom:
                return
            geom = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(
                geom, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba
            )
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_LINE, 3.0, a, b)
            scene.ngeom += 1
        if scene.ngeom < scene.maxgeom:
            ref = self.trajectory.reference(self.time)[:3]
            mujoco.mjv_initGeom(
                scene.geoms[scene.ngeom],
                mujoco.mjtGeom.mjGEOM_SPHERE,
                np.array([0.03, 0, 0]),
                ref,
                np.eye(3).ravel(),
                np.array([1.0, 0.2, 0.2, 0.8], dtype=np.float32),
            )
            scene.ngeom += 1

    def __getstate__(self) -> dict:
        """Pickle / deepcopy (vector envs, SB3): everything but the renderer and viewer."""
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_viewer"] = None
        state["_ref_address"] = None  # an address: rebuilt on load
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if self._ref_table is not None:
            self._ref_address = ctypes.c_void_p(self._ref_table.ctypes.data)
        self._bind_observer()  # the plant's and the suite's arrays are new ones

    def close(self) -> None:
        self._closed = True
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
        self.plant.close()
