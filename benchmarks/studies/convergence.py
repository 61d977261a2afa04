"""Time-step convergence of the plant: the default physics step against a fine reference.

Usage::

    auv-bench study convergence [--reference-step 0.0005] [--out results/convergence.md]
    auv-bench study convergence --scenario pool-tether pool-real [--steps 0.001 ...]
                                     [--reference-step 0.0005] [--out results/physics_step.md]

For each mode (4-DOF; 6-DOF through the thrusters with the attitude hold) the nominal MPC
flies the paper's lemniscate with the paper's disturbance once at the default physics step
(0.05 s in open water); its action sequence is then replayed open loop with the physics step
``--reference-step``. The table gives the largest position and attitude differences between
the two over the 83.8 s run: the discretisation error of the default step.

``--scenario`` (a pool scenario: 6-DOF, thrusters, attitude hold, tether) is the accuracy
study that chooses the pool's physics step: the nominal MPC flies the scenario (seed 0) at
the scene's current default step, and its actions are replayed open loop at each of
``--steps`` and at ``--reference-step``. The physical cable's link stiffness is the largest
RK4 keeps stable at the step (``auv_gym.scene._add_cable``), so a finer step is also a
stiffer, more nearly inextensible chain: the differences include that model change, and the
reference is both the finest discretisation and the most physical cable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict

import gymnasium as gym
import numpy as np
import pandas as pd

import auv_gym  # noqa: F401  (registers the environments)
from benchmarks.harness.errors import UsageError
from benchmarks.harness.metrics import path_error
from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import code_version, git_commit
from benchmarks.harness.runner import base_env
from controllers.base import ControlContext
from controllers.methods import make_method

MODES: dict[str, dict[str, Any]] = {
    "dofs=4": {"dofs": 4},
    "dofs=6, thrusters + attitude hold": {"dofs": 6},
}


class _Flight(TypedDict):
    """One episode of :func:`_fly`."""

    poses: np.ndarray  # (T, 6) after each step
    tensions: np.ndarray  # (T,) tether tensions (N)
    flown: np.ndarray  # (T, 4) the actions flown
    path: float  # path error (m)


def _fly(kwargs: dict, actions: np.ndarray | None) -> _Flight:
    """One episode (seed 0) of ``BlueROV2-v1`` with the env keywords ``kwargs``: closed loop
    with the nominal MPC when ``actions`` is None, else ``actions`` replayed. Returns the
    poses (T, 6) after each step, the tether tensions (T,), the actions flown (T, 4) and the
    path error (m, :func:`path_error`)."""
    env = gym.make("auv_gym/BlueROV2-v1", **{"max_position_error": 1e6, **kwargs})
    controller = make_method("no-gp") if actions is None else None
    if controller is not None:
        controller.reset(ControlContext.from_env(env))
    obs, info = env.reset(seed=0)
    poses: list[np.ndarray] = []
    tensions: list[float] = []
    flown: list[np.ndarray] = []
    for k in range(len(actions) if actions is not None else 10**9):
        if actions is not None:
            action = actions[k]
        else:
            assert controller is not None  # made when there are no actions to replay
            action = controller.act(obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        poses.append(info["eta"])
        tensions.append(info.get("tether_tension", 0.0))
        flown.append(np.asarray(action, dtype=float))
        if terminated or truncated:
            break
    pose_array = np.array(poses)
    path = path_error(pd.DataFrame(pose_array[:, :2], columns=["x", "y"]), base_env(env).trajectory)
    env.close()
    return {
        "poses": pose_array,
        "tensions": np.array(tensions),
        "flown": np.array(flown),
        "path": path,
    }


def _fly_scenario(scenario: str, timestep: float | None, actions: np.ndarray | None) -> _Flight:
    """:func:`_fly` on ``scenario``'s env at the physics step ``timestep`` (None: the scene's
    default)."""
    from benchmarks.harness.scenarios import load_scenario

    kwargs = load_scenario(scenario).env_kwargs()
    if timestep is not None:
        kwargs["physics_timestep"] = timestep
    return _fly(kwargs, actions)


def run_scenarios(
    scenarios: list[str], steps: list[float], reference_step: float, out: Path | None
) -> str:
    """The pool's physics-step study on each scenario, one report (see the module
    docstring); returns its text."""
    steps_text = " ".join(f"{h:g}" for h in sorted(steps))
    sections = [
        "# Physics step of the pool: accuracy study",
        "",
        f"Command: `auv-bench study convergence --scenario {' '.join(scenarios)} "
        f"--steps {steps_text} --reference-step {reference_step:g}`. Code: auv-gym "
        f"{code_version()}, commit {git_commit() or 'unknown'}. Per scenario: the nominal MPC "
        "flies it (seed 0) at the scene's default step; its actions are replayed at each "
        f"step below and at the {reference_step * 1000:g} ms reference; differences to the "
        "reference over the whole episode. The cable's links are as stiff as RK4 allows at "
        "each step (see `benchmarks/studies/convergence.py`): its differences include that model "
        "change. Closed-loop path error: the nominal MPC flies the scenario at that step "
        "(the benchmark's trajectory error, seed 0), against the same at the reference. "
        "Speed per step: `auv-bench perf env` (`results/perf_env.md`).",
    ]
    for scenario in scenarios:
        rows, ref_path = _scenario_rows(scenario, steps, reference_step)
        sections += [
            "",
            f"## `{scenario}` (closed-loop path error at the reference: {ref_path:.5f} m)",
            "",
            "| physics step [ms] | substeps per control step | steps | max position "
            "difference [m] | RMS position difference [m] | max attitude difference "
            "[deg] | RMS tension difference [N] | max reference tension [N] | "
            "closed-loop path error [m] (vs reference) |",
            "|---|" + "---:|" * 8,
            *rows,
        ]
    text = "\n".join(sections) + "\n"
    print(text)
    if out is not None:
        write_atomic(out, text)
    return text


def _scenario_rows(
    scenario: str, steps: list[float], reference_step: float
) -> tuple[list[str], float]:
    """Table rows of one scenario and its closed-loop path error at the reference."""
    actions = _fly_scenario(scenario, None, None)["flown"]
    reference = _fly_scenario(scenario, reference_step, actions)
    ref_pose, ref_tension = reference["poses"], reference["tensions"]
    ref_path = _fly_scenario(scenario, reference_step, None)["path"]
    rows = []
    for h in sorted(steps):
        replay = _fly_scenario(scenario, h, actions)
        pose, tension = replay["poses"], replay["tensions"]
        path = _fly_scenario(scenario, h, None)["path"]
        n = min(len(pose), len(ref_pose))
        dpos = np.linalg.norm(pose[:n, :3] - ref_pose[:n, :3], axis=1)
        datt = np.max(np.abs(pose[:n, 3:] - ref_pose[:n, 3:]))
        dten = np.abs(tension[:n] - ref_tension[:n])
        rows.append(
            f"| {h * 1000:g} | {round(0.05 / h)} | {n} | {np.max(dpos):.2e} | "
            f"{np.sqrt(np.mean(dpos**2)):.2e} | {math.degrees(datt):.2e} | "
            f"{np.sqrt(np.mean(dten**2)):.3g} | {np.max(ref_tension[:n]):.3g} | "
            f"{path:.5f} ({path / ref_path - 1.0:+.1%}) |"
        )
    return rows, ref_path


def step_table(reference_step: float, out: Path | None) -> list[str]:
    rows = []
    for label, kwargs in MODES.items():
        kwargs = {"disturbance": "paper", **kwargs}
        closed = _fly(kwargs, None)
        coarse, actions = closed["poses"], closed["flown"]
        fine = _fly({**kwargs, "physics_timestep": reference_step}, actions)["poses"]
        n = min(len(coarse), len(fine))
        dpos = np.max(np.linalg.norm(coarse[:n, :3] - fine[:n, :3], axis=1))
        datt = np.max(np.abs(coarse[:n, 3:] - fine[:n, 3:]))
        rows.append(f"| {label} | {n} | {dpos:.2e} | {math.degrees(datt):.2e} |")
    text = (
        "\n".join(
            [
                "# Physics step convergence",
                "",
                "Command: `auv-bench study convergence --reference-step "
                f"{reference_step:g}`. Nominal MPC (no-gp) on the lemniscate with the paper "
                "disturbance at the default 0.05 s physics step; the same actions replayed "
                f"with a {reference_step:g} s step.",
                "",
                "| mode | steps | max position difference [m] | max attitude difference [deg] |",
                "|---|---:|---:|---:|",
                *rows,
            ]
        )
        + "\n"
    )
    print(text)
    if out is not None:
        write_atomic(out, text)
    return rows


@dataclass(frozen=True)
class ConvergenceOptions(Options):
    """``auv-bench study convergence``'s options."""

    reference_step: float = option(0.0005, help="the fine physics step (s)")
    scenario: tuple[str, ...] | None = option(None, help="pool scenarios: the step study")
    steps: tuple[float, ...] = option(
        (0.001, 0.0025, 0.005, 0.01, 0.0125, 0.025), help="physics steps (s) of the step study"
    )
    out: Path | None = option(None, help="also write the table here")

    def __post_init__(self) -> None:
        ratio = 0.05 / self.reference_step if self.reference_step > 0 else 0.0
        if self.scenario is None and (ratio < 1 or abs(ratio - round(ratio)) > 1e-6):
            raise UsageError("--reference-step must be positive and divide 0.05 s")


def run(options: ConvergenceOptions) -> int:
    """The open-water convergence table, or the pool's step study (``--scenario``)."""
    if options.scenario is not None:
        run_scenarios(
            list(options.scenario), list(options.steps), options.reference_step, options.out
        )
        return 0
    step_table(options.reference_step, options.out)
    return 0


main = command_line(ConvergenceOptions, run, "auv-bench study convergence", __doc__)

if __name__ == "__main__":
    raise SystemExit(main())
