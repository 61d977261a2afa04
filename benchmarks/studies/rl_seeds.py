"""RL policies judged over training seeds: every benchmark scenario, interval estimates.

    auv-bench study rl-seeds POLICIES [--families ppo sac] [--scenarios ...] [--jobs 2]
                             [--out results/rl-seeds]

``POLICIES`` holds one folder per training run of ``auv-bench train-rl``, named
``<family>-seed<k>`` (``ppo-seed0``, ``sac-seed100``, ...). Each training seed's policy flies
every evaluation seed of every scenario as the method ``rl-<family>`` (the harness' own
sweep, into ``OUT/runs/seed<k>/<scenario>``: resumable, provenance in every summary). The
MPC rows are read from the committed sweeps ``results/<scenario>/runs`` (same scenario
version, same evaluation seeds).

Statistics (:mod:`benchmarks.report.aggregate`, the method of ``rliable``, Agarwal et al.
2021): per scenario, the interquartile mean (IQM) of the trajectory error over all runs
(an RL run is a training seed x evaluation seed pair; an MPC run an evaluation seed) with a
95 % bootstrap interval; across scenarios, the IQM of the error normalised by no-gp's mean
error on the same scenario, with the interval of a bootstrap stratified by scenario (the
first :data:`AGGREGATE_SEEDS` evaluation seeds of each, so that every scenario weighs the
same), and performance profiles (the fraction of runs whose normalised error is below tau).
An episode that ended early scores :data:`ENDED_EARLY_SCORE` (the termination threshold),
so a lost vehicle counts as the worst run, not as a short good one.

Splits (:data:`SPLITS`): *in distribution* -- the task families, measurements and vehicle
of the training tasks (:mod:`benchmarks.rl.train`); *held out* -- a family no training task
draws (:data:`benchmarks.rl.train.HELD_OUT`: the helix, the water current); *shifted* --
trained families, but a plant, tether model or sensor model the training never had.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path
from unittest import mock

import numpy as np
import pandas as pd

from benchmarks.harness.errors import UsageError
from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import report_line
from benchmarks.harness.scenarios import committed_version
from benchmarks.harness.store import read_summary
from benchmarks.report.aggregate import iqm, performance_profile, stratified_bootstrap_ci

__all__ = [
    "AGGREGATE_SEEDS",
    "ENDED_EARLY_SCORE",
    "MPC_METHODS",
    "SPLITS",
    "RLSeedsOptions",
    "collect",
    "discover",
    "evaluate",
    "main",
    "run",
    "scenario_rows",
]

#: How each scenario relates to the RL training distribution, and why.
SPLITS: dict[str, tuple[str, str]] = {
    "paper-sim": ("in", "lemniscate, force sequences, exact measurements"),
    "paper-sim-nominal": ("in", "the published realisation of paper-sim"),
    "paper-sim-sensors": ("in", "paper-sim with the BlueROV2 sensors"),
    "pool-real": ("in", "the pool env itself, on its 1 m circle"),
    "paper-sim-helix": ("held out", "helix trajectory family"),
    "current": ("held out", "water-current disturbance family (and white sensor noise)"),
    "mismatch": ("shifted", "plant of von Benzon 2022 (not Table I)"),
    "pool-real-mismatch": ("shifted", "pool-real with the von Benzon 2022 plant"),
    "pool-replica": ("in", "the pool-replica env itself (identified drag), on its circle"),
    "pool-tether": ("shifted", "force-model tether, white sensor noise"),
    "pool-tether-passive": ("shifted", "pool-tether without the attitude hold"),
}
#: The MPC rows shown beside the RL rows.
MPC_METHODS = ("no-gp", "last-delta", "mhe-mpc", "fast-agp", "df-gp", "oracle")
#: Score (m) of an episode that ended early -- the env's max_position_error.
ENDED_EARLY_SCORE = 2.0
#: Evaluation seeds per scenario in the cross-scenario aggregate (every scenario has >= 5).
AGGREGATE_SEEDS = 5
_SEED_DIR = re.compile(r"^(?P<family>[a-z0-9]+(?:-[a-z0-9]+)*?)-seed(?P<seed>\d+)$")


def discover(policies: Path, families: Iterable[str]) -> dict[str, dict[int, Path]]:
    """``{family: {training seed: folder}}`` of the ``<family>-seed<k>`` folders holding a
    ``policy.zip``; a UsageError when a family has none."""
    wanted = set(families)
    found: dict[str, dict[int, Path]] = {f: {} for f in wanted}
    for folder in sorted(policies.iterdir()) if policies.is_dir() else []:
        match = _SEED_DIR.match(folder.name)
        if match and match["family"] in wanted and (folder / "policy.zip").is_file():
            found[match["family"]][int(match["seed"])] = folder
    empty = sorted(f for f, seeds in found.items() if not seeds)
    if empty:
        raise UsageError(
            f"{policies}: no <family>-seed<k>/policy.zip for {', '.join(empty)} "
            "(train them with auv-bench train-rl --seed K --out DIR/<family>-seed<K>)"
        )
    return found


def evaluate(
    found: dict[str, dict[int, Path]],
    scenarios: Iterable[str],
    out: Path,
    jobs: int = 2,
    results: Path = Path("results"),
) -> None:
    """Run every training seed's policy on every scenario (missing runs only), each as its
    committed MPC sweep under ``results`` ran it
    (:func:`~benchmarks.harness.scenarios.committed_version`)."""
    import tempfile

    from benchmarks.harness.sweep import run_sweep

    seeds = sorted({s for by_seed in found.values() for s in by_seed})
    with tempfile.TemporaryDirectory(prefix="rl-seeds-") as tmp:
        for seed in seeds:
            layout = Path(tmp) / f"seed{seed}"  # what AUV_GYM_RL_DIR points at
            layout.mkdir()
            methods = []
            for family, by_seed in sorted(found.items()):
                if seed in by_seed:
                    (layout / family).symlink_to(by_seed[seed].resolve(), True)
                    methods.append(f"rl-{family}")
            with _policies_from(layout):
                for name in scenarios:
                    scenario = committed_version(name, results)  # a shipped name or a file
                    out_dir = out / "runs" / f"seed{seed}" / scenario.name
                    run_sweep(scenario, out_dir, methods, jobs=jobs, progress=False)


def _policies_from(layout: Path) -> AbstractContextManager:
    """Inside: ``rl-<family>`` loads ``layout/<family>``; the environment is restored on exit
    (``unittest.mock.patch.dict``). Loading those policies still needs the user's opt-in
    (``AUV_GYM_TRUST_POLICIES=1``, which ``--trust-policies`` sets): nothing here grants it."""
    return mock.patch.dict(os.environ, {"AUV_GYM_RL_DIR": str(layout)})


def _score(summary: dict) -> float:
    return ENDED_EARLY_SCORE if summary["terminated"] else float(summary["trajectory_error"])


def collect(
    found: dict[str, dict[int, Path]], scenarios: Iterable[str], out: Path, results: Path
) -> pd.DataFrame:
    """One row per run: scenario, method, training seed (-1 for MPC), evaluation seed,
    score (m), ended_early. MPC runs come from ``results/<scenario>/runs``; a scenario
    version that differs from the evaluated one is refused (the evaluated one:
    :func:`~benchmarks.harness.scenarios.committed_version`)."""
    rows = []
    for scenario in (committed_version(name, results) for name in scenarios):
        name, digest = scenario.name, scenario.digest
        for family, by_seed in sorted(found.items()):
            for seed in sorted(by_seed):
                folder = out / "runs" / f"seed{seed}" / name / "runs" / f"rl-{family}"
                rows += _runs(folder, name, f"rl-{family}", seed, digest)
        for method in MPC_METHODS:
            rows += _runs(results / name / "runs" / method, name, method, -1, digest)
    return pd.DataFrame(rows)


def _runs(folder: Path, scenario: str, method: str, train_seed: int, digest: str) -> list[dict]:
    rows = []
    for run in sorted(folder.glob("seed*")):
        summary = read_summary(run / "summary.json")
        if summary is None:
            continue
        if summary["scenario_hash"] != digest:
            raise UsageError(
                f"{run}: scenario version {summary['scenario_hash']} is not the shipped "
                f"{scenario} ({digest}); re-run that sweep"
            )
        rows.append(
            {
                "scenario": scenario,
                "method": method,
                "train_seed": train_seed,
                "eval_seed": int(summary["seed"]),
                "score": _score(summary),
                "ended_early": bool(summary["terminated"]),
            }
        )
    return rows


def scenario_rows(runs: pd.DataFrame, reps: int = 2000) -> pd.DataFrame:
    """Per scenario and method: runs, ended early, IQM [95 % CI] and mean of the score (m),
    and whether the interval lies below no-gp's mean."""
    out = []
    for (scenario, method), group in runs.groupby(["scenario", "method"], sort=False):
        scores = group["score"].to_numpy()
        point, low, high = stratified_bootstrap_ci(scores, iqm, reps=reps)
        out.append(
            {
                "scenario": scenario,
                "method": method,
                "training_seeds": int(group.loc[group.train_seed >= 0, "train_seed"].nunique()),
                "runs": len(scores),
                "ended_early": int(group["ended_early"].sum()),
                "iqm": point,
                "ci_low": low,
                "ci_high": high,
                "mean": float(scores.mean()),
            }
        )
    table = pd.DataFrame(out)
    nogp = table[table.method == "no-gp"].set_index("scenario")["mean"]
    table["no_gp_mean"] = table["scenario"].map(nogp)
    table["beats_no_gp"] = table["ci_high"] < table["no_gp_mean"]
    table["vs_learner"] = [_versus(table, row) for _, row in table.iterrows()]
    return table


#: The MPC learner each row is compared with (the paper's method).
LEARNER = "df-gp"


def _versus(table: pd.DataFrame, row: pd.Series) -> str:
    """``better`` / ``worse`` when ``row``'s interval lies wholly below / above
    :data:`LEARNER`'s on the same scenario, ``overlap`` when they overlap, ``-`` without
    that row (or for the learner itself)."""
    ref = table[(table.scenario == row.scenario) & (table.method == LEARNER)]
    if ref.empty or row.method == LEARNER:
        return "-"
    if row.ci_high < ref.ci_low.iloc[0]:
        return "better"
    if row.ci_low > ref.ci_high.iloc[0]:
        return "worse"
    return "overlap"


def targets(table: pd.DataFrame) -> list[str]:
    """Per RL method: in how many scenarios it finished every episode, beat no-gp (interval
    below no-gp's mean), and fared against :data:`LEARNER`; the issue's target is every
    scenario on the first two."""
    lines = []
    for method in sorted(m for m in set(table.method) if m.startswith("rl-")):
        rows = table[table.method == method]
        n = len(rows)
        finished = int((rows.ended_early == 0).sum())
        beats = int(rows.beats_no_gp.sum())
        both = int(((rows.ended_early == 0) & rows.beats_no_gp).sum())
        counts = rows.vs_learner.value_counts()
        lines.append(
            f"- `{method}`: finishes every episode in {finished} of {n} scenarios, beats "
            f"no-gp in {beats} of {n}, both in {both} of {n} "
            f"(target {'met' if both == n else 'not met'}); against {LEARNER}: better in "
            f"{counts.get('better', 0)}, worse in {counts.get('worse', 0)}, intervals "
            f"overlap in {counts.get('overlap', 0)}."
        )
    return lines


def normalised(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` of the first :data:`AGGREGATE_SEEDS` evaluation seeds with ``normalised``:
    the score over no-gp's mean score on that scenario (1 = no-gp, 0 = perfect), and each
    scenario's ``split`` (:data:`SPLITS`)."""
    kept = runs[runs.eval_seed < AGGREGATE_SEEDS].copy()
    nogp = kept[kept.method == "no-gp"].groupby("scenario")["score"].mean()
    kept["normalised"] = kept["score"] / kept["scenario"].map(nogp)
    kept["split"] = kept["scenario"].map(lambda s: SPLITS[s][0])
    return kept


def aggregate_rows(runs: pd.DataFrame, reps: int = 2000) -> pd.DataFrame:
    """Per split and method: the IQM of the normalised score over its scenarios, with the
    95 % interval of the bootstrap stratified by scenario."""
    norm = normalised(runs)
    out = []
    for (split, method), group in norm.groupby(["split", "method"], sort=False):
        matrix = _matrix(group)
        point, low, high = stratified_bootstrap_ci(matrix, iqm, reps=reps)
        out.append(
            {
                "split": split,
                "method": method,
                "scenarios": matrix.shape[1],
                "runs_per_scenario": matrix.shape[0],
                "iqm": point,
                "ci_low": low,
                "ci_high": high,
            }
        )
    return pd.DataFrame(out)


def _matrix(group: pd.DataFrame) -> np.ndarray:
    """(runs, scenarios) of the normalised score; each scenario's runs in a fixed order."""
    columns = [
        part.sort_values(["train_seed", "eval_seed"])["normalised"].to_numpy()
        for _, part in group.groupby("scenario", sort=True)
    ]
    sizes = {len(c) for c in columns}
    if len(sizes) != 1:
        raise ValueError(f"unequal runs per scenario in {group['method'].iloc[0]}: {sizes}")
    return np.column_stack(columns)


def _interval(row: pd.Series, digits: int = 4) -> str:
    return f"{row.iqm:.{digits}g} [{row.ci_low:.{digits}g}, {row.ci_high:.{digits}g}]"


def write_tables(
    table: pd.DataFrame, agg: pd.DataFrame, out: Path, command: str, facts: dict
) -> str:
    """The Markdown report (per-scenario table by split, the aggregate) and the CSVs."""
    write_atomic(out / "scenarios.csv", table.to_csv(index=False))
    write_atomic(out / "aggregate.csv", agg.to_csv(index=False))
    lines = [
        "# RL over training seeds",
        "",
        "Trajectory error [m] per scenario: interquartile mean over all runs (RL: training "
        "seeds x evaluation seeds; MPC: evaluation seeds) with its 95 % bootstrap interval "
        f"(`benchmarks.report.aggregate`, rliable's method); an episode that ended early "
        f"scores {ENDED_EARLY_SCORE:g} m. *beats no-gp*: the interval lies below no-gp's "
        "mean. Splits: *in* = the training task families; *held out* = a family no "
        "training task draws; *shifted* = trained families on a plant, tether or sensor "
        f"model the training never had. *vs {LEARNER}*: the row's interval wholly below "
        "(better) or above (worse) the learner's, or overlapping.",
        "",
        *targets(table),
        "",
    ]
    for split in ("in", "held out", "shifted"):
        names = [s for s in SPLITS if SPLITS[s][0] == split and s in set(table.scenario)]
        if not names:
            continue
        lines += [f"## {split}", ""]
        lines += [
            "| scenario | method | training seeds | runs | ended early | IQM [95 % CI] | mean "
            f"| beats no-gp | vs {LEARNER} |",
            "|---|---|---:|---:|---:|---|---:|---|---|",
        ]
        for name in names:
            for _, row in table[table.scenario == name].iterrows():
                beats = "-" if row.method == "no-gp" else ("yes" if row.beats_no_gp else "no")
                seeds = row.training_seeds if row.method.startswith("rl-") else "-"
                lines.append(
                    f"| {name} ({SPLITS[name][1]}) | {row.method} | {seeds} | {row.runs} | "
                    f"{row.ended_early} | {_interval(row)} | {row['mean']:.4g} | {beats} | "
                    f"{row.vs_learner} |"
                )
        lines.append("")
    lines += [
        "## Across scenarios",
        "",
        "Trajectory error over no-gp's mean error on the same scenario (1 = no-gp, "
        f"0 = perfect), first {AGGREGATE_SEEDS} evaluation seeds of each scenario; IQM with "
        "the 95 % interval of the bootstrap stratified by scenario.",
        "",
        "| split | method | scenarios | runs per scenario | normalised error IQM [95 % CI] |",
        "|---|---|---:|---:|---|",
    ]
    for _, row in agg.iterrows():
        lines.append(
            f"| {row.split} | {row.method} | {row.scenarios} | {row.runs_per_scenario} | "
            f"{_interval(row, 3)} |"
        )
    lines += [
        "",
        "Performance profiles (the fraction of runs below each normalised error): `profiles.png`.",
        "",
        "Training runs: " + ", ".join(f"`{k}`" for k in facts["policies"]) + ".",
        "",
        report_line(command),
        "",
    ]
    text = "\n".join(lines)
    write_atomic(out / "README.md", text)
    return text


def plot_profiles(runs: pd.DataFrame, path: Path) -> None:
    """Performance profiles of the normalised error, one panel per split."""
    from matplotlib.figure import Figure

    norm = normalised(runs)
    splits = [s for s in ("in", "held out", "shifted") if s in set(norm.split)]
    taus = np.logspace(-2, 1, 200)
    fig = Figure(figsize=(4.2 * len(splits), 3.6))
    for i, split in enumerate(splits):
        ax = fig.add_subplot(1, len(splits), i + 1)
        part = norm[norm.split == split]
        for method, group in part.groupby("method", sort=False):
            ax.plot(taus, performance_profile(_matrix(group), taus, False), label=method)
        ax.set_xscale("log")
        ax.set_xlabel("tau: error / no-gp's mean error")
        ax.set_ylabel("fraction of runs below tau")
        ax.set_title(split)
        ax.grid(alpha=0.3)
    fig.axes[-1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


@dataclass(frozen=True)
class RLSeedsOptions(Options):
    """``auv-bench study rl-seeds``'s options."""

    policies: Path = option(positional=True, help="folder of <family>-seed<k> runs")
    families: tuple[str, ...] = option(("ppo", "sac"), help="the families to judge")
    scenarios: tuple[str, ...] = option(tuple(SPLITS), choices=tuple(SPLITS), help="where")
    jobs: int = option(2, help="sweep workers")
    results: Path = option(Path("results"), help="MPC sweeps")
    out: Path = option(Path("runs/rl-seeds-eval"), help="the study's folder")
    reps: int = option(2000, help="bootstrap resamples")
    trust_policies: bool = option(
        False, help="load POLICIES' pickles (they can run code: only policies you trained)"
    )


def run(options: RLSeedsOptions) -> int:
    """Evaluate every seed of the families in the scenarios and write the tables."""
    found = discover(options.policies, options.families)
    trusted = options.trust_policies or os.environ.get("AUV_GYM_TRUST_POLICIES") == "1"
    if not trusted:
        raise UsageError(
            f"the policies under {options.policies} are pickles (SB3's files and "
            "vecnormalize.pkl can run code when loaded); pass --trust-policies if you trained "
            "them, or set AUV_GYM_TRUST_POLICIES=1"
        )
    if options.trust_policies:
        os.environ["AUV_GYM_TRUST_POLICIES"] = "1"  # this process and its sweep's workers
    evaluate(found, options.scenarios, options.out, options.jobs, options.results)
    runs = collect(found, options.scenarios, options.out, options.results)
    write_atomic(options.out / "runs.csv", runs.to_csv(index=False))
    table = scenario_rows(runs, options.reps)
    agg = aggregate_rows(runs, options.reps)
    plot_profiles(runs, options.out / "profiles.png")
    command = options.command
    facts = {
        "policies": sorted(p.name for by in found.values() for p in by.values()),
    }
    print(write_tables(table, agg, options.out, command, facts))
    return 0


main = command_line(RLSeedsOptions, run, "auv-bench study rl-seeds", __doc__)

if __name__ == "__main__":
    raise SystemExit(main())
