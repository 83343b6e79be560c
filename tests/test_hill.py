"""Hill-type contraction dynamics (Eq. 2.4–2.11): closed forms, continuity, bounds."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muscles import hill
from muscles.arguments import ArgumentError
from muscles.parameters import SPECIFIC_TENSION, MuscleParameters

F0, L0, LD0 = 300.0, 0.12, 1.2
finite = dict(allow_nan=False, allow_infinity=False)


def test_force_length_peaks_at_F0_at_095_L0():
    assert hill.force_length(0.95 * L0, L0, F0) == pytest.approx(F0, rel=1e-15)
    L = np.linspace(0.5 * L0, 1.5 * L0, 200001)
    assert L[np.argmax(hill.force_length(L, L0, F0))] == pytest.approx(0.95 * L0, abs=1e-5 * L0)


def test_force_length_at_L0_matches_closed_form():
    x = 2.25 * 0.05
    assert hill.force_length(L0, L0, F0) == pytest.approx(F0 * math.exp(-x ** 4 - x ** 2 / 4), rel=1e-14)
    assert hill.force_length(L0, L0, F0) / F0 == pytest.approx(0.9967, abs=5e-5)


def test_force_velocity_is_F0_when_isometric_and_zero_at_max_shortening():
    assert hill.force_velocity(0.0, LD0, F0) == pytest.approx(F0, rel=1e-15)
    assert hill.force_velocity(-LD0, LD0, F0) == pytest.approx(0.0, abs=1e-12)
    assert hill.force_velocity(-1.5 * LD0, LD0, F0) == 0.0


def test_force_velocity_is_continuous_at_the_eccentric_knee():
    knee = 0.2 * LD0
    below, above = hill.force_velocity([knee * (1 - 1e-12), knee * (1 + 1e-12)], LD0, F0)
    assert below == pytest.approx(above, abs=1e-9)
    assert above == pytest.approx(F0 * (1 + (math.pi / 4) / math.atan(5)), rel=1e-14)
    assert hill.ECCENTRIC_PLATEAU == pytest.approx(1.572, abs=5e-4)   # MODEL.md: ≈ 1.572


def test_passive_force_is_continuous_at_L0_and_at_the_plateau():
    assert hill.passive_force(L0 * (1 - 1e-12), L0, F0) == 0.0
    assert hill.passive_force(L0 * (1 + 1e-6), L0, F0) == pytest.approx(8 * F0 * 1e-18, rel=1e-5)
    knee = hill.PASSIVE_KNEE * L0
    below, above = hill.passive_force([knee * (1 - 1e-13), knee * (1 + 1e-13)], L0, F0)
    assert below == pytest.approx(above, abs=1e-9 * F0)
    assert above == 2 * F0


def test_passive_knee_is_the_printed_163_L0_to_rounding():
    assert hill.PASSIVE_KNEE == pytest.approx(1.63, abs=5e-4)
    printed = 8 * F0 * 0.63 ** 3               # Eq. 2.11's cubic at its printed end, 1.63·L0
    assert abs(printed - hill.passive_force(1.63 * L0, L0, F0)) < 4e-4 * F0


def test_fiber_force_adds_passive_and_scaled_active_parts():
    L, Ld, a, rc = 1.1 * L0, -0.1 * LD0, 0.6, 0.8
    expected = (8 * F0 * 0.1 ** 3
                + a * rc * hill.force_length(L, L0, F0) * hill.force_velocity(Ld, LD0, F0) / F0)
    assert hill.fiber_force(a, L, Ld, L0, LD0, F0, rc) == pytest.approx(expected, rel=1e-14)


def test_geometry_with_pennation_60_degrees():
    alpha = math.pi / 3
    assert hill.fiber_length(0.30, 0.10, alpha) == pytest.approx(0.40, rel=1e-14)
    assert hill.fiber_velocity(-0.5, alpha) == pytest.approx(-1.0, rel=1e-14)
    assert hill.path_force(100.0, alpha) == pytest.approx(50.0, rel=1e-14)


def test_functions_broadcast_over_frames_and_muscles():
    L0s, F0s, LD0s = np.array([0.1, 0.2, 0.3]), np.array([100.0, 200.0, 300.0]), np.array([1.0, 2.0, 3.0])
    L = np.outer(np.linspace(0.8, 1.2, 5), L0s)            # (frames, muscles)
    out = hill.fiber_force(0.5, L, 0.0 * L, L0s, LD0s, F0s)
    assert out.shape == (5, 3)
    assert out[2, 1] == pytest.approx(hill.fiber_force(0.5, L[2, 1], 0.0, 0.2, 2.0, 200.0), rel=1e-15)


def test_the_unchecked_muscle_arrays_give_the_numbers_of_the_checked_functions():
    ps = [MuscleParameters("a", 100.0, 0.1, 0.2), MuscleParameters("b", 300.0, 0.05, 0.1, pennation=0.2)]
    arr = hill.muscle_arrays(ps)
    Lp, rate = np.array([[0.31, 0.16], [0.29, 0.15]]), np.array([[0.3, -0.2], [-0.1, 0.05]])
    L, Ld = arr.fiber_length(Lp), arr.fiber_velocity(rate)
    np.testing.assert_array_equal(L, hill.fiber_length(Lp, arr.tendon_length, arr.pennation))
    np.testing.assert_array_equal(Ld, hill.fiber_velocity(rate, arr.pennation))
    np.testing.assert_array_equal(arr.fhat_ce(L, Ld), hill.fhat_ce(L, Ld, arr.L0, arr.Ldot0, arr.F0))
    np.testing.assert_array_equal(arr.passive_force(L), hill.passive_force(L, arr.L0, arr.F0))


def test_muscle_arrays_refuse_a_parameter_array_of_the_wrong_size():
    arr = hill.muscle_arrays([MuscleParameters("a", 100.0, 0.1, 0.2)])
    with pytest.raises(ArgumentError, match=r"MuscleArrays: F0 must have one entry per muscle, shape \(1,\)"):
        hill.MuscleArrays(arr.names, np.array([100.0, 200.0]), arr.L0, arr.Ldot0, arr.tendon_length, arr.pennation,
                          arr.a_min, arr.a_max, arr.pcsa)


def test_muscle_arrays_stack_parameters():
    ps = [MuscleParameters("a", 100.0, 0.1, 0.2), MuscleParameters("b", 300.0, 0.05, 0.1, pennation=0.2)]
    arr = hill.muscle_arrays(ps)
    assert arr.names == ("a", "b")
    np.testing.assert_allclose(arr.Ldot0, [1.0, 0.5])
    np.testing.assert_allclose(arr.pcsa, np.array([100.0, 300.0]) / SPECIFIC_TENSION)
    np.testing.assert_allclose(arr.fiber_length([0.3, 0.2]), [0.1, 0.1 / math.cos(0.2)])


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 3.0, **finite))
def test_force_length_lies_in_0_F0(r):
    f = hill.force_length(r * L0, L0, F0)
    assert 0.0 <= f <= F0


@settings(max_examples=200, deadline=None)
@given(st.floats(-3.0, 3.0, **finite), st.floats(0.0, 1.0, **finite))
def test_force_velocity_is_monotone_and_bounded(v, dv):
    f1, f2 = hill.force_velocity(np.array([v, v + dv]) * LD0, LD0, F0)
    assert 0.0 <= f1 <= f2 + 1e-12 <= hill.ECCENTRIC_PLATEAU * F0 + 2e-12


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 3.0, **finite), st.floats(0.0, 1.0, **finite))
def test_passive_force_is_monotone_and_bounded(r, dr):
    f1, f2 = hill.passive_force(np.array([r, r + dr]) * L0, L0, F0)
    assert 0.0 <= f1 <= f2 <= 2 * F0


@settings(max_examples=100, deadline=None)
@given(st.floats(0.4, 1.8, **finite), st.floats(-0.5, 0.5, **finite))
def test_fhat_ce_is_continuous(r, v):
    h = 1e-9
    f = hill.fhat_ce(np.array([r, r + h]) * L0, np.array([v, v + h]) * LD0, L0, LD0, F0)
    # Lipschitz bound: |dF_L/dL|·L0 < 2.5·F0, |dF_V/dLdot|·Ldot0 < 5/atan(5)·F0
    assert abs(f[1] - f[0]) <= (2.5 + 1.6 * 5 / math.atan(5)) * F0 * h + 1e-9
