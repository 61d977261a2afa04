"""The real pool runs as evidence, and the replica's pre-registered prediction of them.

    auv-bench prediction SWEEP [--out DIR]
    auv-bench real-runs [DIR ...] [--replica SWEEP] [--out DIR]

``prediction`` reads a finished sweep of a replica scenario (``pool-replica``) and writes its
prediction of the real runs, *before* the learner recordings are read: per method the
distribution over seeds of the closest-point error (m, x-y distance to the reference circle,
world frame) and the predicted improvement of each learner over the nominal MPC (paired over
seeds, bootstrap CI). The mapping from the real runs to the replica's methods is fixed here:
real nominal -> ``no-gp``, real DF-GP -> ``df-gp``, real single GP (constant weights) ->
``lambda-1.0`` (one sparse GP of the DF-GP's kind; ``gp-mpc`` listed beside it).

``real-runs`` reads every recording under DIR (default: the shipped ``nominal/`` and
``learner/``) and tabulates per run: the method (from the GP and weight columns), the
paper's closest-point error (first 700 rows), the fitted heading, the linear body-frame drag
``b`` per axis and the world-frame force along the travel; per learner run and axis, what the
GP fed the MPC (:mod:`benchmarks.studies.gp_channels`: a crossed channel is flagged). Nominal
against learner runs: Welch, permutation and bootstrap 95 % intervals of the difference of
means, Welch's test and the smallest difference the runs detect
(:func:`benchmarks.report.intervals.compare`); the paper's pair (``real_nogp1`` vs ``23``)
is marked. With ``--replica SWEEP`` it sets the prediction
beside the real distributions (table and figure).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks.harness.options import Options, option
from benchmarks.harness.outputs import save_figure_atomic, write_atomic
from benchmarks.harness.provenance import report_line
from benchmarks.harness.store import finished_runs
from benchmarks.report.intervals import Comparison, compare
from benchmarks.studies.gp_channels import (
    channels,
    channels_md,
    plot_channels,
    replica_channels,
)
from benchmarks.studies.identify import linear_drag
from benchmarks.studies.pool_recording import (
    DATA_DIR,
    closest_point_error,
    load_recording,
    method_of,
    recording_along_track,
)

__all__ = [
    "MAPPING",
    "PAPER_PAIR",
    "PredictionOptions",
    "RealRunsOptions",
    "comparison_line",
    "evidence",
    "prediction",
    "replica_errors",
    "run",
    "run_prediction",
]

#: real-run method -> the replica methods that predict it (the first is the prediction).
MAPPING = {"nominal": ("no-gp",), "df-gp": ("df-gp",), "single-gp": ("lambda-1.0", "gp-mpc")}
#: The runs the paper plots -- ``"No-GP (Mean: 0.0593)"`` and ``"DF-GP (Mean: 0.0386)"``.
PAPER_PAIR = ("real_nogp1", "23")
N_BOOT = 10_000


def replica_errors(sweep: Path) -> pd.DataFrame:
    """Per (method, seed) the closest-point error (m) of a sweep's summaries."""
    rows = [
        {"method": run.method, "seed": run.seed, "error": float(run.summary["trajectory_error"])}
        for run in finished_runs(Path(sweep))
    ]
    if not rows:
        raise FileNotFoundError(f"{sweep}: no runs/*/seed*/summary.json (run the sweep first)")
    return pd.DataFrame(rows)


def _paired_bootstrap(
    a: np.ndarray, b: np.ndarray, rng: np.random.Generator
) -> tuple[float, float]:
    """95 % percentile CI of mean(b - a) over paired values (the unpaired intervals are
    :mod:`benchmarks.report.intervals`')."""
    d = b - a
    boots = rng.choice(d, size=(N_BOOT, d.size)).mean(axis=1)
    return float(np.percentile(boots, 2.5)), float(np.percentile(boots, 97.5))


def prediction(sweep: Path, out: Path | None = None, command: str = "") -> pd.DataFrame:
    """The replica's prediction (per method: n, mean, sd, min, max; per learner the paired
    improvement over no-gp with its bootstrap CI); writes ``prediction.md``/``.csv``."""
    errors = replica_errors(sweep)
    wide = errors.pivot(index="seed", columns="method", values="error")
    rng = np.random.default_rng(0)
    rows = []
    for method in wide.columns:
        e = wide[method].dropna().to_numpy()
        row = {
            "method": method,
            "n": e.size,
            "mean": e.mean(),
            "sd": e.std(ddof=1) if e.size > 1 else np.nan,
            "min": e.min(),
            "max": e.max(),
        }
        if method != "no-gp" and "no-gp" in wide:
            both = wide[["no-gp", method]].dropna()
            a, b = both["no-gp"].to_numpy(), both[method].to_numpy()
            lo, hi = _paired_bootstrap(a, b, rng)
            base = a.mean()
            row |= {
                "improvement_pct": 100.0 * (1.0 - b.mean() / base),
                "improvement_lo_pct": -100.0 * hi / base,
                "improvement_hi_pct": -100.0 * lo / base,
            }
        rows.append(row)
    table = pd.DataFrame(rows).set_index("method")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(out / "prediction.csv", table.to_csv(float_format="%.6g"))
        write_atomic(out / "prediction.md", _prediction_md(table, sweep, command))
    return table


def _prediction_md(table: pd.DataFrame, sweep: Path, command: str) -> str:
    lines = [
        f"# Prediction of the real pool runs by `{Path(sweep).name}`",
        "",
        f"Command: `{command}`." if command else "",
        "Closest-point error (m; mean x-y distance to the reference circle, world frame) per "
        "method over the replica's seeds; improvement over no-gp paired over seeds, 95 % "
        "bootstrap CI. Mapping to the real runs, fixed before they are read: "
        + "; ".join(f"real {k} -> {' / '.join(v)}" for k, v in MAPPING.items())
        + ".",
        "",
        "| method | n | mean [m] | sd [m] | min [m] | max [m] | improvement vs no-gp % |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    for method, r in table.iterrows():
        imp = (
            f"{r.improvement_pct:.1f} [{r.improvement_lo_pct:.1f}, {r.improvement_hi_pct:.1f}]"
            if "improvement_pct" in r and pd.notna(r.get("improvement_pct"))
            else "-"
        )
        lines.append(
            f"| {method} | {r.n:.0f} | {r['mean']:.4f} | {r.sd:.4f} | {r['min']:.4f} | "
            f"{r['max']:.4f} | {imp} |"
        )
    lines += ["", report_line(command)]
    return "\n".join(line for line in lines if line is not None) + "\n"


def evidence(paths: Sequence[Path]) -> pd.DataFrame:
    """Per recording: method, closest-point error (m), heading (deg, median of the window
    fits; world x-y frame of the log), linear drag b per body axis (N s/m; own fit of
    ``Delta = c + b v``), mean world-frame force along the travel (N)."""
    rows = []
    for path in paths:
        rec = load_recording(path)
        b = linear_drag(rec)
        rows.append(
            {
                "run": rec.name,
                "folder": Path(path).parent.name,
                "method": method_of(rec),
                "closest_point_error": closest_point_error(rec),
                "heading_deg": float(np.degrees(np.median(np.unwrap(rec.heading.psi)))),
                "heading_residual": float(np.median(rec.heading.residual)),
                "b_surge": float(b[0]),
                "b_sway": float(b[1]),
                "force_along_track_N": float(recording_along_track(rec)[rec.time > 5.0, 0].mean()),
                "paper": rec.name in PAPER_PAIR,
            }
        )
    return pd.DataFrame(rows)


def default_paths() -> list[Path]:
    """Every shipped recording (nominal/, then learner/)."""
    return [p for sub in ("nominal", "learner") for p in sorted((DATA_DIR / sub).glob("*.txt"))]


def report(
    paths: Sequence[Path],
    out: Path,
    replica: Path | None = None,
    command: str = "",
) -> pd.DataFrame:
    """Write ``runs.csv``, ``channels.csv``, ``report.md``, ``real_runs.png`` and
    ``channels.png`` (and, with ``replica``, the comparison with its prediction) into
    ``out``. Returns the per-run table."""
    table = evidence(paths)
    per_axis = channels(paths)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "runs.csv", table.to_csv(index=False, float_format="%.6g"))
    write_atomic(out / "channels.csv", per_axis.to_csv(index=False, float_format="%.6g"))
    nominal = table.loc[table.method == "nominal", "closest_point_error"].to_numpy()
    tests = {
        m: compare(nominal, table.loc[table.method == m, "closest_point_error"].to_numpy())
        for m in ("df-gp", "single-gp")
        if (table.method == m).sum() >= 2 and nominal.size >= 2
    }
    predicted = replica_errors(replica) if replica is not None else None
    channel_lines = channels_md(per_axis)
    if replica is not None:
        channel_lines += _replica_channels_md(per_axis, replica)
    text = _report_md(table, tests, predicted, replica, command, channel_lines)
    write_atomic(out / "report.md", text)
    post_hoc = replica is not None and bool(_post_hoc(replica))
    _plot(table, predicted, out / "real_runs.png", post_hoc)
    if not per_axis.empty:
        plot_channels(paths, per_axis, out / "channels.png")
    return table


def _group_line(name: str, e: np.ndarray) -> str:
    sd = e.std(ddof=1) if e.size > 1 else float("nan")
    return f"| {name} | {e.size} | {e.mean():.4f} | {sd:.4f} | {e.min():.4f} | {e.max():.4f} |"


def _report_md(
    table: pd.DataFrame,
    tests: dict[str, Comparison],
    predicted: pd.DataFrame | None,
    replica: Path | None,
    command: str,
    channel_lines: Sequence[str] = (),
) -> str:
    lines = [
        "# The real pool runs",
        "",
        f"Command: `{command}`." if command else "",
        "Closest-point error: mean x-y distance (m, world frame) of the first 700 rows to the "
        "logged reference circle (the paper's metric). Heading: median of the 10 s window fits "
        "of d(position)/dt = R(psi) twist (deg, the log's x-y frame). b: own fit of the "
        "body-frame Delta = c + b v per axis (N s/m). Along-track: the measured disturbance "
        "rotated to the world frame, along the travel (N; negative opposes it). **bold**: the "
        "pair the paper plots.",
        "",
        "| run | folder | method | closest-point error [m] | heading [deg] | b surge | b sway "
        "| along-track [N] |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in table.itertuples():
        name = f"**{r.run}**" if r.paper else r.run
        lines.append(
            f"| {name} | {r.folder} | {r.method} | {r.closest_point_error:.4f} | "
            f"{r.heading_deg:.0f} | {r.b_surge:.0f} | {r.b_sway:.0f} | "
            f"{r.force_along_track_N:.1f} |"
        )
    lines += [
        "",
        "## Nominal against learner runs",
        "",
        "| group | n | mean [m] | sd [m] | min [m] | max [m] |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for m in ("nominal", "df-gp", "single-gp"):
        e = table.loc[table.method == m, "closest_point_error"].to_numpy()
        if e.size:
            lines.append(_group_line(f"real {m}", e))
    lines.append("")
    for m, c in tests.items():
        lines.append(f"- {m} minus nominal: {comparison_line(c, 'm')}")
    pair = table.set_index("run").reindex(list(PAPER_PAIR))["closest_point_error"]
    if pair.notna().all():
        worse = table.loc[table.method == "nominal", "closest_point_error"] >= pair.iloc[0]
        lines.append(
            f"- The paper's pair: {PAPER_PAIR[0]} {pair.iloc[0]:.4f} m vs {PAPER_PAIR[1]} "
            f"{pair.iloc[1]:.4f} m, {100 * (1 - pair.iloc[1] / pair.iloc[0]):.1f} % better; "
            f"rank of that nominal run among the nominal runs: {int(worse.sum())} (1 = worst)."
        )
    if predicted is not None:
        assert replica is not None  # predicted is the replica's
        lines += ["", *_replica_md(table, predicted, replica)]
    lines += ["", *channel_lines, report_line(command)]
    return "\n".join(line for line in lines if line is not None) + "\n"


def _replica_md(table: pd.DataFrame, predicted: pd.DataFrame, replica: Path) -> list[str]:
    """The replica's section: per arm the real and replica distributions, then per arm the
    real minus the replica with every interval and the +-30 % target."""
    lines = [
        *_replica_heading(replica),
        "",
        "| group | n | mean [m] | sd [m] | min [m] | max [m] |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    arms: list[str] = []
    word = "replica" if _post_hoc(replica) else "predicted"
    for real, methods in MAPPING.items():
        real_e = table.loc[table.method == real, "closest_point_error"].to_numpy()
        if real_e.size:
            lines.append(_group_line(f"real {real}", real_e))
        for m in methods:
            e = predicted.loc[predicted.method == m, "error"].to_numpy()
            if not e.size:
                continue
            lines.append(_group_line(f"{word} {m}", e))
            if not real_e.size:
                continue
            inside = np.mean((real_e >= e.min()) & (real_e <= e.max()))
            ratio = e.mean() / real_e.mean()
            lines.append(
                f"| (real {real} inside the {word} {m} range: {100 * inside:.0f} %; "
                f"real mean / {word} mean {1 / ratio:.2f}) | | | | | |"
            )
            if real_e.size >= 2 and e.size >= 2:
                arms.append(
                    f"- real {real} minus {m}: {comparison_line(compare(e, real_e), 'm')} "
                    f"Replica mean within +-30 % of the real mean: "
                    f"{'yes' if abs(ratio - 1) <= 0.3 else 'no'} ({ratio:.2f} x)."
                )
    return [*lines, "", *arms]


def _post_hoc(replica: Path) -> str:
    """The replica sweep's ``post_hoc`` reason (``""``: a prediction)."""
    from benchmarks.harness.scenarios import load_scenario

    path = Path(replica) / "scenario.toml"
    return load_scenario(path).post_hoc if path.is_file() else ""


def _replica_heading(replica: Path) -> list[str]:
    name = Path(replica).name
    why = _post_hoc(replica)
    if why:
        return [f"## Compared with `{name}` (**post hoc**: {why})"]
    return [
        f"## Predicted by `{name}` (committed before the learner recordings entered the "
        "repository)",
        "",
        "Git shows that the learner files were not in the repository before the prediction's "
        "commit; it cannot show that they had not been read elsewhere.",
    ]


def _replica_channels_md(real: pd.DataFrame, replica: Path) -> list[str]:
    """Per method and axis, the median gains and verdicts of the replica's learner runs
    (:func:`~benchmarks.studies.gp_channels.replica_channels`) beside the real runs'."""
    ours = replica_channels(replica)
    if ours.empty:
        return [
            f"(No learner step logs under `{replica}`: the replica's per-axis check needs "
            "them; rerun its sweep, whose step logs are not committed.)",
            "",
        ]
    mapped = {m[0]: real_name for real_name, m in MAPPING.items()}
    lines = [
        f"### The same per axis in `{Path(replica).name}`",
        "",
        "Median over runs of the gains (prediction fed to the MPC against the measured "
        "disturbance, body frame, 0.1 s samples) and the verdicts, beside the real runs the "
        "method stands for.",
        "",
        "| source | axis | runs | gain own | gain other | verdicts |",
        "|---|---|---:|---:|---:|---|",
    ]
    for method, group in ours.groupby("method", sort=False):
        real_group = real[real.method == mapped.get(method, "")]
        for axis in ("surge", "sway"):
            for label, g in ((f"real {mapped.get(method, '?')}", real_group), (method, group)):
                g = g[g.axis == axis]
                if g.empty:
                    continue
                counts = g.verdict.value_counts()
                lines.append(
                    f"| {label} | {axis} | {len(g)} | {g.gain_own.median():.2f} | "
                    f"{g.gain_other.median():.2f} | "
                    + ", ".join(f"{n} {v}" for v, n in counts.items())
                    + " |"
                )
    return [*lines, ""]


def comparison_line(c: Comparison, unit: str) -> str:
    """One sentence of a :class:`~benchmarks.report.intervals.Comparison` for a report."""

    def iv(lo_hi: tuple[float, float]) -> str:
        return f"[{lo_hi[0]:+.4f}, {lo_hi[1]:+.4f}]"

    return (
        f"{c.diff:+.4f} {unit} (n {c.n_b} vs {c.n_a}); 95 % intervals: Welch {iv(c.welch)}, "
        f"permutation {iv(c.permutation)}, bootstrap {iv(c.bootstrap)}"
        f"{' (too narrow at n < 10)' if min(c.n_a, c.n_b) < 10 else ''}; "
        f"Welch t = {c.t:.2f} (df {c.df:.1f}), p = {c.p:.2f}; the smallest difference these "
        f"runs detect at 80 % power (two-sided Welch, alpha 0.05): {c.detectable:.4f} {unit}."
    )


def _plot(
    table: pd.DataFrame, predicted: pd.DataFrame | None, path: Path, post_hoc: bool = False
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups: list[tuple[str, np.ndarray, str]] = []
    for real, methods in MAPPING.items():
        e = table.loc[table.method == real, "closest_point_error"].to_numpy()
        if e.size:
            groups.append((f"real\n{real}", e, "C0"))
        if predicted is not None:
            m = methods[0]
            p = predicted.loc[predicted.method == m, "error"].to_numpy()
            if p.size:
                groups.append((f"replica\n{m}", p, "C1"))
    fig, ax = plt.subplots(figsize=(8, 4.2))
    rng = np.random.default_rng(0)
    for i, (_label, e, colour) in enumerate(groups):
        ax.plot(i + rng.uniform(-0.12, 0.12, e.size), e, "o", color=colour, alpha=0.7)
        ax.plot([i - 0.25, i + 0.25], [e.mean()] * 2, "k-", lw=2)
    paper = table[table.paper]
    for r in paper.itertuples():
        i = next(k for k, g in enumerate(groups) if g[0] == f"real\n{r.method}")
        ax.plot(
            i,
            r.closest_point_error,
            "r*",
            ms=14,
            label="the paper's pair" if r.run == PAPER_PAIR[0] else None,
        )
    ax.set_xticks(range(len(groups)), [g[0] for g in groups])
    ax.set_ylabel("closest-point error [m]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3, axis="y")
    if not paper.empty:
        ax.legend(fontsize=8)
    which = "the post-hoc replica's" if post_hoc else "the replica's"
    ax.set_title(f"Real pool runs (blue) and {which} seeds (orange); bar: mean")
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=110)


@dataclass(frozen=True)
class RealRunsOptions(Options):
    """``auv-bench real-runs``'s options."""

    logs: tuple[Path, ...] = option(
        (), positional=True, nargs="*", help="recdata files (default: all shipped)"
    )
    replica: Path | None = option(None, help="a replica sweep to compare with")
    out: Path = option(Path("runs/real-runs"), help="the report's folder")


def run(options: RealRunsOptions) -> int:
    """The real runs' report; printed."""
    report(list(options.logs) or default_paths(), options.out, options.replica, options.command)
    print((options.out / "report.md").read_text())
    return 0


@dataclass(frozen=True)
class PredictionOptions(Options):
    """``auv-bench prediction``'s options."""

    sweep: Path = option(positional=True, help="a replica sweep")
    out: Path | None = option(None, help="default: the sweep folder")


def run_prediction(options: PredictionOptions) -> int:
    """The sweep's prediction of the real runs; printed."""
    out = options.out or options.sweep
    prediction(options.sweep, out, options.command)
    print((out / "prediction.md").read_text())
    return 0
