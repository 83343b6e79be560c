"""The solution of one frame of the static optimisation: activations, multipliers λ, reserves, status.

Every solver (:class:`pipeline.optimization.proxsuite_solver.StaticOptimizer` and the
reference solvers) returns a :class:`FrameSolution`, in the original units of the
:class:`~pipeline.optimization.frame_problem.FrameProblem`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Multipliers:
    """Lagrange multipliers of a frame, original units (cost per constraint unit).

    Sign convention (ProxSuite's): the Lagrangian is
    cost + yᵀ(Φqᵀλ − χa − b) + Σ z·(constraint), with a two-sided bound's z > 0
    when its upper side is active and z < 0 when its lower side is.

    Attributes:
        equations: y, (n_q,).
        drivers: z of −(ε+r) ≤ λ* ≤ ε+r, (n_b,).
        activations: z of a_min ≤ a ≤ a_max, (n_m,).
        minmax: z ≥ 0 of a_m ≤ t, (n_m,) — minmax only (default None).
    """

    equations: np.ndarray
    drivers: np.ndarray
    activations: np.ndarray
    minmax: np.ndarray | None = None


@dataclass(frozen=True)
class FrameSolution:
    """The solution of one frame.

    Attributes:
        a: activations [-], (n_m,).
        lam: constraint multipliers λ [λ units], (n_λ,); minimum-norm when not unique.
        cost: the cost at ``a``, original units (minmax: max a).
        status: "optimal"; "infeasible" (strict mode: the drivers in
            ``infeasible_drivers`` needed more than ε; ``a`` is a least-reserve point,
            not minimised further); "reserve" (reserves mode: the same, solved with the
            least reserve); "failed" (no solver converged: see ``message``; never a result).
        iterations: ProxSuite iterations, summed over SQP steps and phases (the exact
            fallbacks, BVLS and quadprog, add none).
        reserve: r ≥ 0, effort of each bounded driver beyond ε [λ units], (n_b,).
        infeasible_drivers: names of the drivers with r > tolerance (default none).
        kkt_residual: the solver's own normalised optimality residual [-] (max of primal,
            dual and, for stress3, Newton-model mismatch; default NaN: not given);
            :func:`pipeline.optimization.kkt.kkt_residuals` gives the independent check.
        multipliers: see :class:`Multipliers` (default None: the solver does not give them, as for a
            least-reserve point or a fallback's solution).
        sqp_iterations: Newton (SQP) steps for stress3, else 1 (default 1).
        solver: what gave ``a``: "proxsuite" (default), "bvls" (a least-reserve point,
            :mod:`pipeline.optimization.least_reserve`), "qpsolvers:<name>" or "slsqp".
        message: why a frame failed, or which ProxSuite solve a fallback replaced; else "" (default).
    """

    a: np.ndarray
    lam: np.ndarray
    cost: float
    status: str
    iterations: int
    reserve: np.ndarray
    infeasible_drivers: tuple[str, ...] = ()
    kkt_residual: float = float("nan")
    multipliers: Multipliers | None = None
    sqp_iterations: int = 1
    solver: str = "proxsuite"
    message: str = ""

    @property
    def feasible(self) -> bool:
        """True when the frame was solved within the driver bounds (status "optimal")."""
        return self.status == "optimal"
