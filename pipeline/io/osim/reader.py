"""OpenSim 4 models (.osim) read with the standard library's XML parser.

No ``opensim`` package is needed. :func:`read_osim` returns an
:class:`~pipeline.io.osim.model.OsimModel` with what the importer and the path cross-checks need,
one reader per component kind:

- bodies (:func:`read_bodies`): mass [kg], mass centre [m] and inertia [kg·m²]
  (``Ixx Iyy Izz Ixy Ixz Iyz`` about the mass centre, in the body frame), and the wrap objects
  fixed in them;
- frames (:class:`Frames`): bodies, ground, and the joints' ``PhysicalOffsetFrame``s;
- joints (:func:`read_joint`): ``CustomJoint`` (its ``SpatialTransform``: rotation1..3 and
  translation1..3, each an axis and a function of one coordinate), ``PinJoint``, ``WeldJoint``;
- coordinates (:func:`read_coordinates`): range, default value, locked and clamped flags;
- constraints (:func:`read_constraints`): their class and the coordinates they couple;
- muscles (:func:`read_muscle`: any muscle class, its ``max_isometric_force``,
  ``optimal_fiber_length``, ``tendon_slack_length``, ``pennation_angle_at_optimal``,
  ``max_contraction_velocity``, ``min_control``, ``max_control`` and, for a Thelen2003Muscle, every
  property of :class:`muscles.thelen2003.Thelen2003Parameters`; a property the file omits takes
  OpenSim 4.6's default) and their ``GeometryPath``: path points (:func:`read_path_point`:
  ``PathPoint``, ``ConditionalPathPoint``, ``MovingPathPoint``) and ``PathWrap`` entries
  (:func:`read_path_wraps`). A muscle that cannot be read is kept with its error
  (``OsimModel.unreadable_muscles``): only an import that asks for it fails;
- functions (:func:`read_function`): those of :mod:`pipeline.io.osim.functions`.

Anything else that the model needs for the parts read raises :class:`InputError` naming the
component (its path in the model, e.g. ``jointset/knee_r/rotation1``) and the fix.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from muscles.millard2012 import CURVE_PROPERTIES, Millard2012Parameters
from muscles.thelen2003 import PARAMETER_NAMES as THELEN2003_PROPERTIES
from muscles.thelen2003 import Thelen2003Parameters
from pipeline.errors import InputError, require_file
from pipeline.io.osim.functions import (
    Constant,
    LinearFunction,
    MultiplierFunction,
    NaturalCubicSpline,
    OsimFunction,
    PiecewiseLinearFunction,
    PolynomialFunction,
    SimmSpline,
)
from pipeline.io.osim.model import (
    MILLARD2012_CLASS,
    MUSCLE_DEFAULTS,
    OSIM_GROUND,
    OSIM_GROUND_BODY,
    ROTATIONS,
    THELEN2003_CLASS,
    TRANSLATIONS,
    OsimBody,
    OsimConstraint,
    OsimCoordinate,
    OsimJoint,
    OsimModel,
    OsimMuscle,
    OsimPathPoint,
    PathWrap,
    TransformAxis,
    WrapObject,
    offset_transform,
)

OLDEST_VERSION = 40000
"""The ``OpenSimDocument Version`` of OpenSim 4.0, the oldest file format read."""

_SPLINES = {"SimmSpline": SimmSpline, "NaturalCubicSpline": NaturalCubicSpline,
            "PiecewiseLinearFunction": PiecewiseLinearFunction}


def parse_xml(path: str | Path, what: str) -> ET.Element:
    """The root element of an OpenSim XML file; a missing file or bad XML is an InputError."""
    path = require_file(path, what, (".osim", ".xml"))
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InputError(f"not valid XML: {exc}", file=path) from None


@dataclass(frozen=True)
class Properties:
    """Reads the properties (child elements) of components of one file; errors name the file."""

    file: Path

    def error(self, item: str, problem: str, fix: str | None = None) -> InputError:
        return InputError(problem, file=self.file, item=item, fix=fix)

    def numbers(self, el: ET.Element, tag: str, item: str, count: int | None = None,
                default: tuple[float, ...] | None = None) -> tuple[float, ...]:
        """The finite numbers of ``<tag>`` (``count`` of them if given); ``default`` if absent."""
        text = el.findtext(tag)
        if text is None:
            if default is not None:
                return default
            raise self.error(item, f"has no <{tag}>")
        try:
            values = tuple(float(s) for s in text.split())
        except ValueError:
            raise self.error(item, f"<{tag}> is not a list of numbers: {text.strip()!r}") from None
        if count is not None and len(values) != count:
            raise self.error(item, f"<{tag}> needs {count} numbers, has {len(values)}")
        if not all(math.isfinite(v) for v in values):
            raise self.error(item, f"<{tag}> has a non-finite number")
        return values

    def number(self, el: ET.Element, tag: str, item: str, default: float | None = None) -> float:
        return self.numbers(el, tag, item, 1, None if default is None else (default,))[0]

    def flag(self, el: ET.Element, tag: str, default: bool = False) -> bool:
        text = el.findtext(tag)
        return default if text is None else text.strip().lower() == "true"

    def text(self, el: ET.Element, tag: str) -> str:
        return (el.findtext(tag) or "").strip()


def _last_name(path_text: str | None) -> str | None:
    """Last element of a socket path: '/jointset/knee_r/knee_angle_r' -> 'knee_angle_r'."""
    if path_text is None or not path_text.strip():
        return None
    return path_text.strip().rstrip("/").split("/")[-1]


# --------------------------------------------------------------------------- functions

def read_function(props: Properties, el: ET.Element, item: str) -> OsimFunction:
    """The function element ``el`` (Constant, LinearFunction, … or MultiplierFunction)."""
    tag = el.tag
    if tag == "Constant":
        return Constant(props.number(el, "value", item))
    if tag == "LinearFunction":
        return LinearFunction(*props.numbers(el, "coefficients", item, 2))
    if tag == "PolynomialFunction":
        return PolynomialFunction(props.numbers(el, "coefficients", item))
    if tag in _SPLINES:
        x = props.numbers(el, "x", item)
        y = props.numbers(el, "y", item)
        if len(x) != len(y) or len(x) < 2 or np.any(np.diff(x) <= 0):
            raise props.error(item, f"{tag} needs x increasing and as many y as x (>= 2)")
        return _SPLINES[tag](x, y)
    if tag == "MultiplierFunction":
        inner = el.find("function")
        if inner is None or not len(inner):
            raise props.error(item, "MultiplierFunction has no <function>")
        return MultiplierFunction(read_function(props, inner[0], item), props.number(el, "scale", item, 1.0))
    raise props.error(item, f"function type {tag} is not supported",
                      fix="use Constant, LinearFunction, SimmSpline, NaturalCubicSpline, "
                          "PiecewiseLinearFunction, PolynomialFunction or MultiplierFunction")


def read_function_child(props: Properties, el: ET.Element, item: str) -> OsimFunction:
    """The one function element inside ``el`` (e.g. a TransformAxis)."""
    for child in el:
        if child.tag not in ("coordinates", "axis"):
            return read_function(props, child, item)
    raise props.error(item, "has no function")


# --------------------------------------------------------------------------- bodies and frames

def read_bodies(props: Properties, model_el: ET.Element) -> tuple[dict[str, OsimBody], dict[str, WrapObject]]:
    """The BodySet's bodies (ground first) and the wrap objects fixed in them, by name."""
    bodies = {OSIM_GROUND: OSIM_GROUND_BODY}
    wraps = {}
    for el in model_el.findall("BodySet/objects/*"):
        name = el.get("name")
        item = f"bodyset/{name}"
        if el.tag != "Body":
            raise props.error(item, f"{el.tag} is not supported", fix="use Body")
        bodies[name] = OsimBody(name, props.number(el, "mass", item), props.numbers(el, "mass_center", item, 3),
                                props.numbers(el, "inertia", item, 6))
        for w in el.findall("WrapObjectSet/objects/*"):
            wraps[w.get("name")] = read_wrap_object(props, w, name)
    return bodies, wraps


def read_wrap_object(props: Properties, el: ET.Element, body: str) -> WrapObject:
    """A wrap object of ``body`` with its placement and shape (OpenSim's defaults for absent properties)."""
    item = f"bodyset/{body}/{el.get('name')}"
    quadrant = props.text(el, "quadrant").lower() or "all"
    quadrant = {"+x": "x", "+y": "y", "+z": "z", "unassigned": "all"}.get(quadrant, quadrant)
    return WrapObject(el.get("name"), el.tag, body, props.numbers(el, "translation", item, 3, (0.0, 0.0, 0.0)),
                      props.numbers(el, "xyz_body_rotation", item, 3, (0.0, 0.0, 0.0)), props.flag(el, "active", True),
                      quadrant, props.number(el, "radius", item, 1.0), props.number(el, "length", item, 1.0),
                      props.numbers(el, "dimensions", item, 3, (1.0, 1.0, 1.0)),
                      props.number(el, "inner_radius", item, 0.01), props.number(el, "outer_radius", item, 0.05))


class Frames:
    """The model's physical frames by socket path: ``(body, X_body_frame)`` (4×4)."""

    def __init__(self, props: Properties, model_el: ET.Element, bodies: dict[str, OsimBody]):
        self.props = props
        self.frames: dict[str, tuple[str, np.ndarray]] = {f"/{OSIM_GROUND}": (OSIM_GROUND, np.eye(4))}
        ground_el = model_el.find("Ground")
        if ground_el is not None:
            self.frames[f"/{ground_el.get('name', OSIM_GROUND)}"] = (OSIM_GROUND, np.eye(4))
        for name in bodies:
            if name != OSIM_GROUND:
                self.frames[f"/bodyset/{name}"] = (name, np.eye(4))

    def add_offset_frames(self, joint_els: list[ET.Element]) -> None:
        """The joints' PhysicalOffsetFrames, in as many passes as frames sit on other offset frames."""
        pending = [(j.get("name"), f) for j in joint_els for f in j.findall("frames/PhysicalOffsetFrame")]
        while pending:
            left = []
            for joint, f in pending:
                parent = self.props.text(f, "socket_parent")
                parent_path = parent if parent.startswith("/") else f"/jointset/{joint}/{parent}"
                if parent_path not in self.frames:
                    left.append((joint, f))
                    continue
                body, X = self.frames[parent_path]
                item = f"jointset/{joint}/{f.get('name')}"
                X_offset = offset_transform(self.props.numbers(f, "translation", item, 3),
                                            self.props.numbers(f, "orientation", item, 3))
                self.frames[f"/jointset/{joint}/{f.get('name')}"] = (body, X @ X_offset)
            if len(left) == len(pending):
                joint, f = left[0]
                raise self.props.error(f"jointset/{joint}/{f.get('name')}",
                                       f"parent frame '{f.findtext('socket_parent')}' not found")
            pending = left

    def resolve(self, frame_path: str, item: str, joint: str | None = None) -> tuple[str, np.ndarray]:
        """(body, X_body_frame) of the frame a socket names (relative names: ``joint``'s frames, then bodies)."""
        key = frame_path.strip()
        if key.startswith("/"):
            candidates = [key]
        else:
            candidates = ([f"/jointset/{joint}/{key}"] if joint else []) + [f"/bodyset/{key}"]
        for candidate in candidates:
            if candidate in self.frames:
                return self.frames[candidate]
        raise self.props.error(item, f"frame '{frame_path}' not found",
                               fix="frames must be bodies, ground or PhysicalOffsetFrames of joints")


# --------------------------------------------------------------------------- joints

def read_coordinates(props: Properties, joint_el: ET.Element) -> tuple[OsimCoordinate, ...]:
    joint = joint_el.get("name")
    out = []
    for c in joint_el.findall("coordinates/Coordinate"):
        item = f"jointset/{joint}/{c.get('name')}"
        out.append(OsimCoordinate(c.get("name"), joint, props.number(c, "default_value", item, 0.0),
                                  props.numbers(c, "range", item, 2, (-math.inf, math.inf)),
                                  props.flag(c, "locked"), props.flag(c, "clamped")))
    return tuple(out)


def read_transform_axes(props: Properties, joint_el: ET.Element, coordinates: tuple[str, ...]
                        ) -> tuple[TransformAxis, ...]:
    """A CustomJoint's SpatialTransform: rotation1..3, translation1..3, each a function of <= 1 coordinate."""
    item = f"jointset/{joint_el.get('name')}"
    spatial = joint_el.find("SpatialTransform")
    if spatial is None:
        raise props.error(item, "CustomJoint has no SpatialTransform")
    axes = []
    for el in spatial.findall("TransformAxis"):
        axis_item = f"{item}/{el.get('name')}"
        names = props.text(el, "coordinates").split()
        if len(names) > 1:
            raise props.error(axis_item, f"is a function of {len(names)} coordinates {names}",
                              fix="only functions of one coordinate are supported")
        if names and names[0] not in coordinates:
            raise props.error(axis_item, f"coordinate '{names[0]}' is not one of the joint's {list(coordinates)}")
        axes.append(TransformAxis(el.get("name"), props.numbers(el, "axis", axis_item, 3),
                                  names[0] if names else None, read_function_child(props, el, axis_item)))
    got = [a.name for a in axes]
    if got != list(ROTATIONS + TRANSLATIONS):
        raise props.error(item, f"SpatialTransform axes {got} are not rotation1..3, translation1..3")
    return tuple(axes)


def pin_joint_axes(coordinate: str) -> tuple[TransformAxis, ...]:
    """A PinJoint as a CustomJoint: rotation about the joint frames' z by the coordinate."""
    zero = Constant(0.0)
    e = [tuple(float(v) for v in row) for row in np.eye(3)]
    return (TransformAxis("rotation1", e[2], coordinate, LinearFunction(1.0, 0.0)),
            TransformAxis("rotation2", e[0], None, zero), TransformAxis("rotation3", e[1], None, zero),
            *(TransformAxis(name, e[k], None, zero) for k, name in enumerate(TRANSLATIONS)))


def read_joint(props: Properties, joint_el: ET.Element, frames: Frames
               ) -> tuple[OsimJoint, tuple[OsimCoordinate, ...]]:
    """One joint of the JointSet and its coordinates."""
    name = joint_el.get("name")
    item = f"jointset/{name}"
    parent, X_parent = frames.resolve(props.text(joint_el, "socket_parent_frame"), f"{item}/socket_parent_frame",
                                      name)
    child, X_child = frames.resolve(props.text(joint_el, "socket_child_frame"), f"{item}/socket_child_frame", name)
    coordinates = read_coordinates(props, joint_el)
    names = tuple(c.name for c in coordinates)
    if joint_el.tag == "CustomJoint":
        kind, axes = "custom", read_transform_axes(props, joint_el, names)
    elif joint_el.tag == "PinJoint":
        if len(names) != 1:
            raise props.error(item, f"PinJoint needs one coordinate, has {len(names)}")
        kind, axes = "pin", pin_joint_axes(names[0])
    elif joint_el.tag == "WeldJoint":
        kind, axes = "weld", ()
    else:
        raise props.error(item, f"{joint_el.tag} is not supported",
                          fix="use CustomJoint, PinJoint or WeldJoint (a CustomJoint can express the others)")
    return OsimJoint(name, kind, parent, child, X_parent, X_child, names, axes), coordinates


def read_constraints(model_el: ET.Element) -> list[OsimConstraint]:
    out = []
    for c in model_el.findall("ConstraintSet/objects/*"):
        names = (c.findtext("independent_coordinate_names") or "").split() \
            + (c.findtext("dependent_coordinate_name") or "").split()
        out.append(OsimConstraint(c.tag, c.get("name"), tuple(names)))
    return out


# --------------------------------------------------------------------------- muscles

def _coordinate_named(props: Properties, el: ET.Element, tag: str, item: str,
                      coordinates: dict[str, OsimCoordinate]) -> str | None:
    """The coordinate named by ``socket_<tag>`` (OpenSim 4) or ``<tag>`` (older 4.x files)."""
    name = _last_name(el.findtext(f"socket_{tag}") or el.findtext(tag))
    if name is not None and name not in coordinates:
        raise props.error(item, f"coordinate '{name}' not found")
    return name


def read_path_point(props: Properties, el: ET.Element, item: str, frames: Frames,
                    coordinates: dict[str, OsimCoordinate]) -> OsimPathPoint:
    """A PathPoint, ConditionalPathPoint or MovingPathPoint; points on offset frames move to their body."""
    name = el.get("name")
    body, X = frames.resolve(props.text(el, "socket_parent_frame"), item)
    if el.tag in ("PathPoint", "ConditionalPathPoint"):
        location = tuple(float(v) for v in X[:3, :3] @ np.array(props.numbers(el, "location", item, 3)) + X[:3, 3])
        if el.tag == "PathPoint":
            return OsimPathPoint(name, body, location)
        coordinate = _coordinate_named(props, el, "coordinate", item, coordinates)
        if coordinate is None:
            raise props.error(item, "ConditionalPathPoint names no coordinate")
        return OsimPathPoint(name, body, location, "conditional", coordinate, props.numbers(el, "range", item, 2))
    if el.tag == "MovingPathPoint":
        if not np.allclose(X, np.eye(4)):
            raise props.error(item, "MovingPathPoint on an offset frame is not supported",
                              fix="attach it to the body itself")
        functions, moving = [], []
        for axis in "xyz":
            location_el = el.find(f"{axis}_location")
            if location_el is None or not len(location_el):
                raise props.error(item, f"has no <{axis}_location> function")
            f = read_function(props, location_el[0], f"{item}/{axis}_location")
            coordinate = _coordinate_named(props, el, f"{axis}_coordinate", item, coordinates)
            if coordinate is None and not f.is_constant:
                raise props.error(item, f"{axis}_location is not constant but names no coordinate")
            functions.append(f)
            moving.append(coordinate)
        default = tuple(float(f(coordinates[c].default_value if c else 0.0)) for f, c in zip(functions, moving))
        return OsimPathPoint(name, body, default, "moving", location_functions=tuple(functions),
                             moving_coordinates=tuple(moving))
    raise props.error(item, f"path point type {el.tag} is not supported",
                      fix="use PathPoint, ConditionalPathPoint or MovingPathPoint")


def read_path_wraps(props: Properties, path_el: ET.Element, item: str,
                    wrap_objects: dict[str, WrapObject]) -> tuple[PathWrap, ...]:
    out = []
    for el in path_el.findall("PathWrapSet/objects/PathWrap"):
        wrap_item = f"{item}/{el.get('name') or 'PathWrap'}"
        name = props.text(el, "wrap_object")
        if name not in wrap_objects:
            raise props.error(wrap_item, f"wrap object '{name}' not found")
        point_range = tuple(int(v) for v in props.numbers(el, "range", wrap_item, 2, (-1.0, -1.0)))
        out.append(PathWrap(name, props.text(el, "method"), point_range))
    return tuple(out)


def _properties(props: Properties, el: ET.Element, item: str, defaults: dict[str, float]
                ) -> tuple[dict[str, float], list[str]]:
    """The numbers of the properties ``defaults`` names, each the file's or its default, and the omitted ones."""
    values = {name: props.number(el, name, item, default) for name, default in defaults.items()}
    return values, [name for name in defaults if el.find(name) is None]


def _control(props: Properties, el: ET.Element, tag: str, item: str) -> float | None:
    return None if el.find(tag) is None else props.number(el, tag, item)


_MILLARD2012_NUMBERS = ("fiber_damping", "maximum_pennation_angle", "minimum_activation", "activation_time_constant",
                        "deactivation_time_constant")
"""The numeric properties of a Millard2012EquilibriumMuscle the importer carries (beyond the five of every muscle)."""


def read_millard2012(props: Properties, el: ET.Element, item: str) -> tuple[Millard2012Parameters, list[str]]:
    """A Millard2012EquilibriumMuscle's properties and its curves' (those the file gives; OpenSim's defaults for the
    rest, named in the second value)."""
    default = Millard2012Parameters()
    values, omitted = _properties(props, el, item, {n: getattr(default, n) for n in _MILLARD2012_NUMBERS})
    values["ignore_tendon_compliance"] = props.flag(el, "ignore_tendon_compliance")
    curves = {}
    for curve, names in CURVE_PROPERTIES.items():
        curve_el = el.find(curve)
        given = {} if curve_el is None else {n: props.number(curve_el, n, f"{item}/{curve}") for n in names
                                             if curve_el.find(n) is not None and (curve_el.findtext(n) or "").strip()}
        curves[curve] = tuple(sorted(given.items()))
        omitted += [f"{curve}.{n}" for n in names if n not in given]
    return Millard2012Parameters(**values, **curves), omitted


def read_muscle(props: Properties, el: ET.Element, frames: Frames, coordinates: dict[str, OsimCoordinate],
                wrap_objects: dict[str, WrapObject]) -> OsimMuscle:
    """A muscle of the ForceSet: its parameters (OpenSim's defaults for the omitted ones) and its GeometryPath."""
    name = el.get("name")
    item = f"forceset/{name}"
    values, omitted = _properties(props, el, item, MUSCLE_DEFAULTS)
    thelen = None
    if el.tag == THELEN2003_CLASS:
        given, more = _properties(props, el, item, {f: getattr(Thelen2003Parameters(), f)
                                                    for f in THELEN2003_PROPERTIES})
        thelen, omitted = Thelen2003Parameters(**given), omitted + more
    millard = None
    if el.tag == MILLARD2012_CLASS:
        millard, more = read_millard2012(props, el, item)
        omitted += more
    path_el = el.find("GeometryPath")
    points = tuple(read_path_point(props, p, f"{item}/{p.get('name')}", frames, coordinates)
                   for p in path_el.findall("PathPointSet/objects/*"))
    if len(points) < 2:
        raise props.error(item, f"GeometryPath has {len(points)} points, needs at least 2")
    return OsimMuscle(name, el.tag, **values, points=points, wraps=read_path_wraps(props, path_el, item, wrap_objects),
                      thelen2003=thelen, min_control=_control(props, el, "min_control", item),
                      max_control=_control(props, el, "max_control", item), omitted=tuple(omitted),
                      millard2012=millard)


def _is_muscle(el: ET.Element) -> bool:
    """A path actuator of a muscle class (its tag names a Muscle), or with muscle parameters; other forces
    are not read."""
    return el.find("GeometryPath") is not None and ("Muscle" in el.tag or el.find("max_isometric_force") is not None)


# --------------------------------------------------------------------------- the model

def _model_element(props: Properties, root: ET.Element) -> ET.Element:
    """The ``<Model>`` of an OpenSim 4 document."""
    model_el = root.find("Model")
    if root.tag != "OpenSimDocument" or model_el is None:
        raise props.error("OpenSimDocument", "not an OpenSim model (no <OpenSimDocument><Model>)")
    try:
        version = int(root.get("Version", "0") or 0)
    except ValueError:
        raise props.error("OpenSimDocument", f"Version '{root.get('Version')}' is not a whole number",
                          fix=f"OpenSim 4 files say Version=\"{OLDEST_VERSION}\" or later") from None
    if version < OLDEST_VERSION:
        raise props.error("OpenSimDocument", f"file format version {version} is older than OpenSim 4",
                          fix="open and save the model with OpenSim 4 to upgrade it")
    return model_el


def read_osim(path: str | Path) -> OsimModel:
    """Read an OpenSim 4 model (.osim). See the module docstring for what is read."""
    path = Path(path)
    props = Properties(path)
    model_el = _model_element(props, parse_xml(path, "OpenSim model"))
    bodies, wrap_objects = read_bodies(props, model_el)
    frames = Frames(props, model_el, bodies)
    joint_els = model_el.findall("JointSet/objects/*")
    frames.add_offset_frames(joint_els)
    joints, coordinates = {}, {}
    for el in joint_els:
        joint, joint_coordinates = read_joint(props, el, frames)
        joints[joint.child] = joint
        coordinates.update((c.name, c) for c in joint_coordinates)
    missing = [b for b in bodies if b != OSIM_GROUND and b not in joints]
    if missing:
        raise props.error(f"bodyset/{missing[0]}", "no joint connects this body to its parent")
    muscles, unreadable = {}, {}
    for el in model_el.findall("ForceSet/objects/*"):
        if _is_muscle(el):
            try:
                muscles[el.get("name")] = read_muscle(props, el, frames, coordinates, wrap_objects)
            except InputError as exc:
                unreadable[el.get("name")] = exc
    gravity = props.numbers(model_el, "gravity", "gravity", 3, (0.0, -9.80665, 0.0))
    return OsimModel(model_el.get("name", path.stem), path, props.text(model_el, "credits"),
                     props.text(model_el, "publications"), gravity, bodies, joints, coordinates, muscles,
                     wrap_objects, read_constraints(model_el), unreadable)
