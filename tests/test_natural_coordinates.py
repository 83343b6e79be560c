"""Natural coordinates: C_p, rotations, joint angles, generalised forces, mass matrix."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.errors import InputError
from pipeline.multibody.constraints import AngleDriver, ConstraintSet, PoseDriver
from pipeline.multibody.kinematics import solve_linear
from pipeline.multibody.natural_coordinates import load_model

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def leg():
    return load_model(DATA / "leg.urdf")


def test_point_map_agrees_with_link_transform(leg):
    q = leg.q_from_joint_angles({"hip": 0.4, "knee": -1.1, "ankle": 0.3})
    xyz = np.array([0.03, -0.02, 0.01])
    T = leg.link_transform(q, "toes")
    assert leg.point_position(q, leg.locate("toes", xyz)) == pytest.approx(T[:3, :3] @ xyz + T[:3, 3], abs=1e-14)
    assert T[:3, :3].T @ T[:3, :3] == pytest.approx(np.eye(3), abs=1e-13)


def test_ground_points_are_constant_and_have_zero_jacobian(leg):
    ref = leg.locate("pelvis", (0.1, 0.2, 0.3))
    assert ref.body == -1
    assert leg.point_position(leg.q_reference(), ref) == pytest.approx([0.1, 0.2, 0.3])
    assert not leg.point_jacobian(ref).any()


def test_unknown_link_names_it(leg):
    with pytest.raises(InputError, match="link 'nope'"):
        leg.locate("nope", (0, 0, 0))


def test_joint_angle_recovers_forward_kinematics_including_beyond_pi(leg):
    angles = {"hip": 0.7, "knee": 3.0, "ankle": -2.9}
    q = leg.q_from_joint_angles(angles)
    for name, value in angles.items():
        assert leg.joint_angle(q, name) == pytest.approx(value, abs=1e-13)


def test_joint_angle_gradient_matches_finite_differences(leg):
    rng = np.random.default_rng(1)
    q = leg.q_from_joint_angles({"hip": 0.2, "knee": -0.5, "ankle": 0.1}) + 0.01 * rng.standard_normal(leg.n_q)
    g = leg.joint_angle_gradient(q, "knee")
    h = 1e-6
    fd = np.array([(leg.joint_angle(q + h * e, "knee") - leg.joint_angle(q - h * e, "knee")) / (2 * h)
                   for e in np.eye(leg.n_q)])
    assert g == pytest.approx(fd, rel=1e-7, abs=1e-8)


def test_mass_matrix_gives_the_mass_and_first_moment(leg):
    """For a rigid translation velocity c, ½ q̇ᵀ M q̇ = ½ m |c|² for each body."""
    M = leg.mass_matrix()
    c = np.array([0.3, -1.0, 2.0])
    for b in leg.bodies:
        qd = np.zeros(leg.n_q)
        qd[b.slice] = np.concatenate([c, c, np.zeros(6)])
        assert 0.5 * qd @ M @ qd == pytest.approx(0.5 * b.mass * c @ c, rel=1e-12)


def test_gravity_force_does_the_work_of_weight(leg):
    """g·δq for a rigid vertical translation δz equals −m g δz summed."""
    g = leg.gravity_force((0, 0, -9.81))
    dq = np.zeros(leg.n_q)
    for b in leg.bodies:
        dq[b.slice] = np.tile([0, 0, 1.0], 2).tolist() + [0] * 6
    assert g @ dq == pytest.approx(-9.81 * sum(b.mass for b in leg.bodies), rel=1e-12)


def test_pure_moment_does_virtual_work_moment_dot_rotation(leg):
    q = leg.q_from_joint_angles({"hip": 0.3, "knee": -0.4})
    b = leg.bodies[1]
    Mo = np.array([1.0, -2.0, 0.5])
    Q = leg.generalized_force_of_moment(b.link, q, Mo)
    w = np.array([0.2, 0.1, -0.3])
    Qb = q[b.slice].reshape(4, 3)
    dq = np.zeros(leg.n_q)   # rigid rotation increment about r_i: δr_j = w × r_ij, δu = w × u, δv = w × v
    dq[b.slice] = np.concatenate([np.zeros(3), np.cross(w, Qb[1] - Qb[0]), np.cross(w, Qb[2]), np.cross(w, Qb[3])])
    assert Q @ dq == pytest.approx(Mo @ w, rel=1e-12)


def test_ground_points_have_zero_velocity_and_moving_points_c_p_qdot(leg):
    ground, moving = leg.locate("pelvis", (0.1, 0.2, 0.3)), leg.locate("shank", (0.02, 0.0, -0.1))
    qd = np.random.default_rng(2).standard_normal((4, leg.n_q))
    assert not leg.point_velocity(qd, ground).any()
    assert leg.point_acceleration(qd, moving) == pytest.approx(qd @ leg.point_jacobian(moving).T, abs=1e-14)


@pytest.mark.parametrize("urdf", ["leg.urdf", "leg_floating.urdf"])
def test_joint_tangent_is_the_rotation_of_the_child_subtree(urdf):
    """∂q/∂θ_j with the other angles and the base held: finite differences of the exact forward
    kinematics, and the solution of Φq t = −e_j with every joint angle and the base pose driven."""
    model = load_model(DATA / urdf)
    rng = np.random.default_rng(4)
    angles = {j: rng.uniform(-2.0, 2.0, 6) for j in model.moving_joints}
    base = (rng.normal(size=(6, 3)), Rotation.random(6, random_state=5).as_matrix()) if model.floating_joint \
        else None
    q = model.q_from_joint_angles(angles, base)
    drivers = [AngleDriver(j) for j in model.moving_joints]
    if model.floating_joint:
        drivers.append(PoseDriver(model.joint(model.floating_joint).child))
    cs = ConstraintSet(model, drivers)
    h = 1e-6
    for j in model.moving_joints:
        tangent = model.joint_tangent(q, j)
        plus, minus = model.q_from_joint_angles({**angles, j: angles[j] + h}, base), \
            model.q_from_joint_angles({**angles, j: angles[j] - h}, base)
        assert tangent == pytest.approx((plus - minus) / (2 * h), abs=1e-8)
        rhs = np.zeros((len(q), cs.n_rows))
        rhs[:, cs.block(f"{j}.driver").slice] = -1.0                # φ = θ_d − θ(q): Φq t = −e_j
        assert tangent == pytest.approx(solve_linear(cs.jacobian(q), rhs), abs=1e-13)
        assert model.joint_tangent(q[0], j) == pytest.approx(tangent[0], abs=0)
