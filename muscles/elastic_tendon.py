"""The elastic tendon of OpenSim's Thelen2003Muscle: its curve and energy, the fiber equilibrium, the fiber velocity.

The rigid tendon of :mod:`muscles.hill` and :meth:`muscles.thelen2003.Thelen2003Arrays.fiber_length` fixes the
tendon at its slack length. Here the tendon stretches: the fiber length ``L`` [m] is a state, the tendon takes the
rest of the musculotendon (MTU) length ``l_MT`` [m], and the tendon force balances the fiber force along the tendon
(Thelen 2003, J Biomech Eng 125:70–77, as OpenSim 4.6's ``Thelen2003Muscle`` implements it, with its fixed-width
pennation model):

    tendon length        l_T = l_MT − L cos α,     sin α = h/L,  h = L0 sin α0,    strain ε = l_T/l_Ts − 1
    equilibrium          F0 f_T(ε) = (a f_L(L/L0) f_V + f_PE(L/L0)) F0 cos α                         (1)

Tendon force–strain (Thelen Eq. 1; :func:`muscles.thelen2003.tendon_force_strain`), with k_toe = 3, F_toe = 0.33,
ε0 = FmaxTendonStrain, ``ε_toe = 99 ε0 e³/(166 e³ − 67)`` and ``k_lin = 0.67/(ε0 − ε_toe)``:

    f_T(ε) = 0                                                    ε ≤ 0
           = F_toe (exp(k_toe ε/ε_toe) − 1)/(exp(k_toe) − 1)      0 < ε ≤ ε_toe        (the toe)
           = F_toe + k_lin (ε − ε_toe)                            ε > ε_toe            (linear)

Value and slope agree at the knee ε_toe (that is what fixes ε_toe and k_lin) and f_T(ε0) = 1.
Its stiffness ``df_T/dε`` is :func:`tendon_stiffness_strain`, its stored energy ``∫₀^ε f_T`` is
:func:`tendon_energy_strain` (normalised; times F0·l_Ts [N·m] it is OpenSim's ``calcfsefisoPE`` [J]).

- Static equilibrium (f_V = 1, what OpenSim's ``equilibrateMuscles`` solves at zero speeds): (1) solved for L by
  a bracketing root finder (:func:`static_equilibrium`); with the MTU moving, OpenSim's initial equilibrium, whose
  f_V comes from the MTU rate shared out by the fiber and tendon stiffnesses (:func:`initial_equilibrium`).
- Fiber velocity: (1) solved for f_V at the state L, then Thelen's inverse force–velocity curve (Eq. 6–7 with
  OpenSim's linear extensions, :func:`muscles.thelen2003.velocity_of_force`) gives ``dL/dt``
  (:func:`fiber_velocity`): the state derivative of a forward simulation.
- :func:`muscle_analysis`: what OpenSim's MuscleAnalysis reports, per frame and muscle.

Everything is numpy/scipy and broadcasts ``(..., n_muscles)`` states against the ``(n_muscles,)`` parameters of a
:class:`muscles.thelen2003.Thelen2003Arrays` (whose ``tendon_length`` is the tendon slack length l_Ts). The functions
of states check them (lengths finite and >= 0 [m], rates finite [m/s], activations in [0, 1], shapes that broadcast)
and raise :class:`~muscles.arguments.ArgumentError` naming the argument; ``check=False`` skips the checks, for a
caller that checked once (an integrator's right-hand side): a bad argument then gives a wrong number, not an error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import elementwise

from muscles.arguments import ArgumentError, fraction, non_negative, positive, real
from muscles.thelen2003 import (
    TOE_FORCE,
    TOE_SHAPE,
    Thelen2003Arrays,
    _eccentric_gain,
    _threshold,
    active_force_length,
    force_velocity,
    minimum_fiber_length,
    passive_force_length,
    pennation_angle,
    tendon_force_strain,
    toe_strain,
    velocity_of_force,
)
from muscles.thelen2003 import fiber_length as rigid_tendon_fiber_length

# --------------------------------------------------------------------------- the tendon curve


def linear_stiffness(FmaxTendonStrain):
    """k_lin = (1 − F_toe)/(ε0 − ε_toe) [-]: the slope df_T/dε of the linear region (F0 per unit strain)."""
    return (1.0 - TOE_FORCE) / (np.asarray(FmaxTendonStrain, dtype=float) - toe_strain(FmaxTendonStrain))


def tendon_stiffness_strain(strain, FmaxTendonStrain):
    """df_T/dε [-] (F0 per unit strain): 0 for ε ≤ 0, ``F_toe k_toe/(ε_toe (e^{k_toe} − 1))·exp(k_toe ε/ε_toe)``
    in the toe, k_lin beyond ε_toe (continuous: the toe's slope at ε_toe is k_lin)."""
    eps = np.asarray(strain, dtype=float)
    e_toe = toe_strain(FmaxTendonStrain)
    toe = TOE_FORCE * TOE_SHAPE / (e_toe * math.expm1(TOE_SHAPE)) * np.exp(TOE_SHAPE * np.minimum(eps, e_toe) / e_toe)
    return np.where(eps > e_toe, linear_stiffness(FmaxTendonStrain) * np.ones_like(eps), np.where(eps > 0.0, toe, 0.0))


def tendon_energy_strain(strain, FmaxTendonStrain):
    """∫₀^ε f_T(e) de [-] (F0·l_Ts per unit), the energy stored in the tendon, in closed form:

        0                                                          ε ≤ 0
        F_toe/(e^{k_toe} − 1)·(ε_toe/k_toe (exp(k_toe ε/ε_toe) − 1) − ε)   0 < ε ≤ ε_toe
        E_toe + F_toe (ε − ε_toe) + k_lin (ε − ε_toe)²/2           ε > ε_toe, E_toe the toe's energy at ε_toe
    """
    eps = np.asarray(strain, dtype=float)
    e_toe = toe_strain(FmaxTendonStrain)
    scale = TOE_FORCE / math.expm1(TOE_SHAPE)

    def toe(e):
        return scale * (e_toe / TOE_SHAPE * np.expm1(TOE_SHAPE * e / e_toe) - e)

    beyond = np.maximum(eps - e_toe, 0.0)
    linear = toe(e_toe) + TOE_FORCE * beyond + 0.5 * linear_stiffness(FmaxTendonStrain) * beyond * beyond
    return np.where(eps > e_toe, linear, toe(np.clip(eps, 0.0, e_toe)))


def _tendon_force_strain(strain, FmaxTendonStrain):
    """:func:`muscles.thelen2003.tendon_force_strain` without the overflow warning of its toe branch, which numpy
    evaluates at strains far on the linear branch too, then discards."""
    with np.errstate(over="ignore"):
        return tendon_force_strain(strain, FmaxTendonStrain)


@dataclass(frozen=True)
class ThelenTendon:
    """One Thelen2003 tendon in SI units.

    Attributes:
        max_isometric_force: F0, the muscle's maximum isometric force, the tendon's force at strain ε0 [N], > 0;
            required.
        tendon_slack_length: l_Ts, the length at which the tendon starts to carry force [m], > 0; required.
        FmaxTendonStrain: ε0, the tendon strain at F0 [-], > 0; default 0.04, OpenSim 4.6's default (the
            ``Thelen2003Muscle()`` constructor's; arm26 and gait2392 give 0.033).
    """

    max_isometric_force: float
    tendon_slack_length: float
    FmaxTendonStrain: float = 0.04

    def __post_init__(self):
        f = "ThelenTendon"
        positive(f, "max_isometric_force", self.max_isometric_force, "[N]")
        positive(f, "tendon_slack_length", self.tendon_slack_length, "[m]")
        positive(f, "FmaxTendonStrain", self.FmaxTendonStrain, "[-]")

    def strain(self, length):
        """ε = l_T/l_Ts − 1 [-] at tendon lengths ``length`` [m]."""
        return np.asarray(length, dtype=float) / self.tendon_slack_length - 1.0

    def force(self, length):
        """F_T = F0 f_T(ε) [N] at tendon lengths [m]."""
        return self.max_isometric_force * _tendon_force_strain(self.strain(length), self.FmaxTendonStrain)

    def stiffness(self, length):
        """dF_T/dl_T = F0/l_Ts · df_T/dε [N/m] at tendon lengths [m]."""
        return (self.max_isometric_force / self.tendon_slack_length
                * tendon_stiffness_strain(self.strain(length), self.FmaxTendonStrain))

    def energy(self, length):
        """The stored elastic energy ∫ F_T dl_T from l_Ts [J] at tendon lengths [m] (OpenSim's tendon potential
        energy)."""
        return (self.max_isometric_force * self.tendon_slack_length
                * tendon_energy_strain(self.strain(length), self.FmaxTendonStrain))


# --------------------------------------------------------------------------- geometry and equilibrium

_STATE_CHECKS = {"fiber_length": lambda f, n, x: non_negative(f, n, x, "[m]"),
                 "mtu_length": lambda f, n, x: non_negative(f, n, x, "[m]"),
                 "mtu_rate": lambda f, n, x: real(f, n, x, unit="[m/s]"),
                 "fiber_velocity": lambda f, n, x: real(f, n, x, unit="[m/s]"),
                 "activation": fraction,
                 "fv": lambda f, n, x: real(f, n, x, unit="[-]")}
"""How each state argument is checked (:mod:`muscles.arguments`): lengths finite and >= 0, rates and f_V finite,
activations in [0, 1]."""


def _states(function: str, muscles, check: bool, **states):
    """The ``states`` (name → value) as float arrays; with ``check``, first :class:`ArgumentError` for ``muscles``
    that is not a :class:`Thelen2003Arrays`, a value outside its domain, or shapes that do not broadcast with the
    ``(n_muscles,)`` parameters."""
    if not check:
        return [np.asarray(x, dtype=float) for x in states.values()]
    if not isinstance(muscles, Thelen2003Arrays):
        raise ArgumentError(function, "muscles", "must be a Thelen2003Arrays", type(muscles).__name__)
    arrays = [_STATE_CHECKS[name](function, name, value) for name, value in states.items()]
    try:
        np.broadcast_shapes(*(np.shape(x) for x in arrays), muscles.L0.shape)
    except ValueError:
        shapes = ", ".join(f"{n} {np.shape(x)}" for n, x in zip(states, arrays))
        raise ArgumentError(function, "/".join(states), f"have shapes that do not broadcast with the "
                            f"{muscles.L0.shape[0]} muscles' parameters ({shapes})") from None
    return [np.asarray(x, dtype=float) for x in arrays]


def tendon_length(muscles: Thelen2003Arrays, fiber_length, mtu_length, *, check: bool = True):
    """l_T = l_MT − L cos α [m] (fixed-width pennation) at fiber lengths and MTU lengths ``(..., n_muscles)`` [m]."""
    L, ml = _states("tendon_length", muscles, check, fiber_length=fiber_length, mtu_length=mtu_length)
    return ml - L * np.cos(muscles.pennation_angle(L))


def equilibrium_residual(muscles: Thelen2003Arrays, fiber_length, mtu_length, activation, fv=1.0, *,
                         check: bool = True):
    """(a f_L f_V + f_PE) F0 cos α − F0 f_T(ε) [N]: the fiber force along the tendon less the tendon force.

    Zero at equilibrium, Eq. (1) of the module; ``activation`` a [-] as given (not clamped), ``fv`` the
    force–velocity multiplier f_V [-] (1: static). Arguments broadcast ``(..., n_muscles)``; fiber lengths at or
    below L_min give α = α_max.
    """
    L, ml, a, fv = _states("equilibrium_residual", muscles, check, fiber_length=fiber_length, mtu_length=mtu_length,
                           activation=activation, fv=fv)
    return _residual_of_columns(L, ml, a * fv, *(getattr(muscles, name) for name in _RESIDUAL_COLUMNS))


@dataclass(frozen=True)
class FiberEquilibrium:
    """The equilibrium of fibers and tendons, arrays ``(..., n_muscles)``.

    Attributes:
        fiber_length: L [m], the root of Eq. (1), or L_min where ``at_minimum`` is True.
        at_minimum: True where no equilibrium exists above the minimum fiber length L_min (the fiber pulls harder
            than the tendon even at L_min, or the MTU is shorter than l_Ts + L_min cos α_max): the fiber is held at
            L_min, as OpenSim holds it ("fiber at its lower bound").
    """

    fiber_length: np.ndarray
    at_minimum: np.ndarray


def static_equilibrium(muscles: Thelen2003Arrays, mtu_length, activation, *, check: bool = True) -> FiberEquilibrium:
    """The fiber lengths [m] at which the tendons balance the fibers at rest (Eq. (1) with f_V = 1).

    ``mtu_length`` l_MT [m] and ``activation`` a [-] broadcast ``(..., n_muscles)``; a is used as given (OpenSim
    first clamps it to [minimum_activation, 1]; a = 0 is allowed here). The residual of
    :func:`equilibrium_residual` is continuous in L on [L_min, L_s], L_s the fiber length with a slack tendon
    (:func:`muscles.thelen2003.fiber_length`), and is >= 0 at L_s, where the tendon carries nothing. So:

    - residual(L_s) <= 0 (a slack tendon and a fiber without force: a = 0 below L0): L = L_s, the fiber takes the
      whole length;
    - residual(L_min) >= 0, or L_s <= L_min: the fiber is held at L_min (``at_minimum``);
    - otherwise a sign change lies in [L_min, L_s], found by Chandrupatla's bracketing method
      (:func:`scipy.optimize.elementwise.find_root`) to the float resolution of L; with a stiff tendon the root is
      where the rigid-tendon fiber length is, with a compliant one the bracket still holds. Where the fiber's
      force–length slope beats the tendon's (a long compliant tendon near slack, on the descending limb), several
      roots can exist; the one returned is in the bracket, not necessarily OpenSim's Newton's.

    At rest this is OpenSim's ``equilibrateMuscles`` (arm26: within 5e-10 m); with the MTU moving, OpenSim's is
    :func:`initial_equilibrium`.
    """
    states = _states("static_equilibrium", muscles, check, mtu_length=mtu_length, activation=activation)
    return _equilibrium(muscles, _residual_of_columns, states, _RESIDUAL_COLUMNS)


def initial_equilibrium(muscles: Thelen2003Arrays, mtu_length, mtu_rate, activation, *, check: bool = True
                        ) -> FiberEquilibrium:
    """The fiber lengths [m] at which OpenSim's ``equilibrateMuscles`` starts a moving MTU (``Thelen2003Muscle::
    initMuscleState``): Eq. (1) with the f_V of a fiber velocity shared out by stiffness.

    OpenSim's heuristic shares the MTU lengthening rate ``dl_MT/dt`` [m/s] between the tendon and the fiber as
    springs in series: ``dl_T/dt = K_M/(K_M + K_T)·dl_MT/dt`` (all of it to the tendon when it is slack or when
    K_M + K_T vanishes), with K_T = dF_T/dl_T and K_M the fiber's stiffness along the tendon at its current f_V,
    ``K_M = (dF_M/dL cos α + F_M dcos α/dL) cos α``; then ``dL/dt = (dl_MT/dt − dl_T/dt) cos α`` and f_V is
    Thelen's force–velocity at that velocity (:func:`muscles.thelen2003.force_velocity`). OpenSim updates f_V once
    per Newton step; here f_V is that fixed point at each L (:func:`_shared_force_velocity`), and L the root of
    Eq. (1) bracketed as in :func:`static_equilibrium` (at a slack tendon the fiber takes none of the rate, f_V = 1,
    so the slack end of the bracket is the static one's). ``mtu_rate`` = 0 gives :func:`static_equilibrium`.
    Arguments broadcast ``(..., n_muscles)``; a is used as given.
    """
    states = _states("initial_equilibrium", muscles, check, mtu_length=mtu_length, mtu_rate=mtu_rate,
                     activation=activation)
    return _equilibrium(muscles, _moving_residual_of_columns, states, _MOVING_COLUMNS)


def _equilibrium(muscles: Thelen2003Arrays, residual, states, names) -> FiberEquilibrium:
    """The bracketing of :func:`static_equilibrium` for the elementwise ``residual(L, l_MT, *other states,
    *parameter columns)``: ``states`` (l_MT first) broadcast with the parameters named ``names``."""
    shape = np.broadcast_shapes(*(np.shape(x) for x in states), muscles.L0.shape)
    columns = (*(np.broadcast_to(x, shape) for x in states),
               *(np.broadcast_to(getattr(muscles, name), shape) for name in names))
    shortest = np.broadcast_to(minimum_fiber_length(muscles.L0, muscles.pennation, muscles.maximum_pennation_angle),
                               shape)
    slack = rigid_tendon_fiber_length(columns[0], muscles.tendon_length, muscles.L0, muscles.pennation,
                                      muscles.maximum_pennation_angle)
    high, low = residual(slack, *columns), residual(shortest, *columns)
    at_minimum = (slack <= shortest) | ((low >= 0.0) & (high > 0.0))
    bracketed = ~at_minimum & (high > 0.0)
    L = np.where(at_minimum, shortest, slack)
    if np.any(bracketed):
        L[bracketed] = _root_in_bracket(residual, shortest[bracketed], slack[bracketed],
                                        tuple(c[bracketed] for c in columns))
    return FiberEquilibrium(fiber_length=L, at_minimum=at_minimum)


def _root_in_bracket(residual, low, high, columns):
    """The root of ``residual(L, *columns)`` in [low, high] (a sign change there): Chandrupatla's method to a
    bracket 4 ulp wide, then one secant step inside that bracket, keeping whichever of the three has the smaller
    residual (the secant puts the residual at the float resolution of the tendon force)."""
    result = elementwise.find_root(residual, (low, high), args=columns, tolerances={"xatol": 0.0, "fatol": 0.0})
    if not np.all(result.success):      # cannot happen on a valid bracket of a finite residual: say so if it does
        raise ArithmeticError(f"fiber equilibrium: the bracketing root finder stopped with status "
                              f"{sorted(set(result.status[~result.success].tolist()))}")
    (xl, xr), (fl, fr) = result.bracket, result.f_bracket
    with np.errstate(invalid="ignore", divide="ignore"):
        secant = np.clip(xl - fl * (xr - xl) / (fr - fl), np.minimum(xl, xr), np.maximum(xl, xr))
    secant = np.where(np.isfinite(secant), secant, xl)
    candidates = np.stack([xl, xr, secant])
    residuals = np.abs(np.stack([fl, fr, residual(secant, *columns)]))
    return np.take_along_axis(candidates, np.argmin(residuals, axis=0)[None], axis=0)[0]


_RESIDUAL_COLUMNS = ("F0", "L0", "tendon_length", "pennation", "maximum_pennation_angle", "FmaxTendonStrain",
                     "FmaxMuscleStrain", "KshapeActive", "KshapePassive")
_MOVING_COLUMNS = _RESIDUAL_COLUMNS + ("Ldot0", "Af", "Flen", "fv_linear_extrap_threshold")


def _residual_of_columns(L, ml, a, F0, L0, tendon_slack, pennation, maximum_pennation, FmaxTendonStrain,
                         FmaxMuscleStrain, KshapeActive, KshapePassive):
    """:func:`equilibrium_residual` on per-element columns (``a`` stands for a·f_V): the elementwise form the root
    finder calls with its still-active elements only."""
    cos = np.cos(pennation_angle(L, L0, pennation, maximum_pennation))
    l_norm = L / L0
    fiber = a * active_force_length(l_norm, KshapeActive) + passive_force_length(l_norm, FmaxMuscleStrain,
                                                                                 KshapePassive)
    return F0 * (fiber * cos - _tendon_force_strain((ml - L * cos) / tendon_slack - 1.0, FmaxTendonStrain))


def shared_force_velocity(muscles: Thelen2003Arrays, fiber_length, mtu_length, mtu_rate, activation, *,
                          check: bool = True):
    """f_V [-] of OpenSim's initial-equilibrium heuristic (see :func:`initial_equilibrium`) at fiber lengths [m], MTU
    lengths [m] and rates [m/s] and activations a [-] (as given), ``(..., n_muscles)``: the force–velocity multiplier
    of the fiber velocity that the tendon and fiber stiffnesses share out."""
    states = _states("shared_force_velocity", muscles, check, fiber_length=fiber_length, mtu_length=mtu_length,
                     mtu_rate=mtu_rate, activation=activation)
    shape = np.broadcast_shapes(*(x.shape for x in states), muscles.L0.shape)
    return _shared_force_velocity(*(np.broadcast_to(x, shape) for x in states),
                                  *(np.broadcast_to(getattr(muscles, name), shape) for name in _MOVING_COLUMNS))


def _moving_residual_of_columns(L, ml, ml_rate, a, *columns):
    """:func:`_residual_of_columns` with f_V = :func:`_shared_force_velocity` (``columns``: _MOVING_COLUMNS)."""
    fv = _shared_force_velocity(L, ml, ml_rate, a, *columns)
    return _residual_of_columns(L, ml, a * fv, *columns[:len(_RESIDUAL_COLUMNS)])


def stepped_equilibrium(muscles: Thelen2003Arrays, mtu_length, previous_fiber_length, step, activation, *,
                        check: bool = True) -> FiberEquilibrium:
    """The fiber lengths [m] one implicit (backward Euler) step of ``step`` [s] after ``previous_fiber_length`` [m]:
    Eq. (1) with the force–velocity multiplier of the fiber velocity over the step,

        (a f_L(L/L0) f_V(ṽ, a) + f_PE(L/L0)) cos α = f_T(ε),    ṽ = (L − L_prev)/(step·Ldot0),

    which is ``(L − L_prev)/step = dL/dt(L, l_MT, a)`` of :func:`fiber_velocity` (Thelen's f_V is invertible, so
    solving Eq. (1) for L with this f_V is the fiber equation of a forward simulation stepped by backward Euler at
    the end-of-step MTU length and activation). ``mtu_length`` l_MT [m], ``previous_fiber_length`` L_prev [m] and
    ``activation`` a [-] (clamped to [minimum_activation, 1], as :func:`fiber_velocity` clamps it) broadcast
    ``(..., n_muscles)``; ``step`` > 0 [s] is a scalar or broadcasts too. f_V rises with L (it rises with ṽ, clipped
    at 0), so the residual is >= 0 at the slack-tendon length and the bracket of :func:`static_equilibrium`
    holds. The equivalence with backward Euler needs f_V > 0: a fiber that would shorten faster than its maximum
    speed ((0.25 + 0.75 a)·Ldot0) over the step has f_V = 0, where the force–velocity curve has no inverse."""
    if check:
        positive("stepped_equilibrium", "step", step, "[s]")
    ml, L_prev, a = _states("stepped_equilibrium", muscles, check, mtu_length=mtu_length,
                            fiber_length=previous_fiber_length, activation=activation)
    a = np.clip(a, muscles.minimum_activation, 1.0)
    rate_scale = 1.0 / np.asarray(step, dtype=float)
    return _equilibrium(muscles, _stepped_residual_of_columns, (ml, L_prev, rate_scale, a), _MOVING_COLUMNS)


def _stepped_residual_of_columns(L, ml, L_prev, rate_scale, a, *columns):
    """:func:`_residual_of_columns` with f_V of the velocity (L − L_prev)·rate_scale (``columns``: _MOVING_COLUMNS;
    rate_scale = 1/step [1/s])."""
    Ldot0, Af, Flen, threshold = columns[len(_RESIDUAL_COLUMNS):]
    fv = force_velocity((L - L_prev) * rate_scale / Ldot0, a, Af, Flen, threshold)
    return _residual_of_columns(L, ml, a * fv, *columns[:len(_RESIDUAL_COLUMNS)])


SHARED_VELOCITY_ITERATIONS = 60
"""Fixed-point iterations of :func:`_shared_force_velocity` at most: its f_V stops changing (1 ulp) within 40 on arm26
and the test muscles, fibers ±10 % off equilibrium and MTU rates up to 0.5 m/s; the last change is checked. The
iteration stops early at an exact fixed point (at once where dl_MT/dt = 0: f_V = 1)."""

_SIGNIFICANT = np.finfo(float).eps ** 0.875
"""SimTK::SignificantReal (eps^(7/8) ≈ 2e-14): below it OpenSim takes a sum of stiffnesses [N/m] for zero."""


def _shared_force_velocity(L, ml, ml_rate, a, F0, L0, tendon_slack, pennation, maximum_pennation, FmaxTendonStrain,
                           FmaxMuscleStrain, KshapeActive, KshapePassive, Ldot0, Af, Flen, threshold):
    """f_V [-] of OpenSim's initial-equilibrium heuristic at fiber length L (see :func:`initial_equilibrium`): the
    fixed point of ``f_V ← f_V(dL/dt(K_M(f_V)))``, iterated from f_V = 1 (where dl_MT/dt = 0 it stays 1)."""
    height = L0 * np.sin(pennation)
    cos = np.cos(pennation_angle(L, L0, pennation, maximum_pennation))
    tl = ml - L * cos
    l_norm = L / L0
    f_l = active_force_length(l_norm, KshapeActive)
    df_l = -2.0 * (l_norm - 1.0) / KshapeActive * f_l                                    # df_L/dl̃
    stretch = np.maximum(l_norm - 1.0, 0.0)
    f_pe = passive_force_length(l_norm, FmaxMuscleStrain, KshapePassive)
    df_pe = np.where(l_norm > 1.0, KshapePassive / FmaxMuscleStrain * np.exp(KshapePassive * stretch
                                                                              / FmaxMuscleStrain)
                     / np.expm1(KshapePassive), 0.0)                                      # df_PE/dl̃
    with np.errstate(divide="ignore", invalid="ignore"):        # dcos α/dL = h²/(L³ cos α); 0 for α0 = 0
        dcos = np.where(height > 0.0, height * height / (L * L * L * np.sqrt(1.0 - (height / L) ** 2)), 0.0)
    k_tendon = F0 / tendon_slack * tendon_stiffness_strain(tl / tendon_slack - 1.0, FmaxTendonStrain)
    taut = tl > tendon_slack
    fv = previous = np.ones_like(L)
    for _ in range(SHARED_VELOCITY_ITERATIONS):
        previous = fv
        k_fiber = (F0 / L0 * (a * fv * df_l + df_pe) * cos + F0 * (a * f_l * fv + f_pe) * dcos) * cos
        total = k_fiber + k_tendon
        share = np.where(taut & (np.abs(total) > _SIGNIFICANT), k_fiber / np.where(total == 0.0, 1.0, total), 1.0)
        fiber_rate = cos * (ml_rate - share * ml_rate)
        fv = force_velocity(fiber_rate / Ldot0, a, Af, Flen, threshold)
        if np.array_equal(fv, previous):        # a fixed point to the last bit: further passes repeat it exactly
            break
    if np.any(np.abs(fv - previous) > 1e-12):
        raise ArithmeticError("initial fiber equilibrium: the stiffness-shared force-velocity multiplier did not "
                              f"converge in {SHARED_VELOCITY_ITERATIONS} iterations")
    return fv


# --------------------------------------------------------------------------- fiber velocity

def fiber_velocity(muscles: Thelen2003Arrays, fiber_length, mtu_length, activation, *, check: bool = True):
    """dL/dt [m/s] (positive lengthening): the fiber velocity that keeps the tendon and the fiber in equilibrium,
    the state derivative of an equilibrium forward simulation (OpenSim's ``Thelen2003Muscle::calcFiberVelocityInfo``).

    At fiber lengths ``L`` [m], MTU lengths ``l_MT`` [m] and activations a [-], ``(..., n_muscles)``: Eq. (1) of the
    module solved for the force–velocity multiplier (:func:`force_velocity_multiplier`),

        f_V = (f_T(ε)/cos α − f_PE(L/L0)) / (a f_L(L/L0)),

    then Thelen's inverse force–velocity curve (Eq. 6–7, OpenSim's linear extensions below f_V = 0 and above
    θ F_len; :func:`muscles.thelen2003.velocity_of_force`) gives ``dL/dt = V_max L0 ṽ(f_V, a)``. Only the lengths
    enter: the MTU rate moves the tendon (:func:`tendon_velocity`), not the fiber directly. OpenSim's handling of its
    singularities, kept here: a is clamped to [minimum_activation, 1] (so a f_L > 0: f_L is a Gaussian), L is
    clamped to at least L_min (so cos α >= cos α_max > 0), and a fiber at or below L_min that would shorten has
    velocity 0 ("fiber state clamped").
    """
    states = _states("fiber_velocity", muscles, check, fiber_length=fiber_length, mtu_length=mtu_length,
                     activation=activation)
    return _fiber_kinetics(muscles, *states)[0]


def fiber_velocity_and_tendon_force(muscles: Thelen2003Arrays, fiber_length, mtu_length, activation, *,
                                    check: bool = True):
    """(dL/dt [m/s], F_T [N]): :func:`fiber_velocity` and the tendon force F0 f_T(ε) at the fiber length read as
    OpenSim reads it (at least L_min), from one evaluation of the muscle: what the right-hand side of a forward
    simulation needs (the fiber's state derivative and the force along the path). Arguments as
    :func:`fiber_velocity`'s."""
    states = _states("fiber_velocity_and_tendon_force", muscles, check, fiber_length=fiber_length,
                     mtu_length=mtu_length, activation=activation)
    kinetics = _fiber_kinetics(muscles, *states)
    return kinetics[0], muscles.F0 * kinetics[5]


def _fiber_kinetics(muscles: Thelen2003Arrays, fiber_length, mtu_length, activation):
    """(dL/dt [m/s], f_V [-], held, L clamped to L_min [m], a clamped [-], f_T [-]) of :func:`fiber_velocity`;
    ``held`` is True where the fiber at L_min would shorten (velocity 0, f_V = 1 there, as OpenSim sets them)."""
    L = fiber_length
    shortest = minimum_fiber_length(muscles.L0, muscles.pennation, muscles.maximum_pennation_angle)
    clamped = np.maximum(L, shortest)
    a = np.clip(activation, muscles.minimum_activation, 1.0)
    fv, f_T = _multiplier_and_tendon(muscles, clamped, mtu_length, a)
    v = muscles.Ldot0 * velocity_of_force(fv, a, muscles.Af, muscles.Flen, muscles.fv_linear_extrap_threshold)
    held = (L <= shortest) & (v <= 0.0)
    return np.where(held, 0.0, v), np.where(held, 1.0, fv), held, clamped, a, f_T


_TINY = np.finfo(float).tiny
"""The smallest normal float: the fiber length below which h/L is not formed (as
:func:`muscles.thelen2003.pennation_angle`)."""


class FiberRates:
    """:func:`fiber_velocity_and_tendon_force` and :func:`muscles.thelen2003.activation_derivative` of fixed muscles,
    their per-muscle constants computed once and every curve in one pass of array arithmetic, without argument
    checks: what the right-hand side of a forward simulation calls thousands of times.

    The equations of :func:`_fiber_kinetics`, with ``L_c = max(L, L_min)`` and ``a_c`` the activation clamped to
    [minimum_activation, 1]:

        cos α = cos asin(min(h/L_c, sin α_max)) (h = L0 sin α0),   ε = (l_MT − L_c cos α)/l_Ts − 1,
        f_T = F_toe (exp(k_toe ε̂/ε_toe) − 1)/(e^{k_toe} − 1) + k_lin max(ε − ε_toe, 0),  ε̂ = ε clipped to [0, ε_toe],
        f_V = (f_T/cos α − f_PE(L_c/L0))/(a_c f_L(L_c/L0)),
        w = (f̂ − 1)/(1 + f̂/A_f) + (1 + 1/A_f) min(f_V, 0)                 f̂ = f_V clipped to [0, 1]
          + (f̌ − 1)/(k (F_len − f̌)) + (dw/df_V at θF_len) max(f_V − θF_len, 0)   f̌ = f_V clipped to [1, θF_len],
        dL/dt = Ldot0 (0.25 + 0.75 a_c) w, and 0 where the fiber is at or below L_min and would shorten:

    each branch of :func:`muscles.thelen2003.tendon_force_strain` and :func:`muscles.thelen2003.velocity_of_force`
    as a sum of clipped terms that vanish outside it (the curves are continuous at their knees). It agrees with the
    reference functions to rounding (tests/test_elastic_tendon.py, every branch); on arm26 a call costs a third of
    theirs.

    Args:
        muscles: the :class:`muscles.thelen2003.Thelen2003Arrays` (n_muscles,).
    """

    def __init__(self, muscles: Thelen2003Arrays):
        m = muscles
        self.muscles = m
        n = len(m.L0)
        self._shortest = minimum_fiber_length(m.L0, m.pennation, m.maximum_pennation_angle)
        self._floor = np.maximum(self._shortest, _TINY)           # L_c, and h/L_c defined where L_min = 0 (α0 = 0)
        self._height = m.L0 * np.sin(m.pennation)
        self._sin_max = np.sin(m.maximum_pennation_angle)
        self._toe = toe_strain(m.FmaxTendonStrain)
        self._toe_rate = TOE_SHAPE / self._toe
        self._toe_scale = np.full(n, TOE_FORCE / math.expm1(TOE_SHAPE))
        self._k_lin = (1.0 - TOE_FORCE) / (m.FmaxTendonStrain - self._toe)
        self._passive_rate = m.KshapePassive / m.FmaxMuscleStrain
        self._passive_scale = np.expm1(m.KshapePassive)
        self._k = _eccentric_gain(m.Af, m.Flen)
        self._top, _, slope_top = _threshold(self._k, m.Flen, m.fv_linear_extrap_threshold)
        self._slope_top = np.where(np.isfinite(slope_top), slope_top, 0.0)   # θ = 1: no extension
        self._floor_slope = 1.0 + 1.0 / m.Af
        self._zero, self._one = np.zeros(n), np.ones(n)
        self._quarter, self._three_quarters = np.full(n, 0.25), np.full(n, 0.75)

    def __call__(self, fiber_length, mtu_length, activation):
        """(dL/dt [m/s], F_T [N]) at fiber lengths L [m], MTU lengths l_MT [m] and activations a [-], (n_muscles,)
        or broadcasting (..., n_muscles), as :func:`fiber_velocity_and_tendon_force` gives them."""
        m, zero, one = self.muscles, self._zero, self._one
        L = np.maximum(fiber_length, self._floor)
        a = np.minimum(np.maximum(activation, m.minimum_activation), one)
        cos = np.cos(np.arcsin(np.minimum(self._height / L, self._sin_max)))
        strain = (mtu_length - L * cos) / m.tendon_length - one
        f_T = (self._toe_scale * np.expm1(self._toe_rate * np.minimum(np.maximum(strain, zero), self._toe))
               + self._k_lin * np.maximum(strain - self._toe, zero))
        stretch = L / m.L0 - one
        f_pe = np.expm1(self._passive_rate * np.maximum(stretch, zero)) / self._passive_scale
        fv = (f_T / cos - f_pe) / (a * np.exp(-(stretch * stretch) / m.KshapeActive))
        concentric = np.minimum(np.maximum(fv, zero), one)
        eccentric = np.minimum(np.maximum(fv, one), self._top)
        w = ((concentric - one) / (one + concentric / m.Af) + self._floor_slope * np.minimum(fv, zero)
             + (eccentric - one) / (self._k * (m.Flen - eccentric))
             + self._slope_top * np.maximum(fv - self._top, zero))
        v = m.Ldot0 * (self._quarter + self._three_quarters * a) * w
        return np.where((fiber_length <= self._shortest) & (v <= zero), zero, v), m.F0 * f_T

    def activation_derivative(self, activation, excitation):
        """da/dt [1/s] at activations a and excitations u [-] (n_muscles,): OpenSim's first-order model as
        :func:`muscles.thelen2003.activation_derivative` gives it (a clamped to [minimum_activation, 1])."""
        m = self.muscles
        a = np.minimum(np.maximum(activation, m.minimum_activation), self._one)
        scale = 0.5 + 1.5 * a
        tau = np.where(excitation > a, m.activation_time_constant * scale, m.deactivation_time_constant / scale)
        return (excitation - a) / tau


def force_velocity_multiplier(muscles: Thelen2003Arrays, fiber_length, mtu_length, activation, *,
                              check: bool = True):
    """f_V = (f_T(ε)/cos α − f_PE) / (a f_L) [-]: the force–velocity multiplier that balances the tendon (Eq. (1)
    solved for f_V) at fiber lengths [m] > 0, MTU lengths [m] and activations a > 0 [-] (used as given)."""
    L, ml, a = _states("force_velocity_multiplier", muscles, check, fiber_length=fiber_length,
                       mtu_length=mtu_length, activation=activation)
    return _multiplier_and_tendon(muscles, L, ml, a)[0]


def _multiplier_and_tendon(muscles: Thelen2003Arrays, L, ml, a):
    """(f_V [-] of :func:`force_velocity_multiplier`, f_T(ε) [-] of the tendon it balances)."""
    l_norm = L / muscles.L0
    cos = np.cos(muscles.pennation_angle(L))
    f_T = _tendon_force_strain((ml - L * cos) / muscles.tendon_length - 1.0, muscles.FmaxTendonStrain)
    active = f_T / cos - passive_force_length(l_norm, muscles.FmaxMuscleStrain, muscles.KshapePassive)
    return active / (a * active_force_length(l_norm, muscles.KshapeActive)), f_T


def tendon_velocity(muscles: Thelen2003Arrays, fiber_length, fiber_velocity, mtu_rate, *, check: bool = True):
    """dl_T/dt = dl_MT/dt − (dL/dt)/cos α [m/s]: the MTU lengthening rate less the fiber's along the tendon (with the
    fixed width L sin α = h, d(L cos α)/dt = (dL/dt)/cos α), at fiber lengths [m] and rates [m/s] and MTU rates
    [m/s], ``(..., n_muscles)``."""
    L, v, rate = _states("tendon_velocity", muscles, check, fiber_length=fiber_length, fiber_velocity=fiber_velocity,
                         mtu_rate=mtu_rate)
    return rate - v / np.cos(muscles.pennation_angle(L))


# --------------------------------------------------------------------------- the MuscleAnalysis quantities

@dataclass(frozen=True)
class MuscleAnalysis:
    """OpenSim's MuscleAnalysis quantities of Thelen2003 muscles with elastic tendons, arrays ``(..., n_muscles)``
    (frames × muscles); fiber lengths below L_min are read as L_min, as OpenSim reads them.

    Attributes:
        fiber_length: L [m].
        pennation_angle: α [rad] (fixed width: L sin α = L0 sin α0).
        tendon_length: l_T = l_MT − L cos α [m].
        tendon_strain: ε = l_T/l_Ts − 1 [-].
        fiber_velocity: dL/dt [m/s], positive lengthening (:func:`fiber_velocity`).
        tendon_velocity: dl_T/dt [m/s] (:func:`tendon_velocity`).
        active_fiber_force: a f_L f_V F0 [N] along the fiber, a clamped to [minimum_activation, 1]; 0 where the fiber
            is held at L_min.
        passive_fiber_force: f_PE F0 [N] along the fiber.
        tendon_force: f_T(ε) F0 [N]; equal to (active + passive)·cos α where the fiber is not held.
    """

    fiber_length: np.ndarray
    pennation_angle: np.ndarray
    tendon_length: np.ndarray
    tendon_strain: np.ndarray
    fiber_velocity: np.ndarray
    tendon_velocity: np.ndarray
    active_fiber_force: np.ndarray
    passive_fiber_force: np.ndarray
    tendon_force: np.ndarray


def muscle_analysis(muscles: Thelen2003Arrays, fiber_length, mtu_length, mtu_rate, activation, *,
                    check: bool = True) -> MuscleAnalysis:
    """The MuscleAnalysis quantities at fiber lengths L [m] (the states), MTU lengths l_MT [m] and lengthening rates
    [m/s] and activations a [-], all broadcasting ``(..., n_muscles)`` (see :class:`MuscleAnalysis` for units)."""
    L, ml, rate, a = _states("muscle_analysis", muscles, check, fiber_length=fiber_length, mtu_length=mtu_length,
                             mtu_rate=mtu_rate, activation=activation)
    v, fv, held, L, a, f_T = _fiber_kinetics(muscles, L, ml, a)
    alpha = muscles.pennation_angle(L)
    l_T = ml - L * np.cos(alpha)
    strain = l_T / muscles.tendon_length - 1.0
    l_norm = L / muscles.L0
    active = np.where(held, 0.0, muscles.F0 * a * active_force_length(l_norm, muscles.KshapeActive) * fv)
    tendon = muscles.F0 * f_T
    return MuscleAnalysis(fiber_length=L, pennation_angle=alpha, tendon_length=l_T, tendon_strain=strain,
                          fiber_velocity=v, tendon_velocity=tendon_velocity(muscles, L, v, rate, check=False),
                          active_fiber_force=active,
                          passive_fiber_force=muscles.F0 * passive_force_length(l_norm, muscles.FmaxMuscleStrain,
                                                                                muscles.KshapePassive),
                          tendon_force=tendon)
