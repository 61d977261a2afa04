"""The values of the flown pipeline that the code does not settle, taken from the nominal runs.

    auv-bench study flown-calibration [SWEEP] [--out DIR]

Only the four **nominal** recordings (``benchmarks/data/pool-recording/nominal/``) are read;
the learner recordings never enter this module. Two things are measured on them:

* **The reference velocity the MPC received** (switch ``flown-reference``): the logged
  reference velocity (columns 9-10, the trajectory node's ``ref_trajectory/velocity``, the
  topic the MPC subscribes to) fitted as ``k R(phi)`` times the world-frame velocity of the
  logged reference position (central difference), per run. The code's reading
  (``trajectory.cpp``: a two-step difference over one step, rotated by an attitude the node
  never received) predicts ``k = 2``, ``phi = 0``.
* **The noise of the measured disturbance** (the feature generator's ``Delta``, N, body
  frame): the standard deviation of its high-pass part (2nd-order Butterworth at
  :data:`HIGH_PASS_HZ`, zero phase) over :data:`WINDOW` s, at the logs' 10 Hz. With a
  ``SWEEP`` (a finished sweep with step logs, ``no-gp`` runs) the same figure is computed on
  the measured disturbance the replica's nominal MPC saw (rebuilt from its step log,
  :func:`benchmarks.studies.replay.from_steps`, sampled every 0.1 s as the recorder did), so
  the two can be set side by side before any learner is run.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import signal

from auv_gym.params import get_params
from benchmarks.harness.options import Options, command_line, option
from benchmarks.harness.outputs import write_atomic
from benchmarks.harness.provenance import report_line
from benchmarks.studies.pool_recording import (
    DATA_DIR,
    RECDATA_DT,
    Recording,
    load_recording,
)

__all__ = [
    "HIGH_PASS_HZ",
    "WINDOW",
    "FlownCalibrationOptions",
    "high_pass",
    "high_pass_std",
    "main",
    "noise_to_add",
    "nominal_noise",
    "reference_velocity_fit",
    "replica_noise",
    "run",
    "white_fraction",
]

HIGH_PASS_HZ = 0.5  # Hz: well above the circle's 0.04 Hz and its first harmonics
WINDOW = (10.0, 70.0)  # s: after the start transient, inside the metric's 70 s


def high_pass(values: np.ndarray, dt: float, cutoff_hz: float) -> np.ndarray:
    """The part of ``values`` (n, ...; along axis 0, sampled every ``dt`` s) above
    ``cutoff_hz``: 2nd-order Butterworth, zero phase (``scipy.signal.sosfiltfilt``)."""
    sos = signal.butter(2, cutoff_hz, btype="highpass", fs=1.0 / dt, output="sos")
    return signal.sosfiltfilt(sos, values, axis=0)


def high_pass_std(values: np.ndarray, dt: float = RECDATA_DT) -> np.ndarray:
    """Std (per column) of the part of ``values`` (n, k) above :data:`HIGH_PASS_HZ`."""
    return np.std(high_pass(values, dt, HIGH_PASS_HZ), axis=0)


def white_fraction(dt: float = RECDATA_DT, n: int = 200_000) -> float:
    """The share of a white sequence's std that :func:`high_pass_std` keeps (fixed draw)."""
    x = np.random.default_rng(0).standard_normal((n, 1))
    return float(high_pass_std(x, dt)[0] / x.std())


def noise_to_add(real: np.ndarray, replica: np.ndarray, dt: float = RECDATA_DT) -> np.ndarray:
    """White-noise std (N, per axis) that, added to the replica's measured disturbance,
    makes its high-pass std the real one: ``sqrt(real^2 - replica^2) / white_fraction``
    (0 where the replica is noisier already)."""
    gap = np.maximum(np.square(real) - np.square(replica), 0.0)
    return np.sqrt(gap) / white_fraction(dt)


def _window(time: np.ndarray) -> np.ndarray:
    return (time >= WINDOW[0]) & (time < WINDOW[1])


def reference_velocity_fit(recording: Recording) -> tuple[float, float]:
    """``(k, phi_deg)`` of the logged reference velocity ``= k R(phi) d(reference)/dt`` (both
    horizontal, the log's x-y frame), least squares over :data:`WINDOW`."""
    logged = 2.0 * recording.reference_velocity[:, :2]  # the reader halves the logged value
    world = np.gradient(recording.reference[:, :2], RECDATA_DT, axis=0)
    w = _window(recording.time)
    a, b = world[w], logged[w]
    cross = np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    dot = np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])
    phi = float(np.arctan2(cross, dot))
    k = float(np.hypot(cross, dot) / np.sum(a**2))
    return k, float(np.degrees(phi))


def nominal_noise(paths: Sequence[Path]) -> pd.DataFrame:
    """Per nominal recording: the reference-velocity fit and the high-pass std (N) of the
    logged measured disturbance, surge and sway (body frame)."""
    rows = []
    for path in paths:
        rec = load_recording(path)
        k, phi = reference_velocity_fit(rec)
        w = _window(rec.time)
        hp = high_pass_std(rec.delta_body[w])
        rows.append(
            {
                "run": rec.name,
                "ref_velocity_k": k,
                "ref_velocity_phi_deg": phi,
                "hp_std_surge_N": float(hp[0]),
                "hp_std_sway_N": float(hp[1]),
            }
        )
    return pd.DataFrame(rows)


def replica_noise(sweep: Path, method: str = "no-gp") -> pd.DataFrame:
    """Per seed of ``method`` in ``sweep``: the high-pass std (N) of the measured disturbance
    its controller saw (surge, sway; body frame, the controller's model), sampled every
    0.1 s, over :data:`WINDOW`."""
    from benchmarks.harness.scenarios import load_scenario
    from benchmarks.studies.replay import from_steps

    scenario = load_scenario(sweep / "scenario.toml")
    dt = float(scenario.env.get("control_period", 0.05))
    params = get_params(scenario.controller_params or scenario.env.get("params", "table_i"))
    from benchmarks.harness.store import finished_runs, read_steps

    runs = finished_runs(Path(sweep), method)
    if not runs:
        raise FileNotFoundError(f"no finished {method} runs under {sweep} (run the sweep)")
    every = max(1, round(RECDATA_DT / dt))
    rows = []
    for run in runs:
        replay = from_steps(read_steps(run.folder), params, dt).iloc[::every]
        w = _window(replay.time.to_numpy())
        hp = high_pass_std(replay[["delta_x", "delta_y"]].to_numpy()[w], dt * every)
        rows.append(
            {"run": f"{method}/seed{run.seed}", "hp_std_surge_N": hp[0], "hp_std_sway_N": hp[1]}
        )
    return pd.DataFrame(rows)


def report(sweep: Path | None, out: Path, command: str = "") -> str:
    """Write ``report.md`` and ``nominal.csv`` (and ``replica.csv``) into ``out``."""
    paths = sorted((DATA_DIR / "nominal").glob("*.txt"))
    real = nominal_noise(paths)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "nominal.csv", real.to_csv(index=False, float_format="%.6g"))
    lines = [
        "# The flown pipeline's values from the nominal runs",
        "",
        f"Command: `{command}`." if command else "",
        "Only the four nominal recordings are read. Reference velocity: the logged value "
        "fitted as k R(phi) times the world-frame velocity of the logged reference. Noise: "
        f"std of the measured disturbance above {HIGH_PASS_HZ} Hz (2nd-order Butterworth, "
        f"zero phase), {WINDOW[0]:g}-{WINDOW[1]:g} s, 10 Hz samples, body frame, N.",
        "",
        "| run | k | phi [deg] | high-pass std surge [N] | high-pass std sway [N] |",
        "|---|---:|---:|---:|---:|",
    ]
    for r in real.itertuples():
        lines.append(
            f"| {r.run} | {r.ref_velocity_k:.3f} | {r.ref_velocity_phi_deg:.2f} | "
            f"{r.hp_std_surge_N:.2f} | {r.hp_std_sway_N:.2f} |"
        )
    lines.append(
        f"| mean | {real.ref_velocity_k.mean():.3f} | {real.ref_velocity_phi_deg.mean():.2f} | "
        f"{real.hp_std_surge_N.mean():.2f} | {real.hp_std_sway_N.mean():.2f} |"
    )
    if sweep is not None:
        ours = replica_noise(sweep)
        write_atomic(out / "replica.csv", ours.to_csv(index=False, float_format="%.6g"))
        lines += [
            "",
            f"The replica's nominal MPC (`{sweep}`, no-gp, {len(ours)} seeds), the same figure "
            "on the measured disturbance it saw:",
            "",
            "| source | high-pass std surge [N] | high-pass std sway [N] |",
            "|---|---:|---:|",
            f"| real nominal (mean of {len(real)}) | {real.hp_std_surge_N.mean():.2f} | "
            f"{real.hp_std_sway_N.mean():.2f} |",
            f"| replica no-gp (mean of {len(ours)}) | {ours.hp_std_surge_N.mean():.2f} | "
            f"{ours.hp_std_sway_N.mean():.2f} |",
        ]
        cols = ["hp_std_surge_N", "hp_std_sway_N"]
        add = noise_to_add(real[cols].mean().to_numpy(), ours[cols].mean().to_numpy())
        lines += [
            "",
            f"White noise to add to the replica's measured disturbance (`flown-noise`): "
            f"{add[0]:.3f} N surge, {add[1]:.3f} N sway (std; the high-pass keeps "
            f"{white_fraction():.3f} of white noise's std at 10 Hz).",
        ]
    lines += ["", report_line(command)]
    text = "\n".join(line for line in lines if line is not None) + "\n"
    write_atomic(out / "report.md", text)
    return text


@dataclass(frozen=True)
class FlownCalibrationOptions(Options):
    """``auv-bench study flown-calibration``'s options."""

    sweep: Path | None = option(None, positional=True, help="a sweep with no-gp step logs")
    out: Path = option(Path("runs/flown-calibration"), help="the study's folder")


def run(options: FlownCalibrationOptions) -> int:
    """The calibration report."""
    words = options.command
    print(report(options.sweep, options.out, words))
    return 0


main = command_line(FlownCalibrationOptions, run, "auv-bench study flown-calibration", __doc__)
