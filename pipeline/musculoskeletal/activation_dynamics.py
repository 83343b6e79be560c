"""The activation dynamics of a muscle set's muscles: what excitations in [0, 1] allow between two
frames, and the excitations that produce a history of activations.

A ``thesis`` muscle set follows Eq. 2.1–2.3 (Raasch's form, :mod:`muscles.activation`) with the time
constants tau_rise and tau_fall [s] (the study's, one pair for every muscle: the thesis's muscle sets give
none); a ``thelen2003`` or ``millard2012`` set follows OpenSim's first-order model (both muscles use OpenSim's
MuscleFirstOrderActivationDynamicModel; :mod:`muscles.thelen2003`) with each muscle's own activation_time_constant,
deactivation_time_constant and minimum_activation.

- :meth:`ActivationDynamics.bounds`: the activations reachable ``dt`` after ``a_prev`` with 0 ≤ u ≤ 1,
  the exact responses to u = 0 and u = 1 (the per-frame bounds of Modified Static Optimization, thesis
  §5.2, Eq. 5.1);
- :meth:`ActivationDynamics.excitations`: the excitation held on each frame interval that carries each
  frame's activation to the next (the inverse activation dynamics, exact for the held excitation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muscles import activation as raasch
from muscles import thelen2003
from pipeline.musculoskeletal.muscle_set import MuscleSet

MODELS = ("thesis", "thelen2003")
"""The activation models: Eq. 2.1 (a ``thesis`` muscle set) or OpenSim's Thelen2003 first-order model."""

DEFAULT_TAU_RISE = 0.015
"""The activation time constant of Eq. 2.1 [s] when none is given (Thelen2003Muscle's default too)."""

DEFAULT_TAU_FALL = 0.05
"""The deactivation time constant of Eq. 2.1 [s] when none is given."""


@dataclass(frozen=True)
class ActivationDynamics:
    """The activation dynamics of ``n_m`` muscles.

    Attributes:
        model: one of :data:`MODELS`.
        tau_rise, tau_fall: (n_m,) activation and deactivation time constants [s] (thelen2003: τ_act, τ_deact).
        minimum_activation: (n_m,) [-], thelen2003 only: the floor at which the model clamps the activation
            (activations are taken in [floor, 1]); zeros for the thesis's model.
    """

    model: str
    tau_rise: np.ndarray
    tau_fall: np.ndarray
    minimum_activation: np.ndarray

    def __post_init__(self):
        if self.model not in MODELS:
            raise ValueError(f"activation model {self.model!r} is not one of {MODELS}")
        for name in ("tau_rise", "tau_fall", "minimum_activation"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float).reshape(-1))

    @property
    def n_muscles(self) -> int:
        return len(self.tau_rise)

    def bounds(self, a_prev: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) [-] (n_m,): the activations reachable ``dt`` [s] after ``a_prev`` (n_m,) with an
        excitation held in [0, 1] (:func:`muscles.activation.activation_bounds` or
        :func:`muscles.thelen2003.activation_bounds`). Unchecked: the per-frame loop feeds back the activations
        it solved. Thelen2003's model uses its activation clamped at the floor: so are ``a_prev`` and the bounds."""
        if self.model == "thesis":
            return raasch.activation_bounds(a_prev, dt, self.tau_rise, self.tau_fall, check=False)
        return thelen2003.activation_bounds(np.maximum(a_prev, self.minimum_activation), dt, self.tau_rise,
                                            self.tau_fall, self.minimum_activation, check=False)

    def excitations(self, time: np.ndarray, activation: np.ndarray) -> np.ndarray:
        """(n, n_m) [-]: row i the excitation held on [time[i], time[i+1]) that carries activation[i] to
        activation[i+1] (the last row repeats the one before it: the excitation holds on; a single frame has
        no interval, its excitation is its activation). Exact inverse of the held-excitation solution
        (:func:`muscles.activation.excitation_from_activation`,
        :func:`muscles.thelen2003.excitation_from_activation`); outside [0, 1] where the activations are not
        reachable with a physiological excitation. Thelen2003's model uses its activation clamped at the floor:
        an activation below it is taken at the floor."""
        time = np.asarray(time, dtype=float)
        activation = np.clip(np.asarray(activation, dtype=float), self.minimum_activation, 1.0)
        if len(time) < 2:
            return activation.copy()
        if self.model == "thesis":
            u = raasch.excitation_from_activation(time, activation, self.tau_rise, self.tau_fall)
        else:
            u = thelen2003.excitation_from_activation(time, activation, self.tau_rise, self.tau_fall,
                                                      self.minimum_activation)
        return np.concatenate([u, u[-1:]])


def muscle_set_dynamics(muscle_set: MuscleSet, tau_rise: float | None = None,
                        tau_fall: float | None = None) -> ActivationDynamics:
    """The activation dynamics of ``muscle_set``'s muscles: a ``thesis`` set's Eq. 2.1 with ``tau_rise`` and
    ``tau_fall`` [s] for every muscle (None: :data:`DEFAULT_TAU_RISE`, :data:`DEFAULT_TAU_FALL`); a
    ``thelen2003`` or ``millard2012`` set's own time constants and floors (OpenSim's first-order model, the
    activation model "thelen2003"; the two arguments must then be None)."""
    n = len(muscle_set)
    if muscle_set.model == "thesis":
        rise = DEFAULT_TAU_RISE if tau_rise is None else float(tau_rise)
        fall = DEFAULT_TAU_FALL if tau_fall is None else float(tau_fall)
        return ActivationDynamics("thesis", np.full(n, rise), np.full(n, fall), np.zeros(n))
    if tau_rise is not None or tau_fall is not None:
        raise ValueError(f"a {muscle_set.model} muscle set gives each muscle its own activation time constants")
    if muscle_set.model == "millard2012":
        own = [m.millard2012 for m in muscle_set.muscles]
        return ActivationDynamics("thelen2003", *(np.array([getattr(p, name) for p in own]) for name in (
            "activation_time_constant", "deactivation_time_constant", "minimum_activation")))
    arrays = muscle_set.thelen2003_arrays()
    return ActivationDynamics("thelen2003", arrays.activation_time_constant, arrays.deactivation_time_constant,
                              arrays.minimum_activation)
