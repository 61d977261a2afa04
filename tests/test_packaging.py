"""The wheel ships the MJCF assets: a non-editable install finds them outside the source tree."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_wheel_contains_assets_and_loads_them(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            str(ROOT),
            "--no-deps",
            "-q",
            "-w",
            str(tmp_path / "dist"),
        ],
        check=True,
        capture_output=True,
    )
    wheel = next((tmp_path / "dist").glob("auv_gym-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    for asset in ("bluerov2_heavy.xml", "open_water.xml", "pool.xml"):
        assert f"auv_gym/assets/{asset}" in names
    # The real pool recordings travel with their attribution.
    for data in ("nominal/real_nogp1.txt", "nominal/rec11.txt", "learner/23.txt", "README.md"):
        assert f"benchmarks/data/pool-recording/{data}" in names
    for data in ("lambda1_final.txt", "nogpnn.txt", "README.md"):  # the authors' simulations
        assert f"benchmarks/data/authors-sim-recording/{data}" in names
    for algo in ("sac", "ppo", "ppo-extras"):  # the RL policies are package data
        for name in ("policy.zip", "vecnormalize.pkl", "SHA256SUMS"):
            assert f"controllers/policies/{algo}/{name}" in names
    # the C sources built at first use: the compiled plant, sensor suite and env step, the
    # RTI's HPIPM wrapper
    for source in ("plant.c", "sensors.c", "env.c"):
        assert f"auv_gym/native/{source}" in names
    assert "controllers/native/rti_qp.c" in names
    for package in ("auv_gym", "controllers", "benchmarks"):  # typed packages (PEP 561)
        assert f"{package}/py.typed" in names
    # one version, written once in auv_gym/__init__.py; the MIT licence travels along
    source = (ROOT / "auv_gym" / "__init__.py").read_text()
    version = re.search(r'^__version__ = "([^"]+)"$', source, re.M).group(1)
    metadata = next(n for n in names if n.endswith(".dist-info/METADATA"))
    text = zipfile.ZipFile(wheel).read(metadata).decode()
    assert f"\nVersion: {version}\n" in text
    assert wheel.name.startswith(f"auv_gym-{version}-")
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    target = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "-q",
            "--target",
            str(target),
            str(wheel),
        ],
        check=True,
        capture_output=True,
    )
    probe = (
        "import auv_gym, gymnasium as gym\n"
        "from auv_gym.plant import asset_path\n"
        "env = gym.make('auv_gym/BlueROV2Pool-v1'); env.reset(seed=0)\n"
        "from auv_gym._build import compiler\n"
        "if compiler(): assert env.unwrapped.plant.backend == 'native', 'plant not compiled'\n"
        "if compiler(): assert env.unwrapped._observer.backend == 'native', 'step not compiled'\n"
        "print(auv_gym.__file__); print(asset_path('pool.xml'))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe],
        cwd=tmp_path,
        check=True,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(target)},
    )
    module_file, pool = out.stdout.split()
    assert module_file.startswith(str(target))
    assert pool.startswith(str(target))


def _loaded_by(imports: str, modules: tuple[str, ...]) -> list[str]:
    """Which of ``modules`` a fresh interpreter has loaded after ``imports``."""
    probe = f"import sys\n{imports}\nprint(sorted(m for m in {modules!r} if m in sys.modules))"
    out = subprocess.run(
        [sys.executable, "-c", probe], cwd=ROOT, check=True, capture_output=True, text=True
    )
    return ast.literal_eval(out.stdout)  # a printed list of module names


def test_core_imports_do_not_need_torch():
    """The rl extra is optional: nothing outside controllers.rl / benchmarks.rl.train imports
    torch or stable-baselines3."""
    assert (
        _loaded_by(
            "import auv_gym, controllers.methods, benchmarks.cli, benchmarks.harness.sweep, "
            "benchmarks.report.tables, benchmarks.report.figures, benchmarks.studies.perf",
            ("torch", "stable_baselines3"),
        )
        == []
    )


def test_method_registry_is_light_and_complete():
    """Tables, figures and the CLI read method metadata without importing CasADi or the MPC;
    each method has its own label and colour, and its builder names the controller after it."""
    assert (
        _loaded_by(
            "import controllers.registry, benchmarks.report.figures, benchmarks.cli",
            ("casadi", "controllers.mpc", "torch"),
        )
        == []
    )
    from controllers.registry import METHODS

    colours = [spec.colour for spec in METHODS.values()]
    labels = [spec.label for spec in METHODS.values()]
    assert len(set(colours)) == len(colours) and len(set(labels)) == len(labels)
    for name, spec in METHODS.items():
        if spec.unavailable() is None:
            assert spec.build().name == name


def test_controllers_exports_its_public_names_lazily():
    """``import controllers`` loads no CasADi; each exported name is the object its own
    module defines (so the two import paths give one class), and an unknown name is an
    AttributeError naming it."""
    assert _loaded_by("import controllers", ("casadi", "controllers.mpc", "mujoco")) == []
    import importlib

    import controllers

    for name in controllers.__all__:
        home = importlib.import_module(controllers._LAZY[name])
        assert getattr(controllers, name) is getattr(home, name), name
        assert name in getattr(home, "__all__", ()), f"{name} is not public in {home.__name__}"
    assert set(controllers._LAZY) == set(controllers.__all__)
    with pytest.raises(AttributeError, match="no_such_name"):
        _ = controllers.no_such_name
