"""Table II scored row by row, and DF-GP against the fixed lambdas (issue #36, item 3).

    auv-bench study table2-verdict SWEEP [--out DIR] [--label TEXT]

``SWEEP`` is a finished sweep of the Table II rows (``auv-bench run``). For every row, over
its seeds: the trajectory error (m, mean x-y distance to the reference path,
:func:`benchmarks.harness.metrics.path_error`) of the whole run and of the window from
:data:`WINDOW_START` s to the end (the sine phase after D^1 and the first transients), the
prediction error in both metrics (ours: mean ``|Delta_pred - Delta| / M_ii`` on the disturbed
axes after D^1; the authors': mean ``|F - Delta_pred|`` / 11.4 kg on x over the whole run, as
their ``plot_traj.py``; m/s^2, body frame), Table II's values and our ratio to them, and the
runs that ended early.

Then **DF-GP against each fixed lambda**: the paired difference ``df-gp - lambda`` per seed
(the seeds draw the same noise and start for every row), its mean with a Student-t and an
exact sign-flip permutation interval (:func:`~benchmarks.report.intervals.paired_intervals`),
the unpaired Welch interval beside them and the smallest difference a two-sided Welch test of
this size detects (80 % power), whole run and window. The verdict per pair follows a rule
fixed here: **DF-GP better** when both paired intervals lie below 0, **worse** when both lie
above, else **not resolved**; and whether Table II's own difference lies inside the t
interval. The same for GP-MPC against lambda-1.0 (the two rows differ only by code state in
the authors' repository: ``controllers.authors.CODE_STATES``).

``--label`` names the variant in the table's heading, e.g. that its pipeline failed the
chatter calibration (``results/chatter-calibration``): no row of such a table counts as
reproduced.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd

from benchmarks.harness.metrics import path_error
from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import report_line
from benchmarks.harness.runner import base_env
from benchmarks.harness.scenarios import load_scenario
from benchmarks.harness.store import finished_runs, read_steps
from benchmarks.report.intervals import detectable_difference, paired_intervals, welch_interval
from benchmarks.report.tables import load_results

__all__ = [
    "LAMBDAS",
    "WINDOW_START",
    "Table2VerdictOptions",
    "main",
    "pair_verdict",
    "row_table",
    "run",
    "verdict",
    "window_errors",
]

#: Start (s) of the window scored beside the whole run -- the runs end at the trajectory's end.
WINDOW_START = 30.0
#: The fixed-lambda rows DF-GP is compared with.
LAMBDAS = ("lambda-1.0", "lambda-0.8", "lambda-0.6")
#: Table II's rows in its order; other methods follow.
TABLE_ORDER = (
    "ideal",
    "no-gp",
    "mhe-mpc",
    "gp-mpc",
    "fast-agp",
    *LAMBDAS,
    "df-gp",
    "df-gp-qp",
    "oracle",
    "last-delta",
)
#: Table II's learner rows (the "near" count).
LEARNERS = ("gp-mpc", "fast-agp", *LAMBDAS, "df-gp")
#: Within this ratio of Table II a row counts as near it (the issue's +-30 % target).
NEAR = 0.30


def window_errors(sweep: Path) -> pd.DataFrame:
    """``(method, seed, trajectory_error_window)`` of every finished run of ``sweep``: the
    path error of its steps at ``time >= WINDOW_START`` (NaN when the run ended before, or
    when its step log was not kept, as in committed results folders)."""
    scenario = load_scenario(Path(sweep) / "scenario.toml")
    env = gym.make("auv_gym/BlueROV2-v1", **scenario.env_kwargs())
    trajectory = base_env(env).trajectory
    env.close()
    rows = []
    for run in finished_runs(Path(sweep)):
        if not (run.folder / "steps.csv.gz").is_file():
            rows.append(
                {"method": run.method, "seed": run.seed, "trajectory_error_window": math.nan}
            )
            continue
        steps = read_steps(run.folder)
        late = steps[steps.time >= WINDOW_START]
        value = path_error(late, trajectory) if len(late) else math.nan
        rows.append({"method": run.method, "seed": run.seed, "trajectory_error_window": value})
    return pd.DataFrame(rows)


def _paper(paper: Mapping[str, Mapping[str, float]], method: str) -> tuple[float, float]:
    values = paper.get(method, {})
    return values.get("trajectory", math.nan), values.get("prediction", math.nan)


def row_table(results: pd.DataFrame, paper: Mapping[str, Mapping[str, float]]) -> pd.DataFrame:
    """Per method: means over seeds and the ratios to Table II (module docstring); ``paper``
    is the scenario's ``[paper]`` table (method -> ``trajectory``, ``prediction``)."""
    rows = []
    order = {m: i for i, m in enumerate(TABLE_ORDER)}
    for method, g in sorted(results.groupby("method"), key=lambda mg: order.get(mg[0], 99)):
        paper_t, paper_p = _paper(paper, method)
        traj = float(g.trajectory_error.mean())
        pred_paper = float(g.prediction_error_paper.mean())
        rows.append(
            {
                "method": method,
                "seeds": len(g),
                "trajectory_error": traj,
                "trajectory_error_sd": float(g.trajectory_error.std(ddof=1)),
                "trajectory_error_window": float(g.trajectory_error_window.mean()),
                "prediction_error": float(g.prediction_error.mean()),
                "prediction_error_paper": pred_paper,
                "ended_early": int(g.terminated.sum()),
                "paper_trajectory_error": paper_t,
                "paper_prediction_error": paper_p,
                "trajectory_ratio": traj / paper_t,
                "prediction_ratio": pred_paper / paper_p,
                "near_paper": bool(abs(traj / paper_t - 1.0) <= NEAR),
            }
        )
    return pd.DataFrame(rows)


def pair_verdict(d: np.ndarray) -> tuple[str, dict[str, tuple[float, float]]]:
    """The rule of the module docstring on paired differences ``d`` (a - b per seed)."""
    iv = paired_intervals(d)
    (t_lo, t_hi), (p_lo, p_hi) = iv["t"], iv["permutation"]
    if t_hi < 0 and p_hi < 0:
        return "DF-GP better", iv
    if t_lo > 0 and p_lo > 0:
        return "DF-GP worse", iv
    return "not resolved", iv


def verdict(results: pd.DataFrame, paper: Mapping[str, Mapping[str, float]]) -> pd.DataFrame:
    """DF-GP (and GP-MPC) against the fixed lambdas, paired by seed, whole run and window;
    ``paper`` as for :func:`row_table`."""
    rows = []
    pairs = [("df-gp", lam) for lam in LAMBDAS] + [("gp-mpc", "lambda-1.0")]
    for a, b in pairs:
        ra = results[results.method == a].set_index("seed")
        rb = results[results.method == b].set_index("seed")
        common = ra.index.intersection(rb.index)
        if len(common) < 2:
            continue
        for metric, column in (
            ("whole run", "trajectory_error"),
            ("window", "trajectory_error_window"),
        ):
            da, db = ra.loc[common, column], rb.loc[common, column]
            d = (da - db).dropna().to_numpy()
            if d.size < 2:
                continue
            rule, iv = pair_verdict(d) if a == "df-gp" else ("-", paired_intervals(d))
            table2 = (
                _paper(paper, a)[0] - _paper(paper, b)[0] if metric == "whole run" else math.nan
            )
            sd_a, sd_b = float(da.std(ddof=1)), float(db.std(ddof=1))
            rows.append(
                {
                    "pair": f"{a} - {b}",
                    "metric": metric,
                    "seeds": int(d.size),
                    "mean_diff": float(d.mean()),
                    "t_lo": iv["t"][0],
                    "t_hi": iv["t"][1],
                    "perm_lo": iv["permutation"][0],
                    "perm_hi": iv["permutation"][1],
                    "welch_lo": welch_interval(db, da)[0],
                    "welch_hi": welch_interval(db, da)[1],
                    "detectable": detectable_difference(sd_a, sd_b, d.size, d.size)
                    if sd_a + sd_b > 0
                    else math.nan,
                    "verdict": rule,
                    "paper_diff": table2,
                    "paper_inside_t": bool(iv["t"][0] <= table2 <= iv["t"][1])
                    if not math.isnan(table2)
                    else False,
                }
            )
    return pd.DataFrame(rows)


def _f(v: float, digits: int = 4) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def _markdown(
    rows: pd.DataFrame, pairs: pd.DataFrame, sweep: Path, label: str, command: str
) -> str:
    lines = [
        f"# Table II scored: `{sweep}`",
        "",
        *(([f"**{label}**", ""]) if label else []),
        "Means over seeds. Trajectory error (m): mean x-y distance to the reference path, whole "
        f"run and from {WINDOW_START:g} s to the end. Prediction error (m/s^2, body frame): "
        "ours (after D^1, disturbed axes) and the authors' metric (x, whole run, / 11.4 kg). "
        f"Table II in *italics*; *near*: trajectory error within +-{100 * NEAR:.0f} % of Table "
        "II's.",
        "",
        "| method | seeds | traj. [m] | Table II | ratio | near | traj. window [m] | pred. ours | "
        "pred. authors' | Table II | ratio | ended early |",
        "|---|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows.itertuples():
        lines.append(
            f"| {r.method} | {r.seeds} | {_f(r.trajectory_error)} ± {_f(r.trajectory_error_sd)} | "
            f"*{_f(r.paper_trajectory_error)}* | {_f(r.trajectory_ratio, 2)} | "
            f"{'yes' if r.near_paper else 'no'} | {_f(r.trajectory_error_window)} | "
            f"{_f(r.prediction_error, 3)} | {_f(r.prediction_error_paper, 3)} | "
            f"*{_f(r.paper_prediction_error, 3)}* | {_f(r.prediction_ratio, 2)} | "
            f"{r.ended_early} of {r.seeds} |"
        )
    learners = rows[rows.method.isin(LEARNERS)]
    near = int(learners.near_paper.sum())
    lines += [
        "",
        f"Learner rows near Table II: {near} of {len(learners)}.",
        "",
        "## DF-GP against the fixed lambdas (paired by seed)",
        "",
        "Difference a - b of the trajectory error (m; negative: a better): mean, 95 % paired "
        "t and exact sign-flip permutation intervals, the unpaired Welch interval, the "
        "smallest difference this design detects (Welch, 80 % power), the rule's verdict "
        "(both paired intervals below 0: better; above: worse; else not resolved) and Table "
        "II's own difference. With n seeds the exact sign-flip interval is bounded only "
        "when 2 / 2^n < 0.05 (n >= 6): a verdict needs at least 6 paired seeds.",
        "",
        "| pair | metric | seeds | mean | paired t | permutation | Welch | detectable | verdict | "
        "Table II | Table II inside t |",
        "|---|---|---:|---:|---|---|---|---:|---|---:|---|",
    ]
    for p in pairs.itertuples():
        lines.append(
            f"| {p.pair} | {p.metric} | {p.seeds} | {p.mean_diff:+.4f} | "
            f"[{p.t_lo:+.4f}, {p.t_hi:+.4f}] | [{p.perm_lo:+.4f}, {p.perm_hi:+.4f}] | "
            f"[{p.welch_lo:+.4f}, {p.welch_hi:+.4f}] | {_f(p.detectable)} | {p.verdict} | "
            f"{'-' if math.isnan(p.paper_diff) else f'{p.paper_diff:+.4f}'} | "
            f"{'yes' if p.paper_inside_t else ('-' if math.isnan(p.paper_diff) else 'no')} |"
        )
    lines += ["", report_line(command)]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Table2VerdictOptions(Options):
    """``auv-bench study table2-verdict``'s options."""

    sweep: Path = option(positional=True, help="a finished sweep of the Table II rows")
    out: Path | None = option(None, help="default: the sweep folder")
    label: str = option("", help="a line under the heading")


def run(options: Table2VerdictOptions) -> int:
    """The verdict tables of the sweep."""
    out = options.out or options.sweep
    results = load_results(options.sweep).merge(window_errors(options.sweep), on=["method", "seed"])
    paper = load_scenario(options.sweep / "scenario.toml").paper
    rows, pairs = row_table(results, paper), verdict(results, paper)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "verdict-rows.csv", rows.to_csv(index=False, float_format="%.6g"))
    write_atomic(out / "verdict-pairs.csv", pairs.to_csv(index=False, float_format="%.6g"))
    words = options.command
    text = _markdown(rows, pairs, options.sweep, options.label, words)
    write_atomic(out / "verdict.md", text)
    print(text)
    return 0


main = command_line(Table2VerdictOptions, run, "auv-bench study table2-verdict", __doc__)
