"""Rotations on scipy's Rotation against closed forms written out by hand."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.multibody.rotations import (
    body_fixed_rotation,
    matrices_from_quaternions,
    matrix_from_rpy,
    quaternions_from_matrices,
    rotation_about,
    rpy_from_matrix,
    skew,
)


def rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rodrigues(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


def test_skew_is_the_cross_product_matrix():
    a, b = np.array([0.3, -1.2, 2.0]), np.array([-0.7, 0.4, 0.1])
    assert skew(a) @ b == pytest.approx(np.cross(a, b), abs=1e-15)


def test_rotation_about_equals_rodrigues_for_any_axis_and_angle():
    rng = np.random.default_rng(3)
    for _ in range(20):
        axis, angle = rng.normal(size=3), rng.uniform(-7, 7)
        assert np.abs(rotation_about(axis, angle) - rodrigues(axis, angle)).max() < 1e-15 * 8


def test_rotation_about_is_vectorised_over_angles():
    angles = np.linspace(-3, 3, 7).reshape(7, 1)
    R = rotation_about([0, 0, 2.0], angles)
    assert R.shape == (7, 1, 3, 3)
    assert np.allclose(R[:, 0], [rz(a) for a in angles[:, 0]], atol=1e-15)


def test_body_fixed_rotation_multiplies_the_axis_rotations_in_order():
    angles = np.array([[0.4, -1.1, 2.3], [-0.2, 0.7, 0.05]])
    for axes, mats in (("xyz", (rx, ry, rz)), ("zxy", (rz, rx, ry))):
        expected = [mats[0](a) @ mats[1](b) @ mats[2](c) for a, b, c in angles]
        assert np.abs(body_fixed_rotation(axes, angles) - expected).max() < 1e-15 * 4


def test_rpy_is_the_urdf_fixed_axis_sequence():
    roll, pitch, yaw = 0.2, -0.5, 1.3
    assert np.abs(matrix_from_rpy((roll, pitch, yaw)) - rz(yaw) @ ry(pitch) @ rx(roll)).max() < 1e-15 * 4


def test_rpy_round_trips_including_gimbal_lock():
    mats = list(Rotation.random(20, random_state=4).as_matrix())
    mats += [rz(0.4) @ ry(np.pi / 2), rz(-1.0) @ ry(-np.pi / 2) @ rx(0.3)]
    for R in mats:
        assert np.abs(matrix_from_rpy(rpy_from_matrix(R)) - R).max() < 1e-12


def test_quaternions_round_trip_with_non_negative_w():
    R = np.array([rz(2.9) @ rx(0.3), ry(-3.1), np.eye(3)])
    quat = quaternions_from_matrices(R)
    assert np.all(quat[:, 3] >= 0) and np.allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-15)
    assert np.abs(matrices_from_quaternions(quat) - R).max() < 1e-15 * 8
