"""Helpers for the study notebooks (``notebooks/*.ipynb``).

The notebooks run their studies with the same code as the command line
(:func:`pipeline.studies.study_file.load_study`, :func:`pipeline.studies.run_study`,
:func:`pipeline.io.results_folder.output_folder`); this module only finds the
repository's files, makes shortened variants of a study, and shows a results
folder inline::

    from pipeline import notebook
    study = load_study(notebook.repository() / "robots" / "upper_limb" / "hold_150N.toml")
    quick = notebook.variant(study, {"time.step": 0.5})     # same file, coarser frames
    with output_folder(out) as tmp:
        summary = run_study(quick, tmp)
    notebook.show_page(out)          # the standalone 3D + data page, in an iframe

A limb being authored is shown at a pose in a live meshcat view with a slider per joint
(:func:`pose_sliders`, off in CI like :func:`live_view`).

Nothing here writes into the repository: outputs go where the caller says
(the notebooks use a temporary folder).
"""

from __future__ import annotations

import copy
import html
import io
import math
import os
from pathlib import Path

import matplotlib.pyplot as plt
import meshcat
import numpy as np
from IPython.display import HTML, Image, display

import pipeline
from pipeline.inspection.limb import Limb, checked_pose
from pipeline.inspection.pose_view import PoseView
from pipeline.io.scene import read_scene
from pipeline.musculoskeletal.curves import joint_range
from pipeline.studies.settings import AnySettings
from pipeline.studies.study_file import read_study
from pipeline.viewer.meshcat_live import activation_colors, camera_commands, play, setup_commands
from pipeline.viewer.page import page_data, page_html

try:                   # optional (not a dependency): the joint sliders of pose_sliders
    import ipywidgets
except ImportError:
    ipywidgets = None

LIVE_VIEW_VARIABLE = "NATMUS_LIVE_VIEW"


def repository() -> Path:
    """The repository (or source tree) the installed ``pipeline`` package comes from."""
    return Path(pipeline.__file__).resolve().parents[1]


def variant(study: AnySettings, changes: dict) -> AnySettings:
    """``study`` with dotted keys replaced (``{"time.step": 0.5, "optimization.cost": "force2"}``),
    validated as a study file is.

    The variant keeps the study's path, so its relative file names resolve as
    before; the file itself is not touched. A ``None`` value removes the key.
    """
    data = copy.deepcopy(study.document)
    for key, value in changes.items():
        node = data
        *parents, last = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise study.error(key, f"'{part}' is not a table")
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
    return read_study(study.file, data)


def show(fig, dpi: int = 90) -> None:
    """Display a matplotlib figure in the notebook as a PNG, and close it.

    Works whatever the current backend: the study runners switch pyplot to Agg
    when they save their PNGs, after which the inline backend shows nothing.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    display(Image(data=buf.getvalue(), format="png"))


def _frames(n: int, max_frames: int | None) -> np.ndarray:
    if max_frames is None or n <= max_frames:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, max_frames)).astype(int))


def _pick(flat: list, idx: np.ndarray, width: int) -> list:
    a = np.asarray(flat, dtype=float).reshape(-1, width)[idx]
    return a.reshape(-1).tolist()


def thinned_page_data(folder: str | Path, max_frames: int | None = 300, max_rows: int | None = 2000,
                      tables: tuple[str, ...] | None = None) -> dict:
    """:func:`pipeline.viewer.page.page_data` of ``folder`` with at most ``max_frames`` 3D frames
    and ``max_rows`` rows per table (evenly spaced, first and last kept), and only the tables
    named in ``tables`` (file stems, e.g. ``("muscles",)``; None keeps all)."""
    data = page_data(folder)
    scene = data.get("scene")
    if scene:
        idx = _frames(len(scene["time"]), max_frames)
        scene["time"] = [scene["time"][i] for i in idx]
        for b in scene.get("bodies", []):
            b["position"] = _pick(b["position"], idx, 3)
            b["quaternion"] = _pick(b["quaternion"], idx, 4)
        for m in scene.get("muscles", []):
            m["points"] = [m["points"][i] for i in idx]
        for a in scene.get("arrows", []):
            a["origin"] = _pick(a["origin"], idx, 3)
            a["vector"] = _pick(a["vector"], idx, 3)
    kept = []
    for tab in data.get("tables", []):
        if tables is not None and tab["name"] not in tables:
            continue
        idx = _frames(len(tab["time"]), max_rows)
        tab["time"] = [tab["time"][i] for i in idx]
        tab["columns"] = {c: [v[i] for i in idx] for c, v in tab["columns"].items()}
        kept.append(tab)
    data["tables"] = kept
    return data


def page(folder: str | Path, max_frames: int | None = 300, max_rows: int | None = 2000,
         tables: tuple[str, ...] | None = None) -> str:
    """The standalone HTML page (3D playback and data viewer) of a results folder, thinned
    as in :func:`thinned_page_data` so that it stays small enough to embed."""
    return page_html(thinned_page_data(folder, max_frames, max_rows, tables))


def show_page(folder: str | Path, height: int = 620, max_frames: int | None = 300,
              max_rows: int | None = 2000, tables: tuple[str, ...] | None = None):
    """An ``IPython.display.HTML`` iframe holding :func:`page` of ``folder`` (no server, no
    network: meshcat's three.js bundle is inlined, about 0.9 MB, plus the data)."""
    doc = html.escape(page(folder, max_frames, max_rows, tables), quote=True)
    return HTML(f'<div><iframe srcdoc="{doc}" style="width:100%;height:{int(height)}px;border:1px solid #ccc" '
                f'sandbox="allow-scripts allow-downloads"></iframe></div>')


def live_view(folder: str | Path, force: bool = False):
    """Play ``folder`` in a live meshcat viewer shown in the notebook (``vis.jupyter_cell()``).

    Starts a meshcat server, so it runs only when ``force`` is true or the environment
    variable ``NATMUS_LIVE_VIEW`` is set to 1 (never in CI); otherwise returns None.
    Returns the ``meshcat.Visualizer``; call :func:`replay` to play it again.
    """
    if not (force or os.environ.get(LIVE_VIEW_VARIABLE) == "1"):
        return None
    vis = meshcat.Visualizer()
    display(vis.jupyter_cell())
    vis.wait()
    replay(vis, folder, setup=True)
    return vis


def replay(vis, folder: str | Path, setup: bool = False, speed: float = 1.0) -> int:
    """Send the scene of ``folder`` to a meshcat visualizer and play it in real time."""
    scene = read_scene(folder)
    if setup:
        for cmd in setup_commands(scene, folder) + camera_commands(scene):
            vis.window.send(cmd)
    return play(vis.window, scene, activation_colors(scene, folder), speed=speed)


def pose_sliders(limb: Limb, pose: dict[str, float] | None = None, up: str = "z", force: bool = False):
    """The limb in a live meshcat viewer shown in the notebook at ``pose`` (joint → angle [deg]; the
    others as ``inspect`` puts them), with one slider per joint that moves the bones and the muscle
    paths (:class:`pipeline.inspection.pose_view.PoseView`) when ``ipywidgets`` is installed (it is not
    a dependency: without it, ``view.show(angles)`` moves the limb).

    Starts a meshcat server, so it runs only when ``force`` is true or ``NATMUS_LIVE_VIEW=1`` (never in
    CI); otherwise returns None. Returns the :class:`PoseView`."""
    if not (force or os.environ.get(LIVE_VIEW_VARIABLE) == "1"):
        return None
    model = limb.model
    angles = checked_pose(model, pose)
    vis = meshcat.Visualizer()
    display(vis.jupyter_cell())
    vis.wait()
    view = PoseView(limb, vis.window, angles, up)
    if ipywidgets is None:
        print("pip install ipywidgets for the joint sliders; view.show(angles) moves the limb (radians)")
        return view
    sliders = {j: ipywidgets.FloatSlider(value=math.degrees(angles[j]), min=math.degrees(joint_range(model, j)[0]),
                                         max=math.degrees(joint_range(model, j)[1]), step=1.0, description=j)
               for j in model.moving_joints}

    def update(**degrees):
        view.show(checked_pose(model, degrees))

    display(ipywidgets.interactive(update, **sliders))
    return view
