"""Identification of the unmodelled body-frame force in real nominal-MPC recordings.

    auv-bench identify [LOG ...] [--out DIR]

The authors' logger wrote the measured disturbance relative to *their* controller's model
(``pool_recording`` README): ``Delta = M a - (tau_cmd + C(nu) nu + D(nu) nu)``, per body axis
(surge, sway). Whatever the real vehicle felt that this model lacks is in ``Delta``. Two
physical hypotheses compete, each with its candidate models (per axis, with an intercept
``c`` that absorbs constant offsets such as the logger's hand-set IMU offsets of
+-0.15 m/s^2):

* **drag** (tether, wall effects, a hull more damped than the model):
  ``linear`` ``c + b v``; ``linear_quadratic`` ``c + b v + q |v| v``; ``coulomb``
  ``c + f sign(v)``; ``linear_coulomb`` ``c + b v + f sign(v)``.
* **thrust shortfall** (the T200s give ``(1 - s)`` times the command): then
  ``Delta = -s tau_cmd``, and with the logged relation for ``tau_cmd`` this is
  ``Delta = k n`` with ``n = M a - D(nu) nu`` (the force the model needs for the measured
  motion; ``C(nu) nu`` is zero at the held heading, ``r`` = 0) and ``k = -s / (1 - s)``;
  model ``thrust_shortfall``: ``c + k n``, reported with ``s = k / (k - 1)``. The
  acceleration ``a`` is not logged: it is differentiated from the 0.001 m/s-quantised
  twist (Savitzky-Golay, 1.1 s window, order 2), and the report says how large its noise
  is against the signal.

The model's constants are the authors' logger's (m = 13.4 kg, ``X_udot = -2.6``,
``Y_vdot = -18.5``, ``X_u = -0.09``, ``Y_v = -0.26``, ``X_uc = -34.96``, ``Y_vc = -103.25``).
Rows after the first 5 s are used.

Per model and axis: coefficients of the fit pooled over the runs, with 95 % CIs from a
moving-block bootstrap (5 s blocks, resampled within each run) and from a bootstrap over
runs; the per-run fits; R^2 per run; and the leave-one-run-out RMSE (fit on the other runs,
predict the held-out one's Delta, N).

**Model-selection rule (stated before it is applied):** per axis, the model with the lowest
leave-one-run-out RMSE; a model with fewer coefficients is preferred to it when its RMSE is
within 2 % of that lowest one. The data favour a *hypothesis* (drag vs thrust shortfall)
when the best model of one has a leave-one-run-out RMSE at least 10 % below the best of the
other on both axes; otherwise the report says they cannot tell them apart.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.signal import savgol_filter

from benchmarks.harness.options import Options, option
from benchmarks.harness.outputs import save_figure_atomic, write_atomic
from benchmarks.harness.provenance import report_line
from benchmarks.studies.pool_recording import DATA_DIR, RECDATA_DT, Recording, load_recording

__all__ = [
    "LOGGER_MODEL",
    "MODELS",
    "SELECTION_RULE",
    "IdentifyOptions",
    "Model",
    "acceleration",
    "default_logs",
    "identify",
    "linear_drag",
    "regressors",
    "run",
    "select",
]

#: The authors' logger's model, per body axis (surge, sway) -- total inertia (kg), linear and
#: quadratic damping (N s/m, N s^2/m^2).
LOGGER_MODEL = {
    "inertia": np.array([13.4 + 2.6, 13.4 + 18.5]),
    "linear": np.array([-0.09, -0.26]),
    "quadratic": np.array([-34.96, -103.25]),
}
AXES = ("surge", "sway")
SKIP = 5.0  # s
BLOCK = 5.0  # s, moving-block bootstrap
N_BOOT = 400
SELECTION_RULE = (
    "per axis the lowest leave-one-run-out RMSE; fewer coefficients preferred within 2 %; "
    "a hypothesis favoured when its best model is >= 10 % better on both axes"
)
_SIMPLER_WITHIN = 0.02
_HYPOTHESIS_MARGIN = 0.10


@dataclass(frozen=True)
class Model:
    """A candidate: its hypothesis, coefficient names, and ``columns(v, n) -> (rows, k)``
    (``v`` the body velocity, ``n`` the model's needed force, per axis)."""

    hypothesis: str
    names: tuple[str, ...]
    columns: Callable[[np.ndarray, np.ndarray], np.ndarray]


def _ones(v: np.ndarray) -> np.ndarray:
    return np.ones_like(v)


MODELS: dict[str, Model] = {
    "linear": Model("drag", ("c", "b"), lambda v, _n: np.column_stack([_ones(v), v])),
    "linear_quadratic": Model(
        "drag", ("c", "b", "q"), lambda v, _n: np.column_stack([_ones(v), v, np.abs(v) * v])
    ),
    "coulomb": Model("drag", ("c", "f"), lambda v, _n: np.column_stack([_ones(v), np.sign(v)])),
    "linear_coulomb": Model(
        "drag", ("c", "b", "f"), lambda v, _n: np.column_stack([_ones(v), v, np.sign(v)])
    ),
    "thrust_shortfall": Model(
        "thrust shortfall", ("c", "k"), lambda v, n: np.column_stack([_ones(v), n])
    ),
}


def acceleration(twist: np.ndarray, dt: float = RECDATA_DT) -> np.ndarray:
    """Body acceleration (n, 2) m/s^2 from the quantised twist: Savitzky-Golay derivative,
    11 samples (1.1 s at 10 Hz), order 2."""
    return savgol_filter(twist, 11, 2, deriv=1, delta=dt, axis=0)


@dataclass(frozen=True)
class _Run:
    name: str
    y: np.ndarray  # (n, 2) measured Delta, N, body
    v: np.ndarray  # (n, 2) twist, m/s, body
    n: np.ndarray  # (n, 2) the model's needed force, N, body
    a: np.ndarray  # (n, 2) differentiated acceleration, m/s^2


def _run(recording: Recording) -> _Run:
    v = recording.twist[:, :2]
    a = acceleration(v)
    m = LOGGER_MODEL
    needed = m["inertia"] * a - (m["linear"] + m["quadratic"] * np.abs(v)) * v
    keep = recording.time > SKIP
    return _Run(recording.name, recording.delta_body[keep], v[keep], needed[keep], a[keep])


def linear_drag(recording: Recording) -> np.ndarray:
    """The run's own fit of the ``linear`` model: ``b`` (2,) N s/m, body surge and sway."""
    run = _run(recording)
    return np.array([_fit(MODELS["linear"], [run], axis)[1] for axis in range(len(AXES))])


def regressors(model: Model, run: _Run, axis: int) -> np.ndarray:
    """The design matrix of ``model`` for one run and body axis."""
    return model.columns(run.v[:, axis], run.n[:, axis])


def _fit(model: Model, runs: Sequence[_Run], axis: int) -> np.ndarray:
    x = np.vstack([regressors(model, r, axis) for r in runs])
    y = np.concatenate([r.y[:, axis] for r in runs])
    return np.linalg.lstsq(x, y, rcond=None)[0]


def _r2(model: Model, run: _Run, axis: int, coef: np.ndarray) -> float:
    y = run.y[:, axis]
    resid = y - regressors(model, run, axis) @ coef
    return float(1.0 - np.var(resid) / np.var(y))


def _block_bootstrap(
    model: Model, runs: Sequence[_Run], axis: int, rng: np.random.Generator
) -> np.ndarray:
    """Coefficients (N_BOOT, k): 5 s blocks drawn with replacement within each run."""
    block = round(BLOCK / RECDATA_DT)
    designs = [regressors(model, r, axis) for r in runs]
    targets = [r.y[:, axis] for r in runs]
    out = []
    for _ in range(N_BOOT):
        xs, ys = [], []
        for x, y in zip(designs, targets, strict=True):
            n_blocks = max(1, len(y) // block)
            starts = rng.integers(0, len(y) - block + 1, size=n_blocks)
            idx = (starts[:, None] + np.arange(block)).ravel()
            xs.append(x[idx])
            ys.append(y[idx])
        out.append(np.linalg.lstsq(np.vstack(xs), np.concatenate(ys), rcond=None)[0])
    return np.array(out)


def _run_bootstrap(
    model: Model, runs: Sequence[_Run], axis: int, rng: np.random.Generator
) -> np.ndarray:
    """Coefficients (N_BOOT, k): runs drawn with replacement."""
    return np.array(
        [
            _fit(model, [runs[i] for i in rng.integers(0, len(runs), len(runs))], axis)
            for _ in range(N_BOOT)
        ]
    )


def _loro(model: Model, runs: Sequence[_Run], axis: int) -> float:
    """Leave-one-run-out RMSE (N), pooled over the held-out rows."""
    if len(runs) < 2:
        return float("nan")
    sq, count = 0.0, 0
    for i, held in enumerate(runs):
        coef = _fit(model, [r for j, r in enumerate(runs) if j != i], axis)
        resid = held.y[:, axis] - regressors(model, held, axis) @ coef
        sq += float(np.sum(resid**2))
        count += resid.size
    return float(np.sqrt(sq / count))


def select(loro: pd.DataFrame) -> tuple[dict[str, str], str]:
    """Apply :data:`SELECTION_RULE` to a table of LORO RMSE (index model, columns axes):
    the chosen model per axis and the verdict on the hypotheses."""
    chosen = {}
    for axis in loro.columns:
        col = loro[axis].dropna()
        best = col.min()
        near = [m for m in col.index if col[m] <= best * (1.0 + _SIMPLER_WITHIN)]
        chosen[axis] = min(near, key=lambda m: (len(MODELS[m].names), col[m]))
    best_of = {
        h: loro.loc[[m for m in loro.index if MODELS[m].hypothesis == h]].min()
        for h in ("drag", "thrust shortfall")
    }
    verdict = "the data cannot tell drag from a thrust shortfall"
    for h, other in (("drag", "thrust shortfall"), ("thrust shortfall", "drag")):
        if bool((best_of[h] <= (1.0 - _HYPOTHESIS_MARGIN) * best_of[other]).all()):
            verdict = f"the data favour {h}"
    return chosen, verdict


def identify(
    paths: Sequence[Path], out: Path | None = None, command: str = "", seed: int = 0
) -> dict[str, object]:
    """Fit every model of :data:`MODELS` to the recordings ``paths``; write ``report.md``,
    ``coefficients.csv``, ``per_run.csv`` and ``identify.png`` into ``out`` when given."""
    recordings = [load_recording(p) for p in paths]
    runs = [_run(r) for r in recordings]
    rng = np.random.default_rng(seed)
    coef_rows, run_rows, loro = [], [], {}
    for name, model in MODELS.items():
        for axis, axis_name in enumerate(AXES):
            pooled = _fit(model, runs, axis)
            blocks = _block_bootstrap(model, runs, axis, rng)
            by_run = _run_bootstrap(model, runs, axis, rng) if len(runs) > 1 else None
            loro[(name, axis_name)] = _loro(model, runs, axis)
            for k, coef_name in enumerate(model.names):
                row = {
                    "model": name,
                    "axis": axis_name,
                    "coefficient": coef_name,
                    "value": pooled[k],
                    "block_lo": np.percentile(blocks[:, k], 2.5),
                    "block_hi": np.percentile(blocks[:, k], 97.5),
                }
                if by_run is not None:
                    row |= {
                        "runs_lo": np.percentile(by_run[:, k], 2.5),
                        "runs_hi": np.percentile(by_run[:, k], 97.5),
                    }
                coef_rows.append(row)
            for run in runs:
                own = _fit(model, [run], axis)
                run_rows.append(
                    {
                        "model": name,
                        "axis": axis_name,
                        "run": run.name,
                        **{f"own_{c}": own[k] for k, c in enumerate(model.names)},
                        "r2_own": _r2(model, run, axis, own),
                        "r2_pooled": _r2(model, run, axis, pooled),
                    }
                )
    coefficients, per_run = pd.DataFrame(coef_rows), pd.DataFrame(run_rows)
    loro_table = pd.Series(loro).unstack()[list(AXES)].loc[list(MODELS)]
    chosen, verdict = select(loro_table) if len(runs) > 1 else ({}, "one run: no selection")
    accel = _acceleration_noise(runs)
    result = {
        "collinearity": collinearity(recordings),
        "coefficients": coefficients,
        "per_run": per_run,
        "loro": loro_table,
        "chosen": chosen,
        "verdict": verdict,
        "acceleration": accel,
    }
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(
            out / "coefficients.csv", coefficients.to_csv(index=False, float_format="%.6g")
        )
        write_atomic(out / "per_run.csv", per_run.to_csv(index=False, float_format="%.6g"))
        write_atomic(out / "report.md", _markdown(result, recordings, command))
        _plot(runs, coefficients, out / "identify.png")
    return result


def collinearity(recordings: Sequence[Recording]) -> pd.DataFrame:
    """Per run and body axis, how far a velocity term and a position term can be told apart
    on the circle: ``r2_v_on_position``, the R^2 of the body velocity on ``[1, cos phi,
    sin phi]`` (``phi``: the angle of the measured position about the reference circle's
    centre, world x-y frame; a tether pull that depends on where the vehicle is on the
    circle is a function of ``phi``); ``r2_linear`` / ``b_linear``, the own fit of
    ``c + b v``; ``r2_with_position`` / ``b_with_position``, the same with ``cos phi`` and
    ``sin phi`` added. Rows after :data:`SKIP` s."""
    rows = []
    for rec in recordings:
        keep = rec.time > SKIP
        centre = rec.reference[:, :2].mean(axis=0)
        offset = rec.position[keep, :2] - centre
        phi = np.arctan2(offset[:, 1], offset[:, 0])
        pos = np.column_stack([np.ones(phi.size), np.cos(phi), np.sin(phi)])
        for axis, name in enumerate(AXES):
            v, y = rec.twist[keep, axis], rec.delta_body[keep, axis]

            def r2(x: np.ndarray, target: np.ndarray) -> tuple[float, np.ndarray]:
                coef = np.linalg.lstsq(x, target, rcond=None)[0]
                return float(1.0 - np.var(target - x @ coef) / np.var(target)), coef

            r2_vp, _ = r2(pos, v)
            r2_lin, lin = r2(np.column_stack([np.ones(v.size), v]), y)
            r2_both, both = r2(np.column_stack([pos, v]), y)
            rows.append(
                {
                    "run": rec.name,
                    "axis": name,
                    "r2_v_on_position": r2_vp,
                    "r2_linear": r2_lin,
                    "b_linear": float(lin[1]),
                    "r2_with_position": r2_both,
                    "b_with_position": float(both[3]),
                }
            )
    return pd.DataFrame(rows)


def _across_runs_md(per_run: pd.DataFrame, coef: pd.DataFrame, col: pd.DataFrame) -> list[str]:
    """The linear model's b: the within-run intervals beside the across-run one (Student t
    over the per-run fits), and the collinearity of velocity and position."""
    from scipy import stats

    lines = [
        "## Within-run and across-run intervals of b; velocity against position",
        "",
        "The block-bootstrap interval resamples 5 s blocks *within* runs and the run bootstrap "
        "resamples four runs: both describe these runs, not the next one. Across runs: the "
        "per-run own fits, their range and a Student-t 95 % interval over them (n = number of "
        "runs).",
        "",
        "| axis | pooled b | CI blocks (within runs) | CI runs (bootstrap) | per-run b | "
        "across-run t interval |",
        "|---|---:|---|---|---|---|",
    ]
    for axis in AXES:
        b = per_run[(per_run.model == "linear") & (per_run.axis == axis)].own_b.to_numpy()
        row = coef[(coef.model == "linear") & (coef.axis == axis) & (coef.coefficient == "b")]
        if row.empty or b.size < 2:
            continue
        r = row.iloc[0]
        half = stats.t.ppf(0.975, b.size - 1) * b.std(ddof=1) / np.sqrt(b.size)
        lines.append(
            f"| {axis} | {r.value:.4g} | {_fmt_ci(r, 'block')} | {_fmt_ci(r, 'runs')} | "
            f"{b.min():.4g} ... {b.max():.4g} | [{b.mean() - half:.4g}, {b.mean() + half:.4g}] |"
        )
    lines += [
        "",
        "On the circle the body velocity is nearly a function of where the vehicle is: R^2 of "
        "v on (1, cos phi, sin phi), phi the position's angle about the circle's centre. A "
        "linear drag b v and a position-dependent pull (a tether tied to one side) are then "
        "nearly collinear; adding the position terms to c + b v:",
        "",
        "| run | axis | R^2 v on position | R^2 c + b v | b | R^2 with position | b with "
        "position |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in col.itertuples():
        lines.append(
            f"| {r.run} | {r.axis} | {r.r2_v_on_position:.2f} | {r.r2_linear:.2f} | "
            f"{r.b_linear:.4g} | {r.r2_with_position:.2f} | {r.b_with_position:.4g} |"
        )
    lines += [
        "",
        "These runs cannot tell a linear drag from a position-dependent pull: a test that "
        "can needs other speeds, both directions and other headings (docs/pool-protocol.md).",
        "",
    ]
    return lines


def _acceleration_noise(runs: Sequence[_Run]) -> dict[str, float]:
    """How well the differentiated acceleration works: its std against the circle's
    centripetal acceleration (v^2 / R at R = 0.5 m) and the quantisation's own floor."""
    a = np.vstack([r.a for r in runs])
    speed = np.concatenate([np.linalg.norm(r.v, axis=1) for r in runs])
    # A Savitzky-Golay derivative of uniform quantisation noise (step 1 mm/s): std of the
    # filter's output for white noise of std q / sqrt(12).
    weights = savgol_filter(np.eye(11)[5], 11, 2, deriv=1, delta=RECDATA_DT)
    floor = 0.001 / np.sqrt(12.0) * float(np.sqrt(np.sum(weights**2)))
    return {
        "std_surge": float(np.std(a[:, 0])),
        "std_sway": float(np.std(a[:, 1])),
        "centripetal": float(np.mean(speed) ** 2 / 0.5),
        "quantisation_floor": floor,
    }


def _fmt_ci(r: pd.Series, kind: str) -> str:
    lo, hi = r.get(f"{kind}_lo"), r.get(f"{kind}_hi")
    return "-" if lo is None or pd.isna(lo) else f"[{lo:.4g}, {hi:.4g}]"


def _markdown(result: dict, recordings: Sequence[Recording], command: str) -> str:
    coef, per_run, loro = result["coefficients"], result["per_run"], result["loro"]
    acc = result["acceleration"]
    lines = [
        "# Identification of the unmodelled body-frame force",
        "",
        f"Command: `{command}`." if command else "",
        f"Recordings: {', '.join(r.name for r in recordings)} (rows after {SKIP:g} s). "
        "Target: the logged measured disturbance Delta (N, **body** frame: surge, sway), "
        "relative to the authors' logger's model; regressors: the body twist v (m/s) and, "
        "for the thrust shortfall, n = M a - D(v) v (N).",
        "",
        f"Model-selection rule (fixed before fitting): {SELECTION_RULE}.",
        "",
        "## Coefficients (pooled fit; 95 % CIs: moving-block bootstrap, bootstrap over runs)",
        "",
        "| model | axis | coefficient | value | CI blocks | CI runs |",
        "|---|---|---|---:|---|---|",
    ]
    for _, r in coef.iterrows():
        lines.append(
            f"| {r.model} | {r.axis} | {r.coefficient} | {r.value:.4g} | "
            f"{_fmt_ci(r, 'block')} | {_fmt_ci(r, 'runs')} |"
        )
    lines += [
        "",
        "Units: c, f N; b N s/m; q N s^2/m^2; k dimensionless (thrust shortfall s = k / (k - 1)).",
        "",
        "## Fit quality",
        "",
        "R^2 per run (own fit / pooled coefficients) and the leave-one-run-out RMSE (N):",
        "",
        "| model | axis | " + " | ".join(r.name for r in recordings) + " | LORO RMSE [N] |",
        "|---|---|" + "---:|" * (len(recordings) + 1),
    ]
    for (model, axis), group in per_run.groupby(["model", "axis"], sort=False):
        cells = [f"{g.r2_own:.2f} / {g.r2_pooled:.2f}" for g in group.itertuples()]
        lines.append(
            f"| {model} | {axis} | " + " | ".join(cells) + f" | {loro.loc[model, axis]:.3g} |"
        )
    shortfall = coef[(coef.model == "thrust_shortfall") & (coef.coefficient == "k")]
    lines += ["", *_across_runs_md(per_run, coef, result["collinearity"])]
    lines += [
        "## Verdict",
        "",
        *(f"- {axis}: **{model}**" for axis, model in result["chosen"].items()),
        f"- Hypotheses: {result['verdict']}.",
        "- Thrust shortfall implied by k: "
        + ", ".join(f"{r.axis} s = {r.value / (r.value - 1.0):.2f}" for r in shortfall.itertuples())
        + " (s = 1 - delivered / commanded thrust).",
        f"- The differentiated acceleration: std {acc['std_surge']:.3g} (surge) / "
        f"{acc['std_sway']:.3g} (sway) m/s^2 against a centripetal acceleration of "
        f"{acc['centripetal']:.3g} m/s^2 on the circle and a quantisation floor of "
        f"{acc['quantisation_floor']:.2g} m/s^2: the inertial part of n is small and noisy, "
        "so n is dominated by the model's drag D(v) v, itself a function of v.",
        "",
        report_line(command),
    ]
    return "\n".join(line for line in lines if line is not None) + "\n"


def _plot(runs: Sequence[_Run], coef: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    lin = coef[coef.model == "linear"]
    for axis, (ax, name) in enumerate(zip(axes, AXES, strict=True)):
        for run in runs:
            ax.plot(run.v[:, axis], run.y[:, axis], ".", ms=2, alpha=0.4, label=run.name)
        c = lin[(lin.axis == name) & (lin.coefficient == "c")].value.iloc[0]
        b = lin[(lin.axis == name) & (lin.coefficient == "b")].value.iloc[0]
        v_min, v_max = ax.get_xlim()
        v = np.linspace(v_min, v_max, 50)
        ax.plot(v, c + b * v, "k-", lw=1.5, label=f"linear: {c:.2f} {b:+.1f} v")
        ax.set_xlabel(f"{name} velocity v (body) [m/s]")
        ax.set_ylabel(f"measured Delta {name} (body) [N]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, markerscale=4)
    fig.suptitle("Measured disturbance against the body velocity (real nominal runs)")
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=110)


def default_logs() -> list[Path]:
    """The shipped nominal recordings."""
    return sorted((DATA_DIR / "nominal").glob("*.txt"))


@dataclass(frozen=True)
class IdentifyOptions(Options):
    """``auv-bench identify``'s options."""

    logs: tuple[Path, ...] = option(
        (), positional=True, nargs="*", help="recdata files (default: nominal/)"
    )
    out: Path = option(Path("runs/identify"), help="the report's folder")


def run(options: IdentifyOptions) -> int:
    """Fit the models to the recordings; print the report."""
    identify(list(options.logs) or default_logs(), options.out, options.command)
    print((options.out / "report.md").read_text())
    return 0
