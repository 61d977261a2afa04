"""What the GP fed the MPC, per axis: the logged prediction against the measured disturbance.

A recording's GP columns (26: ``/gp_disturb_reg/mu/y``, the sway prediction; 27: ``mu/x``,
surge; :mod:`benchmarks.studies.pool_recording`) are what the MPC received as its sway and
surge disturbance. Whether each one estimates *its own* axis is a property of the log
alone: regress the prediction of axis ``a`` on the measured disturbance of both axes (body
frame, N; both logged as ``/ 13.4 kg`` and multiplied back, so the gains are unitless and
the mass cancels),

    ``mu_a(k) = c + g_own Delta_a(k) + g_other Delta_other(k) + e(k)``,

over the rows where the GP is in the loop (a prediction column non-zero). A GP wired to its
axis has ``g_own`` near 1 and ``g_other`` near 0. The **verdict**, by a rule fixed before
any recording was scored against it (half the unit gain on each side):

- ``own``: ``|g_own| >= 0.5`` and ``|g_other| < 0.5``;
- ``crossed``: ``|g_other| >= 0.5`` and ``|g_own| < 0.5`` -- the channel carries the other
  axis' estimate;
- ``unclear``: anything else.

Beside the gains: the correlation of the prediction with each measured axis, the
correlation of the two prediction columns, and the RMSE (N) of the prediction at row ``k``
against the measured disturbance at row ``k + 1`` (one row = 0.1 s later), on its own axis
and on the other. The measured surge and sway disturbances of the circle runs are
correlated only weakly (r 0.15-0.5), so the two gains are separable.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks.harness.outputs import save_figure_atomic
from benchmarks.studies.pool_recording import Recording, load_recording, method_of

__all__ = [
    "AXES",
    "CROSSED_GAIN",
    "channel_rows",
    "channel_stats",
    "channels",
    "channels_md",
    "plot_channels",
    "replica_channels",
    "verdict",
]

AXES = ("surge", "sway")
#: The gain (unitless) on an axis' measured disturbance above which a prediction carries it.
CROSSED_GAIN = 0.5


def verdict(gain_own: float, gain_other: float) -> str:
    """``own``, ``crossed`` or ``unclear`` (module docstring)."""
    own, other = abs(gain_own) >= CROSSED_GAIN, abs(gain_other) >= CROSSED_GAIN
    if own and not other:
        return "own"
    if other and not own:
        return "crossed"
    return "unclear"


def _corr(x: np.ndarray, y: np.ndarray) -> float:
    if np.std(x) == 0 or np.std(y) == 0:
        return float("nan")
    return float(np.corrcoef(x, y)[0, 1])


def channel_rows(recording: Recording) -> list[dict]:
    """One row per axis (surge, sway) of a recording with a GP in the loop (none for a
    nominal run): gains, intercept (N), correlations, next-sample RMSE (N), verdict."""
    return channel_stats(
        recording.name, method_of(recording), recording.gp_mean_body, recording.delta_body
    )


def channel_stats(run: str, method: str, pred: np.ndarray, meas: np.ndarray) -> list[dict]:
    """:func:`channel_rows` of a prediction and a measured disturbance (n, 2) each (N, body
    frame, surge and sway), one row per 0.1 s."""
    active = np.any(pred != 0.0, axis=1)
    if active.sum() < 10:
        return []
    p, d = pred[active], meas[active]
    design = np.column_stack([np.ones(len(d)), d])
    # one step ahead: prediction at row k against the measurement at row k + 1
    nxt = active[:-1] & active[1:]
    p_now, d_next = pred[:-1][nxt], meas[1:][nxt]
    rows = []
    for a, axis in enumerate(AXES):
        o = 1 - a
        coef = np.linalg.lstsq(design, p[:, a], rcond=None)[0]
        g_own, g_other = float(coef[1 + a]), float(coef[1 + o])
        rows.append(
            {
                "run": run,
                "method": method,
                "axis": axis,
                "rows": int(active.sum()),
                "gain_own": g_own,
                "gain_other": g_other,
                "intercept_N": float(coef[0]),
                "r_own": _corr(p[:, a], d[:, a]),
                "r_other": _corr(p[:, a], d[:, o]),
                "r_predictions": _corr(p[:, 0], p[:, 1]),
                "rmse_next_own_N": float(np.sqrt(np.mean((p_now[:, a] - d_next[:, a]) ** 2))),
                "rmse_next_other_N": float(np.sqrt(np.mean((p_now[:, a] - d_next[:, o]) ** 2))),
                "verdict": verdict(g_own, g_other),
            }
        )
    return rows


def replica_channels(sweep: Path) -> pd.DataFrame:
    """:func:`channel_stats` of every learner run of a sweep with step logs: the prediction
    the MPC's inputs received (``delta_pred_*``, the :meth:`MPCController.wired` estimate)
    against the measured disturbance rebuilt from the sensors
    (:func:`benchmarks.studies.replay.from_steps`: without the controller's own
    ``imu-offsets`` and ``flown-noise``), both sampled every 0.1 s as the recorder did."""
    from auv_gym.params import get_params
    from benchmarks.harness.scenarios import load_scenario
    from benchmarks.studies.pool_recording import RECDATA_DT
    from benchmarks.studies.replay import from_steps

    scenario = load_scenario(Path(sweep) / "scenario.toml")
    dt = float(scenario.env.get("control_period", 0.05))
    params = get_params(scenario.controller_params or scenario.env.get("params", "table_i"))
    every = max(1, round(RECDATA_DT / dt))
    from benchmarks.harness.store import finished_runs, read_steps

    rows = []
    for run in finished_runs(Path(sweep)):
        if not (run.folder / "steps.csv.gz").is_file():
            continue  # step logs are not committed
        steps = read_steps(run.folder)
        pred = steps[["delta_pred_x", "delta_pred_y"]].to_numpy()
        if not np.any(pred):
            continue  # no estimator
        # row k of the replay is the measurement the controller acted on at step k
        meas = from_steps(steps, params, dt)[["delta_x", "delta_y"]].to_numpy()
        name = f"{run.method}/seed{run.seed}"
        rows += channel_stats(name, run.method, pred[::every], meas[::every])
    return pd.DataFrame(rows)


def channels(paths: Sequence[Path]) -> pd.DataFrame:
    """:func:`channel_rows` of every recording with a GP in the loop."""
    rows = [row for path in paths for row in channel_rows(load_recording(path))]
    columns = ["run", "method", "axis", "rows", "gain_own", "gain_other", "verdict"]
    return pd.DataFrame(rows) if rows else pd.DataFrame(columns=columns)


def channels_md(table: pd.DataFrame) -> list[str]:
    """The per-axis section of the real-runs report (Markdown lines)."""
    if table.empty:
        return []
    lines = [
        "## What the GP fed the MPC, per axis",
        "",
        "The logged prediction of each axis (column 27 surge, 26 sway: the topics the MPC's "
        "surge and sway disturbance inputs read) regressed on the measured disturbance of "
        "both axes (body frame, N; gains unitless), over the rows with the GP in the loop. "
        f"Verdict: `own` if the gain on its own axis is >= {CROSSED_GAIN} and on the other "
        f"< {CROSSED_GAIN}, `crossed` if the reverse (rule: "
        "`benchmarks/studies/gp_channels.py`). RMSE: prediction at row k against the "
        "measurement at row k + 1 (0.1 s later), N.",
        "",
        "| run | method | axis | gain own | gain other | r own | r other | r(mu_x, mu_y) "
        "| RMSE next own [N] | RMSE next other [N] | verdict |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in table.itertuples():
        mark = f"**{r.verdict}**" if r.verdict != "own" else r.verdict
        lines.append(
            f"| {r.run} | {r.method} | {r.axis} | {r.gain_own:.2f} | {r.gain_other:.2f} | "
            f"{r.r_own:.2f} | {r.r_other:.2f} | {r.r_predictions:.3f} | "
            f"{r.rmse_next_own_N:.2f} | {r.rmse_next_other_N:.2f} | {mark} |"
        )
    lines.append("")
    for method, group in table.groupby("method", sort=False):
        for axis in AXES:
            g = group[group.axis == axis]
            if g.empty:
                continue
            counts = g.verdict.value_counts()
            lines.append(
                f"- {method}, {axis}: "
                + ", ".join(f"{counts.get(v, 0)} {v}" for v in ("own", "crossed", "unclear"))
                + f" of {len(g)} runs; gain own {g.gain_own.min():.2f}-{g.gain_own.max():.2f}, "
                f"gain other {g.gain_other.min():.2f}-{g.gain_other.max():.2f}."
            )
    return [*lines, ""]


def plot_channels(paths: Sequence[Path], table: pd.DataFrame, path: Path) -> None:
    """Left: gain on the other axis against gain on its own, per run and axis (a crossed
    channel sits top left). Right: the sway prediction of the first crossed run and of the
    first run wired to its own axis, with the measured surge and sway disturbance (N)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ts) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1, 1.6]})
    markers = {"surge": "o", "sway": "s"}
    colours = {"df-gp": "C3", "single-gp": "C2"}
    for (method, axis), g in table.groupby(["method", "axis"], sort=False):
        ax.plot(
            g.gain_own,
            g.gain_other,
            markers[axis],
            color=colours.get(method, "C0"),
            alpha=0.75,
            label=f"{method}, {axis}",
        )
    ax.axvline(CROSSED_GAIN, color="k", lw=0.6, ls=":")
    ax.axhline(CROSSED_GAIN, color="k", lw=0.6, ls=":")
    ax.set_xlabel("gain on its own axis' measured Delta")
    ax.set_ylabel("gain on the other axis' measured Delta")
    ax.set_xlim(-0.1, 1.2)
    ax.set_ylim(-0.1, 1.2)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    ax.set_title("Per run and axis (body frame)")
    by_name = {Path(p).stem: p for p in paths}
    sway = table[table.axis == "sway"]
    shown = [
        sway.loc[sway.verdict == v, "run"].iloc[0]
        for v in ("crossed", "own")
        if (sway.verdict == v).any()
    ]
    for i, run in enumerate(shown):
        rec = load_recording(by_name[run])
        offset = 40.0 * i  # N: the two runs stacked
        curves = (
            (rec.delta_body[:, 0], {"color": "C0", "lw": 0.8}, "measured surge"),
            (rec.delta_body[:, 1], {"color": "C1", "lw": 0.8}, "measured sway"),
            (rec.gp_mean_body[:, 1], {"color": "k", "ls": "--", "lw": 1.0}, "sway prediction"),
        )
        for values, style, label in curves:
            ts.plot(rec.time, values + offset, label=label if i == 0 else None, **style)
        ts.text(1.0, offset + 12.0, f"{run} ({method_of(rec)})", fontsize=8)
    ts.set_xlabel("time [s]")
    ts.set_ylabel("Delta, body frame [N] (runs offset by 40 N)")
    ts.legend(fontsize=7, loc="lower right")
    ts.grid(alpha=0.3)
    ts.set_title("Sway channel: crossed run (bottom) and own-axis run (top)")
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=110)
