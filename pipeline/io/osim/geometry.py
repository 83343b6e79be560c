"""An OpenSim model's bone surfaces → meshes its imported URDF references (``<visual>``).

OpenSim attaches display meshes to a body as ``<attached_geometry><Mesh>`` with a ``<mesh_file>`` (a
VTK XML PolyData ``.vtp`` file, found by name: beside the model, then in a ``Geometry/`` folder
beside it, then in the folders the user gives, as OpenSim looks) and ``<scale_factors>``. The import
converts each file once into a Wavefront OBJ (``meshes/<name>.obj``: its vertices as they are, its
polygons as triangle fans) and gives each link a ``<visual>`` naming it with the scale factors
(``<mesh filename="meshes/femur_r.obj" scale="1.14724 1.14724 1.14724"/>``, link frame = body
frame). The OBJ is written here rather than by trimesh, whose number format changes between
versions: the committed meshes must be what the import command writes, byte for byte.

:func:`read_vtp` reads the ASCII PolyData that OpenSim's Geometry folders hold (points and
polygons; vertices and lines are not surfaces and are skipped); binary or appended data, and
triangle strips, are refused with an :class:`InputError` naming the file.
"""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.osim.limb import Limb, UrdfVisual

MESH_FOLDER = "meshes"
"""The folder, beside the URDF, that holds the converted meshes."""

GEOMETRY_FOLDER = "Geometry"
"""The folder beside a model where OpenSim looks for its mesh files (after the model's own folder)."""


@dataclass(frozen=True)
class AttachedMesh:
    """A ``<Mesh>`` attached to ``body``: its ``mesh_file`` name and ``scale`` factors (x, y, z)."""

    body: str
    mesh_file: str
    scale: tuple[float, float, float]


def _numbers(text: str | None, file: Path, item: str, count: int | None = None) -> np.ndarray:
    try:
        values = np.array([float(v) for v in (text or "").split()])
    except ValueError:
        raise InputError(f"'{(text or '').strip()[:40]}' are not numbers", file=file, item=item) from None
    if count is not None and values.size != count:
        raise InputError(f"{values.size} numbers, expected {count}", file=file, item=item)
    return values


def attached_meshes(model_file: str | Path, bodies: list[str]) -> list[AttachedMesh]:
    """The meshes OpenSim draws on ``bodies`` (``ground`` for the model's Ground), in file order:
    those attached to the body frame itself (``<socket_frame>..``) and not made invisible."""
    file = Path(model_file)
    root = ET.parse(file).getroot().find("Model")
    owners = {"ground": root.find("Ground")} | {b.get("name"): b for b in root.iterfind("BodySet/objects/Body")}
    out = []
    for body in bodies:
        element = owners.get(body)
        for mesh in [] if element is None else element.iterfind("attached_geometry/Mesh"):
            item = f"bodyset/{body}/{mesh.get('name')}"
            visible = mesh.findtext("Appearance/visible", "true").strip().lower()
            if mesh.findtext("socket_frame", "..").strip() not in ("..", "") or visible == "false":
                continue
            scale = _numbers(mesh.findtext("scale_factors", "1 1 1"), file, item + "/scale_factors", 3)
            out.append(AttachedMesh(body, mesh.findtext("mesh_file", "").strip(),
                                    tuple(float(s) for s in scale)))
    return out


def find_mesh_file(name: str, model_file: str | Path, folders=()) -> Path | None:
    """Where ``name`` is: the model's folder, its :data:`GEOMETRY_FOLDER`, then ``folders`` (None: nowhere)."""
    here = Path(model_file).parent
    for folder in (here, here / GEOMETRY_FOLDER, *map(Path, folders)):
        if (folder / name).is_file():
            return folder / name
    return None


def _data_array(parent: ET.Element, name: str | None, file: Path, item: str) -> np.ndarray:
    arrays = parent.findall("DataArray")
    array = next((a for a in arrays if name is None or a.get("Name") == name), None)
    if array is None:
        raise InputError(f"no DataArray{f' {name}' if name else ''}", file=file, item=item)
    if array.get("format", "ascii") != "ascii":
        raise InputError(f"DataArray in '{array.get('format')}' format: only ASCII is read", file=file, item=item,
                         fix="save the file from VTK or ParaView with ASCII data")
    return _numbers(array.text, file, item)


def read_vtp(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) [the file's units] and triangles (m, 3) (vertex indices) of an ASCII ``.vtp``.

    Each Piece's Points, and its Polys (``connectivity``, ``offsets``) split into triangle fans
    (v0, v_k, v_k+1); the Pieces follow one another.
    """
    file = Path(path)
    try:
        root = ET.parse(file).getroot()
    except (ET.ParseError, OSError) as exc:
        raise InputError(f"cannot read the VTK file ({exc})", file=file) from None
    if root.tag != "VTKFile" or root.get("type") != "PolyData":
        raise InputError(f"not VTK XML PolyData (<{root.tag} type='{root.get('type')}'>)", file=file)
    vertices, triangles, base = [], [], 0
    for k, piece in enumerate(root.iterfind("PolyData/Piece")):
        item = f"Piece {k + 1}"
        if int(piece.get("NumberOfStrips", "0")):
            raise InputError("triangle strips are not read", file=file, item=item,
                             fix="convert the strips to polygons (VTK's vtkTriangleFilter)")
        points = _data_array(piece.find("Points"), None, file, item + " Points").reshape(-1, 3)
        if len(points) != int(piece.get("NumberOfPoints", len(points))):
            raise InputError(f"{len(points)} points, the Piece says {piece.get('NumberOfPoints')}", file=file,
                             item=item)
        polys = piece.find("Polys")
        if polys is not None:
            connectivity = _data_array(polys, "connectivity", file, item + " Polys").astype(np.int64)
            offsets = _data_array(polys, "offsets", file, item + " Polys").astype(np.int64)
            starts = np.concatenate([[0], offsets[:-1]])
            if np.any(np.diff(offsets) < 0) or (offsets.size and offsets[-1] != connectivity.size) \
                    or np.any(offsets - starts < 3) or np.any((connectivity < 0) | (connectivity >= len(points))):
                raise InputError("polygon offsets or connectivity do not fit the points", file=file, item=item)
            for start, end in zip(starts, offsets, strict=True):
                ring = connectivity[start:end]
                triangles += [(base + ring[0], base + a, base + b) for a, b in zip(ring[1:-1], ring[2:], strict=True)]
        vertices.append(points)
        base += len(points)
    if not vertices:
        raise InputError("no PolyData Piece", file=file)
    return np.concatenate(vertices), np.array(triangles, dtype=np.int64).reshape(-1, 3)


def obj_text(vertices: np.ndarray, triangles: np.ndarray, comment: str = "") -> str:
    """A Wavefront OBJ: ``v x y z`` lines (9 significant digits: a .vtp's float32 values exactly) and
    ``f i j k`` lines (1-based), after a ``# comment`` line if one is given."""
    buffer = io.StringIO()
    if comment:
        buffer.write(f"# {comment}\n")
    np.savetxt(buffer, np.asarray(vertices, float), fmt="v %.9g %.9g %.9g")
    np.savetxt(buffer, np.asarray(triangles, np.int64) + 1, fmt="f %d %d %d")
    return buffer.getvalue()


@dataclass(frozen=True)
class Bones:
    """The limb with each link's ``<visual>`` meshes (and a note of what was found) and the OBJ texts
    by file name (in :data:`MESH_FOLDER`)."""

    limb: Limb
    meshes: dict[str, str]


def bones(limb: Limb, folders=()) -> Bones:
    """The meshes OpenSim draws on the limb's bodies (and on ground when it is the base), converted:
    each ``.vtp`` once into ``<name>.obj``, each link a :class:`UrdfVisual` per mesh with its scale
    factors. A mesh file found nowhere (:func:`find_mesh_file`) is left out, with a note."""
    model_file = limb.model.file
    attached = attached_meshes(model_file, [link.name for link in limb.links])
    credit = f"OpenSim model '{limb.model.name}' ({model_file.name}), CC BY 3.0: credits in README.md"
    written = "written by python -m pipeline import-osim"   # the import's mark (results_folder.IMPORT_MARKER)
    meshes, visuals, missing, folders_used = {}, {}, {}, set()
    for mesh in attached:
        source = find_mesh_file(mesh.mesh_file, model_file, folders)
        if source is None:
            missing.setdefault(mesh.body, []).append(mesh.mesh_file)
            continue
        name = Path(mesh.mesh_file).stem + ".obj"
        if name not in meshes:
            meshes[name] = obj_text(*read_vtp(source),
                                    comment=f"{written}: the triangles of {mesh.mesh_file}, {credit}")
            folders_used.add(source.parent.name)
        visuals.setdefault(mesh.body, []).append(UrdfVisual(f"{MESH_FOLDER}/{name}", mesh.scale))
    notes = []
    if meshes:
        notes.append(f"bones: {len(meshes)} meshes on {len(visuals)} bodies, converted from the model's .vtp files "
                     f"(in {', '.join(sorted(folders_used))}/) into {MESH_FOLDER}/*.obj, the scale factors in "
                     "the URDF's <mesh scale>")
    if missing:
        notes.append(f"meshes not found beside the model, in its {GEOMETRY_FOLDER}/ or in --geometry, so not drawn: "
                     + "; ".join(f"{body} ({', '.join(files)})" for body, files in missing.items()))
    links = tuple(replace(link, visuals=tuple(visuals.get(link.name, ()))) for link in limb.links)
    return Bones(replace(limb, links=links, notes=limb.notes + tuple(notes)), meshes)
