"""State and input constraints of a scenario, and how much each run violated them.

A scenario declares them in ``[constraints]`` (the pool scene has defaults, :data:`POOL`);
nothing here changes what a controller does: the constraints are *scored*, per run and in
the tables, the way safe-control-gym reports constraint violations beside the cost.

Keys (a margin >= 0 means satisfied; positions in the NED world frame, m):

- ``walls`` (m): the vehicle's centre at least this far inside every pool wall, margin
  ``min(1.5 - |x|, 2.5 - |y|) - walls``;
- ``surface`` (m): at least this deep, margin ``z - surface``;
- ``depth`` (m): at most this deep (the floor is at 4 m), margin ``depth - z``;
- ``tilt_deg`` (deg): the tilt (the body z axis' angle from the vertical) at most this,
  margin ``tilt_deg - tilt``;
- ``speed`` (m/s): the body speed ``|(u, v, w)|`` at most this, margin ``speed - |v|``;
- ``saturation`` (true / false): no thruster at its limit (6-DOF), no clipped wrench
  (4-DOF); margin -1 at a violated step, else 0.

Per run and constraint (:func:`constraint_metrics`): ``constraint_<key>_steps`` (control
steps in violation), ``_time_s`` (their duration, s), ``_violations`` (separate episodes of
violation: rising edges) and ``_worst_margin`` (the smallest margin, in the key's unit;
negative: violated); and ``constraint_time_s``, the time in violation of any of them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from auv_gym.env import POOL_HALF_EXTENT

__all__ = ["KEYS", "POOL", "constraint_metrics", "margins", "resolve"]

#: Every key and its kind -- a limit (float > 0 in its unit) or a switch (bool).
KEYS: dict[str, type] = {
    "walls": float,
    "surface": float,
    "depth": float,
    "tilt_deg": float,
    "speed": float,
    "saturation": bool,
}
#: The pool scene's defaults -- 0.3 m from each wall and the floor (about the hull's half
#: length), 0.2 m below the surface, 15 deg of tilt, 1 m/s, no saturation.
POOL: dict[str, float | bool] = {
    "walls": 0.3,
    "surface": 0.2,
    "depth": 3.7,
    "tilt_deg": 15.0,
    "speed": 1.0,
    "saturation": True,
}


def resolve(table: Mapping[str, Any] | None, scene: str) -> dict[str, float | bool]:
    """The constraints in force: the scene's defaults (:data:`POOL` for ``"pool"``, none in
    open water) updated by the scenario's table; ``false`` for a limit removes it.

    Raises:
        ValueError: an unknown key, a limit that is not a number > 0, a switch that is not
            true/false, or a wall constraint outside the pool.
    """
    out: dict[str, float | bool] = dict(POOL) if scene == "pool" else {}
    for key, value in (table or {}).items():
        if key not in KEYS:
            raise ValueError(f"[constraints]: unknown key {key!r}; keys: {', '.join(KEYS)}")
        if value is False:
            out.pop(key, None)
            continue
        if KEYS[key] is bool:
            if value is not True:
                raise ValueError(f"[constraints]: {key} must be true or false, got {value!r}")
        elif (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not (0 < value < math.inf)
        ):
            raise ValueError(f"[constraints]: {key} must be a number > 0 or false, got {value!r}")
        out[key] = value if KEYS[key] is bool else float(value)
    if "walls" in out and scene != "pool":
        raise ValueError("[constraints]: walls needs the pool scene (open water has none)")
    return out


def margins(log: pd.DataFrame, constraints: Mapping[str, float | bool]) -> dict[str, np.ndarray]:
    """Per constraint, its margin at every logged step (see the module docstring)."""
    x, y, z = (log[c].to_numpy(dtype=float) for c in ("x", "y", "z"))
    out: dict[str, np.ndarray] = {}
    for key, limit in constraints.items():
        if key == "walls":
            inside = np.minimum(POOL_HALF_EXTENT[0] - np.abs(x), POOL_HALF_EXTENT[1] - np.abs(y))
            out[key] = inside - float(limit)
        elif key == "surface":
            out[key] = z - float(limit)
        elif key == "depth":
            out[key] = float(limit) - z
        elif key == "tilt_deg":
            roll = log["roll"].to_numpy(dtype=float) if "roll" in log else np.zeros(len(log))
            pitch = log["pitch"].to_numpy(dtype=float) if "pitch" in log else np.zeros(len(log))
            cos_tilt = np.clip(np.cos(roll) * np.cos(pitch), -1.0, 1.0)
            out[key] = float(limit) - np.degrees(np.arccos(cos_tilt))
        elif key == "speed":
            speed = np.linalg.norm(log[["u", "v", "w"]].to_numpy(dtype=float), axis=1)
            out[key] = float(limit) - speed
        elif key == "saturation":
            column = "thrusters_saturated" if "thrusters_saturated" in log else "clipped"
            out[key] = -log[column].to_numpy(dtype=float).astype(bool).astype(float)
    return out


def constraint_metrics(
    log: pd.DataFrame, constraints: Mapping[str, float | bool], dt: float
) -> dict[str, float | int]:
    """The per-run numbers of the module docstring (``dt``: the control period, s); empty
    without constraints."""
    if not constraints:
        return {}
    out: dict[str, float | int] = {}
    any_violation = np.zeros(len(log), dtype=bool)
    for key, margin in margins(log, constraints).items():
        bad = margin < 0.0
        any_violation |= bad
        rising = int(bad[0]) + int(np.count_nonzero(bad[1:] & ~bad[:-1])) if bad.size else 0
        out[f"constraint_{key}_steps"] = int(bad.sum())
        out[f"constraint_{key}_time_s"] = float(bad.sum() * dt)
        out[f"constraint_{key}_violations"] = rising
        out[f"constraint_{key}_worst_margin"] = float(margin.min()) if margin.size else math.nan
    out["constraint_time_s"] = float(any_violation.sum() * dt)
    return out
