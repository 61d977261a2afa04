"""The 4-DOF model of eqs. (1)-(8): numpy and CasADi agree, energy is conserved, and the
disturbance helpers invert each other."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_gym.dynamics import (
    casadi_dynamics,
    measured_delta,
    rk4,
    state_derivative,
)
from auv_gym.params import PARAMETER_SETS, TABLE_I, get_params

finite = st.floats(-2.0, 2.0, allow_nan=False)
vec = st.lists(finite, min_size=4, max_size=4)


@settings(max_examples=50, deadline=None)
@given(st.lists(finite, min_size=8, max_size=8), vec, vec)
def test_casadi_matches_numpy(x, u, delta):
    x, u, delta = np.array(x), 20 * np.array(u), 5 * np.array(delta)
    exact = casadi_dynamics(TABLE_I, abs_eps=0.0)
    np.testing.assert_allclose(
        np.array(exact(x, u, delta)).ravel(),
        state_derivative(x, u, delta, TABLE_I),
        rtol=1e-12,
        atol=1e-12,
    )


@settings(max_examples=50, deadline=None)
@given(st.lists(finite, min_size=8, max_size=8))
def test_coriolis_terms_do_no_work(x):
    """With no thrust, damping or net buoyancy, d/dt 0.5 nu^T M nu = 0 (Fossen's passivity)."""
    p = TABLE_I.replace(
        X_u=0.0,
        Y_v=0.0,
        Z_w=0.0,
        N_r=0.0,
        X_uc=0.0,
        Y_vc=0.0,
        Z_wc=0.0,
        N_rc=0.0,
        V_sub=TABLE_I.m / TABLE_I.rho,
    )
    x = np.array(x)
    nu = x[[3, 4, 5, 7]]
    nu_dot = state_derivative(x, np.zeros(4), None, p)[[3, 4, 5, 7]]
    assert abs(np.sum(p.mass_4dof * nu * nu_dot)) < 1e-12


def test_smoothed_abs_is_close_to_exact_away_from_zero():
    smooth = casadi_dynamics(TABLE_I)
    x = np.array([0, 0, 0, 0.5, -0.4, 0.3, 0.2, 0.6])
    u = np.array([10.0, -5.0, 2.0, 1.0])
    np.testing.assert_allclose(
        np.array(smooth(x, u, np.zeros(4))).ravel(),
        state_derivative(x, u, None, TABLE_I),
        rtol=1e-3,
        atol=1e-4,
    )


def test_rk4_is_fourth_order_on_linear_decay():
    """x' = -x: one RK4 step gives the Taylor polynomial of exp(-h) to 4th order."""
    h = 0.1
    out = rk4(lambda x, _u, _d: -x, np.array([1.0]), None, None, h)
    assert out[0] == pytest.approx(1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24, abs=1e-15)


def test_measured_delta_recovers_the_disturbance():
    x = np.array([1.0, -0.5, 0.3, 0.2, -0.1, 0.05, 0.7, 0.3])
    u = np.array([5.0, 3.0, -2.0, 0.4])
    delta = np.array([6.0, -3.0, 1.0, 0.2])
    nu_dot = state_derivative(x, u, delta, TABLE_I)[[3, 4, 5, 7]]
    np.testing.assert_allclose(measured_delta(x, nu_dot, u, TABLE_I), delta, atol=1e-12)


def test_table_i_preset_uses_authors_unrounded_values():
    p = TABLE_I
    assert p.buoyancy == pytest.approx(1026 * 0.0115 * 9.82)  # 115.87 N
    assert p.buoyancy == pytest.approx(115.87, abs=0.01)
    assert p.weight - p.buoyancy == pytest.approx(-3.92, abs=0.01)
    assert (p.Izz, p.X_uc, p.Z_wc) == (0.245, -34.96, -74.23)
    np.testing.assert_allclose(p.mass_4dof, [14.0, 29.9, 24.7, 0.525])


def test_parameter_registry_and_validation():
    assert get_params("von_benzon_2022").m == 13.5
    assert set(PARAMETER_SETS) == {"table_i", "von_benzon_2022"}
    with pytest.raises(ValueError, match="table_i"):
        get_params("heavy")
    with pytest.raises(ValueError, match="X_udot"):
        TABLE_I.replace(X_udot=2.6)
    with pytest.raises(ValueError, match="m must be positive"):
        TABLE_I.replace(m=0.0)
