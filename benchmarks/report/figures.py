"""Figures of a benchmark sweep: the paper's Figs. 3-8 plus DF-GP weights and computation time.

A sweep directory ``DIR`` holds ``DIR/runs/<method>/seed<k>/steps.csv.gz``, the per-step log
of :func:`benchmarks.harness.runner.run_episode` (one row per control step, ``time`` = end of the
step). :func:`make_figures` reads one seed per method (``seed``, default the smallest present)
and writes, into ``out_dir`` (default ``DIR/figures``), 150 dpi PNGs:

* ``fig3_predictions.png`` -- paper Fig. 3 ("GP predictions during the simulation run"): the
  true lumped disturbance on ``axis`` (``delta_<axis>`` divided by the total mass, m/s^2; for
  ``mz`` by the total inertia, rad/s^2) against time, with the prediction
  ``delta_pred_<axis>`` of every method that has one (all but ``ideal``/``no-gp``). The truth
  is drawn from the DF-GP run (else the first predicting run), as it depends slightly on the
  closed loop.
* ``fig4_prediction_error.png`` -- paper Fig. 4 ("GP predictions error ... for the GP with
  different forgetting factors"): ``|prediction - truth|`` (m/s^2) over time for
  ``lambda-1.0``, ``lambda-0.8``, ``lambda-0.6``, ``df-gp`` (and ``df-gp-qp``), smoothed by a
  centred moving average of ``smooth_s`` (1 s); the legend gives each raw mean error after
  ``mean_after`` (10 s, the D^1 window; the Table II column).
* ``fig5_trajectories.png`` -- paper Fig. 5 (simulated trajectory of DF-GP against the
  baselines); for a pool sweep it is paper Fig. 7: the x-y path of every method and the
  reference path, east on the horizontal and north on the vertical axis, equal aspect.
* ``fig6_tracking_error.png`` -- paper Fig. 6 (trajectory tracking error; for a pool sweep
  the tracking-error half of Figs. 7/8): ``position_error`` (m) over time, the legend giving
  each mean error (the Table II column).
* ``weights_eta.png`` -- not in the paper: the DF-GP weights ``extra_eta_<axis>_j`` of the
  GPs with forgetting factors 1.0, 0.8, 0.6 over time, stacked (they lie on the simplex), one
  panel per method that logs them (``df-gp``, ``df-gp-qp``).
* ``computation.png`` -- Table II's "Comp. [ms]" column as a figure: box plots (whiskers
  5-95 %, no fliers) of the estimator and MPC milliseconds per step, per method.

Prediction alignment: the runner writes the Delta the controller used for a step (computed in
``act`` at the step's start) and the disturbance measured over that same step (``info`` after
``env.step``) into the same row, so ``pred_shift=0`` compares ``delta_pred`` and ``delta`` of
the same row (the ``oracle``/``last-delta`` prediction of row k is then exactly ``delta`` of
row k-1: their one-step lag); this is the pairing of
:func:`benchmarks.harness.metrics.prediction_error` too. ``pred_shift=1`` compares row k with
row k+1 instead, for logs whose prediction is written one row before the step it is for.

A figure whose data is absent (no predicting method, no DF-GP weights, ...) is silently not
written; the paths written are returned. The pool figures (paper Figs. 7, 8) are fig5/fig6 of
the pool sweep. Figures are drawn through :class:`matplotlib.figure.Figure` (Agg canvas), so
the module neither needs a display nor changes the pyplot backend of the caller.

Command line: ``auv-bench plot DIR [--out OUT] [--seed K] [--axis x] [--pred-shift N]``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from benchmarks.harness.errors import UsageError
from controllers.registry import AXES, DFGP_LAMBDAS, METHODS

__all__ = ["FIGURE_FILES", "load_runs", "make_figures", "model_mass"]

#: Figure file names, in the order they are written.
FIGURE_FILES = (
    "fig3_predictions.png",
    "fig4_prediction_error.png",
    "fig5_trajectories.png",
    "fig6_tracking_error.png",
    "weights_eta.png",
    "computation.png",
)

#: Canonical method order: the registry's (:mod:`controllers.registry`); others follow, sorted.


def _label(name: str, recorded: Mapping[str, Any] | None = None) -> str:
    """The registry's label (read when drawing: methods registered later count too), else
    the label the runs recorded (a plugin registered in the sweep's process, not this one:
    a string from the summary, never code), else the name."""
    if name in METHODS:
        return METHODS[name].label
    label = (recorded or {}).get("label")
    return label if isinstance(label, str) and label else name


def _colour(name: str, recorded: Mapping[str, Any] | None = None) -> str | None:
    if name in METHODS:
        return METHODS[name].colour
    colour = (recorded or {}).get("colour")
    return colour if isinstance(colour, str) and _HEX.fullmatch(colour) else None


_HEX = re.compile(r"#[0-9a-fA-F]{6}")


# Further methods: colours far from the named ones (no second red, orange or blue).
_EXTRA_COLORS = ("#637939", "#7b4173", "#636363", "#e7ba52", "#843c39", "#5254a3")
_AXIS_NAMES = {"x": "surge x", "y": "sway y", "z": "heave z", "mz": "yaw"}
_DPI = 150
_ETA_COL = re.compile(r"^extra_eta_([a-z]+)_(\d+)$")  # DF-GP's weights (runner's namespace)
_BASE_COLS = frozenset(
    {"time", "x", "y", "ref_x", "ref_y", "position_error", "mpc_ms", "estimator_ms"}
)


# ------------------------------------------------------------------------------ data
def _order_key(name: str) -> tuple[int, str]:
    order = tuple(METHODS)
    return (order.index(name), "") if name in order else (len(order), name)


def load_runs(sweep_dir: Path, seed: int | None = None, axis: str = "x") -> dict[str, pd.DataFrame]:
    """One step log per method (``seed``, default the method's smallest seed), in canonical
    method order, with only the columns the figures need for ``axis``. Methods without that
    seed are left out; a log that is truncated, changed (its summary's checksum) or
    unreadable is a ValueError naming it."""
    runs_dir = Path(sweep_dir) / "runs"
    if not runs_dir.is_dir():
        return {}
    wanted = _BASE_COLS | {f"delta_{axis}", f"delta_model_{axis}", f"delta_pred_{axis}"}

    def usecol(c: str) -> bool:
        m = _ETA_COL.match(c)
        return c in wanted or (m is not None and m.group(1) == axis)

    from benchmarks.harness.store import finished_runs, read_steps

    # the checked store: finished runs (their summary names method and seed) with a log
    by_method: dict[str, dict[int, Path]] = {}
    runs_meta: dict[str, dict] = {}  # what the runs recorded of a plugin (label, colour)
    for run in finished_runs(Path(sweep_dir)):
        if (run.folder / "steps.csv.gz").is_file():
            by_method.setdefault(run.method, {})[run.seed] = run.folder
            plugin = run.summary.get("plugin")
            if isinstance(plugin, dict):
                runs_meta[run.method] = plugin
    logs = {}
    for method in sorted(by_method, key=_order_key):
        seeds = by_method[method]
        chosen = seed if seed is not None else min(seeds)
        if chosen not in seeds:
            continue
        df = read_steps(seeds[chosen], usecols=usecol)  # a damaged log is an error, not a gap
        if len(df) and "time" in df.columns:
            df = df.apply(pd.to_numeric, errors="coerce")
            df = df.sort_values("time", kind="stable").reset_index(drop=True)
            df.attrs["seed"] = chosen
            df.attrs["recorded"] = runs_meta.get(method, {})
            logs[method] = df
    return logs


def _col(df: pd.DataFrame, name: str) -> np.ndarray | None:
    """Column as float array, or None when absent or without a finite value."""
    if name not in df.columns:
        return None
    a = df[name].to_numpy(dtype=float)
    return a if np.isfinite(a).any() else None


def _prediction(
    df: pd.DataFrame, axis: str, scale: float, shift: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(time, prediction, truth)`` aligned and scaled to acceleration, or None when the
    method has no prediction (column absent, all NaN or all zero)."""
    # truth with respect to the controller's model (= delta_* unless the model is mismatched)
    truth_col = f"delta_model_{axis}" if f"delta_model_{axis}" in df else f"delta_{axis}"
    pred, truth = _col(df, f"delta_pred_{axis}"), _col(df, truth_col)
    if pred is None or truth is None or not np.any(np.abs(pred[np.isfinite(pred)]) > 0.0):
        return None
    t = df["time"].to_numpy(dtype=float)
    n = len(t) - abs(shift)
    if n <= 0:
        return None
    if shift >= 0:  # prediction of row k vs truth of row k + shift
        return t[shift:], pred[:n] / scale, truth[shift:] / scale
    return t[:n], pred[-shift:] / scale, truth[:n] / scale


def _moving_average(t: np.ndarray, a: np.ndarray, window_s: float) -> np.ndarray:
    dt = float(np.nanmedian(np.diff(t))) if len(t) > 1 else 0.0
    n = max(1, round(window_s / dt)) if dt > 0 and math.isfinite(dt) else 1
    if n == 1:
        return a
    return pd.Series(a).rolling(n, center=True, min_periods=1).mean().to_numpy()


# ------------------------------------------------------------------------------ drawing
class _Style:
    """Consistent label / colour / line style of a method across figures."""

    def __init__(self, names: Sequence[str], recorded: Mapping[str, Mapping] | None = None):
        extra = iter(_EXTRA_COLORS * (1 + len(names) // len(_EXTRA_COLORS)))
        self.recorded = dict(recorded or {})
        self.colors = {n: _colour(n, self.recorded.get(n)) or next(extra) for n in names}

    def label(self, name: str) -> str:
        return _label(name, self.recorded.get(name))

    def __call__(self, name: str) -> dict:
        main = name.startswith("df-gp")
        return {
            "color": self.colors[name],
            "label": self.label(name),
            "lw": 1.8 if main else 1.0,
            "zorder": 3 if main else 2,
            "ls": "--" if name == "df-gp-qp" else ("-." if name == "ideal" else "-"),
        }


def _new_figure(
    width: float, height: float, nrows: int = 1, ncols: int = 1, **kw: Any
) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=(width, height), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False, **kw)).ravel()
    for ax in axes:
        ax.grid(True, alpha=0.35)
    return fig, axes


def _legend(ax: Axes, n: int) -> None:
    if n > 6:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    else:
        ax.legend(loc="best", fontsize=8)


def _save(fig: Figure, out_dir: Path, name: str, title: str, written: list[Path]) -> None:
    if title:
        fig.suptitle(title)
    path = out_dir / name
    fig.savefig(path, dpi=_DPI)
    written.append(path)


def _fig3(
    logs: Mapping[str, pd.DataFrame],
    style: _Style,
    axis: str,
    scale: float,
    unit: str,
    shift: int,
    out_dir: Path,
    title: str,
    written: list[Path],
) -> None:
    preds = {
        m: p for m, df in logs.items() if (p := _prediction(df, axis, scale, shift)) is not None
    }
    if not preds:
        return
    ref = "df-gp" if "df-gp" in preds else next(iter(preds))
    fig, (ax,) = _new_figure(10.0, 4.5)
    t, _, truth = preds[ref]
    ax.plot(
        t,
        truth,
        color="k",
        lw=2.2,
        alpha=0.55,
        zorder=1,
        label=f"true disturbance ({style.label(ref)} run)",
    )
    for m, (t, pred, _) in preds.items():
        st = style(m)
        if m in ("oracle", "last-delta"):
            st.update(lw=0.8, ls=":")
        ax.plot(t, pred, **st)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"disturbance {_AXIS_NAMES[axis]} [{unit}]")
    ax.set_title("Disturbance predictions")
    _legend(ax, len(preds) + 1)
    _save(fig, out_dir, FIGURE_FILES[0], title, written)


def _fig4(
    logs: Mapping[str, pd.DataFrame],
    style: _Style,
    axis: str,
    scale: float,
    unit: str,
    shift: int,
    smooth_s: float,
    mean_after: float,
    out_dir: Path,
    title: str,
    written: list[Path],
) -> None:
    fig, (ax,) = _new_figure(10.0, 4.5)
    n = 0
    for m in (name for name, spec in METHODS.items() if spec.group == "dfgp"):
        p = _prediction(logs[m], axis, scale, shift) if m in logs else None
        if p is None:
            continue
        t, pred, truth = p
        err = np.abs(pred - truth)
        late = err[t > mean_after]
        st = style(m)
        if np.isfinite(late).any():
            st["label"] += f" (mean {np.nanmean(late):.3g} {unit})"
        ax.plot(t, _moving_average(t, err, smooth_s), **st)
        n += 1
    if n == 0:
        return
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"|prediction − truth| {_AXIS_NAMES[axis]} [{unit}]")
    ax.set_title(f"Prediction error ({smooth_s:g} s moving average)")
    ax.set_ylim(bottom=0.0)
    _legend(ax, n)
    _save(fig, out_dir, FIGURE_FILES[1], title, written)


def _fig5(
    logs: Mapping[str, pd.DataFrame],
    style: _Style,
    out_dir: Path,
    title: str,
    written: list[Path],
) -> None:
    paths = {
        m: (df["x"].to_numpy(dtype=float), df["y"].to_numpy(dtype=float))
        for m, df in logs.items()
        if _col(df, "x") is not None and _col(df, "y") is not None
    }
    if not paths:
        return
    fig, (ax,) = _new_figure(8.5, 6.5)
    ref = next(
        (
            df
            for df in logs.values()
            if _col(df, "ref_x") is not None and _col(df, "ref_y") is not None
        ),
        None,
    )
    if ref is not None:
        rx, ry = ref["ref_x"].to_numpy(dtype=float), ref["ref_y"].to_numpy(dtype=float)
        ax.plot(ry, rx, color="k", ls="--", lw=1.6, zorder=4, label="reference")
    for m, (x, y) in paths.items():
        ax.plot(y, x, **style(m))
        ax.plot(y[:1], x[:1], "o", ms=3, color=style(m)["color"])
    ax.set_aspect("equal", adjustable="datalim")
    if ref is not None:  # keep the reference readable when a run diverges
        ok = np.isfinite(rx) & np.isfinite(ry)
        if ok.any():
            span = max(np.ptp(rx[ok]), np.ptp(ry[ok]), 0.5)
            lo_x, hi_x = rx[ok].min() - span, rx[ok].max() + span
            lo_y, hi_y = ry[ok].min() - span, ry[ok].max() + span
            x_all = np.concatenate([p[0] for p in paths.values()])
            y_all = np.concatenate([p[1] for p in paths.values()])
            if (
                np.nanmin(x_all) < lo_x
                or np.nanmax(x_all) > hi_x
                or np.nanmin(y_all) < lo_y
                or np.nanmax(y_all) > hi_y
            ):
                ax.set_xlim(max(lo_y, np.nanmin(y_all)), min(hi_y, np.nanmax(y_all)))
                ax.set_ylim(max(lo_x, np.nanmin(x_all)), min(hi_x, np.nanmax(x_all)))
    ax.set_xlabel("y east [m]")
    ax.set_ylabel("x north [m]")
    ax.set_title("Trajectories")
    _legend(ax, len(paths) + 1)
    _save(fig, out_dir, FIGURE_FILES[2], title, written)


def _fig6(
    logs: Mapping[str, pd.DataFrame],
    style: _Style,
    out_dir: Path,
    title: str,
    written: list[Path],
) -> None:
    errs = {
        m: (df["time"].to_numpy(dtype=float), e)
        for m, df in logs.items()
        if (e := _col(df, "position_error")) is not None
    }
    if not errs:
        return
    fig, (ax,) = _new_figure(10.0, 4.5)
    peaks = []
    for m, (t, e) in errs.items():
        st = style(m)
        st["label"] += f" (mean {np.nanmean(e):.3g} m)"
        ax.plot(t, e, **st)
        peaks.append(np.nanmax(e))
    typical = float(np.median(peaks))
    if max(peaks) > 10.0 * typical > 0.0:  # a diverged run: do not flatten the others
        ax.set_ylim(0.0, 1.05 * max(p for p in peaks if p <= 10.0 * typical))
    else:
        ax.set_ylim(bottom=0.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [m]")
    ax.set_title("Trajectory tracking error")
    _legend(ax, len(errs))
    _save(fig, out_dir, FIGURE_FILES[3], title, written)


def _weights(
    logs: Mapping[str, pd.DataFrame],
    style: _Style,
    axis: str,
    out_dir: Path,
    title: str,
    written: list[Path],
) -> None:
    panels = {}
    for m, df in logs.items():
        matches = [g for c in df.columns if (g := _ETA_COL.match(c)) and g.group(1) == axis]
        cols = [g.string for g in sorted(matches, key=lambda g: int(g.group(2)))]
        w = df[cols].to_numpy(dtype=float) if cols else None
        if w is not None and np.isfinite(w).any():
            panels[m] = (df["time"].to_numpy(dtype=float), cols, w)
    if not panels:
        return
    fig, axes = _new_figure(10.0, 2.6 * len(panels) + 0.6, len(panels), 1, sharex=True)
    for ax, (m, (t, cols, w)) in zip(axes, panels.items(), strict=True):
        lam = DFGP_LAMBDAS if len(cols) == len(DFGP_LAMBDAS) else None
        labels = [f"λ = {lam[j]:.1f}" if lam else f"GP {j}" for j in range(len(cols))]
        ax.stackplot(
            t,
            np.nan_to_num(w, nan=0.0).T,
            labels=labels,
            alpha=0.8,
            colors=("#1f77b4", "#ff7f0e", "#2ca02c", *_EXTRA_COLORS)[: len(cols)],
        )
        ax.set_ylim(0.0, 1.05)
        ax.set_ylabel("weight η [-]")
        ax.set_title(f"{style.label(m)} weights ({_AXIS_NAMES[axis]})")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    axes[-1].set_xlabel("time [s]")
    _save(fig, out_dir, FIGURE_FILES[4], title, written)


def _computation(
    logs: Mapping[str, pd.DataFrame],
    style: _Style,
    out_dir: Path,
    title: str,
    written: list[Path],
) -> None:
    data = {}
    for m, df in logs.items():
        cols = [_col(df, c) for c in ("estimator_ms", "mpc_ms")]
        if any(c is not None for c in cols):
            data[m] = [c[np.isfinite(c)] if c is not None else np.array([]) for c in cols]
    if not data:
        return
    names = list(data)
    fig, axes = _new_figure(max(6.0, 0.75 * len(names) + 2.0), 6.0, 2, 1, sharex=True)
    for ax, k, what in zip(axes, (0, 1), ("estimator", "MPC"), strict=True):
        pos = [i for i, m in enumerate(names) if len(data[m][k])]
        if pos:
            bp = ax.boxplot(
                [data[names[i]][k] for i in pos],
                positions=pos,
                widths=0.6,
                whis=(5, 95),
                showfliers=False,
                patch_artist=True,
            )
            for patch, i in zip(bp["boxes"], pos, strict=True):
                patch.set(facecolor=style(names[i])["color"], alpha=0.6)
            for med in bp["medians"]:
                med.set(color="k")
        ax.set_ylabel(f"{what} time [ms]")
        ax.set_ylim(bottom=0.0)
    axes[-1].set_xticks(range(len(names)), [style.label(m) for m in names], rotation=30, ha="right")
    axes[0].set_title("Computation time per control step (box 25-75 %, whiskers 5-95 %)")
    _save(fig, out_dir, FIGURE_FILES[5], title, written)


# ------------------------------------------------------------------------------ API
def model_mass(sweep_dir: Path) -> tuple[float, float, float, float]:
    """The controllers' model inertia ``(m_x, m_y, m_z, I_z)`` (kg, kg m^2: rigid body plus
    added mass) of a sweep, as its summaries record it (``model_mass_4dof``; the same divisor
    as the tables' prediction error). Sweeps made before it was recorded: the folder's
    ``scenario.toml`` (its ``[controller]`` params, else its plant's)."""
    from benchmarks.harness.store import finished_runs

    for run in finished_runs(Path(sweep_dir)):
        value = run.summary.get("model_mass_4dof")
        if value is not None:
            return _four(value)
    from auv_gym.params import get_params
    from benchmarks.harness.scenarios import load_scenario

    if not (Path(sweep_dir) / "scenario.toml").is_file():
        raise UsageError(
            f"{sweep_dir}: no summary records model_mass_4dof and there is no "
            "scenario.toml: pass mass=(m_x, m_y, m_z, I_z)"
        )
    scenario = load_scenario(Path(sweep_dir) / "scenario.toml")
    name = scenario.controller_params or scenario.env.get("params", "table_i")
    return _four(get_params(name).mass_4dof)


def _four(values: Iterable[Any]) -> tuple[float, float, float, float]:
    """``(m_x, m_y, m_z, I_z)`` as floats."""
    m_x, m_y, m_z, i_z = (float(v) for v in values)
    return m_x, m_y, m_z, i_z


def make_figures(
    sweep_dir: Path,
    out_dir: Path | None = None,
    *,
    seed: int | None = None,
    mass: tuple[float, float, float, float] | None = None,
    axis: str = "x",
    title: str = "",
    pred_shift: int = 0,
    smooth_s: float = 1.0,
    mean_after: float = 10.0,
) -> list[Path]:
    """Write the sweep's figures (see the module docstring) and return their paths.

    Args:
        sweep_dir: the sweep directory (holding ``runs/<method>/seed<k>/steps.csv.gz``).
        out_dir: where to write the PNGs (created); default ``sweep_dir/figures``.
        seed: the seed to plot; default the smallest seed present, per method.
        mass: total masses (kg, kg, kg, kg m^2) for x, y, z, mz: the disturbance is plotted
            as ``delta / mass`` (m/s^2, rad/s^2), as in the paper; default
            :func:`model_mass` of the sweep (what the tables divide by).
        axis: disturbance axis of Figs. 3, 4 and the weights: ``x``, ``y``, ``z`` or ``mz``.
        title: optional suptitle of every figure (e.g. the scenario).
        pred_shift: compare ``delta_pred`` of row k with ``delta`` of row ``k + pred_shift``
            (0 for :func:`benchmarks.harness.runner.run_episode` logs, see the module docstring).
        smooth_s: moving-average window of Fig. 4 (s).
        mean_after: Fig. 4's legend means use the steps after this time (s): the D^1
            training window (10 s), as the Table II prediction error.
    """
    if axis not in AXES:
        raise UsageError(f"axis must be one of {AXES}, got {axis!r}")
    sweep_dir = Path(sweep_dir)
    if mass is not None and (len(mass) != 4 or not all(math.isfinite(m) and m > 0 for m in mass)):
        raise UsageError(f"mass must be 4 positive numbers, got {mass!r}")
    logs = load_runs(sweep_dir, seed=seed, axis=axis)
    if not logs:
        return []
    if mass is None:
        mass = model_mass(sweep_dir)
    out_dir = Path(out_dir) if out_dir is not None else sweep_dir / "figures"
    out_dir.mkdir(parents=True, exist_ok=True)
    used = sorted({df.attrs.get("seed") for df in logs.values()} - {None})
    if used:
        title = (f"{title}, " if title else "") + (
            f"seed {used[0]}" if len(used) == 1 else f"seeds {', '.join(map(str, used))}"
        )
    scale = float(mass[AXES.index(axis)])
    unit = "rad/s²" if axis == "mz" else "m/s²"
    style = _Style(list(logs), {m: df.attrs.get("recorded", {}) for m, df in logs.items()})
    written: list[Path] = []
    _fig3(logs, style, axis, scale, unit, pred_shift, out_dir, title, written)
    _fig4(logs, style, axis, scale, unit, pred_shift, smooth_s, mean_after, out_dir, title, written)
    _fig5(logs, style, out_dir, title, written)
    _fig6(logs, style, out_dir, title, written)
    _weights(logs, style, axis, out_dir, title, written)
    _computation(logs, style, out_dir, title, written)
    return written
