"""``auv-bench power``: the runs per arm a two-arm comparison needs (two-sided Welch), or
the smallest difference that given runs can detect (:mod:`benchmarks.report.intervals`)."""

from __future__ import annotations

from dataclasses import dataclass

from benchmarks.harness.errors import UsageError
from benchmarks.harness.options import Options, option

__all__ = ["PowerOptions", "run"]


@dataclass(frozen=True)
class PowerOptions(Options):
    """``auv-bench power``'s options."""

    sd: tuple[float, float] = option(
        nargs=2,
        metavar=("SD_A", "SD_B"),
        help="standard deviation of each arm (the unit of the difference)",
    )
    diff: float | None = option(None, help="the true difference to detect")
    n: tuple[int, int] | None = option(
        None,
        nargs=2,
        metavar=("N_A", "N_B"),
        help="runs per arm: print the smallest detectable difference",
    )
    power: float = option(0.8, help="the test's power")
    alpha: float = option(0.05, help="the test's level")

    def __post_init__(self) -> None:
        if (self.diff is None) == (self.n is None):
            raise UsageError("give --diff (runs needed) or --n N_A N_B (detectable difference)")
        if not (0.0 < self.power < 1.0 and 0.0 < self.alpha < 1.0):
            raise UsageError("--power and --alpha must be in (0, 1)")


def run(options: PowerOptions) -> int:
    """Print the runs needed (``--diff``) or the detectable difference (``--n``)."""
    from benchmarks.report.intervals import detectable_difference, runs_needed

    sd_a, sd_b = options.sd
    how = f"two-sided Welch, alpha {options.alpha:g}, power {options.power:g}"
    try:
        if options.diff is not None:
            n_a, n_b = runs_needed(options.diff, sd_a, sd_b, options.power, options.alpha)
            print(
                f"runs per arm to detect {options.diff:g} (sd {sd_a:g} / {sd_b:g}; {how}): "
                f"{n_a} and {n_b}"
            )
        else:
            assert options.n is not None  # __post_init__: one of the two
            n_a, n_b = options.n
            d = detectable_difference(sd_a, sd_b, n_a, n_b, options.power, options.alpha)
            print(
                f"smallest difference {n_a} + {n_b} runs detect (sd {sd_a:g} / {sd_b:g}; "
                f"{how}): {d:.4g}"
            )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return 0
