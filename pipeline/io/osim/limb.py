"""An OpenSim model's limb → URDF links and joints and a muscle set (``import_limb``).

``import_limb(model, bodies, muscles, …)`` turns the chosen bodies of an
:class:`~pipeline.io.osim.model.OsimModel` into URDF links and joints and the chosen muscles
into a :class:`~pipeline.musculoskeletal.muscle_set.MuscleSet`. Conventions:

- link names are OpenSim body names and link frames are OpenSim body frames, so path
  points keep their OpenSim coordinates; the root body's parent (``ground``) is the
  fixed base link;
- joint names are OpenSim coordinate names (``hip_flexion_r``, ``knee_angle_r``…), so the
  columns of an OpenSim motion map onto them; joints without a free coordinate
  (welds) keep the OpenSim joint name;
- a root CustomJoint with three rotations and three translations becomes one ``floating``
  joint named after the OpenSim joint; its pose is OpenSim's
  ``X = Trans(t1 e1 + t2 e2 + t3 e3) · R1(r1) R2(r2) R3(r3)`` (rotations body-fixed);
- a CustomJoint's rotations become revolute joints in their order, each about its axis in
  the frame rotated by the ones before (OpenSim's body-fixed sequence), through one point,
  with massless links ``<coordinate>_link`` between them (mass 0, zero inertia);
- a CustomJoint with one rotation whose translations are functions of that coordinate
  (gait2392's knee) becomes one revolute about a fixed center: the center c (parent frame)
  and the child-frame offset d (after the rotation) minimise
  ``sum_q |c + R(q) d - t(q)|²`` over the fit range (the trial's range of the coordinate,
  else its OpenSim range). The error ``e(q) = c + R(q) d - t(q)`` is the same for every
  point of the child body and of the bodies below it (the rotation is exact), so it bounds
  the error of every path point there; it is reported in mm. With ``coupled = "exact"`` (the
  default) the revolute also carries the translation functions themselves, as piecewise
  polynomials (:func:`piecewise_polynomial`), in a ``<natmus:coupled_translation>``
  (:mod:`pipeline.multibody.urdf`) that puts the child point d at ``t(q) - c`` from the joint
  origin: exact for natmus, the fixed center for URDF readers that ignore the extension;
- coordinates that are locked, or named in ``weld``, become fixed joints at their value
  (the motion's mean value when a motion is given, else the default value);
- conditional path points become ``active = (joint, lo, hi)``; moving path points become
  ``moving = (joint, q, xyz)`` with their slopes at the breakpoints of their functions' piecewise
  polynomials (:func:`piecewise_polynomial`: a spline's knots and straight tails beyond them), where
  cubic Hermite interpolation equals OpenSim's functions; a function of higher degree is sampled
  over the coordinate's range finely enough that linear interpolation stays within
  ``SAMPLE_TOLERANCE`` of it;
- a path's ``PathWrap``s over WrapCylinder, WrapSphere, WrapEllipsoid and WrapTorus objects become its ``wraps``,
  in order, over ``[[surface]]`` tables of the same name, link (body), translation, rotation, radius, length
  (an ellipsoid's dimensions, a torus's inner and outer radius) and quadrant
  (:mod:`pipeline.musculoskeletal.wrapping`); a PathWrap's
  ``range`` (1-based PathPointSet numbers, −1: the first or last point) is renumbered on the imported
  points; an inactive wrap object (``active`` false) is left out, as OpenSim ignores it. A torus whose radii
  OpenSim refuses (not 0 < inner < outer) is refused, naming the object; other wrap objects (e.g.
  WrapDoubleCylinderObst) are refused unless ``drop_wrap``, which imports the straight-line path (OpenSim with
  wrapping off) for every muscle;
- muscles keep OpenSim's parameters (OpenSim's defaults for those the model omits): Thelen2003Muscles
  make a ``thelen2003`` muscle set, with every Thelen2003 property and the static-optimisation bounds
  (min_control, max_control; by default [minimum_activation, 1]) as a_min, a_max;
  Millard2012EquilibriumMuscles a ``millard2012`` set (rigid tendons), with their properties, their curves'
  and the same bounds (by default [0.01, 1]); other classes, or ``muscle_model = "thesis"``, the five
  parameters of every muscle with the thesis's curves.

Everything that cannot be represented raises :class:`InputError` naming the component.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.interpolate import PPoly

from muscles.millard2012 import Millard2012Parameters
from muscles.parameters import MuscleParameters, ParameterError
from muscles.thelen2003 import Thelen2003Parameters
from pipeline import progress
from pipeline.errors import InputError
from pipeline.io.osim import functions
from pipeline.io.osim.functions import OsimFunction
from pipeline.io.osim.model import (
    MILLARD2012_CLASS,
    MUSCLE_DEFAULTS,
    OSIM_GROUND,
    THELEN2003_CLASS,
    OsimJoint,
    OsimModel,
    OsimMuscle,
    OsimPathPoint,
    TransformAxis,
    transform,
    unit,
)
from pipeline.multibody.rotations import rotation_about
from pipeline.multibody.urdf import CoupledTranslation
from pipeline.musculoskeletal.muscle_set import MuscleDefinition, MuscleSet, PathPoint, PathWrap, WrapSurface
from pipeline.musculoskeletal.wrapping import QUADRANT_SIDES

SAMPLE_TOLERANCE = 1e-7
"""Largest distance [m] between a sampled moving point (linear interpolation) and OpenSim's spline."""

FIT_SAMPLES = 201
"""Coordinate samples of the fixed-center fit over its range."""

RATE_STEP = 1e-6
"""Coordinate step [rad] of the central differences of the fit error's rate de/dq."""

COUPLED_JOINTS = ("exact", "fixed-centre")
"""How a joint whose translations follow its rotation is written: ``exact`` (the fitted revolute plus
``<natmus:coupled_translation>``) or ``fixed-centre`` (the fitted revolute alone, a plain URDF)."""

TAIL = 1.0
"""Width [rad] of the straight end pieces of a spline's piecewise polynomial (beyond them too it is straight)."""


# --------------------------------------------------------------------------- what the import produces

@dataclass(frozen=True)
class UrdfVisual:
    """A link's ``<visual>`` mesh: ``filename`` relative to the URDF, ``scale`` per axis, at the link frame."""

    filename: str
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class UrdfLink:
    """A URDF link: ``mass`` [kg], ``com`` [m] and ``inertia`` (3×3, about the com) [kg·m²]; its
    ``visuals`` (the bones OpenSim draws on the body, :mod:`pipeline.io.osim.geometry`)."""

    name: str
    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    comment: str = ""
    visuals: tuple[UrdfVisual, ...] = ()


@dataclass(frozen=True)
class UrdfJoint:
    """A URDF joint: ``kind`` revolute, prismatic, fixed or floating; ``origin`` 4×4 in the parent link;
    ``limits`` [rad or m] for revolute and prismatic joints."""

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    limits: tuple[float, float] | None = None
    comment: str = ""
    coupling: CoupledTranslation | None = None
    """A revolute's coupled translation (written as ``<natmus:coupled_translation>``), or None."""


@dataclass(frozen=True)
class FixedCenter:
    """The least-squares fixed-center revolute: ``center`` c [m] (parent frame), ``offset`` d [m]
    (rotated frame) and the ``errors`` e_k = c + R_k d - t_k (n, 3) [m] at the samples."""

    center: np.ndarray
    offset: np.ndarray
    errors: np.ndarray


@dataclass(frozen=True)
class FixedCenterFit:
    """A one-rotation joint with coupled translations replaced by a fixed-center revolute."""

    joint: str
    coordinate: str
    fit_range: tuple[float, float]
    center: np.ndarray          # c, parent joint frame F [m]
    offset: np.ndarray          # d, frame after the rotation [m]
    error_max: float            # max |e(q)| over the fit range [m]
    error_rms: float            # rms |e(q)| over the fit range [m]
    error_max_full: float       # max |e(q)| over the coordinate's whole range [m]
    rate_error_max: float       # max |de/dq| over the fit range [m/rad]: bounds moment-arm errors


@dataclass(frozen=True)
class MuscleSource:
    """Where an imported muscle comes from: its OpenSim class, its path points' OpenSim names
    (with their kind) in path order, and what the import changed."""

    opensim_class: str
    path_points: tuple[str, ...]
    changes: tuple[str, ...] = ()


@dataclass(frozen=True)
class Limb:
    """What the importer produces: URDF links and joints, the muscle set, what was approximated."""

    name: str
    model: OsimModel
    links: tuple[UrdfLink, ...]
    joints: tuple[UrdfJoint, ...]
    muscle_set: MuscleSet
    muscle_sources: dict[str, MuscleSource]
    welded: dict[str, float]
    fits: tuple[FixedCenterFit, ...]
    notes: tuple[str, ...]


# --------------------------------------------------------------------------- fits and samples

def fixed_center_fit(rotations: np.ndarray, translations: np.ndarray, axis: np.ndarray) -> FixedCenter:
    """Least-squares c, d with c + R_k d ≈ t_k (k samples): the fixed-center revolute.

    ``rotations`` (n, 3, 3), ``translations`` (n, 3), ``axis`` the rotation axis in the
    parent frame. The axial parts of c and d are not separable; d's is set to 0.
    """
    n = len(rotations)
    A = np.concatenate([np.tile(np.eye(3), (n, 1, 1)), rotations], axis=2).reshape(3 * n, 6)
    x, *_ = np.linalg.lstsq(A, translations.reshape(-1), rcond=None)
    c, d = x[:3], x[3:]
    u = unit(axis)
    d_axial = rotations[0].T @ u  # axis seen from the rotated frame (the same for all k)
    shift = d @ d_axial
    d = d - shift * d_axial
    c = c + shift * u
    return FixedCenter(c, d, c + np.einsum("kij,j->ki", rotations, d) - translations)


def _taylor_coefficients(polynomial: np.ndarray, at: float) -> np.ndarray:
    """Coefficients (highest power first) of ``p(at + s)`` in s, for p's (highest power first)."""
    n = len(polynomial) - 1
    return np.array([np.polyval(np.polyder(polynomial, n - j), at) / math.factorial(n - j) for j in range(n + 1)])


def piecewise_polynomial(f: OsimFunction, lo: float, hi: float) -> PPoly:
    """``f`` as a piecewise polynomial equal to it for every q, as OpenSim evaluates it.

    A polynomial (Constant, LinearFunction, PolynomialFunction) is one piece over [lo, hi] [rad], which
    extrapolates as itself; a PiecewiseLinearFunction one straight piece per pair of knots; a SimmSpline
    or NaturalCubicSpline its cubics ``y_k + b_k s + c_k s² + d_k s³`` between the knots, and straight
    pieces of width :data:`TAIL` along its end tangents, which PPoly continues beyond (OpenSim's
    splines are straight outside their knots). A MultiplierFunction scales its function's pieces.
    """
    if isinstance(f, functions.MultiplierFunction):
        inner = piecewise_polynomial(f.function, lo, hi)
        return PPoly(f.scale * inner.c, inner.x)
    if isinstance(f, functions.PolynomialFunction):
        return PPoly(_taylor_coefficients(np.array(f.coefficients, float), lo)[:, None], [lo, hi])
    if isinstance(f, (functions.Constant, functions.LinearFunction)):
        return PPoly(_taylor_coefficients(np.array(f.linear_coefficients, float), lo)[:, None], [lo, hi])
    if isinstance(f, functions.PiecewiseLinearFunction):
        x, y = np.asarray(f.x, float), np.asarray(f.y, float)
        return PPoly(np.array([np.diff(y) / np.diff(x), y[:-1]]), x)
    if isinstance(f, (functions.SimmSpline, functions.NaturalCubicSpline)):
        x, y = np.asarray(f.x, float), np.asarray(f.y, float)
        b, c, d = f.coefficients
        cubics = np.array([d[:-1], c[:-1], b[:-1], y[:-1]])
        first, last = [0.0, 0.0, b[0], y[0] - b[0] * TAIL], [0.0, 0.0, b[-1], y[-1]]
        return PPoly(np.column_stack([first, cubics, last]), np.concatenate([[x[0] - TAIL], x, [x[-1] + TAIL]]))
    raise TypeError(f"no piecewise polynomial for {type(f).__name__}")   # the reader makes no other kind


def sample_function(f: OsimFunction, lo: float, hi: float, tol: float = SAMPLE_TOLERANCE) -> np.ndarray:
    """Abscissae in [lo, hi] at which linear interpolation of ``f`` stays within ``tol``."""
    q = np.unique(np.array([lo, hi] + [x for x in f.knots if lo < x < hi]))
    for _ in range(40):
        mids = 0.5 * (q[:-1] + q[1:])
        probes = np.stack([q[:-1] + (q[1:] - q[:-1]) * s for s in (0.25, 0.5, 0.75)])
        bad = np.any(np.abs(f(probes) - np.interp(probes, q, f(q))) > tol, axis=0)
        if not bad.any():
            return q
        q = np.unique(np.concatenate([q, mids[bad]]))
    return q


# --------------------------------------------------------------------------- joints

@dataclass(frozen=True)
class _MovingAxis:
    """A revolute or prismatic URDF joint in a chain of transforms."""

    kind: str
    name: str
    axis: tuple[float, float, float]
    limits: tuple[float, float]
    comment: str = ""


@dataclass(frozen=True)
class _ConvertedJoint:
    joints: tuple[UrdfJoint, ...]
    links: tuple[UrdfLink, ...] = ()
    fit: FixedCenterFit | None = None
    note: str | None = None


def _chain(parent: str, child: str, steps: list, fixed_name: str, fold: bool = True) -> _ConvertedJoint:
    """URDF joints (and massless links between them) for ``steps`` from ``parent`` to ``child``:
    4×4 fixed transforms, multiplied into the next joint's origin, and :class:`_MovingAxis` joints.
    The transform after the last joint is folded into it where it can be, unless not ``fold``."""
    joints, links = [], []
    pending, link = np.eye(4), parent
    for step in steps:
        if isinstance(step, np.ndarray):
            pending = pending @ step
            continue
        links.append(UrdfLink(f"{step.name}_link", comment="massless link between joint axes"))
        joints.append(UrdfJoint(step.name, step.kind, link, links[-1].name, pending,
                                tuple(float(a) for a in unit(step.axis)), step.limits, step.comment))
        pending, link = np.eye(4), links[-1].name
    if not joints:
        return _ConvertedJoint((UrdfJoint(fixed_name, "fixed", parent, child, pending),))
    last = joints[-1]
    if fold and (last.kind == "prismatic" or np.allclose(pending[:3, 3], 0.0, atol=1e-15)):
        # origin · J(q) · G = (origin · G) · J'(q), J' about R_G^T axis (through the origin
        # for a revolute only if G has no translation)
        links.pop()
        joints[-1] = replace(last, origin=last.origin @ pending, child=child,
                             axis=tuple(float(a) for a in pending[:3, :3].T @ np.asarray(last.axis)))
    else:
        joints.append(UrdfJoint(fixed_name, "fixed", link, child, pending,
                                comment="fixed offset from the joint axis to the body frame"))
    return _ConvertedJoint(tuple(joints), tuple(links))


def _error(model: OsimModel, item: str, problem: str, fix: str | None = None) -> InputError:
    return InputError(problem, file=model.file, item=item, fix=fix)


def _coordinate_ranges(model: OsimModel, joint: OsimJoint, free: list[str]) -> dict[str, tuple[float, float]]:
    """The ranges of ``joint``'s coordinates; the free ones must be finite (they become URDF limits)."""
    ranges = {c: model.coordinates[c].range for c in joint.coordinates}
    for c in free:
        lo, hi = ranges[c]
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise _error(model, f"jointset/{joint.name}/{c}", f"range [{lo:g}, {hi:g}] is not a finite interval",
                         fix="give the coordinate <range>min max</range>, or weld it (--weld)")
    return ranges


def _is_identity_of_coordinate(f: OsimFunction) -> bool:
    """``f(q) = q + constant``."""
    line = f.linear_coefficients
    return line is not None and math.isclose(line[0], 1.0, rel_tol=1e-12)


def _rotation_coordinates(model: OsimModel, joint: OsimJoint, free: list[str]) -> dict[str, int]:
    """Free coordinate → index of the rotation it drives (each a revolute joint)."""
    out = {}
    for k, a in enumerate(joint.rotations):
        if a.coordinate not in free:
            continue
        item = f"jointset/{joint.name}/{a.name}"
        if not _is_identity_of_coordinate(a.function):
            raise _error(model, item, f"rotation is {type(a.function).__name__} of '{a.coordinate}', "
                         "not the coordinate itself",
                         fix="only rotations equal to a coordinate (plus a constant) can become URDF joints")
        if a.coordinate in out:
            raise _error(model, item, f"coordinate '{a.coordinate}' drives two rotations")
        out[a.coordinate] = k
    return out


@dataclass(frozen=True)
class _FreeAxes:
    """How a joint's free coordinates drive its axes: ``rotation_of`` coordinate → index of the
    rotation it is (a revolute joint), ``prismatic`` coordinate → the translation axis it is (a
    prismatic joint), ``coupled`` the translation axes that are functions of a rotation coordinate."""

    rotation_of: dict[str, int]
    prismatic: dict[str, TransformAxis]
    coupled: tuple[TransformAxis, ...]


def _free_axes(model: OsimModel, joint: OsimJoint, free: list[str]) -> _FreeAxes:
    """Which axes ``joint``'s free coordinates drive; InputError for what a URDF cannot represent."""
    rotation_of = _rotation_coordinates(model, joint, free)
    prismatic, coupled = {}, []
    for a in joint.translations:
        if a.coordinate not in free:
            continue
        if a.coordinate in rotation_of:
            coupled.append(a)
            continue
        if not _is_identity_of_coordinate(a.function):
            raise _error(model, f"jointset/{joint.name}/{a.name}",
                         f"translation is a nonlinear function of '{a.coordinate}'",
                         fix="only translations equal to a coordinate, or functions of a joint's single "
                             "rotation coordinate, are supported")
        if a.coordinate in prismatic:
            raise _error(model, f"jointset/{joint.name}", f"coordinate '{a.coordinate}' drives two translations")
        prismatic[a.coordinate] = a
    unused = [c for c in free if c not in rotation_of and c not in prismatic]
    if unused:
        raise _error(model, f"jointset/{joint.name}", f"coordinates {unused} drive no axis",
                     fix="weld them (--weld) or remove them from the model")
    return _FreeAxes(rotation_of, prismatic, tuple(coupled))


def _welded_joint(model: OsimModel, joint: OsimJoint, welded: dict[str, float]) -> _ConvertedJoint:
    """A WeldJoint, or a joint whose coordinates are all welded: one fixed joint."""
    X = joint.parent_offset @ joint.mobilizer_transform(model.values(welded)) @ np.linalg.inv(joint.child_offset)
    what = "" if joint.kind == "weld" else "welded at " + ", ".join(
        f"{c} = {welded[c]:.6g}" for c in joint.coordinates)
    return _ConvertedJoint((UrdfJoint(joint.name, "fixed", joint.parent, joint.child, X, comment=what),))


def _floating_joint(model: OsimModel, joint: OsimJoint) -> _ConvertedJoint:
    """A root CustomJoint with three rotations and three translations: one floating joint."""
    if not np.allclose(joint.child_offset, np.eye(4)):
        raise _error(model, f"jointset/{joint.name}", "floating root joint with a child offset frame is not supported")
    order = ", ".join(a.coordinate for a in joint.rotations + joint.translations)
    axes = ", ".join(str(tuple(a.axis)) for a in joint.rotations)
    comment = (f"free joint; OpenSim coordinates {order}: X = Trans(t1 e1 + t2 e2 + t3 e3) . R1(r1) R2(r2) R3(r3) "
               f"(rotations body-fixed about {axes})")
    return _ConvertedJoint((UrdfJoint(joint.name, "floating", joint.parent, joint.child, joint.parent_offset,
                                      comment=comment),),
                           note=f"{joint.name}: root CustomJoint with six coordinates -> floating joint "
                                f"(coordinates {order})")


def _fit_fixed_center(model: OsimModel, joint: OsimJoint, coordinate: str, values: dict[str, float],
                      constant: np.ndarray, fit_range: tuple[float, float]) -> FixedCenterFit:
    """The fixed-center revolute replacing ``joint``'s rotation about ``coordinate`` and the
    translations coupled to it, fitted over ``fit_range``."""
    def motion(qs):
        X = np.array([joint.mobilizer_transform(model.values(values | {coordinate: q})) for q in qs])
        return X[:, :3, :3], X[:, :3, 3] - constant

    k = next(i for i, a in enumerate(joint.rotations) if a.coordinate == coordinate)
    before = np.eye(3)
    for a in joint.rotations[:k]:
        before = before @ rotation_about(a.axis, a.value(values))
    q = np.linspace(*fit_range, FIT_SAMPLES)
    fit = fixed_center_fit(*motion(q), before @ unit(joint.rotations[k].axis))
    c, d = fit.center, fit.offset
    (Rp, tp), (Rm, tm) = motion(q + RATE_STEP), motion(q - RATE_STEP)
    rate = np.einsum("kij,j->ki", (Rp - Rm) / (2 * RATE_STEP), d) - (tp - tm) / (2 * RATE_STEP)
    Rf, tf = motion(np.linspace(*model.coordinates[coordinate].range, FIT_SAMPLES))
    error_full = c + np.einsum("kij,j->ki", Rf, d) - tf
    return FixedCenterFit(joint.name, coordinate, (float(fit_range[0]), float(fit_range[1])), c, d,
                          float(np.max(np.linalg.norm(fit.errors, axis=1))),
                          float(np.sqrt(np.mean(np.sum(fit.errors ** 2, axis=1)))),
                          float(np.max(np.linalg.norm(error_full, axis=1))),
                          float(np.max(np.linalg.norm(rate, axis=1))))


def _fit_note(fit: FixedCenterFit, joint: OsimJoint, coupled: tuple[TransformAxis, ...],
              full_range: tuple[float, float], coupled_joints: str) -> str:
    (lo, hi), c = fit.fit_range, fit.coordinate
    fitted = (f"a revolute about a fixed centre fitted over {c} in [{lo:.4f}, {hi:.4f}] rad: error of every "
              f"{joint.child} point {fit.error_max * 1e3:.2f} mm max, {fit.error_rms * 1e3:.2f} mm rms "
              f"({fit.error_max_full * 1e3:.2f} mm max over the whole range "
              f"[{full_range[0]:.4f}, {full_range[1]:.4f}]); its rate de/dq, "
              f"which bounds moment-arm errors, {fit.rate_error_max * 1e3:.2f} mm/rad max")
    what = f"{joint.name}: {', '.join(a.name for a in coupled)} are functions of {c}; "
    if coupled_joints == "exact":
        return (what + f"kept exact as piecewise polynomials of {c} (natmus:coupled_translation in the URDF); "
                f"URDF readers that ignore it see " + fitted)
    return what + "replaced by " + fitted


def _coupled_translation(joint: OsimJoint, coupled: tuple[TransformAxis, ...], fit: FixedCenterFit,
                         values: dict[str, float], coordinate_range: tuple[float, float]) -> CoupledTranslation:
    """The exact joint on the fitted revolute: with the constant rotations R_b before the coordinate's
    rotation (in the revolute's origin) and R_c after it (in the fixed offset after the revolute),
    OpenSim's ``Trans(t(q)) R_b R(q) R_c`` equals the URDF's ``Trans(c) R_b · Trans(p + t_J(q)) R(q)
    Trans(-y) · R_c Trans(d)`` with ``p = -R_bᵀ c`` and the translation axes ``R_bᵀ e_k`` (joint frame),
    ``y = R_c d`` (the revolute's child link frame)."""
    k = next(i for i, a in enumerate(joint.rotations) if a.coordinate == fit.coordinate)
    R_b, R_c = np.eye(3), np.eye(3)
    for a in joint.rotations[:k]:
        R_b = R_b @ rotation_about(a.axis, a.value(values))
    R_b = R_b @ rotation_about(joint.rotations[k].axis, joint.rotations[k].function.linear_coefficients[1])
    for a in joint.rotations[k + 1:]:
        R_c = R_c @ rotation_about(a.axis, a.value(values))
    return CoupledTranslation(-R_b.T @ fit.center, R_c @ fit.offset, np.array([R_b.T @ unit(a.axis) for a in coupled]),
                              tuple(piecewise_polynomial(a.function, *coordinate_range) for a in coupled))


def _custom_joint(model: OsimModel, joint: OsimJoint, axes: _FreeAxes, welded: dict[str, float],
                  ranges: dict[str, tuple[float, float]], fit_ranges: dict[str, tuple[float, float]],
                  coupled_joints: str) -> _ConvertedJoint:
    """Prismatic joints, then revolute joints (X_FM = Trans(p) · R), with constant offsets between them."""
    rotation_of, prismatic, coupled = axes.rotation_of, axes.prismatic, axes.coupled
    free = [c for c in joint.coordinates if c not in welded]
    if coupled and (len(rotation_of) != 1 or prismatic):
        raise _error(model, f"jointset/{joint.name}/{coupled[0].name}",
                     "translations depend on rotation coordinates in a joint with more than one coordinate",
                     fix="only one-rotation joints with coupled translations (a knee) can be approximated "
                         "by a fixed-centre revolute")
    at_zero = welded | {c: 0.0 for c in free}
    steps = [joint.parent_offset]
    for c, a in prismatic.items():
        steps += [transform(p=a.function.linear_coefficients[1] * unit(a.axis)),
                  _MovingAxis("prismatic", c, a.axis, ranges[c])]
    constant = sum((a.value(at_zero) * unit(a.axis) for a in joint.translations if a.coordinate not in free),
                   np.zeros(3))
    steps.append(transform(p=constant))
    fit, note, comment, after = None, None, "", np.eye(4)
    if coupled:
        (coordinate,) = rotation_of
        fit = _fit_fixed_center(model, joint, coordinate, welded, constant,
                                fit_ranges.get(coordinate, ranges[coordinate]))
        steps.append(transform(p=fit.center))
        after = transform(p=fit.offset)
        note = _fit_note(fit, joint, coupled, ranges[coordinate], coupled_joints)
        comment = (f"fixed-centre approximation of the coupled knee: centre c = {np.round(fit.center, 6).tolist()} m "
                   f"in {joint.parent}'s joint frame, max error {fit.error_max * 1e3:.2f} mm")
        if coupled_joints == "exact":
            comment = (f"revolute about a fixed centre c = {np.round(fit.center, 6).tolist()} m ({joint.parent}'s "
                       f"joint frame; max error {fit.error_max * 1e3:.2f} mm) for URDF readers; natmus reads the "
                       "exact coupled translation in natmus:coupled_translation")
    for a in joint.rotations:
        if a.coordinate in rotation_of:
            steps += [transform(rotation_about(a.axis, a.function.linear_coefficients[1])),
                      _MovingAxis("revolute", a.coordinate, a.axis, ranges[a.coordinate], comment)]
        else:
            steps.append(transform(rotation_about(a.axis, a.value(at_zero))))
    steps += [after, np.linalg.inv(joint.child_offset)]
    exact = bool(coupled) and coupled_joints == "exact"
    converted = _chain(joint.parent, joint.child, steps, f"{joint.name}_offset", fold=not exact)
    if exact:
        coupling = _coupled_translation(joint, coupled, fit, at_zero, ranges[coordinate])
        converted = replace(converted, joints=tuple(replace(j, coupling=coupling) if j.name == coordinate else j
                                                    for j in converted.joints))
    return replace(converted, fit=fit, note=note)


def convert_joint(model: OsimModel, joint: OsimJoint, is_root: bool, welded: dict[str, float],
                  fit_ranges: dict[str, tuple[float, float]], coupled_joints: str = "exact") -> _ConvertedJoint:
    """The URDF joints (and massless links) that represent ``joint`` (module docstring)."""
    free = [c for c in joint.coordinates if c not in welded]
    ranges = _coordinate_ranges(model, joint, free)
    if joint.kind == "weld" or not free:
        return _welded_joint(model, joint, welded)
    axes = _free_axes(model, joint, free)
    if is_root and len(axes.rotation_of) == 3 and len(axes.prismatic) == 3:
        return _floating_joint(model, joint)
    return _custom_joint(model, joint, axes, welded, ranges, fit_ranges, coupled_joints)


# --------------------------------------------------------------------------- muscles

def _moving_point(model: OsimModel, p: OsimPathPoint, item: str, values: dict[str, float],
                  welded: dict[str, float], limb_coordinates: set[str]) -> tuple[PathPoint, str]:
    """A MovingPathPoint: fixed if its coordinates are welded, else sampled over its coordinate's range."""
    coordinates = {c for c in p.moving_coordinates if c is not None and c not in welded}
    if not coordinates:
        return PathPoint(p.body, tuple(float(v) for v in p.local_position(values))), f"{p.name} (moving)"
    if len(coordinates) > 1:
        raise _error(model, item, f"moving point depends on several coordinates {sorted(coordinates)}",
                     fix="only one coordinate is supported")
    (c,) = coordinates
    if c not in limb_coordinates:
        raise _error(model, item, f"moves with coordinate '{c}', which the limb does not have")
    lo, hi = model.coordinates[c].range
    pieces = [piecewise_polynomial(f, lo, hi) if fc == c else None
              for f, fc in zip(p.location_functions, p.moving_coordinates, strict=True)]
    if all(pp is None or pp.c.shape[0] <= 4 for pp in pieces):
        # cubic pieces: tabulated with their slopes at every breakpoint, Hermite interpolation is exact
        q = np.unique(np.concatenate([[lo, hi]] + [pp.x for pp in pieces if pp is not None]))
        slopes = np.column_stack([np.zeros_like(q) if pp is None else pp.derivative()(q) for pp in pieces])
        label = f"{p.name} (moving), cubic pieces tabulated with their slopes at {len(q)} values of {c}"
    else:
        grids = [sample_function(f, lo, hi) for f, fc in zip(p.location_functions, p.moving_coordinates, strict=True)
                 if fc == c and not f.is_constant]
        q, slopes = np.unique(np.concatenate(grids)), None
        label = f"{p.name} (moving), sampled at {len(q)} values of {c} for linear interpolation"
    table = tuple(tuple(float(v) for v in p.local_position(values | {c: qq})) for qq in q)
    point = PathPoint(p.body, table[0], moving=(c, tuple(float(v) for v in q), table),
                      moving_slopes=None if slopes is None else tuple(tuple(float(v) for v in s) for s in slopes))
    return point, label


def _path_point(model: OsimModel, p: OsimPathPoint, item: str, values: dict[str, float],
                welded: dict[str, float], limb_coordinates: set[str]) -> tuple[PathPoint | None, str]:
    """The muscle-set point of ``p`` (None: a conditional point inactive at its welded coordinate) and its label."""
    if p.kind == "moving":
        return _moving_point(model, p, item, values, welded, limb_coordinates)
    if p.kind != "conditional":
        return PathPoint(p.body, p.location), p.name
    label = f"{p.name} (conditional)"
    if p.coordinate in welded:
        return (PathPoint(p.body, p.location) if p.is_active(values) else None), label
    if p.coordinate not in limb_coordinates:
        raise _error(model, item, f"condition on coordinate '{p.coordinate}', which the limb does not have")
    return PathPoint(p.body, p.location, active=(p.coordinate, *p.range)), label


@dataclass(frozen=True)
class ImportedMuscle:
    """An OpenSim muscle as a muscle-set entry, where it came from, and the import's notes on it."""

    definition: MuscleDefinition
    source: MuscleSource
    notes: tuple[str, ...]
    surfaces: tuple[WrapSurface, ...] = ()


MUSCLE_MODEL_CLASSES = {"thelen2003": THELEN2003_CLASS, "millard2012": MILLARD2012_CLASS}
"""The OpenSim class every muscle of a ``thelen2003`` or ``millard2012`` set must be."""


def muscle_model_of(model: OsimModel, muscles: list[str], requested: str | None) -> str:
    """The muscle set's model: ``requested``, else ``thelen2003`` (``millard2012``) when every imported muscle is
    a Thelen2003Muscle (Millard2012EquilibriumMuscle) and ``thesis`` otherwise; ``thelen2003`` or
    ``millard2012`` for a muscle of another class is an error."""
    kinds = {m: model.muscles[m].kind for m in muscles if m in model.muscles}
    if requested is None:
        found = set(kinds.values())
        return next((name for name, cls in MUSCLE_MODEL_CLASSES.items() if found == {cls}), "thesis")
    wanted = MUSCLE_MODEL_CLASSES.get(requested)
    others = [m for m, kind in kinds.items() if kind != wanted]
    if wanted is not None and others:
        own = next((name for name, cls in MUSCLE_MODEL_CLASSES.items() if cls == kinds[others[0]]), None)
        fix = ("import it with --muscle-model thesis (the thesis's curves, five parameters)" if own is None else
               f"import it with --muscle-model {own} (its own model), or thesis (the thesis's curves)")
        raise _error(model, f"forceset/{others[0]}", f"is a {kinds[others[0]]}, not a {wanted}", fix=fix)
    return requested


def muscle_parameters(model: OsimModel, m: OsimMuscle, muscle_model: str
                      ) -> tuple[MuscleParameters, Thelen2003Parameters | None, Millard2012Parameters | None]:
    """The muscle-set parameters of ``m``: the five of every muscle (Ldot0 = V_max·L0), and for a
    ``thelen2003`` (``millard2012``) set its Thelen2003 (Millard2012) parameters and its static-optimisation
    bounds as a_min, a_max."""
    item = f"forceset/{m.name}"
    thelen = m.thelen2003 if muscle_model == "thelen2003" else None
    millard = m.millard2012 if muscle_model == "millard2012" else None
    own = thelen if thelen is not None else millard
    bounds = dict(zip(("a_min", "a_max"), m.activation_bounds, strict=True)) if own is not None else {}
    try:
        if own is not None:
            own.validate(m.name)
        parameters = MuscleParameters(name=m.name, F0=m.max_isometric_force, L0=m.optimal_fiber_length,
                                      tendon_length=m.tendon_slack_length, pennation=m.pennation_angle_at_optimal,
                                      Ldot0=m.max_contraction_velocity * m.optimal_fiber_length, **bounds)
    except ParameterError as exc:
        raise _error(model, item, str(exc).split(": ", 1)[1], fix="correct the property in the model") from None
    return parameters, thelen, millard


def import_muscle(model: OsimModel, name: str, bodies: set[str], limb_coordinates: set[str],
                  welded: dict[str, float], drop_wrap: bool, muscle_model: str = "thesis") -> ImportedMuscle:
    """OpenSim muscle ``name`` with its points on ``bodies`` and conditions on ``limb_coordinates``, as a
    muscle of a ``muscle_model`` set (:func:`muscle_parameters`)."""
    if name in model.unreadable_muscles:
        raise model.unreadable_muscles[name]
    m = model.muscles.get(name)
    item = f"forceset/{name}"
    if m is None:
        shown = ", ".join(sorted(model.muscles)[:8]) + (", …" if len(model.muscles) > 8 else "")
        raise _error(model, item, "no such muscle in the model", fix=f"choose from {shown}")
    notes, changes = [], []
    if m.wraps and drop_wrap:
        objects = ", ".join(f"{w.wrap_object} ({model.wrap_objects[w.wrap_object].kind})" for w in m.wraps)
        changes.append(f"wrapping over {objects} dropped: straight segments between the path points")
        notes.append(f"{name}: wrap objects dropped ({objects})")
    values = model.values(welded)
    path, labels, kept = [], [], []
    for k, p in enumerate(m.points):
        point_item = f"{item}/{p.name}"
        if p.body not in bodies:
            raise _error(model, point_item, f"point is on body '{p.body}', which is not imported",
                         fix="add the body to --bodies or leave the muscle out")
        point, label = _path_point(model, p, point_item, values, welded, limb_coordinates)
        if point is None:
            notes.append(f"{name}: {p.name} dropped (inactive at welded {p.coordinate})")
            changes.append(f"{p.name} dropped (inactive at welded {p.coordinate})")
            continue
        path.append(point)
        labels.append(label)
        kept.append(k)
    wraps, surfaces = _wraps(model, m, item, bodies, kept, notes, changes) if not drop_wrap else ((), ())
    parameters, thelen, millard = muscle_parameters(model, m, muscle_model)
    own = thelen is not None or millard is not None
    defaulted = [p for p in m.omitted if own or p in MUSCLE_DEFAULTS]   # those the set uses
    if defaulted:
        changes.append("omitted in the model, OpenSim's defaults: " + ", ".join(defaulted))
    return ImportedMuscle(MuscleDefinition(parameters, tuple(path), thelen, wraps, millard),
                          MuscleSource(m.kind, tuple(labels), tuple(changes)), tuple(notes), surfaces)


WRAP_OBJECT_KINDS = {"WrapCylinder": "cylinder", "WrapSphere": "sphere", "WrapEllipsoid": "ellipsoid",
                     "WrapTorus": "torus"}
"""The OpenSim wrap objects imported, and the muscle set's surface kind of each."""


def _wraps(model: OsimModel, m, item: str, bodies: set[str], kept: list[int], notes: list[str],
           changes: list[str]) -> tuple[tuple[PathWrap, ...], tuple[WrapSurface, ...]]:
    """The muscle's PathWraps as wraps over surfaces, ranges renumbered on the ``kept`` points (module
    docstring); a wrap left out is said in ``notes`` and ``changes``."""
    wraps, surfaces = [], []
    for w in m.wraps:
        o = model.wrap_objects[w.wrap_object]
        if o.kind not in WRAP_OBJECT_KINDS:
            raise _error(model, f"{item}/{w.wrap_object}", f"{o.kind} is not supported (WrapCylinder, WrapSphere, "
                         "WrapEllipsoid and WrapTorus are)", fix="pass --drop-wrap to import the straight-line path, "
                                                                 "as OpenSim computes it with wrapping off")
        if o.body not in bodies:
            raise _error(model, f"{item}/{w.wrap_object}", f"wrap object is on body '{o.body}', which is not imported",
                         fix="add the body to --bodies, or pass --drop-wrap")
        if o.kind == "WrapTorus" and not 0 < o.inner_radius < o.outer_radius:
            raise _error(model, f"bodyset/{o.body}/{o.name}", f"inner_radius {o.inner_radius} and outer_radius "
                         f"{o.outer_radius} are not 0 < inner < outer (OpenSim refuses them too)",
                         fix="inner_radius is the tube's radius, outer_radius the radius of the tube's centre circle")
        if o.quadrant not in QUADRANT_SIDES:
            raise _error(model, f"bodyset/{o.body}/{o.name}", f"quadrant '{o.quadrant}' is not known",
                         fix="use one of " + ", ".join(QUADRANT_SIDES))
        start = 0 if w.range[0] < 1 else w.range[0] - 1
        end = len(m.points) - 1 if w.range[1] < 1 else w.range[1] - 1
        inside = [j for j, k in enumerate(kept) if start <= k <= end]
        if not o.active or len(inside) < 2:
            why = "inactive in the model" if not o.active else "fewer than two of its range's points are imported"
            notes.append(f"{m.name}: wrap over {o.name} left out ({why})")
            changes.append(f"wrap over {o.name} left out ({why})")
            continue
        whole = inside[0] == 0 and inside[-1] == len(kept) - 1
        wraps.append(PathWrap(o.name, None if whole else (inside[0] + 1, inside[-1] + 1)))
        ellipsoid, torus = o.kind == "WrapEllipsoid", o.kind == "WrapTorus"
        surfaces.append(WrapSurface(o.name, WRAP_OBJECT_KINDS[o.kind], o.body, o.translation, o.xyz_body_rotation,
                                    math.nan if ellipsoid or torus else o.radius,
                                    o.length if o.kind == "WrapCylinder" else math.inf, o.quadrant,
                                    o.dimensions if ellipsoid else None,
                                    o.inner_radius if torus else math.nan, o.outer_radius if torus else math.nan))
    return tuple(wraps), tuple(surfaces)


# --------------------------------------------------------------------------- the limb

def _check_bodies(model: OsimModel, bodies: list[str]) -> None:
    for b in bodies:
        if b not in model.bodies or b == OSIM_GROUND:
            raise _error(model, "--bodies", f"no body '{b}' in the model",
                         fix=f"choose from {sorted(set(model.bodies) - {OSIM_GROUND})}")
    if len(set(bodies)) != len(bodies):
        raise _error(model, "--bodies", "a body is named twice")
    for b in bodies[1:]:
        if model.joints[b].parent not in bodies:
            raise _error(model, "--bodies", f"parent '{model.joints[b].parent}' of body '{b}' is not imported",
                         fix="list connected bodies, root first; add the parent")


def _welded_values(model: OsimModel, limb_coordinates: set[str], weld: list[str],
                   motion: dict[str, np.ndarray]) -> tuple[dict[str, float], list[str]]:
    """The values of the locked and ``weld`` coordinates (the motion's mean, else the default) and notes."""
    for c in weld:
        if c not in model.coordinates:
            raise _error(model, "--weld", f"no coordinate '{c}' in the model")
        if c not in limb_coordinates:
            raise _error(model, "--weld", f"coordinate '{c}' is not in the imported joints")
    welded, notes = {}, []
    for c in sorted(limb_coordinates):
        coordinate = model.coordinates[c]
        if not (coordinate.locked or c in weld):
            continue
        if c in motion:
            values = np.asarray(motion[c], dtype=float)
            welded[c] = float(np.mean(values))
            source = f"the motion's mean; spread {float(np.ptp(values)):.2g}"
        else:
            welded[c] = coordinate.default_value
            source = "its default value"
        why = "locked in the model" if coordinate.locked else "welded on request"
        notes.append(f"{c}: {why}; fixed at {welded[c]:.8g} ({source})")
    return welded, notes


def import_limb(model: OsimModel, bodies: list[str], muscles: list[str], *, name: str = "limb",
                weld: list[str] = (), motion: dict[str, np.ndarray] | None = None,
                drop_wrap: bool = False, coupled_joints: str = "exact", muscle_model: str | None = None) -> Limb:
    """Convert ``bodies`` (root first) and ``muscles`` of ``model`` (see the module docstring).

    ``motion``: coordinate name → values over a trial (rad / m): fit ranges of coupled
    joints and the values of welded coordinates. ``weld``: coordinates to weld.
    ``coupled_joints``: one of :data:`COUPLED_JOINTS`. ``muscle_model``: the muscle set's model
    (:func:`muscle_model_of`; None: ``thelen2003`` for Thelen2003Muscles).
    """
    if coupled_joints not in COUPLED_JOINTS:
        raise _error(model, "--coupled", f"'{coupled_joints}' is not a way to write coupled joints",
                     fix="use " + " or ".join(COUPLED_JOINTS))
    _check_bodies(model, bodies)
    motion = motion or {}
    base = model.joints[bodies[0]].parent
    limb_coordinates = {c for b in bodies for c in model.joints[b].coordinates}
    welded, notes = _welded_values(model, limb_coordinates, list(weld), motion)
    fit_ranges = {c: (float(np.min(v)), float(np.max(v))) for c, v in motion.items() if len(v)}
    links = [UrdfLink(base, comment="fixed base" + (" (OpenSim ground)" if base == OSIM_GROUND else ""))]
    joints, fits = [], []
    for b in bodies:
        body = model.bodies[b]
        links.append(UrdfLink(b, body.mass, body.mass_center, body.inertia_matrix, comment=f"OpenSim body {b}"))
        converted = convert_joint(model, model.joints[b], b == bodies[0], welded, fit_ranges, coupled_joints)
        joints += converted.joints
        links += converted.links
        fits += [converted.fit] if converted.fit else []
        notes += [converted.note] if converted.note else []
    free = limb_coordinates - set(welded)
    for constraint in model.constraints:
        if set(constraint.coordinates) & free:
            raise _error(model, f"constraintset/{constraint.name}",
                         f"{constraint.kind} couples coordinates {list(constraint.coordinates)}, "
                         "which a URDF cannot represent")
    imported = []
    muscle_model = muscle_model_of(model, muscles, muscle_model)
    with progress.progress(len(muscles), "importing muscles", unit="muscle") as bar:
        for m in muscles:
            imported.append(import_muscle(model, m, set(bodies) | {base}, free, welded, drop_wrap, muscle_model))
            notes += imported[-1].notes
            bar.update(1)
    surfaces = tuple({s.name: s for i in imported for s in i.surfaces}.values())
    muscle_set = MuscleSet(tuple(i.definition for i in imported), str(model.file), muscle_model, surfaces)
    return Limb(name, model, tuple(links), tuple(joints), muscle_set, {i.definition.name: i.source for i in imported},
                welded, tuple(fits), tuple(notes))
