"""Eliminating the free multipliers λ_F from a frame's equations of motion (exact condensation).

The free multipliers (every λ but the bounded drivers λ*) appear in no cost and no
bound. With N a basis of the left null space of Φqᵀ_F (N Φqᵀ_F = 0), the equations
of motion Φqᵀ λ − χ a = b (Eq. 3.43–3.44) split into

    N (Φqᵀ_* λ* − χ a) = N b                       n_c = n_q − rank Φqᵀ_F rows on (λ*, a)
    λ_F = pinv(Φqᵀ_F) (b + χ a − Φqᵀ_* λ*)         the minimum-norm λ_F (Eq. 3.8 sense)

When Φqᵀ is square and regular (the usual case) N and pinv(Φqᵀ_F) are rows of
Φqᵀ⁻¹: an explicit inverse up to :data:`SMALL` coordinates, else an LU factorisation;
otherwise (redundant constraints) both come from an SVD of Φqᵀ_F.

:func:`frame_condensations` condenses every frame of a motion at once (the frames are
independent once the kinematics is known): a stacked inverse over (frames, n, n) up to
:data:`SMALL` coordinates, else one LAPACK LU per frame (getrf, and N from getrs), each
frame's λ_F from its own factors; a frame whose Φqᵀ equals the previous frame's shares its
condensation (a held posture is factorised once).
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.linalg import LinAlgWarning, lu_factor, lu_solve
from scipy.linalg.lapack import dgetrf, dgetrs

from pipeline.optimization.frame_problem import FrameProblem

SMALL = 32
"""Up to this many coordinates a square regular Φqᵀ is inverted (cheaper than LU calls per frame)."""



@dataclass(frozen=True)
class PseudoInverse:
    """A matrix M's pseudo-inverse and null spaces, from one SVD (rank at tolerance max(shape)·eps·σ_max).

    Attributes:
        matrix: pinv(M), (n_col, n_row).
        null_space: orthonormal basis of ker M, (n_col, n_col − rank).
        left_null_space: orthonormal basis of ker Mᵀ, (n_row, n_row − rank).
    """

    matrix: np.ndarray
    null_space: np.ndarray
    left_null_space: np.ndarray


def pseudo_inverse(M: np.ndarray) -> PseudoInverse:
    """pinv(M), ker M and ker Mᵀ of ``M`` from its SVD."""
    U, sv, Vt = np.linalg.svd(M)
    tol = max(M.shape) * np.finfo(float).eps * (sv[0] if len(sv) else 0.0)
    k = int(np.sum(sv > tol))
    return PseudoInverse((Vt[:k].T / sv[:k]) @ U[:, :k].T, Vt[k:].T, U[:, k:])


@dataclass(frozen=True)
class Condensation:
    """The condensed equations of a frame.

    Attributes:
        N: (n_c, n_q), N Φqᵀ_F = 0; the condensed rows are N (Φqᵀ_* λ* − χ a) = N b.
        free_lambda: r ↦ pinv(Φqᵀ_F) r, the free multipliers for a residual r (n_q,) [λ units].
    """

    N: np.ndarray
    free_lambda: Callable[[np.ndarray], np.ndarray]


def condensation(Phi_q_T: np.ndarray, bounded: np.ndarray, free: np.ndarray, square: bool) -> Condensation:
    """The :class:`Condensation` of Φqᵀ (n_q, n_λ) for the bounded λ indices ``bounded`` and the free ``free``.

    ``square``: Φqᵀ is square and regular (then the inverse or LU path is tried; the SVD
    path is the fallback if it turns out singular).
    """
    n_q = Phi_q_T.shape[0]
    if square and n_q <= SMALL:
        try:
            inv = np.linalg.inv(Phi_q_T)
            return Condensation(inv[bounded], functools.partial(np.dot, inv[free]))
        except np.linalg.LinAlgError:
            pass
    elif square:
        # N = rows B of Φqᵀ⁻¹ from an LU factorisation (no inverse), and the free λ from the same factors.
        with warnings.catch_warnings():
            warnings.simplefilter("error", LinAlgWarning)
            try:
                lu = lu_factor(Phi_q_T, check_finite=False)
                E = np.zeros((n_q, len(bounded)))
                E[bounded, np.arange(len(bounded))] = 1.0
                N = lu_solve(lu, E, trans=1, check_finite=False).T
                return Condensation(N, functools.partial(_free_lambda_from_lu, lu, free))
            except (np.linalg.LinAlgError, ValueError, LinAlgWarning):
                pass
    split = pseudo_inverse(Phi_q_T[:, free])
    return Condensation(split.left_null_space.T, functools.partial(np.dot, split.matrix))


def frame_condensations(Phi_q_T: np.ndarray, bounded: np.ndarray, free: np.ndarray) -> list[Condensation] | None:
    """The :class:`Condensation` of every frame of Φqᵀ (n_frames, n_q, n_q), square, before any is solved.

    Frames whose Φqᵀ equals the previous frame's share one object. None when a frame is singular
    (a zero pivot): the caller then condenses frame by frame (:func:`condensation`).
    """
    P = np.asarray(Phi_q_T, dtype=float)
    n_f, n_q = P.shape[0], P.shape[1]
    if P.shape != (n_f, n_q, n_q):
        raise ValueError(f"Phi_q_T must be (n_frames, n_q, n_q), got {P.shape}")
    new = np.ones(n_f, dtype=bool)
    new[1:] = np.any(P[1:] != P[:-1], axis=(1, 2))
    distinct = np.flatnonzero(new)
    if n_q <= SMALL:
        try:
            inv = np.linalg.inv(P[distinct])
        except np.linalg.LinAlgError:
            return None
        shared = [Condensation(rows[bounded], functools.partial(np.dot, rows[free])) for rows in inv]
        return [shared[k] for k in np.cumsum(new) - 1]
    E = np.zeros((n_q, len(bounded)))
    E[bounded, np.arange(len(bounded))] = 1.0
    shared = []
    for k in distinct:     # LAPACK directly: scipy's batched lu_factor loops in Python and stacks its results
        lu, piv, info = dgetrf(P[k])
        if info != 0:      # a zero pivot: singular
            return None
        N, info = dgetrs(lu, piv, E, trans=1)                     # rows B of Φqᵀ⁻¹, transposed
        shared.append(Condensation(N.T, functools.partial(_free_lambda_from_lu, (lu, piv), free)))
    return [shared[k] for k in np.cumsum(new) - 1]


def _free_lambda_from_lu(lu, free, r):
    """The free multipliers λ_F = (Φqᵀ⁻¹ r)_F from an LU factorisation (``lu_factor``'s) of a square Φqᵀ.

    LAPACK's getrs directly: ``lu_solve`` does the same after array checks that cost 40 µs a call."""
    x, info = dgetrs(lu[0], lu[1], r)
    if info != 0:
        raise ValueError(f"getrs failed (info = {info})")
    return x[free]


def minimum_norm_lambda(problem: FrameProblem, a: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """λ with the free part replaced by the minimum-norm solution of Φqᵀλ = b + χa (Eq. 3.8 sense) [λ units].

    The bounded drivers λ* keep their values; λ_free = pinv(Φqᵀ_free)(b + χa − Φqᵀ_* λ*)
    (an SVD least-squares solve, exact to rounding).
    """
    free = problem.free
    B = np.asarray(problem.bounded, dtype=int)
    rhs = problem.b + problem.chi @ a - problem.Phi_q_T[:, B] @ lam[B]
    out = np.array(lam, dtype=float)
    out[free] = np.linalg.lstsq(problem.Phi_q_T[:, free], rhs, rcond=None)[0]
    return out
