"""Reference solvers of a frame, for cross-checks and as the benchmark baseline (no reserves, no warm QP).

* :func:`solve_with_qpsolvers` — a second QP backend (quadprog by default) through
  qpsolvers, on the problem reduced to the activations by eliminating λ with an SVD. It is also
  :class:`~pipeline.optimization.proxsuite_solver.StaticOptimizer`'s exact fallback where
  ProxSuite does not converge (quadprog's active-set method handles the degenerate frames).
* :func:`solve_with_slsqp` — scipy's SLSQP on x = [λ/F; a (; t)], a general SQP like
  the thesis's DNCONG.

Both take the :class:`~pipeline.optimization.frame_problem.FrameProblem` of Eq. 3.53–3.56
and return a :class:`~pipeline.optimization.solution.FrameSolution` without multipliers,
with the minimum-norm free λ; an infeasible frame comes back with status "failed".
"""

from __future__ import annotations

import numpy as np
import qpsolvers
from scipy.optimize import minimize

from pipeline.optimization.condensation import minimum_norm_lambda, pseudo_inverse
from pipeline.optimization.frame_problem import (
    FrameProblem,
    cold_start_activations,
    cost_coefficients,
    cost_gradient,
    cost_value,
    problem_scales,
)
from pipeline.optimization.sequential_qp import minimize_cubic
from pipeline.optimization.solution import FrameSolution

NULL_SPACE_WEIGHT = 1e-10
"""Weight [-] of ½‖w‖² on the null-space coordinates w, kept only when the null space touches a driver."""


def solve_with_qpsolvers(problem: FrameProblem, solver: str = "quadprog", *, sqp_tolerance: float = 1e-10,
                         sqp_max_iter: int = 50) -> FrameSolution:
    """Solve one frame with a qpsolvers backend, on the problem reduced to the activations.

    λ is eliminated (λ = pinv(Φqᵀ)(b + χa) + N w, N a basis of ker Φqᵀ; the rows of
    ker (Φqᵀ)ᵀ give U2ᵀ(b + χa) = 0 if rank Φqᵀ < n_q); the driver bounds become
    inequalities on a (w is kept, with weight :data:`NULL_SPACE_WEIGHT`, only if the null
    space touches a bounded driver). minmax adds (η/2)t² so the Hessian is positive definite
    (quadprog needs it; the solution is the same by exact regularisation). stress3 uses
    the same Newton iteration as :class:`~pipeline.optimization.proxsuite_solver.StaticOptimizer`
    (``sqp_tolerance`` [-], ``sqp_max_iter`` steps).
    """
    pr = problem
    s = problem_scales(pr)
    F, J = s.force, s.cost
    split = pseudo_inverse(pr.Phi_q_T)
    P, N, U2 = split.matrix, split.null_space, split.left_null_space
    B = np.asarray(pr.bounded, dtype=int)
    nm = pr.n_muscles
    Pb = P[B] @ pr.b / F                     # λ*/F at a = 0
    Pc = P[B] @ pr.chi / F                   # ∂(λ*/F)/∂a
    NB = N[B] if len(B) else np.zeros((0, N.shape[1]))
    use_w = N.shape[1] > 0 and len(B) and np.max(np.abs(NB)) > 1e-12
    nw = N.shape[1] if use_w else 0
    mm = pr.cost == "minmax"
    nz = nm + nw + (1 if mm else 0)
    eps = pr.epsilon / F

    G_rows, h_rows = [], []

    def rows(block_a, block_w, block_t, h):
        row = np.zeros((block_a.shape[0], nz))
        row[:, :nm] = block_a
        if nw:
            row[:, nm:nm + nw] = block_w
        if mm:
            row[:, -1] = block_t
        G_rows.append(row)
        h_rows.append(h)

    if len(B):
        rows(Pc, NB / F if nw else None, 0.0, eps - Pb)
        rows(-Pc, -NB / F if nw else None, 0.0, eps + Pb)
    I = np.eye(nm)
    rows(I, 0.0 if nw else None, 0.0, pr.a_max)
    rows(-I, 0.0 if nw else None, 0.0, -pr.a_min)
    if mm:
        rows(I, 0.0 if nw else None, -1.0, np.zeros(nm))
    G, h = np.vstack(G_rows), np.concatenate(h_rows)
    A_eq = b_eq = None
    if U2.shape[1]:
        A_eq = np.zeros((U2.shape[1], nz))
        A_eq[:, :nm] = U2.T @ pr.chi / F
        b_eq = -U2.T @ pr.b / F

    H = np.zeros((nz, nz))
    q = np.zeros(nz)
    if nw:
        H[nm:nm + nw, nm:nm + nw] = NULL_SPACE_WEIGHT * np.eye(nw)
    c = cost_coefficients(pr.cost, pr.fhat_ce, pr.pcsa)
    if pr.cost == "activation2":
        H[:nm, :nm] = 2.0 * I
    elif pr.cost == "force2":
        H[:nm, :nm] = np.diag(2.0 * c / J)
    elif mm:
        H[:nm, :nm] = pr.minmax_regularization * I
        H[-1, -1] = pr.minmax_regularization
        q[-1] = 1.0

    def qp(Hm, qv):
        return qpsolvers.solve_qp(Hm, qv, G, h, A_eq, b_eq, solver=solver)

    steps = 1
    if pr.cost == "stress3":

        def model(hh, gg):
            H[:nm, :nm] = np.diag(hh)
            q[:nm] = gg
            z = qp(H, q)
            return (None, None) if z is None else (z[:nm], z)

        newton = minimize_cubic(c / J, cold_start_activations(pr.a_min, pr.a_max), model, sqp_tolerance,
                                sqp_max_iter)
        z, steps = newton.model_solution, newton.steps
        if newton.a is not None and newton.mismatch > 1e3 * sqp_tolerance:
            z = None
    else:
        z = qp(H, q)
    if z is None:
        nan = np.full(nm, np.nan)
        return FrameSolution(nan, np.full(pr.n_lambda, np.nan), float("nan"), "failed", steps,
                             np.zeros(len(B)), solver=f"qpsolvers:{solver}", message=f"{solver} found no solution")
    a = z[:nm]
    lam = P @ (pr.b + pr.chi @ a)
    if nw:
        lam = lam + N @ z[nm:nm + nw]
    lam = minimum_norm_lambda(pr, a, lam) if len(pr.free) else lam
    return FrameSolution(a, lam, cost_value(pr, a), "optimal", steps, np.zeros(len(B)), sqp_iterations=steps,
                         solver=f"qpsolvers:{solver}")


def solve_with_slsqp(problem: FrameProblem, x0: np.ndarray | None = None, *, ftol: float = 1e-12,
                     max_iter: int = 500) -> FrameSolution:
    """Solve one frame with scipy's SLSQP on x = [λ/F; a (; t)] (the thesis's DNCONG approach).

    Analytic gradients, the same scaling as the QP, the equations of motion as
    equality constraints, the driver and activation bounds as bounds. ``x0``:
    a previous solution's [λ; a] (original units) to warm-start from (default None:
    a = 0.25 clipped to the bounds, λ by least squares). ``ftol``: SLSQP's tolerance on
    the normalised cost (default 1e-12); ``max_iter``: its iterations (default 500).
    """
    pr = problem
    s = problem_scales(pr)
    F, J = s.force, s.cost
    nl, nm = pr.n_lambda, pr.n_muscles
    mm = pr.cost == "minmax"
    n = nl + nm + (1 if mm else 0)
    A = np.zeros((pr.n_q, n))
    A[:, :nl] = pr.Phi_q_T
    A[:, nl:nl + nm] = -pr.chi / F
    bb = pr.b / F
    eta = pr.minmax_regularization

    def fun(x):
        a = x[nl:nl + nm]
        grad = np.zeros(n)
        if mm:
            grad[nl:nl + nm] = eta * a
            grad[-1] = 1.0
            return x[-1] + 0.5 * eta * (a @ a), grad
        grad[nl:nl + nm] = cost_gradient(pr, a) / J
        return cost_value(pr, a) / J, grad

    constraints = [{"type": "eq", "fun": lambda x: A @ x - bb, "jac": lambda x: A}]
    if mm:
        Cm = np.zeros((nm, n))
        Cm[:, -1] = 1.0
        Cm[:, nl:nl + nm] = -np.eye(nm)
        constraints.append({"type": "ineq", "fun": lambda x: Cm @ x, "jac": lambda x: Cm})
    bounds = [(None, None)] * n
    for j, e in zip(pr.bounded, pr.epsilon):
        bounds[j] = (-e / F, e / F)
    for m in range(nm):
        bounds[nl + m] = (pr.a_min[m], pr.a_max[m])
    if x0 is None:
        a0 = cold_start_activations(pr.a_min, pr.a_max)
        lam0 = np.linalg.lstsq(pr.Phi_q_T, pr.b + pr.chi @ a0, rcond=None)[0] / F
        x = np.concatenate([lam0, a0, [a0.max()] if mm else []])
    else:
        x = np.concatenate([np.asarray(x0[:nl], float) / F, np.asarray(x0[nl:nl + nm], float),
                            [float(np.max(x0[nl:nl + nm]))] if mm else []])
    res = minimize(fun, x, jac=True, method="SLSQP", bounds=bounds, constraints=constraints,
                   options={"ftol": ftol, "maxiter": max_iter})
    a = res.x[nl:nl + nm]
    lam = F * res.x[:nl]
    if len(pr.free):
        lam = minimum_norm_lambda(pr, a, lam)
    return FrameSolution(a, lam, cost_value(pr, a), "optimal" if res.success else "failed", int(res.nit),
                         np.zeros(len(pr.bounded)), solver="slsqp", message="" if res.success else str(res.message))
