"""Thruster-derived wrench bounds against hand-computed values for the Heavy layout."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auv_gym.thrusters import ALLOCATION, allocate, wrench_limits

FWD, REV = 51.5, 40.2  # T200 at 16 V, N


def test_per_axis_limits_match_geometry():
    low, high = wrench_limits(symmetric=False)
    s = math.sqrt(0.5)
    # Surge/sway: two thrusters push at full forward thrust, two pull in reverse, at 45 deg.
    assert high[0] == pytest.approx(2 * (FWD + REV) * s)
    assert high[1] == pytest.approx(2 * (FWD + REV) * s)
    # Heave: two vertical thrusters point up, two down.
    assert high[2] == pytest.approx(2 * (FWD + REV))
    # Yaw: lever arm of a 45-degree thruster at (0.156, 0.111): (0.156 + 0.111) / sqrt(2).
    assert high[3] == pytest.approx(2 * (FWD + REV) * (0.156 + 0.111) * s)
    np.testing.assert_allclose(low, -high)


def test_allocation_reproduces_wrench_within_limits():
    wrench = np.array([30.0, -20.0, 40.0, 0.0, 0.0, 5.0])
    thrusts = allocate(wrench)
    np.testing.assert_allclose(ALLOCATION @ thrusts, wrench, atol=1e-9)
    assert np.all(thrusts <= FWD) and np.all(thrusts >= -REV)
