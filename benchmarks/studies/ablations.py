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

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym

import auv_gym  # noqa: F401  (registers the environments)
from benchmarks.harness.helptext import PlainHelpFormatter
from benchmarks.harness.metrics import summarise
from benchmarks.harness.outputs import write_report
from benchmarks.harness.provenance import command_text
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


def run(scenario_name: str, seed: int) -> list[dict[str, Any]]:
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


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The study's options (``prog``: its name in usage messages); :func:`main` parses
    and runs them, and every committed ``Command:`` line is checked against it."""
    parser = argparse.ArgumentParser(
        prog=prog or "auv-bench study ablations",
        description=__doc__,
        formatter_class=PlainHelpFormatter,
    )
    parser.add_argument("--scenario", default="paper-sim-nominal")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    return parser


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """The study's command line: ``argv`` (default ``sys.argv[1:]``), ``prog`` its name in
    usage messages (``auv-bench ...`` when run from there)."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    rows = run(args.scenario, args.seed)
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
        f": scenario `{args.scenario}`, seed {args.seed}, one closed-loop episode per row.",
        [
            "variant",
            "trajectory error [m]",
            "prediction error [m/s²]",
            "peak |prediction| [N]",
            "ended early",
        ],
        lines,
        args.out,
        print,
        command=command_text(prog or "auv-bench study ablations", argv),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
