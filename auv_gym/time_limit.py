"""The registered ids' episode limit: a ``TimeLimit`` at the trajectory's end.

:class:`~auv_gym.env.BlueROV2Env` truncates itself when its reference trajectory ends
(:attr:`~auv_gym.env.BlueROV2Env.episode_steps`), which depends on the ``trajectory`` and
``control_period`` a user passes. A fixed ``max_episode_steps`` in the registry would cut a
longer trajectory short; none at all leaves ``env.spec.max_episode_steps`` at ``None``,
which rl-zoo3 and SB3's wrappers read. So the ids' entry point, :func:`make_env`, wraps the
env in :class:`TrajectoryTimeLimit`, a Gymnasium ``TimeLimit`` whose limit is the env's own
``episode_steps``, re-read at every reset (``set_task`` may swap the trajectory): the made
env's ``spec.max_episode_steps`` is that number and truncation happens at the same step as
before. ``gym.make(id, max_episode_steps=N)`` still adds Gymnasium's own ``TimeLimit`` outside.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from auv_gym.env import BlueROV2Env

__all__ = ["TrajectoryTimeLimit", "make_env"]


class TrajectoryTimeLimit(gym.wrappers.TimeLimit):
    """``TimeLimit`` at :attr:`BlueROV2Env.episode_steps`, re-read at every reset."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env, max_episode_steps=self._limit(env))

    @staticmethod
    def _limit(env: gym.Env) -> int:
        base = env.unwrapped
        if not isinstance(base, BlueROV2Env):
            raise TypeError(f"TrajectoryTimeLimit wraps a BlueROV2Env, got {type(base).__name__}")
        return base.episode_steps

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset the env (``kwargs`` passed on) and the step count; the limit follows a
        trajectory that ``set_task`` changed."""
        limit = self._limit(self.env)
        if limit != self._max_episode_steps:  # set_task changed the trajectory
            self._max_episode_steps = limit
            self._cached_spec = None
        return super().reset(**kwargs)


def make_env(**kwargs: Any) -> gym.Env:
    """The registered ids' entry point: ``BlueROV2Env(**kwargs)`` in a
    :class:`TrajectoryTimeLimit`."""
    return TrajectoryTimeLimit(BlueROV2Env(**kwargs))
