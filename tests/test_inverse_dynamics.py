"""Inverse dynamics without muscles: closed forms and load equivalences."""

from pathlib import Path

import numpy as np
import pytest

from pipeline.multibody.constraints import AngleDriver, ConstraintSet
from pipeline.multibody.inverse_dynamics import inverse_dynamics
from pipeline.multibody.kinematics import DriverMotion, solve_kinematics
from pipeline.multibody.loads import GroundReaction, Loads, PointLoad
from pipeline.multibody.natural_coordinates import load_model

ROOT = Path(__file__).parents[1]
T = np.linspace(0, 1, 5)


@pytest.fixture(scope="module")
def upper():
    model = load_model(ROOT / "robots/upper_limb/upper_limb.urdf")
    cs = ConstraintSet(model, [AngleDriver("elbow")])
    kin = solve_kinematics(cs, DriverMotion(T, angles={"elbow": (np.full(5, np.pi / 2), np.zeros(5), np.zeros(5))}))
    return model, cs, kin


def test_upper_limb_at_90_degrees_has_the_hand_in_front_of_the_elbow(upper):
    model, _, kin = upper
    elbow = model.point_position(kin.q[0], model.locate("arm", (0, 0, -0.109904)))
    hand = model.point_position(kin.q[0], model.locate("forearm", (0, 0, -0.118521)))
    assert elbow == pytest.approx([0, 0, -0.2904], abs=1e-12)
    assert hand - elbow == pytest.approx([0.3, 0, 0], abs=1e-12)


def test_static_elbow_torque_and_reaction_are_the_closed_form(upper):
    """Both loads pull the hand down (into extension): the holding torque is flexion, positive."""
    model, cs, kin = upper
    P = 150.0
    loads = Loads(point_loads=(PointLoad("forearm", (0, 0, -0.118521), np.array([0, 0, -P])),))
    res = inverse_dynamics(cs, kin, loads)
    m = 1.534315
    assert res.joint_torques["elbow"] == pytest.approx(m * 9.81 * 0.181479 + P * 0.3, rel=1e-12)
    assert res.reaction_force_ground["elbow"] == pytest.approx(np.tile([0, 0, m * 9.81 + P], (5, 1)), rel=1e-12)
    # flexed 90° about −η, the forearm ξ axis points up: the force is along +ξ
    assert res.reaction_force_child["elbow"][0] == pytest.approx([m * 9.81 + P, 0, 0], abs=1e-10)
    assert res.residual.max() < 1e-10


def test_ground_reaction_equals_the_same_force_as_a_point_load():
    model = load_model(ROOT / "tests/data/leg.urdf")
    cs = ConstraintSet(model, [AngleDriver(j) for j in model.moving_joints])
    n = 4
    kin = solve_kinematics(cs, DriverMotion(np.arange(n) * 0.1, angles={j: (np.full(n, 0.3), np.zeros(n), np.zeros(n))
                                                                  for j in model.moving_joints}))
    xyz = np.array([0.1, 0.02, -0.06])
    P = model.point_position(kin.q, model.locate("foot", xyz))
    F = np.tile([10.0, -5.0, 700.0], (n, 1))
    a = inverse_dynamics(cs, kin, Loads(point_loads=(PointLoad("foot", tuple(xyz), F),)))
    b = inverse_dynamics(cs, kin, Loads(ground_reactions=(GroundReaction("foot", F, P, np.zeros((n, 3))),)))
    for j in model.moving_joints:
        assert b.joint_torques[j] == pytest.approx(a.joint_torques[j], abs=1e-9)
        assert b.reaction_force_ground[j] == pytest.approx(a.reaction_force_ground[j], abs=1e-9)


def test_free_moment_about_the_ankle_axis_changes_only_along_it():
    model = load_model(ROOT / "tests/data/leg.urdf")
    cs = ConstraintSet(model, [AngleDriver(j) for j in model.moving_joints])
    kin = solve_kinematics(cs, DriverMotion(np.zeros(1) + 0.0, angles={j: (np.zeros(1), np.zeros(1), np.zeros(1))
                                                                  for j in model.moving_joints}))
    base = inverse_dynamics(cs, kin, Loads(gravity=(0, 0, 0)))
    axis = model.link_rotation(kin.q[0], "foot") @ model.joint("ankle").axis
    res = inverse_dynamics(cs, kin, Loads(gravity=(0, 0, 0), moments=(("foot", 2.0 * axis[None]),)))
    assert res.joint_torques["ankle"][0] - base.joint_torques["ankle"][0] == pytest.approx(-2.0, abs=1e-10)
    assert res.reaction_force_ground["ankle"] == pytest.approx(0.0, abs=1e-10)
