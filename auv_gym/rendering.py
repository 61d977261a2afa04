"""MuJoCo rendering of :class:`~auv_gym.env.BlueROV2Env`: an offscreen renderer
(``render_mode="rgb_array"``) or the passive viewer (``"human"``), both from the scene's
``chase`` camera, with the reference path and the current reference point drawn in (the
split of Gymnasium's ``MujocoEnv`` and its ``mujoco_rendering``)."""

from __future__ import annotations

import itertools
from typing import Any

import mujoco
import numpy as np

from auv_gym.trajectories import Trajectory

__all__ = ["RENDER_MODES", "Renderer", "draw_reference"]

#: The render modes the env takes (None for no rendering).
RENDER_MODES = ("rgb_array", "human")
_PATH_POINTS = 300
_PATH_RGBA = np.array([0.1, 0.9, 0.3, 0.9], dtype=np.float32)
_POINT_RGBA = np.array([1.0, 0.2, 0.2, 0.8], dtype=np.float32)


def draw_reference(scene: mujoco.MjvScene, path: np.ndarray, point: np.ndarray) -> None:
    """Add the reference ``path`` (N, 3) as a line strip and the reference ``point`` (3,) as a
    sphere to ``scene``, as far as its free geoms allow (NED world frame, m)."""
    for a, b in itertools.pairwise(path):
        if scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        line, zero = mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3)
        mujoco.mjv_initGeom(geom, line, zero, zero, np.eye(3).ravel(), _PATH_RGBA)
        mujoco.mjv_connector(geom, line, 3.0, a, b)
        scene.ngeom += 1
    if scene.ngeom < scene.maxgeom:
        mujoco.mjv_initGeom(
            scene.geoms[scene.ngeom],
            mujoco.mjtGeom.mjGEOM_SPHERE,
            np.array([0.03, 0, 0]),
            point,
            np.eye(3).ravel(),
            _POINT_RGBA,
        )
        scene.ngeom += 1


class Renderer:
    """The frames of one env: built at the first :meth:`render`, dropped on pickling.

    Args:
        render_mode: one of :data:`RENDER_MODES`, or None.
        width, height: the image size (px) of ``"rgb_array"``.
        trajectory: the reference drawn in.
    """

    def __init__(
        self, render_mode: str | None, width: int, height: int, trajectory: Trajectory
    ) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; valid: {', '.join(RENDER_MODES)} or None"
            )
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        self._renderer: mujoco.Renderer | None = None
        self._viewer: Any = None
        self.set_trajectory(trajectory)

    def set_trajectory(self, trajectory: Trajectory) -> None:
        """Draw ``trajectory`` from now on."""
        self.trajectory = trajectory
        self.path = trajectory.reference(np.linspace(0.0, trajectory.duration, _PATH_POINTS))[:, :3]

    def draw(self, scene: mujoco.MjvScene, time: float) -> None:
        """Draw the path and the reference point at ``time`` (s) into ``scene``."""
        draw_reference(scene, self.path, self.trajectory.reference(time)[:3])

    def render(self, model: mujoco.MjModel, data: mujoco.MjData, time: float) -> np.ndarray | None:
        """The frame (H, W, 3) for ``"rgb_array"``; for ``"human"`` the viewer is synced and
        None returned (None too without a render mode)."""
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(model, self.height, self.width)
            self._renderer.update_scene(data, camera="chase")
            self.draw(self._renderer.scene, time)
            return self._renderer.render().copy()
        if self.render_mode == "human":
            from mujoco import viewer

            if self._viewer is None:
                self._viewer = viewer.launch_passive(model, data)
                self._viewer.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
                self._viewer.cam.fixedcamid = model.camera("chase").id
            with self._viewer.lock():
                self._viewer.user_scn.ngeom = 0
                self.draw(self._viewer.user_scn, time)
            self._viewer.sync()
        return None

    def close(self) -> None:
        """Release the renderer and close the viewer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def __getstate__(self) -> dict[str, Any]:
        """Pickle / deepcopy (vector envs, SB3): everything but the renderer and viewer."""
        return {**self.__dict__, "_renderer": None, "_viewer": None}
