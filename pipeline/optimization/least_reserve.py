"""The least reserve of a frame (phase 1 of :mod:`pipeline.optimization.proxsuite_solver`), exactly.

In the QP's scaled variables x = [s; a; p; n (; t)] the condensed equations of motion read
(:mod:`pipeline.optimization.condensation`, with D = N Φqᵀ_* and X = N χ / F)

    D (s + d) − X a = c,      d = p − n,      s ∈ [−ε/F, ε/F],   a ∈ [a_min, a_max],

and phase 1 minimises ½‖p‖² + ½‖n‖², i.e. ½‖d‖² (one of p_j, n_j is zero at the optimum). With
the SVD D = U Σ Vᵀ (rank k, U = [U₁ U₂]), the least d for given (s, a) is
d = V₁ Σ₁⁻¹ U₁ᵀ (c + X a) − V₁ V₁ᵀ s, so phase 1 is the bounded linear least-squares problem

    min over z = (s, a) in its box of  ½‖C z − e‖²,   C = [−V₁ᵀ, Σ₁⁻¹U₁ᵀX],  e = −Σ₁⁻¹U₁ᵀc,

with d = V₁ (C z − e), whenever the rows U₂ (condensed rows no bounded driver acts on) hold no
equation; the pipeline's fully driven models have none (D is the identity when Φqᵀ is square and
regular). It is always feasible, and :func:`least_reserve` solves it with scipy's BVLS
(Stark & Parker 1995, :func:`scipy.optimize.lsq_linear`): an active-set method that ends, after
finitely many steps, at the exact minimiser (no tolerance on the reserve, unlike an iterative
QP, whose stopping test on its residuals does not bound the error of a degenerate
least-squares problem), and at the same one from run to run.

The fitted value C z is the same at every minimiser, so the least-reserve points are the box
points with C z = C z*. A coordinate at a bound whose gradient gᵢ = Cᵢᵀ(C z* − e) pushes it there
keeps that bound at every minimiser (gᵀδ = 0 along any move δ between minimisers, and each term
gᵢδᵢ ≥ 0); if the columns of the other coordinates are independent, z* is the only minimiser
(``unique``): then phase 2 (the least cost among the least-reserve points) has nothing to choose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import lsq_linear

PINNED_GRADIENT = 1e-9
"""A coordinate at a bound is held there when its gradient exceeds this × ‖Cᵢ‖·‖C z − e‖ [-]
(rounding gives ~1e-16; a weaker pull is treated as none, which only sends the frame to phase 2)."""


@dataclass(frozen=True)
class LeastReserve:
    """The least-reserve point of a frame, in the QP's scaled variables.

    Attributes:
        x: [s; a; p; n (; t)] at the least reserve (t = max a for minmax).
        unique: no other point has this least reserve (see the module docstring).
        residual: max |A x − c| over the condensed equations [-] (scaled).
        iterations: the solver's iterations.
        solver: "bvls" (:func:`least_reserve`) or "proxsuite" (the optimizer's phase-1 QP).
    """

    x: np.ndarray
    unique: bool
    residual: float
    iterations: int
    solver: str = "bvls"


def least_reserve(A: np.ndarray, c: np.ndarray, lower: np.ndarray, upper: np.ndarray, n_bounded: int,
                  n_muscles: int) -> LeastReserve | str:
    """The least-reserve point of the condensed equations ``A x = c`` (the QP's layout: s, a, p, n (, t);
    ``lower``/``upper``: the QP's box on x, of which those of s and a are used), or why there is none.

    Returns a :class:`LeastReserve`, or a one-line reason (str) when the problem has rows that no
    bounded driver acts on and the muscles cannot meet, or BVLS did not converge.
    """
    nb, nm = n_bounded, n_muscles
    D, X = A[:, :nb], -A[:, nb:nb + nm]
    U, sv, Vt = np.linalg.svd(D)
    k = int(np.sum(sv > max(D.shape) * np.finfo(float).eps * (sv[0] if sv.size else 0.0)))
    U1, U2, V1t, S1 = U[:, :k], U[:, k:], Vt[:k], sv[:k]
    scale = max(float(np.max(np.abs(A), initial=0.0)), float(np.max(np.abs(c), initial=0.0)), 1.0)
    if U2.shape[1] and np.max(np.abs(U2.T @ np.column_stack([X, c])), initial=0.0) > 1e-12 * scale:
        return "the condensed equations have rows that no bounded driver acts on"
    C = np.hstack([-V1t, (U1.T @ X) / S1[:, None]])
    e = -(U1.T @ c) / S1
    lo = np.concatenate([lower[:nb], lower[nb:nb + nm]])
    hi = np.concatenate([upper[:nb], upper[nb:nb + nm]])
    z = np.where(hi > lo, 0.5 * (lo + hi), lo)
    free = np.flatnonzero(hi > lo)              # a fixed coordinate (ε = 0, a_min = a_max) is moved to e
    mask = np.zeros(len(z), dtype=int)
    iterations = 0
    if free.size:
        fit = lsq_linear(C[:, free], e - C[:, hi <= lo] @ lo[hi <= lo], bounds=(lo[free], hi[free]),
                         method="bvls", max_iter=10 * (free.size + 1))
        if fit.status < 1:
            return f"BVLS stopped after {fit.nit} iterations: {fit.message}"
        z[free], mask[free], iterations = fit.x, fit.active_mask, int(fit.nit)
    d = V1t.T @ (C @ z - e)
    x = np.zeros(A.shape[1])
    x[:nb], x[nb:nb + nm] = z[:nb], z[nb:]
    x[nb + nm:nb + nm + nb], x[nb + nm + nb:nb + nm + 2 * nb] = np.maximum(d, 0.0), np.maximum(-d, 0.0)
    if A.shape[1] > nm + 3 * nb:                # minmax: t = max a
        x[-1] = float(np.max(z[nb:], initial=0.0))
    residual = float(np.max(np.abs(A @ x - c), initial=0.0))
    return LeastReserve(x, _unique(C, e, z, mask, hi > lo), residual, iterations)


def _unique(C: np.ndarray, e: np.ndarray, z: np.ndarray, active: np.ndarray, movable: np.ndarray) -> bool:
    """z is the only minimiser of ½‖C z − e‖² in the box (``active``: BVLS's −1/0/+1 at the lower bound,
    inside, at the upper bound; ``movable``: the coordinate's box is not a single point)."""
    r = C @ z - e
    g = C.T @ r
    pull = PINNED_GRADIENT * np.linalg.norm(C, axis=0) * np.linalg.norm(r)
    held = ~movable | ((active == -1) & (g > pull)) | ((active == 1) & (g < -pull))
    rest = C[:, ~held]
    if rest.shape[1] == 0:
        return True
    if rest.shape[1] > rest.shape[0]:
        return False
    sv = np.linalg.svd(rest, compute_uv=False)
    return bool(sv[-1] > max(rest.shape) * np.finfo(float).eps * sv[0] * 1e3)
