"""Kinematic analysis: Newton–Raphson positions, velocities, accelerations; drivers; bad motions."""

from pathlib import Path

import numpy as np
import pytest

from pipeline.errors import InputError
from pipeline.multibody.constraints import AngleDriver, ConstraintSet, PointDriver, PoseDriver
from pipeline.multibody.kinematics import DriverMotion, KinematicsError, solve_kinematics
from pipeline.multibody.natural_coordinates import load_model, rotation_about

DATA = Path(__file__).parent / "data"
T = np.linspace(0.0, 1.0, 41)


def sine(a, w, c=0.0):
    return (c + a * np.sin(w * T), a * w * np.cos(w * T), -a * w * w * np.sin(w * T))


@pytest.fixture(scope="module")
def arm():
    model = load_model(DATA / "two_link_arm.urdf")
    return model, ConstraintSet(model, [AngleDriver("shoulder"), AngleDriver("elbow")])


def test_angle_drivers_reproduce_angles_rates_and_accelerations(arm):
    model, cs = arm
    global T
    T_coarse, T = T, np.linspace(0.0, 1.0, 801)
    motion = DriverMotion(T, angles={"shoulder": sine(0.8, 2.0), "elbow": sine(1.2, 3.0, 0.5)})
    T_fine, T = T, T_coarse
    kin = solve_kinematics(cs, motion)
    th = model.joint_angle(kin.q, "elbow")
    assert th == pytest.approx(motion.angles["elbow"][0], abs=1e-10)
    g = model.joint_angle_gradient(kin.q, "elbow")
    assert np.sum(g * kin.qd, 1) == pytest.approx(motion.angles["elbow"][1], abs=1e-9)
    # acceleration: finite difference of the computed velocity of the hand
    hand = model.locate("hand", (0, 0, 0))
    v = model.point_position(kin.qd, hand)
    a = model.point_position(kin.qdd, hand)
    dt = T_fine[1] - T_fine[0]
    assert (v[2:] - v[:-2]) / (2 * dt) == pytest.approx(a[1:-1], abs=1e-4 * np.abs(a).max())


def test_newton_converges_from_a_perturbed_guess_and_counts_iterations(arm):
    model, cs = arm
    motion = DriverMotion(T[:3], angles={"shoulder": tuple(x[:3] for x in sine(0.8, 2.0)),
                                   "elbow": tuple(x[:3] for x in sine(1.2, 3.0))})
    guess = model.q_from_joint_angles({"shoulder": 0.1, "elbow": 0.2}) + 0.01
    kin = solve_kinematics(cs, motion, q_guess=np.tile(guess, (3, 1)))
    assert kin.iterations.min() >= 2 and kin.residual.max() < 1e-10


def test_point_driver_places_the_hand_sequentially(arm):
    model, _ = arm
    cs = ConstraintSet(model, [PointDriver("hand", (0, 0, 0), "xz")])
    x = 0.3 + 0.1 * np.sin(T)
    motion = DriverMotion(T, points={"hand": (np.c_[x, 0 * T, -0.4 + 0 * T], np.c_[0.1 * np.cos(T), 0 * T, 0 * T],
                                        np.c_[-0.1 * np.sin(T), 0 * T, 0 * T])})
    kin = solve_kinematics(cs, motion, q_guess=model.q_from_joint_angles({"shoulder": 0.3, "elbow": 1.0}))
    p = model.point_position(kin.q, model.locate("hand", (0, 0, 0)))
    assert p[:, 0] == pytest.approx(x, abs=1e-10) and p[:, 2] == pytest.approx(-0.4, abs=1e-10)
    hand_rate = model.point_position(kin.qd, model.locate("hand", (0, 0, 0)))
    assert hand_rate[:, 0] == pytest.approx(0.1 * np.cos(T), abs=1e-8)


def test_pose_driver_moves_the_floating_pelvis():
    model = load_model(DATA / "leg_floating.urdf")
    cs = ConstraintSet(model, [PoseDriver("pelvis")] + [AngleDriver(j) for j in model.moving_joints])
    axis = np.array([0.0, 0.0, 1.0])
    R = rotation_about(axis, 0.5 * T)
    z = np.zeros_like(T)
    pose = (np.c_[T, z, 0.9 + z], R, np.c_[1 + z, z, z], np.c_[z, z, 0.5 + z], np.c_[z, z, z], np.c_[z, z, z])
    motion = DriverMotion(T, angles={j: sine(0.3, 1.0 + k) for k, j in enumerate(model.moving_joints)},
                    poses={"pelvis": pose})
    kin = solve_kinematics(cs, motion)
    Tp = model.link_transform(kin.q, "pelvis")
    assert Tp[:, :3, :3] == pytest.approx(R, abs=1e-10)
    assert Tp[:, 0, 3] == pytest.approx(T, abs=1e-10)
    assert model.joint_angle(kin.q, "hip_rotation") == pytest.approx(motion.angles["hip_rotation"][0], abs=1e-10)


def test_unreachable_point_raises_naming_time_and_residual(arm):
    model, _ = arm
    cs = ConstraintSet(model, [PointDriver("hand", (0, 0, 0), "xz")])
    far = np.c_[2.0 + 0 * T[:2], 0 * T[:2], 0 * T[:2]]
    with pytest.raises(KinematicsError, match=r"t = 0 s.*residual"):
        solve_kinematics(cs, DriverMotion(T[:2], points={"hand": (far, 0 * far, 0 * far)}), max_iter=10)


def test_motion_missing_a_driven_joint_names_it(arm):
    _, cs = arm
    with pytest.raises(InputError, match="elbow"):
        solve_kinematics(cs, DriverMotion(T, angles={"shoulder": sine(1, 1)}, source="walk.mot"))


def test_motion_with_nan_names_the_joint_and_time(arm):
    _, cs = arm
    bad = list(sine(1, 1))
    bad[0] = bad[0].copy()
    bad[0][5] = np.nan
    with pytest.raises(InputError, match=r"walk.mot: elbow: .*NaN.*t = 0.125"):
        solve_kinematics(cs, DriverMotion(T, angles={"shoulder": sine(1, 1), "elbow": tuple(bad)}, source="walk.mot"))


def test_non_increasing_time_is_refused(arm):
    _, cs = arm
    t = T.copy()
    t[3] = t[2]
    with pytest.raises(InputError, match="time.*not increasing"):
        solve_kinematics(cs, DriverMotion(t, angles={"shoulder": sine(1, 1), "elbow": sine(1, 1)}))


def test_a_held_posture_gives_every_frame_the_first_frames_solution(arm):
    model, cs = arm
    n = len(T)
    held = {"shoulder": (np.full(n, 0.3), np.full(n, 0.5), np.full(n, -1.0)),
            "elbow": (np.full(n, 1.1), np.zeros(n), np.zeros(n))}
    kin = solve_kinematics(cs, DriverMotion(T, angles=held))
    one = solve_kinematics(cs, DriverMotion(T[:1], angles={j: tuple(a[:1] for a in v) for j, v in held.items()}))
    for got, first in ((kin.q, one.q), (kin.qd, one.qd), (kin.qdd, one.qdd)):
        assert np.array_equal(got, np.broadcast_to(first, got.shape))
    assert model.joint_angle(kin.q, "elbow") == pytest.approx(1.1, abs=1e-10)
