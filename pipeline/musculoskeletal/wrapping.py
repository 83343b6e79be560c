"""Shortest paths over wrapping surfaces: cylinder (helix geodesic), sphere (great circle), ellipsoid
(shortest path in a plane, OpenSim's choice of plane), torus (a cylinder tangent to it, OpenSim's choice of
cylinder).

A muscle segment from a point P to a point S that meets a convex surface is replaced by the shortest
path P → T₁ → (geodesic on the surface) → T₂ → S, the straight parts tangent to the surface at the
tangent points T₁, T₂. Everything here is in the surface's own frame (OpenSim's conventions: the
cylinder's axis is z, centred on the origin, of ``length`` along z; the sphere is centred on the
origin), vectorised over frames: P and S are (n, 3) [m].

Cylinder of radius R (OpenSim's WrapCylinder). With ρᵢ the distances of P and S from the axis, their
tangent lengths in the cross-section ``aᵢ = √(ρᵢ² − R²)``, the tangent angles ``αᵢ = acos(R/ρᵢ)``, and
θ the angle the path turns about the axis on the surface, the path unrolled onto a plane is one straight
line: ``H = a₁ + R θ + a₂`` across, ``Δz = S_z − P_z`` along the axis, so

    L = √(H² + Δz²),   T₁ at height P_z + Δz a₁/H,   T₂ at height P_z + Δz (a₁ + Rθ)/H,

exact (the straight parts and the helix T₁ → T₂ have one slope). The path turns the short way round,
or, with a ``quadrant`` (axis x or y and a sign), the way whose arc's mid-point lies on that side (the
shorter if both do, the one further on that side if neither does). It is *active* (OpenSim's rules) when

- unconstrained: the straight segment's point nearest the axis (of the infinite line, at parameter
  t ∈ (0, 1) of P → S) is closer to the axis than R;
- constrained: as unconstrained while P or S is on the quadrant's side, or also when P and S lie on
  either side of the quadrant's plane and the nearest point lies on the other side; always while both
  P and S lie on the other side;

and not when both of OpenSim's preliminary tangent points (:func:`_single_wrap_tangents`, before its tangency
iterations) lie beyond the cylinder's ends (|z| > length/2), or when P or S is inside the cylinder (ρ ≤ R;
OpenSim's ``insideRadius``: the straight segment is kept).

A cylinder that is a path's only wrap (OpenSim's ``WrapResult.singleWrap``) is not the geodesic in OpenSim
4.6: WrapCylinder then keeps its preliminary tangent points (tangent in the cross-section, their heights from a
plane construction, :func:`_single_wrap_tangents`) and joins them by a helix; ``single_wrap=True`` gives that path,
to rounding (3e-14 m against OpenSim over random segments, every quadrant). It is as long as the geodesic or
longer (by up to 0.1 mm on arm26's BRA, whose elbow moment arm changes by 1.4 %).

Sphere of radius R (OpenSim's WrapSphere): the path lies in the plane of P, S and the centre, on a great
circle: with γ the angle between P and S seen from the centre, ``θ = γ − α₁ − α₂`` the short way
(``2π − γ − α₁ − α₂`` the long way, chosen when a quadrant forbids the short arc's mid-point) and

    L = a₁ + R θ + a₂.

Active when the short-way θ > 0 (the straight segment passes closer than R to the centre, the nearest
point between P and S), or when a quadrant forbids the straight segment's nearest point.

Ellipsoid of semi-axes ``a`` (OpenSim's WrapEllipsoid). OpenSim does not compute the geodesic: the path
lies in a plane through P, S and a point c₁ of the surface, and in that plane it is the shortest path
round the ellipse the plane cuts: tangent lines and the elliptic arc between them, on c₁'s side (of the two
pairs of tangent points, the one nearer c₁, as OpenSim's tangent points are found starting from c₁). Here
the plane is chosen as OpenSim 4.6 chooses it (``hybrid`` method): with d the unit vector of P → S and k
its component of largest magnitude μ = |d_k|, c₁ is

- (μ ≥ 0.9) the point of the ellipse in the plane x_k = 0 nearest the point of the line where x_k = 0
  (faded toward the fan as that point nears the ends of the chord inside the ellipsoid, 30 % of it);
- (μ ≤ 0.7073) the point of the surface nearest ``m + v̄``, m the chord's mid-point and v̄ the mean unit
  vector from the points of the chord to their nearest surface points (the "fan", :data:`FAN_NODES`);
- in between, the surface point nearest the blend of the two by (μ − 0.7073)/(0.9 − 0.7073);

and with a quadrant, c₁'s coordinate on that axis changes sign when it lies on the other side (OpenSim
also moves it part-way back toward the plane of symmetry, "fan weight"; not done here). Unlike OpenSim,
which finds the tangent points iteratively and sums a polyline of 1 mm pieces over the arc, the tangent
points here are closed-form (the polar line of P) and the arc length is an incomplete elliptic integral of
the second kind (exact), so an ellipsoid with three equal semi-axes gives the sphere's great circle. The wrap
is active when the straight segment cuts the ellipsoid (both intersections between P and S), as in OpenSim.

Torus of tube radius r (``inner_radius``) round the circle of radius R (``outer_radius``) about z in the plane
z = 0 (OpenSim's WrapTorus). OpenSim does not wrap on the torus itself: it places an unbounded cylinder of radius r
tangent to the centre circle and wraps over it, on the side facing the torus's axis (a path through the hole):

- the point: along the infinite line P + u (S − P)/|S − P|, OpenSim's ``findClosestPoint`` solves its residual
  (Levenberg–Marquardt from u = 0, once from P and once from S), which is the derivative of the squared distance
  to the circle of radius **2R** (its residual carries a factor 2 on the circle's term), so the point it finds is
  the line's point a nearest that circle, reached downhill from each end; here the stationary points are the real
  roots of a quartic (:func:`_line_stationary_points`) and each pass takes the first one downhill of its end;
- of the two points, the one nearer the torus's centre circle (√((|a_xy| − R)² + a_z²)); with a ``quadrant``, only
  a point on that side (OpenSim's DSIGN, 0 counting as positive) qualifies, and with none the path stays straight;
- the cylinder: centred on the circle at c = R a_xy/|a_xy|, axes x from c toward the torus's axis, y = −z of the
  torus, z = x × y (the circle's tangent), length 10000 m, quadrant +x (:func:`torus_cylinder`);
- the path is the cylinder's (above) in that frame, with its rules for when it applies (a point inside the tube's
  cylinder keeps the straight segment; both points outside the +x side force the wrap through the hole).

So a path in a meridian plane wraps round the tube's circle exactly; elsewhere the length is that over the tangent
cylinder, not a torus geodesic. OpenSim's residual stops at a relative tolerance of 1e-4; the roots here are exact.

Derivatives. L is a minimum over the tangent points on the surface, so (envelope theorem) its gradient
with respect to P and S is the unit vector along the straight part: ``∂L/∂P = (P − T₁)/|P − T₁|``,
``∂L/∂S = (S − T₂)/|S − T₂|``; for the whole path (:mod:`pipeline.musculoskeletal.paths`) the tangent
points are moving points held fixed in the surface's link at their current place (their sliding on the
surface changes L only at second order). OpenSim's single-wrap length on a cylinder is not stationary in its
tangent points: its gradient is taken by complex steps through the construction (exact to rounding), and
differs from the straight parts' directions (the paths add the difference: ``paths._add_off_envelope``). Where the
wrap is inactive the result holds the straight segment (``length = |S − P|``, t1 = P, t2 = S). On an
ellipsoid L is a minimum only within the plane, which moves with P and S: the same gradient then neglects the
plane's turning, an error of the order of 1 % of the unit vector (``tests/test_wrapping.py``; 0.04 mm
median in arm26's shoulder moment arms). A torus's cylinder turns about z with P and S (by φ, the angle of c):
``d_first`` and ``d_last`` of :func:`wrap_torus` add ``∂L/∂φ ∂φ/∂P`` (∂φ by implicit differentiation of a's
stationarity), and the paths add that part in the same way, so its gradient is exact too.

Drawing. :func:`cylinder_arc`, :func:`sphere_arc`, :func:`ellipsoid_arc` and :func:`torus_arc` sample the part on
the surface of a wrapped segment (the helix, the great circle, the elliptic arc in OpenSim's plane, the helix on the
torus's cylinder) from T₁ to T₂, for the scene a study writes (:mod:`pipeline.studies.scenes`); the lengths above do
not use them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.special import ellipeinc

QUADRANT_SIDES = {"all": None, "x": (0, 1.0), "-x": (0, -1.0), "y": (1, 1.0), "-y": (1, -1.0), "z": (2, 1.0),
             "-z": (2, -1.0)}
"""OpenSim's ``quadrant`` values: the side (axis index, sign) the path must pass, None for any side."""


@dataclass(frozen=True)
class WrappedSegment:
    """One segment P → S over a surface, per frame (surface frame).

    Attributes:
        active: (n,) whether the path touches the surface.
        length: (n,) |P T₁| + surface path + |T₂ S| where active, |P S| elsewhere [m].
        surface_length: (n,) the part on the surface [m] (0 where inactive).
        t1, t2: (n, 3) tangent points [m] (P and S where inactive).
        d_first, d_last: (n, 3) ∂L/∂P and ∂L/∂S [m/m].
    """

    active: np.ndarray
    length: np.ndarray
    surface_length: np.ndarray
    t1: np.ndarray
    t2: np.ndarray
    d_first: np.ndarray
    d_last: np.ndarray


def _norm(v: np.ndarray) -> np.ndarray:
    """|v| along the last axis (np.linalg.norm's arithmetic, without its overhead on a few rows), analytic in v
    (real or complex: :func:`_single_wrap_cylinder`'s complex step; einsum: 2.2× faster than (v * v).sum(axis=-1)
    on (12000, 3))."""
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b along the last axis (np.cross's arithmetic, without its overhead on a few rows)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _unit(v: np.ndarray) -> np.ndarray:
    """v / |v| along the last axis (0 where v = 0), analytic in v as :func:`_norm`."""
    norm = _norm(v)[..., None]
    return v / np.where(norm.real > 0, norm, 1.0)


def _segment(P, S, active, t1, t2, surface_length) -> WrappedSegment:
    """The result from the tangent points where ``active``; the straight segment elsewhere."""
    t1 = np.where(active[:, None], t1, S)
    t2 = np.where(active[:, None], t2, P)
    surface_length = np.where(active, surface_length, 0.0)
    first = P - t1
    last = S - t2
    n_first = _norm(first)
    straight = _norm(S - P)
    length = np.where(active, n_first + surface_length + _norm(last), straight)
    d_first = _unit(first)
    d_last = np.where(active[:, None], _unit(last), -d_first)
    return WrappedSegment(active, length, surface_length, np.where(active[:, None], t1, P),
                          np.where(active[:, None], t2, S), d_first, d_last)


def _nearest_on_line(P, S, axis_mask):
    """Parameter t of the point of the line P + t(S − P) nearest the axis (``axis_mask`` zeroes the axis
    component: the cylinder) or the origin (all components: the sphere), and that point."""
    p, d = P * axis_mask, (S - P) * axis_mask
    dd = np.maximum((d * d).sum(axis=1), 1e-300)
    t = -(p * d).sum(axis=1) / dd
    return t, P + t[:, None] * (S - P)


def _activity(P, S, near, t, radius, axis_mask, quadrant):
    """OpenSim's rule for a wrap to apply (module docstring)."""
    nearest = near * axis_mask
    hits = ((nearest * nearest).sum(axis=1) < radius * radius) & (t > 0.0) & (t < 1.0)
    if quadrant is None:
        return hits
    axis, sign = quadrant
    p_side, s_side = np.sign(P[:, axis]) == sign, np.sign(S[:, axis]) == sign
    across = (np.sign(P[:, axis]) != np.sign(S[:, axis])) & (np.sign(near[:, axis]) != sign)
    return np.where(p_side | s_side, hits | across, True)


def wrap_cylinder(P: np.ndarray, S: np.ndarray, radius: float, length: float,
                  quadrant: tuple[int, float] | None = None, single_wrap: bool = False) -> WrappedSegment:
    """The path P → S over the cylinder of ``radius`` [m] and ``length`` [m] along z (module docstring); P, S
    (n, 3) [m] in the cylinder's frame. The shortest path (the helix geodesic), or, with ``single_wrap`` (the
    cylinder is the path's only wrap), OpenSim's tangent points of a single wrap (:func:`_single_wrap_tangents`)
    with the exact gradient of that length."""
    P, S = np.atleast_2d(np.asarray(P, float)), np.atleast_2d(np.asarray(S, float))
    if single_wrap:
        return _single_wrap_cylinder(P, S, float(radius), float(length), quadrant)
    R = float(radius)
    rho1, rho2 = np.hypot(P[:, 0], P[:, 1]), np.hypot(S[:, 0], S[:, 1])
    outside = (rho1 > R) & (rho2 > R)
    rho1, rho2 = np.where(outside, rho1, 2 * R), np.where(outside, rho2, 2 * R)
    a1, a2 = np.sqrt(rho1**2 - R**2), np.sqrt(rho2**2 - R**2)
    al1, al2 = np.arccos(R / rho1), np.arccos(R / rho2)
    phi1, phi2 = np.arctan2(P[:, 1], P[:, 0]), np.arctan2(S[:, 1], S[:, 0])
    ccw = np.mod(phi2 - phi1, 2 * np.pi)                       # the angle from P to S turning positively
    turn = {1.0: ccw - al1 - al2, -1.0: 2 * np.pi - ccw - al1 - al2}
    if quadrant is None or quadrant[0] == 2:
        sense = np.where(turn[1.0] <= turn[-1.0], 1.0, -1.0)
    else:
        axis, sign = quadrant
        trig = np.cos if axis == 0 else np.sin
        side = {s: sign * trig(phi1 + s * (al1 + np.mod(turn[s], 2 * np.pi) / 2)) for s in (1.0, -1.0)}
        shorter = np.where(np.mod(turn[1.0], 2 * np.pi) <= np.mod(turn[-1.0], 2 * np.pi), 1.0, -1.0)
        either = np.where(side[1.0] >= side[-1.0], 1.0, -1.0)
        sense = np.where((side[1.0] > 0) & (side[-1.0] > 0), shorter, either)
    theta = np.mod(np.where(sense > 0, turn[1.0], turn[-1.0]), 2 * np.pi)
    H = a1 + R * theta + a2
    dz = S[:, 2] - P[:, 2]
    b1, b2 = phi1 + sense * al1, phi1 + sense * (al1 + theta)
    z1, z2 = P[:, 2] + dz * a1 / H, P[:, 2] + dz * (a1 + R * theta) / H
    t1 = np.stack([R * np.cos(b1), R * np.sin(b1), z1], axis=1)
    t2 = np.stack([R * np.cos(b2), R * np.sin(b2), z2], axis=1)
    # OpenSim applies the end rule to its tangent points before its tangency iterations: without a quadrant, the
    # geodesic's in the cross-section at P's and S's heights, slid onto the apex plane
    # (they stay within |Δz| of the ends' heights: only frames that may reach beyond the cylinder's ends are slid)
    if quadrant is None or quadrant[0] == 2:
        within = np.ones(len(P), dtype=bool)
        f = np.flatnonzero(np.maximum(np.abs(P[:, 2]), np.abs(S[:, 2])) + np.abs(dz) > 0.5 * float(length))
        first = np.stack([t1[f, 0], t1[f, 1], P[f, 2]], axis=1)
        second = np.stack([t2[f, 0], t2[f, 1], S[f, 2]], axis=1)
        _slide_onto_apex_plane(P[f], S[f], rho1[f], rho2[f], first, second, R, np.zeros(len(f), dtype=bool))
        within[f] = _within_ends(first[:, 2], second[:, 2], length)
    else:
        first, second, *_ = _single_wrap_tangents(P, S, R, quadrant)
        within = _within_ends(first[:, 2].real, second[:, 2].real, length)
    active = outside & within & _cylinder_activity(P, S, R, quadrant)
    return _segment(P, S, active, t1, t2, np.hypot(R * theta, dz * R * theta / H))


def _within_ends(z1, z2, length):
    """OpenSim's cylinder-end rule: a wrap applies unless both tangent points lie beyond the ends."""
    half = 0.5 * float(length)
    return (np.abs(z1) <= half) | (np.abs(z2) <= half)


def _cylinder_activity(P, S, R, quadrant):
    """OpenSim's rule for a cylinder wrap to apply, before the end rule (module docstring)."""
    mask = np.array([1.0, 1.0, 0.0])
    t, near = _nearest_on_line(P, S, mask)
    return _activity(P, S, near, t, R, mask, quadrant)


def _side(x, sign):
    """Whether x lies on the quadrant's side, with OpenSim's DSIGN (0 counts as positive)."""
    return np.where(x >= 0, 1.0, -1.0) == sign


def _angle(y, x):
    """atan2(y, x) [rad], extended to complex y, x to first order in their imaginary parts."""
    if not (np.iscomplexobj(y) or np.iscomplexobj(x)):
        return np.arctan2(y, x)
    r2 = (x.real**2 + y.real**2)
    return np.arctan2(y.real, x.real) + 1j * (x.real * np.imag(y) - y.real * np.imag(x)) / np.where(r2 > 0, r2, 1.0)


def _single_wrap_tangents(P, S, R, quadrant):
    """OpenSim's WrapCylinder::wrapLine up to ``_make_spiral_path``, in the cylinder's frame, for P, S (f, 3) outside
    the cylinder: the tangent points T₁, T₂ (f, 3), the turn θ (f,) [rad] about the axis between them, and the
    sine of :func:`_slide_onto_apex_plane`. For a path
    with one wrap (GeometryPath sets ``WrapResult.singleWrap`` when the path has one PathWrap) they are OpenSim's:
    ``_make_spiral_path`` then skips ``_adjust_tangent_point``; for several, OpenSim's end rule is applied to them.

    1. In the cross-section, the two tangent points from P (angles φ₁ ± α₁, α₁ = acos(R/ρ₁), at P's height) and
       from S (φ₂ ± α₂, at S's height); one from each: without a quadrant, the pair closest in angle; with one, the
       pair and the side (near or far) given by which candidates lie on the quadrant's side, case by case as in
       wrapLine, the long way round when ((T₁ − P) + (T₂ − S))·((T₁ − p₁₁) + (T₂ − p₂₂)) < 0, p₁₁ and p₂₂ the
       points of the axis at P's and S's heights.
    2. The apex: M = P + ρ₁/(ρ₁ + ρ₂) (S − P) on the straight segment; the point of the cylinder at M's height in
       the plane of P, S and the axis point there, the one nearer M (the farther for a far-side wrap).
    3. Each tangent point slides along the cylinder (in z) onto the plane of P, S and the apex, where that brings
       its height nearer the other end's (T₁'s nearer S's than P's is, T₂'s nearer P's than S's is).
    4. θ the angle from T₁ to T₂ about the axis, in [−π, π] (4.6's atan2 in ``_make_spiral_path``), and the part
       on the surface the helix of length √((R θ)² + Δz²); the long way round, 2π − θ: a full turn more than the
       short way when θ < 0 (so OpenSim 4.6).
    The straight parts are tangent in the cross-section but not in z, so L is not stationary in the tangent
    points. Everything is analytic in P and S between OpenSim's case distinctions (decided on the real parts):
    complex P, S give the derivatives (:func:`_single_wrap_cylinder`)."""
    rho1, rho2 = _norm(P[:, :2]), _norm(S[:, :2])
    phi1, phi2 = _angle(P[:, 1], P[:, 0]), _angle(S[:, 1], S[:, 0])
    al1 = np.arccos(np.where(rho1.real > R, R / rho1, 1.0))
    al2 = np.arccos(np.where(rho2.real > R, R / rho2, 1.0))
    first = {"a": phi1 + al1, "b": phi1 - al1}
    second = {"a": phi2 + al2, "b": phi2 - al2}
    long = np.zeros(len(P), dtype=bool)
    if quadrant is None or quadrant[0] == 2:
        pairs = [("a", "a"), ("a", "b"), ("b", "a"), ("b", "b")]
        best = np.argmax([np.cos((first[i] - second[j]).real) for i, j in pairs], axis=0)   # the first of equals
        sense = np.choose(best, [0.0, 1.0, -1.0, 0.0])                # (a, b) turns positively, (b, a) negatively
        b1 = np.choose(best, [first[i] for i, _ in pairs])
        b2 = np.choose(best, [second[j] for _, j in pairs])
        far = np.zeros(len(P), dtype=bool)
    else:
        axis, sign = quadrant
        trig = np.cos if axis == 0 else np.sin
        on1a, on1b = _side(trig(first["a"].real), sign), _side(trig(first["b"].real), sign)
        on2a, on2b = _side(trig(second["a"].real), sign), _side(trig(second["b"].real), sign)
        gap = {pair: np.arccos(np.clip(np.cos((first[pair[0]] - second[pair[1]]).real), -1.0, 1.0))
               for pair in ("ab", "ba")}
        closer = gap["ab"] > gap["ba"]                                  # OpenSim's alpha > beta
        # (T₁b, T₂a) or (T₁a, T₂b), and the far side, case by case as in wrapLine
        ba = np.where(on1a & on1b, on2a, np.where(on1a, False, np.where(on1b, True, on2a | (~on2b & ~closer))))
        far = np.where(~on1a & ~on1b & ~on2a & ~on2b, True, np.where(ba, ~closer, closer))
        b1 = np.where(ba, first["b"], first["a"])
        b2 = np.where(ba, second["a"], second["b"])
        sense = np.where(ba, -1.0, 1.0)
    t1 = np.stack([R * np.cos(b1), R * np.sin(b1), P[:, 2]], axis=1)
    t2 = np.stack([R * np.cos(b2), R * np.sin(b2), S[:, 2]], axis=1)
    if quadrant is not None and quadrant[0] != 2:
        p11, p22 = P * np.array([0.0, 0.0, 1.0]), S * np.array([0.0, 0.0, 1.0])
        long = (((t1 - P) + (t2 - S)) * ((t1 - p11) + (t2 - p22))).sum(axis=1).real < 0.0
    sine = _slide_onto_apex_plane(P, S, rho1, rho2, t1, t2, R, far)
    turn = b2 - b1
    turn = turn - 2 * np.pi * np.round(turn.real / (2 * np.pi))             # T₁ to T₂ about +z, in [−π, π]
    # |turn| as OpenSim's, its sign taken from the pair's sense where it has one (so that it does not flip with
    # the rounding of a turn of ±π, where the pair changes: the derivative would)
    along = np.mod((sense * (b2 - b1)).real, 2 * np.pi)
    size = np.where(sense != 0, sense * (b2 - b1) - (sense * (b2 - b1)).real + along,
                    np.where(turn.real >= 0, 1.0, -1.0) * turn)
    return t1, t2, np.where(long, 2 * np.pi - turn, size), sine


def _slide_onto_apex_plane(P, S, rho1, rho2, t1, t2, R, far):
    """Steps 2–3 of :func:`_single_wrap_tangents`: the heights of the tangent points t1, t2 (f, 3; changed in place)
    slid onto the plane of P, S and the apex; ρ₁, ρ₂ the distances of P and S from the axis, ``far`` (f,) bool.
    Returns (f,) the sine of the angle P, S make at the axis point, which fixes the apex's side (0 when the
    segment passes through the axis: there the apex, and so the heights, turn about P → S within 1e-8 of it)."""
    M = P + (rho1 / (rho1 + rho2))[:, None] * (S - P)
    axis_point = M * np.array([0.0, 0.0, 1.0])
    across = _cross(_unit(P - axis_point), _unit(S - axis_point))
    normal = _unit(across)
    vertical = _unit(_cross(np.array([0.0, 0.0, 1.0]), normal))
    near_plus = _norm(M - (axis_point + R * vertical)).real < _norm(M - (axis_point - R * vertical)).real
    apex = axis_point + R * np.where(near_plus != far, 1.0, -1.0)[:, None] * vertical
    plane = _unit(_cross(_unit(P - apex), _unit(S - apex)))
    offset = -(P * plane).sum(axis=1)
    for t, own, other in ((t1, P[:, 2], S[:, 2]), (t2, S[:, 2], P[:, 2])):
        crossing = np.abs(20.0 * plane[:, 2].real) >= 1e-5              # OpenSim's segment ±10 m along the axis
        z = -(offset + plane[:, 0] * t[:, 0] + plane[:, 1] * t[:, 1]) / np.where(crossing, plane[:, 2], 1.0)
        slide = crossing & (np.abs((z - t[:, 2]).real) <= 10.0) & ((z - other).real ** 2 < (own - other).real ** 2)
        t[:, 2] = np.where(slide, z, t[:, 2])
    return _norm(across).real


DEGENERATE_APEX = 1e-7
"""Below this sine (:func:`_slide_onto_apex_plane`) the single-wrap gradient is the straight parts' directions: the
segment then passes within 1e-7 of the axis, where OpenSim's heights turn with the apex over an elbow angle of
1e-7° (BRA at −1.953°), changing L by under 1e-9 m with a derivative of up to 24 m (its exact value there would
stall an integrator); it is where the wrap changes side, and its moment arm jumps anyway."""


COMPLEX_STEP = 1e-30
"""[m] The imaginary step of the complex-step derivatives of a single wrap's length: ∂L/∂x = Im L(x + i h)/h,
exact to rounding (no difference is taken)."""


def _single_wrap_cylinder(P, S, R, length, quadrant):
    """:func:`wrap_cylinder` with ``single_wrap``: OpenSim's tangent points and length (:func:`_single_wrap_tangents`)
    and the gradient of that length, which is not stationary in the tangent points (so not the straight parts'
    directions), by complex steps of :data:`COMPLEX_STEP` in each coordinate of P and S, evaluated together at the
    frames where the wrap is active (elsewhere the straight segment's)."""
    outside = (np.hypot(P[:, 0], P[:, 1]) > R) & (np.hypot(S[:, 0], S[:, 1]) > R)
    t1, t2, theta, sine = _single_wrap_tangents(P, S, R, quadrant)
    active = outside & _within_ends(t1[:, 2], t2[:, 2], length) & _cylinder_activity(P, S, R, quadrant)
    segment = _segment(P, S, active, t1, t2, np.hypot(R * theta, t2[:, 2] - t1[:, 2]))
    exact = np.flatnonzero(active & (sine >= DEGENERATE_APEX))
    d_first, d_last = segment.d_first, segment.d_last
    if len(exact):
        n = len(exact)
        steps = 1j * COMPLEX_STEP * np.eye(6)
        Ps = (P[exact][None] + steps[:, None, :3]).reshape(-1, 3)
        Ss = (S[exact][None] + steps[:, None, 3:]).reshape(-1, 3)
        c1, c2, c_theta, _ = _single_wrap_tangents(Ps, Ss, R, quadrant)
        L = _norm(Ps - c1) + np.sqrt((R * c_theta) ** 2 + (c2[:, 2] - c1[:, 2]) ** 2) + _norm(Ss - c2)
        gradient = (L.imag / COMPLEX_STEP).reshape(6, n).T                      # (n, 6): ∂L/∂P, ∂L/∂S
        d_first, d_last = d_first.copy(), d_last.copy()
        d_first[exact], d_last[exact] = gradient[:, :3], gradient[:, 3:]
    return WrappedSegment(segment.active, segment.length, segment.surface_length, segment.t1, segment.t2,
                          d_first, d_last)


def wrap_sphere(P: np.ndarray, S: np.ndarray, radius: float,
                quadrant: tuple[int, float] | None = None) -> WrappedSegment:
    """The shortest path P → S over the sphere of ``radius`` [m] at the origin (a great circle; module
    docstring); P, S (n, 3) [m] in the sphere's frame."""
    P, S = np.atleast_2d(np.asarray(P, float)), np.atleast_2d(np.asarray(S, float))
    R = float(radius)
    rho1, rho2 = _norm(P), _norm(S)
    outside = (rho1 > R) & (rho2 > R)
    rho1, rho2 = np.where(outside, rho1, 2 * R), np.where(outside, rho2, 2 * R)
    al1, al2 = np.arccos(R / rho1), np.arccos(R / rho2)
    normal = _cross(P, S)
    sin_g = _norm(normal)
    gamma = np.arctan2(sin_g, (P * S).sum(axis=1))
    planar = sin_g > 1e-14 * rho1 * rho2
    e1 = P / rho1[:, None]
    e2 = _cross(np.where(planar[:, None], normal, [[0.0, 0.0, 1.0]]) / np.where(planar, sin_g, 1.0)[:, None], e1)
    short = gamma - al1 - al2
    sense = np.ones_like(gamma)
    if quadrant is not None:
        axis, sign = quadrant
        mid = al1 + short / 2
        forbidden = sign * (np.cos(mid) * e1[:, axis] + np.sin(mid) * e2[:, axis]) < 0.0
        sense = np.where(forbidden, -1.0, 1.0)
    theta = np.where(sense > 0, short, 2 * np.pi - gamma - al1 - al2)
    b1, b2 = sense * al1, sense * (al1 + theta)
    t1 = R * (np.cos(b1)[:, None] * e1 + np.sin(b1)[:, None] * e2)
    t2 = R * (np.cos(b2)[:, None] * e1 + np.sin(b2)[:, None] * e2)
    t, near = _nearest_on_line(P, S, np.ones(3))
    active = outside & planar & _activity(P, S, near, t, R, np.ones(3), quadrant) & (theta > 0.0)
    return _segment(P, S, active, t1, t2, R * theta)


FAN_NODES = 24
"""The fan's mean unit vector over the chord: Gauss–Legendre nodes (OpenSim sums 298 evenly spaced samples,
i/300, i = 1 … 298: the same mean to O(1/300), at a twelfth of the cost)."""

FAN_BLEND = (0.7073, 0.9)
"""|d_k| below which c₁ comes from the fan alone, above which from the axis plane alone (OpenSim's)."""

AXIS_PLANE_FADE = 0.3
"""The share of the chord at either end over which the axis-plane c₁ fades into the fan (OpenSim's)."""

ROUNDING = 4 * np.finfo(float).eps
"""A Newton step of :func:`nearest_on_ellipsoid` this small relative to t is rounding: the root is found."""

_FAN_NODES, _FAN_WEIGHTS = np.polynomial.legendre.leggauss(FAN_NODES)
_FAN_NODES = 0.5 * (1 + _FAN_NODES)


def nearest_on_ellipsoid(u: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The points (…, d) of the ellipsoid (or ellipse, d = 2) Σ (x_i/a_i)² = 1 nearest the points u (…, d).

    x_i = a_i² u_i/(t + a_i²) with t the root of F(t) = Σ a_i² u_i²/(t + a_i²)² = 1 in (−min a_i², ∞), where
    F decreases: Newton's method on F^(−1/2) = 1 (nearly linear near the pole, where F is not) from
    t₀ = −a_min² + a_min |u_min| (left of the root), each point until its step is below 1e-15 of a_min² or
    within rounding of t (:data:`ROUNDING`), kept within the interval. A point inside on the plane u_min = 0
    with no root there (t = −a_min²) has two nearest points, x_min = ±a_min √(1 − Σ_{j≠min} (x_j/a_j)²): the
    + one is returned."""
    shape = u.shape
    u = u.reshape(-1, shape[-1])
    a2 = a * a
    k = int(np.argmin(a))
    pole = -a2[k]
    t = pole + a[k] * np.maximum(np.abs(u[:, k]), 1e-12 * a[k])
    todo = np.arange(len(u))
    a2u2 = (a2 * u**2).T.copy()                                # (d, n): rows contiguous, summed row by row
    a2_column = a2[:, None]
    for _ in range(100):
        every = len(todo) == len(u)
        tt, numerator = (t, a2u2) if every else (t[todo], a2u2[:, todo])
        inverse = 1.0 / (tt + a2_column)
        terms = numerator * inverse
        terms *= inverse
        F = terms.sum(axis=0)
        terms *= inverse
        dF = -2.0 * terms.sum(axis=0)
        root = F ** -0.5
        phi, dphi = root - 1.0, -0.5 * root * dF / F
        new = tt - phi / np.where(dphi > 0, dphi, np.inf)
        new = np.where(new > pole, new, 0.5 * (tt + pole))
        # converged: a step below 1e-15 of a_min², or within rounding of t itself (a far point: t ≫ a_min²)
        going = np.abs(new - tt) > np.maximum(1e-15 * a2[k], ROUNDING * np.abs(new))
        if every:
            t = new
        else:
            t[todo] = new
        todo = todo[going]
        if not len(todo):
            break
    x = a2 * u / (t[:, None] + a2)
    off = np.abs(((x / a) ** 2).sum(axis=-1) - 1.0) > 1e-9
    if off.any():                                              # the degenerate case: t = −a_min²
        others = [j for j in range(len(a)) if j != k]
        rows = np.zeros((int(off.sum()), len(a)))
        gap = a2[others] - a2[k]                               # 0 along another shortest axis: any point
        rows[:, others] = np.divide(a2[others] * u[off][:, others], gap, out=np.zeros((len(rows), len(others))),
                                    where=gap > 0)
        rows[:, k] = a[k] * np.sqrt(np.maximum(0.0, 1.0 - ((rows[:, others] / a[others]) ** 2).sum(axis=-1)))
        x[off] = rows
    return x.reshape(shape)


def _plane_point(P, S, a, quadrant):
    """c₁ (n, 3): the surface point that fixes the plane of an ellipsoid wrap (module docstring), from the
    chord's ends r₁, r₂ and P → S."""
    d = S - P
    A = ((d / a) ** 2).sum(axis=1)
    B = 2 * ((d / a) * (P / a)).sum(axis=1)
    C = ((P / a) ** 2).sum(axis=1) - 1.0
    root = np.sqrt(np.maximum(B * B - 4 * A * C, 0.0))
    r1 = P + ((-B - root) / (2 * A))[:, None] * d
    r2 = P + ((-B + root) / (2 * A))[:, None] * d
    chord = r2 - r1
    mu = np.abs(d) / _norm(d)[:, None]
    k = np.argmax(mu, axis=1)
    rows = np.arange(len(P))
    t = -r1[rows, k] / np.where(chord[rows, k] == 0, 1e-300, chord[rows, k])
    sv = r1 + t[:, None] * chord
    fade = np.clip(np.minimum(t, 1 - t) / AXIS_PLANE_FADE, 0.0, 1.0)
    mu_k = mu[rows, k]
    mu_k = np.where(mu_k > FAN_BLEND[0], FAN_BLEND[0] + fade * (mu_k - FAN_BLEND[0]), mu_k)
    w = np.clip((mu_k - FAN_BLEND[0]) / (FAN_BLEND[1] - FAN_BLEND[0]), 0.0, 1.0)
    axis_plane = np.zeros_like(P)                              # needed where w > 0
    for axis in range(3):
        rest = [i for i in range(3) if i != axis]
        on = (k == axis) & (w > 0.0)
        if not on.any():
            continue
        axis_plane[on, axis] = sv[on, axis]
        axis_plane[np.ix_(on, rest)] = nearest_on_ellipsoid(sv[np.ix_(on, rest)], a[rest])
    c1 = axis_plane                                            # w = 1: the axis plane alone
    fanned = np.flatnonzero(w < 1.0)
    if len(fanned):                                            # the fan (each point's own: a subset is exact)
        r1f, chord_f = r1[fanned], chord[fanned]
        points = r1f[:, None] + _FAN_NODES[None, :, None] * chord_f[:, None]
        blades = (_unit(nearest_on_ellipsoid(points, a) - points) * _FAN_WEIGHTS[None, :, None]).sum(axis=1)
        fan = nearest_on_ellipsoid(0.5 * (r1f + r2[fanned]) + _unit(blades), a)
        wf = w[fanned, None]
        blend = wf[:, 0] > 0.0
        fan[blend] = nearest_on_ellipsoid(wf[blend] * axis_plane[fanned[blend]] + (1 - wf[blend]) * fan[blend], a)
        c1[fanned] = fan
    if quadrant is not None:
        axis, sign = quadrant
        wrong = ~_side(c1[:, axis], sign)
        # OpenSim's fan weight: 1 − w (at most 1), the flipped coordinate pulled that share of the way to the plane
        # of symmetry, then back onto the surface
        fan_weight = np.minimum(1.0 - (mu_k - FAN_BLEND[0]) / (FAN_BLEND[1] - FAN_BLEND[0]), 1.0)
        pulled = wrong & (fan_weight > 0.0)
        c1[:, axis] = np.where(wrong, -c1[:, axis] * np.where(pulled, 1.0 - fan_weight, 1.0), c1[:, axis])
        if pulled.any():
            c1[pulled] = nearest_on_ellipsoid(c1[pulled], a)
    return c1


def _arc_length(A1, A2, start, span):
    """Length of the ellipse (A1 cos τ, A2 sin τ) from τ = start over ``span`` [rad] (either sign): with the
    speed A2 √(1 − m sin² τ), m = 1 − (A1/A2)² (m < 0 where A1 > A2), it is A2 |E(start + span | m) − E(start | m)|,
    E the incomplete elliptic integral of the second kind (:func:`scipy.special.ellipeinc`)."""
    m = 1.0 - (A1 / A2) ** 2
    return A2 * np.abs(ellipeinc(start + span, m) - ellipeinc(start, m))


class _Section:
    """The ellipse a plane cuts from the ellipsoid of semi-axes ``a`` (3,), per frame: the plane through the
    surface points ``c`` (f, 3) spanned by the orthonormal columns of ``E`` (f, 3, 2). ``origin`` (f, 3): its
    centre; ``frame`` (f, 3, 2): its in-plane axes; ``A1``, ``A2`` (f,): its semi-axes along them [m]."""

    def __init__(self, c, E, a):
        D = 1.0 / (a * a)
        M = np.einsum("fia,i,fib->fab", E, D, E)
        g = np.einsum("fia,i,fi->fa", E, D, c)
        centre = -np.linalg.solve(M, g[..., None])[..., 0]
        k = (g * -centre).sum(axis=1)                                        # gᵀ M⁻¹ g (c on the surface)
        lam, V = np.linalg.eigh(M)
        self.A1, self.A2 = np.sqrt(k / lam[:, 0]), np.sqrt(k / lam[:, 1])
        self.frame = np.einsum("fia,fab->fib", E, V)
        self.origin = c + np.einsum("fia,fa->fi", E, centre)

    def coords(self, x):
        """The point x (f, 3) of the plane in the ellipse's unit-circle coordinates (x/A1, y/A2)."""
        xi = np.einsum("fib,fi->fb", self.frame, x - self.origin)
        return xi[:, 0] / self.A1, xi[:, 1] / self.A2

    def point(self, tau):
        """The points (f, 3) of the ellipse at the parameters ``tau`` (f,) [rad]."""
        return self.origin + self.frame[:, :, 0] * (self.A1 * np.cos(tau))[:, None] + \
            self.frame[:, :, 1] * (self.A2 * np.sin(tau))[:, None]

    def velocity(self, tau):
        """d point / d tau (f, 3) [m/rad]."""
        return self.frame[:, :, 1] * (self.A2 * np.cos(tau))[:, None] - \
            self.frame[:, :, 0] * (self.A1 * np.sin(tau))[:, None]


def wrap_ellipsoid(P: np.ndarray, S: np.ndarray, dimensions, quadrant: tuple[int, float] | None = None
                   ) -> WrappedSegment:
    """The shortest path P → S over the ellipsoid of semi-axes ``dimensions`` [m] at the origin within
    OpenSim's plane (module docstring); P, S (n, 3) [m] in the ellipsoid's frame."""
    P, S = np.atleast_2d(np.asarray(P, float)), np.atleast_2d(np.asarray(S, float))
    a = np.asarray(dimensions, float)
    n = len(P)
    d = S - P
    A = ((d / a) ** 2).sum(axis=1)
    A = np.where(A > 0, A, np.inf)                                          # P = S: no wrap
    B = 2 * ((d / a) * (P / a)).sum(axis=1)
    C = ((P / a) ** 2).sum(axis=1) - 1.0
    disc = B * B - 4 * A * C
    root = np.sqrt(np.maximum(disc, 0.0))
    l1, l2 = (-B - root) / (2 * A), (-B + root) / (2 * A)
    outside = (C > 0) & (((S / a) ** 2).sum(axis=1) > 1.0)
    active = outside & (disc > 0) & (l1 > 0) & (l1 < 1) & (l2 > 0) & (l2 < 1)
    t1, t2, surface = S.copy(), P.copy(), np.zeros(n)
    if active.any():
        f = np.flatnonzero(active)
        p, s_ = P[f], S[f]
        c1 = _plane_point(p, s_, a, quadrant)
        normal = _unit(_cross(s_ - p, c1 - p))
        e1 = _unit(c1 - p - ((c1 - p) * normal).sum(axis=1, keepdims=True) * normal)
        e2 = _cross(normal, e1)
        section = _Section(c1, np.stack([e1, e2], axis=2), a)
        point = section.point
        (u1, v1), (u2, v2) = section.coords(p), section.coords(s_)
        options = []
        for sense in (1.0, -1.0):
            # the tangent points from P and S: where their polar lines cut the ellipse
            b1 = np.arctan2(v1, u1) + sense * np.arccos(np.minimum(1.0, 1.0 / np.hypot(u1, v1)))
            b2 = np.arctan2(v2, u2) - sense * np.arccos(np.minimum(1.0, 1.0 / np.hypot(u2, v2)))
            near = _norm(point(b1) - c1) + _norm(point(b2) - c1)
            options.append((b1, b2, near))
        (b1p, b2p, nearp), (b1m, b2m, nearm) = options
        plus = nearp <= nearm
        b1, b2, sense = np.where(plus, b1p, b1m), np.where(plus, b2p, b2m), np.where(plus, 1.0, -1.0)
        t1[f], t2[f] = point(b1), point(b2)
        surface[f] = _arc_length(section.A1, section.A2, b1, sense * np.mod(sense * (b2 - b1), 2 * np.pi))
    return _segment(P, S, active, t1, t2, surface)


TORUS_CYLINDER_LENGTH = 10000.0
"""[m] The length of the cylinder a torus wrap is computed on (OpenSim's ``CYL_LENGTH``: in effect unbounded)."""


def _dsign(x: np.ndarray) -> np.ndarray:
    """+1 for x ≥ 0, −1 below (OpenSim's ``DSIGN``: 0 counts as positive)."""
    return np.where(x >= 0.0, 1.0, -1.0)


def _line_stationary_points(P, n, radius):
    """(f, 4) [m]: the parameters u of the points P + u n (n unit) of each line where the squared distance to the
    circle of ``radius`` about the z axis in the plane z = 0 is stationary (NaN for fewer than 4). With
    b = P·n, c₃ = P_xy·n_xy, c₄ = |n_xy|², ρ(u)² = c₄u² + 2c₃u + |P_xy|², the condition
    (u + b) ρ(u) = radius (c₄u + c₃) squared is a quartic, solved as the eigenvalues of its companion matrix;
    its real roots are polished by Newton's method on it and those of the squaring only (u + b and c₄u + c₃ of
    opposite signs) dropped."""
    b = (P * n).sum(axis=1)
    c3 = (P[:, :2] * n[:, :2]).sum(axis=1)
    c4 = (n[:, :2] ** 2).sum(axis=1)
    c5 = (P[:, :2] ** 2).sum(axis=1)
    k = radius**2
    c4s = np.where(c4 > 1e-300, c4, 1.0)
    coefficients = np.stack([2 * c3 + 2 * b * c4, c5 + 4 * b * c3 + b * b * c4 - k * c4 * c4,
                             2 * b * c5 + 2 * b * b * c3 - 2 * k * c3 * c4, b * b * c5 - k * c3 * c3], axis=1)
    coefficients /= c4s[:, None]
    companion = np.zeros((len(P), 4, 4))
    companion[:, 0, :] = -coefficients
    companion[:, 1, 0] = companion[:, 2, 1] = companion[:, 3, 2] = 1.0
    roots = np.linalg.eigvals(companion)
    scale = np.abs(roots).max(axis=1, keepdims=True) + np.sqrt(c5 + b * b)[:, None] + radius
    u = np.where(np.abs(roots.imag) <= 1e-6 * scale, roots.real, np.nan)

    def quartic(v):                                                  # its value and slope (Horner)
        value, slope = np.ones_like(v), np.zeros_like(v)
        for a in coefficients.T:
            value, slope = value * v + a[:, None], slope * v + value
        return value, slope

    for _ in range(3):                              # Newton's steps, each kept only where it lowers |value|
        value, slope = quartic(u)
        step = u - value / np.where(slope != 0, slope, 1.0)
        u = np.where(np.abs(quartic(step)[0]) < np.abs(value), step, u)
    # roots of the squaring: u + b and c₄u + c₃ of opposite signs (both 0 at a double root, where they meet)
    u = np.where((u + b[:, None]) * (c4[:, None] * u + c3[:, None]) < -1e-12 * scale**2, np.nan, u)
    parallel = c4 <= 1e-24                                           # along z: ρ is constant, one root u = −b
    return np.where(parallel[:, None], np.stack([-b] + [np.full_like(b, np.nan)] * 3, axis=1), u)


def _half_slope(P, n, u, radius):
    """(f,) half the derivative in u of the squared distance from P + u n to the circle of ``radius`` about z."""
    x = P + u[:, None] * n
    rho = np.sqrt(np.maximum((x[:, :2] ** 2).sum(axis=1), 1e-300))
    return (x * n).sum(axis=1) - radius * (x[:, :2] * n[:, :2]).sum(axis=1) / rho


def _descent_root(u: np.ndarray, start: np.ndarray, slope: np.ndarray) -> np.ndarray:
    """(f,) the stationary point of ``u`` (f, 4) first reached from ``start`` (f,) going downhill (``slope``: the
    sign of the derivative at ``start``), NaN if none."""
    ahead = np.where(slope[:, None] < 0, np.where(u > start[:, None], u, np.inf),
                     np.where(u < start[:, None], -u, np.inf))
    first = np.min(np.where(np.isnan(ahead), np.inf, ahead), axis=1)
    return np.where(np.isfinite(first), np.where(slope < 0, first, -first), np.nan)


def _torus_placement(P, S, outer_radius, quadrant):
    """OpenSim's ``findClosestPoint`` for P → S (n, 3): ``found`` (n,), the point ``a`` (n, 3) [m] of the line
    and its parameter ``t`` (n,) along S − P (a = P + t (S − P)) that places the cylinder (module docstring)."""
    d = S - P
    span = np.linalg.norm(d, axis=1)
    n = d / np.where(span > 0, span, 1.0)[:, None]
    K = 2.0 * outer_radius
    u = _line_stationary_points(P, n, K)
    ends = [_descent_root(u, v, np.sign(_half_slope(P, n, v, K))) for v in (np.zeros(len(P)), span)]
    points = [P + np.nan_to_num(e)[:, None] * n for e in ends]
    far = [np.where(np.isnan(e), np.inf, np.hypot(np.hypot(a[:, 0], a[:, 1]) - outer_radius, a[:, 2]))
           for e, a in zip(ends, points)]
    if quadrant is not None:
        axis, sign = quadrant
        far = [np.where(_dsign(a[:, axis]) == sign, f, np.inf) for a, f in zip(points, far)]
    second = far[1] < far[0]
    a = np.where(second[:, None], points[1], points[0])
    t = np.nan_to_num(np.where(second, ends[1], ends[0])) / np.where(span > 0, span, 1.0)
    found = (span > 0) & np.isfinite(np.minimum(far[0], far[1])) & (np.hypot(a[:, 0], a[:, 1]) > 0)
    return found, a, t


def _cylinder_frame(a, outer_radius):
    """The centre c (n, 3) on the torus's centre circle at the angle of ``a`` and the rotation E (n, 3, 3) of
    :func:`torus_cylinder`."""
    phi = np.arctan2(a[:, 1], a[:, 0])
    cos, sin, zero = np.cos(phi), np.sin(phi), np.zeros(len(a))
    c = outer_radius * np.stack([cos, sin, zero], axis=1)
    E = np.stack([np.stack([-cos, -sin, zero], axis=1), np.tile([0.0, 0.0, -1.0], (len(a), 1)),
                  np.stack([sin, -cos, zero], axis=1)], axis=1)
    return c, E


def torus_cylinder(P: np.ndarray, S: np.ndarray, outer_radius: float, quadrant: tuple[int, float] | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where OpenSim's WrapTorus puts the cylinder it wraps on, per frame, for P → S (n, 3) [m] in the torus's
    frame (module docstring): ``found`` (n,), the centre ``c`` (n, 3) [m] on the torus's centre circle and the
    rotation ``E`` (n, 3, 3) whose rows are the cylinder's x (from c toward the torus's axis), y (−z of the torus)
    and z (the circle's tangent) axes, so that a point x of the torus's frame is ``E (x − c)`` in the cylinder's."""
    found, a, _ = _torus_placement(P, S, float(outer_radius), quadrant)
    return (found, *_cylinder_frame(a, float(outer_radius)))


def _placement_angle_gradient(P, S, a, t, K):
    """∂φ/∂P and ∂φ/∂S (n, 3) [rad/m] of the angle φ = atan2(a_y, a_x) of the stationary point a = P + t (S − P)
    of h(t) = x·d − K (x_xy·d_xy)/|x_xy| (x = P + t d, d = S − P; half the slope of the squared distance to the
    circle of radius K): dt = −(∂h/∂P dP + ∂h/∂S dS)/h_t, and dφ = (ẑ × a)·da/|a_xy|²."""
    d = S - P
    xy = np.array([1.0, 1.0, 0.0])
    rho = np.hypot(a[:, 0], a[:, 1])[:, None]
    rho = np.where(rho > 0, rho, 1.0)                                  # a on the axis: not found, not used
    xd = (a * d * xy).sum(axis=1, keepdims=True)
    h_t = (d * d).sum(axis=1, keepdims=True) - K * ((d * d * xy).sum(axis=1, keepdims=True) / rho - xd**2 / rho**3)
    grad_x = d - K * (d * xy / rho - xd * a * xy / rho**3)
    grad_d = a - K * a * xy / rho
    t = t[:, None]
    w = np.stack([-a[:, 1], a[:, 0], np.zeros(len(a))], axis=1)
    wd = (w * d).sum(axis=1, keepdims=True)
    dP = ((1 - t) * w - wd * ((1 - t) * grad_x - grad_d) / h_t) / rho**2
    dS = (t * w - wd * (t * grad_x + grad_d) / h_t) / rho**2
    return dP, dS


def wrap_torus(P: np.ndarray, S: np.ndarray, inner_radius: float, outer_radius: float,
               quadrant: tuple[int, float] | None = None) -> WrappedSegment:
    """The path P → S over the torus of tube radius ``inner_radius`` [m] round the circle of ``outer_radius`` [m]
    about z in the plane z = 0, as OpenSim's WrapTorus computes it (module docstring): the shortest path over the
    cylinder of the tube's radius tangent to the circle at :func:`torus_cylinder`'s point, on its side facing the
    torus's axis; P, S (n, 3) [m] in the torus's frame. ``d_first``, ``d_last`` include the cylinder's turning
    with P and S: ∂L/∂φ ∂φ/∂P with ∂L/∂φ = −(u_P·(ẑ × P) + u_S·(ẑ × S)) (L is unchanged when P, S and the
    cylinder turn together about z), u_P, u_S the unit vectors along the straight parts."""
    P, S = np.atleast_2d(np.asarray(P, float)), np.atleast_2d(np.asarray(S, float))
    R = float(outer_radius)
    found, a, t = _torus_placement(P, S, R, quadrant)
    c, E = _cylinder_frame(a, R)
    seg = wrap_cylinder(np.einsum("fij,fj->fi", E, P - c), np.einsum("fij,fj->fi", E, S - c), inner_radius,
                        TORUS_CYLINDER_LENGTH, (0, 1.0))
    out = _segment(P, S, found & seg.active, c + np.einsum("fji,fj->fi", E, seg.t1),
                   c + np.einsum("fji,fj->fi", E, seg.t2), seg.surface_length)
    z = np.array([0.0, 0.0, 1.0])
    turning = -((out.d_first * _cross(z, P)).sum(axis=1) + (out.d_last * _cross(z, S)).sum(axis=1))
    dP, dS = _placement_angle_gradient(P, S, a, t, 2.0 * R)
    on = out.active[:, None]
    return replace(out, d_first=np.where(on, out.d_first + turning[:, None] * dP, out.d_first),
                   d_last=np.where(on, out.d_last + turning[:, None] * dS, out.d_last))

ARC_SAMPLES = 8
"""Points (tangent points included) a drawn arc on a surface is sampled at (:func:`cylinder_arc` …)."""


def _fractions(samples: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, int(samples))


def _straight(segment: WrappedSegment, samples: int) -> np.ndarray:
    """The chord T₁ → T₂ (n, samples, 3): what is drawn where the wrap is inactive (P → S)."""
    s = _fractions(samples)[None, :, None]
    return segment.t1[:, None] * (1 - s) + segment.t2[:, None] * s


def cylinder_arc(P: np.ndarray, segment: WrappedSegment, radius: float, samples: int = ARC_SAMPLES) -> np.ndarray:
    """The helix T₁ → T₂ of ``segment`` (:func:`wrap_cylinder` of P → S) on the cylinder of ``radius`` [m], at
    ``samples`` points evenly spaced along it, tangent points included: (n, samples, 3) [m], surface frame.

    The helix turns from T₁ the way the straight part P → T₁ arrives (the sign of (T₁ − P)·e_φ), through
    θ = √(L_s² − Δz²)/R, L_s the length on the surface and Δz = T₂_z − T₁_z, rising linearly in z. Where the
    wrap is inactive, the points of the straight segment P → S."""
    P = np.atleast_2d(np.asarray(P, float))
    R, t1, t2 = float(radius), segment.t1, segment.t2
    b1 = np.arctan2(t1[:, 1], t1[:, 0])
    sense = np.where((t1[:, 1] - P[:, 1]) * np.cos(b1) - (t1[:, 0] - P[:, 0]) * np.sin(b1) < 0, -1.0, 1.0)
    dz = t2[:, 2] - t1[:, 2]
    theta = np.sqrt(np.maximum(segment.surface_length**2 - dz**2, 0.0)) / R
    s = _fractions(samples)[None]
    phi = b1[:, None] + (sense * theta)[:, None] * s
    arc = np.stack([R * np.cos(phi), R * np.sin(phi), t1[:, 2:3] + dz[:, None] * s], axis=2)
    return np.where(segment.active[:, None, None], arc, _straight(segment, samples))


def sphere_arc(P: np.ndarray, segment: WrappedSegment, radius: float, samples: int = ARC_SAMPLES) -> np.ndarray:
    """The great-circle arc T₁ → T₂ of ``segment`` (:func:`wrap_sphere` of P → S) on the sphere of ``radius``
    [m], at ``samples`` points evenly spaced along it, tangent points included: (n, samples, 3) [m], surface
    frame. From T₁ the arc leaves along the straight part's direction T₁ − P (tangent to the sphere there)
    through θ = L_s/R; where the wrap is inactive, the points of the straight segment P → S."""
    P = np.atleast_2d(np.asarray(P, float))
    R, t1 = float(radius), segment.t1
    e1 = t1 / R
    along = t1 - P
    u = _unit(along - (along * e1).sum(axis=1, keepdims=True) * e1)
    angle = (segment.surface_length / R)[:, None, None] * _fractions(samples)[None, :, None]
    arc = R * (np.cos(angle) * e1[:, None] + np.sin(angle) * u[:, None])
    return np.where(segment.active[:, None, None], arc, _straight(segment, samples))


def ellipsoid_arc(P: np.ndarray, segment: WrappedSegment, dimensions, samples: int = ARC_SAMPLES) -> np.ndarray:
    """The elliptic arc T₁ → T₂ of ``segment`` (:func:`wrap_ellipsoid` of P → S) on the ellipsoid of semi-axes
    ``dimensions`` [m], in the plane of P, T₁ and T₂, at ``samples`` points evenly spaced in the ellipse's
    parameter τ (x = A₁ cos τ, y = A₂ sin τ in its axes), tangent points included: (n, samples, 3) [m],
    surface frame. From T₁ the arc turns the way the straight part P → T₁ arrives; where the wrap is
    inactive, the points of the straight segment P → S."""
    P = np.atleast_2d(np.asarray(P, float))
    a = np.asarray(dimensions, float)
    out = _straight(segment, samples)
    on = segment.active & (_norm(segment.t2 - segment.t1) > 0)
    if on.any():
        p, t1, t2 = P[on], segment.t1[on], segment.t2[on]
        e1 = _unit(t1 - p)
        e2 = _unit(_cross(_cross(e1, t2 - p), e1))
        section = _Section(t1, np.stack([e1, e2], axis=2), a)
        (u1, v1), (u2, v2) = section.coords(t1), section.coords(t2)
        tau1, tau2 = np.arctan2(v1, u1), np.arctan2(v2, u2)
        sense = np.where((section.velocity(tau1) * (t1 - p)).sum(axis=1) < 0, -1.0, 1.0)
        turn = np.mod(sense * (tau2 - tau1), 2 * np.pi)
        turn = np.where(turn > 2 * np.pi - 1e-9, turn - 2 * np.pi, turn)       # T₂ a rounding short of T₁
        tau = tau1[:, None] + (sense * turn)[:, None] * _fractions(samples)[None]
        out[on] = np.stack([section.point(tau[:, j]) for j in range(tau.shape[1])], axis=1)
    return out


def torus_arc(P: np.ndarray, S: np.ndarray, inner_radius: float, outer_radius: float,
              quadrant: tuple[int, float] | None = None, samples: int = ARC_SAMPLES) -> np.ndarray:
    """The arc T₁ → T₂ of :func:`wrap_torus` of P → S (n, 3) [m] on its cylinder (:func:`torus_cylinder`), the
    helix of :func:`cylinder_arc` there, at ``samples`` points, tangent points included: (n, samples, 3) [m],
    torus frame; where the wrap is inactive, the points of the straight segment P → S."""
    P, S = np.atleast_2d(np.asarray(P, float)), np.atleast_2d(np.asarray(S, float))
    found, c, E = torus_cylinder(P, S, outer_radius, quadrant)
    p, s = np.einsum("fij,fj->fi", E, P - c), np.einsum("fij,fj->fi", E, S - c)
    seg = wrap_cylinder(p, s, inner_radius, TORUS_CYLINDER_LENGTH, (0, 1.0))
    arc = c[:, None] + np.einsum("fji,fkj->fki", E, cylinder_arc(p, seg, inner_radius, samples))
    straight = P[:, None] + (S - P)[:, None] * _fractions(samples)[None, :, None]
    return np.where((found & seg.active)[:, None, None], arc, straight)
