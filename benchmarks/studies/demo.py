"""A short demonstration: the paper's lemniscate under the paper's disturbance, flown by the
PD baseline and by every registered method that can run here; prints the mean tracking
error of each.

Usage::

    auv-bench demo [--dofs 4] [--seed 0]

The module imports no simulator until it runs: the CLI builds ``demo``'s parser from
:class:`DemoOptions`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from benchmarks.harness.options import Options, command_line, option
from controllers.registry import METHODS


def names() -> tuple[str, ...]:
    """The PD baseline and every registered method that can run here, in run order."""
    others = (m for m, spec in METHODS.items() if m != "pd" and not spec.unavailable())
    return ("pd", *others)


def rows(dofs: int = 4, seed: int = 0) -> Iterator[tuple[str, dict[str, float]]]:
    """``(method, metrics)`` as each method's episode finishes (see :func:`run_all`)."""
    import gymnasium as gym
    import numpy as np

    import auv_gym  # noqa: F401  (registers the environments)
    from benchmarks.harness.runner import run_episode
    from controllers.methods import make_method

    for name in names():
        disturbance = "zero" if name in METHODS and METHODS[name].disturbance_free else "paper"
        env = gym.make("auv_gym/BlueROV2-v1", dofs=dofs, disturbance=disturbance)
        controller = make_method(name)
        log = run_episode(env, controller, seed=seed)
        env.close()
        late = log[log.time > 2.0]
        yield (
            name,
            {
                "mean_error_m": float(late.position_error.mean()),
                "max_error_m": float(late.position_error.max()),
                "mpc_ms_median": float(np.median(log.mpc_ms)),
                "failures": int(log.failed.sum()),
                "steps": len(log),
            },
        )


def run_all(
    dofs: int = 4,
    seed: int = 0,
    each: Callable[[str, dict[str, float]], None] | None = None,
) -> dict[str, dict[str, float]]:
    """Every method's episode (:func:`names`) on the lemniscate under the paper's
    disturbance (its disturbance-free methods without it): the position error (m) after the
    first 2 s, the median MPC time (ms), failed solves and steps. ``each(name, metrics)`` is
    called as each finishes."""
    results = {}
    for name, metrics in rows(dofs, seed):
        results[name] = metrics
        if each is not None:
            each(name, metrics)
    return results


@dataclass(frozen=True)
class DemoOptions(Options):
    """``auv-bench demo``'s options."""

    dofs: int = option(4, choices=(4, 6), help="4- or 6-DOF")
    seed: int = option(0, help="the episode's seed")


def run(options: DemoOptions) -> int:
    """Print a row per method as its episode finishes."""
    print(
        f"lemniscate (83.8 s), paper disturbance, dofs={options.dofs}, seed={options.seed}; "
        "position error after the first 2 s"
    )
    width = max(len("method"), *(len(n) for n in names()))
    print(f"{'method':{width}s} {'mean [m]':>9s} {'max [m]':>9s} {'MPC ms':>7s} {'fails':>5s}")

    def row(name: str, r: dict[str, float]) -> None:  # one line as each method finishes
        print(
            f"{name:{width}s} {r['mean_error_m']:9.4f} {r['max_error_m']:9.4f} "
            f"{r['mpc_ms_median']:7.2f} {r['failures']:5d}",
            flush=True,
        )

    run_all(options.dofs, options.seed, each=row)
    return 0


main = command_line(DemoOptions, run, "auv-bench demo", __doc__)

if __name__ == "__main__":
    raise SystemExit(main())
