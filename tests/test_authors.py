"""The authors' pipeline switches (controllers.authors), each against a hand-computed case,
and the pipeline with every switch off against today's, recorded before they existed."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import auv_gym  # noqa: F401
from benchmarks.harness.metrics import paper_prediction_error
from benchmarks.harness.runner import run_episode
from benchmarks.harness.scenarios import ScenarioError, load_scenario
from controllers.authors import SWITCHES, resolve
from controllers.base import ControlContext
from controllers.estimators import DisturbanceEstimator, SampledEstimator
from controllers.measurement import Measurement
from controllers.methods import MPCController
from controllers.registry import make_method

GOLDEN = Path(__file__).parent / "data" / "pipeline_b262757.npz"


def _controller(authors, control_period: float = 0.05, estimator=None) -> MPCController:
    env = gym.make("auv_gym/BlueROV2-v1", control_period=control_period)
    ctrl = MPCController(authors=authors, estimator=estimator)
    ctrl.reset(ControlContext.from_env(env))
    env.close()
    return ctrl


def test_resolve_specs():
    assert resolve(None) == resolve("none") == resolve([]) == frozenset()
    assert resolve("all") == frozenset(SWITCHES)
    assert resolve(["all", "-unit-mismatch"]) == frozenset(SWITCHES) - {"unit-mismatch"}
    assert resolve(["zero-z", "features"]) == {"zero-z", "features"}
    with pytest.raises(ValueError, match="unknown switch 'bogus'"):
        resolve(["bogus"])
    with pytest.raises(ValueError, match="put 'all' or 'flown' first"):
        resolve(["-zero-z"])


def test_unit_mismatch_scales_by_total_over_rigid_mass_and_zero_z_drops_heave():
    """Table I: m = 11.4, X_udot = -2.6, Y_vdot = -18.5 kg, so the MPC applies 14.0 / 11.4 =
    1.228x the learned surge force and 29.9 / 11.4 = 2.623x the sway force."""
    delta = np.array([10.0, 10.0, 10.0, 1.0])
    ctrl = _controller(["unit-mismatch"])
    out = ctrl.model_delta(delta)
    np.testing.assert_allclose(out[:2], [10.0 * 14.0 / 11.4, 10.0 * 29.9 / 11.4], rtol=1e-12)
    assert out[3] == 1.0  # no yaw GP in their pipeline: the moment is untouched
    both = _controller(["unit-mismatch", "zero-z"]).model_delta(delta)
    assert both[2] == 0.0 and both[0] == out[0]
    np.testing.assert_array_equal(_controller(None).model_delta(delta), delta)


def test_zero_reference_velocity_keeps_positions_and_heading():
    ctrl = _controller(["zero-ref-velocity"])
    refs = ctrl.references(3.0)
    truth = ctrl.context.trajectory.preview(3.0, ctrl.mpc.N, 0.05)
    assert np.all(refs[:, [3, 4, 5, 7]] == 0.0)
    np.testing.assert_array_equal(refs[:, [0, 1, 2, 6]], truth[:, [0, 1, 2, 6]])
    assert np.any(truth[:, 3] != 0.0)  # the analytic one we give by default is not zero


def test_hover_cost_and_mpc_horizon_set_the_solver_like_theirs():
    ctrl = _controller(["hover-cost", "mpc-horizon"], control_period=0.02)
    assert ctrl.config.u_ref_mode == "hover" and ctrl.config.u_ref == (0.0, 0.0, 3.95, 0.0)
    assert ctrl.mpc.N == 30  # 0.6 s at 0.02 s: their compiled solver
    assert ctrl.config.u_bounds == (40.0, 40.0, 60.0, 100.0)
    assert _controller(["mpc-horizon"]).mpc.N == 12  # the same 0.6 s at 0.05 s
    assert _controller(None).mpc.N == 100


def test_measured_delta_uses_the_previous_acceleration():
    """At rest (no damping, no Coriolis), x axis: Delta_x = (m - X_udot) a_x - X. With the
    switch the second reading's Delta uses the first reading's a_x = 0.1: 14.0 * 0.1 - 5 =
    -3.6 N; without it, its own a_x = 0.3: 14.0 * 0.3 - 5 = -0.8 N."""
    ctrl = _controller(["measured-delta"])
    state = np.zeros(8)
    first = Measurement.of(0.05, state, [0, 0, 0, 0], np.zeros(4), [0.1, 0, 0, 0])
    second = Measurement.of(0.10, state, [5.0, 0, 0, 0], np.zeros(4), [0.3, 0, 0, 0])
    ctrl.pipeline.stale_acceleration(first)
    stale = ctrl.pipeline.stale_acceleration(second)
    assert stale.disturbance[0] == pytest.approx(14.0 * 0.1 - 5.0, abs=1e-9)
    plain = Measurement.from_info(
        {
            "time": 0.1,
            "measurement_age": 0,
            "measurement_time": 0.1,
            "measured_state": state,
            "measured_acceleration": [0.3, 0, 0, 0],
            "measured_action": [5.0, 0, 0, 0],
        },
        ctrl.context.params,
    )
    assert plain.disturbance[0] == pytest.approx(14.0 * 0.3 - 5.0, abs=1e-9)


class _Clock(DisturbanceEstimator):
    """Predicts the time of the last measurement it was given (on x)."""

    def update(self, m: Measurement) -> None:
        self._t = m.time

    def predict(self):
        return np.array([getattr(self, "_t", 0.0), 0, 0, 0]), np.zeros(4)


def test_gp_rate_prediction_changes_only_at_the_gp_rate_and_one_period_late():
    """A 10 Hz loop whose cycles use the reading of one cycle before: at control time t the
    MPC holds the reading of the last 0.1 s instant at or before t - 0.1 s."""
    est = SampledEstimator(_Clock(), rate=10.0, latency=0.1)
    est.reset(None, 0.05)
    seen = {}
    for k in range(1, 21):  # control steps at 20 Hz
        t = round(0.05 * k, 10)
        est.update(Measurement.of(t, np.zeros(8), np.zeros(4), np.zeros(4)))
        seen[t] = est.predict()[0][0]
    expected = {0.2: 0.1, 0.25: 0.1, 0.3: 0.2, 0.35: 0.2, 0.4: 0.3, 1.0: 0.9}
    for t, value in expected.items():
        assert seen[t] == pytest.approx(value), t
    assert len(set(seen.values())) <= 10  # at most one change per 0.1 s over 1 s


def test_gp_switches_reach_the_estimators():
    df = make_method("df-gp", authors=["features", "gp-data", "gp-rate"])
    est = df.estimator
    assert isinstance(est, SampledEstimator) and est.rate == 10.0
    inner = est.inner
    assert inner.differences and inner.d1_rate == 9.0 and inner.min_noise_std == 0.0
    assert math.isinf(inner.delta_bound)
    fast = make_method("fast-agp", authors="all").estimator.inner
    assert fast.d1_rate == 9.0  # their Fast-AGP: 3-D inputs, dynamic inducing points
    assert not fast.differences
    plain = make_method("df-gp").estimator
    assert not plain.differences and plain.d1_rate is None and plain.min_noise_std == 0.05


def test_gp_data_fills_d1_at_nine_hertz():
    """88-90 samples in the first 10 s (their 88: 9 Hz less three start-up cycles)."""
    env = gym.make("auv_gym/BlueROV2-v1", disturbance="paper")
    ctrl = make_method("lambda-1.0", authors=["gp-data"])
    run_episode(env, ctrl, seed=0, max_steps=199, context=ControlContext.from_env(env))
    env.close()
    n = len(ctrl.estimator._axes[0].d1_a)
    assert 88 <= n <= 90


@pytest.mark.slow
def test_every_switch_off_equals_the_pipeline_before_the_switches():
    """Actions and predictions of 13 s of paper-sim-nominal, seed 0, recorded at commit
    c2b6317 (before controllers.authors existed), which this test held until b262757
    (the direct HPIPM QP as acados': dx_0 eliminated, mu0 = 1) and re-recorded there: the
    QP steps moved by ~1e-10 (no-gp's and last-delta's actions by 1.1e-10 and 2.6e-11,
    within the tolerance), and the GP learners' first hyperparameter fit (CG, t = 10 s)
    turns that into 7e-5 (gp-mpc) and 4.6e-4 N (df-gp) from step 201 on, as OSQP or
    CasADi's HPIPM interface in place of the direct solver also do (gp-mpc: 3e-5, 7e-5)."""
    golden = np.load(GOLDEN)
    scenario = load_scenario("paper-sim-nominal")
    for method in ("no-gp", "gp-mpc", "df-gp", "last-delta"):
        env = gym.make("auv_gym/BlueROV2-v1", **scenario.env_kwargs())
        log = run_episode(
            env,
            make_method(method, authors="none"),
            seed=0,
            max_steps=260,
            context=ControlContext.from_env(env),
        )
        env.close()
        key = method.replace("-", "_")
        np.testing.assert_allclose(log[["X", "Y", "Z", "Mz"]], golden[key], rtol=0, atol=1e-9)
        pred = log[["delta_pred_x", "delta_pred_y"]]
        np.testing.assert_allclose(pred, golden[key + "_pred"], rtol=0, atol=1e-9)


def test_scenario_authors_and_prediction_metric(tmp_path):
    scenario = load_scenario("paper-sim-authors")
    assert resolve(scenario.controller_authors) == set(SWITCHES)
    assert scenario.prediction_metric == "paper"
    assert resolve(scenario.method_kwargs("df-gp")["authors"]) == set(SWITCHES)
    assert "authors" not in scenario.method_kwargs("rl-sac")  # no pipeline to switch
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n[controller]\nauthors = ["all", "-nope"]\n')
    with pytest.raises(ScenarioError, match="unknown switch 'nope'"):
        load_scenario(bad)


def test_paper_prediction_error_by_hand():
    """|F - pred| = 1.14, 2.28, 0 N over three steps, / 11.4 kg -> mean 0.1 / 0.2 / 0."""
    log = pd.DataFrame(
        {"delta_x": [1.14, 2.28, 5.0], "delta_pred_x": [0.0, 0.0, 5.0], "time": [0, 1, 2]}
    )
    assert paper_prediction_error(log) == pytest.approx(0.1)
    log["delta_pred_x"] = 0.0
    assert math.isnan(paper_prediction_error(log))


def test_fast_control_period_gets_a_physics_step_that_divides_it():
    env = gym.make("auv_gym/BlueROV2-v1", control_period=0.02)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(4))
    assert info["time"] == pytest.approx(0.02)
    env.close()


def _fake_sweep(folder: Path, traj: dict[str, list[float]]) -> None:
    import json

    for method, values in traj.items():
        for seed, value in enumerate(values):
            run = folder / "runs" / method / f"seed{seed}"
            run.mkdir(parents=True)
            summary = {
                "method": method,
                "seed": seed,
                "scenario_hash": "h",
                "trajectory_error": value,
                "prediction_error_paper": 10 * value,
                "terminated": False,
            }
            (run / "summary.json").write_text(json.dumps(summary))


def test_ablation_table_pairs_seeds(tmp_path):
    """df-gp: ours 0.01/0.02, authors 0.03/0.05; + zero-z 0.02/0.03 -> paired diff 0.01;
    authors - zero-z 0.02/0.04 -> diff -0.01. No share of the gap (issue #36: the switches
    interact, so one-at-a-time differences attribute nothing)."""
    from benchmarks.studies.authors_ablation import ablation_table

    lambdas = {f"lambda-{lam}": [0.06, 0.06] for lam in ("1.0", "0.8", "0.6")}
    _fake_sweep(tmp_path / "ours", {"df-gp": [0.01, 0.02], "gp-mpc": [0.05, 0.05], **lambdas})
    _fake_sweep(tmp_path / "authors", {"df-gp": [0.03, 0.05], "gp-mpc": [0.035, 0.035], **lambdas})
    _fake_sweep(tmp_path / "add-zero-z", {"df-gp": [0.02, 0.03], "gp-mpc": [0.05, 0.05]})
    _fake_sweep(tmp_path / "remove-zero-z", {"df-gp": [0.02, 0.04], "gp-mpc": [0.035, 0.035]})
    table = ablation_table(tmp_path, "test").set_index(["variant", "method"])
    add = table.loc[("add-zero-z", "df-gp")]
    assert add.traj_diff_vs_base == pytest.approx(0.01)
    assert add.traj_diff_vs_base_ci95 == pytest.approx(0.0, abs=1e-12)  # the same on both seeds
    assert "share_of_gap_pct" not in table.columns
    remove = table.loc[("remove-zero-z", "df-gp")]
    assert remove.traj_diff_vs_base == pytest.approx(-0.01)
    assert remove.pred_diff_vs_base == pytest.approx(-0.1)
    text = (tmp_path / "ablation.md").read_text()
    assert "| ours | df-gp < gp-mpc < lambda-0.6 < lambda-0.8 < lambda-1.0 | yes |" in text
    assert "| authors | gp-mpc < df-gp < lambda-0.6 < lambda-0.8 < lambda-1.0 | no |" in text
    assert "| add-zero-z | df-gp < gp-mpc | - |" in text  # not every row ran


def test_features_switch_builds_the_authors_six_inputs_by_hand():
    """Two GP updates on x: [Delta, u, X] = [2, 0.1, 5] then [3, 0.3, 4]; the authors'
    input is [3, 0.3, 4, 3 - 2, 0.3 - 0.1, 4 - 5] = [3, 0.3, 4, 1, 0.2, -1]."""
    est = make_method("gp-mpc", authors=["features"]).estimator
    env = gym.make("auv_gym/BlueROV2-v1")
    est.reset(env.unwrapped.params, 0.05)
    env.close()
    for t, (d, u, force) in ((0.05, (2.0, 0.1, 5.0)), (0.10, (3.0, 0.3, 4.0))):
        state = np.zeros(8)
        state[3] = u
        est.update(Measurement.of(t, state, [force, 0, 0, 0], [d, 0, 0, 0]))
    np.testing.assert_allclose(est._axes[0].current, [3.0, 0.3, 4.0, 1.0, 0.2, -1.0])


def test_a_table_spec_sets_the_lag_and_is_checked():
    from controllers.authors import ACCELERATION_LAG_S, acceleration_lag

    spec = {"switches": ["all", "-zero-z"], "acceleration_lag_s": 0.1}
    assert resolve(spec) == frozenset(SWITCHES) - {"zero-z"}
    assert acceleration_lag(spec) == 0.1 and acceleration_lag("all") == ACCELERATION_LAG_S
    with pytest.raises(ValueError, match="unknown key"):
        resolve({"switch": "all"})
    with pytest.raises(ValueError, match="acceleration_lag_s"):
        resolve({"switches": "all", "acceleration_lag_s": -1})
    ctrl = _controller({"switches": ["measured-delta"], "acceleration_lag_s": 0.1})
    state = np.zeros(8)
    for k, a in enumerate((0.1, 0.2, 0.3)):  # lag 0.1 s = 2 steps: the third uses the first
        m = Measurement.of(0.05 * (k + 1), state, [5.0, 0, 0, 0], np.zeros(4), [a, 0, 0, 0])
        out = ctrl.pipeline.stale_acceleration(m)
    assert out.disturbance[0] == pytest.approx(14.0 * 0.1 - 5.0, abs=1e-9)


def test_a_fractional_lag_interpolates_between_readings():
    """0.09 s at 50 Hz with fractional_lag: 4.5 steps, the acceleration halfway between the
    readings 4 and 5 steps back (hand: accelerations 0.0, 0.1, ..., so 0.1 (k - 4.5)); without
    it the lag rounds to 4 steps (round(4.5) = 4), as before."""
    from controllers.authors import acceleration_lag_split

    assert acceleration_lag_split({"acceleration_lag_s": 0.09, "fractional_lag": True}, 0.02) == (
        4,
        pytest.approx(0.5),
    )
    assert acceleration_lag_split({"acceleration_lag_s": 0.09}, 0.02) == (4, 0.0)
    spec = {"switches": ["measured-delta"], "acceleration_lag_s": 0.09, "fractional_lag": True}
    ctrl = _controller(spec, control_period=0.02)
    state = np.zeros(8)
    for k in range(12):
        m = Measurement.of(0.02 * (k + 1), state, np.zeros(4), np.zeros(4), [0.1 * k, 0, 0, 0])
        stale = ctrl.pipeline.stale_acceleration(m)
    assert stale.acceleration[0] == pytest.approx(0.1 * (11 - 4.5))
    with pytest.raises(ValueError, match="fractional_lag"):
        resolve({"switches": "all", "fractional_lag": "yes"})
