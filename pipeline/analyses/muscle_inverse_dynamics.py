"""Inverse dynamics with muscles: activations and multipliers together, frame by frame
(thesis §3.4–3.5, Eq. 3.43–3.56; MODEL.md §5).

For each frame of a prescribed motion, with the muscles' generalised contractile
directions χ and passive forces g_PE (:mod:`pipeline.musculoskeletal.fibers`):

    minimise cost(a)   s.t.   Φqᵀ λ − χ a = g_ext + g_PE − M q̈,
                              a_min ≤ a ≤ a_max,  |λ*| ≤ ε on the bounded drivers

(:class:`pipeline.optimization.proxsuite_solver.StaticOptimizer`, one ProxSuite QP built
once and warm-started). Fatigue in the loop: after each frame, the target load
``TL = a·RC`` of every muscle holds over the interval to the next frame and the
compartments advance exactly (:func:`muscles.fatigue.advance`); the next frame's χ
uses the new RC (Eq. 2.13). A frame the muscles cannot satisfy ends the run
(``failure``), naming its time and the joints they could not hold, unless
reserves are switched on (``mode = "reserves"``). A frame the solvers fail on
(status "failed", :attr:`MuscleIDResult.solver_failed`) ends it too: that is not a result.

What does not depend on the previous frame is computed for all frames at once before the loop:
path kinematics, fiber states, g_PE and b, Φqᵀ, the condensation of the free multipliers (one
stacked LU, :func:`pipeline.optimization.condensation.frame_condensations`, when Φqᵀ is square
and regular) and, without fatigue, χ. The loop then holds the QP (warm-started) and, with
fatigue, RC, χ and the exact fatigue step (over :func:`fatigue_steps`).

Activation dynamics (:mod:`pipeline.musculoskeletal.activation_dynamics`, of the paths' muscle set, with
``options.tau_rise`` and ``options.tau_fall`` for a thesis set): with ``options.rate_bounds`` (Modified
Static Optimization, thesis §5.2, Eq. 5.1) each frame's activations are bounded by what excitations in
[0, 1] can reach from the previous frame's solution over the frame step (the exact solution of Eq. 2.1, or
of Thelen2003's model, at u = 0 and u = 1), intersected with the muscles' own bounds [a_min, a_max]; the
first frame is bounded from ``options.initial_activation`` one frame step before it, or only by
[a_min, a_max] without one. The bounds stay boxes: the QP stays convex. After the loop the excitations
that carry each frame's activations to the next are computed at once
(inverse activation dynamics: :attr:`MuscleIDResult.excitation`).

Elastic tendons (``options.tendon = "elastic"``, a ``thelen2003`` set, the thesis's semantics, no fatigue): the
fibers of each frame are in equilibrium with their tendons at the frame's activations, so χ and g_PE depend on the
activations; each frame iterates its QP and the fibers' equilibrium to a fixed point
(:mod:`pipeline.analyses.elastic_tendon_frames`), and the result carries OpenSim's MuscleAnalysis quantities
(:attr:`MuscleIDResult.tendons`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from muscles import elastic_tendon
from muscles import fatigue as fat
from muscles.hill import muscle_arrays
from pipeline import progress
from pipeline.analyses.elastic_tendon_frames import ElasticTendonFrames, solve_frame
from pipeline.blas_threads import with_limited_blas_threads
from pipeline.errors import InputError
from pipeline.multibody.constraints import ConstraintSet
from pipeline.multibody.kinematics import KinematicsResult
from pipeline.multibody.loads import Loads
from pipeline.musculoskeletal.activation_dynamics import ActivationDynamics, muscle_set_dynamics
from pipeline.musculoskeletal.fibers import (
    TENDONS,
    FiberState,
    contractile_directions,
    fiber_state,
    no_fibers,
    passive_generalized_force,
)
from pipeline.musculoskeletal.paths import MusclePaths, PathKinematics
from pipeline.optimization.condensation import Condensation, frame_condensations
from pipeline.optimization.frame_problem import FrameProblem, free_indices
from pipeline.optimization.proxsuite_solver import ProblemDefinition, StaticOptimizer
from pipeline.optimization.solution import FrameSolution


@dataclass(frozen=True)
class MuscleIDOptions:
    """Options of the per-frame solve.

    Attributes:
        cost: "activation2" (Σa²), "force2" (ΣF_CE²), "stress3" (Σσ³) or "minmax".
        epsilon: bound on the bounded drivers [N·m], |λ*| ≤ ε.
        bounded: joints whose angle drivers are bounded (the muscles must hold them).
        physiological: False sets F̂_CE = F0 and F_PE = 0 (§4.4).
        semantics: "thesis" or "opensim" (OpenSim's static optimisation: active force at full
            activation along the tendon, no passive force; :mod:`pipeline.musculoskeletal.fibers`).
        mode: "strict" (an infeasible frame ends the run) or "reserves".
        fatigue: fatigue in the loop (muscles without fiber types stay fresh).
        ceiling: recruitment ceiling of the fiber types, "share" or "capacity".
        rest_recovery: Looft et al.'s r (3CC-r), multiplying R at rest.
        rate_bounds: bound each frame's activations by what the activation dynamics reach from the previous
            frame's in the frame step with 0 ≤ u ≤ 1 (Modified Static Optimization); off by default.
        tau_rise, tau_fall: the activation and deactivation time constants [s] of Eq. 2.1 for every muscle of a
            thesis muscle set (None: :data:`pipeline.musculoskeletal.activation_dynamics.DEFAULT_TAU_RISE`,
            ``DEFAULT_TAU_FALL``); must be None for a thelen2003 set, whose muscles have their own
            (:func:`pipeline.musculoskeletal.activation_dynamics.muscle_set_dynamics`).
        initial_activation: with ``rate_bounds``, the activation [-] of every muscle one frame step before the
            first frame, which bounds the first frame as a previous frame would; None: the first frame is free
            (within [a_min, a_max]).
        record_problems: keep every frame's QP and its solution in the result (``problems``,
            ``solutions``), to check or re-solve them (tests, benchmarks); off by default.
        tendon: one of :data:`pipeline.musculoskeletal.fibers.TENDONS`: "rigid" (default), or "elastic"
            (Thelen2003's elastic tendons: a ``thelen2003`` muscle set, ``semantics`` "thesis", ``physiological``,
            no ``fatigue``; :mod:`pipeline.analyses.elastic_tendon_frames`).
    """

    cost: str = "activation2"
    epsilon: float = 1e-3
    bounded: tuple[str, ...] = ()
    physiological: bool = True
    semantics: str = "thesis"
    mode: str = "strict"
    fatigue: bool = False
    ceiling: str = "share"
    rest_recovery: float = 1.0
    rate_bounds: bool = False
    tau_rise: float | None = None
    tau_fall: float | None = None
    initial_activation: float | None = None
    record_problems: bool = False
    tendon: str = "rigid"


class FrameFailure(NamedTuple):
    """The first frame the muscles could not satisfy: its time [s], the bounded joints they could
    not hold, and why."""

    time: float
    joints: tuple[str, ...]
    message: str


@dataclass(frozen=True)
class MuscleIDResult:
    """Per frame (first ``n_solved`` of ``time``): activations, multipliers, muscle states.

    Attributes:
        time (n,) [s]; n_solved: frames solved (< n when a frame was infeasible).
        activation, rc, MA, MR, MF: (n, n_m) [-] (NaN after a failure).
        fibers: :class:`FiberState` over all frames (lengths, velocities, F̂_CE, F_PE).
        lam: (n, n_rows) multipliers; reserve: (n, n_bounded) effort beyond ε [N·m].
        status: per frame "optimal" | "reserve" | "infeasible" | "failed" | "" (not solved).
        failure: None, or the :class:`FrameFailure` (time [s], joints, message) of the frame the run stopped
            at: one the muscles cannot hold ("infeasible") or one the solvers failed on ("failed":
            :attr:`solver_failed`).
        iterations: QP iterations per frame.
        a_lower, a_upper: (n, n_m) [-] the activation bounds each frame was solved with ([a_min, a_max], narrowed
            by activation dynamics with ``options.rate_bounds``; NaN where not solved).
        excitation: (n, n_m) [-] the excitation held from each solved frame to the next that carries its
            activation there (inverse activation dynamics; the last solved frame repeats the one before), NaN
            where not solved; None without muscles.
        problems, solutions: with ``options.record_problems``, the
            :class:`pipeline.optimization.static_optimization.FrameProblem` of every frame the loop
            solved (an infeasible last one included) and its ``FrameSolution``; empty otherwise.
        tendons: with elastic tendons, the :class:`muscles.elastic_tendon.MuscleAnalysis` quantities of the solved
            frames (fiber and tendon lengths, tendon strain, velocities, active and passive fiber forces, tendon
            force); None with rigid tendons.
        tendon_iterations: with elastic tendons, (n,) the QP ↔ equilibrium iterations of each frame (0 where not
            solved; ``iterations`` sums the QP iterations over them); None with rigid tendons.
    """

    time: np.ndarray
    n_solved: int
    activation: np.ndarray
    rc: np.ndarray
    MA: np.ndarray
    MR: np.ndarray
    MF: np.ndarray
    fibers: FiberState
    lam: np.ndarray
    reserve: np.ndarray
    status: list
    failure: FrameFailure | None
    iterations: np.ndarray
    bounded: tuple[str, ...]
    a_lower: np.ndarray
    a_upper: np.ndarray
    excitation: np.ndarray | None = None
    problems: tuple[FrameProblem, ...] = ()
    solutions: tuple[FrameSolution, ...] = ()
    tendons: elastic_tendon.MuscleAnalysis | None = None
    tendon_iterations: np.ndarray | None = None

    @property
    def solver_failed(self) -> bool:
        """The run stopped at a frame the solvers failed on (not one the muscles cannot hold)."""
        return self.failure is not None and self.status[self.n_solved] == "failed"

    @property
    def f_ce(self) -> np.ndarray:
        """Contractile force F_CE = a·RC·F̂_CE [N] (Eq. 2.13)."""
        return self.activation * self.rc * self.fibers.fhat_ce

    @property
    def force(self) -> np.ndarray:
        """Total fiber force F_PE + F_CE [N] (Eq. 2.4)."""
        return self.fibers.f_pe + self.f_ce


@with_limited_blas_threads
def muscle_inverse_dynamics(cs: ConstraintSet, kin: KinematicsResult, loads: Loads, paths: MusclePaths | None,
                            options: MuscleIDOptions, path_kinematics: PathKinematics | None = None) -> MuscleIDResult:
    """Solve every frame of ``kin`` (a :class:`pipeline.multibody.kinematics.KinematicsResult`).

    Args:
        cs: the constraint set (joints and drivers); kin: its kinematics;
        loads: :class:`pipeline.multibody.loads.Loads`; paths: a bound
        :class:`pipeline.musculoskeletal.paths.MusclePaths` (or None for no muscles; the
        muscles' parameters are its muscle set's); options: :class:`MuscleIDOptions`;
        path_kinematics: ``paths.kinematics(kin.q, kin.qd)`` if the caller has it already.
    """
    model = cs.model
    n_f = len(kin.time)
    params = paths.muscle_set.parameters if paths is not None else []
    n_m = len(params)
    arrays = muscle_arrays(params)
    elastic = None
    if n_m:
        pk = path_kinematics or paths.kinematics(kin.q, kin.qd)
        elastic = _elastic_tendon_frames(options, paths, kin.time, pk)
    if n_m and elastic is None:
        fibers = fiber_state(pk.length, pk.rate, pk.gradient, arrays, options.physiological,
                             thelen=paths.muscle_set.thelen2003_arrays(), semantics=options.semantics,
                             millard=paths.muscle_set.millard2012_arrays())
        g_pe = passive_generalized_force(fibers)
    else:
        fibers = no_fibers(n_f, model.n_q)
        g_pe = 0.0
    b = loads.generalized_forces(model, kin.q) + g_pe - kin.qdd @ model.mass_matrix()
    Phi_q_T = np.swapaxes(cs.jacobian(kin.q, kin.values), 1, 2)
    bounded_rows = [cs.block(f"{j}.driver").slice.start for j in options.bounded]
    problem = ProblemDefinition(model.n_q, cs.n_rows, n_m, cost=options.cost, bounded=tuple(bounded_rows),
                                driver_names=tuple(options.bounded), epsilon=options.epsilon, mode=options.mode,
                                a_min=arrays.a_min if n_m else 0.0, a_max=arrays.a_max if n_m else 1.0)
    opt = StaticOptimizer(problem)
    condensations = _stacked_condensations(Phi_q_T, problem) or [None] * n_f
    fib = fat.fiber_arrays(params) if n_m else None
    state = fat.fresh_state(fib) if n_m else None
    fatigable = options.fatigue and n_m and bool(np.any(fib.fatigable))
    fresh = np.ones(n_m)
    if elastic is not None:     # χ and g_PE follow the fibers' equilibrium, frame by frame
        fiber_frames = {name: np.full((n_f, n_m), np.nan) for name in ("length", "velocity", "fhat_ce", "f_pe",
                                                                        "pennation")}
        tendon_iterations = np.zeros(n_f, dtype=int)
    elif not fatigable:   # RC = 1 throughout: χ and F̂_CE of every frame at once (Eq. 3.36)
        chi_frames = np.swapaxes(fibers.direction, 1, 2) * fibers.fhat_ce[:, None, :]
    steps = fatigue_steps(kin.time) if fatigable else None
    dynamics = muscle_set_dynamics(paths.muscle_set, options.tau_rise, options.tau_fall) if n_m else None
    rate_bounded = options.rate_bounds and n_m > 0
    a_min = np.broadcast_to(problem.a_min, (n_m,))
    a_max = np.broadcast_to(problem.a_max, (n_m,))
    frame_steps = np.diff(kin.time)
    lo, hi = a_min, a_max
    if rate_bounded and options.initial_activation is not None and n_f > 1:
        lo, hi = _rate_bounds(dynamics, np.full(n_m, float(options.initial_activation)), frame_steps[0], a_min, a_max)

    nan = np.full((n_f, n_m), np.nan)
    act, rc_all, a_lower, a_upper = nan.copy(), nan.copy(), nan.copy(), nan.copy()
    n_types = fib.n_types if n_m else 1
    compartments = np.full((3, n_f, n_m, n_types), np.nan)   # MA, MR, MF per fiber type
    lam = np.full((n_f, cs.n_rows), np.nan)
    reserve = np.full((n_f, len(bounded_rows)), np.nan)
    iterations = np.zeros(n_f, dtype=int)
    status = [""] * n_f
    failure = None
    n_solved = 0
    problems, solutions = [], []
    rc = fresh
    a_prev, L_prev = np.clip(a_min, lo, hi), None
    with progress.progress(n_f, "static optimisation") as bar:
        for f in range(n_f):
            if elastic is not None:
                def load(chi, g, fhat, f=f, lo=lo, hi=hi):
                    opt.update(Phi_q_T[f], chi, b[f] + g, fhat_ce=fhat, pcsa=arrays.pcsa,
                               a_min=lo if rate_bounded else None, a_max=hi if rate_bounded else None,
                               condensation=condensations[f])
                frame = solve_frame(opt, load, elastic, f, np.clip(a_prev, lo, hi), L_prev, (lo, hi))
                sol, tendon_iterations[f] = frame.solution, frame.iterations
                sol = replace(sol, iterations=frame.qp_iterations)
            else:
                if fatigable:
                    rc = fat.residual_capacity(state, check=False)
                    chi = contractile_directions(fibers, f, rc)
                else:
                    chi = chi_frames[f]
                opt.update(Phi_q_T[f], chi, b[f], fhat_ce=fibers.fhat_ce[f] * rc, pcsa=arrays.pcsa,
                           a_min=lo if rate_bounded else None, a_max=hi if rate_bounded else None,
                           condensation=condensations[f])
                sol = opt.solve()
            if options.record_problems:
                problems.append(opt.frame_problem())
                solutions.append(sol)
            status[f] = sol.status
            iterations[f] = sol.iterations
            if sol.status in ("infeasible", "failed"):
                joints = tuple(sol.infeasible_drivers)
                why = sol.message if sol.status == "failed" else (
                    "the muscles cannot hold " + ", ".join(joints) + f" within ε = {options.epsilon:g} N·m"
                    + (" with the activations activation dynamics reach from the previous frame's"
                       if rate_bounded and (f > 0 or options.initial_activation is not None) else ""))
                failure = FrameFailure(float(kin.time[f]), joints, why)
                break
            act[f], lam[f], reserve[f], rc_all[f] = sol.a, sol.lam, sol.reserve, rc
            a_lower[f], a_upper[f] = lo, hi
            if elastic is not None:
                for name, values in fiber_frames.items():
                    values[f] = getattr(frame.fibers, name)
                a_prev, L_prev = sol.a, frame.fibers.length
            if n_m:
                compartments[0, f], compartments[1, f], compartments[2, f] = state.MA, state.MR, state.MF
            n_solved = f + 1
            if fatigable and f + 1 < n_f:
                state = fat.advance(state, sol.a * rc, steps[f], fib, ceiling=options.ceiling,
                                    rest_recovery=options.rest_recovery, check=False)
            if rate_bounded and f + 1 < n_f:
                lo, hi = _rate_bounds(dynamics, sol.a, frame_steps[f], a_min, a_max)
            bar.update(1)
    MA, MR, MF = compartments.sum(axis=-1)      # NaN stays NaN after a failure
    tendons = None
    if elastic is not None:
        fibers = _elastic_fiber_state(fiber_frames, pk)
        tendons = elastic_tendon.muscle_analysis(elastic.thelen, fibers.length[:n_solved], pk.length[:n_solved],
                                                 pk.rate[:n_solved], np.clip(act[:n_solved], a_min, a_max))
    excitation = None
    if dynamics is not None:
        excitation = nan.copy()
        excitation[:n_solved] = dynamics.excitations(kin.time[:n_solved], np.clip(act[:n_solved], a_min, a_max))
    return MuscleIDResult(kin.time, n_solved, act, rc_all, MA, MR, MF, fibers, lam, reserve, status,
                          failure, iterations, tuple(options.bounded), a_lower, a_upper, excitation,
                          tuple(problems), tuple(solutions), tendons,
                          tendon_iterations if elastic is not None else None)


def _elastic_tendon_frames(options: MuscleIDOptions, paths: MusclePaths, time: np.ndarray,
                           pk: PathKinematics) -> ElasticTendonFrames | None:
    """The frames' musculotendon kinematics for elastic tendons (None with rigid ones); refuses what elastic tendons
    do not support, naming ``tendon``."""
    if options.tendon not in TENDONS:
        raise InputError(f"tendon {options.tendon!r} is not one of {TENDONS}", item="tendon")
    if options.tendon == "rigid":
        return None
    if paths.muscle_set.model != "thelen2003":
        raise InputError(f"elastic tendons are Thelen2003's: the muscle set's model is {paths.muscle_set.model!r}",
                         item="tendon", fix='use a "thelen2003" muscle set')
    if options.fatigue or not options.physiological or options.semantics != "thesis":
        raise InputError("elastic tendons are solved with the thesis's semantics, the muscles' physiology and no "
                         "fatigue", item="tendon", fix='set semantics = "thesis" and physiological = true without '
                                                       'fatigue, or tendon = "rigid"')
    return ElasticTendonFrames(paths.muscle_set.thelen2003_arrays(), np.asarray(time, dtype=float), pk.length,
                               pk.rate, pk.gradient)


def _elastic_fiber_state(frames: dict[str, np.ndarray], pk: PathKinematics) -> FiberState:
    """The :class:`FiberState` of fibers in equilibrium with elastic tendons (``frames``: name → (n_frames,
    n_muscles), NaN where not solved): directions −∂Lp/∂q·cos α, transmission cos α."""
    cos = np.cos(frames["pennation"])
    return FiberState(frames["length"], frames["velocity"], frames["fhat_ce"], frames["f_pe"],
                      -pk.gradient * cos[..., None], pk.length, frames["pennation"], cos)


def _rate_bounds(dynamics: ActivationDynamics, a_prev: np.ndarray, dt: float, a_min: np.ndarray,
                 a_max: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """This frame's activation bounds [-]: what ``dynamics`` reach ``dt`` [s] after ``a_prev`` with 0 ≤ u ≤ 1,
    intersected with [a_min, a_max] (the solver's activations may lie a rounding error outside their bounds:
    ``a_prev`` is clipped to [a_min, a_max] first, which keeps the intersection non-empty, since
    lower ≤ a_prev ≤ upper)."""
    a_prev = np.clip(a_prev, a_min, a_max)
    lower, upper = dynamics.bounds(a_prev, dt)
    return np.clip(lower, a_min, a_max), np.clip(upper, a_min, a_max)


def _stacked_condensations(Phi_q_T: np.ndarray, problem: ProblemDefinition) -> list[Condensation] | None:
    """Every frame's condensation from one stacked LU when Φqᵀ is square and regular (the first frame's rank
    decides, as in :class:`StaticOptimizer`); None otherwise (the optimizer then condenses frame by frame)."""
    n_f, n_q, n_lambda = Phi_q_T.shape
    if n_f == 0 or n_q != n_lambda or np.linalg.matrix_rank(Phi_q_T[0]) < n_q:
        return None
    return frame_condensations(Phi_q_T, np.asarray(problem.bounded, dtype=int),
                               free_indices(n_lambda, problem.bounded))


REGULAR_GRID_TOLERANCE = 1e-9
"""Relative spread of the frame steps below which the frames are a regular grid [-]."""


def fatigue_steps(time: np.ndarray) -> np.ndarray:
    """The steps [s] over which each frame's target load holds: ``diff(time)``, or on a regular grid
    (every step within :data:`REGULAR_GRID_TOLERANCE` of their mean) the nominal step, the mean rounded to
    12 significant digits. ``start + step·k`` gives steps that differ by rounding (0.01 ± 5e-15 s on the
    hold's grid: 14 different values), and each distinct step costs the exact fatigue step a matrix
    exponential of its own."""
    steps = np.diff(np.asarray(time, dtype=float))
    if len(steps) == 0:
        return steps
    mean = float(np.mean(steps))
    if np.all(np.abs(steps - mean) <= REGULAR_GRID_TOLERANCE * abs(mean)):
        return np.full(len(steps), float(f"{mean:.12g}"))
    return steps
