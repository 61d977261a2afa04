"""Render a run's step log into a clip: the vehicle flown through its logged poses, the
reference path and point, and the true disturbance force as an arrow.

    auv-bench video RUN_DIR [--out FILE.gif|.mp4] [--stride 2] [--start 0] [--duration S]
                    [--width 480] [--height 360] [--arrow-scale 0.15]

``RUN_DIR`` is a sweep's ``runs/<method>/seed<k>`` folder (its ``steps.csv.gz``; the sweep's
``scenario.toml`` two levels up gives the vehicle, scene and reference). Frames are MuJoCo
renders from the env's chase camera (headless: ``MUJOCO_GL=egl``) of every ``stride``-th
logged step, played at the env's control rate divided by ``stride`` (real time); the arrow
starts 0.3 m above the vehicle and has ``arrow_scale`` m per N of the horizontal disturbance
(``delta_x``, ``delta_y``, world NED). Written with imageio: GIF by Pillow, MP4 needs the
``imageio-ffmpeg`` package.
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import auv_gym  # noqa: F401  (registers the environments)
from benchmarks.harness.errors import UsageError
from benchmarks.harness.runner import base_env
from benchmarks.harness.scenarios import load_scenario
from benchmarks.harness.store import finished_runs, read_steps

__all__ = ["render_run"]

_ARROW_RGBA = np.array([1.0, 0.55, 0.0, 0.9], dtype=np.float32)
_ARROW_HEIGHT = 0.3  # m above the vehicle's origin: clear of the frame


def _arrow(scene: mujoco.MjvScene, start: np.ndarray, force: np.ndarray, scale: float) -> None:
    """An arrow from ``start`` along ``force`` (N), ``scale`` m per N (none if ~0)."""
    end = start + scale * force
    if scene.ngeom >= scene.maxgeom or np.linalg.norm(end - start) < 1e-4:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).ravel(), _ARROW_RGBA
    )
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, 0.02, start, end)
    scene.ngeom += 1


def render_run(
    run_dir: Path,
    out: Path | None = None,
    stride: int = 2,
    start: float = 0.0,
    duration: float | None = None,
    width: int = 480,
    height: int = 360,
    arrow_scale: float = 0.15,
) -> tuple[Path, int]:
    """Write the clip of ``run_dir`` (default ``run_dir/episode.gif``); returns its path and
    frame count."""
    import imageio.v3 as iio

    run_dir = Path(run_dir)
    steps_path = run_dir / "steps.csv.gz"
    scenario_path = run_dir.parent.parent.parent / "scenario.toml"
    for path in (steps_path, scenario_path):
        if not path.is_file():
            raise FileNotFoundError(
                f"{path} not found: RUN_DIR must be a sweep's runs/<method>/seed<k> folder "
                "with its step log"
            )
    if stride < 1:
        raise UsageError(f"stride must be >= 1, got {stride}")
    # through the checked store: a finished run whose summary names this folder's method,
    # seed and the sweep's scenario hash (a copied or mislabelled folder is refused)
    sweep, method = run_dir.parent.parent.parent, run_dir.parent.name
    stored = {run.folder.name: run for run in finished_runs(sweep, method)}
    run = stored.get(run_dir.name)
    if run is None or run.folder.resolve() != run_dir.resolve():
        raise UsageError(
            f"{run_dir} is not a finished run of {sweep} (runs/<method>/seed<k> with a "
            "summary naming them)"
        )
    log = read_steps(run_dir)
    end = math.inf if duration is None else start + duration
    log = log[(log.time >= start) & (log.time <= end)].iloc[::stride]
    if log.empty:
        raise UsageError(f"no logged steps between {start} s and {end} s")
    scenario = load_scenario(scenario_path)
    # the env gives the plant, scene and reference; the frames come from our own renderer
    env = gym.make("auv_gym/BlueROV2-v1", **scenario.env_kwargs())
    base = base_env(env)
    env.reset(seed=run.seed)
    renderer = mujoco.Renderer(base.plant.model, height, width)
    frames = []
    try:
        for row in log.itertuples(index=False):
            roll, pitch = getattr(row, "roll", 0.0), getattr(row, "pitch", 0.0)
            base.plant.set_state(
                np.array([row.x, row.y, row.z, roll, pitch, row.psi], dtype=float),
                np.array([row.u, row.v, row.w, 0.0, 0.0, row.r], dtype=float),
            )
            base.time = float(row.time)
            renderer.update_scene(base.plant.data, camera="chase")
            base.draw_reference(renderer.scene)
            force = np.array([row.delta_x, row.delta_y, 0.0])
            above = np.array([row.x, row.y, row.z - _ARROW_HEIGHT])  # NED: z up is negative
            _arrow(renderer.scene, above, force, arrow_scale)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
        env.close()
    out = Path(out) if out is not None else run_dir / "episode.gif"
    out.parent.mkdir(parents=True, exist_ok=True)
    fps = 1.0 / (scenario.env.get("control_period", 0.05) * stride)
    tmp = out.with_name(f".{out.stem}.tmp{out.suffix}")
    if out.suffix.lower() == ".gif":
        iio.imwrite(tmp, np.stack(frames), duration=1000.0 / fps, loop=0)
    else:
        iio.imwrite(tmp, np.stack(frames), fps=fps)
    tmp.replace(out)
    return out, len(frames)
