"""Constraint equations Φ(q, t) = 0, their Jacobian Φq, ν = −Φt and γ (thesis Eq. 3.2, 3.7–3.14).

Row blocks, in this order (names in ``ConstraintSet.blocks``):

* ``<body>.rigid`` (6 per body): |r_ij|² − L², |u|² − 1, |v|² − 1, r_ij·u − c1, r_ij·v − c2, u·v − c3.
* ``<joint>.force`` (3 per revolute/continuous joint): φ = r_parent_point − r_i,child, so that
  λ is the force applied by the parent on the child [N], ground frame.
* ``<joint>.moment`` (2): φ_k = n_k,P · u_C (n1, n2 parent vectors normal to the axis); λ gives the
  reaction moment normal to the axis, M = λ2 n1 − λ1 n2 (parent on child, [N·m]).
* a revolute joint with a coupled translation (:class:`pipeline.multibody.natural_coordinates.JointCoupling`)
  has the same two blocks after those of the plain revolutes: ``<joint>.force`` (3),
  φ = r_P + Σ_k f_k(θ(q)) a_k − r_C (the child point r_C on the parent point r_P moved by t(θ)), λ the
  force of the parent on the child at r_C [N], ground; ``<joint>.moment`` (2) as above. Through θ(q)
  the force rows also act about the axis: their generalised force holds −(t'(θ)·λ) ∂θ/∂q, the work
  the reaction does as the centre slides.
* drivers: ``<joint>.driver`` (1): φ = θ_d(t) − θ(q) (wrapped to (−π, π]): λ = joint torque [N·m],
  parent on child, positive about the axis (as pinocchio.rnea's τ).
  ``<name>.point_driver`` (1–3): φ = r_d(t) − r_p(q): λ = force on the point [N], ground.
  ``<link>.pose_driver`` (6): φ = [p_d − r_O(q); ½ Σ_k e_k(q) × d_k(t)]: λ = [force at the link
  origin; moment], ground.

All functions are vectorised over frames: q (n, n_q), values per frame (n, …).
With EOM M q̈ + Φqᵀ λ = g (Eq. 3.18) the generalised constraint force is −Φqᵀ λ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from pipeline.errors import InputError
from pipeline.multibody.natural_coordinates import GROUND_BODY, Model
from pipeline.multibody.rotations import skew

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class AngleDriver:
    """Prescribes the angle of a revolute/continuous joint; its λ is the joint torque [N·m]."""

    joint: str

    @property
    def name(self) -> str:
        return f"{self.joint}.driver"


@dataclass(frozen=True)
class PointDriver:
    """Prescribes the ground position of a point (link frame ``xyz`` [m]) along ``axes``."""

    link: str
    xyz: tuple = (0.0, 0.0, 0.0)
    axes: str = "xyz"
    label: str | None = None

    @property
    def key(self) -> str:
        return self.label or self.link

    @property
    def name(self) -> str:
        return f"{self.key}.point_driver"


@dataclass(frozen=True)
class PoseDriver:
    """Prescribes the whole pose of a link frame (e.g. a pelvis following measured motion)."""

    link: str

    @property
    def name(self) -> str:
        return f"{self.link}.pose_driver"


@dataclass(frozen=True)
class RowBlock:
    """A named block of constraint rows: kind ∈ rigid, joint_force, joint_moment, angle_driver,
    point_driver, pose_driver."""

    name: str
    kind: str
    slice: slice
    joint: str | None = None
    body: int | None = None


def _dot(a, b):
    return np.sum(a * b, axis=-1)


class ConstraintSet:
    """Φ, Φq, ν, γ for a model and a list of drivers (immutable; per-frame state apart)."""

    def __init__(self, model: Model, drivers=()):
        self.model = model
        self.drivers = tuple(drivers)
        nb, nq = model.n_bodies, model.n_q
        blocks: list[RowBlock] = []
        row = 0

        def add(name, kind, n, **kw):
            nonlocal row
            blocks.append(RowBlock(name, kind, slice(row, row + n), **kw))
            row += n

        for b in model.bodies:
            add(f"{b.name}.rigid", "rigid", 6, body=b.index)
        self._rigid_rows = np.arange(6 * nb).reshape(nb, 6)
        bars = []
        for b in model.bodies:
            rij = b.r_j_bar - b.r_i_bar
            bars.append([rij @ rij, 1.0, 1.0, rij @ b.u_bar, rij @ b.v_bar, b.u_bar @ b.v_bar])
        self._rigid_const = np.array(bars).reshape(nb, 6)

        self._rev = [j for j in model.joints if j.type in ("revolute", "continuous") and j.coupling is None]
        for j in self._rev:
            add(f"{j.name}.force", "joint_force", 3, joint=j.name)
            add(f"{j.name}.moment", "joint_moment", 2, joint=j.name)
        nr = len(self._rev)
        self._rev_rows = (6 * nb + np.arange(5 * nr)).reshape(nr, 5)
        self._rev_pb = np.array([j.parent_body for j in self._rev], int)
        self._rev_cb = np.array([j.child_body for j in self._rev], int)
        self._rev_pw = np.array([j.p_w for j in self._rev]).reshape(nr, 4)
        self._rev_nw = np.array([[j.n1_w, j.n2_w] for j in self._rev]).reshape(nr, 2, 4)
        self._coupled = [j for j in model.joints if j.coupling is not None]
        self._coupled_rows = []
        for j in self._coupled:
            self._coupled_rows.append(np.arange(row, row + 5))
            add(f"{j.name}.force", "joint_force", 3, joint=j.name)
            add(f"{j.name}.moment", "joint_moment", 2, joint=j.name)

        seen = set()
        angle, point, pose = [], [], []
        for d in self.drivers:
            if d.name in seen:
                raise InputError("driver given twice", file=model.file, item=d.name)
            seen.add(d.name)
            if isinstance(d, AngleDriver):
                j = model.joint(d.joint)
                if j.type not in ("revolute", "continuous"):
                    raise InputError(f"an angle driver needs a revolute joint, not '{j.type}'",
                                     file=model.file, item=f"joint '{d.joint}'")
                add(d.name, "angle_driver", 1, joint=d.joint, body=j.child_body)
                angle.append(j)
            elif isinstance(d, PointDriver):
                ref = model.locate(d.link, d.xyz)
                if ref.body == GROUND_BODY:
                    raise InputError("cannot drive a point of ground", file=model.file, item=d.name)
                axes = [_AXES[a] for a in d.axes] if d.axes and set(d.axes) <= set(_AXES) else None
                if not axes or len(set(axes)) != len(axes):
                    raise InputError(f"axes must be a subset of 'xyz', got '{d.axes}'", file=model.file,
                                     item=d.name)
                add(d.name, "point_driver", len(axes), body=ref.body)
                point.append((d, ref, np.array(axes)))
            elif isinstance(d, PoseDriver):
                body = model.body_of(d.link)
                T = model.link_frame_in_body(d.link)
                add(d.name, "pose_driver", 6, body=body.index)
                pose.append((d, body, body.point_weights(T[:3, 3]), body.W @ T[:3, :3]))
            else:
                raise TypeError(f"not a driver: {d!r}")
        self._angle = angle
        self._angle_rows = np.array([self._block(blocks, f"{j.name}.driver").slice.start for j in angle], int)
        self._point = point
        self._pose = pose
        self.blocks = tuple(blocks)
        self.n_rows = row
        self.n_q = nq
        self._col = lambda b: nq if b == GROUND_BODY else 12 * b
        self._by_name = {b.name: b for b in blocks}
        self.row_names = tuple(f"{b.name}[{k}]" for b in blocks for k in range(b.slice.stop - b.slice.start))
        self.driver_rows = np.array([r for b in blocks if b.kind.endswith("driver")
                                     for r in range(b.slice.start, b.slice.stop)], int)

        self._build_quadratic()

    def _build_quadratic(self):
        """Rigid-body and joint rows are quadratic in q: φ = ½ qᵀH q + B q + c, Φq = H q + B,
        (Φq q̇)q q̇ = q̇ᵀ H q̇. H, B, c are read off the exact Jacobian at q = 0 and at probes.

        A row involves at most two bodies, a joint's parent and child, and the bodies of the tree
        take two colours with every joint between colours; so H[r, :, 12 b + k] is the Jacobian's
        change along the probe that moves coordinate k of every body of b's colour (24 probes,
        whatever the model's size). Only the Jacobian's structural non-zeros are kept:
        Φq's values there are ``_values_map @ q + _values_offset``.
        """
        nb, nq = self.model.n_bodies, self.n_q
        self._n_struct = ns = 6 * nb + 5 * len(self._rev)
        colour = np.zeros(nb, dtype=int)
        for j in self._rev:               # parents come first (model order): every joint joins two colours
            if j.parent_body != GROUND_BODY:
                colour[j.child_body] = 1 - colour[j.parent_body]
        row_body = np.full((ns, 2), -1)   # each row's body of colour 0 and of colour 1 (−1: none)
        row_body[self._rigid_rows, colour[:, None]] = np.arange(nb)[:, None]
        for k, j in enumerate(self._rev):
            for b in (j.parent_body, j.child_body):
                if b != GROUND_BODY:
                    row_body[self._rev_rows[k], colour[b]] = b
        probes = np.zeros((25, nq))
        for c in range(2):
            for k in range(12):
                probes[1 + 12 * c + k, 12 * np.flatnonzero(colour == c) + k] = 1.0
        Js = self._structural_jacobian(probes) if nq else np.zeros((25, ns, 0))
        B = Js[0]
        D = Js[1:] - B                                            # (24, ns, nq): Σ over one colour's bodies
        D[np.abs(D) < 1e-15] = 0.0
        probe, r, col = np.nonzero(D)
        body = row_body[r, probe // 12]
        keep = body >= 0                                          # (a probe of a colour the row lacks is 0)
        H = sp.csr_matrix((D[probe, r, col][keep], (r[keep] * nq + col[keep], 12 * body[keep] + probe[keep] % 12)),
                          shape=(ns * nq, nq))
        H.sum_duplicates()
        flat = np.union1d(np.flatnonzero(B), np.unique(H.nonzero()[0]))   # structural non-zeros, row-major
        self._rows, self._cols = np.divmod(flat, max(nq, 1))
        self._values_map = H[flat].tocsr()                        # (nnz, nq): the values' change with q
        self._values_offset = B.reshape(-1)[flat]
        self._row_sum = sp.csr_matrix((np.ones(len(flat)), (np.arange(len(flat)), self._rows)), shape=(len(flat), ns))
        self._B = B
        self._c = self._structural_phi(np.zeros((1, nq)))[0] if nq else np.zeros(0)
        entries = self._values_map.tocoo()                        # one state: the map's (entry, column, value)
        self._map_entry, self._map_column, self._map_value = entries.row, entries.col, entries.data

    def _structural_values(self, q, offset: bool = True) -> np.ndarray:
        """Φq's structural non-zeros (n, nnz) at q (n, n_q): (H q + B) there, or H q without ``offset``."""
        values = (self._values_map @ q.T).T
        return values + self._values_offset if offset else values

    def _row_products(self, values, x) -> np.ndarray:
        """Σ_c values[r, c]·x[c] per structural row (n, n_struct), from the non-zeros ``values`` (n, nnz)."""
        return np.asarray((values * x[:, self._cols]) @ self._row_sum)

    def frame_terms(self, q, qd, values: dict | None = None):
        """(Φ, Φq, ν, γ) at one state q, q̇ (n_q,) each: ``phi``, ``jacobian``, ``nu`` and ``gamma`` of that frame,
        (n_rows,), (n_rows, n_q), (n_rows,), (n_rows,), for an integrator's right-hand side.

        The rigid-body and joint rows are quadratic in q (:meth:`_build_quadratic`): Φq = H q + B from the
        map's non-zeros, then ``φ = ½ (Φq + B) q + c`` (= ½ qᵀH q + B q + c) and ``γ = −(H q̇) q̇``, with no
        per-call sparse-matrix objects (scipy's cost 10–15 µs a product against 1–2 µs of arithmetic on arm26).
        Coupled joints and drivers take the frame paths of :meth:`phi`, :meth:`jacobian`, :meth:`nu` and
        :meth:`gamma`."""
        q, qd = np.asarray(q, float), np.asarray(qd, float)
        if self._coupled or self.n_rows > self._n_struct:
            values = {} if values is None else values
            return (self.phi(q[None], values)[0], self.jacobian(q[None], values)[0], self.nu(q[None], values)[0],
                    self.gamma(q[None], qd[None], values)[0])
        nnz = len(self._values_offset)
        J = np.zeros((self.n_rows, self.n_q))
        J[self._rows, self._cols] = self._values_offset + np.bincount(
            self._map_entry, self._map_value * q[self._map_column], minlength=nnz)
        curvature = np.bincount(self._map_entry, self._map_value * qd[self._map_column], minlength=nnz)   # H q̇
        gamma = -np.bincount(self._rows, curvature * qd[self._cols], minlength=self.n_rows)
        return 0.5 * ((J + self._B) @ q) + self._c, J, np.zeros(self.n_rows), gamma

    def phi(self, q, values: dict) -> np.ndarray:
        """Φ(q, t) (n, n_rows) for q (n, n_q); ``values``: driver name → per-frame arrays (see kinematics)."""
        q = np.atleast_2d(q)
        out = np.zeros((q.shape[0], self.n_rows))
        Hq = self._row_products(self._structural_values(q, offset=False), q)        # qᵀ H_r q per row
        out[:, :self._n_struct] = 0.5 * Hq + q @ self._B.T + self._c
        self._phi_coupled(q, out)
        self._phi_drivers(q, self._Q(q) if self._pose else None, values, out)
        return out

    def jacobian(self, q, values: dict | None = None) -> np.ndarray:
        """Φq (n, n_rows, n_q). Pose-driver orientation rows depend on the target pose d_k(t):
        pass ``values``; without them the current orientation stands in (exact at Φ = 0)."""
        q = np.atleast_2d(q)
        n, nq = q.shape[0], self.n_q
        J = np.zeros((n, self.n_rows, nq + 12))                  # ground's 12 columns are dropped
        J[:, self._rows, self._cols] = self._structural_values(q)
        self._coupled_jacobian(q, J)
        if self.n_rows > self._n_struct:
            self._driver_jacobian(q, self._Q(q) if self._pose else None, values, J)
        return J[:, :, :nq]

    def gamma(self, q, qd, values: dict) -> np.ndarray:
        """γ = −Φtt − (Φq q̇)q q̇ − 2Φqt q̇ (n, n_rows), so that Φq q̈ = γ."""
        q, qd = np.atleast_2d(q), np.atleast_2d(qd)
        out = np.zeros((q.shape[0], self.n_rows))
        out[:, :self._n_struct] = -self._row_products(self._structural_values(qd, offset=False), qd)
        self._gamma_coupled(q, qd, out)
        if self.n_rows > self._n_struct:
            self._gamma_drivers(q, qd, values, out)
        return out

    @staticmethod
    def _block(blocks, name):
        return next(b for b in blocks if b.name == name)

    def block(self, name: str) -> RowBlock:
        try:
            return self._by_name[name]
        except KeyError:
            raise InputError("no such constraint block", file=self.model.file, item=name) from None

    # helpers ----------------------------------------------------------------------------------------
    def _cols(self, bodies):
        return np.array([self._col(b) for b in bodies], int)[..., None] + np.arange(12)

    def _Q(self, q):
        return self.model.blocks(q)

    # Φ ----------------------------------------------------------------------------------------------
    def _structural_phi(self, q) -> np.ndarray:
        """The rigid-body and joint rows of Φ (n, n_struct)."""
        Q = self._Q(q)
        n, nb = Q.shape[0], self.model.n_bodies
        out = np.zeros((n, self._n_struct))
        rij, u, v = Q[:, :nb, 1] - Q[:, :nb, 0], Q[:, :nb, 2], Q[:, :nb, 3]
        rig = np.stack([_dot(rij, rij), _dot(u, u), _dot(v, v), _dot(rij, u), _dot(rij, v), _dot(u, v)], -1)
        out[:, :6 * nb] = (rig - self._rigid_const).reshape(n, -1)
        if self._rev:
            Qp, Qc = Q[:, self._rev_pb], Q[:, self._rev_cb]
            rp = np.einsum("ja,njad->njd", self._rev_pw, Qp)
            nvec = np.einsum("jka,njad->njkd", self._rev_nw, Qp)
            rows = np.concatenate([rp - Qc[:, :, 0], _dot(nvec, Qc[:, :, None, 2])], -1)
            out[:, self._rev_rows] = rows
        return out

    def _phi_drivers(self, q, Q, values, out):
        if self._angle:
            theta = np.stack([self.model.joint_angle(q, j.name) for j in self._angle], -1)
            target = np.stack([values[j.name + ".driver"][0] for j in self._angle], -1)
            out[:, self._angle_rows] = np.angle(np.exp(1j * (target - theta)))
        for d, ref, axes in self._point:
            sl = self._by_name[d.name].slice
            out[:, sl] = (values[d.name][0] - self.model.point_position(q, ref))[:, axes]
        for d, body, wo, Wl in self._pose:
            sl = self._by_name[d.name].slice
            p, R = values[d.name][0], values[d.name][1]
            Qb = Q[:, body.index]
            E = np.swapaxes(Qb, -1, -2) @ Wl                      # columns e_k(q)
            out[:, sl.start:sl.start + 3] = p - np.einsum("a,nad->nd", wo, Qb)
            out[:, sl.start + 3:sl.stop] = 0.5 * np.cross(E, R, axis=-2).sum(-1)
        return out

    # coupled joints ---------------------------------------------------------------------------------
    def _coupled_parts(self, q, j):
        """(θ, f (n, k), f' (n, k), r_P, A, r_C, n1, n2 (parent normals), u_C) of coupled joint j."""
        m = self.model
        theta = m.joint_angle(q, j.name)
        r_P, A, r_C = m.coupled_translation_parts(q, j)
        Q = self._Q(q)
        Qp = Q[:, j.parent_body]
        n1, n2 = np.einsum("a,nad->nd", j.n1_w, Qp), np.einsum("a,nad->nd", j.n2_w, Qp)
        f, df = (j.coupling.translation.function_values(theta, k) for k in (0, 1))
        return theta, f, df, r_P, A, r_C, n1, n2, Q[:, j.child_body, 2]

    def _phi_coupled(self, q, out):
        """The coupled joints' rows of Φ: r_P + Σ_k f_k(θ) a_k − r_C, n1·u_C, n2·u_C."""
        for j, rows in zip(self._coupled, self._coupled_rows, strict=True):
            _, f, _, r_P, A, r_C, n1, n2, u_C = self._coupled_parts(q, j)
            out[:, rows[:3]] = r_P + np.einsum("nk,nkd->nd", f, A) - r_C
            out[:, rows[3]], out[:, rows[4]] = _dot(n1, u_C), _dot(n2, u_C)

    def _coupled_jacobian(self, q, J):
        """The coupled joints' rows of Φq into J (n, n_rows, n_q + 12): the parent point moved by t(θ)
        (w_point + Σ f_k w_axes), the child point, and t'(θ) ∂θ/∂q for the translation's slide with θ."""
        eye = np.eye(3)
        for j, rows in zip(self._coupled, self._coupled_rows, strict=True):
            c = j.coupling
            _, f, df, _, A, _, n1, n2, u_C = self._coupled_parts(q, j)
            cp, cc = self._col(j.parent_body) + np.arange(12), self._col(j.child_body) + np.arange(12)
            n = q.shape[0]
            J[:, rows[:3, None], cp] += np.einsum("na,de->ndae", c.w_point + f @ c.w_axes, eye).reshape(n, 3, 12)
            J[:, rows[:3, None], cc] -= np.kron(c.w_child, eye)
            slide = np.einsum("nk,nkd->nd", df, A)
            J[:, rows[:3], :self.n_q] += slide[:, :, None] * self.model.joint_angle_gradient(q, j.name)[:, None, :]
            for r, nw, nv in ((rows[3], j.n1_w, n1), (rows[4], j.n2_w, n2)):
                J[:, r, cp] += np.einsum("a,nd->nad", nw, u_C).reshape(n, 12)
                J[:, r, cc[6:9]] += nv

    def _gamma_coupled(self, q, qd, out):
        """The coupled joints' rows of γ: −(f'' θ̇² + f' κ) a_k − 2 f' θ̇ ȧ_k (κ = q̇ᵀ ∂²θ/∂q² q̇) and
        −2 ṅ_k·u̇_C."""
        m = self.model
        Qd = m.blocks(qd)
        Qd[:, -1] = 0.0                                           # ground does not move
        for j, rows in zip(self._coupled, self._coupled_rows, strict=True):
            c = j.coupling
            theta, _, df, _, A, _, _, _, _ = self._coupled_parts(q, j)
            rate = np.einsum("nq,nq->n", m.joint_angle_gradient(q, j.name), qd)
            kappa = m.joint_angle_curvature(q, qd, j.name)
            d2f = c.translation.function_values(theta, 2)
            Qdp = Qd[:, j.parent_body]
            Ad = np.einsum("ka,nad->nkd", c.w_axes, Qdp)
            acc = np.einsum("nk,nkd->nd", d2f * rate[:, None] ** 2 + df * kappa[:, None], A) \
                + 2 * rate[:, None] * np.einsum("nk,nkd->nd", df, Ad)
            out[:, rows[:3]] = -acc
            u_Cd = Qd[:, j.child_body, 2]
            out[:, rows[3]] = -2 * _dot(np.einsum("a,nad->nd", j.n1_w, Qdp), u_Cd)
            out[:, rows[4]] = -2 * _dot(np.einsum("a,nad->nd", j.n2_w, Qdp), u_Cd)

    # Φq ---------------------------------------------------------------------------------------------
    def _structural_jacobian(self, q) -> np.ndarray:
        """The rigid-body and joint rows of Φq (n, n_struct, n_q), exact."""
        q = np.atleast_2d(q)
        n, nb, nq = q.shape[0], self.model.n_bodies, self.n_q
        Q = self._Q(q)
        J = np.zeros((n, self._n_struct, nq + 12))       # ground's 12 columns are dropped
        if nb:
            rij, u, v = Q[:, :nb, 1] - Q[:, :nb, 0], Q[:, :nb, 2], Q[:, :nb, 3]
            z = np.zeros_like(u)
            d = np.stack([
                np.stack([-2 * rij, 2 * rij, z, z], -2),
                np.stack([z, z, 2 * u, z], -2),
                np.stack([z, z, z, 2 * v], -2),
                np.stack([-u, u, rij, z], -2),
                np.stack([-v, v, z, rij], -2),
                np.stack([z, z, v, u], -2)], 2)                     # (n, nb, 6, 4, 3)
            cols = self._cols(range(nb))                            # (nb, 12)
            J[:, self._rigid_rows[:, :, None], cols[:, None, :]] = d.reshape(n, nb, 6, 12)
        if self._rev:
            nr = len(self._rev)
            Qp, Qc = Q[:, self._rev_pb], Q[:, self._rev_cb]
            nvec = np.einsum("jka,njad->njkd", self._rev_nw, Qp)   # (n, nr, 2, 3)
            dp = np.zeros((n, nr, 5, 4, 3))
            dc = np.zeros((n, nr, 5, 4, 3))
            eye = np.eye(3)
            dp[:, :, :3] = np.einsum("ja,de->jdae", self._rev_pw, eye)[None]
            dc[:, :, :3, 0] = -eye
            dp[:, :, 3:] = np.einsum("jka,njd->njkad", self._rev_nw, Qc[:, :, 2])
            dc[:, :, 3:, 2] = nvec
            rows = self._rev_rows[:, :, None]
            J[:, rows, self._cols(self._rev_pb)[:, None, :]] += dp.reshape(n, nr, 5, 12)
            J[:, rows, self._cols(self._rev_cb)[:, None, :]] += dc.reshape(n, nr, 5, 12)
        return J[:, :, :nq]

    def _driver_jacobian(self, q, Q, values, J):
        n, nq = q.shape[0], self.n_q
        for k, j in enumerate(self._angle):
            J[:, self._angle_rows[k], :nq] = -self.model.joint_angle_gradient(q, j.name)
        for d, ref, axes in self._point:
            sl = self._by_name[d.name].slice
            J[:, sl, :nq] = -self.model.point_jacobian(ref)[axes]
        for d, body, wo, Wl in self._pose:
            sl = self._by_name[d.name].slice
            J[:, sl.start:sl.start + 3, body.slice] = -np.kron(wo, np.eye(3))
            # ψ = ½ Σ_k e_k × d_k = −½ Σ_k [d_k]× e_k with e_k = Σ_a Wl[a, k] Q[a]
            R = values[d.name][1] if values is not None else np.swapaxes(Q[:, body.index], -1, -2) @ Wl
            Sk = skew(np.swapaxes(np.broadcast_to(R, (n, 3, 3)), -1, -2))   # (n, k, 3, 3)
            blk = -0.5 * np.einsum("ak,nkde->ndae", Wl, Sk)
            J[:, sl.start + 3:sl.stop, body.slice] = blk.reshape(n, 3, 12)

    # ν and γ ----------------------------------------------------------------------------------------
    def nu(self, q, values: dict) -> np.ndarray:
        """ν = −Φt (n, n_rows)."""
        q = np.atleast_2d(q)
        n = q.shape[0]
        out = np.zeros((n, self.n_rows))
        for k, j in enumerate(self._angle):
            out[:, self._angle_rows[k]] = -values[j.name + ".driver"][1]
        for d, _ref, axes in self._point:
            out[:, self._by_name[d.name].slice] = -values[d.name][1][:, axes]
        Q = self._Q(q) if self._pose else None
        for d, body, _wo, Wl in self._pose:
            sl = self._by_name[d.name].slice
            p, R, vel, w = values[d.name][:4]
            E = np.swapaxes(Q[:, body.index], -1, -2) @ Wl
            Rd = np.cross(w[:, :, None], R, axis=-2)               # ḋ_k = ω × d_k (columns)
            out[:, sl.start:sl.start + 3] = -vel
            out[:, sl.start + 3:sl.stop] = -0.5 * np.cross(E, Rd, axis=-2).sum(-1)
        return out

    def _gamma_drivers(self, q, qd, values: dict, out):
        """The driver rows of γ, into ``out``."""
        for k, j in enumerate(self._angle):    # φ = θ_d − θ(q): γ = q̇ᵀ ∂²θ/∂q² q̇ − θ̈_d
            out[:, self._angle_rows[k]] = self.model.joint_angle_curvature(q, qd, j.name) \
                - values[j.name + ".driver"][2]
        for d, _ref, axes in self._point:
            out[:, self._by_name[d.name].slice] = -values[d.name][2][:, axes]
        if self._pose:
            Q, Qd = self._Q(q), self.model.blocks(qd)
        for d, body, _wo, Wl in self._pose:
            sl = self._by_name[d.name].slice
            p, R, vel, w, acc, alpha = values[d.name]
            E = np.swapaxes(Q[:, body.index], -1, -2) @ Wl
            Ed = np.swapaxes(Qd[:, body.index], -1, -2) @ Wl
            Rd = np.cross(w[:, :, None], R, axis=-2)
            Rdd = np.cross(alpha[:, :, None], R, axis=-2) + np.cross(w[:, :, None], Rd, axis=-2)
            out[:, sl.start:sl.start + 3] = -acc
            out[:, sl.start + 3:sl.stop] = -0.5 * (2 * np.cross(Ed, Rd, axis=-2)
                                                   + np.cross(E, Rdd, axis=-2)).sum(-1)

    # reactions --------------------------------------------------------------------------------------
    def joint_reactions(self, q, lam) -> dict:
        """Per revolute joint: (force parent→child (n, 3) [N], moment normal to the axis (n, 3) [N·m]),
        ground frame, from λ (n, n_rows)."""
        q, lam = np.atleast_2d(q), np.atleast_2d(lam)
        Q = self._Q(q)
        out = {}
        rows_of = dict(zip(self._rev + self._coupled, list(self._rev_rows) + self._coupled_rows, strict=True))
        for j in self.model.joints:                              # in the model's joint order
            if j not in rows_of:
                continue
            rows = rows_of[j]
            n1 = np.einsum("a,nad->nd", j.n1_w, Q[:, j.parent_body])
            n2 = np.einsum("a,nad->nd", j.n2_w, Q[:, j.parent_body])
            l1, l2 = lam[:, rows[3], None], lam[:, rows[4], None]
            out[j.name] = (lam[:, rows[:3]], l2 * n1 - l1 * n2)
        return out
