"""The imported limb's files: the URDF, the muscle set (TOML) and the README.

The URDF is built with :mod:`xml.etree.ElementTree` (indented by ``ET.indent``); the model's
attribution and what the import approximated stand in XML comments at the top of ``<robot>``.
The muscle set is written by :func:`pipeline.io.muscle_set_toml.muscle_set_toml`; its
``[source]`` table carries the attribution, the meaning of the fields, the import's notes and,
per muscle, its OpenSim class, the OpenSim names of its path points and what the import changed.
Numbers are written to full precision (``repr``), magnitudes below 1e-15 as 0.
"""

from __future__ import annotations

import textwrap
import xml.etree.ElementTree as ET

from pipeline.io.muscle_set_toml import muscle_set_toml, number, wrapped
from pipeline.io.osim.limb import Limb
from pipeline.io.osim.model import OsimModel
from pipeline.multibody.rotations import rpy_from_matrix
from pipeline.multibody.urdf import NATMUS_NAMESPACE, CoupledTranslation

ET.register_namespace("natmus", NATMUS_NAMESPACE)

GENERATED_BY = "python -m pipeline import-osim"

FIELDS = {"F0": "max_isometric_force [N]", "L0": "optimal_fiber_length [m]",
          "tendon_length": "tendon_slack_length [m]", "pennation": "pennation_angle_at_optimal [rad]",
          "Ldot0": "max_contraction_velocity x optimal_fiber_length [m/s]",
          "link": "OpenSim body; xyz [m] in its frame", "active": "ConditionalPathPoint",
          "moving": "MovingPathPoint sampled from its spline"}
"""What the muscle set's fields are in OpenSim's terms (in a ``thesis`` set OpenSim's other muscle
properties are not used)."""

THELEN2003_FIELDS = {"a_min": "min_control (default: minimum_activation), the floor of static optimisation",
                     "a_max": "max_control (default 1)",
                     "thelen2003": "the Thelen2003Muscle properties, under their OpenSim names"}
"""The fields a ``thelen2003`` set adds, in OpenSim's terms."""

MILLARD2012_FIELDS = {"a_min": "min_control (default 0.01, at least minimum_activation), the floor of static "
                      "optimisation", "a_max": "max_control (default 1)",
                      "millard2012": "the Millard2012EquilibriumMuscle properties and its curves' (sub-tables), "
                      "under their OpenSim names"}
"""The fields a ``millard2012`` set adds, in OpenSim's terms."""

COMMENT_WIDTH = 110
"""Characters per line of the URDF's comments."""


def _lines(text: str, width: int) -> list[str]:
    """``text`` in lines of at most ``width`` characters, broken at spaces only (URLs stay whole)."""
    return textwrap.wrap(text, width, break_on_hyphens=False, break_long_words=False)


def _attribution(model: OsimModel) -> list[str]:
    out = [f"Generated from the OpenSim model '{model.name}' ({model.file.name}) by `{GENERATED_BY}`."]
    if model.credits:
        out.append(f"Model credits and licence (attribution required): {model.credits}")
    if model.publications:
        out.append(f"Publications: {model.publications}")
    return out


def _text(value: float) -> str:
    return repr(number(value))


def _vector(values) -> str:
    return " ".join(_text(v) for v in values)


def _comments(parent: ET.Element, text: str, width: int = COMMENT_WIDTH) -> None:
    """``text`` as XML comments under ``parent``, one per line ('--' may not appear in a comment)."""
    for line in _lines(text.replace("--", "- -"), width):
        parent.append(ET.Comment(f" {line} "))


def _coupled_translation(joint: ET.Element, coupling: CoupledTranslation) -> None:
    """``<natmus:coupled_translation>`` under ``joint`` (format: :mod:`pipeline.multibody.urdf`)."""
    ns = "{" + NATMUS_NAMESPACE + "}"
    element = ET.SubElement(joint, ns + "coupled_translation", parent_xyz=_vector(coupling.parent_xyz),
                            child_xyz=_vector(coupling.child_xyz))
    for axis, f in zip(coupling.axes, coupling.functions, strict=True):
        translation = ET.SubElement(element, ns + "translation", axis=_vector(axis))
        for start, end, coefficients in zip(f.x[:-1], f.x[1:], f.c.T, strict=True):
            ET.SubElement(translation, ns + "piece", start=_text(start), end=_text(end),
                          coefficients=_vector(coefficients))


def urdf_text(limb: Limb) -> str:
    """The limb as URDF (XML text)."""
    robot = ET.Element("robot", name=limb.name)
    for paragraph in _attribution(limb.model) + list(limb.notes):
        _comments(robot, paragraph)
    for link in limb.links:
        if link.comment:
            _comments(robot, link.comment)
        element = ET.SubElement(robot, "link", name=link.name)
        inertial = ET.SubElement(element, "inertial")
        ET.SubElement(inertial, "origin", xyz=_vector(link.com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=_text(link.mass))
        I = link.inertia
        ET.SubElement(inertial, "inertia", ixx=_text(I[0, 0]), ixy=_text(I[0, 1]), ixz=_text(I[0, 2]),
                      iyy=_text(I[1, 1]), iyz=_text(I[1, 2]), izz=_text(I[2, 2]))
        for v in link.visuals:
            visual = ET.SubElement(element, "visual")
            ET.SubElement(visual, "origin", xyz="0 0 0", rpy="0 0 0")
            ET.SubElement(ET.SubElement(visual, "geometry"), "mesh", filename=v.filename, scale=_vector(v.scale))
    for j in limb.joints:
        if j.comment:
            _comments(robot, j.comment, COMMENT_WIDTH - 4)
        joint = ET.SubElement(robot, "joint", name=j.name, type=j.kind)
        ET.SubElement(joint, "parent", link=j.parent)
        ET.SubElement(joint, "child", link=j.child)
        ET.SubElement(joint, "origin", xyz=_vector(j.origin[:3, 3]), rpy=_vector(rpy_from_matrix(j.origin[:3, :3])))
        if j.kind in ("revolute", "prismatic"):
            ET.SubElement(joint, "axis", xyz=_vector(j.axis))
            lo, hi = j.limits
            ET.SubElement(joint, "limit", lower=_text(lo), upper=_text(hi), effort="0", velocity="0")
        if j.coupling is not None:
            _coupled_translation(joint, j.coupling)
    ET.indent(robot, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def muscle_source(limb: Limb) -> dict:
    """The ``[source]`` table of the limb's muscle set: attribution, field meanings, notes, and per muscle
    its OpenSim class, path point names and changes."""
    model = limb.model
    source = {"generated_by": GENERATED_BY, "model": model.name, "model_file": model.file.name}
    if model.credits:
        source["credits"] = wrapped(model.credits)
    if model.publications:
        source["publications"] = wrapped(model.publications)
    source["notes"] = list(limb.notes)
    source["fields"] = FIELDS | {"thelen2003": THELEN2003_FIELDS, "millard2012": MILLARD2012_FIELDS}.get(
        limb.muscle_set.model, {})
    source["muscles"] = {name: {"opensim_class": s.opensim_class, "path_points": list(s.path_points),
                                **({"changes": list(s.changes)} if s.changes else {})}
                         for name, s in limb.muscle_sources.items()}
    return source


def muscles_toml_text(limb: Limb) -> str:
    """The muscle set as TOML (format of :mod:`pipeline.musculoskeletal.muscle_set`), provenance in ``[source]``."""
    return muscle_set_toml(limb.muscle_set, muscle_source(limb))


def readme_text(limb: Limb, command: str) -> str:
    """The README (Markdown) of the limb's folder: the command, the attribution, what the import did."""
    model = limb.model
    out = [f"# {limb.name}", "",
           f"Generated from the OpenSim model `{model.file.name}` (model name '{model.name}') by", "",
           f"    {command}", "",
           "Do not edit `*.urdf` or `muscles.toml` by hand: change the command and run it again",
           "(see `docs/osim_import.md`).", "", "## Attribution", ""]
    if model.credits:
        out += _lines(model.credits, 100) + [""]
    if model.publications:
        out += ["Publications:", ""] + _lines(model.publications, 100) + [""]
    out += ["The model is distributed under the Creative Commons Attribution 3.0 licence (CC BY 3.0,",
            "http://creativecommons.org/licenses/by/3.0/) as its credits state; the files here are",
            "derived from it (converted to URDF, our muscle-set format and, in `meshes/`, OBJ files of",
            "its bone surfaces) and keep that attribution.",
            "`muscles.toml` repeats it in its `[source]` table, with the OpenSim names of every muscle's",
            "path points.", "", "## What the import did", ""]
    out += [f"- {n}" for n in limb.notes] or ["- nothing approximated"]
    out += ["", f"Links: {', '.join(link.name for link in limb.links)}.",
            f"Joints: {', '.join(f'{j.name} ({j.kind})' for j in limb.joints)}.",
            f"Muscles ({limb.muscle_set.model} model, `pipeline/musculoskeletal/muscle_set.py`): "
            f"{', '.join(limb.muscle_set.names)}.", ""]
    return "\n".join(out)
