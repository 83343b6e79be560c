"""Muscle fatigue: three compartments per fiber type and a recruitment hierarchy (§2.2.3).

Motor units are active (MA), resting (MR) or fatigued (MF), as fractions of
the whole muscle. A muscle is made of fiber types k (recruited in order,
e.g. slow S, fast fatigue-resistant FR, fast fatigable FF), each with share
p_k (Σ p_k = 1), its own rates and its own compartments, summing to p_k:

    dMR_k/dt = −C_k + R_k·MF_k                      (Eq. 2.14)
    dMA_k/dt =  C_k − F_k·MA_k                      (Eq. 2.15)
    dMF_k/dt =  F_k·MA_k − R_k·MF_k                 (Eq. 2.16)

The controller, in normalised units (MODEL.md §3; the thesis's Eq. 2.17 is
this multiplied by Fhat_CE), drives MA_k towards the type's target TL_k:

    C_k = LR_k·(TL_k − MA_k)   if TL_k ≤ MA_k                 relax
        = LD_k·(TL_k − MA_k)   if MA_k < TL_k ≤ MA_k + MR_k   develop
        = LD_k·MR_k            if TL_k > MA_k + MR_k          saturate

Residual capacity RC = Σ_k (MA_k + MR_k) = 1 − Σ_k MF_k (Eq. 2.12); the
contractile force is F_CE = a·RC·Fhat_CE (Eq. 2.13) and the muscle's target
load is TL = F_CE / Fhat_CE ∈ [0, 1] (the passive force plays no part).

Recruitment (Henneman; Xia & Law): the target load is split over the types
in order, each taking what it can before the next is recruited:
``TL_k = clip(TL − Σ_{j<k} ceiling_j, 0, ceiling_k)``, the last type taking
any excess. The thesis says only that FR fibers are recruited "when the RC of
all slow fibers is fully solicited"; the ceiling is therefore an option:

- ``"share"``: a type takes up to its share p_k (its fresh capacity);
- ``"capacity"``: a type takes up to its current residual capacity MA_k + MR_k,
  so a fatigued type hands its load on to the next one.

Rest recovery (Looft, Herkert & Frey-Law 2018, J. Biomech. 77:16–25, the
"3CC-r" model): during rest intervals, i.e. when the muscle's target load is
zero, recovery is faster, R replaced by r·R; they fit r = 15 for most joints
(30 for the hand). ``rest_recovery = r`` (default 1: the thesis's model).
Some implementations (e.g. User-in-the-Box) apply r whenever MA ≥ TL; here r
applies, as in the paper, only when the muscle's TL = 0.

Integration: the thesis used forward Euler (its §4.4 names the error; :func:`advance_euler`
keeps it for comparison). :func:`advance` integrates exactly for a target load held constant over
the step, whatever its length: the right-hand side is then piecewise affine and continuous in the
state, and :mod:`muscles.fatigue_exact` solves it regime by regime (a closed form for a muscle of one
fiber type that keeps its regime; otherwise matrix exponentials, with the regime switches found by
root finding). MF is carried as p_k − MA_k − MR_k, so the compartments sum to p_k to rounding, and
are clipped at 0 against rounding. Exact to ~1e-14 for a constant TL (~1e-13 for steps hundreds of
times longer than 1/LD).

Units: compartments, shares and target loads are fractions [-]; rates F, R, LD, LR and the
controller C [1/s]; time [s].

Arguments are checked (:mod:`muscles.arguments`, :class:`~muscles.arguments.ArgumentError` naming
the argument): a :class:`FatigueState` must match its :class:`FiberArrays` in shape, hold finite
compartments >= 0 and sum, type by type, to the shares within :data:`SUM_TOLERANCE`; target loads
must be finite (they are clipped to [0, 1]), steps finite and >= 0. :func:`advance` and
:func:`residual_capacity`, which the pipeline calls at every frame, take ``check=False`` to skip
the checks for a state that :func:`advance` or :func:`fresh_state` returned.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from muscles import fatigue_exact
from muscles.arguments import ArgumentError, non_negative, one_of, real
from muscles.fatigue_exact import CEILINGS, SUM_TOLERANCE
from muscles.parameters import MuscleParameters

Ceiling = Literal["share", "capacity"]



@dataclass(frozen=True)
class FiberArrays:
    """Fiber-type parameters of several muscles as ``(n_muscles, n_types)`` arrays (types in recruitment order).

    Muscles with fewer types are padded with zero-share types; a muscle with
    no types at all (all shares zero) is not fatigable: it has no
    compartments and its RC stays 1.

    Attributes:
        names: per muscle, its types' names.
        share: p_k [-]; F: fatigue rates, R: recovery rates, LD: development gains,
            LR: relaxation gains, all [1/s] (:class:`~muscles.parameters.FiberType`).
    """

    names: tuple[tuple[str, ...], ...]
    share: np.ndarray
    F: np.ndarray
    R: np.ndarray
    LD: np.ndarray
    LR: np.ndarray

    def __post_init__(self):
        f = "FiberArrays"
        share = real(f, "share", self.share, 0.0, 1.0, unit="[-]")
        if share.ndim != 2:
            raise ArgumentError(f, "share", "must be a (n_muscles, n_types) array", share.shape)
        object.__setattr__(self, "share", share)
        for name in ("F", "R", "LD", "LR"):
            rates = non_negative(f, name, getattr(self, name), "[1/s]")
            if rates.shape != share.shape:
                raise ArgumentError(f, name, f"must have the shape of share {share.shape}", rates.shape)
            object.__setattr__(self, name, rates)
        totals = share.sum(axis=1)
        bad = (np.abs(totals) > SUM_TOLERANCE) & (np.abs(totals - 1.0) > SUM_TOLERANCE)
        if bad.any():
            m = int(np.argmax(bad))
            raise ArgumentError(f, "share", f"of muscle {m} must sum to 1 (or 0: not fatigable)", float(totals[m]))
        if len(self.names) != share.shape[0]:
            raise ArgumentError(f, "names", f"must name the types of each of the {share.shape[0]} muscles",
                                len(self.names))

    @property
    def n_muscles(self) -> int:
        return self.share.shape[0]

    @property
    def n_types(self) -> int:
        return self.share.shape[1]

    @property
    def fatigable(self) -> np.ndarray:
        """``(n_muscles,)`` bool: the muscle has fiber types."""
        return self.share.sum(axis=1) > 0

    @cached_property
    def _one_type(self) -> _OneTypeColumns:
        """The muscles of a single fiber type and their rates, as Python lists (computed once)."""
        single = (np.abs(self.share[:, 0] - 1.0) < 1e-15) & ~(self.share[:, 1:] > 0).any(axis=1)
        return _OneTypeColumns(single.tolist(), self.F[:, 0].tolist(), self.LD[:, 0].tolist(),
                              self.LR[:, 0].tolist())


@dataclass(frozen=True)
class _OneTypeColumns:
    """Per muscle, as Python lists for the scalar one-type step: a single fiber type (share 1)?, its rates [1/s].

    The rates are those of the first type, meaningful where ``single``.
    """

    single: list[bool]
    F: list[float]
    LD: list[float]
    LR: list[float]


def fiber_arrays(params: Sequence[MuscleParameters]) -> FiberArrays:
    """Stack the fiber types of ``params`` (in recruitment order) into :class:`FiberArrays`."""
    params = list(params)
    for i, p in enumerate(params):
        if not isinstance(p, MuscleParameters):
            raise ArgumentError("fiber_arrays", f"params[{i}]", "must be a MuscleParameters", type(p).__name__)
    n_types = max([len(p.fiber_types) for p in params] + [1])
    shape = (len(params), n_types)
    arrays = {name: np.zeros(shape) for name in ("share", "F", "R", "LD", "LR")}
    for m, p in enumerate(params):
        for k, ft in enumerate(p.fiber_types):
            for name, values in arrays.items():
                values[m, k] = float(getattr(ft, name))
    names = tuple(tuple(ft.name for ft in p.fiber_types) for p in params)
    return FiberArrays(names=names, **arrays)


@dataclass(frozen=True)
class FatigueState:
    """Compartments MA, MR, MF, each ``(n_muscles, n_types)``, fractions of the muscle [-]."""

    MA: np.ndarray
    MR: np.ndarray
    MF: np.ndarray

    def copy(self) -> FatigueState:
        return FatigueState(self.MA.copy(), self.MR.copy(), self.MF.copy())


def fresh_state(arrays: FiberArrays) -> FatigueState:
    """All motor units resting: MR_k = p_k, MA = MF = 0."""
    _check_arrays("fresh_state", arrays)
    zeros = np.zeros_like(arrays.share)
    return FatigueState(zeros.copy(), arrays.share.astype(float).copy(), zeros.copy())


def residual_capacity(state: FatigueState, *, check: bool = True) -> np.ndarray:
    """RC = MA + MR = 1 − MF per muscle, ``(n_muscles,)`` [-] (Eq. 2.12).

    Written as 1 − Σ MF so that a non-fatigable muscle (no compartments) has RC = 1. ``check``:
    the compartments must be finite, >= 0 and sum over the types to 1 (or 0) per muscle;
    ``check=False`` skips that (for a state :func:`advance` returned).
    """
    if check:
        _check_state("residual_capacity", state)
    return 1.0 - state.MF.sum(axis=-1)


def _check_arrays(function: str, arrays) -> None:
    if not isinstance(arrays, FiberArrays):
        raise ArgumentError(function, "arrays", "must be a FiberArrays (muscles.fatigue.fiber_arrays)",
                            type(arrays).__name__)


def _check_state(function: str, state, arrays: FiberArrays | None = None, signs: bool = True) -> None:
    """Raise :class:`ArgumentError` unless ``state`` is a FatigueState of finite compartments >= 0 that sum
    to the shares of ``arrays`` type by type (without ``arrays``: to 1 or 0 per muscle), within
    :data:`SUM_TOLERANCE` (``signs=False``: any sign, for the right-hand side an integrator evaluates
    at its stages)."""
    if not isinstance(state, FatigueState):
        raise ArgumentError(function, "state", "must be a FatigueState", type(state).__name__)
    shape = None if arrays is None else arrays.share.shape
    low = -SUM_TOLERANCE if signs else -np.inf
    parts = []
    for name in ("MA", "MR", "MF"):
        x = real(function, f"state.{name}", getattr(state, name), low, unit="[-]")
        shape = x.shape if shape is None else shape
        if x.ndim != 2 or x.shape != shape:
            raise ArgumentError(function, f"state.{name}", f"must have the shape {shape} (n_muscles, n_types)"
                                + ("" if arrays is None else " of the fiber arrays"), x.shape)
        parts.append(x)
    total = parts[0] + parts[1] + parts[2]
    if arrays is None:
        per_muscle = total.sum(axis=1)
        bad = np.minimum(np.abs(per_muscle), np.abs(per_muscle - 1.0)) > SUM_TOLERANCE
        if bad.any():
            m = int(np.argmax(bad))
            raise ArgumentError(function, "state", f"compartments of muscle {m} must sum to 1 (MA + MR + MF over "
                                f"the fiber types, within {SUM_TOLERANCE:g})", float(per_muscle[m]))
        return
    bad = np.abs(total - arrays.share) > SUM_TOLERANCE
    if bad.any():
        m, k = (int(i) for i in np.argwhere(bad)[0])
        raise ArgumentError(function, "state", f"compartments MA + MR + MF of muscle {m}, fiber type {k} must sum "
                            f"to its share {arrays.share[m, k]:g} (within {SUM_TOLERANCE:g})", float(total[m, k]))


def _check_ceiling(function: str, ceiling: str) -> None:
    one_of(function, "ceiling", ceiling, CEILINGS)


def _check_rest_recovery(function: str, rest_recovery: float) -> None:
    non_negative(function, "rest_recovery", rest_recovery, "[-]")


def _target_loads(target_load, n_muscles: int, function: str | None = None) -> np.ndarray:
    """TL per muscle ``(n_muscles,)`` clipped to [0, 1]; checked finite unless ``function`` is None."""
    tl = np.asarray(target_load, dtype=float) if function is None else real(function, "target_load", target_load)
    if tl.shape != (n_muscles,):
        try:
            tl = np.broadcast_to(tl, (n_muscles,))
        except ValueError:
            raise ArgumentError(function or "advance", "target_load", f"must be a number or one per muscle "
                                f"({n_muscles},)", tl.shape) from None
    return np.minimum(np.maximum(tl, 0.0), 1.0)


def _last_type(share: np.ndarray) -> np.ndarray:
    """Index of the last type with a positive share, per muscle (-1 if none)."""
    k = np.arange(share.shape[1])
    return np.where(share > 0, k, -1).max(axis=1)


def type_target_loads(target_load, state: FatigueState, arrays: FiberArrays,
                      ceiling: Ceiling = "share") -> np.ndarray:
    """Per-type target loads TL_k ``(n_muscles, n_types)`` [-] (S → FR → FF hierarchy).

    ``target_load`` [-] (scalar or ``(n_muscles,)``, finite) is clipped to [0, 1].
    Each type takes ``clip(TL − Σ_{j<k} ceiling_j, 0, ceiling_k)`` with
    ``ceiling_k = p_k`` (``"share"``) or ``MA_k + MR_k`` (``"capacity"``); the
    last type also takes whatever exceeds the ceilings.
    """
    f = "type_target_loads"
    _check_arrays(f, arrays)
    _check_state(f, state, arrays)
    _check_ceiling(f, ceiling)
    return _type_target_loads(_target_loads(target_load, arrays.n_muscles, f), state, arrays, ceiling)


def _type_target_loads(tl: np.ndarray, state: FatigueState, arrays: FiberArrays, ceiling: Ceiling) -> np.ndarray:
    caps = arrays.share if ceiling == "share" else state.MA + state.MR
    caps = np.where(arrays.share > 0, caps, 0.0)
    remaining = tl[:, None] - (np.cumsum(caps, axis=1) - caps)
    per_type = np.clip(remaining, 0.0, caps)
    last = _last_type(arrays.share)
    rows = np.flatnonzero(last >= 0)
    per_type[rows, last[rows]] = np.maximum(remaining[rows, last[rows]], 0.0)
    return per_type


def _recovery_rates(tl: np.ndarray, arrays: FiberArrays, rest_recovery: float) -> np.ndarray:
    return arrays.R * np.where(tl == 0.0, rest_recovery, 1.0)[:, None]


def controller(per_type_target: np.ndarray, state: FatigueState, arrays: FiberArrays) -> np.ndarray:
    """Controller C_k [1/s] of Eq. 2.17 in normalised units, ``(n_muscles, n_types)``.

    ``per_type_target``: TL_k [-] >= 0 of each type (:func:`type_target_loads`), the shape of the state.
    """
    f = "controller"
    _check_arrays(f, arrays)
    _check_state(f, state, arrays)
    tl = non_negative(f, "per_type_target", per_type_target, "[-]")
    if tl.shape != arrays.share.shape:
        raise ArgumentError(f, "per_type_target", f"must have the shape {arrays.share.shape} of the state", tl.shape)
    return _controller(tl, state, arrays)


def _controller(tl: np.ndarray, state: FatigueState, arrays: FiberArrays) -> np.ndarray:
    MA, MR = state.MA, state.MR
    return np.where(tl <= MA, arrays.LR * (tl - MA),
                    np.where(tl <= MA + MR, arrays.LD * (tl - MA), arrays.LD * MR))


def fatigue_rates(state: FatigueState, target_load, arrays: FiberArrays,
                  ceiling: Ceiling = "share", rest_recovery: float = 1.0) -> FatigueState:
    """Time derivatives (dMA/dt, dMR/dt, dMF/dt) [1/s] of Eq. 2.14–2.17, as a FatigueState.

    The compartments may be of any sign (an integrator's stages overshoot) but must sum to the shares.
    """
    f = "fatigue_rates"
    tl = _checked_step_arguments(f, state, target_load, 0.0, arrays, ceiling, rest_recovery, signs=False)
    return _fatigue_rates(state, tl, arrays, ceiling, rest_recovery)


def _fatigue_rates(state: FatigueState, tl: np.ndarray, arrays: FiberArrays, ceiling: Ceiling,
                   rest_recovery: float) -> FatigueState:
    c = _controller(_type_target_loads(tl, state, arrays, ceiling), state, arrays)
    r = _recovery_rates(tl, arrays, rest_recovery)
    live = arrays.share > 0
    dMA = np.where(live, c - arrays.F * state.MA, 0.0)
    dMR = np.where(live, -c + r * state.MF, 0.0)
    dMF = np.where(live, arrays.F * state.MA - r * state.MF, 0.0)
    return FatigueState(dMA, dMR, dMF)


def _checked_step_arguments(function: str, state, target_load, dt, arrays, ceiling, rest_recovery,
                            signs: bool = True) -> np.ndarray:
    """Check the arguments of a step (or of the rates); the target loads, clipped to [0, 1]."""
    _check_arrays(function, arrays)
    _check_state(function, state, arrays, signs)
    _check_ceiling(function, ceiling)
    _check_rest_recovery(function, rest_recovery)
    non_negative(function, "dt", dt, "[s]")
    return _target_loads(target_load, arrays.n_muscles, function)


def advance_euler(state: FatigueState, target_load, dt: float, arrays: FiberArrays,
                  ceiling: Ceiling = "share", rest_recovery: float = 1.0) -> FatigueState:
    """One forward-Euler step (the thesis's Eq. 4.5), for comparison only.

    Keeps the sum of the compartments but not their signs: for LD·dt > 2 it
    is unstable. Use :func:`advance`.
    """
    tl = _checked_step_arguments("advance_euler", state, target_load, dt, arrays, ceiling, rest_recovery)
    d = _fatigue_rates(state, tl, arrays, ceiling, rest_recovery)
    return FatigueState(state.MA + dt * d.MA, state.MR + dt * d.MR, state.MF + dt * d.MF)


def advance(state: FatigueState, target_load, dt: float, arrays: FiberArrays,
            ceiling: Ceiling = "share", rest_recovery: float = 1.0, *, check: bool = True) -> FatigueState:
    """The compartments after ``dt`` seconds at constant target load (exact).

    Args:
        state: compartments at the start of the step.
        target_load: TL = F_CE / Fhat_CE [-] per muscle (scalar or ``(n_muscles,)``),
            held constant over the step, clipped to [0, 1].
        dt: step [s], >= 0; any length (the solution is exact, not a scheme).
        arrays: fiber types (:func:`fiber_arrays`).
        ceiling: ``"share"`` or ``"capacity"`` (see the module docstring).
        rest_recovery: Looft et al.'s r, multiplying R when TL = 0.
        check: check the arguments (default); False skips the checks, for a loop that passes back the
            state this function (or :func:`fresh_state`) returned, as the pipeline's per-frame loops do.

    Returns:
        A new :class:`FatigueState`; MA, MR, MF >= 0 and Σ_k = p_k to ~1e-16.
    """
    if check:
        tl = _checked_step_arguments("advance", state, target_load, dt, arrays, ceiling, rest_recovery)
    else:
        tl = _target_loads(target_load, arrays.n_muscles)
    R = _recovery_rates(tl, arrays, rest_recovery)
    new = state.copy()
    if dt == 0:
        return new
    one = arrays._one_type
    MA, MR, tls, Rs = state.MA[:, 0].tolist(), state.MR[:, 0].tolist(), tl.tolist(), R[:, 0].tolist()
    piecewise = []
    for m in range(arrays.n_muscles):
        if one.single[m]:
            after = fatigue_exact.one_type_compartments_after(MA[m], MR[m], tls[m], dt, one.F[m], Rs[m],
                                                              one.LD[m], one.LR[m], check=False)
            if after is not None:
                new.MA[m, 0], new.MR[m, 0], new.MF[m, 0] = after
                continue
        piecewise.append(m)
    if piecewise:
        _advance_piecewise(state, new, tl, dt, arrays, R, ceiling, piecewise)
    return new


def _advance_piecewise(state: FatigueState, new: FatigueState, tl: np.ndarray, dt: float, arrays: FiberArrays,
                       R: np.ndarray, ceiling: Ceiling, muscles: list[int]) -> None:
    """Advance ``muscles`` in place in ``new`` by the piecewise solver (R: the step's recovery rates)."""
    if ceiling == "share":
        targets = _type_target_loads(tl, state, arrays, ceiling)
    for m in muscles:
        live = np.flatnonzero(arrays.share[m] > 0)
        if ceiling == "share":
            groups = [([k], targets[m, k]) for k in live]   # constant targets: each type is a system of its own
        else:
            groups = [(list(live), tl[m])] if live.size else []
        for ks, target in groups:
            rates = fatigue_exact.TypeRates(arrays.share[m, ks], arrays.F[m, ks], R[m, ks], arrays.LD[m, ks],
                                            arrays.LR[m, ks])
            new.MA[m, ks], new.MR[m, ks], new.MF[m, ks] = fatigue_exact.compartments_after(
                state.MA[m, ks], state.MR[m, ks], target, dt, rates, ceiling, check=False)
