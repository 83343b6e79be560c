"""Φ, Φq and γ of every row kind against finite differences; the λ layout."""

from pathlib import Path

import numpy as np
import pytest

from pipeline.multibody.constraints import AngleDriver, ConstraintSet, PointDriver, PoseDriver
from pipeline.multibody.natural_coordinates import load_model, rotation_about

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def floating():
    model = load_model(DATA / "leg_floating.urdf")
    drivers = [AngleDriver(j) for j in model.moving_joints[:-1]] + [PoseDriver("pelvis"),
                                                                     PointDriver("foot", (0.1, 0, 0), "xz")]
    return model, ConstraintSet(model, drivers)


def values_at(t):
    """Driver motion as exact functions of t (value, first and second derivative)."""
    w = np.array([0.3, -0.2, 0.5])
    R0 = rotation_about(np.array([0, 0, 1.0]), 0.4)
    R = rotation_about(w / np.linalg.norm(w), np.linalg.norm(w) * t) @ R0
    vals = {f"{j}.driver": (np.array([0.3 * np.sin(t + k)]), np.array([0.3 * np.cos(t + k)]),
                            np.array([-0.3 * np.sin(t + k)]))
            for k, j in enumerate(["hip_flexion", "hip_adduction", "hip_rotation", "knee"])}
    p = np.array([0.1 * t, 0.02 * t * t, 0.9])
    vals["pelvis.pose_driver"] = (p[None], R[None], np.array([[0.1, 0.04 * t, 0]]), w[None],
                                  np.array([[0, 0.04, 0]]), np.zeros((1, 3)))
    vals["foot.point_driver"] = (np.array([[0.2 + t, 0, 0.1 * t * t]]), np.array([[1.0, 0, 0.2 * t]]),
                                 np.array([[0, 0, 0.2]]))
    return vals


def test_layout_names_every_block(floating):
    model, cs = floating
    names = [b.name for b in cs.blocks]
    assert names[:len(model.bodies)] == [f"{b.name}.rigid" for b in model.bodies]
    assert "knee.force" in names and "knee.moment" in names and "knee.driver" in names
    assert cs.block("knee.force").slice.stop - cs.block("knee.force").slice.start == 3
    assert cs.n_rows == len(cs.row_names) == 6 * 6 + 5 * 5 + 4 + 6 + 2
    assert set(cs.driver_rows) == {r for b in cs.blocks if b.kind.endswith("driver")
                                   for r in range(b.slice.start, b.slice.stop)}


def test_jacobian_matches_finite_differences(floating):
    model, cs = floating
    rng = np.random.default_rng(3)
    q = model.q_from_joint_angles({"knee": -0.6, "hip_flexion": 0.5}) + 0.01 * rng.standard_normal(model.n_q)
    vals = values_at(0.7)
    J = cs.jacobian(q, vals)[0]
    h = 1e-6
    fd = np.array([(cs.phi(q + h * e, vals)[0] - cs.phi(q - h * e, vals)[0]) / (2 * h) for e in np.eye(model.n_q)]).T
    assert J == pytest.approx(fd, abs=1e-7)


def test_nu_and_gamma_match_the_time_derivatives_along_a_path(floating):
    """Along q(t) = q0 + t q̇ + ½t² q̈: Φq q̇ − ν = dΦ/dt and Φq q̈ − γ = d²Φ/dt²."""
    model, cs = floating
    rng = np.random.default_rng(4)
    q0 = model.q_from_joint_angles({"knee": -0.6})
    qd, qdd = 0.2 * rng.standard_normal(model.n_q), 0.2 * rng.standard_normal(model.n_q)
    t0, h = 0.7, 1e-4
    phi = lambda t: cs.phi(q0 + (t - t0) * qd + 0.5 * (t - t0) ** 2 * qdd, values_at(t))[0]  # noqa: E731
    vals = values_at(t0)
    J = cs.jacobian(q0, vals)[0]
    d1 = (phi(t0 + h) - phi(t0 - h)) / (2 * h)
    d2 = (phi(t0 + h) - 2 * phi(t0) + phi(t0 - h)) / h ** 2
    assert J @ qd - cs.nu(q0, vals)[0] == pytest.approx(d1, rel=1e-6, abs=1e-7)
    assert J @ qdd - cs.gamma(q0, qd, vals)[0] == pytest.approx(d2, rel=1e-4, abs=1e-4)


def test_angle_driver_residual_is_wrapped_not_singular_at_pi():
    model = load_model(DATA / "two_link_arm.urdf")
    cs = ConstraintSet(model, [AngleDriver("elbow")])
    q = model.q_from_joint_angles({"elbow": np.pi - 1e-3})
    vals = {"elbow.driver": (np.array([-np.pi + 1e-3]), np.zeros(1), np.zeros(1))}
    assert cs.phi(q, vals)[0, cs.block("elbow.driver").slice][0] == pytest.approx(2e-3, abs=1e-12)
    assert np.linalg.norm(cs.jacobian(q)[0, cs.block("elbow.driver").slice]) > 1.0


@pytest.mark.parametrize("with_drivers", [False, True])
def test_frame_terms_are_phi_jacobian_nu_and_gamma_at_one_state(floating, with_drivers):
    """The one-state evaluation of the integrator's right-hand side: the structural rows from the quadratic form's
    non-zeros (no drivers), the driver rows through the frame functions (drivers)."""
    model, driven = floating
    cs = driven if with_drivers else ConstraintSet(model, [])
    vals = values_at(0.7) if with_drivers else {}
    rng = np.random.default_rng(5)
    q = model.q_from_joint_angles({"knee": -0.6, "hip_flexion": 0.5}) + 0.01 * rng.standard_normal(model.n_q)
    qd = rng.standard_normal(model.n_q)
    phi, J, nu, gamma = cs.frame_terms(q, qd, vals)
    assert np.array_equal(J, cs.jacobian(q, vals)[0])
    assert phi == pytest.approx(cs.phi(q, vals)[0], rel=0, abs=1e-14)                 # rounding of ½ qᵀH q
    assert np.array_equal(nu, cs.nu(q, vals)[0])
    assert gamma == pytest.approx(cs.gamma(q, qd, vals)[0], rel=1e-14, abs=1e-14)
