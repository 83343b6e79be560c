"""Inverse dynamics with muscles: the per-frame static optimisation on real limbs (thesis §3.4–3.5)."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from muscles.parameters import FiberType, MuscleParameters
from pipeline.analyses.muscle_inverse_dynamics import MuscleIDOptions, muscle_inverse_dynamics
from pipeline.multibody.constraints import AngleDriver, ConstraintSet
from pipeline.multibody.kinematics import DriverMotion, solve_kinematics
from pipeline.multibody.loads import Loads, PointLoad
from pipeline.multibody.natural_coordinates import load_model
from pipeline.multibody.pinocchio_bridge import PinocchioBridge
from pipeline.musculoskeletal.muscle_set import MuscleDefinition, MuscleSet, PathPoint, load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths
from pipeline.optimization.kkt import kkt_residuals
from pipeline.optimization.reference_solvers import solve_with_qpsolvers, solve_with_slsqp
from tests.conftest import DATA, ROBOTS

UPPER = ROBOTS / "upper_limb"
LOAD = PointLoad("forearm", (0.0, 0.0, -0.118521), np.array([0.0, 0.0, -150.0]))


def hold(n=5, dt=0.5, angle=np.pi / 2):
    model = load_model(UPPER / "upper_limb.urdf")
    cs = ConstraintSet(model, [AngleDriver("elbow")])
    t = dt * np.arange(n)
    kin = solve_kinematics(cs, DriverMotion(t, angles={"elbow": (np.full(n, angle), np.zeros(n), np.zeros(n))}))
    return model, cs, kin


def test_without_muscles_free_driver_efforts_equal_rnea():
    model = load_model(DATA / "two_link_arm.urdf")
    bridge = PinocchioBridge(model)
    cs = ConstraintSet(model, [AngleDriver(j) for j in model.moving_joints])
    t = np.linspace(0.0, 1.0, 21)
    angles = {j: (0.4 * k + 0.7 * np.sin(2 * t + k), 1.4 * np.cos(2 * t + k), -2.8 * np.sin(2 * t + k))
              for k, j in enumerate(model.moving_joints)}
    kin = solve_kinematics(cs, DriverMotion(t, angles=angles))
    loads = Loads(point_loads=(PointLoad("hand", (0.0, 0.0, 0.0), np.array([3.0, -2.0, 5.0])),))
    res = muscle_inverse_dynamics(cs, kin, loads, None, MuscleIDOptions())
    pm, pd = bridge.pin_model, bridge.pin_data
    hand = pm.getFrameId("hand")
    joint = pm.frames[hand].parentJoint
    F = np.array([3.0, -2.0, 5.0])
    for f in range(len(t)):
        qp, vp, ap = bridge.from_natural(kin.q[f], kin.qd[f], kin.qdd[f])
        pin.framesForwardKinematics(pm, pd, qp)
        oMj, p = pd.oMi[joint], pd.oMf[hand].translation
        ext = pin.StdVec_Force()
        for k in range(pm.njoints):   # the hand load as a spatial force in its joint's frame
            ext.append(pin.Force(oMj.rotation.T @ F, oMj.rotation.T @ np.cross(p - oMj.translation, F))
                       if k == joint else pin.Force.Zero())
        tau = pin.rnea(pm, pd, qp, vp, ap, ext)
        for j in model.moving_joints:
            lam = res.lam[f, cs.block(f"{j}.driver").slice.start]
            assert lam == pytest.approx(tau[bridge.joint_index(j)[1]], abs=1e-8)


def one_muscle_set(pennation=0.3):
    params = MuscleParameters("BRA", 987.26, 0.0858, 0.0535, pennation,
                              fiber_types=(FiberType("all", 1.0, 0.01, 0.002, 10.0, 10.0),))
    path = (PathPoint("arm", (0.0068, 0.0036, 0.0066)), PathPoint("forearm", (-0.0032, -0.0009, 0.1576)))
    return MuscleSet((MuscleDefinition(params, path),), "one muscle")


def test_one_muscle_across_one_joint_activation_is_torque_over_capacity():
    model, cs, kin = hold(n=6, dt=2.0)
    ms = one_muscle_set(pennation=0.3)
    paths = MusclePaths(model, ms)
    loads = Loads(point_loads=(dataclasses.replace(LOAD, force=np.array([0.0, 0.0, -20.0])),))
    opts = MuscleIDOptions(epsilon=1e-9, bounded=("elbow",), fatigue=True)
    res = muscle_inverse_dynamics(cs, kin, loads, paths, opts)
    assert res.n_solved == 6 and res.rc[-1, 0] < 0.99          # fatigue lowered RC
    torque = 1.534315 * 9.81 * 0.181479 + 20.0 * 0.3            # holding torque at 90° [N·m]
    arm = paths.moment_arms(kin.q, "elbow")[:, 0]
    passive = res.fibers.f_pe[:, 0] * np.cos(0.3) * arm
    expected = (torque - passive) / (arm * res.fibers.fhat_ce[:, 0] * res.rc[:, 0] * np.cos(0.3))
    assert res.activation[:, 0] == pytest.approx(expected, rel=1e-8)


@pytest.fixture(scope="module")
def upper_limb_frames():
    """Five frames of the upper limb moving slowly, with fatigue: the optimizer's own problems."""
    model = load_model(UPPER / "upper_limb.urdf")
    cs = ConstraintSet(model, [AngleDriver("elbow")])
    t = np.linspace(0.0, 2.0, 5)
    th = (1.2 + 0.4 * np.sin(t), 0.4 * np.cos(t), -0.4 * np.sin(t))
    kin = solve_kinematics(cs, DriverMotion(t, angles={"elbow": th}))
    ms = load_muscle_set(UPPER / "muscles.toml")
    paths = MusclePaths(model, ms)
    problems = {}
    for cost in ("activation2", "force2", "stress3", "minmax"):
        opts = MuscleIDOptions(cost=cost, bounded=("elbow",), fatigue=True, record_problems=True)
        res = muscle_inverse_dynamics(cs, kin, Loads(point_loads=(LOAD,)), paths, opts)
        problems[cost] = list(zip(res.problems, res.solutions))
    return problems


@pytest.mark.parametrize("cost", ["activation2", "force2", "stress3", "minmax"])
def test_every_frame_satisfies_the_kkt_conditions(upper_limb_frames, cost):
    for problem, sol in upper_limb_frames[cost]:
        assert sol.status == "optimal"
        assert kkt_residuals(problem, sol).max < 1e-8


@pytest.mark.parametrize("cost", ["activation2", "force2", "stress3"])
def test_proxsuite_and_quadprog_agree_on_activations(upper_limb_frames, cost):
    for problem, sol in upper_limb_frames[cost]:
        other = solve_with_qpsolvers(problem, solver="quadprog")
        assert np.max(np.abs(other.a - sol.a)) < 1e-6


def test_stress_cubed_by_sqp_agrees_with_slsqp(upper_limb_frames):
    problem, sol = upper_limb_frames["stress3"][2]
    ref = solve_with_slsqp(problem)
    assert np.max(np.abs(ref.a - sol.a)) < 1e-6


def test_triceps_stay_silent_while_flexors_hold_the_load(upper_limb_frames):
    for _, sol in upper_limb_frames["activation2"]:
        assert np.all(sol.a[4:] < 1e-8) and np.all(sol.a[:4] > 0.05)


def test_infeasible_frame_ends_the_run_with_its_time_and_joint():
    model, cs, kin = hold(n=4, dt=1.0)
    ms = load_muscle_set(UPPER / "muscles.toml")
    paths = MusclePaths(model, ms)
    heavy = Loads(point_loads=(dataclasses.replace(LOAD, force=np.array([0.0, 0.0, -600.0])),))
    res = muscle_inverse_dynamics(cs, kin, heavy, paths, MuscleIDOptions(bounded=("elbow",)))
    assert res.n_solved == 0
    t, joints, why = res.failure
    assert t == 0.0 and joints == ("elbow",) and "elbow" in why


def test_reserves_let_the_run_continue_and_report_the_missing_torque():
    model, cs, kin = hold(n=3, dt=1.0)
    ms = load_muscle_set(UPPER / "muscles.toml")
    paths = MusclePaths(model, ms)
    heavy = Loads(point_loads=(dataclasses.replace(LOAD, force=np.array([0.0, 0.0, -600.0])),))
    opts = MuscleIDOptions(bounded=("elbow",), mode="reserves", epsilon=1e-6)
    res = muscle_inverse_dynamics(cs, kin, heavy, paths, opts)
    assert res.n_solved == 3 and res.failure is None
    # every flexor at full activation; the reserve makes up the rest of the holding torque
    arms = paths.moment_arms(kin.q, "elbow")
    flexors = arms[0] > 0
    assert np.allclose(res.activation[:, flexors], 1.0, atol=1e-6)
    held = np.sum(arms[0] * res.force[0] * np.cos(np.array([p.pennation for p in ms.parameters])))
    need = 1.534315 * 9.81 * 0.181479 + 600.0 * 0.3
    assert res.reserve[0, 0] + 1e-6 == pytest.approx(need - held, rel=1e-6)
