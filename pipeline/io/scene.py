"""The ``scene.json`` of a results folder: the 3D tracks a study writes and the viewer reads.

A bodies-based study writes it with :func:`write_scene`::

    write_scene(folder, time,
                bodies=[BodyTrack("arm", Capsule(a, b, radius), transforms)],   # (n,4,4)
                muscles=[MuscleTrack("BRA", points)],  # list of n (k,3) arrays, k may vary
                arrows=[ArrowTrack("grf", origin, vector, scale=1e-3)],         # (n,3) each
                up="z")

All positions are in the ground frame [m], ``time`` [s] has one entry per
frame. ``transforms[i]`` maps body-local points to ground at frame ``i``;
shapes are given in body-local coordinates:
:class:`Capsule` / :class:`Cylinder` between two local points ``a``, ``b``
with a ``radius``; :class:`Box` (``size``, centred at ``center``);
:class:`Sphere`; :class:`Ellipsoid` (``semi_axes`` along its own x, y, z, placed by a
local ``origin`` 4x4); :class:`Torus` (its tube's ``inner_radius`` round the circle of ``outer_radius`` about
its own z in its plane z = 0, placed by ``origin``); :class:`Mesh` (a file path, absolute or relative to the
results folder, any format trimesh reads; ``scale``, local ``origin`` 4x4).
:func:`write_scene` copies each mesh file given by an absolute path into the
folder's ``meshes/`` and stores the relative path: a results folder holds
every file its scene needs and can be moved or shared whole.
A body may have a list of shapes. A muscle is a polyline through its path
points (origin, via points, insertion) in ground coordinates; the number
of points may change between frames when a conditional point switches.
An arrow is drawn from ``origin`` along ``vector * scale`` (``scale`` in m
per unit of ``vector``, e.g. m/N for a force). ``up`` is the vertical axis
of the data ("z" for URDF limbs, "y" for OpenSim models).

The JSON (``"format": "natmus.scene"``, ``"version": 1``) is kept compact:
lengths rounded to 1e-5 m, a pose as position + unit quaternion
``[x, y, z, w]`` (w ≥ 0), arrays flattened per track::

    {"format": "natmus.scene", "version": 1, "title": "", "up": "z",
     "time": [n],
     "bodies":  [{"name": ..., "shapes": [{"type": "capsule", "a": [3], "b": [3],
                  "radius": r, "color": "#rrggbb", "opacity": 1.0}, ...],
                  "position": [3n], "quaternion": [4n]}],
     "muscles": [{"name": ..., "points": [[3k_0], [3k_1], ...]}],
     "arrows":  [{"name": ..., "origin": [3n], "vector": [3n], "scale": s,
                  "unit": "N", "radius": r, "color": "#rrggbb"}]}

with the other shapes ``{"type": "cylinder", "a", "b", "radius"}``, ``{"type": "box",
"size": [3], "center": [3]}``, ``{"type": "sphere", "radius", "center": [3]}`` and
``{"type": "ellipsoid", "semi_axes": [3], "position": [3], "quaternion": [4]}`` (its centre and
axes in the body frame), ``{"type": "torus", "inner_radius", "outer_radius", "position": [3], "quaternion": [4]}``
and ``{"type": "mesh", "path", "scale": [3], "position": [3], "quaternion": [4]}``
(each with ``color`` and ``opacity``).

Muscle names match the ``<muscle>`` prefixes of the folder's ``muscles.csv``
columns, so that the viewer can colour each muscle by its activation or
residual capacity. Reading (:func:`read_scene`) applies the writer's checks;
every problem is an :class:`~pipeline.errors.InputError` naming the file and
the track. This module needs numpy, scipy and matplotlib's colour names only:
a study writes its scene without loading the viewer (meshcat, trimesh).
"""

from __future__ import annotations

import json
import re
import shutil
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.multibody.rotations import matrices_from_quaternions, quaternions_from_matrices

SCENE_FILE = "scene.json"
MESH_FOLDER = "meshes"
"""The folder, inside a results folder, of the mesh files its scene uses (copies)."""
SCENE_FORMAT = "natmus.scene"
SCENE_VERSION = 1
BONE_COLOR = "#e3d9c6"
ARROW_COLOR = "#2ca02c"
LENGTH_DECIMALS = 5            # lengths in scene.json are rounded to 1e-5 m
_QUAT_DECIMALS = 6
TIME_DECIMALS = 6              # times in scene.json are rounded to 1e-6 s
_REWRITE = "rewrite it with pipeline.io.scene.write_scene"


# --------------------------------------------------------------------------- shapes

@dataclass(frozen=True)
class _Shape:
    """What every shape has: ``color`` ('#rrggbb', (r, g, b) in 0..1 or a matplotlib colour
    name; default bone) and ``opacity`` (0 transparent .. 1 opaque, default 1)."""
    color: str = field(default=BONE_COLOR, kw_only=True)
    opacity: float = field(default=1.0, kw_only=True)


@dataclass(frozen=True)
class _Segment(_Shape):
    a: Sequence[float]
    b: Sequence[float]
    radius: float


@dataclass(frozen=True)
class Capsule(_Segment):
    """A cylinder of ``radius`` [m] between local points ``a`` and ``b`` [m], round ends."""
    kind = "capsule"


@dataclass(frozen=True)
class Cylinder(_Segment):
    """A flat-ended cylinder of ``radius`` [m] between local points ``a`` and ``b`` [m]."""
    kind = "cylinder"


@dataclass(frozen=True)
class Box(_Shape):
    """An axis-aligned (in the body frame) box of edge lengths ``size`` [m] about ``center`` [m]."""
    size: Sequence[float]
    center: Sequence[float] = (0.0, 0.0, 0.0)
    kind = "box"


@dataclass(frozen=True)
class Sphere(_Shape):
    """A sphere of ``radius`` [m] about ``center`` [m]."""
    radius: float
    center: Sequence[float] = (0.0, 0.0, 0.0)
    kind = "sphere"


@dataclass(frozen=True)
class Ellipsoid(_Shape):
    """An ellipsoid of semi-axes ``semi_axes`` [m] along its own x, y, z axes, its centre and axes placed by
    ``origin`` (4x4 body-local pose; None: identity)."""
    semi_axes: Sequence[float]
    origin: np.ndarray | None = None
    kind = "ellipsoid"


@dataclass(frozen=True)
class Mesh(_Shape):
    """A mesh file (STL, OBJ, DAE, …); vertices scaled by ``scale`` then placed by ``origin``
    (4x4 body-local pose of the mesh frame; None: identity)."""
    path: str
    scale: Sequence[float] = (1.0, 1.0, 1.0)
    origin: np.ndarray | None = None
    kind = "mesh"


@dataclass(frozen=True)
class Torus(_Shape):
    """A torus: a tube of ``inner_radius`` [m] round the circle of ``outer_radius`` [m] about its own z axis in its
    plane z = 0, its centre and axes placed by ``origin`` (4x4 body-local pose; None: identity)."""
    inner_radius: float
    outer_radius: float
    origin: np.ndarray | None = None
    kind = "torus"


Shape = Capsule | Cylinder | Box | Sphere | Ellipsoid | Torus | Mesh
_SHAPES = {cls.kind: cls for cls in (Capsule, Cylinder, Box, Sphere, Ellipsoid, Torus, Mesh)}


def _vec3(x, what: str) -> tuple[float, float, float]:
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"expected 3 finite numbers, got {np.asarray(x).tolist()}", item=what,
                         fix="give a point or size as [x, y, z] in metres")
    return tuple(float(v) for v in a)


_HEX_COLOR = re.compile("#[0-9a-fA-F]{6}")


def _hex_color(c) -> str:
    """'#rrggbb' of a colour given as '#rrggbb', (r, g, b) in 0..1 or a matplotlib name."""
    if isinstance(c, str) and _HEX_COLOR.fullmatch(c):
        return c.lower()        # as to_hex gives it, without importing matplotlib for the default colours
    # matplotlib costs 0.1–0.3 s of start-up (python -X importtime): imported for other forms only
    from matplotlib.colors import to_hex

    try:
        return to_hex(c)
    except (ValueError, TypeError):
        raise InputError(f"colour {c!r} not understood", item="color",
                         fix="give '#rrggbb' or (r, g, b) in 0..1") from None


def _rounded(x, decimals: int) -> list:
    return np.round(np.asarray(x, dtype=float), decimals).tolist()


def _transforms(position: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
    """4x4 transforms (n,4,4) of positions (n,3) and unit quaternions ``[x, y, z, w]`` (n,4)."""
    position = position.reshape(-1, 3)
    T = np.tile(np.eye(4), (len(position), 1, 1))
    T[:, :3, :3] = matrices_from_quaternions(quaternion)
    T[:, :3, 3] = position
    return T


def _origin(shape: Ellipsoid | Torus | Mesh, item: str) -> np.ndarray:
    """The 4x4 body-local pose of a shape placed by ``origin`` (identity for None), checked."""
    origin = np.eye(4) if shape.origin is None else np.asarray(shape.origin, float)
    if origin.shape != (4, 4) or not np.all(np.isfinite(origin)):
        raise InputError("origin must be a finite 4x4 transform", item=item + ".origin",
                         fix="give a homogeneous 4x4 matrix or None")
    return origin


def _shape_json(shape: Shape, name: str) -> dict:
    item = f"bodies[{name}].shape"
    d = {"type": shape.kind}
    if shape.kind in ("capsule", "cylinder"):
        a, b = _vec3(shape.a, item + ".a"), _vec3(shape.b, item + ".b")
        if not shape.radius > 0 or np.allclose(a, b):
            raise InputError("needs radius > 0 and two distinct end points", item=item,
                             fix="give a, b and a positive radius")
        d.update(a=_rounded(a, LENGTH_DECIMALS), b=_rounded(b, LENGTH_DECIMALS),
                 radius=round(float(shape.radius), LENGTH_DECIMALS))
    elif shape.kind == "box":
        d.update(size=_rounded(_vec3(shape.size, item + ".size"), LENGTH_DECIMALS),
                 center=_rounded(_vec3(shape.center, item + ".center"), LENGTH_DECIMALS))
    elif shape.kind == "sphere":
        if not shape.radius > 0:
            raise InputError("radius must be > 0", item=item, fix="give a positive radius")
        d.update(radius=round(float(shape.radius), LENGTH_DECIMALS),
                 center=_rounded(_vec3(shape.center, item + ".center"), LENGTH_DECIMALS))
    elif shape.kind == "ellipsoid":
        semi_axes = _vec3(shape.semi_axes, item + ".semi_axes")
        if not all(v > 0 for v in semi_axes):
            raise InputError("semi-axes must be > 0", item=item, fix="give three positive semi-axes [m]")
        origin = _origin(shape, item)
        d.update(semi_axes=_rounded(semi_axes, LENGTH_DECIMALS), position=_rounded(origin[:3, 3], LENGTH_DECIMALS),
                 quaternion=_rounded(quaternions_from_matrices(origin[:3, :3])[0], _QUAT_DECIMALS))
    elif shape.kind == "torus":
        if not 0 < shape.inner_radius < shape.outer_radius:
            raise InputError("needs 0 < inner_radius < outer_radius", item=item,
                             fix="give the tube's radius and the larger radius of its centre circle [m]")
        origin = _origin(shape, item)
        d.update(inner_radius=round(float(shape.inner_radius), LENGTH_DECIMALS),
                 outer_radius=round(float(shape.outer_radius), LENGTH_DECIMALS),
                 position=_rounded(origin[:3, 3], LENGTH_DECIMALS),
                 quaternion=_rounded(quaternions_from_matrices(origin[:3, :3])[0], _QUAT_DECIMALS))
    else:
        origin = _origin(shape, item)
        d.update(path=str(shape.path), scale=list(_vec3(shape.scale, item + ".scale")),
                 position=origin[:3, 3].tolist(), quaternion=quaternions_from_matrices(origin[:3, :3])[0].tolist())
    d.update(color=_hex_color(shape.color), opacity=float(shape.opacity))
    return d


def shape_from_json(d: dict) -> Shape:
    """The shape of one ``"shapes"`` entry of ``scene.json``."""
    kind = d.get("type")
    common = dict(color=d.get("color", BONE_COLOR), opacity=d.get("opacity", 1.0))
    if kind in ("capsule", "cylinder"):
        return _SHAPES[kind](tuple(d["a"]), tuple(d["b"]), d["radius"], **common)
    if kind == "box":
        return Box(tuple(d["size"]), tuple(d.get("center", (0, 0, 0))), **common)
    if kind == "sphere":
        return Sphere(d["radius"], tuple(d.get("center", (0, 0, 0))), **common)
    if kind in ("ellipsoid", "torus", "mesh"):
        origin = _transforms(np.asarray(d.get("position", [0, 0, 0]), float),
                             np.asarray(d.get("quaternion", [0, 0, 0, 1]), float))[0]
        if kind == "ellipsoid":
            return Ellipsoid(tuple(d["semi_axes"]), origin, **common)
        if kind == "torus":
            return Torus(d["inner_radius"], d["outer_radius"], origin, **common)
        return Mesh(d["path"], tuple(d.get("scale", (1, 1, 1))), origin, **common)
    raise InputError(f"unknown shape type {kind!r}", item="shape",
                     fix=f"use one of {sorted(_SHAPES)}")


# --------------------------------------------------------------------------- tracks

@dataclass(frozen=True)
class BodyTrack:
    """A rigid body: its shapes (body-local; one or a list) and its pose per frame,
    ``transforms`` (n,4,4) body → ground [m]."""
    name: str
    shape: Shape | Sequence[Shape]
    transforms: np.ndarray

    @property
    def shapes(self) -> list[Shape]:
        return list(self.shape) if isinstance(self.shape, (list, tuple)) else [self.shape]


@dataclass(frozen=True)
class MuscleTrack:
    """A muscle path per frame: ``points[i]`` (k_i,3) ground coordinates [m], origin first."""
    name: str
    points: Sequence[np.ndarray]


@dataclass(frozen=True)
class ArrowTrack:
    """A vector per frame drawn from ``origin`` (n,3) [m] as ``vector * scale`` [m].

    ``scale``: metres drawn per unit of ``vector`` (default 1e-3, i.e. 1 mm/N); ``unit``: the
    vector's unit, shown by the viewer (default "N"); ``radius``: drawn shaft radius [m]
    (default 4 mm); ``color``: as for shapes (default green).
    """
    name: str
    origin: np.ndarray
    vector: np.ndarray
    scale: float = 1e-3
    unit: str = "N"
    radius: float = 0.004
    color: str = ARROW_COLOR


@dataclass(frozen=True)
class Scene:
    """What ``scene.json`` holds, as arrays: ``time`` (n,) [s], the tracks, a title and the
    data's vertical axis ``up`` ("y" or "z")."""
    time: np.ndarray
    bodies: list[BodyTrack] = field(default_factory=list)
    muscles: list[MuscleTrack] = field(default_factory=list)
    arrows: list[ArrowTrack] = field(default_factory=list)
    title: str = ""
    up: str = "z"

    @property
    def n_frames(self) -> int:
        return len(self.time)


def scene_json(scene: Scene) -> dict:
    """The ``scene.json`` document (a dict) of ``scene``; checks shapes, names and sizes."""
    t = np.asarray(scene.time, dtype=float).reshape(-1)
    n = len(t)
    if n == 0 or not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise InputError("time must be a non-empty, finite, non-decreasing array", item="time",
                         fix="pass one time [s] per frame")
    if scene.up not in ("y", "z"):
        raise InputError(f"up axis {scene.up!r} not supported", item="up", fix="use 'y' or 'z'")
    doc = {"format": SCENE_FORMAT, "version": SCENE_VERSION, "title": scene.title, "up": scene.up,
           "time": _rounded(t, TIME_DECIMALS), "bodies": [], "muscles": [], "arrows": []}
    names = set()

    def check_name(kind, name):
        if not isinstance(name, str) or not name or "/" in name or (kind, name) in names:
            raise InputError(f"{kind} name {name!r} is empty, repeated or contains '/'",
                             item=f"{kind}[{name}]", fix="give each track a unique name")
        names.add((kind, name))

    for body in scene.bodies:
        check_name("bodies", body.name)
        T = np.asarray(body.transforms, dtype=float)
        if T.shape != (n, 4, 4) or not np.all(np.isfinite(T)):
            raise InputError(f"transforms have shape {T.shape}, expected ({n}, 4, 4) finite",
                             item=f"bodies[{body.name}].transforms", fix="one 4x4 pose per frame")
        doc["bodies"].append({"name": body.name,
                              "shapes": [_shape_json(s, body.name) for s in body.shapes],
                              "position": _rounded(T[:, :3, 3].reshape(-1), LENGTH_DECIMALS),
                              "quaternion": _rounded(quaternions_from_matrices(T[:, :3, :3]).reshape(-1),
                                                     _QUAT_DECIMALS)})
    for muscle in scene.muscles:
        check_name("muscles", muscle.name)
        if len(muscle.points) != n:
            raise InputError(f"{len(muscle.points)} frames of points, expected {n}",
                             item=f"muscles[{muscle.name}].points", fix="one (k,3) array per frame")
        stacked = muscle.points if isinstance(muscle.points, np.ndarray) else None
        if stacked is not None and stacked.ndim == 3 and stacked.shape[1] >= 2 and stacked.shape[2] == 3 \
                and np.all(np.isfinite(stacked)):   # the same points at every frame: rounded at once
            frames = _rounded(stacked.reshape(len(stacked), -1), LENGTH_DECIMALS)
        else:
            frames = []
            for i, p in enumerate(muscle.points):
                p = np.asarray(p, dtype=float)
                if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2 or not np.all(np.isfinite(p)):
                    raise InputError(f"frame {i}: points have shape {p.shape}, expected (k>=2, 3)",
                                     item=f"muscles[{muscle.name}].points", fix="origin ... insertion")
                frames.append(_rounded(p.reshape(-1), LENGTH_DECIMALS))
        doc["muscles"].append({"name": muscle.name, "points": frames})
    for arrow in scene.arrows:
        check_name("arrows", arrow.name)
        o, v = np.asarray(arrow.origin, float), np.asarray(arrow.vector, float)
        if o.shape != (n, 3) or v.shape != (n, 3):
            raise InputError(f"origin {o.shape} / vector {v.shape}, expected ({n}, 3) each",
                             item=f"arrows[{arrow.name}]", fix="one origin and vector per frame")
        doc["arrows"].append({"name": arrow.name,
                              "origin": _rounded(np.nan_to_num(o).reshape(-1), LENGTH_DECIMALS),
                              "vector": _rounded(np.nan_to_num(v).reshape(-1), 4),
                              "scale": float(arrow.scale), "unit": arrow.unit,
                              "radius": float(arrow.radius), "color": _hex_color(arrow.color)})
    return doc


def read_mesh_file(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (v,3) in the file's units and triangles (f,3) (vertex indices) of a mesh file (STL,
    OBJ, DAE, … as trimesh reads them); a missing, unreadable or empty file is an :class:`InputError`
    naming it."""
    # imported here: trimesh takes 0.6-1.1 s to import (python -X importtime) and only mesh
    # shapes need it; no robot in the repository has one, so run, view and export-html skip it
    import trimesh

    path = Path(path)
    if not path.exists():
        raise InputError("mesh file not found", file=path, fix="put the mesh there, or correct the path to it")
    if not path.is_file():
        raise InputError("is a folder, not a mesh file", file=path, fix="name the mesh file inside it")
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as exc:                         # trimesh raises many kinds
        raise InputError(f"cannot read the mesh ({type(exc).__name__}: {exc})", file=path,
                         fix="give an STL, OBJ or DAE file") from None
    if len(mesh.faces) == 0:
        raise InputError("no triangles read from the mesh file", file=path,
                         fix="give an STL, OBJ or DAE file that trimesh reads") from None
    return np.asarray(mesh.vertices, float), np.asarray(mesh.faces, dtype=np.int64)


def _mesh_copies(bodies: list[BodyTrack]) -> tuple[list[BodyTrack], dict[Path, str]]:
    """``bodies`` with each mesh given by an absolute path named by the path of its copy in a results
    folder (``meshes/<file name>``, numbered when another file has the name), and the copies to
    make: source → relative path."""
    copies: dict[Path, str] = {}
    out = []
    for body in bodies:
        shapes = []
        for shape in body.shapes:
            if shape.kind == "mesh" and Path(shape.path).is_absolute():
                source = Path(shape.path).resolve()
                if not source.is_file():
                    raise InputError("mesh file not found", file=source, item=f"bodies[{body.name}].shape",
                                     fix="give the path of an existing mesh file")
                name, k = source.name, 1
                while source not in copies and f"{MESH_FOLDER}/{name}" in copies.values():
                    k += 1
                    name = f"{source.stem}-{k}{source.suffix}"
                copies.setdefault(source, f"{MESH_FOLDER}/{name}")
                shape = replace(shape, path=copies[source])
            shapes.append(shape)
        out.append(BodyTrack(body.name, shapes, body.transforms))
    return out, copies


def write_scene(folder: str | Path, time, bodies=(), muscles=(), arrows=(), title: str = "",
                up: str = "z") -> Path:
    """Write ``folder/scene.json`` of these tracks (see the module docstring), the mesh files it uses
    copied into ``folder/meshes/``; return its path."""
    path = Path(folder) / SCENE_FILE
    bodies, copies = _mesh_copies(list(bodies))
    doc = scene_json(Scene(time, bodies, list(muscles), list(arrows), title, up))
    for source, relative in copies.items():
        (path.parent / relative).parent.mkdir(exist_ok=True)
        shutil.copyfile(source, path.parent / relative)
    path.write_text(json.dumps(doc, separators=(",", ":")) + "\n")
    return path


def scene_from_json(doc: dict, file: str | Path | None = None) -> Scene:
    """The :class:`Scene` of a ``scene.json`` document, checked as :func:`scene_json` checks."""
    if not isinstance(doc, dict) or doc.get("format") != SCENE_FORMAT:
        raise InputError("not a natmus scene", file=file, item="format", fix=_REWRITE)
    if doc.get("version", 0) > SCENE_VERSION:
        raise InputError(f"scene version {doc['version']} is newer than this reader "
                         f"({SCENE_VERSION})", file=file, item="version", fix="update natmus")
    try:
        t = np.asarray(doc["time"], dtype=float)
        n = len(t)
        bodies = [BodyTrack(b["name"], [shape_from_json(s) for s in b["shapes"]],
                            _transforms(np.asarray(b["position"], float), np.asarray(b["quaternion"], float)))
                  for b in doc.get("bodies", [])]
        muscles = [MuscleTrack(m["name"], [np.asarray(p, float).reshape(-1, 3) for p in m["points"]])
                   for m in doc.get("muscles", [])]
        arrows = [ArrowTrack(a["name"], np.asarray(a["origin"], float).reshape(n, 3),
                             np.asarray(a["vector"], float).reshape(n, 3), a.get("scale", 1e-3),
                             a.get("unit", "N"), a.get("radius", 0.004), a.get("color", ARROW_COLOR))
                  for a in doc.get("arrows", [])]
    except InputError as exc:
        raise exc.in_file(file) from None
    except (KeyError, ValueError, TypeError) as exc:
        raise InputError(f"malformed scene ({type(exc).__name__}: {exc})", file=file, fix=_REWRITE) from None
    if any(len(b.transforms) != n for b in bodies) or any(len(m.points) != n for m in muscles):
        raise InputError("tracks and time differ in frame count", file=file, fix=_REWRITE)
    scene = Scene(t, bodies, muscles, arrows, doc.get("title", ""), doc.get("up", "z"))
    try:
        scene_json(scene)      # the writer's checks: shapes, finite poses, point counts, up
    except InputError as exc:
        raise exc.in_file(file) from None
    except (ValueError, TypeError) as exc:
        raise InputError(f"malformed scene ({type(exc).__name__}: {exc})", file=file, fix=_REWRITE) from None
    return scene


def read_scene(path: str | Path) -> Scene:
    """Read ``scene.json`` (a file, or a results folder containing one)."""
    path = Path(path)
    if path.is_dir():
        path = path / SCENE_FILE
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError("no scene.json", file=path,
                         fix="this folder has no 3D tracks; use export-html for its tables") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"invalid JSON at line {exc.lineno}, column {exc.colno}", file=path,
                         fix=_REWRITE) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot be read as text ({type(exc).__name__})", file=path) from None
    return scene_from_json(doc, file=path)
