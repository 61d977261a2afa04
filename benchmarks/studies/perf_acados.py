"""The RTI NMPC side by side with acados on the same OCP, in one process (see
:mod:`controllers.acados_mpc` for the install and what "the same OCP" means).

    auv-bench perf acados [--scenario paper-sim] [--steps N] [--repeats 3]
                                     [--out results/perf_mpc_acados.md]

(``auv-bench perf mpc`` runs it too when acados is installed.) Each solver flies
the scenario's whole episode (seed 0) as the nominal MPC inside
:class:`controllers.methods.MPCController`, with the runner's order: ``act`` when the
measurement arrives (the feedback phase, plus the preparation when nothing was prepared),
then ``prepare`` for the next step. Per step: the *step* is all the solver's work
(preparation + feedback), the *feedback* the latency from the measurement to the action
(ours: the whole ``solve``, x0 embedding, QP, update and shift; acados: ``rti_phase`` 2 and
reading u0). Median over the episode, the smallest of ``--repeats`` interleaved episodes;
and, per repeat, ours against acados' best configuration of that repeat (the fastest of
N_cond 5, 10, 20 with either warm start, and full condensing, by its C timers), reported as
min / median / max over the repeats (:func:`ratio_spread`): a spread that says whether the
ratio holds on the machine, not only on its best run.
Ours is timed twice: as every table runs it (HPIPM on casadi's BLASFEO, the generic C
build) and on the BLASFEO build acados links (``MPCConfig(blasfeo="acados")``, AVX2/FMA),
so that the comparison can be read like for like; the report gives the spreads of both.
Checks: the first RTI step from the same state agrees to 1e-6 (relative to its size) and
the closed-loop trajectory errors agree within 1 %.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks.harness.metrics import path_error
from benchmarks.harness.runner import base_env

FIRST_STEP_TOL = 1e-6
TRACKING_TOL = 0.01
#: The partial-condensing horizons of acados timed; with both warm starts, "acados' best" is
#: the fastest of these (and full condensing) in each repeat.
ACADOS_COND_N = (5, 10, 20)
SHIFTED = "our shifted iterate"
PREVIOUS = "previous solution (acados default)"
#: The goal of issue #25 -- ours / acados' best at most this, step and feedback, every repeat.
GOAL_RATIO = 0.8
#: What ours' second timing row measures.
OURS_C = "C calls only (timed around the HPIPM wrapper's foreign calls)"
OURS = "ours: NMPC, HPIPM direct, N_cond=20 (default)"
#: Ours on the BLASFEO build acados links (``MPCConfig.blasfeo = "acados"``) -- like for like.
OURS_SAME_BLASFEO = "ours: NMPC, HPIPM direct, N_cond=20, on acados' BLASFEO (blasfeo='acados')"


def _episode(scenario: str, solver: Callable, steps: int | None) -> dict:
    """One closed-loop episode: per-step step/feedback ms, QP iterations, the share of steps
    that used the preparation, the path error, and the first action."""
    from benchmarks.harness.scenarios import scenario_env
    from controllers.base import ControlContext
    from controllers.methods import MPCController
    from controllers.mpc import NMPC

    env = scenario_env(scenario)
    controller = MPCController(name="no-gp", solver=solver)
    controller.reset(ControlContext.from_env(env))
    mpc = controller.mpc
    assert mpc is not None  # reset() built it
    obs, info = env.reset(seed=0)
    step_ms: list[float] = []
    feedback_ms: list[float] = []
    iters: list[int] = []
    prepared: list[bool] = []
    xy: list[np.ndarray] = []
    c_step: list[float] = []  # acados' own timers (C work only)
    c_feedback: list[float] = []
    first = None
    while steps is None or len(step_ms) < steps:
        action = controller.act(obs, info)
        solve_ms = controller.stats.mpc_ms
        feedback_ms.append(
            getattr(mpc, "feedback_ms", solve_ms) if mpc.used_preparation else solve_ms
        )
        prepared.append(mpc.used_preparation)
        iters.append(controller.stats.qp_iterations)
        if first is None:
            first = np.asarray(action, dtype=float).copy()
        start = time.perf_counter()
        controller.prepare()
        step_ms.append(solve_ms + (time.perf_counter() - start) * 1e3)
        if hasattr(mpc, "c_feedback_ms") and hasattr(mpc, "c_prepare_ms"):  # acados' solver
            c_feedback.append(mpc.c_feedback_ms)
            c_step.append(mpc.c_feedback_ms + mpc.c_prepare_ms)
        elif isinstance(mpc, NMPC) and mpc.hpipm is not None:  # ours: its foreign calls
            c_feedback.append(mpc.foreign_feedback_ms)
            c_step.append(mpc.foreign_feedback_ms + mpc.foreign_prepare_ms)
        obs, _, terminated, truncated, info = env.step(action)
        xy.append(info["eta"][:2])
        if terminated or truncated:
            break
    path = path_error(pd.DataFrame(np.array(xy), columns=["x", "y"]), base_env(env).trajectory)
    env.close()
    return {
        "step": np.array(step_ms),
        "c_step": np.array(c_step),
        "c_feedback": np.array(c_feedback),
        "feedback": np.array(feedback_ms),
        "iters": np.array(iters),
        "prepared": float(np.mean(prepared)),
        "path": path,
        "first": first,
        "failures": controller.failures,
        # the instruction sets of the BLASFEO ours calls (read through its own resolution)
        "blasfeo": getattr(getattr(mpc, "hpipm", None), "blasfeo_features", None),
    }


def solvers() -> dict[str, Callable]:
    """The solvers timed: ours (the default; on acados' BLASFEO where this CPU runs it; and
    through CasADi's HPIPM interface), and acados with the options measured."""
    from controllers.acados_mpc import AcadosMPC
    from controllers.blasfeo import hpipm_libraries
    from controllers.mpc import NMPC, MPCConfig

    def ours(config: MPCConfig) -> Callable:
        return lambda params, dt, low, high, _config: NMPC(params, dt, low, high, config)

    try:
        hpipm_libraries("acados")
        same_blasfeo = {OURS_SAME_BLASFEO: ours(MPCConfig(blasfeo="acados"))}
    except RuntimeError:  # this CPU cannot run acados' BLASFEO (then neither can acados)
        same_blasfeo = {}
    return {
        OURS: NMPC,
        **same_blasfeo,
        "ours: NMPC, HPIPM through CasADi's interface (hpipm_casadi)": ours(
            MPCConfig(qp_solver="hpipm_casadi")
        ),
        **{
            f"acados PARTIAL_CONDENSING_HPIPM N_cond={n}, {how}": partial(
                AcadosMPC, shift=shift, cond_n=n
            )
            for n in ACADOS_COND_N
            for shift, how in ((True, SHIFTED), (False, PREVIOUS))
        },
        "acados FULL_CONDENSING_HPIPM, our shifted iterate": partial(
            AcadosMPC, shift=True, qp_solver="FULL_CONDENSING_HPIPM"
        ),
    }


def run_acados(
    scenario: str,
    steps: int | None,
    repeats: int,
    out: Path | None,
    echo: Callable[[str], None] = print,
) -> dict[str, dict]:
    """Time every solver of :func:`solvers` (see the module docstring); write the report."""
    from benchmarks.harness.outputs import write_report
    from controllers.acados_libs import version

    table = solvers()
    runs: dict[str, list[dict]] = {name: [] for name in table}
    for _ in range(repeats):  # interleaved: a drift in machine load hits all alike
        for name, solver in table.items():
            runs[name].append(_episode(scenario, solver, steps))
    best = {
        name: min(episodes, key=lambda e: float(np.median(e["step"])))
        for name, episodes in runs.items()
    }
    ours_name = OURS
    ours = best[ours_name]
    reference = best[next(n for n in table if SHIFTED in n and "N_cond=20" in n)]
    ref_step = float(np.median(reference["c_step"]))
    ref_fb = float(np.median(reference["c_feedback"]))
    rows, checks = [], []
    for name, e in best.items():
        first = np.max(np.abs(e["first"] - ours["first"])) / max(1.0, np.max(np.abs(ours["first"])))
        track = e["path"] / ours["path"] - 1.0
        tail = (
            f"{e['prepared']:.0%} | {np.median(e['iters']):.0f} | {e['path']:.5f} ({track:+.2%}) "
            f"| {first:.1e} | {e['failures']} |"
        )
        timings = [("wall clock", e["step"], e["feedback"])]
        if len(e["c_step"]) and name.startswith("acados"):
            timings = [
                ("wall clock, through acados_template", e["step"], e["feedback"]),
                ("acados' own timers (C only)", e["c_step"], e["c_feedback"]),
            ]
        elif len(e["c_step"]):
            timings.append((OURS_C, e["c_step"], e["c_feedback"]))
        for how, step_ms, fb_ms in timings:
            step, fb = float(np.median(step_ms)), float(np.median(fb_ms))
            rows.append(
                f"| {name}; {how} | {step:.3f} | {np.percentile(step_ms, 99):.3f} | {fb:.3f} | "
                f"{step / ref_step:.2f} | {fb / ref_fb:.2f} | " + tail
            )
        if name.startswith("acados") and SHIFTED in name:
            checks.append((name, first <= FIRST_STEP_TOL, abs(track) <= TRACKING_TOL))
    n = len(ours["step"])
    verdict = "; ".join(
        f"{name}: first step {'agrees' if a else 'DIFFERS'} (<= {FIRST_STEP_TOL:g}), tracking "
        f"{'within' if b else 'NOT within'} {TRACKING_TOL:.0%}"
        for name, a, b in checks
    )
    ratio_step = float(np.median(ours["step"])) / ref_step
    ratio_fb = float(np.median(ours["feedback"])) / ref_fb
    wall_step = float(np.median(ours["step"])) / float(np.median(reference["step"]))
    wall_fb = float(np.median(ours["feedback"])) / float(np.median(reference["feedback"]))
    spread = ratio_spread(runs, ours_name)
    builds = "; ".join(
        f"{name.removeprefix('ours: NMPC, ')}: {e['blasfeo']}"
        for name, e in best.items()
        if e["blasfeo"] is not None
    )
    builds = (
        "BLASFEO under ours (the instruction sets its build needs, as the library reports "
        f"them): {builds}."
    )
    c_to_c = ratio_spread(runs, ours_name, ours_keys=("c_step", "c_feedback"), goal=False)
    if OURS_SAME_BLASFEO in runs:
        label = "ours on acados' BLASFEO"
        spread += (
            "\n\nLike for like, ours on the BLASFEO build acados links (`MPCConfig(blasfeo="
            "'acados')`: casadi's HPIPM relinked to the acados extra's AVX2/FMA BLASFEO; "
            "the default is casadi's generic C build, the one every committed table was made "
            "with):\n" + ratio_spread(runs, OURS_SAME_BLASFEO, label=label)
        )
        c_to_c += "\n" + ratio_spread(
            runs, OURS_SAME_BLASFEO, ours_keys=("c_step", "c_feedback"), goal=False, label=label
        )
    write_report(
        "NMPC speed: ours beside acados (same OCP, same process)",
        f": {n} closed-loop steps of `{scenario}` (seed 0, nominal MPC, N = 100, Ts = 0.05 s), "
        f"the smallest median of {repeats} interleaved episodes per solver. Ratios against "
        "acados' own timers (its C work, without the ~20 us per call of acados_template's "
        "Python `set`/`get`) for PARTIAL_CONDENSING_HPIPM N_cond=20 with our shifted iterate "
        f"(the same iterations as ours). **Ours / acados (C timers): {ratio_step:.2f} per "
        f"step, {ratio_fb:.2f} feedback latency; ours / acados through its Python interface "
        f"(wall clock): {wall_step:.2f} per step, {wall_fb:.2f} feedback.** {builds} Checks "
        f"against ours: {verdict}. acados: {version()}.\n\n{spread}\n\nC to C, for what stands "
        f"in the way (ours {OURS_C}; not the goal's measure, which counts all our work):\n"
        f"{c_to_c}",
        [
            "solver",
            "median ms/step",
            "p99 ms/step",
            "median feedback ms",
            "step / acados (C)",
            "feedback / acados (C)",
            "steps prepared",
            "QP iterations",
            "trajectory error [m] (vs ours)",
            "first step vs ours",
            "failed steps",
        ],
        rows,
        out,
        echo,
        command=None,
    )
    return best


def ratio_spread(
    runs: dict[str, list[dict]],
    ours_name: str,
    ours_keys: tuple[str, str] = ("step", "feedback"),
    goal: bool = True,
    label: str = "ours",
) -> str:
    """Ours against acados' best in each interleaved repeat: for every repeat, our median
    ms (``ours_keys``: the wall clock, all our work, by default) over the smallest median of
    acados' C timers among its configurations (:data:`ACADOS_COND_N` x both warm starts,
    and full condensing), for the full step and for the feedback latency; min / median /
    max over the repeats, how often each configuration was acados' best, and (``goal``)
    whether the goal holds; ``label`` names ``ours_name`` in the lines."""
    acados = {name: eps for name, eps in runs.items() if name.startswith("acados")}
    lines: list[str] = []
    winners: dict[str, list[str]] = {"step": [], "feedback": []}
    ratios: dict[str, list[float]] = {"step": [], "feedback": []}
    for r, ours in enumerate(runs[ours_name]):
        for what, ours_key, c_key in (
            ("step", ours_keys[0], "c_step"),
            ("feedback", ours_keys[1], "c_feedback"),
        ):
            times = {name: float(np.median(eps[r][c_key])) for name, eps in acados.items()}
            fastest = min(times, key=times.__getitem__)
            winners[what].append(fastest.removeprefix("acados "))
            ratios[what].append(float(np.median(ours[ours_key])) / times[fastest])
    for what in ("step", "feedback"):
        x = np.array(ratios[what])
        best = max(set(winners[what]), key=winners[what].count)
        verdict = (
            f"; goal <= {GOAL_RATIO} every repeat: {'met' if x.max() <= GOAL_RATIO else 'NOT met'}"
            if goal
            else ""
        )
        lines.append(
            f"- **{what}: {label} / acados' best = {x.min():.2f} / {np.median(x):.2f} / "
            f"{x.max():.2f} (min / median / max over {len(x)} repeats){verdict}.** acados' "
            f"best was {best} in {winners[what].count(best)} of {len(x)} repeats."
        )
    return "\n".join(lines)


def available() -> bool:
    """Whether acados (and patchelf) are installed for :func:`run_acados`."""
    from controllers.acados_libs import install

    return install() is not None
