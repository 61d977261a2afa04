"""Parameter grids: one scenario swept over a Cartesian product of settings.

A grid maps dotted keys of the scenario file to lists of values -- in the file's ``[grid]``
table or on the command line::

    [grid]
    "env.sensors" = ["ideal", "bluerov2"]
    "method.df-gp.lambdas" = [[1.0, 0.9], [1.0, 0.8, 0.6]]

    auv-bench run paper-sim --grid "env.sensors=[ideal,bluerov2];method.df-gp.lambdas=[[1.0,0.9]]"

Keys: ``env.<key>`` (any ``[env]`` key; deeper parts index into tables, e.g.
``env.disturbance_kwargs.max_force``), ``controller.params`` and ``method.<name>.<option>``
(an option of that method's builder, ``[method.<name>]``). Each combination is a *variant*:
a complete scenario file (``DIR/<variant>/scenario.toml``, its own content hash, validated on
load like any scenario) swept into its own folder ``DIR/<variant>/``; ``DIR/grid.json`` lists
the variants and their values, and ``auv-bench table DIR`` builds each variant's table and
one table across them (``DIR/table.csv``, ``DIR/table.md``).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from benchmarks.harness.errors import UsageError
from benchmarks.harness.scenarios import Scenario, ScenarioError, load_scenario_text
from benchmarks.harness.store import finished_runs

__all__ = [
    "GRID_FILE",
    "Variant",
    "expand",
    "grid_table",
    "parse_grid",
    "set_key",
    "variant_text",
    "write_variants",
]

GRID_FILE = "grid.json"
#: Longest variant folder name (file systems allow 255 bytes; room for the scenario name).
_MAX_NAME = 120


@dataclass(frozen=True)
class Variant:
    """One point of a grid: its folder name, the values it sets and its scenario."""

    name: str
    values: dict[str, Any]
    scenario: Scenario


def _split_top_level(text: str, sep: str) -> list[str]:
    """``text`` split at ``sep`` outside brackets and quotes."""
    parts, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == sep and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return [p.strip() for p in parts if p.strip()]


def _value(text: str) -> Any:
    """A TOML value, or a bare word as a string (``ideal``), lists of either."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        pass
    if text.startswith("[") and text.endswith("]"):
        return [_value(item) for item in _split_top_level(text[1:-1], ",")]
    if re.fullmatch(r"[A-Za-z0-9_.+-]+", text):
        return text
    raise ScenarioError(f"--grid: cannot read the value {text!r}")


def parse_grid(text: str) -> dict[str, list]:
    """``"KEY=[V, ...];KEY=[...]"`` (values TOML or bare words) -> ``{KEY: [V, ...]}``."""
    grid = {}
    for item in _split_top_level(text, ";"):
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise ScenarioError(f"--grid: {item!r} must be KEY=[VALUE, ...]")
        values = _value(text.strip())
        if not isinstance(values, list):
            raise ScenarioError(f"--grid: the values of {key!r} must be a list [a, b, ...]")
        if len({repr(v) for v in values}) != len(values):
            raise ScenarioError(f"--grid: {key!r} lists a value twice: {values!r}")
        grid[key] = values
    return grid


def _label(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list | tuple):
        return "_".join(_label(v) for v in value)
    if isinstance(value, dict):
        return "_".join(f"{k}{_label(v)}" for k, v in value.items())
    return re.sub(r"[^A-Za-z0-9_-]+", "_", str(value).replace(".", "p")).strip("_") or "x"


def set_key(data: dict, key: str, value: Any) -> None:
    """Set the dotted ``key`` in the scenario document ``data`` (tables made as needed)."""
    parts = key.split(".")
    table = data
    for part in parts[:-1]:
        table = table.setdefault(part, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"grid key {key!r}: {part!r} is not a table in the scenario")
    table[parts[-1]] = value


def variant_text(
    source: Path, name: str, description: str, keys: Mapping[str, Any], drop: Iterable[str] = ()
) -> str:
    """The TOML text of a study's variant of the scenario file ``source``: its ``name`` and
    ``description`` replaced, the top-level tables ``drop`` removed, then each dotted key of
    ``keys`` set in order (:func:`set_key`). Ablations and factorial designs write their
    variants with it (``benchmarks.harness.sweep.sweep_variants`` sweeps them)."""
    import tomli_w

    data = tomllib.loads(Path(source).read_text())
    data["name"] = name
    data["description"] = description
    for table in drop:
        data.pop(table, None)
    for key, value in keys.items():
        set_key(data, key, value)
    return tomli_w.dumps(data)


def expand(base: Scenario, grid: dict[str, list] | None = None) -> list[tuple[str, dict, str]]:
    """The variants of ``base`` over ``grid`` (default: its ``[grid]`` table; a ``--grid``
    replaces it): ``(name, values, TOML text)`` per combination, in the grid's order."""
    grid = base.grid if grid is None else grid
    if not grid:
        return []
    document = tomllib.loads(Path(base.source).read_text())
    document.pop("grid", None)
    import tomli_w

    out: list[tuple[str, dict, str]] = []
    names: set[str] = set()
    for combination in itertools.product(*grid.values()):
        values = dict(zip(grid, combination, strict=True))
        data = copy.deepcopy(document)
        for key, value in values.items():
            set_key(data, key, value)
        name = "__".join(f"{key.split('.')[-1]}-{_label(v)}" for key, v in values.items())
        if len(name) > _MAX_NAME:  # a folder name: keep it within file-system limits
            digest = hashlib.sha256(name.encode()).hexdigest()[:12]
            name = f"{name[: _MAX_NAME - 14]}__{digest}"
        if name in names:  # two values with one label (e.g. 0.1 and "0p1")
            name = f"{name}__{len(names)}"
        names.add(name)
        data["name"] = f"{base.name}.{name}"
        out.append((name, values, tomli_w.dumps(data)))
    return out


def write_variants(
    base: Scenario, out: Path, grid: dict[str, list] | None = None, force: bool = False
) -> list[Variant]:
    """Write every variant's scenario file under ``out`` and load it (so that a bad variant
    fails before anything runs, naming its file); ``out/grid.json`` lists them.

    Every variant is validated, and every folder checked, before any file is written: a
    variant folder whose ``scenario.toml`` is another version is refused (``force``:
    replaced; its runs of the old version are then removed by the sweep), so a refused
    command leaves the folder's label on the numbers it holds."""
    from benchmarks.harness.errors import SweepError
    from benchmarks.harness.outputs import write_atomic

    planned = []
    for name, values, text in expand(base, grid):
        path = out / name / "scenario.toml"
        try:
            scenario = load_scenario_text(text.encode(), str(path))
        except ScenarioError as exc:
            raise ScenarioError(f"grid variant {name} ({values}): {exc}") from None
        previous = path.read_text() if path.is_file() else None
        if previous is not None and previous != text and not force:
            raise SweepError(
                f"{path} is another version of variant {name}; use --force to replace it "
                "and its runs, or another --out"
            )
        planned.append((name, values, text, path, previous, scenario))
    variants = []
    for name, values, text, path, previous, scenario in planned:
        if previous != text:
            write_atomic(path, text)
        variants.append(Variant(name, values, scenario))
    index = {
        "scenario": base.name,
        "grid": grid if grid is not None else base.grid,
        "variants": {v.name: v.values for v in variants},
    }
    write_atomic(out / GRID_FILE, json.dumps(index, indent=1) + "\n")
    return variants


def grid_table(out: Path, command: str) -> pd.DataFrame:
    """Each variant's table (``build_table``) and one across them: ``out/table.csv`` (every
    column, plus ``variant`` and one per grid key) and ``out/table.md`` (the main ones)."""
    from benchmarks.harness.outputs import write_atomic
    from benchmarks.harness.provenance import table_provenance
    from benchmarks.report.tables import build_table

    try:
        index = json.loads((out / GRID_FILE).read_text())
        variants = index["variants"]
        if not isinstance(variants, dict) or not isinstance(index.get("scenario"), str):
            raise TypeError
    except (OSError, ValueError, KeyError, TypeError):
        raise UsageError(
            f"{out / GRID_FILE}: not a grid index (needs 'scenario' and a 'variants' table); "
            "rerun the grid to rewrite it"
        ) from None
    frames = []
    for name, values in index["variants"].items():
        folder = out / name
        if not finished_runs(folder):
            continue  # not run yet
        table = build_table(folder, command=command)
        for i, (key, value) in enumerate(values.items()):
            table.insert(i, key, json.dumps(value))
        table.insert(0, "variant", name)
        frames.append(table)
    if not frames:
        raise FileNotFoundError(f"{out}: no variant has finished runs yet")
    table = pd.concat(frames, ignore_index=True)
    built = table_provenance(command)
    csv = table.assign(**{f"built_{k}": v for k, v in built.items()})
    write_atomic(out / "table.csv", csv.to_csv(index=False, float_format="%.6g"))
    keys = list(index["variants"][frames[0].variant.iloc[0]])
    header = [*keys, "method", "trajectory error [m]", "prediction error [m/s²]"]
    header += ["Δ traj. vs no-gp [m]", "runs ended early"]
    lines = [
        f"# {index['scenario']}: grid over {', '.join(keys)}",
        "",
        "Mean ± 95% confidence interval over seeds, per variant (its own table: "
        "`<variant>/table.md`).",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(keys) + "---|---:|---:|---:|---:|",
    ]
    for r in table.to_dict("records"):
        diff = r["traj_diff_vs_no_gp"]
        cells = [
            *(str(r[key]) for key in keys),
            str(r["method"]),
            f"{r['trajectory_error']:.4g} ± {r['trajectory_error_ci95']:.2g}",
            "-" if pd.isna(r["prediction_error"]) else f"{r['prediction_error']:.4g}",
            "-" if pd.isna(diff) else f"{diff:.4g} ± {r['traj_diff_vs_no_gp_ci95']:.2g}",
            f"{r['terminated']} of {r['seeds']}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"Built by `{built['command']}` on commit {built['commit']}, {built['date']}."]
    write_atomic(out / "table.md", "\n".join(lines) + "\n")
    return table
