"""Muscle paths through via points across bodies (thesis §3.3, Eq. 3.28–3.36).

A path runs origin → via points → insertion; each point is fixed in a link
(:class:`pipeline.multibody.natural_coordinates.PointRef`), optionally *conditional*
(present only while a joint angle lies in a range) or *moving* (its local
position a function of a joint angle). With the points' ground positions
``r_k`` and the unit vectors ``u_k`` of the segments between consecutive
present points:

- length ``L = Σ_s |r_{s+1} − r_s|`` [m];
- gradient ``∂L/∂q = Σ_k (u_in,k − u_out,k)ᵀ ∂r_k/∂q`` (1 × n_q), where
  ``∂r_k/∂q = C_p`` for a fixed point (constant in natural coordinates);
- rate ``L̇ = (∂L/∂q) q̇`` [m/s], exact;
- the generalised force of a tension ``F`` along the path,
  ``Σ_k C_pᵀ (u_out,k − u_in,k) F = −(∂L/∂q)ᵀ F`` (Eq. 3.28–3.34), so the
  *generalised direction* is ``−∂L/∂q``;
- moment arm about a joint ``r_j = −∂L/∂θ_j = −(∂L/∂q) ∂q/∂θ_j`` [m] (positive when tension
  rotates the child positively about the joint axis), with the other joint angles held fixed
  (:meth:`pipeline.multibody.natural_coordinates.Model.joint_tangent`).

A path may wrap over surfaces fixed in links (:mod:`pipeline.musculoskeletal.wrapping`), in the order
its ``wraps`` list them, each over the first segment of its range (between its path points, the tangent
points of the wraps before it included) that it touches at that frame (OpenSim's *mandatory* wrap); several
wraps on one path are then settled together (:meth:`MusclePaths._settle`). The tangent points T₁, T₂ join
the path as points fixed in the surface's link at their current place: the part on the surface adds its
length to L but nothing to ``∂L/∂q``, exact since L is a minimum over the tangent points (envelope
theorem, :mod:`~pipeline.musculoskeletal.wrapping`); so the generalised force ``−(∂L/∂q)ᵀ F`` of
Eq. 3.28–3.34 holds with T₁, T₂ among the moving points, and the surface's link takes the reaction
``F (u_in − u_out)`` at each of them. A wrap whose length is not a
minimum over its tangent points (a torus: OpenSim's cylinder turns with the points either side; a cylinder that is a
path's only wrap: OpenSim's single-wrap tangent points) has a gradient beyond the straight parts' unit vectors: that
part, ``Δ_Pᵀ (∂P/∂q − ∂P̄/∂q) + Δ_Sᵀ (∂S/∂q − ∂S̄/∂q)`` (Δ the wrap's ∂L/∂P, ∂L/∂S less the unit vectors, P̄, S̄ the
points of the surface's link where P and S are), is added to the weights of the points either side and taken from
the surface's link (:func:`_add_off_envelope`), so that ``−∂L/∂q`` stays the generalised direction and moment arms
stay ``−∂L/∂θ`` (OpenSim's ``computeMomentArm`` leaves that part out: 0.154 mm on arm26's BRA,
``docs/osim_import.md``).

Everything is vectorised over frames: the kinematics of a whole motion is
known before the per-frame optimisation starts. The muscles whose points are all
fixed are evaluated together, every point's ``r_k = w_kᵀ Q_e`` stacked once
(one evaluation of the equations of motion then costs a few small array operations
whatever the number of muscles); muscles with a conditional or moving point are
evaluated one by one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import PPoly
from scipy.spatial.transform import Rotation

from pipeline.blas_threads import with_limited_blas_threads
from pipeline.errors import InputError
from pipeline.multibody.natural_coordinates import GROUND_BODY, Model
from pipeline.musculoskeletal.muscle_set import MuscleSet, PathPoint, WrapSurface
from pipeline.musculoskeletal.wrapping import (
    ARC_SAMPLES,
    QUADRANT_SIDES,
    WrappedSegment,
    cylinder_arc,
    ellipsoid_arc,
    sphere_arc,
    torus_arc,
    wrap_cylinder,
    wrap_ellipsoid,
    wrap_sphere,
    wrap_torus,
)


@dataclass(frozen=True)
class PathKinematics:
    """Path lengths, rates and gradients over frames.

    Attributes:
        length: (n_frames, n_muscles) path length [m].
        rate: (n_frames, n_muscles) path lengthening rate [m/s] (zeros if q̇ not given).
        gradient: (n_frames, n_muscles, n_q) ∂L/∂q [m per unit of q].
        points: per muscle, per frame, the (k, 3) ground positions of the present points [m] (a wrapped
            path's include its tangent points; those of a wrap unused at a frame stand on another point).
        arcs: per muscle, per frame, ``(i, surface, before, after)`` for each wrap in use: ``points[i]`` and
            ``points[i + 1]`` are its tangent points, joined on the surface named ``surface``, and ``points[before]``
            and ``points[after]`` the points of the path either side of them; ``()`` for a straight path.
    """

    length: np.ndarray
    rate: np.ndarray
    gradient: np.ndarray
    points: list[list[np.ndarray]]
    arcs: list[list[tuple]]


@dataclass(frozen=True)
class _BoundPoint:
    """A path point on the model: ``r = C q + r0`` [m], C (3, n_q) (zeros on ground).

    A moving point's local position p̄(θ) is the piecewise-linear or cubic ``table`` in its joint's
    angle (:meth:`pipeline.musculoskeletal.muscle_set.PathPoint.table`), held beyond the ends; r is
    affine in p̄, ``C(p̄) = C_origin + Σ_c p̄_c dC[c]`` and ``r0(p̄) = r0_origin + Σ_c p̄_c dr0[c]``.
    ``active`` = (joint, lo, hi) [rad] for a conditional point.
    """

    link: str
    C: np.ndarray
    r0: np.ndarray
    active: tuple[str, float, float] | None = None
    moving_joint: str | None = None
    table: PPoly | None = None
    table_slope: PPoly | None = None
    C_origin: np.ndarray | None = None
    dC: np.ndarray | None = None             # (3, 3, n_q)
    r0_origin: np.ndarray | None = None
    dr0: np.ndarray | None = None            # (3, 3)


@dataclass(frozen=True)
class _BoundSurface:
    """A wrapping surface on the model. A point at ``xyz`` in the surface's link lies at
    ``(C_origin + Σ_c xyz_c dC[c]) q + r0_origin + xyz @ dr0`` [m]; the surface's centre at ``C_centre q +
    r0_centre`` and its axes (columns of its rotation in ground) at ``axes_map[k] q + axes_offset[k]``.
    ``rotation`` (3, 3) and ``centre`` (3,): its frame in the link's."""

    surface: WrapSurface
    C_origin: np.ndarray
    dC: np.ndarray
    r0_origin: np.ndarray
    dr0: np.ndarray
    rotation: np.ndarray
    centre: np.ndarray
    C_centre: np.ndarray
    r0_centre: np.ndarray
    axes_map: np.ndarray            # (3 axes, 3, n_q)
    axes_offset: np.ndarray         # (3 axes, 3)

    def frame(self, q):
        """The centre (f, 3) and rotation (f, 3, 3) of the surface in ground at the frames q (f, n_q)."""
        centre = q @ self.C_centre.T + self.r0_centre
        axes = np.einsum("kiq,fq->fik", self.axes_map, q) + self.axes_offset.T
        return centre, axes

    def within_reach(self, P, S, centre) -> np.ndarray:
        """(…, f) whether the segment P → S (…, f, 3) [m] comes, at each frame, within the sphere round the
        surface (centre (f, 3)) that holds it (a torus: of radius outer + inner; OpenSim's unbounded cylinder for it
        could catch a segment beyond). A wrap applies only there (OpenSim would also wrap a segment that
        passes a constrained quadrant's wrong side without cutting the surface: that case is not reproduced), and
        the test is per frame so that a frame's path does not depend on the other frames computed with it."""
        s = self.surface
        reach = {"cylinder": math.hypot(s.radius, s.length / 2), "sphere": s.radius,
                 "torus": s.outer_radius + s.inner_radius}.get(s.kind, max(s.dimensions or (0.0,)))
        d = S - P
        t = np.clip(((centre - P) * d).sum(axis=-1) / np.maximum((d * d).sum(axis=-1), 1e-300), 0.0, 1.0)
        return np.linalg.norm(P + t[..., None] * d - centre, axis=-1) < reach

    def wrap(self, P, S, single_wrap: bool = False):
        """:func:`~pipeline.musculoskeletal.wrapping.wrap_cylinder`, ``wrap_sphere``, ``wrap_ellipsoid`` or
        ``wrap_torus`` of local P, S (f, 3); ``single_wrap``: the surface is the path's only wrap (OpenSim's
        WrapCylinder then skips its tangency iterations)."""
        s = self.surface
        if s.kind == "cylinder":
            return wrap_cylinder(P, S, s.radius, s.length, QUADRANT_SIDES[s.quadrant], single_wrap)
        if s.kind == "ellipsoid":
            return wrap_ellipsoid(P, S, s.dimensions, QUADRANT_SIDES[s.quadrant])
        if s.kind == "torus":
            return wrap_torus(P, S, s.inner_radius, s.outer_radius, QUADRANT_SIDES[s.quadrant])
        return wrap_sphere(P, S, s.radius, QUADRANT_SIDES[s.quadrant])

    def arc(self, P, S, samples: int = ARC_SAMPLES) -> np.ndarray:
        """The drawn arc (f, samples, 3) [m] of :meth:`wrap` of local P, S (f, 3), in the surface's frame, from
        one tangent point to the other: :func:`~pipeline.musculoskeletal.wrapping.cylinder_arc`, ``sphere_arc``,
        ``ellipsoid_arc`` or ``torus_arc`` (the straight segment where the wrap is inactive)."""
        s = self.surface
        if s.kind == "torus":
            return torus_arc(P, S, s.inner_radius, s.outer_radius, QUADRANT_SIDES[s.quadrant], samples)
        seg = self.wrap(P, S)
        if s.kind == "cylinder":
            return cylinder_arc(P, seg, s.radius, samples)
        if s.kind == "ellipsoid":
            return ellipsoid_arc(P, seg, s.dimensions, samples)
        return sphere_arc(P, seg, s.radius, samples)


def _affine_parts(model: Model, link: str, xyz) -> tuple[np.ndarray, np.ndarray]:
    """A point at ``xyz`` [m] in ``link``: r = C q + r0, as (C (3, n_q), r0 (3,)) (r0 = 0 off ground)."""
    ref = model.locate(link, xyz)
    return model.point_jacobian(ref), (ref.position_ground if ref.body == GROUND_BODY else np.zeros(3))


def bind_surface(model: Model, s: WrapSurface) -> _BoundSurface:
    """The wrapping surface ``s`` on ``model`` (:class:`_BoundSurface`: its frame in ground and the map of a
    point on it, affine in q)."""
    C_origin, r0_origin = _affine_parts(model, s.link, np.zeros(3))
    slopes = [_affine_parts(model, s.link, e) for e in np.eye(3)]
    dC = np.array([Ck - C_origin for Ck, _ in slopes])
    dr0 = np.array([rk - r0_origin for _, rk in slopes])
    rotation = Rotation.from_euler("XYZ", s.rotation).as_matrix()
    centre = np.asarray(s.xyz, float)
    return _BoundSurface(s, C_origin, dC, r0_origin, dr0, rotation, centre,
                         C_origin + np.einsum("c,ciq->iq", centre, dC), r0_origin + centre @ dr0,
                         np.einsum("ck,ciq->kiq", rotation, dC), rotation.T @ dr0)


SETTLED = 1e-10
"""[m] The tangent points of several wraps on one path are settled when none moves by more than this."""

SETTLE_PASSES = 30
"""The most passes over the wraps of one path (:meth:`MusclePaths._settle`)."""


def _neighbour(nodes: list, i: int, step: int) -> np.ndarray:
    """(f, 3) [m] per frame, the position of the nearest node beyond ``nodes[i]`` in direction ``step`` (±1)
    that the path passes through at that frame (a tangent point of a wrap unused there stands on another
    node: it is skipped). The path's first and last nodes are points of it, used at every frame."""
    position = np.empty_like(nodes[i].position)
    found = np.zeros(len(position), dtype=bool)
    k = i
    while not found.all():
        k += step
        here = np.ones_like(found) if nodes[k].use is None else nodes[k].use
        take = here & ~found
        position[take] = nodes[k].position[take]
        found |= here
    return position


def _neighbour_index(nodes: list, i: int, step: int) -> np.ndarray:
    """(f,) the index of the node whose position :func:`_neighbour` gives at each frame."""
    index = np.full(len(nodes[i].position), -1)
    for k in range(i + step, len(nodes) if step > 0 else -1, step):
        if (index >= 0).all():
            break
        index[(np.ones(len(index), bool) if nodes[k].use is None else nodes[k].use) & (index < 0)] = k
    return index


def _add_off_envelope(nodes: list, bound, centre, axes, n1, settled: bool, single_wrap: bool) -> None:
    """The part of a wrap's ∂L/∂P, ∂L/∂S beyond the unit vectors along the straight parts either side, where its
    length is not a minimum over its tangent points: a torus's (OpenSim's cylinder turns with P and S,
    :func:`~pipeline.musculoskeletal.wrapping.wrap_torus`) and a cylinder's that is its path's only wrap (OpenSim's
    single-wrap tangent points, :func:`~pipeline.musculoskeletal.wrapping.wrap_cylinder`); their ``d_first``,
    ``d_last`` hold it. It is added to the weights of the points either side and taken from the surface's link at
    the same places (the length depends on P and S relative to the surface), at the frames where the wrap is in use.
    The wrap computed when ``n1`` was made is used again unless the path's wraps were ``settled`` together (then it
    is recomputed from the points either side as they now are)."""
    i = nodes.index(n1)
    before, after = _neighbour_index(nodes, i, -1), _neighbour_index(nodes, i + 1, +1)
    local_P, local_S = (np.einsum("fij,fi->fj", axes, _neighbour(nodes, i + (step > 0), step) - centre)
                        for step in (-1, +1))
    if settled:
        seg = bound.wrap(local_P, local_S, single_wrap)
    else:
        made, rows = n1.wrapped
        seg = WrappedSegment(*(getattr(made, f.name)[rows] for f in fields(WrappedSegment)))
    on = (n1.use & seg.active)[:, None]
    for index, d, end, point in ((before, seg.d_first, seg.t1, local_P), (after, seg.d_last, seg.t2, local_S)):
        extra = np.where(on, np.einsum("fij,fj->fi", axes, d - (point - end) / np.linalg.norm(
            np.where(on, point - end, 1.0), axis=1, keepdims=True)), 0.0)
        for k in np.unique(index):
            nodes[k].weight = nodes[k].weight + np.where((index == k)[:, None], extra, 0.0)
        n1.link_weights.append((-extra, point))


def _arcs(nodes: list) -> list[tuple]:
    """Per frame, ``(i, surface, before, after)`` for each wrap in use (:attr:`PathKinematics.arcs`): nodes ``i``
    and ``i + 1`` its tangent points, ``before`` the last node before ``i`` and ``after`` the first after ``i + 1``
    that the path passes at that frame. Consecutive frames alike (the same wraps in use, between the same nodes)
    share one tuple."""
    n_f = len(nodes[0].position)
    on_surface = [(k, n) for k, n in enumerate(nodes) if n.surface_after is not None]
    if not on_surface:
        return [()] * n_f
    used = np.array([np.ones(n_f, bool) if n.use is None else n.use for n in nodes])     # (nodes, f)
    index = np.arange(len(nodes))[:, None]
    last_used = np.maximum.accumulate(np.where(used, index, -1), axis=0)                # at or before each node
    next_used = np.minimum.accumulate(np.where(used, index, len(nodes))[::-1], axis=0)[::-1]   # at or after
    keys = np.stack([np.where(used[k], k, -1) for k, _ in on_surface] +
                    [last_used[k - 1] for k, _ in on_surface] + [next_used[k + 2] for k, _ in on_surface], axis=1)
    runs = np.flatnonzero(np.concatenate([[True], np.any(keys[1:] != keys[:-1], axis=1)]))   # frames alike in a row
    names = [n.surface.surface.name for _, n in on_surface]
    n_on = len(on_surface)
    table = [tuple((key[j], names[j], key[n_on + j], key[2 * n_on + j]) for j in range(n_on) if key[j] >= 0)
             for key in keys[runs].tolist()]
    starts = np.zeros(n_f, int)
    starts[runs] = 1
    return [table[w] for w in (np.cumsum(starts) - 1).tolist()]


class _Node:
    """A point of a wrapped path over the frames of one pattern: its ground ``position`` (f, 3) [m] and either
    its Jacobian ``jacobian`` ((3, n_q) or (f, 3, n_q)), or, a tangent point, the ``surface`` it lies on, its
    place ``local`` (f, 3) in the surface's frame, the frames where it is ``use``d and the node it stands
    on at the others (``fallback``). ``surface_after``: the length (f,) [m] of the path on a surface from
    this node to the next (None: a straight segment). ``order``: creation order; ``weight``: u_in − u_out."""

    created = 0

    def __init__(self, position, jacobian=None, surface=None, local=None, use=None, fallback=None):
        self.position, self.jacobian = position, jacobian
        self.surface, self.local, self.use, self.fallback = surface, local, use, fallback
        self.surface_after = None
        self.weight = None
        self.link_weights = []                  # (weight (f, 3), place (f, 3) in the surface's frame) on its link
        self.wrapped = None                     # a first tangent point: (the wrap's WrappedSegment, its rows)
        _Node.created += 1
        self.order = _Node.created

    def gradient(self) -> np.ndarray:
        """This node's part ``weightᵀ ∂r/∂q`` (f, n_q) of ∂L/∂q."""
        w = self.weight
        if self.surface is None:
            return w @ self.jacobian if self.jacobian.ndim == 2 else np.einsum("fi,fiq->fq", w, self.jacobian)
        b = self.surface
        out = 0.0
        for weight, local in [(w, self.local), *self.link_weights]:
            xyz = b.centre + local @ b.rotation.T                      # in the link frame
            # Σ_c xyz_c wᵀ dC[c] as one product: (xyz ⊗ w) (f, 9) by dC (9, n_q)
            out = out + weight @ b.C_origin + (xyz[:, :, None] * weight[:, None, :]).reshape(len(w), 9) @ \
                b.dC.reshape(9, -1)
        return out


@dataclass(frozen=True)
class _StackedPaths:
    """The muscles whose path points are all fixed (``muscles``, indices in the set), every point stacked.

    With K points and S segments (segment s joins two consecutive points of one muscle) in muscle order:
    the point positions ``r (3K,) = q @ position_map + position_offset`` [m], the segment vectors
    ``d (3S,) = q @ segment_map + segment_offset`` [m] (segment_map = C_second − C_first), and, with the
    segments' unit vectors u (3S,), ``∂L/∂q`` of every muscle, flattened (n·n_q,), ``= gradient_map @ u``
    (gradient_map: the blocks (C_second − C_first)ᵀ, one block column per muscle; sparse).
    ``segment_starts`` (n,) indexes each muscle's first segment, ``point_slices`` its points.
    """

    muscles: np.ndarray
    position_map: np.ndarray
    position_offset: np.ndarray
    segment_map: np.ndarray
    segment_offset: np.ndarray
    gradient_map: sp.csr_matrix
    segment_starts: np.ndarray
    point_slices: tuple[slice, ...]


class MusclePaths:
    """The muscle set's paths bound to a model: every link and joint checked once.

    Args:
        model: a :class:`pipeline.multibody.natural_coordinates.Model`.
        muscle_set: the muscles; unknown links or joints raise :class:`InputError`
            naming the muscle-set file, the muscle, the point and the known names.
    """

    def __init__(self, model: Model, muscle_set: MuscleSet):
        self.model = model
        self.muscle_set = muscle_set
        self.names = muscle_set.names
        known_links = set(model.link_names)
        known_joints = set(model.moving_joints)
        self._points: list[list[_BoundPoint]] = []
        for m in muscle_set.muscles:
            bound = []
            for k, p in enumerate(m.path):
                item = f"muscle '{m.name}': path point {k + 1}"
                if p.link not in known_links:
                    raise InputError(f"link '{p.link}' is not in {model.file.name}", file=muscle_set.source,
                                     item=item, fix="use one of: " + ", ".join(sorted(known_links)))
                for spec in (p.active, p.moving):
                    if spec is not None and spec[0] not in known_joints:
                        raise InputError(f"joint '{spec[0]}' is not in {model.file.name}",
                                         file=muscle_set.source, item=item,
                                         fix="use one of: " + ", ".join(sorted(known_joints)))
                bound.append(self._bind(p))
            self._points.append(bound)
        surfaces = {s.name: s for s in muscle_set.surfaces}
        for s in surfaces.values():
            if s.link not in known_links:
                raise InputError(f"link '{s.link}' is not in {model.file.name}", file=muscle_set.source,
                                 item=f"surface '{s.name}'", fix="use one of: " + ", ".join(sorted(known_links)))
        bound_surfaces = {name: bind_surface(model, s) for name, s in surfaces.items()
                          if any(w.surface == name for m in muscle_set.muscles for w in m.wraps)}
        self._surfaces = list(bound_surfaces.values())
        self._wraps = [[(bound_surfaces[w.surface], w.range) for w in m.wraps] for m in muscle_set.muscles]
        fixed = [m for m, pts in enumerate(self._points) if all(p.active is None and p.moving_joint is None
                                                                for p in pts) and not self._wraps[m]]
        self._general = [m for m in range(len(self._points)) if m not in fixed]
        self._stacked = self._stack(fixed) if fixed else None
        self._angle_joints = sorted({p.active[0] for m in self._general for p in self._points[m] if p.active} |
                                    {p.moving_joint for m in self._general for p in self._points[m]
                                     if p.moving_joint})

    def _bind(self, p: PathPoint) -> _BoundPoint:
        C, r0 = _affine_parts(self.model, p.link, p.xyz)
        if p.moving is None:
            return _BoundPoint(p.link, C, r0, p.active)
        joint = p.moving[0]
        C_origin, r0_origin = _affine_parts(self.model, p.link, np.zeros(3))
        slopes = [_affine_parts(self.model, p.link, e) for e in np.eye(3)]
        table = p.table()
        return _BoundPoint(p.link, C, r0, p.active, joint, table, table.derivative(), C_origin,
                           np.array([Ck - C_origin for Ck, _ in slopes]), r0_origin,
                           np.array([rk - r0_origin for _, rk in slopes]))

    def _stack(self, muscles: list[int]) -> _StackedPaths:
        n_q = self.model.n_q
        C = [np.array([p.C for p in self._points[m]]) for m in muscles]            # (k, 3, n_q) per muscle
        r0 = [np.array([p.r0 for p in self._points[m]]) for m in muscles]          # (k, 3)
        D = [c[1:] - c[:-1] for c in C]                                            # (k − 1, 3, n_q)
        counts = np.array([len(c) for c in C])
        return _StackedPaths(
            muscles=np.array(muscles),
            position_map=np.ascontiguousarray(np.concatenate(C).reshape(-1, n_q).T),
            position_offset=np.concatenate(r0).reshape(-1),
            segment_map=np.ascontiguousarray(np.concatenate(D).reshape(-1, n_q).T),
            segment_offset=np.concatenate([x[1:] - x[:-1] for x in r0]).reshape(-1),
            gradient_map=sp.block_diag([d.reshape(-1, n_q).T for d in D], format="csr"),
            segment_starts=np.concatenate([[0], np.cumsum(counts - 1)[:-1]]),
            point_slices=tuple(slice(int(a - k), int(a)) for a, k in zip(np.cumsum(counts), counts)))

    @property
    def n_muscles(self) -> int:
        return len(self._points)

    @with_limited_blas_threads
    def kinematics(self, q: np.ndarray, qd: np.ndarray | None = None) -> PathKinematics:
        """Lengths, rates and gradients of every path at every frame of ``q`` (n_frames, n_q)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        parts = [self._stacked_kinematics(q)] if self._stacked is not None else []
        if self._general:
            angles = {j: np.atleast_1d(self.model.joint_angle(q, j)) for j in self._angle_joints}
            placed = {id(b): b.frame(q) for b in self._surfaces}       # each surface's frame once, for every muscle
            parts += [self._muscle_kinematics(m, q, angles, placed) for m in self._general]
        if len(parts) == 1 and len(parts[0][0]) == self.n_muscles:     # all stacked (in order) or one muscle
            _, length, gradient, points, arcs = parts[0]
        else:
            length = np.empty((q.shape[0], self.n_muscles))
            gradient = np.empty((q.shape[0], self.n_muscles, self.model.n_q))
            points, arcs = [None] * self.n_muscles, [None] * self.n_muscles
            for muscles, part_length, part_gradient, part_points, part_arcs in parts:
                length[:, muscles], gradient[:, muscles] = part_length, part_gradient
                for m, p, a in zip(muscles, part_points, part_arcs):
                    points[m], arcs[m] = p, a
        arcs = [[()] * q.shape[0] if a is None else a for a in arcs]
        rate = np.zeros_like(length) if qd is None else (gradient @ np.atleast_2d(qd)[:, :, None])[..., 0]
        return PathKinematics(length, rate, gradient, points, arcs)

    def _coincident_points(self, m: int) -> InputError:
        return InputError("two consecutive path points coincide", file=self.muscle_set.source,
                          item=f"muscle '{self.names[m]}'", fix="remove the duplicate point")

    def _stacked_kinematics(self, q):
        """(muscles, length (f, n), gradient (f, n, n_q), points, arcs: None) of the stacked muscles."""
        s = self._stacked
        n_f = q.shape[0]
        seg = (q @ s.segment_map + s.segment_offset).reshape(n_f, -1, 3)             # (f, S, 3)
        seg_len = np.sqrt((seg * seg).sum(axis=-1))
        if seg_len.min() < 1e-12:
            segment = int(np.argmin(seg_len.min(axis=0)))
            raise self._coincident_points(int(s.muscles[np.searchsorted(s.segment_starts, segment, "right") - 1]))
        length = np.add.reduceat(seg_len, s.segment_starts, axis=1)
        u = (seg / seg_len[..., None]).reshape(n_f, -1)
        gradient = (s.gradient_map @ u.T).T.reshape(n_f, len(s.muscles), -1)
        r = (q @ s.position_map + s.position_offset).reshape(n_f, -1, 3)             # (f, K, 3)
        return s.muscles, length, gradient, [r[:, points] for points in s.point_slices], [None] * len(s.muscles)

    def _muscle_kinematics(self, m, q, angles, placed):
        """([m], length (f, 1), gradient (f, 1, n_q), points, arcs) of muscle m (with conditional or moving points,
        or wraps); ``placed``: each surface's (centre, axes) at the frames q, by ``id`` of its bound surface."""
        pts = self._points[m]
        n_f, n_q = q.shape
        pos = np.empty((n_f, len(pts), 3))
        jac: list = []
        present = np.ones((n_f, len(pts)), dtype=bool)
        for k, p in enumerate(pts):
            if p.moving_joint is None:
                pos[:, k] = q @ p.C.T + p.r0
                jac.append(p.C)
            else:
                theta = angles[p.moving_joint]
                lo, hi = p.table.x[0], p.table.x[-1]
                xyz = p.table(np.clip(theta, lo, hi))                                 # held beyond the table
                slope = np.where(((theta >= lo) & (theta <= hi))[:, None], p.table_slope(theta), 0.0)
                Cf = p.C_origin[None] + np.einsum("fk,kij->fij", xyz, p.dC)
                pos[:, k] = np.einsum("fij,fj->fi", Cf, q) + p.r0_origin + xyz @ p.dr0
                # the point also slides with θ(q): ∂r/∂θ = R · dp̄/dθ
                R = self.model.link_rotation(q, p.link)
                dtheta = self.model.joint_angle_gradient(q, p.moving_joint)
                jac.append(Cf + np.einsum("fij,fj,fq->fiq", R, slope, dtheta))
            if p.active is not None:
                joint, lo, hi = p.active
                present[:, k] = (angles[joint] >= lo) & (angles[joint] <= hi)
        present[:, 0] = present[:, -1] = True                          # keep at least origin and insertion
        length, gradient = np.empty(n_f), np.empty((n_f, n_q))
        if self._wraps[m]:
            return self._wrapped_kinematics(m, q, pos, jac, present, placed)
        for pattern in np.unique(present, axis=0):
            frames = np.all(present == pattern, axis=1)
            idx = np.flatnonzero(pattern)
            r = pos[frames][:, idx]                       # (f, k, 3)
            seg = np.diff(r, axis=1)                      # (f, k-1, 3)
            seg_len = np.linalg.norm(seg, axis=2)
            if np.any(seg_len < 1e-12):
                raise self._coincident_points(m)
            u = seg / seg_len[..., None]
            length[frames] = seg_len.sum(axis=1)
            w = np.zeros_like(r)                          # u_in − u_out per point
            w[:, 1:] += u
            w[:, :-1] -= u
            g = np.zeros((int(frames.sum()), n_q))
            for j, k in enumerate(idx):
                Jk = jac[k]
                g += w[:, j] @ Jk if Jk.ndim == 2 else np.einsum("fi,fiq->fq", w[:, j], Jk[frames])
            gradient[frames] = g
        points = pos if present.all() else [pos[f][present[f]] for f in range(n_f)]
        return [m], length[:, None], gradient[:, None], [points], [None]

    def _wrapped_kinematics(self, m, q, pos, jac, present, placed):
        """As :meth:`_muscle_kinematics`, for muscle m with wraps: per pattern of present points, the path's
        nodes (present points, then the two tangent points of each wrap on each segment it touches at some
        frame, at the segment's first node at the frames where it does not; :meth:`_place_wrap`), settled
        together when there are several (:meth:`_settle`), its straight segments and its parts on surfaces."""
        n_f, n_q = q.shape
        length, gradient = np.empty(n_f), np.empty((n_f, n_q))
        points, arcs = [None] * n_f, [()] * n_f
        patterns = present[:1] if present.all() else np.unique(present, axis=0)
        for pattern in patterns:
            every = len(patterns) == 1
            frames = np.arange(n_f) if every else np.flatnonzero(np.all(present == pattern, axis=1))
            idx = [int(k) for k in np.flatnonzero(pattern)]
            r = pos[:, idx] if every else pos[frames][:, idx]
            if np.any(np.linalg.norm(np.diff(r, axis=1), axis=2) < 1e-12):
                raise self._coincident_points(m)
            nodes = [_Node(r[:, j], jac[k] if jac[k].ndim == 2 else jac[k][frames]) for j, k in enumerate(idx)]
            node_of = dict(zip(idx, nodes))                           # path point → node
            pairs = []                                                 # (surface, centre, axes, T₁, T₂)
            single_wrap = len(self._wraps[m]) == 1
            for bound, point_range in self._wraps[m]:
                first, last = (0, len(pattern) - 1) if point_range is None else (point_range[0] - 1,
                                                                                  point_range[1] - 1)
                inside = [k for k in idx if first <= k <= last]
                if len(inside) < 2:
                    continue
                centre, axes = placed[id(bound)]
                if not every:
                    centre, axes = centre[frames], axes[frames]
                span = (nodes.index(node_of[inside[0]]), nodes.index(node_of[inside[-1]]))
                pairs += self._place_wrap(nodes, span, bound, centre, axes, single_wrap)
            settled = not single_wrap and len(pairs) > 1      # one wrap: each frame's pair is final once placed
            if settled:
                self._settle(nodes, pairs)
            r = np.stack([n.position for n in nodes], axis=1)           # (f, nodes, 3)
            straight = np.array([n.surface_after is None for n in nodes[:-1]])
            seg = np.diff(r, axis=1)
            seg_len = np.linalg.norm(seg, axis=2) * straight
            u = np.where(seg_len[..., None] > 1e-12, seg / np.maximum(seg_len, 1e-300)[..., None], 0.0)
            weights = np.zeros_like(r)                                 # u_in − u_out per node
            weights[:, 1:] += u
            weights[:, :-1] -= u
            for k, n in enumerate(nodes):
                n.weight = weights[:, k]
            for bound, centre, axes, n1, _ in pairs:
                if bound.surface.kind == "torus" or (single_wrap and bound.surface.kind == "cylinder"):
                    _add_off_envelope(nodes, bound, centre, axes, n1, settled, single_wrap)
            for n in sorted((n for n in nodes if n.fallback is not None), key=lambda n: -n.order):
                n.fallback.weight = n.fallback.weight + np.where(n.use[:, None], 0.0, n.weight)
                n.weight = np.where(n.use[:, None], n.weight, 0.0)
            length[frames] = seg_len.sum(axis=1) + sum(n.surface_after for n in nodes if n.surface_after is not None)
            fixed = [n for n in nodes if n.surface is None and n.jacobian.ndim == 2]     # r = C q + r0: one product
            gradient[frames] = np.stack([n.weight for n in fixed], axis=1).reshape(len(frames), -1) @ \
                np.concatenate([n.jacobian for n in fixed]) + sum(n.gradient() for n in nodes if n not in fixed)
            for j, frame_arcs in zip(frames, _arcs(nodes)):
                arcs[j] = frame_arcs
            if every:
                points = r
            else:
                for j, f in enumerate(frames):
                    points[f] = r[j]
        return [m], length[:, None], gradient[:, None], [points], [arcs]

    @staticmethod
    def _place_wrap(nodes: list[_Node], span: tuple[int, int], bound: _BoundSurface, centre, axes,
                    single_wrap: bool = False) -> list:
        """Wrap ``bound`` (its centre (f, 3) and axes (f, 3, 3) at the frames) over the first straight segment
        between ``nodes[span[0]]`` and ``nodes[span[1]]`` that it touches at each frame (all candidate segments
        in one call; ``single_wrap`` as :meth:`_BoundSurface.wrap`'s): its two tangent points are inserted after
        that segment's first node (standing on that node at the frames where the wrap touches no segment there).
        Returns the new pairs (surface, centre, axes, T₁, T₂), at most one per candidate segment."""
        candidates = [i for i in range(*span) if nodes[i].surface_after is None]
        P = np.stack([nodes[i].position for i in candidates])          # (segments, f, 3)
        S = np.stack([nodes[i + 1].position for i in candidates])
        near = bound.within_reach(P, S, centre)                        # (segments, f)
        reached = near.any(axis=1)
        if not reached.any():
            return []
        if not reached.all():
            candidates = [i for i, k in zip(candidates, reached) if k]
            P, S, near = P[reached], S[reached], near[reached]
        n_c, n_f = near.shape
        seg = bound.wrap(np.einsum("cfi,fij->cfj", P - centre, axes).reshape(-1, 3),
                         np.einsum("cfi,fij->cfj", S - centre, axes).reshape(-1, 3), single_wrap)
        usable = seg.active.reshape(n_c, n_f) & near & (np.linalg.norm(S - P, axis=2) > 1e-12)
        use = usable & (np.cumsum(usable, axis=0) == 1)                # the first segment it touches
        pairs = []
        for c in reversed(range(n_c)):                                 # from the last: node numbers stay valid
            if not use[c].any():
                continue
            i, rows = candidates[c], slice(c * n_f, (c + 1) * n_f)
            fallback = nodes[i]
            ends = [_Node(np.where(use[c][:, None], centre + np.einsum("fij,fj->fi", axes, t[rows]), fallback.position),
                          surface=bound, local=t[rows], use=use[c], fallback=fallback) for t in (seg.t1, seg.t2)]
            ends[0].surface_after = np.where(use[c], seg.surface_length[rows], 0.0)
            ends[0].wrapped = (seg, rows)
            nodes[i + 1:i + 1] = ends
            pairs.append((bound, centre, axes, *ends))
        return pairs

    @staticmethod
    def _settle(nodes: list[_Node], pairs: list) -> None:
        """Several wraps on one path: each wrap's tangent points recomputed, in the wraps' order, from the
        path's nodes before and after them as they now are, until none moves by more than
        :data:`SETTLED` (at most :data:`SETTLE_PASSES` passes). OpenSim likewise repeats its wraps (up to
        8 passes, until the length changes by less than 0.5 mm); here the segment each wrap applies to
        stays the one of the first pass, and a frame where a wrap no longer touches keeps its last points.
        Each frame stops at its own first settled pass, so that a frame's path does not depend on the other
        frames computed with it (a frame that never settles takes its :data:`SETTLE_PASSES` passes, alone or
        in a batch); a pass wraps only the frames still settling.
        At the fixed point the length is stationary in every tangent point, so the gradient stays exact."""
        settling = np.ones(len(nodes[0].position), dtype=bool)      # per frame: a frame's passes are its own
        for _, _, _, n1, n2 in pairs:                                   # updated in place below: their own copies
            n1.surface_after = n1.surface_after.copy()
            for n in (n1, n2):
                n.position, n.local = n.position.copy(), n.local.copy()
        for _ in range(SETTLE_PASSES):
            moved = np.zeros(len(settling))
            for bound, centre, axes, n1, n2 in pairs:
                rows = np.flatnonzero(settling & n1.use)                # only the frames still settling are wrapped
                if len(rows):
                    i = nodes.index(n1)
                    P, S = _neighbour(nodes, i, -1)[rows], _neighbour(nodes, i + 1, +1)[rows]
                    c, a = centre[rows], axes[rows]
                    seg = bound.wrap(np.einsum("fij,fi->fj", a, P - c), np.einsum("fij,fi->fj", a, S - c))
                    on = rows[seg.active]
                    for n, t in ((n1, seg.t1[seg.active]), (n2, seg.t2[seg.active])):
                        position = centre[on] + np.einsum("fij,fj->fi", axes[on], t)
                        moved[on] = np.maximum(moved[on], np.abs(position - n.position[on]).max(axis=1))
                        n.position[on], n.local[on] = position, t
                    n1.surface_after[on] = seg.surface_length[seg.active]
                for n in nodes:              # in path order: a fallback is refreshed before the nodes on it
                    if n.fallback is not None:
                        n.position = np.where(n.use[:, None], n.position, n.fallback.position)
            settling &= moved > SETTLED
            if not settling.any():
                return

    def moment_arms(self, q: np.ndarray, joint: str, kin: PathKinematics | None = None) -> np.ndarray:
        """Moment arms −∂L/∂θ about ``joint`` [m], (n_frames, n_muscles)."""
        q = np.atleast_2d(q)
        kin = kin or self.kinematics(q)
        return -np.einsum("fmq,fq->fm", kin.gradient, self.model.joint_tangent(q, joint))
