"""Pinocchio on the same URDF: the maps between its joint space and natural coordinates, and a
reference forward dynamics in joint space, for cross-checks.

Pinocchio is built from the same URDF (``pin.buildModelFromUrdf``; a ``floating`` joint becomes a
``JointModelFreeFlyer``, a ``continuous`` one a (cos θ, sin θ) joint). Conventions:
free-flyer q = [p, quaternion (x, y, z, w)], v = [v_O, ω] in the body (local) frame,
a = spatial acceleration in the local frame (linear part = Rᵀ r̈_O − ω × v_O).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from pipeline.multibody.forward_dynamics import IntegratorSettings
from pipeline.multibody.natural_coordinates import Model
from pipeline.multibody.rotations import matrices_from_quaternions, quaternions_from_matrices, skew, vee
from pipeline.multibody.urdf import read_urdf


class PinocchioBridge:
    """Pinocchio model of a :class:`Model`'s URDF and the maps both ways.

    A model with a coupled joint (``<natmus:coupled_translation>``) is refused: Pinocchio reads its URDF
    as a plain revolute, which is another mechanism (ValueError naming the joint)."""

    def __init__(self, model: Model):
        coupled = [j.name for j in model.joints if j.coupling is not None]
        if coupled:
            raise ValueError(f"{model.file}: joint '{coupled[0]}' has a coupled translation, which Pinocchio "
                             "cannot represent (it reads the URDF's fixed-centre revolute)")
        self.model = model
        self.pin_model = pin.buildModelFromUrdf(str(model.file))
        self.pin_data = self.pin_model.createData()
        self._frames = {b.index: self.pin_model.getFrameId(b.link) for b in model.bodies}
        self._joint_ids = {}
        for name in list(model.moving_joints) + ([model.floating_joint] if model.floating_joint else []):
            jid = self.pin_model.getJointId(name)
            j = self.pin_model.joints[jid]
            self._joint_ids[name] = (jid, j.idx_q, j.idx_v, j.nq)

    def joint_index(self, joint: str) -> tuple[int, int]:
        """(idx_q, idx_v) of a joint in Pinocchio's vectors."""
        _, iq, iv, _ = self._joint_ids[joint]
        return iq, iv

    def to_natural(self, q_pin, v_pin=None, a_pin=None):
        """Natural q, q̇, q̈ (n_q,) each (None where not given) from one Pinocchio state."""
        pm, pd, m = self.pin_model, self.pin_data, self.model
        has_v = v_pin is not None
        v_pin = np.zeros(pm.nv) if v_pin is None else np.asarray(v_pin, float)
        has_a = a_pin is not None
        a_pin = np.zeros(pm.nv) if a_pin is None else np.asarray(a_pin, float)
        pin.forwardKinematics(pm, pd, np.asarray(q_pin, float), v_pin, a_pin)
        pin.updateFramePlacements(pm, pd)
        q, qd, qdd = np.zeros(m.n_q), np.zeros(m.n_q), np.zeros(m.n_q)
        LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for b in m.bodies:
            fid = self._frames[b.index]
            M = pd.oMf[fid]
            R, p = M.rotation, M.translation
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R, p
            q[b.slice] = m.body_coordinates(b, T)
            vel = pin.getFrameVelocity(pm, pd, fid, LWA)
            acc = pin.getFrameClassicalAcceleration(pm, pd, fid, LWA)
            w, vo, al, ao = vel.angular, vel.linear, acc.angular, acc.linear
            rows_d, rows_a = [], []
            for _k, (x, is_point) in enumerate(((b.r_i_bar, True), (b.r_j_bar, True), (b.u_bar, False),
                                               (b.v_bar, False))):
                d = R @ x
                rows_d.append((vo if is_point else 0) + np.cross(w, d))
                rows_a.append((ao if is_point else 0) + np.cross(al, d) + np.cross(w, np.cross(w, d)))
            qd[b.slice] = np.concatenate(rows_d)
            qdd[b.slice] = np.concatenate(rows_a)
        return q, (qd if has_v else None), (qdd if has_a else None)

    def _body_motion(self, body, q, qd, qdd):
        """Rotation, ω, α (ground) of a body from natural coordinates."""
        Q, Qd, Qdd = (x[body.slice].reshape(4, 3) for x in (q, qd, qdd))
        R, Rd, Rdd = Q.T @ body.W, Qd.T @ body.W, Qdd.T @ body.W
        w = vee(Rd @ R.T)
        al = vee(Rdd @ R.T + Rd @ Rd.T)
        return R, w, al

    def from_natural(self, q, qd=None, qdd=None):
        """Pinocchio (q, v, a) from natural coordinates (zeros for v, a when not given)."""
        m, pm = self.model, self.pin_model
        q = np.asarray(q, float)
        qd = np.zeros(m.n_q) if qd is None else np.asarray(qd, float)
        qdd = np.zeros(m.n_q) if qdd is None else np.asarray(qdd, float)
        qp, vp, ap = pin.neutral(pm), np.zeros(pm.nv), np.zeros(pm.nv)
        for name, (_jid, iq, iv, nq) in self._joint_ids.items():
            joint = m.joint(name)
            if joint.type == "floating":
                body = m.bodies[joint.child_body]
                R, w, al = self._body_motion(body, q, qd, qdd)
                ref = m.locate(body.link, (0.0, 0.0, 0.0))
                p, pdot, pddot = (m.point_position(x, ref) for x in (q, qd, qdd))
                quat = quaternions_from_matrices(R)[0]             # of the nearest rotation
                R = matrices_from_quaternions(quat)[0]
                qp[iq:iq + 3] = p
                qp[iq + 3:iq + 7] = quat
                v_l, w_l = R.T @ pdot, R.T @ w
                vp[iv:iv + 3], vp[iv + 3:iv + 6] = v_l, w_l
                ap[iv:iv + 3] = R.T @ pddot - np.cross(w_l, v_l)
                ap[iv + 3:iv + 6] = R.T @ al
                continue
            theta = float(m.joint_angle(q, name))
            grad = m.joint_angle_gradient(q, name)
            if nq == 2:
                qp[iq:iq + 2] = np.cos(theta), np.sin(theta)
            else:
                qp[iq] = theta
            vp[iv] = grad @ qd
            ap[iv] = grad @ qdd + m.joint_angle_curvature(q, qd, name)
        return qp, vp, ap

    def random_state(self, rng, scale_v=1.0, scale_a=1.0):
        """A random Pinocchio state (q, v, a) for tests."""
        pm = self.pin_model
        lo = np.where(np.isfinite(pm.lowerPositionLimit), pm.lowerPositionLimit, -1.0)
        hi = np.where(np.isfinite(pm.upperPositionLimit), pm.upperPositionLimit, 1.0)
        lo, hi = np.clip(lo, -3.0, 3.0), np.clip(hi, -3.0, 3.0)
        qp = pin.randomConfiguration(pm, lo, hi)
        return qp, scale_v * rng.standard_normal(pm.nv), scale_a * rng.standard_normal(pm.nv)


def pinocchio_forward_dynamics(urdf: str | Path, q0, v0, t_eval, *, paths: Sequence[Sequence[tuple]] = (),
                               tension: Callable | None = None, gravity=(0.0, 0.0, -9.81),
                               settings: IntegratorSettings = IntegratorSettings()) -> np.ndarray:
    """Joint positions q (n, nq) at ``t_eval`` [s] from Pinocchio's ABA, integrated in joint space
    from (q0, v0) at t_eval[0] by :func:`scipy.integrate.solve_ivp` with ``settings``' method, rtol,
    atol and max_step: the independent reference for :func:`pipeline.multibody.forward_dynamics.forward_dynamics`.

    Tensions along ``paths`` act on the bodies: each path is a polyline through points
    ``(link, xyz)`` fixed in links (URDF link frame, [m]). From Pinocchio's frame placements and frame
    Jacobians (not from the natural-coordinate model): the points' ground positions r_k and Jacobians
    ∂r_k/∂q, the length ``L = Σ |r_{k+1} − r_k|`` [m], ``∂L/∂q = Σ u_kᵀ (∂r_{k+1}/∂q − ∂r_k/∂q)``, the
    rate ``L̇ = ∂L/∂q q̇`` [m/s], and the joint torques ``τ = −Σ_paths (∂L/∂q)ᵀ F`` [N·m] of the
    tensions ``F = tension(t, L (n_paths,), L̇ (n_paths,))`` [N] (Eq. 3.28–3.34 in joint space).

    Only joint spaces with nq = nv (revolute joints) are integrated; ``gravity`` [m/s²] in ground.
    A failed integration raises RuntimeError.
    """
    coupled = [j.name for j in read_urdf(urdf).joints if j.coupling is not None]
    if coupled:
        raise ValueError(f"{urdf}: joint '{coupled[0]}' has a coupled translation, which Pinocchio cannot represent")
    pm = pin.buildModelFromUrdf(str(urdf))
    if pm.nq != pm.nv:
        raise ValueError(f"joint space with nq = {pm.nq} != nv = {pm.nv} (continuous or floating joints)")
    pm.gravity.linear = np.asarray(gravity, float)
    pd = pm.createData()
    points = [[(pm.getFrameId(link), np.asarray(xyz, float)) for link, xyz in path] for path in paths]
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def path_gradients(q):
        """(L (n_paths,), ∂L/∂q (n_paths, nv)) at q."""
        pin.forwardKinematics(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        pin.computeJointJacobians(pm, pd, q)
        length, gradient = np.zeros(len(points)), np.zeros((len(points), pm.nv))
        for m, path in enumerate(points):
            r, J = [], []
            for fid, xyz in path:
                placement = pd.oMf[fid]
                d = placement.rotation @ xyz                        # point relative to the frame origin
                frame_jacobian = pin.getFrameJacobian(pm, pd, fid, lwa)  # [v_origin; ω] = J q̇
                r.append(placement.translation + d)
                J.append(frame_jacobian[:3] - skew(d) @ frame_jacobian[3:])
            for k in range(len(r) - 1):
                segment = r[k + 1] - r[k]
                length[m] += np.linalg.norm(segment)
                gradient[m] += segment / np.linalg.norm(segment) @ (J[k + 1] - J[k])
        return length, gradient

    def rhs(t, y):
        q, v = y[:pm.nq], y[pm.nq:]
        tau = np.zeros(pm.nv)
        if points:
            length, gradient = path_gradients(q)
            tau = -gradient.T @ np.asarray(tension(t, length, gradient @ v), float)
        return np.concatenate([v, pin.aba(pm, pd, q, v, tau)])

    t_eval = np.asarray(t_eval, float)
    y0 = np.concatenate([np.atleast_1d(np.asarray(q0, float)), np.atleast_1d(np.asarray(v0, float))])
    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), y0, method=settings.method, rtol=settings.rtol,
                    atol=settings.atol, max_step=settings.max_step, t_eval=t_eval)
    if not sol.success:
        raise RuntimeError(f"integration failed at t = {sol.t[-1]:.6g} s: {sol.message}")
    return sol.y[:pm.nq].T
