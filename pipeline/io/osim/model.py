"""An OpenSim model's parts as read from a .osim file, and their exact kinematics.

The classes carry OpenSim's names with an ``Osim`` prefix where the package has a class of the
same name for its own model (:class:`OsimBody`, :class:`OsimJoint`, :class:`OsimPathPoint`…
against :mod:`pipeline.multibody.natural_coordinates` and :mod:`pipeline.musculoskeletal.muscle_set`).
Units are SI: m, kg, kg·m², rad.

Kinematics, OpenSim's conventions (used to check the reader against OpenSim and to fit the
importer's approximations):

- a ``PhysicalOffsetFrame`` is placed in its parent by ``translation`` and ``orientation``, a
  body-fixed x-y-z rotation sequence: ``R = Rx(a) Ry(b) Rz(c)`` (:func:`offset_transform`);
- a ``CustomJoint`` moves its child frame M relative to its parent frame F by
  ``X_FM(q) = (R1(f1) R2(f2) R3(f3), sum_i g_i t_i)``: the three rotations in sequence,
  each about its axis in the frame rotated by the ones before (body-fixed), and the
  translation along the three translation axes expressed in F;
- a body's pose in ground is ``X_GB = X_GP · X_PF · X_FM(q) · X_CM^-1`` (P the parent
  body, C the child body).

Path length is the sum of the straight segments between the active points (no wrapping):
``L = sum_k |r_{k+1} - r_k|`` [m]; moment arms ``r = -dL/dq`` [m] (OpenSim's sign).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from muscles.millard2012 import Millard2012Parameters
from muscles.thelen2003 import Thelen2003Parameters
from pipeline.errors import InputError
from pipeline.io.osim.functions import OsimFunction
from pipeline.multibody.rotations import body_fixed_rotation, rotation_about

OSIM_GROUND = "ground"
"""OpenSim's name of the ground frame (the model's ``<Ground>``, and the default frame of loads)."""

ROTATIONS = ("rotation1", "rotation2", "rotation3")
TRANSLATIONS = ("translation1", "translation2", "translation3")

MOMENT_ARM_STEP = 1e-6
"""Coordinate step [rad or m] of the central differences ``-dL/dq``."""


def unit(v) -> np.ndarray:
    """``v / |v|``."""
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def transform(R=None, p=None) -> np.ndarray:
    """The 4×4 homogeneous transform of rotation ``R`` (3×3, default I) and translation ``p`` [m] (default 0)."""
    X = np.eye(4)
    if R is not None:
        X[:3, :3] = R
    if p is not None:
        X[:3, 3] = p
    return X


def offset_transform(translation, orientation) -> np.ndarray:
    """X of a PhysicalOffsetFrame in its parent: ``translation`` [m], ``orientation`` body-fixed x-y-z [rad]."""
    return transform(body_fixed_rotation("xyz", orientation), translation)


@dataclass(frozen=True)
class OsimBody:
    """A rigid body: ``inertia`` = (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about ``mass_center`` [kg·m²]."""

    name: str
    mass: float
    mass_center: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float]

    @property
    def inertia_matrix(self) -> np.ndarray:
        xx, yy, zz, xy, xz, yz = self.inertia
        return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


OSIM_GROUND_BODY = OsimBody(OSIM_GROUND, 0.0, (0.0, 0.0, 0.0), (0.0,) * 6)


@dataclass(frozen=True)
class OsimCoordinate:
    """A generalized coordinate of ``joint``: rad for rotations, m for translations."""

    name: str
    joint: str
    default_value: float
    range: tuple[float, float]
    locked: bool = False
    clamped: bool = False


@dataclass(frozen=True)
class TransformAxis:
    """One of a CustomJoint's six axes: ``value = function(q[coordinate])`` along ``axis``."""

    name: str
    axis: tuple[float, float, float]
    coordinate: str | None
    function: OsimFunction

    @property
    def is_rotation(self) -> bool:
        return self.name.startswith("rotation")

    def value(self, values: dict[str, float]) -> float:
        q = 0.0 if self.coordinate is None else values[self.coordinate]
        return float(self.function(q))


@dataclass(frozen=True)
class OsimJoint:
    """A joint from ``parent`` body (frame F, at ``parent_offset`` in it) to ``child``
    (frame M, at ``child_offset`` in it), both 4×4. ``kind``: ``custom``, ``pin`` or ``weld``.
    ``axes`` holds the six transform axes (a PinJoint is one rotation about z)."""

    name: str
    kind: str
    parent: str
    child: str
    parent_offset: np.ndarray
    child_offset: np.ndarray
    coordinates: tuple[str, ...]
    axes: tuple[TransformAxis, ...] = ()

    @property
    def rotations(self) -> tuple[TransformAxis, ...]:
        return tuple(a for a in self.axes if a.is_rotation)

    @property
    def translations(self) -> tuple[TransformAxis, ...]:
        return tuple(a for a in self.axes if not a.is_rotation)

    def mobilizer_transform(self, values: dict[str, float]) -> np.ndarray:
        """X_FM (4×4): child frame M in parent frame F at the coordinate ``values``."""
        R = np.eye(3)
        for a in self.rotations:
            R = R @ rotation_about(a.axis, a.value(values))
        return transform(R, sum((a.value(values) * unit(a.axis) for a in self.translations), np.zeros(3)))

    def transform(self, values: dict[str, float]) -> np.ndarray:
        """X_PC (4×4): the child body frame in the parent body frame."""
        return self.parent_offset @ self.mobilizer_transform(values) @ np.linalg.inv(self.child_offset)


@dataclass(frozen=True)
class OsimPathPoint:
    """A point of a GeometryPath fixed in ``body`` at ``location`` [m] (body frame).

    ``kind``: ``fixed`` (PathPoint), ``conditional`` (ConditionalPathPoint: present while
    ``range[0] <= q[coordinate] <= range[1]``) or ``moving`` (MovingPathPoint: the x, y, z
    ``location_functions`` of ``moving_coordinates``; ``location`` is then the position at the
    default coordinate values).
    """

    name: str
    body: str
    location: tuple[float, float, float]
    kind: str = "fixed"
    coordinate: str | None = None
    range: tuple[float, float] | None = None
    location_functions: tuple[OsimFunction, OsimFunction, OsimFunction] | None = None
    moving_coordinates: tuple[str | None, str | None, str | None] | None = None

    def is_active(self, values: dict[str, float]) -> bool:
        if self.kind != "conditional":
            return True
        return self.range[0] <= values[self.coordinate] <= self.range[1]

    def local_position(self, values: dict[str, float]) -> np.ndarray:
        """Position [m] in the body frame at the coordinate ``values``."""
        if self.kind != "moving":
            return np.asarray(self.location, dtype=float)
        return np.array([float(f(values[c] if c else 0.0))
                         for f, c in zip(self.location_functions, self.moving_coordinates)])


@dataclass(frozen=True)
class PathWrap:
    """A ``PathWrap`` entry of a path: the wrap object it names, its method and point range."""

    wrap_object: str
    method: str
    range: tuple[int, int]


@dataclass(frozen=True)
class WrapObject:
    """A wrap object (``kind``: WrapCylinder, WrapSphere, WrapEllipsoid, WrapTorus) fixed in ``body``:
    ``translation`` [m] and ``xyz_body_rotation`` [rad] in the body frame, ``active``, ``quadrant``
    (``all``, ``x``, ``-x``, …), and its shape: ``radius`` [m] (cylinder, sphere), ``length`` [m]
    (cylinder), ``dimensions`` [m] (ellipsoid's semi-axes), ``inner_radius`` and ``outer_radius`` [m] (torus's
    tube and centre circle). Absent properties take OpenSim 4.6's defaults."""

    name: str
    kind: str
    body: str
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    xyz_body_rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    active: bool = True
    quadrant: str = "all"
    radius: float = 1.0
    length: float = 1.0
    dimensions: tuple[float, float, float] = (1.0, 1.0, 1.0)
    inner_radius: float = 0.01
    outer_radius: float = 0.05


MUSCLE_DEFAULTS = {"max_isometric_force": 1000.0, "optimal_fiber_length": 0.1, "tendon_slack_length": 0.2,
                   "pennation_angle_at_optimal": 0.0, "max_contraction_velocity": 10.0}
"""OpenSim 4.6's defaults of the five properties every muscle class has (``Muscle``): F0 [N], L0 [m],
LT [m], α0 [rad], V_max [L0/s]. A model file may omit any of them."""

THELEN2003_CLASS = "Thelen2003Muscle"
"""The OpenSim class whose every property the importer carries (:class:`muscles.thelen2003.Thelen2003Parameters`)."""

MILLARD2012_CLASS = "Millard2012EquilibriumMuscle"
"""The OpenSim class whose properties and curves the importer carries
(:class:`muscles.millard2012.Millard2012Parameters`: every property but the default fiber length and activation,
which a rigid-tendon static optimisation does not use)."""

MILLARD2012_MIN_CONTROL = 0.01
"""The min_control of a Millard2012EquilibriumMuscle whose file omits it: OpenSim sets it to the default
minimum_activation (0.01) when it constructs the muscle, before it reads the file."""


@dataclass(frozen=True)
class OsimMuscle:
    """A muscle: OpenSim's parameters (SI; ``max_contraction_velocity`` in L0/s) and path.

    ``kind`` is the OpenSim class (Thelen2003Muscle, Millard2012EquilibriumMuscle, …). A property the
    file omits has OpenSim's default (:data:`MUSCLE_DEFAULTS`; for Thelen2003Muscle, those of
    :class:`~muscles.thelen2003.Thelen2003Parameters`) and is named in ``omitted``. ``thelen2003``: the
    Thelen2003Muscle properties (None for other classes); ``millard2012``: the Millard2012EquilibriumMuscle
    properties and curves (None for other classes); ``min_control``, ``max_control``: the control bounds the file
    gives (None: the class's, for Thelen2003Muscle [minimum_activation, 1], for Millard2012EquilibriumMuscle
    [0.01, 1]).
    """

    name: str
    kind: str
    max_isometric_force: float
    optimal_fiber_length: float
    tendon_slack_length: float
    pennation_angle_at_optimal: float
    max_contraction_velocity: float
    points: tuple[OsimPathPoint, ...]
    wraps: tuple[PathWrap, ...] = ()
    thelen2003: Thelen2003Parameters | None = None
    min_control: float | None = None
    max_control: float | None = None
    omitted: tuple[str, ...] = ()
    millard2012: Millard2012Parameters | None = None

    @property
    def bodies(self) -> set[str]:
        return {p.body for p in self.points}

    @property
    def activation_bounds(self) -> tuple[float, float]:
        """(lower, upper) bounds of the activation in OpenSim's static optimisation: the control bounds,
        for a Thelen2003Muscle by default [minimum_activation, 1] (and never below minimum_activation,
        which OpenSim refuses); for a Millard2012EquilibriumMuscle [0.01, 1] by default, never below its
        minimum_activation; [0, 1] by default for the other classes."""
        if self.millard2012 is not None:
            floor = self.millard2012.minimum_activation
            given = MILLARD2012_MIN_CONTROL if self.min_control is None else self.min_control
            return max(floor, given), 1.0 if self.max_control is None else self.max_control
        floor = self.thelen2003.minimum_activation if self.thelen2003 is not None else 0.0
        lower = floor if self.min_control is None else max(floor, self.min_control)   # OpenSim refuses less
        return lower, 1.0 if self.max_control is None else self.max_control


@dataclass(frozen=True)
class OsimConstraint:
    """A constraint of the ConstraintSet (``kind``: its class) and the coordinates it couples."""

    kind: str
    name: str
    coordinates: tuple[str, ...]


@dataclass
class OsimModel:
    """An OpenSim model as read by :func:`pipeline.io.osim.reader.read_osim`; ground is
    the body :data:`OSIM_GROUND`."""

    name: str
    file: Path
    credits: str
    publications: str
    gravity: tuple[float, float, float]
    bodies: dict[str, OsimBody]
    joints: dict[str, OsimJoint]                 # by child body name
    coordinates: dict[str, OsimCoordinate]
    muscles: dict[str, OsimMuscle]
    wrap_objects: dict[str, WrapObject] = field(default_factory=dict)
    constraints: list[OsimConstraint] = field(default_factory=list)
    unreadable_muscles: dict[str, InputError] = field(default_factory=dict)
    """Muscles the reader could not read, with why: an error only for the import that asks for them."""

    def values(self, values: dict[str, float] | None = None) -> dict[str, float]:
        """Coordinate values: the defaults, overridden by ``values``."""
        out = {c.name: c.default_value for c in self.coordinates.values()}
        if values:
            unknown = set(values) - set(out)
            if unknown:
                raise InputError(f"unknown coordinates {sorted(unknown)}", file=self.file,
                                 fix=f"use names from {sorted(out)}")
            out.update({k: float(v) for k, v in values.items()})
        return out

    def body_poses(self, values: dict[str, float] | None = None,
                   bodies: set[str] | None = None) -> dict[str, np.ndarray]:
        """X_GB (4×4) in ground at the coordinate ``values`` (defaults otherwise) of ``bodies`` and the
        bodies between them and ground (default: every body)."""
        v = self.values(values)
        poses = {OSIM_GROUND: np.eye(4)}

        def pose(b):
            if b not in poses:
                poses[b] = pose(self.joints[b].parent) @ self.joints[b].transform(v)
            return poses[b]
        for b in self.joints if bodies is None else bodies:
            pose(b)
        return poses

    def path_points(self, muscle: str, values: dict[str, float] | None = None,
                    poses: dict[str, np.ndarray] | None = None) -> np.ndarray:
        """Positions in ground [m] of the active points of ``muscle``'s path, shape (k, 3).

        ``poses``: :meth:`body_poses` at the same ``values``, if already computed.
        """
        v = self.values(values)
        poses = self.body_poses(v, self.muscles[muscle].bodies) if poses is None else poses
        return np.array([poses[p.body][:3, :3] @ p.local_position(v) + poses[p.body][:3, 3]
                         for p in self.muscles[muscle].points if p.is_active(v)])

    def path_lengths(self, muscles: list[str], values: dict[str, float] | None = None) -> np.ndarray:
        """Lengths [m] of the straight segments between active path points (wrapping off), one per muscle."""
        v = self.values(values)
        poses = self.body_poses(v, set().union(*(self.muscles[m].bodies for m in muscles)))
        return np.array([np.sum(np.linalg.norm(np.diff(self.path_points(m, v, poses), axis=0), axis=1))
                         for m in muscles])

    def moment_arms(self, muscles: list[str], coordinate: str, values: dict[str, float] | None = None,
                    step: float = MOMENT_ARM_STEP) -> np.ndarray:
        """Moment arms r = -dL/dq [m] of ``muscles`` about ``coordinate`` (central differences)."""
        v = self.values(values)
        hi, lo = dict(v), dict(v)
        hi[coordinate] += step
        lo[coordinate] -= step
        return -(self.path_lengths(muscles, hi) - self.path_lengths(muscles, lo)) / (2 * step)
