"""Which fault of the flown pipeline does what: each switch removed alone from
``pool-replica-flown`` and added alone to ``pool-replica`` (issue #35).

    auv-bench study flown-ablation [--out runs/flown-ablation] [--seeds 10] [--jobs 2]
                                   [--table-only]

Two bases: **replica** (``pool-replica``: our pipeline, MPC N = 100 x 0.05 s at 20 Hz) and
**flown** (``pool-replica-flown``: :data:`controllers.authors.FLOWN` and ``zero-z`` on every
method, ``sway-from-surge`` on df-gp). The variants, each a scenario file
``OUT/<variant>/scenario.toml`` swept like any scenario (resume, hashes, atomic files):

* ``add-<switch>``: the replica + that switch on every method (``add-flown-horizon`` also
  runs the loop at the real 50 Hz, which its 0.01 s model step needs);
* ``remove-<switch>``: the flown base without it (``remove-flown-horizon`` is our MPC
  again, N = 100 x 0.05 s at 20 Hz; ``remove-sway-from-surge`` is DF-GP wired correctly
  with every other flown fault);
* ``remove-wiring-and-units``: the flown base with DF-GP wired correctly and consistent
  units (the counterfactual "DF-GP flown correctly": item 5 of the issue).

``OUT/ablation.md`` / ``.csv``: per variant and method the closest-point error (m, world
x-y, as the real runs are scored), mean over seeds, and the paired difference from the
variant's base over the seeds both ran with a paired-t, a Welch and a sign-flip permutation
95 % interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from benchmarks.harness.grids import variant_text
from benchmarks.harness.options import Options, command_line, option, positive_int
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import report_line
from benchmarks.harness.scenarios import SCENARIO_DIR
from benchmarks.harness.store import finished_runs
from benchmarks.harness.sweep import sweep_variants
from benchmarks.report.intervals import paired_intervals, welch_interval
from benchmarks.report.tables import load_results, variant_results
from controllers.authors import FLOWN

__all__ = [
    "COUNTERFACTUALS",
    "METHODS",
    "FlownAblationOptions",
    "FlownVariant",
    "ablation_table",
    "counterfactuals",
    "main",
    "run",
    "variants",
]

METHODS = ("no-gp", "df-gp", "lambda-1.0")
_BASES = {"replica": "pool-replica", "flown": "pool-replica-flown"}
_FLOWN_ALL = (*FLOWN, "zero-z")
_WIRING = "sway-from-surge"


@dataclass(frozen=True)
class FlownVariant:
    """One variant: its folder ``name``, its ``base``, the change (for the table), the
    ``authors`` spec of every method, df-gp's own spec (None: the same) and the control
    period (s)."""

    name: str
    base: str
    change: str
    authors: list[str] = field(default_factory=list)
    dfgp_authors: list[str] | None = None
    control_period: float = 0.05


def _flown(without: tuple[str, ...] = (), wiring: bool = True) -> FlownVariant:
    keep = [s for s in _FLOWN_ALL if s not in without]
    period = 0.02 if "flown-horizon" in keep else 0.05
    dfgp = [*keep, _WIRING] if wiring else None
    return FlownVariant("", "flown", "", keep, dfgp, period)


def variants() -> list[FlownVariant]:
    """The two bases, the replica + each switch, the flown base - each switch, and the
    flown base with DF-GP wired correctly and with consistent units."""
    base = _flown()
    out = [
        FlownVariant("replica", "replica", "(base)"),
        FlownVariant("flown", "flown", "(base)", base.authors, base.dfgp_authors, 0.02),
    ]
    for name in (*_FLOWN_ALL, _WIRING):
        period = 0.02 if name == "flown-horizon" else 0.05
        out.append(FlownVariant(f"add-{name}", "replica", f"+ {name}", [name], None, period))
    for name in _FLOWN_ALL:
        v = _flown(without=(name,))
        out.append(
            FlownVariant(
                f"remove-{name}", "flown", f"- {name}", v.authors, v.dfgp_authors, v.control_period
            )
        )
    v = _flown(wiring=False)
    out.append(
        FlownVariant(
            f"remove-{_WIRING}",
            "flown",
            f"- {_WIRING} (DF-GP wired correctly)",
            v.authors,
            None,
            v.control_period,
        )
    )
    v = _flown(without=("flown-units",), wiring=False)
    out.append(
        FlownVariant(
            "remove-wiring-and-units",
            "flown",
            f"- {_WIRING} - flown-units (DF-GP flown correctly)",
            v.authors,
            None,
            0.02,
        )
    )
    return out


def _scenario_text(variant: FlownVariant, seeds: int) -> str:
    keys: dict[str, Any] = {
        "post_hoc": "part of the flown ablation (pool-replica-flown's switches), built after "
        "the real learner runs had been read",
        "run.methods": list(METHODS),
        "run.seeds": seeds,
        "env.control_period": variant.control_period,
    }
    if variant.authors:
        keys["controller.authors"] = list(variant.authors)
    if variant.dfgp_authors is not None:
        keys["method.df-gp.authors"] = list(variant.dfgp_authors)
    base = _BASES[variant.base]
    return variant_text(
        SCENARIO_DIR / f"{base}.toml",
        f"flown-ablation.{variant.name}",
        f"{base} {variant.change}",
        keys,
        drop=("method", "controller"),
    )


def sweep(out: Path, seeds: int = 10, jobs: int = 1, force: bool = False) -> None:
    """Write every variant's scenario and sweep the missing runs (resumable)."""
    texts = ((v.name, _scenario_text(v, seeds)) for v in variants())
    sweep_variants(out, texts, jobs=jobs, force=force)


def ablation_table(out: Path, command: str = "") -> pd.DataFrame:
    """``OUT/ablation.csv`` and ``OUT/ablation.md`` from the variants' runs."""
    results = variant_results(out, [v.name for v in variants()], ("replica", "flown"))
    rows = []
    for variant in variants():
        if variant.name not in results:
            continue
        for method in METHODS:
            r = results[variant.name].query("method == @method").set_index("seed")
            b = results[variant.base].query("method == @method").set_index("seed")
            if r.empty:
                continue
            row: dict[str, Any] = {
                "variant": variant.name,
                "base": variant.base,
                "change": variant.change,
                "method": method,
                "seeds": len(r),
                "trajectory_error": float(r.trajectory_error.mean()),
                "ended_early": int(r.terminated.sum()),
            }
            if variant.change != "(base)":
                common = r.index.intersection(b.index)
                d = (r.trajectory_error[common] - b.trajectory_error[common]).to_numpy()
                iv = paired_intervals(d)
                w = (
                    welch_interval(b.trajectory_error, r.trajectory_error)
                    if len(r) > 1 and len(b) > 1
                    else (math.nan, math.nan)
                )
                row |= {
                    "diff_vs_base": float(d.mean()) if d.size else math.nan,
                    "t_lo": iv["t"][0],
                    "t_hi": iv["t"][1],
                    "perm_lo": iv["permutation"][0],
                    "perm_hi": iv["permutation"][1],
                    "welch_lo": w[0],
                    "welch_hi": w[1],
                }
            rows.append(row)
    table = pd.DataFrame(rows)
    cf = counterfactuals(out)
    write_atomic(out / "ablation.csv", table.to_csv(index=False, float_format="%.6g"))
    write_atomic(out / "counterfactual.csv", cf.to_csv(index=False, float_format="%.6g"))
    write_atomic(out / "ablation.md", _markdown(table, command, _counterfactual_md(cf)))
    return table


#: The counterfactuals -- DF-GP as the replica predicts it in the pool under each pipeline.
COUNTERFACTUALS = {
    "flown": "as flown (crossed wiring, flown units)",
    "remove-sway-from-surge": "flown, DF-GP wired correctly",
    "remove-wiring-and-units": "flown, DF-GP wired correctly with consistent units",
    "replica": "our pipeline (pool-replica)",
}


def counterfactuals(out: Path) -> pd.DataFrame:
    """Per counterfactual pipeline (:data:`COUNTERFACTUALS`): DF-GP minus no-gp (m), paired
    over seeds with its paired-t and sign-flip intervals, and the real runs per arm a
    two-sided Welch test (alpha 0.05) needs to detect it with 80 % power, with the
    replica's standard deviations over seeds and with the real runs' (4 nominal, 11 DF-GP:
    :func:`benchmarks.studies.real_runs.evidence`)."""
    from benchmarks.report.intervals import runs_needed
    from benchmarks.studies.real_runs import default_paths, evidence

    real = evidence(default_paths())
    sd_real = {
        m: float(real.loc[real.method == m, "closest_point_error"].std(ddof=1))
        for m in ("nominal", "df-gp")
    }
    rows = []
    for name, what in COUNTERFACTUALS.items():
        folder = out / name
        if not finished_runs(folder):
            continue
        res = load_results(folder)
        wide = res.pivot(index="seed", columns="method", values="trajectory_error")
        both = wide[["no-gp", "df-gp"]].dropna()
        d = (both["df-gp"] - both["no-gp"]).to_numpy()
        iv = paired_intervals(d)
        effect = float(d.mean())

        def needed(sd_a: float, sd_b: float, effect: float = effect) -> str:
            try:
                n_a, n_b = runs_needed(effect, sd_a, sd_b)
            except ValueError:
                return "> 100000"
            return f"{n_a} + {n_b}"

        rows.append(
            {
                "pipeline": name,
                "what": what,
                "seeds": len(d),
                "no_gp": float(both["no-gp"].mean()),
                "df_gp": float(both["df-gp"].mean()),
                "diff": effect,
                "t_lo": iv["t"][0],
                "t_hi": iv["t"][1],
                "perm_lo": iv["permutation"][0],
                "perm_hi": iv["permutation"][1],
                "runs_replica_sd": needed(both["no-gp"].std(ddof=1), both["df-gp"].std(ddof=1)),
                "runs_real_sd": needed(sd_real["nominal"], sd_real["df-gp"]),
            }
        )
    return pd.DataFrame(rows)


def _counterfactual_md(table: pd.DataFrame) -> list[str]:
    if table.empty:
        return []
    lines = [
        "## DF-GP in the pool, by pipeline: the counterfactual and the runs it needs",
        "",
        "DF-GP minus no-gp (closest-point error, m), paired over the seeds; the runs per arm "
        "(nominal + DF-GP) a real test needs to detect that difference with a two-sided Welch "
        "test at alpha 0.05 and 80 % power (`auv-bench power`), with the replica's standard "
        "deviations over seeds and with the real runs' (nominal 4 runs, DF-GP 11).",
        "",
        "| pipeline | no-gp [m] | df-gp [m] | df-gp - no-gp [m] | paired t | permutation | "
        "runs per arm (replica sd) | runs per arm (real sd) |",
        "|---|---:|---:|---:|---|---|---:|---:|",
    ]
    for r in table.itertuples():
        lines.append(
            f"| {r.what} | {r.no_gp:.4f} | {r.df_gp:.4f} | {r.diff:+.4f} | "
            f"{_iv(r.t_lo, r.t_hi)} | {_iv(r.perm_lo, r.perm_hi)} | {r.runs_replica_sd} | "
            f"{r.runs_real_sd} |"
        )
    return [*lines, ""]


def _iv(lo: float, hi: float) -> str:
    return "-" if math.isnan(lo) else f"[{lo:+.4f}, {hi:+.4f}]"


def _markdown(table: pd.DataFrame, command: str, extra: list[str] | None = None) -> str:
    lines = [
        "# The flown pipeline, fault by fault (post hoc)",
        "",
        "**Post hoc**: every variant is built on `pool-replica-flown`, which was made after "
        "the real learner runs had been read; values from the authors' code and the nominal "
        "runs only.",
        "",
        "Bases: **replica** = `pool-replica` (our pipeline: MPC N = 100 x 0.05 s at 20 Hz); "
        "**flown** = `pool-replica-flown` (the real vehicle's pipeline at mobula_ros1@84ccf52, "
        "DF-GP's sway input fed the surge estimate). Closest-point error: mean x-y distance "
        "to the reference circle (m, world frame), mean over seeds. *Δ vs base*: paired over "
        "the seeds both ran, with the paired-t, the exact sign-flip permutation and the "
        "Welch (unpaired) 95 % intervals.",
        "",
        "| variant | method | closest-point error [m] | Δ vs base [m] | paired t | "
        "permutation | Welch | ended early |",
        "|---|---|---:|---:|---|---|---|---:|",
    ]
    for r in table.itertuples():
        diff = getattr(r, "diff_vs_base", math.nan)
        has = isinstance(diff, float) and not math.isnan(diff)
        lines.append(
            f"| {r.variant} | {r.method} | {r.trajectory_error:.4f} | "
            f"{f'{diff:+.4f}' if has else '-'} | "
            f"{_iv(r.t_lo, r.t_hi) if has else '-'} | "
            f"{_iv(r.perm_lo, r.perm_hi) if has else '-'} | "
            f"{_iv(r.welch_lo, r.welch_hi) if has else '-'} | {r.ended_early} of {r.seeds} |"
        )
    lines += ["", *(extra or []), report_line(command)]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class FlownAblationOptions(Options):
    """``auv-bench study flown-ablation``'s options."""

    out: Path = option(Path("runs/flown-ablation"), help="the study's folder")
    seeds: int = option(10, type=positive_int, help="seeds per variant")
    jobs: int = option(1, type=positive_int, help="sweep workers")
    force: bool = option(False, help="replace runs of other settings")
    table_only: bool = option(False, help="rebuild the table only")


def run(options: FlownAblationOptions) -> int:
    """Sweep the variants (unless ``--table-only``) and write the ablation table."""
    if not options.table_only:
        sweep(options.out, seeds=options.seeds, jobs=options.jobs, force=options.force)
    words = options.command
    ablation_table(options.out, words)
    print((options.out / "ablation.md").read_text())
    return 0


main = command_line(FlownAblationOptions, run, "auv-bench study flown-ablation", __doc__)
