"""The per-frame static optimisation as one ProxSuite dense QP, built once per run and warm-started.

The problem of each frame is that of :mod:`pipeline.optimization.frame_problem`
(thesis Eq. 3.53–3.56). The free multipliers λ_F are eliminated exactly
(:mod:`pipeline.optimization.condensation`), so the QP has the variables
x = [s; a; p; n (; t)] only, each bounded driver split as λ*_j = F (s_j + p_j − n_j)
with s_j ∈ [−ε/F, ε/F] and reserves p_j, n_j ≥ 0 charged w·(p_j + n_j). Every
inequality is then a box, and the QP is feasible whenever the equations can be
satisfied at all. Scaled (λ̃ = λ/F, rows ÷ F, cost ÷ J_s; F and J_s fixed at the first
frame)::

    minimise   ½ aᵀH a + gᵀa + w Σ (p + n)   (+ t for minmax)
    subject to N Φqᵀ_* (s + p − n) − N χ/F a = N b/F
               box bounds (and a_m − t ≤ 0 for minmax)

If the solution has r = F (p + n) ≤ tolerance·F it is the exact solution of the
original problem (the relaxation's optimum is feasible for the original). Otherwise
(or when the cost QP does not converge, on a degenerate frame at the edge of
feasibility) phase 1 finds the least reserve (min ½‖p‖² + ½‖n‖²), exactly, as the bounded
least-squares problem it is (:mod:`pipeline.optimization.least_reserve`, scipy's BVLS; the
ProxSuite QP of phase 1 if BVLS fails). The frame is infeasible if that is above tolerance:
in strict mode it is reported at once (status "infeasible", activations of a least-reserve
point: the run ends there); in reserves mode the cost is then minimised with the reserves
capped at their least values (phase 2), unless the least-reserve point is the only one.
If phase 1 shows the frame was feasible after all, w was too small for this frame: phase 2
gives the exact answer and w grows tenfold for the next frames.

Every ProxSuite solve is capped at ``qp_max_iter`` iterations, and one that does not converge
has an exact fallback, quadprog (Goldfarb–Idnani's active-set method, through
:func:`pipeline.optimization.reference_solvers.solve_with_qpsolvers`): the frame of a cost QP
without bounded drivers, or phase 2 as the frame with the least reserve applied to the drivers
as known torques (the least-reserve points are exactly those, see
:mod:`pipeline.optimization.least_reserve`). ProxSuite stalls on the degenerate phase-2 problems
(their feasible set is a face of the box); an active-set method does not. Only when the
fallback fails too is the frame's status "failed" (a solver failure, never a result).
stress3 solves each QP of :mod:`pipeline.optimization.sequential_qp` with this same QP object.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import qpsolvers
from proxsuite import proxqp

from pipeline.errors import InputError
from pipeline.optimization.condensation import Condensation, condensation
from pipeline.optimization.frame_problem import (
    MINMAX_REGULARIZATION,
    FrameProblem,
    activation_cost,
    cold_start_activations,
    cost_coefficients,
    cost_scale,
    driver_labels,
    force_scale,
    free_indices,
    validated_activation_bounds,
    validated_bounded,
    validated_cost,
    validated_epsilon,
    validated_fhat_ce,
    validated_pcsa,
)
from pipeline.optimization.least_reserve import LeastReserve, least_reserve
from pipeline.optimization.reference_solvers import solve_with_qpsolvers
from pipeline.optimization.sequential_qp import minimize_cubic
from pipeline.optimization.solution import FrameSolution, Multipliers

MODES = ("strict", "reserves")

RESERVE_PENALTY_CAP = 1e12
"""The largest w the optimizer grows the reserve penalty to [normalised cost per scaled reserve]."""


@dataclass(frozen=True)
class ProblemDefinition:
    """What every frame solved by one :class:`StaticOptimizer` shares; validated on construction.

    Attributes:
        n_q: generalised coordinates (rows of Φqᵀ, χ and b).
        n_lambda: constraint multipliers λ (columns of Φqᵀ).
        n_muscles: muscles (columns of χ).
        cost: one of :data:`~pipeline.optimization.frame_problem.COSTS` (default "activation2").
        bounded: λ indices of the bounded drivers λ* (default none).
        driver_names: one name per bounded driver, for infeasibility reports (default None: ``lambda[j]``;
            filled in on construction).
        epsilon: ε, bound on |λ*| [λ units: N·m for an angle driver], scalar or one per bounded driver, ≥ 0
            (default 0).
        mode: what an infeasible frame gives (default "strict"): "strict", status "infeasible" with the
            drivers named; "reserves", status "reserve", solved with the least reserve beyond ε.
        a_min, a_max: activation bounds [-], scalar or (n_m,) (default 0 and 1); :meth:`StaticOptimizer.update`
            may override them for one frame.
    """

    n_q: int
    n_lambda: int
    n_muscles: int
    cost: str = "activation2"
    bounded: tuple[int, ...] = ()
    driver_names: tuple[str, ...] | None = None
    epsilon: np.ndarray | float = 0.0
    mode: str = "strict"
    a_min: np.ndarray | float = 0.0
    a_max: np.ndarray | float = 1.0

    def __post_init__(self):
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        for name in ("n_q", "n_lambda", "n_muscles"):
            put(name, int(getattr(self, name)))
        validated_cost(self.cost)
        if self.mode not in MODES:
            raise InputError(f"unknown mode {self.mode!r}", item="mode", fix="use 'strict' or 'reserves'")
        bounded = validated_bounded(self.bounded, self.n_lambda)
        put("bounded", bounded)
        put("driver_names", driver_labels(self.driver_names, bounded))
        put("epsilon", validated_epsilon(self.epsilon, len(bounded)))
        a_min, a_max = validated_activation_bounds(self.a_min, self.a_max, self.n_muscles, self.cost)
        put("a_min", a_min)
        put("a_max", a_max)


@dataclass(frozen=True)
class SolverSettings:
    """How :class:`StaticOptimizer` solves its frames (the QP is scaled: forces ÷ F, costs ÷ J_s).

    Attributes:
        qp_tolerance: ProxSuite's eps_abs and duality-gap tolerance on the scaled QP [-] (eps_rel = 0;
            default 1e-10).
        qp_max_iter: ProxSuite iterations per QP solve (default 1000: the warm-started solves of the
            shipped studies take at most ~100, a degenerate phase 2 tens of thousands or never
            converges; a solve that reaches the cap goes to the exact fallback).
        sqp_tolerance: stress3: Newton stops when the true and model gradients agree within this [-]
            (default 1e-10).
        sqp_max_iter: stress3: Newton (SQP) steps per frame (default 50).
        reserve_penalty: w, the initial cost of one scaled reserve unit [normalised cost per λ/F] (default 1e3);
            grows tenfold, up to :data:`RESERVE_PENALTY_CAP`, after a feasible frame that w was too small for.
        reserve_tolerance: a driver whose reserve exceeds this × F counts as not held [-] (default 1e-7).
        warm_start: start each frame's QP from the previous frame's solution (default True).
        minmax_regularization: η [-] of the minmax tie-break (η/2)Σa² (default
            :data:`~pipeline.optimization.frame_problem.MINMAX_REGULARIZATION`).
    """

    qp_tolerance: float = 1e-10
    qp_max_iter: int = 1000
    sqp_tolerance: float = 1e-10
    sqp_max_iter: int = 50
    reserve_penalty: float = 1e3
    reserve_tolerance: float = 1e-7
    warm_start: bool = True
    minmax_regularization: float = MINMAX_REGULARIZATION

    def __post_init__(self):
        for name in ("qp_tolerance", "qp_max_iter", "sqp_tolerance", "sqp_max_iter", "reserve_penalty",
                     "reserve_tolerance", "minmax_regularization"):
            if not getattr(self, name) > 0:
                raise InputError(f"is {getattr(self, name)!r}", item=f"SolverSettings.{name}", fix="give a value > 0")


@dataclass(frozen=True)
class _QPOutcome:
    """One cost or least-reserve solve: the scaled x, the solver's residual [-], the Newton steps, converged."""

    x: np.ndarray
    residual: float
    steps: int
    ok: bool


class StaticOptimizer:
    """Per-frame static optimisation with a ProxSuite dense QP, built once per run (see the module docstring).

    Usage::

        problem = ProblemDefinition(n_q, n_lam, n_m, bounded=(6, 7), driver_names=("shoulder", "elbow"))
        opt = StaticOptimizer(problem, SolverSettings(reserve_tolerance=1e-6))
        for frame in frames:
            opt.update(Phi_q_T, chi, b, fhat_ce=..., pcsa=..., a_min=..., a_max=...)
            sol = opt.solve()
    """

    def __init__(self, problem: ProblemDefinition, settings: SolverSettings = SolverSettings()):
        self.problem, self.settings = problem, settings
        self._reserve_penalty = settings.reserve_penalty
        self._force_scale = None
        self._cost_scale = None
        self._B = np.asarray(problem.bounded, dtype=int)
        self._F = free_indices(problem.n_lambda, problem.bounded)
        self._minmax = problem.cost == "minmax"
        self._n_c = None          # condensed rows, fixed by the first frame
        self._square = None       # Φqᵀ square and regular (inverse path) or not (SVD path)
        self._N = None
        self._P_condensed = None  # the Φqᵀ that _N, _free_lambda were computed for
        self._condensation = None  # the Condensation they came from
        self._P_B = None           # Φqᵀ_*, the bounded drivers' columns of that Φqᵀ
        self._fhat = self._pcsa = None
        self._coefficients = None  # c of the cost Σ c a^k this frame (force2, stress3), original units
        self._lo = self._hi = None
        self._custom_bounds = False
        self._a_prev = None

        nb, nm = len(problem.bounded), problem.n_muscles
        self._ia = slice(nb, nb + nm)
        self._ip = slice(nb + nm, nb + nm + nb)
        self._in = slice(nb + nm + nb, nb + nm + 2 * nb)
        n = self._n = 3 * nb + nm + (1 if self._minmax else 0)
        n_in = nm if self._minmax else 0
        self._H = np.zeros((n, n))
        self._g = np.zeros(n)
        self._C = np.zeros((n_in, n))
        if self._minmax:
            self._C[:, self._ia] = np.eye(nm)
            self._C[:, -1] = -1.0
            self._g[-1] = 1.0
            self._H[self._ia, self._ia] = settings.minmax_regularization * np.eye(nm)
        elif problem.cost == "activation2":
            self._H[self._ia, self._ia] = 2.0 * np.eye(nm)
        self._l_in, self._u_in = np.full(n_in, -np.inf), np.zeros(n_in)
        self._lb, self._ub = np.full(n, -np.inf), np.full(n, np.inf)
        self._lb[self._ip] = self._lb[self._in] = 0.0
        self._g[self._ip] = self._g[self._in] = self._reserve_penalty
        self._diag_a = (np.arange(nb, nb + nm), np.arange(nb, nb + nm))
        self._H1 = np.zeros((n, n))
        reserves = np.arange(nb + nm, nb + nm + 2 * nb)
        self._H1[reserves, reserves] = 1.0
        self._g1 = np.zeros(n)
        self._qp = self._phase1 = None
        self._ready = []  # QPs that have been init()-ed

    def _new_qp(self):
        """A ProxSuite dense QP of this problem's size, with the settings' tolerances and warm start."""
        s = self.settings
        qp = proxqp.dense.QP(self._n, self._n_c, self._C.shape[0], True)
        qp.settings.eps_abs = s.qp_tolerance
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = s.qp_max_iter
        qp.settings.check_duality_gap = True  # else a warm start can stop at once on stale box multipliers
        qp.settings.eps_duality_gap_abs = s.qp_tolerance
        qp.settings.eps_duality_gap_rel = 0.0
        qp.settings.initial_guess = (proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT if s.warm_start
                                     else proxqp.InitialGuess.NO_INITIAL_GUESS)
        return qp

    # -- per frame ----------------------------------------------------------

    def update(self, Phi_q_T, chi, b, *, fhat_ce=None, pcsa=None, a_min=None, a_max=None,
               condensation: Condensation | None = None) -> None:
        """Load one frame's numbers (original units; shapes fixed by the :class:`ProblemDefinition`).

        Args:
            Phi_q_T: Φqᵀ (n_q, n_λ). chi: χ (n_q, n_m) [N]. b: g_ext + g_PE − M q̈ (n_q,).
            fhat_ce: Fhat_CE·RC per muscle [N] (force2, stress3). pcsa: [m²] (stress3).
            a_min, a_max: this frame's activation bounds [-] (None: the problem definition's).
            condensation: the :class:`~pipeline.optimization.condensation.Condensation` of this Φqᵀ for the
                problem's bounded drivers, if the caller has it (e.g. from
                :func:`~pipeline.optimization.condensation.frame_condensations` over all frames); None: computed here.
                The same object as the last frame's means the same Φqᵀ: its columns are not read again.
        """
        pr = self.problem
        P = np.asarray(Phi_q_T, dtype=float)
        X = np.asarray(chi, dtype=float)
        bb = np.asarray(b, dtype=float)
        if P.shape != (pr.n_q, pr.n_lambda) or X.shape != (pr.n_q, pr.n_muscles) or bb.shape != (pr.n_q,):
            raise InputError(f"shapes Phi_q_T {P.shape}, chi {X.shape}, b {bb.shape} do not match the optimizer's "
                             f"({pr.n_q}, {pr.n_lambda}), ({pr.n_q}, {pr.n_muscles}), ({pr.n_q},)",
                             item="StaticOptimizer.update", fix="build one optimizer per model")
        unchanged = condensation is not None and condensation is self._condensation   # so is Φqᵀ, by contract
        if not math.isfinite(float((0.0 if unchanged else P.sum()) + X.sum() + bb.sum())):
            raise InputError("frame matrices contain NaN or infinite values", item="StaticOptimizer.update",
                             fix="check the frame's kinematics and muscle states")
        nm = pr.n_muscles
        if pr.cost in ("force2", "stress3"):
            self._fhat = validated_fhat_ce(fhat_ce, nm)
        if pr.cost == "stress3":
            self._pcsa = validated_pcsa(pcsa, nm)
        custom = a_min is not None or a_max is not None
        if custom or self._custom_bounds or self._lo is None:  # None: back to the definition's bounds
            self._custom_bounds = custom
            self._lo, self._hi = validated_activation_bounds(pr.a_min if a_min is None else a_min,
                                                             pr.a_max if a_max is None else a_max, nm, pr.cost)
            self._lb[self._ia], self._ub[self._ia] = self._lo, self._hi
        self._P, self._X, self._bvec = P, X, bb

        if self._force_scale is None:
            self._force_scale = force_scale(X, bb)
        if self._cost_scale is None:
            self._cost_scale = cost_scale(pr.cost, self._fhat, self._pcsa)
        if condensation is None:
            changed = self._condense(P)
        elif not unchanged:
            self._P_condensed = None
            self._use_condensation(condensation)
            changed = True
        else:
            changed = False
        F = self._force_scale
        N = self._N
        A = self._A
        if changed:   # the columns of λ* and the ε bounds change with Φqᵀ only (F is the first frame's)
            self._P_B = P[:, self._B]
            NPB = N @ self._P_B
            A[:, :len(self._B)] = NPB
            A[:, self._ip] = NPB
            np.negative(NPB, out=A[:, self._in])
            if len(self._B):
                eps = pr.epsilon / F
                self._lb[:len(self._B)], self._ub[:len(self._B)] = -eps, eps
        A[:, self._ia] = (N @ X) * (-1.0 / F)
        self._b_eq = (N @ bb) * (1.0 / F)
        self._coefficients = cost_coefficients(pr.cost, self._fhat, self._pcsa)
        if pr.cost == "force2":
            self._H[self._diag_a] = (2.0 / self._cost_scale) * self._coefficients
        elif pr.cost == "stress3":
            self._c = self._coefficients / self._cost_scale

    def _condense(self, P) -> bool:
        """N and the free-λ map for this frame's Φqᵀ (False: the same Φqᵀ as the last frame, nothing changed);
        rebuilds the QPs when the number of condensed rows changes."""
        if self._N is not None and self._P_condensed is not None and np.array_equal(P, self._P_condensed):
            return False                               # same Φqᵀ as the last frame (a static posture)
        self._P_condensed = P.copy()
        if self._square is None:
            self._square = self.problem.n_q == self.problem.n_lambda and np.linalg.matrix_rank(P) == self.problem.n_q
        self._use_condensation(condensation(P, self._B, self._F, self._square))
        return True

    def _use_condensation(self, c: Condensation) -> None:
        """Take ``c`` as this frame's N and free-λ map; rebuilds the QPs when the number of condensed rows changes."""
        if self._n_c != c.N.shape[0]:  # first frame, or the rank changed: (re)build the QPs
            self._n_c = c.N.shape[0]
            self._A = np.zeros((self._n_c, self._n))
            self._qp, self._phase1 = (self._new_qp() if self._n else None), None
        self._condensation = c
        self._N, self._free_lambda = c.N, c.free_lambda

    def frame_problem(self) -> FrameProblem:
        """The frame last given to :meth:`update`, as a :class:`FrameProblem`."""
        pr = self.problem
        return FrameProblem(self._P, self._X, self._bvec, pr.cost, pr.bounded, pr.epsilon, self._lo, self._hi,
                            self._fhat, self._pcsa, pr.driver_names, self.settings.minmax_regularization)

    def solve_problem(self, problem: FrameProblem) -> FrameSolution:
        """update() with ``problem``'s numbers, then solve(); its cost, drivers, ε and η must be the optimizer's."""
        pr = self.problem
        if (problem.cost != pr.cost or problem.bounded != pr.bounded or not np.array_equal(problem.epsilon, pr.epsilon)
                or problem.minmax_regularization != self.settings.minmax_regularization):
            raise InputError("cost, bounded drivers, epsilon or minmax_regularization differ from the optimizer's",
                             item="solve_problem", fix="build a StaticOptimizer for this problem")
        self.update(problem.Phi_q_T, problem.chi, problem.b, fhat_ce=problem.fhat_ce, pcsa=problem.pcsa,
                    a_min=problem.a_min, a_max=problem.a_max)
        return self.solve()

    def reset(self) -> None:
        """Forget the previous frame (the next solve starts cold)."""
        if self._n_c is not None and self._n:
            self._qp, self._phase1 = self._new_qp(), None
        self._a_prev = None

    def solve(self) -> FrameSolution:
        """Solve the frame given to :meth:`update` (warm-started from the previous frame)."""
        self._iterations = 0
        if self._n == 0:  # no muscles, no bounded drivers: λ = pinv(Φqᵀ) b
            residual = float(np.max(np.abs(self._b_eq), initial=0.0))
            ok = residual <= 10.0 * self.settings.qp_tolerance
            return self._frame_solution(np.zeros(0), np.zeros(0), "optimal" if ok else "failed",
                                        "" if ok else "the equations of motion have no solution (b outside range Φqᵀ)",
                                        residual, 0)
        first = self._cost_qp(np.inf, np.inf)
        reserve = self._reserves(first.x)
        if len(self._B) and (not first.ok or reserve.max() > self._reserve_threshold()):
            return self._solve_with_least_reserve(first)
        if not first.ok:
            why = f"{self._proxsuite_failure()} on the cost QP"
            self._restart_cost_qp()
            return self._by_quadprog(self.frame_problem(), np.zeros(0), "optimal", why) or self._frame_solution(
                first.x, reserve, "failed", f"{why}; quadprog found no solution", first.residual, first.steps,
                multipliers=False)
        return self._frame_solution(first.x, reserve, "optimal", "", first.residual, first.steps)

    def _solve_with_least_reserve(self, first: _QPOutcome) -> FrameSolution:
        """Phases 1 and 2, after a cost QP that needed reserves or did not converge.

        Phase 1 finds the least reserve (:func:`~pipeline.optimization.least_reserve.least_reserve`,
        exact; ProxSuite's phase-1 QP if that fails). A frame that needs a reserve is reported
        at once in strict mode; otherwise phase 2 minimises the cost with the reserves capped at
        their least values (+10·qp_tolerance), by ProxSuite, else by quadprog on the frame with
        the least reserve applied to the drivers; a least-reserve point that is the only one is
        the answer itself. A cost QP that did not converge marks a degenerate frame on the edge of
        feasibility; one that converged with a reserve that phase 1 shows unnecessary had too
        small a w, which then grows.
        """
        degenerate = not first.ok
        failure = f"{self._proxsuite_failure()} on the cost QP; " if degenerate else ""
        least = self._least_reserve()
        if isinstance(least, str):
            return self._frame_solution(first.x, self._reserves(first.x), "failed",
                                        f"{failure}the least-reserve problem was not solved: {least}",
                                        first.residual, first.steps, multipliers=False)
        reserve = self._reserves(least.x)
        p, n = least.x[self._ip], least.x[self._in]
        if reserve.max() > self._reserve_threshold():
            status = "infeasible" if self.problem.mode == "strict" else "reserve"
            if status == "infeasible" or least.unique:
                return self._frame_solution(least.x, reserve, status, "", least.residual, 1, multipliers=False,
                                            solver=least.solver)
        else:
            status = "optimal"
            if not degenerate:  # feasible: w was too small here
                self._reserve_penalty = min(10.0 * self._reserve_penalty, RESERVE_PENALTY_CAP)
                self._g[self._ip] = self._g[self._in] = self._reserve_penalty
            if least.unique:
                return self._frame_solution(least.x, reserve, status, "", least.residual, 1, multipliers=False,
                                            solver=least.solver)
        slack = 10.0 * self.settings.qp_tolerance
        capped = self._cost_qp(np.maximum(p, 0.0) + slack, np.maximum(n, 0.0) + slack)
        if capped.ok:
            return self._frame_solution(capped.x, self._reserves(capped.x), status, "", capped.residual,
                                        capped.steps)
        why = f"{failure}{self._proxsuite_failure()} on the cost QP with capped reserves"
        self._restart_cost_qp()
        signed = self._force_scale * (p - n)
        pr = self.problem
        shifted = FrameProblem(self._P, self._X, self._bvec - self._P[:, self._B] @ signed, pr.cost, pr.bounded,
                               pr.epsilon + slack * self._force_scale, self._lo, self._hi, self._fhat, self._pcsa,
                               pr.driver_names, self.settings.minmax_regularization)
        return self._by_quadprog(shifted, signed, status, why, reserve) or self._frame_solution(
            least.x, reserve, "failed", f"{why}; quadprog found no solution at the least reserve either",
            least.residual, capped.steps, multipliers=False)

    def _least_reserve(self) -> LeastReserve | str:
        """Phase 1: the least reserve by BVLS, else by ProxSuite's phase-1 QP; a reason (str) if neither."""
        self._ub[self._ip] = self._ub[self._in] = np.inf
        exact = least_reserve(self._A, self._b_eq, self._lb, self._ub, len(self._B), self.problem.n_muscles)
        if not isinstance(exact, str):
            return exact
        qp = self._least_reserve_qp()
        if not qp.ok:
            return f"{exact}; ProxSuite's phase-1 QP: {self._phase1.results.info.status.name}"
        return LeastReserve(qp.x, False, qp.residual, int(self._phase1.results.info.iter), "proxsuite")

    def _by_quadprog(self, problem: FrameProblem, shift: np.ndarray, status: str, why: str,
                     reserve: np.ndarray | None = None) -> FrameSolution | None:
        """``problem`` (this frame, or it with the signed least reserve ``shift`` [λ units] applied to the
        drivers) solved by quadprog, as this frame's solution with ``status``; None if quadprog fails."""
        s = self.settings
        with warnings.catch_warnings():         # qpsolvers warns of quadprog's errors: a failure here, not a line
            warnings.simplefilter("ignore")
            try:
                sol = solve_with_qpsolvers(problem, "quadprog", sqp_tolerance=s.sqp_tolerance,
                                           sqp_max_iter=s.sqp_max_iter)
            except qpsolvers.QPError:
                return None
        if sol.status != "optimal":
            return None
        lam = sol.lam.copy()
        if len(shift):
            lam[self._B] += shift
        reserve = np.zeros(len(self._B)) if reserve is None else reserve
        self._a_prev = sol.a
        return FrameSolution(sol.a, lam, activation_cost(self.problem.cost, sol.a, self._coefficients), status,
                             self._iterations, reserve, self._infeasible_drivers(status, reserve),
                             sqp_iterations=sol.sqp_iterations, solver=sol.solver,
                             message=f"{why}; solved by quadprog")

    # -- internals ------------------------------------------------------------

    def _reserves(self, x) -> np.ndarray:
        """r = F (p + n) [λ units] per bounded driver, from the scaled QP variables x."""
        return self._force_scale * (x[self._ip] + x[self._in]) if len(self._B) else np.zeros(0)

    def _reserve_threshold(self) -> float:
        """Reserve [λ units] above which a driver counts as not held: tolerance × force scale."""
        return self.settings.reserve_tolerance * self._force_scale

    def _proxsuite_failure(self) -> str:
        return f"ProxSuite: {self._qp.results.info.status.name} after {self._iterations} iterations"

    def _restart_cost_qp(self) -> None:
        """Start the next frame's cost QP cold: the last ProxSuite result did not converge."""
        self._qp = self._new_qp()

    def _qp_solve(self, qp, H, g) -> tuple[bool, float]:
        """One ProxSuite solve (init on first use, then update + warm start); returns (converged, residual)."""
        if not any(q is qp for q in self._ready):
            qp.init(H, g, self._A, self._b_eq, self._C, self._l_in, self._u_in, self._lb, self._ub)
            self._ready = [q for q in self._ready if q is self._qp or q is self._phase1] + [qp]
        else:
            qp.update(H=H, g=g, A=self._A, b=self._b_eq, l_box=self._lb, u_box=self._ub)
        qp.solve()
        info = qp.results.info
        self._iterations += int(info.iter)
        return info.status == proxqp.QPSolverOutput.PROXQP_SOLVED, max(float(info.pri_res), float(info.dua_res))

    def _cost_qp(self, cap_p, cap_n) -> _QPOutcome:
        """The cost minimised with the scaled reserves p, n capped (stress3: by sequential QP)."""
        self._ub[self._ip], self._ub[self._in] = cap_p, cap_n
        qp = self._qp
        if self.problem.cost != "stress3":
            ok, residual = self._qp_solve(qp, self._H, self._g)
            return _QPOutcome(qp.results.x.copy(), residual, 1, ok)

        ia = self._ia
        a0 = self._a_prev if self._a_prev is not None else cold_start_activations(self._lo, self._hi)

        def model(h, g):
            self._H[self._diag_a] = h
            self._g[ia] = g
            ok, residual = self._qp_solve(qp, self._H, self._g)
            return (qp.results.x[ia].copy() if ok else None), residual

        newton = minimize_cubic(self._c, a0, model, self.settings.sqp_tolerance, self.settings.sqp_max_iter)
        ok = newton.a is not None and newton.mismatch <= self.settings.sqp_tolerance
        return _QPOutcome(qp.results.x.copy(), max(newton.model_solution, newton.mismatch), newton.steps, ok)

    def _least_reserve_qp(self) -> _QPOutcome:
        """Phase 1 by ProxSuite: min ½‖p‖² + ½‖n‖² under the same constraints, reserves uncapped."""
        if self._phase1 is None:
            self._phase1 = self._new_qp()
        self._ub[self._ip] = self._ub[self._in] = np.inf
        ok, residual = self._qp_solve(self._phase1, self._H1, self._g1)
        return _QPOutcome(self._phase1.results.x.copy(), residual, 1, ok)

    def _infeasible_drivers(self, status: str, reserve: np.ndarray) -> tuple[str, ...]:
        """The names of the drivers whose reserve is above tolerance, on a frame that needed one."""
        if status not in ("infeasible", "reserve"):
            return ()
        threshold = self._reserve_threshold()
        return tuple(n for n, r in zip(self.problem.driver_names, reserve, strict=True) if r > threshold)

    def _frame_solution(self, x, reserve, status, message, residual, steps, multipliers: bool = True,
                        solver: str = "proxsuite") -> FrameSolution:
        """The FrameSolution, original units, of the scaled QP variables x (λ_F recovered by condensation).

        ``multipliers``: x is the converged ProxSuite cost QP's solution, whose multipliers it carries
        (False for a least-reserve point, or after a failure: none).
        """
        pr = self.problem
        F, J = self._force_scale, self._cost_scale
        B, nb = self._B, len(self._B)
        a = np.minimum(np.maximum(x[self._ia], self._lo), self._hi)  # box violations at solver precision
        lam = np.empty(pr.n_lambda)
        lam_B = F * (x[:nb] + x[self._ip] - x[self._in])
        lam[B] = lam_B
        lam[self._F] = self._free_lambda(self._bvec + self._X @ a - self._P_B @ lam_B)
        mult = None
        if multipliers:
            n_in = self._C.shape[0]
            if self._n:
                res = self._qp.results
                y, z = res.y, res.z
            else:
                y, z = np.zeros(self._n_c), np.zeros(0)
            zbox = z[n_in:]
            mult = Multipliers((J / F) * (self._N.T @ y), (J / F) * zbox[:nb], J * zbox[self._ia],
                               (J * z[:n_in]) if self._minmax else None)
        if status != "failed":
            self._a_prev = a
        cost = activation_cost(pr.cost, a, self._coefficients)
        return FrameSolution(a, lam, cost, status, self._iterations, reserve, self._infeasible_drivers(status, reserve),
                             residual, mult, steps, solver, message)
