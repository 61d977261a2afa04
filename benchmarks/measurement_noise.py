"""Noise of the measured disturbance (eq. 9) in a sweep's step logs.

    python -m benchmarks.measurement_noise SWEEP_DIR [--method no-gp] [--params table_i]

For each seed of ``--method`` it rebuilds what the controller measured (via
:func:`benchmarks.replay.from_steps`) and prints the std of ``measured Delta - true Delta``
(N) on x and y after t = 1 s, and the frequency below which half of its power lies. Needs the
step logs (``steps.csv.gz``, not committed: rerun the sweep to make them).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.signal import welch

from auv_gym.params import get_params
from benchmarks.replay import from_steps


def measurement_noise(
    sweep: Path, method: str = "no-gp", params: str = "table_i", dt: float = 0.05
) -> dict[str, float]:
    """Mean over seeds of the per-axis error std (N) and the median-power frequency (Hz)."""
    logs = sorted((sweep / "runs" / method).glob("seed*/steps.csv.gz"))
    if not logs:
        raise FileNotFoundError(f"no step logs under {sweep / 'runs' / method}")
    stds, half = [], []
    for path in logs:
        rows = from_steps(pd.read_csv(path), get_params(params), dt)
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.measurement_noise",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("sweep", type=Path)
    parser.add_argument("--method", default="no-gp")
    parser.add_argument("--params", default="table_i")
    args = parser.parse_args(argv)
    out = measurement_noise(args.sweep, args.method, args.params)
    print(
        f"{args.sweep} {args.method}, {out['seeds']} seeds: measured-Delta error std "
        f"{out['std_x']:.3g} N (x), {out['std_y']:.3g} N (y); half of its power below "
        f"{out['half_power_hz']:.2g} Hz"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
