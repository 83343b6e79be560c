"""OpenSim's Millard2012 muscle curves (muscles/millard2012.py): their defining points, their smoothness, their
integrals, and OpenSim 4.6 itself."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from muscles import millard2012 as mi
from muscles.arguments import ArgumentError

ACTIVE = mi.active_force_length_curve()
VELOCITY = mi.force_velocity_curve()
PASSIVE = mi.fiber_force_length_curve()
TENDON = mi.tendon_force_length_curve()
CURVES = {"active": ACTIVE, "velocity": VELOCITY, "passive": PASSIVE, "tendon": TENDON}

VARIANTS = {
    "active": dict(min_norm_active_fiber_length=0.5, transition_norm_fiber_length=0.8,
                   max_norm_active_fiber_length=1.6, shallow_ascending_slope=0.5, minimum_value=0.0),
    "velocity": dict(concentric_slope_at_vmax=0.05, concentric_slope_near_vmax=0.3, isometric_slope=4.0,
                     eccentric_slope_at_vmax=0.02, eccentric_slope_near_vmax=0.2,
                     max_eccentric_velocity_force_multiplier=1.8, concentric_curviness=0.3, eccentric_curviness=0.5),
    "passive": dict(strain_at_zero_force=-0.05, strain_at_one_norm_force=0.6, stiffness_at_low_force=0.3,
                    stiffness_at_one_norm_force=4.0, curviness=0.5),
    "tendon": dict(strain_at_one_norm_force=0.033, stiffness_at_one_norm_force=50.0, norm_force_at_toe_end=0.5,
                   curviness=0.7),
}
"""Non-default properties of each curve (within OpenSim's bounds)."""

BUILDERS = {"active": mi.active_force_length_curve, "velocity": mi.force_velocity_curve,
            "passive": mi.fiber_force_length_curve, "tendon": mi.tendon_force_length_curve}


def grid(curve, n=2001, margin=0.25):
    """n abscissae over the curve's domain and ``margin`` (a fraction of its width) beyond each end."""
    lo, hi = curve.domain
    return np.linspace(lo - margin * (hi - lo), hi + margin * (hi - lo), n)


def joins(curve):
    """The abscissae where two segments meet."""
    return curve.x_points[1:, 0]


# --------------------------------------------------------------------------- defining points

def test_active_force_length_is_one_and_flat_at_optimal_length_and_minimum_value_outside_its_limbs():
    assert ACTIVE.value(1.0) == pytest.approx(1.0, abs=1e-15)
    assert ACTIVE.derivative(1.0) == pytest.approx(0.0, abs=1e-13)
    assert ACTIVE.value([0.2, 0.4441, 1.8123, 2.5]) == pytest.approx([0.1] * 4, abs=1e-15)
    assert ACTIVE.derivative([0.2, 0.4441, 1.8123, 2.5]) == pytest.approx([0.0] * 4, abs=1e-13)
    assert ACTIVE.domain == pytest.approx((0.4441, 1.8123), abs=1e-15)


def test_active_force_length_has_the_shallow_ascending_slope_in_the_middle_of_the_shallow_limb():
    middle = 0.73 + 0.5 * (0.95 - 0.73)
    assert ACTIVE.derivative(middle) == pytest.approx(0.8616, rel=1e-13)


def test_force_velocity_is_one_at_isometric_zero_at_vmax_and_the_eccentric_multiplier_at_minus_vmax():
    assert VELOCITY.value([-1.0, 0.0, 1.0]) == pytest.approx([0.0, 1.0, 1.4], abs=1e-14)
    assert VELOCITY.derivative([-1.0, 0.0, 1.0]) == pytest.approx([0.0, 5.0, 0.0], abs=1e-12)
    assert VELOCITY.derivative([-0.9, 0.9]) == pytest.approx([0.25, 0.15], rel=1e-12)
    assert VELOCITY.value([-2.0, 3.0]) == pytest.approx([0.0, 1.4], abs=1e-14)


def test_passive_force_is_zero_to_optimal_length_and_one_with_its_stiffness_at_strain_at_one_norm_force():
    assert PASSIVE.value([0.5, 1.0]) == pytest.approx([0.0, 0.0], abs=1e-15)
    assert PASSIVE.value(1.7) == pytest.approx(1.0, abs=1e-14)
    assert PASSIVE.derivative(1.7) == pytest.approx(2.0 / 0.7, rel=1e-13)
    assert PASSIVE.value(1.8) == pytest.approx(1.0 + 0.1 * 2.0 / 0.7, rel=1e-13)
    delta = min(0.1 / (2.0 / 0.7), 0.1 * 0.7)
    assert PASSIVE.derivative(1.0 + delta) == pytest.approx(0.2, rel=1e-12)


def test_tendon_force_is_zero_when_slack_and_one_at_strain_at_one_norm_force_on_its_linear_part():
    k = 1.375 / 0.049
    toe = 1.049 + (2.0 / 3.0 - 1.0) / k
    assert TENDON.domain == pytest.approx((1.0, toe), abs=1e-15)
    assert TENDON.value([0.9, 1.0]) == pytest.approx([0.0, 0.0], abs=1e-15)
    assert TENDON.value([toe, 1.049, 1.1]) == pytest.approx([2.0 / 3.0, 1.0, 1.0 + k * 0.051], rel=1e-13)
    assert TENDON.derivative([toe, 1.049]) == pytest.approx([k, k], rel=1e-12)


@pytest.mark.parametrize("name", CURVES)
def test_every_curve_is_increasing_in_its_rising_part_and_bounded_by_its_end_values(name):
    curve = CURVES[name]
    x = grid(curve, margin=0.0)
    y = curve.value(x)
    if name == "active":
        rising = x <= 1.0
        assert np.all(np.diff(y[rising]) >= 0) and np.all(np.diff(y[~rising]) <= 0)
    else:
        assert np.all(np.diff(y) >= 0)


# --------------------------------------------------------------------------- smoothness and calculus

@pytest.mark.parametrize("name", CURVES)
def test_every_curve_is_c2_at_its_segment_joins_and_at_its_ends(name):
    """Each corner leaves its ends with zero curvature, so value, slope and curvature (0) agree from both sides:
    one-sided Taylor expansions about each join hold to second order, and the curvature tends to 0 there."""
    curve = CURVES[name]
    points = np.concatenate([joins(curve), curve.domain])
    h = 1e-5 * (curve.domain[1] - curve.domain[0])
    top = float(np.abs(curve.derivative(grid(curve), 2)).max())
    value, slope = curve.value(points), curve.derivative(points)
    assert np.abs(curve.derivative(points, 2)).max() <= 1e-9 * top
    for side in (-h, h):
        assert np.abs(curve.value(points + side) - value - side * slope).max() <= h * h * top
        assert np.abs(curve.derivative(points + side) - slope).max() <= h * top
        assert np.abs(curve.derivative(points + side, 2)).max() <= 1e-3 * top


@pytest.mark.parametrize("name", CURVES)
def test_first_and_second_derivatives_equal_central_differences(name):
    curve = CURVES[name]
    lo, hi = curve.domain
    x = np.linspace(lo, hi, 401)[1:-1]
    x = x[np.min(np.abs(x[:, None] - joins(curve)[None, :]), axis=1) > 1e-3] if len(joins(curve)) else x
    h = 1e-5 * (hi - lo)
    d1 = (curve.value(x + h) - curve.value(x - h)) / (2 * h)
    d2 = (curve.derivative(x + h) - curve.derivative(x - h)) / (2 * h)
    scale1 = float(np.abs(curve.derivative(x)).max())
    scale2 = float(np.abs(curve.derivative(x, 2)).max())
    assert np.abs(curve.derivative(x) - d1).max() <= 1e-7 * scale1
    assert np.abs(curve.derivative(x, 2) - d2).max() <= 1e-5 * scale2


@pytest.mark.parametrize("name", ["passive", "tendon"])
def test_integral_equals_adaptive_quadrature_of_the_value_within_and_beyond_the_domain(name):
    curve = CURVES[name]
    lo, hi = curve.domain
    breaks = list(joins(curve)) + [hi]
    for x in np.linspace(lo - 0.1 * (hi - lo), hi + 0.3 * (hi - lo), 23):
        exact = quad(lambda s: float(curve.value(s)), lo, x, points=[b for b in breaks if min(lo, x) < b < max(lo, x)],
                     epsabs=1e-15, epsrel=1e-13, limit=200)[0]
        assert float(curve.integral(x)) == pytest.approx(exact, rel=1e-11, abs=1e-16)


def test_integral_derivative_is_the_value():
    x = np.linspace(1.05, 1.9, 86)
    h = 1e-3
    stencil = (8 * (PASSIVE.integral(x + h) - PASSIVE.integral(x - h))
               - (PASSIVE.integral(x + 2 * h) - PASSIVE.integral(x - 2 * h))) / (12 * h)
    assert stencil == pytest.approx(PASSIVE.value(x), abs=1e-9)


def test_tendon_energy_equals_the_work_of_a_stretch_and_release_by_the_trapezoid_rule():
    stretch = np.linspace(1.0, 1.06, 60001)
    force = TENDON.value(stretch)
    work = float(np.sum(0.5 * (force[1:] + force[:-1]) * np.diff(stretch)))
    assert float(TENDON.integral(1.06)) == pytest.approx(work, rel=1e-8)


def test_evaluation_keeps_the_shape_of_its_argument():
    x = np.full((3, 4), 1.2)
    for f in (PASSIVE.value, PASSIVE.derivative, PASSIVE.integral):
        assert f(x).shape == (3, 4)
    assert np.ndim(PASSIVE.value(1.2)) == 0


# --------------------------------------------------------------------------- arguments

def test_a_nan_argument_is_refused_naming_the_curve_unless_check_is_false():
    with pytest.raises(ArgumentError, match=r"tendon_force_length.value: x must be finite"):
        TENDON.value([1.0, math.nan])
    assert np.isnan(TENDON.value(math.nan, check=False))


def test_derivative_order_must_be_one_or_two():
    with pytest.raises(ArgumentError, match="order must be 1 or 2"):
        PASSIVE.derivative(1.2, 3)


@pytest.mark.parametrize("builder, kwargs, name", [
    (mi.active_force_length_curve, dict(transition_norm_fiber_length=0.3), "transition_norm_fiber_length"),
    (mi.active_force_length_curve, dict(shallow_ascending_slope=5.0), "shallow_ascending_slope"),
    (mi.force_velocity_curve, dict(max_eccentric_velocity_force_multiplier=1.0),
     "max_eccentric_velocity_force_multiplier"),
    (mi.force_velocity_curve, dict(isometric_slope=0.5), "isometric_slope"),
    (mi.force_velocity_curve, dict(eccentric_curviness=1.5), "eccentric_curviness"),
    (mi.fiber_force_length_curve, dict(strain_at_one_norm_force=-0.1), "strain_at_one_norm_force"),
    (mi.fiber_force_length_curve, dict(curviness=0.5), "stiffness_at_low_force"),
    (mi.tendon_force_length_curve, dict(strain_at_one_norm_force=0.0), "strain_at_one_norm_force"),
    (mi.tendon_force_length_curve, dict(stiffness_at_one_norm_force=10.0, norm_force_at_toe_end=0.5, curviness=0.5),
     "stiffness_at_one_norm_force"),
])
def test_a_property_outside_opensims_bounds_is_refused_naming_it(builder, kwargs, name):
    with pytest.raises(ArgumentError) as error:
        builder(**kwargs)
    assert error.value.argument == name


# --------------------------------------------------------------------------- OpenSim 4.6

def opensim_curve(osim, name, kwargs):
    """OpenSim's curve of that name with the properties ``kwargs`` (OpenSim's defaults when empty)."""
    if not kwargs:
        return {"active": osim.ActiveForceLengthCurve, "velocity": osim.ForceVelocityCurve,
                "passive": osim.FiberForceLengthCurve, "tendon": osim.TendonForceLengthCurve}[name]()
    if name == "active":
        return osim.ActiveForceLengthCurve(*kwargs.values())
    if name == "velocity":
        k = kwargs
        return osim.ForceVelocityCurve(k["concentric_slope_at_vmax"], k["concentric_slope_near_vmax"],
                                       k["isometric_slope"], k["eccentric_slope_at_vmax"],
                                       k["eccentric_slope_near_vmax"], k["max_eccentric_velocity_force_multiplier"],
                                       k["concentric_curviness"], k["eccentric_curviness"])
    if name == "passive":
        k = kwargs
        return osim.FiberForceLengthCurve(k["strain_at_zero_force"], k["strain_at_one_norm_force"],
                                          k["stiffness_at_low_force"], k["stiffness_at_one_norm_force"],
                                          k["curviness"])
    return osim.TendonForceLengthCurve(*kwargs.values())


INTEGRAL_TOLERANCE = {"passive": 3e-5, "tendon": 3e-7}
"""|ours − OpenSim's calcIntegral| allowed [F0·L0, F0·LT_slack]: OpenSim integrates its curve numerically and
interpolates the result with a spline, whose error (measured 1.8e-5 near the top of the default passive curve,
1.2e-7 on the default tendon's toe) is far above ours (exact, to 1e-15 of quadrature)."""


@pytest.mark.parametrize("variant", ["default", "variant"])
@pytest.mark.parametrize("name", CURVES)
def test_values_and_derivatives_equal_opensims_on_a_dense_grid_over_and_beyond_the_domain(name, variant):
    osim = pytest.importorskip("opensim")
    kwargs = VARIANTS[name] if variant == "variant" else {}
    ours = BUILDERS[name](**kwargs)
    theirs = opensim_curve(osim, name, kwargs)
    x = grid(ours, n=3001)
    value = np.array([theirs.calcValue(float(t)) for t in x])
    slope = np.array([theirs.calcDerivative(float(t), 1) for t in x])
    curvature = np.array([theirs.calcDerivative(float(t), 2) for t in x])
    assert np.abs(ours.value(x) - value).max() <= 1e-11      # OpenSim stops its x(u) = x Newton at |du| < 2.2e-14
    assert np.abs(ours.derivative(x) - slope).max() <= 1e-9
    assert np.abs(ours.derivative(x, 2) - curvature).max() <= 1e-9 * max(1.0, np.abs(curvature).max())
    if name in INTEGRAL_TOLERANCE:
        integral = np.array([theirs.calcIntegral(float(t)) for t in x])
        assert np.abs(ours.integral(x) - integral).max() <= INTEGRAL_TOLERANCE[name]


def test_optional_property_defaults_are_those_opensim_fills_in():
    osim = pytest.importorskip("opensim")
    passive, tendon = osim.FiberForceLengthCurve(), osim.TendonForceLengthCurve()
    explicit_passive = mi.fiber_force_length_curve(0.0, 0.7, passive.getStiffnessAtLowForceInUse(),
                                                   passive.getStiffnessAtOneNormForceInUse(),
                                                   passive.getCurvinessInUse())
    explicit_tendon = mi.tendon_force_length_curve(0.049, tendon.getStiffnessAtOneNormForceInUse(),
                                                   tendon.getNormForceAtToeEndInUse(), tendon.getCurvinessInUse())
    np.testing.assert_array_equal(explicit_passive.y_points, PASSIVE.y_points)
    np.testing.assert_array_equal(explicit_tendon.x_points, TENDON.x_points)


# --------------------------------------------------------------------------- the muscle with a rigid tendon

def test_damped_or_rigid_muscles_use_a_zero_floor_and_zero_end_slopes_and_undamped_elastic_ones_raise_them():
    damped = mi.millard2012_curves(force_velocity={"concentric_slope_at_vmax": 0.1})
    assert damped.active_force_length.value(0.2) == 0.0
    assert damped.force_velocity.derivative(-1.0) == pytest.approx(0.0, abs=1e-12)
    classic = mi.millard2012_curves(fiber_damping=0.0, active_force_length={"minimum_value": 0.05})
    assert classic.active_force_length.value(0.2) == pytest.approx(0.1, abs=1e-15)
    assert classic.force_velocity.derivative([-1.0, 1.0]) == pytest.approx([0.125, 0.075], rel=1e-12)
    rigid = mi.millard2012_curves(fiber_damping=0.0, ignore_tendon_compliance=True)
    assert rigid.active_force_length.value(0.2) == 0.0


def arm_muscle(curves=None):
    """One muscle as in :func:`opensim_millard_muscle`: F0 800 N, L0 0.1 m, LT_slack 0.2 m, α0 0.3 rad, V_max 10."""
    from muscles.parameters import MuscleParameters
    return mi.millard2012_arrays([MuscleParameters("m", 800.0, 0.1, 0.2, 0.3, Ldot0=1.0)],
                                 [curves or mi.millard2012_curves()])


@pytest.fixture(scope="module")
def opensim_millard_muscle():
    """One Millard2012EquilibriumMuscle (OpenSim 4.6's defaults) on a slider: (model, state, muscle)."""
    osim = pytest.importorskip("opensim")
    model = osim.Model()
    body = osim.Body("b", 1.0, osim.Vec3(0), osim.Inertia(0.1))
    model.addBody(body)
    model.addJoint(osim.SliderJoint("slider", model.getGround(), body))
    muscle = osim.Millard2012EquilibriumMuscle("m", 800.0, 0.1, 0.2, 0.3)
    muscle.addNewPathPoint("origin", model.getGround(), osim.Vec3(0))
    muscle.addNewPathPoint("insertion", body, osim.Vec3(0))
    muscle.set_ignore_tendon_compliance(True)
    model.addForce(muscle)
    return model, model.initSystem(), muscle


SLIDER_STATES = [(0.29, 0.0), (0.25, -0.3), (0.33, 0.6), (0.22, 1.5), (0.2446, 0.1), (0.24, 0.1), (0.36, -2.0),
                 (0.4, 0.3), (0.27, -0.8)]
"""(path length [m], lengthening speed [m/s]) over the short, optimal, long, shortening and lengthening fiber."""


def at(model, state, x, xdot):
    coordinate = model.getCoordinateSet().get(0)
    coordinate.setValue(state, x)
    coordinate.setSpeedValue(state, xdot)
    model.realizeVelocity(state)


def test_static_optimisation_force_equals_opensims_rigid_tendon_active_fiber_force(opensim_millard_muscle):
    model, state, muscle = opensim_millard_muscle
    ours = arm_muscle()
    for x, xdot in SLIDER_STATES:
        at(model, state, x, xdot)
        mine = ours.opensim_active_force_along_tendon(muscle.getLength(state), muscle.getLengtheningSpeed(state))[0]
        assert mine == pytest.approx(muscle.calcInextensibleTendonActiveFiberForce(state, 1.0), abs=1e-9), x


def test_rigid_tendon_fiber_length_pennation_and_multipliers_equal_opensims(opensim_millard_muscle):
    model, state, muscle = opensim_millard_muscle
    ours = arm_muscle()
    assert ours.minimum_fiber_length()[0] == pytest.approx(muscle.getMinimumFiberLength(), rel=1e-15)
    for x, xdot in SLIDER_STATES:
        at(model, state, x, xdot)
        L = ours.fiber_length(muscle.getLength(state))[0]
        if L <= ours.minimum_fiber_length()[0]:
            continue                       # OpenSim clamps the fiber at L_min; no active force there
        assert L == pytest.approx(muscle.getFiberLength(state), rel=1e-14)
        alpha = ours.pennation_angle(L)[0]
        assert alpha == pytest.approx(muscle.getPennationAngle(state), abs=1e-14)
        expected = 800.0 * muscle.getActiveForceLengthMultiplier(state) * muscle.getForceVelocityMultiplier(state)
        Ldot = muscle.getLengtheningSpeed(state) * math.cos(alpha)
        assert ours.active_force(L, Ldot)[0] == pytest.approx(expected, abs=1e-9)
        assert ours.passive_force(L)[0] == pytest.approx(800.0 * muscle.getPassiveForceMultiplier(state), abs=1e-9)


def test_fiber_energy_is_f0_l0_times_the_passive_curves_integral():
    ours = arm_muscle()
    L = np.array([[0.09], [0.12], [0.17], [0.19]])
    curve = ours.curves[0].fiber_force_length
    assert ours.fiber_energy(L)[:, 0] == pytest.approx(800.0 * 0.1 * curve.integral(L[:, 0] / 0.1), rel=1e-15)
    h = 1e-6
    stiffness_work = (ours.fiber_energy(L + h) - ours.fiber_energy(L - h)) / (2 * h)
    assert stiffness_work == pytest.approx(ours.passive_force(L), abs=1e-5)


def test_active_force_along_tendon_scales_with_activation_above_the_floor():
    ours = arm_muscle()
    full = ours.active_force_along_tendon(0.29, 0.1)
    assert ours.active_force_along_tendon(0.29, 0.1, 0.4) == pytest.approx(0.4 * full, rel=1e-15)
    assert ours.active_force_along_tendon(0.29, 0.1, 0.0) == pytest.approx(0.01 * full, rel=1e-15)
