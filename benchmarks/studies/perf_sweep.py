"""What the Ray executor costs per run against the local process pool, on this machine.

    auv-bench perf sweep [--seeds 10] [--jobs 2] [--out results/perf_sweep.md]

One short scenario (a 5 s lemniscate, paper disturbance, no-gp and oracle, ``--seeds`` seeds)
is swept four times into fresh folders: (1) ``local`` with ``--jobs`` processes, (2) ``ray``
on a local Ray instance with ``--jobs`` CPUs started for the purpose (the instance's start is
timed separately), (3) ``ray`` again on the same, now warm, instance, (4) ``local`` again.
The per-run overhead is (ray - local) / runs, the cold figure including the workers'
imports; the two local sweeps bound the noise. Each run pins its BLAS/torch threads to 1.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from benchmarks.harness.errors import UsageError
from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_report
from benchmarks.harness.scenarios import Scenario, load_scenario
from benchmarks.harness.sweep import run_sweep

SCENARIO = """name = "perf-sweep"
description = "5 s lemniscate with the paper disturbance"
[env]
trajectory = "lemniscate"
trajectory_kwargs = { cycles = 0.12 }
disturbance = "paper"
reset_noise_scale = 0.02
[run]
methods = ["no-gp", "oracle"]
seeds = 1
"""


def _timed_sweep(scenario: Scenario, out: Path, seeds: int, jobs: int, executor: str) -> float:
    start = time.perf_counter()
    ran = run_sweep(scenario, out, seeds=range(seeds), jobs=jobs, progress=False, executor=executor)
    assert len(ran) == 2 * seeds, ran
    return time.perf_counter() - start


@dataclass(frozen=True)
class PerfSweepOptions(Options):
    """``auv-bench perf sweep``'s options."""

    seeds: int = option(10, help="seeds per method (2 methods)")
    jobs: int = option(2, help="workers of each executor")
    out: Path | None = option(None, help="also write the table here")

    def __post_init__(self) -> None:
        if self.jobs < 1 or self.seeds < 1:
            raise UsageError(f"--jobs and --seeds must be >= 1, got {self.jobs} and {self.seeds}")


def run(options: PerfSweepOptions) -> int:
    """Time the local and the Ray executors on the same small sweep."""
    from benchmarks.executors.ray import ray_session, require_ray

    require_ray()
    runs = 2 * options.seeds
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "perf-sweep.toml"
        path.write_text(SCENARIO)
        scenario = load_scenario(path)
        times = {
            "local": _timed_sweep(scenario, Path(tmp, "a"), options.seeds, options.jobs, "local")
        }
        start = time.perf_counter()
        with ray_session(None, options.jobs):
            init = time.perf_counter() - start
            times["ray, cold workers"] = _timed_sweep(
                scenario, Path(tmp, "b"), options.seeds, options.jobs, "ray"
            )
            times["ray, warm workers"] = _timed_sweep(
                scenario, Path(tmp, "c"), options.seeds, options.jobs, "ray"
            )
        times["local, again"] = _timed_sweep(
            scenario, Path(tmp, "d"), options.seeds, options.jobs, "local"
        )
    base = (times["local"] + times["local, again"]) / 2
    rows = [
        f"| {name} | {t:.2f} | {t / runs:.3f} | "
        + ("-" if name.startswith("local") else f"{(t - base) / runs:+.3f}")
        + " |"
        for name, t in times.items()
    ]
    rows.append(f"| starting the local Ray instance (once) | {init:.2f} | - | - |")
    write_report(
        "Sweep executors: Ray against the local process pool",
        f": {runs} runs (2 methods x {options.seeds} seeds of a 5 s episode), {options.jobs} "
        "workers; overhead = (ray - mean of the two local sweeps) / runs.",
        ["sweep", "wall [s]", "per run [s]", "Ray overhead per run [s]"],
        rows,
        options.out,
        print,
        command=options.command,
    )
    return 0


main = command_line(PerfSweepOptions, run, "auv-bench perf sweep", __doc__)

if __name__ == "__main__":
    raise SystemExit(main())
