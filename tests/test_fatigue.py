"""Three-compartment fatigue with fiber types (Eq. 2.12–2.17): closed forms, recruitment,
conservation, and the exact step against an ODE solver, forward Euler and TL sampling."""

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from muscles import fatigue as fat
from muscles.parameters import FiberType, MuscleParameters

TABLE_4_1 = (FiberType("S", 0.50, 0.01, 0.002, 10, 10), FiberType("FR", 0.25, 0.05, 0.01, 10, 10),
             FiberType("FF", 0.25, 0.10, 0.02, 10, 10))


def muscle(types=TABLE_4_1, name="m"):
    return MuscleParameters(name, 300.0, 0.1, 0.0, fiber_types=types)


def one_type(F, R, LD=10.0, LR=10.0):
    return fat.fiber_arrays([muscle((FiberType("all", 1.0, F, R, LD, LR),))])


ARRAYS = fat.fiber_arrays([muscle()])


def state_of(MA, MR, MF):
    return fat.FatigueState(np.atleast_2d(np.array(MA, float)), np.atleast_2d(np.array(MR, float)),
                            np.atleast_2d(np.array(MF, float)))


def as_vector(s):
    return np.concatenate([s.MA[0], s.MR[0], s.MF[0]])


def reference(s, tl, T, arrays=ARRAYS, ceiling="share", r=1.0):
    """The same ODE by an adaptive high-order solver (tight tolerances, small steps over kinks)."""
    K = arrays.n_types

    def rhs(_, x):
        d = fat.fatigue_rates(state_of(x[:K], x[K:2 * K], x[2 * K:]), tl, arrays, ceiling, r)
        return as_vector(d)

    return solve_ivp(rhs, (0, T), as_vector(s), method="DOP853", rtol=1e-13, atol=1e-15,
                     max_step=0.02).y[:, -1]


TIRED = ([0.1, 0.0, 0.0], [0.32, 0.25, 0.25], [0.08, 0.0, 0.0])   # S already tired


@functools.cache
def high_phase_reference(ceiling):
    return reference(state_of(*TIRED), 0.45, 25.0, ceiling=ceiling)


def run(s, tl, dt, n, arrays=ARRAYS, ceiling="share", step=fat.advance):
    for _ in range(n):
        s = step(s, tl, dt, arrays, ceiling)
    return s


# -- building blocks ----------------------------------------------------------

def test_fresh_muscle_rests_with_full_capacity():
    s = fat.fresh_state(ARRAYS)
    np.testing.assert_array_equal(s.MR, [[0.5, 0.25, 0.25]])
    assert fat.residual_capacity(s)[0] == 1.0


def test_muscle_without_fiber_types_keeps_rc_one():
    arrays = fat.fiber_arrays([muscle(), MuscleParameters("plain", 100.0, 0.1, 0.0)])
    assert arrays.fatigable.tolist() == [True, False]
    s = fat.advance(fat.fresh_state(arrays), [0.9, 0.9], 30.0, arrays)
    rc = fat.residual_capacity(s)
    assert rc[0] < 1.0 and rc[1] == 1.0


def test_recruitment_with_share_ceiling_fills_types_up_to_their_shares():
    s = state_of([0.0, 0.0, 0.0], [0.3, 0.25, 0.25], [0.2, 0.0, 0.0])   # S partly fatigued
    np.testing.assert_allclose(fat.type_target_loads(0.6, s, ARRAYS, "share"), [[0.5, 0.1, 0.0]])
    np.testing.assert_allclose(fat.type_target_loads(0.4, s, ARRAYS, "share"), [[0.4, 0.0, 0.0]])


def test_recruitment_with_capacity_ceiling_passes_load_on_from_fatigued_types():
    s = state_of([0.0, 0.0, 0.0], [0.3, 0.25, 0.25], [0.2, 0.0, 0.0])
    np.testing.assert_allclose(fat.type_target_loads(0.6, s, ARRAYS, "capacity"), [[0.3, 0.25, 0.05]])
    s = state_of([0.0, 0.0, 0.0], [0.3, 0.1, 0.1], [0.2, 0.15, 0.15])   # RC = 0.5 < TL
    np.testing.assert_allclose(fat.type_target_loads(0.7, s, ARRAYS, "capacity"), [[0.3, 0.1, 0.3]])


def test_target_load_is_clipped_to_0_1():
    s = fat.fresh_state(ARRAYS)
    np.testing.assert_allclose(fat.type_target_loads(1.7, s, ARRAYS), [[0.5, 0.25, 0.25]])
    np.testing.assert_allclose(fat.type_target_loads(-0.2, s, ARRAYS), [[0.0, 0.0, 0.0]])


def test_controller_branches_of_eq_2_17():
    arrays = one_type(0.01, 0.002, LD=7.0, LR=3.0)
    s = state_of([0.3], [0.5], [0.2])
    assert fat.controller(np.array([[0.1]]), s, arrays)[0, 0] == pytest.approx(3.0 * (0.1 - 0.3))
    assert fat.controller(np.array([[0.6]]), s, arrays)[0, 0] == pytest.approx(7.0 * (0.6 - 0.3))
    assert fat.controller(np.array([[0.9]]), s, arrays)[0, 0] == pytest.approx(7.0 * 0.5)


def test_controller_is_continuous_across_regimes():
    for edge in (0.3, 0.8):
        c = fat.controller(np.array([[edge - 1e-12, edge + 1e-12]]).T.reshape(2, 1),
                           fat.FatigueState(np.full((2, 1), 0.3), np.full((2, 1), 0.5), np.full((2, 1), 0.2)),
                           fat.fiber_arrays([muscle((FiberType("all", 1.0, 0.01, 0.002, 10, 7),))] * 2))
        assert abs(c[0, 0] - c[1, 0]) < 1e-10


# -- closed forms ---------------------------------------------------------------

def test_development_without_fatigue_is_a_first_order_rise():
    arrays = one_type(F=0.0, R=0.0, LD=10.0)
    t = np.array([0.05, 0.3, 2.0])
    for tt in t:
        s = fat.advance(fat.fresh_state(arrays), 0.4, tt, arrays)
        assert s.MA[0, 0] == pytest.approx(0.4 * (1 - math.exp(-10 * tt)), abs=3e-15)
        assert s.MF[0, 0] <= 3e-15


def test_relaxation_to_zero_load_decays_with_LR_plus_F():
    arrays = one_type(F=0.02, R=0.0, LR=4.0)
    s = fat.advance(state_of([0.5], [0.5], [0.0]), 0.0, 0.7, arrays)
    assert s.MA[0, 0] == pytest.approx(0.5 * math.exp(-(4.0 + 0.02) * 0.7), rel=1e-13)


def test_rest_recovery_multiplies_R_only_at_zero_target_load():
    arrays = one_type(F=0.01, R=0.002)
    start = state_of([0.0], [0.6], [0.4])
    s = fat.advance(start, 0.0, 20.0, arrays, rest_recovery=15.0)
    assert s.MF[0, 0] == pytest.approx(0.4 * math.exp(-15 * 0.002 * 20.0), rel=1e-13)
    working = fat.advance(start, 0.1, 20.0, arrays, rest_recovery=15.0)
    plain = fat.advance(start, 0.1, 20.0, arrays, rest_recovery=1.0)
    np.testing.assert_array_equal(working.MF, plain.MF)


def test_saturated_muscle_fails_once_its_capacity_falls_below_the_target():
    arrays = one_type(F=0.05, R=0.0)
    s = run(fat.fresh_state(arrays), 0.9, 1.0, 30, arrays)
    rc = fat.residual_capacity(s)[0]
    assert rc < 0.9 and rc - 1e-3 < s.MA[0, 0] <= rc + 1e-15   # all available units work


# -- exactness ---------------------------------------------------------------

@pytest.mark.parametrize("ceiling", fat.CEILINGS)
@pytest.mark.parametrize("dt", [0.01, 1.0, 25.0])
def test_exact_step_matches_an_ode_solver_over_a_high_phase(ceiling, dt):
    ref = high_phase_reference(ceiling)
    got = as_vector(run(state_of(*TIRED), 0.45, dt, int(round(25.0 / dt)), ceiling=ceiling))
    np.testing.assert_allclose(got, ref, rtol=0, atol=2e-12)


@pytest.mark.parametrize("ceiling", fat.CEILINGS)
def test_one_long_step_equals_many_short_steps_to_machine_precision(ceiling):
    start = fat.fresh_state(ARRAYS)
    long = as_vector(fat.advance(start, 0.6, 40.0, ARRAYS, ceiling))
    short = as_vector(run(start, 0.6, 0.5, 80, ceiling=ceiling))
    np.testing.assert_allclose(long, short, rtol=0, atol=1e-12)


def test_forward_euler_is_first_order_and_the_exact_step_is_not_a_scheme():
    arrays = one_type(F=0.01, R=0.002)
    start, T = fat.fresh_state(arrays), 10.0
    exact = as_vector(fat.advance(start, 0.4, T, arrays))
    errors = []
    for dt in (0.01, 0.02, 0.04):
        errors.append(np.abs(as_vector(run(start, 0.4, dt, int(round(T / dt)), arrays,
                                             step=fat.advance_euler)) - exact).max())
    orders = np.log2(np.array(errors[1:]) / np.array(errors[:-1]))
    np.testing.assert_allclose(orders, 1.0, atol=0.1)
    assert errors[0] > 1e-8
    exact_steps = as_vector(run(start, 0.4, 0.04, 250, arrays))
    assert np.abs(exact_steps - exact).max() < 5e-14


def test_sampling_a_smooth_target_load_is_first_order_at_step_start_second_at_midpoint():
    arrays = one_type(F=0.05, R=0.01)
    T = 10.0

    def tl(t):
        return 0.3 + 0.2 * np.sin(2 * np.pi * t / 5.0)

    def rhs(t, x):
        d = fat.fatigue_rates(state_of(x[:1], x[1:2], x[2:]), tl(t), arrays)
        return as_vector(d)

    ref = solve_ivp(rhs, (0, T), [0.0, 1.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14,
                    max_step=0.005).y[:, -1]
    err = {"start": [], "mid": []}
    for dt in (0.05, 0.1, 0.2):
        for where, shift in (("start", 0.0), ("mid", 0.5)):
            s = fat.fresh_state(arrays)
            for i in range(int(round(T / dt))):
                s = fat.advance(s, tl((i + shift) * dt), dt, arrays)
            err[where].append(np.abs(as_vector(s) - ref).max())
    order = {k: np.log2(v[2] / v[1]) for k, v in err.items()}
    assert order["start"] == pytest.approx(1.0, abs=0.2)
    assert order["mid"] == pytest.approx(2.0, abs=0.3)


# -- invariants under random histories --------------------------------------------

history = st.lists(st.tuples(st.floats(0.0, 1.0), st.floats(0.001, 40.0)), min_size=1, max_size=12)


@settings(max_examples=60, deadline=None)
@given(history, st.sampled_from(fat.CEILINGS), st.floats(1.0, 30.0))
def test_compartments_stay_non_negative_and_sum_to_the_shares(steps, ceiling, r):
    s = fat.fresh_state(ARRAYS)
    for tl, dt in steps:
        s = fat.advance(s, tl, dt, ARRAYS, ceiling, rest_recovery=r)
        assert min(s.MA.min(), s.MR.min(), s.MF.min()) >= 0.0
        np.testing.assert_allclose(s.MA + s.MR + s.MF, ARRAYS.share, rtol=0, atol=1e-12)
        assert 0.0 <= fat.residual_capacity(s)[0] <= 1.0 + 1e-12


@settings(max_examples=15, deadline=None)
@given(history, st.sampled_from(fat.CEILINGS))
def test_several_muscles_advance_as_each_alone(steps, ceiling):
    two = fat.fiber_arrays([muscle(), muscle((FiberType("S", 1.0, 0.01, 0.002, 10, 10),))])
    both = fat.fresh_state(two)
    alone = fat.fresh_state(ARRAYS)
    for tl, dt in steps:
        both = fat.advance(both, [tl, 0.5 * tl], dt, two, ceiling)
        alone = fat.advance(alone, tl, dt, ARRAYS, ceiling)
    np.testing.assert_array_equal(both.MA[0], alone.MA[0])


def test_bad_arguments_are_refused():
    s = fat.fresh_state(ARRAYS)
    with pytest.raises(ValueError, match="ceiling"):
        fat.advance(s, 0.5, 0.1, ARRAYS, "maximum")
    with pytest.raises(ValueError, match="dt"):
        fat.advance(s, 0.5, -0.1, ARRAYS)
    with pytest.raises(ValueError, match="rest_recovery"):
        fat.advance(s, 0.0, 0.1, ARRAYS, rest_recovery=-1.0)


def test_the_unchecked_step_gives_the_state_of_the_checked_one():
    s = state_of(*TIRED)
    for ceiling in fat.CEILINGS:
        checked, unchecked = fat.advance(s, 0.45, 0.7, ARRAYS, ceiling), fat.advance(s, 0.45, 0.7, ARRAYS, ceiling,
                                                                                     check=False)
        for name in ("MA", "MR", "MF"):
            np.testing.assert_array_equal(getattr(checked, name), getattr(unchecked, name))
    np.testing.assert_array_equal(fat.residual_capacity(s), fat.residual_capacity(s, check=False))


def test_compartments_within_the_sum_tolerance_of_the_shares_are_accepted_and_beyond_refused():
    MA, MR, MF = (np.array(x) for x in TIRED)
    near = state_of(MA, MR, MF + 0.1 * fat.SUM_TOLERANCE)
    fat.advance(near, 0.4, 0.1, ARRAYS)
    off = state_of(MA, MR, MF + 10 * fat.SUM_TOLERANCE)
    with pytest.raises(ValueError, match=r"advance: state compartments MA \+ MR \+ MF of muscle 0, fiber type 0"):
        fat.advance(off, 0.4, 0.1, ARRAYS)


# -- the exact step on regime boundaries ---------------------------------------------

def test_saturated_step_whose_rc_rises_above_the_target_and_back_is_exact():
    # RC starts just below TL and rising (R·MF > F·MA), peaks ~4e-5 above TL within 0.1 s as
    # the resting units are recruited, then falls below TL again before the step ends:
    # both ends look saturated, but the middle of the step develops.
    arrays, tl, dt = one_type(F=0.01, R=0.002), 0.3 + 1e-6, 1.0
    got = as_vector(fat.advance(state_of([0.0], [0.3], [0.7]), tl, dt, arrays))
    ref = reference(state_of([0.0], [0.3], [0.7]), tl, dt, arrays)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13)


def test_step_from_the_saturation_boundary_that_develops_then_saturates_again_is_exact():
    # TL = MA + MR with RC rising: the step starts developing, RC peaks ~3e-6 above TL within
    # 0.1 s and falls back below it, all inside the solver's first probe interval.
    arrays, MA, MR, dt = one_type(F=0.15, R=0.01, LD=2.0, LR=2.5), 0.02, 0.4, 0.4
    start = state_of([MA], [MR], [1.0 - MA - MR])
    got = as_vector(fat.advance(start, MA + MR, dt, arrays))
    K = 1

    def rhs(_, x):
        return as_vector(fat.fatigue_rates(state_of(x[:K], x[K:2 * K], x[2 * K:]), MA + MR, arrays))

    ref = solve_ivp(rhs, (0, dt), as_vector(start), method="DOP853", rtol=1e-13, atol=1e-15,
                    max_step=dt / 400).y[:, -1]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-11)
