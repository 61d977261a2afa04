"""The compiled plant (auv_gym/native/plant.c) against the Python reference, step by step.

Both plants start every control step from the same state (the reference's, copied into the
compiled one), hold the same inputs and take one control step; everything MuJoCo integrates
(qpos, qvel, qacc, the cable's held drag in qfrc_applied) and everything the plant reports
(thrusts, their wrench, saturated stages, the attitude hold's integrator) must agree to 1e-9.
The commands are large enough to saturate the thrusters, so the prioritised-saturation branch
is exercised too (asserted).
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from auv_gym import native_plant
from auv_gym.autopilot import AttitudeHold
from auv_gym.disturbances import POOL_WALL_ANCHOR, CableSpec, TetherSpec
from auv_gym.params import get_params
from auv_gym.plant import Plant

pytestmark = pytest.mark.skipif(
    native_plant.library() is None, reason="needs a C compiler to build the native plant"
)

HOLD = AttitudeHold.ardusub()
CASES = {
    "4-DOF open water": dict(dofs=4, timestep=0.05),
    "6-DOF thrusters + hold": dict(dofs=6, timestep=0.05, attitude_hold=HOLD),
    "6-DOF passive at the CG": dict(dofs=6, timestep=0.05, thrusters=False),
    "pool, spring chain": dict(
        dofs=6,
        scene="pool",
        timestep=0.005,
        attitude_hold=HOLD,
        tether=TetherSpec(anchor=np.array(POOL_WALL_ANCHOR)),
    ),
    "pool, physical cable": dict(
        dofs=6,
        scene="pool",
        timestep=0.005,
        attitude_hold=HOLD,
        tether=CableSpec(anchor=np.array(POOL_WALL_ANCHOR), length=3.1),
    ),
}
_FIELDS = ("qpos", "qvel", "qacc", "qfrc_applied", "qfrc_passive", "sensordata")


def _sync(dst: Plant, src: Plant) -> None:
    """Copy the whole simulation state and the plant's held fields from src into dst."""
    mujoco.mj_copyData(dst.data, dst.model, src.data)
    for name in Plant._STATE_FIELDS:
        setattr(dst, name, copy.deepcopy(getattr(src, name)))


@pytest.mark.parametrize("case", list(CASES))
def test_native_step_equals_python_step(case):
    kwargs = CASES[case]
    params = get_params("table_i")
    ref = Plant(params, backend="python", **kwargs)
    fast = Plant(params, backend="native", **kwargs)
    assert (ref.backend, fast.backend) == ("python", "native")
    n_sub = round(0.05 / kwargs["timestep"])
    start = np.array([0.0, -0.5, 1.0, 0.0, 0.0, 0.3]) if "pool" in case else np.zeros(6)
    ref.set_state(start, np.zeros(6))
    fast.set_state(start, np.zeros(6))
    rng = np.random.default_rng(7)
    worst = 0.0
    saturated = integral = 0
    for _ in range(120):
        command = rng.normal(0.0, [60.0, 60.0, 60.0, 0.0, 0.0, 15.0])
        if kwargs["dofs"] == 4:
            command = command[[0, 1, 2, 5]]
        current = rng.normal(0.0, 0.1, 3)
        dist = rng.normal(0.0, 5.0, 6 if kwargs["dofs"] == 6 else 4)
        _sync(fast, ref)
        for plant in (ref, fast):
            plant.set_inputs(command, current=current, disturbance=dist)
            plant.step(n_sub)
        assert ref.failure == fast.failure
        if ref.failure is not None:  # driven out of the RK4-stable range: start over
            ref.set_state(start, np.zeros(6))
            continue
        for name in _FIELDS:
            a, b = getattr(ref.data, name), getattr(fast.data, name)
            scale = max(1.0, float(np.max(np.abs(a))))
            worst = max(worst, float(np.max(np.abs(a - b), initial=0.0)) / scale)
        for name in ("thrust", "thrust_wrench", "attitude_integral"):
            a, b = np.array(getattr(ref, name)), np.array(getattr(fast, name))
            worst = max(worst, float(np.max(np.abs(a - b))) / max(1.0, float(np.max(np.abs(a)))))
        assert ref.saturated_stages == fast.saturated_stages
        saturated += ref.saturated_stages > 0
        integral += any(abs(i) > 0 for i in ref.attitude_integral)
    print(f"{case}: largest relative difference {worst:.3g}")
    assert worst <= 1e-9, f"{case}: largest relative difference {worst:.3g}"
    if kwargs.get("thrusters", kwargs["dofs"] == 6):
        assert saturated > 0, "the commands never saturated a thruster: branch not tested"
    if "attitude_hold" in kwargs:
        assert integral > 0


def test_env_uses_the_native_plant_and_python_on_request():
    import gymnasium as gym

    env = gym.make("auv_gym/BlueROV2-v1", dofs=6)
    assert env.unwrapped.plant.backend == "native"
    env = gym.make("auv_gym/BlueROV2-v1", dofs=6, physics_backend="python")
    assert env.unwrapped.plant.backend == "python"
    with pytest.raises(ValueError, match="backend"):
        gym.make("auv_gym/BlueROV2-v1", physics_backend="fortran")


def test_pickled_plant_keeps_its_backend_and_state():
    import pickle

    plant = Plant(get_params("table_i"), dofs=6, attitude_hold=HOLD, backend="native")
    plant.set_state(np.zeros(6), np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.1]))
    plant.set_inputs(np.array([20.0, 5.0, -3.0, 1.0]))
    plant.step()
    twin = pickle.loads(pickle.dumps(plant))
    assert twin.backend == "native"
    for p in (plant, twin):
        p.step()
    np.testing.assert_array_equal(plant.data.qpos, twin.data.qpos)


def test_without_a_compiler_auto_falls_back_to_python(monkeypatch):
    monkeypatch.setattr(native_plant, "compiler", lambda: None)
    native_plant.library.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="no C compiler"):
            plant = Plant(get_params("table_i"), dofs=6, backend="auto")
        assert plant.backend == "python"
        with pytest.raises(RuntimeError, match="backend='native' needs a C compiler"):
            Plant(get_params("table_i"), dofs=6, backend="native")
    finally:
        monkeypatch.undo()
        native_plant.library.cache_clear()
    assert native_plant.library() is not None  # the cache serves the other tests again


@pytest.mark.parametrize("case", list(CASES))
def test_native_report_equals_the_python_methods(case):
    """Plant.report through C gives the floats of kinematics(), velocity_world,
    tether_load(), tether_shape() and the thrusts, and advances the heading's branch as
    kinematics() does; the compiled step's speed and rate are divergence()'s. A steady yaw
    moment turns the vehicle through several +-pi crossings, so the branch choice is
    exercised."""
    kwargs = CASES[case]
    plant = Plant(get_params("table_i"), backend="native", **kwargs)
    n_sub = round(0.05 / kwargs["timestep"])
    start = np.array([0.0, -0.5, 1.0, 0.0, 0.0, 3.0]) if "pool" in case else np.zeros(6)
    plant.set_state(start, np.zeros(6))
    rng = np.random.default_rng(3)
    headings = []
    at = native_plant.offsets()
    for _ in range(150):
        command = rng.normal([0.0, 0.0, 0.0, 0.0, 0.0, 12.0], [20.0, 20.0, 20.0, 0.0, 0.0, 3.0])
        if kwargs["dofs"] == 4:
            command = command[[0, 1, 2, 5]]
        plant.set_inputs(command, current=rng.normal(0.0, 0.1, 3))
        plant.step(n_sub)
        assert plant.failure is None
        before = plant._psi
        report = plant.report()
        after, plant._psi = plant._psi, before  # the Python methods from the same branch
        x8, eta, nu, nu_dot = plant.kinematics()
        assert plant._psi == after
        wrench, tension = plant.tether_load()
        v_world = plant.velocity_world
        expected = (
            *(x8, eta, nu, nu_dot, v_world, wrench, tension, plant.tether_shape()),
            *(wrench[[0, 1, 2, 5]], plant.thrust, plant.thrust_wrench),
            np.concatenate((eta, nu, v_world)),
        )
        for got, want in zip(report, expected, strict=True):
            np.testing.assert_array_equal(got, want)
        assert type(report.tether_tension) is float
        vx, vy, vz, *rates = plant.data.qvel[plant._dof_adr : plant._dof_adr + plant.dofs]
        cx, cy, cz = plant._current
        speed, rate = plant.native.par[at["SPEED"]]
        assert speed == np.sqrt((vx - cx) ** 2 + (vy - cy) ** 2 + (vz - cz) ** 2)
        assert rate == np.sqrt(sum(w * w for w in rates))
        headings.append(x8[6])
    assert max(headings) - min(headings) > 2.5 * np.pi, "the heading never crossed +-pi"
    if plant.tether_spec is not None:
        assert report.tether_shape.shape == (plant.tether_spec.segments + 1, 3)
        assert report.tether_tension > 0.0
    report.x8[:] = np.nan  # fresh arrays: the plant's own state is untouched
    assert np.isfinite(plant.report().x8).all()


@pytest.mark.parametrize("case", ["6-DOF thrusters + hold", "pool, physical cable"])
def test_first_step_from_the_velocity_stage_equals_mj_step(case):
    """The compiled step's first physics step skips MuJoCo's position stage when the qpos is
    the one its last mj_forward saw; against the same plant forced through mj_step (no saved
    qpos), every integrated field is the same float -- also after the qpos is edited by hand
    between steps, which must disable the skip."""
    kwargs = CASES[case]
    params = get_params("table_i")
    skip, full = (Plant(params, backend="native", **kwargs) for _ in range(2))
    n_sub = round(0.05 / kwargs["timestep"])
    start = np.array([0.0, -0.5, 1.0, 0.0, 0.0, 0.3]) if "pool" in case else np.zeros(6)
    fresh = native_plant.offsets()["FRESH"].start
    rng = np.random.default_rng(5)
    for plant in (skip, full):
        plant.set_state(start, np.zeros(6))
    for i in range(60):
        command = rng.normal(0.0, [40.0, 40.0, 40.0, 0.0, 0.0, 10.0])
        current = rng.normal(0.0, 0.1, 3)
        nudge = rng.normal(0.0, 1e-2) if i % 10 == 9 else 0.0
        for plant in (skip, full):
            if nudge:  # a hand edit (a roll): the saved qpos no longer matches, and the
                quat = plant.data.qpos[3:7]  # stale attitude would change the forces
                quat[1] += nudge
                quat /= np.linalg.norm(quat)
            plant.set_inputs(command, current=current)
        full.native.par[fresh] = 0.0
        skip.step(n_sub)
        full.step(n_sub)
        for name in _FIELDS:
            np.testing.assert_array_equal(getattr(skip.data, name), getattr(full.data, name))
        np.testing.assert_array_equal(skip.thrust, full.thrust)
        assert skip.failure == full.failure is None


@pytest.mark.parametrize("case", list(CASES))
def test_every_constant_of_the_layout_is_filled_in(case, monkeypatch):
    """plant_constants sets every constant field of LAYOUT the plant has (the optional
    groups only where they apply); a field added to LAYOUT without its fill-in is refused
    when a plant is built, instead of staying 0.0 in C."""
    plant = Plant(get_params("table_i"), backend="native", **CASES[case])
    fields = native_plant.plant_constants(plant)
    written = {name for name, _ in native_plant.LAYOUT} - native_plant._NOT_CONSTANTS
    optional = set().union(*native_plant._OPTIONAL.values())
    assert written - optional <= set(fields)
    assert set(fields) <= written
    monkeypatch.setattr(native_plant, "LAYOUT", (*native_plant.LAYOUT, ("NEW_GAIN", 1)))
    with pytest.raises(RuntimeError, match="NEW_GAIN"):
        native_plant.plant_constants(plant)
