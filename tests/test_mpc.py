"""NMPC with real-time iteration: optimality against IPOPT and closed-loop behaviour."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401
from auv_gym.disturbances import Sine
from auv_gym.params import TABLE_I
from auv_gym.thrusters import wrench_limits
from auv_gym.trajectories import Circle, Lemniscate
from benchmarks.harness.runner import run_episode
from controllers.base import ControlContext
from controllers.hpipm_qp import available as hpipm_available
from controllers.methods import METHODS, MPCController, make_method
from controllers.mpc import NMPC, MPCConfig


@pytest.fixture(scope="module")
def nmpc() -> NMPC:
    low, high = wrench_limits()
    return NMPC(TABLE_I, 0.05, low, high)


def test_bounds_are_authors_intersected_with_thrusters(nmpc):
    # Authors: +-80 N (X, Y), +-160 N (Z), +-160 Nm (Mz); thrusters: 129.7, 129.7, 183.4 N,
    # 34.6 Nm -> the yaw moment is limited by the thrusters.
    np.testing.assert_allclose(nmpc.u_high, [80.0, 80.0, 160.0, 34.6254634], rtol=1e-6)
    np.testing.assert_allclose(nmpc.u_low, -nmpc.u_high)


def test_rti_iterated_to_convergence_equals_ipopt(nmpc):
    refs = Lemniscate().preview(3.0, nmpc.N, 0.05)
    x0 = refs[0] + np.array([1.5, -1.0, 0.5, 0.3, 0.0, 0.0, 1.0, 0.0])  # far: bounds active
    delta = np.array([6.0, -4.0, 1.0, 0.2])
    nmpc.reset()
    u_rti = nmpc.converge(x0, refs, delta)
    u_ipopt, stats = nmpc.reference_solve(x0, refs, delta)
    assert stats["success"]
    # The problem is not trivial: some bounds are active at the optimum.
    assert np.any(np.isclose(np.abs(u_ipopt), nmpc.u_high, rtol=1e-6))
    scale = np.max(np.abs(u_ipopt), axis=0)
    assert np.max(np.abs(u_rti - u_ipopt) / scale) < 1e-4
    nmpc.reset()


def _wrapped(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


@pytest.mark.parametrize(
    "trajectory",
    [Lemniscate(), Circle(heading="tangent", cycles=1)],
    ids=["lemniscate", "circle-tangent-heading"],
)
def test_closed_loop_tracking_without_disturbance(trajectory):
    env = gym.make("auv_gym/BlueROV2-v1", trajectory=trajectory)
    log = run_episode(env, make_method("ideal"), seed=0)
    assert len(log) == round(trajectory.duration / 0.05)
    late = log[log.time > 2.0]
    assert late.position_error.mean() < 0.03
    high = env.unwrapped.action_space.high
    assert np.all(np.abs(log[["X", "Y", "Z", "Mz"]].to_numpy()) <= high + 1e-9)
    heading_error = _wrapped(log.ref_psi.to_numpy() - log.psi.to_numpy())
    assert np.max(np.abs(np.diff(heading_error))) < 0.05
    assert np.max(np.abs(heading_error[log.time > 2.0])) < 0.05
    assert not log.failed.any()
    env.close()


def test_oracle_matches_ideal_and_no_gp_is_worse():
    constant = Sine(amplitude=(0, 0, 0, 0), period=1.0, offset=(15.0, -10.0, 0.0, 0.0))
    errors = {}
    for name, dist in (("ideal", "zero"), ("oracle", constant), ("no-gp", constant)):
        env = gym.make("auv_gym/BlueROV2-v1", disturbance=dist, trajectory_kwargs={"cycles": 0.5})
        log = run_episode(env, make_method(name), seed=0)
        errors[name] = log.position_error[log.time > 2.0].mean()
        env.close()
    assert errors["oracle"] <= 1.1 * errors["ideal"]
    assert errors["no-gp"] > 3.0 * errors["oracle"]


def test_nan_measurement_falls_back_to_shifted_plan():
    env = gym.make("auv_gym/BlueROV2-v1")
    controller = MPCController()
    from controllers.base import ControlContext

    controller.reset(ControlContext.from_env(env))
    obs, info = env.reset(seed=0)
    for _ in range(5):
        obs, *_, info = env.step(controller.act(obs, info))
    planned = controller.mpc.U[0].copy()  # the shifted plan for the next step
    bad = dict(info, measured_state=np.full(8, np.nan))
    action = controller.act(obs, bad)
    assert np.all(np.isfinite(action))
    np.testing.assert_allclose(
        action, np.clip(planned, controller.mpc.u_low, controller.mpc.u_high)
    )
    assert controller.stats.failed and controller.failures == 1
    assert "non-finite" in controller.stats.status
    # It recovers at the next valid measurement.
    obs, *_, info = env.step(action)
    controller.act(obs, info)
    assert not controller.stats.failed and controller.failures == 1
    env.close()


def test_registry_and_config_validation():
    assert list(METHODS)[:3] == ["ideal", "no-gp", "oracle"]
    assert METHODS["ideal"].disturbance_free and not METHODS["oracle"].disturbance_free
    with pytest.raises(ValueError, match="no-gp"):
        make_method("lqr")
    with pytest.raises(ValueError, match="hpipm_mode"):
        MPCConfig(hpipm_mode="fast")
    with pytest.raises(ValueError, match="R must be positive"):
        MPCConfig(R=(0.0, 1.0, 1.0, 1.0))


def test_measurement_delay_is_compensated():
    """With a 3-step (0.15 s) measurement delay the MPC predicts the state forward through
    the wrenches applied since; tracking stays as good as without delay (within 20%)."""
    errors = {}
    for delay in (0, 3):
        env = gym.make(
            "auv_gym/BlueROV2-v1", measurement_delay=delay, trajectory_kwargs={"cycles": 0.5}
        )
        log = run_episode(env, make_method("ideal"), seed=0)
        errors[delay] = log.position_error[log.time > 2.0].mean()
        env.close()
    assert errors[3] <= 1.2 * errors[0]


needs_direct_hpipm = pytest.mark.skipif(
    not hpipm_available(), reason="the direct HPIPM solver needs a C compiler"
)


def _random_rti_qps(count: int, seed: int = 0, spread: float = 0.05):
    """(x0, references, deltas) around a lemniscate: the data of random RTI QPs (x0 off the
    reference by ``spread`` per component, standard deviation; from about 1 some inputs
    hit their bounds)."""
    rng = np.random.default_rng(seed)
    trajectory = Lemniscate()
    for _ in range(count):
        refs = trajectory.preview(rng.uniform(0.0, 60.0), 100, 0.05)
        x0 = refs[0] + rng.normal(0.0, spread, 8)
        yield x0, refs, np.tile(rng.normal(0.0, 2.0, 4), (100, 1))


def _qp_step(config: MPCConfig, x0, refs, deltas):
    nmpc = NMPC(TABLE_I, 0.05, *wrench_limits(TABLE_I), config)
    nmpc._init(x0, refs)
    return nmpc._qp_step(x0, refs, deltas)


def test_an_nmpcs_steps_do_not_depend_on_an_nmpc_solved_before_it():
    """Each NMPC owns its QP solver: OSQP keeps its last solution (primal, dual, step size)
    as the next solve's warm start, so NMPCs sharing one solver would start a run from the
    previous run's QP, and a sweep's numbers would depend on its order (they did while the
    conics were shared per process). The same QPs solved by a new NMPC after another NMPC
    solved other QPs give the same steps, to the bit."""
    config = MPCConfig(qp_solver="osqp")
    qps = list(_random_rti_qps(3, seed=1))

    def steps() -> list[np.ndarray]:
        nmpc = NMPC(TABLE_I, 0.05, *wrench_limits(TABLE_I), config)
        out = []
        for x0, refs, deltas in qps:
            nmpc._init(x0, refs)
            out.append(nmpc._qp_step(x0, refs, deltas)[0])
        return out

    first = steps()
    other = NMPC(TABLE_I, 0.05, *wrench_limits(TABLE_I), config)
    for x0, refs, deltas in _random_rti_qps(2, seed=2, spread=0.5):
        other._init(x0, refs)
        other._qp_step(x0, refs, deltas)
    for a, b in zip(first, steps(), strict=True):
        np.testing.assert_array_equal(a, b)


@needs_direct_hpipm
def test_qp_solvers_solve_the_same_rti_qp():
    """The same random RTI QPs through three paths: HPIPM called directly with partial
    condensing (the default) and without, HPIPM through CasADi's interface (the QP as one
    sparse matrix, no condensing), and OSQP (ADMM, an independent algorithm)."""
    configs = {
        "hpipm, N_cond=20": MPCConfig(),
        "hpipm, no condensing": MPCConfig(qp_cond_n=100),
        "hpipm_casadi": MPCConfig(qp_solver="hpipm_casadi"),
        "osqp": MPCConfig(qp_solver="osqp"),
    }
    for x0, refs, deltas in _random_rti_qps(4):
        steps = {name: _qp_step(config, x0, refs, deltas) for name, config in configs.items()}
        reference = steps["hpipm_casadi"][0]
        for name, (step, status, _) in steps.items():
            assert status == "ok", name
            np.testing.assert_allclose(
                step, reference, atol=1e-6 * max(1.0, np.abs(reference).max()), err_msg=name
            )


@needs_direct_hpipm
def test_direct_hpipm_takes_acados_two_iterations_with_osqps_step():
    """acados' HPIPM (dx_0 eliminated, mu0 = 1) solves RTI QPs near the reference, those of
    a tracking episode, in 2 iterations (test_direct_hpipm_iterations_equal_acados: the
    same QPs through acados); the direct solver takes as many, and its step is OSQP's. With
    the preset's mu0 (10) it takes 3: the setting acados overrides is what it saves."""
    for x0, refs, deltas in _random_rti_qps(4, seed=7):
        step, status, iters = _qp_step(MPCConfig(), x0, refs, deltas)
        assert status == "ok" and iters == 2
        reference, _, _ = _qp_step(MPCConfig(qp_solver="osqp"), x0, refs, deltas)
        np.testing.assert_allclose(step, reference, atol=1e-6 * max(1.0, np.abs(reference).max()))
        assert _qp_step(MPCConfig(hpipm_mu0=10.0), x0, refs, deltas)[2] == 3


@needs_direct_hpipm
def test_direct_hpipm_iterations_equal_acados(tmp_path):
    """Where acados is installed (``make acados``): the first RTI step from the same state,
    through acados (PARTIAL_CONDENSING_HPIPM, N_cond=20, SPEED_ABS) and through ours, takes
    the same QP iterations and gives the same action, near the reference (2 iterations) and
    far from it (x0 off by 1 and 3 per component: 3 to 10 iterations, u_0 at a bound once)."""
    from controllers import acados_libs, acados_mpc

    if acados_libs.install() is None:
        pytest.skip(acados_libs.ENABLE_HINT)
    low, high = wrench_limits(TABLE_I)
    acados = acados_mpc.AcadosMPC(TABLE_I, 0.05, low, high, build_dir=tmp_path)
    for spread in (0.05, 1.0, 3.0):
        for x0, refs, deltas in _random_rti_qps(3, seed=11, spread=spread):
            acados.reset()
            theirs = acados.solve(x0, refs, deltas)
            ours = NMPC(TABLE_I, 0.05, low, high).solve(x0, refs, deltas)
            assert theirs.ok and ours.ok, spread
            assert ours.qp_iterations == theirs.qp_iterations, spread
            np.testing.assert_allclose(ours.u, theirs.u, atol=1e-8 * np.abs(high).max())


@needs_direct_hpipm
def test_direct_qp_data_equal_casadi_evaluation():
    """The preparation runs CasADi's generated code inside the C wrapper: the QP data it
    hands HPIPM are what CasADi itself evaluates for the same iterate (dense, stage by
    stage), bit for bit."""
    x0, refs, deltas = next(_random_rti_qps(1, seed=5))
    nmpc = NMPC(TABLE_I, 0.05, *wrench_limits(TABLE_I), MPCConfig())
    nmpc._init(x0, refs)
    nmpc.X += np.random.default_rng(1).normal(0.0, 0.01, nmpc.X.shape)  # off the reference
    u_refs = nmpc.ocp.u_refs(deltas)
    nmpc.hpipm.prepare(nmpc.X, nmpc.U, deltas, refs, u_refs)
    evaluated = nmpc.qp.data_function(nmpc.X.T, nmpc.U.T, deltas.T, refs.T, u_refs.T)
    for c_data, casadi_data in zip(nmpc.hpipm.data(), evaluated, strict=True):
        np.testing.assert_array_equal(c_data, np.asarray(casadi_data).ravel())


@pytest.mark.parametrize("qp_solver", ["hpipm", "hpipm_casadi"])
def test_osqp_takes_over_when_hpipm_fails(qp_solver):
    """HPIPM stopped after one iteration reports failure; the step is then OSQP's (equal to
    the converged HPIPM step) and says so, instead of falling back to the shifted plan."""
    x0, refs, deltas = next(_random_rti_qps(1, seed=3))
    config = MPCConfig(qp_solver=qp_solver, hpipm_iter_max=1)
    step, status, _ = _qp_step(config, x0, refs, deltas)
    assert status.startswith("ok (osqp after ")
    converged, _, _ = _qp_step(MPCConfig(qp_solver=qp_solver), x0, refs, deltas)
    np.testing.assert_allclose(step, converged, atol=1e-6 * max(1.0, np.abs(converged).max()))


@pytest.mark.parametrize("method", ["no-gp", "df-gp"])
def test_prepare_feedback_split_gives_todays_actions(method):
    """acados' RTI split: preparing the next QP after each action (before the measurement)
    and embedding only x0 in the feedback gives, bit for bit, the actions of the single-call
    RTI. The nominal MPC's preparation holds at almost every step (not at the first, nor
    where the next measurement's time differs from t + Ts in the last bit); a learner's
    holds while its Delta is unchanged (the D^1 phase) and is redone in the feedback
    after (where MPCController.prepare soon skips it)."""

    def episode(split: bool) -> tuple[np.ndarray, list[bool]]:
        env = gym.make(
            "auv_gym/BlueROV2-v1", disturbance="paper", trajectory_kwargs={"cycles": 0.3}
        )
        controller = make_method(method)
        controller.reset(ControlContext.from_env(env))
        obs, info = env.reset(seed=4)
        actions, used, done = [], [], False
        while not done:
            actions.append(controller.act(obs, info))
            used.append(controller.mpc.used_preparation)
            if split:  # a learner's thrown-away preparations are skipped (0 ms) after a few
                prepared_ms = controller.prepare()
                assert prepared_ms > 0.0 if method == "no-gp" else prepared_ms >= 0.0
            obs, _, terminated, truncated, info = env.step(actions[-1])
            done = terminated or truncated
        return np.array(actions), used

    split, used = episode(True)
    single, unused = episode(False)
    np.testing.assert_array_equal(split, single)
    assert not any(unused)
    assert not used[0] and sum(used) >= (0.9 if method == "no-gp" else 0.2) * len(used)


def test_a_qp_solver_that_raises_falls_back_to_the_shifted_plan():
    """HPIPM fails (one iteration) and OSQP raises (as CasADi's OSQP does when it refuses
    the update of a diverged QP): the step reports both and applies the shifted previous
    plan, instead of ending the episode with the exception."""
    x0, refs, deltas = next(_random_rti_qps(1, seed=3))
    nmpc = NMPC(TABLE_I, 0.05, *wrench_limits(TABLE_I), MPCConfig(hpipm_iter_max=1))
    nmpc._init(x0, refs)
    previous = nmpc.U[0].copy()  # the shifted plan's first control

    class Raising:
        def __call__(self, **_):
            raise RuntimeError("Error in Function::call\nProblem in osqp_update_P_A")

        def name(self):
            return "rti_qp_osqp"

    # every CasADi interface the back end would try raises (the direct HPIPM's fallback
    # OSQP, or CasADi's HPIPM and OSQP)
    conics = nmpc.qp.fallback if nmpc.hpipm is not None else nmpc.qp
    conics.conics = tuple(Raising() for _ in conics.conics)
    result = nmpc.solve(x0, refs, deltas)
    assert not result.ok
    assert "raised Problem in osqp_update_P_A" in result.status
    np.testing.assert_array_equal(result.u, np.clip(previous, nmpc.u_low, nmpc.u_high))


def test_references_kept_for_the_next_step_are_copies_of_the_preview():
    """The controller keeps its last preview (the preparation's is the next step's): asked
    again for the same time it gives the trajectory's preview, unchanged by what a caller
    wrote into an earlier result; for another time, that time's preview."""
    env = gym.make("auv_gym/BlueROV2-v1", trajectory_kwargs={"cycles": 0.3})
    controller = make_method("no-gp")
    context = ControlContext.from_env(env)
    controller.reset(context)
    preview = context.trajectory.preview(0.5, controller.mpc.N, context.dt)
    first = controller.references(0.5)
    first[:] = np.nan
    again = controller.references(0.5)
    np.testing.assert_array_equal(again, preview)
    again[:] = np.nan
    np.testing.assert_array_equal(controller.references(0.5), preview)
    later = context.trajectory.preview(0.55, controller.mpc.N, context.dt)
    np.testing.assert_array_equal(controller.references(0.55), later)
    assert not np.array_equal(later, preview)


def test_skipping_discarded_preparations_changes_no_number(monkeypatch):
    """Issue #39, item 8: a learner's new Delta every step made the harness's RTI
    preparation useless (the solve assembled its QP again). MPCController.prepare now skips
    preparations that keep being thrown away; a preparation is a pure function of its
    inputs, so the episode must be identical to the bit, with fewer preparations."""
    import pandas as pd

    import controllers.methods as methods
    from benchmarks.harness.runner import TIMING_COLUMNS

    calls = {"n": 0}
    original = NMPC.prepare

    def counted(self, refs, delta=None):
        calls["n"] += 1
        return original(self, refs, delta)

    monkeypatch.setattr(NMPC, "prepare", counted)

    def episode(discarded_before_skip: int):
        monkeypatch.setattr(methods, "DISCARDED_BEFORE_SKIP", discarded_before_skip)
        calls["n"] = 0
        env = gym.make(
            "auv_gym/BlueROV2-v1",
            disturbance="paper",
            trajectory_kwargs={"cycles": 0.12},
            reset_noise_scale=0.02,
        )
        log = run_episode(env, make_method("last-delta"), seed=4)
        env.close()
        return log.drop(columns=[c for c in TIMING_COLUMNS if c in log]), calls["n"]

    always, n_always = episode(10**9)
    skipping, n_skipping = episode(3)
    pd.testing.assert_frame_equal(always, skipping, check_exact=True)
    assert n_skipping < n_always / 5  # about one in PREPARE_RETRY after the first three
