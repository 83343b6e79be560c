"""What the viewer reads from a results folder besides ``scene.json``: its time tables, the
muscle quantities at the scene's frames, the mesh files its shapes name and its summary.

``muscles.csv`` (and any other ``*.csv`` whose first column is ``time``) is written by
:func:`pipeline.io.tables.write_csv`: ``# name [unit]: description`` lines above the header;
columns ``time`` then ``<muscle>.<quantity>`` with quantities
``length velocity activation force fhat_ce f_ce f_pe MA MR MF RC`` (see
``docs/architecture.md``). Muscle names in ``scene.json`` match the ``<muscle>`` prefixes; the
3D view colours each muscle by ``<muscle>.activation`` (blue 0 → red 1), or by ``<muscle>.RC``
(residual capacity, red 0 → green 1) on a toggle. A folder with tables and no ``scene.json``
(e.g. the isolated fatigue study's ``timeseries.csv``) gets the data viewer without the 3D
view. In a table whose columns have no ``<item>.<quantity>`` form, each column is an item. A
study that solved no frame has empty tables and no scene: its page shows the summary, and
:func:`no_frame_notice` says why.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.scene import Mesh, Scene, read_mesh_file
from pipeline.io.tables import TIME, Table, read_table


def result_tables(folder: str | Path) -> dict[str, Table]:
    """The time tables of a results folder by file stem, ``muscles`` first, then by name.

    A CSV whose first column is not ``time`` is not a time table and is left out, and so is one
    with no rows (a study that solved no frame); NaN cells (frames a study did not solve) are kept.
    """
    folder = Path(folder)
    files = sorted(folder.glob("*.csv"), key=lambda p: (p.stem != "muscles", p.stem))
    tables = {}
    for f in files:
        try:
            with f.open(encoding="utf-8") as fh:
                lines = (ln for ln in fh if ln.strip() and not ln.startswith("#"))
                header, first_row = next(lines, ""), next(lines, None)
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"cannot be read as text ({type(exc).__name__})", file=f) from None
        if header.split(",")[0].strip() == TIME and first_row is not None:
            tables[f.stem] = read_table(f, allow_nan=True)
    return tables


def flat_summary(folder: str | Path) -> dict:
    """The flat entries (numbers, text, booleans, null) of ``summary.json``; {} if absent or unreadable."""
    try:
        summary = json.loads(Path(folder, "summary.json").read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return {}
    if not isinstance(summary, dict):
        return {}
    return {k: v for k, v in summary.items() if isinstance(v, (int, float, str, bool, type(None)))}


def no_frame_notice(summary: dict) -> str | None:
    """What to say of a study that solved no frame (nothing to play or plot), from its summary;
    None if it solved some."""
    if summary.get("frames_solved", 1) != 0:
        return None
    reason = summary.get("failure_reason") or "no reason recorded"
    at = summary.get("failure_time_s")
    return f"the study solved no frame: {reason}" + (f" at t = {at:g} s" if isinstance(at, (int, float)) else "")


def muscle_values(scene: Scene, tables: Iterable[Table], quantity: str) -> np.ndarray:
    """``<muscle>.<quantity>`` of each scene muscle at each scene frame (n, m); NaN if absent.

    Linear interpolation in time from the first table that has the column.
    """
    out = np.full((scene.n_frames, len(scene.muscles)), np.nan)
    tables = list(tables)
    for j, m in enumerate(scene.muscles):
        key = f"{m.name}.{quantity}"
        for table in tables:
            if key in table.columns:
                out[:, j] = np.interp(scene.time, table[TIME], table[key])
                break
    return out


def read_mesh(shape: Mesh, folder: str | Path | None) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (v,3) [m] in the body frame and triangles (f,3) (vertex indices) of a mesh shape,
    its file read by :func:`pipeline.io.scene.read_mesh_file` (a relative path is taken from the
    results ``folder``)."""
    path = Path(shape.path)
    if not path.is_absolute() and folder is not None:
        path = Path(folder) / path
    v, faces = read_mesh_file(path)
    v = v * np.asarray(shape.scale, float)
    origin = np.eye(4) if shape.origin is None else np.asarray(shape.origin, float)
    return v @ origin[:3, :3].T + origin[:3, 3], faces
