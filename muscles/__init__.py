"""Physics of one Hill-type muscle with fatigue, on numpy and scipy only (knows nothing of bodies).

- :mod:`muscles.parameters`: validated parameters (``MuscleParameters``, ``FiberType``).
- :mod:`muscles.activation`: excitation → activation (Eq. 2.1–2.3) and its inverse.
- :mod:`muscles.hill`: force–length–velocity, passive force, fiber geometry (Eq. 2.4–2.11).
- :mod:`muscles.fatigue`: three compartments per fiber type, recruitment, the step (Eq. 2.12–2.17).
- :mod:`muscles.fatigue_exact`: the exact step at constant target load, regime by regime.
- :mod:`muscles.thelen2003`: OpenSim's Thelen2003Muscle (curves, fixed-width pennation, activation).
- :mod:`muscles.elastic_tendon`: its elastic tendon (curve, energy), fiber equilibrium and fiber velocity.
- :mod:`muscles.arguments`: the checks of the public functions' arguments (``ArgumentError``).
"""

from muscles import activation, arguments, elastic_tendon, fatigue, fatigue_exact, hill, thelen2003
from muscles.arguments import ArgumentError
from muscles.parameters import SPECIFIC_TENSION, FiberType, MuscleParameters, ParameterError

__all__ = ["activation", "arguments", "elastic_tendon", "fatigue", "fatigue_exact", "hill", "thelen2003",
           "ArgumentError", "FiberType", "MuscleParameters", "ParameterError", "SPECIFIC_TENSION"]
