"""auv_gym: a MuJoCo BlueROV2 Heavy Gymnasium environment with pluggable disturbances.

``import auv_gym`` registers two environments (and the ids installed packages declare in the
entry-point group ``auv_gym.envs``, :func:`auv_gym.plugins.register_envs`):

* ``auv_gym/BlueROV2-v1`` -- open water, 4-DOF, lemniscate, no disturbance by default;
* ``auv_gym/BlueROV2Pool-v1`` -- the 3 x 5 x 4 m pool, 6-DOF, 1 m circle at 1 m depth,
  a spring-chain tether tied to a wall, white sensor noise.

The v0 ids changed behaviour in place and are gone: Gymnasium answers them with
``DeprecatedEnv`` naming v1 (the *Version History* of :class:`~auv_gym.env.BlueROV2Env`).
Every keyword is a field of :class:`~auv_gym.config.EnvConfig`.
"""

from __future__ import annotations

from gymnasium.envs.registration import register

from auv_gym._lazy import lazy_names
from auv_gym.disturbances import POOL_WALL_ANCHOR
from auv_gym.plugins import register_envs

__all__ = [
    "DISTURBANCES",
    "PARAMETER_SETS",
    "POOL_KWARGS",
    "TABLE_I",
    "TRAJECTORIES",
    "VON_BENZON_2022",
    "BlueROV2Env",
    "Disturbance",
    "DisturbanceSample",
    "EnvConfig",
    "Trajectory",
    "VehicleParams",
    "get_params",
    "make_disturbance",
    "make_trajectory",
    "register_disturbance",
    "register_trajectory",
    "unregister_trajectory",
]

#: Where each public name lives: ``import auv_gym`` registers the ids and imports no
#: simulator (MuJoCo) and no CasADi; a name is imported when first used (PEP 562).
_LAZY = {
    "EnvConfig": "auv_gym.config",
    "DISTURBANCES": "auv_gym.disturbances",
    "Disturbance": "auv_gym.disturbances",
    "DisturbanceSample": "auv_gym.disturbances",
    "make_disturbance": "auv_gym.disturbances",
    "register_disturbance": "auv_gym.disturbances",
    "BlueROV2Env": "auv_gym.env",
    "PARAMETER_SETS": "auv_gym.params",
    "TABLE_I": "auv_gym.params",
    "VON_BENZON_2022": "auv_gym.params",
    "VehicleParams": "auv_gym.params",
    "get_params": "auv_gym.params",
    "TRAJECTORIES": "auv_gym.trajectories",
    "Trajectory": "auv_gym.trajectories",
    "make_trajectory": "auv_gym.trajectories",
    "register_trajectory": "auv_gym.trajectories",
    "unregister_trajectory": "auv_gym.trajectories",
}


__getattr__, __dir__ = lazy_names(__name__, _LAZY)


__version__ = "0.2.0"

#: Keyword arguments of ``auv_gym/BlueROV2Pool-v1`` -- tether anchor on the y = -2.5 m wall,
#: 1 m deep, 2.5 m long, so it is taut over the part of the circle farthest from the wall.
#: The tether is part of the scene (``tether``), not the disturbance: ``gym.make(id,
#: disturbance="paper")`` flies the paper's disturbance *and* the tether
#: (:meth:`~auv_gym.config.EnvConfig.build_disturbance`); ``tether=None`` removes it.
POOL_KWARGS = {
    "scene": "pool",
    "dofs": 6,
    "trajectory": "circle",
    "trajectory_kwargs": {"depth": 1.0},
    "tether": {"type": "tether", "anchor": POOL_WALL_ANCHOR, "length": 2.5},
    "sensors": "white",
}

# The entry point wraps the env in a TimeLimit at its trajectory's end (auv_gym.time_limit):
# the made env's spec.max_episode_steps follows the trajectory and control period given.
register(id="auv_gym/BlueROV2-v1", entry_point="auv_gym.time_limit:make_env")
register(
    id="auv_gym/BlueROV2Pool-v1", entry_point="auv_gym.time_limit:make_env", kwargs=POOL_KWARGS
)
# and the ids installed packages add (entry points "auv_gym.envs", e.g. the benchmark's
# training env auv_bench/BlueROV2Train-v1): registered, not imported
register_envs()
