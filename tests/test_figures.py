"""Sweep figures: files written, valid non-blank PNGs, figures skipped without their data."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmarks.report.figures import FIGURE_FILES, load_runs, make_figures

mpimg = pytest.importorskip("matplotlib.image")

_AXES = ("x", "y", "z", "mz")
TABLE_I_MASS = (14.0, 29.9, 24.7, 0.525)


def _log(method: str, n: int = 200, dt: float = 0.05, seed: int = 0) -> pd.DataFrame:
    """A synthetic step log with the columns of :func:`benchmarks.harness.runner.run_episode`."""
    rng = np.random.default_rng(seed)
    t = dt * np.arange(1, n + 1)
    ref = {"x": 2.0 * np.sin(0.3 * t), "y": np.sin(0.6 * t), "z": 0.5 + 0.0 * t}
    df = pd.DataFrame({"time": t})
    for s in ("x", "y", "z", "u", "v", "w", "psi", "r"):
        r = ref.get(s, 0.1 * np.cos(t))
        df[s] = r + 0.05 * rng.standard_normal(n)
        df[f"ref_{s}"] = r
    for c in ("X", "Y", "Z", "Mz"):
        df[c] = rng.standard_normal(n)
    df["position_error"] = np.hypot(df.x - df.ref_x, df.y - df.ref_y)
    truth = 14.0 * np.sin(0.5 * t)
    learns = method not in ("ideal", "no-gp")
    for a in _AXES:
        df[f"delta_{a}"] = truth
        df[f"delta_pred_{a}"] = truth + rng.standard_normal(n) if learns else 0.0
        df[f"delta_var_{a}"] = 0.1 if learns else np.nan
    df["mpc_ms"] = 1.0 + rng.random(n)
    df["estimator_ms"] = rng.random(n) if learns else 0.0
    df["qp_iterations"] = 1
    df["status"] = "ok"
    df["failed"] = False
    df["clipped"] = False
    df["reward"] = -df.position_error
    df["terminated"] = False
    if method.startswith("df-gp"):
        w = rng.dirichlet(np.ones(3), size=n)
        for a in ("x", "y", "z"):
            for j in range(3):
                df[f"extra_eta_{a}_{j}"] = w[:, j]
    return df


def _sweep(root: Path, methods: tuple[str, ...], seeds: tuple[int, ...] = (0,)) -> Path:
    for m in methods:
        for k in seeds:
            d = root / "runs" / m / f"seed{k}"
            d.mkdir(parents=True)
            _log(m, seed=k).to_csv(d / "steps.csv.gz", compression="gzip", index=False)
            # a finished run: its summary names its method and seed (the store's rule)
            (d / "summary.json").write_text(json.dumps({"method": m, "seed": k}))
    return root


def _check_png(path: Path) -> None:
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4) and min(img.shape[:2]) > 100
    assert float(img[..., :3].std()) > 0.0


def test_all_figures(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "sweep", ("no-gp", "gp-mpc", "df-gp"), seeds=(3, 1))
    written = make_figures(sweep, title="synthetic", mass=TABLE_I_MASS)
    out = sweep / "figures"
    assert [p.name for p in written] == list(FIGURE_FILES)
    for p in written:
        assert p.parent == out and p.is_file()
        _check_png(p)


def test_no_learning_methods(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "sweep", ("ideal", "no-gp"))
    out = tmp_path / "figs"
    names = {p.name for p in make_figures(sweep, out, mass=TABLE_I_MASS)}
    assert {"fig5_trajectories.png", "fig6_tracking_error.png"} <= names
    assert not names & {"fig3_predictions.png", "fig4_prediction_error.png", "weights_eta.png"}
    assert {p.name for p in out.iterdir()} == names
    for name in names:
        _check_png(out / name)


def test_seed_selection_and_missing(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "sweep", ("no-gp", "df-gp"), seeds=(2, 5))
    (sweep / "runs" / "gp-mpc" / "seed0").mkdir(parents=True)  # run dir without a log
    logs = load_runs(sweep)
    assert list(logs) == ["no-gp", "df-gp"]
    expected = _log("df-gp", seed=2)
    assert np.allclose(logs["df-gp"]["delta_pred_x"], expected["delta_pred_x"])
    assert list(load_runs(sweep, seed=7)) == []
    assert make_figures(sweep, tmp_path / "none", seed=7) == []
    assert make_figures(tmp_path / "absent") == []
    with pytest.raises(ValueError):
        make_figures(sweep, axis="roll")
