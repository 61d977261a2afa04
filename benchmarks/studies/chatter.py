"""The chatter of the authors' simulated measured disturbance: the calibration target of
issue #36, fixed before any candidate mechanism is scored.

    auv-bench study chatter-target [--out results/chatter-calibration]
    auv-bench study chatter-target --score SWEEP [--stand-in METHOD=ROW ...] [--out DIR]

Their fixed-lambda runs' measured disturbance (``benchmarks/data/authors-sim-recording/``)
chatters from the first GP prediction on; their nominal run does not. Per recording, on the
x (surge) and y (sway) measured disturbance (N: the logged ``Delta / 11.4 kg`` times
11.4 kg, body frame), :func:`chatter_stats` gives

- ``hp_std_N``: the standard deviation of its part above :data:`HIGH_PASS_HZ` (2nd-order
  Butterworth, zero phase) in :data:`WINDOW` s -- the disturbance itself is 6 sin(2 pi t /
  10 s) N there, 0.1 Hz, so what is left is noise and chatter;
- ``peak_hz``: the frequency of the largest power of that part in the window (Welch
  periodogram, 64-sample segments at the logs' 10 Hz);
- ``quiet_std_N``: the same std before the GP's first prediction (1 s to its start), and
  ``chatters``: whether the window's std is at least :data:`CHATTER_FACTOR` times it;
- ``onset_s`` (chattering runs only): the time after the first non-zero GP prediction at
  which the high-pass signal's 1 s moving standard deviation first exceeds both half of
  ``hp_std_N`` and :data:`CHATTER_FACTOR` times ``quiet_std_N``.

:func:`target` turns them into the acceptance band that a candidate must meet
(:data:`BAND`), written once, before any candidate runs, as ``target.md``. ``--score SWEEP``
measures the same on a candidate's runs (:func:`sweep_stats`: the measured disturbance its
estimator was given, from the step logs) and says which bands hold (:func:`score`), into
``DIR/score.md``. ``--stand-in df-gp-qp=df-gp`` scores a method against another row's
recording (a candidate for how that row was computed, e.g. a different combiner); the
target is not changed. A candidate passes only when every row of the target is scored and
each passes; a sweep missing rows is reported as partial.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import signal

from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import report_line
from benchmarks.harness.store import finished_runs, read_steps
from benchmarks.studies.flown import high_pass
from benchmarks.studies.pool_recording import RECDATA_DT, load_recording

__all__ = [
    "AUTHORS_SIM_DIR",
    "BAND",
    "CHATTER_FACTOR",
    "HIGH_PASS_HZ",
    "RECORDINGS",
    "WINDOW",
    "ChatterOptions",
    "chatter_stats",
    "main",
    "run",
    "score",
    "signal_stats",
    "sweep_stats",
    "target",
]

#: The authors' simulation recordings shipped with the package.
AUTHORS_SIM_DIR = Path(__file__).resolve().parents[1] / "data" / "authors-sim-recording"
#: Recording -> the method it stands for.
RECORDINGS = {
    "lambda1_final": "lambda-1.0",
    "lambda8_final": "lambda-0.8",
    "lambda6_final": "lambda-0.6",
    "fastagp": "fast-agp",
    "dft20": "df-gp",
    "nogpnn": "no-gp",
}
SIM_MASS = 11.4  # kg: what the simulation branch's feature generator divided Delta by
HIGH_PASS_HZ = 1.0
WINDOW = (10.0, 30.0)
ONSET_WINDOW_S = 1.0
#: A run chatters when its high-pass std in the window is at least this many times the
#: quiet std before the GP's first prediction. The recordings fall in two groups with a gap
#: between them: 25-60x (the three lambdas, Fast-AGP's y) and 3-7x (DF-GP, Fast-AGP's x).
CHATTER_FACTOR = 10.0
#: The acceptance band of a candidate, per method and axis, against the recording's value --
#: high-pass std within a factor 2; for the rows that chatter, the spectral peak inside
#: [lowest, highest] of the recorded chattering rows' peaks on that axis, widened by
#: 0.25 Hz, and the onset within 2 s; no-gp's high-pass std within a factor 2 of nogpnn's
#: (the mechanism must not make the nominal MPC chatter).
BAND = {"std_factor": 2.0, "peak_margin_hz": 0.25, "onset_s": 2.0, "no_gp_std_factor": 2.0}


def signal_stats(
    time: np.ndarray, values: np.ndarray, gp_start: float | None, dt: float = RECDATA_DT
) -> dict[str, float]:
    """:func:`chatter_stats` of one signal (N) sampled every ``dt`` s from ``time[0]``;
    ``gp_start``: the first time the GP predicted (None: no GP)."""
    high = high_pass(values, dt, HIGH_PASS_HZ)
    window = (time >= WINDOW[0]) & (time < WINDOW[1])
    std = float(np.std(high[window]))
    freq, power = signal.welch(high[window], fs=1.0 / dt, nperseg=min(64, int(window.sum())))
    peak = float(freq[np.argmax(power)])
    onset, quiet, chatters = math.nan, math.nan, False
    if gp_start is not None:
        before = (time >= 1.0) & (time < gp_start)
        quiet = float(np.std(high[before])) if before.sum() > 2 else math.nan
        chatters = bool(std >= CHATTER_FACTOR * quiet)
    if chatters:
        n = max(2, round(ONSET_WINDOW_S / dt))
        moving = pd.Series(high).rolling(n, center=True).std().to_numpy()
        level = max(0.5 * std, CHATTER_FACTOR * quiet)
        after = np.flatnonzero((time >= gp_start) & (moving > level))
        if after.size:
            onset = float(time[after[0]] - gp_start)
    return {
        "hp_std_N": std,
        "peak_hz": peak,
        "quiet_std_N": quiet,
        "chatters": chatters,
        "onset_s": onset,
    }


def chatter_stats(path: Path) -> list[dict]:
    """Per axis (x, y) of one of the authors' simulation recordings: ``hp_std_N``,
    ``peak_hz``, ``onset_s`` (module docstring) and ``gp_start_s``."""
    rec = load_recording(path, mass=SIM_MASS)
    active = np.flatnonzero(np.any(rec.gp_mean_body != 0.0, axis=1))
    gp_start = float(rec.time[active[0]]) if active.size else None
    rows = []
    for axis, name in enumerate(("x", "y")):
        stats = signal_stats(rec.time, rec.delta_body[:, axis], gp_start)
        rows.append(
            {
                "recording": rec.name,
                "method": RECORDINGS.get(rec.name, "?"),
                "axis": name,
                "gp_start_s": math.nan if gp_start is None else gp_start,
                **stats,
            }
        )
    return rows


def target(folder: Path = AUTHORS_SIM_DIR) -> pd.DataFrame:
    """The recorded figures and each one's acceptance band (:data:`BAND`)."""
    table = pd.DataFrame(
        [row for name in RECORDINGS for row in chatter_stats(folder / f"{name}.txt")]
    )
    peaks = table[table.chatters].groupby("axis").peak_hz.agg(["min", "max"])
    table["std_lo"] = table.hp_std_N / BAND["std_factor"]
    table["std_hi"] = table.hp_std_N * BAND["std_factor"]
    table["peak_lo"] = table.axis.map(peaks["min"]) - BAND["peak_margin_hz"]
    table["peak_hi"] = table.axis.map(peaks["max"]) + BAND["peak_margin_hz"]
    table["onset_lo"] = (table.onset_s - BAND["onset_s"]).clip(lower=0.0)
    table["onset_hi"] = table.onset_s + BAND["onset_s"]
    return table


def sweep_stats(sweep: Path) -> pd.DataFrame:
    """:func:`signal_stats` of every run of a sweep with step logs: the measured disturbance
    its controller's estimator was given (``delta_meas_x``, ``delta_meas_y``, N), sampled
    every 0.1 s as the authors' recorder did; the GP start is the first step with a
    non-zero prediction."""
    rows = []
    for run in finished_runs(Path(sweep)):
        steps = read_steps(run.folder)
        if "delta_meas_x" not in steps:
            raise FileNotFoundError(f"{run.folder}: no delta_meas columns (rerun the sweep)")
        time = steps.time.to_numpy() - (steps.time.iloc[1] - steps.time.iloc[0])  # step start
        every = max(1, round(RECDATA_DT / float(np.median(np.diff(time)))))
        pick = slice(0, None, every)
        pred = steps[["delta_pred_x", "delta_pred_y"]].to_numpy()
        active = np.flatnonzero(np.any(pred != 0.0, axis=1))
        gp_start = float(time[active[0]]) if active.size else None
        method, seed = run.method, run.seed
        for axis in ("x", "y"):
            values = np.nan_to_num(steps[f"delta_meas_{axis}"].to_numpy())
            rows.append(
                {
                    "method": method,
                    "seed": seed,
                    "axis": axis,
                    **signal_stats(time[pick], values[pick], gp_start),
                }
            )
    if not rows:
        raise FileNotFoundError(f"{sweep}: no runs/*/seed*/steps.csv.gz (run the sweep first)")
    return pd.DataFrame(rows)


def score(
    stats: pd.DataFrame, goal: pd.DataFrame, stand_in: Mapping[str, str] | None = None
) -> pd.DataFrame:
    """Per method and axis of a candidate (:func:`sweep_stats`): the mean high-pass std,
    the median peak and onset over seeds, the share of chattering seeds, and whether each
    band of ``goal`` (:func:`target`) holds (``passes``: all that apply). ``stand_in`` maps a
    method to the target row it is scored against (``row`` column; default: its own)."""
    stand_in = dict(stand_in or {})
    rows = []
    for (method, axis), g in stats.groupby(["method", "axis"], sort=False):
        row = stand_in.get(method, method)
        want = goal[(goal.method == row) & (goal.axis == axis)]
        if want.empty:
            continue
        w = want.iloc[0]
        std = float(g.hp_std_N.mean())
        peak = float(g.peak_hz.median())
        onset = float(g.onset_s.median()) if g.onset_s.notna().any() else math.nan
        chatters = float(g.chatters.mean())
        factor = BAND["no_gp_std_factor"] if method == "no-gp" else BAND["std_factor"]
        ok_std = w.hp_std_N / factor <= std <= w.hp_std_N * factor
        if w.chatters:
            ok_peak = bool(chatters >= 0.5 and w.peak_lo <= peak <= w.peak_hi)
            ok_onset = bool(not math.isnan(onset) and w.onset_lo <= onset <= w.onset_hi)
        else:
            ok_peak = ok_onset = True
        rows.append(
            {
                "method": method,
                "row": row,
                "axis": axis,
                "seeds": len(g),
                "hp_std_N": std,
                "target_std_N": float(w.hp_std_N),
                "log2_std_ratio": math.log2(std / float(w.hp_std_N)),
                "peak_hz": peak,
                "onset_s": onset,
                "chatters_share": chatters,
                "target_chatters": bool(w.chatters),
                "std_ok": bool(ok_std),
                "peak_ok": ok_peak,
                "onset_ok": ok_onset,
                "passes": bool(ok_std and ok_peak and ok_onset),
            }
        )
    return pd.DataFrame(rows)


def _markdown(table: pd.DataFrame, command: str) -> str:
    lines = [
        "# Chatter calibration target (issue #36), fixed before any candidate is scored",
        "",
        f"Command: `{command}`." if command else "",
        "From the authors' simulation recordings (`benchmarks/data/authors-sim-recording/`, "
        "mobula_ros1@916ee98): the measured disturbance (N, the logged Delta / 11.4 kg times "
        f"11.4 kg, body x and y) above {HIGH_PASS_HZ:g} Hz (2nd-order Butterworth, zero "
        f"phase) in {WINDOW[0]:g}-{WINDOW[1]:g} s: its std, the frequency of its largest "
        "power (Welch, 64 samples at 10 Hz) and the onset after the first non-zero GP "
        f"prediction (the {ONSET_WINDOW_S:g} s moving std first above half the window's "
        "std). Module: `benchmarks/studies/chatter.py`.",
        "",
        "| recording | method | axis | GP from [s] | quiet std [N] | high-pass std [N] | "
        "chatters | peak [Hz] | onset [s] | band: std [N] | band: peak [Hz] | band: onset [s] |",
        "|---|---|---|---:|---:|---:|---|---:|---:|---|---|---|",
    ]
    for r in table.itertuples():
        onset = "-" if math.isnan(r.onset_s) else f"{r.onset_s:.1f}"
        band_onset = "-" if math.isnan(r.onset_s) else f"{r.onset_lo:.1f}-{r.onset_hi:.1f}"
        band_peak = f"{r.peak_lo:.2f}-{r.peak_hi:.2f}" if r.chatters else "-"
        gp = "-" if math.isnan(r.gp_start_s) else f"{r.gp_start_s:.1f}"
        quiet = "-" if math.isnan(r.quiet_std_N) else f"{r.quiet_std_N:.2f}"
        lines.append(
            f"| {r.recording} | {r.method} | {r.axis} | {gp} | {quiet} | {r.hp_std_N:.2f} | "
            f"{'yes' if r.chatters else 'no'} | {r.peak_hz:.2f} | {onset} | "
            f"{r.std_lo:.2f}-{r.std_hi:.2f} | {band_peak} | {band_onset} |"
        )
    lines += [
        "",
        "## Acceptance (stated with this target, before any candidate runs)",
        "",
        "A candidate mechanism passes when, in the emulated pipeline (`paper-sim-authors` "
        "with the candidate's switches, mean over >= 5 seeds), for every fixed-lambda row, "
        "Fast-AGP and DF-GP on the x axis (the disturbed axis of Table II's prediction "
        "error) and the y axis:",
        "",
        f"1. the high-pass std is inside the band (within {BAND['std_factor']:g}x of the "
        "recording's);",
        f"2. where the recording chatters (high-pass std >= {CHATTER_FACTOR:g}x its quiet "
        "std before the GP's first prediction): the candidate chatters too, its spectral peak "
        "is inside the recorded chattering rows' range on that axis, widened by "
        f"{BAND['peak_margin_hz']:g} Hz,",
        f"3. and its onset after the first GP prediction is within {BAND['onset_s']:g} s of "
        "the recording's;",
        f"4. no-gp's high-pass std stays within {BAND['no_gp_std_factor']:g}x of `nogpnn`'s.",
        "",
        "Calibration looks only at these figures, never at trajectory or prediction errors. "
        "A candidate that passes is frozen as a scenario and committed before Table II is "
        "scored with it; if none passes, the closest one is reported with its distance from "
        "the band and nothing is scored as reproduced.",
        "",
        report_line(command),
    ]
    return "\n".join(line for line in lines if line is not None) + "\n"


def _score_markdown(
    result: pd.DataFrame, sweep: Path, command: str, target_rows: set[tuple[str, str]]
) -> str:
    lines = [
        f"# Chatter of `{sweep}` against the calibration target",
        "",
        "Per method and axis, mean over seeds of the measured disturbance's std above "
        f"{HIGH_PASS_HZ:g} Hz in {WINDOW[0]:g}-{WINDOW[1]:g} s (N), median peak and onset, the "
        "share of seeds that chatter, and which bands of `results/chatter-calibration/"
        "target.md` hold.",
        "",
        "| method | axis | seeds | std [N] | target [N] | peak [Hz] | onset [s] | chatters | "
        "std | peak | onset | pass |",
        "|---|---|---:|---:|---:|---:|---:|---:|---|---|---|---|",
    ]
    yes = {True: "yes", False: "**no**"}
    for r in result.itertuples():
        onset = "-" if math.isnan(r.onset_s) else f"{r.onset_s:.1f}"
        name = r.method if r.row == r.method else f"{r.method} (as {r.row})"
        lines.append(
            f"| {name} | {r.axis} | {r.seeds} | {r.hp_std_N:.2f} | {r.target_std_N:.2f} | "
            f"{r.peak_hz:.2f} | {onset} | {100 * r.chatters_share:.0f} % | {yes[r.std_ok]} | "
            f"{yes[r.peak_ok]} | {yes[r.onset_ok]} | {yes[r.passes]} |"
        )
    missing = sorted(set(target_rows) - set(zip(result.row, result.axis, strict=True)))
    if missing:
        names = ", ".join(f"{m} {a}" for m, a in missing)
        verdict = f"Partial: {len(missing)} target rows not scored ({names}); no verdict."
    else:
        verdict = f"Every row passes: {'yes' if bool(result.passes.all()) else 'no'}."
    if len(result):
        # distance from the std band (within 2x: |log2 ratio| <= 1), in factors of 2
        outside = (result.log2_std_ratio.abs() - math.log2(BAND["std_factor"])).clip(lower=0.0)
        verdict += (
            f" Rows passing: {int(result.passes.sum())} of {len(result)}; mean |log2(std /"
            f" target)| {result.log2_std_ratio.abs().mean():.2f}, mean distance outside the"
            f" std band {outside.mean():.2f} (factors of 2)."
        )
    lines += ["", verdict, "", report_line(command)]
    return "\n".join(lines) + "\n"


def _stand_in(item: str) -> tuple[str, str]:
    method, sep, row = item.partition("=")
    if not sep or not method or row not in RECORDINGS.values():
        raise SystemExit(
            f"--stand-in {item!r}: give METHOD=ROW with ROW one of {sorted(RECORDINGS.values())}"
        )
    return method, row


@dataclass(frozen=True)
class ChatterOptions(Options):
    """``auv-bench study chatter-target``'s options."""

    out: Path = option(Path("runs/chatter-calibration"), help="the study's folder")
    score: Path | None = option(None, metavar="SWEEP", help="score a candidate sweep")
    stand_in: tuple[str, ...] = option(
        (),
        metavar="METHOD=ROW",
        help="score METHOD against the target row ROW (e.g. df-gp-qp=df-gp)",
    )


def run(options: ChatterOptions) -> int:
    """The calibration target (or, ``--score``, a candidate's score against it)."""
    stand_in = dict(_stand_in(item) for item in options.stand_in)
    table = target()
    options.out.mkdir(parents=True, exist_ok=True)
    words = options.command
    if options.score is not None:
        result = score(sweep_stats(options.score), table, stand_in)
        write_atomic(options.out / "score.csv", result.to_csv(index=False, float_format="%.6g"))
        rows = set(zip(table.method, table.axis, strict=True))
        text = _score_markdown(result, options.score, words, rows)
        write_atomic(options.out / "score.md", text)
        print(text)
        return 0
    write_atomic(options.out / "target.csv", table.to_csv(index=False, float_format="%.6g"))
    text = _markdown(table, words)
    write_atomic(options.out / "target.md", text)
    print(text)
    return 0


main = command_line(ChatterOptions, run, "auv-bench study chatter-target", __doc__)
