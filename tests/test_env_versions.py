"""The environment contract: versioned ids, one frozen keyword schema, and the scenario
files validated against that schema."""

from __future__ import annotations

import dataclasses
import re

import gymnasium as gym
import numpy as np
import pytest

import auv_gym
from auv_gym.config import EnvConfig, toml_schema
from auv_gym.disturbances import (
    Disturbance,
    DisturbanceSample,
    register_disturbance,
    unregister_disturbance,
)
from benchmarks.harness.scenarios import ScenarioError, load_scenario


@pytest.mark.parametrize("name", ["BlueROV2", "BlueROV2Pool"])
def test_v0_ids_are_refused_naming_v1(name):
    with pytest.raises(gym.error.DeprecatedEnv, match=f"auv_gym/{name}-v1"):
        gym.make(f"auv_gym/{name}-v0")


def test_every_keyword_is_documented_in_the_arguments_table():
    doc = auv_gym.BlueROV2Env.__doc__ or ""
    table = doc[doc.index(".. rubric:: Arguments") : doc.index(".. rubric:: Version History")]
    documented = set(re.findall(r"``(\w+)``", table))
    missing = [k for k in EnvConfig.keywords() if k not in documented]
    assert not missing, f"keywords missing from the Arguments table: {missing}"


def test_a_config_object_and_keywords_build_the_same_env():
    config = EnvConfig(disturbance="paper", reset_noise_scale=0.05, sensors="white")
    whole = auv_gym.BlueROV2Env(config)
    loose = gym.make("auv_gym/BlueROV2-v1", **dataclasses.asdict(config)).unwrapped
    assert whole.config == loose.config == config
    for env in (whole, loose):
        env.reset(seed=4)
    action = np.array([5.0, -2.0, 3.0, 0.2])
    np.testing.assert_array_equal(whole.step(action)[0], loose.step(action)[0])
    # keywords replace the config's values; the config itself is frozen
    assert auv_gym.BlueROV2Env(config, dofs=6).config.dofs == 6
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.dofs = 6  # type: ignore[misc]


def test_unknown_keywords_and_wrong_config_types_are_named():
    with pytest.raises(TypeError, match=r"unknown keyword\(s\) sensor_noise.*valid: trajectory"):
        auv_gym.BlueROV2Env(sensor_noise=True)
    with pytest.raises(TypeError, match="config must be an EnvConfig"):
        auv_gym.BlueROV2Env({"dofs": 6})  # type: ignore[arg-type]


def test_the_pool_id_is_its_documented_keywords():
    pool = gym.make("auv_gym/BlueROV2Pool-v1").unwrapped
    assert pool.config == EnvConfig.make(**auv_gym.POOL_KWARGS)
    assert pool.sensor_spec.kind == "white" and pool.dofs == 6 and pool.scene == "pool"


def test_scenarios_accept_exactly_the_schema_keys(tmp_path):
    schema = toml_schema()
    assert set(schema) == set(EnvConfig.keywords())
    assert schema["dofs"] == (int,) and schema["disturbance"] == (str, dict)
    assert schema["preview_times"] == (list,) and schema["physics_timestep"] == (float,)
    path = tmp_path / "s.toml"
    path.write_text('name = "s"\n[env]\nsensor_nois = true\n[run]\nmethods = ["no-gp"]\n')
    with pytest.raises(ScenarioError, match=r"unknown key 'sensor_nois'; allowed: .*sensors"):
        load_scenario(path)
    path.write_text('name = "s"\n[env]\nobservation_extras = ["action"]\nwidth = 64\n')
    assert load_scenario(path).env == {"observation_extras": ["action"], "width": 64}
    path.write_text('name = "s"\n[env]\ndofs = "six"\n')
    with pytest.raises(ScenarioError, match="key 'dofs' must be int, got str"):
        load_scenario(path)


def test_the_scenario_alias_sensor_noise_reads_as_sensors(tmp_path):
    """Committed sweeps' scenario files say ``sensor_noise``: they load as the v1 keyword."""
    path = tmp_path / "s.toml"
    for value, sensors in (("true", "white"), ("false", "ideal")):
        path.write_text(f'name = "s"\n[env]\nsensor_noise = {value}\n')
        assert load_scenario(path).env_kwargs()["sensors"] == sensors
    path.write_text('name = "s"\n[env]\nsensor_noise = true\nsensors = "white"\n')
    with pytest.raises(ScenarioError, match="not both"):
        load_scenario(path)


class _Push(Disturbance):
    """A plugin disturbance: a constant 2 N push on x."""

    def sample(self, _t: float, _dt: float) -> DisturbanceSample:
        return DisturbanceSample(np.array([2.0, 0.0, 0.0, 0.0]), np.zeros(3))


def test_the_pool_takes_any_disturbance_and_keeps_its_tether():
    """Issue #39: the pool's tether is part of the scene. Every built-in disturbance that
    needs no arguments and a plugin one fly on both ids; on the pool id the tether stays
    (the plant builds its chain: ``tether()``), and the force the vehicle feels is the
    tether's plus the disturbance's."""
    from auv_gym.disturbances import DISTURBANCES, POOL_WALL_ANCHOR, make_disturbance

    register_disturbance("push-for-test", _Push)
    try:
        names = [n for n in DISTURBANCES if n not in ("tether", "cable")]
        tried = 0
        for name in names:
            try:  # a disturbance that needs arguments fails in open water too
                gym.make("auv_gym/BlueROV2-v1", disturbance=name).close()
            except (TypeError, ValueError):
                continue
            tried += 1
            env = gym.make("auv_gym/BlueROV2Pool-v1", disturbance=name)
            env.reset(seed=0)
            assert env.unwrapped.disturbance.tether() is not None, name
            env.close()
        assert tried >= 4 and "push-for-test" in names  # paper, zero, current, the plugin
        pushed = gym.make("auv_gym/BlueROV2Pool-v1", disturbance="push-for-test").unwrapped
        alone = gym.make("auv_gym/BlueROV2Pool-v1").unwrapped
        for env in (pushed, alone):
            env.reset(seed=0)
        a, b = pushed.disturbance.sample(0.0, 0.05), alone.disturbance.sample(0.0, 0.05)
        np.testing.assert_array_equal(a.wrench - b.wrench, [2.0, 0.0, 0.0, 0.0])
        free = gym.make("auv_gym/BlueROV2Pool-v1", disturbance="push-for-test", tether=None)
        assert free.unwrapped.disturbance.tether() is None
        # a disturbance that brings its own cable replaces the scene's tether
        cable = gym.make(
            "auv_gym/BlueROV2Pool-v1",
            disturbance="cable",
            disturbance_kwargs={"anchor": [0.0, -2.5, 1.0], "length": 3.1},
        ).unwrapped
        assert type(cable.disturbance).__name__ == "Cable"
    finally:
        unregister_disturbance("push-for-test")
    with pytest.raises(ValueError, match="tether must be a tether or cable"):
        gym.make("auv_gym/BlueROV2Pool-v1", tether="paper")
    with pytest.raises(ValueError, match="tether must be a name, a spec"):
        gym.make("auv_gym/BlueROV2Pool-v1", tether=5)
    # the default is still the tether as registered before (same anchor and length)
    pool = gym.make("auv_gym/BlueROV2Pool-v1").unwrapped
    before = make_disturbance("tether", anchor=POOL_WALL_ANCHOR, length=2.5)
    assert type(pool.disturbance) is type(before)
    assert vars(pool.disturbance).keys() == vars(before).keys()
    for key, value in vars(before).items():
        np.testing.assert_equal(vars(pool.disturbance)[key], value)
