"""Validation returns of trained RL policies over the training distribution's kinds.

    auv-bench study rl-validation DIR [DIR ...] [--episodes 3] [--out FILE]

Each ``DIR`` holds a policy of ``auv-bench train-rl`` (``policy.zip``, ``vecnormalize.pkl``,
``train.json``). Its deterministic return (the env's reward, no alive bonus) is measured on
the same fixed random tasks (seeds 10,000 + k: trajectory and disturbance sequence as in
training, never the benchmark scenarios) for four measurement/vehicle kinds -- exact
measurements on the 4-DOF vehicle (the training curves' evaluation), the BlueROV2 sensors
on the 6-DOF vehicle with thrusters and attitude hold in open water, and the two pool
scenes (``pool-real``'s env with its cable and ``pool-replica``'s with the identified drag,
on random circles) -- so that policies trained on different mixes are compared on the same
ground. Of several training seeds of one family,
the one with the median mean validation return is the one to ship (a typical seed, not
the luckiest).
"""

from __future__ import annotations

import json
import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks.harness.errors import UsageError
from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_report
from benchmarks.rl.train import SCENE_SCENARIOS, evaluate

#: (sensors, dofs, scene) of each validation kind (the pool scene uses its scenario's own).
KINDS = (
    ("ideal", 4, "water"),
    ("bluerov2", 6, "water"),
    ("bluerov2", 6, "pool"),
    ("bluerov2", 6, "replica"),
)


def kind_name(sensors: str, dofs: int, scene: str) -> str:
    """The column name of a validation kind."""
    if scene in SCENE_SCENARIOS:
        return f"{SCENE_SCENARIOS[scene]} env"
    return f"{sensors}, {dofs}-DOF"


def validate(folder: Path, episodes: int = 3, trust: bool | None = None) -> dict[str, float]:
    """Validation return per kind (``"<sensors>, <dofs>-DOF"``) and their mean. The policy
    is unpickled only after :func:`controllers.rl.check_policy_trust` (``trust``: the
    opt-in; None reads ``AUV_GYM_TRUST_POLICIES``)."""
    from controllers.rl import check_policy_trust

    check_policy_trust(folder, trust)  # before anything unpickles
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.base_class import BaseAlgorithm

    torch.set_num_threads(1)
    facts = json.loads((folder / "train.json").read_text())
    algorithms: dict[str, type[BaseAlgorithm]] = {"sac": sb3.SAC, "ppo": sb3.PPO}
    model = algorithms[facts["algo"]].load(str(folder / "policy.zip"), device="cpu")
    with (folder / "vecnormalize.pkl").open("rb") as fh:
        vec = pickle.load(fh)
    extras = tuple(facts.get("observation_extras", ()))
    stack = int(facts.get("frame_stack", 1))
    residual = facts.get("residual")  # a residual policy flies over its base method
    out = {
        kind_name(*kind): evaluate(model, vec, episodes, extras, stack, *kind, residual)
        for kind in KINDS
    }
    out["mean"] = float(np.mean(list(out.values())))
    return out


def median_run(means: dict[str, float]) -> str:
    """The run whose mean validation return is the median of ``means`` (run -> return); of
    an even number, the lower middle one (the worse of the two typical runs)."""
    if not means:
        raise ValueError("means must hold at least one run")
    ranked = sorted(means, key=lambda run: (means[run], run))
    return ranked[(len(ranked) - 1) // 2]


@dataclass(frozen=True)
class RLValidationOptions(Options):
    """``auv-bench study rl-validation``'s options."""

    dirs: tuple[Path, ...] = option(positional=True, help="training folders (train.json)")
    episodes: int = option(3, help="fixed random tasks per kind")
    out: Path | None = option(None, help="also write the table here")
    trust_policies: bool = option(
        False, help="load these folders' pickles (they can run code: only policies you trained)"
    )


def run(options: RLValidationOptions) -> int:
    """Score each folder's policy on the validation tasks; name each algorithm's median."""
    rows = []
    by_algo: dict[str, dict[str, float]] = {}
    for folder in options.dirs:
        facts = json.loads((folder / "train.json").read_text())
        try:
            scores = validate(folder, options.episodes, trust=options.trust_policies or None)
        except PermissionError as exc:
            raise UsageError(f"{exc} (or pass --trust-policies)") from None
        by_algo.setdefault(facts["algo"], {})[str(folder)] = scores["mean"]
        rows.append(
            f"| {folder} | {facts['algo']} | {facts['timesteps']:,} | "
            + " | ".join(f"{v:.3f}" for v in scores.values())
            + " |"
        )
    kinds = [kind_name(*kind) for kind in KINDS]
    write_report(
        "RL validation returns",
        f": {options.episodes} fixed random tasks per kind (seeds 10,000+), deterministic "
        "policy, the env's reward without the training bonus (0 is perfect tracking at zero "
        "effort). Median run of each algorithm (the one to ship): "
        + "; ".join(f"{algo}: `{median_run(m)}`" for algo, m in sorted(by_algo.items()))
        + ".",
        ["policy", "algo", "steps", *(f"return ({k})" for k in kinds), "mean"],
        rows,
        options.out,
        print,
        command=options.command,
    )
    return 0


main = command_line(RLValidationOptions, run, "auv-bench study rl-validation", __doc__)

if __name__ == "__main__":
    raise SystemExit(main())
