"""Frames the muscles cannot hold, and frames ProxSuite does not converge on (pipeline.optimization).

With reserves the least-reserve problem is always feasible: it is solved exactly
(:mod:`pipeline.optimization.least_reserve`, BVLS), checked here against an independent
formulation by SLSQP and against ProxSuite's phase-1 QP where that converges; a ProxSuite solve
that does not converge goes to quadprog, checked against ProxSuite and SLSQP; a frame that can
be no more feasible is reported without iterating on.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from pipeline.optimization.frame_problem import FrameProblem, problem_scales
from pipeline.optimization.kkt import kkt_residuals
from pipeline.optimization.least_reserve import least_reserve
from pipeline.optimization.proxsuite_solver import ProblemDefinition, SolverSettings, StaticOptimizer
from pipeline.optimization.reference_solvers import solve_with_slsqp
from pipeline.optimization.synthetic import ChainMuscle, PlanarChain, arm

DRIVERS = ("shoulder", "elbow", "wrist")


def reach(t):
    return np.array([-0.9 + 0.3 * math.sin(t), 1.1 + 0.4 * math.sin(1.3 * t), 0.2 * math.cos(t)])


def optimizer_for(problem: FrameProblem, mode: str = "reserves", **settings) -> StaticOptimizer:
    definition = ProblemDefinition(problem.n_q, problem.n_lambda, problem.n_muscles, problem.cost, problem.bounded,
                                   DRIVERS[:len(problem.bounded)], problem.epsilon, mode)
    return StaticOptimizer(definition, SolverSettings(**settings))


def least_reserve_by_slsqp(problem: FrameProblem) -> np.ndarray:
    """The least reserve r [λ units] per bounded driver, independently of the optimizer's condensation:
    min ½‖d‖² over x = [λ/F; a; d/F] with Φqᵀλ − χa = b, |λ*_j − d_j| ≤ ε_j, a in its box (SLSQP)."""
    F = problem_scales(problem).force
    P, X, B = problem.Phi_q_T, problem.chi, list(problem.bounded)
    nl, nm, nb = problem.n_lambda, problem.n_muscles, len(B)
    eq = np.hstack([P, -X / F, np.zeros((problem.n_q, nb))])
    band = np.zeros((nb, nl + nm + nb))
    band[np.arange(nb), B] = 1.0
    band[:, nl + nm:] = -np.eye(nb)
    eps = problem.epsilon / F
    x0 = np.concatenate([np.linalg.lstsq(P, problem.b / F, rcond=None)[0], np.zeros(nm), np.zeros(nb)])
    x0[nl + nm:] = x0[B]
    bounds = [(None, None)] * nl + list(zip(problem.a_min, problem.a_max, strict=True)) + [(None, None)] * nb
    res = minimize(lambda x: (0.5 * x[nl + nm:] @ x[nl + nm:], np.r_[np.zeros(nl + nm), x[nl + nm:]]), x0,
                   jac=True, method="SLSQP", bounds=bounds,
                   constraints=[{"type": "eq", "fun": lambda x: eq @ x - problem.b / F, "jac": lambda x: eq},
                                {"type": "ineq", "fun": lambda x: eps - band @ x, "jac": lambda x: -band},
                                {"type": "ineq", "fun": lambda x: eps + band @ x, "jac": lambda x: band}],
                   options={"ftol": 1e-13, "maxiter": 1000})
    assert res.success, res.message
    return F * np.abs(res.x[nl + nm:])


# The frames of the reported failure: an 8-muscle planar arm under 1.6 kN, minmax cost, reserves on.
# ProxSuite declares the cost QP and then the least-reserve QP primal infeasible (both are
# feasible) from frame 19 of this warm-started motion on: "phase-1 (least reserve) QP did not
# converge", the message of the 43-muscle running trial.
STALLING_MUSCLES = (
    ChainMuscle("m0", (1, (-0.0112, 0.0087)), (2, (0.0546, 0.0242)), 205.8, RC=0.298, pennation=0.116),
    ChainMuscle("m1", (-1, (0.0656, 0.0318)), (0, (0.0659, 0.0098)), 1490.7, RC=0.823, pennation=0.215),
    ChainMuscle("m2", (-1, (-0.0557, 0.0238)), (0, (0.0517, -0.0200)), 2232.7, RC=0.437, pennation=0.001),
    ChainMuscle("m3", (-1, (-0.0356, 0.0128)), (1, (0.0314, -0.0211)), 297.4, RC=0.845, pennation=0.188),
    ChainMuscle("m4", (0, (0.1948, 0.0054)), (2, (0.0287, 0.0066)), 687.1, RC=0.625, pennation=0.003),
    ChainMuscle("m5", (0, (-0.0928, -0.0018)), (2, (0.0298, 0.0028)), 1388.7, RC=0.979, pennation=0.392),
    ChainMuscle("m6", (1, (0.1555, -0.0352)), (2, (0.0386, 0.0294)), 2879.6, RC=0.499, pennation=0.390),
    ChainMuscle("m7", (-1, (0.0615, 0.0021)), (2, (0.0647, -0.0125)), 1693.5, RC=0.812, pennation=0.024))


def stalling_motion(cost: str = "minmax") -> list[FrameProblem]:
    base = arm()
    chain = PlanarChain(base.lengths, base.masses, STALLING_MUSCLES, (175.9, -1556.7))
    w, ph = (1.655, 4.234, 2.404), (0.103, 5.901, 5.139)

    def theta(t):
        return np.array([-0.9 + 0.5 * math.sin(w[0] * t + ph[0]), 1.1 + 0.6 * math.sin(w[1] * t + ph[1]),
                         0.4 * math.cos(w[2] * t + ph[2])])

    return [chain.problem(theta, t, cost=cost, epsilon=1e-3) for t in np.linspace(0.0, 2.0, 40)]


def test_the_least_reserve_is_found_where_proxsuites_phase_1_declares_it_infeasible():
    frames = stalling_motion()
    opt = optimizer_for(frames[0])
    proxsuite_failed = []
    for k, p in enumerate(frames[:23]):
        s = opt.solve_problem(p)
        assert s.status == "reserve", (k, s.message)
        if not opt._least_reserve_qp().ok:         # the reproduction: ProxSuite's own phase 1, warm-started
            proxsuite_failed.append(k)
            force = problem_scales(p).force
            np.testing.assert_allclose(s.reserve, least_reserve_by_slsqp(p), rtol=0, atol=1e-7 * force)
    assert proxsuite_failed and min(proxsuite_failed) >= 19


def test_the_exact_least_reserve_agrees_with_proxsuites_phase_1_where_that_converges():
    """ProxSuite stops on its residuals, which do not bound the error of the least reserve: it is
    never below the exact one and within 1e-6 of the force scale of it on these frames."""
    compared = 0
    for p in stalling_motion("activation2")[:19] + [arm(((2, 1.0),)).problem(reach, t, a_max=0.05)
                                                     for t in (0.3, 0.9)]:
        opt = optimizer_for(p)
        s = opt.solve_problem(p)
        phase1 = opt._least_reserve_qp()
        if not phase1.ok:
            continue
        compared += 1
        force = problem_scales(p).force
        theirs = opt._reserves(phase1.x)
        np.testing.assert_allclose(s.reserve, theirs, rtol=0, atol=1e-6 * force)
        assert np.linalg.norm(s.reserve) <= np.linalg.norm(theirs) + 1e-9 * force
    assert compared >= 15


def test_an_absurd_load_is_reported_infeasible_after_the_first_cost_qp():
    """1e9 N at the hand: phase 1 proves the frame infeasible; strict mode stops there, and in reserves
    mode the least-reserve point is the only one (every muscle held at a bound), so no phase 2."""
    base = arm()
    chain = PlanarChain(base.lengths, base.masses, base.muscles, (0.0, -1e9))
    for cost in ("activation2", "force2", "stress3", "minmax"):
        p = chain.problem(reach, 0.5, cost=cost)
        first_qp = 60 if cost == "stress3" else 20            # ProxSuite iterations of the cost QP(s)
        strict, reserves = optimizer_for(p, "strict").solve_problem(p), optimizer_for(p).solve_problem(p)
        assert strict.status == "infeasible" and strict.infeasible_drivers == DRIVERS
        assert reserves.status == "reserve" and reserves.iterations <= first_qp
        assert strict.iterations <= first_qp
        np.testing.assert_array_equal(reserves.a, strict.a)
        # the drivers' torques with the muscles off, less the few N·m the muscles give at their bounds
        unaided = np.abs(np.linalg.solve(p.Phi_q_T, p.b)[list(p.bounded)])
        assert np.all(reserves.reserve < unaided)
        np.testing.assert_allclose(reserves.reserve, unaided, rtol=1e-6)


@pytest.mark.parametrize("cost", ("activation2", "force2", "stress3", "minmax"))
def test_quadprog_takes_over_every_solve_proxsuite_does_not_converge_on(cost):
    """With one ProxSuite iteration allowed, nothing converges: every frame is solved by the fallbacks,
    to the answer ProxSuite gives when it converges."""
    chain = arm()
    frames = [chain.problem(reach, t, cost=cost) for t in np.linspace(0.0, 1.0, 4)]
    weak = frames[1]
    a_max = np.ones(7)
    a_max[6] = 0.01                                      # the wrist flexor cannot hold the wrist
    frames.append(FrameProblem(weak.Phi_q_T, weak.chi, weak.b, cost, weak.bounded, 0.0, 0.0, a_max, weak.fhat_ce,
                               weak.pcsa))
    capped, normal = optimizer_for(frames[0], qp_max_iter=1), optimizer_for(frames[0])
    for p in frames:
        ours, theirs = capped.solve_problem(p), normal.solve_problem(p)
        assert ours.solver == "qpsolvers:quadprog" and "solved by quadprog" in ours.message
        assert ours.status == theirs.status
        assert theirs.solver == "proxsuite" and kkt_residuals(p, theirs).max < 1e-8
        np.testing.assert_allclose(ours.a, theirs.a, atol=1e-6)
        np.testing.assert_allclose(ours.reserve, theirs.reserve, atol=1e-7 * problem_scales(p).force)


def test_a_cost_qp_without_bounded_drivers_that_does_not_converge_is_solved_by_quadprog():
    """No drivers at all: the muscles alone hold the three joints (three condensed rows, no reserve)."""
    full = arm().problem(reach, 0.4, bounded=())
    p = FrameProblem(full.Phi_q_T[:, :9], full.chi, full.b)
    opt = StaticOptimizer(ProblemDefinition(p.n_q, p.n_lambda, p.n_muscles), SolverSettings(qp_max_iter=1))
    s = opt.solve_problem(p)
    assert s.status == "optimal" and s.solver == "qpsolvers:quadprog"
    reference = solve_with_slsqp(p)
    np.testing.assert_allclose(s.a, reference.a, atol=1e-6)


def test_phase_2_by_quadprog_gives_the_least_cost_at_the_least_reserve():
    """On the frames where ProxSuite's capped QP fails, quadprog's answer keeps the least reserve and
    costs no more than SLSQP's on the frame with that reserve applied to the drivers."""
    frames = stalling_motion("minmax")
    opt = optimizer_for(frames[0])
    checked = 0
    for p in frames:
        s = opt.solve_problem(p)
        if s.solver != "qpsolvers:quadprog":
            continue
        checked += 1
        force = problem_scales(p).force
        np.testing.assert_allclose(s.reserve, least_reserve_by_slsqp(p), rtol=0, atol=1e-7 * force)
        B = list(p.bounded)
        shift = s.lam[B] - np.clip(s.lam[B], -p.epsilon, p.epsilon)
        shifted = FrameProblem(p.Phi_q_T, p.chi, p.b - p.Phi_q_T[:, B] @ shift, p.cost, p.bounded,
                               p.epsilon + 1e-9 * force, p.a_min, p.a_max)
        reference = solve_with_slsqp(shifted)
        assert reference.status == "optimal"
        assert s.cost <= reference.cost + 1e-7
    assert checked >= 3


def test_condensed_rows_no_bounded_driver_acts_on_are_reported_not_guessed():
    """x = [s, a, p, n]: row 0 is the driver's (s + p − n + a = 1.5), row 1 only the muscle's (a = 0.5)."""
    A = np.array([[1.0, 1.0, 1.0, -1.0], [0.0, 1.0, 0.0, 0.0]])
    lower, upper = np.array([-1e-3, 0.0, 0.0, 0.0]), np.array([1e-3, 1.0, np.inf, np.inf])
    found = least_reserve(A, np.array([1.5, 0.5]), lower, upper, 1, 1)
    assert found == "the condensed equations have rows that no bounded driver acts on"
    exact = least_reserve(A[:1], np.array([1.5]), lower, upper, 1, 1)
    np.testing.assert_allclose(exact.x, [1e-3, 1.0, 0.499, 0.0], rtol=0, atol=1e-15)   # muscle and ε at their bounds
    assert exact.unique
    loose = least_reserve(A[:1], np.array([0.5]), lower, upper, 1, 1)         # a = 0.5 − s: many points, no reserve
    assert np.abs(loose.x[2:]).max() < 1e-15 and not loose.unique
