"""Muscle paths on the natural-coordinate model (pipeline.musculoskeletal.paths): lengths, gradients, rates
and moment arms against finite differences and against Pinocchio's own frame placements."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pipeline.multibody.natural_coordinates import load_model
from pipeline.musculoskeletal.muscle_set import MuscleSet, load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


@pytest.fixture(scope="module")
def upper_limb():
    model = load_model(ROBOTS / "upper_limb" / "upper_limb.urdf")
    return model, MusclePaths(model, load_muscle_set(ROBOTS / "upper_limb" / "muscles.toml"))


@pytest.fixture(scope="module")
def lower_limb():
    model = load_model(ROBOTS / "lower_limb" / "lower_limb.urdf")
    return model, MusclePaths(model, load_muscle_set(ROBOTS / "lower_limb" / "muscles.toml"))


def _gradient_error(paths, q, rng, h=1e-6):
    """max |∂L/∂q · d − (L(q + h d) − L(q − h d)) / 2h| over random unit directions d [m]."""
    kin = paths.kinematics(q[None])
    worst = 0.0
    for _ in range(4):
        d = rng.standard_normal(q.shape)
        d /= np.linalg.norm(d)
        fd = (paths.kinematics((q + h * d)[None]).length - paths.kinematics((q - h * d)[None]).length) / (2 * h)
        worst = max(worst, float(np.abs(kin.gradient[0] @ d - fd[0]).max()))
    return worst


def test_gradient_matches_finite_differences_through_via_points(upper_limb):
    model, paths = upper_limb
    rng = np.random.default_rng(1)
    for angle in (0.3, 1.2, 2.2):
        q = model.q_from_joint_angles({"elbow": angle})
        assert _gradient_error(paths, q, rng) < 1e-8


def test_gradient_includes_the_sliding_of_moving_points(lower_limb):
    model, paths = lower_limb
    moving = [m.name for m in paths.muscle_set.muscles if any(p.moving for p in m.path)]
    assert moving, "the lower limb set should have moving points (knee)"
    sub = MusclePaths(model, paths.muscle_set.subset(moving))
    rng = np.random.default_rng(2)
    q = model.q_from_joint_angles({"knee_angle_r": -0.7, "hip_flexion_r": 0.3, "ankle_angle_r": 0.1})
    assert _gradient_error(sub, q, rng) < 1e-7


def test_rate_is_the_time_derivative_of_length(upper_limb):
    model, paths = upper_limb
    theta = lambda t: 1.0 + 0.6 * np.sin(3.0 * t)  # noqa: E731
    t, h = 0.4, 1e-6
    q = model.q_from_joint_angles({"elbow": theta(t)})
    qd = model.joint_tangent(q, "elbow") * 1.8 * np.cos(3.0 * t)
    rate = paths.kinematics(q[None], qd[None]).rate[0]
    lp = paths.kinematics(model.q_from_joint_angles({"elbow": theta(t + h)})[None]).length[0]
    lm = paths.kinematics(model.q_from_joint_angles({"elbow": theta(t - h)})[None]).length[0]
    np.testing.assert_allclose(rate, (lp - lm) / (2 * h), atol=1e-8)


def test_moment_arms_match_pinocchio_path_lengths(upper_limb):
    model, paths = upper_limb
    pm = pin.buildModelFromUrdf(str(model.file))
    pd = pm.createData()

    def lengths(theta):
        pin.framesForwardKinematics(pm, pd, np.array([theta]))
        out = []
        for muscle in paths.muscle_set.muscles:
            pts = []
            for p in muscle.path:
                M = pd.oMf[pm.getFrameId(p.link)]
                pts.append(M.rotation @ np.asarray(p.xyz) + M.translation)
            out.append(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
        return np.array(out)

    h = 1e-6
    angles = np.array([0.2, 0.9, 1.5708, 2.3])
    q = np.array([model.q_from_joint_angles({"elbow": a}) for a in angles])
    ours = paths.moment_arms(q, "elbow")
    for k, a in enumerate(angles):
        np.testing.assert_allclose(paths.kinematics(q[k][None]).length[0], lengths(a), atol=1e-12)
        np.testing.assert_allclose(ours[k], -(lengths(a + h) - lengths(a - h)) / (2 * h), atol=1e-8)


def test_conditional_point_switches_the_path(lower_limb):
    model, paths = lower_limb
    cond = [(m, k, p) for m in paths.muscle_set.muscles for k, p in enumerate(m.path) if p.active]
    assert cond, "the lower limb set should have conditional points"
    muscle, k, point = cond[0]
    joint, lo, hi = point.active
    sub = MusclePaths(model, paths.muscle_set.subset([muscle.name]))
    inside = model.q_from_joint_angles({joint: 0.5 * (lo + hi)})
    outside = model.q_from_joint_angles({joint: lo - 0.2})
    n_in = len(sub.kinematics(inside[None]).points[0][0])
    n_out = len(sub.kinematics(outside[None]).points[0][0])
    assert n_in == len(muscle.path) and n_out == len(muscle.path) - 1


def test_power_of_the_generalized_force_is_minus_tension_times_lengthening_rate(upper_limb):
    """Eq. 3.28–3.34 built point by point, Σ C_pᵀ (u_out − u_in) F, against −F·dL/dt by finite
    differences along a motion: the path does work −F·L̇ on the bodies."""
    model, paths = upper_limb
    theta = lambda t: 1.1 + 0.5 * np.sin(2.0 * t)  # noqa: E731
    t, h, F = 0.3, 1e-6, 250.0
    q = model.q_from_joint_angles({"elbow": theta(t)})
    qd = model.joint_tangent(q, "elbow") * 1.0 * np.cos(2.0 * t)
    lp = paths.kinematics(model.q_from_joint_angles({"elbow": theta(t + h)})[None]).length[0]
    lm = paths.kinematics(model.q_from_joint_angles({"elbow": theta(t - h)})[None]).length[0]
    rate = (lp - lm) / (2 * h)
    for m, muscle in enumerate(paths.muscle_set.muscles):
        refs = [model.locate(p.link, p.xyz) for p in muscle.path]
        r = np.array([model.point_position(q, ref) for ref in refs])
        u = np.diff(r, axis=0)
        u /= np.linalg.norm(u, axis=1)[:, None]
        g = np.zeros(model.n_q)
        for k, ref in enumerate(refs):
            u_out = u[k] if k < len(u) else np.zeros(3)
            u_in = u[k - 1] if k > 0 else np.zeros(3)
            g += model.point_jacobian(ref).T @ (u_out - u_in) * F
        assert g @ qd == pytest.approx(-F * rate[m], abs=1e-6)


def test_stacked_fixed_point_paths_equal_the_per_muscle_evaluation(upper_limb):
    """Paths of fixed points are evaluated all at once; a conditional point that is always present sends
    the same muscles through the per-muscle evaluation: both give the same numbers, per state and batched."""
    model, paths = upper_limb
    always = ("elbow", -10.0, 10.0)
    muscles = tuple(dataclasses.replace(m, path=(dataclasses.replace(m.path[0], active=always),) + m.path[1:])
                    for m in paths.muscle_set.muscles)
    general = MusclePaths(model, MuscleSet(muscles, paths.muscle_set.source))
    rng = np.random.default_rng(3)
    angles = np.array([0.1, 1.3, 2.4])
    q = model.q_from_joint_angles({"elbow": angles})
    qd = model.joint_tangent(q, "elbow") * rng.normal(size=(3, 1))
    batched = paths.kinematics(q, qd)
    for f in range(len(angles)):
        stacked, reference = paths.kinematics(q[f][None], qd[f][None]), general.kinematics(q[f][None], qd[f][None])
        for kin in (stacked, batched):
            k = 0 if kin is stacked else f
            np.testing.assert_allclose(kin.length[k], reference.length[0], rtol=0, atol=1e-14)
            np.testing.assert_allclose(kin.rate[k], reference.rate[0], rtol=0, atol=1e-13)
            np.testing.assert_allclose(kin.gradient[k], reference.gradient[0], rtol=0, atol=1e-13)
            for m in range(paths.n_muscles):
                np.testing.assert_allclose(kin.points[m][k], reference.points[m][0], rtol=0, atol=1e-15)
