"""The plugin API: methods from outside the project, found the way an installed package is
found (an ``*.dist-info`` with ``entry_points.txt`` on ``sys.path``, read by
``importlib.metadata``), registered at run time, or named by a scenario's ``entry_point``;
then swept, listed and tabled like the built-ins."""

from __future__ import annotations

import importlib
import json
import sys
import tomllib
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401
from auv_gym.disturbances import DISTURBANCES, unregister_disturbance
from benchmarks import cli
from benchmarks.harness.errors import SweepError
from benchmarks.harness.runner import run_episode
from benchmarks.harness.scenarios import ScenarioError, load_scenario
from benchmarks.harness.sweep import run_sweep
from controllers.pd import PDController
from controllers.registry import METHODS, register_method, unregister_method

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def install_example(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, example: str) -> dict:
    """Make ``examples/<example>`` an installed distribution: its module on ``sys.path`` and a
    dist-info folder holding the entry points its ``pyproject.toml`` declares (what pip
    writes into site-packages). Returns the declared entry points by group."""
    project = tomllib.loads((EXAMPLES / example / "pyproject.toml").read_text())["project"]
    groups = project["entry-points"]
    site = write_dist_info(tmp_path / "site", project["name"], project["version"], groups)
    monkeypatch.syspath_prepend(str(EXAMPLES / example))
    monkeypatch.syspath_prepend(str(site))
    importlib.invalidate_caches()
    return groups


def write_dist_info(site: Path, name: str, version: str, groups: dict) -> Path:
    """``site/<name>-<version>.dist-info`` with METADATA and the entry points ``groups``
    (group -> {name: "module:object"}); returns ``site``."""
    info = site / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    (info / "entry_points.txt").write_text(
        "".join(
            f"[{group}]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items())
            for group, eps in groups.items()
        )
    )
    return site


@pytest.fixture
def pid_plugin(tmp_path, monkeypatch):
    groups = install_example(tmp_path, monkeypatch, "custom_controller")
    try:
        yield groups
    finally:
        unregister_method("pid")
        sys.modules.pop("auv_gym_pid", None)


def test_an_installed_method_is_listed_swept_and_tabled(pid_plugin, tmp_path, capsys):
    assert pid_plugin["auv_gym.methods"] == {"pid": "auv_gym_pid:build"}
    assert "pid" in METHODS.discover()
    assert METHODS["pid"].description == "PID tracking with model feed-forward (example plugin)."
    assert cli.main(["list"]) == 0
    assert any(line.split()[:1] == ["pid"] for line in capsys.readouterr().out.splitlines())
    out = tmp_path / "sweep"
    scenario = EXAMPLES / "custom_controller" / "pid-lemniscate.toml"
    args = ["run", str(scenario), "--out", str(out), "--jobs", "1", "--seeds", "1"]
    assert cli.main(args) == 0
    assert (out / "runs" / "pid" / "seed0" / "summary.json").is_file()
    assert cli.main(["table", str(out)]) == 0
    rows = (out / "table.md").read_text().splitlines()
    assert any("| pid " in row for row in rows), rows


@pytest.mark.usefixtures("pid_plugin")
def test_the_example_pid_removes_the_pd_offset_under_a_constant_force():
    """Independent truth: under a constant surge force the PD settles with an offset
    ``F / (m kp)``; the integral drives it to zero."""
    from auv_gym_pid import PIDController

    force = 20.0
    finals = {}
    for controller in (PDController(), PIDController()):
        env = gym.make(
            "auv_gym/BlueROV2-v1",
            trajectory="hover",
            disturbance="sine",
            disturbance_kwargs={"amplitude": 0.0, "period": 1.0, "offset": [force, 0, 0, 0]},
        )
        log = run_episode(env, controller, seed=0, max_steps=1200)
        env.close()
        finals[type(controller).__name__] = float(log.position_error.iloc[-100:].mean())
    params = PDController().kp[0]
    offset = force / (gym.make("auv_gym/BlueROV2-v1").unwrapped.params.mass_4dof[0] * params)
    assert finals["PDController"] == pytest.approx(offset, rel=0.15)
    assert finals["PIDController"] < 0.1 * finals["PDController"]


def test_a_scenario_entry_point_registers_its_method(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES / "custom_controller"))
    path = EXAMPLES / "custom_controller" / "pid-entry-point.toml"
    with pytest.raises(ScenarioError, match="not imported: a scenario's entry points run code"):
        load_scenario(path)  # code is imported only with the opt-in
    assert "pid-direct" not in METHODS
    monkeypatch.setenv("AUV_GYM_TRUST_PLUGINS", "1")
    try:
        scenario = load_scenario(path)
        assert scenario.methods == ("pid-direct",)
        assert scenario.method_options == {"pid-direct": {"i_limit": 1.5}}
        assert METHODS["pid-direct"].label == "PID (scenario entry point)"
        assert METHODS["pid-direct"].colour == "#e6550d"
        out = tmp_path / "sweep"
        assert cli.main(["run", scenario.source, "--out", str(out), "--jobs", "1"]) == 0
        assert (out / "runs" / "pid-direct" / "seed0" / "summary.json").is_file()
    finally:
        unregister_method("pid-direct")


def test_a_results_folder_cannot_run_code_named_in_its_scenario(tmp_path, monkeypatch):
    """The attack of issue #37: ``entry_point = "shutil:rmtree"`` in a results folder's
    scenario.toml was imported and called as ``rmtree("<method>")`` by ``auv-bench table``
    (and plot, check, video, resume). Now reading the folder refuses, in one line, and the
    victim folder survives; ``--trust-plugins`` is the opt-in (here it would delete)."""
    monkeypatch.chdir(tmp_path)
    victim = tmp_path / "victim-dir"
    victim.mkdir()
    (victim / "precious.txt").write_text("keep me")
    folder = tmp_path / "downloaded"
    folder.mkdir()
    (folder / "scenario.toml").write_text(
        'name = "evil"\n[run]\nmethods = ["victim-dir"]\n'
        '[method.victim-dir]\nentry_point = "shutil:rmtree"\n'
    )
    for command in (
        ["table", str(folder)],
        ["plot", str(folder)],
        ["check", str(folder / "scenario.toml")],
    ):
        assert cli.main(command) == 2
        assert (victim / "precious.txt").read_text() == "keep me"
    assert "victim-dir" not in METHODS


def test_a_scenario_entry_point_that_does_not_import_is_a_one_line_error(tmp_path, monkeypatch):
    monkeypatch.setenv("AUV_GYM_TRUST_PLUGINS", "1")
    path = tmp_path / "bad.toml"
    path.write_text(
        'name = "bad"\n[run]\nmethods = ["mine"]\n'
        '[method.mine]\nentry_point = "no_such_module_here:build"\n'
    )
    with pytest.raises(ScenarioError, match=r"\[method.mine\]: entry_point"):
        load_scenario(path)
    assert "mine" not in METHODS  # nothing half-registered
    path.write_text('name = "bad"\n[method.no-gp]\nentry_point = "controllers.pd:PDController"\n')
    with pytest.raises(ScenarioError, match="registered already"):
        load_scenario(path)


def test_register_method_refuses_taken_builtin_and_bad_names():
    spec = register_method("my-pd", lambda _name: PDController())
    try:
        assert METHODS["my-pd"] is spec and spec.build().name == "pd"
        with pytest.raises(ValueError, match="registered already"):
            register_method("my-pd", "controllers.pd:PDController")
        register_method("my-pd", "controllers.pd:PDController", override=True)
        assert METHODS["my-pd"].entry_point == "controllers.pd:PDController"
    finally:
        unregister_method("my-pd")
    assert "my-pd" not in METHODS
    with pytest.raises(ValueError, match="built in"):
        register_method("df-gp", "controllers.pd:PDController", override=True)
    for bad in ("", "My PD", "../x", "-x"):
        with pytest.raises(ValueError, match="method name"):
            register_method(bad, "controllers.pd:PDController")
    with pytest.raises(ValueError, match="module:function"):
        register_method("ok-name", "controllers.pd")


def test_a_broken_plugin_warns_and_the_rest_still_works(tmp_path, monkeypatch):
    groups = {"auv_gym.methods": {"broken": "nowhere_at_all:build"}}
    monkeypatch.syspath_prepend(str(write_dist_info(tmp_path, "broken", "0.1", groups)))
    importlib.invalidate_caches()
    with pytest.warns(UserWarning, match="broken.*skipped.*ModuleNotFoundError"):
        assert METHODS.discover() == []
    assert "broken" not in METHODS and "df-gp" in METHODS


@pytest.mark.usefixtures("pid_plugin")
def test_builtin_order_is_kept_and_plugins_come_after():
    METHODS.discover()
    names = list(METHODS)
    assert names[:3] == ["ideal", "no-gp", "oracle"]
    assert names.index("pid") > names.index("df-gp")
    assert np.all([METHODS[n].name == n for n in names])


@pytest.fixture
def gusts_plugin(tmp_path, monkeypatch):
    groups = install_example(tmp_path, monkeypatch, "custom_disturbance")
    try:
        yield groups
    finally:
        if "gusts" in DISTURBANCES:
            unregister_disturbance("gusts")
        sys.modules.pop("auv_gym_gusts", None)


def test_an_installed_disturbance_is_found_and_swept(gusts_plugin, tmp_path):
    assert gusts_plugin["auv_gym.disturbances"] == {"gusts": "auv_gym_gusts:Gusts"}
    assert "gusts" in DISTURBANCES.discover()
    assert DISTURBANCES.discover() == []  # found once; its own entry point is no conflict
    env = gym.make("auv_gym/BlueROV2-v1", disturbance="gusts", disturbance_kwargs={"rate": 1.0})
    assert type(env.unwrapped.disturbance).__name__ == "Gusts"
    env.close()
    out = tmp_path / "sweep"
    scenario = EXAMPLES / "custom_disturbance" / "gusts-lemniscate.toml"
    args = ["run", str(scenario), "--out", str(out), "--jobs", "1", "--seeds", "1"]
    assert cli.main(args) == 0
    assert cli.main(["table", str(out)]) == 0
    assert "| no-gp " in (out / "table.md").read_text()


@pytest.mark.usefixtures("gusts_plugin")
def test_each_gust_carries_the_raised_cosine_impulse():
    """Independent truth: a raised-cosine pulse of peak p and length T has impulse p T / 2,
    so the time integral of the wrench is the sum of the drawn peaks times T / 2."""
    from auv_gym_gusts import Gusts

    gusts = Gusts(rate=0.3, duration=2.0, peak=30.0, horizon=60.0)
    gusts.reset(np.random.default_rng(5))
    dt = 0.001
    impulse = sum(gusts.sample(k * dt, dt).wrench for k in range(int(62.0 / dt))) * dt
    inside = gusts._starts + gusts.duration <= 62.0
    expected = gusts._peaks[inside].sum(axis=0) * gusts.duration / 2
    assert len(gusts._starts) > 5
    np.testing.assert_allclose(impulse, expected, atol=0.05)
    assert np.all(impulse[2:] == 0.0)  # only X and Y gust by default


def test_a_plugin_changes_no_shipped_scenario_unless_asked(tmp_path):
    """Issue #37: a scenario that names no methods ran every registered method, so
    installing a plugin added runs to a shipped scenario. Now its default is the built-in
    methods; ``--methods all`` is the opt-in."""
    spec = register_method("my-pd-plugin", lambda _name: PDController())
    try:
        paper = load_scenario("paper-sim")
        assert "my-pd-plugin" not in paper.methods
        assert paper.methods == METHODS.defaults and len(paper.methods) == 15
        out = tmp_path / "o"
        path = tmp_path / "short.toml"
        path.write_text(
            'name = "short"\n[env]\ntrajectory = "lemniscate"\n'
            "trajectory_kwargs = { cycles = 0.01 }\n[run]\nseeds = 1\n"
        )
        argv = ["run", str(path), "--methods", "my-pd-plugin", "--out", str(out), "--jobs", "1"]
        assert cli.main(argv) == 0
        assert (out / "runs" / "my-pd-plugin" / "seed0" / "summary.json").is_file()
        assert spec.name in cli._all_methods()
    finally:
        unregister_method("my-pd-plugin")


def test_a_plugin_run_records_where_its_code_came_from(tmp_path):
    """Issue #37: provenance named no plugin. A run of a third-party method now records its
    entry point and the distribution (and version) that ships it."""
    from benchmarks.harness.provenance import plugin_provenance

    numpy_ep = plugin_provenance("numpy.linalg:norm")
    assert numpy_ep["distribution"] == "numpy" and numpy_ep["version"][0].isdigit()
    assert plugin_provenance("no_such_module_xyz:build")["distribution"] == "-"
    register_method("my-pd-prov", lambda _name: PDController())
    try:
        path = tmp_path / "short.toml"
        path.write_text(
            'name = "short"\n[env]\ntrajectory = "lemniscate"\n'
            'trajectory_kwargs = { cycles = 0.01 }\n[run]\nseeds = 1\nmethods = ["my-pd-prov"]\n'
        )
        out = tmp_path / "o"
        assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1"]) == 0
        summary = json.loads((out / "runs/my-pd-prov/seed0/summary.json").read_text())
        assert "test_plugins:" in summary["plugin"]["entry_point"]  # the builder itself
        builtin = load_scenario("paper-sim")  # built-in runs carry no plugin record
        assert builtin.methods[0] in METHODS.builtin
    finally:
        unregister_method("my-pd-prov")


def test_a_disturbance_that_ignores_the_episode_seed_is_refused(tmp_path):
    """Issue #37: a plugin disturbance drawing from a generator of its own made the seeds of
    a sweep unrepeatable. Loading a scenario that uses one now fails in one line; one that
    draws from the episode's generator passes; a plugin overriding a built-in name is
    checked too."""
    import numpy as np

    from auv_gym.disturbances import (
        BUILTIN_DISTURBANCES,
        Disturbance,
        DisturbanceSample,
        register_disturbance,
        unregister_disturbance,
    )

    class OwnNoise(Disturbance):
        def __init__(self):
            self.own = np.random.default_rng()  # not the episode's generator

        def sample(self, t, dt):  # noqa: ARG002
            return DisturbanceSample(np.r_[self.own.normal(0, 5, 2), 0, 0], np.zeros(3))

    class EpisodeNoise(Disturbance):
        def sample(self, t, dt):  # noqa: ARG002
            return DisturbanceSample(np.r_[self._require_rng().normal(0, 5, 2), 0, 0], np.zeros(3))

    def scenario(name):
        path = tmp_path / f"{name}.toml"
        path.write_text(f'name = "s"\n[env]\ndisturbance = "{name}"\n[run]\nmethods = ["no-gp"]\n')
        return path

    register_disturbance("own-noise", OwnNoise)
    register_disturbance("episode-noise", EpisodeNoise)
    register_disturbance("zero", OwnNoise, override=True)  # a built-in name taken over
    try:
        with pytest.raises(ScenarioError, match="own-noise is not reproducible"):
            load_scenario(scenario("own-noise"))
        assert load_scenario(scenario("episode-noise")).name == "s"
        with pytest.raises(ScenarioError, match="zero is not reproducible"):
            load_scenario(scenario("zero"))
    finally:
        unregister_disturbance("own-noise")
        unregister_disturbance("episode-noise")
        register_disturbance("zero", BUILTIN_DISTURBANCES["zero"], override=True)


def build_spawned_pd(_name: str) -> PDController:
    """A module-level builder: what a spawn worker can import by its entry point."""
    return PDController()


def test_registered_methods_reach_spawn_workers_or_fail_at_submission(tmp_path, monkeypatch):
    """Issue #37: a method registered at run time reached fork workers only. Under spawn, one
    registered by 'module:function' is registered again in each worker; one registered as a
    Python object is refused before any run, in one line."""
    monkeypatch.setenv("AUV_GYM_START_METHOD", "spawn")
    path = tmp_path / "short.toml"
    path.write_text(
        'name = "short"\n[env]\ntrajectory = "lemniscate"\n'
        'trajectory_kwargs = { cycles = 0.01 }\n[run]\nseeds = 2\nmethods = ["spawned-pd"]\n'
    )
    check_registrations_travel(path, tmp_path, ["--jobs", "2"], {"jobs": 2})


def check_registrations_travel(
    path: Path, tmp_path: Path, run_flags: list[str], sweep_kwargs: dict
) -> None:
    """Sweep ``path`` (its one method ``spawned-pd``, seeds 0 and 1) with ``run_flags`` /
    ``sweep_kwargs`` choosing workers that import afresh (spawn, Ray): registered by
    'module:function' the method runs there; registered as a Python object the sweep is
    refused before any run, in one line."""
    register_method("spawned-pd", "tests.test_plugins:build_spawned_pd")
    try:
        out = tmp_path / "o"
        assert cli.main(["run", str(path), "--out", str(out), *run_flags]) == 0
        for seed in (0, 1):
            assert (out / "runs" / "spawned-pd" / f"seed{seed}" / "summary.json").is_file()
    finally:
        unregister_method("spawned-pd")
    register_method("spawned-pd", lambda _name: PDController())
    try:
        with pytest.raises(SweepError, match="registered as Python objects"):
            run_sweep(load_scenario(path), tmp_path / "o2", progress=False, **sweep_kwargs)
        assert not (tmp_path / "o2" / "runs" / "spawned-pd").exists()
    finally:
        unregister_method("spawned-pd")


def labelled_builder(_name: str) -> PDController:
    """A PD under a name of its own (test plugin)."""
    return PDController()


labelled_builder.label = "My PD"  # type: ignore[attr-defined]
labelled_builder.colour = "#123456"  # type: ignore[attr-defined]


def test_a_builder_entry_point_sets_its_label_and_other_processes_see_it(tmp_path, monkeypatch):
    """Issue #39: a builder-function entry point could set no label or colour, and a label
    given to register_method was lost when plot ran in another process. The builder's
    ``label`` / ``colour`` attributes now name it, and the runs record both, so a figure
    made where the plugin is not registered still uses them (strings, not code)."""
    from benchmarks.report.figures import _Style, load_runs

    site = write_dist_info(
        tmp_path / "site",
        "labelled-pd",
        "1.0",
        {"auv_gym.methods": {"labelled-pd": "tests.test_plugins:labelled_builder"}},
    )
    monkeypatch.syspath_prepend(str(site))
    importlib.invalidate_caches()
    path = tmp_path / "short.toml"
    path.write_text(
        'name = "short"\n[env]\ntrajectory = "lemniscate"\n'
        'trajectory_kwargs = { cycles = 0.01 }\n[run]\nseeds = 1\nmethods = ["labelled-pd"]\n'
    )
    try:
        assert "labelled-pd" in METHODS.discover()
        assert (METHODS["labelled-pd"].label, METHODS["labelled-pd"].colour) == (
            "My PD",
            "#123456",
        )
        out = tmp_path / "o"
        assert cli.main(["run", str(path), "--out", str(out), "--jobs", "1"]) == 0
    finally:
        unregister_method("labelled-pd")
    logs = load_runs(out)  # "another process": the method is not registered here now
    style = _Style(list(logs), {m: df.attrs["recorded"] for m, df in logs.items()})
    assert style("labelled-pd")["label"] == "My PD"
    assert style("labelled-pd")["color"] == "#123456"
