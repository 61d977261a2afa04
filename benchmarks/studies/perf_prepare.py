"""What skipping the learners' thrown-away RTI preparations saves (issue #39, item 8).

    auv-bench perf prepare [--methods df-gp lambda-1.0 gp-mpc no-gp] [--repeats 3] [--out FILE]

A learner's Delta changes every step, so the preparation the harness makes after each action
(:meth:`controllers.methods.MPCController.prepare`) is thrown away by the next solve, which
assembles its QP again. ``MPCController.prepare`` skips such preparations after
``DISCARDED_BEFORE_SKIP`` of them in a row (a preparation is a pure function of its inputs,
so no number changes: ``tests/test_mpc.py``). Here one ``paper-sim`` episode per method and
seed is timed with the skip off (the threshold set out of reach) and on, alternating in one
process with one BLAS thread; the report gives the median episode wall time of each and
their ratio (on / off), measured in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import gymnasium as gym

import auv_gym  # noqa: F401  (registers the ids)
from benchmarks.harness.helptext import PlainHelpFormatter
from benchmarks.harness.job import pin_threads
from benchmarks.harness.outputs import write_report
from benchmarks.harness.provenance import command_text
from benchmarks.harness.runner import run_episode
from benchmarks.harness.scenarios import load_scenario

__all__ = ["episode_seconds", "main"]


def episode_seconds(method: str, seed: int, skip: bool) -> float:
    """Wall time (s) of one ``paper-sim`` episode of ``method`` with the skip on or off."""
    import controllers.methods as methods
    from controllers.registry import make_method

    scenario = load_scenario("paper-sim")
    saved = methods.DISCARDED_BEFORE_SKIP
    methods.DISCARDED_BEFORE_SKIP = saved if skip else 10**9
    try:
        env = gym.make("auv_gym/BlueROV2-v1", **scenario.env_kwargs())
        controller = make_method(method, **scenario.method_kwargs(method))
        start = time.perf_counter()
        run_episode(env, controller, seed=seed)
        seconds = time.perf_counter() - start
        env.close()
    finally:
        methods.DISCARDED_BEFORE_SKIP = saved
    return seconds


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The study's options (``prog``: its name in usage messages); :func:`main` parses
    and runs them, and every committed ``Command:`` line is checked against it."""
    parser = argparse.ArgumentParser(
        prog=prog or "auv-bench perf prepare",
        description=__doc__,
        formatter_class=PlainHelpFormatter,
    )
    parser.add_argument("--methods", nargs="+", default=["df-gp", "lambda-1.0", "gp-mpc", "no-gp"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None, help="also write the report here")
    return parser


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """The study's command line (module docstring)."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    pin_threads()
    times: dict[tuple[str, bool], list[float]] = {}
    for seed in range(args.repeats):
        for skip in (False, True):  # alternating: drifts of the machine hit both alike
            for method in args.methods:
                times.setdefault((method, skip), []).append(episode_seconds(method, seed, skip))
    rows = []
    for method in args.methods:
        off = statistics.median(times[(method, False)])
        on = statistics.median(times[(method, True)])
        rows.append(f"| {method} | {off:.2f} | {on:.2f} | {on / off:.3f} |")
    write_report(
        "Skipping thrown-away RTI preparations",
        f": one `paper-sim` episode per method and seed (seeds 0-{args.repeats - 1}), skip off "
        "and on alternating in one process, one BLAS thread; median wall time. no-gp is the "
        "null control: its preparations are used every step (its Delta is always 0), so the "
        "skip never acts and its ratio shows the machine's noise.",
        ["method", "off [s]", "on [s]", "on / off"],
        rows,
        args.out,
        print,
        command=command_text(prog or "auv-bench perf prepare", argv),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
