"""Fit of a pool scenario's nominal MPC runs against the real nominal pool runs.

    auv-bench calibrate [SCENARIO] [--seeds N] [--sensors PRESET] [--out DIR]

The nominal MPC (``no-gp``) flies SCENARIO (default ``pool-tether``) for ``--seeds`` seeds;
its step logs are compared with the authors' four real nominal-MPC runs
(``benchmarks/data/pool-recording/nominal/``, read by :mod:`benchmarks.studies.pool_recording`) on
these quantities (real: mean over the runs, with their range; sim: mean over the seeds, with
its range):

* **closest-point error** (m): mean x-y distance to the reference circle (the paper's
  trajectory error; the real runs over their first 700 rows). Target: the sim mean within
  +-30 % of the real mean.
* **Delta at the circle's frequency** (m/s^2, the recording's unit ``Delta / 13.4 kg``):
  RMS of the sinusoid at the circle's angular rate fitted by least squares to each
  body-frame axis (surge, sway) of the measured disturbance (after 5 s), combined as
  ``sqrt(rms_x^2 + rms_y^2)``. Target: within a factor 1.5.
* **residual** (m/s^2): std of the measured disturbance minus its centred moving average
  over 1 s plus one sample (11 samples at 10 Hz: odd, so the average has no delay), both
  body axes combined likewise. Target: within a factor 2.
* **along-track and radial force** (N, no target): the measured disturbance rotated to the
  **world** frame by the heading (fitted for the real runs, the state's for the sim) and
  projected on the direction of travel and on the outward radius of the reference circle,
  averaged after 5 s. The body-frame components of a force that is fixed relative to the
  path turn with the heading; these do not.

Writes ``fit.md``, ``fit.csv`` and ``fit.png`` (x-y paths about their circle centres; the
measured body-frame disturbance over time, sim and real).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd

import auv_gym  # noqa: F401  (registers the environments)
from auv_gym.env import BlueROV2Env
from auv_gym.params import get_params
from benchmarks.harness.metrics import path_error
from benchmarks.harness.options import Options, option, positive_int
from benchmarks.harness.outputs import save_figure_atomic, write_atomic
from benchmarks.harness.provenance import report_line
from benchmarks.harness.runner import base_env, run_episode
from benchmarks.harness.scenarios import load_scenario
from benchmarks.studies.pool_recording import (
    DATA_DIR,
    RECDATA_DT,
    RECDATA_MASS,
    Recording,
    along_track,
    closest_point_error,
    load_recording,
    recording_along_track,
    rotate,
)
from benchmarks.studies.replay import from_steps
from controllers.base import ControlContext
from controllers.methods import make_method

__all__ = [
    "NOMINAL_RUNS",
    "TARGETS",
    "CalibrateOptions",
    "calibrate",
    "disturbance_features",
    "real_features",
    "run",
]

#: quantity -> (kind, tolerance) -- "rel" = within +-tol relative, "factor" = within x tol.
TARGETS = {
    "closest_point_error": ("rel", 0.30),
    "delta_circle_rms": ("factor", 1.5),
    "delta_residual": ("factor", 2.0),
}
#: The real nominal-MPC runs the calibration compares with.
NOMINAL_RUNS = tuple(sorted((DATA_DIR / "nominal").glob("*.txt")))
_SKIP = 5.0  # s of start-up left out of the disturbance features


def disturbance_features(
    t: np.ndarray,
    delta: np.ndarray,
    omega: float,
    along_radial: np.ndarray | None = None,
) -> dict[str, float]:
    """Circle-frequency RMS and 1 s residual of the body-frame ``delta`` (n, 2, m/s^2)
    sampled at times ``t``; with ``along_radial`` (n, 2, N: the world-frame force along the
    travel and outward, :func:`benchmarks.studies.pool_recording.along_track`), their means."""
    keep = t > _SKIP
    t, delta = t[keep], delta[keep]
    basis = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, delta, rcond=None)
    rms = np.hypot(coef[0], coef[1]) / math.sqrt(2.0)  # per axis
    dt = float(np.median(np.diff(t)))
    window = 2 * round(0.5 / dt) + 1  # odd, so that the centred average has no delay
    smooth = pd.DataFrame(delta).rolling(window, center=True).mean().to_numpy()
    resid = np.nanstd(delta - smooth, axis=0)  # the edges, without a full window, left out
    out = {
        "delta_circle_rms": float(np.hypot(*rms)),
        "delta_circle_rms_x": float(rms[0]),
        "delta_circle_rms_y": float(rms[1]),
        "delta_residual": float(np.hypot(*resid)),
        "delta_residual_x": float(resid[0]),
        "delta_residual_y": float(resid[1]),
    }
    if along_radial is not None:
        mean = along_radial[keep].mean(axis=0)
        out |= {"force_along_track_N": float(mean[0]), "force_radial_N": float(mean[1])}
    return out


def _circle_rate(recording: Recording) -> float:
    ref = recording.reference[:, :2]
    centre = ref.mean(axis=0)
    angle = np.unwrap(np.arctan2(ref[:, 1] - centre[1], ref[:, 0] - centre[0]))
    return abs(float(np.polyfit(recording.time, angle, 1)[0]))


def recording_features(recording: Recording) -> dict[str, float]:
    """The calibration quantities of one real run."""
    split = recording_along_track(recording)
    return {
        "closest_point_error": closest_point_error(recording),
        **disturbance_features(
            recording.time, recording.delta_body / RECDATA_MASS, _circle_rate(recording), split
        ),
    }


def real_features(paths: tuple[Path, ...] = NOMINAL_RUNS) -> tuple[pd.DataFrame, list[Recording]]:
    """Per real run (rows, index = run name) its quantities, and the recordings."""
    recordings = [load_recording(p) for p in paths]
    table = pd.DataFrame(
        [recording_features(r) for r in recordings], index=[r.name for r in recordings]
    )
    return table, recordings


def _sim_run(
    scenario_name: str, seed: int, sensors: str | None
) -> tuple[pd.DataFrame, BlueROV2Env, ControlContext]:
    scenario = load_scenario(scenario_name)
    kwargs = scenario.env_kwargs()
    if sensors is not None:
        kwargs["sensors"] = sensors
    env = gym.make("auv_gym/BlueROV2-v1", **kwargs)
    params = get_params(scenario.controller_params) if scenario.controller_params else None
    context = ControlContext.from_env(env, params=params)
    steps = run_episode(env, make_method("no-gp"), seed=seed, context=context)
    base = base_env(env)
    env.close()
    return steps, base, context


def _sim_features(
    steps: pd.DataFrame, base: BlueROV2Env, context: ControlContext
) -> tuple[dict[str, float], pd.DataFrame]:
    rows = from_steps(steps, context.params, base.control_period)
    # Sampled at the recording's 10 Hz, as its logger did (the residual depends on it).
    rows = rows.iloc[:: max(1, round(RECDATA_DT / base.control_period))]
    trajectory = base.trajectory
    psi = rows["psi"].to_numpy()
    split = along_track(
        rotate(rows[["delta_x", "delta_y"]].to_numpy(), psi),  # body -> world
        rotate(rows[["u", "v"]].to_numpy(), psi),
        rows[["x", "y"]].to_numpy(),
        np.asarray(getattr(trajectory, "centre", (0.0, 0.0)), dtype=float),
    )
    features = {
        "closest_point_error": path_error(steps, trajectory),
        **disturbance_features(
            rows["time"].to_numpy(),
            rows[["delta_x", "delta_y"]].to_numpy() / RECDATA_MASS,
            2.0 * math.pi / trajectory.period,  # type: ignore[attr-defined]  # Circle, Lemniscate
            split,
        ),
    }
    return features, rows


def _met(quantity: str, ratio: float) -> str:
    target = TARGETS.get(quantity)
    if target is None:
        return ""
    kind, tol = target
    ok = abs(ratio - 1.0) <= tol if kind == "rel" else 1.0 / tol <= ratio <= tol
    return "yes" if ok else "no"


def calibrate(
    scenario_name: str = "pool-tether",
    seeds: int = 3,
    sensors: str | None = None,
    out: Path | None = None,
    command: str = "",
) -> pd.DataFrame:
    """Fit table: per quantity the sim mean (min, max over seeds), the real mean (min, max
    over the nominal runs), their ratio, the target and whether it is met."""
    real, recordings = real_features()
    sims, first = [], None
    for seed in range(seeds):
        steps, base, context = _sim_run(scenario_name, seed, sensors)
        features, rows = _sim_features(steps, base, context)
        sims.append(features)
        if first is None:
            first = (steps, rows)
    sim = pd.DataFrame(sims)
    table = []
    for quantity in real.columns:
        target = TARGETS.get(quantity)
        ratio = sim[quantity].mean() / real[quantity].mean()
        table.append(
            {
                "quantity": quantity,
                "sim": float(sim[quantity].mean()),
                "sim_min": float(sim[quantity].min()),
                "sim_max": float(sim[quantity].max()),
                "real": float(real[quantity].mean()),
                "real_min": float(real[quantity].min()),
                "real_max": float(real[quantity].max()),
                "ratio": float(ratio),
                "target": ""
                if target is None
                else (f"+-{target[1]:.0%}" if target[0] == "rel" else f"x{target[1]:g}"),
                "met": _met(quantity, ratio),
            }
        )
    table = pd.DataFrame(table)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(out / "fit.csv", table.to_csv(index=False, float_format="%.6g"))
        write_atomic(out / "fit.md", _markdown(table, real, scenario_name, seeds, sensors, command))
        assert first is not None  # seed 0 ran (no seeds: no sim columns, a KeyError above)
        _plot(
            first, recordings[list(real.index).index("real_nogp1")], out / "fit.png", scenario_name
        )
    return table


def _markdown(
    table: pd.DataFrame,
    real: pd.DataFrame,
    scenario: str,
    seeds: int,
    sensors: str | None,
    command: str,
) -> str:
    lines = [
        f"# Calibration of `{scenario}` against the real nominal pool runs",
        "",
        f"Command: `{command}`." if command else "",
        f"Nominal MPC (no-gp), {seeds} seeds, sensors {sensors or 'as in the scenario'}; real "
        f"= the {len(real)} nominal-MPC runs of the authors ({', '.join(real.index)}). Each "
        "cell: mean [min, max]. Circle RMS and residual: body-frame measured disturbance in the "
        "recording's unit, Delta / 13.4 kg (m/s^2); along-track / radial: the measured "
        "disturbance rotated to the world frame, N (negative along-track: against the travel).",
        "",
        "| quantity | sim | real | sim / real | target | met |",
        "|---|---:|---:|---:|---|---|",
    ]
    for r in table.itertuples():
        lines.append(
            f"| {r.quantity} | {r.sim:.4g} [{r.sim_min:.4g}, {r.sim_max:.4g}] | {r.real:.4g} "
            f"[{r.real_min:.4g}, {r.real_max:.4g}] | {r.ratio:.3g} | {r.target} | {r.met} |"
        )
    lines += ["", "Real runs, each:", "", "| run | " + " | ".join(real.columns) + " |"]
    lines.append("|---|" + "---:|" * len(real.columns))
    for name, r in real.iterrows():
        lines.append(f"| {name} | " + " | ".join(f"{v:.4g}" for v in r) + " |")
    lines += ["", report_line(command)]
    return "\n".join(lines) + "\n"


def _plot(
    sim: tuple[pd.DataFrame, pd.DataFrame], real: Recording, path: Path, scenario: str
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, rows = sim
    fig = plt.figure(figsize=(12, 7))
    ax = fig.add_subplot(1, 2, 1)
    ref = real.reference[:, :2]
    c_real = ref.mean(axis=0)
    c_sim = steps[["ref_x", "ref_y"]].to_numpy().mean(axis=0)
    ax.plot(ref[:, 1] - c_real[1], ref[:, 0] - c_real[0], "k--", lw=1, label="reference")
    pos = real.position[:, :2] - c_real
    ax.plot(pos[:, 1], pos[:, 0], lw=1, label=f"real ({real.name})")
    ax.plot(steps["y"] - c_sim[1], steps["x"] - c_sim[0], lw=1, label=f"sim ({scenario})")
    ax.set_aspect("equal")
    ax.set_xlabel("y - centre [m] (world)")
    ax.set_ylabel("x - centre [m] (world)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    for k, axis in enumerate(("surge", "sway")):
        a = fig.add_subplot(2, 2, 2 + 2 * k)
        a.plot(real.time, real.delta_body[:, k] / RECDATA_MASS, lw=0.8, label="real")
        a.plot(rows["time"], rows[f"delta_{'xy'[k]}"] / RECDATA_MASS, lw=0.8, label="sim")
        a.set_ylabel(f"Delta {axis} (body) / 13.4 kg [m/s²]")
        a.grid(alpha=0.3)
        if k == 0:
            a.legend(fontsize=8)
        else:
            a.set_xlabel("time [s]")
    fig.suptitle(f"{scenario} (nominal MPC) against the real nominal pool runs")
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=110)


@dataclass(frozen=True)
class CalibrateOptions(Options):
    """``auv-bench calibrate``'s options."""

    scenario: str = option("pool-tether", positional=True, help="the pool scenario to fit")
    seeds: int = option(3, type=positive_int, help="sim seeds")
    sensors: str | None = option(
        None, help="sensor preset replacing the scenario's (e.g. bluerov2)"
    )
    out: Path | None = option(None, help="default runs/calibration/SCENARIO[-SENSORS]")


def run(options: CalibrateOptions) -> int:
    """The fit table of the scenario's nominal runs against the real ones; printed."""
    name = Path(options.scenario).stem + (f"-{options.sensors}" if options.sensors else "")
    out = options.out or Path("runs") / "calibration" / name
    calibrate(options.scenario, options.seeds, options.sensors, out, options.command)
    print((out / "fit.md").read_text())
    return 0
