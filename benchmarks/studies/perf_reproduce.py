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

import argparse
import json
import math
from collections import defaultdict
from pathlib import Path

from benchmarks.harness.errors import UsageError
from benchmarks.harness.helptext import PlainHelpFormatter
from benchmarks.harness.outputs import write_report
from benchmarks.harness.provenance import command_text

__all__ = ["build_parser", "main", "method_rows"]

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


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The study's options (``prog``: its name in usage messages); :func:`main` parses
    and runs them, and every committed ``Command:`` line is checked against it."""
    parser = argparse.ArgumentParser(
        prog=prog or "auv-bench perf reproduce",
        description=__doc__,
        formatter_class=PlainHelpFormatter,
    )
    parser.add_argument("sweep", nargs="?", type=Path, default=Path("runs/paper-sim"))
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    return parser


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """The study's command line (module docstring)."""
    args = build_parser(prog).parse_args(argv)
    means, commits = method_rows(args.sweep)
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
        f": the runs of `{args.sweep}` (made on commit {', '.join(sorted(commits))}), "
        f"each method's mean run; ratio = its wall time over {BASELINE}'s. The rest is the env's "
        "steps, the harness, the run's set-up and its step log."
    )
    write_report(
        "Where a reproduce sweep's time goes",
        note,
        ["method", "runs", "wall [s]", f"/ {BASELINE}", "controller act", "prepare", "rest"],
        rows,
        args.out,
        print,
        command=command_text(prog or "auv-bench perf reproduce", argv),
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
