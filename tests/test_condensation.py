"""Stacked condensation of every frame at once: the same N and free multipliers as frame by frame."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.analyses.muscle_inverse_dynamics import fatigue_steps
from pipeline.optimization.condensation import SMALL, condensation, frame_condensations
from pipeline.optimization.frame_problem import free_indices
from pipeline.optimization.proxsuite_solver import ProblemDefinition, StaticOptimizer
from pipeline.optimization.synthetic import arm


def regular_stack(n_frames: int, n: int, seed: int = 0) -> np.ndarray:
    """(n_frames, n, n) well-conditioned matrices, each frame different."""
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n_frames, n, n)) + 3.0 * math.sqrt(n) * np.eye(n)


@pytest.mark.parametrize("n", [SMALL // 2, 2 * SMALL])   # the inverse path and the LU path
def test_stacked_condensations_equal_the_frame_by_frame_ones(n):
    P = regular_stack(6, n)
    bounded = np.array([1, n - 2])
    free = free_indices(n, tuple(bounded))
    r = np.random.default_rng(1).normal(size=n)
    for frame, stacked in zip(P, frame_condensations(P, bounded, free), strict=True):
        alone = condensation(frame, bounded, free, square=True)
        assert np.allclose(stacked.N, alone.N, rtol=0, atol=1e-13 * np.abs(alone.N).max())
        assert np.allclose(stacked.free_lambda(r), alone.free_lambda(r), rtol=0, atol=1e-12)
        assert np.allclose(stacked.N @ frame[:, bounded], np.eye(2), atol=1e-12)   # N Φqᵀ_* = I (square)


def test_a_held_posture_is_factorised_once():
    P = regular_stack(2, 2 * SMALL)
    stack = np.stack([P[0], P[0], P[0], P[1], P[1]])
    c = frame_condensations(stack, np.array([0]), free_indices(2 * SMALL, (0,)))
    assert c[0] is c[1] is c[2] and c[3] is c[4] and c[2] is not c[3]


@pytest.mark.parametrize("n", [SMALL // 2, 2 * SMALL])
def test_a_singular_frame_gives_none_for_the_per_frame_path(n):
    P = regular_stack(3, n)
    P[1, :, 0] = 0.0
    assert frame_condensations(P, np.array([1]), free_indices(n, (1,))) is None


def test_the_optimizer_gives_the_same_solutions_with_the_stacked_condensation():
    chain = arm()
    problems = [chain.problem(lambda t: np.array([-0.9 + 0.3 * math.sin(t), 1.1 + 0.4 * math.sin(1.3 * t),
                                                  0.2 * math.cos(t)]), t, bounded=(chain.driver(1),), epsilon=0.5)
                for t in np.linspace(0.0, 2.0, 7)]
    p0 = problems[0]
    definition = ProblemDefinition(p0.n_q, p0.n_lambda, p0.n_muscles, bounded=p0.bounded, epsilon=p0.epsilon)
    stacked = frame_condensations(np.stack([p.Phi_q_T for p in problems]), np.asarray(p0.bounded),
                                  free_indices(p0.n_lambda, p0.bounded))
    by_frame, given = StaticOptimizer(definition), StaticOptimizer(definition)
    for p, c in zip(problems, stacked, strict=True):
        by_frame.update(p.Phi_q_T, p.chi, p.b)
        given.update(p.Phi_q_T, p.chi, p.b, condensation=c)
        a, b = by_frame.solve(), given.solve()
        assert a.status == b.status == "optimal"
        assert np.allclose(a.a, b.a, rtol=0, atol=1e-10) and np.allclose(a.lam, b.lam, rtol=1e-9, atol=1e-9)


def test_a_regular_grid_steps_by_its_nominal_step():
    time = 0.0 + 0.01 * np.arange(7645)        # as the study's frame times are built
    assert len(np.unique(np.diff(time))) > 1   # rounding: several step lengths
    assert set(fatigue_steps(time)) == {0.01}


def test_an_irregular_grid_keeps_its_steps():
    time = np.array([0.0, 0.01, 0.03, 0.04])
    assert np.array_equal(fatigue_steps(time), np.diff(time))
