"""The real vehicle's pipeline as switches (controllers.authors FLOWN_SWITCHES), each against
a hand-computed case, and the nominal-run calibration of the values the code leaves open."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401
from benchmarks.studies.flown import high_pass_std, noise_to_add, reference_velocity_fit
from benchmarks.studies.pool_recording import DATA_DIR, load_recording
from controllers.authors import FLOWN, FLOWN_SWITCHES, SWITCHES, resolve
from controllers.base import ControlContext
from controllers.estimators import SampledEstimator
from controllers.methods import MPCController
from controllers.registry import make_method


def _controller(authors, control_period: float = 0.02, seed=None, estimator=None):
    env = gym.make("auv_gym/BlueROV2-v1", control_period=control_period)
    ctrl = MPCController(authors=authors, estimator=estimator)
    ctrl.reset(ControlContext.from_env(env, seed=seed))
    env.close()
    return ctrl


def _info(t: float, acceleration=(0.0, 0.0, 0.0, 0.0), action=(0.0, 0.0, 0.0, 0.0)):
    return {
        "time": t,
        "measurement_age": 0,
        "measurement_time": t,
        "measured_state": np.zeros(8),
        "measured_acceleration": np.asarray(acceleration, dtype=float),
        "measured_action": np.asarray(action, dtype=float),
        "action": np.asarray(action, dtype=float),
    }


def test_flown_spec_is_every_real_run_switch_and_zero_z():
    assert resolve("flown") == frozenset({*FLOWN, "zero-z"})
    assert "sway-from-surge" not in resolve("flown")  # the DF-GP runs' wiring only
    assert resolve(["flown", "sway-from-surge"]) == resolve("flown") | {"sway-from-surge"}
    assert resolve(["flown", "-flown-units"]) == resolve("flown") - {"flown-units"}
    assert resolve("all") == frozenset(SWITCHES)  # the simulation's set is unchanged
    assert set(FLOWN) <= set(FLOWN_SWITCHES)
    with pytest.raises(ValueError, match="put 'all' or 'flown' first"):
        resolve(["-flown-units"])


def test_flown_units_and_crossed_wiring_by_hand():
    """The real MPC adds Delta / 13.4 to a surge equation divided by 16.0 and a sway one by
    31.9 (m = 13.4, X_udot = -2.6, Y_vdot = -18.5): it applies 16.0 / 13.4 = 1.1940 x the
    learned surge force and 31.9 / 13.4 = 2.3806 x the sway force. sway-from-surge puts the
    surge estimate into the sway input first."""
    delta = np.array([10.0, 4.0, 3.0, 1.0])
    units = _controller(["flown-units"]).model_delta(delta)
    np.testing.assert_allclose(units[:2], [11.940298507, 4.0 * 2.380597015], rtol=1e-9)
    assert units[2] == 3.0 and units[3] == 1.0
    crossed = _controller(["flown-units", "sway-from-surge", "zero-z"]).model_delta(delta)
    np.testing.assert_allclose(crossed[:3], [11.940298507, 23.80597015, 0.0], rtol=1e-9)
    wiring = _controller(["sway-from-surge"])
    np.testing.assert_array_equal(wiring.model_delta(delta), [10.0, 10.0, 3.0, 1.0])
    np.testing.assert_array_equal(wiring.wired(delta), [10.0, 10.0, 3.0, 1.0])


def test_imu_offsets_shift_the_measured_disturbance_by_their_force():
    """-0.15 m/s^2 x 16.0 kg = -2.4 N surge, +0.15 x 31.9 = +4.785 N sway, at rest with no
    wrench (where the plain measured surge and sway disturbance is 0; heave keeps the net
    buoyancy)."""
    plain = _controller(None)
    plain.estimate(_info(0.02))
    ctrl = _controller(["imu-offsets"])
    ctrl.estimate(_info(0.02))
    np.testing.assert_allclose(plain._measurement.disturbance[:2], 0.0, atol=1e-12)
    shift = ctrl._measurement.disturbance - plain._measurement.disturbance
    np.testing.assert_allclose(shift, [-2.4, 4.785, 0, 0], atol=1e-12)
    # still eq. (9): the acceleration moved with it (Table I model: 14.0, 29.9 kg)
    np.testing.assert_allclose(
        ctrl._measurement.acceleration[:2], [-2.4 / 14.0, 4.785 / 29.9], rtol=1e-12
    )


def test_flown_reference_holds_the_first_reference_with_twice_its_world_velocity():
    ctrl = _controller(["flown-reference"], control_period=0.05)
    truth = ctrl.context.trajectory.preview(3.0, ctrl.mpc.N, 0.05)
    refs = ctrl.references(3.0)
    assert np.all(refs == refs[0])  # no preview: one reference for every stage
    np.testing.assert_array_equal(refs[0, [0, 1, 2, 5, 6, 7]], truth[0, [0, 1, 2, 5, 6, 7]])
    psi, u, v = truth[0, 6], truth[0, 3], truth[0, 4]
    world = (u * math.cos(psi) - v * math.sin(psi), u * math.sin(psi) + v * math.cos(psi))
    np.testing.assert_allclose(refs[0, 3:5], 2.0 * np.array(world), rtol=1e-12)
    # the world velocity is the reference position's rate of change (a known answer)
    dxy = (ctrl.context.trajectory.preview(3.0 + 1e-6, 1, 1e-6)[0, :2] - truth[0, :2]) / 1e-6
    np.testing.assert_allclose(world, dxy, atol=1e-5)


def test_flown_horizon_is_fifty_hundredth_second_stages_in_the_fifty_hertz_loop():
    ctrl = _controller(["flown-horizon"], control_period=0.02)
    assert ctrl.mpc.N == 50 and ctrl.mpc.dt == pytest.approx(0.01)
    assert ctrl.config.u_bounds == (80.0, 80.0, 160.0, 160.0)
    refs = ctrl.references(1.0)
    truth = ctrl.context.trajectory.preview(1.0, 50, 0.01)
    np.testing.assert_array_equal(refs, truth)  # previewed at the model step
    with pytest.raises(ValueError, match="whole number"):
        _controller(["flown-horizon"], control_period=0.025)


def test_flown_noise_has_its_std_and_follows_the_episode_seed():
    def draws(seed, n=4000):
        ctrl = _controller(["flown-noise"], seed=seed)
        out = []
        for k in range(1, n + 1):
            ctrl.estimate(_info(0.02 * k))
            out.append(ctrl._measurement.disturbance[:2].copy())
        return np.array(out)

    a, b, again = draws(1), draws(2), draws(1)
    np.testing.assert_array_equal(a, again)  # deterministic per seed
    assert not np.allclose(a, b)
    np.testing.assert_allclose(a.std(axis=0), [0.764, 0.394], rtol=0.05)
    assert abs(np.corrcoef(a[:, 0], a[:, 1])[0, 1]) < 0.05


def test_flown_gp_rate_samples_gp_estimators_at_twenty_hertz():
    ctrl = make_method("lambda-1.0", authors=["flown-gp-rate"])
    assert isinstance(ctrl.estimator, SampledEstimator)
    assert (ctrl.estimator.rate, ctrl.estimator.latency) == (20.0, 0.05)
    assert not isinstance(make_method("no-gp", authors="flown").estimator, SampledEstimator)


def test_high_pass_std_of_a_known_signal():
    """A 0.04 Hz sine (the circle) vanishes; a 2 Hz sine of amplitude A keeps A / sqrt(2)."""
    t = np.arange(0, 200, 0.1)
    slow = 20.0 * np.sin(2 * np.pi * 0.04 * t)
    fast = 1.5 * np.sin(2 * np.pi * 2.0 * t)
    got = high_pass_std(np.column_stack([slow, slow + fast])[200:-200])
    assert got[0] < 0.05 and got[1] == pytest.approx(1.5 / math.sqrt(2), rel=0.03)
    assert noise_to_add(np.array([0.3]), np.array([0.4]))[0] == 0.0  # already noisier


def test_the_nominal_runs_reference_velocity_is_twice_the_world_one():
    """trajectory.cpp differences two steps over one and never rotates: k = 2, phi = 0 (the
    log's frame; the logged circle is sampled at 10 Hz, hence a small angle)."""
    for path in sorted((DATA_DIR / "nominal").glob("*.txt")):
        k, phi = reference_velocity_fit(load_recording(path))
        assert k == pytest.approx(2.0, abs=0.01) and abs(phi) < 0.5


def test_the_flown_scenario_is_labelled_post_hoc_in_its_tables():
    import pandas as pd

    from benchmarks.harness.scenarios import load_scenario
    from benchmarks.report.tables import to_markdown

    flown = load_scenario("pool-replica-flown")
    assert "after the real learner runs" in flown.post_hoc
    assert load_scenario("pool-replica").post_hoc == ""  # the prediction stays one
    text = to_markdown(pd.DataFrame(columns=["seeds"]), flown)
    assert text.splitlines()[2].startswith("**Post hoc**: built after")
    assert flown.method_kwargs("df-gp")["authors"] == ["flown", "sway-from-surge"]
    assert flown.method_kwargs("lambda-1.0")["authors"] == "flown"


def test_flown_ablation_variants_change_one_thing_each():
    from benchmarks.harness.scenarios import load_scenario_text
    from benchmarks.studies.flown_ablation import _scenario_text, variants

    by_name = {v.name: v for v in variants()}
    flown = by_name["flown"]
    everything = {*FLOWN, "zero-z"}
    assert set(flown.authors) == everything and flown.control_period == 0.02
    assert set(flown.dfgp_authors) == everything | {"sway-from-surge"}
    for name in everything:
        v = by_name[f"remove-{name}"]
        assert set(v.authors) == everything - {name}
        assert set(v.dfgp_authors) == everything - {name} | {"sway-from-surge"}
        assert v.control_period == (0.05 if name == "flown-horizon" else 0.02)
        assert by_name[f"add-{name}"].authors == [name]
    wired = by_name["remove-sway-from-surge"]
    assert wired.dfgp_authors is None and set(wired.authors) == everything
    correct = by_name["remove-wiring-and-units"]
    assert correct.dfgp_authors is None and set(correct.authors) == everything - {"flown-units"}
    scenario = load_scenario_text(_scenario_text(wired, 2).encode(), "variant")
    assert scenario.method_kwargs("df-gp")["authors"] == wired.authors
    assert scenario.env["control_period"] == 0.02 and scenario.post_hoc
