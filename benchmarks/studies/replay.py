"""Replay of recorded logs through the disturbance estimators, offline.

    auv-bench replay LOG [--format recdata|csv] [--methods M ...] [--out DIR]

Every estimator of the registry (``gp-mpc``, ``fast-agp``, ``lambda-*``, ``df-gp``,
``df-gp-qp``, ``mhe-mpc``, ``last-delta``) is stepped through the log row by row exactly as
the MPC steps it online (:meth:`controllers.methods.MPCController.estimate`): at row k it
ingests the measurement (time, state, acceleration, the wrench applied over the interval that
ended then, the measured disturbance of eq. (9)) and predicts ``Delta`` for the next interval.
Each prediction is scored against the *next measured disturbance* (what a real log can offer)
and, where the log has one, against the *truth* over that interval; after the D^1 window
(t > 10 s, as the online metric).

Formats:

* ``recdata``: the authors' recorder, read by :mod:`benchmarks.studies.pool_recording` with the
  frame of every column: world-frame position, **body-frame** twist (u, v) and measured
  disturbance ``Delta`` on surge and sway (logged divided by m = 13.4 kg). It has **no
  force, no acceleration, no yaw rate, no heading**: the replay feeds a zero wrench (so the
  GPs' force feature is 0 and they learn from ``[Delta, velocity]``, both body-frame, as
  online; the MHE, whose model needs the thrust, attributes the thrust to the disturbance and
  is not comparable), zero accelerations (not used once ``Delta`` is given), ``r = 0`` and
  the heading fitted from the log (:func:`benchmarks.studies.pool_recording.estimate_heading`).
  Predictions and errors are body-frame, in the log's unit ``Delta / 13.4 kg`` (m/s^2).
* ``csv``: a header row and one row per measurement: ``time`` (s), measured state ``x, y, z,
  u, v, w, psi, r``, measured disturbance ``delta_x, delta_y`` (N); optional ``delta_z,
  delta_mz`` (N), accelerations ``udot, vdot, wdot, rdot``, the applied wrench ``X, Y, Z, Mz``
  (N, Nm; zero if absent), ``measured`` (0/1: rows without a measurement are only
  predicted from, as the first step online), and the truth ``truth_x ... truth_mz`` (N) over
  the interval that starts at the row. :func:`from_steps` writes it from a step log of
  :func:`benchmarks.harness.runner.run_episode`. Errors are divided by the axes' total inertia of
  ``--params`` (m/s^2, as Table II).

Bad input: a missing or non-numeric column gives one line naming the file, the line and the
column (exit 2 from the CLI).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from auv_gym.dynamics import STATE_NAMES
from auv_gym.params import VehicleParams, get_params
from benchmarks.harness.errors import UsageError
from benchmarks.harness.options import Options, option
from benchmarks.harness.outputs import save_figure_atomic, write_atomic
from benchmarks.studies.pool_recording import (
    DATA_DIR,
    RECDATA_DT,
    RECDATA_MASS,
    RecordingError,
    load_recording,
)
from controllers.estimators import NoDisturbance, measured_disturbance
from controllers.measurement import Measurement
from controllers.methods import make_method
from controllers.registry import AXES, METHODS

__all__ = [
    "ESTIMATOR_METHODS",
    "FORMATS",
    "POOL_RECORDING",
    "LogError",
    "ReplayLog",
    "ReplayOptions",
    "from_steps",
    "load_log",
    "replay",
    "run",
    "run_replay",
    "score",
]

FORMATS = ("recdata", "csv")
#: The authors' real nominal-MPC pool run the paper plots, shipped with the package.
POOL_RECORDING = DATA_DIR / "nominal" / "real_nogp1.txt"
#: The methods whose estimator learns from measurements (the registry's learners, then the
#: hold-last baseline): what a log can be replayed through.
ESTIMATOR_METHODS = (
    *(name for name, spec in METHODS.items() if spec.group in ("learner", "dfgp")),
    "last-delta",
)
_D1_RATE = 10.0  # Hz: the D^1 sampling rate of the online estimators (authors: ~9 Hz)
_AFTER = 10.0  # s: scoring starts after the D^1 window, as the online prediction error


class LogError(UsageError):
    """A log cannot be read; the message names the file, line and column."""


@dataclass
class ReplayLog:
    """A log in replay form: per row ``time`` (s), ``measured`` (bool), the measured state
    ``x ... r``, ``udot ... rdot``, the wrench ``X, Y, Z, Mz`` over the interval that ended at
    the row, measured ``delta_*`` (N) and optionally ``truth_*`` (N).

    Attributes:
        data: the rows.
        dt: the sampling period (s).
        scale: per-axis divisor (4,) turning N into the reported unit (m/s^2).
        axes: the disturbance axes the log has.
        force_logged: whether ``X, Y, Z, Mz`` are real.
        source: the file.
    """

    data: pd.DataFrame
    dt: float
    scale: np.ndarray
    axes: tuple[str, ...]
    force_logged: bool
    source: str


def _numeric(frame: pd.DataFrame, path: Path, first_line: int) -> pd.DataFrame:
    """Convert every cell to a finite float; LogError naming the first bad cell (missing,
    not a number, or inf / nan)."""
    out = frame.apply(pd.to_numeric, errors="coerce")
    bad = ~np.isfinite(out.to_numpy(dtype=float))
    bad = pd.DataFrame(bad, index=out.index, columns=out.columns)
    if bad.to_numpy().any():
        row, col = np.argwhere(bad.to_numpy())[0]
        value = frame.iat[row, col]
        if pd.isna(value) or str(value).strip() == "":
            what = "missing"
        elif np.isnan(out.iat[row, col]):
            what = f"not a number ({str(value)[:20]!r})"
        else:
            what = f"not finite ({str(value)[:20]!r})"
        raise LogError(f"{path}: line {first_line + row}, column {frame.columns[col]!r}: {what}")
    return out.astype(float)


def _load_recdata(path: Path) -> ReplayLog:
    try:
        rec = load_recording(path)
    except RecordingError as exc:
        raise LogError(str(exc)) from None
    n = len(rec.time)
    zero = np.zeros(n)
    data = pd.DataFrame(
        {
            "time": rec.time,
            "measured": np.ones(n, dtype=bool),
            "x": rec.position[:, 0],  # world
            "y": rec.position[:, 1],
            "z": rec.position[:, 2],
            "u": rec.twist[:, 0],  # body
            "v": rec.twist[:, 1],
            "w": rec.twist[:, 2],
            "psi": rec.psi,  # fitted (not logged)
            "r": zero,
            "udot": zero,
            "vdot": zero,
            "wdot": zero,
            "rdot": zero,
            "X": zero,
            "Y": zero,
            "Z": zero,
            "Mz": zero,
            "delta_x": rec.delta_body[:, 0],  # body surge, N
            "delta_y": rec.delta_body[:, 1],  # body sway, N
            "delta_z": zero,
            "delta_mz": zero,
            "ref_x": rec.reference[:, 0],
            "ref_y": rec.reference[:, 1],
        }
    )
    return ReplayLog(data, RECDATA_DT, np.full(4, RECDATA_MASS), ("x", "y"), False, str(path))


_CSV_REQUIRED = ("time", *STATE_NAMES, "delta_x", "delta_y")
_CSV_OPTIONAL = ("delta_z", "delta_mz", "udot", "vdot", "wdot", "rdot", "X", "Y", "Z", "Mz")


def _load_csv(path: Path, params: VehicleParams) -> ReplayLog:
    try:
        frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise LogError(f"{path}: line 1, column 0: not a CSV table ({exc})") from None
    missing = [c for c in _CSV_REQUIRED if c not in frame.columns]
    if missing:
        raise LogError(
            f"{path}: line 1, column {missing[0]!r}: missing (required: {', '.join(_CSV_REQUIRED)})"
        )
    frame = frame.replace("", np.nan)
    data = _numeric(frame, path, 2)
    for col in _CSV_OPTIONAL:
        if col not in data:
            data[col] = 0.0
    data["measured"] = data["measured"].astype(bool) if "measured" in data else True
    times = data["time"].to_numpy()
    if len(times) < 2 or not np.all(np.diff(times) > 0):
        raise LogError(f"{path}: line 2, column 'time': not strictly increasing")
    axes = tuple(a for a in AXES if a in ("x", "y") or f"delta_{a}" in frame.columns)
    return ReplayLog(
        data,
        float(np.median(np.diff(times))),
        params.mass_4dof,
        axes,
        all(c in frame.columns for c in ("X", "Y", "Z", "Mz")),
        str(path),
    )


def load_log(
    path: str | Path, fmt: str = "recdata", params: str | VehicleParams = "table_i"
) -> ReplayLog:
    """Read a log (see the module docstring); LogError names file, line and column."""
    path = Path(path)
    if fmt not in FORMATS:
        raise UsageError(f"unknown log format {fmt!r}; valid: {', '.join(FORMATS)}")
    if not path.is_file():
        raise LogError(f"{path}: line 0, column 0: no such file")
    return _load_recdata(path) if fmt == "recdata" else _load_csv(path, get_params(params))


def from_steps(steps: pd.DataFrame, params: VehicleParams, dt: float) -> pd.DataFrame:
    """The ``csv`` replay form of a closed-loop step log (:func:`run_episode`).

    Row k is what the controller saw at the start of step k (the measurement of step k-1),
    the wrench applied over the interval that ended at that measurement, the measured
    disturbance computed from them with ``params`` (the controller's model), and the truth
    over step k (``delta_model_*``).
    """
    if "meas_time" not in steps:
        raise UsageError(
            "the step log has no measurement columns (meas_*): it was made before "
            "benchmarks.harness.runner logged them; rerun the sweep"
        )
    actions = steps[["X", "Y", "Z", "Mz"]].to_numpy()
    rows = []
    for k, r in enumerate(steps.itertuples(index=False)):
        start = r.time - dt  # the time the controller acted
        lag = round((start - r.meas_time) / dt)  # measurement latency in steps
        back = k - 1 - lag
        u_prev = actions[back] if back >= 0 else np.zeros(4)
        x = np.array([getattr(r, f"meas_{n}") for n in STATE_NAMES])
        nu_dot = np.array([r.meas_udot, r.meas_vdot, r.meas_wdot, r.meas_rdot])
        delta = measured_disturbance(x, nu_dot, u_prev, params)
        row = {
            "time": start,
            "measured": int(r.meas_time > 0.0),
            **dict(zip(STATE_NAMES, x.tolist(), strict=True)),
            "udot": nu_dot[0],
            "vdot": nu_dot[1],
            "wdot": nu_dot[2],
            "rdot": nu_dot[3],
            **dict(zip(("X", "Y", "Z", "Mz"), u_prev.tolist(), strict=True)),
            **{f"delta_{a}": d for a, d in zip(AXES, delta.tolist(), strict=True)},
            **{f"truth_{a}": getattr(r, f"delta_model_{a}") for a in AXES},
        }
        rows.append(row)
    return pd.DataFrame(rows)


def replay(log: ReplayLog, method: str, params: str | VehicleParams = "table_i") -> np.ndarray:
    """Predictions (n, 4) of ``method``'s estimator: row k is the ``Delta`` (N) predicted at
    row k for the interval that follows, as the MPC would have used it."""
    estimator = getattr(make_method(method), "estimator", None)
    if estimator is None or isinstance(estimator, NoDisturbance) or estimator.reads_truth:
        raise UsageError(f"method {method!r} has no disturbance estimator to replay")
    estimator.reset(get_params(params), log.dt)
    if hasattr(estimator, "d1_stride"):  # D^1 sampled at 10 Hz whatever the log's rate
        estimator.d1_stride = max(1, round(1.0 / (_D1_RATE * log.dt)))
    d = log.data
    states = d[list(STATE_NAMES)].to_numpy()
    accel = d[["udot", "vdot", "wdot", "rdot"]].to_numpy()
    wrench = d[["X", "Y", "Z", "Mz"]].to_numpy()
    delta = d[[f"delta_{a}" for a in AXES]].to_numpy()
    measured = d["measured"].to_numpy(dtype=bool)
    times = d["time"].to_numpy()
    out = np.zeros((len(d), 4))
    for k in range(len(d)):
        if measured[k]:
            estimator.update(Measurement.of(times[k], states[k], wrench[k], delta[k], accel[k]))
        pred, _ = estimator.predict()
        out[k] = np.where(np.isfinite(pred), pred, 0.0)
    return out


def score(log: ReplayLog, pred: np.ndarray, after: float = _AFTER) -> dict[str, float]:
    """Mean absolute prediction errors per axis, in the log's unit: against the next
    measured disturbance (``next_*``) and, if the log has it, the truth (``truth_*``)."""
    d = log.data
    end = d["time"].to_numpy() + log.dt  # the predicted interval ends here
    out: dict[str, float] = {}
    for i, a in enumerate(AXES):
        if a not in log.axes:
            continue
        nxt = d[f"delta_{a}"].to_numpy()[1:]
        keep = end[:-1] > after
        out[f"next_{a}"] = float(np.mean(np.abs(pred[:-1, i][keep] - nxt[keep])) / log.scale[i])
        if f"truth_{a}" in d:
            keep = end > after
            out[f"truth_{a}"] = float(
                np.mean(np.abs(pred[keep, i] - d[f"truth_{a}"][keep])) / log.scale[i]
            )
    for kind in ("next", "truth"):
        values = [v for k, v in out.items() if k.startswith(kind)]
        if values:
            out[kind] = float(np.mean(values))
    return out


def run_replay(
    log: ReplayLog,
    methods: tuple[str, ...] = ESTIMATOR_METHODS,
    out: Path | None = None,
    command: str = "",
) -> pd.DataFrame:
    """Replay ``methods`` through ``log``; write ``predictions.csv``, ``table.csv``,
    ``table.md`` and ``replay.png`` into ``out`` when given. Returns the table."""
    times = log.data["time"].to_numpy()
    if times[-1] - times[0] <= _AFTER:
        raise LogError(
            f"{log.source}: the log covers {times[-1] - times[0]:.3g} s; the estimators learn "
            f"nothing before their first {_AFTER:g} s (D^1), so it needs more"
        )
    predictions = {"time": times}
    # Reference row: predicting zero (the nominal MPC's Delta) scores the disturbance itself.
    rows = [{"method": "zero (nominal MPC)", **score(log, np.zeros((len(log.data), 4)))}]
    for method in methods:
        pred = replay(log, method)
        for i, a in enumerate(AXES):
            if a in log.axes:
                predictions[f"{method}_{a}"] = pred[:, i]
        rows.append({"method": method, **score(log, pred)})
    table = pd.DataFrame(rows)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(
            out / "predictions.csv",
            pd.DataFrame(predictions).to_csv(index=False, float_format="%.9g"),
        )
        write_atomic(out / "table.csv", table.to_csv(index=False, float_format="%.6g"))
        write_atomic(out / "table.md", _markdown(table, log, command))
        _plot(log, predictions, methods, out / "replay.png")
    return table


def _markdown(table: pd.DataFrame, log: ReplayLog, command: str) -> str:
    unit = (
        "Delta / 13.4 kg, m/s^2 (the log's unit)"
        if log.scale[0] == RECDATA_MASS
        else "Delta / axis inertia, m/s^2"
    )
    has_truth = "truth" in table
    lines = [
        f"# Replay of `{Path(log.source).name}`",
        "",
        f"Command: `{command}`." if command else "",
        f"{len(log.data)} rows at {1 / log.dt:.3g} Hz; axes {', '.join(log.axes)}; "
        f"force {'logged' if log.force_logged else 'not logged (zero wrench fed)'}. "
        f"Mean absolute one-step prediction error after t = {_AFTER:g} s, in {unit}, "
        "against the next measured disturbance" + (" and the truth." if has_truth else "."),
        "",
        "| method | "
        + " | ".join(f"vs next measured {a}" for a in log.axes)
        + " | vs next measured (mean) |"
        + (" vs truth (mean) |" if has_truth else ""),
        "|---|" + "---:|" * (len(log.axes) + 1 + has_truth),
    ]
    for r in table.to_dict("records"):
        cells = [f"{r[f'next_{a}']:.4g}" for a in log.axes] + [f"{r['next']:.4g}"]
        if has_truth:
            cells.append(f"{r['truth']:.4g}")
        note = (
            " (thrust not logged: not comparable)"
            if (r["method"] == "mhe-mpc" and not log.force_logged)
            else ""
        )
        lines.append(f"| {r['method']}{note} | " + " | ".join(cells) + " |")
    return "\n".join(line for line in lines if line is not None) + "\n"


def _plot(log: ReplayLog, predictions: dict, methods: tuple[str, ...], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        len(log.axes), 1, figsize=(10, 3.2 * len(log.axes)), sharex=True, squeeze=False
    )
    t = log.data["time"].to_numpy()
    for ax, a in zip(axes[:, 0], log.axes, strict=True):
        i = AXES.index(a)
        ax.plot(
            t + log.dt, log.data[f"delta_{a}"] / log.scale[i], color="k", lw=1.2, label="measured"
        )
        for method in methods:
            if method in ("df-gp", "gp-mpc", "last-delta"):
                ax.plot(
                    t + log.dt, predictions[f"{method}_{a}"] / log.scale[i], lw=0.9, label=method
                )
        ax.set_ylabel(f"Delta {a} [m/s²]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", ncol=4, fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"Replay of {Path(log.source).name}: one-step predictions")
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=120)


def main_args(
    log: str, fmt: str, methods: list[str] | None, out: Path, command: str, params: str = "table_i"
) -> pd.DataFrame:
    """CLI body (see :mod:`benchmarks.cli`)."""
    unknown = [m for m in methods or () if m not in ESTIMATOR_METHODS]
    if unknown:
        raise UsageError(
            f"replay: unknown estimator method {unknown[0]!r}; valid: "
            f"{', '.join(ESTIMATOR_METHODS)}"
        )
    loaded = load_log(log, fmt, params)
    table = run_replay(loaded, tuple(methods or ESTIMATOR_METHODS), out, command)
    print((out / "table.md").read_text())
    return table


@dataclass(frozen=True)
class ReplayOptions(Options):
    """``auv-bench replay``'s options."""

    log: str = option(
        positional=True,
        help="log file (benchmarks/data/pool-recording/real_nogp1.txt is the real pool run)",
    )
    format: str = option("recdata", choices=("recdata", "csv"), help="the log's format")
    methods: tuple[str, ...] | None = option(None, help="subset of the estimator methods")
    params: str = option(
        "table_i", help="model parameters for csv logs (m/s^2 scale; default table_i)"
    )
    out: Path | None = option(None, help="default runs/replay/<log name>")


def run(options: ReplayOptions) -> int:
    """Replay the log through the estimators; print the table."""
    out = options.out or Path("runs") / "replay" / Path(options.log).stem
    methods = None if options.methods is None else list(options.methods)
    main_args(options.log, options.format, methods, out, options.command, options.params)
    return 0
