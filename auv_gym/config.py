"""The environment's configuration: one frozen dataclass, the single schema of the
keywords of ``auv_gym/BlueROV2-v1`` (and of :class:`~auv_gym.env.BlueROV2Env`).

Scenario files validate their ``[env]`` table against it
(:func:`toml_schema`: the types each keyword may take in TOML), so a keyword added here is
known everywhere at once. A config is a contract (issue #38): ``__post_init__`` checks every
scalar field and normalises it (``EnvConfig(dofs=5)`` raises, ``control_period=1`` becomes
1.0), and freezes it deeply: mappings become :class:`FrozenDict` and sequences tuples,
copied from the caller's objects, so ``config.trajectory_kwargs["cycles"] = 5`` raises and
a caller's later change to its own dict reaches neither the config nor the env. Values that
need the built objects (the trajectory, disturbance and sensor names and their keywords,
``render_mode``) are checked when the env builds them; objects passed as values (a
``Trajectory``, a ``Disturbance``) are used as given.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

from auv_gym._build import BACKENDS
from auv_gym._validation import bounded, choice, integer
from auv_gym.autopilot import AttitudeHold
from auv_gym.disturbances import Disturbance
from auv_gym.params import VehicleParams
from auv_gym.sensors import SensorSpec
from auv_gym.trajectories import Trajectory

__all__ = ["EnvConfig", "FrozenDict", "toml_schema"]

#: The most control steps a measurement may be delayed by.
MAX_MEASUREMENT_DELAY = 1_000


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
        for name in (
            "trajectory_kwargs",
            "disturbance",
            "disturbance_kwargs",
            "unmodelled_damping",
            "preview_times",
            "reward_weights",
            "observation_extras",
        ):
            put(self, name, _freeze(getattr(self, name)))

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


def toml_schema() -> dict[str, tuple[type, ...]]:
    """Each keyword of :class:`EnvConfig` and the TOML value types it takes (``float``
    admits an integer too; ``None`` is written by leaving the key out)."""
    hints = typing.get_type_hints(EnvConfig)
    return {name: _toml_types(hints[name]) for name in EnvConfig.keywords()}
