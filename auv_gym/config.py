"""The environment's configuration: one frozen dataclass, the single schema of the
keywords of ``auv_gym/BlueROV2-v1`` (and of :class:`~auv_gym.env.BlueROV2Env`).

Scenario files validate their ``[env]`` table against it
(:func:`toml_schema`: the types each keyword may take in TOML), so a keyword added here is
known everywhere at once. A config is a contract (issue #38): ``__post_init__`` checks every
scalar field and normalises it (``EnvConfig(dofs=5)`` raises, ``control_period=1`` becomes
1.0), and freezes it deeply: mappings become :class:`FrozenDict` and sequences tuples,
copied from the caller's objects, so ``config.trajectory_kwargs["cycles"] = 5`` raises and
a caller's later change to its own dict reaches neither the config nor the env. The
mappings and sequences are checked too (``unmodelled_damping``, ``reward_weights``,
``observation_extras``, ``preview_times``, ``attitude_hold``, ``render_mode``, the physics
step against the control period); the config's methods give the values the env derives from
them. Values that need the built objects (the trajectory, disturbance and sensor names and
their keywords) are checked when the env builds them; objects passed as values (a
``Trajectory``, a ``Disturbance``) are used as given.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

from auv_gym._build import BACKENDS
from auv_gym._validation import bounded, choice, integer
from auv_gym.autopilot import AttitudeHold
from auv_gym.disturbances import RANGE_KEY, Disturbance, Sum, Zero, from_spec
from auv_gym.params import VehicleParams
from auv_gym.sensors import SensorSpec
from auv_gym.trajectories import Trajectory, make_trajectory

__all__ = ["OBSERVATION_EXTRAS", "RENDER_MODES", "EnvConfig", "FrozenDict", "toml_schema"]

#: The most control steps a measurement may be delayed by.
MAX_MEASUREMENT_DELAY = 1_000
#: The most physics steps per control period (a valid-looking value must not overflow).
MAX_SUBSTEPS = 100_000
#: Default physics steps (s). Pool -- the largest step at which both tethers are accurate, from
#: the accuracy study `auv-bench study convergence --scenario pool-tether pool-real`
#: (results/physics_step.md, which gives the errors at each step).
SCENE_TIMESTEP = {"open_water": 0.05, "pool": 0.01}
#: The damping derivatives ``unmodelled_damping`` may add to, in the plant's 6-DOF order.
DAMPING_NAMES = ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r")
#: The reward's terms and their default weights (the env's *Rewards*).
REWARD_WEIGHTS = {"position": 1.0, "heading": 0.1, "effort": 1e-3}
#: Optional observation entries (``observation_extras``), 4 numbers each.
OBSERVATION_EXTRAS = ("acceleration", "disturbance", "action")
#: The render modes (None for no rendering).
RENDER_MODES = ("rgb_array", "human")


class FrozenDict(dict):
    """A ``dict`` that cannot change after it is built, and hashes by its items: the
    mappings of a frozen :class:`EnvConfig` (a ``dict`` still, for code that checks)."""

    def _refuse(self, *_args: Any, **_kwargs: Any) -> None:
        raise TypeError(
            "EnvConfig is frozen: build a new one (EnvConfig.make(config, key=value) or "
            "dataclasses.replace) instead of changing its mappings"
        )

    __setitem__ = __delitem__ = _refuse
    clear = pop = popitem = setdefault = update = _refuse  # type: ignore[assignment]
    __ior__ = _refuse  # type: ignore[assignment]

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(tuple(sorted((repr(k), _hash_key(v)) for k, v in self.items())))

    def __reduce__(self) -> tuple[type, tuple[dict]]:  # pickle and copy rebuild, not mutate
        return (FrozenDict, (dict(self),))


def _nonpositive(name: str, value: object) -> float:
    """A damping derivative: a finite number <= 0 (a positive one would add energy)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if value > 0:
        raise ValueError(f"{name} must be <= 0 (damping opposes the motion), got {value!r}")
    return float(value)


def _hash_key(value: Any) -> Any:
    try:
        hash(value)
    except TypeError:
        return repr(value)  # an object of the caller's without a hash
    return value


def _freeze(value: Any) -> Any:
    """A deep, immutable copy of mappings and sequences (strings and other objects as
    they are; numpy arrays as tuples of their values)."""
    if isinstance(value, Mapping):
        return FrozenDict({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, np.ndarray):
        return _freeze(value.tolist())
    if isinstance(value, list | tuple):
        return tuple(_freeze(v) for v in value)
    return value


@dataclass(frozen=True, kw_only=True)
class EnvConfig:
    """The keywords of ``auv_gym/BlueROV2-v1``; :class:`~auv_gym.env.BlueROV2Env` documents
    each one (units, frames, allowed values) in its *Arguments* table.

    ``EnvConfig(dofs=6, scene="pool")`` is a configuration; ``BlueROV2Env(config)`` or
    ``gym.make("auv_gym/BlueROV2-v1", **dataclasses.asdict(config))`` builds it, and
    ``env.unwrapped.config`` is the one in force.
    """

    trajectory: str | Trajectory = "lemniscate"
    trajectory_kwargs: Mapping[str, Any] | None = None
    disturbance: str | Mapping[str, Any] | Disturbance = "zero"
    disturbance_kwargs: Mapping[str, Any] | None = None
    tether: str | Mapping[str, Any] | Disturbance | None = None
    params: str | VehicleParams = "table_i"
    unmodelled_damping: Mapping[str, Any] | None = None
    dofs: int = 4
    attitude_hold: bool | AttitudeHold = True
    scene: str = "open_water"
    sensors: str | SensorSpec = "ideal"
    measurement_delay: int = 0
    control_period: float = 0.05
    physics_timestep: float | None = None
    physics_backend: str = "auto"
    preview_times: tuple[float, ...] = (0.0, 0.5, 1.0, 1.5)
    reward_weights: Mapping[str, float] | None = None
    max_position_error: float = 2.0
    reset_noise_scale: float = 0.0
    observation_extras: Sequence[str] = ()
    render_mode: str | None = None
    width: int = 640
    height: int = 480

    def __post_init__(self) -> None:
        """Check and normalise every scalar field, then freeze mappings and sequences
        (module docstring).

        Raises:
            ValueError: naming the field and the value, with what it must be.
        """
        from auv_gym.plant import SCENES  # the scene module loads MuJoCo: not at import

        put = object.__setattr__  # frozen: the normalised values are set once, here
        put(self, "control_period", bounded("control_period", self.control_period, low=0.0))
        put(
            self,
            "max_position_error",
            bounded("max_position_error", self.max_position_error, low=0.0),
        )
        noise = bounded("reset_noise_scale", self.reset_noise_scale, low=0.0, inclusive=True)
        if noise > self.max_position_error:
            raise ValueError(
                f"reset_noise_scale must be <= max_position_error ({self.max_position_error:g}"
                f" m): an initial offset of up to {noise:g} m ends episodes at their start"
            )
        put(self, "reset_noise_scale", noise)
        if self.physics_timestep is not None:
            step = bounded("physics_timestep", self.physics_timestep, low=0.0)
            put(self, "physics_timestep", step)
        put(self, "width", integer("width", self.width, 1))
        put(self, "height", integer("height", self.height, 1))
        delay = integer("measurement_delay", self.measurement_delay, 0)
        if delay > MAX_MEASUREMENT_DELAY:
            raise ValueError(
                f"measurement_delay must be at most {MAX_MEASUREMENT_DELAY} control steps, "
                f"got {delay}"
            )
        put(self, "measurement_delay", delay)
        dofs = self.dofs
        if isinstance(dofs, bool) or not isinstance(dofs, int) or dofs not in (4, 6):
            raise ValueError(f"dofs must be the integer 4 or 6, got {dofs!r}")
        if self.scene not in SCENES:
            raise ValueError(f"unknown scene {self.scene!r}; valid scenes: {', '.join(SCENES)}")
        choice("physics_backend", self.physics_backend, BACKENDS)
        if self.render_mode is not None and self.render_mode not in RENDER_MODES:
            raise ValueError(
                f"unknown render_mode {self.render_mode!r}; valid: {', '.join(RENDER_MODES)} "
                "or None"
            )
        for name in (
            "trajectory_kwargs",
            "disturbance",
            "disturbance_kwargs",
            "tether",
            "unmodelled_damping",
            "preview_times",
            "reward_weights",
            "observation_extras",
        ):
            put(self, name, _freeze(getattr(self, name)))
        times = np.asarray(self.preview_times, dtype=float)
        if times.ndim != 1 or not np.all(np.isfinite(times)):
            raise ValueError("preview_times must be a 1-D sequence of finite times (s)")
        extras = self.observation_extras
        for extra in extras:
            choice("observation_extras entry", extra, OBSERVATION_EXTRAS)
        if len(set(extras)) != len(extras):
            raise ValueError(f"observation_extras repeats an entry: {extras!r}")
        self.physics_step()  # each raises naming the field
        self.damping()
        self.weights()
        self.attitude_law()

    def build_trajectory(self) -> Trajectory:
        """The env's own trajectory: a copy of a given one (vector envs must not share state),
        or one made from its name and ``trajectory_kwargs``.

        Raises:
            ValueError: an unknown name (the message lists them) or keyword.
        """
        if isinstance(self.trajectory, Trajectory):
            return copy.deepcopy(self.trajectory)
        return make_trajectory(self.trajectory, **dict(self.trajectory_kwargs or {}))

    def build_disturbance(self) -> Disturbance:
        """The env's own disturbance: the chosen one (:meth:`chosen_disturbance`) with the
        scene's ``tether`` added. With a ``tether`` (the pool id's spring-chain tether) the
        result is the tether alone while the chosen disturbance is ``zero``, else
        ``Sum(tether, chosen)``; a chosen disturbance that brings its own tether or cable
        (``disturbance="cable"``) replaces the scene's, and ``tether=None`` removes it.

        Raises:
            ValueError: as :meth:`chosen_disturbance`, or a ``tether`` that is not a tether
                or cable (a spec ``{"type": "tether" | "cable", ...}``).
        """
        chosen = self.chosen_disturbance()
        if self.tether is None or chosen.tether() is not None:
            return chosen
        scene = _built(self.tether, {}, "tether")
        if scene.tether() is None:
            raise ValueError(
                "tether must be a tether or cable ({'type': 'tether' | 'cable', ...}), got "
                f"{self.tether!r}"
            )
        return scene if isinstance(chosen, Zero) else Sum(scene, chosen)

    def chosen_disturbance(self) -> Disturbance:
        """The ``disturbance`` keyword's disturbance: a copy of a given object, or one made
        from a spec or a name with ``disturbance_kwargs`` over the spec's keys (they may
        declare ranges, ``{"uniform": [lo, hi]}``).

        Raises:
            ValueError: an unknown name (the message lists them), a bad keyword, or
                ``disturbance_kwargs`` beside a ``Disturbance`` object.
        """
        return _built(self.disturbance, dict(self.disturbance_kwargs or {}))

    def physics_step(self) -> tuple[float, int]:
        """The physics step (s) and the substeps per control period: ``physics_timestep``,
        or the scene's default (:data:`SCENE_TIMESTEP`) capped at the control period."""
        period = self.control_period
        timestep = self.physics_timestep
        if timestep is None:
            timestep = min(SCENE_TIMESTEP[self.scene], period)
        if not (math.isfinite(timestep) and 0 < timestep <= period):
            raise ValueError(
                f"physics_timestep must be in (0, control_period], got {self.physics_timestep!r}"
            )
        n_sub = round(period / timestep)
        if n_sub > MAX_SUBSTEPS:
            raise ValueError(
                f"control_period {period} s needs {n_sub} physics steps of {timestep} s; "
                f"at most {MAX_SUBSTEPS} per control period"
            )
        if abs(n_sub * timestep - period) > 1e-9 * period:
            raise ValueError(f"physics_timestep {timestep} must divide control_period {period}")
        return timestep, n_sub

    def damping(self) -> dict[str, float | tuple[float, float]]:
        """``unmodelled_damping`` checked: name -> value or ``(low, high)`` (N s/m, N m s/rad;
        each <= 0, since damping opposes the motion)."""
        spec = self.unmodelled_damping
        if spec is None:
            return {}
        if not isinstance(spec, Mapping):
            raise ValueError(f"unmodelled_damping must be a table, got {type(spec).__name__}")
        out: dict[str, float | tuple[float, float]] = {}
        for name, value in spec.items():
            if name not in DAMPING_NAMES:
                raise ValueError(
                    f"unmodelled_damping: unknown {name!r}; valid: {', '.join(DAMPING_NAMES)}"
                )
            where = f"unmodelled_damping.{name}"
            if isinstance(value, Mapping):
                bounds = value.get(RANGE_KEY)
                if set(value) != {RANGE_KEY} or not isinstance(bounds, tuple) or len(bounds) != 2:
                    raise ValueError(f"{where}: a range is {{{RANGE_KEY} = [low, high]}}")
                low, high = (_nonpositive(where, b) for b in bounds)
                if low > high:
                    raise ValueError(f"{where}: low > high ({low} > {high})")
                out[name] = (low, high)
            else:
                out[name] = _nonpositive(where, value)
        return out

    def weights(self) -> dict[str, float]:
        """The reward weights in force: :data:`REWARD_WEIGHTS` with ``reward_weights`` over
        them (each >= 0)."""
        out = dict(REWARD_WEIGHTS)
        for key, value in (self.reward_weights or {}).items():
            if key not in REWARD_WEIGHTS:
                raise ValueError(
                    f"unknown reward weight {key!r}; valid: {', '.join(REWARD_WEIGHTS)}"
                )
            out[key] = bounded(f"reward_weights[{key!r}]", value, low=0.0, inclusive=True)
        return out

    def attitude_law(self) -> AttitudeHold | None:
        """The 6-DOF attitude hold (ArduSub's gains for True), None for False or 4 DOF."""
        hold = self.attitude_hold
        if isinstance(hold, bool):
            law = AttitudeHold.ardusub() if hold else None
        elif isinstance(hold, AttitudeHold):
            law = hold
        else:
            raise ValueError(f"attitude_hold must be True, False or an AttitudeHold, got {hold!r}")
        return law if self.dofs == 6 else None

    @classmethod
    def keywords(cls) -> tuple[str, ...]:
        """The keyword names, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def make(cls, config: EnvConfig | None = None, **overrides: Any) -> EnvConfig:
        """``config`` (default: all defaults) with ``overrides`` replacing its values.

        Raises:
            TypeError: an override that is not a keyword (the message lists them) or a
                ``config`` that is not an :class:`EnvConfig`.
        """
        if config is not None and not isinstance(config, cls):
            raise TypeError(f"config must be an EnvConfig, got {type(config).__name__}")
        unknown = sorted(set(overrides) - set(cls.keywords()))
        if unknown:
            raise TypeError(
                f"BlueROV2Env got unknown keyword(s) {', '.join(unknown)}; valid: "
                + ", ".join(cls.keywords())
            )
        return dataclasses.replace(config or cls(), **overrides)


#: The Python types a TOML value parses to, for the annotation types of :class:`EnvConfig`.
_TOML = {str: str, bool: bool, int: int, float: float, tuple: list, Sequence: list}


def _toml_types(annotation: Any) -> tuple[type, ...]:
    """The TOML value types an annotation admits (classes TOML cannot write are dropped)."""
    origin = typing.get_origin(annotation)
    if origin in (Union, types.UnionType):
        return tuple(t for arg in typing.get_args(annotation) for t in _toml_types(arg))
    base = origin or annotation
    if base is Mapping or base is dict:
        return (dict,)
    return (_TOML[base],) if base in _TOML else ()


def _built(disturbance: object, kwargs: dict[str, Any], field: str = "disturbance") -> Disturbance:
    """A disturbance from a ``Disturbance`` (copied: vector envs must not share state), a
    spec mapping (``kwargs`` over its keys) or a name with ``kwargs``; errors name
    ``field``."""
    if isinstance(disturbance, Disturbance):
        if kwargs:
            raise ValueError(
                "disturbance_kwargs apply to a disturbance given by name, "
                "not to a Disturbance object"
            )
        return copy.deepcopy(disturbance)
    if isinstance(disturbance, Mapping):
        return from_spec({**dict(disturbance), **kwargs})
    if not isinstance(disturbance, str):
        raise ValueError(
            f"{field} must be a name, a spec {{type = name, ...}} or a "
            f"Disturbance, got {type(disturbance).__name__}"
        )
    return from_spec({"type": disturbance, **kwargs})


def toml_schema() -> dict[str, tuple[type, ...]]:
    """Each keyword of :class:`EnvConfig` and the TOML value types it takes (``float``
    admits an integer too; ``None`` is written by leaving the key out)."""
    hints = typing.get_type_hints(EnvConfig)
    return {name: _toml_types(hints[name]) for name in EnvConfig.keywords()}
