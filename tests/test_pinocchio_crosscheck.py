"""Cross-checks against Pinocchio on the same URDFs: kinetic energy, rnea, reactions, aba.

Every limb Pinocchio can represent is here but robots/lower_limb: its knee is OpenSim's coupled joint
(``<natmus:coupled_translation>``), which Pinocchio reads as the URDF's plain fixed-centre revolute,
another mechanism (``PinocchioBridge`` refuses it: tests/test_coupled_joint.py). Its ``--coupled
fixed-centre`` import is compared with Pinocchio in tests/test_osim_import.py.
"""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from pipeline.multibody.constraints import AngleDriver, ConstraintSet, PoseDriver
from pipeline.multibody.forward_dynamics import AppliedForces, IntegratorSettings, forward_dynamics
from pipeline.multibody.inverse_dynamics import inverse_dynamics
from pipeline.multibody.kinematics import DriverMotion, KinematicsResult, solve_kinematics
from pipeline.multibody.loads import GroundReaction, Loads, PointLoad
from pipeline.multibody.natural_coordinates import load_model
from pipeline.multibody.pinocchio_bridge import PinocchioBridge

ROOT = Path(__file__).parents[1]
URDFS = ["tests/data/two_link_arm.urdf", "tests/data/leg.urdf", "tests/data/leg_floating.urdf",
         "robots/upper_limb/upper_limb.urdf", "robots/arm26/arm26.urdf"]


@pytest.fixture(scope="module", params=URDFS)
def bridge(request):
    return PinocchioBridge(load_model(ROOT / request.param))


def test_kinetic_energy_equals_pinocchio(bridge):
    rng = np.random.default_rng(7)
    for _ in range(10):
        qp, vp, _ = bridge.random_state(rng)
        q, qd, _ = bridge.to_natural(qp, vp)
        ke = pin.computeKineticEnergy(bridge.pin_model, bridge.pin_data, qp, vp)
        assert bridge.model.kinetic_energy(qd) == pytest.approx(ke, rel=1e-10)


def test_maps_to_and_from_pinocchio_are_inverse(bridge):
    rng = np.random.default_rng(8)
    qp, vp, ap = bridge.random_state(rng)
    q, qd, qdd = bridge.to_natural(qp, vp, ap)
    cs = ConstraintSet(bridge.model)
    assert np.abs(cs.phi(q, {})).max() < 1e-12
    assert np.abs(cs.jacobian(q)[0] @ qd).max() < 1e-12
    assert cs.jacobian(q)[0] @ qdd == pytest.approx(cs.gamma(q, qd, {})[0], abs=1e-11)
    q2, v2, a2 = bridge.from_natural(q, qd, qdd)
    assert pin.difference(bridge.pin_model, qp, q2) == pytest.approx(0, abs=1e-12)
    assert v2 == pytest.approx(vp, abs=1e-12) and a2 == pytest.approx(ap, abs=1e-11)


def smooth_motion(bridge, t):
    """Random smooth joint motion in Pinocchio space (q, v, a per frame) and its natural drivers."""
    model = bridge.model
    rng = np.random.default_rng(11)
    ang = {}
    for j in model.moving_joints:
        a, w, ph, c = rng.uniform(0.3, 1.0), rng.uniform(0.5, 3.0), rng.uniform(0, 6), rng.uniform(-1, 1)
        ang[j] = (c + a * np.sin(w * t + ph), a * w * np.cos(w * t + ph), -a * w * w * np.sin(w * t + ph))
    return ang


def pin_state(bridge, ang, k, base=None):
    pm = bridge.pin_model
    qp, vp, ap = pin.neutral(pm), np.zeros(pm.nv), np.zeros(pm.nv)
    for j, (th, thd, thdd) in ang.items():
        iq, iv = bridge.joint_index(j)
        if pm.joints[pm.getJointId(j)].nq == 2:
            qp[iq:iq + 2] = np.cos(th[k]), np.sin(th[k])
        else:
            qp[iq] = th[k]
        vp[iv], ap[iv] = thd[k], thdd[k]
    return qp, vp, ap


def external(bridge, qp, link, xyz, F):
    pm, pd = bridge.pin_model, bridge.pin_data
    pin.forwardKinematics(pm, pd, qp)
    fid = pm.getFrameId(link)
    jid = pm.frames[fid].parentJoint
    fl = pd.oMi[jid].rotation.T @ F
    p = pm.frames[fid].placement.act(np.asarray(xyz, float))
    fext = pin.StdVec_Force()
    for _ in range(pm.njoints):
        fext.append(pin.Force.Zero())
    fext[jid] = pin.Force(fl, np.cross(p, fl))
    return fext


@pytest.mark.parametrize("urdf", URDFS[:2] + URDFS[3:])
def test_joint_torques_and_reactions_equal_rnea_with_gravity_and_a_point_load(urdf):
    bridge = PinocchioBridge(load_model(ROOT / urdf))
    model, pm, pd = bridge.model, bridge.pin_model, bridge.pin_data
    t = np.linspace(0, 2, 60)
    ang = smooth_motion(bridge, t)
    cs = ConstraintSet(model, [AngleDriver(j) for j in model.moving_joints])
    kin = solve_kinematics(cs, DriverMotion(t, angles=ang))
    link, xyz, F = model.bodies[-1].links[-1], (0.02, 0.01, -0.05), np.array([3.0, -2.0, -10.0])
    res = inverse_dynamics(cs, kin, Loads(point_loads=(PointLoad(link, xyz, F),)))
    err_tau = err_f = 0.0
    for k in range(len(t)):
        qp, vp, ap = pin_state(bridge, ang, k)
        tau = pin.rnea(pm, pd, qp, vp, ap, external(bridge, qp, link, xyz, F))
        for j in model.moving_joints:
            jid = pm.getJointId(j)
            err_tau = max(err_tau, abs(tau[bridge.joint_index(j)[1]] - res.joint_torques[j][k]))
            f = pd.f[jid]
            R = pd.oMi[jid].rotation
            err_f = max(err_f, np.abs(R @ f.linear - res.reaction_force_ground[j][k]).max(),
                        np.abs(f.linear - res.reaction_force_child[j][k]).max())
            axis = R @ model.joint(j).axis
            m_total = res.reaction_moment_ground[j][k] + res.joint_torques[j][k] * axis
            err_f = max(err_f, np.abs(R @ f.angular - m_total).max())
    assert err_tau < 1e-6
    assert err_f < 1e-6


def test_floating_leg_with_pose_driver_and_ground_reaction_equals_rnea():
    """Pelvis pose driven (λ = residual force/moment = rnea's free-flyer τ rotated to ground)."""
    bridge = PinocchioBridge(load_model(ROOT / "tests/data/leg_floating.urdf"))
    model, pm, pd = bridge.model, bridge.pin_model, bridge.pin_data
    t = np.linspace(0, 1, 20)
    ang = smooth_motion(bridge, t)
    rng = np.random.default_rng(5)
    states = []
    for k in range(len(t)):
        qp, vp, ap = pin_state(bridge, ang, k)
        qp[:3] = [0.1 * t[k], 0.0, 0.9]
        qp[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.1, 0.2 * t[k], 0.3)).coeffs()
        vp[:6], ap[:6] = rng.standard_normal(6) * 0.3, rng.standard_normal(6) * 0.3
        states.append((qp, vp, ap))
    nat = [bridge.to_natural(*s) for s in states]
    q = np.array([x[0] for x in nat])
    qd = np.array([x[1] for x in nat])
    qdd = np.array([x[2] for x in nat])
    cs = ConstraintSet(model, [PoseDriver("pelvis")] + [AngleDriver(j) for j in model.moving_joints])
    kin = KinematicsResult(t, q, qd, qdd, np.zeros(len(t)), np.zeros(len(t)), None)
    P = model.point_position(q, model.locate("foot", (0.08, 0.01, -0.06)))
    F = np.tile([20.0, -10.0, 600.0], (len(t), 1))
    Tq = np.tile([0.0, 0.0, 3.0], (len(t), 1))
    res = inverse_dynamics(cs, kin, Loads(ground_reactions=(GroundReaction("foot", F, P, Tq),)))
    for k, (qp, vp, ap) in enumerate(states):
        fext = external(bridge, qp, "foot", (0.08, 0.01, -0.06), F[k])
        fid = pm.getFrameId("foot")
        jid = pm.frames[fid].parentJoint
        fext[jid] = fext[jid] + pin.Force(np.zeros(3), pd.oMi[jid].rotation.T @ Tq[k])
        tau = pin.rnea(pm, pd, qp, vp, ap, fext)
        for j in model.moving_joints:
            assert res.joint_torques[j][k] == pytest.approx(tau[bridge.joint_index(j)[1]], abs=1e-6)
        R = pd.oMi[1].rotation
        eff = res.driver_efforts["pelvis.pose_driver"][k]
        assert eff[:3] == pytest.approx(R @ tau[:3], abs=1e-6)
        # pose-driver moment is about the pelvis origin, as the free-flyer's
        assert eff[3:] == pytest.approx(R @ tau[3:6], abs=1e-6)


@pytest.mark.parametrize("urdf", ["tests/data/two_link_arm.urdf", "robots/upper_limb/upper_limb.urdf"])
def test_forward_dynamics_follows_integrated_aba(urdf):
    bridge = PinocchioBridge(load_model(ROOT / urdf))
    model, pm, pd = bridge.model, bridge.pin_model, bridge.pin_data
    qp0, vp0 = pin.neutral(pm), np.zeros(pm.nv)
    for j in model.moving_joints:
        iq, iv = bridge.joint_index(j)
        qp0[iq], vp0[iv] = 0.7, 0.5
    q0, qd0, _ = bridge.to_natural(qp0, vp0)
    driven = model.moving_joints[0]
    torque = lambda t, *_: 2.0 * np.sin(3 * t)  # noqa: E731
    te = np.linspace(0, 2, 21)
    ours = forward_dynamics(ConstraintSet(model), q0, qd0, (0, 2), te,
                            forces=AppliedForces(joint_torques={driven: torque}),
                            settings=IntegratorSettings(rtol=1e-10, atol=1e-10))

    def rhs(t, y):
        tau = np.zeros(pm.nv)
        tau[bridge.joint_index(driven)[1]] = torque(t)
        return np.concatenate([y[pm.nq:], pin.aba(pm, pd, y[:pm.nq], y[pm.nq:], tau)])

    ref = solve_ivp(rhs, (0, 2), np.concatenate([qp0, vp0]), method="DOP853", rtol=1e-10, atol=1e-10, t_eval=te)
    for j in model.moving_joints:
        diff = np.angle(np.exp(1j * (model.joint_angle(ours.q, j) - ref.y[bridge.joint_index(j)[0]])))
        assert np.abs(diff).max() < 1e-5
