"""An OpenSim model whose Thelen2003Muscles are Millard2012EquilibriumMuscles: the same five parameters and paths,
OpenSim 4.6's default Millard2012 properties and curves, a rigid tendon (``ignore_tendon_compliance``).

Used by ``static_optimization.py`` (OpenSim's StaticOptimization on it) and by the tests (our import of it).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

THELEN_ONLY = ("FmaxTendonStrain", "FmaxMuscleStrain", "KshapeActive", "KshapePassive", "Af", "Flen",
               "fv_linear_extrap_threshold")
"""Thelen2003Muscle properties a Millard2012EquilibriumMuscle does not have (the others it shares: the five of every
muscle, maximum_pennation_angle, minimum_activation and the two time constants)."""


def millard2012_model(source: Path, target: Path) -> Path:
    """Write ``target``: the model file ``source`` with every Thelen2003Muscle made a Millard2012EquilibriumMuscle
    (tag renamed, the Thelen-only properties removed, ``ignore_tendon_compliance`` true)."""
    tree = ET.parse(source)
    for muscle in tree.getroot().iter("Thelen2003Muscle"):
        muscle.tag = "Millard2012EquilibriumMuscle"
        for name in THELEN_ONLY:
            for child in muscle.findall(name):
                muscle.remove(child)
        ET.SubElement(muscle, "ignore_tendon_compliance").text = "true"
    tree.write(target, encoding="UTF-8", xml_declaration=True)
    return target
