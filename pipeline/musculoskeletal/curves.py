"""Muscle curves over a joint's range: path length, fiber length, moment arm and torque capacity.

A joint ``j`` is swept over its range (its URDF ``<limit>``; [−π, π] for a continuous joint),
every other joint held at a given pose, and for each muscle that crosses ``j`` (:func:`crossings`)
at each angle θ [rad]:

- the path length ``Lp(θ)`` [m] (:class:`pipeline.musculoskeletal.paths.MusclePaths`);
- the fiber length ``L(θ)`` [m] with a rigid tendon, in the set's muscle model (thesis:
  ``L = (Lp − LT)/cos α``; thelen2003, millard2012: fixed-width pennation, ``L = √(h² + (Lp − LT)²)``), ``L/L0``
  and the pennation angle α [rad] (:func:`pipeline.musculoskeletal.fibers.fiber_state`);
- the moment arm ``r(θ) = −∂Lp/∂θ`` [m] (OpenSim's sign: positive when the tension turns the
  child positively about the joint axis), the other joint angles held
  (:meth:`~pipeline.musculoskeletal.paths.MusclePaths.moment_arms`);
- the isometric active force at full activation along the fiber ``F̂_CE(L, 0)`` [N] (thesis Eq. 2.7:
  F_L(L)·F_V(0)/F0 = F_L(L); thelen2003, millard2012: F0·f_L(L/L0)), and along the path ``F̂_CE cos α``;
- the torque capacity ``T(θ) = F̂_CE cos α · r`` [N·m]: the moment about ``j`` of the fresh muscle
  (RC = 1) at a = 1 and L̇ = 0, the entry of the frame problem's χ (thesis Eq. 3.36) for the
  joint's angle; and the passive moment ``F_PE cos α · r`` [N·m] (thesis Eq. 2.11; thelen2003's, millard2012's f_PE).

These are the quantities OpenSim's GUI plots against a coordinate (Length, FiberLength,
NormalizedFiberLength, MomentArm, ActiveFiberForceAlongTendon × MomentArm). Nothing here reads a
file; :mod:`pipeline.inspection` writes, plots and checks them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from muscles.hill import muscle_arrays
from pipeline.errors import InputError
from pipeline.multibody.natural_coordinates import GROUND_BODY, Model
from pipeline.musculoskeletal.fibers import fiber_state
from pipeline.musculoskeletal.paths import MusclePaths

CONTINUOUS_RANGE = (-math.pi, math.pi)
"""The range [rad] a joint without limits (continuous) is swept over."""


def joint_range(model: Model, joint: str) -> tuple[float, float]:
    """(lower, upper) [rad] of a revolute or continuous joint: its URDF ``<limit>``, or
    :data:`CONTINUOUS_RANGE` for a joint without one."""
    model.joint(joint)
    if joint not in model.moving_joints:
        raise InputError("is not a revolute or continuous joint: it has no angle to sweep", file=model.file,
                         item=f"joint '{joint}'", fix="use one of: " + ", ".join(model.moving_joints))
    limits = next(j.limits for j in model.spec.joints if j.name == joint)
    return CONTINUOUS_RANGE if limits is None else (float(limits[0]), float(limits[1]))


def sweep(lower: float, upper: float, step: float) -> np.ndarray:
    """Angles [rad] from ``lower`` to ``upper`` both included, evenly spaced at most ``step`` [rad] apart
    (a range a millionth of a step longer than a whole number of steps, a limit rounded in the URDF, is
    that number of steps)."""
    if not step > 0:
        raise ValueError(f"step {step} must be > 0")
    return np.linspace(lower, upper, max(2, math.ceil((upper - lower) / step - 1e-6) + 1))


def _downstream_bodies(model: Model) -> dict[str, frozenset[int]]:
    """The bodies downstream of each revolute or continuous joint: its child body and the bodies below it."""
    parent = {j.child_body: j.parent_body for j in model.joints if j.type != "fixed"}

    def below(body: int, top: int) -> bool:
        while body != GROUND_BODY:
            if body == top:
                return True
            body = parent[body]
        return False

    joints = {j.name: j for j in model.joints}
    return {name: frozenset(b.index for b in model.bodies if below(b.index, joints[name].child_body))
            for name in model.moving_joints}


def crossings(paths: MusclePaths) -> dict[str, tuple[str, ...]]:
    """The joints each muscle crosses (muscle name → revolute or continuous joints, in the URDF's order).

    A muscle crosses a joint when its path has points on both sides of it, one on a body downstream
    of the joint and one not (ground or upstream), or a conditional or moving point whose presence or
    position follows the joint's angle: exactly the joints whose angles its length can depend on."""
    model = paths.model
    downstream = _downstream_bodies(model)
    out = {}
    for m in paths.muscle_set.muscles:
        bodies = {model.link_body(p.link) for p in m.path}
        follows = {spec[0] for p in m.path for spec in (p.active, p.moving) if spec is not None}
        out[m.name] = tuple(j for j in model.moving_joints
                            if j in follows or len({b in downstream[j] for b in bodies}) == 2)
    return out


@dataclass(frozen=True)
class JointCurves:
    """The curves of the muscles crossing ``joint`` over ``angle`` (n,) [rad], the other joints at
    ``pose`` (joint → angle [rad]); per angle and muscle (n, m), muscles in ``muscles``' order:
    path_length Lp [m]; fiber_length L [m]; pennation α [rad]; moment_arm r = −∂Lp/∂θ [m]; fhat_ce, the
    isometric active force at full activation along the fiber [N]; f_pe, the passive force [N]; and of
    each muscle (m,): optimal_fiber_length L0 and tendon_length LT [m], max_isometric_force F0 [N]."""

    joint: str
    angle: np.ndarray
    pose: dict
    muscles: tuple[str, ...]
    path_length: np.ndarray
    fiber_length: np.ndarray
    optimal_fiber_length: np.ndarray
    tendon_length: np.ndarray
    max_isometric_force: np.ndarray
    pennation: np.ndarray
    moment_arm: np.ndarray
    fhat_ce: np.ndarray
    f_pe: np.ndarray

    @property
    def normalized_fiber_length(self) -> np.ndarray:
        """L/L0 [-]."""
        return self.fiber_length / self.optimal_fiber_length

    @property
    def force_capacity(self) -> np.ndarray:
        """F̂_CE cos α [N]: the isometric active force at full activation along the path."""
        return self.fhat_ce * np.cos(self.pennation)

    @property
    def torque_capacity(self) -> np.ndarray:
        """F̂_CE cos α · r [N·m]: the moment about the joint at full activation (module docstring)."""
        return self.force_capacity * self.moment_arm

    @property
    def passive_moment(self) -> np.ndarray:
        """F_PE cos α · r [N·m]: the moment of the passive force about the joint."""
        return self.f_pe * np.cos(self.pennation) * self.moment_arm


def joint_curves(paths: MusclePaths, joint: str, angle, pose: dict | None = None,
                 muscles: list[str] | None = None) -> JointCurves:
    """The :class:`JointCurves` of ``muscles`` (default: those crossing ``joint``, :func:`crossings`) with
    ``joint`` at each ``angle`` (n,) [rad] and every other joint at ``pose`` (joint → angle [rad];
    absent joints at 0, a floating base at the identity)."""
    model, muscle_set = paths.model, paths.muscle_set
    joint_range(model, joint)
    if muscles is None:
        crossing = crossings(paths)
        muscles = [m for m in paths.names if joint in crossing[m]]
    index = [paths.names.index(m) for m in muscles]
    angle = np.asarray(angle, dtype=float).reshape(-1)
    pose = {k: float(v) for k, v in (pose or {}).items() if k != joint}
    q = model.q_from_joint_angles({**pose, joint: angle})
    kin = paths.kinematics(q)
    r = paths.moment_arms(q, joint, kin)[:, index]
    chosen = muscle_set.subset(list(muscles))
    length = kin.length[:, index]
    # the path's gradient with respect to θ alone is −r: fiber_state's direction is then r cos α
    state = fiber_state(length, np.zeros_like(length), -r[..., None], muscle_arrays(chosen.parameters),
                        thelen=chosen.thelen2003_arrays(), millard=chosen.millard2012_arrays())
    params = chosen.parameters
    return JointCurves(joint, angle, pose, tuple(muscles), length, state.length,
                       np.array([p.L0 for p in params]), np.array([p.tendon_length for p in params]),
                       np.array([p.F0 for p in params]), np.asarray(state.pennation, float), r, state.fhat_ce,
                       state.f_pe)
