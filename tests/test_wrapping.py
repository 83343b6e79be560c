"""Shortest paths over a cylinder, a sphere and an ellipsoid (pipeline.musculoskeletal.wrapping) against closed
forms."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.musculoskeletal.wrapping import (
    QUADRANT_SIDES,
    cylinder_arc,
    ellipsoid_arc,
    nearest_on_ellipsoid,
    sphere_arc,
    wrap_cylinder,
    wrap_ellipsoid,
    wrap_sphere,
)

RNG = np.random.default_rng(14)


def helix_cases(n, radius=0.02):
    """P, S, the tangent points and the length of paths built from a helix on the cylinder, independently of
    the module: a helix of turn θ and rise h from T₁, continued by its tangent lines of lengths a₁, a₂."""
    phi0 = RNG.uniform(-np.pi, np.pi, n)
    theta = RNG.uniform(0.1, 2.5, n) * RNG.choice([-1.0, 1.0], n)
    rise = RNG.uniform(-0.03, 0.03, n)
    z0 = RNG.uniform(-0.01, 0.01, n)
    a1, a2 = RNG.uniform(0.01, 0.1, (2, n))
    arc = np.hypot(radius * theta, rise)

    def on_helix(s):                                            # s ∈ [0, 1]: point and unit tangent
        phi = phi0 + s * theta
        point = np.stack([radius * np.cos(phi), radius * np.sin(phi), z0 + s * rise], axis=1)
        tangent = np.stack([-radius * np.sin(phi) * theta, radius * np.cos(phi) * theta, rise], axis=1)
        return point, tangent / arc[:, None]

    T1, u1 = on_helix(0.0)
    T2, u2 = on_helix(1.0)
    P, S = T1 - a1[:, None] * u1, T2 + a2[:, None] * u2
    # the short way round: the angle between P and S about the axis below π
    short = np.abs(theta) + np.arctan(np.hypot(*(P[:, :2] - T1[:, :2]).T) / radius) + \
        np.arctan(np.hypot(*(S[:, :2] - T2[:, :2]).T) / radius) < np.pi - 0.01
    return P[short], S[short], T1[short], T2[short], (a1 + arc + a2)[short]


def great_circle_cases(n, radius=0.03):
    """The same on a sphere: a great-circle arc of angle θ < π in a random plane, and its tangent lines."""
    frames = Rotation.random(n, random_state=14).as_matrix()
    theta = RNG.uniform(0.1, 3.0, n)
    a1, a2 = RNG.uniform(0.01, 0.1, (2, n))

    def on_circle(angle):
        e1, e2 = frames[:, :, 0], frames[:, :, 1]
        point = radius * (np.cos(angle)[:, None] * e1 + np.sin(angle)[:, None] * e2)
        return point, -np.sin(angle)[:, None] * e1 + np.cos(angle)[:, None] * e2

    T1, u1 = on_circle(np.zeros(n))
    T2, u2 = on_circle(theta)
    short = theta + np.arctan(a1 / radius) + np.arctan(a2 / radius) < np.pi - 0.01     # the short way round
    P, S = T1 - a1[:, None] * u1, T2 + a2[:, None] * u2
    return P[short], S[short], T1[short], T2[short], (a1 + radius * theta + a2)[short]


def test_cylinder_path_is_the_helix_geodesic():
    P, S, T1, T2, length = helix_cases(400)
    w = wrap_cylinder(P, S, 0.02, 1.0)
    assert w.active.all()
    assert np.max(np.abs(w.length - length)) < 1e-9
    assert np.max(np.abs(w.t1 - T1)) < 1e-9 and np.max(np.abs(w.t2 - T2)) < 1e-9


def test_sphere_path_is_the_great_circle():
    P, S, T1, T2, length = great_circle_cases(400)
    w = wrap_sphere(P, S, 0.03)
    assert w.active.all()
    assert np.max(np.abs(w.length - length)) < 1e-9
    assert np.max(np.abs(w.t1 - T1)) < 1e-9 and np.max(np.abs(w.t2 - T2)) < 1e-9


@pytest.mark.parametrize("surface", ["cylinder", "sphere"])
def test_length_gradient_matches_central_differences(surface):
    P, S, *_ = helix_cases(50) if surface == "cylinder" else great_circle_cases(50)
    wrap = (lambda p, s: wrap_cylinder(p, s, 0.02, 1.0)) if surface == "cylinder" else \
        (lambda p, s: wrap_sphere(p, s, 0.03))
    w = wrap(P, S)
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        dP = (wrap(P + e, S).length - wrap(P - e, S).length) / (2 * h)
        dS = (wrap(P, S + e).length - wrap(P, S - e).length) / (2 * h)
        assert np.max(np.abs(dP - w.d_first[:, k])) < 1e-7
        assert np.max(np.abs(dS - w.d_last[:, k])) < 1e-7


def sweep(surface, n=None):
    """S moved along a line so that the straight segment from P first misses the surface, then cuts it
    deeply, then misses it on the other side: lengths and ∂L/∂S along the sweep, and the step |ΔS|."""
    n = n or (2001 if surface == "ellipsoid" else 20001)
    P = np.array([0.08, 0.0, -0.02])
    s = np.linspace(-0.08, 0.08, n)
    S = np.stack([np.full(n, -0.08), s, np.full(n, 0.03)], axis=1)
    P = np.tile(P, (n, 1))
    w = {"cylinder": lambda: wrap_cylinder(P, S, 0.02, 1.0), "sphere": lambda: wrap_sphere(P, S, 0.02),
         "ellipsoid": lambda: wrap_ellipsoid(P, S, [0.025, 0.02, 0.03])}[surface]()
    return w, s[1] - s[0]


@pytest.mark.parametrize("surface", ["cylinder", "sphere", "ellipsoid"])
def test_length_is_continuous_where_the_path_starts_touching(surface):
    """|∂L/∂S| = 1, so no step of the sweep may change L by more than the step: the largest jump of
    length over the sweep is below it (a jump at the contact would be of the order of the wrap)."""
    w, step = sweep(surface)
    assert w.active.any() and not w.active.all()
    jumps = np.abs(np.diff(w.length))
    assert jumps.max() <= step * (1 + 1e-9)


@pytest.mark.parametrize("surface", ["cylinder", "sphere", "ellipsoid"])
def test_length_gradient_is_continuous_where_the_path_starts_touching(surface):
    """The direction of the last straight part turns smoothly through the contact: its largest change
    per step stays of the order of the curvature of the straight path's direction (a kink would jump)."""
    w, step = sweep(surface)
    turns = np.linalg.norm(np.diff(w.d_last, axis=0), axis=1)
    contact = np.flatnonzero(np.diff(w.active.astype(int)))
    assert len(contact) == 2
    assert turns[contact].max() < 3 * np.median(turns) + 1e-12


def test_cylinder_is_inactive_when_the_straight_path_misses_it():
    P = np.array([[0.05, 0.03, 0.0]])
    S = np.array([[-0.05, 0.03, 0.01]])
    w = wrap_cylinder(P, S, 0.02, 1.0)
    assert not w.active[0]
    assert w.length[0] == pytest.approx(np.linalg.norm(S - P))


def test_cylinder_is_inactive_beyond_its_ends():
    P = np.array([[0.05, 0.0, 0.3]])
    S = np.array([[-0.05, 0.001, 0.3]])
    assert wrap_cylinder(P, S, 0.02, 1.0).active[0]
    assert not wrap_cylinder(P, S, 0.02, 0.5).active[0]


def test_point_inside_the_cylinder_keeps_the_straight_path():
    w = wrap_cylinder(np.array([[0.01, 0.0, 0.0]]), np.array([[-0.05, 0.0, 0.0]]), 0.02, 1.0)
    assert not w.active[0]


@pytest.mark.parametrize("quadrant", ["y", "-y"])
def test_cylinder_quadrant_chooses_the_side(quadrant):
    """The straight path crosses the cylinder just off its axis on the +y side; the quadrant decides which
    side the path goes round, the tangent points (and the path) on that side."""
    P = np.array([[0.06, 0.002, 0.0]])
    S = np.array([[-0.06, 0.002, 0.0]])
    w = wrap_cylinder(P, S, 0.02, 1.0, QUADRANT_SIDES[quadrant])
    sign = QUADRANT_SIDES[quadrant][1]
    assert w.active[0]
    assert sign * w.t1[0, 1] > 0 and sign * w.t2[0, 1] > 0
    free = wrap_cylinder(P, S, 0.02, 1.0)
    assert free.t1[0, 1] > 0
    if quadrant == "-y":
        assert w.length[0] > free.length[0]


def test_cylinder_quadrant_wraps_a_path_on_the_forbidden_side():
    """Both points on the −x side of a +x cylinder: the path goes round the +x side, as OpenSim's."""
    P = np.array([[-0.05, 0.04, 0.0]])
    S = np.array([[-0.05, -0.04, 0.0]])
    w = wrap_cylinder(P, S, 0.02, 1.0, QUADRANT_SIDES["x"])
    assert w.active[0] and w.t1[0, 0] > 0 and w.t2[0, 0] > 0


def random_segments(n, seed):
    """n segments P → S (n, 3) [m] with both ends within 8 cm of a cylinder of radius 2 cm (some of them cut it)."""
    rng = np.random.default_rng(seed)
    return [np.column_stack([rng.uniform(-0.08, 0.08, (n, 2)), rng.uniform(-0.04, 0.04, n)]) for _ in range(2)]


def opensim_lengths(osim, P, S, surface):
    """OpenSim's length of the two-point path P → S (ground) over the wrap object ``surface`` on ground, the path's
    only wrap: each point on a body of a free joint, moved by its translation coordinates."""
    model = osim.Model()
    bodies = []
    for k in (1, 2):
        body = osim.Body(f"b{k}", 1.0, osim.Vec3(0), osim.Inertia(1e-3))
        model.addBody(body)
        model.addJoint(osim.FreeJoint(f"j{k}", model.getGround(), body))
        bodies.append(body)
    surface.setName("surface")
    model.getGround().addWrapObject(surface)
    actuator = osim.PathActuator()
    actuator.setName("path")
    for k, body in enumerate(bodies):
        actuator.addNewPathPoint(f"p{k}", body, osim.Vec3(0))
    model.addForce(actuator)
    actuator.updGeometryPath().addPathWrap(surface)
    state = model.initSystem()
    coordinates = model.getCoordinateSet()
    lengths = []
    for p, s in zip(P, S):
        for joint, point in (("j1", p), ("j2", s)):
            for k, value in enumerate(point):
                coordinates.get(f"{joint}_coord_{3 + k}").setValue(state, value, False)
        model.realizePosition(state)
        lengths.append(actuator.getGeometryPath().getLength(state))
    return np.array(lengths)


def opensim_cylinder(osim, quadrant, radius=0.02, length=0.1):
    cylinder = osim.WrapCylinder()
    cylinder.set_radius(radius)
    cylinder.set_length(length)
    cylinder.set_quadrant(quadrant)
    return cylinder


@pytest.mark.parametrize("quadrant", ["all", "x", "-x", "y", "-y"])
def test_single_wrap_cylinder_is_opensims(quadrant):
    """A cylinder that is a path's only wrap, against OpenSim 4.6's WrapCylinder run here over 200 random segments:
    the same segments wrapped, lengths within 1e-12 m (measured 3e-14 m). The geodesic differs (0.1 mm without a
    quadrant; with one, up to 0.17 m where OpenSim's long way round takes a full turn more)."""
    osim = pytest.importorskip("opensim")
    P, S = random_segments(200, seed=len(quadrant) + ord(quadrant[-1]))
    theirs = opensim_lengths(osim, P, S, opensim_cylinder(osim, quadrant))
    ours = wrap_cylinder(P, S, 0.02, 0.1, QUADRANT_SIDES[quadrant], single_wrap=True)
    assert np.array_equal(ours.active, theirs > np.linalg.norm(S - P, axis=1) + 1e-12)
    assert 30 < ours.active.sum() < 200
    assert np.max(np.abs(ours.length - theirs)) < 1e-12
    geodesic = wrap_cylinder(P, S, 0.02, 0.1, QUADRANT_SIDES[quadrant])
    assert np.max(np.abs(geodesic.length - theirs)) > 1e-5


@pytest.mark.parametrize("quadrant", ["all", "x", "-y"])
def test_single_wrap_gradient_matches_central_differences(quadrant):
    """∂L/∂P and ∂L/∂S of OpenSim's single-wrap length (complex steps) against central differences of step 1e-8 m
    over the random segments that wrap, away from a change of OpenSim's case (where the differences straddle it):
    within 2e-8 (measured 6e-9, the differences' rounding; their truncation error falls as h², 1.4e-5 at 1e-6 m);
    and they are not the straight parts' unit vectors (L is not stationary in the tangent points)."""
    P, S = random_segments(300, seed=7)
    side = QUADRANT_SIDES[quadrant]
    w = wrap_cylinder(P, S, 0.02, 0.1, side, single_wrap=True)
    h, errors, cases = 1e-8, [], []
    for k in range(6):
        e = np.zeros(6)
        e[k] = h
        plus = wrap_cylinder(P + e[:3], S + e[3:], 0.02, 0.1, side, single_wrap=True)
        minus = wrap_cylinder(P - e[:3], S - e[3:], 0.02, 0.1, side, single_wrap=True)
        cases.append(plus.active & minus.active & (np.abs(plus.length + minus.length - 2 * w.length) < 1e-9))
        errors.append(np.abs((plus.length - minus.length) / (2 * h) - np.hstack([w.d_first, w.d_last])[:, k]))
    smooth = w.active & np.all(cases, axis=0)
    assert smooth.sum() > 50
    assert np.max(np.array(errors)[:, smooth]) < 2e-8
    straight = (P - w.t1)[smooth] / np.linalg.norm((P - w.t1)[smooth], axis=1, keepdims=True)
    assert np.max(np.abs(w.d_first[smooth] - straight)) > 1e-3


def test_ellipsoid_quadrant_follows_opensims_fan_weight():
    """An ellipsoid with quadrant z against OpenSim 4.6's WrapEllipsoid over 300 random segments: where its plane's
    point c₁ falls on the wrong side, OpenSim flips it and pulls it toward the plane z = 0 by its fan weight. With
    that, the median error is 3 µm and the 95th percentile 0.55 mm (5.7 mm without the pull; the tail is OpenSim's
    far-side retry, not reproduced)."""
    osim = pytest.importorskip("opensim")
    rng = np.random.default_rng(5)
    dimensions = (0.035, 0.02, 0.025)
    P = rng.normal(size=(300, 3)) * 0.06
    S = -P + rng.normal(size=(300, 3)) * 0.03
    ellipsoid = osim.WrapEllipsoid()
    ellipsoid.set_dimensions(osim.Vec3(*dimensions))
    ellipsoid.set_quadrant("z")
    theirs = opensim_lengths(osim, P, S, ellipsoid)
    ours = wrap_ellipsoid(P, S, dimensions, QUADRANT_SIDES["z"])
    errors = np.abs(ours.length - theirs)[ours.active]
    assert ours.active.sum() > 150
    assert np.median(errors) < 1e-5 and np.percentile(errors, 95) < 1e-3


def test_single_wrap_path_is_never_shorter_than_the_geodesic():
    """Without a quadrant both go the short way round; the geodesic is the shortest path over the cylinder, so
    OpenSim's single-wrap path is as long or longer (by up to 0.1 mm over these segments)."""
    P, S = random_segments(400, seed=11)
    single = wrap_cylinder(P, S, 0.02, 1.0, single_wrap=True)
    geodesic = wrap_cylinder(P, S, 0.02, 1.0)
    both = single.active & geodesic.active
    assert both.sum() > 50
    assert np.all(single.length[both] >= geodesic.length[both] - 1e-15)
    assert np.max(single.length[both] - geodesic.length[both]) > 1e-6


def test_ellipsoid_of_equal_semi_axes_gives_the_great_circle():
    """OpenSim's plane through P, S and c₁ is the great circle's when the ellipsoid is a sphere, and the
    arc here is integrated, not summed from 1 mm chords: the sphere's answer to 1e-9."""
    P, S, T1, T2, length = great_circle_cases(400)
    w = wrap_ellipsoid(P, S, [0.03, 0.03, 0.03])
    assert w.active.all()
    assert np.max(np.abs(w.length - length)) < 1e-9
    assert np.max(np.abs(w.t1 - T1)) < 1e-9 and np.max(np.abs(w.t2 - T2)) < 1e-9


def test_ellipsoid_path_is_tangent_and_on_the_surface():
    """Tangent points on the ellipsoid, the straight parts tangent to it there (normal ⟂ P − T₁), and the
    wrapped path not shorter than the straight one."""
    a = np.array([0.035, 0.02, 0.025])
    P = RNG.normal(size=(500, 3)) * 0.06
    S = -P + RNG.normal(size=(500, 3)) * 0.02
    w = wrap_ellipsoid(P, S, a)
    assert w.active.sum() > 300
    for t, end in ((w.t1, P), (w.t2, S)):
        on = w.active
        assert np.max(np.abs(((t[on] / a) ** 2).sum(axis=1) - 1)) < 1e-12
        normal = t[on] / a**2
        cos = np.abs((normal * (end[on] - t[on])).sum(axis=1)) / np.linalg.norm(normal, axis=1) / \
            np.linalg.norm(end[on] - t[on], axis=1)
        assert cos.max() < 1e-9
    assert np.all(w.length >= np.linalg.norm(S - P, axis=1) - 1e-15)


def test_ellipsoid_is_inactive_unless_the_segment_cuts_it():
    a = np.array([0.035, 0.02, 0.025])
    misses = wrap_ellipsoid(np.array([[0.05, 0.03, 0.0]]), np.array([[-0.05, 0.03, 0.0]]), a)
    short = wrap_ellipsoid(np.array([[0.05, 0.0, 0.0]]), np.array([[0.036, 0.0, 0.001]]), a)
    assert not misses.active[0] and not short.active[0]


def test_nearest_point_on_an_ellipsoid_is_where_the_normal_points_back():
    a = np.array([0.035, 0.02, 0.025])
    u = RNG.normal(size=(300, 3)) * 0.03
    x = nearest_on_ellipsoid(u, a)
    assert np.max(np.abs(((x / a) ** 2).sum(axis=1) - 1)) < 1e-12
    normal = x / a**2
    assert np.max(np.linalg.norm(np.cross(normal, u - x), axis=1) / np.linalg.norm(normal, axis=1)) < 1e-12


def test_ellipsoid_gradient_neglects_only_the_turning_of_the_plane():
    """On an ellipsoid the length is a minimum within OpenSim's plane, not over the surface: ∂L/∂P taken as
    the straight part's direction is off by the plane's turning, measured here against central differences
    over random wraps: a median below 2 % of the unit vector (wrap_sphere's gradient is exact)."""
    a = np.array([0.035, 0.02, 0.025])
    P = RNG.normal(size=(400, 3)) * 0.06
    S = -P + RNG.normal(size=(400, 3)) * 0.02
    on = wrap_ellipsoid(P, S, a).active
    P, S = P[on], S[on]
    w = wrap_ellipsoid(P, S, a)
    h = 1e-7
    errors = []
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        d = (wrap_ellipsoid(P + e, S, a).length - wrap_ellipsoid(P - e, S, a).length) / (2 * h)
        errors.append(np.abs(d - w.d_first[:, k]))
    assert np.median(np.max(errors, axis=0)) < 0.02


ELLIPSOID = np.array([0.035, 0.02, 0.025])


def arc_cases(surface):
    """Wrapped segments over each surface, with a quadrant too (the long way round included), and their arcs'
    functions: (P, segment, arc(samples), distance of points (…, 3) from the surface [m])."""
    if surface == "cylinder":
        P, S, *_ = helix_cases(200)
        Q, T = np.array([[0.06, 0.002, -0.01]]), np.array([[-0.06, 0.002, 0.02]])     # "-y": the long way
        P, S = np.concatenate([P, Q]), np.concatenate([S, T])
        segment = wrap_cylinder(P, S, 0.02, 1.0)
        long_way = wrap_cylinder(Q, T, 0.02, 1.0, QUADRANT_SIDES["-y"])
        P, segment = np.concatenate([P, Q]), _joined(segment, long_way)
        return P, segment, lambda n: cylinder_arc(P, segment, 0.02, n), \
            lambda x: np.abs(np.hypot(x[..., 0], x[..., 1]) - 0.02)
    if surface == "sphere":
        P, S, *_ = great_circle_cases(200)
        Q, T = np.array([[0.06, 0.002, 0.01]]), np.array([[-0.06, 0.002, -0.01]])
        segment = _joined(wrap_sphere(P, S, 0.03), wrap_sphere(Q, T, 0.03, QUADRANT_SIDES["-y"]))
        P = np.concatenate([P, Q])
        return P, segment, lambda n: sphere_arc(P, segment, 0.03, n), \
            lambda x: np.abs(np.linalg.norm(x, axis=-1) - 0.03)
    P = RNG.normal(size=(300, 3)) * 0.06
    S = -P + RNG.normal(size=(300, 3)) * 0.02
    segment = wrap_ellipsoid(P, S, ELLIPSOID)
    nearest = nearest_on_ellipsoid
    return P, segment, lambda n: ellipsoid_arc(P, segment, ELLIPSOID, n), \
        lambda x: np.linalg.norm(nearest(x, ELLIPSOID) - x, axis=-1)


def _joined(first, second):
    """Two wrapped segments' frames as one."""
    return type(first)(*(np.concatenate([getattr(first, f), getattr(second, f)]) for f in first.__dataclass_fields__))


@pytest.mark.parametrize("surface", ["cylinder", "sphere", "ellipsoid"])
def test_drawn_arc_lies_on_the_surface_between_the_tangent_points(surface):
    P, segment, arc, distance = arc_cases(surface)
    on = segment.active
    assert on.sum() > 50 and (surface == "ellipsoid" or on[-1])          # the quadrant's long way among them
    points = arc(8)[on]
    assert points.shape[1:] == (8, 3)
    assert distance(points).max() < 1e-9
    assert np.abs(points[:, 0] - segment.t1[on]).max() < 1e-12
    assert np.abs(points[:, -1] - segment.t2[on]).max() < 1e-12


@pytest.mark.parametrize("surface", ["cylinder", "sphere", "ellipsoid"])
def test_drawn_arc_polyline_converges_to_the_length_on_the_surface(surface):
    """A polyline of n chords inscribed in a smooth arc is short of it by O(1/n²): at 512 points within 1e-6 of
    the wrapped part's length (so the arc goes the way the wrap does, the long way round included), and 8 times
    finer sampling at least 50 times closer."""
    P, segment, arc, _ = arc_cases(surface)
    on = segment.active
    error = {}
    for n in (64, 512):
        points = arc(n)[on]
        polyline = np.linalg.norm(np.diff(points, axis=1), axis=2).sum(axis=1)
        error[n] = np.abs(polyline - segment.surface_length[on])
    assert np.max(error[512] / segment.surface_length[on]) < 1e-6
    assert np.median(error[64] / np.maximum(error[512], 1e-300)) > 50


def test_drawn_arc_of_an_inactive_wrap_is_the_straight_segment():
    P, S = np.array([[0.05, 0.05, 0.0]]), np.array([[0.05, -0.05, 0.0]])
    segment = wrap_cylinder(P, S, 0.02, 1.0)
    assert not segment.active[0]
    np.testing.assert_allclose(cylinder_arc(P, segment, 0.02, 5)[0], np.linspace(P[0], S[0], 5), atol=1e-15)
