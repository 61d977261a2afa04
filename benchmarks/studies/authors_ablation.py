"""Each authors' switch added to ours and removed from theirs: the ablation both ways (#22).

    auv-bench authors-ablation [--out runs/authors-ablation] [--seeds 5] [--jobs 2]

Two bases: **ours** (``paper-sim-nominal``: our pipeline, MPC at 20 Hz) and **authors**
(``paper-sim-authors``: every switch of :mod:`controllers.authors`, MPC at their 50 Hz).
The variants: ``add-<switch>`` (ours + that switch alone), ``add-50hz`` (ours at 50 Hz);
``remove-<switch>`` (authors - that switch alone), ``remove-50hz`` (authors at 20 Hz).
Each variant is a scenario file (``OUT/<variant>/scenario.toml``: the base with
``[controller] authors`` or ``control_period`` changed) swept like any scenario, so
resume, content hashes and atomic files hold as for ``auv-bench run``.

``OUT/ablation.md`` / ``.csv``: per variant and learner row the trajectory error and the
authors' prediction error (:func:`benchmarks.harness.metrics.paper_prediction_error`), mean over
seeds, with the paired difference from the variant's base (mean ± 95 % paired t over the
seeds both ran: the seeds draw the same noise and start in both); then each variant's ranking
of the learners by trajectory error, and whether it has the paper's ordering (DF-GP below
GP-MPC and the three fixed lambdas). It is a screen of inert against load-bearing switches:
the effects change with the base (the switches interact), so they are not shares of the gap
to Table II. ``auv-bench authors-ablation --factorial``
(:mod:`benchmarks.studies.authors_factorial`) estimates the load-bearing switches' main
effects and two-way interactions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from benchmarks.harness.grids import variant_text
from benchmarks.harness.options import Options, option, positive_int
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import report_line
from benchmarks.harness.scenarios import SCENARIO_DIR
from benchmarks.harness.sweep import sweep_variants
from benchmarks.report.tables import mean_ci, variant_results
from controllers.authors import SWITCHES

__all__ = [
    "LEARNERS",
    "AblationVariant",
    "AuthorsAblationOptions",
    "ablation_table",
    "run",
    "run_ablation",
    "variants",
]

#: The learner rows of Table II, and the nominal MPC for reference.
LEARNERS = ("gp-mpc", "fast-agp", "lambda-1.0", "lambda-0.8", "lambda-0.6", "df-gp")
METHODS = ("no-gp", *LEARNERS)
#: The paper's Table II (trajectory error m, prediction error m/s^2) of those rows.
PAPER = {
    "no-gp": (0.105, math.nan),
    "gp-mpc": (0.0597, 0.716),
    "fast-agp": (0.0378, 0.381),
    "lambda-1.0": (0.0519, 0.644),
    "lambda-0.8": (0.0505, 0.674),
    "lambda-0.6": (0.0514, 0.656),
    "df-gp": (0.0285, 0.289),
}
_BASES = {"ours": "paper-sim-nominal", "authors": "paper-sim-authors"}
_RATE = {"ours": 0.05, "authors": 0.02}  # control period (s) of each base


@dataclass(frozen=True)
class AblationVariant:
    """One row group: ``name`` (folder), its ``base``, what it changes (``change``, for the
    table) and the scenario keys it sets."""

    name: str
    base: str
    change: str
    keys: dict[str, Any]


def variants() -> list[AblationVariant]:
    """The bases, then ours + each switch, then authors - each switch (and the rates)."""
    out = [
        AblationVariant("ours", "ours", "(base)", {}),
        AblationVariant("authors", "authors", "(base)", {}),
    ]
    for name in SWITCHES:
        out.append(AblationVariant(f"add-{name}", "ours", f"+ {name}", {"authors": [name]}))
    out.append(
        AblationVariant("add-50hz", "ours", "+ 50 Hz MPC", {"control_period": _RATE["authors"]})
    )
    for name in SWITCHES:
        keys = {"authors": ["all", f"-{name}"]}
        out.append(AblationVariant(f"remove-{name}", "authors", f"- {name}", keys))
    out.append(
        AblationVariant("remove-50hz", "authors", "- 50 Hz MPC", {"control_period": _RATE["ours"]})
    )
    return out


def _scenario_text(variant: AblationVariant, seeds: int) -> str:
    keys: dict[str, Any] = {
        "run.methods": list(METHODS),
        "run.seeds": seeds,
        "run.prediction_metric": "paper",
    }
    if "authors" in variant.keys:
        keys["controller.authors"] = variant.keys["authors"]
    if "control_period" in variant.keys:
        keys["env.control_period"] = variant.keys["control_period"]
    base = _BASES[variant.base]
    return variant_text(
        SCENARIO_DIR / f"{base}.toml",
        f"authors-ablation.{variant.name}",
        f"{base} {variant.change}",
        keys,
    )


def run_ablation(out: Path, seeds: int = 5, jobs: int = 1, force: bool = False) -> None:
    """Write every variant's scenario and sweep the missing runs (resumable)."""
    texts = ((v.name, _scenario_text(v, seeds)) for v in variants())
    sweep_variants(out, texts, jobs=jobs, force=force)


def _paired(a: pd.Series, b: pd.Series) -> tuple[float, float]:
    common = a.index.intersection(b.index)
    return mean_ci(a[common] - b[common]) if len(common) else (math.nan, math.nan)


def _ranking(frame: pd.DataFrame) -> str:
    means = frame[frame.method.isin(LEARNERS)].groupby("method").trajectory_error.mean()
    return " < ".join(means.sort_values(kind="stable").index)


def _paper_order(frame: pd.DataFrame) -> str:
    """``yes``/``no``: DF-GP below GP-MPC and the three fixed lambdas; ``-`` until all ran."""
    means = frame.groupby("method").trajectory_error.mean()
    others = ("gp-mpc", "lambda-1.0", "lambda-0.8", "lambda-0.6")
    if any(m not in means for m in ("df-gp", *others)):
        return "-"
    return "yes" if all(means["df-gp"] < means[m] for m in others) else "no"


def ablation_table(out: Path, command: str) -> pd.DataFrame:
    """``OUT/ablation.csv`` and ``OUT/ablation.md`` from the variants' runs (see the module
    docstring); variants without runs are left out."""
    results = variant_results(out, [v.name for v in variants()], ("ours", "authors"))
    rows = []
    for variant in variants():
        if variant.name not in results:
            continue
        frame = results[variant.name]
        base = results[variant.base]
        for method in METHODS:
            r = frame[frame.method == method].set_index("seed")
            b = base[base.method == method].set_index("seed")
            if r.empty:
                continue
            is_base = variant.change == "(base)"
            nan2 = (math.nan, math.nan)
            diff, diff_ci = nan2 if is_base else _paired(r.trajectory_error, b.trajectory_error)
            pdiff, pdiff_ci = (
                nan2 if is_base else _paired(r.prediction_error_paper, b.prediction_error_paper)
            )
            rows.append(
                {
                    "variant": variant.name,
                    "base": variant.base,
                    "change": variant.change,
                    "method": method,
                    "seeds": len(r),
                    "trajectory_error": float(r.trajectory_error.mean()),
                    "traj_diff_vs_base": diff,
                    "traj_diff_vs_base_ci95": diff_ci,
                    "prediction_error_paper": float(r.prediction_error_paper.mean()),
                    "pred_diff_vs_base": pdiff,
                    "pred_diff_vs_base_ci95": pdiff_ci,
                    "ended_early": int(r.terminated.sum()),
                    "paper_trajectory_error": PAPER[method][0],
                    "paper_prediction_error": PAPER[method][1],
                }
            )
    table = pd.DataFrame(rows)
    write_atomic(out / "ablation.csv", table.to_csv(index=False, float_format="%.6g"))
    write_atomic(out / "ablation.md", _markdown(table, results, command))
    return table


def _fmt(value: float, ci: float = math.nan, digits: int = 4) -> str:
    if math.isnan(value):
        return "-"
    text = f"{value:.{digits}g}"
    return text if math.isnan(ci) else f"{text} ± {ci:.2g}"


def _markdown(table: pd.DataFrame, results: dict, command: str) -> str:
    lines = [
        "# The authors' pipeline, switch by switch",
        "",
        "Bases: **ours** = `paper-sim-nominal` (our pipeline, MPC at 20 Hz); **authors** = "
        "`paper-sim-authors` (every switch of `controllers.authors`, MPC at 50 Hz). Each "
        "variant adds one switch to ours or removes one from the authors'. Trajectory error "
        "(m) and the authors' prediction error (m/s², mean |F − Δ̂| / 11.4 kg on x over the "
        "run) are means over seeds; *Δ vs base* is the paired difference from the variant's "
        "base over the same seeds (mean ± 95 % paired t). The effects change with the base "
        "(the switches interact), so this screens inert from load-bearing switches and "
        "attributes nothing: `authors-factorial/factorial.md` has the load-bearing switches' "
        "main effects and two-way interactions. Table II's printed values in *italics*.",
        "",
        "| variant | method | trajectory error [m] | Δ traj. vs base [m] | "
        "prediction error [m/s²] | Δ pred. vs base | ended early |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in table.itertuples():
        paper_t = f" *({r.paper_trajectory_error:.3g})*" if r.change == "(base)" else ""
        paper_p = (
            f" *({r.paper_prediction_error:.3g})*"
            if r.change == "(base)" and not math.isnan(r.paper_prediction_error)
            else ""
        )
        lines.append(
            f"| {r.variant} | {r.method} | {_fmt(r.trajectory_error)}{paper_t} | "
            f"{_fmt(r.traj_diff_vs_base, r.traj_diff_vs_base_ci95, 3)} | "
            f"{_fmt(r.prediction_error_paper)}{paper_p} | "
            f"{_fmt(r.pred_diff_vs_base, r.pred_diff_vs_base_ci95, 3)} | "
            f"{r.ended_early} of {r.seeds} |"
        )
    lines += [
        "",
        "## Ranking of the learners (trajectory error, best first)",
        "",
        "Table II: df-gp < fast-agp < lambda-0.8 < lambda-0.6 < lambda-1.0 < gp-mpc. "
        "*Paper's ordering*: DF-GP below GP-MPC and all three fixed lambdas.",
        "",
        "| variant | ranking | paper's ordering |",
        "|---|---|---|",
    ]
    for variant in variants():
        if variant.name in results:
            frame = results[variant.name]
            lines.append(f"| {variant.name} | {_ranking(frame)} | {_paper_order(frame)} |")
    lines += ["", report_line(command)]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class AuthorsAblationOptions(Options):
    """``auv-bench authors-ablation``'s options."""

    seeds: int | None = option(None, type=positive_int, help="default 5 (3: --factorial)")
    jobs: int = option(1, type=positive_int, help="sweep workers")
    out: Path | None = option(None, help="default runs/authors-ablation (-factorial)")
    factorial: bool = option(
        False,
        help="main effects and interactions of the load-bearing switches (2^(6-1) design)",
    )
    force: bool = option(False, help="replace runs of other settings")
    table_only: bool = option(False, help="rebuild the table, run nothing")


def run(options: AuthorsAblationOptions) -> int:
    """Sweep the variants (unless ``--table-only``) and print the table: each switch added
    to ours and removed from theirs, or (``--factorial``) the factorial design's effects."""
    if options.factorial:
        from benchmarks.studies.authors_factorial import factorial_table, run_factorial

        design = ("authors-factorial", run_factorial, factorial_table, 3, "factorial.md")
    else:
        design = ("authors-ablation", run_ablation, ablation_table, 5, "ablation.md")
    folder, sweep, table, seeds, report = design
    out = options.out or Path("runs") / folder
    if not options.table_only:
        sweep(out, seeds=options.seeds or seeds, jobs=options.jobs, force=options.force)
    table(out, options.command)
    print((out / report).read_text())
    return 0
