"""Constraint metrics (issue #39, item 6) on a hand-built log with known margins, the
scenario keys, and a short sweep whose table reports them."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from benchmarks.harness.constraints import POOL, constraint_metrics, margins, resolve


def _log(**columns) -> pd.DataFrame:
    n = len(next(iter(columns.values())))
    base = {c: np.zeros(n) for c in ("x", "y", "z", "u", "v", "w", "roll", "pitch")}
    base["z"] = np.full(n, 1.0)
    base["clipped"] = np.zeros(n, dtype=bool)
    base.update(columns)
    return pd.DataFrame(base)


def test_margins_by_hand() -> None:
    log = _log(
        x=np.array([0.0, 1.3, 1.3, 0.0, 1.25]),  # 1.5 - 1.3 - 0.3 = -0.1: violated twice
        z=np.array([1.0, 0.1, 1.0, 3.9, 1.0]),  # surface 0.1 - 0.2; depth 3.7 - 3.9
        roll=np.radians([0.0, 20.0, 0.0, 0.0, 0.0]),  # tilt 20 deg: margin -5
        u=np.array([0.6, 0.0, 0.0, 0.0, 0.0]),
        v=np.array([0.8, 0.0, 0.0, 0.0, 2.0]),  # |(0.6, 0.8)| = 1.0: on the limit
        clipped=np.array([False, False, True, False, False]),
    )
    m = margins(log, POOL)
    np.testing.assert_allclose(m["walls"], [1.2, -0.1, -0.1, 1.2, -0.05])
    np.testing.assert_allclose(m["surface"], [0.8, -0.1, 0.8, 3.7, 0.8])
    np.testing.assert_allclose(m["depth"], [2.7, 3.6, 2.7, -0.2, 2.7])
    np.testing.assert_allclose(m["tilt_deg"], [15.0, -5.0, 15.0, 15.0, 15.0])
    np.testing.assert_allclose(m["speed"], [0.0, 1.0, 1.0, 1.0, -1.0], atol=1e-12)
    np.testing.assert_array_equal(m["saturation"], [0, 0, -1, 0, 0])
    got = constraint_metrics(log, POOL, dt=0.05)
    assert got["constraint_walls_steps"] == 3 and got["constraint_walls_violations"] == 2
    assert got["constraint_walls_time_s"] == pytest.approx(0.15)
    assert got["constraint_walls_worst_margin"] == pytest.approx(-0.1)
    assert got["constraint_speed_steps"] == 1  # the limit itself is allowed
    # any violation: steps 1, 2, 3, 4 (step 0 is inside everything)
    assert got["constraint_time_s"] == pytest.approx(0.20)


def test_six_dof_saturation_uses_the_thrusters() -> None:
    log = _log(x=np.zeros(3), thrusters_saturated=np.array([True, True, False]))
    got = constraint_metrics(log, {"saturation": True}, dt=0.1)
    assert got["constraint_saturation_steps"] == 2 and got["constraint_saturation_violations"] == 1


def test_resolve_defaults_and_errors() -> None:
    assert resolve(None, "open_water") == {}
    assert resolve(None, "pool") == POOL
    pool = resolve({"speed": 0.5, "walls": False}, "pool")
    assert pool["speed"] == 0.5 and "walls" not in pool
    assert resolve({"tilt_deg": 10}, "open_water") == {"tilt_deg": 10.0}
    for bad, says in (
        ({"altitude": 1.0}, "unknown key"),
        ({"speed": -1}, "number > 0"),
        ({"speed": True}, "number > 0"),
        ({"saturation": 1}, "true or false"),
        ({"walls": 0.3}, "pool scene"),
    ):
        with pytest.raises(ValueError, match=says):
            resolve(bad, "open_water")


def test_a_sweep_reports_its_constraints(tmp_path, short_scenario) -> None:
    from benchmarks import cli

    path = short_scenario(
        methods=("no-gp",), seeds=1, extra="[constraints]\nspeed = 0.05\ntilt_deg = 30\n"
    )
    out = tmp_path / "o"
    assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1"]) == 0
    summary = json.loads((out / "runs" / "no-gp" / "seed0" / "summary.json").read_text())
    assert summary["constraint_tilt_deg_steps"] == 0  # 4-DOF: never tilted
    assert summary["constraint_tilt_deg_worst_margin"] == pytest.approx(30.0)
    steps = pd.read_csv(out / "runs" / "no-gp" / "seed0" / "steps.csv.gz")
    fast = np.linalg.norm(steps[["u", "v", "w"]].to_numpy(), axis=1) > 0.05
    assert summary["constraint_speed_steps"] == int(fast.sum())
    assert math.isclose(summary["constraint_speed_time_s"], 0.05 * int(fast.sum()))
    assert cli.main(["table", str(out)]) == 0
    text = (out / "table.md").read_text()
    assert "## Constraints" in text and "speed: s / n / worst" in text
