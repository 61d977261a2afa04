"""Main effects and two-way interactions of the authors' load-bearing switches (issue #36).

    auv-bench authors-ablation --factorial [--out runs/authors-factorial] [--seeds 3]

The one-at-a-time ablation (:mod:`benchmarks.studies.authors_ablation`) screens inert from
load-bearing switches, but its effects change sign with the base (``measured-delta`` costs
0.10 m added to ours and nothing removed from the authors'): the switches interact, and a
"share of the gap" cannot attribute them. This study estimates the effects properly, by a
two-level fractional factorial design around the authors' pipeline (``paper-sim-authors``).

Factors (:data:`FACTORS`): the switches whose one-at-a-time effect on the DF-GP or a
fixed-lambda row exceeds 0.005 m in either direction (``results/authors-ablation/
ablation.csv``), plus the control rate (50 vs 20 Hz, the ``-50hz`` variants). The other
switches (``features``, ``gp-data``, ``zero-z``, ``zero-ref-velocity``) stay on as in the
authors' pipeline. The design is the half fraction ``2^(6-1)`` with generator
``F = ABCDE`` (defining relation ``I = ABCDEF``, resolution VI): 32 configurations; every
main effect is aliased only with a five-factor interaction and every two-factor interaction
with a four-factor one, so both are estimable if interactions of four or more factors are
negligible (an assumption, stated in the table).

Per configuration the rows :data:`METHODS`, each seed drawing the same noise and start in
every configuration. Responses: each row's trajectory error (m) and the paired difference
``df-gp - lambda`` (per seed; negative: DF-GP better). An effect is ``mean(y | +) - mean(y |
-)`` over the 16 + 16 configurations with the factor (or the product of two factors) on /
off; its 95 % interval is Student-t with the within-configuration (seed-to-seed) variance
pooled over configurations, ``2 s / sqrt(N)`` for N observations (conservative: the seeds are
paired across configurations, which this ignores).
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from benchmarks.harness.grids import variant_text
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import report_line
from benchmarks.harness.scenarios import SCENARIO_DIR
from benchmarks.harness.sweep import sweep_variants
from benchmarks.report.tables import variant_results

__all__ = ["FACTORS", "METHODS", "design", "effects", "factorial_table", "run_factorial"]

#: The load-bearing factors -- five switches and the control rate (``"50hz"`` is the authors' 0.02 s
#: control period on, our 0.05 s off). The sixth column is the generator F = ABCDE.
FACTORS = ("unit-mismatch", "measured-delta", "gp-rate", "hover-cost", "mpc-horizon", "50hz")
#: The rows each configuration runs -- DF-GP and the best and worst fixed lambda of the authors'
#: pipeline (results/authors-ablation).
METHODS = ("df-gp", "lambda-1.0", "lambda-0.6")
_PERIOD = {True: 0.02, False: 0.05}


def design() -> pd.DataFrame:
    """The 32 configurations (one row each, a column of +-1 per factor) of ``2^(6-1)``,
    ``F = ABCDE``, in standard order; ``name`` is the folder (``f`` + the signs as 1/0)."""
    rows = []
    for levels in itertools.product((-1, 1), repeat=len(FACTORS) - 1):
        full = (*levels[::-1], int(np.prod(levels)))  # standard order: A changes fastest
        rows.append(dict(zip(FACTORS, full, strict=True)))
    frame = pd.DataFrame(rows)
    frame.insert(
        0,
        "name",
        ["f" + "".join("1" if v > 0 else "0" for v in r) for r in frame[list(FACTORS)].to_numpy()],
    )
    return frame


def _scenario_text(config: pd.Series, seeds: int) -> str:
    off = [f for f in FACTORS[:-1] if config[f] < 0]
    fast = bool(config["50hz"] > 0)
    return variant_text(
        SCENARIO_DIR / "paper-sim-authors.toml",
        f"authors-factorial.{config['name']}",
        "paper-sim-authors" + "".join(f" - {f}" for f in off) + ("" if fast else " at 20 Hz"),
        {
            "run.methods": list(METHODS),
            "run.seeds": seeds,
            "controller.authors": ["all", *(f"-{f}" for f in off)],
            "env.control_period": _PERIOD[fast],
        },
    )


def run_factorial(out: Path, seeds: int = 3, jobs: int = 1, force: bool = False) -> None:
    """Write each configuration's scenario and sweep the missing runs (resumable)."""
    texts = ((c["name"], _scenario_text(c, seeds)) for _, c in design().iterrows())
    sweep_variants(out, texts, jobs=jobs, force=force)


def _contrasts() -> list[tuple[str, tuple[str, ...]]]:
    mains: list[tuple[str, tuple[str, ...]]] = [(f, (f,)) for f in FACTORS]
    pairs: list[tuple[str, tuple[str, ...]]] = [
        (f"{a} x {b}", (a, b)) for a, b in itertools.combinations(FACTORS, 2)
    ]
    return mains + pairs


def effects(frame: pd.DataFrame, response: str) -> pd.DataFrame:
    """Every main effect and two-way interaction of ``response`` in ``frame`` (one row per
    configuration and seed, with the factor columns +-1), with 95 % intervals (module
    docstring). Rows whose response is NaN (a run that ended early) are left out."""
    data = frame.dropna(subset=[response])
    y = data[response].to_numpy(dtype=float)
    groups = data.groupby("name")[response]
    dof = int((groups.count() - 1).clip(lower=0).sum())
    within = float(((data[response] - groups.transform("mean")) ** 2).sum())
    s = math.sqrt(within / dof) if dof else math.nan
    t = stats.t.ppf(0.975, dof) if dof else math.nan
    rows = []
    for label, factors in _contrasts():
        sign = np.prod(data[list(factors)].to_numpy(dtype=float), axis=1)
        effect = float(y[sign > 0].mean() - y[sign < 0].mean())
        half = float(t * 2.0 * s / math.sqrt(y.size)) if dof else math.nan
        rows.append(
            {
                "response": response,
                "term": label,
                "order": len(factors),
                "effect": effect,
                "ci95": half,
                "significant": bool(abs(effect) > half) if dof else False,
            }
        )
    return pd.DataFrame(rows)


def _responses(out: Path) -> pd.DataFrame:
    configs = design().set_index("name")
    results = variant_results(out, configs.index, ())
    rows = []
    for name, frame in results.items():
        wide = frame.pivot_table(index="seed", columns="method", values="trajectory_error")
        ended = frame.groupby("method").terminated.sum()
        early = frame.groupby("seed").terminated.mean()
        for seed, r in wide.iterrows():
            row = {"name": name, "seed": int(seed), **configs.loc[name].to_dict()}
            for m in METHODS:
                row[m] = float(r.get(m, math.nan))
            for lam in METHODS[1:]:
                row[f"df-gp - {lam}"] = row["df-gp"] - row[lam]
            row["ended_early"] = int(ended.sum())
            row["ended early (share of rows)"] = float(early.loc[seed])
            rows.append(row)
    return pd.DataFrame(rows)


def factorial_table(out: Path, command: str) -> pd.DataFrame:
    """``OUT/factorial.csv`` / ``.md`` from the configurations that ran (all 32 are needed
    for the contrasts to be orthogonal: fewer raise)."""
    data = _responses(out)
    if data.name.nunique() != len(design()):
        raise FileNotFoundError(
            f"{out}: {data.name.nunique()} of {len(design())} configurations have run"
        )
    names = [*METHODS, *(f"df-gp - {lam}" for lam in METHODS[1:]), "ended early (share of rows)"]
    table = pd.concat([effects(data, r) for r in names], ignore_index=True)
    write_atomic(out / "factorial.csv", table.to_csv(index=False, float_format="%.6g"))
    write_atomic(out / "factorial.md", _markdown(table, data, command))
    return table


def _markdown(table: pd.DataFrame, data: pd.DataFrame, command: str) -> str:
    seeds = data.groupby("name").seed.nunique()
    lines = [
        "# The authors' load-bearing switches: main effects and two-way interactions",
        "",
        f"Half fraction 2^(6-1) (F = ABCDE, resolution VI) around `paper-sim-authors`: "
        f"{len(seeds)} configurations x {int(seeds.min())}-{int(seeds.max())} seeds, rows "
        f"{', '.join(METHODS)}. Factors: {', '.join(FACTORS)} ('50hz': the 0.02 s control "
        "period against 0.05 s); the other switches on. Effect = mean(+) - mean(-) of the "
        "trajectory error (m) over the whole run; 95 % Student-t interval from the pooled "
        "seed-to-seed variance. Main effects are aliased with five-factor and two-way "
        "interactions with four-factor interactions (assumed negligible). For `df-gp - "
        "lambda` a negative value favours DF-GP. Runs ended early: "
        f"{int(data.groupby('name').ended_early.first().sum())} of {3 * len(data)}; a run "
        "that ends early is scored on its shortened path, so where runs diverge the "
        "trajectory effects mix tracking and divergence: the last column's response is the "
        "share of the three rows that ended early per configuration and seed.",
        "",
        "## Mean response over the design",
        "",
        "| response | mean [m] | at the authors' pipeline (all +) [m] |",
        "|---|---:|---:|",
    ]
    everything = data[(data[list(FACTORS)] > 0).all(axis=1)]
    for r in table.response.unique():
        lines.append(f"| {r} | {data[r].mean():.4f} | {everything[r].mean():.4f} |")
    lines += [
        "",
        "## Effects",
        "",
        "| term | " + " | ".join(table.response.unique()) + " |",
        "|---|" + "---:|" * table.response.nunique(),
    ]
    for term in table.term.unique():
        cells = []
        for r in table.response.unique():
            e = table[(table.term == term) & (table.response == r)].iloc[0]
            text = f"{e.effect:+.4f} ± {e.ci95:.4f}"
            cells.append(f"**{text}**" if e.significant else text)
        lines.append(f"| {term} | " + " | ".join(cells) + " |")
    lines += ["", "Bold: the interval excludes 0.", "", report_line(command)]
    return "\n".join(lines) + "\n"
