"""Shortest paths over wrapping surfaces: cylinder (helix geodesic) and sphere (great circle).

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

and not when both tangent points lie beyond the cylinder's ends (|z| > length/2) or when P or S is
inside the cylinder (ρ ≤ R; OpenSim's ``insideRadius``: the straight segment is kept).

Sphere of radius R (OpenSim's WrapSphere): the path lies in the plane of P, S and the centre, on a great
circle: with γ the angle between P and S seen from the centre, ``θ = γ − α₁ − α₂`` the short way
(``2π − γ − α₁ − α₂`` the long way, chosen when a quadrant forbids the short arc's mid-point) and

    L = a₁ + R θ + a₂.

Active when the short-way θ > 0 (the straight segment passes closer than R to the centre, the nearest
point between P and S), or when a quadrant forbids the straight segment's nearest point.

Derivatives. L is a minimum over the tangent points on the surface, so (envelope theorem) its gradient
with respect to P and S is the unit vector along the straight part: ``∂L/∂P = (P − T₁)/|P − T₁|``,
``∂L/∂S = (S − T₂)/|S − T₂|``; for the whole path (:mod:`pipeline.musculoskeletal.paths`) the tangent
points are moving points held fixed in the surface's link at their current place (their sliding on the
surface changes L only at second order). Where the wrap is inactive, T₁ = S and T₂ = P are not used:
the result holds the straight segment (``length = |S − P|``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KINDS = ("cylinder", "sphere")
"""The surfaces :func:`wrap_path` computes."""

QUADRANTS = {"all": None, "x": (0, 1.0), "-x": (0, -1.0), "y": (1, 1.0), "-y": (1, -1.0), "z": (2, 1.0),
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


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _segment(P, S, active, t1, t2, surface_length) -> WrappedSegment:
    """The result from the tangent points where ``active``; the straight segment elsewhere."""
    t1 = np.where(active[:, None], t1, S)
    t2 = np.where(active[:, None], t2, P)
    surface_length = np.where(active, surface_length, 0.0)
    first = P - t1
    last = S - t2
    n_first = np.linalg.norm(first, axis=1)
    straight = np.linalg.norm(S - P, axis=1)
    length = np.where(active, n_first + surface_length + np.linalg.norm(last, axis=1), straight)
    d_first = first / n_first[:, None]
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
                  quadrant: tuple[int, float] | None = None) -> WrappedSegment:
    """The shortest path P → S over the cylinder of ``radius`` [m] and ``length`` [m] along z (module
    docstring); P, S (n, 3) [m] in the cylinder's frame."""
    P, S = np.atleast_2d(np.asarray(P, float)), np.atleast_2d(np.asarray(S, float))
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
    mask = np.array([1.0, 1.0, 0.0])
    t, near = _nearest_on_line(P, S, mask)
    half = 0.5 * float(length)
    within = (np.abs(z1) <= half) | (np.abs(z2) <= half)
    active = outside & within & _activity(P, S, near, t, R, mask, quadrant)
    return _segment(P, S, active, t1, t2, np.hypot(R * theta, dz * R * theta / H))


def wrap_sphere(P: np.ndarray, S: np.ndarray, radius: float,
                quadrant: tuple[int, float] | None = None) -> WrappedSegment:
    """The shortest path P → S over the sphere of ``radius`` [m] at the origin (a great circle; module
    docstring); P, S (n, 3) [m] in the sphere's frame."""
    P, S = np.atleast_2d(np.asarray(P, float)), np.atleast_2d(np.asarray(S, float))
    R = float(radius)
    rho1, rho2 = np.linalg.norm(P, axis=1), np.linalg.norm(S, axis=1)
    outside = (rho1 > R) & (rho2 > R)
    rho1, rho2 = np.where(outside, rho1, 2 * R), np.where(outside, rho2, 2 * R)
    al1, al2 = np.arccos(R / rho1), np.arccos(R / rho2)
    normal = np.cross(P, S)
    sin_g = np.linalg.norm(normal, axis=1)
    gamma = np.arctan2(sin_g, (P * S).sum(axis=1))
    planar = sin_g > 1e-14 * rho1 * rho2
    e1 = P / rho1[:, None]
    e2 = np.cross(np.where(planar[:, None], normal, [[0.0, 0.0, 1.0]]) / np.where(planar, sin_g, 1.0)[:, None], e1)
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
