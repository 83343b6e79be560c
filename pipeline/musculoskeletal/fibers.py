"""Muscles inside the equations of motion (thesis §3.3–3.5, Eq. 3.35–3.44).

For each frame and muscle, from the path length ``Lp`` and rate ``L̇p``, with the muscle set's model
(the thesis's, :mod:`muscles.hill`, OpenSim's Thelen2003Muscle, :mod:`muscles.thelen2003`, or OpenSim's
Millard2012EquilibriumMuscle with a rigid tendon, :mod:`muscles.millard2012`):

- fiber length, rate and pennation angle α with a rigid tendon: the thesis's constant pennation,
  ``L = (Lp − LT)/cos α``, ``L̇ = L̇p/cos α`` (MODEL.md §2); Thelen2003's and Millard2012's fixed-width pennation,
  ``L = √(h² + (Lp − LT)²)``, ``sin α = h/L``, ``L̇ = L̇p cos α``;
- the force capacities: ``F̂_CE(L, L̇)`` (thesis Eq. 2.7: F_L·F_V/F0; Thelen: F0·f_L·f_V at full
  activation) and ``F_PE(L)`` (thesis Eq. 2.11; Thelen's exponential), or, non-physiological,
  ``F̂_CE = F0`` and ``F_PE = 0`` (§4.4);
- the *transmission* τ, the path tension per newton of fiber force: cos α (the fiber pulls at α to
  the tendon);
- the generalised forces, with ``d = −∂Lp/∂q`` the generalised direction:
  ``g_PE = Σ_m d_m τ_m F_PE,m`` and ``χ[:, m] = d_m τ_m RC_m F̂_CE,m``
  (Eq. 3.35–3.36), so that the muscles add ``g_PE + χ a`` to the applied forces
  and the equations of motion read ``Φqᵀ λ − χ a = g_ext + g_PE − M q̈`` (Eq. 3.43–3.44).

Two semantics (:data:`SEMANTICS`): ``"thesis"`` as above; ``"opensim"``, OpenSim's static
optimisation (``StaticOptimizationTarget``): no passive force (``F_PE = 0``), each muscle's capacity
its active fiber force at full activation with a rigid tendon, ``F̂_CE τ = F0 f_L f_V cos α`` along
the tendon, and with physiology off ``a·F0`` applied along the tendon (τ = 1). For Millard2012 muscles OpenSim
4.6 projects that force with the pennation angle of the *normalised* fiber length, ``τ = cos(asin(L0 sin α0 /
(L/L0)))`` (:meth:`muscles.millard2012.Millard2012Arrays.opensim_active_force_along_tendon`), and so does this
semantics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muscles.hill import MuscleArrays
from muscles.millard2012 import Millard2012Arrays
from muscles.thelen2003 import Thelen2003Arrays

SEMANTICS = ("thesis", "opensim")
"""How a muscle enters the frame problem: the thesis's (passive and active forces), OpenSim's static
optimisation (active force at full activation only, along the tendon)."""

TENDONS = ("rigid", "elastic")
"""The tendon models of forward dynamics: the thesis's rigid tendon, Thelen2003's elastic one (a ``thelen2003``
muscle set; :mod:`muscles.elastic_tendon`)."""


@dataclass(frozen=True)
class FiberState:
    """Per frame and muscle (n_frames, n_muscles): fiber kinematics and force capacities.

    Attributes:
        length: fiber length L [m]; velocity: L̇ [m/s], positive lengthening;
        fhat_ce: fresh available contractile force F̂_CE [N], along the fiber;
        f_pe: passive force F_PE [N], along the fiber;
        direction: (n_frames, n_muscles, n_q) −∂Lp/∂q · τ: generalised force per newton of fiber force;
        path_length: musculotendon (path) length Lp [m];
        pennation: pennation angle α [rad];
        transmission: τ, path tension per newton of fiber force [-] (cos α, or 1: module docstring).
    """

    length: np.ndarray
    velocity: np.ndarray
    fhat_ce: np.ndarray
    f_pe: np.ndarray
    direction: np.ndarray
    path_length: np.ndarray
    pennation: np.ndarray
    transmission: np.ndarray

    @property
    def tendon_length(self) -> np.ndarray:
        """Tendon length Lp − L cos α [m]: the tendon slack length with a rigid tendon (to rounding)."""
        return self.path_length - self.length * np.cos(self.pennation)


def no_fibers(n_frames: int, n_q: int) -> FiberState:
    """The :class:`FiberState` of no muscles over ``n_frames`` frames of a model with ``n_q`` coordinates."""
    empty = np.zeros((n_frames, 0))
    return FiberState(empty, empty, empty, empty, np.zeros((n_frames, 0, n_q)), empty, empty, empty)


def fiber_state(path_length, path_rate, path_gradient, m: MuscleArrays, physiological: bool = True, *,
                thelen: Thelen2003Arrays | None = None, semantics: str = "thesis",
                millard: Millard2012Arrays | None = None) -> FiberState:
    """Fiber kinematics and force capacities from path kinematics (all frames at once).

    ``path_length``, ``path_rate``: (n_frames, n_muscles) [m, m/s]; ``path_gradient``:
    (n_frames, n_muscles, n_q) ∂Lp/∂q; ``m``: :func:`muscles.hill.muscle_arrays` of the set;
    ``thelen``: the set's :meth:`~pipeline.musculoskeletal.muscle_set.MuscleSet.thelen2003_arrays`
    (None: the thesis's model); ``millard``: its
    :meth:`~pipeline.musculoskeletal.muscle_set.MuscleSet.millard2012_arrays` instead (a Millard2012 set);
    ``semantics``: one of :data:`SEMANTICS`.
    """
    if semantics not in SEMANTICS:
        raise ValueError(f"semantics {semantics!r} is not one of {SEMANTICS}")
    if thelen is not None and millard is not None:
        raise ValueError("a muscle set has one model: give thelen or millard, not both")
    path_length = np.asarray(path_length, dtype=float)
    curves = thelen if thelen is not None else millard
    if curves is None:
        L = m.fiber_length(path_length)
        Ld = m.fiber_velocity(path_rate)
        pennation = np.broadcast_to(m.pennation, L.shape)
    else:
        L = curves.fiber_length(path_length)
        pennation = curves.pennation_angle(L)
        Ld = np.asarray(path_rate, dtype=float) * np.cos(pennation)
    transmission = np.cos(pennation)
    if physiological:
        fhat = m.fhat_ce(L, Ld) if curves is None else curves.active_force(L, Ld)
        fpe = np.zeros_like(L) if semantics == "opensim" else (m.passive_force(L) if curves is None
                                                               else curves.passive_force(L))
        if millard is not None and semantics == "opensim":
            transmission = np.cos(millard.pennation_angle(L / millard.L0))
    else:
        fhat = np.broadcast_to(m.F0, L.shape).copy()
        fpe = np.zeros_like(L)
        if semantics == "opensim":
            transmission = np.ones_like(L)
    direction = -path_gradient * transmission[..., None]
    return FiberState(L, Ld, fhat, fpe, direction, path_length, pennation, transmission)


def passive_generalized_force(state: FiberState) -> np.ndarray:
    """g_PE (n_frames, n_q) [N or N·m per coordinate unit] (Eq. 3.35)."""
    return np.einsum("fmq,fm->fq", state.direction, state.f_pe)


def contractile_directions(state: FiberState, frame: int, rc: np.ndarray) -> np.ndarray:
    """χ at one frame (n_q, n_muscles): generalised force per unit activation (Eq. 3.36)."""
    return state.direction[frame].T * (state.fhat_ce[frame] * rc)[None, :]
