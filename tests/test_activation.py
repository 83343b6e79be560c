"""Activation dynamics (Eq. 2.1–2.3), its exact held-excitation solution and its inverse."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from muscles import activation as act

TR, TF = 0.015, 0.05
finite = dict(allow_nan=False, allow_infinity=False)


def test_step_up_to_full_excitation_rises_with_tau_rise():
    t = np.linspace(0.0, 0.1, 11)
    a = act.integrate_activation(t, np.ones_like(t), 0.0, TR, TF)
    np.testing.assert_allclose(a, 1.0 - np.exp(-t / TR), rtol=0, atol=1e-15)


def test_step_down_to_zero_excitation_falls_with_tau_fall():
    t = np.linspace(0.0, 0.2, 11)
    a = act.integrate_activation(t, np.zeros_like(t), 1.0, TR, TF)
    np.testing.assert_allclose(a, np.exp(-t / TF), rtol=0, atol=1e-15)


def test_step_to_intermediate_excitation_has_rate_c1_u_plus_c2():
    u, t = 0.4, np.linspace(0.0, 0.1, 11)
    k = (1 / TR - 1 / TF) * u + 1 / TF
    a = act.integrate_activation(t, np.full_like(t, u), 0.1, TR, TF)
    np.testing.assert_allclose(a, u + (0.1 - u) * np.exp(-k * t), rtol=0, atol=1e-15)


def test_held_excitation_solution_matches_an_ode_solver():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 0.3, 31)
    u = rng.uniform(0, 1, size=len(t))
    a = act.integrate_activation(t, u, 0.2, TR, TF)
    x = 0.2
    for i in range(len(t) - 1):
        sol = solve_ivp(lambda _, y: act.activation_derivative(y, u[i], TR, TF), (t[i], t[i + 1]), [x],
                        method="DOP853", rtol=1e-12, atol=1e-14)
        x = sol.y[0, -1]
        assert a[i + 1] == pytest.approx(x, abs=1e-11)


def test_integration_broadcasts_over_muscles():
    t = np.linspace(0, 0.05, 6)
    u = np.tile([0.0, 0.5, 1.0], (6, 1))
    a = act.integrate_activation(t, u, np.array([1.0, 0.5, 0.0]), TR, TF)
    assert a.shape == (6, 3)
    np.testing.assert_allclose(a[:, 1], 0.5, atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 1.0, **finite), st.floats(-1.0, 2.0, **finite))
def test_derivative_points_towards_the_excitation(a, u):
    # for a in [0, 1], also when u leaves [0, 1] (Raasch's form is stable there)
    d = act.activation_derivative(a, u, TR, TF)
    assert np.sign(d) == np.sign(u - a) or abs(u - a) < 1e-300


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 1.0, **finite), st.floats(-1.0, 2.0, **finite), st.floats(1e-4, 1.0, **finite))
def test_activation_stays_between_start_and_excitation_even_outside_0_1(a0, u, h):
    a1 = act.activation_step(a0, u, h, TR, TF)
    assert min(a0, u) - 1e-15 <= a1 <= max(a0, u) + 1e-15


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 1.0, **finite), min_size=2, max_size=8), st.floats(0.0, 1.0, **finite))
def test_excitation_from_activation_inverts_the_forward_map(us, a0):
    t = 0.01 * np.arange(len(us) + 1)
    u = np.array(us + [us[-1]])
    a = act.integrate_activation(t, u, a0, TR, TF)
    back = act.excitation_from_activation(t, a, TR, TF)
    # u is recoverable where the step moves a (condition number ~ 1/(1 − e^{-k h}) < 6)
    np.testing.assert_allclose(back, u[:-1], atol=1e-9)


def test_a_bounds_are_the_responses_to_u_0_and_u_1():
    a_prev, dt = np.array([0.0, 0.3, 1.0]), 0.01
    lo, hi = act.activation_bounds(a_prev, dt, TR, TF)
    np.testing.assert_allclose(lo, act.activation_step(a_prev, 0.0, dt, TR, TF), atol=1e-16)
    np.testing.assert_allclose(hi, act.activation_step(a_prev, 1.0, dt, TR, TF), atol=1e-16)
    assert lo[1] == pytest.approx(0.3 * math.exp(-dt / TF), rel=1e-15)
    assert hi[1] == pytest.approx(1 - 0.7 * math.exp(-dt / TR), rel=1e-15)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 1.0, **finite), st.floats(0.0, 1.0, **finite), st.floats(1e-4, 0.1, **finite))
def test_every_physiological_excitation_lands_within_the_bounds(a_prev, u, dt):
    lo, hi = act.activation_bounds(a_prev, dt, TR, TF)
    a1 = act.activation_step(a_prev, u, dt, TR, TF)
    assert lo - 1e-15 <= a1 <= hi + 1e-15


def test_bad_time_constants_are_refused():
    with pytest.raises(ValueError, match="tau_rise"):
        act.activation_derivative(0.5, 0.5, 0.0, TF)


def test_the_unchecked_step_gives_the_numbers_of_the_checked_one():
    a, u = np.array([0.0, 0.3, 0.9, 1.0]), np.array([1.0, 0.2, 0.95, -0.5])
    np.testing.assert_array_equal(act.activation_step(a, u, 0.01, TR, TF, check=False),
                                  act.activation_step(a, u, 0.01, TR, TF))


def test_bad_arguments_name_the_argument():
    with pytest.raises(ValueError, match=r"activation_step: h must be >= 0 \[s\] \(got -0.01\)"):
        act.activation_step(0.5, 1.0, -0.01, TR, TF)
    with pytest.raises(ValueError, match=r"activation_bounds: a_prev must lie in \[0, 1\] \[-\] \(got 1.2 at index 1"):
        act.activation_bounds([0.5, 1.2], 0.01, TR, TF)
    with pytest.raises(ValueError, match=r"integrate_activation: t must be strictly increasing \(got 0.01 at index"):
        act.integrate_activation([0.0, 0.01, 0.01], np.ones(3), 0.0, TR, TF)
