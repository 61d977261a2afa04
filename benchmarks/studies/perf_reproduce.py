"""Where ``make bench``'s time goes: the runs of a finished ``auv-bench reproduce`` sweep.

    auv-bench perf reproduce [SWEEP] [--out FILE]

Reads each run's ``timing.json`` (written by the run itself: its wall time and the harness'
per-step means) and ``summary.json`` (its steps) from ``SWEEP`` (default
``runs/paper-sim``, where ``make bench`` puts it) and splits each method's mean run into the
controller's ``act`` (of which the MPC's RTI step and the estimator, as the controller
accounts for them), the next step's preparation, and the rest -- the env's steps, the
harness, the run's set-up and its log. Ratios are against ``no-gp``'s run in the same sweep
(the same machine, the same time). Nothing is re-timed: the numbers are the sweep's own, so
the report says which commit ran it.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from benchmarks.harness.errors import UsageError
from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_report

__all__ = [
    "PerfReproduceOptions",
    "main",
    "method_rows",
    "run",
]

#: The baseline of the ratios.
BASELINE = "no-gp"


def method_rows(sweep: Path) -> tuple[dict[str, dict[str, float]], set[str]]:
    """``{method: mean wall s, act s, mpc s, estimator s, prepare s, runs}`` over the
    sweep's runs, and the commits that ran them."""
    sums: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
    commits: set[str] = set()
    for timing_path in sorted(sweep.glob("runs/*/seed*/timing.json")):
        summary = json.loads((timing_path.parent / "summary.json").read_text())
        timing = json.loads(timing_path.read_text())
        steps = float(summary["steps"])
        row = sums[summary["method"]]
        row["runs"] += 1
        row["wall"] += timing["wall_s"]
        for key in ("act", "mpc", "estimator", "prepare"):
            value = timing.get(f"{key}_ms_mean", math.nan)
            row[key] += 0.0 if value is None or math.isnan(value) else value * steps / 1e3
        commits.add(str(summary.get("provenance", {}).get("commit", "unknown")))
    if not sums:
        raise UsageError(f"{sweep}: no runs with timing.json (run auv-bench reproduce first)")
    means = {
        m: {k: v / row["runs"] if k != "runs" else v for k, v in row.items()}
        for m, row in sums.items()
    }
    return means, commits


@dataclass(frozen=True)
class PerfReproduceOptions(Options):
    """``auv-bench perf reproduce``'s options."""

    sweep: Path = option(Path("runs/paper-sim"), positional=True, help="a reproduce sweep")
    out: Path | None = option(None, help="also write the table here")


def run(options: PerfReproduceOptions) -> int:
    """Where the sweep's time went, per method."""
    means, commits = method_rows(options.sweep)
    base = means.get(BASELINE, {}).get("wall", math.nan)
    total = sum(row["wall"] * row["runs"] for row in means.values())
    rows = []
    for method, row in means.items():
        wall = row["wall"]
        rest = wall - row["act"] - row["prepare"]
        rows.append(
            f"| {method} | {row['runs']:.0f} | {wall:.2f} | {wall / base:.2f} | "
            f"{100 * row['act'] / wall:.0f} % ({100 * row['mpc'] / wall:.0f} % MPC, "
            f"{100 * row['estimator'] / wall:.0f} % estimator) | "
            f"{100 * row['prepare'] / wall:.0f} % | {100 * rest / wall:.0f} % |"
        )
    rows.append(
        f"| all | {sum(r['runs'] for r in means.values()):.0f} | {total:.0f} (sum) | | | | |"
    )
    note = (
        f": the runs of `{options.sweep}` (made on commit {', '.join(sorted(commits))}), "
        f"each method's mean run; ratio = its wall time over {BASELINE}'s. The rest is the env's "
        "steps, the harness, the run's set-up and its step log."
    )
    write_report(
        "Where a reproduce sweep's time goes",
        note,
        ["method", "runs", "wall [s]", f"/ {BASELINE}", "controller act", "prepare", "rest"],
        rows,
        options.out,
        print,
        command=options.command,
    )
    return 0


main = command_line(PerfReproduceOptions, run, "auv-bench perf reproduce", __doc__)

if __name__ == "__main__":
    raise SystemExit(main())
