"""Static optimisation with Thelen2003's elastic tendons: each frame's QP and its fibers' equilibrium, iterated to
a fixed point (MODEL.md §5 with :mod:`muscles.elastic_tendon`).

With a rigid tendon the fiber length follows from the path alone, so the generalised force per unit activation χ
(thesis Eq. 3.36) and the passive force g_PE (Eq. 3.35) are known before the QP. With an elastic tendon the fiber
length L is where the tendon balances the fiber (Eq. (1) of :mod:`muscles.elastic_tendon`), and that depends on the
activation the QP is to find. Each frame therefore alternates two exact solves:

1. at the activations a_k, the fibers' equilibrium L_k (:func:`fiber_state`), vectorised over the muscles;
2. at L_k, the frame's QP with χ = −∂Lp/∂qᵀ·diag(F0 f_L(L_k) f_V(v_k, a_k) cos α_k) and
   g_PE = −∂Lp/∂qᵀ·F0 f_PE(L_k) cos α_k (one convex QP, warm-started): a_{k+1};

until ``max |a_{k+1} − a_k| <=`` :data:`ACTIVATION_TOLERANCE`. The fixed point's fibers are then put in equilibrium
at the activations reported, so each tendon carries exactly the fiber force along it (residual at the root
finder's resolution) and the joint moments are those of the QP at fibers within the tolerance of L_k.
A frame that has not settled after :data:`TENDON_ITERATIONS` is a solver failure (status "failed"), never a result.

The fiber velocity v of f_V: at the first frame OpenSim's initial equilibrium (``equilibrateMuscles``: the MTU rate
shared by the fiber and tendon stiffnesses, :func:`muscles.elastic_tendon.initial_equilibrium`), the state a
forward run with elastic tendons starts from; at later frames the change of the equilibrium fiber length since the
previous frame, ``v = (L − L_prev)/Δt`` with L solved implicitly (:func:`muscles.elastic_tendon.stepped_equilibrium`).
That is the fiber equation of the forward model, ``dL/dt = v(L, l_MT, a)``, stepped by backward Euler from frame to
frame, so the forward run those activations drive has, to O(Δt), these fiber lengths. The rigid-tendon share of
the path velocity (``L̇p cos α``, what OpenSim's StaticOptimization uses) is not that: a compliant tendon takes
much of the path's lengthening.

OpenSim's StaticOptimization keeps the rigid tendon whatever the muscle model: ``StaticOptimizationTarget::
prepareToOptimize`` takes each muscle's force per unit activation from ``Muscle::
calcInextensibleTendonActiveFiberForce(s, 1.0)`` ("based on a rigid tendon assumption and neglecting passive fiber
force. This provides a linear relationship between activation and force", Muscle.h), and
``StaticOptimization::record`` has its ``equilibrateMuscles`` call commented out. ``semantics = "opensim"``
reproduces that; elastic tendons here use the thesis's semantics (passive force included, along the tendon).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from muscles import elastic_tendon
from muscles.thelen2003 import Thelen2003Arrays, force_velocity, minimum_fiber_length
from pipeline.optimization.proxsuite_solver import StaticOptimizer
from pipeline.optimization.solution import FrameSolution

ACTIVATION_TOLERANCE = 1e-9
"""The fixed point is reached when no activation changes by more than this between two QPs [-] (about F0·1e-9 N
of tendon force: 1e-6 N on a 1000 N muscle)."""

ANDERSON_DEPTH = 3
"""The differences of past iterates the Anderson acceleration of :func:`solve_frame` fits (0: plain iteration)."""

TENDON_ITERATIONS = 100
"""The most QP ↔ equilibrium iterations a frame may take before it is a solver failure."""


@dataclass(frozen=True)
class FrameFibers:
    """One frame's fibers in equilibrium with their tendons, arrays (n_muscles,).

    Attributes:
        length: fiber length L [m]; velocity: dL/dt [m/s], positive lengthening;
        fhat_ce: F0 f_L f_V [N], the active fiber force per unit activation, along the fiber;
        f_pe: F0 f_PE [N], the passive fiber force; pennation: α [rad]; at_minimum: held at L_min.
    """

    length: np.ndarray
    velocity: np.ndarray
    fhat_ce: np.ndarray
    f_pe: np.ndarray
    pennation: np.ndarray
    at_minimum: np.ndarray


@dataclass(frozen=True)
class ElasticTendonFrames:
    """The frames' musculotendon kinematics, from which :meth:`fibers` puts the fibers in equilibrium.

    Attributes:
        thelen: the muscle set's :class:`muscles.thelen2003.Thelen2003Arrays`.
        time: (n_frames,) [s]; mtu_length, mtu_rate: (n_frames, n_muscles) [m, m/s] path lengths and rates;
        gradient: (n_frames, n_muscles, n_q) ∂Lp/∂q.
    """

    thelen: Thelen2003Arrays
    time: np.ndarray
    mtu_length: np.ndarray
    mtu_rate: np.ndarray
    gradient: np.ndarray

    def fibers(self, frame: int, activation: np.ndarray, previous: np.ndarray | None,
               guess: np.ndarray | None = None) -> FrameFibers:
        """The fibers at ``frame`` in equilibrium with their tendons at ``activation`` [-] (clamped to
        [minimum_activation, 1]): the first frame's (``previous`` None) OpenSim's initial equilibrium, a later
        frame's a backward-Euler step from the ``previous`` frame's fiber lengths [m] (module docstring).

        ``guess``: fiber lengths [m] near the root (the previous iterate's, or the previous frame's), from which a
        later frame's root is first sought by Newton's method (:func:`_newton_fibers`); where that does not
        converge inside the bracket, the bracketing root finder of :func:`muscles.elastic_tendon.stepped_equilibrium`
        decides."""
        th = self.thelen
        a = np.clip(activation, th.minimum_activation, 1.0)
        ml = self.mtu_length[frame]
        if previous is None:
            eq = elastic_tendon.initial_equilibrium(th, ml, self.mtu_rate[frame], a, check=False)
            L, at_minimum = eq.fiber_length, eq.at_minimum
            v = elastic_tendon.fiber_velocity(th, L, ml, a, check=False)
        else:
            step = float(self.time[frame] - self.time[frame - 1])
            L = None if guess is None else _newton_fibers(th, ml, previous, step, a, guess)
            if L is None:
                eq = elastic_tendon.stepped_equilibrium(th, ml, previous, step, a, check=False)
                L, at_minimum = eq.fiber_length, eq.at_minimum
            else:
                at_minimum = np.zeros(L.shape, dtype=bool)
            v = (L - previous) / step
        return FrameFibers(L, v, th.active_force(L, v, a), th.passive_force(L), th.pennation_angle(L), at_minimum)

    def directions(self, frame: int, fibers: FrameFibers) -> np.ndarray:
        """(n_muscles, n_q): −∂Lp/∂q·cos α, the generalised force per newton of fiber force."""
        return -self.gradient[frame] * np.cos(fibers.pennation)[:, None]


NEWTON_STEPS = 8
"""The most Newton steps :func:`_newton_fibers` takes before it leaves the root to the bracketing finder."""


def _stepped_residual(th: Thelen2003Arrays, L, ml, previous, step: float, a):
    """The equilibrium residual [N] of :func:`muscles.elastic_tendon.stepped_equilibrium` at fiber lengths L [m]."""
    fv = force_velocity((L - previous) / (step * th.Ldot0), a, th.Af, th.Flen, th.fv_linear_extrap_threshold)
    return elastic_tendon.equilibrium_residual(th, L, ml, a, fv, check=False)


def _newton_fibers(th: Thelen2003Arrays, ml, previous, step: float, a, guess) -> np.ndarray | None:
    """The root [m] of the stepped equilibrium by Newton's method from ``guess`` [m] (the slope by a central
    difference of 1e-7·L0), once every step is within 4 ulp of L and every root lies strictly between the
    minimum fiber length and the slack-tendon one (the bracket of the bracketing finder, where the root is
    unique near a stable equilibrium); None when that is not reached in :data:`NEWTON_STEPS` steps."""
    low = minimum_fiber_length(th.L0, th.pennation, th.maximum_pennation_angle)
    high = th.fiber_length(ml)
    h = 1e-7 * th.L0
    L = np.asarray(guess, dtype=float)
    with np.errstate(all="ignore"):
        for _ in range(NEWTON_STEPS):
            slope = (_stepped_residual(th, L + h, ml, previous, step, a)
                     - _stepped_residual(th, L - h, ml, previous, step, a)) / (2.0 * h)
            change = _stepped_residual(th, L, ml, previous, step, a) / slope
            L = L - change
            if not np.all(np.isfinite(L) & (L > low) & (L < high)):
                return None
            if np.all(np.abs(change) <= 4.0 * np.finfo(float).eps * L):
                return L
    return None


@dataclass(frozen=True)
class ElasticFrameSolution:
    """A frame solved with elastic tendons: the last QP's solution, the fibers in equilibrium at its activations,
    the QP ↔ equilibrium iterations taken, the QP iterations summed over them, and the last activation change [-]
    (above :data:`ACTIVATION_TOLERANCE` when the frame did not settle: ``solution.status`` is then "failed")."""

    solution: FrameSolution
    fibers: FrameFibers
    iterations: int
    qp_iterations: int
    change: float


def solve_frame(opt: StaticOptimizer, load, frames: ElasticTendonFrames, frame: int, start: np.ndarray,
                previous: np.ndarray | None, bounds: tuple[np.ndarray, np.ndarray]) -> ElasticFrameSolution:
    """Iterate ``frame``'s QP and its fibers' equilibrium to a fixed point (module docstring), from the activations
    ``start`` [-]; ``previous``: the previous frame's fiber lengths [m] (None at the first frame); ``bounds``: the
    frame's activation bounds (lower, upper) [-], within which the iterates are kept.

    The iterates are Anderson-accelerated (type II, the last :data:`ANDERSON_DEPTH` differences; Walker & Ni 2011,
    SIAM J Numer Anal 49:1715): with G the map a → QP(L(a)) and r = G(a) − a, the next iterate is
    ``G(a_k) − ΔG γ``, γ the least-squares fit ``ΔR γ ≈ r_k``, clipped to ``bounds``; where max |r| grew, the
    history is dropped and the next iterate is G(a_k) (the plain step). The stopping test and the
    answer are those of the plain iteration: ``max |G(a_k) − a_k| <= tolerance``, and G(a_k) is reported.

    ``load(chi, g_pe, fhat_ce)`` loads the QP's frame numbers into ``opt`` (χ (n_q, n_m) [N], g_PE (n_q,), F̂_CE
    (n_m,) [N]; the caller adds its Φqᵀ, bounds and the rest of b). A QP that fails, or in strict mode is
    infeasible at an iterate's fibers, ends the iteration as a solver failure ("failed"): an iterate's infeasibility
    does not show that the fixed point is infeasible."""
    a, total, change = np.asarray(start, dtype=float), 0, np.inf
    residuals, images, guess = [], [], previous
    for k in range(1, TENDON_ITERATIONS + 1):
        fibers = frames.fibers(frame, a, previous, guess)
        guess = None if np.any(fibers.at_minimum) else fibers.length
        D = frames.directions(frame, fibers)
        load(D.T * fibers.fhat_ce[None, :], D.T @ fibers.f_pe, fibers.fhat_ce)
        sol = opt.solve()
        total += sol.iterations
        if sol.status == "failed":
            return ElasticFrameSolution(sol, fibers, k, total, change)
        if sol.status == "infeasible":
            return ElasticFrameSolution(_failed(sol, f"the muscles could not hold {', '.join(sol.infeasible_drivers)} "
                                                f"at the fibers' equilibrium of iteration {k}; whether they can at the "
                                                "fixed point is not decided (reserves = true gives the least reserve)"),
                                        fibers, k, total, change)
        change = float(np.max(np.abs(sol.a - a), initial=0.0))
        if change <= ACTIVATION_TOLERANCE:
            return ElasticFrameSolution(sol, frames.fibers(frame, sol.a, previous, guess), k, total, change)
        if residuals and change > np.max(np.abs(residuals[-1])):     # no progress: restart from the plain step
            residuals, images = [], []
        kept = max(len(residuals) - ANDERSON_DEPTH, 0)
        residuals, images = [*residuals[kept:], sol.a - a], [*images[kept:], sol.a]
        a = _anderson_step(residuals, images, bounds)
    return ElasticFrameSolution(_failed(sol, f"the activations and the fibers' equilibrium did not settle in "
                                             f"{TENDON_ITERATIONS} iterations (last change {change:.3g}, tolerance "
                                             f"{ACTIVATION_TOLERANCE:g})"), fibers, TENDON_ITERATIONS, total, change)


def _anderson_step(residuals: list[np.ndarray], images: list[np.ndarray], bounds) -> np.ndarray:
    """The next iterate [-] from the last residuals G(a) − a and images G(a) (oldest first; see
    :func:`solve_frame`), clipped to ``bounds``; G of the last iterate while there is one only."""
    if len(residuals) < 2:
        return images[-1]
    dR = np.diff(np.stack(residuals, axis=1), axis=1)
    dG = np.diff(np.stack(images, axis=1), axis=1)
    gamma = np.linalg.lstsq(dR, residuals[-1], rcond=None)[0]
    return np.clip(images[-1] - dG @ gamma, *bounds)


def _failed(sol: FrameSolution, why: str) -> FrameSolution:
    """``sol`` as a solver failure ("failed", never a result) of the elastic-tendon iteration, saying ``why``."""
    return replace(sol, status="failed", message=f"elastic tendons: {why}")
