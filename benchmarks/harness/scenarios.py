"""Scenarios as data: one TOML file per scenario, validated on load.

A scenario file has the tables::

    name = "paper-sim"                 # required, str
    description = "..."                # optional, str
    post_hoc = "..."                   # optional: why it was built after the data that
                                       # judge it were seen (every table it makes says so)
    [env]                              # keywords of auv_gym/BlueROV2-v1: the fields of
                                       # auv_gym.config.EnvConfig (see below)
    [controller]                       # optional: params = name of the controllers' model;
                                       # authors = the authors' switches every MPC method
                                       # applies ("all", or a list; controllers.authors)
    [run]                              # methods (registry names; omitted: the built-in
                                       # ones, in the registry's order; `auv-bench run
                                       # --methods all` adds the plugins), seeds (int >= 1),
                                       # disturbed_axes (subset of x, y, z, mz),
                                       # prediction_metric ("model": ours, default;
                                       # "paper": the authors', benchmarks.harness.metrics),
                                       # timeout_s (wall-clock limit of one run, s)
    [paper]                            # optional: the paper's values per method
                                       # { prediction, trajectory, comp_ms }
    [method.df-gp]                     # optional, per method: options of its builder
                                       # (e.g. lambdas = [1.0, 0.9]; controllers.methods)
    [method.my-mpc]                    # a method from outside the registry: entry_point =
                                       # "pkg.module:build" (+ optional label, colour,
                                       # description); registered when the scenario loads
    [grid]                             # optional: "env.sensors" = ["ideal", "bluerov2"], ...
                                       # expands into variants (benchmarks.harness.grids)
    [constraints]                      # optional: limits scored per run (walls, surface,
                                       # depth m; tilt_deg; speed m/s; saturation = true;
                                       # false removes one; the pool has defaults:
                                       # benchmarks.harness.constraints)

``[env]`` disturbances may be nested specs ``{ type = "current", velocity = [...] }``; a
``sequence`` takes ``segments = [[start_s, spec], ...]`` and a ``sum`` takes ``parts = [spec,
...]`` (``auv_gym.disturbances.from_spec``). Any number in ``disturbance_kwargs`` may be a
declared range ``{ uniform = [low, high] }``: each seed then draws a new realisation of it
(with the initial offset and the noise), so the confidence intervals over seeds cover the
scenario's spread, not only its noise. Errors name the file, the offending key and the
allowed values.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import gymnasium as gym

import auv_gym  # noqa: F401  (registers the environments)
from auv_gym.config import toml_schema
from auv_gym.disturbances import BUILTIN_DISTURBANCES, DISTURBANCES, Randomized, from_spec
from auv_gym.params import PARAMETER_SETS
from benchmarks.harness.constraints import resolve as resolve_constraints
from benchmarks.harness.errors import UsageError
from benchmarks.harness.provenance import scenario_hash
from benchmarks.harness.trust import TRUST_PLUGINS_ENV, plugins_trusted
from controllers.authors import resolve as resolve_authors
from controllers.registry import AXES, METHODS

__all__ = [
    "SCENARIO_DIR",
    "Scenario",
    "ScenarioError",
    "committed_version",
    "describe_randomness",
    "list_scenarios",
    "load_scenario",
    "load_scenario_text",
    "scenario_env",
]

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
#: The most seeds a scenario may ask for.
MAX_SEEDS = 10_000

_TOP = {
    "name": str,
    "description": str,
    "post_hoc": str,
    "env": dict,
    "controller": dict,
    "run": dict,
    "paper": dict,
    "method": dict,
    "grid": dict,
    "constraints": dict,
}
_CONTROLLER = {"params": str, "authors": (str, list, dict)}
_RUN = {
    "methods": list,
    "seeds": int,
    "disturbed_axes": list,
    "prediction_metric": str,
    "timeout_s": (int, float),
}
PREDICTION_METRICS = ("model", "paper")
_PAPER = {"prediction": float, "trajectory": float, "comp_ms": float}
_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*(\.[A-Za-z0-9_-]+)*")


class ScenarioError(UsageError):
    """A scenario file is invalid; the message names the file and the key."""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (see the module docstring)."""

    name: str
    description: str
    env: dict[str, Any]
    controller_params: str | None
    methods: tuple[str, ...]
    seeds: int
    disturbed_axes: tuple[str, ...]
    paper: dict[str, dict[str, float]] = field(default_factory=dict)
    source: str = ""
    #: per method, keyword options of its builder (``[method.<name>]``)
    method_options: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: dotted key -> values (``[grid]``; expanded by :func:`benchmarks.harness.grids.expand`)
    grid: dict[str, list] = field(default_factory=dict)
    #: the authors' switches every MPC method applies (``[controller] authors``, as
    #: written: a spec of :func:`controllers.authors.resolve`; None: none)
    controller_authors: Any = None
    #: which prediction error the table reports (``[run] prediction_metric``)
    prediction_metric: str = "model"
    #: content hash of the exact bytes it was parsed from (``provenance.scenario_hash``)
    digest: str = ""
    #: wall-clock limit of one run (s; ``[run] timeout_s``) -- a run past it is a failed run
    timeout_s: float | None = None
    #: whether ``[run] methods`` named the methods (else the built-in ones)
    methods_given: bool = True
    #: why the scenario is post hoc (built after the data that judge it were seen; every
    #: table it makes says so), ``""`` for a scenario fixed before its validation data
    post_hoc: str = ""
    #: the constraints scored per run -- the scene's defaults and ``[constraints]``
    #: (:func:`benchmarks.harness.constraints.resolve`)
    constraints: dict[str, float | bool] = field(default_factory=dict)

    def method_kwargs(self, method: str) -> dict[str, Any]:
        """Keyword options of ``method``'s builder: its ``[method.<name>]`` table, plus
        ``authors`` from ``[controller]`` for the methods whose builder takes it (the MPC
        methods; a model-free policy has no pipeline to switch)."""
        options = dict(self.method_options.get(method, {}))
        if self.controller_authors is not None and "authors" in METHODS[method].option_names():
            options.setdefault("authors", self.controller_authors)
        return options

    def normalised_env(self) -> dict[str, Any]:
        """The ``[env]`` table with the format's aliases resolved (``sensor_noise = true`` ->
        ``sensors = "white"``, ``false`` -> ``"ideal"``): what the env is given."""
        env = dict(self.env)
        if "sensor_noise" in env:  # the scenario-file alias of v0's keyword
            env["sensors"] = "white" if env.pop("sensor_noise") else "ideal"
        return env

    def version_differences(self, other: Scenario) -> list[str]:
        """What two versions of a scenario differ in *as they run*: the names of the fields
        (``env.<key>`` for the env's) whose values differ, aliases resolved. Empty when both
        run the same scenario (the files may still differ in comments, the description,
        layout or an alias): then their runs agree number for number."""
        mine, theirs = self.normalised_env(), other.normalised_env()
        differ = [
            f"env.{k}" for k in sorted(set(mine) | set(theirs)) if mine.get(k) != theirs.get(k)
        ]
        for name in _RUN_FIELDS:
            if getattr(self, name) != getattr(other, name):
                differ.append(name)
        return differ

    def env_kwargs(self, disturbance_free: bool = False) -> dict[str, Any]:
        """Keyword arguments for ``gym.make`` (fresh objects each call)."""
        kwargs = self.normalised_env()
        spec_kwargs = kwargs.pop("disturbance_kwargs", {})
        name = kwargs.pop("disturbance", "zero")
        kwargs["disturbance"] = (
            "zero" if disturbance_free else from_spec({"type": name, **spec_kwargs})
        )
        return kwargs


#: The fields besides ``env`` that decide what a scenario's runs compute.
_RUN_FIELDS = (
    "name",
    "controller_params",
    "methods",
    "seeds",
    "disturbed_axes",
    "method_options",
    "grid",
    "controller_authors",
    "prediction_metric",
    "timeout_s",
    "constraints",
)


def random_sources(scenario: Scenario) -> list[str]:
    """What a seed of this scenario draws anew, in words; empty when nothing is random."""
    kwargs = scenario.env_kwargs()
    disturbance = kwargs["disturbance"]
    ranges = disturbance.declared_ranges if isinstance(disturbance, Randomized) else {}
    drawn = [f"{name} in [{lo:g}, {hi:g}]" for name, (lo, hi) in ranges.items()]
    for name, value in (scenario.env.get("unmodelled_damping") or {}).items():
        if isinstance(value, dict) and "uniform" in value:
            lo, hi = value["uniform"]
            drawn.append(f"the plant's extra damping {name} in [{lo:g}, {hi:g}]")
    offset = scenario.env.get("reset_noise_scale", 0.0)
    if offset:
        drawn.append(f"the initial offset (±{offset:g} per state)")
    if kwargs.get("sensors", "ideal") != "ideal":
        drawn.append("the sensor noise")
    if _disturbance_draws(scenario):
        drawn.append("the disturbance's noise")
    return drawn


def describe_randomness(scenario: Scenario) -> str:
    """One sentence: what a seed of this scenario draws anew -- or that nothing is random
    (then every seed repeats one run, and the intervals over seeds say nothing)."""
    drawn = random_sources(scenario)
    if not drawn:
        return (
            "Nothing in this scenario is random: every seed repeats the same run, so an "
            "interval over seeds is 0 and says nothing about another run."
        )
    return (
        "Each seed draws "
        + ", ".join(drawn[:-1])
        + (" and " if len(drawn) > 1 else "")
        + drawn[-1]
        + " anew."
    )


def _disturbance_draws(scenario: Scenario, seconds: float = 120.0) -> bool:
    """Whether the scenario's disturbance differs between two seeds (its own noise): its
    wrench sampled over ``seconds`` at the control period after resets with seeds 0 and 1
    (the declared ranges are described apart)."""
    import numpy as np

    dt = float(scenario.env.get("control_period", 0.05))
    traces = []
    for seed in (0, 1):
        disturbance = scenario.env_kwargs()["disturbance"]
        if isinstance(disturbance, Randomized):  # its ranges are described apart
            disturbance = copy.deepcopy(disturbance.nominal)
        disturbance.reset(np.random.default_rng(seed))
        times = dt * np.arange(round(seconds / dt))
        traces.append(np.array([disturbance.sample(float(t), dt).wrench for t in times]))
    return not np.array_equal(traces[0], traces[1])


#: ``[env]`` keys of the scenario format that are not env keywords: ``sensor_noise``
#: (v0's keyword, gone from the env) is read as ``sensors = "white"`` (true) or ``"ideal"``
#: (false), so that the scenario files of committed sweeps -- whose hash covers their
#: bytes -- still load, table and resume. New files use ``sensors``.
_FORMAT_ALIASES: dict[str, type] = {"sensor_noise": bool}


@cache
def _env_schema() -> dict[str, type | tuple[type, ...]]:
    """``[env]``: the keywords of :class:`auv_gym.config.EnvConfig` and their TOML types
    (the env's own schema: nothing to keep in step by hand), and the format's aliases."""
    schema: dict[str, type | tuple[type, ...]] = {
        name: types[0] if len(types) == 1 else types
        for name, types in toml_schema().items()
        if types
    }
    return {**schema, **_FORMAT_ALIASES}


def _check_table(table: dict, schema: dict, where: str) -> None:
    for key, value in table.items():
        if key not in schema:
            raise ScenarioError(
                f"{where}: unknown key {key!r}; allowed: {', '.join(sorted(schema))}"
            )
        expected = schema[key]
        ok = isinstance(value, expected) and not (expected is int and isinstance(value, bool))
        if expected is float:
            ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not ok:
            names = (
                expected.__name__
                if isinstance(expected, type)
                else " or ".join(t.__name__ for t in expected)
            )
            raise ScenarioError(f"{where}: key {key!r} must be {names}, got {type(value).__name__}")


def _choice(value: str | None, allowed: Iterable[Any], where: str, what: str) -> None:
    """Refuse ``value`` (if given) unless it is one of ``allowed``."""
    if value is not None and value not in allowed:
        raise ScenarioError(
            f"{where}: unknown {what} {value!r}; allowed: {', '.join(map(str, allowed))}"
        )


def _parse_run(run: dict, source: str) -> tuple[tuple[str, ...], int, tuple[str, ...]]:
    """``[run]``: methods (default the built-in ones: a plugin joins a scenario only by
    name), seeds (>= 1), disturbed axes."""
    _check_table(run, _RUN, f"{source} [run]")
    methods = tuple(run.get("methods", METHODS.defaults))
    if not methods:
        raise ScenarioError(f"{source} [run]: methods must name at least one method")
    for m in methods:
        _choice(m, METHODS, f"{source} [run]", "method")
    if len(set(methods)) != len(methods):
        twice = sorted({m for m in methods if methods.count(m) > 1})
        raise ScenarioError(f"{source} [run]: methods names {', '.join(twice)} twice")
    seeds = run.get("seeds", 1)
    if not 1 <= seeds <= MAX_SEEDS:
        raise ScenarioError(f"{source} [run]: seeds must be in 1..{MAX_SEEDS}, got {seeds}")
    axes = tuple(run.get("disturbed_axes", ["x", "y"]))
    for a in axes:
        _choice(a, AXES, f"{source} [run]", "disturbed axis")
    return methods, int(seeds), axes


#: The keys of a ``[method.<name>]`` table that register the method rather than configure it.
_REGISTRATION = {"entry_point": str, "label": str, "colour": str, "description": str}


def _register_entry_points(tables: dict, source: str) -> dict[str, Any]:
    """Register every ``[method.<name>]`` that names an ``entry_point`` (in this process:
    each worker that loads the scenario does the same) and return the tables with the
    registration keys taken out, leaving the builder's options.

    An entry point is code: it is imported only when :func:`plugins_trusted` (the opt-in
    ``AUV_GYM_TRUST_PLUGINS=1``, or ``auv-bench --trust-plugins``), or when this process
    registered the same method from the same entry point already (its own code, e.g. an
    installed plugin). Otherwise it is a :class:`ScenarioError` that says so."""
    from controllers.registry import register_method, unregister_method

    out: dict[str, Any] = {}
    for name, table in tables.items():
        if not isinstance(table, dict) or "entry_point" not in table:
            out[name] = table
            continue
        where = f"{source} [method.{name}]"
        meta = {k: table[k] for k in _REGISTRATION if k in table}
        _check_table(meta, _REGISTRATION, where)
        entry_point = meta.pop("entry_point")
        known = METHODS.get(name)
        if known is not None and known.entry_point != entry_point:
            raise ScenarioError(
                f"{where}: method {name!r} is registered already ({known.entry_point}); "
                "give the scenario's method another name"
            )
        if known is None and not plugins_trusted():
            raise ScenarioError(
                f"{where}: entry_point {entry_point!r} not imported: a scenario's entry points "
                f"run code; if you trust {source}, pass --trust-plugins or set "
                f"{TRUST_PLUGINS_ENV}=1 (or install and register the method yourself)"
            )
        try:
            spec = register_method(name, entry_point, **meta, override=known is not None)
            spec.option_names()  # imports the builder: a wrong path fails here
        except (ValueError, TypeError, ImportError, AttributeError) as exc:
            if known is None:
                unregister_method(name)
            raise ScenarioError(f"{where}: entry_point {entry_point!r}: {exc}") from None
        out[name] = {k: v for k, v in table.items() if k not in _REGISTRATION}
    return out


def _parse_method_options(tables: dict, source: str) -> dict[str, dict[str, Any]]:
    """``[method.<name>]``: each a registered method, its options accepted by its builder;
    the method is built once, so that a bad value fails here too (building is cheap: no
    episode, no solver call)."""
    from controllers.registry import make_method

    out = {}
    for name, options in tables.items():
        _choice(name, METHODS, f"{source} [method]", "method")
        if not isinstance(options, dict):
            raise ScenarioError(f"{source} [method.{name}]: must be a table of options")
        try:
            METHODS[name].check_options(options)
            if not METHODS[name].unavailable():
                make_method(name, **options)
        except (ValueError, TypeError) as exc:
            raise ScenarioError(f"{source} [method.{name}]: {exc}") from None
        out[name] = dict(options)
    return out


def _parse_grid(grid: dict, source: str) -> dict[str, list]:
    """``[grid]``: dotted keys (``env.X``, ``controller.params``, ``method.<name>.<option>``)
    to non-empty lists of values; the variants themselves are validated when expanded."""
    for key, values in grid.items():
        if not re.fullmatch(r"(env|controller|method)\.[^.\s]+(\.[^.\s]+)*", key):
            raise ScenarioError(
                f"{source} [grid]: key {key!r} must be env.<key>[.<sub-key>...], "
                "controller.params or method.<name>.<option>"
            )
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"{source} [grid]: {key!r} must be a non-empty list of values")
        seen = [repr(v) for v in values]
        if len(set(seen)) != len(seen):
            raise ScenarioError(f"{source} [grid]: {key!r} lists a value twice: {values!r}")
    return dict(grid)


def _parse_paper(paper: dict, source: str) -> dict[str, dict[str, float]]:
    """``[paper]``: the paper's values per method."""
    out = {}
    for method, values in paper.items():
        _choice(method, METHODS, f"{source} [paper]", "method")
        if not isinstance(values, dict):
            raise ScenarioError(f"{source} [paper]: {method!r} must be a table")
        _check_table(values, _PAPER, f"{source} [paper.{method}]")
        out[method] = {k: float(v) for k, v in values.items()}
    return out


def _parse(data: dict, source: str, digest: str = "") -> Scenario:
    _check_table(data, _TOP, source)
    if "name" not in data:
        raise ScenarioError(f"{source}: missing key 'name'")
    if not _SAFE_NAME.fullmatch(data["name"]):
        raise ScenarioError(
            f"{source}: name {data['name']!r} must be a safe identifier "
            "(letters, digits, '-', '_', '.'; it names folders)"
        )
    env = dict(data.get("env", {}))
    _check_table(env, _env_schema(), f"{source} [env]")
    if "sensor_noise" in env and "sensors" in env:
        raise ScenarioError(f"{source} [env]: give sensors or its old alias sensor_noise, not both")
    _choice(env.get("params"), PARAMETER_SETS, f"{source} [env]", "params")
    controller = data.get("controller", {})
    _check_table(controller, _CONTROLLER, f"{source} [controller]")
    ctrl_params = controller.get("params")
    _choice(ctrl_params, PARAMETER_SETS, f"{source} [controller]", "params")
    try:
        resolve_authors(controller.get("authors"))
    except ValueError as exc:
        raise ScenarioError(f"{source} [controller]: {exc}") from None
    method_tables = _register_entry_points(data.get("method", {}), source)
    methods, seeds, axes = _parse_run(data.get("run", {}), source)
    metric = data.get("run", {}).get("prediction_metric", "model")
    timeout = data.get("run", {}).get("timeout_s")
    if timeout is not None and (isinstance(timeout, bool) or not 0 < timeout < math.inf):
        raise ScenarioError(f"{source} [run]: timeout_s must be a time in s > 0, got {timeout!r}")
    _choice(metric, PREDICTION_METRICS, f"{source} [run]", "prediction_metric")
    try:
        constraints = resolve_constraints(
            data.get("constraints"), str(env.get("scene", "open_water"))
        )
    except ValueError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    scenario = Scenario(
        name=data["name"],
        description=data.get("description", ""),
        env=env,
        controller_params=ctrl_params,
        methods=methods,
        seeds=seeds,
        disturbed_axes=axes,
        paper=_parse_paper(data.get("paper", {}), source),
        source=source,
        method_options=_parse_method_options(method_tables, source),
        grid=_parse_grid(data.get("grid", {}), source),
        controller_authors=controller.get("authors"),
        prediction_metric=metric,
        digest=digest,
        post_hoc=data.get("post_hoc", ""),
        methods_given="methods" in data.get("run", {}),
        timeout_s=None if timeout is None else float(timeout),
        constraints=constraints,
    )
    try:  # build the env once, so that every bad [env] value fails here, not in a run
        gym.make("auv_gym/BlueROV2-v1", **scenario.env_kwargs()).close()
    except (ValueError, TypeError) as exc:
        raise ScenarioError(f"{source} [env]: {str(exc).splitlines()[0]}") from None
    plugins = sorted(
        name
        for name in _disturbance_types(env)
        if DISTURBANCES.get(name) is not BUILTIN_DISTURBANCES.get(name, object())
    )
    if plugins:
        _check_reproducible(scenario, plugins)
    return scenario


def _disturbance_types(env: dict) -> set[str]:
    """Every disturbance name a scenario's ``[env]`` uses (nested specs included)."""
    found: set[str] = set()

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            if isinstance(node.get("type"), str):
                found.add(node["type"])
            for value in node.values():
                walk(value)
        elif isinstance(node, list | tuple):
            for value in node:
                walk(value)

    if isinstance(env.get("disturbance"), str):
        found.add(env["disturbance"])
    walk(env.get("disturbance"))
    walk(env.get("disturbance_kwargs"))
    return found


def _check_reproducible(scenario: Scenario, plugins: Sequence[str], steps: int = 40) -> None:
    """A third-party disturbance must be a function of the episode's seed: two envs reset
    with one seed and stepped with zero thrust give the same disturbance, else the seeds
    of a sweep could not be rerun (or paired across methods).

    Raises:
        ScenarioError: the two realisations differ (one line naming the plugins).
    """
    import numpy as np

    deltas = []
    for _ in range(2):
        env = gym.make("auv_gym/BlueROV2-v1", **scenario.env_kwargs())
        env.reset(seed=12345)
        zero = np.zeros(env.action_space.shape or (4,))
        trace = []
        for _ in range(steps):  # up to an early end: a diverging plant is not irreproducible
            _, _, terminated, truncated, info = env.step(zero)
            trace.append(info["delta"].copy())
            if terminated or truncated:
                break
        env.close()
        deltas.append(np.array(trace))
    same = deltas[0].shape == deltas[1].shape and np.array_equal(
        deltas[0], deltas[1], equal_nan=True
    )
    if not same:
        raise ScenarioError(
            f"{scenario.source} [env]: disturbance {', '.join(plugins)} is not reproducible: "
            "two resets with one seed gave two realisations (draw from the episode's "
            "generator, the rng reset() hands the disturbance, not a generator of its own)"
        )


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name (``paper-sim``) or any TOML file by path."""
    path = Path(name_or_path)
    if not path.suffix:
        path = SCENARIO_DIR / f"{name_or_path}.toml"
        if not path.is_file():
            raise ScenarioError(
                f"unknown scenario {str(name_or_path)!r}; shipped: "
                f"{', '.join(list_scenarios())} (or pass a .toml path)"
            )
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(f"scenario file {str(path)!r} not found") from None
    except IsADirectoryError:
        raise ScenarioError(f"scenario {str(path)!r} is a directory, not a TOML file") from None
    return load_scenario_text(text, str(path))


def load_scenario_text(text: bytes, source: str) -> Scenario:
    """A scenario parsed from exactly ``text`` (the bytes of the file ``source``, which is
    not read again): what a run executes and the hash it records come from the same bytes."""
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise ScenarioError(f"{source}: not a text (UTF-8) file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    return _parse(data, source, scenario_hash(text))


def committed_version(name_or_path: str | Path, results: Path = Path("results")) -> Scenario:
    """The scenario as its committed sweep ran it: the label ``results/<name>/scenario.toml``
    when that runs the same as the shipped file (a later wording of it, such as the
    ``sensor_noise`` -> ``sensors`` migration: :meth:`Scenario.version_differences` is
    empty), else the shipped file (or the path given). New runs then join the committed ones
    under one scenario version, and a study that mixes them (``study rl-seeds``) finds one
    digest."""
    shipped = load_scenario(name_or_path)
    label = results / shipped.name / "scenario.toml"
    if Path(shipped.source).resolve() == label.resolve() or not label.is_file():
        return shipped
    try:
        committed = load_scenario_text(label.read_bytes(), str(label))
    except ScenarioError:
        return shipped
    return committed if not shipped.version_differences(committed) else shipped


def scenario_env(name_or_path: str | Path) -> gym.Env:
    """A fresh ``auv_gym/BlueROV2-v1`` with a scenario's ``[env]`` keywords."""
    return gym.make("auv_gym/BlueROV2-v1", **load_scenario(name_or_path).env_kwargs())


def list_scenarios() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def paper_value(scenario: Scenario, method: str, key: str) -> float:
    """The paper's value for a method and key, NaN if it has none."""
    return scenario.paper.get(method, {}).get(key, math.nan)
