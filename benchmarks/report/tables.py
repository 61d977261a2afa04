"""Table II from a sweep directory: mean +- 95% confidence interval over seeds.

Columns (per method): prediction error [m/s^2] and its improvement % against ``gp-mpc``,
trajectory error [m] (closest point of the path, the paper's) and its improvement % against
``no-gp``, tracking error [m] (time-synchronised 3-D), estimator ms (the paper's computation
column) and MPC ms (both as the controller reports them), step ms (its whole ``act()``,
timed by the harness: what a controller cannot report for itself), solver failures, the
paper's values beside ours, and for 6-DOF scenarios the attitude (max ``|roll|``, max ``|pitch|``,
share of steps tilted > 10 deg, share saturated).
Improvements are computed from the seed means: ``100 (baseline - method) / baseline``.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Iterable
from pathlib import Path

import pandas as pd
from scipy import stats

from benchmarks.harness.errors import UsageError
from benchmarks.harness.metrics import TILT_LIMIT_DEG
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import table_provenance
from benchmarks.harness.scenarios import (
    Scenario,
    describe_randomness,
    load_scenario,
    paper_value,
    random_sources,
)
from benchmarks.harness.store import finished_runs

__all__ = ["build_table", "load_results", "mean_ci", "run_summaries", "variant_results"]


def run_summaries(sweep: Path) -> list[tuple[Path, dict]]:
    """The finished runs of a sweep folder as ``(summary path, summary)``, read through the
    one checked store (:func:`benchmarks.harness.store.finished_runs`: canonical
    ``seed<k>`` folders only, each summary naming its method, seed and the folder's
    scenario hash)."""
    return [(run.folder / "summary.json", run.summary) for run in finished_runs(sweep)]


def load_results(sweep: Path) -> pd.DataFrame:
    """One row per finished run (:func:`run_summaries`): summary and timing merged.

    Raises:
        ValueError: the runs are of several scenario versions, or not of the version the
            folder's ``scenario.toml`` (its label) holds.
    """
    rows = []
    for summary, row in run_summaries(sweep):
        timing = summary.with_name("timing.json")
        if timing.is_file():
            try:
                row.update(json.loads(timing.read_text()))
            except (OSError, UnicodeDecodeError, ValueError) as exc:
                raise UsageError(f"{timing}: unreadable timing ({exc})") from None
        rows.append(row)
    if not rows:
        raise FileNotFoundError(f"no finished runs under {sweep / 'runs'}")
    hashes = {row.get("scenario_hash") for row in rows}
    if len(hashes) > 1:
        raise UsageError(
            f"{sweep} mixes runs of {len(hashes)} scenario versions (hashes "
            f"{', '.join(sorted(str(h) for h in hashes))}); rerun with --force"
        )
    # a run whose hash is not the folder's scenario.toml's: finished_runs refuses it
    return pd.DataFrame(rows)


def variant_results(
    out: Path, names: Iterable[str], required: Iterable[str]
) -> dict[str, pd.DataFrame]:
    """:func:`load_results` of each ``out/<name>`` folder (a study's variants) that holds
    finished runs; the ``required`` ones (its bases) must.

    Raises:
        FileNotFoundError: a required variant has no finished run yet.
    """
    results = {name: load_results(out / name) for name in names if finished_runs(out / name)}
    missing = [name for name in required if name not in results]
    if missing:
        raise FileNotFoundError(f"{out}: {', '.join(missing)} have not run yet")
    return results


def mean_ci(values: pd.Series) -> tuple[float, float]:
    """Mean and half-width of its 95 % Student-t interval (NaN, NaN if empty; a single
    value has no interval)."""
    v = values.dropna().to_numpy(dtype=float)
    if v.size == 0:
        return math.nan, math.nan
    if v.size == 1:
        return float(v[0]), math.nan
    half = stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size)
    return float(v.mean()), float(half)


def _improvement(value: float, baseline: float) -> float:
    return (
        100.0 * (baseline - value) / baseline if baseline and not math.isnan(baseline) else math.nan
    )


PAIRED_REFERENCES = ("no-gp", "df-gp")


def _paired(results: pd.DataFrame, method: str, reference: str) -> tuple[float, float]:
    """Mean and 95 % CI (paired t) of ``trajectory_error(method) - trajectory_error(reference)``
    over the seeds both have; NaN when there is no reference or it is the method itself."""
    if method == reference or reference not in set(results.method):
        return math.nan, math.nan
    a = results[results.method == method].set_index("seed").trajectory_error
    b = results[results.method == reference].set_index("seed").trajectory_error
    common = a.index.intersection(b.index)
    return mean_ci(a[common] - b[common]) if len(common) else (math.nan, math.nan)


def _prediction_column(scenario: Scenario) -> str:
    """The summary key of the prediction error the table reports (``[run]
    prediction_metric``: ``"model"`` ours, ``"paper"`` the authors')."""
    return "prediction_error_paper" if scenario.prediction_metric == "paper" else "prediction_error"


def build_table(
    sweep: Path, scenario: Scenario | None = None, command: str | None = None
) -> pd.DataFrame:
    """Aggregate the sweep and write ``table.csv`` and ``table.md`` into it; both state the
    command (default: this process's command line), commit and date that built them."""
    scenario = scenario or load_scenario(sweep / "scenario.toml")
    results = load_results(sweep)
    order = [m for m in scenario.methods if m in set(results.method)]
    order += sorted(set(results.method) - set(order))
    rows = []
    for method in order:
        r = results[results.method == method]
        pred, pred_ci = mean_ci(r[_prediction_column(scenario)])
        traj, traj_ci = mean_ci(r.trajectory_error)
        track, track_ci = mean_ci(r.tracking_error_mean)
        est, est_ci = mean_ci(r.estimator_ms_mean) if "estimator_ms_mean" in r else (math.nan,) * 2
        mpc, _ = mean_ci(r.mpc_ms_mean) if "mpc_ms_mean" in r else (math.nan, math.nan)
        # act() as the harness timed it: what a controller cannot report for itself
        act, _ = mean_ci(r.act_ms_mean) if "act_ms_mean" in r else (math.nan, math.nan)
        rows.append(
            {
                "method": method,
                "seeds": len(r),
                "prediction_error": pred,
                "prediction_error_ci95": pred_ci,
                "trajectory_error": traj,
                "trajectory_error_ci95": traj_ci,
                "tracking_error": track,
                "tracking_error_ci95": track_ci,
                "estimator_ms": est,
                "estimator_ms_ci95": est_ci,
                "mpc_ms": mpc,
                "act_ms": act,
                "failures": int(r.failures.sum()),
                "terminated": int(r.terminated.sum()),
                "paper_prediction_error": paper_value(scenario, method, "prediction"),
                "paper_trajectory_error": paper_value(scenario, method, "trajectory"),
                "paper_comp_ms": paper_value(scenario, method, "comp_ms"),
                **_attitude_columns(r),
                **_constraint_columns(r),
                **{
                    f"{col}{suffix}": value
                    for ref in PAIRED_REFERENCES
                    for col in (f"traj_diff_vs_{ref.replace('-', '_')}",)
                    for suffix, value in zip(
                        ("", "_ci95"), _paired(results, method, ref), strict=True
                    )
                },
            }
        )
    table = pd.DataFrame(rows)
    by = table.set_index("method")
    gp = by.prediction_error.get("gp-mpc", math.nan)
    nominal = by.trajectory_error.get("no-gp", math.nan)
    table.insert(
        4, "prediction_improvement_pct", [_improvement(v, gp) for v in table.prediction_error]
    )
    table.insert(
        7, "trajectory_improvement_pct", [_improvement(v, nominal) for v in table.trajectory_error]
    )
    paper_gp = paper_value(scenario, "gp-mpc", "prediction")
    paper_nominal = paper_value(scenario, "no-gp", "trajectory")
    table["paper_prediction_improvement_pct"] = [
        _improvement(v, paper_gp) for v in table.paper_prediction_error
    ]
    table["paper_trajectory_improvement_pct"] = [
        _improvement(v, paper_nominal) for v in table.paper_trajectory_error
    ]
    built = table_provenance(command or " ".join(["auv-bench", *sys.argv[1:]]))
    hashes = results["scenario_hash"].dropna().unique() if "scenario_hash" in results else []
    built["scenario_hash"] = str(hashes[0]) if len(hashes) else "not recorded"
    csv = table.assign(**{f"built_{k}": v for k, v in built.items()})
    write_atomic(sweep / "table.csv", csv.to_csv(index=False, float_format="%.6g"))
    write_atomic(sweep / "table.md", to_markdown(table, scenario, built))
    return table


_ATTITUDE = ("max_abs_roll_deg", "max_abs_pitch_deg", "tilted_share", "saturated_share")


def _constraint_columns(runs: pd.DataFrame) -> dict[str, float]:
    """Runs scored against constraints (:mod:`benchmarks.harness.constraints`): per
    constraint the mean time in violation (s) and violations over seeds, the worst margin
    over all seeds; ``constraint_time_s``, the mean time with any violated."""
    out: dict[str, float] = {}
    for col in runs.columns:
        if not col.startswith("constraint_") or col.endswith("_steps"):
            continue
        values = pd.to_numeric(runs[col], errors="coerce")
        out[col] = float(values.min() if col.endswith("_worst_margin") else values.mean())
    return out


def _constraints_markdown(table: pd.DataFrame) -> list[str]:
    """The constraints section of ``table.md`` (nothing when no run was scored)."""
    keys = [
        c[len("constraint_") : -len("_time_s")]
        for c in table.columns
        if c.startswith("constraint_") and c.endswith("_time_s") and c != "constraint_time_s"
    ]
    if not keys:
        return []
    lines = [
        "",
        "## Constraints",
        "",
        "Per method: time in violation (s, mean over seeds), violations (separate episodes, "
        "mean over seeds) and the worst margin over all seeds (negative: violated; m, deg, "
        "m/s as the constraint; `benchmarks.harness.constraints`). *Any*: time with at "
        "least one constraint violated.",
        "",
        "| method | any [s] | " + " | ".join(f"{k}: s / n / worst" for k in keys) + " |",
        "|---|---:|" + "---:|" * len(keys),
    ]
    for r in table.to_dict("records"):
        cells = [
            f"{r[f'constraint_{k}_time_s']:.2f} / {r[f'constraint_{k}_violations']:.1f} / "
            f"{r[f'constraint_{k}_worst_margin']:.3g}"
            for k in keys
        ]
        lines.append(
            f"| {r['method']} | {r['constraint_time_s']:.2f} | " + " | ".join(cells) + " |"
        )
    return lines


def _attitude_columns(runs: pd.DataFrame) -> dict[str, float]:
    """6-DOF runs: worst ``|roll|`` and ``|pitch|`` over the seeds (deg), mean tilted and saturated
    shares (%)."""
    if _ATTITUDE[0] not in runs:
        return {}
    return {
        "max_abs_roll_deg": float(runs.max_abs_roll_deg.max()),
        "max_abs_pitch_deg": float(runs.max_abs_pitch_deg.max()),
        "tilted_pct": 100.0 * float(runs.tilted_share.mean()),
        "saturated_pct": 100.0 * float(runs.saturated_share.mean()),
    }


def _fmt(value: float, ci: float = math.nan, digits: int = 4) -> str:
    if math.isnan(value):
        return "-"
    text = f"{value:.{digits}g}" if abs(value) < 1 else f"{value:.{digits - 1}g}"
    if not math.isnan(ci):
        text += f" ± {ci:.2g}"
    return text


def _model_metric_caveat(scenario: Scenario) -> str:
    """Under our prediction metric, the warning that the paper's printed values beside it
    are another metric (``""`` when the scenario has no paper prediction values)."""
    if not any("prediction" in values for values in scenario.paper.values()):
        return ""
    return (
        " *Prediction error* is ours: mean |Δ̂ − Δ| per disturbed axis over that axis' "
        "inertia, after the first training window; the paper's value in italics beside it "
        "is the authors' metric (mean over the whole run of |F − Δ̂| / 11.4 kg on x), not "
        'the same quantity (`prediction_metric = "paper"` gives theirs).'
    )


def _pct(value: float) -> str:
    return "-" if math.isnan(value) else f"{value:.1f}"


def to_markdown(
    table: pd.DataFrame, scenario: Scenario, built: dict[str, str] | None = None
) -> str:
    seeds = int(table.seeds.max()) if len(table) else 0
    # nothing random: every seed is a copy of one run, so no interval and no paired test
    copies = not random_sources(scenario)

    def ci(value: float) -> float:
        return math.nan if copies else value

    lines = [
        f"# {scenario.name}: Table II",
        "",
        f"{scenario.description}. Mean ± 95% confidence interval over {seeds} seeds; the "
        "paper's values in *italics* beside ours (`-`: not applicable or not reported). "
        "*Estimator*, *MPC* [ms]: the controller's own account; *step* [ms]: its whole "
        "act(), timed by the harness. "
        "*Failures*: MPC steps that fell back to the previous plan; *runs ended early*: "
        "episodes terminated before the end, by a position error above 2 m unless a run's "
        "`termination_reason` says otherwise (their errors cover the steps flown). *Δ traj.*: "
        "the method's trajectory error minus no-gp's (df-gp's) on the same seeds, mean ± 95% "
        "paired-t interval: an interval that excludes 0 is a difference the seeds resolve. "
        + describe_randomness(scenario)
        + (
            " *Prediction error* as the authors computed Table II: mean over the whole run "
            "of |F − Δ̂| / 11.4 kg on x (`benchmarks.harness.metrics.paper_prediction_error`)."
            if scenario.prediction_metric == "paper"
            else _model_metric_caveat(scenario)
        ),
        "",
        "| method | prediction error [m/s²] | impr. vs gp-mpc % | trajectory error [m] | "
        "impr. vs no-gp % | Δ traj. vs no-gp [m] | Δ traj. vs df-gp [m] | tracking error [m] | "
        "estimator [ms] | MPC [ms] | step [ms] | failures | runs ended early |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    six_dof = "max_abs_roll_deg" in table
    if six_dof:
        lines[2] += (
            f" *Attitude* (6-DOF): max |roll|, max |pitch| over all seeds, share of "
            f"steps tilted more than {TILT_LIMIT_DEG:g}° and share with a thruster at "
            "its limit (seed means)."
        )
        lines[4] += " max abs roll [°] | max abs pitch [°] | tilted > 10° % | saturated % |"
        lines[5] += "---:|---:|---:|---:|"
    if copies:
        lines[2] += (
            f" **1 realisation**: the {seeds} seeds are copies of one run, so the table "
            "prints no interval and no paired difference."
        )
    if scenario.post_hoc:  # after the edits above, which address lines by position
        lines[2:2] = [f"**Post hoc**: {scenario.post_hoc}.", ""]
    for r in table.itertuples():
        paper_pred = (
            "" if math.isnan(r.paper_prediction_error) else f" *({r.paper_prediction_error:.3g})*"
        )
        paper_pimp = (
            ""
            if math.isnan(r.paper_prediction_improvement_pct)
            else f" *({r.paper_prediction_improvement_pct:.1f})*"
        )
        paper_traj = (
            "" if math.isnan(r.paper_trajectory_error) else f" *({r.paper_trajectory_error:.3g})*"
        )
        paper_timp = (
            ""
            if math.isnan(r.paper_trajectory_improvement_pct)
            else f" *({r.paper_trajectory_improvement_pct:.1f})*"
        )
        paper_comp = "" if math.isnan(r.paper_comp_ms) else f" *({r.paper_comp_ms:.3g})*"
        lines.append(
            f"| {r.method} | {_fmt(r.prediction_error, ci(r.prediction_error_ci95))}{paper_pred} "
            f"| {_pct(r.prediction_improvement_pct)}{paper_pimp} "
            f"| {_fmt(r.trajectory_error, ci(r.trajectory_error_ci95))}{paper_traj} "
            f"| {_pct(r.trajectory_improvement_pct)}{paper_timp} "
            f"| {'-' if copies else _fmt(r.traj_diff_vs_no_gp, r.traj_diff_vs_no_gp_ci95)} "
            f"| {'-' if copies else _fmt(r.traj_diff_vs_df_gp, r.traj_diff_vs_df_gp_ci95)} "
            f"| {_fmt(r.tracking_error, ci(r.tracking_error_ci95))} "
            f"| {_fmt(r.estimator_ms, digits=3)}{paper_comp} | {_fmt(r.mpc_ms, digits=3)} "
            f"| {_fmt(r.act_ms, digits=3)} "
            f"| {r.failures} | {r.terminated} of {r.seeds} |"
            + (
                f" {r.max_abs_roll_deg:.3g} | {r.max_abs_pitch_deg:.3g} | {r.tilted_pct:.1f} "
                f"| {r.saturated_pct:.1f} |"
                if six_dof
                else ""
            )
        )
    lines += _constraints_markdown(table)
    if built:
        lines += [
            "",
            f"Built by `{built['command']}` on commit {built['commit']}, "
            f"{built['date']}; scenario hash {built['scenario_hash']}.",
        ]
    return "\n".join(lines) + "\n"
