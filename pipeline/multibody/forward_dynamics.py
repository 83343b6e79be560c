"""Forward dynamics in natural coordinates (thesis Eq. 3.57–3.59).

    [M   Φqᵀ] [q̈]   [g(t, q, q̇)          ]
    [Φq  0  ] [λ ] = [γ − 2α Φ̇ − β² Φ     ]        (Eq. 3.57 with Baumgarte stabilisation)

Choice: Baumgarte stabilisation (α = β = 10 s⁻¹ by default) inside the right-hand side, so that
the whole system is one smooth ODE for scipy's error-controlled integrators (DOP853 by
default), plus an optional coordinate projection (``project=True``: after each output interval
the state is put back on Φ = 0, Φq q̇ = ν, and integration restarts). Bayo & Jalón's augmented
Lagrangian is not used: with a constant M the KKT matrix is small and regular, and Baumgarte with
tight tolerances keeps the drift far below 1e-8 (see tests). The KKT matrix stays regular with
massless bodies as long as M is positive definite on the null space of Φq.

Consistent initial conditions (Eq. 3.58–3.59): Newton–Raphson on Φ(q0) = 0 (minimum-norm steps
from the guess), then q̇0 = q̇g + Φq⁺ (ν − Φq q̇g).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lapack

from pipeline.blas_threads import with_limited_blas_threads
from pipeline.errors import InputError
from pipeline.multibody.constraints import ConstraintSet
from pipeline.multibody.kinematics import DriverMotion, driver_values, solve_linear, solve_positions
from pipeline.multibody.loads import Loads


@dataclass(frozen=True)
class ForwardResult:
    """Trajectory at ``time``: q, q̇, q̈ (n, n_q), λ (n, n_rows), constraint drift max|Φ| and
    max|Φq q̇ − ν| per frame, and the solver's statistics; ``z`` (n, n_z): the :class:`InternalStates` at the
    frames (None without them)."""

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    lam: np.ndarray
    drift_position: np.ndarray
    drift_velocity: np.ndarray
    n_evaluations: int
    z: np.ndarray | None = None


def _values_at(cs: ConstraintSet, motion: DriverMotion | None, t: float) -> dict:
    if motion is None or not cs.drivers:
        return {}
    sub = DriverMotion(np.array([t]), motion.angles, motion.points, motion.poses, motion.source)
    return driver_values(cs, sub)


def consistent_initial_conditions(cs: ConstraintSet, q_guess, qd_guess=None, t0: float = 0.0,
                                  motion: DriverMotion | None = None, tol: float = 1e-12, max_iter: int = 50):
    """(q0, q̇0) satisfying Φ(q0, t0) = 0 and Φq q̇0 = ν (Eq. 3.58–3.59), close to the guesses."""
    values = _values_at(cs, motion, t0)
    q = solve_positions(cs, np.atleast_2d(np.asarray(q_guess, float)), values, np.array([t0]), tol, max_iter).q
    qd = np.zeros_like(q) if qd_guess is None else np.atleast_2d(np.asarray(qd_guess, float)).copy()
    J = cs.jacobian(q, values)
    qd = qd + solve_linear(J, cs.nu(q, values) - np.einsum("nck,nk->nc", J, qd))
    return q[0], qd[0]


def mechanical_energy(cs: ConstraintSet, q, qd, gravity=(0.0, 0.0, -9.81)) -> np.ndarray:
    """½ q̇ᵀ M q̇ − g_gᵀ q [J]: gravity's generalised force g_g is constant, so V = −g_gᵀ q."""
    model = cs.model
    return model.kinetic_energy(qd) - np.asarray(q) @ model.gravity_force(gravity)


@dataclass(frozen=True)
class IntegratorSettings:
    """How Eq. 3.57 is integrated.

    Attributes:
        method: a :func:`scipy.integrate.solve_ivp` method ("DOP853", default; "RK45", "Radau", …).
        rtol, atol: the integrator's relative and absolute tolerances [-, state units] (1e-10).
        alpha, beta: Baumgarte stabilization rates [1/s] (10, 10): γ − 2α Φ̇ − β² Φ.
        project: after each output interval, put the state back on Φ = 0, Φq q̇ = ν (False).
        consistent: make (q0, q̇0) consistent first (Eq. 3.58–3.59) (True).
        max_step: longest integration step [s] (inf: the integrator's choice). Between its steps the
            integrator interpolates the output frames (its dense output), and rtol/atol bound the
            error at the step ends only: over a step of many frames the interpolant's error, in q
            and hence in Φ, can be ten times the step's. A cap of a few frames bounds it
            (docs/verification_rig.md).
    """

    method: str = "DOP853"
    rtol: float = 1e-10
    atol: float = 1e-10
    alpha: float = 10.0
    beta: float = 10.0
    project: bool = False
    consistent: bool = True
    max_step: float = np.inf


@dataclass(frozen=True)
class AppliedForces:
    """The forces applied to the bodies during a forward simulation.

    Attributes:
        loads: :class:`pipeline.multibody.loads.Loads` with constant forces (gravity, point loads,
            moments, ground reactions of (3,) force, point and torque).
        joint_torques: joint → callable(t, q, q̇) → τ [N·m] (parent on child, about the axis).
        generalized_force: callable(t, q, q̇) → (n_q,) added to g (the muscles' forces, for example).
        ground_reactions: callable(t) → :class:`pipeline.multibody.loads.GroundReaction` tuple, each (1, 3)
            or (3,) force [N], centre of pressure [m] and free moment [N·m] in ground at the time t [s]
            (measured ground reactions, sampled during the run); None: none beyond ``loads``'.
    """

    loads: Loads = field(default_factory=Loads)
    joint_torques: dict = field(default_factory=dict)
    generalized_force: Callable | None = None
    ground_reactions: Callable | None = None


@dataclass(frozen=True)
class InternalStates:
    """States integrated with (q, q̇) whose forces act on the bodies: a force element's own states, such as the
    fiber lengths and activations of muscles with elastic tendons.

    Attributes:
        initial: z(t0) (n_z,) [state units].
        forces: callable(t, q, q̇, z) → (g (n_q,) generalised force added to g [N], ż (n_z,) [state units/s]);
            one call gives both, as both come from the same evaluation of the element.
    """

    initial: np.ndarray
    forces: Callable


@with_limited_blas_threads
def forward_dynamics(cs: ConstraintSet, q0, qd0, t_span, t_eval=None, *, forces: AppliedForces | None = None,
                     motion: DriverMotion | None = None, internal: InternalStates | None = None,
                     settings: IntegratorSettings = IntegratorSettings()) -> ForwardResult:
    """Integrate Eq. 3.57 from (q0, q̇0) over ``t_span`` [s], reporting the state at ``t_eval``
    (default: 101 frames over the span).

    ``forces`` act on the bodies (default: gravity, ``Loads()``); ``motion`` supplies the
    drivers of ``cs`` (if any) as callables of t; ``internal`` states are integrated with (q, q̇), the state
    vector then being (q, q̇, z) (the coordinate projection leaves z as it is). A failed integration raises
    RuntimeError.
    """
    # scipy.integrate costs 0.1–0.4 s of start-up (python -X importtime) and every study imports this module
    # (IntegratorSettings): it is imported where the integration runs
    from scipy.integrate import solve_ivp

    model = cs.model
    nq, nc = model.n_q, cs.n_rows
    forces = AppliedForces() if forces is None else forces
    loads, generalized_force, ground_reactions = forces.loads, forces.generalized_force, forces.ground_reactions
    method, rtol, atol = settings.method, settings.rtol, settings.atol
    alpha, beta = settings.alpha, settings.beta
    M = model.mass_matrix()
    t0, t1 = float(t_span[0]), float(t_span[1])
    if not t1 > t0:
        raise InputError(f"t_span must increase, got {t_span}", item="t_span")
    torques = dict(forces.joint_torques)
    for name in torques:
        model.joint(name)
    if settings.consistent:
        q0, qd0 = consistent_initial_conditions(cs, q0, qd0, t0, motion)
    q0, qd0 = np.asarray(q0, float), np.asarray(qd0, float)
    needs_q = bool(loads.moments or loads.ground_reactions)     # their generalised forces depend on q
    constant_g = None if needs_q else loads.generalized_forces(model, q0[None])[0]
    KKT = np.zeros((nq + nc, nq + nc))
    KKT[:nq, :nq] = M
    count = [0]

    def applied(t, q, qd):
        g = loads.generalized_forces(model, q[None])[0] if needs_q else constant_g.copy()
        for name, tau in torques.items():
            g += model.joint_angle_gradient(q, name) * float(tau(t, q, qd))
        if generalized_force is not None:
            g += np.asarray(generalized_force(t, q, qd), float)
        if ground_reactions is not None:
            measured = Loads(gravity=(0.0, 0.0, 0.0), ground_reactions=ground_reactions(t))
            g += measured.generalized_forces(model, q[None])[0]
        return g

    def accelerations(t, q, qd, g):
        phi, J, nu, gamma = cs.frame_terms(q, qd, _values_at(cs, motion, t))
        rhs = np.concatenate([g, gamma - 2 * alpha * (J @ qd - nu) - beta ** 2 * phi])
        KKT[:nq, nq:] = J.T
        KKT[nq:, :nq] = J
        x, info = lapack.dgesv(KKT, rhs)[2:]      # LAPACK's LU directly: 12 µs against np.linalg.solve's 18 (arm26)
        if info > 0:
            raise RuntimeError(f"the KKT matrix of Eq. 3.57 is singular at t = {t:.6g} s (dependent constraints "
                               "or drivers)")
        return x[:nq], x[nq:]

    def derivatives(t, y):
        """(q̈, λ, ż) at the state y = (q, q̇, z)."""
        q, qd, z = y[:nq], y[nq:2 * nq], y[2 * nq:]
        g = applied(t, q, qd)
        zd = z[:0]
        if internal is not None:
            g_internal, zd = internal.forces(t, q, qd, z)
            g = g + g_internal
        return (*accelerations(t, q, qd, g), zd)

    def rhs(t, y):
        count[0] += 1
        qdd, _, zd = derivatives(t, y)
        return np.concatenate([y[nq:2 * nq], qdd, zd])

    if t_eval is None:
        t_eval = np.linspace(t0, t1, 101)
    t_eval = np.asarray(t_eval, float)
    z0 = np.zeros(0) if internal is None else np.asarray(internal.initial, float).reshape(-1)
    y0 = np.concatenate([q0, qd0, z0])
    if settings.project:
        ys = [y0]
        knots = t_eval if t_eval[0] == t0 else np.concatenate([[t0], t_eval])   # y0 is the state at t0
        for a, b in zip(knots[:-1], knots[1:]):
            sol = solve_ivp(rhs, (a, b), ys[-1], method=method, rtol=rtol, atol=atol, max_step=settings.max_step)
            if not sol.success:
                raise RuntimeError(f"integration failed at t = {sol.t[-1]:.6g} s: {sol.message}")
            q, qd = consistent_initial_conditions(cs, sol.y[:nq, -1], sol.y[nq:2 * nq, -1], b, motion)
            ys.append(np.concatenate([q, qd, sol.y[2 * nq:, -1]]))
        Y = np.array(ys[len(knots) - len(t_eval):])
    else:
        sol = solve_ivp(rhs, (t0, t1), y0, method=method, rtol=rtol, atol=atol, t_eval=t_eval,
                        max_step=settings.max_step)
        if not sol.success:
            raise RuntimeError(f"integration failed at t = {sol.t[-1]:.6g} s: {sol.message}")
        Y = sol.y.T
    Q, QD = Y[:, :nq], Y[:, nq:2 * nq]
    QDD = np.empty_like(Q)
    LAM = np.empty((len(t_eval), nc))
    dp, dv = np.empty(len(t_eval)), np.empty(len(t_eval))
    for k, t in enumerate(t_eval):
        QDD[k], LAM[k], _ = derivatives(t, Y[k])
        phi, J, nu, _ = cs.frame_terms(Q[k], QD[k], _values_at(cs, motion, t))
        dp[k] = np.abs(phi).max() if nc else 0.0
        dv[k] = np.abs(J @ QD[k] - nu).max() if nc else 0.0
    return ForwardResult(t_eval, Q, QD, QDD, LAM, dp, dv, count[0], None if internal is None else Y[:, 2 * nq:])
