"""Contraction dynamics of a Hill-type muscle without series elasticity (§2.2.2).

The fiber force is a passive element in parallel with an activated
contractile element (Eq. 2.4, 2.8, with the fatigue factor of Eq. 2.13):

    F = F_PE(L) + a · RC · Fhat_CE(L, Ldot),    Fhat_CE = F_L(L) · F_V(Ldot) / F0

Every function is plain numpy and broadcasts over muscles and frames: pass
``(n_muscles,)`` parameter arrays against ``(n_frames, n_muscles)`` states.
Units: lengths [m], rates [m/s] (positive when the fiber lengthens), forces [N].

Geometry (rigid tendon, constant pennation; the thesis assumes a constant
tendon length and does not spell out pennation): with musculotendon path
length ``Lp`` the fiber length is ``L = (Lp − LT) / cos α``, its rate
``Ldot = Lpdot / cos α``, and the fiber force reaches the path as ``F · cos α``.

Arguments: the module functions check theirs (:mod:`muscles.arguments`: finite numbers, lengths
>= 0, L0, Ldot0, F0 > 0, activations and RC in [0, 1], pennation in [0, π/2), shapes that
broadcast) and raise :class:`~muscles.arguments.ArgumentError` naming the argument.
:class:`MuscleArrays` checks its parameters once, when it is built; its methods are the
unchecked path for per-frame and per-step use (the pipeline's loops), on states it trusts.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from muscles.arguments import ArgumentError, fraction, non_negative, pennation, positive, real
from muscles.parameters import MuscleParameters

_ATAN5 = math.atan(5.0)
ECCENTRIC_PLATEAU = 1.0 + (math.pi / 4.0) / _ATAN5
"""F_V / F0 for fast lengthening, Ldot > 0.2·Ldot0 (≈ 1.572), Eq. 2.10."""

PASSIVE_PLATEAU = 2.0
"""F_PE / F0 beyond the passive knee (Eq. 2.11)."""

PASSIVE_KNEE = 1.0 + (PASSIVE_PLATEAU / 8.0) ** (1.0 / 3.0)
"""L / L0 where the cubic of Eq. 2.11 reaches 2·F0: 1 + 4^(-1/3) ≈ 1.62996.

The thesis prints the knee as 1.63·L0, where the cubic is 2.000376·F0; we
switch to the plateau where the cubic meets it, so F_PE is continuous and
monotone (the two readings differ by at most 0.019 % of F0, on 4e-5·L0).
"""


def force_length(L, L0, F0):
    """Active force–length relation F_L [N] (Eq. 2.9).

    ``F_L = F0 · exp(−x⁴ − x²/4)`` with ``x = (9/4)(L/L0 − 19/20)``: peak F0
    at L = 0.95·L0, ≈ 0.9967·F0 at L0. ``L`` fiber length [m] >= 0, ``L0`` [m] and ``F0`` [N] > 0.
    """
    f = "force_length"
    return _force_length(_lengths(f, L), _L0(f, L0), _F0(f, F0))


def force_velocity(Ldot, Ldot0, F0):
    """Force–velocity relation F_V [N] (Eq. 2.10); ``Ldot > 0`` lengthening.

    0 below −Ldot0 (shortening faster than the maximum contraction velocity),
    ``F0·(1 + arctan(5·Ldot/Ldot0)/arctan 5)`` on [−Ldot0, 0.2·Ldot0], and the
    eccentric plateau ``F0·(1 + (π/4)/arctan 5)`` above. Continuous, F_V(0) = F0.
    ``Ldot`` [m/s] finite, ``Ldot0`` [m/s] and ``F0`` [N] > 0.
    """
    f = "force_velocity"
    return _force_velocity(_rates(f, "Ldot", Ldot), _Ldot0(f, Ldot0), _F0(f, F0))


def passive_force(L, L0, F0):
    """Passive element force F_PE [N] (Eq. 2.11).

    0 below L0, ``8·F0·(L − L0)³/L0³`` above, capped at the plateau 2·F0 (see
    :data:`PASSIVE_KNEE` for why the cap, not the printed 1.63·L0, is the knee).
    ``L`` [m] >= 0, ``L0`` [m] and ``F0`` [N] > 0.
    """
    f = "passive_force"
    return _passive_force(_lengths(f, L), _L0(f, L0), _F0(f, F0))


def fhat_ce(L, Ldot, L0, Ldot0, F0):
    """Available (fresh, fully activated) contractile force Fhat_CE = F_L·F_V/F0 [N] (Eq. 2.7)."""
    f = "fhat_ce"
    return _fhat_ce(*_fiber_arguments(f, L, Ldot, L0, Ldot0, F0))


def contractile_force(a, L, Ldot, L0, Ldot0, F0, rc=1.0):
    """Contractile element force F_CE = a · RC · Fhat_CE [N] (Eq. 2.6, 2.13).

    ``a`` activation and ``rc`` residual capacity [-] in [0, 1].
    """
    f = "contractile_force"
    a, rc = fraction(f, "a", a), fraction(f, "rc", rc)
    return a * rc * _fhat_ce(*_fiber_arguments(f, L, Ldot, L0, Ldot0, F0, a, rc))


def fiber_force(a, L, Ldot, L0, Ldot0, F0, rc=1.0):
    """Total fiber force F = F_PE + a · RC · Fhat_CE [N] (Eq. 2.4, 2.8, 2.13).

    ``a`` activation [-], ``rc`` residual capacity [-] (1 for a fresh muscle), both in [0, 1].
    """
    f = "fiber_force"
    a, rc = fraction(f, "a", a), fraction(f, "rc", rc)
    L, Ldot, L0, Ldot0, F0 = _fiber_arguments(f, L, Ldot, L0, Ldot0, F0, a, rc)
    return _passive_force(L, L0, F0) + a * rc * _fhat_ce(L, Ldot, L0, Ldot0, F0)


def fiber_length(path_length, tendon_length, pennation):
    """Fiber length L = (Lp − LT) / cos α [m] (rigid tendon, constant pennation).

    ``path_length`` Lp and ``tendon_length`` LT [m] >= 0, Lp >= LT (a shorter path would make the
    fiber length negative), ``pennation`` α in [0, π/2) [rad].
    """
    f = "fiber_length"
    Lp, LT = _lengths(f, path_length, "path_length"), _lengths(f, tendon_length, "tendon_length")
    alpha = _pennation(f, pennation)
    _broadcast(f, path_length=Lp, tendon_length=LT, pennation=alpha)
    L = _fiber_length(Lp, LT, alpha)
    if np.any(L < 0):
        raise ArgumentError(f, "path_length", "must not be shorter than tendon_length (the fiber length would be "
                            "negative)", *_shortest(Lp, L))
    return L


def fiber_velocity(path_rate, pennation):
    """Fiber lengthening rate Ldot = Lpdot / cos α [m/s] (rigid tendon, constant pennation).

    ``path_rate`` [m/s] finite, ``pennation`` [rad] in [0, π/2).
    """
    f = "fiber_velocity"
    rate, alpha = _rates(f, "path_rate", path_rate), _pennation(f, pennation)
    _broadcast(f, path_rate=rate, pennation=alpha)
    return _fiber_velocity(rate, alpha)


def path_force(force, pennation):
    """Tension along the musculotendon path, F · cos α [N], of the fiber force ``force`` [N] >= 0."""
    f = "path_force"
    F, alpha = non_negative(f, "force", force, "[N]"), _pennation(f, pennation)
    _broadcast(f, force=F, pennation=alpha)
    return F * np.cos(alpha)


# -- argument checks (muscles.arguments) and the unchecked formulas ---------------

def _lengths(function, value, name="L"):
    return non_negative(function, name, value, "[m]")


def _rates(function, name, value):
    return real(function, name, value, unit="[m/s]")


def _L0(function, value):
    return positive(function, "L0", value, "[m]")


def _Ldot0(function, value):
    return positive(function, "Ldot0", value, "[m/s]")


def _F0(function, value):
    return positive(function, "F0", value, "[N]")


def _pennation(function, value):
    return pennation(function, "pennation", value)


def _shortest(path_length, L):
    """(path length, index) where the fiber length ``L`` is most negative."""
    i = np.unravel_index(np.argmin(L), L.shape)
    return float(np.broadcast_to(path_length, L.shape)[i]), (tuple(int(k) for k in i) if L.ndim else None)


def _broadcast(function: str, **arrays) -> None:
    """Raise :class:`ArgumentError` if the ``arrays`` (name → array) do not broadcast together."""
    try:
        np.broadcast_shapes(*(x.shape for x in arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{n} {x.shape}" for n, x in arrays.items())
        raise ArgumentError(function, "/".join(arrays), f"have shapes that do not broadcast ({shapes})") from None


def _fiber_arguments(function, L, Ldot, L0, Ldot0, F0, a=None, rc=None):
    """The checked (L, Ldot, L0, Ldot0, F0) of a fiber-force function (``a``, ``rc``: already checked)."""
    out = (_lengths(function, L), _rates(function, "Ldot", Ldot), _L0(function, L0), _Ldot0(function, Ldot0),
           _F0(function, F0))
    named = dict(zip(("L", "Ldot", "L0", "Ldot0", "F0"), out, strict=True))
    if a is not None:
        named.update(a=a, rc=rc)
    _broadcast(function, **named)
    return out


def _force_length(L, L0, F0):
    x = 2.25 * (np.asarray(L, dtype=float) / L0 - 0.95)
    x2 = x * x
    return F0 * np.exp(-x2 * x2 - 0.25 * x2)


def _force_velocity(Ldot, Ldot0, F0):
    v = np.asarray(Ldot, dtype=float) / Ldot0
    middle = 1.0 + np.arctan(5.0 * np.clip(v, -1.0, 0.2)) / _ATAN5
    return F0 * np.where(v < -1.0, 0.0, middle)


def _passive_force(L, L0, F0):
    stretch = np.maximum(np.asarray(L, dtype=float) / L0 - 1.0, 0.0)
    return F0 * np.minimum(8.0 * stretch ** 3, PASSIVE_PLATEAU)


def _fhat_ce(L, Ldot, L0, Ldot0, F0):
    return _force_length(L, L0, F0) * _force_velocity(Ldot, Ldot0, F0) / F0


def _fiber_length(path_length, tendon_length, pennation):
    return (np.asarray(path_length, dtype=float) - tendon_length) / np.cos(pennation)


def _fiber_velocity(path_rate, pennation):
    return np.asarray(path_rate, dtype=float) / np.cos(pennation)


@dataclass(frozen=True)
class MuscleArrays:
    """Parameters of several muscles stacked as ``(n_muscles,)`` arrays, for vectorised use.

    Attributes (units, as in :class:`~muscles.parameters.MuscleParameters`): names, F0 [N], L0 [m],
    Ldot0 [m/s], tendon_length [m], pennation [rad], a_min, a_max [-], pcsa [m²].

    The parameters are checked when the arrays are built (:class:`~muscles.arguments.ArgumentError`);
    the methods are the unchecked path for per-frame and per-step use: they trust their states
    (fiber lengths and rates), as the pipeline's loops do with what its paths give.
    """

    names: tuple[str, ...]
    F0: np.ndarray
    L0: np.ndarray
    Ldot0: np.ndarray
    tendon_length: np.ndarray
    pennation: np.ndarray
    a_min: np.ndarray
    a_max: np.ndarray
    pcsa: np.ndarray

    def __post_init__(self):
        f, n = "MuscleArrays", len(self.names)
        checked = {"F0": _F0(f, self.F0), "L0": _L0(f, self.L0), "Ldot0": _Ldot0(f, self.Ldot0),
                   "tendon_length": _lengths(f, self.tendon_length, "tendon_length"),
                   "pennation": _pennation(f, self.pennation), "a_min": fraction(f, "a_min", self.a_min),
                   "a_max": fraction(f, "a_max", self.a_max), "pcsa": positive(f, "pcsa", self.pcsa, "[m²]")}
        for name, values in checked.items():
            if values.shape != (n,):
                raise ArgumentError(f, name, f"must have one entry per muscle, shape ({n},)", values.shape)
            object.__setattr__(self, name, values)
        if np.any(checked["a_min"] > checked["a_max"]):
            m = int(np.argmax(checked["a_min"] > checked["a_max"]))
            raise ArgumentError(f, "a_min", f"must not exceed a_max (muscle {self.names[m]!r})", float(self.a_min[m]))

    def fiber_length(self, path_length):
        """Fiber lengths L = (Lp − LT) / cos α [m] from path lengths ``(..., n_muscles)`` [m] (unchecked)."""
        return _fiber_length(path_length, self.tendon_length, self.pennation)

    def fiber_velocity(self, path_rate):
        """Fiber lengthening rates Ldot = Lpdot / cos α [m/s] from path rates ``(..., n_muscles)`` (unchecked)."""
        return _fiber_velocity(path_rate, self.pennation)

    def fhat_ce(self, L, Ldot):
        """Fhat_CE [N] (Eq. 2.7) at fiber lengths [m] and rates [m/s] ``(..., n_muscles)`` (unchecked)."""
        return _fhat_ce(L, Ldot, self.L0, self.Ldot0, self.F0)

    def passive_force(self, L):
        """F_PE [N] (Eq. 2.11) of every muscle at fiber lengths ``(..., n_muscles)`` [m] (unchecked)."""
        return _passive_force(L, self.L0, self.F0)


def muscle_arrays(params: Sequence[MuscleParameters]) -> MuscleArrays:
    """Stack a list of :class:`MuscleParameters` (validated on construction) into :class:`MuscleArrays`."""
    params = list(params)
    for i, p in enumerate(params):
        if not isinstance(p, MuscleParameters):
            raise ArgumentError("muscle_arrays", f"params[{i}]", "must be a MuscleParameters", type(p).__name__)

    def col(name):
        return np.array([float(getattr(p, name)) for p in params], dtype=float)

    return MuscleArrays(names=tuple(p.name for p in params), F0=col("F0"), L0=col("L0"), Ldot0=col("Ldot0"),
                        tendon_length=col("tendon_length"), pennation=col("pennation"), a_min=col("a_min"),
                        a_max=col("a_max"), pcsa=col("pcsa"))
