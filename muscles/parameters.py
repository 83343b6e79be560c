"""Validated parameters of a Hill-type muscle and its fiber types.

Every field carries its unit. Construction checks every number; a bad one
raises :class:`ParameterError` naming the muscle, the field and the value.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

SPECIFIC_TENSION = 31.39e4
"""Specific tension of skeletal muscle [N/m²] (31.39 N/cm², §2.2.2): PCSA = F0 / SPECIFIC_TENSION."""


class ParameterError(ValueError):
    """A muscle parameter out of its physical range."""

    def __init__(self, muscle: str, field_name: str, value, requirement: str):
        self.muscle, self.field, self.value = muscle, field_name, value
        super().__init__(f"muscle '{muscle}': {field_name} = {value!r} {requirement}")


def _numbers(muscle: str, fields: dict) -> None:
    """Raise :class:`ParameterError` for a field (name → value) that is not a real number (bools are not)."""
    for name, value in fields.items():
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ParameterError(muscle, name, value, "must be a number")


def _check(muscle: str, name: str, value, ok: bool, requirement: str):
    bad_number = isinstance(value, float) and math.isnan(value)
    if bad_number or not ok:
        raise ParameterError(muscle, name, value, requirement)


@dataclass(frozen=True)
class FiberType:
    """One motor-unit type of the three-compartment fatigue model (Eq. 2.14–2.17).

    Attributes:
        name: "S", "FR", "FF" or any label; recruitment follows the order given.
        share: p_k, fraction of the muscle's motor units of this type [-], in [0, 1].
        F: fatigue rate [1/s].
        R: recovery rate [1/s].
        LD: recruitment (development) gain of the controller [1/s].
        LR: relaxation gain of the controller [1/s].
    """

    name: str
    share: float
    F: float
    R: float
    LD: float
    LR: float

    def validate(self, muscle: str) -> None:
        """Raise :class:`ParameterError`, naming ``muscle``, for a share outside [0, 1] or a negative rate."""
        label = f"fiber_type[{self.name}]"
        _numbers(muscle, {f"{label}.{name}": getattr(self, name) for name in ("share", "F", "R", "LD", "LR")})
        _check(muscle, f"{label}.share", self.share, 0.0 <= self.share <= 1.0, "must lie in [0, 1]")
        for name in ("F", "R", "LD", "LR"):
            v = getattr(self, name)
            _check(muscle, f"{label}.{name}", v, math.isfinite(v) and v >= 0.0, "must be >= 0 [1/s]")


@dataclass(frozen=True)
class MuscleParameters:
    """A Hill-type muscle with a rigid tendon and constant pennation (§2.2.2).

    Attributes:
        name: muscle name, unique in its set.
        F0: maximum isometric force [N], > 0.
        L0: optimal fiber length [m], > 0.
        tendon_length: LT, rigid tendon length [m], >= 0.
        pennation: alpha, constant pennation angle [rad], in [0, pi/2).
        Ldot0: maximum contraction velocity [m/s], > 0; default 10·L0 per second.
        a_min, a_max: activation bounds [-], 0 <= a_min <= a_max <= 1.
        fiber_types: motor-unit types in recruitment order; empty means no fatigue.
    """

    name: str
    F0: float
    L0: float
    tendon_length: float
    pennation: float = 0.0
    Ldot0: float | None = None
    a_min: float = 0.0
    a_max: float = 1.0
    fiber_types: tuple[FiberType, ...] = field(default_factory=tuple)

    def __post_init__(self):
        m = self.name
        numeric = ("F0", "L0", "tendon_length", "pennation", "a_min", "a_max")
        numeric += () if self.Ldot0 is None else ("Ldot0",)
        _numbers(m, {name: getattr(self, name) for name in numeric})
        _check(m, "F0", self.F0, math.isfinite(self.F0) and self.F0 > 0, "must be > 0 [N]")
        _check(m, "L0", self.L0, math.isfinite(self.L0) and self.L0 > 0, "must be > 0 [m]")
        _check(m, "tendon_length", self.tendon_length,
               math.isfinite(self.tendon_length) and self.tendon_length >= 0, "must be >= 0 [m]")
        _check(m, "pennation", self.pennation, 0.0 <= self.pennation < math.pi / 2,
               "must lie in [0, pi/2) [rad]")
        if self.Ldot0 is None:
            object.__setattr__(self, "Ldot0", 10.0 * self.L0)
        _check(m, "Ldot0", self.Ldot0, math.isfinite(self.Ldot0) and self.Ldot0 > 0, "must be > 0 [m/s]")
        _check(m, "a_min", self.a_min, 0.0 <= self.a_min <= 1.0, "must lie in [0, 1]")
        _check(m, "a_max", self.a_max, 0.0 <= self.a_max <= 1.0, "must lie in [0, 1]")
        _check(m, "a_min", self.a_min, self.a_min <= self.a_max, f"must not exceed a_max = {self.a_max}")
        object.__setattr__(self, "fiber_types", tuple(self.fiber_types))
        for ft in self.fiber_types:
            ft.validate(m)
        if self.fiber_types:
            total = sum(ft.share for ft in self.fiber_types)
            _check(m, "fiber_types.share", total, abs(total - 1.0) <= 1e-9, "(sum of shares) must be 1")

    @property
    def pcsa(self) -> float:
        """Physiological cross-sectional area [m²]: F0 / (31.39 N/cm²) (§2.2.2)."""
        return self.F0 / SPECIFIC_TENSION

    @property
    def fatigable(self) -> bool:
        """The muscle has fiber types, so it fatigues (Eq. 2.12–2.17); without, its RC stays 1."""
        return bool(self.fiber_types)

