"""Checks of the arguments of the public functions of :mod:`muscles`, and the error they raise.

Every public function validates its arguments once, at its entry, and raises
:class:`ArgumentError` naming the function, the argument, what it must be and the first value
that is not (a NaN activation, a negative length, a zero ``Ldot0``, a negative time step, fatigue
compartments that do not sum to the shares). The functions the pipeline calls once per frame or
per integrator step take ``check=False`` to skip the checks, for loops that feed back what the
package itself returned; a bad argument then gives a wrong number, not an error.

:class:`muscles.parameters.ParameterError` is the error of a muscle's parameters (it names the
muscle); :class:`ArgumentError` that of a function's arguments (it names the function).
"""

from __future__ import annotations

import math

import numpy as np


class ArgumentError(ValueError):
    """An argument of a public function of :mod:`muscles` outside its domain.

    ``str(error)`` reads ``<function>: <argument> <requirement> (got <value>[ at index <i>])``.
    Attributes: ``function``, ``argument``, ``requirement``, ``value`` (the first offending value).
    """

    def __init__(self, function: str, argument: str, requirement: str, value=None, index=None):
        self.function, self.argument, self.requirement, self.value = function, argument, requirement, value
        got = "" if value is None else f" (got {value!r}" + ("" if index is None else f" at index {index}") + ")"
        super().__init__(f"{function}: {argument} {requirement}{got}")


def _first_bad(x: np.ndarray, ok: np.ndarray):
    """(value, index or None) of the first entry of ``x`` where ``ok`` is False."""
    if x.ndim == 0:
        return float(x), None
    i = tuple(int(k) for k in np.argwhere(~ok)[0])
    return float(x[i]), (i[0] if len(i) == 1 else i)


def real(function: str, name: str, value, low: float = -math.inf, high: float = math.inf, *,
         low_open: bool = False, high_open: bool = False, unit: str = "") -> np.ndarray:
    """``value`` as a float array whose entries are finite and lie between ``low`` and ``high``.

    ``low_open``/``high_open`` exclude the bound; ``unit`` is shown in the message (e.g. "[m]").
    Raises :class:`ArgumentError` naming ``function`` and ``name`` otherwise.
    """
    if type(value) is float or type(value) is int:     # a Python number: the valid case without numpy
        v = float(value)
        if (v > low if low_open else v >= low) and (v < high if high_open else v <= high) and math.isfinite(v):
            return np.float64(v)
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(function, name, "must be a number or an array of numbers", value) from None
    if x.size:                      # the valid case with two reductions (NaN fails every comparison)
        lo, hi = x.min(), x.max()
        if ((lo > low if low_open else lo >= low) and (hi < high if high_open else hi <= high)
                and -math.inf < lo and hi < math.inf):
            return x
    else:
        return x
    ok = np.isfinite(x)
    if low > -math.inf:
        ok &= (x > low) if low_open else (x >= low)
    if high < math.inf:
        ok &= (x < high) if high_open else (x <= high)
    raise ArgumentError(function, name, _requirement(low, high, low_open, high_open, unit), *_first_bad(x, ok))


def _requirement(low: float, high: float, low_open: bool, high_open: bool, unit: str) -> str:
    suffix = f" {unit}" if unit else ""
    if low > -math.inf and high < math.inf:
        return f"must lie in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{suffix}"
    if low > -math.inf:
        return f"must be {'>' if low_open else '>='} {low:g}{suffix}"
    if high < math.inf:
        return f"must be {'<' if high_open else '<='} {high:g}{suffix}"
    return "must be finite"


def fraction(function: str, name: str, value) -> np.ndarray:
    """``value`` as a float array in [0, 1] (an activation, a residual capacity, a target load) [-]."""
    return real(function, name, value, 0.0, 1.0, unit="[-]")


def positive(function: str, name: str, value, unit: str) -> np.ndarray:
    """``value`` as a float array > 0 (a time constant, an optimal length, a maximum force)."""
    return real(function, name, value, 0.0, low_open=True, unit=unit)


def non_negative(function: str, name: str, value, unit: str) -> np.ndarray:
    """``value`` as a float array >= 0 (a length, a time step, a rate)."""
    return real(function, name, value, 0.0, unit=unit)


def pennation(function: str, name: str, value) -> np.ndarray:
    """``value`` as a float array of pennation angles in [0, π/2) [rad]."""
    return real(function, name, value, 0.0, math.pi / 2, high_open=True, unit="[rad]")


def one_of(function: str, name: str, value, choices: tuple[str, ...]) -> str:
    """``value`` if it is one of ``choices``."""
    if value not in choices:
        raise ArgumentError(function, name, f"must be one of {choices}", value)
    return value
