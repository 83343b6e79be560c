"""Exact step of the three-compartment fatigue model of one muscle at a constant target load (§2.2.3).

One muscle with fiber types k = 1..K in recruitment order: shares p_k [-] (Σ p_k = 1), rates F_k,
R_k, LD_k, LR_k [1/s], compartments MA_k, MR_k, MF_k as fractions of the whole muscle [-], time [s].
With the target load TL [-] held over the step, the compartments obey

    dMR_k/dt = −C_k + R_k·MF_k                                   (Eq. 2.14)
    dMA_k/dt =  C_k − F_k·MA_k                                   (Eq. 2.15)
    MF_k = p_k − MA_k − MR_k                                     (Eq. 2.16 follows from the sum)

with the controller of Eq. 2.17 in normalised units (MODEL.md §3). With cap_j the ceiling of type j
(p_j for the ``"share"`` ceiling, MA_j + MR_j for ``"capacity"``) and T_k = TL − Σ_{j<k} cap_j the
load left for type k (its target TL_k = clip(T_k, 0, cap_k); the last type has no cap), each type
is in one of five modes, in each of which C_k is affine in the state:

    zero       T_k < 0                        C_k = −LR_k·MA_k          (not recruited: TL_k = 0)
    capped     T_k > cap_k (not the last)     C_k =  LD_k·MR_k          (TL_k = cap_k ≥ MA_k + MR_k)
    relax      TL_k ≤ MA_k                    C_k =  LR_k·(T_k − MA_k)
    develop    MA_k < TL_k ≤ MA_k + MR_k      C_k =  LD_k·(T_k − MA_k)
    saturate   TL_k > MA_k + MR_k             C_k =  LD_k·MR_k

C_k is continuous across the modes, so the field is piecewise affine and continuous in the reduced
state y = [MA_1..MA_K, MR_1..MR_K]. For a fixed combination of modes, z = [y, 1] obeys z' = A·z and
z(t) = exp(A·t)·z(0) (:func:`scipy.linalg.expm`); the region of the combination is bounded by affine
faces g·z ≥ 0. :func:`compartments_after` probes the trajectory at intervals short against 1/‖A‖,
finds the first face crossing by Brent's method (:func:`scipy.optimize.brentq`) on g·exp(A·t)·z(0),
and restarts there in the next combination, ties on a face broken by the direction of motion. The
result is exact to rounding for any step length (~1e-14; ~1e-13 for steps hundreds of times longer
than 1/LD). In the ``"share"`` mode the types' targets are constants and each type may be solved
alone; in the ``"capacity"`` mode they depend on the state and the whole muscle is one system.

A muscle of one fiber type (p = 1) that provably keeps its mode over the step takes a closed-form
2×2 shortcut, :func:`one_type_compartments_after`: with y = [MA, MR] and the gain L (LR relaxing,
LD developing) the field is y' = A·y + b·TL + c with A independent of TL,

    relax, develop   A = [[−L−F, 0], [L−R, −R]],    b = [L, −L],  c = [0, R]
    saturate         A = [[−F, LD], [−R, −LD−R]],   b = [0, 0],   c = [0, R]

so y(dt) = E·y(0) + Φ·(b·TL + c) with E = exp(A·dt) and Φ = A⁻¹(E − I), both from one exponential
of [[A, I], [0, 0]]·dt (no cancellation), cached per (rates, mode, dt). MA(t) is one exponential
(monotone) and RC(t) = MA + MR a constant plus two real exponentials, so RC − TL has at most one
extremum in the step: the mode holds over the whole step if it holds at both ends and
RC' = −F·MA + R·MF does not change sign towards the boundary (a complex pair, in the saturated field
when (F − LD − R)² < 4·R·LD, is left to the piecewise solver).

Both functions check their arguments (:class:`~muscles.arguments.ArgumentError` naming the
argument): compartments finite, >= 0 and MA + MR within the share (:data:`SUM_TOLERANCE`), TL in
[0, 1], dt > 0, rates >= 0; :func:`muscles.fatigue.advance`, which checked its own arguments, calls
them with ``check=False``.
"""

from __future__ import annotations

import enum
import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from muscles.arguments import ArgumentError, fraction, non_negative, one_of, positive, real

SUM_TOLERANCE = 1e-9
"""How far [-] the compartments of a fiber type may sum from its share p_k, and a compartment may
fall below 0, in a state given to the checked functions. The exact step keeps the sums to ~1e-16 per
step (the tests find 1e-12 after random histories); 1e-9 of a muscle's motor units matters to no
force. A state read back from a table written with fewer digits must be renormalised first."""

CEILINGS: tuple[str, ...] = ("share", "capacity")
"""The recruitment ceilings (:mod:`muscles.fatigue`)."""


@dataclass(frozen=True)
class TypeRates:
    """The fiber types of one muscle over one step, in recruitment order, as ``(K,)`` arrays.

    Attributes:
        share: p_k, fraction of the muscle's motor units of each type [-].
        F: fatigue rates [1/s].
        R: recovery rates over the step [1/s] (any rest recovery already applied).
        LD: development (recruitment) gains of the controller [1/s].
        LR: relaxation gains of the controller [1/s].
    """

    share: np.ndarray
    F: np.ndarray
    R: np.ndarray
    LD: np.ndarray
    LR: np.ndarray


def compartments_after(MA: np.ndarray, MR: np.ndarray, target: float, dt: float, rates: TypeRates,
                       ceiling: str, *, check: bool = True) -> np.ndarray:
    """The compartments of one muscle after ``dt`` seconds at constant target load (exact).

    Args:
        MA, MR: ``(K,)`` active and resting fractions at the start of the step [-].
        target: the target load TL of these types [-], in [0, 1].
        dt: step [s], > 0, of any length.
        rates: the types' shares and rates.
        ceiling: ``"share"`` or ``"capacity"``, the recruitment ceiling (see the module docstring).
        check: check the arguments (default); False skips the checks.

    Returns:
        ``(3, K)`` array, rows MA, MR, MF [-]: non-negative, each column summing to p_k to ~1e-16.
    """
    if check:
        MA, MR = _checked_types("compartments_after", MA, MR, target, dt, rates)
        one_of("compartments_after", "ceiling", ceiling, CEILINGS)
    system = _PiecewiseAffineSystem(target, rates, ceiling)
    y = system.solve(np.concatenate([MA, MR]), dt)
    K, p = len(rates.share), rates.share
    M = np.maximum(np.stack([y[:K], y[K:], p - y[:K] - y[K:]]), 0.0)
    M *= p / M.sum(axis=0)
    return M


def _checked_types(function: str, MA, MR, target, dt, rates) -> tuple[np.ndarray, np.ndarray]:
    """Check the arguments of :func:`compartments_after`; (MA, MR) as float arrays."""
    if not isinstance(rates, TypeRates):
        raise ArgumentError(function, "rates", "must be a TypeRates", type(rates).__name__)
    share = real(function, "rates.share", rates.share, 0.0, 1.0, unit="[-]")
    if share.ndim != 1:
        raise ArgumentError(function, "rates.share", "must be one share per fiber type, shape (K,)", share.shape)
    if share.sum() > 1.0 + SUM_TOLERANCE:
        raise ArgumentError(function, "rates.share", "must sum to at most 1", float(share.sum()))
    for name in ("F", "R", "LD", "LR"):
        if non_negative(function, f"rates.{name}", getattr(rates, name), "[1/s]").shape != share.shape:
            raise ArgumentError(function, f"rates.{name}", f"must have the shape {share.shape} of rates.share",
                                np.shape(getattr(rates, name)))
    MA, MR = real(function, "MA", MA), real(function, "MR", MR)
    for name, x in (("MA", MA), ("MR", MR)):
        if x.shape != share.shape:
            raise ArgumentError(function, name, f"must have the shape {share.shape} of rates.share", x.shape)
    _check_compartments(function, MA, MR, share)
    fraction(function, "target", target)
    positive(function, "dt", dt, "[s]")
    return MA, MR


def _check_compartments(function: str, MA: np.ndarray, MR: np.ndarray, share: np.ndarray) -> None:
    """MA, MR >= 0 and MA + MR <= share, each within :data:`SUM_TOLERANCE` (MF = share − MA − MR >= 0)."""
    for name, x in (("MA", MA), ("MR", MR)):
        if np.any(x < -SUM_TOLERANCE):
            raise ArgumentError(function, name, f"must be >= 0 [-] (within {SUM_TOLERANCE:g})", float(x.min()))
    over = MA + MR - share
    if np.any(over > SUM_TOLERANCE):
        k = int(np.argmax(over))
        raise ArgumentError(function, "MA + MR", f"must not exceed the share {share[k]:g} of fiber type {k} "
                            f"(MF = share − MA − MR >= 0, within {SUM_TOLERANCE:g})", float(MA[k] + MR[k]))


def _scalar(function: str, name: str, x: np.ndarray) -> float:
    """``x`` as a Python float, if it is a single number."""
    if x.ndim != 0:
        raise ArgumentError(function, name, "must be a single number", x.shape)
    return float(x)


class _Mode(enum.Enum):
    """The mode of a fiber type's controller (see the module docstring)."""

    ZERO = enum.auto()
    CAPPED = enum.auto()
    RELAX = enum.auto()
    DEVELOP = enum.auto()
    SATURATE = enum.auto()
    RELAX_OR_DEVELOP = enum.auto()      # one-type shortcut with LR = LD: one field on both sides of TL = MA


# ---------------------------------------------------------------------------- one fiber type

_REGIME_MARGIN = 1e-9
"""How far [-] inside a mode the one-type shortcut must start and end; nearer a boundary, the piecewise solver."""


def one_type_compartments_after(MA: float, MR: float, target: float, dt: float, F: float, R: float, LD: float,
                                LR: float, *, check: bool = True) -> tuple[float, float, float] | None:
    """(MA, MR, MF) [-] of a one-type muscle (p = 1) after ``dt`` [s] if it keeps its mode, else None.

    ``target`` is TL [-]; ``F``, ``R`` (over the step), ``LD``, ``LR`` its rates [1/s]. Scalar
    Python floats: for the handful of muscles of a limb, several times faster than numpy on arrays.
    None also where the state lies within 1e-9 of a mode boundary, where the saturated field
    oscillates, or where R = 0: :func:`compartments_after` takes those. ``check=False`` skips the
    argument checks (:func:`muscles.fatigue.advance` calls it so, once per muscle and step).
    """
    if check:
        f = "one_type_compartments_after"
        for name, value in (("F", F), ("R", R), ("LD", LD), ("LR", LR)):
            _scalar(f, name, non_negative(f, name, value, "[1/s]"))
        MA, MR = _scalar(f, "MA", real(f, "MA", MA)), _scalar(f, "MR", real(f, "MR", MR))
        _check_compartments(f, np.array([MA]), np.array([MR]), np.ones(1))
        _scalar(f, "target", fraction(f, "target", target))
        _scalar(f, "dt", positive(f, "dt", dt, "[s]"))
    margin = _REGIME_MARGIN
    if R <= 0.0:
        return None
    if LR == LD and target < MA + MR - margin:
        mode, gain = _Mode.RELAX_OR_DEVELOP, LD
    elif target < MA - margin:
        mode, gain = _Mode.RELAX, LR
    elif MA + margin < target < MA + MR - margin:
        mode, gain = _Mode.DEVELOP, LD
    elif target > MA + MR + margin or (target >= MA + MR and F * MA > R * (1.0 - MA - MR)):
        mode, gain = _Mode.SATURATE, LD         # saturated, or leaving the boundary into it
    else:
        return None                             # on or near a boundary
    saturate = mode is _Mode.SATURATE
    if saturate and (F - LD - R) ** 2 < 4.0 * R * LD:
        return None                             # oscillating saturated field
    (e00, e01, e10, e11), (p00, p01, p10, p11) = _one_type_propagators(F, R, gain, saturate, dt)
    d0, d1 = (0.0, R) if saturate else (gain * target, R - gain * target)
    y0 = e00 * MA + e01 * MR + p00 * d0 + p01 * d1
    y1 = e10 * MA + e11 * MR + p10 * d0 + p11 * d1
    rc = y0 + y1
    rc_rate0, rc_rate1 = R * (1.0 - MA - MR) - F * MA, R * (1.0 - rc) - F * y0
    if mode is _Mode.RELAX:
        holds = target < y0 - margin
    elif saturate:
        holds = target > rc + margin and not (rc_rate0 > 0.0 > rc_rate1)
    else:
        holds = target < rc - margin and not (rc_rate0 < 0.0 < rc_rate1)
        holds = holds and (mode is _Mode.RELAX_OR_DEVELOP or y0 + margin < target)
    if not holds or y0 < -1e-15 or y1 < -1e-15 or rc > 1.0 + 1e-15:
        return None
    # clipped and scaled to sum to 1 as compartments_after does: rounding must not push MA + MR
    # above 1, or an idle muscle (MA = 0, MR = 1) would fail the RC' test next step
    MA, MR, MF = max(y0, 0.0), max(y1, 0.0), max(1.0 - y0 - y1, 0.0)
    scale = 1.0 / (MA + MR + MF)
    return MA * scale, MR * scale, MF * scale


@functools.lru_cache(maxsize=4096)
def _one_type_propagators(F: float, R: float, gain: float, saturate: bool,
                          dt: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """E = exp(A·dt) and Φ = A⁻¹(E − I) of the one-type field, each flattened row by row.

    Cached: a study meets a few (rates, mode, dt) over thousands of frames.
    """
    if saturate:
        A = np.array([[-F, gain], [-R, -gain - R]])
    else:
        A = np.array([[-gain - F, 0.0], [gain - R, -R]])
    augmented = np.zeros((4, 4))            # exp([[A, I], [0, 0]]·dt) = [[E, Φ], [0, I]]
    augmented[:2, :2], augmented[:2, 2:] = A, np.eye(2)
    X = scipy.linalg.expm(augmented * dt)
    return tuple(X[:2, :2].ravel().tolist()), tuple(X[:2, 2:].ravel().tolist())


# ---------------------------------------------------------------------------- the piecewise solver
#
# Affine expressions of y are vectors of length 2K+1 (last entry: the constant), so an expression e
# evaluates as e @ z with z = [y, 1].

@dataclass(frozen=True)
class _Face:
    """A face of a mode region: ``inside · boundaries[boundary][fiber_type] @ z ≥ 0`` within it."""

    fiber_type: int
    boundary: str
    inside: int


_VALUE_TOL = 1e-14          # |e·z| below this: z lies on the boundary e, its side is the direction of motion
_DETECT_TOL = 1e-13         # a probe this far outside a face has left the region
_MAX_SEGMENTS = 64
_ROOT_XTOL = 1e-15          # [s], with brentq's smallest relative tolerance 4·eps


class _PiecewiseAffineSystem:
    """The compartment dynamics of one muscle at constant TL: a piecewise-affine field in z = [y, 1]."""

    def __init__(self, target: float, rates: TypeRates, ceiling: str):
        self.K = K = len(rates.share)
        self.n = 2 * K + 1
        self.rates = rates
        eye = np.eye(self.n)
        self.MA = eye[:K]
        self.MR = eye[K:2 * K]
        one = eye[2 * K]
        self.RC = self.MA + self.MR
        self.cap = rates.share[:, None] * one if ceiling == "share" else self.RC
        before = np.cumsum(self.cap, axis=0) - self.cap
        self.T = target * one - before                      # uncapped remaining target
        self.MF = rates.share[:, None] * one - self.RC
        # the four boundary expressions per type: ≥ 0 on the named side
        self.boundaries = {"recruited": self.T, "under_cap": self.cap - self.T,
                           "above_active": self.T - self.MA, "within_capacity": self.RC - self.T}

    # -- field ------------------------------------------------------------
    def _control(self, k: int, mode: _Mode) -> np.ndarray:
        """C_k in ``mode`` as an affine expression (Eq. 2.17)."""
        LD, LR = self.rates.LD[k], self.rates.LR[k]
        if mode is _Mode.ZERO:
            return -LR * self.MA[k]
        if mode is _Mode.RELAX:
            return LR * (self.T[k] - self.MA[k])
        if mode is _Mode.DEVELOP:
            return LD * (self.T[k] - self.MA[k])
        return LD * self.MR[k]                              # saturate or capped

    def matrix(self, modes: tuple[_Mode, ...]) -> np.ndarray:
        """A of z' = A·z for one combination of modes (Eq. 2.14, 2.15)."""
        A = np.zeros((self.n, self.n))
        for k, mode in enumerate(modes):
            c = self._control(k, mode)
            A[k] = c - self.rates.F[k] * self.MA[k]
            A[self.K + k] = -c + self.rates.R[k] * self.MF[k]
        return A

    def rate(self, z: np.ndarray) -> np.ndarray:
        """dz/dt from the min/max form of the controller; continuous, so no mode is needed."""
        r = self.rates
        T, cap = self.T @ z, self.cap @ z
        MA, MR = self.MA @ z, self.MR @ z
        tl = np.clip(T, 0.0, cap)
        tl[-1] = max(T[-1], 0.0)
        c = np.where(tl <= MA, r.LR * (tl - MA), np.where(tl <= MA + MR, r.LD * (tl - MA), r.LD * MR))
        MF = r.share - MA - MR
        return np.concatenate([c - r.F * MA, -c + r.R * MF, [0.0]])

    # -- modes --------------------------------------------------------------
    def classify(self, z: np.ndarray, forced: dict[tuple[int, str], int] | None = None) -> tuple[_Mode, ...]:
        """The mode of every type at z; ties broken by the direction of motion, or as ``forced``."""
        rate = self.rate(z)
        forced = forced or {}

        def side(k: int, boundary: str) -> int:
            if (k, boundary) in forced:
                return forced[(k, boundary)]
            e = self.boundaries[boundary][k]
            v = e @ z
            if abs(v) > _VALUE_TOL:
                return 1 if v > 0 else -1
            d = e @ rate
            if abs(d) > _VALUE_TOL:
                return 1 if d > 0 else -1
            return 1 if v >= 0 else -1

        modes = []
        for k in range(self.K):
            last = k == self.K - 1
            if side(k, "recruited") < 0:
                modes.append(_Mode.ZERO)
            elif not last and side(k, "under_cap") < 0:
                modes.append(_Mode.CAPPED)
            elif side(k, "above_active") < 0:
                modes.append(_Mode.RELAX)
            elif side(k, "within_capacity") < 0:
                modes.append(_Mode.SATURATE)
            else:
                modes.append(_Mode.DEVELOP)
        return tuple(modes)

    def faces(self, modes: tuple[_Mode, ...]) -> list[_Face]:
        """Every face of the region of ``modes``."""
        faces = []
        for k, mode in enumerate(modes):
            last = k == self.K - 1
            if mode is _Mode.ZERO:
                faces.append(_Face(k, "recruited", -1))
                continue
            if mode is _Mode.CAPPED:
                faces.append(_Face(k, "under_cap", -1))
                continue
            faces.append(_Face(k, "recruited", 1))
            if not last:
                faces.append(_Face(k, "under_cap", 1))
            if mode is _Mode.RELAX:
                faces.append(_Face(k, "above_active", -1))
            elif mode is _Mode.DEVELOP:
                faces += [_Face(k, "above_active", 1), _Face(k, "within_capacity", 1)]
            else:
                faces.append(_Face(k, "within_capacity", -1))
        return faces

    # -- exact solution ----------------------------------------------------
    def solve(self, y0: np.ndarray, dt: float) -> np.ndarray:
        """y after ``dt`` seconds from ``y0``, mode by mode."""
        z = np.concatenate([y0, [1.0]])
        left, forced = dt, None
        for _ in range(_MAX_SEGMENTS):
            modes = self.classify(z, forced)
            A = self.matrix(modes)
            faces = self.faces(modes)
            G = np.array([f.inside * self.boundaries[f.boundary][f.fiber_type] for f in faces]).reshape(-1, self.n)
            exit_ = _first_exit(A, G, z, left)
            if exit_ is None:
                return (_propagator(A, left) @ z)[:-1]
            tau, i = exit_
            z = scipy.linalg.expm(A * tau) @ z
            left -= tau
            forced = {(faces[i].fiber_type, faces[i].boundary): -faces[i].inside}
            if left <= 0:
                return z[:-1]
        # A state that keeps switching within one step (never seen in practice): finish
        # the step in the last combination rather than loop.
        return (_propagator(A, left) @ z)[:-1]


def _first_exit(A: np.ndarray, G: np.ndarray, z0: np.ndarray, H: float) -> tuple[float, int] | None:
    """Earliest time [s] in (0, H] at which exp(A·t)·z0 leaves the region G·z ≥ 0, and the face's row."""
    if G.shape[0] == 0:
        return None
    rate_bound = np.abs(A).sum(axis=1).max()
    n_probe = int(min(1000, max(1, math.ceil(H * rate_bound / 0.5))))
    h = H / n_probe
    step = _propagator(A, h)
    z_prev, g_prev = z0, G @ z0
    for j in range(1, n_probe + 1):
        z_next = step @ z_prev if j < n_probe else _propagator(A, H) @ z0
        g_next = G @ z_next
        out = np.flatnonzero(g_next < -_DETECT_TOL)
        if out.size:
            best = None
            for i in out:
                if g_prev[i] > 0:
                    t = _crossing_time(A, G[i], z_prev, 0.0, h)
                else:                   # started on the face: leaves at once, or after an excursion
                    t = _exit_after_touch(A, G[i], z_prev, h, g_next[i])
                if best is None or t < best[0]:
                    best = (t, int(i))
            return (j - 1) * h + best[0], best[1]
        z_prev, g_prev = z_next, g_next
    return None


def _crossing_time(A: np.ndarray, g: np.ndarray, z0: np.ndarray, a: float, b: float) -> float:
    """The time [s] in [a, b] at which g·exp(A·t)·z0 falls through zero (Brent's method).

    The caller found it positive at a and negative at b; to rounding, the trajectory may lie on the
    face at an end, which is then the crossing.
    """
    @functools.cache                        # brentq evaluates the ends again
    def value(t):
        return g @ (scipy.linalg.expm(A * t) @ z0)

    if value(a) <= 0.0:
        return a
    if value(b) >= 0.0:
        return b
    # scipy.optimize costs 0.2 s of start-up (python -X importtime); only a regime crossing needs it
    from scipy.optimize import brentq

    return brentq(value, a, b, xtol=_ROOT_XTOL, rtol=4 * np.finfo(float).eps)


def _exit_after_touch(A: np.ndarray, g: np.ndarray, z0: np.ndarray, h: float, g1: float) -> float:
    """Exit time [s] in [0, h] through a face that z0 lies on (g·z0 <= 0, g·z(h) = g1 < 0).

    The trajectory was classified as entering the region (a tie broken by the direction of
    motion), so it may come back out later in the probe interval: look for an inside point
    at h/2, h/4, … and find the crossing after it; none: it leaves at once.
    """
    b, gb = h, g1
    for _ in range(60):
        a = 0.5 * b
        ga = g @ (scipy.linalg.expm(A * a) @ z0)
        if ga > 0:
            return _crossing_time(A, g, z0, a, b) if gb < 0 else b
        b, gb = a, ga
    return 0.0


def _propagator(A: np.ndarray, tau: float) -> np.ndarray:
    """exp(A·tau), cached and read-only: the probe steps repeat over the frames of a study."""
    return _cached_propagator(A.tobytes(), A.shape[0], tau)


@functools.lru_cache(maxsize=4096)
def _cached_propagator(matrix: bytes, n: int, tau: float) -> np.ndarray:
    E = scipy.linalg.expm(np.frombuffer(matrix).reshape(n, n) * tau)
    E.flags.writeable = False
    return E
