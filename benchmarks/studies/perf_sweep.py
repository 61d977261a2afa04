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

import argparse
import tempfile
import time
from pathlib import Path

from benchmarks.harness.helptext import PlainHelpFormatter
from benchmarks.harness.outputs import write_report
from benchmarks.harness.provenance import command_text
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


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The study's options (``prog``: its name in usage messages); :func:`main` parses
    and runs them, and every committed ``Command:`` line is checked against it."""
    parser = argparse.ArgumentParser(
        prog=prog or "auv-bench perf sweep",
        description=__doc__,
        formatter_class=PlainHelpFormatter,
    )
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    return parser


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """The study's command line: ``argv`` (default ``sys.argv[1:]``), ``prog`` its name in
    usage messages (``auv-bench ...`` when run from there)."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    if args.jobs < 1 or args.seeds < 1:
        parser.error(f"--jobs and --seeds must be >= 1, got {args.jobs} and {args.seeds}")
    from benchmarks.executors.ray import ray_session, require_ray

    require_ray()
    runs = 2 * args.seeds
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "perf-sweep.toml"
        path.write_text(SCENARIO)
        scenario = load_scenario(path)
        times = {"local": _timed_sweep(scenario, Path(tmp, "a"), args.seeds, args.jobs, "local")}
        start = time.perf_counter()
        with ray_session(None, args.jobs):
            init = time.perf_counter() - start
            times["ray, cold workers"] = _timed_sweep(
                scenario, Path(tmp, "b"), args.seeds, args.jobs, "ray"
            )
            times["ray, warm workers"] = _timed_sweep(
                scenario, Path(tmp, "c"), args.seeds, args.jobs, "ray"
            )
        times["local, again"] = _timed_sweep(
            scenario, Path(tmp, "d"), args.seeds, args.jobs, "local"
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
        f": {runs} runs (2 methods x {args.seeds} seeds of a 5 s episode), {args.jobs} "
        "workers; overhead = (ray - mean of the two local sweeps) / runs.",
        ["sweep", "wall [s]", "per run [s]", "Ray overhead per run [s]"],
        rows,
        args.out,
        print,
        command=command_text(prog or "auv-bench perf sweep", argv),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
