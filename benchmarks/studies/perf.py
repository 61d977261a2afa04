"""Speed benchmarks, reported as ratios against a baseline measured in the same run.

Usage::

    auv-bench perf env [--steps N] [--repeats R] [--out results/perf_env.md]
    auv-bench perf mpc [--scenario paper-sim] [--steps N] [--ipopt-stride 8]
                                  [--compare results/paper-sim] [--out results/perf_mpc.md]
    auv-bench perf estimators [--scenario paper-sim] [--steps N]
                                  [--compare results/paper-sim] [--out results/perf_estimators.md]
    auv-bench perf acados [--scenario paper-sim] [--steps N] [--repeats 3]
                                  [--out results/perf_mpc_acados.md]

``env``: environment steps per second (single process, one core) of auv_gym in open water
(4-DOF; 6-DOF flown through the thrusters with and without the attitude hold) and in the pool
with the tether, against Gymnasium's ``HalfCheetah-v5`` and against the 4-DOF env; the
compiled plant (the default) beside the Python reference, and the pool at its former 5 ms
step. All cases are interleaved in each repeat (the plant's MuJoCo callback is installed only
inside its own calls, so it does not slow HalfCheetah, as it did by ~13 % when it stayed
installed).

``mpc``: milliseconds per control step of the RTI NMPC (N = 100, Ts = 0.05 s) in closed loop
on a scenario (default paper-sim, seed 0, the whole episode), with the linearisation
C-compiled and on CasADi's virtual machine, and of the IPOPT reference solving the same OCP to
convergence at the same states; ratios against IPOPT.

``acados``: the RTI beside acados on the same OCP in one process
(:mod:`benchmarks.studies.perf_acados`; needs ``make acados``). ``mpc`` runs it too when acados is
installed (its report beside ``--out``: ``perf_mpc_acados.md``), else says how to enable it.

``estimators``: milliseconds per control step (measured disturbance + update + prediction +
weights) of every disturbance estimator, on the same recorded closed-loop measurements of the
scenario (the whole episode, as a sweep times it).

Both compare their mean with the ms columns of the scenario's sweep (``--compare``, default
``results/<scenario>``): the sweep's timings are trustworthy when the two agree.
"""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401  (registers the environments)
from auv_gym.disturbances import POOL_WALL_ANCHOR
from benchmarks.harness.errors import UsageError
from benchmarks.harness.options import Options, option
from benchmarks.harness.outputs import write_report  # write_report: re-exported
from benchmarks.harness.runner import base_env
from benchmarks.harness.scenarios import scenario_env

if TYPE_CHECKING:
    from controllers.methods import MPCController
    from controllers.mpc import NMPC
    from controllers.registry import MethodSpec

_POOL_REAL = {
    "disturbance": "cable",
    "disturbance_kwargs": {"anchor": POOL_WALL_ANCHOR, "length": 3.1},
    "sensors": "bluerov2",
}
ENV_CASES: dict[str, tuple[str, dict]] = {
    "BlueROV2-v1, dofs=4, open water": ("auv_gym/BlueROV2-v1", {}),
    "BlueROV2-v1, dofs=6, open water (thrusters, attitude hold)": (
        "auv_gym/BlueROV2-v1",
        {"dofs": 6},
    ),
    "BlueROV2-v1, dofs=6, open water (thrusters, passive)": (
        "auv_gym/BlueROV2-v1",
        {"dofs": 6, "attitude_hold": False},
    ),
    "  dofs=6 with attitude hold, Python plant (reference)": (
        "auv_gym/BlueROV2-v1",
        {"dofs": 6, "physics_backend": "python"},
    ),
    "BlueROV2Pool-v1 (6-DOF, spring-chain tether, white noise)": ("auv_gym/BlueROV2Pool-v1", {}),
    "BlueROV2Pool-v1 (6-DOF, physical cable, bluerov2 sensors: pool-real)": (
        "auv_gym/BlueROV2Pool-v1",
        _POOL_REAL,
    ),
    "  the same, Python plant and sensors (reference)": (
        "auv_gym/BlueROV2Pool-v1",
        {**_POOL_REAL, "physics_backend": "python"},
    ),
    "  the same, 5 ms physics step (the former default)": (
        "auv_gym/BlueROV2Pool-v1",
        {**_POOL_REAL, "physics_timestep": 0.005},
    ),
    "  the same, 5 ms step, Python plant (reference; the former env)": (
        "auv_gym/BlueROV2Pool-v1",
        {**_POOL_REAL, "physics_timestep": 0.005, "physics_backend": "python"},
    ),
}
BASELINE: tuple[str, tuple[str, dict[str, Any]]] = (
    "HalfCheetah-v5 (baseline)",
    ("HalfCheetah-v5", {}),
)
#: The committed results of the checkout the command runs in (a folder of the working
#: directory, not of the installed package): the default ``--compare`` sweeps.
RESULTS = Path("results")


def _timed_rollout(env: gym.Env, actions: np.ndarray, seed: int) -> float:
    """Steps per second of one rollout; episodes that end are reset inside the timed loop,
    as in training."""
    env.reset(seed=seed)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return len(actions) / (time.perf_counter() - start)


def measure(
    cases: dict[str, tuple[str, dict]], steps: int, repeats: int, seed: int = 0
) -> dict[str, list[float]]:
    """Steps/s per case and repeat, with random actions at 20% of the bounds. The cases are
    interleaved within each repeat so that drifts in machine load hit all of them alike."""
    envs, actions = {}, {}
    rng = np.random.default_rng(seed)
    for name, (env_id, kwargs) in cases.items():
        env = gym.make(env_id, **kwargs)
        space = env.action_space
        if not isinstance(space, gym.spaces.Box):
            raise TypeError(f"{env_id}: random actions need a Box action space, not {space}")
        actions[name] = (
            0.2 * rng.uniform(space.low, space.high, size=(steps, *space.shape))
        ).astype(space.dtype)
        envs[name] = env
    rates: dict[str, list[float]] = {name: [] for name in cases}
    for r in range(repeats):
        for name, env in envs.items():
            rates[name].append(_timed_rollout(env, actions[name], seed + r))
    for env in envs.values():
        env.close()
    return rates


def _spread(values: list[float]) -> str:
    """``median [min, max]`` to three digits."""
    return f"{statistics.median(values):.3f} [{min(values):.3f}, {max(values):.3f}]"


def run_env(
    steps: int, repeats: int, out: Path | None, echo: Callable[[str], None] = print
) -> dict[str, float]:
    """The environment report; returns each case's median steps/s."""
    name, baseline = BASELINE
    # all interleaved, HalfCheetah too: machine-load drifts hit every case alike (the plant
    # installs its MuJoCo callback only inside its own calls, so HalfCheetah never sees it)
    rates = measure({name: baseline, **ENV_CASES}, steps, repeats)
    base, four = rates[name], rates[next(iter(ENV_CASES))]
    rows = [  # ratios per repeat (the cases of one repeat ran back to back), then their spread
        f"| {case} | {statistics.median(rate):,.0f} "
        f"| {_spread([a / b for a, b in zip(rate, base, strict=True)])} "
        f"| {_spread([a / b for a, b in zip(rate, four, strict=True)])} |"
        for case, rate in rates.items()
    ]
    write_report(
        "Environment speed",
        f" ({steps} steps x {repeats} repeats; all cases interleaved in each repeat; random "
        "actions at 20% of the bounds; one process). steps/s: the median over the repeats; "
        "ratios: the median [min, max] over the repeats of the ratio within each repeat.",
        ["environment", "steps/s", "ratio to HalfCheetah-v5", "ratio to dofs=4"],
        rows,
        out,
        echo,
    )
    return {case: statistics.median(rate) for case, rate in rates.items()}


def sweep_means(sweep: Path | None, key: str) -> dict[str, float]:
    """Per method, the mean over seeds of a sweep's ``key`` (e.g. ``estimator_ms_mean``);
    ``{}`` without a readable sweep."""
    if sweep is None or not (sweep / "runs").is_dir():
        return {}
    from benchmarks.report.tables import load_results

    try:
        results = load_results(sweep)
    except (FileNotFoundError, ValueError):
        return {}
    if key not in results:
        return {}
    return results.groupby("method")[key].mean().to_dict()


def _against_sweep(mean_ms: float, sweep_ms: float | None) -> str:
    """The table cells: the sweep's mean and this mean / the sweep's."""
    if sweep_ms is None or not np.isfinite(sweep_ms) or sweep_ms <= 0:
        return "- | -"
    return f"{sweep_ms:.3f} | {mean_ms / sweep_ms:.2f}"


def _compare_note(sweep: Path | None, found: bool) -> str:
    if sweep is None:
        return ""
    if not found:
        return f" No finished sweep in `{sweep}` to compare with."
    return (
        f" *Sweep*: the mean over the seeds of each run's mean ms per step in `{sweep}` "
        "(one thread per worker); a ratio within 0.7-1.3 means the sweep's ms column "
        "measures the method, not the machine."
    )


def _nmpc(controller: MPCController) -> NMPC:
    """The :class:`~controllers.mpc.NMPC` of a controller with the default solver, after its
    reset."""
    from controllers.mpc import NMPC

    if not isinstance(controller.mpc, NMPC):
        raise TypeError(f"expected a reset MPCController with NMPC, got {controller.mpc!r}")
    return controller.mpc


def run_mpc(
    steps: int | None,
    ipopt_stride: int,
    out: Path | None,
    echo: Callable[[str], None] = print,
    scenario: str = "paper-sim",
    compare: Path | None = None,
) -> dict[str, np.ndarray]:
    """RTI ms per step in closed loop on ``scenario`` (seed 0, the nominal MPC, the whole
    episode unless ``steps``), C-compiled and on the VM, and IPOPT on every
    ``ipopt_stride``-th state; against the no-gp runs of the sweep ``compare``."""
    from controllers.base import ControlContext
    from controllers.methods import MPCController
    from controllers.mpc import MPCConfig

    times: dict[str, np.ndarray] = {}
    states = []
    for label, codegen in (
        ("RTI, C-compiled (QP data and HPIPM in C)", True),
        ("RTI, CasADi virtual machine (HPIPM through CasADi)", False),
    ):
        env = scenario_env(scenario)
        controller = MPCController(MPCConfig(codegen=codegen))
        controller.reset(ControlContext.from_env(env))
        if codegen and not _nmpc(controller).codegen_used:
            label = "RTI (no C compiler found: virtual machine)"
        obs, info = env.reset(seed=0)
        ms: list[float] = []
        while steps is None or len(ms) < steps:
            if codegen:
                states.append((info["measured_state"].copy(), info["time"]))
            action = controller.act(obs, info)
            ms.append(controller.stats.mpc_ms)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        times[label] = np.array(ms)
        traj = base_env(env).trajectory
        env.close()
    mpc = _nmpc(controller)
    ipopt_ms = []
    for x, t in states[::ipopt_stride]:
        start = time.perf_counter()
        mpc.reference_solve(x, traj.preview(t, mpc.N, mpc.dt), None)
        ipopt_ms.append((time.perf_counter() - start) * 1e3)
    times["IPOPT reference (same OCP, to convergence)"] = np.array(ipopt_ms)
    # the RTI step with OSQP instead of HPIPM (qp_solver="osqp", also HPIPM's fallback)
    env = scenario_env(scenario)
    osqp = MPCController(MPCConfig(qp_solver="osqp"))
    osqp.reset(ControlContext.from_env(env))
    env.close()
    osqp_ms = []
    for x, t in states[::ipopt_stride]:
        result = _nmpc(osqp).solve(x, traj.preview(t, mpc.N, mpc.dt), None)
        osqp_ms.append(result.solve_ms)
    times["RTI, OSQP QP solver (same states as IPOPT)"] = np.array(osqp_ms)
    ref = float(np.median(ipopt_ms))
    swept = sweep_means(compare, "mpc_ms_mean").get("no-gp")
    rows = [
        f"| {label} | {np.median(ms):.2f} | {np.mean(ms):.2f} | {np.percentile(ms, 99):.2f} "
        f"| {ref / np.median(ms):.1f} | "
        + (
            _against_sweep(float(np.mean(ms)), swept)
            if label.startswith("RTI, C-compiled")
            else "- | -"
        )
        + " |"
        for label, ms in times.items()
    ]
    n = len(next(iter(times.values())))
    write_report(
        "NMPC speed",
        f": {n} closed-loop steps of scenario `{scenario}` (seed 0, the "
        f"nominal MPC), N = {mpc.N}, Ts = {mpc.dt} s, HPIPM mode {mpc.config.hpipm_mode}; "
        f"IPOPT at every {ipopt_stride}th state of the same run."
        + _compare_note(compare, swept is not None),
        [
            "solver",
            "median ms/step",
            "mean ms/step",
            "p99 ms/step",
            "IPOPT median / median",
            "sweep no-gp mean ms",
            "mean / sweep",
        ],
        rows,
        out,
        echo,
    )
    return times


def run_estimators(
    steps: int | None,
    out: Path | None,
    echo: Callable[[str], None] = print,
    scenario: str = "paper-sim",
    compare: Path | None = None,
) -> dict[str, dict[str, np.ndarray]]:
    """Estimator ms per step (measured-disturbance update + prediction + weights), replayed
    on the measurements of a nominal-MPC closed loop of ``scenario`` (seed 0, the whole
    episode unless ``steps``: the steps a sweep times, D^1 phase included); against the
    sweep ``compare``."""
    from controllers.base import ControlContext
    from controllers.estimators import NoDisturbance
    from controllers.methods import METHODS, MPCController

    # Record the (obs, info) a nominal-MPC closed loop hands its controller (the estimators
    # only read them), then replay them through each method's estimator half of a step.
    env = scenario_env(scenario)
    nominal = MPCController()
    context = ControlContext.from_env(env)
    nominal.reset(context)
    obs, info = env.reset(seed=0)
    records = [(obs, info)]
    while steps is None or len(records) < steps:
        obs, _, terminated, truncated, info = env.step(nominal.act(obs, info))
        if terminated or truncated:
            break
        records.append((obs, info))
    env.close()
    mpc, trajectory = _nmpc(nominal), context.trajectory
    times: dict[str, dict[str, np.ndarray]] = {}
    # every registered estimator, and the options that change how one computes (not what)
    runs: list[tuple[str, MethodSpec, dict[str, Any]]] = [
        (name, spec, {}) for name, spec in METHODS.items()
    ]
    runs.append(("df-gp-qp, qp_solver=osqp", METHODS["df-gp-qp"], {"qp_solver": "osqp"}))
    for name, spec, options in runs:
        if spec.unavailable():
            continue
        probe = getattr(spec.build(**options), "estimator", None)
        if probe is None or isinstance(probe, NoDisturbance):  # nothing to time
            continue
        times[name] = {}
        for mode in ("isolated", "in loop"):
            controller = spec.build(**options)
            if not isinstance(controller, MPCController):  # `estimate` is its estimator half
                raise TypeError(f"{name}: an estimator outside an MPCController is not timed")
            controller.reset(context)
            ms = np.empty(len(records))
            for k, (_, info) in enumerate(records):
                start = time.perf_counter()  # exactly what a sweep's estimator column times
                delta, _ = controller.estimate(info)
                ms[k] = (time.perf_counter() - start) * 1e3
                if mode == "in loop":  # an MPC solve in between evicts the estimator's data
                    mpc.solve(
                        np.asarray(info["measured_state"], dtype=float),
                        trajectory.preview(float(info["time"]), mpc.N, mpc.dt),
                        delta,
                    )
            times[name][mode] = ms
    swept = sweep_means(compare, "estimator_ms_mean")
    rows = [
        f"| {name} | {np.median(t['isolated']):.3f} | {np.mean(t['isolated']):.3f} "
        f"| {np.mean(t['in loop']):.3f} | {np.percentile(t['in loop'], 99):.3f} "
        f"| {_against_sweep(float(np.mean(t['in loop'])), swept.get(name))} |"
        for name, t in times.items()
    ]
    write_report(
        "Disturbance estimator speed",
        f": {len(records)} steps (the whole episode, D^1 "
        f"phase included, as a sweep times them) of measurements recorded in a nominal-MPC "
        f"closed loop of scenario `{scenario}` (seed 0), replayed through each method's "
        "`estimate` (measured disturbance + update + predict (+ weights), the call a "
        "sweep's estimator column times); `oracle` computes the true disturbance. "
        "*Isolated*: the calls back to back (hot caches); *in loop*: an MPC solve between "
        "calls, as in closed loop, which evicts the estimator's data from the caches."
        + _compare_note(compare, bool(swept)),
        [
            "estimator",
            "median ms/step (isolated)",
            "mean ms/step (isolated)",
            "mean ms/step (in loop)",
            "p99 ms/step (in loop)",
            "sweep mean ms",
            "in loop / sweep",
        ],
        rows,
        out,
        echo,
    )
    return times


def _acados(scenario: str, steps: int | None, repeats: int, out: Path | None) -> bool:
    """The side-by-side run with acados, or how to enable it (False) when it is missing."""
    from benchmarks.studies.perf_acados import available, run_acados
    from controllers.acados_libs import ENABLE_HINT

    if not available():
        print(f"acados side by side skipped: {ENABLE_HINT}")
        return False
    run_acados(scenario, steps, repeats, out)
    return True


def _positive(name: str, value: int | None) -> None:
    if value is not None and value < 1:
        raise UsageError(f"--{name} must be >= 1")


@dataclass(frozen=True)
class EnvOptions(Options):
    """``auv-bench perf env``: environment steps per second vs HalfCheetah-v5."""

    steps: int = option(5000, help="env steps per timed rollout")
    repeats: int = option(3, help="timed rollouts per env")
    out: Path | None = option(None, help="also write the table here")

    def __post_init__(self) -> None:
        _positive("steps", self.steps)
        _positive("repeats", self.repeats)


@dataclass(frozen=True)
class EstimatorsOptions(Options):
    """``auv-bench perf estimators``: the disturbance estimators' ms per step."""

    scenario: str = option("paper-sim", help="scenario whose closed loop is timed")
    steps: int | None = option(None, help="control steps (default: the whole episode)")
    compare: Path | None = option(
        None,
        help="sweep folder whose ms columns to compare with (default results/SCENARIO when "
        "it exists)",
    )
    out: Path | None = option(None, help="also write the table here")

    def __post_init__(self) -> None:
        _positive("steps", self.steps)

    def compared(self) -> Path | None:
        """The sweep to compare with: ``compare``, else the committed ``results/SCENARIO``
        of this checkout when there is one."""
        if self.compare is None and (RESULTS / self.scenario).is_dir():
            return RESULTS / self.scenario
        return self.compare


@dataclass(frozen=True)
class MpcOptions(EstimatorsOptions):
    """``auv-bench perf mpc``: RTI NMPC ms per step vs the IPOPT reference."""

    ipopt_stride: int = option(8, help="solve IPOPT at every k-th closed-loop state")

    def __post_init__(self) -> None:
        super().__post_init__()
        _positive("ipopt-stride", self.ipopt_stride)


@dataclass(frozen=True)
class AcadosOptions(Options):
    """``auv-bench perf acados``: the RTI beside acados, same OCP, same process."""

    scenario: str = option("paper-sim", help="scenario whose closed loop is timed")
    steps: int | None = option(None, help="control steps (default: the whole episode)")
    repeats: int = option(5, help="timed episodes per solver")
    out: Path | None = option(None, help="also write the table here")

    def __post_init__(self) -> None:
        _positive("steps", self.steps)
        _positive("repeats", self.repeats)


def _pinned() -> None:
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)  # BLAS/OpenMP pools pinned: timings measure code, not contention


def env(options: EnvOptions) -> int:
    """``auv-bench perf env``."""
    _pinned()
    run_env(options.steps, options.repeats, options.out)
    return 0


def mpc(options: MpcOptions) -> int:
    """``auv-bench perf mpc`` (and acados beside it, 3 repeats, when installed)."""
    _pinned()
    run_mpc(
        options.steps,
        options.ipopt_stride,
        options.out,
        scenario=options.scenario,
        compare=options.compared(),
    )
    beside = None if options.out is None else options.out.with_name("perf_mpc_acados.md")
    _acados(options.scenario, options.steps, 3, beside)
    return 0


def estimators(options: EstimatorsOptions) -> int:
    """``auv-bench perf estimators``."""
    _pinned()
    run_estimators(
        options.steps, options.out, scenario=options.scenario, compare=options.compared()
    )
    return 0


def acados(options: AcadosOptions) -> int:
    """``auv-bench perf acados``: exit status 2 when acados is not installed."""
    _pinned()
    if not _acados(options.scenario, options.steps, options.repeats, options.out):
        print("auv-bench perf acados: acados is not installed", file=sys.stderr)
        return 2
    return 0
