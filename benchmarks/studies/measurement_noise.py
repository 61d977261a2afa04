"""Noise of the measured disturbance (eq. (9)) in a sweep's step logs.

    auv-bench study measurement-noise SWEEP_DIR [--method no-gp] [--params table_i]
    auv-bench study measurement-noise SWEEP_DIR --authors [--method M ...]

For each seed of ``--method`` it rebuilds what the controller measured (via
:func:`benchmarks.studies.replay.from_steps`) and prints the std of ``measured Delta - true Delta``
(N) on x and y after t = 1 s, and the frequency below which half of its power lies. Needs the
step logs (``steps.csv.gz``, not committed: rerun the sweep to make them).

``--authors``: the measured disturbance as the ``measured-delta`` switch forms it
(:mod:`controllers.authors`: the acceleration older than the state and wrench by the
scenario's lag, :func:`~controllers.authors.acceleration_lag`), minus the force applied
over the last interval, per time window, beside the same measured on the authors'
recordings (:data:`RECORDED_STD`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.signal import welch

from auv_gym.params import get_params
from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.scenarios import load_scenario
from benchmarks.harness.store import finished_runs, read_steps
from benchmarks.studies.replay import from_steps
from controllers.authors import acceleration_lag_steps
from controllers.estimators import measured_disturbance

#: Windows (s) of the comparison with the recordings.
WINDOWS = ((0.0, 10.0), (10.0, 30.0), (30.0, 60.0), (60.0, 100.0))
#: Std (N) of 11.4 x measured - applied disturbance, x / y, per window, measured on the
#: authors' recordings (mobula_ros1@916ee98, bluerov2_trajectory/figure8/: nogpnn.txt,
#: mohit_gp_final.txt, fastagp.txt, lambda1_final.txt, lambda8_final.txt,
#: lambda6_final.txt, dft20.txt; rows 0-999).
RECORDED_STD = {
    "no-gp": ((0.22, 0.37), (0.19, 0.20), (1.00, 0.99), (1.85, 1.63)),
    "gp-mpc": ((0.20, 0.35), (4.5, 10.2), (5.8, 9.3), (8.2, 4.3)),
    "fast-agp": ((0.22, 0.37), (2.7, 5.7), (9.5, 8.6), (8.8, 6.1)),
    "lambda-1.0": ((0.19, 0.41), (7.2, 9.3), (7.5, 11.6), (9.8, 4.1)),
    "lambda-0.8": ((0.23, 0.39), (6.3, 8.3), (7.4, 9.0), (9.0, 3.4)),
    "lambda-0.6": ((0.21, 0.40), (13.0, 3.4), (13.2, 5.1), (13.6, 3.3)),
    "df-gp": ((0.24, 0.34), (1.2, 0.34), (7.2, 3.1), (6.2, 2.6)),
}


def _step_logs(sweep: Path, method: str) -> list[pd.DataFrame]:
    """The step logs of ``method``'s finished runs, through the checked store."""
    runs = [r for r in finished_runs(Path(sweep), method) if (r.folder / "steps.csv.gz").is_file()]
    if not runs:
        raise FileNotFoundError(f"no step logs under {Path(sweep) / 'runs' / method}")
    return [read_steps(r.folder) for r in runs]


def measurement_noise(
    sweep: Path, method: str = "no-gp", params: str = "table_i", dt: float = 0.05
) -> dict[str, float]:
    """Mean over seeds of the per-axis error std (N) and the median-power frequency (Hz)."""
    logs = _step_logs(sweep, method)
    stds, half = [], []
    for steps in logs:
        rows = from_steps(steps, get_params(params), dt)
        rows = rows[rows.time > 1.0]
        err = rows[["delta_x", "delta_y"]].to_numpy() - rows[["truth_x", "truth_y"]].to_numpy()
        stds.append(err.std(axis=0))
        f, pxx = welch(err[:, 0], fs=1.0 / dt, nperseg=256)
        half.append(f[np.searchsorted(np.cumsum(pxx) / np.sum(pxx), 0.5)])
    s = np.mean(stds, axis=0)
    return {
        "std_x": float(s[0]),
        "std_y": float(s[1]),
        "half_power_hz": float(np.mean(half)),
        "seeds": len(logs),
    }


def authors_noise(sweep: Path, method: str) -> list[tuple[float, float]]:
    """Per window of :data:`WINDOWS`, the std (N, x and y, mean over seeds) of the
    ``measured-delta`` disturbance minus the true one over the interval that ended at the
    reading."""
    scenario = load_scenario(sweep / "scenario.toml")
    dt = float(scenario.env.get("control_period", 0.05))
    params = get_params(scenario.controller_params or scenario.env.get("params", "table_i"))
    lag = acceleration_lag_steps(scenario.controller_authors, dt)
    logs = _step_logs(sweep, method)
    per_seed = []
    for steps in logs:
        rows = from_steps(steps, params, dt)
        x = rows[["x", "y", "z", "u", "v", "w", "psi", "r"]].to_numpy()
        acc = rows[["udot", "vdot", "wdot", "rdot"]].to_numpy()
        wrench = rows[["X", "Y", "Z", "Mz"]].to_numpy()
        truth = rows[["truth_x", "truth_y"]].to_numpy()
        t = rows.time.to_numpy()
        err = np.full((len(rows), 2), np.nan)
        for k in range(lag + 1, len(rows)):  # truth over the interval before reading k
            delta = measured_disturbance(x[k], acc[k - lag], wrench[k], params)
            err[k] = delta[:2] - truth[k - 1]
        per_seed.append([np.nanstd(err[(t >= lo) & (t < hi)], axis=0) for lo, hi in WINDOWS])
    mean = np.mean(per_seed, axis=0)
    return [(float(a), float(b)) for a, b in mean]


@dataclass(frozen=True)
class MeasurementNoiseOptions(Options):
    """``auv-bench study measurement-noise``'s options."""

    sweep: Path = option(positional=True, help="a sweep with step logs")
    method: tuple[str, ...] = option(("no-gp",), help="the method(s) whose runs to read")
    params: str = option("table_i", help="the model the measured Delta is computed with")
    authors: bool = option(False, help="the measured-delta switch's")


def run(options: MeasurementNoiseOptions) -> int:
    """The measured-Delta error's spread (or, ``--authors``, per window against the
    recordings)."""
    if options.authors:
        head = " | ".join(f"{lo:g}-{hi:g} s" for lo, hi in WINDOWS)
        print(f"| method | source | {head} |\n|---|---|" + "---:|" * len(WINDOWS))
        for method in options.method:
            ours = authors_noise(options.sweep, method)
            cells = " | ".join(f"{a:.2g} / {b:.2g}" for a, b in ours)
            print(f"| {method} | {options.sweep} | {cells} |")
            if method in RECORDED_STD:
                rec = " | ".join(f"{a:.2g} / {b:.2g}" for a, b in RECORDED_STD[method])
                print(f"| {method} | recordings | {rec} |")
        return 0
    method = options.method[0]
    out = measurement_noise(options.sweep, method, options.params)
    print(
        f"{options.sweep} {method}, {out['seeds']} seeds: measured-Delta error std "
        f"{out['std_x']:.3g} N (x), {out['std_y']:.3g} N (y); half of its power below "
        f"{out['half_power_hz']:.2g} Hz"
    )
    return 0


main = command_line(MeasurementNoiseOptions, run, "auv-bench study measurement-noise", __doc__)

if __name__ == "__main__":
    raise SystemExit(main())
