"""The shipped training setups rerun with rl-zoo3 (DLR-RM/rl-baselines3-zoo, ``rl_zoo3.train``).

    python -m rl_zoo3.train --algo ppo --env auv_bench/BlueROV2Train-v1 --gym-packages auv_gym \\
        --conf-file benchmarks/rl/hyperparams/zoo/ppo.yml --seed 100 --num-threads 1

trains what ``auv-bench train-rl --conf-file benchmarks/rl/hyperparams/ppo.yml --family ppo
--seed 100`` trains: the same envs with the same seeds, the same observation normalisation and
the same algorithm arguments, so the same policy to the bit (``tests/test_rl_zoo.py``, on a
short budget). Two pieces make that hold:

* :data:`ENV_ID`, the training env of :func:`benchmarks.rl.train.make_training_env` as one
  Gymnasium id. ``auv_gym`` registers it from this package's entry point in the group
  ``auv_gym.envs`` (:func:`auv_gym.plugins.register_envs`), so ``--gym-packages auv_gym`` is
  all rl-zoo3 needs. Its keywords are ``train-rl``'s env layout (:class:`LayoutEnv`).
* :func:`zoo_hyperparams`: a family's entry of ``benchmarks/rl/hyperparams/<algo>.yml`` in
  the form ``rl_zoo3.train`` reads -- one entry keyed by the env id, the layout moved into
  ``env_kwargs``. The committed ``benchmarks/rl/hyperparams/zoo/<family>.yml`` are its output
  (``auv-bench train-rl --conf-file FILE --family NAME --export-zoo OUT``; a test keeps them
  equal), so the family files stay the one source of the settings.

rl-zoo3 builds its ``n_envs`` envs from one set of keywords, but a shipped layout differs per
env (env 0 open water with the true state, env 1 open water with the sensors, env 2 the pool,
env 3 the replica). An env learns its place from its first reset's seed, which SB3 sets to
``seed + i`` for env ``i``: :class:`LayoutEnv` builds the env of slot ``seed mod slots``. For a
seed that is a multiple of ``slots`` (every shipped seed: 0, 100, 200 with 4 or 2 envs) env
``i`` is ``train-rl``'s env ``i``; another seed gives the same envs paired with other seeds.
What rl-zoo3 adds is left out of the setup: its ``frame_stack`` (``VecFrameStack`` pads with
zeros, ``train-rl`` with the reset observation, so the stack is in the env's keywords) and,
for an exact rerun, its evaluation (``--eval-freq -1``) and torch threads (``--num-threads 1``,
as ``train-rl``).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym

from benchmarks.harness.errors import UsageError

if TYPE_CHECKING:
    from benchmarks.rl.conf import TrainConf

__all__ = ["ENV_ID", "ZOO", "LayoutEnv", "make_env", "write_zoo_conf", "zoo_command"]

#: The training env's Gymnasium id (registered by ``import auv_gym``, see the module doc).
ENV_ID = "auv_bench/BlueROV2Train-v1"
#: The committed rl-zoo3 files, one per family.
ZOO = Path(__file__).resolve().parent / "hyperparams" / "zoo"


class LayoutEnv(gym.Wrapper):
    """Slot ``seed mod slots`` of a ``train-rl`` layout, chosen at the first reset.

    Until then it holds slot 0's env, built with seed 0, for its spaces (every slot has the
    same spaces); the first reset builds the slot's env anew with the reset's seed, as
    ``train-rl`` builds env ``i`` with ``seed + i``, and later resets pass through. A first
    reset without a seed (an evaluation env) keeps slot 0.

    Args:
        slots: how many parallel envs the layout cycles over (``train-rl``'s ``--envs``).
        scenes, sensors, dofs: each slot's scene, measurement model and vehicle, each list
            cycled on its own (:func:`benchmarks.rl.train.train`).
        extras, alive_bonus, frame_stack, residual: the training env's
            (:func:`benchmarks.rl.train.make_training_env`).
    """

    def __init__(
        self,
        slots: int = 1,
        scenes: tuple[str, ...] | list[str] = ("water",),
        sensors: tuple[str, ...] | list[str] = ("ideal",),
        dofs: tuple[int, ...] | list[int] = (4,),
        extras: tuple[str, ...] | list[str] = (),
        alive_bonus: float = 0.0,
        frame_stack: int = 1,
        residual: str | None = None,
    ) -> None:
        from benchmarks.rl.train import SCENES, _env_layout

        if isinstance(slots, bool) or not isinstance(slots, int) or slots < 1:
            raise UsageError(f"slots must be a positive integer, got {slots!r}")
        if not scenes or any(scene not in SCENES for scene in scenes):
            raise UsageError(f"scenes must name one or more of {', '.join(SCENES)}: {scenes!r}")
        if not sensors or not dofs:
            raise UsageError("sensors and dofs must each name at least one entry")
        kinds, vehicles, places = _env_layout(slots, tuple(sensors), tuple(dofs), tuple(scenes))
        #: Each slot's (sensors, dofs, scene), as ``train.json`` records them.
        self.layout = list(zip(kinds, vehicles, places, strict=True))
        self._common = (tuple(extras), float(alive_bonus))
        self._frame_stack, self._residual = frame_stack, residual
        #: The slot this env is (None until the first reset).
        self.slot: int | None = None
        super().__init__(self._build(0, 0))

    def _build(self, slot: int, seed: int) -> gym.Env:
        from benchmarks.rl.train import make_training_env

        kind, vehicle, place = self.layout[slot]
        extras, alive_bonus = self._common
        return make_training_env(
            seed, extras, alive_bonus, kind, self._frame_stack, vehicle, place, self._residual
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Gymnasium's reset; the first one with a seed settles the slot (class doc)."""
        if self.slot is None:
            self.slot = 0
            if seed is not None:
                self.slot = seed % len(self.layout)
                self.env.close()
                self.env = self._build(self.slot, seed)
        return self.env.reset(seed=seed, options=options)


def make_env(**kwargs: Any) -> gym.Env:
    """The entry point of :data:`ENV_ID`: a :class:`LayoutEnv` of ``kwargs``."""
    return LayoutEnv(**kwargs)


def zoo_hyperparams(conf: TrainConf) -> dict[str, dict[str, Any]]:
    """``conf`` (a family's entry) as the file ``rl_zoo3.train --conf-file`` reads: one entry
    keyed by :data:`ENV_ID`; rl-zoo3's keys, the algorithm's arguments, and the env layout
    with its frame stack as ``env_kwargs``."""
    env = conf.env
    env_kwargs: dict[str, Any] = {
        "slots": conf.envs,
        "scenes": list(env.get("scenes", ["water"])),
        "sensors": list(env.get("sensors", ["ideal"])),
        "dofs": list(env.get("dofs", [4])),
        "extras": list(env.get("extras", [])),
        "alive_bonus": float(env.get("alive_bonus", 0.0)),
        "frame_stack": conf.frame_stack,
        "residual": env.get("residual"),
    }
    entry: dict[str, Any] = {
        "n_timesteps": conf.timesteps,
        "n_envs": conf.envs,
        "policy": "MlpPolicy",
        "normalize": {"norm_obs": True, "norm_reward": conf.norm_reward},
        "env_kwargs": env_kwargs,
        **conf.algo_kwargs,
    }
    return {ENV_ID: entry}


def zoo_command(conf: TrainConf, zoo_file: str | Path, seed: int = 0) -> str:
    """The ``rl_zoo3.train`` command line that reruns ``conf`` from ``zoo_file``."""
    return (
        f"python -m rl_zoo3.train --algo {conf.algo} --env {ENV_ID} --gym-packages auv_gym "
        f"--conf-file {zoo_file} --seed {seed} --num-threads 1 --eval-freq -1"
    )


def write_zoo_conf(conf: TrainConf, path: str | Path) -> Path:
    """Write :func:`zoo_hyperparams` of ``conf`` to ``path`` (YAML, atomically), headed by
    where it came from; returns the path."""
    import yaml

    from benchmarks.harness.outputs import write_atomic

    path = Path(path)
    header = (
        f"# rl-zoo3's hyperparameter file of the family {conf.family!r}, generated from\n"
        f"# benchmarks/rl/hyperparams/{conf.file.name} [{conf.family}] by\n"
        f"#   auv-bench train-rl --conf-file benchmarks/rl/hyperparams/{conf.file.name} "
        f"--family {conf.family} --export-zoo OUT\n"
        "# (edit the family file, not this one). Train with rl-zoo3 (rl-zoo3's evaluation and\n"
        "# torch threads set as train-rl's, benchmarks/rl/zoo.py):\n"
        f"#   {zoo_command(conf, 'OUT', seed=0)}\n"
    )
    body = yaml.safe_dump(zoo_hyperparams(conf), sort_keys=False, default_flow_style=None)
    write_atomic(path, header + body)
    return path
