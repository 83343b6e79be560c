"""The curves of OpenSim's Millard2012EquilibriumMuscle: smooth piecewise quintic Bézier curves built from the
properties of ``ActiveForceLengthCurve``, ``ForceVelocityCurve``, ``FiberForceLengthCurve`` and
``TendonForceLengthCurve``.

Millard, Uchida, Seth and Delp (2013), *Flexing computational muscle: modeling and simulation of musculotendon
dynamics*, J Biomech Eng 135:021005, as OpenSim 4.6 builds the curves (``SmoothSegmentedFunctionFactory``,
``SegmentedQuinticBezierToolkit``). Written from that construction; every curve is checked against OpenSim 4.6
in ``tests/test_millard2012.py`` when ``opensim`` is installed.

**The segments.** Each curve is a chain of quintic Bézier "corners". A corner joins the point (x0, y0) with slope
s0 to (x1, y1) with slope s1: the two tangent lines meet at (xc, yc) (at the mid-abscissa when s0 = s1), and with
the curviness c the six control points are

    P0 = (x0, y0),   P1 = P2 = (x0, y0) + c (xc − x0, yc − y0),
    P3 = P4 = (x1, y1) + c (xc − x1, yc − y1),   P5 = (x1, y1)

so the segment leaves each end along its tangent line with zero second derivative (the doubled control points):
the chain is C² at its joins. A property curviness k in [0, 1] is used as ``c = 0.1 + 0.8 k``. The point of a
segment at parameter u in [0, 1] is ``(x(u), y(u)) = Σ_k C(5, k) u^k (1 − u)^(5−k) P_k``; x(u) increases in u,
so a curve value at x is y(u) with u the root of x(u) = x (a safeguarded Newton iteration, every x at once);
``dy/dx = y'(u)/x'(u)``, ``d²y/dx² = (y'' x' − y' x'')/x'³``, and the integral from the curve's left end
``∫ y dx = ∫ y(u) x'(u) du`` is a polynomial of degree 10 in u, integrated exactly. Outside its domain a curve
continues along the tangent line at its end.

**The curves** (normalised: fiber length l̃ = L/L0, fiber velocity ṽ = L̇/(V_max L0) with V_max = the muscle's
max_contraction_velocity [L0/s], positive lengthening; tendon length l̃_T = LT/LT_slack; forces in F0):

- Active force–length f_L(l̃) (:func:`active_force_length_curve`): five corners through l̃0 =
  min_norm_active_fiber_length (value minimum_value, flat), the middle of the steep ascending limb, the middle of the
  shallow ascending limb (slope shallow_ascending_slope) that ends at l̃1 = transition_norm_fiber_length, the plateau
  1 at l̃ = 1, the middle of the descending limb, and l̃3 = max_norm_active_fiber_length (minimum_value, flat);
  curviness 1. Flat at minimum_value outside [l̃0, l̃3].
- Force–velocity f_V(ṽ) (:func:`force_velocity_curve`): four corners through (−1, 0) with slope
  concentric_slope_at_vmax, (−0.9, ·) with concentric_slope_near_vmax, (0, 1) with isometric_slope, (0.9, ·) with
  eccentric_slope_near_vmax, (1, max_eccentric_velocity_force_multiplier) with eccentric_slope_at_vmax; concentric
  and eccentric curviness.
- Passive fiber force–length f_PE(l̃) (:func:`fiber_force_length_curve`): two corners from (1 + strain_at_zero_force,
  0), flat, through a low-force point of slope stiffness_at_low_force, to (1 + strain_at_one_norm_force, 1) with slope
  stiffness_at_one_norm_force; 0 below, linear above. Its integral [F0·L0 per unit l̃] is the fiber's stored energy
  in units of F0·L0 (OpenSim's ``calcFiberPotentialEnergy``).
- Tendon force–length f_T(l̃_T) (:func:`tendon_force_length_curve`): two corners from (1, 0), flat, to the toe end
  (1 + ε_toe, norm_force_at_toe_end) where the curve becomes the line of slope stiffness_at_one_norm_force through
  (1 + strain_at_one_norm_force, 1); 0 below l̃_T = 1. Its integral is the tendon's stored energy in F0·LT_slack.

The optional properties default as OpenSim 4.6 fills them: passive stiffness_at_one_norm_force = 2/(ε_1 − ε_0),
stiffness_at_low_force = 0.2, curviness = 0.75 (all three or none); tendon stiffness_at_one_norm_force = 1.375/ε_T,
norm_force_at_toe_end = 2/3, curviness = 0.5 (all three or none).

Property checks raise :class:`~muscles.arguments.ArgumentError` naming the curve's builder and the property; the
evaluation methods check their argument (finite numbers) unless ``check=False``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from muscles.arguments import ArgumentError, real
from muscles.parameters import ParameterError
from muscles.thelen2003 import fiber_length, minimum_fiber_length, pennation_angle

ROOT_EPS = math.sqrt(np.finfo(float).eps)
"""√ε: below this gap two tangent slopes count as parallel, as in OpenSim's corner construction."""

_NEWTON_ITERATIONS = 60
"""At most this many safeguarded Newton steps on x(u) = x (a bisection halves the bracket; 52 reach ε); an entry stops
once |x(u) − x| <= 4ε·max(|x|), and Newton's steps converge quadratically: 4–6 steps on the default curves."""


def _bernstein_to_power() -> np.ndarray:
    """M (6, 6) with ``a = M @ P``: the power-basis coefficients a_m (ascending in u) of a quintic Bézier
    ``Σ_k C(5, k) u^k (1 − u)^(5−k) P_k``, ``a_m = Σ_{k≤m} C(5, k) C(5 − k, m − k) (−1)^(m−k) P_k``."""
    m = np.zeros((6, 6))
    for row in range(6):
        for k in range(row + 1):
            m[row, k] = math.comb(5, k) * math.comb(5 - k, row - k) * (-1.0) ** (row - k)
    return m


_TO_POWER = _bernstein_to_power()


def corner_control_points(x0, y0, slope0, x1, y1, slope1, curviness_scaled, builder="millard2012"):
    """The six control points ``(xs, ys)`` [each (6,)] of the quintic Bézier corner from (x0, y0) with slope
    ``slope0`` to (x1, y1) with ``slope1``, at the scaled curviness c in [0, 1] (module docstring).

    Raises :class:`ArgumentError` (naming ``builder``) when the tangent lines do not make a C-shaped corner:
    their intersection must be nearer to each end than the ends are to each other.
    """
    if abs(slope0 - slope1) > ROOT_EPS:
        xc = (y1 - y0 - x1 * slope1 + x0 * slope0) / (slope0 - slope1)
    else:
        xc = 0.5 * (x0 + x1)
    yc = (xc - x1) * slope1 + y1
    chord = (x1 - x0) ** 2 + (y1 - y0) ** 2
    if not (chord > (xc - x0) ** 2 + (yc - y0) ** 2 and chord > (xc - x1) ** 2 + (yc - y1) ** 2):
        raise ArgumentError(builder, "properties", "must give C-shaped corners (the tangent lines at "
                            f"({x0:g}, {y0:g}) and ({x1:g}, {y1:g}) meet outside the chord)")
    xa, ya = x0 + curviness_scaled * (xc - x0), y0 + curviness_scaled * (yc - y0)
    xb, yb = x1 + curviness_scaled * (xc - x1), y1 + curviness_scaled * (yc - y1)
    return np.array([x0, xa, xa, xb, xb, x1]), np.array([y0, ya, ya, yb, yb, y1])


def scaled_curviness(curviness):
    """c = 0.1 + 0.8 k: the Bézier curviness of a property curviness k in [0, 1]."""
    return 0.1 + 0.8 * curviness


def _horner(coefficients: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Σ_m coefficients[..., m] u^m (coefficients ascending in the power of u, one row per entry of u)."""
    out = coefficients[..., -1].copy()
    for m in range(coefficients.shape[-1] - 2, -1, -1):
        out = out * u + coefficients[..., m]
    return out


def _derivative_coefficients(a: np.ndarray) -> np.ndarray:
    """The coefficients of d/du of the polynomials a[..., :] (ascending powers)."""
    return a[..., 1:] * np.arange(1, a.shape[-1])


@dataclass(frozen=True, eq=False)
class QuinticBezierCurve:
    """A C² chain of quintic Bézier segments y(x), continued linearly beyond its ends (OpenSim's
    ``SmoothSegmentedFunction``).

    Attributes:
        x_points, y_points: (n_segments, 6) control points; x_points[j, 5] == x_points[j + 1, 0].
        end_slopes: dy/dx at the first and the last point (the tangent lines beyond the domain), as given to the
            corners (not recomputed from the control points, which would add rounding to a flat end).
        name: what the curve is (used in argument errors).
    """

    x_points: np.ndarray
    y_points: np.ndarray
    end_slopes: tuple[float, float]
    name: str

    def __post_init__(self):
        ax, ay = self.x_points @ _TO_POWER.T, self.y_points @ _TO_POWER.T
        dax = _derivative_coefficients(ax)
        area = np.array([np.polynomial.polynomial.polyint(np.polynomial.polynomial.polymul(y, dx))
                         for y, dx in zip(ay, dax)])
        whole = area.sum(axis=1)
        day = _derivative_coefficients(ay)
        object.__setattr__(self, "_ax", ax)
        object.__setattr__(self, "_ay", ay)
        object.__setattr__(self, "_dax", dax)
        object.__setattr__(self, "_day", day)
        object.__setattr__(self, "_ddax", _derivative_coefficients(dax))
        object.__setattr__(self, "_dday", _derivative_coefficients(day))
        object.__setattr__(self, "_area", area)
        object.__setattr__(self, "_area_before", np.concatenate(([0.0], np.cumsum(whole)[:-1])))
        object.__setattr__(self, "_ends", self.x_points[:, 5].copy())

    # ---------------------------------------------------------------- the ends
    @property
    def domain(self) -> tuple[float, float]:
        """(x_first, x_last): where the curve is Bézier; linear beyond."""
        return float(self.x_points[0, 0]), float(self.x_points[-1, 5])

    # ---------------------------------------------------------------- x → (segment, u)
    def _locate(self, x: np.ndarray):
        """(segment index, u) of the abscissae x clipped to the domain: x(u) = x by safeguarded Newton."""
        lo_x, hi_x = self.domain
        xc = np.clip(x, lo_x, hi_x)
        seg = np.minimum(np.searchsorted(self._ends, xc, side="left"), len(self._ends) - 1)
        ax, dax = self._ax[seg], self._dax[seg]
        start, end = self.x_points[seg, 0], self.x_points[seg, 5]
        u = (xc - start) / (end - start)
        lo, hi = np.zeros_like(u), np.ones_like(u)
        tol = 4.0 * np.finfo(float).eps * max(abs(lo_x), abs(hi_x), 1.0)
        for _ in range(_NEWTON_ITERATIONS):
            f = _horner(ax, u) - xc
            done = np.abs(f) <= tol
            if np.all(done):
                break
            below = f < 0.0
            lo, hi = np.where(below, u, lo), np.where(below, hi, u)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = u - f / _horner(dax, u)
            inside = (step >= lo) & (step <= hi)        # a Newton step within the bracket, else bisection
            u = np.where(done, u, np.where(inside, step, 0.5 * (lo + hi)))
        return seg, u

    def _argument(self, x, check: bool, method: str) -> np.ndarray:
        return real(f"{self.name}.{method}", "x", x) if check else np.asarray(x, dtype=float)

    # ---------------------------------------------------------------- evaluation
    def value(self, x, *, check: bool = True):
        """y(x) [the curve's unit] at abscissae x (any shape); the tangent line beyond the domain."""
        x = self._argument(x, check, "value")
        seg, u = self._locate(x)
        inside = _horner(self._ay[seg], u)
        (lo, hi), (s_lo, s_hi) = self.domain, self.end_slopes
        y_lo, y_hi = self.y_points[0, 0], self.y_points[-1, 5]
        return np.where(x < lo, y_lo + s_lo * (x - lo), np.where(x > hi, y_hi + s_hi * (x - hi), inside))

    def derivative(self, x, order: int = 1, *, check: bool = True):
        """d^order y/dx^order at x, order 1 or 2 (0 beyond the domain for order 2)."""
        if order not in (1, 2):
            raise ArgumentError(f"{self.name}.derivative", "order", "must be 1 or 2", order)
        x = self._argument(x, check, "derivative")
        seg, u = self._locate(x)
        dx, dy = _horner(self._dax[seg], u), _horner(self._day[seg], u)
        (lo, hi), (s_lo, s_hi) = self.domain, self.end_slopes
        if order == 1:
            return np.where(x < lo, s_lo, np.where(x > hi, s_hi, dy / dx))
        ddx, ddy = _horner(self._ddax[seg], u), _horner(self._dday[seg], u)
        return np.where((x < lo) | (x > hi), 0.0, (ddy * dx - dy * ddx) / dx ** 3)

    def integral(self, x, *, check: bool = True):
        """∫ y dx from the curve's left end x_first to x [unit of y × unit of x]: exact on the Bézier segments,
        the tangent lines' quadratics beyond (negative to the left of x_first where y > 0)."""
        x = self._argument(x, check, "integral")
        seg, u = self._locate(x)
        inside = self._area_before[seg] + _horner(self._area[seg], u)
        (lo, hi), (s_lo, s_hi) = self.domain, self.end_slopes
        y_lo, y_hi = self.y_points[0, 0], self.y_points[-1, 5]
        total = self._area_before[-1] + self._area[-1].sum()
        d_lo, d_hi = x - lo, x - hi
        return np.where(x < lo, y_lo * d_lo + 0.5 * s_lo * d_lo * d_lo,
                        np.where(x > hi, total + y_hi * d_hi + 0.5 * s_hi * d_hi * d_hi, inside))


def _curve(knots, curviness_scaled, name: str, builder: str) -> QuinticBezierCurve:
    """The chain of corners through ``knots`` [(x, y, dy/dx), ...] (one curviness, or one per corner)."""
    c = np.broadcast_to(curviness_scaled, (len(knots) - 1,))
    points = [corner_control_points(*a, *b, ck, builder) for a, b, ck in zip(knots[:-1], knots[1:], c)]
    return QuinticBezierCurve(np.array([p[0] for p in points]), np.array([p[1] for p in points]),
                              (float(knots[0][2]), float(knots[-1][2])), name)


def _check(builder: str, name: str, value: float, ok: bool, requirement: str) -> float:
    if not (math.isfinite(value) and ok):
        raise ArgumentError(builder, name, requirement, value)
    return float(value)


def _curviness(builder: str, name: str, value: float) -> float:
    return _check(builder, name, value, 0.0 <= value <= 1.0, "must lie in [0, 1]")


# --------------------------------------------------------------------------- the four curves

def active_force_length_curve(min_norm_active_fiber_length: float = 0.4441,
                              transition_norm_fiber_length: float = 0.73,
                              max_norm_active_fiber_length: float = 1.8123,
                              shallow_ascending_slope: float = 0.8616,
                              minimum_value: float = 0.1) -> QuinticBezierCurve:
    """f_L(l̃) [-] of OpenSim's ``ActiveForceLengthCurve`` (OpenSim 4.6 defaults), five corners, curviness 1.

    With l̃0 = min, l̃1 = transition, l̃3 = max, the shoulder half-width δ = 0.05 and l̃_s = 1 − δ: the corners join
    (l̃0, y_min, flat) → (l̃0 + (l̃1 − l̃0)/2, y1/2, slope 1.25 y1/(l̃1 − l̃0)) → (l̃1 + (l̃_s − l̃1)/2, (1 + y1)/2,
    shallow slope) → (1, 1, flat) → ((1 + δ + l̃3)/2, 1/2, −1/(l̃3 − 1 − 2δ)) → (l̃3, y_min, flat), with
    y1 = 1 − shallow_ascending_slope (l̃_s − l̃1). Lengths in L0; minimum_value in F0.
    """
    f = "millard2012.active_force_length_curve"
    x0 = _check(f, "min_norm_active_fiber_length", min_norm_active_fiber_length,
                min_norm_active_fiber_length >= 0.0, "must be >= 0")
    x1 = _check(f, "transition_norm_fiber_length", transition_norm_fiber_length,
                transition_norm_fiber_length > x0 + ROOT_EPS and transition_norm_fiber_length < 1.0 - ROOT_EPS,
                "must lie between min_norm_active_fiber_length and 1")
    x3 = _check(f, "max_norm_active_fiber_length", max_norm_active_fiber_length,
                max_norm_active_fiber_length > 1.0 + ROOT_EPS, "must be > 1")
    y_min = _check(f, "minimum_value", minimum_value, 0.0 <= minimum_value < 1.0, "must lie in [0, 1)")
    slope = _check(f, "shallow_ascending_slope", shallow_ascending_slope,
                   0.0 <= shallow_ascending_slope < (1.0 - y_min) / (1.0 - x1),
                   f"must lie in [0, (1 − minimum_value)/(1 − transition_norm_fiber_length)) = "
                   f"[0, {(1.0 - y_min) / (1.0 - x1):.6g})")
    c = scaled_curviness(1.0)
    delta = 0.05
    shoulder = 1.0 - delta
    y1 = 1.0 - slope * (shoulder - x1)
    steep = (x0 + 0.5 * (x1 - x0), 0.5 * y1, 1.25 * y1 / (x1 - x0))
    shallow = (x1 + 0.5 * (shoulder - x1), y1 + 0.5 * (1.0 - y1), slope)
    top = (1.0, 1.0, 0.0)
    falling = ((1.0 + delta) + 0.5 * (x3 - (1.0 + delta)), 0.5, -1.0 / ((x3 - delta) - (1.0 + delta)))
    knots = [(x0, y_min, 0.0), steep, shallow, top, falling, (x3, y_min, 0.0)]
    return _curve(knots, c, "active_force_length", f)


def force_velocity_curve(concentric_slope_at_vmax: float = 0.0, concentric_slope_near_vmax: float = 0.25,
                         isometric_slope: float = 5.0, eccentric_slope_at_vmax: float = 0.0,
                         eccentric_slope_near_vmax: float = 0.15, max_eccentric_velocity_force_multiplier: float = 1.4,
                         concentric_curviness: float = 0.6, eccentric_curviness: float = 0.9) -> QuinticBezierCurve:
    """f_V(ṽ) [-] of OpenSim's ``ForceVelocityCurve`` (OpenSim 4.6 defaults), four corners over ṽ in [−1, 1].

    Knots: (−1, 0) with slope s_C = concentric_slope_at_vmax; (−0.9, 0.05 (s_nC + s_C)) with s_nC =
    concentric_slope_near_vmax; (0, 1) with isometric_slope; (0.9, F_E − 0.05 (s_nE + s_E)) with s_nE =
    eccentric_slope_near_vmax; (1, F_E) with s_E = eccentric_slope_at_vmax, F_E =
    max_eccentric_velocity_force_multiplier [F0]. Slopes in F0 per unit ṽ.
    """
    f = "millard2012.force_velocity_curve"
    fe = _check(f, "max_eccentric_velocity_force_multiplier", max_eccentric_velocity_force_multiplier,
                max_eccentric_velocity_force_multiplier > 1.0, "must be > 1")
    sc = _check(f, "concentric_slope_at_vmax", concentric_slope_at_vmax,
                0.0 <= concentric_slope_at_vmax < 1.0, "must lie in [0, 1)")
    snc = _check(f, "concentric_slope_near_vmax", concentric_slope_near_vmax,
                 sc < concentric_slope_near_vmax <= 1.0, "must lie in (concentric_slope_at_vmax, 1]")
    siso = _check(f, "isometric_slope", isometric_slope, isometric_slope > 1.0, "must be > 1")
    se = _check(f, "eccentric_slope_at_vmax", eccentric_slope_at_vmax,
                0.0 <= eccentric_slope_at_vmax < fe - 1.0,
                "must lie in [0, max_eccentric_velocity_force_multiplier − 1)")
    sne = _check(f, "eccentric_slope_near_vmax", eccentric_slope_near_vmax,
                 se <= eccentric_slope_near_vmax < fe - 1.0,
                 "must lie in [eccentric_slope_at_vmax, max_eccentric_velocity_force_multiplier − 1)")
    cc = scaled_curviness(_curviness(f, "concentric_curviness", concentric_curviness))
    ce = scaled_curviness(_curviness(f, "eccentric_curviness", eccentric_curviness))
    near_c = (-0.9, 0.05 * (snc + sc), snc)
    near_e = (0.9, fe - 0.05 * (sne + se), sne)
    iso = (0.0, 1.0, siso)
    return _curve([(-1.0, 0.0, sc), near_c, iso, near_e, (1.0, fe, se)], [cc, cc, ce, ce], "force_velocity", f)


def _all_or_none(builder: str, given: dict[str, float | None]) -> bool:
    """True when every optional property is given, False when none is; ArgumentError for a mix (as OpenSim)."""
    missing = [name for name, value in given.items() if value is None]
    if missing and len(missing) != len(given):
        raise ArgumentError(builder, missing[0], "must be given with " + ", ".join(
            n for n in given if n not in missing) + " (all optional properties or none)")
    return not missing


def fiber_force_length_curve(strain_at_zero_force: float = 0.0, strain_at_one_norm_force: float = 0.7,
                             stiffness_at_low_force: float | None = None,
                             stiffness_at_one_norm_force: float | None = None,
                             curviness: float | None = None) -> QuinticBezierCurve:
    """f_PE(l̃) [-] of OpenSim's ``FiberForceLengthCurve`` (OpenSim 4.6 defaults), two corners.

    With l̃_0 = 1 + strain_at_zero_force, l̃_1 = 1 + strain_at_one_norm_force, k_1 = stiffness_at_one_norm_force
    (default 2/(ε_1 − ε_0)), k_low = stiffness_at_low_force (default 0.2) and Δ = min(0.1/k_1, 0.1 (l̃_1 − l̃_0)):
    (l̃_0, 0, flat) → (l̃_0 + Δ, k_low Δ/2, k_low) → (l̃_1, 1, k_1); curviness default 0.75. Stiffnesses in F0
    per unit l̃. Its integral is the stored energy in F0·L0.
    """
    f = "millard2012.fiber_force_length_curve"
    e0 = _check(f, "strain_at_zero_force", strain_at_zero_force, True, "must be finite")
    e1 = _check(f, "strain_at_one_norm_force", strain_at_one_norm_force, strain_at_one_norm_force > e0,
                "must be > strain_at_zero_force")
    if _all_or_none(f, {"stiffness_at_low_force": stiffness_at_low_force,
                        "stiffness_at_one_norm_force": stiffness_at_one_norm_force, "curviness": curviness}):
        k1 = _check(f, "stiffness_at_one_norm_force", stiffness_at_one_norm_force,
                    stiffness_at_one_norm_force > 1.0 / (e1 - e0), f"must be > 1/(ε_1 − ε_0) = {1.0 / (e1 - e0):.6g}")
        k_low = _check(f, "stiffness_at_low_force", stiffness_at_low_force,
                       0.0 < stiffness_at_low_force < 1.0 / (e1 - e0), f"must lie in (0, {1.0 / (e1 - e0):.6g})")
        k = _curviness(f, "curviness", curviness)
    else:
        k1, k_low, k = 2.0 / (e1 - e0), 0.2, 0.75
    c = scaled_curviness(k)
    x0, x1 = 1.0 + e0, 1.0 + e1
    delta = min(0.1 / k1, 0.1 * (x1 - x0))
    low = (x0 + delta, k_low * 0.5 * delta, k_low)
    return _curve([(x0, 0.0, 0.0), low, (x1, 1.0, k1)], c, "fiber_force_length", f)


def tendon_force_length_curve(strain_at_one_norm_force: float = 0.049,
                              stiffness_at_one_norm_force: float | None = None,
                              norm_force_at_toe_end: float | None = None,
                              curviness: float | None = None) -> QuinticBezierCurve:
    """f_T(l̃_T) [-] of OpenSim's ``TendonForceLengthCurve`` (OpenSim 4.6 defaults), two corners then a line.

    With ε_T = strain_at_one_norm_force, k = stiffness_at_one_norm_force (default 1.375/ε_T), f_toe =
    norm_force_at_toe_end (default 2/3): the toe ends at l̃_toe = 1 + ε_T + (f_toe − 1)/k on the line of slope k
    through (1 + ε_T, 1); the foot l̃_f = 1 + (l̃_toe − 1)/10; the middle knot lies on the line from the foot to
    the point of that line at force f_toe/2, half-way from the foot. (1, 0, flat) → middle → (l̃_toe, f_toe, k);
    linear beyond; curviness default 0.5. Its integral is the stored energy in F0·LT_slack.
    """
    f = "millard2012.tendon_force_length_curve"
    e_iso = _check(f, "strain_at_one_norm_force", strain_at_one_norm_force, strain_at_one_norm_force > 0.0,
                   "must be > 0")
    if _all_or_none(f, {"stiffness_at_one_norm_force": stiffness_at_one_norm_force,
                        "norm_force_at_toe_end": norm_force_at_toe_end, "curviness": curviness}):
        k_iso = _check(f, "stiffness_at_one_norm_force", stiffness_at_one_norm_force,
                       stiffness_at_one_norm_force > 1.0 / e_iso, f"must be > 1/strain_at_one_norm_force = "
                       f"{1.0 / e_iso:.6g}")
        f_toe = _check(f, "norm_force_at_toe_end", norm_force_at_toe_end, 0.0 < norm_force_at_toe_end < 1.0,
                       "must lie in (0, 1)")
        k = _curviness(f, "curviness", curviness)
    else:
        k_iso, f_toe, k = 1.375 / e_iso, 2.0 / 3.0, 0.5
    c = scaled_curviness(k)
    x_iso = 1.0 + e_iso
    x_toe = (f_toe - 1.0) / k_iso + x_iso
    x_foot = 1.0 + (x_toe - 1.0) / 10.0
    x_half = (0.5 * f_toe - 1.0) / k_iso + x_iso
    slope_half = 0.5 * f_toe / (x_half - x_foot)
    x_mid = x_foot + 0.5 * (x_half - x_foot)
    middle = (x_mid, slope_half * (x_mid - x_foot), slope_half)
    return _curve([(1.0, 0.0, 0.0), middle, (x_toe, f_toe, k_iso)], c, "tendon_force_length", f)


# --------------------------------------------------------------------------- the muscle

@dataclass(frozen=True, eq=False)
class Millard2012Curves:
    """The four curves one Millard2012EquilibriumMuscle uses, after OpenSim's adjustments
    (:func:`millard2012_curves`)."""

    active_force_length: QuinticBezierCurve
    force_velocity: QuinticBezierCurve
    fiber_force_length: QuinticBezierCurve
    tendon_force_length: QuinticBezierCurve


MAXIMUM_PENNATION_ANGLE = math.acos(0.1)
"""OpenSim 4.6's default maximum_pennation_angle of a Millard2012EquilibriumMuscle [rad]."""

MIN_NONZERO_DAMPING = 0.001
"""A fiber_damping below this is OpenSim's undamped ("classic Hill") model; at or above it, the damped one."""


def millard2012_curves(active_force_length: dict | None = None, force_velocity: dict | None = None,
                       fiber_force_length: dict | None = None, tendon_force_length: dict | None = None, *,
                       fiber_damping: float = 0.1, ignore_tendon_compliance: bool = False) -> Millard2012Curves:
    """The curves of a Millard2012EquilibriumMuscle from its curves' properties (dicts of OpenSim's property names;
    None or missing keys: OpenSim 4.6's defaults), adjusted as OpenSim adjusts them when the muscle is finalised:

    - damped model (fiber_damping >= 0.001) or rigid tendon: the active force–length minimum_value becomes 0 and
      the force–velocity slopes at ±V_max become 0 (the defaults are 0 already);
    - undamped model with an elastic tendon: minimum_value is raised to 0.1 and each slope at V_max to half its
      slope near V_max, where they are below (the equilibrium equation needs f_L > 0 and an invertible f_V).
    """
    active = dict(active_force_length or {})
    velocity = dict(force_velocity or {})
    undamped_elastic = fiber_damping < MIN_NONZERO_DAMPING and not ignore_tendon_compliance
    fields = {"concentric": ("concentric_slope_at_vmax", "concentric_slope_near_vmax", 0.25),
              "eccentric": ("eccentric_slope_at_vmax", "eccentric_slope_near_vmax", 0.15)}
    if undamped_elastic:
        active["minimum_value"] = max(active.get("minimum_value", 0.1), 0.1)
        for at, near, near_default in fields.values():
            velocity[at] = max(velocity.get(at, 0.0), 0.5 * velocity.get(near, near_default))
    else:
        active["minimum_value"] = 0.0
        for at, _, _ in fields.values():
            velocity[at] = 0.0
    return Millard2012Curves(active_force_length_curve(**active), force_velocity_curve(**velocity),
                             fiber_force_length_curve(**(fiber_force_length or {})),
                             tendon_force_length_curve(**(tendon_force_length or {})))


@dataclass(frozen=True, eq=False)
class Millard2012Arrays:
    """Millard2012EquilibriumMuscles with rigid tendons, stacked as ``(n_muscles,)`` arrays: the five muscle
    parameters (as in :class:`muscles.hill.MuscleArrays`: F0 [N], L0 [m], Ldot0 = V_max·L0 [m/s], tendon_length =
    LT_slack [m], pennation α0 [rad]), maximum_pennation_angle [rad], minimum_activation [-], and each muscle's
    :class:`Millard2012Curves`. The pennation model is OpenSim's fixed-width one (as Thelen2003's:
    :func:`muscles.thelen2003.fiber_length`, :func:`muscles.thelen2003.pennation_angle`)."""

    F0: np.ndarray
    L0: np.ndarray
    Ldot0: np.ndarray
    tendon_length: np.ndarray
    pennation: np.ndarray
    maximum_pennation_angle: np.ndarray
    minimum_activation: np.ndarray
    curves: tuple[Millard2012Curves, ...]

    def _each(self, curve: str, x, method: str = "value") -> np.ndarray:
        """The muscles' ``curve`` (its ``method``) at normalised arguments x ``(..., n_muscles)``, column k by
        muscle k's curve; the muscles that share one curve object are evaluated together."""
        x = np.asarray(x, dtype=float)
        out = np.empty(np.broadcast_shapes(x.shape, self.F0.shape))
        x = np.broadcast_to(x, out.shape)
        groups: dict[int, list[int]] = {}
        for k, c in enumerate(self.curves):
            groups.setdefault(id(getattr(c, curve)), []).append(k)
        for columns in groups.values():
            shared = getattr(getattr(self.curves[columns[0]], curve), method)
            out[..., columns] = shared(x[..., columns], check=False)
        return out

    def minimum_fiber_length(self) -> np.ndarray:
        """L_min [m]: the larger of min_norm_active_fiber_length·L0 and the pennation model's shortest fiber
        (OpenSim's ``getMinimumFiberLength``); the fiber produces no active force at or below it."""
        active = np.array([c.active_force_length.domain[0] for c in self.curves]) * self.L0
        return np.maximum(active, minimum_fiber_length(self.L0, self.pennation, self.maximum_pennation_angle))

    def fiber_length(self, path_length):
        """L [m] (fixed-width pennation, rigid tendon) from path lengths ``(..., n_muscles)`` [m]."""
        return fiber_length(path_length, self.tendon_length, self.L0, self.pennation, self.maximum_pennation_angle)

    def pennation_angle(self, L):
        """α [rad] at fiber lengths ``L`` [m]."""
        return pennation_angle(L, self.L0, self.pennation, self.maximum_pennation_angle)

    def active_force(self, L, Ldot):
        """``F0·f_L(L/L0)·f_V(L̇/Ldot0)`` [N], the active fiber force at full activation, at fiber lengths ``L``
        [m] and rates ``Ldot`` [m/s]; 0 at or below L_min. Along the fiber."""
        L = np.asarray(L, dtype=float)
        force = self.F0 * self._each("active_force_length", L / self.L0) * self._each("force_velocity",
                                                                                    np.asarray(Ldot) / self.Ldot0)
        return np.where(L > self.minimum_fiber_length(), force, 0.0)

    def passive_force(self, L):
        """Passive elastic fiber force ``F0·f_PE(L/L0)`` [N] at fiber lengths ``L`` [m] (no damping)."""
        return self.F0 * self._each("fiber_force_length", np.asarray(L, dtype=float) / self.L0)

    def fiber_energy(self, L):
        """Energy stored in the passive fiber [J] at fiber lengths ``L`` [m]: ``F0·L0·∫ f_PE dl̃``
        (OpenSim's fiber potential energy)."""
        return self.F0 * self.L0 * self._each("fiber_force_length", np.asarray(L, dtype=float) / self.L0, "integral")

    def _rigid_tendon_fiber(self, path_length, path_rate):
        """(L [m], α [rad], L̇ [m/s]) of rigid-tendon fibers at path lengths and rates."""
        L = self.fiber_length(path_length)
        alpha = self.pennation_angle(L)
        return L, alpha, np.asarray(path_rate, dtype=float) * np.cos(alpha)

    def active_force_along_tendon(self, path_length, path_rate, activation=1.0):
        """``a·F0·f_L·f_V·cos α`` [N] with a rigid tendon, from path lengths [m] and rates [m/s]
        ``(..., n_muscles)``, a clamped to [minimum_activation, 1]: the active fiber force along the tendon."""
        L, alpha, Ldot = self._rigid_tendon_fiber(path_length, path_rate)
        a = np.clip(activation, self.minimum_activation, 1.0)
        return a * self.active_force(L, Ldot) * np.cos(alpha)

    def opensim_active_force_along_tendon(self, path_length, path_rate, activation=1.0):
        """What OpenSim 4.6's ``Millard2012EquilibriumMuscle::calcInextensibleTendonActiveFiberForce`` returns
        [N] (its static optimisation's muscle force at activation a): :meth:`active_force_along_tendon` except
        that OpenSim evaluates the pennation angle at the *normalised* fiber length, ``cos(asin(L0 sin α0 /
        (L/L0)))`` (its ``calcActiveFiberForceAlongTendon`` passes lceN to the pennation model), so for
        L0 ≠ 1 m the projection differs from the fiber's own cos α; reproduced here for parity."""
        L, _, Ldot = self._rigid_tendon_fiber(path_length, path_rate)
        a = np.clip(activation, self.minimum_activation, 1.0)
        alpha = self.pennation_angle(L / self.L0)
        return a * self.active_force(L, Ldot) * np.cos(alpha)


def millard2012_arrays(muscles, curves, maximum_pennation_angle=MAXIMUM_PENNATION_ANGLE, minimum_activation=0.01
                       ) -> Millard2012Arrays:
    """Stack Millard2012 muscles: ``muscles[k]`` (a :class:`muscles.parameters.MuscleParameters`) with
    ``curves[k]`` (:class:`Millard2012Curves`); the angle [rad] and the floor [-] broadcast to every muscle."""
    muscles, curves = list(muscles), tuple(curves)
    if len(muscles) != len(curves):
        raise ValueError(f"{len(muscles)} muscles but {len(curves)} Millard2012 curve sets")
    n = len(muscles)

    def col(name):
        return np.array([float(getattr(m, name)) for m in muscles], dtype=float)

    return Millard2012Arrays(col("F0"), col("L0"), col("Ldot0"), col("tendon_length"), col("pennation"),
                             np.broadcast_to(np.asarray(maximum_pennation_angle, dtype=float), (n,)).copy(),
                             np.broadcast_to(np.asarray(minimum_activation, dtype=float), (n,)).copy(), curves)


CURVE_PROPERTIES = {
    "ActiveForceLengthCurve": ("min_norm_active_fiber_length", "transition_norm_fiber_length",
                               "max_norm_active_fiber_length", "shallow_ascending_slope", "minimum_value"),
    "ForceVelocityCurve": ("concentric_slope_at_vmax", "concentric_slope_near_vmax", "isometric_slope",
                           "eccentric_slope_at_vmax", "eccentric_slope_near_vmax",
                           "max_eccentric_velocity_force_multiplier", "concentric_curviness", "eccentric_curviness"),
    "FiberForceLengthCurve": ("strain_at_zero_force", "strain_at_one_norm_force", "stiffness_at_low_force",
                              "stiffness_at_one_norm_force", "curviness"),
    "TendonForceLengthCurve": ("strain_at_one_norm_force", "stiffness_at_one_norm_force", "norm_force_at_toe_end",
                               "curviness"),
}
"""The curves of a Millard2012EquilibriumMuscle and their properties, under OpenSim's names (the builders'
keyword arguments: :func:`active_force_length_curve`, :func:`force_velocity_curve`,
:func:`fiber_force_length_curve`, :func:`tendon_force_length_curve`)."""


@dataclass(frozen=True)
class Millard2012Parameters:
    """The properties of OpenSim's Millard2012EquilibriumMuscle beyond the five of every muscle, under OpenSim's
    names; the defaults are OpenSim 4.6's.

    Attributes:
        fiber_damping: β, the fiber damping [F0 per unit ṽ] (0.1); below 0.001 OpenSim uses its undamped model. It
            decides how OpenSim adjusts the curves (:func:`millard2012_curves`); a rigid tendon has no damping force.
        ignore_tendon_compliance: OpenSim's flag (False); with False and no damping the curves are adjusted for
            the undamped elastic model. The tendon of the static optimisation is rigid either way.
        maximum_pennation_angle: α_max [rad], in [0, π/2) (acos 0.1).
        minimum_activation: the activation floor [-], in [0, 1) (0.01).
        activation_time_constant, deactivation_time_constant: [s], > 0 (0.01, 0.04).
        ActiveForceLengthCurve, ForceVelocityCurve, FiberForceLengthCurve, TendonForceLengthCurve: the properties
            given for each curve, ``((name, value), ...)`` sorted by name (:data:`CURVE_PROPERTIES`); the rest are
            OpenSim's defaults.
    """

    fiber_damping: float = 0.1
    ignore_tendon_compliance: bool = False
    maximum_pennation_angle: float = MAXIMUM_PENNATION_ANGLE
    minimum_activation: float = 0.01
    activation_time_constant: float = 0.01
    deactivation_time_constant: float = 0.04
    ActiveForceLengthCurve: tuple[tuple[str, float], ...] = ()
    ForceVelocityCurve: tuple[tuple[str, float], ...] = ()
    FiberForceLengthCurve: tuple[tuple[str, float], ...] = ()
    TendonForceLengthCurve: tuple[tuple[str, float], ...] = ()

    def curves(self) -> Millard2012Curves:
        """The muscle's four curves, adjusted as OpenSim adjusts them (:func:`millard2012_curves`); raises
        :class:`ArgumentError` naming the property that is out of bounds. Equal parameters give the same
        (cached) curve objects, which :class:`Millard2012Arrays` evaluates together."""
        return _cached_curves(self)

    def validate(self, muscle: str) -> None:
        """Raise :class:`~muscles.parameters.ParameterError`, naming ``muscle``, for a value outside its range."""
        checks = (("fiber_damping", self.fiber_damping >= 0.0, "must be >= 0"),
                  ("maximum_pennation_angle", 0.0 <= self.maximum_pennation_angle < math.pi / 2,
                   "must lie in [0, pi/2) [rad]"),
                  ("minimum_activation", 0.0 <= self.minimum_activation < 1.0, "must lie in [0, 1)"),
                  ("activation_time_constant", self.activation_time_constant > 0.0, "must be > 0 [s]"),
                  ("deactivation_time_constant", self.deactivation_time_constant > 0.0, "must be > 0 [s]"))
        for name, ok, requirement in checks:
            value = getattr(self, name)
            if isinstance(value, bool) or not math.isfinite(value) or not ok:
                raise ParameterError(muscle, name, value, requirement)
        for curve, names in CURVE_PROPERTIES.items():
            unknown = [k for k, _ in getattr(self, curve) if k not in names]
            if unknown:
                raise ParameterError(muscle, f"{curve}.{unknown[0]}", None, "is not a property of " + curve +
                                     " (" + ", ".join(names) + ")")
        try:
            self.curves()
        except ArgumentError as exc:
            curve = {"active_force_length_curve": "ActiveForceLengthCurve", "force_velocity_curve":
                     "ForceVelocityCurve", "fiber_force_length_curve": "FiberForceLengthCurve",
                     "tendon_force_length_curve": "TendonForceLengthCurve"}[exc.function.split(".")[-1]]
            raise ParameterError(muscle, f"{curve}.{exc.argument}", exc.value, exc.requirement) from None


@functools.lru_cache(maxsize=256)
def _cached_curves(p: Millard2012Parameters) -> Millard2012Curves:
    """:meth:`Millard2012Parameters.curves`, built once per distinct parameters."""
    return millard2012_curves(dict(p.ActiveForceLengthCurve), dict(p.ForceVelocityCurve),
                              dict(p.FiberForceLengthCurve), dict(p.TendonForceLengthCurve),
                              fiber_damping=p.fiber_damping, ignore_tendon_compliance=p.ignore_tendon_compliance)


def millard2012_parameter_arrays(muscles, parameters) -> Millard2012Arrays:
    """Stack Millard2012 muscles: ``muscles[k]`` (:class:`muscles.parameters.MuscleParameters`) with
    ``parameters[k]`` (:class:`Millard2012Parameters`)."""
    parameters = list(parameters)
    return millard2012_arrays(muscles, [p.curves() for p in parameters],
                              [p.maximum_pennation_angle for p in parameters],
                              [p.minimum_activation for p in parameters])
