"""Fit of a pool scenario's nominal MPC run against the real pool recording.

    auv-bench calibrate [SCENARIO] [--seeds N] [--sensors PRESET] [--out DIR]

The nominal MPC (``no-gp``) flies SCENARIO (default ``pool-tether``) for ``--seeds`` seeds;
its step logs are compared with the authors' real nominal-MPC run
(``benchmarks/data/pool-recording/real_nogp1.txt``) on the three calibration quantities of
the pool experiment, each in the recording's unit (measured ``Delta / 13.4 kg``, m/s^2):

* **closest-point error** (m): mean x-y distance to the reference circle (the paper's
  trajectory error; real: 0.0593 m over the recording's first 700 rows). Target: within
  +-30 % of the real value.
* **Delta at the circle's frequency** (m/s^2): RMS of the sinusoid at the circle's angular
  rate fitted by least squares to each axis of the measured disturbance (after 5 s), the
  two horizontal axes combined as ``sqrt(rms_x^2 + rms_y^2)`` (independent of the heading).
  Target: within a factor 1.5. The simulated disturbance is sampled at the recording's
  10 Hz.
* **residual** (m/s^2): std of the measured disturbance minus its centred moving average
  over 1 s plus one sample (11 samples at 10 Hz: odd, so the average has no delay), axes
  combined likewise. Target: within a factor 2.

Also listed (no target): per-axis values and the phase of each axis' disturbance relative to
that axis' position on the circle, which tells a pull toward a fixed anchor (same phase on
both axes' magnitude) from a force that turns with the vehicle.

Writes ``fit.md``, ``fit.csv`` and ``fit.png`` (x-y paths about their circle centres; the
measured disturbance over time, sim and real).
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd

import auv_gym  # noqa: F401  (registers the environments)
from auv_gym.params import get_params
from benchmarks.metrics import path_error
from benchmarks.replay import POOL_RECORDING, RECDATA_MASS, from_steps, load_log
from benchmarks.runner import run_episode
from benchmarks.scenarios import load_scenario
from benchmarks.sweep import save_figure_atomic, write_atomic
from controllers.base import ControlContext
from controllers.methods import make_method

__all__ = ["TARGETS", "calibrate", "disturbance_features", "real_features"]

#: quantity -> (kind, tolerance): "rel" = within +-tol relative, "factor" = within x tol.
TARGETS = {
    "closest_point_error": ("rel", 0.30),
    "delta_circle_rms": ("factor", 1.5),
    "delta_residual": ("factor", 2.0),
}
_SKIP = 5.0  # s of start-up left out of the disturbance features
_REAL_DT = 0.1  # s, the recording's sampling period


def disturbance_features(
    t: np.ndarray, delta: np.ndarray, omega: float, position: np.ndarray | None = None
) -> dict[str, float]:
    """Circle-frequency RMS and 1 s residual of ``delta`` (n, 2) sampled at times ``t``; with
    the x-y ``position`` (n, 2), also the phase (deg) of each axis' disturbance ahead of that
    axis' position on the circle (0: pointing outward from the centre, 180: inward)."""
    keep = t > _SKIP
    t, delta = t[keep], delta[keep]
    basis = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, delta, rcond=None)
    rms = np.hypot(coef[0], coef[1]) / math.sqrt(2.0)  # per axis
    phases = {}
    if position is not None:
        pcoef, *_ = np.linalg.lstsq(basis, position[keep], rcond=None)
        for i, axis in enumerate(("x", "y")):
            # a cos + b sin = A cos(omega t - phi), phi = atan2(b, a): the lag of each signal
            lead = math.atan2(pcoef[1, i], pcoef[0, i]) - math.atan2(coef[1, i], coef[0, i])
            phases[f"delta_phase_{axis}_deg"] = math.degrees(
                (lead + math.pi) % (2 * math.pi) - math.pi
            )
    dt = float(np.median(np.diff(t)))
    window = 2 * round(0.5 / dt) + 1  # odd, so that the centred average has no delay
    smooth = pd.DataFrame(delta).rolling(window, center=True).mean().to_numpy()
    resid = np.nanstd(delta - smooth, axis=0)  # the edges, without a full window, left out
    return {
        "delta_circle_rms": float(np.hypot(*rms)),
        "delta_circle_rms_x": float(rms[0]),
        "delta_circle_rms_y": float(rms[1]),
        "delta_residual": float(np.hypot(*resid)),
        "delta_residual_x": float(resid[0]),
        "delta_residual_y": float(resid[1]),
        **phases,
    }


def real_features(path: Path = POOL_RECORDING) -> tuple[dict[str, float], pd.DataFrame, float]:
    """The recording's quantities, its rows, and the circle's angular rate (rad/s)."""
    from scipy.spatial import cKDTree

    d = load_log(path, "recdata").data
    ref = d[["ref_x", "ref_y"]].to_numpy()
    centre = ref.mean(axis=0)
    angle = np.unwrap(np.arctan2(ref[:, 1] - centre[1], ref[:, 0] - centre[0]))
    omega = abs(float(np.polyfit(d["time"], angle, 1)[0]))
    first = d.iloc[:700]
    dense = np.concatenate(
        [np.linspace(a, b, 20, endpoint=False) for a, b in itertools.pairwise(ref)]
    )
    dist, _ = cKDTree(dense).query(first[["x", "y"]].to_numpy())
    delta = d[["delta_x", "delta_y"]].to_numpy() / RECDATA_MASS
    out = {
        "closest_point_error": float(np.mean(dist)),
        **disturbance_features(d["time"].to_numpy(), delta, omega, d[["x", "y"]].to_numpy()),
    }
    return out, d, omega


def _sim_run(scenario_name: str, seed: int, sensors: str | None):
    scenario = load_scenario(scenario_name)
    kwargs = scenario.env_kwargs()
    if sensors is not None:
        kwargs.pop("sensor_noise", None)
        kwargs["sensors"] = sensors
    env = gym.make("auv_gym/BlueROV2-v0", **kwargs)
    params = get_params(scenario.controller_params) if scenario.controller_params else None
    context = ControlContext.from_env(env, params=params)
    steps = run_episode(env, make_method("no-gp"), seed=seed, context=context)
    base = env.unwrapped
    env.close()
    return steps, base, context


def calibrate(
    scenario_name: str = "pool-tether",
    seeds: int = 3,
    sensors: str | None = None,
    out: Path | None = None,
    command: str = "",
) -> pd.DataFrame:
    """Fit table (quantity, sim mean over seeds, real, ratio, target, met)."""
    real, real_rows, _ = real_features()
    sims, first_steps = [], None
    for seed in range(seeds):
        steps, base, context = _sim_run(scenario_name, seed, sensors)
        rows = from_steps(steps, context.params, base.control_period)
        # Sampled at the recording's 10 Hz, as its logger did (the residual depends on it).
        rows = rows.iloc[:: max(1, round(_REAL_DT / base.control_period))]
        omega = 2.0 * math.pi / base.trajectory.period
        delta = rows[["delta_x", "delta_y"]].to_numpy() / RECDATA_MASS
        sims.append(
            {
                "closest_point_error": path_error(steps, base.trajectory),
                **disturbance_features(
                    rows["time"].to_numpy(), delta, omega, rows[["x", "y"]].to_numpy()
                ),
            }
        )
        if first_steps is None:
            first_steps = (steps, rows, base.trajectory)
    sim = pd.DataFrame(sims).mean()
    table = []
    for quantity in real:
        target = TARGETS.get(quantity)
        ratio = sim[quantity] / real[quantity]
        met = None
        if target is not None:
            kind, tol = target
            met = abs(ratio - 1.0) <= tol if kind == "rel" else 1.0 / tol <= ratio <= tol
        table.append(
            {
                "quantity": quantity,
                "sim": float(sim[quantity]),
                "real": real[quantity],
                "ratio": float(ratio),
                "target": ""
                if target is None
                else (f"+-{target[1]:.0%}" if target[0] == "rel" else f"x{target[1]:g}"),
                "met": "" if met is None else ("yes" if met else "no"),
            }
        )
    table = pd.DataFrame(table)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(out / "fit.csv", table.to_csv(index=False, float_format="%.6g"))
        write_atomic(out / "fit.md", _markdown(table, scenario_name, seeds, sensors, command))
        _plot(first_steps, real_rows, out / "fit.png", scenario_name)
    return table


def _markdown(
    table: pd.DataFrame, scenario: str, seeds: int, sensors: str | None, command: str
) -> str:
    lines = [
        f"# Calibration of `{scenario}` against the real pool run",
        "",
        f"Command: `{command}`." if command else "",
        f"Nominal MPC (no-gp), {seeds} seeds (sim = mean), sensors "
        f"{sensors or 'as in the scenario'}; real = `real_nogp1.txt` (the authors' "
        "nominal-MPC pool run). Disturbances in the recording's unit, Delta / 13.4 kg "
        "(m/s^2).",
        "",
        "| quantity | sim | real | sim / real | target | met |",
        "|---|---:|---:|---:|---|---|",
    ]
    for r in table.itertuples():
        compare = (
            f"{(r.sim - r.real + 180) % 360 - 180:+.0f} deg apart"
            if "phase" in r.quantity
            else f"{r.ratio:.3g}"
        )
        lines.append(
            f"| {r.quantity} | {r.sim:.4g} | {r.real:.4g} | {compare} | {r.target} | {r.met} |"
        )
    return "\n".join(lines) + "\n"


def _plot(sim, real_rows: pd.DataFrame, path: Path, scenario: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, rows, _trajectory = sim
    fig = plt.figure(figsize=(12, 7))
    ax = fig.add_subplot(1, 2, 1)
    ref = real_rows[["ref_x", "ref_y"]].to_numpy()
    c_real = ref.mean(axis=0)
    c_sim = steps[["ref_x", "ref_y"]].to_numpy().mean(axis=0)
    ax.plot(ref[:, 1] - c_real[1], ref[:, 0] - c_real[0], "k--", lw=1, label="reference")
    ax.plot(real_rows["y"] - c_real[1], real_rows["x"] - c_real[0], lw=1, label="real")
    ax.plot(steps["y"] - c_sim[1], steps["x"] - c_sim[0], lw=1, label=f"sim ({scenario})")
    ax.set_aspect("equal")
    ax.set_xlabel("y east - centre [m]")
    ax.set_ylabel("x north - centre [m]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    for k, axis in enumerate(("x", "y")):
        a = fig.add_subplot(2, 2, 2 + 2 * k)
        a.plot(real_rows["time"], real_rows[f"delta_{axis}"] / RECDATA_MASS, lw=0.8, label="real")
        a.plot(rows["time"], rows[f"delta_{axis}"] / RECDATA_MASS, lw=0.8, label="sim")
        a.set_ylabel(f"Delta {axis} / 13.4 kg [m/s²]")
        a.grid(alpha=0.3)
        if k == 0:
            a.legend(fontsize=8)
        else:
            a.set_xlabel("time [s]")
    fig.suptitle(f"{scenario} (nominal MPC) against the real pool run")
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=110)
