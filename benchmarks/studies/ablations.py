"""Ablations of our deviations from the authors' GP pipeline, measured in closed loop.

    auv-bench study ablations [--scenario paper-sim-nominal] [--seed 0] [--out FILE]

Each row is one closed-loop episode of the scenario (one seed) with one change to a method,
scored like a sweep (trajectory error, prediction error after the D^1 window, runs that
ended early). The changes are the ones the README's *Deviations* paragraph and the
estimators' docstrings quote:

* ``differences``: the authors' GP inputs also held the first differences of the features
  (6-D instead of 3-D; :class:`controllers.estimators.GPEstimator` ``differences=True``);
* ``inducing fixed``: the inducing points chosen once on D^1 instead of dynamically;
* ``no clip, no noise floor``: the dense GP without the +-60 N clip of its prediction and with
  a fitted noise floor of 0 instead of 0.05 (standardised).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

import auv_gym  # noqa: F401  (registers the environments)
from benchmarks.harness.metrics import summarise
from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_report
from benchmarks.harness.runner import base_env, run_episode
from benchmarks.harness.scenarios import load_scenario
from controllers.base import ControlContext, Controller
from controllers.estimators import DFGPEstimator, GPEstimator
from controllers.gp.dense import DenseGP
from controllers.methods import MPCController, _asgp
from controllers.registry import DFGP_LAMBDAS, make_method


def _df_gp(**estimator: Any) -> Callable[[], Controller]:
    def build() -> Controller:
        inducing = estimator.pop("inducing", None)
        make = _asgp(DFGP_LAMBDAS, **({"inducing": inducing} if inducing else {}))
        est = DFGPEstimator(make, "df-gp", num_models=len(DFGP_LAMBDAS), **estimator)
        return MPCController(name="df-gp", estimator=est)

    return build


def _gp_mpc(**estimator: Any) -> Callable[[], Controller]:
    def build() -> Controller:
        est = GPEstimator(lambda h: DenseGP(h, window=10), "gp-mpc", **estimator)
        return MPCController(name="gp-mpc", estimator=est)

    return build


#: (row label, builder) -- the registered methods and their ablations.
VARIANTS: tuple[tuple[str, Callable[[], Controller]], ...] = (
    ("no-gp", lambda: make_method("no-gp")),
    ("df-gp", lambda: make_method("df-gp")),
    ("df-gp, differences (authors' inputs)", _df_gp(differences=True)),
    ("df-gp, inducing fixed on D^1", _df_gp(inducing="fixed")),
    ("gp-mpc", lambda: make_method("gp-mpc")),
    ("gp-mpc, no clip, no noise floor", _gp_mpc(delta_bound=math.inf, min_noise_std=0.0)),
)


def ablate(scenario_name: str, seed: int) -> list[dict[str, Any]]:
    """One row per variant: its label and the run's metrics, or why it failed."""
    scenario = load_scenario(scenario_name)
    rows: list[dict[str, Any]] = []
    for label, build in VARIANTS:
        env = gym.make("auv_gym/BlueROV2-v1", **scenario.env_kwargs())
        try:
            log = run_episode(env, build(), seed=seed, context=ControlContext.from_env(env))
        except (ArithmeticError, ValueError) as exc:  # report it: a variant that breaks
            t = base_env(env).time
            rows.append({"variant": label, "failed": f"{type(exc).__name__} at t = {t:.2f} s"})
            env.close()
            continue
        base = base_env(env)
        metrics, _ = summarise(log, base.trajectory, base.params.mass_4dof, scenario.disturbed_axes)
        env.close()
        peak = max(abs(log[f"delta_pred_{a}"]).max() for a in scenario.disturbed_axes)
        rows.append({"variant": label, **metrics, "peak_prediction_N": float(peak)})
    return rows


@dataclass(frozen=True)
class AblationsOptions(Options):
    """``auv-bench study ablations``'s options."""

    scenario: str = option("paper-sim-nominal", help="the scenario of every row")
    seed: int = option(0, help="the episode's seed")
    out: Path | None = option(None, help="also write the table here")


def run(options: AblationsOptions) -> int:
    """One closed-loop episode per variant; the table."""
    rows = ablate(options.scenario, options.seed)
    lines = [
        f"| {r['variant']} | failed: {r['failed']} | - | - | - |"
        if "failed" in r
        else f"| {r['variant']} | {r['trajectory_error']:.4f} | "
        + ("-" if math.isnan(r["prediction_error"]) else f"{r['prediction_error']:.3f}")
        + f" | {r['peak_prediction_N']:.0f} | {'yes' if r['terminated'] else 'no'} |"
        for r in rows
    ]
    write_report(
        "GP pipeline ablations",
        f": scenario `{options.scenario}`, seed {options.seed}, one closed-loop episode per row.",
        [
            "variant",
            "trajectory error [m]",
            "prediction error [m/s²]",
            "peak |prediction| [N]",
            "ended early",
        ],
        lines,
        options.out,
        print,
        command=options.command,
    )
    return 0


main = command_line(AblationsOptions, run, "auv-bench study ablations", __doc__)

if __name__ == "__main__":
    raise SystemExit(main())
