"""Analytic tests for auv_gym.trajectories (NED world, FRD body)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auv_gym.trajectories import (
    HEADING_MODES,
    TRAJECTORIES,
    Circle,
    Helix,
    Hover,
    Lemniscate,
    Trajectory,
    make_trajectory,
)

H = 1e-5  # central-difference step (s)


def all_trajectories() -> list[Trajectory]:
    out: list[Trajectory] = []
    for heading in HEADING_MODES:
        out += [
            Lemniscate(heading=heading, psi0=0.3),
            Circle(heading=heading, psi0=-0.4, centre=(1.0, -2.0), depth=1.5),
            Helix(heading=heading, descent_rate=0.05, omega=0.4),
            Hover(position=(1.0, 2.0, 3.0), heading=heading, psi0=0.7),
        ]
    return out


IDS = [f"{type(t).__name__}-{t.heading}" for t in all_trajectories()]


# ---------------------------------------------------------------------------- lemniscate
def test_lemniscate_defaults():
    traj = Lemniscate()
    np.testing.assert_allclose(traj.reference(0.0)[:3], [0.0, 0.0, 0.0], atol=1e-12)
    period = 2 * math.pi / 0.15
    assert traj.period == pytest.approx(period)
    assert period == pytest.approx(41.8879, abs=1e-4)
    assert traj.duration == pytest.approx(2 * period)
    ts = np.linspace(0.0, traj.duration, 20001)
    ref = traj.reference(ts)
    assert ref.shape == (ts.size, 8)
    x, y, z = ref[:, 0], ref[:, 1], ref[:, 2]
    assert x.min() == pytest.approx(-3.0, abs=1e-6) and x.max() == pytest.approx(0.0, abs=1e-9)
    assert y.min() == pytest.approx(-0.75, abs=1e-6) and y.max() == pytest.approx(0.75, abs=1e-6)
    np.testing.assert_array_equal(z, 0.0)
    # hand formula: x = -1.5 + 1.5 cos(w t), y = 0.75 sin(2 w t)
    w = 0.15
    np.testing.assert_allclose(x, -1.5 + 1.5 * np.cos(w * ts), atol=1e-12)
    np.testing.assert_allclose(y, 0.75 * np.sin(2 * w * ts), atol=1e-12)
    # periodic
    np.testing.assert_allclose(traj.reference(period)[:3], [0.0, 0.0, 0.0], atol=1e-12)


def test_lemniscate_parameters():
    traj = Lemniscate(a=2.0, b=1.0, cx=0.5, omega=0.3, depth=2.0, cycles=3)
    assert traj.duration == pytest.approx(3 * 2 * math.pi / 0.3)
    t = 1.7
    ref = traj.reference(t)
    np.testing.assert_allclose(
        ref[:3], [0.5 + 2.0 * math.cos(0.3 * t), math.sin(0.6 * t), 2.0], atol=1e-12
    )


# ---------------------------------------------------------------------------- derivatives
@pytest.mark.parametrize("traj", all_trajectories(), ids=IDS)
def test_velocities_match_finite_differences(traj: Trajectory):
    ts = np.linspace(0.3, 60.0, 37)
    pos, vel, acc = traj.position_derivatives(ts)
    pos_p, vel_p, _ = traj.position_derivatives(ts + H)
    pos_m, vel_m, _ = traj.position_derivatives(ts - H)
    np.testing.assert_allclose(vel, (pos_p - pos_m) / (2 * H), atol=1e-6)
    np.testing.assert_allclose(acc, (vel_p - vel_m) / (2 * H), atol=1e-6)
    # positions reported by reference() are the same
    np.testing.assert_allclose(traj.reference(ts)[:, :3], pos, atol=0)


@pytest.mark.parametrize("traj", all_trajectories(), ids=IDS)
def test_body_velocities_are_world_velocity_rotated(traj: Trajectory):
    ts = np.linspace(0.0, 50.0, 101)
    ref = traj.reference(ts)
    # world velocity from finite differences of the reported positions
    world = (traj.reference(ts + H)[:, :3] - traj.reference(ts - H)[:, :3]) / (2 * H)
    psi = ref[:, 6]
    u = np.cos(psi) * world[:, 0] + np.sin(psi) * world[:, 1]
    v = -np.sin(psi) * world[:, 0] + np.cos(psi) * world[:, 1]
    np.testing.assert_allclose(ref[:, 3], u, atol=1e-6)
    np.testing.assert_allclose(ref[:, 4], v, atol=1e-6)
    np.testing.assert_allclose(ref[:, 5], world[:, 2], atol=1e-6)
    # inverse rotation recovers the world velocity
    xd = np.cos(psi) * ref[:, 3] - np.sin(psi) * ref[:, 4]
    yd = np.sin(psi) * ref[:, 3] + np.cos(psi) * ref[:, 4]
    np.testing.assert_allclose(np.stack([xd, yd], axis=1), world[:, :2], atol=1e-6)


def test_constant_heading():
    traj = Lemniscate(psi0=0.3)
    ref = traj.reference(np.linspace(0, 80, 50))
    np.testing.assert_array_equal(ref[:, 6], 0.3)
    np.testing.assert_array_equal(ref[:, 7], 0.0)


# ---------------------------------------------------------------------------- tangent heading
@pytest.mark.parametrize(
    "traj",
    [
        Lemniscate(heading="tangent"),
        Circle(heading="tangent"),
        Helix(heading="tangent", omega=0.5),
        Lemniscate(heading="tangent", a=1.0, b=1.5, omega=0.4),
    ],
    ids=["lemniscate", "circle", "helix", "lemniscate-fat"],
)
def test_tangent_heading_continuous_and_r_is_derivative(traj: Trajectory):
    ts = np.arange(0.0, 2.5 * traj.duration, 0.01)
    ref = traj.reference(ts)
    psi, r = ref[:, 6], ref[:, 7]
    assert np.max(np.abs(np.diff(psi))) < 0.1
    # the vehicle moves straight ahead: v = 0, u = horizontal speed > 0
    _, vel, _ = traj.position_derivatives(ts)
    speed = np.hypot(vel[:, 0], vel[:, 1])
    np.testing.assert_allclose(ref[:, 3], speed, atol=1e-12)
    np.testing.assert_allclose(ref[:, 4], 0.0, atol=1e-12)
    # heading points along the velocity
    np.testing.assert_allclose(np.cos(psi) * speed, vel[:, 0], atol=1e-12)
    np.testing.assert_allclose(np.sin(psi) * speed, vel[:, 1], atol=1e-12)
    # r = d psi / dt
    t_fd = ts[::50]
    dpsi = (traj.reference(t_fd + H)[:, 6] - traj.reference(t_fd - H)[:, 6]) / (2 * H)
    np.testing.assert_allclose(traj.reference(t_fd)[:, 7], dpsi, atol=1e-6)
    # and the sample-to-sample heading change matches the integrated rate
    np.testing.assert_allclose(np.diff(psi), 0.5 * (r[:-1] + r[1:]) * 0.01, atol=1e-5)


def test_lemniscate_tangent_heading_values():
    traj = Lemniscate(heading="tangent")
    # at t = 0: velocity (0, 2 b w) -> heading east (pi/2)
    ref = traj.reference(0.0)
    assert ref[6] == pytest.approx(math.pi / 2)
    assert ref[3] == pytest.approx(2 * 0.75 * 0.15)
    # zero net winding: heading stays in (-pi/2, 3 pi/2) and returns after one period
    ts = np.arange(0.0, traj.duration, 0.01)
    psi = traj.reference(ts)[:, 6]
    assert psi.min() > -math.pi / 2 and psi.max() < 1.5 * math.pi
    assert traj.reference(traj.period)[6] == pytest.approx(math.pi / 2)


def test_circle_tangent_heading_winds():
    traj = Circle(heading="tangent")
    # CCW seen from above in NED: starts heading east, one 2 pi per lap
    assert traj.reference(0.0)[6] == pytest.approx(math.pi / 2)
    assert traj.reference(traj.period)[6] == pytest.approx(math.pi / 2 + 2 * math.pi)
    np.testing.assert_allclose(traj.reference(np.linspace(0, 60, 7))[:, 7], 0.25, atol=1e-12)


# ---------------------------------------------------------------------------- circle / helix
def test_circle_radius_and_period():
    traj = Circle()
    assert traj.radius == 0.5
    assert traj.period == pytest.approx(2 * math.pi / 0.25)
    assert traj.period == pytest.approx(25.13, abs=0.01)
    assert traj.duration == pytest.approx(2 * traj.period)
    ts = np.linspace(0.0, traj.duration, 999)
    ref = traj.reference(ts)
    np.testing.assert_allclose(np.hypot(ref[:, 0], ref[:, 1]), 0.5, atol=1e-12)
    np.testing.assert_allclose(ref[0, :3], [0.5, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(traj.reference(traj.period)[:3], [0.5, 0.0, 0.0], atol=1e-12)
    # quarter period: counter-clockwise north -> east, at (0, R)
    np.testing.assert_allclose(traj.reference(traj.period / 4)[:3], [0.0, 0.5, 0.0], atol=1e-12)
    # constant horizontal speed R omega
    _, vel, _ = traj.position_derivatives(ts)
    np.testing.assert_allclose(np.hypot(vel[:, 0], vel[:, 1]), 0.125, atol=1e-12)


def test_circle_centre_and_depth():
    traj = Circle(diameter=2.0, centre=(1.0, -2.0), depth=1.5)
    ref = traj.reference(np.linspace(0, 40, 50))
    np.testing.assert_allclose(np.hypot(ref[:, 0] - 1.0, ref[:, 1] + 2.0), 1.0, atol=1e-12)
    np.testing.assert_array_equal(ref[:, 2], 1.5)
    np.testing.assert_array_equal(ref[:, 5], 0.0)


def test_helix_depth_rate():
    traj = Helix(depth=1.0, descent_rate=0.02)
    ts = np.array([0.0, 10.0, 50.0])
    ref = traj.reference(ts)
    np.testing.assert_allclose(ref[:, 2], [1.0, 1.2, 2.0], atol=1e-12)
    np.testing.assert_allclose(ref[:, 5], 0.02, atol=1e-12)  # w = zdot (no roll/pitch)
    np.testing.assert_allclose(np.hypot(ref[:, 0], ref[:, 1]), 0.5, atol=1e-12)
    rising = Helix(descent_rate=-0.1)
    assert rising.reference(10.0)[2] == pytest.approx(-1.0)


# ---------------------------------------------------------------------------- hover
@pytest.mark.parametrize("heading", HEADING_MODES)
def test_hover(heading: str):
    traj = Hover(position=(1.0, -2.0, 3.0), duration=30.0, heading=heading, psi0=0.7)
    assert traj.duration == 30.0
    ref = traj.reference(np.linspace(0, 100, 11))
    np.testing.assert_array_equal(ref[:, :3], np.tile([1.0, -2.0, 3.0], (11, 1)))
    np.testing.assert_array_equal(ref[:, 3:6], 0.0)
    np.testing.assert_array_equal(ref[:, 6], 0.7)
    np.testing.assert_array_equal(ref[:, 7], 0.0)


# ---------------------------------------------------------------------------- shapes / preview
def test_reference_shapes():
    traj = Lemniscate()
    assert traj.reference(1.0).shape == (8,)
    assert traj.reference(np.array(1.0)).shape == (8,)
    assert traj.reference([1.0]).shape == (1, 8)
    assert traj.reference(np.linspace(0, 1, 5)).shape == (5, 8)


@pytest.mark.parametrize("traj", all_trajectories(), ids=IDS)
def test_preview(traj: Trajectory):
    t, n, dt = 3.21, 20, 0.05
    prev = traj.preview(t, n, dt)
    assert prev.shape == (n + 1, 8)
    for k in (0, 1, 7, n):
        np.testing.assert_allclose(prev[k], traj.reference(t + k * dt), atol=1e-12)
    assert traj.preview(0.0, 1, 0.1).shape == (2, 8)
    # numpy integer horizon accepted
    assert traj.preview(0.0, np.int64(3), 0.1).shape == (4, 8)


# ---------------------------------------------------------------------------- validation
def test_registry_and_make_trajectory():
    assert set(TRAJECTORIES) == {"lemniscate", "circle", "helix", "hover"}
    assert isinstance(make_trajectory("lemniscate"), Lemniscate)
    assert isinstance(make_trajectory("circle", diameter=2.0), Circle)
    assert isinstance(make_trajectory("helix"), Helix)
    assert isinstance(make_trajectory("hover", duration=5.0), Hover)
    with pytest.raises(ValueError, match="valid names") as info:
        make_trajectory("spiral")
    for name in TRAJECTORIES:
        assert name in str(info.value)
    with pytest.raises(TypeError):
        make_trajectory("circle", radius=1.0)


@pytest.mark.parametrize(
    ("factory", "name"),
    [
        (lambda: Lemniscate(omega=-0.15), "omega"),
        (lambda: Lemniscate(omega=0.0), "omega"),
        (lambda: Lemniscate(a=0.0), "a"),
        (lambda: Lemniscate(b=math.nan), "b"),
        (lambda: Lemniscate(cycles=0), "cycles"),
        (lambda: Lemniscate(depth=math.inf), "depth"),
        (lambda: Lemniscate(heading="north"), "heading"),
        (lambda: Lemniscate(psi0=math.nan), "psi0"),
        (lambda: Circle(omega=-1.0), "omega"),
        (lambda: Circle(diameter=-1.0), "diameter"),
        (lambda: Circle(centre=(0.0, 0.0, 0.0)), "centre"),
        (lambda: Circle(centre=(0.0, math.nan)), "centre"),
        (lambda: Helix(descent_rate=math.nan), "descent_rate"),
        (lambda: Hover(duration=0.0), "duration"),
        (lambda: Hover(position=(0.0, 0.0)), "position"),
        (lambda: make_trajectory("circle", omega=-0.25), "omega"),
    ],
)
def test_bad_constructor_arguments(factory, name):
    with pytest.raises(ValueError, match=name):
        factory()


def test_bad_call_arguments():
    traj = Circle()
    with pytest.raises(ValueError, match="t must be finite"):
        traj.reference(math.nan)
    with pytest.raises(ValueError, match="t must be finite"):
        traj.reference([0.0, math.inf])
    with pytest.raises(ValueError, match="N"):
        traj.preview(0.0, 0, 0.1)
    with pytest.raises(ValueError, match="N"):
        traj.preview(0.0, -3, 0.1)
    with pytest.raises(ValueError, match="N"):
        traj.preview(0.0, 2.5, 0.1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="N"):
        traj.preview(0.0, True, 0.1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="dt"):
        traj.preview(0.0, 5, 0.0)
    with pytest.raises(ValueError, match="dt"):
        traj.preview(0.0, 5, -0.1)
    with pytest.raises(ValueError, match="t"):
        traj.preview(math.nan, 5, 0.1)


def test_register_trajectory_follows_the_disturbance_rule() -> None:
    """Issue #38, item 5: trajectories were a bare dict with no register_*."""
    import gymnasium as gym

    from auv_gym.trajectories import (
        BUILTIN_TRAJECTORIES,
        TRAJECTORIES,
        Hover,
        make_trajectory,
        register_trajectory,
        unregister_trajectory,
    )

    def short_hover(duration: float = 1.5) -> Hover:
        """A hover of 1.5 s (test plugin)."""
        return Hover(duration=duration)

    register_trajectory("short-hover", short_hover)
    try:
        assert make_trajectory("short-hover").duration == 1.5
        env = gym.make("auv_gym/BlueROV2-v1", trajectory="short-hover")
        assert env.spec.max_episode_steps == 30  # 1.5 s at 0.05 s
        env.close()
        with pytest.raises(ValueError, match="registered already"):
            register_trajectory("short-hover", short_hover)
        with pytest.raises(ValueError, match="registered already"):
            register_trajectory("hover", short_hover)
        for bad in ("Bad Name", "", None):
            with pytest.raises(ValueError, match="trajectory name"):
                register_trajectory(bad, short_hover)  # type: ignore[arg-type]
        with pytest.raises(ValueError, match="must be callable"):
            register_trajectory("x", 3)  # type: ignore[arg-type]
        register_trajectory("not-one", lambda: 42)  # type: ignore[arg-type, return-value]
        with pytest.raises(TypeError, match="not a Trajectory"):
            make_trajectory("not-one")
        unregister_trajectory("not-one")
        register_trajectory("hover", short_hover, override=True)
        assert make_trajectory("hover").duration == 1.5
    finally:
        unregister_trajectory("short-hover")
        unregister_trajectory("hover")  # a built-in comes back as shipped
    assert TRAJECTORIES == BUILTIN_TRAJECTORIES
    with pytest.raises(ValueError, match="not registered"):
        unregister_trajectory("short-hover")
