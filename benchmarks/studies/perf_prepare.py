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

import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym

import auv_gym  # noqa: F401  (registers the ids)
from benchmarks.harness.errors import UsageError
from benchmarks.harness.job import pin_threads
from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_report
from benchmarks.harness.runner import run_episode
from benchmarks.harness.scenarios import load_scenario

__all__ = [
    "PerfPrepareOptions",
    "episode_seconds",
    "main",
    "run",
]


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


@dataclass(frozen=True)
class PerfPrepareOptions(Options):
    """``auv-bench perf prepare``'s options."""

    methods: tuple[str, ...] = option(
        ("df-gp", "lambda-1.0", "gp-mpc", "no-gp"), help="methods timed, in this order"
    )
    repeats: int = option(3, help="episodes (seeds) per method and setting")
    out: Path | None = option(None, help="also write the report here")

    def __post_init__(self) -> None:
        if self.repeats < 1:
            raise UsageError("--repeats must be >= 1")


def run(options: PerfPrepareOptions) -> int:
    """Time episodes with the skip of thrown-away preparations off and on."""
    pin_threads()
    times: dict[tuple[str, bool], list[float]] = {}
    for seed in range(options.repeats):
        for skip in (False, True):  # alternating: drifts of the machine hit both alike
            for method in options.methods:
                times.setdefault((method, skip), []).append(episode_seconds(method, seed, skip))
    rows = []
    for method in options.methods:
        off = statistics.median(times[(method, False)])
        on = statistics.median(times[(method, True)])
        rows.append(f"| {method} | {off:.2f} | {on:.2f} | {on / off:.3f} |")
    write_report(
        "Skipping thrown-away RTI preparations",
        f": one `paper-sim` episode per method and seed (seeds 0-{options.repeats - 1}), skip off "
        "and on alternating in one process, one BLAS thread; median wall time. no-gp is the "
        "null control: its preparations are used every step (its Delta is always 0), so the "
        "skip never acts and its ratio shows the machine's noise.",
        ["method", "off [s]", "on [s]", "on / off"],
        rows,
        options.out,
        print,
        command=options.command,
    )
    return 0


main = command_line(PerfPrepareOptions, run, "auv-bench perf prepare", __doc__)

if __name__ == "__main__":
    raise SystemExit(main())
