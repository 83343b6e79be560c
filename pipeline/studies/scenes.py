"""The 3D scene a study writes (``scene.json``, :func:`pipeline.io.scene.write_scene`): the
model's bodies, the muscle paths and the load arrows over the frames; the muscle set's wrapping
surfaces, translucent in their links, and each wrapped path drawn along its arcs on them.

The URDF's mesh files are read once before anything is solved (:func:`check_meshes`) and copied
into the results folder with the scene (``meshes/``, paths relative to the folder): a results
folder plays back wherever it is moved, without the URDF's folder."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.scene import (
    ArrowTrack,
    BodyTrack,
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    Mesh,
    MuscleTrack,
    Sphere,
    Torus,
    read_mesh_file,
    write_scene,
)
from pipeline.multibody.loads import Loads
from pipeline.multibody.natural_coordinates import Model
from pipeline.multibody.rotations import body_fixed_rotation
from pipeline.musculoskeletal.muscle_set import MuscleSet
from pipeline.musculoskeletal.paths import bind_surface
from pipeline.musculoskeletal.wrapping import ARC_SAMPLES

SURFACE_COLOR = "#4a90d9"
"""The colour wrapping surfaces are drawn in (blue, apart from the bone colour)."""
SURFACE_OPACITY = 0.35
"""Wrapping surfaces are drawn translucent: the path behind them stays visible."""


def check_meshes(model: Model) -> None:
    """Read every mesh file of the URDF's ``<visual>``s: a missing, unreadable or empty one is an
    :class:`InputError` naming the URDF, the link and the file (so that ``run`` refuses it before
    solving, not ``export-html`` after)."""
    for name, link in model.spec.links.items():
        for v in link.visuals:
            if v.geometry == "mesh":
                try:
                    read_mesh_file(v.mesh)
                except InputError as exc:
                    raise InputError(f"{exc.problem}: {v.mesh}", file=model.file, item=f"link '{name}' <mesh>",
                                     fix=exc.fix) from None


def visual_shapes(model) -> dict[str, list]:
    """The URDF ``<visual>`` geometry of each link (:class:`pipeline.multibody.urdf.Visual`, read
    with the model) as playback shapes in the link frame.

    Meshes and spheres are placed exactly by their ``<origin>``, cylinders by their axis (the
    origin's z); a box keeps its centre and size, axis-aligned in the link frame (a rotated box is
    drawn unrotated).
    """
    out: dict[str, list] = {}
    for name, link in model.spec.links.items():
        for v in link.visuals:
            T = v.origin
            if v.geometry == "mesh":
                shape = Mesh(str(v.mesh), v.scale, T)
            elif v.geometry == "sphere":
                shape = Sphere(v.size[0], tuple(T[:3, 3]))
            elif v.geometry == "cylinder":
                half = 0.5 * v.size[1] * T[:3, 2]
                shape = Cylinder(tuple(T[:3, 3] - half), tuple(T[:3, 3] + half), v.size[0])
            else:
                shape = Box(v.size, tuple(T[:3, 3]))
            out.setdefault(name, []).append(shape)
    return out


def model_scene(model, q: np.ndarray, path_points=None, muscle_names=(), arrows=(), tips=()):
    """3D tracks of a model over frames, for :func:`pipeline.io.scene.write_scene`.

    Bones: the URDF's ``<visual>`` geometry where a link has some (:func:`visual_shapes`);
    otherwise a capsule in each link from its frame origin to each child joint and to each
    ``tips`` point ``(link, xyz)`` (e.g. where a load acts), and a sphere at each centre of
    mass of a body none of whose links has visuals; muscles: the present path points per frame.
    A massless link in a body drawn with visuals (an OpenSim joint's frame link) is not drawn.
    """
    q = np.atleast_2d(q)
    visuals = visual_shapes(model)
    shapes: dict[str, list] = {link: list(v) for link, v in visuals.items()}
    drawn = {model.link_body(link) for link in visuals}           # bodies with bones
    ends = [(j.parent, np.asarray(j.origin)[:3, 3]) for j in model.joints]
    ends += [(link, np.asarray(xyz, float)) for link, xyz in tips]
    for link, d in ends:
        frame_link = model.spec.links[link].mass == 0 and model.link_body(link) in drawn
        if link not in visuals and not frame_link and np.linalg.norm(d) > 1e-6:
            shapes.setdefault(link, []).append(Capsule((0.0, 0.0, 0.0), tuple(d), 0.012))
    for body in model.bodies:
        if body.mass > 0 and body.index not in drawn:
            com = np.asarray(body.com)
            shapes.setdefault(body.link, []).append(Sphere(0.02, tuple(com)))
    bodies = [BodyTrack(link, s, np.asarray(model.link_transform(q, link)).reshape(len(q), 4, 4))
              for link, s in shapes.items()]
    muscles = [MuscleTrack(name, pts) for name, pts in zip(muscle_names, path_points or [])]
    return bodies, muscles, list(arrows)


def load_arrows(model: Model, q: np.ndarray, loads: Loads) -> list[ArrowTrack]:
    """Arrows of the point loads and ground reactions over the frames of ``q``."""
    n = len(q)
    arrows = []
    for k, load in enumerate(loads.point_loads):
        origin = np.asarray(model.point_position(q, model.locate(load.link, load.xyz))).reshape(n, 3)
        arrows.append(ArrowTrack(f"load {k + 1}", origin, np.broadcast_to(load.force, (n, 3)), scale=1e-3))
    for grf in loads.ground_reactions:
        arrows.append(ArrowTrack(f"ground reaction on {grf.link}", np.asarray(grf.point)[:n],
                                 np.asarray(grf.force)[:n], scale=1e-3))
    return arrows


def up_axis(gravity) -> str:
    """The vertical axis of a model ("x", "y" or "z"), opposite to gravity."""
    g = np.asarray(gravity, float)
    return "xyz"[int(np.argmax(np.abs(g)))] if np.any(g) else "z"


def capsule_shapes(capsules) -> dict[str, list[Capsule]]:
    """The ``[[scene.capsule]]`` tables (:class:`pipeline.studies.settings.CapsuleSettings`) as shapes
    per link."""
    shapes: dict[str, list[Capsule]] = {}
    for cap in capsules:
        shapes.setdefault(cap.link, []).append(Capsule(cap.a, cap.b, cap.radius))
    return shapes


def surface_shapes(muscle_set: MuscleSet | None) -> dict[str, list]:
    """The muscle set's wrapping surfaces as translucent shapes in their links (:data:`SURFACE_COLOR`,
    :data:`SURFACE_OPACITY`): a cylinder of its ``length`` along its own z axis about its centre, a sphere,
    an ellipsoid of its ``dimensions`` along its own axes (the surface's ``rotation``, body-fixed X-Y-Z), a torus of
    its radii about its own z."""
    shapes: dict[str, list] = {}
    look = dict(color=SURFACE_COLOR, opacity=SURFACE_OPACITY)
    for s in muscle_set.surfaces if muscle_set else ():
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = body_fixed_rotation("xyz", s.rotation), s.xyz
        if s.kind == "cylinder":
            half = 0.5 * s.length * pose[:3, 2]
            shape = Cylinder(tuple(pose[:3, 3] - half), tuple(pose[:3, 3] + half), s.radius, **look)
        elif s.kind == "sphere":
            shape = Sphere(s.radius, tuple(s.xyz), **look)
        elif s.kind == "torus":
            shape = Torus(s.inner_radius, s.outer_radius, pose, **look)
        else:
            shape = Ellipsoid(tuple(s.dimensions), pose, **look)
        shapes.setdefault(s.link, []).append(shape)
    return shapes


def drawn_path_points(model: Model, muscle_set: MuscleSet | None, q: np.ndarray, path_points, path_arcs=None,
                      samples: int = ARC_SAMPLES):
    """The muscle paths as drawn: ``path_points`` (per muscle, per frame, (k, 3) [m] ground; a wrapped path's
    holds its tangent points) with, between the two tangent points of each wrap in use (``path_arcs``:
    :attr:`pipeline.musculoskeletal.paths.PathKinematics.arcs`), its arc on the surface sampled at ``samples``
    points (tangent points included): the helix, the great circle, the ellipse, of the wrap of the points either
    side (at the paths' settled tangent points, the wrap itself). For drawing only: lengths come from the paths.
    Without ``path_arcs`` (or surfaces) the points are returned as they are."""
    if muscle_set is None or path_points is None or path_arcs is None or not muscle_set.surfaces:
        return path_points
    q = np.atleast_2d(q)
    surfaces = {s.name: bind_surface(model, s) for s in muscle_set.surfaces}
    drawn = []
    for frames, arcs in zip(path_points, path_arcs):
        inner: dict[int, dict[int, np.ndarray]] = {}                  # frame → tangent point index → arc inside
        for name in {arc[1] for frame_arcs in arcs for arc in frame_arcs}:
            wraps = [(f, arc) for f, frame_arcs in enumerate(arcs) for arc in frame_arcs if arc[1] == name]
            centre, axes = surfaces[name].frame(q[[f for f, _ in wraps]])
            P = np.stack([frames[f][before] for f, (_, _, before, _) in wraps]) - centre
            S = np.stack([frames[f][after] for f, (_, _, _, after) in wraps]) - centre
            arc = surfaces[name].arc(np.einsum("fij,fi->fj", axes, P), np.einsum("fij,fi->fj", axes, S), samples)
            points = centre[:, None] + np.einsum("fkj,fij->fki", arc[:, 1:-1], axes)
            for (f, (i, _, _, _)), p in zip(wraps, points):
                inner.setdefault(f, {})[i] = p
        out = list(frames)
        for f, at in inner.items():
            out[f] = np.concatenate([part for i, point in enumerate(np.asarray(frames[f], float))
                                     for part in ([point[None], at[i]] if i in at else [point[None]])])
        drawn.append(out)
    return drawn


def write_model_scene(out: Path, title: str, model: Model, time, q: np.ndarray, loads: Loads, names=(),
                      path_points=None, extra: dict[str, list] | None = None,
                      muscle_set: MuscleSet | None = None, path_arcs=None) -> None:
    """``scene.json`` of the model at the coordinates ``q`` (one row per frame of ``time``): its bodies
    (:func:`model_scene`, plus the ``extra`` shapes per link and the wrapping surfaces of ``muscle_set``,
    :func:`surface_shapes`), the muscle paths (wrapped ones along their arcs, :func:`drawn_path_points`) and
    the load arrows."""
    n = len(time)
    arrows = load_arrows(model, q, loads)
    path_points = drawn_path_points(model, muscle_set, q, path_points, path_arcs)
    bodies, muscles, arrows = model_scene(model, q, path_points, names, arrows,
                                          tips=[(ld.link, ld.xyz) for ld in loads.point_loads])
    extra = {link: list(shapes) for link, shapes in (extra or {}).items()}
    for link, shapes in surface_shapes(muscle_set).items():
        extra.setdefault(link, []).extend(shapes)
    kept = [BodyTrack(body.name, list(body.shapes) + extra.pop(body.name, []), body.transforms) for body in bodies]
    for link, shapes in extra.items():
        T = np.asarray(model.link_transform(q, link)).reshape(n, 4, 4) if model.link_body(link) >= 0 \
            else np.broadcast_to(np.asarray(model.link_transform(q[0], link)).reshape(4, 4), (n, 4, 4))
        kept.append(BodyTrack(link, shapes, np.array(T)))
    write_scene(out, time, kept, muscles, arrows, title=title, up=up_axis(loads.gravity))
