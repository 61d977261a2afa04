"""``auv-bench``: run scenarios x methods x seeds, build Table II, draw the figures.

Usage::

    auv-bench list
    auv-bench run SCENARIO [--methods M ...] [--seeds N|A,B|A-B] [--jobs J] [--out DIR]
                  [--force] [--keep-going] [--executor local|ray [--address ADDR]]
                  [--grid "KEY=[V,...];..."]
    auv-bench check SCENARIO
    auv-bench table DIR
    auv-bench plot DIR
    auv-bench reproduce [--seeds N] [--jobs J] [--out DIR] [--force]
    auv-bench perf {env,mpc,estimators,acados,rl,sweep,prepare,reproduce,all} [OPTIONS]
    auv-bench study {convergence,ablations,measurement-noise,rl-validation,rl-seeds} [OPTIONS]
    auv-bench demo [--dofs 4|6] [--seed K]
    auv-bench train-rl --algo {sac,ppo} [--timesteps N] [--seed S] [--envs J] [--out DIR]
    auv-bench train-rl --conf-file FILE [--family NAME] [--seed S] [--out DIR]
    auv-bench train-rl --conf-file FILE [--family NAME] --export-zoo OUT
    auv-bench video RUN_DIR [--out FILE] [--stride N] [--start S] [--duration S]
    auv-bench replay LOG [--format recdata|csv] [--methods M ...] [--params P] [--out DIR]
    auv-bench calibrate [SCENARIO] [--seeds N] [--sensors PRESET] [--out DIR]
    auv-bench identify [LOG ...] [--out DIR]
    auv-bench prediction SWEEP [--out DIR]
    auv-bench real-runs [LOG ...] [--replica SWEEP] [--out DIR]
    auv-bench power --sd SD_A SD_B (--diff D | --n N_A N_B) [--power P] [--alpha A]
    auv-bench authors-ablation [--factorial] [--seeds N] [--jobs J] [--out DIR] [--force]
                               [--table-only]

SCENARIO is a shipped name (``auv-bench list``) or a path to a TOML file. Every output goes
under ``runs/`` unless ``--out`` says otherwise. Bad input exits with code 2 and a one-line
message; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from contextlib import ExitStack
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from benchmarks.harness.errors import UsageError
from benchmarks.harness.helptext import PlainHelpFormatter
from benchmarks.harness.options import positive_int
from benchmarks.harness.trust import TRUST_PLUGINS_ENV

if TYPE_CHECKING:
    from benchmarks.harness.scenarios import Scenario

__all__ = ["main", "parse_command"]

#: Where every command writes unless given ``--out`` -- not committed (``results/`` holds the
#: committed tables, written only when asked for by path).
DEFAULT_OUT = Path("runs")
#: ``auv-bench perf NAME`` -- the module, its options dataclass and the function that runs
#: them (:mod:`benchmarks.harness.options`: the parser is built from the dataclass).
PERF: dict[str, tuple[str, str, str]] = {
    "env": ("benchmarks.studies.perf", "EnvOptions", "env"),
    "mpc": ("benchmarks.studies.perf", "MpcOptions", "mpc"),
    "estimators": ("benchmarks.studies.perf", "EstimatorsOptions", "estimators"),
    "acados": ("benchmarks.studies.perf", "AcadosOptions", "acados"),
    "rl": ("benchmarks.studies.perf_rl", "PerfRLOptions", "run"),
    "sweep": ("benchmarks.studies.perf_sweep", "PerfSweepOptions", "run"),
    "prepare": ("benchmarks.studies.perf_prepare", "PerfPrepareOptions", "run"),
    "reproduce": ("benchmarks.studies.perf_reproduce", "PerfReproduceOptions", "run"),
}
#: ``auv-bench study NAME`` -- likewise.
STUDIES: dict[str, tuple[str, str, str]] = {
    "convergence": ("benchmarks.studies.convergence", "ConvergenceOptions", "run"),
    "ablations": ("benchmarks.studies.ablations", "AblationsOptions", "run"),
    "measurement-noise": (
        "benchmarks.studies.measurement_noise",
        "MeasurementNoiseOptions",
        "run",
    ),
    "rl-validation": ("benchmarks.studies.rl_validation", "RLValidationOptions", "run"),
    "rl-seeds": ("benchmarks.studies.rl_seeds", "RLSeedsOptions", "run"),
    "flown-ablation": ("benchmarks.studies.flown_ablation", "FlownAblationOptions", "run"),
    "chatter-target": ("benchmarks.studies.chatter", "ChatterOptions", "run"),
    "flown-calibration": ("benchmarks.studies.flown", "FlownCalibrationOptions", "run"),
    "table2-verdict": ("benchmarks.studies.table2_verdict", "Table2VerdictOptions", "run"),
}
#: The commands that are studies -- name -> (module, options dataclass, run function, help).
#: The parser of the one being run is built from its dataclass (:func:`_parser`), so only
#: that module is imported.
TOP_STUDIES: dict[str, tuple[str, str, str, str]] = {
    "demo": (
        "benchmarks.studies.demo",
        "DemoOptions",
        "run",
        "one seed of the PD baseline and every method (a quick look)",
    ),
    "replay": (
        "benchmarks.studies.replay",
        "ReplayOptions",
        "run",
        "step the estimators offline through a recorded log",
    ),
    "calibrate": (
        "benchmarks.studies.calibrate",
        "CalibrateOptions",
        "run",
        "fit a pool scenario's nominal run to the real one",
    ),
    "identify": (
        "benchmarks.studies.identify",
        "IdentifyOptions",
        "run",
        "fit the unmodelled force of real nominal recordings",
    ),
    "prediction": (
        "benchmarks.studies.real_runs",
        "PredictionOptions",
        "run_prediction",
        "a replica sweep's prediction of the real runs",
    ),
    "real-runs": (
        "benchmarks.studies.real_runs",
        "RealRunsOptions",
        "run",
        "the real pool runs as evidence (table, tests, figure)",
    ),
    "power": (
        "benchmarks.studies.power",
        "PowerOptions",
        "run",
        "runs per arm a two-arm test needs (two-sided Welch), or what n runs can detect",
    ),
    "authors-ablation": (
        "benchmarks.studies.authors_ablation",
        "AuthorsAblationOptions",
        "run",
        "each authors' switch added to ours / removed",
    ),
}
#: The most seeds one sweep takes (``--seeds``, a scenario's ``seeds``).
MAX_SEEDS = 10_000


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def _seconds(value: str) -> float:
    try:
        seconds = float(value)
    except ValueError:
        seconds = math.nan
    if not (0.0 < seconds < math.inf):
        raise argparse.ArgumentTypeError(f"{value!r}: give a time in s > 0")
    return seconds


def _seeds(value: str) -> list[int]:
    """``N`` (seeds 0..N-1), a list ``A,B,C`` or a range ``A-B`` (inclusive)."""
    seeds: list[int] | range
    try:
        if "," in value:
            seeds = [int(v) for v in value.split(",")]
        elif "-" in value.strip("-"):
            first, last = (int(v) for v in value.split("-"))
            if last < first:
                raise ValueError
            seeds = range(first, last + 1)  # a list only once its length is checked
        else:
            seeds = range(positive_int(value))
    except (ValueError, argparse.ArgumentTypeError):
        raise argparse.ArgumentTypeError(
            f"{value!r}: give a count N (seeds 0..N-1), a list A,B or a range A-B"
        ) from None
    if len(seeds) > MAX_SEEDS:
        raise argparse.ArgumentTypeError(f"{value!r}: at most {MAX_SEEDS} seeds per sweep")
    out = list(seeds)
    if any(s < 0 for s in out) or len(set(out)) != len(out):
        raise argparse.ArgumentTypeError(f"{value!r}: seeds must be distinct and >= 0")
    return out


def _out_dir(value: str) -> Path:
    """A sweep folder: refuses an empty path (it would be the current directory)."""
    if not value.strip():
        raise argparse.ArgumentTypeError("--out must name a folder, got an empty path")
    return Path(value)


class _DefaultsFormatter(argparse.HelpFormatter):
    """Shows ``(default: ...)`` for options whose default says something."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            action.default not in (None, False, argparse.SUPPRESS)
            and "%(default)" not in text
            and action.option_strings
        ):
            text += " (default: %(default)s)"
        return text


class _StudyFormatter(PlainHelpFormatter, _DefaultsFormatter):
    """A study command's help: its module docstring as plain text, line breaks kept, and
    the options' defaults."""


def _version() -> str:
    from benchmarks.harness.provenance import code_version, git_commit

    commit = git_commit()
    return f"auv-bench {code_version()}" + (f" (commit {commit})" if commit else "")


def _parser(wanted: str | None = None) -> argparse.ArgumentParser:
    """The CLI's parser; the arguments of the study command ``wanted`` (a key of
    :data:`TOP_STUDIES`) are built from its options dataclass, the others' are not needed."""
    parser = _Parser(
        prog="auv-bench",
        description=__doc__,
        allow_abbrev=False,
        formatter_class=PlainHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=_version())
    trust_help = (
        "import the code that a scenario's entry_point names (it runs code: only for "
        "scenarios and results folders you trust; AUV_GYM_TRUST_PLUGINS=1 does the same)"
    )
    parser.add_argument(
        "--trust-plugins", dest="trust_plugins_all", action="store_true", help=trust_help
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def command(name: str, **kwargs: Any) -> argparse.ArgumentParser:
        p = sub.add_parser(name, allow_abbrev=False, formatter_class=_DefaultsFormatter, **kwargs)
        p.add_argument("--trust-plugins", action="store_true", help=trust_help)
        return p

    listing = command("list", help="scenarios, methods, disturbances, trajectories, executors")
    listing.add_argument("--json", action="store_true", help="the same as JSON")
    run = command("run", help="run a scenario's (method, seed) grid into DIR")
    run.add_argument("scenario", help="shipped name or path to a .toml file")
    run.add_argument(
        "--methods",
        nargs="+",
        help="subset of the scenario's methods; 'all' adds the installed plugins to a "
        "scenario that names none (its default: the built-in methods)",
    )
    run.add_argument(
        "--seeds",
        type=_seeds,
        help="N (seeds 0..N-1), a list A,B or a range A-B; default: the scenario's",
    )
    run.add_argument(
        "--jobs",
        type=positive_int,
        default=max(1, (os.cpu_count() or 1)),
        help="parallel processes",
    )
    run.add_argument("--out", type=_out_dir, help="sweep directory (default runs/SCENARIO)")
    run.add_argument(
        "--grid",
        help='variants: "KEY=[V,...];KEY=[...]" (replaces the scenario\'s [grid]; '
        "benchmarks.harness.grids), each swept into DIR/<variant>",
    )
    run.add_argument(
        "--executor",
        default="local",
        help="local processes, ray tasks (the ray extra; docs/benchmarks.md, 'Sweeps on a "
        "cluster') or a plugin's executor (auv-bench list)",
    )
    run.add_argument(
        "--address",
        help="--executor ray: the cluster (auto, ray://HOST:10001); default: start a local one",
    )
    run.add_argument(
        "--force",
        action="store_true",
        help="remove runs of another scenario version from DIR instead of refusing",
    )
    run.add_argument(
        "--timeout",
        type=_seconds,
        metavar="S",
        help="wall-clock limit of one run in s (a run past it fails with its reason); "
        "default: the scenario's [run] timeout_s, else none",
    )
    run.add_argument(
        "--keep-going",
        action="store_true",
        help="run the rest when a run fails (its traceback: RUN/error.txt)",
    )
    check = command("check", help="validate a scenario (builds its env once) and show it")
    check.add_argument("scenario", help="shipped name or path to a .toml file")
    table = command("table", help="build table.csv and table.md from a sweep")
    table.add_argument("dir", type=Path)
    plot = command("plot", help="draw the figures of a sweep into DIR/figures")
    plot.add_argument("dir", type=Path)
    plot.add_argument("--out", type=Path, help="where the PNGs go (default DIR/figures)")
    plot.add_argument("--seed", type=int, help="the seed to plot (default: each method's first)")
    plot.add_argument(
        "--axis",
        default="x",
        help="the disturbance axis of Figs. 3, 4 and the DF-GP weights: x, y, z or mz",
    )
    plot.add_argument(
        "--pred-shift",
        type=int,
        default=0,
        help="compare each row's prediction with the disturbance N rows later (0 for this "
        "harness's logs; benchmarks.report.figures explains)",
    )
    rep = command("reproduce", help="run + table + plot for paper-sim")
    rep.add_argument(
        "--seeds",
        type=_seeds,
        help="N (seeds 0..N-1), a list A,B or a range A-B; default: the scenario's",
    )
    rep.add_argument(
        "--force",
        action="store_true",
        help="remove runs of another scenario version from DIR instead of refusing",
    )
    rep.add_argument("--jobs", type=positive_int, default=max(1, (os.cpu_count() or 1)))
    rep.add_argument(
        "--out",
        type=Path,
        default=Path("runs") / "paper-sim",
        help="sweep directory (default runs/paper-sim, not committed; the "
        "committed results/paper-sim was made with --out results/paper-sim)",
    )
    perf = command(
        "perf",
        help="speed: env, mpc, estimators, acados, rl, sweep, prepare, reproduce; "
        "all = env + mpc + estimators",
        description="Speed benchmarks, each against a baseline measured in the same run. "
        "`auv-bench perf NAME --help` shows a benchmark's options.",
    )
    perf.add_argument("name", choices=[*PERF, "all"], help="which benchmark")
    perf.add_argument("options", nargs=argparse.REMAINDER, help="the benchmark's options")
    study = command(
        "study",
        help="a study: " + ", ".join(STUDIES),
        description="`auv-bench study NAME --help` shows a study's options.",
    )
    study.add_argument("name", choices=list(STUDIES), help="which study")
    study.add_argument("options", nargs=argparse.REMAINDER, help="the study's options")
    rl = command("train-rl", help="train a stable-baselines3 policy (needs the rl extra)")
    rl.add_argument("--algo", choices=("sac", "ppo"), default=None, help="default sac")
    rl.add_argument(
        "--conf-file",
        type=Path,
        metavar="FILE",
        help="the training setup from a file (benchmarks/rl/hyperparams/ppo.yml, sac.yml: "
        "rl-zoo3's layout; then give only --family, --seed, --out, --force, --vec-env)",
    )
    rl.add_argument(
        "--family", metavar="NAME", help="the file's entry (default: the file's algorithm)"
    )
    rl.add_argument(
        "--export-zoo",
        type=Path,
        metavar="OUT",
        help="train nothing: write the --conf-file entry as rl-zoo3's file OUT and print the "
        "rl_zoo3.train command that trains it (benchmarks/rl/zoo.py)",
    )
    rl.add_argument("--timesteps", type=positive_int, default=100_000)
    rl.add_argument("--seed", type=int, default=0)
    rl.add_argument("--envs", type=positive_int, default=1)
    rl.add_argument("--out", type=Path, help="default runs/rl/ALGO")
    rl.add_argument("--force", action="store_true", help="train into a folder that has files")
    rl.add_argument(
        "--train-freq",
        type=positive_int,
        default=1,
        help="SAC: train every N env steps (per env; 1 = SB3's default)",
    )
    rl.add_argument(
        "--gradient-steps",
        type=positive_int,
        default=1,
        help="SAC: gradient steps each time it trains (1 = SB3's default)",
    )
    rl.add_argument(
        "--hyperparams",
        choices=("sb3", "rl-zoo3"),
        default="sb3",
        help="SAC hyperparameter set (benchmarks.rl.train.SAC_HYPERPARAMS; PPO: SB3's)",
    )
    rl.add_argument(
        "--frame-stack",
        type=positive_int,
        default=1,
        help="observe the last N observations (Gymnasium's FrameStackObservation)",
    )
    rl.add_argument(
        "--dofs",
        nargs="+",
        type=int,
        choices=(4, 6),
        default=[4],
        help="vehicle of each parallel env, in turn: 4 or 6 (thrusters + attitude hold)",
    )
    rl.add_argument(
        "--scenes",
        nargs="+",
        choices=("water", "pool", "replica"),
        default=["water"],
        help="scene of each parallel env, in turn: open water, the pool-real env or the "
        "pool-replica env (identified drag, no cable)",
    )
    rl.add_argument(
        "--vec-env",
        choices=("dummy", "subproc"),
        default="dummy",
        help="how the parallel envs step: one process, or one process each (the same "
        "policy; faster where an env step is dear, e.g. a residual env's MPC)",
    )
    rl.add_argument(
        "--residual",
        metavar="METHOD",
        default=None,
        help="train a residual policy on top of this registered method's wrench "
        "(controllers.residual; e.g. no-gp)",
    )
    rl.add_argument(
        "--norm-reward",
        action="store_true",
        help="normalise rewards by the running return std (VecNormalize norm_reward)",
    )
    rl.add_argument(
        "--sensors",
        nargs="+",
        default=["ideal"],
        help="measurement model of each parallel env, in turn: ideal or an auv_gym.sensors preset",
    )
    rl.add_argument(
        "--alive-bonus",
        type=float,
        default=0.0,
        help="reward per step added in training only (keeps on-policy learners in the episode)",
    )
    rl.add_argument(
        "--extras",
        nargs="*",
        default=[],
        choices=("acceleration", "disturbance", "action"),
        help="observation_extras of the training env (the policy remembers them)",
    )
    video = command("video", help="render a run's step log into a GIF/MP4 clip")
    video.add_argument("run_dir", type=Path, help="a sweep's runs/<method>/seed<k> folder")
    video.add_argument("--out", type=Path, help="default RUN_DIR/episode.gif")
    video.add_argument("--stride", type=positive_int, default=2, help="every N-th logged step")
    video.add_argument("--start", type=float, default=0.0, help="first second of the clip")
    video.add_argument("--duration", type=float, help="seconds of the clip (default: to the end)")
    video.add_argument("--width", type=positive_int, default=480)
    video.add_argument("--height", type=positive_int, default=360)
    video.add_argument("--arrow-scale", type=float, default=0.15, help="m per N of disturbance")
    for name, (module_name, options_name, _, help_text) in TOP_STUDIES.items():
        study_parser = command(name, help=help_text)
        if name == wanted:
            import importlib

            from benchmarks.harness.options import add_arguments

            module = importlib.import_module(module_name)
            study_parser.description = module.__doc__
            study_parser.formatter_class = _StudyFormatter
            add_arguments(study_parser, getattr(module, options_name))
    return parser


def _all_methods() -> tuple[str, ...]:
    from controllers.registry import METHODS

    return tuple(METHODS)


def _run(
    scenario_name: str,
    methods: list[str] | None,
    seeds: list[int] | None,
    jobs: int,
    out: Path | None,
    force: bool = False,
    keep_going: bool = False,
    executor: str = "local",
    address: str | None = None,
    grid: str | None = None,
    timeout: float | None = None,
) -> Path:
    from benchmarks.harness.grids import parse_grid, write_variants
    from benchmarks.harness.scenarios import load_scenario

    scenario = load_scenario(scenario_name)
    # a scenario that names no methods runs the built-ins; --methods may add any registered
    allowed = scenario.methods if scenario.methods_given else _all_methods()
    if methods == ["all"]:  # the opt-in to the plugins
        methods = list(allowed)
    if methods and len(set(methods)) != len(methods):
        raise UsageError(f"--methods names a method twice: {' '.join(methods)}")
    unknown = [m for m in methods or [] if m not in allowed]
    if unknown:
        raise UsageError(
            f"methods {unknown} are not in scenario {scenario.name!r} "
            f"(its methods: {', '.join(scenario.methods)})"
        )
    out = out or Path("runs") / scenario.name
    if address and executor != "ray":
        raise UsageError("--address is for --executor ray")
    parsed = parse_grid(grid) if grid else None
    sweeps = (
        [(v.scenario, out / v.name) for v in write_variants(scenario, out, parsed, force)]
        if parsed or scenario.grid
        else [(scenario, out)]
    )
    with ExitStack() as stack:
        if executor == "ray" and len(sweeps) > 1:  # one cluster connection for all variants
            from benchmarks.executors.ray import ray_session

            stack.enter_context(ray_session(address, jobs))
        _sweeps(sweeps, methods, seeds, jobs, force, keep_going, executor, address, timeout)
    return out


def _sweeps(
    sweeps: list[tuple[Scenario, Path]],
    methods: list[str] | None,
    seeds: list[int] | None,
    jobs: int,
    force: bool,
    keep_going: bool,
    executor: str,
    address: str | None,
    timeout: float | None = None,
) -> None:
    import dataclasses

    from benchmarks.harness.sweep import run_sweep

    for one, folder in sweeps:
        if timeout is not None:  # --timeout: this invocation's limit, not the scenario's
            one = dataclasses.replace(one, timeout_s=timeout)
        start = time.perf_counter()
        ran = run_sweep(
            one,
            folder,
            methods=methods,
            seeds=seeds,
            jobs=jobs,
            force=force,
            keep_going=keep_going,
            executor=executor,
            address=address,
        )
        if ran:
            print(f"{one.name}: {len(ran)} runs in {time.perf_counter() - start:.1f} s -> {folder}")
        else:  # a resumed sweep with nothing left
            from benchmarks.harness.store import finished_runs

            done = len(finished_runs(folder))
            print(f"{one.name}: nothing to run, every requested run is done ({done} in {folder})")


def _table(folder: Path, command: str) -> None:
    from benchmarks.harness.grids import GRID_FILE, grid_table
    from benchmarks.report.tables import build_table

    if (folder / GRID_FILE).is_file():  # a grid: each variant's table and one across them
        grid_table(folder, command)
    else:
        build_table(folder, command=command)
    print((folder / "table.md").read_text())


def _plot(
    folder: Path,
    out: Path | None = None,
    seed: int | None = None,
    axis: str = "x",
    pred_shift: int = 0,
) -> None:
    from benchmarks.harness.scenarios import load_scenario
    from benchmarks.harness.store import finished_runs
    from benchmarks.report.figures import make_figures

    scenario = load_scenario(folder / "scenario.toml")
    if not any((run.folder / "steps.csv.gz").is_file() for run in finished_runs(folder)):
        raise FileNotFoundError(
            f"no step logs (runs/*/seed*/steps.csv.gz) under {folder}: figures need them and "
            f"they are not committed; rerun into a new folder, then plot it: auv-bench run "
            f"{folder / 'scenario.toml'} --out NEWDIR && auv-bench plot NEWDIR"
        )
    from benchmarks.report.tables import load_results

    load_results(folder)  # the same checks as table: labels, seed folders, one version
    paths = make_figures(
        folder, out, seed=seed, axis=axis, title=scenario.name, pred_shift=pred_shift
    )
    print(f"{len(paths)} figures -> {out or folder / 'figures'}")


def _listing() -> dict[str, list[dict[str, Any]]]:
    """What ``auv-bench list`` shows, as data: scenarios, methods (with why one cannot run
    here), disturbances, trajectories and executors, each marked built-in or plugin."""
    from auv_gym.disturbances import DISTURBANCES
    from auv_gym.trajectories import TRAJECTORIES
    from benchmarks.executors import EXECUTORS
    from benchmarks.harness.scenarios import list_scenarios, load_scenario
    from controllers.registry import METHODS

    def origin(builtin: bool) -> str:
        return "built-in" if builtin else "plugin"

    return {
        "scenarios": [
            {"name": n, "description": load_scenario(n).description} for n in list_scenarios()
        ],
        "methods": [
            {
                "name": spec.name,
                "description": spec.description,
                "origin": origin(spec.name in METHODS.builtin),
                "unavailable": spec.unavailable() or None,
            }
            for spec in METHODS.values()
        ],
        "disturbances": [
            {
                "name": n,
                "description": _first_line(f),
                "origin": origin(DISTURBANCES.is_builtin(n)),
            }
            for n, f in DISTURBANCES.items()
        ],
        "trajectories": [
            {
                "name": n,
                "description": _first_line(f),
                "origin": origin(TRAJECTORIES.is_builtin(n)),
            }
            for n, f in TRAJECTORIES.items()
        ],
        "executors": [
            {
                "name": n,
                "description": _first_line(f),
                "origin": origin(EXECUTORS.is_builtin(n)),
            }
            for n, f in EXECUTORS.items()
        ],
    }


def _cmd_list(args: argparse.Namespace, _invoked: str) -> None:
    listing = _listing()
    if args.json:
        print(json.dumps(listing, indent=2))
        return
    width = max(len(item["name"]) for items in listing.values() for item in items)
    heads = {
        "scenarios": "scenarios:",
        "methods": "methods:",
        "disturbances": "disturbances (env keyword disturbance=):",
        "trajectories": "trajectories (env keyword trajectory=):",
        "executors": "executors (auv-bench run --executor):",
    }
    for section, items in listing.items():
        print(heads[section])
        for item in items:
            text = item.get("description") or item.get("entry_point", "")
            plugin = " (plugin)" if item.get("origin") == "plugin" else ""
            note = f" [not here: {item['unavailable']}]" if item.get("unavailable") else ""
            print(f"  {item['name']:{width}s} {text}{plugin}{note}")


def _first_line(obj: object) -> str:
    """The first line of an object's docstring (its one-line summary), or ``""``."""
    doc = getattr(obj, "__doc__", None) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def _cmd_run(args: argparse.Namespace, _invoked: str) -> None:
    _run(
        args.scenario,
        args.methods,
        args.seeds,
        args.jobs,
        args.out,
        args.force,
        args.keep_going,
        args.executor,
        args.address,
        args.grid,
        args.timeout,
    )


def _cmd_check(args: argparse.Namespace, _invoked: str) -> None:
    from benchmarks.harness.provenance import scenario_hash
    from benchmarks.harness.scenarios import describe_randomness, load_scenario

    sc = load_scenario(args.scenario)
    print(
        f"{sc.name}: ok (hash {scenario_hash(Path(sc.source).read_bytes())}); "
        f"{len(sc.methods)} methods x {sc.seeds} seeds; env {sc.env}. "
        f"{describe_randomness(sc)}"
    )


def _cmd_reproduce(args: argparse.Namespace, invoked: str) -> None:
    start = time.perf_counter()
    out = _run("paper-sim", None, args.seeds, args.jobs, args.out, args.force)
    _table(out, invoked)
    _plot(out)
    note = committed_version_note("paper-sim")
    if note:
        print(note)
    print(f"reproduce: {time.perf_counter() - start:.1f} s")


def committed_version_note(name: str, results: Path = Path("results")) -> str | None:
    """A sentence when the committed table ``results/<name>`` (in this folder, a checkout)
    was made from another version of the shipped scenario ``name``: whether the two versions
    run the same (then its numbers are the ones to expect) or in what they differ. None when
    there is no committed table here or it was made from the shipped file itself."""
    from benchmarks.harness.scenarios import load_scenario, load_scenario_text

    label = results / name / "scenario.toml"
    if not label.is_file():
        return None
    shipped = load_scenario(name)
    try:
        committed = load_scenario_text(label.read_bytes(), str(label))
    except UsageError as exc:
        return f"note: {label} cannot be read as a scenario ({exc}); not compared"
    if committed.digest == shipped.digest:
        return None
    differ = shipped.version_differences(committed)
    where = f"{results / name} was made from another version of the scenario {name!r} (hash "
    where += f"{committed.digest}; the shipped file's is {shipped.digest})"
    if not differ:
        return (
            f"note: {where}, which runs the same (they differ in wording or the format's "
            "aliases only): its numbers are the ones to expect"
        )
    return f"note: {where}, which differs in {', '.join(differ)}: its numbers need not match"


def _study(entry: tuple[str, str, str], argv: list[str], prog: str) -> Any:
    """The options of a study's command line ``argv`` (parsed by the parser built from its
    options dataclass, ``prog`` its name in messages) and the function that runs them."""
    import importlib

    from benchmarks.harness.options import parse

    module_name, options_name, run_name = entry
    module = importlib.import_module(module_name)
    options = parse(getattr(module, options_name), argv, prog, module.__doc__)
    return options, getattr(module, run_name)


def _run_study(entry: tuple[str, str, str], argv: list[str], prog: str) -> None:
    """Parse and run a study; its non-zero exit status becomes this one's."""
    options, run = _study(entry, argv, prog)
    code = run(options)
    if code:
        raise SystemExit(code)


def _cmd_perf(args: argparse.Namespace, _invoked: str) -> None:
    if args.name != "all":
        _run_study(PERF[args.name], args.options, f"auv-bench perf {args.name}")
        return
    every = _Parser(prog="auv-bench perf all", allow_abbrev=False)
    every.add_argument("--out", type=_out_dir, default=DEFAULT_OUT / "perf")
    out = every.parse_args(args.options).out
    from threadpoolctl import threadpool_limits

    from benchmarks.studies import perf

    threadpool_limits(1)  # timings measure code, not BLAS/OpenMP thread contention
    out.mkdir(parents=True, exist_ok=True)
    perf.run_env(5000, 3, out / "perf_env.md")
    compare = perf.RESULTS / "paper-sim"  # the committed sweep's ms columns
    perf.run_mpc(None, 8, out / "perf_mpc.md", compare=compare)
    perf.run_estimators(None, out / "perf_estimators.md", compare=compare)


def _cmd_study(args: argparse.Namespace, _invoked: str) -> None:
    _run_study(STUDIES[args.name], args.options, f"auv-bench study {args.name}")


def _train_conf(args: argparse.Namespace) -> dict[str, Any] | None:
    """``train``'s keywords from ``--conf-file`` (None without one)."""
    if args.conf_file is None:
        if args.family is not None:
            raise UsageError("--family names an entry of --conf-file")
        return None
    from benchmarks.rl.conf import load_conf
    from benchmarks.rl.train import from_conf

    defaults = _parser().parse_args(["train-rl"])
    given = [n for n in _CONF_SETS if getattr(args, n) != getattr(defaults, n)]
    if given:
        flags = ", ".join("--" + n.replace("_", "-") for n in given)
        raise UsageError(f"--conf-file sets the training setup: drop {flags} (or edit the file)")
    conf = load_conf(args.conf_file, args.family or args.conf_file.stem)
    return from_conf(conf)


#: The train-rl options a --conf-file sets (given with one, they are refused).
_CONF_SETS = (
    "algo",
    "timesteps",
    "envs",
    "train_freq",
    "gradient_steps",
    "hyperparams",
    "frame_stack",
    "dofs",
    "scenes",
    "norm_reward",
    "sensors",
    "alive_bonus",
    "extras",
    "residual",
)


def _cmd_train_rl(args: argparse.Namespace, _invoked: str) -> None:
    try:
        conf = _train_conf(args)
    except ImportError as exc:
        raise UsageError(f"train-rl needs the rl extra (pip install '.[rl]'): {exc}") from None
    if args.export_zoo is not None:
        if conf is None:
            raise UsageError("--export-zoo writes a --conf-file entry: give --conf-file")
        from benchmarks.rl.zoo import write_zoo_conf, zoo_command

        path = write_zoo_conf(conf["conf"], args.export_zoo)
        print(f"wrote {path}; train it with rl-zoo3 (pip install '.[zoo]'):")
        print(zoo_command(conf["conf"], path, seed=args.seed))
        return
    algo = conf["algo"] if conf is not None else (args.algo or "sac")
    out = args.out or DEFAULT_OUT / "rl" / algo
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not args.force:
        raise UsageError(
            f"{out} exists and is not empty (a policy trained there would replace its "
            "files): pass --force or another --out"
        )
    try:
        from benchmarks.rl.train import train
    except ImportError as exc:
        raise UsageError(f"train-rl needs the rl extra (pip install '.[rl]'): {exc}") from None
    if conf is not None:
        print(train(seed=args.seed, out=out, vec_env=args.vec_env, **conf))
        return
    print(
        train(
            algo,
            args.timesteps,
            args.seed,
            args.envs,
            out,
            extras=tuple(args.extras),
            alive_bonus=args.alive_bonus,
            train_freq=args.train_freq,
            gradient_steps=args.gradient_steps,
            sensors=tuple(args.sensors),
            hyperparams=args.hyperparams,
            norm_reward=args.norm_reward,
            frame_stack=args.frame_stack,
            dofs=tuple(args.dofs),
            scenes=tuple(args.scenes),
            residual=args.residual,
            vec_env=args.vec_env,
        )
    )


def _cmd_video(args: argparse.Namespace, _invoked: str) -> None:
    # headless by default (read when mujoco is first imported, which happens below)
    os.environ.setdefault("MUJOCO_GL", "egl")
    from benchmarks.report.video import render_run

    path, frames = render_run(
        args.run_dir,
        args.out,
        stride=args.stride,
        start=args.start,
        duration=args.duration,
        width=args.width,
        height=args.height,
        arrow_scale=args.arrow_scale,
    )
    print(f"{frames} frames -> {path}")


#: One function per sub-command, each ``(args, invoked command line) -> None``.
COMMANDS = {
    "list": _cmd_list,
    "run": _cmd_run,
    "check": _cmd_check,
    "table": lambda args, invoked: _table(args.dir, invoked),
    "plot": lambda args, _invoked: _plot(args.dir, args.out, args.seed, args.axis, args.pred_shift),
    "reproduce": _cmd_reproduce,
    "perf": _cmd_perf,
    "study": _cmd_study,
    "train-rl": _cmd_train_rl,
    "video": _cmd_video,
}


def _wanted(argv: list[str]) -> str | None:
    """The command of ``argv`` (its first word that is not an option: the top-level
    options take no values)."""
    return next((word for word in argv if not word.startswith("-")), None)


def _run_top_study(args: argparse.Namespace, argv: list[str]) -> None:
    """Run the study command ``args.command`` on its parsed options; its non-zero exit
    status becomes this one's."""
    import importlib

    from benchmarks.harness.options import from_namespace
    from benchmarks.harness.provenance import command_text

    module_name, options_name, run_name, _ = TOP_STUDIES[args.command]
    module = importlib.import_module(module_name)
    options = from_namespace(getattr(module, options_name), args, command_text("auv-bench", argv))
    code = getattr(module, run_name)(options)
    if code:
        raise SystemExit(code)


def parse_command(argv: list[str]) -> argparse.Namespace:
    """Parse ``auv-bench ARGV`` as today's CLI would, running nothing: the top-level
    options, and for ``perf`` / ``study`` and the study commands (:data:`TOP_STUDIES`) the
    options of the module that runs it (the parser built from its options dataclass); what
    committed reports' commands are checked with (tests/test_committed_records.py).

    Raises:
        SystemExit: the command does not parse (argparse's message on stderr).
    """
    args = _parser(_wanted(argv)).parse_args(argv)
    if args.command == "perf" and args.name == "all":
        every = _Parser(prog="auv-bench perf all", allow_abbrev=False)
        every.add_argument("--out")
        every.parse_args(args.options)
    elif args.command in ("perf", "study"):
        entry = (PERF if args.command == "perf" else STUDIES)[args.name]
        _study(entry, args.options, f"auv-bench {args.command} {args.name}")
    return args


def main(argv: list[str] | None = None) -> int:
    """``auv-bench``: 0 on success, 2 on bad input (one line on stderr)."""
    words = list(sys.argv[1:] if argv is None else argv)
    args = _parser(_wanted(words)).parse_args(words)
    invoked = " ".join(["auv-bench", *words])
    trusted = args.trust_plugins_all or getattr(args, "trust_plugins", False)
    before = os.environ.get(TRUST_PLUGINS_ENV)
    if trusted:  # for this command, its worker processes included
        os.environ[TRUST_PLUGINS_ENV] = "1"
    try:
        if args.command in TOP_STUDIES:
            _run_top_study(args, words)
        else:
            COMMANDS[args.command](args, invoked)
    except (UsageError, FileNotFoundError) as exc:  # bad input; anything else is a bug
        sys.stderr.write(f"auv-bench: error: {str(exc).splitlines()[0]}\n")
        return 2
    except BrokenPipeError:  # the reader went away (`auv-bench list | head`): not an error
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that the exit's flush does not raise again
        return 0
    finally:
        if trusted and before is None:
            os.environ.pop(TRUST_PLUGINS_ENV, None)
        elif trusted and before is not None:
            os.environ[TRUST_PLUGINS_ENV] = before
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
