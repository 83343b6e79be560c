"""The elastic tendon of OpenSim's Thelen2003Muscle (muscles/elastic_tendon.py): its curve and energy, the fiber
equilibrium, the fiber velocity, and OpenSim 4.6 itself on arm26."""

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from muscles import elastic_tendon as et
from muscles import thelen2003 as th
from muscles.arguments import ArgumentError
from muscles.parameters import MuscleParameters
from tests.conftest import ROBOTS

ARM26_CURVES = th.Thelen2003Parameters(FmaxTendonStrain=0.033, FmaxMuscleStrain=0.6, KshapeActive=0.5,
                                       KshapePassive=4.0, Af=0.3, Flen=1.8, activation_time_constant=0.01,
                                       deactivation_time_constant=0.04)
"""The curve parameters every Thelen2003Muscle of robots/arm26/arm26.osim gives."""

ARM26 = [MuscleParameters("TRIlong", 798.52, 0.134, 0.143, 0.20943951, Ldot0=1.34),
         MuscleParameters("TRIlat", 624.3, 0.1138, 0.098, 0.15707963, Ldot0=1.138),
         MuscleParameters("TRImed", 624.3, 0.1138, 0.0908, 0.15707963, Ldot0=1.138),
         MuscleParameters("BIClong", 624.3, 0.1157, 0.2723, 0.0, Ldot0=1.157),
         MuscleParameters("BICshort", 435.56, 0.1321, 0.1923, 0.0, Ldot0=1.321),
         MuscleParameters("BRA", 987.26, 0.0858, 0.0535, 0.0, Ldot0=0.858)]
"""arm26's six muscles (F0 [N], L0 [m], l_Ts [m], α0 [rad], V_max = 10 L0/s)."""

EXTREMES = [MuscleParameters("stiff", 1000.0, 0.1, 0.005, 0.0, Ldot0=1.0),          # tendon 1/20 of the fiber
            MuscleParameters("compliant", 3000.0, 0.04, 0.4, 0.4, Ldot0=0.4),      # tendon 10 fibers, pennated
            MuscleParameters("pennated", 500.0, 0.05, 0.2, 0.5, Ldot0=0.5)]
MUSCLES = th.thelen2003_arrays(ARM26 + EXTREMES, [ARM26_CURVES] * 6 + [th.Thelen2003Parameters()] * 3)
ARM26_MUSCLES = th.thelen2003_arrays(ARM26, [ARM26_CURVES] * 6)


def mtu_grid(muscles, n=60):
    """MTU lengths (n, n_muscles) [m] from a slack tendon with the fiber at 0.3 L0 to a fiber at 1.8 L0 and the
    tendon 8 % stretched: every case from slack tendons to passive fibers beyond their strain at F0."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    low = muscles.tendon_length + 0.3 * muscles.L0 * np.cos(muscles.pennation)
    high = 1.08 * muscles.tendon_length + 1.8 * muscles.L0
    return low + s * (high - low)


# --------------------------------------------------------------------------- the tendon curve

@pytest.mark.parametrize("strain0", [0.033, 0.04, 0.1])
def test_tendon_force_and_stiffness_are_continuous_at_the_toe_strain_to_1e_12(strain0):
    e_toe = float(th.toe_strain(strain0))
    above = math.nextafter(e_toe, math.inf)
    force = th.tendon_force_strain(np.array([e_toe, above]), strain0)
    stiffness = et.tendon_stiffness_strain(np.array([e_toe, above]), strain0)
    assert force[0] == pytest.approx(th.TOE_FORCE, abs=1e-12)          # the toe's end
    assert abs(force[1] - force[0]) < 1e-12                             # the line's start
    assert stiffness[1] == et.linear_stiffness(strain0)                 # the linear branch beyond
    assert abs(stiffness[0] - stiffness[1]) < 1e-12 * stiffness[1]      # the toe's slope at its end


@pytest.mark.parametrize("strain", [-0.01, 0.003, 0.015, 0.0325, 0.05, 0.09])
def test_tendon_stiffness_is_the_derivative_of_the_force(strain):
    h = 1e-7
    difference = (th.tendon_force_strain(strain + h, 0.04) - th.tendon_force_strain(strain - h, 0.04)) / (2 * h)
    assert et.tendon_stiffness_strain(strain, 0.04) == pytest.approx(difference, rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("strain0", [0.033, 0.04])
def test_tendon_energy_is_the_integral_of_the_force_to_1e_10(strain0):
    e_toe = float(th.toe_strain(strain0))
    for strain in (-0.02, 0.0, 0.3 * e_toe, e_toe, strain0, 2.5 * strain0):
        integral, _ = quad(lambda e: float(th.tendon_force_strain(e, strain0)), 0.0, max(strain, 0.0),
                           points=[e_toe] if strain > e_toe else None, epsabs=1e-14, epsrel=1e-13)
        assert abs(et.tendon_energy_strain(strain, strain0) - integral) < 1e-10 * max(integral, 1e-3)


def test_tendon_stores_the_work_done_on_it_and_returns_it_over_a_stretch_release_cycle():
    tendon = et.ThelenTendon(max_isometric_force=624.3, tendon_slack_length=0.2723, FmaxTendonStrain=0.033)
    peak = 1.8 * tendon.FmaxTendonStrain * tendon.tendon_slack_length        # through the toe, well into the line

    def length(t):
        return tendon.tendon_slack_length + peak * np.sin(np.pi * t) ** 2

    def power(t, _):
        return [float(tendon.force(length(t))) * peak * np.pi * np.sin(2 * np.pi * t)]      # F_T · dl_T/dt [W]

    t = np.linspace(0.0, 1.0, 41)
    work = solve_ivp(power, (0.0, 1.0), [0.0], t_eval=t, method="DOP853", rtol=1e-12, atol=1e-13).y[0]
    energy = tendon.energy(length(t))
    assert energy.max() > 5.0                                           # [J]: a real stretch
    assert np.max(np.abs(work - energy)) < 1e-9 * energy.max()          # stored = work done, at every instant
    assert abs(work[-1]) < 1e-9 * energy.max()                          # all of it returned at the end


def test_thelen_tendon_is_in_newtons_metres_and_joules():
    tendon = et.ThelenTendon(max_isometric_force=800.0, tendon_slack_length=0.2)
    assert tendon.FmaxTendonStrain == 0.04                              # OpenSim 4.6's default
    assert tendon.force(0.2 * 1.04) == pytest.approx(800.0, rel=1e-14)
    assert tendon.stiffness(0.2 * 1.04) == pytest.approx(800.0 / 0.2 * float(et.linear_stiffness(0.04)), rel=1e-14)
    assert tendon.energy(0.2 * 1.04) == pytest.approx(800.0 * 0.2 * float(et.tendon_energy_strain(0.04, 0.04)),
                                                      rel=1e-14)
    assert tendon.force(0.19) == 0.0 and tendon.energy(0.19) == 0.0


@pytest.mark.parametrize("field", ["max_isometric_force", "tendon_slack_length", "FmaxTendonStrain"])
def test_a_thelen_tendon_refuses_a_non_positive_parameter_naming_it(field):
    values = {"max_isometric_force": 800.0, "tendon_slack_length": 0.2, "FmaxTendonStrain": 0.04, field: 0.0}
    with pytest.raises(ArgumentError, match=rf"ThelenTendon: {field} must be > 0"):
        et.ThelenTendon(**values)


# --------------------------------------------------------------------------- static equilibrium

@pytest.mark.parametrize("activation", [0.0, 1e-6, 0.01, 0.2, 1.0])
def test_equilibrium_residual_is_below_1e_9_newton_on_a_grid_of_lengths(activation):
    ml = mtu_grid(MUSCLES)
    eq = et.static_equilibrium(MUSCLES, ml, activation)
    assert not eq.at_minimum.any()
    residual = et.equilibrium_residual(MUSCLES, eq.fiber_length, ml, activation)
    assert np.max(np.abs(residual)) < 1e-9
    strain = et.tendon_length(MUSCLES, eq.fiber_length, ml) / MUSCLES.tendon_length - 1.0
    assert strain.max() > MUSCLES.FmaxTendonStrain.max()                # tendons stretched beyond their strain at F0
    assert (strain.min() <= 0.0) == (activation == 0.0)                 # slack where no activation pulls


def test_equilibrium_solves_each_muscle_and_frame_as_a_scalar_brent_search_would():
    ml = mtu_grid(MUSCLES, n=7)
    a = np.linspace(0.01, 1.0, 7)[:, None]
    eq = et.static_equilibrium(MUSCLES, ml, a)
    for i, j in np.ndindex(ml.shape):
        one = th.Thelen2003Arrays(**{k: v[j:j + 1] for k, v in vars(MUSCLES).items()})
        low = float(th.minimum_fiber_length(one.L0, one.pennation, one.maximum_pennation_angle)[0])
        high = float(one.fiber_length(ml[i, j])[0])

        def g(L):
            return float(et.equilibrium_residual(one, L, ml[i, j], a[i, 0])[0])

        if g(high) <= 0.0:
            assert eq.fiber_length[i, j] == high
        else:
            assert eq.fiber_length[i, j] == pytest.approx(brentq(g, low, high, xtol=1e-15, rtol=1e-15), abs=1e-13)


def test_at_a_slack_tendon_the_unactivated_fiber_takes_the_whole_length():
    ml = MUSCLES.tendon_length + 0.8 * MUSCLES.L0 * np.cos(MUSCLES.pennation)   # fibers below L0: no passive force
    eq = et.static_equilibrium(MUSCLES, ml, 0.0)
    assert eq.fiber_length == pytest.approx(MUSCLES.fiber_length(ml), rel=1e-15)
    assert et.tendon_length(MUSCLES, eq.fiber_length, ml) == pytest.approx(MUSCLES.tendon_length, rel=1e-14)


def test_an_activated_fiber_stretches_its_tendon_by_the_force_it_makes():
    ml = MUSCLES.tendon_length + MUSCLES.L0 * np.cos(MUSCLES.pennation)
    rigid = MUSCLES.fiber_length(ml)
    eq = et.static_equilibrium(MUSCLES, ml, 1.0)
    assert np.all(eq.fiber_length < rigid)                              # the tendon took some of the length
    force = MUSCLES.F0 * th.tendon_force_strain(et.tendon_length(MUSCLES, eq.fiber_length, ml)
                                                / MUSCLES.tendon_length - 1.0, MUSCLES.FmaxTendonStrain)
    assert np.all(force > 0.5 * MUSCLES.F0 * np.cos(MUSCLES.pennation))   # near F0 at a fiber near L0


def test_a_stiff_tendon_leaves_the_fiber_at_its_rigid_tendon_length():
    stiff = th.Thelen2003Arrays(**{**vars(MUSCLES), "FmaxTendonStrain": np.full(9, 1e-9)})
    ml = stiff.tendon_length + np.linspace(0.3, 1.5, 11)[:, None] * stiff.L0 * np.cos(stiff.pennation)
    eq = et.static_equilibrium(stiff, ml, 0.7)        # f_T < 2: the tendons stretch by < 2e-9 l_Ts
    rigid = stiff.fiber_length(ml)
    assert np.max(np.abs(eq.fiber_length - rigid) / stiff.L0) < 1e-7   # ε0·l_Ts·f_T/L0 ≲ 1e-8
    # the residual is at the float resolution of the lengths: one ulp of l_MT times the tendon's stiffness [N/m]
    resolution = np.spacing(ml) * stiff.F0 / stiff.tendon_length * et.linear_stiffness(stiff.FmaxTendonStrain)
    assert np.all(np.abs(et.equilibrium_residual(stiff, eq.fiber_length, ml, 0.7)) <= 4 * resolution)


def test_a_fiber_stronger_than_its_tendon_even_at_its_minimum_length_is_held_there():
    shortest = th.minimum_fiber_length(MUSCLES.L0, MUSCLES.pennation, MUSCLES.maximum_pennation_angle)
    too_short = MUSCLES.tendon_length + 0.5 * shortest * np.cos(MUSCLES.maximum_pennation_angle)
    barely = MUSCLES.tendon_length * (1 + 1e-6) + shortest * np.cos(MUSCLES.maximum_pennation_angle)
    eq = et.static_equilibrium(MUSCLES, np.stack([too_short, barely]), 1.0)
    assert eq.at_minimum.all()
    assert eq.fiber_length == pytest.approx(np.stack([shortest, shortest]), rel=1e-15)
    assert np.all(et.equilibrium_residual(MUSCLES, eq.fiber_length, barely, 1.0) > 0)   # the fiber wins


def test_equilibrium_holds_for_random_muscles_lengths_and_activations():
    rng = np.random.default_rng(11)
    n = 400
    L0 = rng.uniform(0.02, 0.3, n)
    params = [MuscleParameters(f"m{i}", rng.uniform(50, 5000), L0[i], L0[i] * rng.uniform(0.05, 20.0),
                               rng.uniform(0.0, 0.5), Ldot0=10 * L0[i]) for i in range(n)]
    curves = [th.Thelen2003Parameters(FmaxTendonStrain=rng.uniform(0.02, 0.1), KshapeActive=rng.uniform(0.3, 0.6),
                                      KshapePassive=rng.uniform(3, 6)) for _ in range(n)]
    m = th.thelen2003_arrays(params, curves)
    ml = m.tendon_length * rng.uniform(0.9, 1.1, n) + m.L0 * rng.uniform(0.0, 1.8, n)
    a = rng.choice([0.0, 0.01, 0.37, 1.0], n)
    eq = et.static_equilibrium(m, ml, a)
    residual = et.equilibrium_residual(m, eq.fiber_length, ml, a)
    free = ~eq.at_minimum
    assert free.sum() > 0.8 * n and eq.at_minimum.sum() > 0                           # both cases drawn
    assert np.max(np.abs(residual[free])) < 1e-9                                      # [N]
    assert np.all(residual[eq.at_minimum] >= 0.0)                      # held where the fiber out-pulls the tendon


def test_the_initial_equilibrium_of_a_still_mtu_is_the_static_equilibrium():
    ml = mtu_grid(MUSCLES, n=11)
    for a in (0.0, 0.01, 0.5, 1.0):
        still = et.initial_equilibrium(MUSCLES, ml, 0.0, a)
        static = et.static_equilibrium(MUSCLES, ml, a)
        assert np.array_equal(still.fiber_length, static.fiber_length)
        assert np.array_equal(still.at_minimum, static.at_minimum)


def test_the_initial_equilibrium_of_a_moving_mtu_balances_the_tendon_at_the_shared_fiber_velocity():
    m = ARM26_MUSCLES
    ml = mtu_grid(m, n=11)
    rate = np.linspace(-0.4, 0.4, 11)[:, None] * np.ones(6)                                # [m/s]
    eq = et.initial_equilibrium(m, ml, rate, 0.5)
    fv = et.shared_force_velocity(m, eq.fiber_length, ml, rate, 0.5)
    assert np.max(np.abs(et.equilibrium_residual(m, eq.fiber_length, ml, 0.5, fv))) < 1e-9     # [N]
    assert fv[rate > 0].min() > 1.0 and fv[rate < 0].max() < 1.0       # lengthening: eccentric; shortening: concentric


# --------------------------------------------------------------------------- fiber velocity


def lengthening(rate, activation, duration):
    """(dense solution, MTU length of t): arm26's fibers integrated from their static equilibrium at MTU lengths
    l_Ts + L0 cos α0 while the MTUs lengthen at ``rate`` [m/s] at constant activation."""
    m = ARM26_MUSCLES
    start = m.tendon_length + m.L0 * np.cos(m.pennation)

    def mtu(t):
        return start + rate * np.asarray(t)[..., None]

    L0 = et.static_equilibrium(m, start, activation).fiber_length
    solution = solve_ivp(lambda t, L: et.fiber_velocity(m, L, mtu(t), activation), (0.0, duration), L0,
                         method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    assert solution.success
    return solution.sol, mtu


def test_a_fiber_in_static_equilibrium_does_not_move():
    m = ARM26_MUSCLES
    ml = mtu_grid(m, n=9)
    for a in (0.01, 0.3, 1.0):
        eq = et.static_equilibrium(m, ml, a)
        # [m/s]: the residual's float noise over a·f_L (small at a = 0.01 on a long fiber) and the curve's slope
        assert np.max(np.abs(et.fiber_velocity(m, eq.fiber_length, ml, a))) < 1e-12


def test_the_fiber_velocity_keeps_tendon_and_fiber_in_equilibrium_along_a_constant_activation_lengthening():
    m, a = ARM26_MUSCLES, 0.5
    L, mtu = lengthening(0.05, a, 0.8)
    t, h = np.linspace(0.05, 0.75, 15), 1e-4
    difference = (L(t + h) - L(t - h)).T / (2 * h)                      # [m/s], central differences of the states
    assert np.max(np.abs(difference - et.fiber_velocity(m, L(t).T, mtu(t), a))) < 1e-7
    # Thelen's force–velocity at the finite-difference velocity (closed form) balances the tendon
    fv = th.force_velocity(difference / m.Ldot0, a, m.Af, m.Flen, m.fv_linear_extrap_threshold)
    assert fv.min() > 1.0                                               # lengthening: eccentric
    assert np.max(np.abs(et.equilibrium_residual(m, L(t).T, mtu(t), a, fv)) / m.F0) < 2e-7


def test_a_slow_lengthening_moves_the_fiber_as_the_static_equilibrium_moves():
    m, a, rate = ARM26_MUSCLES, 0.5, 1e-4
    L, mtu = lengthening(rate, a, 0.8)
    t, h = np.linspace(0.5, 0.7, 5), 1e-3                               # after > 10 fiber-tendon time constants
    static = (et.static_equilibrium(m, mtu(t + h), a).fiber_length
              - et.static_equilibrium(m, mtu(t - h), a).fiber_length) / (2 * h)
    assert np.max(np.abs(et.fiber_velocity(m, L(t).T, mtu(t), a) / static - 1.0)) < 1e-4


def test_the_tendon_velocity_is_the_rate_of_the_tendon_length():
    m, a, rate = ARM26_MUSCLES, 0.5, 0.05
    L, mtu = lengthening(rate, a, 0.5)
    t, h = np.linspace(0.05, 0.45, 9), 1e-5
    difference = (et.tendon_length(m, L(t + h).T, mtu(t + h)) - et.tendon_length(m, L(t - h).T, mtu(t - h))) / (2 * h)
    velocity = et.tendon_velocity(m, L(t).T, et.fiber_velocity(m, L(t).T, mtu(t), a), rate)
    assert np.max(np.abs(velocity - difference)) < 1e-8                 # [m/s]; the velocities reach 1.6e-3


def test_an_overstretched_tendon_lengthens_the_fiber_and_an_unloaded_one_lets_it_shorten():
    m, a = ARM26_MUSCLES, 0.4
    ml = m.tendon_length + m.L0 * np.cos(m.pennation)
    L = et.static_equilibrium(m, ml, a).fiber_length
    assert np.all(et.fiber_velocity(m, L, ml + 1e-3, a) > 0.0)
    assert np.all(et.fiber_velocity(m, L, ml - 1e-3, a) < 0.0)


def test_a_fiber_at_its_minimum_length_does_not_shorten_further_but_may_lengthen():
    m = ARM26_MUSCLES
    shortest = th.minimum_fiber_length(m.L0, m.pennation, m.maximum_pennation_angle)
    slack = m.tendon_length + shortest * np.cos(m.maximum_pennation_angle)
    assert np.all(et.fiber_velocity(m, shortest, slack, 1.0) == 0.0)                   # it would shorten: held
    assert np.all(et.fiber_velocity(m, shortest, slack + 0.1 * m.tendon_length, 0.01) > 0.0)


def test_activation_below_the_minimum_moves_the_fiber_as_the_minimum_activation_does():
    m = ARM26_MUSCLES
    ml = m.tendon_length + m.L0 * np.cos(m.pennation)
    L = et.static_equilibrium(m, ml, 0.2).fiber_length
    assert np.array_equal(et.fiber_velocity(m, L, ml, 0.0), et.fiber_velocity(m, L, ml, m.minimum_activation))


# --------------------------------------------------------------------------- the MuscleAnalysis quantities

def test_muscle_analysis_is_consistent_with_the_equilibrium_and_the_tendon():
    m, a = ARM26_MUSCLES, 0.6
    ml = mtu_grid(m, n=5)
    eq = et.static_equilibrium(m, ml, a)
    out = et.muscle_analysis(m, eq.fiber_length, ml, 0.02, a)
    assert out.fiber_velocity == pytest.approx(np.zeros_like(ml), abs=1e-12)
    assert out.tendon_velocity == pytest.approx(np.full_like(ml, 0.02), abs=1e-12)     # the tendon takes it all
    along = (out.active_fiber_force + out.passive_fiber_force) * np.cos(out.pennation_angle)
    assert np.max(np.abs(along - out.tendon_force)) < 1e-9                               # [N]
    tendons = [et.ThelenTendon(F0, slack, e0) for F0, slack, e0 in zip(m.F0, m.tendon_length, m.FmaxTendonStrain)]
    assert out.tendon_force == pytest.approx(np.stack([t.force(out.tendon_length[:, j])
                                                       for j, t in enumerate(tendons)], axis=1), rel=1e-14)
    assert out.tendon_strain == pytest.approx(out.tendon_length / m.tendon_length - 1.0, rel=1e-14)


def test_the_right_hand_side_pair_is_the_fiber_velocity_and_the_analysed_tendon_force():
    rng = np.random.default_rng(11)
    mtu = mtu_grid(MUSCLES, 40)
    L = et.static_equilibrium(MUSCLES, mtu, 0.4).fiber_length * rng.uniform(0.9, 1.1, mtu.shape)
    L[0, 0] = 0.5 * et.minimum_fiber_length(MUSCLES.L0, MUSCLES.pennation, MUSCLES.maximum_pennation_angle)[0]
    a = rng.uniform(0.0, 1.0, mtu.shape)
    velocity, tendon = et.fiber_velocity_and_tendon_force(MUSCLES, L, mtu, a)
    analysis = et.muscle_analysis(MUSCLES, L, mtu, 0.0, a)
    assert np.array_equal(velocity, et.fiber_velocity(MUSCLES, L, mtu, a))
    assert np.array_equal(tendon, analysis.tendon_force)           # read at L_min below it, as OpenSim reads it


def test_fiber_rates_are_the_right_hand_side_pair_on_every_branch_to_rounding():
    """FiberRates (constants once, one pass) against fiber_velocity_and_tendon_force and activation_derivative, on
    states that reach every branch: slack, toe and linear tendon; f_V below 0, concentric, eccentric and beyond the
    linear-extension threshold; fibers held at L_min; activations below the floor and at 1."""
    rng = np.random.default_rng(12)
    m = MUSCLES
    shortest = et.minimum_fiber_length(m.L0, m.pennation, m.maximum_pennation_angle)
    n = 4000
    L = m.L0 * rng.uniform(0.0, 2.0, (n, len(m.L0)))
    L[:50] = shortest * rng.uniform(0.5, 1.0, (50, 1))
    mtu = m.tendon_length + m.L0 * rng.uniform(0.0, 2.5, L.shape)
    a = np.clip(rng.uniform(-0.1, 1.1, L.shape), 0.0, 1.0)
    rates = et.FiberRates(m)
    velocity, tendon = rates(L, mtu, a)
    reference_velocity, reference_tendon = et.fiber_velocity_and_tendon_force(m, L, mtu, a)
    clamped = np.maximum(L, shortest)
    fv = et.force_velocity_multiplier(m, clamped, mtu, np.clip(a, m.minimum_activation, 1.0))
    strain = (mtu - clamped * np.cos(m.pennation_angle(clamped))) / m.tendon_length - 1.0
    top = m.fv_linear_extrap_threshold * m.Flen
    for reached in (fv < 0.0, (fv > 0.0) & (fv < 1.0), (fv > 1.0) & (fv < top), fv > top, strain < 0.0,
                    (strain > 0.0) & (strain < th.toe_strain(m.FmaxTendonStrain)),
                    strain > th.toe_strain(m.FmaxTendonStrain), (L <= shortest) & (reference_velocity == 0.0)):
        assert reached.sum() > 20
    assert np.all(np.abs(velocity - reference_velocity) <= 1e-11 * np.abs(reference_velocity))
    assert np.all(np.abs(tendon - reference_tendon) <= 1e-14 * np.maximum(reference_tendon, m.F0))     # [N]
    u = rng.uniform(0.0, 1.0, L.shape)
    assert np.array_equal(rates.activation_derivative(a, u),
                          th.activation_derivative(a, u, m.activation_time_constant, m.deactivation_time_constant,
                                                   m.minimum_activation))


def test_fiber_rates_without_a_linear_extension_follow_the_eccentric_curve_to_its_asymptote():
    """fv_linear_extrap_threshold = 1: no linear extension (dw/df_V infinite at F_len), the eccentric branch all the
    way up to F_len, where the reference functions and FiberRates agree."""
    m = th.thelen2003_arrays(ARM26[:1], [th.Thelen2003Parameters(fv_linear_extrap_threshold=1.0)])
    L = np.full((200, 1), 0.9 * m.L0[0])
    a = np.full_like(L, 0.5)
    target = np.linspace(1.01, 0.999 * m.Flen[0], 200)[:, None]        # the f_V wanted, up to near F_len
    cos = np.cos(m.pennation_angle(L))
    f_l, f_pe = th.active_force_length(L / m.L0, m.KshapeActive), m.passive_force(L) / m.F0
    tendon_strain = np.array([[brentq(lambda e, f=f: th.tendon_force_strain(e, m.FmaxTendonStrain[0]) - f, 0.0, 1.0)]
                              for f in ((a * f_l * target + f_pe) * cos).ravel()]).reshape(L.shape)
    mtu = (1.0 + tendon_strain) * m.tendon_length + L * cos
    velocity, _ = et.FiberRates(m)(L, mtu, a)
    reference = et.fiber_velocity(m, L, mtu, a)
    assert np.all(np.isfinite(velocity)) and np.all(np.diff(velocity[:, 0]) > 0.0)
    assert np.all(np.abs(velocity - reference) <= 1e-11 * np.abs(reference))


def test_muscle_analysis_reports_no_active_force_from_a_fiber_held_at_its_minimum_length():
    m = ARM26_MUSCLES
    shortest = th.minimum_fiber_length(m.L0, m.pennation, m.maximum_pennation_angle)
    out = et.muscle_analysis(m, 0.5 * shortest, m.tendon_length + shortest * np.cos(m.maximum_pennation_angle),
                             -0.1, 1.0)
    assert np.array_equal(out.fiber_length, shortest)                  # read as L_min
    assert np.all(out.active_fiber_force == 0.0) and np.all(out.fiber_velocity == 0.0)
    assert out.tendon_velocity == pytest.approx(np.full(6, -0.1), rel=1e-15)


# --------------------------------------------------------------------------- against OpenSim 4.6 on arm26

ANALYSIS_GETTERS = {"fiber_length": "FiberLength", "pennation_angle": "PennationAngle",
                    "tendon_length": "TendonLength", "tendon_strain": "TendonStrain",
                    "fiber_velocity": "FiberVelocity", "tendon_velocity": "TendonVelocity",
                    "active_fiber_force": "ActiveFiberForce", "passive_fiber_force": "PassiveFiberForce",
                    "tendon_force": "TendonForce"}
"""Our MuscleAnalysis field → OpenSim's Muscle getter (``get<Name>(state)``)."""


@pytest.fixture(scope="module")
def arm26():
    """(model, state, its six Thelen2003Muscles, our Thelen2003Arrays of them, read from OpenSim's objects)."""
    osim = pytest.importorskip("opensim")
    model = osim.Model(str(ROBOTS / "arm26" / "arm26.osim"))
    state = model.initSystem()
    muscles = [osim.Thelen2003Muscle.safeDownCast(model.getMuscles().get(i)) for i in range(6)]
    params = [MuscleParameters(mu.getName(), mu.getMaxIsometricForce(), mu.getOptimalFiberLength(),
                               mu.getTendonSlackLength(), mu.getPennationAngleAtOptimalFiberLength(),
                               Ldot0=mu.getMaxContractionVelocity() * mu.getOptimalFiberLength()) for mu in muscles]
    curves = [th.Thelen2003Parameters(**{n: getattr(mu, f"get_{n}")() for n in th.PARAMETER_NAMES}) for mu in muscles]
    return model, state, muscles, th.thelen2003_arrays(params, curves)


def set_pose(model, state, shoulder, elbow, shoulder_speed=0.0, elbow_speed=0.0):
    coordinates = model.getCoordinateSet()
    for name, q, qdot in (("r_shoulder_elev", shoulder, shoulder_speed), ("r_elbow_flex", elbow, elbow_speed)):
        coordinates.get(name).setValue(state, q)
        coordinates.get(name).setSpeedValue(state, qdot)


def test_arm26_parameters_are_those_of_its_file(arm26):
    _, _, _, ours = arm26
    assert ours.F0 == pytest.approx(ARM26_MUSCLES.F0, rel=1e-15)
    assert ours.tendon_length == pytest.approx(ARM26_MUSCLES.tendon_length, rel=1e-15)
    for name in th.PARAMETER_NAMES:
        assert getattr(ours, name) == pytest.approx(getattr(ARM26_MUSCLES, name), rel=1e-15), name


def test_static_equilibrium_matches_opensims_equilibrate_muscles_on_arm26(arm26):
    model, state, muscles, ours = arm26
    names = ("fiber_length", "tendon_length", "tendon_strain", "active_fiber_force", "passive_fiber_force")
    theirs, mtu, activation = {n: [] for n in names}, [], []
    for shoulder in (-0.5, 0.0, 0.8, 1.6):
        for elbow in (0.0, 0.6, 1.2, 2.0):
            for a in (0.01, 0.05, 0.3, 1.0):
                set_pose(model, state, shoulder, elbow)
                for mu in muscles:
                    mu.setActivation(state, a)
                model.equilibrateMuscles(state)
                model.realizeDynamics(state)
                mtu.append([mu.getLength(state) for mu in muscles])
                activation.append(a)
                for n in names:
                    theirs[n].append([getattr(mu, f"get{ANALYSIS_GETTERS[n]}")(state) for mu in muscles])
    mtu, activation = np.array(mtu), np.array(activation)[:, None]
    theirs = {n: np.array(v) for n, v in theirs.items()}
    assert theirs["tendon_strain"].max() > 0.05 and theirs["passive_fiber_force"].max() > 1000.0   # a real range
    eq = et.static_equilibrium(ours, mtu, activation)
    assert not eq.at_minimum.any()
    # OpenSim's Newton stops at a residual of 1e-8·F0 [N]; ours is at the float resolution
    assert np.all(np.abs(et.equilibrium_residual(ours, theirs["fiber_length"], mtu, activation)) <= 1e-8 * ours.F0)
    out = et.muscle_analysis(ours, eq.fiber_length, mtu, 0.0, activation)
    assert np.max(np.abs(out.fiber_length - theirs["fiber_length"])) < 1e-8                   # [m]; 5e-10 measured
    assert np.max(np.abs(out.tendon_length - theirs["tendon_length"])) < 1e-8                 # [m]
    assert np.max(np.abs(out.tendon_strain - theirs["tendon_strain"])) < 1e-7                 # [-]; 2e-9 measured
    for n in ("active_fiber_force", "passive_fiber_force"):                                   # 1e-8·F0 measured
        assert np.all(np.abs(getattr(out, n) - theirs[n]) <= 3e-8 * ours.F0), n


def test_initial_equilibrium_matches_opensims_equilibrate_muscles_with_the_arm_moving(arm26):
    model, state, muscles, ours = arm26
    rng = np.random.default_rng(5)
    worst_static = 0.0
    for _ in range(30):
        set_pose(model, state, rng.uniform(-0.5, 1.6), rng.uniform(0.0, 2.0), rng.uniform(-4, 4), rng.uniform(-4, 4))
        a = rng.choice([0.01, 0.1, 0.5, 1.0])
        for mu in muscles:
            mu.setActivation(state, a)
        model.equilibrateMuscles(state)
        model.realizeVelocity(state)
        mtu = np.array([mu.getLength(state) for mu in muscles])
        rate = np.array([mu.getLengtheningSpeed(state) for mu in muscles])
        theirs = np.array([mu.getFiberLength(state) for mu in muscles])
        assert et.initial_equilibrium(ours, mtu, rate, a).fiber_length == pytest.approx(theirs, abs=1e-8)   # [m]
        worst_static = max(worst_static, np.max(np.abs(et.static_equilibrium(ours, mtu, a).fiber_length - theirs)))
    assert worst_static > 1e-3                                          # [m]: the MTU rate matters


def test_muscle_analysis_equals_opensims_out_of_equilibrium_with_the_arm_moving(arm26):
    model, state, muscles, ours = arm26
    rng = np.random.default_rng(3)
    for _ in range(30):
        set_pose(model, state, rng.uniform(-0.5, 1.6), rng.uniform(0.0, 2.0), rng.uniform(-2, 2), rng.uniform(-2, 2))
        a = rng.uniform(0.0, 1.0)                                       # below 0.01 too: both clamp it
        for mu in muscles:
            mu.setActivation(state, a)
        model.realizeVelocity(state)
        mtu = np.array([mu.getLength(state) for mu in muscles])
        rate = np.array([mu.getLengtheningSpeed(state) for mu in muscles])
        L = et.static_equilibrium(ours, mtu, max(a, 0.01)).fiber_length * rng.uniform(0.99, 1.01, 6)
        for mu, length in zip(muscles, L):
            mu.setFiberLength(state, float(length))
        model.realizeDynamics(state)
        out = et.muscle_analysis(ours, L, mtu, rate, a)
        for name, getter in ANALYSIS_GETTERS.items():
            theirs = np.array([getattr(mu, f"get{getter}")(state) for mu in muscles])
            assert getattr(out, name) == pytest.approx(theirs, rel=1e-12, abs=1e-12 * np.abs(theirs).max()), name


def test_tendon_energy_equals_opensims_tendon_potential_energy(arm26):
    model, state, muscles, ours = arm26
    set_pose(model, state, 0.3, 1.0)
    for mu in muscles:
        mu.setActivation(state, 0.8)
    model.equilibrateMuscles(state)
    model.realizeDynamics(state)
    for j, mu in enumerate(muscles):
        tendon = et.ThelenTendon(ours.F0[j], ours.tendon_length[j], ours.FmaxTendonStrain[j])
        assert mu.getTendonStrain(state) > th.toe_strain(ours.FmaxTendonStrain[j]) * 0.2
        assert tendon.energy(mu.getTendonLength(state)) == pytest.approx(mu.getTendonPotentialEnergy(state), rel=1e-12)


def arm26_at_constant_excitation(osim, elbow):
    """(model, state, muscles) of arm26 driven by excitation 0.5 on all six muscles, activation set to 0.5 (so it
    stays put), the shoulder locked at 0.4 rad and the elbow locked at ``elbow`` [rad] or prescribed by it (an
    OpenSim Function of time)."""
    model = osim.Model(str(ROBOTS / "arm26" / "arm26.osim"))
    controller = osim.PrescribedController()
    for i in range(6):
        controller.addActuator(model.getMuscles().get(i))
        controller.prescribeControlForActuator(model.getMuscles().get(i).getName(), osim.Constant(0.5))
    model.addController(controller)
    shoulder, elbow_coordinate = (model.getCoordinateSet().get(n) for n in ("r_shoulder_elev", "r_elbow_flex"))
    shoulder.setDefaultValue(0.4)
    shoulder.setDefaultLocked(True)
    if isinstance(elbow, float):
        elbow_coordinate.setDefaultValue(elbow)
        elbow_coordinate.setDefaultLocked(True)
    else:
        elbow_coordinate.setPrescribedFunction(elbow)
        elbow_coordinate.setDefaultIsPrescribed(True)
        elbow_coordinate.setDefaultValue(elbow.calcValue(osim.Vector(1, 0.0)))
    state = model.initSystem()
    muscles = [osim.Thelen2003Muscle.safeDownCast(model.getMuscles().get(i)) for i in range(6)]
    for mu in muscles:
        mu.setActivation(state, 0.5)
    model.realizePosition(state)
    return model, state, muscles


def opensim_fiber_lengths(osim, model, state, muscles, duration):
    """(times [s], fiber lengths (n_times, 6) [m]) of OpenSim's Manager integrating ``state`` to ``duration``."""
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(1e-10)
    state.setTime(0.0)
    manager.initialize(state)
    manager.integrate(duration)
    table = manager.getStatesTable()
    return np.array(table.getIndependentColumn()), np.column_stack(
        [table.getDependentColumn(f"/forceset/{mu.getName()}/fiber_length").to_numpy() for mu in muscles])


def test_fiber_lengths_follow_opensims_forward_integration_with_the_arm_locked():
    """Fibers started 2–5 % off their equilibrium at constant activation relax along dL/dt of :func:`fiber_velocity`
    as OpenSim's Manager integrates them."""
    osim = pytest.importorskip("opensim")
    model, state, muscles = arm26_at_constant_excitation(osim, 1.0)
    mtu = np.array([mu.getLength(state) for mu in muscles])
    start = et.static_equilibrium(ARM26_MUSCLES, mtu, 0.5).fiber_length * np.array([0.97, 1.03, 0.98, 1.02,
                                                                                          0.95, 1.05])
    for mu, length in zip(muscles, start):
        mu.setFiberLength(state, float(length))
    t, theirs = opensim_fiber_lengths(osim, model, state, muscles, 0.5)
    ours = solve_ivp(lambda _, L: et.fiber_velocity(ARM26_MUSCLES, L, mtu, 0.5), (0.0, 0.5), start, method="LSODA",
                     rtol=1e-11, atol=1e-13, dense_output=True).sol(t).T
    assert np.max(np.abs(theirs - start)) > 5e-3                       # [m]: the fibers moved
    assert np.max(np.abs(ours - theirs)) < 1e-8                         # [m]; 5e-10 measured, the aim is 1e-4


def test_fiber_lengths_follow_opensims_forward_integration_with_the_elbow_swinging():
    """The elbow prescribed as 1 + 0.6 sin(2πt) [rad] for 1 s, the MTU lengths read from OpenSim's paths (wrapping
    included) inside our right-hand side; ours starts from :func:`initial_equilibrium` (the elbow at 3.8 rad/s)."""
    osim = pytest.importorskip("opensim")
    model, state, muscles = arm26_at_constant_excitation(osim, osim.Sine(0.6, 2 * math.pi, 0.0, 1.0))
    elbow, probe = model.getCoordinateSet().get("r_elbow_flex"), osim.State(state)

    def mtu(t):
        elbow.setValue(probe, 1.0 + 0.6 * math.sin(2 * math.pi * t), False)
        model.realizePosition(probe)
        return np.array([mu.getLength(probe) for mu in muscles])

    model.realizeVelocity(state)
    rate = np.array([mu.getLengtheningSpeed(state) for mu in muscles])
    start = et.initial_equilibrium(ARM26_MUSCLES, mtu(0.0), rate, 0.5).fiber_length
    model.equilibrateMuscles(state)
    assert start == pytest.approx(np.array([mu.getFiberLength(state) for mu in muscles]), abs=1e-8)    # [m]
    t, theirs = opensim_fiber_lengths(osim, model, state, muscles, 1.0)
    ours = solve_ivp(lambda s, L: et.fiber_velocity(ARM26_MUSCLES, L, mtu(s), 0.5), (0.0, 1.0), start,
                     method="LSODA", rtol=1e-11, atol=1e-13, dense_output=True).sol(t).T
    assert np.ptp(theirs, axis=0).min() > 0.015                         # [m]: every fiber swings
    assert np.max(np.abs(ours - theirs)) < 3e-8                         # [m]; 2.5e-9 measured, the aim is 1e-4


# --------------------------------------------------------------------------- arguments

@pytest.mark.parametrize("function, arguments, argument", [
    (et.static_equilibrium, (np.full(6, 0.3), float("nan")), "activation"),
    (et.static_equilibrium, (np.full(6, -0.3), 0.5), "mtu_length"),
    (et.initial_equilibrium, (np.full(6, 0.3), np.inf, 0.5), "mtu_rate"),
    (et.fiber_velocity, (np.full(6, 0.1), np.full(6, 0.3), 1.5), "activation"),
    (et.muscle_analysis, (-np.ones(6), np.full(6, 0.3), 0.0, 0.5), "fiber_length"),
    (et.tendon_velocity, (np.full(6, 0.1), np.nan, 0.0), "fiber_velocity")])
def test_a_state_outside_its_domain_is_refused_naming_the_function_and_the_argument(function, arguments, argument):
    with pytest.raises(ArgumentError, match=rf"^{function.__name__}: {argument} "):
        function(ARM26_MUSCLES, *arguments)


def test_states_that_do_not_broadcast_with_the_muscles_are_refused():
    with pytest.raises(ArgumentError, match=r"fiber_velocity: fiber_length/mtu_length/activation have shapes that do "
                                            r"not broadcast with the 6 muscles' parameters"):
        et.fiber_velocity(ARM26_MUSCLES, np.full(5, 0.1), np.full(6, 0.3), 0.5)
    with pytest.raises(ArgumentError, match=r"static_equilibrium: muscles must be a Thelen2003Arrays"):
        et.static_equilibrium([0.1] * 6, np.full(6, 0.3), 0.5)


def test_unchecked_states_give_the_checked_result():
    ml = mtu_grid(ARM26_MUSCLES, n=4)
    L = et.static_equilibrium(ARM26_MUSCLES, ml, 0.3).fiber_length * 1.01
    assert np.array_equal(et.fiber_velocity(ARM26_MUSCLES, L, ml, 0.3, check=False),
                          et.fiber_velocity(ARM26_MUSCLES, L, ml, 0.3))
