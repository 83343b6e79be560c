"""OpenSim's Thelen2003Muscle: its curves, its pennation model and its activation dynamics.

Thelen (2003), *Adjustment of muscle mechanics model parameters to simulate dynamic contractions
in older adults*, J Biomech Eng 125:70–77, as OpenSim 4.6 implements it (``Thelen2003Muscle``,
``MuscleFixedWidthPennationModel``, ``MuscleFirstOrderActivationDynamicModel``). Written from
the paper's equations and OpenSim's documented behaviour; every curve is checked against OpenSim
4.6 in ``tests/test_thelen2003.py`` when ``opensim`` is installed.

Normalised quantities: fiber length ``l̃ = L/L0``, fiber velocity ``ṽ = L̇/(V_max·L0)`` (positive
lengthening; ``V_max`` = max_contraction_velocity in L0/s, so ``V_max·L0`` is the muscle's ``Ldot0``
[m/s]), tendon strain ``ε = LT/LT_slack − 1``, forces in units of F0.

- Active force–length (Eq. 3): ``f_L(l̃) = exp(−(l̃ − 1)²/γ)``, γ = KshapeActive.
- Passive force–length (Eq. 2): ``f_PE(l̃) = (exp(k_PE (l̃ − 1)/ε0_M) − 1)/(exp(k_PE) − 1)`` for
  l̃ > 1, else 0; k_PE = KshapePassive, ε0_M = FmaxMuscleStrain, so ``f_PE(1 + ε0_M) = 1``.
- Tendon force–strain (Eq. 1): exponential toe ``f_T = F_toe/(e^{k_toe} − 1)·(exp(k_toe ε/ε_toe) − 1)``
  for 0 < ε ≤ ε_toe, then linear ``k_lin (ε − ε_toe) + F_toe``, with k_toe = 3, F_toe = 0.33 and
  ε_toe, k_lin chosen so that the curve is C¹ at ε_toe and ``f_T(ε0_T) = 1`` (ε0_T =
  FmaxTendonStrain): ``ε_toe = 99 ε0_T e³/(166 e³ − 67)``, ``k_lin = 0.67/(ε0_T − ε_toe)``.
- Force–velocity (Eq. 6–7): Thelen gives the velocity as a function of the force multiplier f_V at
  activation a, ``ṽ = (0.25 + 0.75 a)(f_V − 1)/b`` with ``b = 1 + f_V/A_f`` when shortening
  (f_V ≤ 1) and ``b = (2 + 2/A_f)(F_len − f_V)/(F_len − 1)`` when lengthening; A_f = Af, F_len =
  Flen (the eccentric asymptote). OpenSim extends it linearly (tangent to the curve) below f_V = 0
  and above ``θ·F_len`` (θ = fv_linear_extrap_threshold) and clips f_V at 0. Inverted in closed
  form (:func:`force_velocity`) with ``w = ṽ/(0.25 + 0.75 a)``: ``f_V = (1 + w)/(1 − w/A_f)`` for
  −1 < w ≤ 0, ``f_V = (1 + k F_len w)/(1 + k w)`` with ``k = (2 + 2/A_f)/(F_len − 1)`` up to the
  threshold, then the tangent line; 0 for w ≤ −1.
- Fixed-width pennation: the fiber keeps the height ``h = L0 sin α0`` of its parallelogram, so with a
  rigid tendon (length LT_slack) and path length Lp, ``L = √(h² + (Lp − LT)²)``, ``sin α = h/L``
  (α at most maximum_pennation_angle; L at least ``L_min = h/sin α_max``, 0.01·L0 when α_max = 0),
  and ``L̇ = L̇p cos α``. The fiber force reaches the path as ``F cos α``.
- Activation dynamics (Thelen Eq. 1–2 of the activation model): ``da/dt = (u − a)/τ`` with
  ``τ = τ_act (0.5 + 1.5 a)`` when u > a, else ``τ_deact/(0.5 + 1.5 a)``; a clamped to
  [minimum_activation, 1] first.

OpenSim's static optimisation with muscle physiology uses a muscle's active fiber force at full
activation with a rigid tendon, along the tendon (``calcInextensibleTendonActiveFiberForce``):
``F0 f_L(l̃) f_V(ṽ, a = 1) cos α`` (:meth:`Thelen2003Arrays.active_force_along_tendon`), no passive
force. Everything broadcasts: ``(n_muscles,)`` parameters against ``(n_frames, n_muscles)`` states.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
from scipy import special

from muscles.arguments import ArgumentError, fraction, non_negative, positive, real
from muscles.parameters import MuscleParameters, ParameterError

TOE_SHAPE = 3.0
"""k_toe of the tendon's exponential toe region (Thelen 2003, Eq. 1)."""

TOE_FORCE = 0.33
"""F_toe [F0]: the tendon force where the toe region ends and the linear region starts."""

MINIMUM_FIBER_FRACTION = 0.01
"""L_min / L0 of a muscle whose maximum pennation angle is 0 (OpenSim's fixed-width pennation model)."""


@dataclass(frozen=True)
class Thelen2003Parameters:
    """The properties of OpenSim's Thelen2003Muscle beyond the five of every muscle, under OpenSim's
    names; the defaults are OpenSim 4.6's (those a model file may omit).

    Attributes:
        FmaxTendonStrain: ε0_T, tendon strain at F0 [-], > 0 (OpenSim 4.6: 0.04; gait2392: 0.033).
        FmaxMuscleStrain: ε0_M, passive fiber strain at F0 [-], > 0 (0.6).
        KshapeActive: γ, width of the Gaussian active force–length curve [-], > 0 (0.45).
        KshapePassive: k_PE, exponential shape of the passive force–length curve [-], > 0 (5).
        Af: A_f, force–velocity shape factor [-], > 0 (0.25).
        Flen: F_len, eccentric force asymptote [F0], > 1 (1.4).
        fv_linear_extrap_threshold: θ, fraction of F_len above which the force–velocity curve is
            extended linearly [-], in (1/F_len, 1] (0.95; OpenSim asks only > 1/F_len).
        maximum_pennation_angle: α_max [rad], in [0, π/2] (acos 0.1 ≈ 1.4706).
        activation_time_constant: τ_act [s], > 0 (0.015).
        deactivation_time_constant: τ_deact [s], > 0 (0.05).
        minimum_activation: the activation floor of the muscle [-], in [0, 1) (0.01; OpenSim refuses
            less than 0.01); also the lower bound of its control, so of static optimisation.
    """

    FmaxTendonStrain: float = 0.04
    FmaxMuscleStrain: float = 0.6
    KshapeActive: float = 0.45
    KshapePassive: float = 5.0
    Af: float = 0.25
    Flen: float = 1.4
    fv_linear_extrap_threshold: float = 0.95
    maximum_pennation_angle: float = math.acos(0.1)
    activation_time_constant: float = 0.015
    deactivation_time_constant: float = 0.05
    minimum_activation: float = 0.01

    def validate(self, muscle: str) -> None:
        """Raise :class:`ParameterError`, naming ``muscle``, for a value outside its range."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(muscle, f.name, value, "must be a finite number")
        positive = ("FmaxTendonStrain", "FmaxMuscleStrain", "KshapeActive", "KshapePassive", "Af",
                    "activation_time_constant", "deactivation_time_constant")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ParameterError(muscle, name, getattr(self, name), "must be > 0")
        if not self.Flen > 1:
            raise ParameterError(muscle, "Flen", self.Flen, "must be > 1")
        if not 1.0 / self.Flen < self.fv_linear_extrap_threshold <= 1.0:
            raise ParameterError(muscle, "fv_linear_extrap_threshold", self.fv_linear_extrap_threshold,
                                 f"must lie in (1/Flen, 1] = ({1.0 / self.Flen:.6g}, 1]")
        if not 0.0 <= self.maximum_pennation_angle <= math.pi / 2:
            raise ParameterError(muscle, "maximum_pennation_angle", self.maximum_pennation_angle,
                                 "must lie in [0, pi/2] [rad]")
        if not 0.0 <= self.minimum_activation < 1.0:
            raise ParameterError(muscle, "minimum_activation", self.minimum_activation, "must lie in [0, 1)")


PARAMETER_NAMES = tuple(f.name for f in fields(Thelen2003Parameters))
"""The names of :class:`Thelen2003Parameters`, OpenSim's property names, in declaration order."""


# --------------------------------------------------------------------------- curves

def active_force_length(l_norm, KshapeActive):
    """f_L(l̃) = exp(−(l̃ − 1)²/γ) [-] (Thelen Eq. 3): 1 at l̃ = 1."""
    x = np.asarray(l_norm, dtype=float) - 1.0
    return np.exp(-x * x / KshapeActive)


def passive_force_length(l_norm, FmaxMuscleStrain, KshapePassive):
    """f_PE(l̃) [-] (Thelen Eq. 2): 0 up to l̃ = 1, ``(exp(k_PE (l̃ − 1)/ε0_M) − 1)/(exp(k_PE) − 1)``
    above; 1 at l̃ = 1 + ε0_M."""
    stretch = np.maximum(np.asarray(l_norm, dtype=float) - 1.0, 0.0)
    return np.expm1(KshapePassive * stretch / FmaxMuscleStrain) / np.expm1(KshapePassive)


def toe_strain(FmaxTendonStrain):
    """ε_toe = 99 ε0_T e³/(166 e³ − 67) [-]: where the tendon's toe region ends (f_T = F_toe)."""
    e3 = math.exp(TOE_SHAPE)
    return 99.0 * np.asarray(FmaxTendonStrain, dtype=float) * e3 / (166.0 * e3 - 67.0)


def tendon_force_strain(strain, FmaxTendonStrain):
    """f_T(ε) [-] (Thelen Eq. 1): 0 for ε ≤ 0, the exponential toe up to ε_toe, then the line of
    slope ``k_lin = (1 − F_toe)/(ε0_T − ε_toe)``; C¹ at ε_toe and 1 at ε = ε0_T."""
    eps = np.asarray(strain, dtype=float)
    e_toe = toe_strain(FmaxTendonStrain)
    k_lin = (1.0 - TOE_FORCE) / (FmaxTendonStrain - e_toe)
    toe = TOE_FORCE / math.expm1(TOE_SHAPE) * np.expm1(TOE_SHAPE * np.maximum(eps, 0.0) / e_toe)
    return np.where(eps > e_toe, k_lin * (eps - e_toe) + TOE_FORCE, toe)


def _velocity_scale(activation):
    """0.25 + 0.75·a: Thelen's scaling of the maximum contraction velocity with activation (Eq. 6)."""
    return 0.25 + 0.75 * np.asarray(activation, dtype=float)


def _eccentric_gain(Af, Flen):
    """k = (2 + 2/A_f)/(F_len − 1): the eccentric branch reads w = (f_V − 1)/(k (F_len − f_V))."""
    return (2.0 + 2.0 / np.asarray(Af, dtype=float)) / (np.asarray(Flen, dtype=float) - 1.0)


def _threshold(k, Flen, fv_linear_extrap_threshold):
    """(θ F_len, w_θ, dw/df_V at θ F_len): where the linear extension starts on the eccentric branch
    ``w = (f_V − 1)/(k (F_len − f_V))``; w_θ = ∞ (no extension) for θ = 1."""
    Flen = np.asarray(Flen, dtype=float)
    top = fv_linear_extrap_threshold * Flen
    gap = np.maximum(Flen - top, 0.0)
    with np.errstate(divide="ignore"):
        return top, (top - 1.0) / (k * gap), (Flen - 1.0) / (k * gap * gap)


def velocity_of_force(fv, activation, Af, Flen, fv_linear_extrap_threshold):
    """ṽ [-] at the force–velocity multiplier ``fv`` (Thelen Eq. 6–7, OpenSim's linear extensions).

    ``(0.25 + 0.75 a)·w`` with ``w = (f_V − 1)/(1 + f_V/A_f)`` for 0 < f_V ≤ 1, ``(f_V − 1)/(k (F_len −
    f_V))`` for 1 < f_V < θ F_len, and the tangent lines at f_V = 0 and at f_V = θ F_len beyond them.
    """
    fv = np.asarray(fv, dtype=float)
    k = _eccentric_gain(Af, Flen)
    top, w_top, slope_top = _threshold(k, Flen, fv_linear_extrap_threshold)
    concentric = (fv - 1.0) / (1.0 + np.maximum(fv, 0.0) / Af)
    eccentric = (fv - 1.0) / (k * (Flen - np.minimum(fv, top)))
    with np.errstate(invalid="ignore"):         # the extension is not used where θ = 1
        beyond = w_top + slope_top * (fv - top)
    w = np.where(fv <= 0.0, -1.0 + (1.0 + 1.0 / Af) * fv,
                 np.where(fv <= 1.0, concentric, np.where(fv < top, eccentric, beyond)))
    return _velocity_scale(activation) * w


def force_velocity(v_norm, activation, Af, Flen, fv_linear_extrap_threshold):
    """f_V(ṽ, a) [-]: the inverse of :func:`velocity_of_force` in closed form, clipped at 0 (as OpenSim).

    With ``w = ṽ/(0.25 + 0.75 a)``: 0 for w ≤ −1, ``(1 + w)/(1 − w/A_f)`` for −1 < w ≤ 0 (1 at w = 0),
    ``(1 + k F_len w)/(1 + k w)`` for 0 < w < w_θ (tending to F_len), and the tangent line
    ``θ F_len + (w − w_θ)/(dw/df_V)`` above w_θ, where f_V = θ F_len.
    """
    w = np.asarray(v_norm, dtype=float) / _velocity_scale(activation)
    k = _eccentric_gain(Af, Flen)
    top, w_top, slope_top = _threshold(k, Flen, fv_linear_extrap_threshold)
    shortening = (1.0 + np.maximum(w, -1.0)) / (1.0 - np.minimum(w, 0.0) / Af)
    lengthening = (1.0 + k * Flen * np.maximum(w, 0.0)) / (1.0 + k * np.maximum(w, 0.0))
    with np.errstate(invalid="ignore"):         # the extension is not used where w_θ = ∞
        beyond = top + (w - w_top) / slope_top
    return np.where(w <= 0.0, shortening, np.where(w < w_top, lengthening, beyond))


def activation_derivative(a, u, activation_time_constant, deactivation_time_constant, minimum_activation):
    """da/dt [1/s] of OpenSim's first-order activation model at activation ``a`` and excitation ``u``.

    ``(u − a)/τ`` with a clamped to [minimum_activation, 1] and ``τ = τ_act (0.5 + 1.5 a)`` when
    u > a, else ``τ_deact/(0.5 + 1.5 a)`` [s].
    """
    a = np.clip(np.asarray(a, dtype=float), minimum_activation, 1.0)
    u = np.asarray(u, dtype=float)
    tau = np.where(u > a, activation_time_constant * (0.5 + 1.5 * a), deactivation_time_constant / (0.5 + 1.5 * a))
    return (u - a) / tau


def activation_step(a, u, h, activation_time_constant, deactivation_time_constant, minimum_activation, *,
                    check: bool = True):
    """The activation [-] the muscle uses after ``h`` seconds of constant excitation ``u`` from ``a``: the
    exact solution of :func:`activation_derivative`, for activations in [minimum_activation, 1].

    Separating the variables of ``da/dt = (u − a)/τ(a)``, with k = 0.5 + 1.5 u:

    - rising (u > a; τ = τ_act (0.5 + 1.5 a)): x = u − a obeys ``ln x − β x = ln x0 − β x0 − h/(k τ_act)``,
      β = 1.5/k, so ``a(h) = u + W0(z)/β`` with ``z = −β x0 exp(−β x0 − h/(k τ_act))`` (W0: the principal
      branch of Lambert's W; z ≥ −1/e since β x0 < 1 for a0 ≥ 0);
    - falling (u ≤ a; τ = τ_deact/(0.5 + 1.5 a)): ``s = (0.5 + 1.5 a)/(a − u)`` grows as exp(k h/τ_deact),
      written without cancellation as ``a(h) = u + (a0 − u)/(1 + (0.5 + 1.5 a0)(h/τ_deact)·exprel(k h/τ_deact))``
      (exprel(x) = (eˣ − 1)/x), for any real u.

    The model clamps the activation it uses to [minimum_activation, 1] (:func:`activation_derivative`): an
    excitation below the floor (above 1) drives the state under it (over 1), where the activation used stays
    at the floor (at 1); so is the result. (The state below the floor, which OpenSim's clamp then hides and
    which delays a later rise, is not represented.) Times [s]; ``a`` in [minimum_activation, 1], ``u``
    finite, ``h`` >= 0; everything broadcasts. ``check=False`` skips the argument checks.
    """
    if check:
        f = "thelen2003.activation_step"
        minimum_activation = _activation_floor(f, minimum_activation)
        a = _clamped_activation(f, "a", a, minimum_activation)
        u, h = real(f, "u", u), non_negative(f, "h", h, "[s]")
        activation_time_constant = positive(f, "activation_time_constant", activation_time_constant, "[s]")
        deactivation_time_constant = positive(f, "deactivation_time_constant", deactivation_time_constant, "[s]")
    state = _unclamped_step(a, u, h, activation_time_constant, deactivation_time_constant)
    return np.clip(state, minimum_activation, 1.0)


def _unclamped_step(a, u, h, tau_act, tau_deact):
    """The state after h seconds of constant u along the unclamped model (:func:`activation_step`'s formulas)."""
    a, u, h = np.asarray(a, dtype=float), np.asarray(u, dtype=float), np.asarray(h, dtype=float)
    k = 0.5 + 1.5 * u
    rising = u > a
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):   # each branch is used where it holds
        beta = 1.5 / k
        x0 = u - a
        z = np.where(rising, -beta * x0 * np.exp(-beta * x0 - h / (k * tau_act)), 0.0)
        up = u + np.real(special.lambertw(z)) / beta
        ratio = h / tau_deact
        down = u + (a - u) / (1.0 + (0.5 + 1.5 * a) * ratio * special.exprel(k * ratio))
    return np.where(rising, up, down)


def activation_bounds(a_prev, dt, activation_time_constant, deactivation_time_constant, minimum_activation, *,
                      check: bool = True):
    """Bounds [-] on the activation ``dt`` seconds after ``a_prev`` implied by 0 ≤ u ≤ 1 (Modified Static
    Optimization, thesis §5.2, Eq. 5.1, with OpenSim's first-order model): the exact responses
    (:func:`activation_step`) to u = 0 and u = 1, ``(lower, upper)``. Every excitation held in [0, 1] over
    ``dt`` lands between them. ``a_prev`` in [minimum_activation, 1]; times [s]; ``check=False`` skips the
    argument checks."""
    if check:
        f = "thelen2003.activation_bounds"
        minimum_activation = _activation_floor(f, minimum_activation)
        a_prev = _clamped_activation(f, "a_prev", a_prev, minimum_activation)
        dt = non_negative(f, "dt", dt, "[s]")
        activation_time_constant = positive(f, "activation_time_constant", activation_time_constant, "[s]")
        deactivation_time_constant = positive(f, "deactivation_time_constant", deactivation_time_constant, "[s]")
    args = (dt, activation_time_constant, deactivation_time_constant, minimum_activation)
    return (activation_step(a_prev, 0.0, *args, check=False), activation_step(a_prev, 1.0, *args, check=False))


def excitation_from_activation(t, a, activation_time_constant, deactivation_time_constant, minimum_activation):
    """The excitation that produces the activation history ``a`` (inverse of :func:`activation_step`).

    ``u[i]`` is the constant excitation on [t[i], t[i+1]) that carries ``a[i]`` to ``a[i+1]``: the unclamped
    step is increasing in u, so the root is bracketed from u = a[i] (upwards when a rises, downwards when
    it falls) and found to machine precision, every interval at once, by scipy's elementwise root finder.
    A step that ends at the floor is made by every excitation low enough: the largest one is returned (u = a
    when a holds). ``t`` (n,) increasing [s]; ``a`` (n, ...) in [minimum_activation, 1].

    Returns:
        ``u`` of shape ``(n − 1, ...)``. Values outside [0, 1] mean the history is not reachable with a
        physiological excitation.
    """
    f = "thelen2003.excitation_from_activation"
    minimum_activation = _activation_floor(f, minimum_activation)
    t = real(f, "t", t, unit="[s]")
    if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
        raise ArgumentError(f, "t", "must be 1-D, strictly increasing, with at least 2 times", t.shape)
    a = _clamped_activation(f, "a", a, minimum_activation)
    if a.ndim == 0 or len(a) != len(t):
        raise ArgumentError(f, "t", f"must hold one time per row of a ({a.shape[0] if a.ndim else 0} rows)", len(t))
    tau_act = positive(f, "activation_time_constant", activation_time_constant, "[s]")
    tau_deact = positive(f, "deactivation_time_constant", deactivation_time_constant, "[s]")
    h = np.diff(t).reshape((-1,) + (1,) * (a.ndim - 1))
    a0, a1 = a[:-1], a[1:]
    h, tau_act, tau_deact = np.broadcast_arrays(h, tau_act, tau_deact, a0)[:3]
    u = a0.copy()                                   # a step that holds a is made by u = a
    # scipy.optimize costs 0.2 s of start-up (python -X importtime), and only this inverse needs it here
    from scipy.optimize import elementwise

    for moving, up in ((a1 > a0, True), (a1 < a0, False)):
        if not np.any(moving):
            continue
        args = (a0[moving], a1[moving], h[moving], tau_act[moving], tau_deact[moving])
        start = args[0]
        if up:
            bracket = elementwise.bracket_root(_thelen_shortfall, start, start + 1.0, xmin=start, args=args)
        else:
            bracket = elementwise.bracket_root(_thelen_shortfall, start - 1.0, start, xmax=start, args=args)
        root = elementwise.find_root(_thelen_shortfall, bracket.bracket, args=args)
        u[moving] = np.where(bracket.success & root.success, root.x, np.nan)
    return u


def _thelen_shortfall(u, a0, a1, h, tau_act, tau_deact):
    """The unclamped state after h seconds of constant u from a0, minus a1 (increasing in u)."""
    return _unclamped_step(a0, u, h, tau_act, tau_deact) - a1


def _activation_floor(function: str, minimum_activation) -> np.ndarray:
    """``minimum_activation`` as a float array in [0, 1)."""
    return real(function, "minimum_activation", minimum_activation, 0.0, 1.0, high_open=True, unit="[-]")


def _clamped_activation(function: str, name: str, a, floor) -> np.ndarray:
    """``a`` as a float array in [floor, 1] (the activation the model uses: clamped at its floor)."""
    a = fraction(function, name, a)
    below = a < floor
    if np.any(below):
        i = tuple(int(k) for k in np.argwhere(below)[0]) if a.ndim else None
        raise ArgumentError(function, name, "must be at least minimum_activation (the model clamps it there)",
                            float(a[i] if i is not None else a), None if i is None else (i[0] if len(i) == 1 else i))
    return a

# --------------------------------------------------------------------------- fixed-width pennation

def minimum_fiber_length(L0, pennation_at_optimal, maximum_pennation_angle):
    """L_min [m]: the fiber at the maximum pennation angle, ``h/sin α_max`` with h = L0 sin α0;
    0.01·L0 when α_max = 0."""
    L0 = np.asarray(L0, dtype=float)
    height = L0 * np.sin(pennation_at_optimal)
    sin_max = np.sin(maximum_pennation_angle)
    return np.where(sin_max > 0.0, height / np.where(sin_max > 0.0, sin_max, 1.0), MINIMUM_FIBER_FRACTION * L0)


def fiber_length(path_length, tendon_length, L0, pennation_at_optimal, maximum_pennation_angle):
    """Fiber length L = √(h² + (Lp − LT)²) [m] with a rigid tendon, at least L_min (fixed width h = L0 sin α0)."""
    height = np.asarray(L0, dtype=float) * np.sin(pennation_at_optimal)
    along = np.asarray(path_length, dtype=float) - tendon_length
    shortest = minimum_fiber_length(L0, pennation_at_optimal, maximum_pennation_angle)
    L = np.sqrt(height * height + along * along)
    return np.where(along >= shortest * np.cos(maximum_pennation_angle), L, shortest)


def pennation_angle(L, L0, pennation_at_optimal, maximum_pennation_angle):
    """α [rad] of a fiber of length L: ``asin(h/L)``, at most α_max (and α_max at or below L_min);
    0 for a muscle with α0 = 0."""
    L = np.asarray(L, dtype=float)
    height = np.asarray(L0, dtype=float) * np.sin(pennation_at_optimal)
    shortest = minimum_fiber_length(L0, pennation_at_optimal, maximum_pennation_angle)
    sine = height / np.maximum(L, np.finfo(float).tiny)
    angle = np.where((L > shortest) & (sine < np.sin(maximum_pennation_angle)),
                     np.arcsin(np.minimum(sine, 1.0)), maximum_pennation_angle)
    return np.where(np.asarray(pennation_at_optimal) > 0.0, angle, 0.0)


# --------------------------------------------------------------------------- many muscles

@dataclass(frozen=True)
class Thelen2003Arrays:
    """Thelen2003 muscles stacked as ``(n_muscles,)`` arrays: the five muscle parameters (as in
    :class:`muscles.hill.MuscleArrays`: F0 [N], L0 [m], Ldot0 = V_max·L0 [m/s], tendon_length [m],
    pennation α0 [rad]) and the columns of :class:`Thelen2003Parameters`, under their names."""

    F0: np.ndarray
    L0: np.ndarray
    Ldot0: np.ndarray
    tendon_length: np.ndarray
    pennation: np.ndarray
    FmaxTendonStrain: np.ndarray
    FmaxMuscleStrain: np.ndarray
    KshapeActive: np.ndarray
    KshapePassive: np.ndarray
    Af: np.ndarray
    Flen: np.ndarray
    fv_linear_extrap_threshold: np.ndarray
    maximum_pennation_angle: np.ndarray
    activation_time_constant: np.ndarray
    deactivation_time_constant: np.ndarray
    minimum_activation: np.ndarray

    def fiber_length(self, path_length):
        """L [m] (fixed-width pennation, rigid tendon) from path lengths ``(..., n_muscles)`` [m]."""
        return fiber_length(path_length, self.tendon_length, self.L0, self.pennation, self.maximum_pennation_angle)

    def pennation_angle(self, L):
        """α [rad] at fiber lengths ``L`` [m]."""
        return pennation_angle(L, self.L0, self.pennation, self.maximum_pennation_angle)

    def active_force(self, L, Ldot, activation=1.0):
        """``F0·f_L(l̃)·f_V(ṽ, a)`` [N], the active fiber force per unit activation, at fiber lengths ``L``
        [m] and rates ``Ldot`` [m/s], f_V at the activation a clamped to [minimum_activation, 1]; 0 at or
        below L_min. Along the fiber (times cos α along the tendon)."""
        a = np.clip(activation, self.minimum_activation, 1.0)
        f_l = active_force_length(np.asarray(L) / self.L0, self.KshapeActive)
        f_v = force_velocity(np.asarray(Ldot) / self.Ldot0, a, self.Af, self.Flen, self.fv_linear_extrap_threshold)
        shortest = minimum_fiber_length(self.L0, self.pennation, self.maximum_pennation_angle)
        return np.where(np.asarray(L) > shortest, self.F0 * f_l * np.maximum(f_v, 0.0), 0.0)

    def passive_force(self, L):
        """Passive fiber force ``F0·f_PE`` [N] at fiber lengths ``L`` [m]."""
        return self.F0 * passive_force_length(np.asarray(L) / self.L0, self.FmaxMuscleStrain, self.KshapePassive)

    def active_force_along_tendon(self, path_length, path_rate, activation=1.0):
        """``a·F0·f_L·f_V·cos α`` [N] with a rigid tendon from path lengths [m] and rates [m/s]
        ``(..., n_muscles)``: what OpenSim's static optimisation takes as a muscle's force at
        activation a (``calcInextensibleTendonActiveFiberForce``)."""
        L = self.fiber_length(path_length)
        cos = np.cos(self.pennation_angle(L))
        a = np.clip(activation, self.minimum_activation, 1.0)
        return a * self.active_force(L, np.asarray(path_rate) * cos, a) * cos


def thelen2003_arrays(muscles: Sequence[MuscleParameters], thelen: Sequence[Thelen2003Parameters]
                      ) -> Thelen2003Arrays:
    """Stack the parameters of Thelen2003 muscles (``muscles[k]`` with ``thelen[k]``)."""
    muscles, thelen = list(muscles), list(thelen)
    if len(muscles) != len(thelen):
        raise ValueError(f"{len(muscles)} muscles but {len(thelen)} Thelen2003 parameter sets")

    def col(rows, name):
        return np.array([float(getattr(r, name)) for r in rows], dtype=float)

    return Thelen2003Arrays(**{name: col(muscles, name) for name in ("F0", "L0", "Ldot0", "tendon_length",
                                                                      "pennation")},
                            **{name: col(thelen, name) for name in PARAMETER_NAMES})
