"""Paths over a torus (pipeline.musculoskeletal.wrapping.wrap_torus, OpenSim's WrapTorus) against closed forms: a
path in a meridian plane round the tube's circle, a helix through the hole, a path through the hole that does
not touch, the quadrant, the gradient and continuity."""

import numpy as np
import pytest

from pipeline.musculoskeletal.wrapping import QUADRANT_SIDES, torus_arc, torus_cylinder, wrap_torus

RNG = np.random.default_rng(15)
R, r = 0.04, 0.012
"""The torus of the tests: outer (centre circle) and inner (tube) radius [m]."""


def meridian_cases(n):
    """P, S, the tangent points and the length of paths in the meridian plane at a random angle φ₀ about the
    torus's axis, built independently of the module: an arc of the tube's circle (centre (R, 0) in the plane's
    coordinates s along (cos φ₀, sin φ₀) and z) on the side facing the axis, continued by its tangent lines."""
    phi0 = RNG.uniform(-np.pi, np.pi, n)
    theta = RNG.uniform(0.2, 2.0, n)
    beta1 = np.pi + RNG.uniform(-0.4, 0.4, n) - theta / 2
    a1, a2 = RNG.uniform(0.02, 0.06, (2, n))

    def on_tube(beta):                                       # (s, z) of the point and of the unit tangent
        return np.stack([R + r * np.cos(beta), r * np.sin(beta)], 1), np.stack([-np.sin(beta), np.cos(beta)], 1)

    (T1, u1), (T2, u2) = on_tube(beta1), on_tube(beta1 + theta)
    P, S = T1 - a1[:, None] * u1, T2 + a2[:, None] * u2

    def placed(sz):
        return np.stack([sz[:, 0] * np.cos(phi0), sz[:, 0] * np.sin(phi0), sz[:, 1]], axis=1)

    # keep the cases whose line stays on the φ₀ side of the axis where OpenSim's closest point lies: the foot of
    # the perpendicular from (2R, 0) (module docstring: OpenSim's point nearest the circle of twice the radius)
    d = (S - P) / np.linalg.norm(S - P, axis=1)[:, None]
    foot = P + (((np.array([2 * R, 0.0]) - P) * d).sum(axis=1))[:, None] * d
    keep = (P[:, 0] > 0) & (S[:, 0] > 0) & (foot[:, 0] > 0.2 * R)
    return placed(P)[keep], placed(S)[keep], placed(T1)[keep], placed(T2)[keep], (a1 + r * theta + a2)[keep]


def test_meridian_path_is_the_tube_circle_arc():
    P, S, T1, T2, length = meridian_cases(400)
    assert len(P) > 200
    seg = wrap_torus(P, S, r, R)
    assert seg.active.all()
    assert np.max(np.abs(seg.length - length)) < 1e-9
    assert np.max(np.abs(seg.t1 - T1)) < 1e-9 and np.max(np.abs(seg.t2 - T2)) < 1e-9


def test_symmetric_path_through_the_hole_is_the_helix_on_the_tube():
    """P = (x₀, y₀, h), S = (x₀, −y₀, −h): by the symmetry (x, y, z) → (x, −y, −z) OpenSim's cylinder touches the
    centre circle at (R, 0, 0), along y; unrolled, the path is one line across H = 2a + rθ and along 2y₀, with
    ρ² = (R − x₀)² + h², a = √(ρ² − r²), θ = 2 atan2(h, R − x₀) − 2 acos(r/ρ)."""
    x0 = R - r + RNG.uniform(0.1, 0.9, 50) * r
    y0, h = RNG.uniform(0.005, 0.03, 50), RNG.uniform(0.04, 0.08, 50)
    P, S = np.stack([x0, y0, h], 1), np.stack([x0, -y0, -h], 1)
    rho = np.hypot(R - x0, h)
    a, alpha = np.sqrt(rho**2 - r**2), np.arccos(r / rho)
    theta = 2 * np.arctan2(h, R - x0) - 2 * alpha
    H = 2 * a + r * theta
    seg = wrap_torus(P, S, r, R)
    assert seg.active.all()
    assert np.max(np.abs(seg.length - np.hypot(H, 2 * y0))) < 1e-9
    beta = np.pi - np.arctan2(h, R - x0) + alpha                    # T₁'s angle about (R, 0) in the (x, z) plane
    T1 = np.stack([R + r * np.cos(beta), y0 - 2 * y0 * a / H, r * np.sin(beta)], 1)
    assert np.max(np.abs(seg.t1 - T1)) < 1e-9
    assert np.max(np.abs(seg.t2 - T1 * [1, -1, -1])) < 1e-9


def test_path_through_the_hole_clear_of_the_tube_stays_straight():
    P = np.array([[0.2 * R, 0.1 * R, 0.05], [0.0, 0.0, 0.05], [0.3 * R, -0.2 * R, 0.04]])
    S = np.array([[-0.1 * R, -0.2 * R, -0.05], [0.0, 0.0, -0.05], [0.3 * R, 0.2 * R, -0.06]])
    seg = wrap_torus(P, S, r, R)
    assert not seg.active.any()
    assert np.array_equal(seg.length, np.linalg.norm(S - P, axis=1))
    assert np.array_equal(seg.t1, P) and np.array_equal(seg.t2, S)


@pytest.mark.parametrize("quadrant", ["x", "-x"])
def test_quadrant_chooses_the_side_of_the_torus_where_the_path_meets_the_tube(quadrant):
    """A line across the hole from above one side of the tube to below the other meets the tube near both; the
    quadrant's sign picks the side the cylinder is placed on (OpenSim: the sign of the line's closest point)."""
    P = np.array([[R + 2 * r, 0.004, 0.01]])
    S = np.array([[-R - 2 * r, -0.003, -0.01]])
    found, c, _ = torus_cylinder(P, S, R, QUADRANT_SIDES[quadrant])
    seg = wrap_torus(P, S, r, R, QUADRANT_SIDES[quadrant])
    sign = QUADRANT_SIDES[quadrant][1]
    assert found.all() and seg.active.all()
    assert sign * c[0, 0] > 0.99 * R
    assert sign * seg.t1[0, 0] > 0 and sign * seg.t2[0, 0] > 0


def test_quadrant_whose_side_the_line_never_nears_leaves_the_path_straight():
    P, S, *_ = meridian_cases(100)
    right = (P[:, 0] > 0.01) & (S[:, 0] > 0.01)
    seg = wrap_torus(P[right], S[right], r, R, QUADRANT_SIDES["-x"])
    assert right.sum() > 10 and not seg.active.any()


def central_gradient(P, S, h=1e-7):
    """∂L/∂P and ∂L/∂S by central differences."""
    out = []
    for which in (0, 1):
        g = np.zeros_like(P)
        for k in range(3):
            e = np.zeros(3)
            e[k] = h
            plus = wrap_torus(*((P + e, S) if which == 0 else (P, S + e)), r, R).length
            minus = wrap_torus(*((P - e, S) if which == 0 else (P, S - e)), r, R).length
            g[:, k] = (plus - minus) / (2 * h)
        out.append(g)
    return out


def test_gradient_is_exact_in_a_meridian_plane():
    """In a meridian plane the length is stationary in the cylinder's placement (the plane is one of symmetry), so
    the unit vectors along the straight parts are ∂L/∂P and ∂L/∂S, out-of-plane directions included."""
    P, S, *_ = meridian_cases(60)
    seg = wrap_torus(P, S, r, R)
    dP, dS = central_gradient(P, S)
    assert np.max(np.abs(seg.d_first - dP)) < 1e-7 and np.max(np.abs(seg.d_last - dS)) < 1e-7


def test_gradient_includes_the_turning_of_the_cylinder():
    """Off the meridian planes OpenSim's cylinder turns about the torus's axis with P and S; ∂L/∂P and ∂L/∂S hold
    that term (∂L/∂φ ∂φ/∂P), here on paths through the hole tilted out of a meridian plane, where it is up to 8 %
    of the unit vectors along the straight parts."""
    P, S, *_ = meridian_cases(60)
    tilt = np.cross([0.0, 0.0, 1.0], P)
    tilt /= np.linalg.norm(tilt, axis=1)[:, None]
    P, S = P + 0.01 * tilt, S - 0.01 * tilt
    seg = wrap_torus(P, S, r, R)
    dP, dS = central_gradient(P, S)
    assert seg.active.all()
    assert np.max(np.abs(seg.d_first - dP)) < 1e-7 and np.max(np.abs(seg.d_last - dS)) < 1e-7
    envelope = np.linalg.norm(seg.d_first - (P - seg.t1) / np.linalg.norm(P - seg.t1, axis=1)[:, None], axis=1)
    assert envelope.max() > 0.02


def test_length_is_continuous_where_the_path_starts_touching():
    """S slides outward in a meridian plane through the point where the straight path stops cutting the tube:
    no step of 1 µm changes the length by more than the step (L is 1-Lipschitz in S)."""
    step = 1e-6
    s = np.arange(R - r - 0.004, R - r + 0.004, step)
    P = np.tile([R - r + 0.001, 0.0, 0.05], (len(s), 1))
    S = np.stack([s, 0.002 + 0 * s, -0.05 + 0 * s], 1)
    seg = wrap_torus(P, S, r, R)
    assert seg.active.any() and not seg.active.all()
    jumps = np.abs(np.diff(seg.length))
    print("torus length, largest step over a 1 µm sweep through contact:", jumps.max())
    assert jumps.max() <= step * 1.0001


def test_drawn_arc_lies_on_the_tube_between_the_tangent_points():
    P, S, *_ = meridian_cases(50)
    arc = torus_arc(P, S, r, R, samples=16)
    seg = wrap_torus(P, S, r, R)
    assert np.max(np.abs(arc[:, 0] - seg.t1)) < 1e-12 and np.max(np.abs(arc[:, -1] - seg.t2)) < 1e-12
    tube = np.hypot(np.hypot(arc[..., 0], arc[..., 1]) - R, arc[..., 2])      # distance to the centre circle
    assert np.max(np.abs(tube - r)) < 1e-12
    polyline = np.linalg.norm(np.diff(arc, axis=1), axis=2).sum(axis=1)
    assert np.max(np.abs(polyline - seg.surface_length)) < 1e-3 * seg.surface_length.max()
