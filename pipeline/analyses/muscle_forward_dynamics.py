"""Forward dynamics driven by muscle activations: given a(t), find the motion (thesis §3.6, §4.1).

At every evaluation of the equations of motion, from the state (q, q̇):

1. path lengths, rates and gradients ``Lp, L̇p, ∂Lp/∂q`` (:class:`pipeline.musculoskeletal.paths.MusclePaths`);
2. fiber length and rate ``L = (Lp − LT)/cos α``, ``L̇ = L̇p/cos α``, ``F̂_CE(L, L̇)`` (Eq. 2.7) and
   ``F_PE(L)`` (Eq. 2.11) (:func:`pipeline.musculoskeletal.fibers.fiber_state`);
3. the fiber force ``F = F_PE + a(t)·RC(t)·F̂_CE`` (Eq. 2.4, 2.13) and its generalised force
   ``g_muscle = Σ_m d_m F_m`` with ``d_m = −∂Lp/∂q · cos α`` (Eq. 3.28–3.36);
4. Eq. 3.57, ``[M Φqᵀ; Φq 0][q̈; λ] = [g_ext + g_muscle; γ]``, solved with the stabilisation of
   :func:`pipeline.multibody.forward_dynamics.forward_dynamics` and integrated by its error-controlled integrator
   (DOP853, rtol = atol = 1e-10 by default).

Activations a(t) come from a :class:`pipeline.musculoskeletal.activation_sources.ActivationSource`
(a table read between its samples by linear, PCHIP or cubic-spline interpolation, or excitations
through activation dynamics, Eq. 2.1).

Neither the activation dynamics nor the fatigue depend on the mechanical state: with a prescribed
activation the target load is ``TL = F_CE/F̂_CE = a·RC`` (MODEL.md §3, §5), whatever the fiber
length and rate. So a(t) and the compartments MA, MR, MF are computed before the motion:
:func:`fatigue_history` advances them exactly (:func:`muscles.fatigue.advance`) over steps of at
most ``step`` seconds, with TL held on each step at a(mid-step)·RC(mid-step) (RC(mid-step) from a
trial step); RC(t) is then read by linear interpolation. The splitting error is O(step²) in RC.

Elastic tendons (``tendon="elastic"``, a ``thelen2003`` muscle set: OpenSim's Thelen2003Muscle, its tendon
stretching, :mod:`muscles.elastic_tendon`): the fiber lengths L join (q, q̇) as states
(:class:`ElasticTendonMuscles`, integrated by
:class:`pipeline.multibody.forward_dynamics.InternalStates`), with ``dL/dt`` the fiber velocity that keeps fiber
and tendon in equilibrium (:func:`muscles.elastic_tendon.fiber_velocity`), the tendon force ``F0 f_T(ε)`` along
the path the muscle's force in Eq. 3.57 (``g_muscle = −Σ_m ∂Lp_m/∂q F_T,m``), and the fibers starting from
OpenSim's initial equilibrium at (q0, q̇0) (:func:`muscles.elastic_tendon.initial_equilibrium`). Driven by
excitations (an ActivationSource of ``interpolation="excitation"``), the activations are states too, following
each muscle's Thelen2003 first-order dynamics (:func:`muscles.thelen2003.activation_derivative`) from the source's
a(t0) under its held excitation, clamped to [minimum_activation, 1] as OpenSim's
``MuscleFirstOrderActivationDynamicModel`` clamps it; driven by activations, a(t) is read from the source.
The fiber equation can be stiff: its eigenvalues ∂(dL/dt)/∂L are −(tendon stiffness)/(the fiber's
force–velocity damping), −40 to −400 s⁻¹ on arm26 (a = 0.01 … 1; time constants of 2.5–25 ms against the
motion's tenths of a second) and far larger for a short stiff tendon, where an explicit method is held to its
stability limit. So
:data:`ELASTIC_INTEGRATOR` is LSODA, which switches between Adams and BDF (finite-difference Jacobian) as the
stiffness asks, and works whatever the tendons. On arm26 at rtol 1e-8 the stiffness does not yet limit an
explicit step: DOP853 takes about 4300 evaluations for the 1 s of benchmarks/forward_rig.py, LSODA about 10700 (its
lower order and its Jacobians), so DOP853 is the faster choice there (``IntegratorSettings(method="DOP853")``). An
evaluation costs about 120 µs on arm26 (ElasticTendonMuscles.forces: the paths, then
:class:`muscles.elastic_tendon.FiberRates`; the constraint terms from
:meth:`pipeline.multibody.constraints.ConstraintSet.frame_terms`).
No fatigue and no energy balance with elastic tendons.

Energy (:class:`MuscleForwardResult`): ``E = ½ q̇ᵀ M q̇ − g_gᵀ q − Σ F_load·r_load
+ Σ_m cos²α_m U(L_m)`` with ``U(L) = ∫_{L0}^{L} F_PE`` (gravity, constant point loads and the
passive elements are conservative; with constant pennation the passive power is
``−cos²α F_PE L̇``). The contractile elements do the work ``W = −∫ Σ cos²α F_CE L̇ dt`` (quadrature
of the output frames, cumulative Simpson): ``E − E(0) − W`` measures the integration error, and
when no energy enters (all F_CE = 0) it is the energy error itself.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import cumulative_simpson, cumulative_trapezoid
from scipy.interpolate import BSpline, make_interp_spline

from muscles import elastic_tendon, thelen2003
from muscles import fatigue as fat
from muscles.hill import PASSIVE_KNEE, PASSIVE_PLATEAU, MuscleArrays, muscle_arrays
from muscles.parameters import MuscleParameters
from pipeline import progress
from pipeline.blas_threads import with_limited_blas_threads
from pipeline.errors import InputError
from pipeline.multibody.constraints import ConstraintSet
from pipeline.multibody.forward_dynamics import AppliedForces, IntegratorSettings, InternalStates, forward_dynamics
from pipeline.multibody.kinematics import DriverMotion
from pipeline.multibody.loads import Loads
from pipeline.multibody.natural_coordinates import Model
from pipeline.musculoskeletal.activation_sources import ActivationSource
from pipeline.musculoskeletal.fibers import TENDONS, FiberState, fiber_state
from pipeline.musculoskeletal.paths import MusclePaths

# ---------------------------------------------------------------------------
# Fatigue along a prescribed activation
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class FatigueHistory:
    """Compartments over time (sums over fiber types), (k, n_m) each, at ``time`` (k,) [s];
    read between the times linearly (scipy's degree-1 B-spline), held beyond them."""

    time: np.ndarray
    MA: np.ndarray
    MR: np.ndarray
    MF: np.ndarray
    _reading: BSpline | None = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self):
        if len(self.time) > 1:
            stacked = np.stack([self.MA, self.MR, self.MF], axis=1)               # (k, 3, n_m)
            object.__setattr__(self, "_reading", make_interp_spline(self.time, stacked, k=1, axis=0))

    @property
    def rc(self) -> np.ndarray:
        return 1.0 - self.MF

    def _compartments(self, t) -> np.ndarray:
        """(…, 3, n_m): MA, MR, MF at the times t."""
        t = np.asarray(t, float)
        if self._reading is None:
            return np.broadcast_to(np.stack([self.MA[0], self.MR[0], self.MF[0]]), t.shape + (3, self.MA.shape[1]))
        return self._reading(np.clip(t, self.time[0], self.time[-1]))

    def at(self, t):
        """(MA, MR, MF, RC) at the times ``t``, (n_t, n_m) each."""
        values = self._compartments(np.atleast_1d(t))
        return values[:, 0], values[:, 1], values[:, 2], 1.0 - values[:, 2]

    def rc_at(self, t: float) -> np.ndarray:
        """RC (n_m,) at one time."""
        return 1.0 - (self.MF[0] if self._reading is None else self._compartments(t)[2])


def fatigue_history(activation: ActivationSource, params: Sequence[MuscleParameters], t_span,
                    step: float = 0.01, ceiling: str = "share", rest_recovery: float = 1.0,
                    enabled: bool = True) -> FatigueHistory:
    """MA, MR, MF along the prescribed activations over ``t_span`` (fresh at t_span[0]).

    Steps of at most ``step`` [s], also breaking at the activation samples; on each step
    TL = a(mid-step)·RC(mid-step) is held (RC(mid-step) from a trial step: second order) and
    the compartments advance exactly. Disabled (or no fiber types): the fresh state throughout
    (RC = 1).
    """
    arrays = fat.fiber_arrays(params)
    state = fat.fresh_state(arrays)
    t0, t1 = float(t_span[0]), float(t_span[1])

    def sums(s):
        return s.MA.sum(-1), s.MR.sum(-1), s.MF.sum(-1)

    if not enabled or not np.any(arrays.fatigable):
        MA, MR, MF = sums(state)
        return FatigueHistory(np.array([t0]), MA[None], MR[None], MF[None])
    knots = activation.time[(activation.time > t0) & (activation.time < t1)]
    edges = np.unique(np.concatenate([[t0, t1], knots]))
    grid = [edges[:1]]
    for a, b in zip(edges[:-1], edges[1:]):
        n = max(1, int(np.ceil((b - a) / step - 1e-9)))
        grid.append(np.linspace(a, b, n + 1)[1:])
    time = np.concatenate(grid)
    out = [sums(state)]
    for a, b in zip(time[:-1], time[1:]):
        a_mid, rc0 = activation(0.5 * (a + b)), fat.residual_capacity(state, check=False)
        trial = fat.advance(state, a_mid * rc0, b - a, arrays, ceiling, rest_recovery, check=False)
        rc_mid = 0.5 * (rc0 + fat.residual_capacity(trial, check=False))
        state = fat.advance(state, a_mid * rc_mid, b - a, arrays, ceiling, rest_recovery, check=False)
        out.append(sums(state))
    MA, MR, MF = (np.array(x) for x in zip(*out))
    return FatigueHistory(time, MA, MR, MF)


# ---------------------------------------------------------------------------
# The muscle-driven forward dynamics
# ---------------------------------------------------------------------------

def passive_energy(L, L0, F0):
    """U(L) = ∫_{L0}^{L} F_PE(l) dl [J] (Eq. 2.11 integrated): 2·F0·L0·s⁴ with s = L/L0 − 1 up to
    the knee, then linear at the plateau 2·F0."""
    s = np.maximum(np.asarray(L, float) / L0 - 1.0, 0.0)
    sk = PASSIVE_KNEE - 1.0
    return F0 * L0 * np.where(s <= sk, 2.0 * s ** 4, 2.0 * sk ** 4 + PASSIVE_PLATEAU * (s - sk))


@dataclass(frozen=True)
class MuscleForwardResult:
    """The motion and the muscles at the output frames.

    Attributes:
        time (n,) [s]; q, qd, qdd (n, n_q); lam (n, n_rows) constraint multipliers;
        angles, rates: joint → (n,) [rad], [rad/s];
        names: muscles; activation, rc, MA, MR, MF (n, n_m) [-]; excitation (n, n_m) [-], the excitation held
        at each frame when the activations come from excitations (None otherwise);
        fibers: :class:`FiberState` at the frames (length [m], velocity [m/s], fhat_ce, f_pe [N]);
        f_ce = a·RC·F̂_CE, force = F_PE + F_CE (n, n_m) [N];
        path_points: per muscle, per frame, the (k, 3) path points [m] (for playback); path_arcs: per muscle, per
        frame, the wraps in use (:attr:`pipeline.musculoskeletal.paths.PathKinematics.arcs`);
        drift_position, drift_velocity (n,): max |Φ| and max |Φq q̇ − ν|;
        energy (n,) [J] (None if a load is not conservative or the tendons are elastic), active_work (n,) [J]
        done by the contractile elements (NaN with elastic tendons: not accounted); energy_error =
        max |E − E(0) − W| [J] (None without energy);
        n_evaluations: right-hand-side evaluations of the integrator;
        tendons: with elastic tendons, the :class:`muscles.elastic_tendon.MuscleAnalysis` quantities at the frames
            (fiber and tendon lengths, strain, velocities, active and passive fiber forces, tendon force); None with
            rigid tendons.
    """

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    lam: np.ndarray
    angles: dict
    rates: dict
    names: tuple
    activation: np.ndarray
    excitation: np.ndarray | None
    rc: np.ndarray
    MA: np.ndarray
    MR: np.ndarray
    MF: np.ndarray
    fibers: FiberState
    f_ce: np.ndarray
    force: np.ndarray
    path_points: list
    drift_position: np.ndarray
    drift_velocity: np.ndarray
    energy: np.ndarray | None
    active_work: np.ndarray
    energy_error: float | None
    n_evaluations: int
    tendons: elastic_tendon.MuscleAnalysis | None = None
    path_arcs: list | None = None

    @property
    def no_energy_enters(self) -> bool:
        """True when the contractile elements exert no force at any frame (only conservative forces)."""
        return bool(np.all(self.f_ce == 0.0))


def muscle_generalized_force(paths: MusclePaths, arrays: MuscleArrays, activation, rc, physiological: bool = True):
    """callable(t, q, q̇) -> (n_q,): Σ_m d_m (F_PE + a·RC·F̂_CE) (Eq. 3.28–3.36) for
    :func:`pipeline.multibody.forward_dynamics.forward_dynamics`; ``activation(t)`` and ``rc(t)`` give (n_m,)."""

    def g(t, q, qd):
        kin = paths.kinematics(q[None], qd[None])
        st = fiber_state(kin.length, kin.rate, kin.gradient, arrays, physiological)
        force = st.f_pe[0] + activation(t) * rc(t) * st.fhat_ce[0]
        return st.direction[0].T @ force
    return g


ELASTIC_INTEGRATOR = IntegratorSettings(method="LSODA", rtol=1e-8, atol=1e-10)
"""The integrator settings for elastic tendons: LSODA, stiff-capable whatever the tendons (module docstring; on
arm26 DOP853 is faster)."""


@dataclass(frozen=True)
class ElasticTendonMuscles:
    """Thelen2003 muscles with elastic tendons inside Eq. 3.57: their states z = (L, a) and forces.

    Attributes:
        paths: the muscle set's :class:`pipeline.musculoskeletal.paths.MusclePaths`.
        thelen: its :class:`muscles.thelen2003.Thelen2003Arrays`.
        activation: a(t), or the excitations u(t) held by an ActivationSource of ``interpolation="excitation"``.
        rates: derived, the muscles' :class:`muscles.elastic_tendon.FiberRates` (their constants computed once).
    """

    paths: MusclePaths
    thelen: thelen2003.Thelen2003Arrays
    activation: ActivationSource
    rates: elastic_tendon.FiberRates = field(init=False, repr=False, compare=False)
    _held: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "rates", elastic_tendon.FiberRates(self.thelen))
        if self.excitation_driven:      # the sample times, and each row's excitation clamped as OpenSim clamps it
            u = np.clip(self.activation.excitation, self.thelen.minimum_activation, 1.0)
            object.__setattr__(self, "_held", (self.activation.time.tolist(), u))

    @property
    def excitation_driven(self) -> bool:
        """True when the activations are states driven by the source's excitations."""
        return self.activation.interpolation == "excitation"

    def initial_states(self, t0: float, q0, qd0) -> np.ndarray:
        """z(t0): the fibers in OpenSim's initial equilibrium at (q0, q̇0) and a(t0) [m, -] (then a(t0) too, when
        excitation-driven)."""
        kin = self.paths.kinematics(np.asarray(q0, float)[None], np.asarray(qd0, float)[None])
        a0 = np.clip(self.activation(t0), self.thelen.minimum_activation, 1.0)
        fibers = elastic_tendon.initial_equilibrium(self.thelen, kin.length[0], kin.rate[0], a0).fiber_length
        return np.concatenate([fibers, a0]) if self.excitation_driven else fibers

    def activations(self, t, z):
        """a [-] (…, n_m) at times t [s] and states z (…, n_z)."""
        n = len(self.thelen.F0)
        return z[..., n:] if self.excitation_driven else self.activation(t)

    def forces(self, t, q, qd, z):
        """(g_muscle (n_q,) = −Σ_m ∂Lp_m/∂q F_T,m [N], ż = (dL/dt [m/s], da/dt [1/s] when excitation-driven)):
        the :class:`pipeline.multibody.forward_dynamics.InternalStates` right-hand side (the path rates do not
        enter: the fiber velocity is the equilibrium's)."""
        n = len(self.thelen.F0)
        kin = self.paths.kinematics(q[None])
        L, a = z[:n], self.activations(t, z)
        v, tendon = self.rates(L, kin.length[0], a)
        g = -(kin.gradient[0].T @ tendon)
        if not self.excitation_driven:
            return g, v
        times, held = self._held
        u = held[max(bisect.bisect_right(times, t) - 1, 0)]        # ActivationSource.held_excitation's row
        return g, np.concatenate([v, self.rates.activation_derivative(a, u)])


def _joint_angles_and_rates(model: Model, Q, QD):
    """(joint → angle (n,) [rad], joint → rate (n,) [rad/s]) of every moving joint at the frames."""
    angles = {j: np.atleast_1d(model.joint_angle(Q, j)) for j in model.moving_joints}
    rates = {j: np.einsum("nq,nq->n", np.asarray(model.joint_angle_gradient(Q, j)).reshape(Q.shape), QD)
             for j in model.moving_joints}
    return angles, rates


def _elastic_result(elastic: ElasticTendonMuscles, res, kin, t_eval, activation: ActivationSource,
                    fatigue: FatigueHistory, model: Model) -> MuscleForwardResult:
    """The :class:`MuscleForwardResult` of a run with elastic tendons (its ``tendons`` given; energy not
    accounted): ``fibers`` from the fiber states, ``f_ce`` the active and ``force`` the whole fiber force along the
    fiber [N]."""
    th = elastic.thelen
    a = np.clip(elastic.activations(t_eval, res.z), th.minimum_activation, 1.0)
    out = elastic_tendon.muscle_analysis(th, res.z[:, :len(th.F0)], kin.length, kin.rate, a)
    with np.errstate(divide="ignore", invalid="ignore"):
        fhat = np.where(a > 0.0, out.active_fiber_force / a, 0.0)
    cos = np.cos(out.pennation_angle)
    fibers = FiberState(out.fiber_length, out.fiber_velocity, fhat, out.passive_fiber_force,
                        -kin.gradient * cos[..., None], kin.length, out.pennation_angle, cos)
    MA, MR, MF, rc = fatigue.at(t_eval)
    angles, rates = _joint_angles_and_rates(model, res.q, res.qd)
    work = np.full(len(t_eval), np.nan)
    return MuscleForwardResult(t_eval, res.q, res.qd, res.qdd, res.lam, angles, rates, elastic.paths.names, a,
                               activation.held_excitation(t_eval), rc, MA, MR, MF, fibers, out.active_fiber_force,
                               out.active_fiber_force + out.passive_fiber_force, kin.points, res.drift_position,
                               res.drift_velocity, None, work, None, res.n_evaluations, out, kin.arcs)


def _conservative_potential(model: Model, loads: Loads | None):
    """V(q) (n,) of gravity and constant point loads, or None if a load is not conservative."""
    if loads is None:
        loads = Loads()
    if loads.ground_reactions or loads.moments:
        return None
    terms = [model.gravity_force(loads.gravity)]
    refs = []
    for load in loads.point_loads:
        F = np.asarray(load.force, float)
        if F.shape != (3,):
            return None
        refs.append((model.locate(load.link, load.xyz), F))

    def V(q):
        v = -q @ terms[0]
        for ref, F in refs:
            v = v - np.asarray(model.point_position(q, ref)).reshape(len(q), 3) @ F
        return v
    return V


@with_limited_blas_threads
def muscle_forward_dynamics(constraints: ConstraintSet, paths: MusclePaths, activation: ActivationSource, q0, qd0,
                            t_eval, *, loads: Loads | None = None, fatigue: FatigueHistory | None = None,
                            physiological: bool = True, motion: DriverMotion | None = None,
                            joint_torques: dict | None = None, ground_reactions: Callable | None = None,
                            settings: IntegratorSettings = IntegratorSettings(), tendon: str = "rigid"
                            ) -> MuscleForwardResult:
    """Integrate the muscle-driven Eq. 3.57 from (q0, q̇0) at t_eval[0] and report every frame.

    Args:
        constraints: :class:`pipeline.multibody.constraints.ConstraintSet`: joints, and drivers of a
            prescribed motion (a round trip's prescribed base) if any.
        paths: :class:`pipeline.musculoskeletal.paths.MusclePaths` of the muscle set on the same model
            (the muscles' parameters are its muscle set's).
        activation: a(t) of the same muscles (names checked against the paths).
        q0, qd0: initial state guesses, made consistent (Eq. 3.58–3.59) by
            :func:`pipeline.multibody.forward_dynamics.forward_dynamics`.
        t_eval: (n,) output times [s], increasing; the run spans [t_eval[0], t_eval[-1]].
        loads: :class:`pipeline.multibody.loads.Loads` (gravity, point loads, …).
        fatigue: compartments along the run (:func:`fatigue_history`); None = fresh (RC = 1).
        physiological: False: F̂_CE = F0 and F_PE = 0 (ideal force generators, §4.4).
        motion: the drivers' :class:`pipeline.multibody.kinematics.DriverMotion`, callables of time.
        joint_torques: joint → callable(t, q, q̇) → τ [N·m] about its axis (a round trip's driver efforts).
        ground_reactions: callable(t) → ground reactions at t (as
            :class:`pipeline.multibody.forward_dynamics.AppliedForces` takes them).
        Energy is accounted only without the last three (they do work it does not track).
        settings: the integrator's :class:`pipeline.multibody.forward_dynamics.IntegratorSettings` (elastic
            tendons want a stiff-capable method: :data:`ELASTIC_INTEGRATOR`).
        tendon: one of :data:`pipeline.musculoskeletal.fibers.TENDONS`: "rigid" (default, the thesis's), or
            "elastic" (a ``thelen2003`` muscle set only, fresh muscles (no ``fatigue`` or a fresh one); the module
            docstring).
    """
    model = constraints.model
    params = paths.muscle_set.parameters
    names = tuple(paths.names)
    if tuple(activation.names) != names:
        raise InputError(f"activations are given for {list(activation.names)}, the muscle set has "
                         f"{list(names)}", item="activations", fix="give one activation per muscle")
    t_eval = np.asarray(t_eval, float)
    if t_eval.ndim != 1 or len(t_eval) < 2 or np.any(np.diff(t_eval) <= 0):
        raise InputError("output times must be at least two, increasing", item="t_eval")
    if tendon not in TENDONS:
        raise InputError(f"tendon {tendon!r} is not one of {TENDONS}", item="tendon")
    elastic = None
    if tendon == "elastic":
        if paths.muscle_set.model != "thelen2003":
            raise InputError(f"elastic tendons are Thelen2003's: the muscle set's model is "
                             f"{paths.muscle_set.model!r}", item="tendon", fix='use a "thelen2003" muscle set')
        if (fatigue is not None and np.any(fatigue.rc != 1.0)) or not physiological:
            raise InputError("elastic tendons are simulated without fatigue and with the muscles' physiology",
                             item="tendon", fix="turn fatigue off and physiological on, or use rigid tendons")
        elastic = ElasticTendonMuscles(paths, paths.muscle_set.thelen2003_arrays(), activation)
    arrays = muscle_arrays(params)
    if fatigue is None:
        fatigue = fatigue_history(activation, params, (t_eval[0], t_eval[-1]), enabled=False)
    t0, t1 = float(t_eval[0]), float(t_eval[-1])
    with progress.progress(1000, "forward dynamics", unit="‰") as bar:
        done = [0]

        def reporting(evaluate):
            def evaluate_with_progress(t, *state):
                reached = int(1000 * (t - t0) / (t1 - t0))
                if reached > done[0]:
                    bar.update(reached - done[0])
                    done[0] = reached
                return evaluate(t, *state)
            return evaluate_with_progress

        internal, g = None, None
        if elastic is None:
            g = reporting(muscle_generalized_force(paths, arrays, activation, fatigue.rc_at, physiological))
        else:
            internal = InternalStates(elastic.initial_states(t0, q0, qd0), reporting(elastic.forces))
        forces = AppliedForces(loads if loads is not None else Loads(), joint_torques=dict(joint_torques or {}),
                               generalized_force=g, ground_reactions=ground_reactions)
        res = forward_dynamics(constraints, q0, qd0, (t0, t1), t_eval, forces=forces, motion=motion,
                               internal=internal, settings=settings)

    Q, QD = res.q, res.qd
    kin = paths.kinematics(Q, QD)
    if elastic is not None:
        return _elastic_result(elastic, res, kin, t_eval, activation, fatigue, model)
    fib = fiber_state(kin.length, kin.rate, kin.gradient, arrays, physiological)
    a = activation(t_eval)
    MA, MR, MF, rc = fatigue.at(t_eval)
    f_ce = a * rc * fib.fhat_ce
    force = fib.f_pe + f_ce
    angles, rates = _joint_angles_and_rates(model, Q, QD)

    cos2 = np.cos(arrays.pennation) ** 2
    power = -(cos2 * f_ce * fib.velocity).sum(axis=1)          # contractile power into the bodies [W]
    integrate = cumulative_simpson if len(t_eval) >= 3 else cumulative_trapezoid
    work = integrate(power, x=t_eval, initial=0.0)
    driven = motion is not None or joint_torques or ground_reactions is not None
    V = None if driven else _conservative_potential(model, loads)
    if V is None:
        energy, error = None, None
    else:
        u_pe = (cos2 * passive_energy(fib.length, arrays.L0, arrays.F0)).sum(axis=1) if physiological else 0.0
        energy = model.kinetic_energy(QD) + V(Q) + u_pe
        error = float(np.max(np.abs(energy - energy[0] - work)))
    return MuscleForwardResult(t_eval, Q, QD, res.qdd, res.lam, angles, rates, names, a,
                               activation.held_excitation(t_eval), rc, MA, MR, MF,
                               fib, f_ce, force, kin.points, res.drift_position, res.drift_velocity,
                               energy, work, error, res.n_evaluations, path_arcs=kin.arcs)
