"""The benchmark's metrics, defined once (used by the sweep summaries and the tables).

* **Prediction error** [m/s^2] (the paper's, ``docs/authors-implementation.md``): the mean over
  the control steps after the D^1 window (``t > d1_duration``) of
  ``|predicted Delta_k - true Delta_k| / M_axis`` on the disturbed axes (averaged over
  them), with ``M_axis`` the axis' total inertia ``m - X_udot`` etc. of the *plant* (the
  authors divided by ``m = 11.4 kg`` only; dividing by the total inertia makes it the
  acceleration error). ``predicted`` is the ``Delta`` the MPC used for step k (predicted at
  its start from the measurements up to then); ``true`` is the lumped ground truth over that
  step with respect to the controller's model (``delta_model_*``: the env's ``delta`` when
  plant and model agree; under model mismatch it includes the model error the learners are
  meant to absorb) -- both sit in the same row of the step log. Per-axis values too.
* **Trajectory error** [m] (the paper's): the mean over the run of the x-y distance from the
  vehicle to the closest point of the reference *path* (not a time-synchronised error).
* **Tracking error** [m]: the time-synchronised 3-D position error (mean, RMS, max) -- the
  stricter figure.
* **Attitude** (6-DOF scenarios): max ``|roll|`` and max ``|pitch|`` [deg] over the run, the
  share of steps tilted more than 10 deg (tilt = angle of the body z axis from the vertical,
  ``acos(cos(roll) cos(pitch))``), and the share of steps with a thruster at its limit.
* **Computation** [ms]: estimator ms per step (mean, p99; the paper's column) and MPC ms
  (mean), and the number of solver failures.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from auv_gym.trajectories import Trajectory
from controllers.authors import AUTHORS_MASS
from controllers.registry import AXES

__all__ = [
    "AXES",
    "TILT_LIMIT_DEG",
    "attitude",
    "paper_prediction_error",
    "path_error",
    "prediction_error",
    "summarise",
]

TILT_LIMIT_DEG = 10.0


def prediction_error(
    log: pd.DataFrame, mass_4dof: np.ndarray, axes: tuple[str, ...], after: float
) -> dict[str, float]:
    """Mean absolute one-step prediction error per axis and averaged (m/s^2); NaN for methods
    without a prediction (all zero, e.g. the nominal MPC)."""
    out = {}
    for a in axes:
        i = AXES.index(a)
        # Row k holds the Delta the MPC used for step k and the truth measured over it.
        pred = log[f"delta_pred_{a}"].to_numpy()
        truth = log[f"delta_model_{a}" if f"delta_model_{a}" in log else f"delta_{a}"].to_numpy()
        keep = log["time"].to_numpy() > after
        if not np.any(pred[keep] != 0.0):
            out[a] = math.nan
            continue
        out[a] = float(np.mean(np.abs(pred[keep] - truth[keep])) / mass_4dof[i])
    values = [v for v in out.values() if not math.isnan(v)]
    out["mean"] = float(np.mean(values)) if values else math.nan
    return out


def paper_prediction_error(log: pd.DataFrame, axis: str = "x") -> float:
    """The authors' prediction error (m/s^2), as their ``figure8/plot_traj.py`` computed
    Table II: the mean over the whole run (the steps before D^1 is full included, where the
    prediction is 0) of ``|F - Delta_pred| / m`` on one axis (their x), with the applied
    disturbance ``F`` and the rigid mass ``m = 11.4`` kg; NaN without a prediction."""
    pred = log[f"delta_pred_{axis}"].to_numpy()
    if not np.any(pred != 0.0):
        return math.nan
    return float(np.mean(np.abs(log[f"delta_{axis}"].to_numpy() - pred)) / AUTHORS_MASS)


def path_error(log: pd.DataFrame, trajectory: Trajectory, samples: int = 20_000) -> float:
    """Mean x-y distance (m) to the closest point of the reference path, sampled densely over
    the trajectory's duration (spacing ~1 mm for the paper's lemniscate), over the steps
    whose position is finite (a run that diverged is scored on the steps flown before;
    NaN when there are none)."""
    xy = log[["x", "y"]].to_numpy(dtype=float)
    xy = xy[np.isfinite(xy).all(axis=1)]
    if not len(xy):
        return math.nan
    path = trajectory.reference(np.linspace(0.0, trajectory.duration, samples))[:, :2]
    dist, _ = cKDTree(path).query(xy)
    return float(np.mean(dist))


def attitude(log: pd.DataFrame) -> dict[str, float]:
    """Max ``|roll|``, max ``|pitch|`` (deg), share of steps tilted > ``TILT_LIMIT_DEG`` and
    share of steps with a saturated thruster (0 when the log has no such column)."""
    roll, pitch = log["roll"].to_numpy(), log["pitch"].to_numpy()
    tilt = np.degrees(np.arccos(np.clip(np.cos(roll) * np.cos(pitch), -1.0, 1.0)))
    saturated = (
        log["thrusters_saturated"].to_numpy(dtype=bool)
        if "thrusters_saturated" in log
        else np.zeros(len(log), dtype=bool)
    )
    return {
        "max_abs_roll_deg": float(np.degrees(np.max(np.abs(roll)))),
        "max_abs_pitch_deg": float(np.degrees(np.max(np.abs(pitch)))),
        "tilted_share": float(np.mean(tilt > TILT_LIMIT_DEG)),
        "saturated_share": float(np.mean(saturated)),
    }


def _p99(values: pd.Series) -> float:
    """The 99th percentile of the finite values (NaN when there are none)."""
    finite = values.to_numpy(dtype=float)
    finite = finite[np.isfinite(finite)]
    return float(np.percentile(finite, 99)) if finite.size else math.nan


def summarise(
    log: pd.DataFrame,
    trajectory: Trajectory,
    mass_4dof: np.ndarray,
    axes: tuple[str, ...],
    d1_duration: float = 10.0,
    six_dof: bool = False,
) -> tuple[dict, dict]:
    """``(metrics, timing)`` of one run: the deterministic metrics (byte-identical for the same
    seed) and the wall-clock ones; ``six_dof`` adds the attitude metrics."""
    pred = prediction_error(log, mass_4dof, axes, d1_duration)
    err = log["position_error"].to_numpy(dtype=float)
    err = err[np.isfinite(err)]  # a diverged run: the steps flown before its state blew up
    if not err.size:
        err = np.array([math.nan])
    metrics: dict[str, Any] = {
        "steps": len(log),
        "terminated": bool(log["terminated"].any()),
        "prediction_error": pred["mean"],
        **{f"prediction_error_{a}": pred[a] for a in axes},
        "prediction_error_paper": paper_prediction_error(log, axes[0]),
        "trajectory_error": path_error(log, trajectory),
        "tracking_error_mean": float(np.mean(err)),
        "tracking_error_rms": float(np.sqrt(np.mean(err**2))),
        "tracking_error_max": float(np.max(err)),
        "failures": int(log["failed"].sum()),
        "clipped_steps": int(log["clipped"].sum()),
    }
    if six_dof:
        metrics.update(attitude(log))
    if "termination_reason" in log:
        reasons = log["termination_reason"].dropna()
        metrics["termination_reason"] = str(reasons.iloc[-1]) if len(reasons) else ""
    timing = {
        # timed by the harness (act and prepare), then the controller's own breakdown
        "act_ms_mean": float(log["act_ms"].mean()) if "act_ms" in log else math.nan,
        "act_ms_p99": float(np.percentile(log["act_ms"], 99)) if "act_ms" in log else math.nan,
        "prepare_ms_mean": float(log["prepare_ms"].mean()) if "prepare_ms" in log else math.nan,
        # NaN for a method without an estimator (the nominal MPC): it has no such time
        "estimator_ms_mean": float(log["estimator_ms"].mean()),
        "estimator_ms_p99": _p99(log["estimator_ms"]),
        "mpc_ms_mean": float(log["mpc_ms"].mean()),
        "mpc_ms_p99": float(np.percentile(log["mpc_ms"], 99)),
    }
    return metrics, timing
