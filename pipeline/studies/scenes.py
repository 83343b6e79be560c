"""The 3D scene a study writes (``scene.json``, :func:`pipeline.io.scene.write_scene`): the
model's bodies, the muscle paths and the load arrows over the frames.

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
    Mesh,
    MuscleTrack,
    Sphere,
    read_mesh_file,
    write_scene,
)
from pipeline.multibody.loads import Loads
from pipeline.multibody.natural_coordinates import Model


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


def write_model_scene(out: Path, title: str, model: Model, time, q: np.ndarray, loads: Loads, names=(),
                      path_points=None, extra: dict[str, list] | None = None) -> None:
    """``scene.json`` of the model at the coordinates ``q`` (one row per frame of ``time``): its bodies
    (:func:`model_scene`, plus the ``extra`` shapes per link), the muscle paths and the load arrows."""
    n = len(time)
    arrows = load_arrows(model, q, loads)
    bodies, muscles, arrows = model_scene(model, q, path_points, names, arrows,
                                          tips=[(ld.link, ld.xyz) for ld in loads.point_loads])
    extra = dict(extra or {})
    kept = [BodyTrack(body.name, list(body.shapes) + extra.pop(body.name, []), body.transforms) for body in bodies]
    for link, shapes in extra.items():
        T = np.asarray(model.link_transform(q, link)).reshape(n, 4, 4) if model.link_body(link) >= 0 \
            else np.broadcast_to(np.asarray(model.link_transform(q[0], link)).reshape(4, 4), (n, 4, 4))
        kept.append(BodyTrack(link, shapes, np.array(T)))
    write_scene(out, time, kept, muscles, arrows, title=title, up=up_axis(loads.gravity))
