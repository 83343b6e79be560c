"""Forward dynamics (Eq. 3.57–3.59): consistency, drift, energy."""

from pathlib import Path

import numpy as np
import pytest

from pipeline.multibody.constraints import ConstraintSet
from pipeline.multibody.forward_dynamics import (
    AppliedForces,
    IntegratorSettings,
    consistent_initial_conditions,
    forward_dynamics,
    mechanical_energy,
)
from pipeline.multibody.loads import GroundReaction, Loads, PointLoad
from pipeline.multibody.natural_coordinates import load_model

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def arm():
    model = load_model(DATA / "two_link_arm.urdf")
    return model, ConstraintSet(model)


def test_consistent_initial_conditions_satisfy_positions_and_velocities(arm):
    model, cs = arm
    rng = np.random.default_rng(0)
    q0 = model.q_from_joint_angles({"shoulder": 0.5, "elbow": 1.0}) + 1e-3 * rng.standard_normal(model.n_q)
    q, qd = consistent_initial_conditions(cs, q0, rng.standard_normal(model.n_q))
    assert np.abs(cs.phi(q, {})).max() < 1e-12
    assert np.abs(cs.jacobian(q)[0] @ qd).max() < 1e-12


@pytest.fixture(scope="module")
def free_swing(arm):
    model, cs = arm
    q0 = model.q_from_joint_angles({"shoulder": 1.2, "elbow": -0.8})
    qd0 = np.zeros(model.n_q)
    return forward_dynamics(cs, q0, qd0, (0.0, 10.0), np.linspace(0, 10, 51))


def test_constraint_drift_stays_below_1e_8_over_10_s(free_swing):
    assert free_swing.drift_position.max() < 1e-8
    assert free_swing.drift_velocity.max() < 1e-7


def test_energy_of_the_undamped_swing_is_conserved(arm, free_swing):
    _, cs = arm
    E = mechanical_energy(cs, free_swing.q, free_swing.qd)
    swing = np.ptp(cs.model.kinetic_energy(free_swing.qd))
    assert swing > 1.0                              # it really swings
    assert np.abs(E - E[0]).max() / np.abs(E).max() < 1e-6


def test_hanging_arm_stays_still_and_the_elbow_carries_the_forearm_weight(arm):
    model, cs = arm
    q0 = model.q_from_joint_angles({"shoulder": 0.0, "elbow": 0.0})
    # hanging straight down: gravity has no moment, so with a zero elbow torque it stays still
    res = forward_dynamics(cs, q0, np.zeros(model.n_q), (0, 0.5), np.linspace(0, 0.5, 3),
                           forces=AppliedForces(joint_torques={"elbow": lambda t, q, qd: 0.0}))
    assert model.joint_angle(res.q, "elbow") == pytest.approx(0.0, abs=1e-12)
    assert res.lam[:, cs.block("elbow.force").slice][:, 2] == pytest.approx(1.9 * 9.81, rel=1e-9)


def test_a_ground_reaction_accelerates_like_the_same_point_load(arm):
    """At t0 a ground reaction F at P (zero free moment) is the point load F at P (Eq. 3.25–3.27)."""
    model, cs = arm
    q0 = model.q_from_joint_angles({"shoulder": 0.4, "elbow": 0.9})
    link, xyz, F = model.bodies[-1].link, np.array([0.02, 0.01, -0.15]), np.array([3.0, -1.0, 8.0])
    P = model.point_position(q0, model.locate(link, xyz))
    grf = Loads(ground_reactions=(GroundReaction(link, F, P, np.zeros(3)),))
    point = Loads(point_loads=(PointLoad(link, tuple(xyz), F),))
    a, b = (forward_dynamics(cs, q0, np.zeros(model.n_q), (0.0, 1e-3), [0.0], forces=AppliedForces(loads))
            for loads in (grf, point))
    assert np.abs(a.qdd[0] - b.qdd[0]).max() < 1e-9 * np.abs(b.qdd[0]).max()


def test_projection_gives_the_same_trajectory_when_output_starts_after_t0(arm):
    model, cs = arm
    q0 = model.q_from_joint_angles({"shoulder": 1.2, "elbow": -0.8})
    plain, projected = (forward_dynamics(cs, q0, np.zeros(model.n_q), (0.0, 1.0), [0.5, 1.0],
                                         settings=IntegratorSettings(project=p))
                        for p in (False, True))
    assert projected.q == pytest.approx(plain.q, abs=1e-7)


def test_max_step_caps_the_integrator_steps(arm):
    """DOP853 evaluates the right-hand side 12 times per step: 1 s in steps of at most 5 ms takes at
    least 200 steps, where the integrator alone takes far fewer."""
    model, cs = arm
    q0 = model.q_from_joint_angles({"shoulder": 1.2, "elbow": -0.8})
    t = np.linspace(0.0, 1.0, 5)
    free = forward_dynamics(cs, q0, np.zeros(model.n_q), (0.0, 1.0), t)
    capped = forward_dynamics(cs, q0, np.zeros(model.n_q), (0.0, 1.0), t, settings=IntegratorSettings(max_step=0.005))
    assert capped.n_evaluations >= 12 * 200 > 2 * free.n_evaluations
    assert np.abs(capped.q - free.q).max() < 1e-8


def test_a_singular_kkt_matrix_ends_the_integration_as_a_failure_naming_the_time(arm, monkeypatch):
    import pipeline.multibody.forward_dynamics as fd

    model, cs = arm
    singular = lambda A, b: (None, None, np.zeros_like(b), 1)   # noqa: E731  (dgesv's info > 0: U is singular)
    monkeypatch.setattr(fd.lapack, "dgesv", singular)
    q0 = model.q_from_joint_angles({"shoulder": 0.5, "elbow": 1.0})
    with pytest.raises(RuntimeError, match=r"KKT matrix of Eq\. 3\.57 is singular at t = 0 s"):
        forward_dynamics(cs, q0, np.zeros(model.n_q), (0.0, 0.1))
