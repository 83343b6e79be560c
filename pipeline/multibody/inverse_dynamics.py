"""Inverse dynamics without muscles: all constraint forces λ per frame (thesis Eq. 3.18).

    Φqᵀ λ = g(q) − M q̈      (M constant, no velocity-dependent inertial terms)

solved exactly when Φq is square and regular (every degree of freedom driven), in the
minimum-norm least-squares sense otherwise. λ reads as documented in
:mod:`pipeline.multibody.constraints`: angle-driver λ = joint torque [N·m] (parent on child, about the
axis, as pinocchio.rnea), joint force rows = reaction force parent → child [N, ground].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.blas_threads import with_limited_blas_threads
from pipeline.multibody.constraints import ConstraintSet
from pipeline.multibody.kinematics import KinematicsResult, solve_linear
from pipeline.multibody.loads import Loads


@dataclass(frozen=True)
class IDResult:
    """Multipliers λ (n, n_rows) and their reading (see module docstring)."""

    time: np.ndarray
    lam: np.ndarray
    joint_torques: dict
    reaction_force_ground: dict
    reaction_force_child: dict
    reaction_moment_ground: dict
    driver_efforts: dict
    residual: np.ndarray


def constraint_forces(cs: ConstraintSet, q, qdd, g, values=None) -> tuple[np.ndarray, np.ndarray]:
    """λ (n, n_rows) solving Φqᵀ λ = g − M q̈ and the residual norm per frame."""
    J = cs.jacobian(np.atleast_2d(q), values)
    rhs = np.atleast_2d(g) - np.atleast_2d(qdd) @ cs.model.mass_matrix()
    JT = np.swapaxes(J, 1, 2)
    lam = solve_linear(JT, rhs)
    residual = np.linalg.norm(np.einsum("nqc,nc->nq", JT, lam) - rhs, axis=1)
    return lam, residual


@with_limited_blas_threads
def inverse_dynamics(cs: ConstraintSet, kin: KinematicsResult, loads: Loads | None = None) -> IDResult:
    """All λ per frame and their reports: joint torques [N·m], reaction forces [N] (ground, child frame)."""
    loads = Loads() if loads is None else loads
    model = cs.model
    g = loads.generalized_forces(model, kin.q)
    lam, residual = constraint_forces(cs, kin.q, kin.qdd, g, kin.values)
    torques, efforts = {}, {}
    for b in cs.blocks:
        if b.kind == "angle_driver":
            torques[b.joint] = lam[:, b.slice.start].copy()
        elif b.kind in ("point_driver", "pose_driver"):
            efforts[b.name] = lam[:, b.slice].copy()
    f_ground, f_child, m_ground = {}, {}, {}
    for name, (force, moment) in cs.joint_reactions(kin.q, lam).items():
        R = model.link_rotation(kin.q, model.joint(name).child)
        f_ground[name] = force
        f_child[name] = np.einsum("nji,nj->ni", R, force)
        m_ground[name] = moment
    return IDResult(kin.time, lam, torques, f_ground, f_child, m_ground, efforts, residual)
