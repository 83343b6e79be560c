"""Activations a(t) of every muscle at any time, from samples or from excitations (thesis Eq. 2.1).

A table of activations is read between its samples by linear, PCHIP or cubic-spline
interpolation; a table of excitations u(t), held on each sample interval, gives the exact
solution of the activation dynamics (:func:`muscles.activation.activation_step`), also between
samples. Files are read by :func:`pipeline.io.activations.read_activation_table`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator, make_interp_spline

from muscles import activation as act_dyn

INTERPOLATIONS = ("linear", "pchip", "cubic")
"""How an activation table is read between its samples (see :class:`ActivationSource`)."""


@dataclass(frozen=True)
class ActivationSource:
    """Activation of every muscle at any time: ``source(t) -> (n_muscles,)`` (or (n_t, n_m)).

    Attributes:
        names: muscles, in the order of the columns.
        time: (n,) sample times [s], increasing.
        values: (n, n_muscles) activations at the samples [-].
        interpolation: between samples, "linear" (default), "pchip" (C¹, monotone between samples, so
            it stays in [0, 1]) or "cubic" (not-a-knot cubic spline, C², clipped to [0, 1]: for
            smooth tables; the error-controlled integrator then takes far fewer steps than with
            the 2nd-derivative jumps of PCHIP or the kinks of linear), or "excitation": ``values`` are the
            activations that the excitations ``excitation`` (held on each sample interval)
            produce through Eq. 2.1, and a(t) between samples is that exact solution.
        excitation: (n, n_muscles) excitations u [-] ("excitation" only, see :meth:`from_excitations`).
        tau_rise, tau_fall: activation and deactivation time constants of Eq. 2.1 [s] (0.015, 0.05).
        Outside [time[0], time[-1]] the first / last value holds (an excitation keeps acting).
    """

    names: tuple[str, ...]
    time: np.ndarray
    values: np.ndarray
    interpolation: str = "linear"
    excitation: np.ndarray | None = None
    tau_rise: float = 0.015
    tau_fall: float = 0.05
    _reading: Callable | None = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self):
        object.__setattr__(self, "time", np.asarray(self.time, float).reshape(-1))
        object.__setattr__(self, "values", np.asarray(self.values, float).reshape(len(self.time), -1))
        if self.interpolation not in INTERPOLATIONS + ("excitation",):
            raise ValueError(f"interpolation must be one of {INTERPOLATIONS}, got {self.interpolation!r}")
        if len(self.time) > 1 and np.any(np.diff(self.time) <= 0):
            raise ValueError("activation times must increase")
        if len(self.time) > 1 and self.interpolation in INTERPOLATIONS:
            reading = {"linear": lambda t, v: make_interp_spline(t, v, k=1, axis=0),
                       "pchip": lambda t, v: PchipInterpolator(t, v, axis=0, extrapolate=False),
                       "cubic": lambda t, v: CubicSpline(t, v, axis=0, extrapolate=False)}[self.interpolation]
            object.__setattr__(self, "_reading", reading(self.time, self.values))

    @property
    def n_muscles(self) -> int:
        return self.values.shape[1]

    def __call__(self, t):
        t = np.asarray(t, float)
        if self.interpolation == "excitation":
            i = np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, len(self.time) - 1)
            h = np.maximum(t - self.time[i], 0.0)[..., None]
            return act_dyn.activation_step(self.values[i], self.excitation[i], h, self.tau_rise, self.tau_fall,
                                           check=False)
        if self._reading is None:                                      # one sample
            return np.broadcast_to(self.values[0], t.shape + (self.n_muscles,)).copy()
        out = self._reading(np.clip(t, self.time[0], self.time[-1]))
        return out if self.interpolation == "linear" else np.clip(out, 0.0, 1.0)

    @classmethod
    def from_excitations(cls, names, time, u, tau_rise: float, tau_fall: float, a0=None) -> ActivationSource:
        """Activations produced by the excitations ``u`` (n, n_m) through Eq. 2.1 (exact, u held
        on [t_i, t_i+1), the last u held after the table). ``a0`` defaults to u(t0)."""
        u = np.asarray(u, float).reshape(len(time), -1)
        a0 = u[0] if a0 is None else np.broadcast_to(np.asarray(a0, float), u[0].shape)
        a = act_dyn.integrate_activation(np.asarray(time, float), u, a0, tau_rise, tau_fall)
        return cls(tuple(names), time, a, "excitation", u, float(tau_rise), float(tau_fall))
