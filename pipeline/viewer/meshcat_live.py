"""Live playback of a results folder in meshcat: ``python -m pipeline view DIR``.

The scene is built by :func:`setup_commands`, framed by :func:`camera_commands` and each
frame put on screen by :func:`frame_commands`: plain meshcat command objects, testable
without a browser (anything with ``.send(command)`` is a window), played in real time by
:func:`play`. Muscles are coloured by activation (:func:`value_color`, the map the page's
``viewer.js`` uses too). The scene comes from :mod:`pipeline.io.scene`, the tables from
:mod:`pipeline.viewer.results`.
"""

from __future__ import annotations

import math
import signal
import sys
import time as _time
from pathlib import Path

import meshcat
import meshcat.geometry as g
import numpy as np
from meshcat.commands import SetObject, SetProperty, SetTransform
from meshcat.path import Path as MeshcatPath

from pipeline.errors import InputError
from pipeline.io.scene import SCENE_FILE, Scene, read_scene
from pipeline.viewer.results import flat_summary, muscle_values, no_frame_notice, read_mesh, result_tables

MUSCLE_RADIUS = 0.005          # drawn radius of a muscle polyline [m] (viewer.js MUSCLE_RADIUS too)


def _node(*parts: str) -> MeshcatPath:
    """The meshcat path ``/meshcat/natmus/<parts>`` under which the scene is drawn."""
    return MeshcatPath(("meshcat", "natmus") + parts)


def value_color(x, kind: str = "activation") -> np.ndarray:
    """RGB in 0..1 for values ``x``: activation blue (0) → red (1); RC red (0) → green (1).

    NaN (no data) is grey. The page's JavaScript uses the same maps (viewer.js ``colorOf``).
    """
    x = np.asarray(x, dtype=float)
    s = np.clip(np.nan_to_num(x, nan=0.0), 0.0, 1.0)[..., None]
    lo, hi = ((np.array([0.15, 0.3, 0.95]), np.array([0.95, 0.1, 0.1])) if kind == "activation"
              else (np.array([0.9, 0.1, 0.1]), np.array([0.1, 0.75, 0.2])))
    rgb = lo + s * (hi - lo)
    return np.where(np.isnan(x)[..., None], 0.6, rgb)


def activation_colors(scene: Scene, folder: str | Path) -> np.ndarray:
    """RGB (n, m, 3) in 0..1 of each scene muscle at each frame by its ``activation`` in the
    results folder's tables (:func:`value_color`; grey where a muscle has no column)."""
    return value_color(muscle_values(scene, result_tables(folder).values(), "activation"))


def segment_matrices(p: np.ndarray, q: np.ndarray, radius: float) -> np.ndarray:
    """4x4 transforms (m,4,4) taking meshcat's unit cylinder (y axis, height 1, radius 1,
    centred) onto the segments ``p → q`` (m,3) with ``radius``. Zero-length segments
    get a zero scale (invisible)."""
    p, q = np.atleast_2d(p), np.atleast_2d(q)
    d = q - p
    length = np.linalg.norm(d, axis=1)
    y = d / np.where(length > 0, length, 1.0)[:, None]
    y[length == 0] = (0.0, 1.0, 0.0)
    helper = np.where(np.abs(y[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 0, 1.0]])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x, axis=1)[:, None]
    z = np.cross(x, y)
    T = np.tile(np.eye(4), (len(p), 1, 1))
    T[:, :3, 0] = x * radius
    T[:, :3, 1] = y * length[:, None]
    T[:, :3, 2] = z * radius
    T[:, :3, 3] = 0.5 * (p + q)
    T[length == 0, :3, :3] = 0.0
    return T


def _up_matrix(up: str) -> np.ndarray:
    """The rotation taking the data's frame to meshcat's z-up world."""
    R = np.eye(4)
    if up == "y":
        R[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]      # Rx(+90°): y → z
    return R


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def setup_commands(scene: Scene, folder: str | Path | None = None) -> list:
    """meshcat commands (``meshcat.commands.SetObject`` / ``SetTransform``) that build the
    static scene under ``/natmus``: body shapes, muscle segments, arrow shafts and heads.

    Paths: ``/natmus/bodies/<body>/<k>/<part>``, ``/natmus/muscles/<muscle>/<segment>``,
    ``/natmus/arrows/<arrow>/{shaft,head}``.
    """
    folder = None if folder is None else Path(folder)

    def material(color, opacity=1.0):
        return g.MeshLambertMaterial(color=int(color[1:], 16), opacity=opacity,
                                     transparent=opacity < 1.0)

    cmds = [SetTransform(_up_matrix(scene.up), _node())]
    for body in scene.bodies:
        for k, s in enumerate(body.shapes):
            mat = material(s.color, s.opacity)
            parts = []
            if s.kind in ("capsule", "cylinder"):
                a, b = np.asarray(s.a, float), np.asarray(s.b, float)
                T = segment_matrices(a, b, 1.0)[0]
                T[:3, 1] /= np.linalg.norm(b - a)       # unit columns: geometry has the size
                parts.append(("shaft", g.Cylinder(float(np.linalg.norm(b - a)), s.radius), T))
                if s.kind == "capsule":
                    parts += [("end_a", g.Sphere(s.radius), _translation(a)),
                              ("end_b", g.Sphere(s.radius), _translation(b))]
            elif s.kind == "box":
                parts.append(("box", g.Box(list(s.size)), _translation(s.center)))
            elif s.kind == "sphere":
                parts.append(("sphere", g.Sphere(s.radius), _translation(s.center)))
            elif s.kind == "ellipsoid":
                parts.append(("ellipsoid", g.Ellipsoid(list(s.semi_axes)), np.asarray(s.origin, float)))
            elif s.kind == "torus":
                parts.append(("torus", g.TriangularMeshGeometry(*torus_mesh(s.inner_radius, s.outer_radius)),
                              np.asarray(s.origin, float)))
            else:
                v, f = read_mesh(s, folder)
                parts.append(("mesh", g.TriangularMeshGeometry(v, f), np.eye(4)))
            for part, geometry, T in parts:
                p = _node("bodies", body.name, str(k), part)
                cmds += [SetObject(geometry, mat, p), SetTransform(T, p)]
    unit_cylinder = g.Cylinder(1.0, 1.0)
    for m in scene.muscles:
        for j in range(max(len(p) for p in m.points) - 1):
            cmds.append(SetObject(unit_cylinder, material("#888888"), _node("muscles", m.name, str(j))))
    for a in scene.arrows:
        cmds += [SetObject(unit_cylinder, material(a.color), _node("arrows", a.name, "shaft")),
                 SetObject(g.Cylinder(1.0, radiusTop=0.0, radiusBottom=1.0), material(a.color),
                           _node("arrows", a.name, "head"))]
    return cmds


TORUS_SEGMENTS = (32, 16)
"""The segments of a drawn torus round its centre circle and round its tube (three.js's TorusGeometry on the page
draws it with the same)."""


def torus_mesh(inner_radius: float, outer_radius: float, segments: tuple[int, int] = TORUS_SEGMENTS):
    """The vertices (n, 3) [m] and triangles (m, 3) of the torus of tube radius ``inner_radius`` round the circle of
    ``outer_radius`` about z in the plane z = 0, from its parametric surface ((R + r cos v) cos u, (R + r cos v)
    sin u, r sin v) at ``segments`` (round the circle, round the tube) steps (meshcat has no torus shape)."""
    n_u, n_v = segments
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n_u, endpoint=False), np.linspace(0, 2 * np.pi, n_v, endpoint=False),
                       indexing="ij")
    ring = outer_radius + inner_radius * np.cos(v)
    vertices = np.stack([ring * np.cos(u), ring * np.sin(u), inner_radius * np.sin(v)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_u), np.arange(n_v), indexing="ij")
    a, b = i * n_v + j, ((i + 1) % n_u) * n_v + j
    c, d = ((i + 1) % n_u) * n_v + (j + 1) % n_v, i * n_v + (j + 1) % n_v
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return vertices, faces


def arrow_matrices(origin: np.ndarray, vector: np.ndarray, scale: float, radius: float):
    """Shaft and head transforms (each (n,4,4)) of arrows from ``origin`` along ``vector*scale``.

    The head is a cone of length ``min(6 radius, 0.35 |v|)`` and radius ``2.5 radius``.
    """
    v = np.atleast_2d(vector) * scale
    o = np.atleast_2d(origin)
    length = np.linalg.norm(v, axis=1)
    head = np.minimum(6 * radius, 0.35 * length)
    u = v / np.where(length > 0, length, 1.0)[:, None]
    base = o + u * (length - head)[:, None]
    shaft = segment_matrices(o, base, radius)
    tip = segment_matrices(base, o + v, 2.5 * radius)
    return shaft, tip


def scene_bounds(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest corner (3,), (3,) [m] of everything drawn over all frames, in
    meshcat's z-up world (shape extents included; mesh shapes count as their origin)."""
    pts = [np.zeros((0, 3))]
    for b in scene.bodies:
        for s in b.shapes:
            if s.kind in ("capsule", "cylinder"):
                local, pad = [s.a, s.b], s.radius
            elif s.kind == "box":
                local, pad = [s.center], 0.5 * float(np.linalg.norm(s.size))
            elif s.kind == "sphere":
                local, pad = [s.center], s.radius
            elif s.kind == "ellipsoid":
                local, pad = [np.asarray(s.origin)[:3, 3]], max(s.semi_axes)
            elif s.kind == "torus":
                local, pad = [np.asarray(s.origin)[:3, 3]], s.outer_radius + s.inner_radius
            else:
                local, pad = [np.zeros(3) if s.origin is None else np.asarray(s.origin)[:3, 3]], 0.0
            for c in np.asarray(local, float):
                w = np.einsum("nij,j->ni", b.transforms[:, :3, :3], c) + b.transforms[:, :3, 3]
                pts += [w - pad, w + pad]
    pts += [np.concatenate(m.points) for m in scene.muscles]
    pts += [a.origin for a in scene.arrows]
    p = np.concatenate(pts) @ _up_matrix(scene.up)[:3, :3].T
    if len(p) == 0:
        return np.full(3, -0.5), np.full(3, 0.5)
    return p.min(axis=0), p.max(axis=0)


def camera_commands(scene: Scene) -> list:
    """meshcat commands that frame the scene: the middle of :func:`scene_bounds` moved to
    the origin (the orbit centre of meshcat's controls), view along the thinner horizontal
    axis (planar motion face-on), floor grid under the lowest point, origin axes hidden.
    The page does the same."""
    lo, hi = scene_bounds(scene)
    center, ext = 0.5 * (lo + hi), hi - lo
    radius = max(0.5 * float(np.linalg.norm(ext)), 0.05)
    view = np.array([0.3, -1.0, 0.4]) if ext[1] <= ext[0] else np.array([1.0, 0.3, 0.4])
    eye = view / np.linalg.norm(view) * radius / math.sin(math.radians(75 / 2)) * 0.95
    # the camera sits in meshcat's "rotated" frame (Rx(90°)): local = (x, z, -y)
    # meshcat's orbit controls turn about the world origin: move the scene's center there
    return [SetTransform(_translation(-center) @ _up_matrix(scene.up), _node()),
            SetProperty("position", [eye[0], eye[2], -eye[1]],
                        MeshcatPath(("Cameras", "default", "rotated", "<object>"))),
            SetTransform(_translation([0.0, 0.0, lo[2] - center[2]]), MeshcatPath(("Grid",))),
            SetProperty("visible", False, MeshcatPath(("Axes",)))]


def frame_commands(scene: Scene, i: int, colors: np.ndarray | None = None) -> list:
    """meshcat commands that put frame ``i`` on screen: body poses, muscle segments (and
    their colours, ``colors`` (m,3) RGB 0..1), arrows."""
    cmds = [SetTransform(b.transforms[i], _node("bodies", b.name)) for b in scene.bodies]
    for j, m in enumerate(scene.muscles):
        pts = m.points[i]
        n_seg = max(len(p) for p in m.points) - 1
        T = segment_matrices(pts[:-1], pts[1:], MUSCLE_RADIUS)
        for s in range(n_seg):
            matrix = T[s] if s < len(T) else np.diag([0, 0, 0, 1.0])      # a dropped via point: hidden
            cmds.append(SetTransform(matrix, _node("muscles", m.name, str(s))))
        if colors is not None:
            cmds.append(SetProperty("color", [*map(float, colors[j]), 1.0], _node("muscles", m.name)))
    for a in scene.arrows:
        shaft, head = arrow_matrices(a.origin[i], a.vector[i], a.scale, a.radius)
        cmds += [SetTransform(shaft[0], _node("arrows", a.name, "shaft")),
                 SetTransform(head[0], _node("arrows", a.name, "head"))]
    return cmds


def play(window, scene: Scene, colors: np.ndarray | None = None, loop: bool = False,
         speed: float = 1.0, sleep=_time.sleep) -> int:
    """Send the frames of ``scene`` to a meshcat window (anything with ``.send(command)``)
    in real time (``speed`` × wall clock); ``colors`` (n, m, 3) per frame and muscle.
    A muscle's colour is sent only when it changes by more than 1/64 (meshcat's server
    keeps every property command). Return the number of frames sent (once through
    unless ``loop``)."""
    sent, shown = 0, {}
    if colors is not None:
        colors = np.round(np.asarray(colors) * 64) / 64
    while True:
        start = _time.monotonic()
        for i in range(scene.n_frames):
            wait = (scene.time[i] - scene.time[0]) / speed - (_time.monotonic() - start)
            if wait > 0:
                sleep(wait)
            for cmd in frame_commands(scene, i, None if colors is None else colors[i]):
                if isinstance(cmd, SetProperty):
                    key = cmd.path.lower()
                    if shown.get(key) == cmd.value:
                        continue
                    shown[key] = cmd.value
                window.send(cmd)
            sent += 1
        if not loop:
            return sent


def serve(send, no_browser: bool = False, quiet: bool = False, done: str = "shown") -> int:
    """Start a meshcat server, open its URL in a browser (or print it, ``no_browser``), wait for the
    browser to connect, call ``send(window)`` (which sends the scene's commands), say ``done``, then
    hold the view until Ctrl-C, SIGTERM or SIGHUP; the server stops with the call. 0 on Ctrl-C.

    For the call's length those signals stop the view, whatever handlers the command line set (they
    are restored after): the server is a process of its own, which must be stopped."""
    vis = meshcat.Visualizer()
    if no_browser:
        print(f"open {vis.url()} in a browser to watch; waiting for it to connect")
    else:
        vis.open()
    previous = {}
    stops = {signal.SIGINT: signal.default_int_handler} | {getattr(signal, name): lambda *_: sys.exit(0)
                                                           for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name)}
    try:
        for s, handler in stops.items():
            previous[s] = signal.signal(s, handler)
    except ValueError:           # not the main thread: the handlers stay
        pass
    try:
        # meshcat 0.3.2's server stops answering if scene commands precede 'wait': wait first
        vis.wait()
        send(vis.window)
        if not quiet:
            print(f"{done}; Ctrl-C to quit")
        while True:
            _time.sleep(1.0)
    except KeyboardInterrupt:
        return 0
    finally:
        server = getattr(vis.window, "server_proc", None)
        if server is not None:
            server.terminate()
        for s, handler in previous.items():
            signal.signal(s, handler)


def view_command(args) -> int:
    """``python -m pipeline view DIR [--no-browser] [--loop]``: start a meshcat server, open
    (or print) its URL, wait for a browser, build the scene and play it in real time (again
    and again with ``--loop``), then hold the last pose until Ctrl-C; the server stops with
    the command."""
    folder = Path(args.results)
    if not folder.is_dir():
        raise InputError("no such results folder", file=folder, fix="give a folder written by 'run'")
    notice = no_frame_notice(flat_summary(folder))
    if notice and not (folder / SCENE_FILE).exists():
        raise InputError(f"nothing to play back: {notice}", file=folder,
                         fix="'export-html' writes a page of its summary")
    scene = read_scene(folder)
    colors = activation_colors(scene, folder)
    commands = setup_commands(scene, folder) + camera_commands(scene)      # meshes read first

    def send(window):
        for cmd in commands:
            window.send(cmd)
        play(window, scene, colors, loop=getattr(args, "loop", False))

    return serve(send, getattr(args, "no_browser", False), getattr(args, "quiet", False), "played")
