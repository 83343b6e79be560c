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

Everything is vectorised over frames: the kinematics of a whole motion is
known before the per-frame optimisation starts. The muscles whose points are all
fixed are evaluated together, every point's ``r_k = w_kᵀ Q_e`` stacked once
(one evaluation of the equations of motion then costs a few small array operations
whatever the number of muscles); muscles with a conditional or moving point are
evaluated one by one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import PPoly

from pipeline.blas_threads import with_limited_blas_threads
from pipeline.errors import InputError
from pipeline.multibody.natural_coordinates import GROUND_BODY, Model
from pipeline.musculoskeletal.muscle_set import MuscleSet, PathPoint


@dataclass(frozen=True)
class PathKinematics:
    """Path lengths, rates and gradients over frames.

    Attributes:
        length: (n_frames, n_muscles) path length [m].
        rate: (n_frames, n_muscles) path lengthening rate [m/s] (zeros if q̇ not given).
        gradient: (n_frames, n_muscles, n_q) ∂L/∂q [m per unit of q].
        points: per muscle, per frame, the (k, 3) ground positions of the present points [m].
    """

    length: np.ndarray
    rate: np.ndarray
    gradient: np.ndarray
    points: list[list[np.ndarray]]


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
        fixed = [m for m, pts in enumerate(self._points) if all(p.active is None and p.moving_joint is None
                                                                for p in pts)]
        self._general = [m for m in range(len(self._points)) if m not in fixed]
        self._stacked = self._stack(fixed) if fixed else None
        self._angle_joints = sorted({p.active[0] for m in self._general for p in self._points[m] if p.active} |
                                    {p.moving_joint for m in self._general for p in self._points[m]
                                     if p.moving_joint})

    def _affine_parts(self, link: str, xyz) -> tuple[np.ndarray, np.ndarray]:
        ref = self.model.locate(link, xyz)
        C = self.model.point_jacobian(ref)
        return C, (ref.position_ground if ref.body == GROUND_BODY else np.zeros(3))

    def _bind(self, p: PathPoint) -> _BoundPoint:
        C, r0 = self._affine_parts(p.link, p.xyz)
        if p.moving is None:
            return _BoundPoint(p.link, C, r0, p.active)
        joint = p.moving[0]
        C_origin, r0_origin = self._affine_parts(p.link, np.zeros(3))
        slopes = [self._affine_parts(p.link, e) for e in np.eye(3)]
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
            parts += [self._muscle_kinematics(m, q, angles) for m in self._general]
        if len(parts) == 1 and len(parts[0][0]) == self.n_muscles:     # all stacked (in order) or one muscle
            _, length, gradient, points = parts[0]
        else:
            length = np.empty((q.shape[0], self.n_muscles))
            gradient = np.empty((q.shape[0], self.n_muscles, self.model.n_q))
            points = [None] * self.n_muscles
            for muscles, part_length, part_gradient, part_points in parts:
                length[:, muscles], gradient[:, muscles] = part_length, part_gradient
                for m, p in zip(muscles, part_points):
                    points[m] = p
        rate = np.zeros_like(length) if qd is None else (gradient @ np.atleast_2d(qd)[:, :, None])[..., 0]
        return PathKinematics(length, rate, gradient, points)

    def _coincident_points(self, m: int) -> InputError:
        return InputError("two consecutive path points coincide", file=self.muscle_set.source,
                          item=f"muscle '{self.names[m]}'", fix="remove the duplicate point")

    def _stacked_kinematics(self, q):
        """(muscles, length (f, n), gradient (f, n, n_q), points) of the stacked muscles."""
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
        return s.muscles, length, gradient, [r[:, points] for points in s.point_slices]

    def _muscle_kinematics(self, m, q, angles):
        """([m], length (f, 1), gradient (f, 1, n_q), points) of muscle m (with conditional or moving points)."""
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
        return [m], length[:, None], gradient[:, None], [points]

    def moment_arms(self, q: np.ndarray, joint: str, kin: PathKinematics | None = None) -> np.ndarray:
        """Moment arms −∂L/∂θ about ``joint`` [m], (n_frames, n_muscles)."""
        q = np.atleast_2d(q)
        kin = kin or self.kinematics(q)
        return -np.einsum("fmq,fq->fm", kin.gradient, self.model.joint_tangent(q, joint))
