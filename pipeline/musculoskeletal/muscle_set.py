"""Muscle sets: the muscles of a limb, their parameters and via-point paths.

A muscle set is a TOML file beside the limb's URDF (``robots/<limb>/muscles.toml``)::

    [defaults]                    # optional, applies to every muscle
    fatigue = { F = 0.01, R = 0.002, LD = 10, LR = 10 }

    [[muscle]]
    name = "BRA"
    F0 = 987.26                   # maximum isometric force [N]
    L0 = 0.0858                   # optimal fiber length [m]
    tendon_length = 0.0535        # rigid tendon length [m]
    pennation = 0.0               # [rad]
    path = [                      # origin, via points, insertion: link and xyz [m] in its frame
      { link = "arm", xyz = [0.0068, 0.0036, 0.0066] },
      { link = "forearm", xyz = [-0.0032, -0.0009, 0.1576] },
    ]

Every key is declared once, below (:data:`FORMAT`: its type, unit, default, allowed values and
meaning); the reader refuses a key the declaration does not list, and the reference of the format
(the section "The muscle-set format" of ``docs/authoring.md``) is generated from the same
declaration (:func:`format_reference`; ``python -m pipeline.musculoskeletal docs/authoring.md``
rewrites it, and ``tests/test_muscle_set.py`` fails while it is out of date).

A path point may be *conditional*, present only while a joint coordinate lies in a range
(``active``), or *moving*, its xyz a piecewise-linear function of a joint coordinate, or piecewise
cubic when the table also gives the slopes (cubic Hermite interpolation: exact for a cubic spline
tabulated at its knots, as the OpenSim import writes MovingPathPoints); beyond its first and last q
the point stays where the table ends. Links are checked against the limb when the set is bound to
a model (:mod:`pipeline.musculoskeletal.paths`).

The muscle model of the whole set is its top-level ``model`` key: ``"thesis"`` (the default: the
thesis's curves, Eq. 2.9–2.11, rigid tendon, constant pennation; :mod:`muscles.hill`) or
``"thelen2003"`` (OpenSim's Thelen2003Muscle: its Gaussian force–length, exponential passive curve,
Thelen's force–velocity and the fixed-width pennation model; :mod:`muscles.thelen2003`), whose
muscles give their Thelen parameters in a ``thelen2003`` table under OpenSim's property names
(OpenSim 4.6's default for each one omitted, here or in ``[defaults] thelen2003``), or
``"millard2012"`` (OpenSim's Millard2012EquilibriumMuscle with a rigid tendon: its quintic Bézier
curves and the fixed-width pennation model; :mod:`muscles.millard2012`), whose muscles give their
properties in a ``millard2012`` table (the curves' properties in sub-tables named after the curves).

A path may wrap over surfaces fixed in links (:mod:`pipeline.musculoskeletal.wrapping`; OpenSim's
WrapCylinder, WrapSphere, WrapEllipsoid and WrapTorus), declared once in the set and named by the muscles that
wrap over them, in the order they apply::

    [[surface]]
    name = "TRI"
    kind = "cylinder"             # or "sphere", "ellipsoid" (then dimensions = [a, b, c], no radius), "torus"
                                  # (then inner_radius, the tube's, and outer_radius, its centre circle's)
    link = "arm"
    xyz = [0.0028, -0.2919, -0.0069]      # the surface's centre in the link frame [m]
    rotation = [-0.14, -0.0063, 0.155]    # body-fixed X-Y-Z angles of its axes in the link [rad]
    radius = 0.016                # [m]
    length = 0.05                 # cylinder only, along its z axis [m]
    quadrant = "all"              # the side the path passes: all, x, -x, y, -y (OpenSim's)

    [[muscle]]
    name = "TRIlat"
    ...
    wraps = [ { surface = "TRI", range = [1, 5] } ]     # range: first and last path point (1-based),
                                                        # optional (default: the whole path)

Muscle and fiber-type names become column labels of the result tables (``<muscle>.force``), so each
must pass :func:`pipeline.errors.name_problem`: one word, no spaces, commas, quotes, #, =, $, / or \\.

The tendon is rigid (MODEL.md §2): the fiber length ``L = (Lp − LT)/cos α`` must stay positive, so a
``tendon_length`` as long as the whole path ``Lp`` at any frame of a study is refused
(:func:`check_fiber_lengths`), even if the path is that short at a single frame of a long motion: such a
tendon would be slack there, which this model cannot represent.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicHermiteSpline, PPoly

from muscles.millard2012 import (
    CURVE_PROPERTIES,
    Millard2012Arrays,
    Millard2012Parameters,
    millard2012_parameter_arrays,
)
from muscles.parameters import FiberType, MuscleParameters, ParameterError
from muscles.thelen2003 import Thelen2003Arrays, Thelen2003Parameters, thelen2003_arrays
from pipeline.errors import InputError, check_name, require_file
from pipeline.musculoskeletal.wrapping import QUADRANT_SIDES

MODELS = ("thesis", "thelen2003", "millard2012")
"""The muscle models a muscle set may choose (its ``model`` key): the thesis's, OpenSim's Thelen2003Muscle, OpenSim's
Millard2012EquilibriumMuscle (rigid tendon)."""


@dataclass(frozen=True)
class PathPoint:
    """A point of a muscle path, fixed in ``link`` at ``xyz`` [m].

    ``active``: (joint, lo, hi) — the point exists only while lo <= q_joint <= hi [rad].
    ``moving``: (joint, q, xyz_table) — xyz interpolated linearly in q_joint [rad];
    ``xyz_table`` has shape (len(q), 3). ``moving_slopes``: dxyz/dq (len(q), 3) [m/rad] at the
    table's q, for cubic Hermite interpolation instead (:meth:`table`).
    """

    link: str
    xyz: tuple[float, float, float]
    active: tuple[str, float, float] | None = None
    moving: tuple[str, tuple[float, ...], tuple[tuple[float, float, float], ...]] | None = None
    moving_slopes: tuple[tuple[float, float, float], ...] | None = None

    def table(self) -> PPoly:
        """A moving point's xyz (3,) [m] as a function of its joint's coordinate [rad] on the table's
        range: piecewise linear, or cubic Hermite with ``moving_slopes`` (callers hold it beyond)."""
        _, q, table = self.moving
        q, table = np.asarray(q, float), np.asarray(table, float)
        if self.moving_slopes is None:
            return PPoly(np.stack([np.diff(table, axis=0) / np.diff(q)[:, None], table[:-1]]), q)
        return CubicHermiteSpline(q, table, self.moving_slopes)

    def position(self, joint_values: dict[str, float] | None = None) -> np.ndarray:
        """Local position [m] at the given joint coordinates (only used if moving)."""
        if self.moving is None:
            return np.asarray(self.xyz, dtype=float)
        joint, q, _ = self.moving
        return self.table()(np.clip(float(joint_values[joint]), q[0], q[-1]))


SURFACE_KINDS = ("cylinder", "sphere", "ellipsoid", "torus")
"""The wrapping surfaces a muscle set may declare."""

TORUS_KEYS = ("inner_radius", "outer_radius")
"""A torus's shape keys in its ``[[surface]]`` table, both required [m]."""


@dataclass(frozen=True)
class WrapSurface:
    """A wrapping surface fixed in ``link``: its centre ``xyz`` [m] and axes (body-fixed X-Y-Z angles
    ``rotation`` [rad]) in the link frame; a cylinder's or sphere's ``radius`` [m] (NaN for an ellipsoid);
    a cylinder's ``length`` along its z axis [m]; ``quadrant``, a key of
    :data:`~pipeline.musculoskeletal.wrapping.QUADRANT_SIDES`; an ellipsoid's semi-axes ``dimensions``
    along its x, y, z [m]; a torus's ``inner_radius`` (its tube's) and ``outer_radius`` (the circle of the tube's
    centre, about its z axis in its plane z = 0) [m], NaN for the other kinds."""

    name: str
    kind: str
    link: str
    xyz: tuple[float, float, float]
    rotation: tuple[float, float, float]
    radius: float
    length: float = math.inf
    quadrant: str = "all"
    dimensions: tuple[float, float, float] | None = None
    inner_radius: float = math.nan
    outer_radius: float = math.nan


@dataclass(frozen=True)
class PathWrap:
    """A muscle's wrap over the surface named ``surface``, applying to the segments between its path points
    ``range`` = (first, last), 1-based (None: the whole path)."""

    surface: str
    range: tuple[int, int] | None = None


@dataclass(frozen=True)
class MuscleDefinition:
    """A muscle: its parameters, its path (origin first) and, in a ``thelen2003`` (``millard2012``) set, its
    Thelen2003 (Millard2012) parameters."""

    parameters: MuscleParameters
    path: tuple[PathPoint, ...]
    thelen2003: Thelen2003Parameters | None = None
    wraps: tuple[PathWrap, ...] = ()
    millard2012: Millard2012Parameters | None = None

    @property
    def name(self) -> str:
        return self.parameters.name


@dataclass(frozen=True)
class MuscleSet:
    """The muscles of a limb, in file order, and their model (one of :data:`MODELS`): a ``thelen2003``
    set gives every muscle its Thelen2003 parameters, a ``thesis`` set none. ``surfaces``: the wrapping
    surfaces the muscles' ``wraps`` name."""

    muscles: tuple[MuscleDefinition, ...]
    source: str = ""
    model: str = "thesis"
    surfaces: tuple[WrapSurface, ...] = ()

    def __post_init__(self):
        if self.model not in MODELS:
            raise ValueError(f"muscle model {self.model!r} is not one of {MODELS}")
        for model, label in (("thelen2003", "Thelen2003"), ("millard2012", "Millard2012")):
            own = self.model == model
            wrong = [m.name for m in self.muscles if (getattr(m, model) is not None) != own]
            if wrong:
                raise ValueError(f"muscles {wrong} {'lack' if own else 'have'} {label} parameters in a "
                                 f"'{self.model}' muscle set")

    @property
    def names(self) -> list[str]:
        return [m.name for m in self.muscles]

    @property
    def parameters(self) -> list[MuscleParameters]:
        return [m.parameters for m in self.muscles]

    def __len__(self) -> int:
        return len(self.muscles)

    def __getitem__(self, name: str) -> MuscleDefinition:
        for m in self.muscles:
            if m.name == name:
                return m
        raise KeyError(name)

    def subset(self, names: list[str]) -> MuscleSet:
        return MuscleSet(tuple(self[n] for n in names), self.source, self.model, self.surfaces)

    def with_parameters(self, **changes) -> MuscleSet:
        """The same muscles with ``changes`` applied to every muscle's parameters (e.g. ``a_min=0.01``)."""
        return MuscleSet(tuple(replace(m, parameters=replace(m.parameters, **changes)) for m in self.muscles),
                         self.source, self.model, self.surfaces)

    def thelen2003_arrays(self) -> Thelen2003Arrays | None:
        """The stacked Thelen2003 parameters of a ``thelen2003`` set; None for a ``thesis`` set."""
        if self.model != "thelen2003":
            return None
        return thelen2003_arrays(self.parameters, [m.thelen2003 for m in self.muscles])

    def millard2012_arrays(self) -> Millard2012Arrays | None:
        """The stacked Millard2012 muscles (parameters and curves) of a ``millard2012`` set; None otherwise."""
        if self.model != "millard2012":
            return None
        return millard2012_parameter_arrays(self.parameters, [m.millard2012 for m in self.muscles])


# ---------------------------------------------------------------------------
# The format, declared once: the reader checks a file against it, the reference is written from it
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Key:
    """One key of the muscle-set format, as the reference shows it: ``name``, the TOML ``type`` it
    takes, its ``unit``, its ``default`` (text; None: the key is required), the values ``allowed`` and
    its ``meaning``."""

    name: str
    type: str
    meaning: str
    unit: str = ""
    default: str | None = None
    allowed: str = ""


@dataclass(frozen=True)
class KeyTable:
    """A table of the format: its ``heading`` in the reference, what it holds (``meaning``) and its
    ``keys``, in the order the reference lists them."""

    heading: str
    meaning: str
    keys: tuple[Key, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(k.name for k in self.keys)

    @property
    def required(self) -> tuple[str, ...]:
        """The keys a table must give (whose default is None)."""
        return tuple(k.name for k in self.keys if k.default is None)

    def of_type(self, kind: str) -> tuple[str, ...]:
        """The keys whose type is ``kind`` ("number", …)."""
        return tuple(k.name for k in self.keys if k.type == kind)


def _parameter_default(name: str) -> str:
    """The default of a :class:`MuscleParameters` field, as the reference writes it."""
    return f"{MuscleParameters.__dataclass_fields__[name].default:g}"


SET_TABLE = KeyTable("top level", "The file's top-level keys.", (
    Key("model", "string", "the muscle model of every muscle of the set: the thesis's (Eq. 2.4–2.11, rigid tendon, "
        "constant pennation), OpenSim's Thelen2003Muscle (Gaussian force–length, exponential passive curve, "
        "fixed-width pennation) or OpenSim's Millard2012EquilibriumMuscle with a rigid tendon (quintic Bézier "
        "curves, fixed-width pennation)", default='`"thesis"`', allowed=" \\| ".join(f'`"{m}"`' for m in MODELS)),
    Key("defaults", "table", "keys every `[[muscle]]` takes unless it gives them itself", default="none"),
    Key("muscle", "array of tables", "the muscles, one `[[muscle]]` table each, in the order of the result tables",
        allowed="at least one"),
    Key("surface", "array of tables", "the wrapping surfaces the muscles' paths may pass over, one `[[surface]]` "
        "table each (below)", default="none"),
    Key("source", "table", "provenance (what an import writes there: the model, its credits, the original names); "
        "not read", default="none"),
))

DEFAULTS_TABLE = KeyTable("`[defaults]`", "Any key of `[[muscle]]` but `name`, for every muscle that does not give "
                          "it; a muscle's own `thelen2003` table updates the defaults' one key by key, and "
                          "`fatigue = false` in a muscle gives it no fatigue whatever the defaults say.", ())

MUSCLE_TABLE = KeyTable("`[[muscle]]`", "One muscle: its parameters (`muscles.parameters.MuscleParameters`), its "
                        "fatigue and its path.", (
    Key("name", "string", "the muscle's name, unique in the set; a column label of the result tables "
        "(`<name>.force`)", allowed="one word: no spaces, commas, quotes, #, =, $, / or \\"),
    Key("F0", "number", "maximum isometric force", "N", allowed="> 0"),
    Key("L0", "number", "optimal fiber length", "m", allowed="> 0"),
    Key("tendon_length", "number", "tendon length LT (rigid: the tendon slack length); the path must stay longer "
        "than it at every frame of a study", "m", allowed="≥ 0"),
    Key("pennation", "number", "pennation angle α (thesis: constant; thelen2003: at the optimal fiber length)", "rad",
        _parameter_default("pennation"), "[0, π/2)"),
    Key("Ldot0", "number", "maximum contraction velocity (thelen2003: max_contraction_velocity [L0/s] × L0)", "m/s",
        "10·L0 per second", "> 0"),
    Key("a_min", "number", "lowest activation: the floor of static optimisation (OpenSim's min_control)", "",
        _parameter_default("a_min"), "[0, 1], ≤ a_max"),
    Key("a_max", "number", "highest activation", "", _parameter_default("a_max"), "[0, 1]"),
    Key("fatigue", "table or false", "one fiber type of the three-compartment fatigue model, "
        "`{ F, R, LD, LR }` (its name `all`, share 1); false: none", default="none: no fatigue (RC stays 1)"),
    Key("fiber_types", "array of tables", "fiber types in recruitment order, `[{ name, share, F, R, LD, LR }, …]`, "
        "instead of `fatigue`", default="none", allowed="shares summing to 1"),
    Key("thelen2003", "table", "the muscle's Thelen2003Muscle properties (below), in a `thelen2003` set only",
        default="OpenSim 4.6's defaults"),
    Key("millard2012", "table", "the muscle's Millard2012EquilibriumMuscle properties (below), in a `millard2012` "
        "set only", default="OpenSim 4.6's defaults"),
    Key("path", "array of tables", "origin, via points and insertion, in order (path points, below)",
        allowed="at least 2 points"),
    Key("wraps", "array of tables", "the surfaces the path wraps over, in the order they apply "
        "(`wraps = [{ surface, range }, …]`, below)", default="none: straight segments"),
))

FIBER_TYPE_TABLE = KeyTable("`fatigue` and the entries of `fiber_types`",
                            "A fiber (motor-unit) type of the three-compartment fatigue model (thesis Eq. 2.12–2.17, "
                            "`muscles.parameters.FiberType`): `fatigue` is one table, `fiber_types` an array of "
                            "them.", (
    Key("name", "string", "the type's name (S, FR, FF, …), a column label of the isolated study's table",
        default="`all` (in `fatigue`), `type<k>` (the k-th of `fiber_types`)"),
    Key("F", "number", "fatigue rate", "1/s", allowed="≥ 0"),
    Key("R", "number", "recovery rate", "1/s", allowed="≥ 0"),
    Key("LD", "number", "recruitment (development) gain of the controller", "1/s", allowed="≥ 0"),
    Key("LR", "number", "relaxation gain of the controller", "1/s", allowed="≥ 0"),
    Key("share", "number", "fraction p_k of the muscle's motor units of this type", "",
        default="**required** in `fiber_types`; 1 in `fatigue`", allowed="[0, 1]"),
))

_THELEN_KEYS = {       # meaning, unit, allowed: Thelen2003Parameters (muscles.thelen2003), OpenSim's names
    "FmaxTendonStrain": ("tendon strain ε0_T at F0 (kept with the muscle: the tendon is rigid here)", "", "> 0"),
    "FmaxMuscleStrain": ("passive fiber strain ε0_M at F0", "", "> 0"),
    "KshapeActive": ("width γ of the Gaussian active force–length curve", "", "> 0"),
    "KshapePassive": ("exponential shape k_PE of the passive force–length curve", "", "> 0"),
    "Af": ("force–velocity shape factor A_f", "", "> 0"),
    "Flen": ("eccentric force asymptote F_len", "F0", "> 1"),
    "fv_linear_extrap_threshold": ("fraction θ of F_len above which the force–velocity curve is extended "
                                   "linearly", "", "(1/Flen, 1]"),
    "maximum_pennation_angle": ("largest pennation angle α_max (fixed-width pennation)", "rad", "[0, π/2]"),
    "activation_time_constant": ("activation time constant τ_act", "s", "> 0"),
    "deactivation_time_constant": ("deactivation time constant τ_deact", "s", "> 0"),
    "minimum_activation": ("activation floor of the muscle and lower bound of its control (also the static "
                           "optimisation's, with a_min)", "", "[0, 1)"),
}

THELEN2003_TABLE = KeyTable("`thelen2003`", "The properties of OpenSim's Thelen2003Muscle beyond the five of every "
                            "muscle, under OpenSim's names (`muscles.thelen2003.Thelen2003Parameters`), in a set "
                            "with `model = \"thelen2003\"` only: in `[defaults]` and in each `[[muscle]]`.", tuple(
    Key(f.name, "number", _THELEN_KEYS[f.name][0], _THELEN_KEYS[f.name][1], f"{f.default:.6g}", _THELEN_KEYS[f.name][2])
    for f in fields(Thelen2003Parameters)))

_MILLARD_KEYS = {      # meaning, unit, allowed: Millard2012Parameters (muscles.millard2012), OpenSim's names
    "fiber_damping": ("fiber damping β; below 0.001 OpenSim's undamped model (it decides how OpenSim adjusts the "
                      "curves; a rigid tendon has no damping force)", "F0", "≥ 0"),
    "ignore_tendon_compliance": ("OpenSim's flag: false with no damping adjusts the curves for the undamped "
                                 "elastic model (the tendon here is rigid either way)", "", "true or false"),
    "maximum_pennation_angle": ("largest pennation angle α_max (fixed-width pennation)", "rad", "[0, π/2)"),
    "minimum_activation": ("activation floor of the muscle", "", "[0, 1)"),
    "activation_time_constant": ("activation time constant τ_act", "s", "> 0"),
    "deactivation_time_constant": ("deactivation time constant τ_deact", "s", "> 0"),
}

MILLARD2012_TABLE = KeyTable("`millard2012`", "The properties of OpenSim's Millard2012EquilibriumMuscle beyond the "
                             "five of every muscle, under OpenSim's names "
                             "(`muscles.millard2012.Millard2012Parameters`), in a set with "
                             "`model = \"millard2012\"` only: in `[defaults]` and in each "
                             "`[[muscle]]`; a curve's sub-table updates the defaults' one key by key.", tuple(
    Key(f.name, "boolean" if f.name == "ignore_tendon_compliance" else "number", _MILLARD_KEYS[f.name][0],
        _MILLARD_KEYS[f.name][1], str(f.default).lower() if isinstance(f.default, bool) else f"{f.default:.6g}",
        _MILLARD_KEYS[f.name][2])
    for f in fields(Millard2012Parameters) if f.name in _MILLARD_KEYS) + tuple(
    Key(curve, "table", f"properties of the muscle's {curve} (OpenSim's names): " + ", ".join(
        f"`{n}`" for n in names), default="OpenSim 4.6's defaults")
    for curve, names in CURVE_PROPERTIES.items()))

POINT_TABLE = KeyTable("path points: `path = [{ … }, …]`",
                       "One point of a path, `{ link = \"…\", xyz = [x, y, z] }`, fixed in a link of the URDF, or "
                       "conditional (`active`) or moving (`moving`).", (
    Key("link", "string", "the URDF link the point is fixed in"),
    Key("xyz", "3 numbers", "position in the link's frame", "m", "**required** unless `moving` gives it (its first "
        "row)"),
    Key("active", "table", "a conditional point: present only while a joint's angle lies in a range (below)",
        default="none: always present"),
    Key("moving", "table", "a moving point: its xyz a function of a joint's angle (below)", default="none: fixed"),
))

ACTIVE_TABLE = KeyTable("`active` (of a path point)",
                        "A conditional point (OpenSim's ConditionalPathPoint): present while "
                        "`range[0] <= angle <= range[1]`; the origin and the insertion are always present.", (
    Key("joint", "string", "the revolute joint whose angle decides"),
    Key("range", "2 numbers", "the angles between which the point is present", "rad", allowed="lo ≤ hi"),
))

MOVING_TABLE = KeyTable("`moving` (of a path point)",
                        "A moving point (OpenSim's MovingPathPoint): xyz tabulated against a joint's angle, piecewise "
                        "linear, or cubic Hermite where the slopes are given; held at the table's ends beyond them.", (
    Key("joint", "string", "the revolute joint whose angle moves the point"),
    Key("q", "list of numbers", "the angles of the table", "rad", allowed="increasing, at least 2"),
    Key("x", "list of numbers", "x at each q, in the link's frame", "m", allowed="as many as q"),
    Key("y", "list of numbers", "y at each q", "m", allowed="as many as q"),
    Key("z", "list of numbers", "z at each q", "m", allowed="as many as q"),
    Key("dx", "list of numbers", "dx/dq at each q (cubic Hermite)", "m/rad", "none: piecewise linear",
        "as many as q; dx, dy, dz together"),
    Key("dy", "list of numbers", "dy/dq at each q", "m/rad", "none", "with dx, dz"),
    Key("dz", "list of numbers", "dz/dq at each q", "m/rad", "none", "with dx, dy"),
))

SURFACE_TABLE = KeyTable("`[[surface]]`",
                         "A wrapping surface fixed in a link (OpenSim's WrapCylinder, WrapSphere, WrapEllipsoid, "
                         "WrapTorus; `pipeline.musculoskeletal.wrapping`): a path that would pass through it goes "
                         "around it, by the shortest way on the side its `quadrant` allows (a torus: through its "
                         "hole).", (
    Key("name", "string", "the surface's name, unique in the set, which a muscle's `wraps` names"),
    Key("kind", "string", "the surface's shape", allowed=" \\| ".join(f'`"{k}"`' for k in SURFACE_KINDS)),
    Key("link", "string", "the URDF link the surface is fixed in"),
    Key("xyz", "3 numbers", "the surface's centre in the link's frame", "m"),
    Key("rotation", "3 numbers", "body-fixed X-Y-Z angles of the surface's axes in the link's frame (a cylinder's "
        "axis is its z)", "rad"),
    Key("radius", "number", "radius (cylinder, sphere)", "m", "none for an ellipsoid or torus, **required** otherwise",
        "> 0"),
    Key("length", "number", "length along the axis (cylinder only)", "m", "none for a sphere or ellipsoid, "
        "**required** for a cylinder", "> 0"),
    Key("dimensions", "3 numbers", "semi-axes a, b, c (ellipsoid only)", "m", "none for a cylinder or sphere, "
        "**required** for an ellipsoid", "> 0"),
    Key("inner_radius", "number", "the radius of the torus's tube (torus only; OpenSim's inner_radius)", "m",
        "none for the other kinds, **required** for a torus", "> 0"),
    Key("outer_radius", "number", "the radius of the circle of the tube's centre, about the torus's z axis in its "
        "plane z = 0 (torus only; OpenSim's outer_radius)", "m", "none for the other kinds, **required** for a "
        "torus", "> inner_radius"),
    Key("quadrant", "string", "the side the path passes on (OpenSim's quadrant; on a torus, the side of the torus "
        "where the path may meet its tube)", default='`"all"`',
        allowed=" \\| ".join(f'`"{q}"`' for q in QUADRANT_SIDES)),
))

WRAP_TABLE = KeyTable("`wraps` (of a muscle)",
                      "One surface a muscle's path wraps over (OpenSim's PathWrap); several apply in their order.", (
    Key("surface", "string", "the name of a `[[surface]]` of the set"),
    Key("range", "2 integers", "the first and last path points (1-based) between which the wrap may act: it "
        "wraps the first segment of the range it touches", default="the whole path", allowed="1 ≤ first < last ≤ "
        "the path's points"),
))

FORMAT = (SET_TABLE, DEFAULTS_TABLE, MUSCLE_TABLE, FIBER_TYPE_TABLE, THELEN2003_TABLE, MILLARD2012_TABLE, POINT_TABLE,
          ACTIVE_TABLE, MOVING_TABLE, SURFACE_TABLE, WRAP_TABLE)
"""Every table of the muscle-set format, in the order of the reference."""

_DEFAULT_KEYS = tuple(k for k in MUSCLE_TABLE.names if k != "name")
"""The keys ``[defaults]`` may give."""

REFERENCE_BEGIN = "<!-- muscle-set format: generated by python -m pipeline.musculoskeletal; do not edit -->"
REFERENCE_END = "<!-- end of the generated muscle-set format -->"
"""The lines around the generated reference in a page (``docs/authoring.md``)."""


def format_reference() -> str:
    """The reference of the muscle-set format (Markdown): one table of keys per table of :data:`FORMAT`."""
    lines = []
    for table in FORMAT:
        lines += [f"#### {table.heading}", "", table.meaning, ""]
        if table.keys:
            lines += ["| key | type | unit | default | allowed | meaning |", "|---|---|---|---|---|---|"]
            lines += ["| " + " | ".join([f"`{k.name}`", k.type, k.unit,
                                         "**required**" if k.default is None else k.default, k.allowed, k.meaning])
                      + " |" for k in table.keys]
            lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def with_reference(page: str) -> str:
    """``page`` with the text between :data:`REFERENCE_BEGIN` and :data:`REFERENCE_END` replaced by
    :func:`format_reference` (ValueError if the page lacks the two lines)."""
    try:
        head, rest = page.split(REFERENCE_BEGIN + "\n", 1)
        _, tail = rest.split(REFERENCE_END, 1)
    except ValueError:
        raise ValueError(f"the page needs the lines {REFERENCE_BEGIN!r} and {REFERENCE_END!r}") from None
    return head + REFERENCE_BEGIN + "\n\n" + format_reference() + "\n" + REFERENCE_END + tail


def _number(file, item, name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{name} must be a finite number, got {value!r}", file=file, item=item)
    return float(value)


def _known_fields(file, item, table: dict, known):
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise InputError(f"unknown field{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}",
                         file=file, item=item, fix="use " + ", ".join(known))


def fiber_types_from_spec(file, item, spec) -> tuple[FiberType, ...]:
    """Fiber types from a TOML value: one table (a single type, share 1) or a list of tables
    with name, share, F, R, LD, LR [1/s]; None gives no types (no fatigue)."""
    if spec is None:
        return ()
    if isinstance(spec, dict):  # a single type
        spec = [dict(spec, name=spec.get("name", "all"), share=spec.get("share", 1.0))]
    if not isinstance(spec, list) or not all(isinstance(t, dict) for t in spec):
        raise InputError(f"fiber types must be a table or a list of tables, got {spec!r}", file=file, item=item,
                         fix="write { F = ..., R = ..., LD = ..., LR = ... } or [{ name, share, F, R, LD, LR }, ...]")
    types = []
    for k, t in enumerate(spec):
        label = f"{item}: fiber type {k + 1}"
        _known_fields(file, label, t, FIBER_TYPE_TABLE.names)
        missing = [f for f in FIBER_TYPE_TABLE.required + ("share",) if f not in t]
        if missing:
            raise InputError(f"missing {', '.join(missing)}", file=file, item=label,
                             fix="give share, F, R, LD and LR [1/s]")
        name = t.get("name", f"type{k + 1}")
        check_name(name, file=file, item=f"{label} {name!r}" if isinstance(name, str) else label)
        types.append(FiberType(name, *(_number(file, label, f, t[f]) for f in ("share",) + FIBER_TYPE_TABLE.required)))
    return tuple(types)


def _path_point(file, item, k, p) -> PathPoint:
    label = f"{item}: path point {k + 1}"
    if not isinstance(p, dict) or "link" not in p:
        raise InputError("needs a 'link' and an 'xyz'", file=file, item=label,
                         fix='write { link = "name", xyz = [x, y, z] }')
    _known_fields(file, label, p, POINT_TABLE.names)
    moving = slopes = None
    if "moving" in p:
        mv = p["moving"]
        if isinstance(mv, dict):
            _known_fields(file, label + ": moving", mv, MOVING_TABLE.names)
        try:
            q = tuple(float(v) for v in mv["q"])
            table = tuple(zip(*(tuple(float(v) for v in mv[c]) for c in "xyz")))
            moving = (str(mv["joint"]), q, table)
            if any(f"d{c}" in mv for c in "xyz"):
                slopes = tuple(zip(*(tuple(float(v) for v in mv[f"d{c}"]) for c in "xyz"), strict=True))
        except (KeyError, TypeError, ValueError):
            raise InputError("moving point needs joint, q, x, y, z (and dx, dy, dz, if any) of equal length",
                             file=file, item=label) from None
        if not np.all(np.isfinite(q + sum(table, ()) + sum(slopes or (), ()))):
            raise InputError("moving point has a NaN or infinite q, x, y, z, dx, dy or dz", file=file, item=label)
        if len(table) != len(q) or len(q) < 2 or np.any(np.diff(q) <= 0) or len(slopes or q) != len(q):
            raise InputError("moving point needs q increasing and x, y, z (dx, dy, dz) of the same length (>= 2)",
                             file=file, item=label)
    xyz = p.get("xyz", moving[2][0] if moving else None)
    if not isinstance(xyz, (list, tuple)) or len(xyz) != 3:
        raise InputError(f"xyz must be three numbers [m], got {xyz!r}", file=file, item=label)
    xyz = tuple(_number(file, label, "xyz", v) for v in xyz)
    active = None
    if "active" in p:
        a = p["active"]
        if isinstance(a, dict):
            _known_fields(file, label + ": active", a, ACTIVE_TABLE.names)
        try:
            lo, hi = (float(v) for v in a["range"])
            active = (str(a["joint"]), lo, hi)
        except (KeyError, TypeError, ValueError):
            raise InputError("active needs joint and range = [lo, hi] [rad]", file=file, item=label) from None
        if math.isnan(lo) or math.isnan(hi):
            raise InputError(f"active range [{lo}, {hi}] must be numbers [rad]", file=file, item=label)
        if not lo <= hi:
            raise InputError(f"active range [{lo}, {hi}] is empty", file=file, item=label)
    return PathPoint(str(p["link"]), xyz, active, moving, slopes)


def _triple(file, item, name, value) -> tuple[float, float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise InputError(f"{name} must be three numbers, got {value!r}", file=file, item=item)
    return tuple(_number(file, item, name, v) for v in value)


def _surfaces(file, entries) -> tuple[WrapSurface, ...]:
    """The ``[[surface]]`` tables: every field checked (module docstring)."""
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise InputError("must be a list of tables", file=file, item="surface", fix="write each as [[surface]]")
    out = []
    for k, e in enumerate(entries):
        name = e.get("name")
        check_name(name, file=file, item=f"surface {name!r}" if isinstance(name, str) and name else f"surface #{k + 1}")
        item = f"surface '{name}'"
        _known_fields(file, item, e, SURFACE_TABLE.names)
        if name in {s.name for s in out}:
            raise InputError("defined twice", file=file, item=item, fix="give each surface its own name")
        shape = {"ellipsoid": ("dimensions",), "torus": TORUS_KEYS}.get(e.get("kind"), ("radius",))
        missing = [f for f in ("kind", "link", "xyz", "rotation", *shape) if f not in e]
        if missing:
            raise InputError(f"missing {', '.join(missing)}", file=file, item=item)
        if e["kind"] not in SURFACE_KINDS:
            raise InputError(f"unknown kind {e['kind']!r}", file=file, item=item,
                             fix="use " + " or ".join(f'"{c}"' for c in SURFACE_KINDS))
        if e.get("quadrant", "all") not in QUADRANT_SIDES:
            raise InputError(f"unknown quadrant {e['quadrant']!r}", file=file, item=item,
                             fix="use " + ", ".join(f'"{c}"' for c in QUADRANT_SIDES))
        torus = e["kind"] == "torus"
        if torus and any(f in e for f in ("radius", "length", "dimensions")):
            raise InputError("a torus has inner_radius and outer_radius [m], no radius, length or dimensions",
                             file=file, item=item)
        if not torus and any(f in e for f in TORUS_KEYS):
            raise InputError("only a torus has inner_radius and outer_radius", file=file, item=item,
                             fix='set kind = "torus", or give a radius (cylinder, sphere) or dimensions (ellipsoid)')
        if torus:
            inner, outer = (_number(file, item, f, e[f]) for f in TORUS_KEYS)
            if not 0 < inner < outer:
                raise InputError(f"a torus needs 0 < inner_radius < outer_radius [m], got {inner} and {outer}",
                                 file=file, item=item, fix="inner_radius is the tube's radius, outer_radius the "
                                                           "radius of the circle of the tube's centre")
            out.append(WrapSurface(name, "torus", str(e["link"]), _triple(file, item, "xyz", e["xyz"]),
                                   _triple(file, item, "rotation", e["rotation"]), math.nan,
                                   quadrant=e.get("quadrant", "all"), inner_radius=inner, outer_radius=outer))
            continue
        if ("length" in e) != (e["kind"] == "cylinder"):
            raise InputError("a cylinder needs a length [m], a sphere or ellipsoid has none", file=file, item=item)
        if ("radius" in e) == (e["kind"] == "ellipsoid") or ("dimensions" in e) != (e["kind"] == "ellipsoid"):
            raise InputError("an ellipsoid has dimensions (three semi-axes [m]), a cylinder or sphere a radius [m]",
                             file=file, item=item)
        radius = _number(file, item, "radius", e["radius"]) if "radius" in e else math.nan
        length = _number(file, item, "length", e["length"]) if "length" in e else math.inf
        dimensions = _triple(file, item, "dimensions", e["dimensions"]) if "dimensions" in e else None
        if not all(v > 0 for v in (length, *(dimensions or (radius,)))):
            raise InputError("radius, length and dimensions must be positive [m]", file=file, item=item)
        out.append(WrapSurface(name, e["kind"], str(e["link"]), _triple(file, item, "xyz", e["xyz"]),
                               _triple(file, item, "rotation", e["rotation"]), radius, length,
                               e.get("quadrant", "all"), dimensions))
    return tuple(out)


def _wraps(file, item, spec, surfaces, n_points) -> tuple[PathWrap, ...]:
    """A muscle's ``wraps`` list: surfaces declared in the set, ranges within its path."""
    if not isinstance(spec, list) or not all(isinstance(w, dict) for w in spec):
        raise InputError("wraps must be a list of tables", file=file, item=item,
                         fix='write wraps = [{ surface = "name", range = [first, last] }]')
    out = []
    for k, w in enumerate(spec):
        label = f"{item}: wrap {k + 1}"
        _known_fields(file, label, w, WRAP_TABLE.names)
        if w.get("surface") not in surfaces:
            raise InputError(f"surface {w.get('surface')!r} is not declared", file=file, item=label,
                             fix="use one of: " + (", ".join(sorted(surfaces)) or "(none: add a [[surface]])"))
        point_range = None
        if "range" in w:
            r = w["range"]
            if (not isinstance(r, list) or len(r) != 2 or not all(isinstance(v, int) and not isinstance(v, bool)
                                                                   for v in r) or not 1 <= r[0] < r[1] <= n_points):
                raise InputError(f"range must be two path point numbers 1 <= first < last <= {n_points}, got {r!r}",
                                 file=file, item=label)
            point_range = (r[0], r[1])
        out.append(PathWrap(w["surface"], point_range))
    return tuple(out)


def _model(file, data: dict) -> str:
    """The set's ``model`` key, checked against :data:`MODELS`."""
    model = data.get("model", "thesis")
    if model not in MODELS:
        raise InputError(f"unknown muscle model {model!r}", file=file, item="model",
                         fix="use " + " or ".join(f'"{m}"' for m in MODELS))
    return model


def _model_tables(file, item, model: str, name: str, defaults: dict, entry: dict, example: str) -> list[dict] | None:
    """The ``name`` tables of a muscle (``[defaults]``'s, then its own), each checked to be a table; None in a set
    whose model is not ``name`` (which may not give any)."""
    tables = [t for t in (defaults.get(name), entry.get(name)) if t is not None]
    if model != name:
        if tables:
            raise InputError(f"gives {name} parameters but the muscle set's model is '{model}'", file=file,
                             item=item, fix=f'add model = "{name}" at the top of the file, or remove them')
        return None
    for table in tables:
        if not isinstance(table, dict):
            raise InputError(f"{name} must be a table, got {table!r}", file=file, item=item,
                             fix=f"write {name} = {{ {example} = …, … }}")
    return tables


def _validated(parameters, name: str, file, item):
    """``parameters`` (a muscle model's dataclass) after its own ``validate``, a failure as one InputError line."""
    try:
        parameters.validate(item)
    except ParameterError as exc:       # "<item>: <field> = <value> <requirement>"
        raise InputError(f"{name}." + str(exc).split(": ", 1)[1], file=file, item=item) from None
    return parameters


def _thelen2003(file, item, model: str, defaults: dict, entry: dict) -> Thelen2003Parameters | None:
    """The muscle's Thelen2003 parameters: ``[defaults] thelen2003`` updated by its own table, OpenSim's
    defaults for the rest; None in a ``thesis`` set (which may not give any)."""
    tables = _model_tables(file, item, model, "thelen2003", defaults, entry, "KshapeActive")
    if tables is None:
        return None
    values = {}
    for table in tables:
        _known_fields(file, f"{item}: thelen2003", table, THELEN2003_TABLE.names)
        values.update({k: _number(file, f"{item}: thelen2003", k, v) for k, v in table.items()})
    return _validated(Thelen2003Parameters(**values), "thelen2003", file, item)


def _millard2012(file, item, model: str, defaults: dict, entry: dict) -> Millard2012Parameters | None:
    """The muscle's Millard2012 parameters: ``[defaults] millard2012`` updated by its own table (a curve's
    sub-table key by key), OpenSim's defaults for the rest; None in another set (which may not give any)."""
    tables = _model_tables(file, item, model, "millard2012", defaults, entry, "fiber_damping")
    if tables is None:
        return None
    values, curves = {}, {name: {} for name in CURVE_PROPERTIES}
    label = f"{item}: millard2012"
    for table in tables:
        _known_fields(file, label, table, MILLARD2012_TABLE.names)
        for key, value in table.items():
            if key in CURVE_PROPERTIES:
                if not isinstance(value, dict):
                    raise InputError(f"{key} must be a table, got {value!r}", file=file, item=label,
                                     fix=f"write {key} = {{ {CURVE_PROPERTIES[key][0]} = …, … }}")
                _known_fields(file, f"{label}.{key}", value, CURVE_PROPERTIES[key])
                curves[key].update({k: _number(file, f"{label}.{key}", k, v) for k, v in value.items()})
            elif key == "ignore_tendon_compliance":
                if not isinstance(value, bool):
                    raise InputError(f"ignore_tendon_compliance must be true or false, got {value!r}", file=file,
                                     item=label)
                values[key] = value
            else:
                values[key] = _number(file, label, key, value)
    parameters = Millard2012Parameters(**values, **{k: tuple(sorted(v.items())) for k, v in curves.items()})
    return _validated(parameters, "millard2012", file, item)


def muscle_set_from_dict(data: dict, file: str | Path = "<muscle set>") -> MuscleSet:
    """Build a :class:`MuscleSet` from parsed TOML (see the module docstring)."""
    _known_fields(file, "muscle set", data, SET_TABLE.names)
    model = _model(file, data)
    defaults = data.get("defaults", {})
    entries = data.get("muscle", [])
    if not isinstance(defaults, dict):
        raise InputError("must be a table", file=file, item="defaults", fix="write [defaults] with muscle fields")
    _known_fields(file, "defaults", defaults, _DEFAULT_KEYS)
    if not entries:
        raise InputError("no [[muscle]] entries", file=file, fix="add at least one [[muscle]] table")
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise InputError("must be a list of tables", file=file, item="muscle", fix="write each muscle as [[muscle]]")
    surfaces = _surfaces(file, data.get("surface", []))
    seen = set()
    muscles = []
    for k, entry in enumerate(entries):
        spec = dict(defaults, **entry)
        if "name" not in entry:
            raise InputError("has no name", file=file, item=f"muscle #{k + 1}")
        name = entry["name"]
        check_name(name, file=file, item=f"muscle {name!r}" if isinstance(name, str) and name else f"muscle #{k + 1}")
        item = f"muscle '{name}'"
        if name in seen:
            raise InputError("defined twice", file=file, item=item, fix="give each muscle its own name")
        seen.add(name)
        _known_fields(file, item, entry, MUSCLE_TABLE.names)
        for required in MUSCLE_TABLE.required[1:]:       # the name is checked first
            if required not in spec:
                raise InputError(f"missing field '{required}'", file=file, item=item)
        numbers = {f: _number(file, item, f, spec[f]) for f in MUSCLE_TABLE.of_type("number") if f in spec}
        if "fiber_types" in entry:
            types = fiber_types_from_spec(file, item, entry["fiber_types"])
        elif "fatigue" in spec and spec["fatigue"] not in (False, None):
            types = fiber_types_from_spec(file, item, spec["fatigue"])
        else:
            types = fiber_types_from_spec(file, item, spec.get("fiber_types"))
        try:
            params = MuscleParameters(name=name, fiber_types=types, **numbers)
        except ParameterError as exc:
            raise InputError(str(exc).split(": ", 1)[1], file=file, item=item) from None
        path = spec["path"]
        if not isinstance(path, list) or len(path) < 2:
            raise InputError(f"path has {len(path) if isinstance(path, list) else 0} points, needs at least 2",
                             file=file, item=item, fix="give origin and insertion at least")
        thelen = _thelen2003(file, item, model, defaults, entry)
        wraps = _wraps(file, item, spec["wraps"], {s.name for s in surfaces}, len(path)) if "wraps" in spec else ()
        millard = _millard2012(file, item, model, defaults, entry)
        muscles.append(MuscleDefinition(params, tuple(_path_point(file, item, j, p) for j, p in enumerate(path)),
                                        thelen, wraps, millard))
    return MuscleSet(tuple(muscles), str(file), model, surfaces)


def load_muscle_set(path: str | Path) -> MuscleSet:
    """Read a muscle-set TOML file; every error names the file, the muscle and the field."""
    path = require_file(path, "muscle set", (".toml",))
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc}", file=path) from None
    return muscle_set_from_dict(data, path)


def check_fiber_lengths(muscle_set: MuscleSet, path_length, time) -> None:
    """Refuse a tendon as long as the whole path: ``L = (Lp − LT)/cos α <= 0`` [m] at some frame.

    ``path_length`` (n_frames, n_muscles) [m] over the frames ``time`` [s] of a study, muscles in the set's
    order. The :class:`InputError` names the set's file, the first such muscle, its first such frame with
    both lengths, how many frames are affected, and the longest tendon the frames allow."""
    path_length = np.asarray(path_length, dtype=float)
    time = np.asarray(time, dtype=float)
    for m, p in enumerate(muscle_set.parameters):
        Lp = path_length[:, m]
        short = np.flatnonzero(~(Lp > p.tendon_length))
        if not short.size:
            continue
        f, shortest = int(short[0]), int(np.argmin(Lp))
        fiber = (Lp[f] - p.tendon_length) / math.cos(p.pennation)
        frames = "every frame" if short.size == len(Lp) else f"{short.size} of {len(Lp)} frames"
        raise InputError(f"tendon_length {p.tendon_length:.4g} m is not shorter than the whole path at {frames}, "
                         f"first at t = {time[f]:.6g} s: path {Lp[f]:.4g} m, fiber length {fiber:.3g} m "
                         "(a rigid tendon cannot be slack)", file=muscle_set.source or None, item=f"muscle '{p.name}'",
                         fix=f"give a tendon_length below the shortest path, {Lp[shortest]:.4g} m at "
                             f"t = {time[shortest]:.6g} s, or check the path points")
