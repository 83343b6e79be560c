"""The limb at a pose in meshcat: ``inspect --view``, and the joint sliders of a notebook.

The scene of the pose (:func:`pipeline.inspection.pose_scene.pose_scene`) is sent with the viewer's
meshcat commands (:mod:`pipeline.viewer.meshcat_live`) to a window (anything with ``.send(command)``).
:meth:`PoseView.show` moves it to another pose: the bodies, and the muscles through the points
present there (a conditional point may come or go).
"""

from __future__ import annotations

import numpy as np

from pipeline.inspection.limb import Limb
from pipeline.inspection.pose_scene import pose_scene
from pipeline.io.scene import MuscleTrack, Scene
from pipeline.viewer.meshcat_live import camera_commands, frame_commands, serve, setup_commands


def _with_every_point(scene: Scene, limb: Limb) -> Scene:
    """``scene`` with a second frame in which each muscle has all its path points (placeholders at 0),
    so that the viewer's commands make, and lay or hide, a segment for every pair of consecutive points."""
    counts = [len(m.path) for m in limb.muscle_set.muscles] if limb.muscle_set is not None else []
    muscles = [MuscleTrack(m.name, [m.points[0], np.zeros((k, 3))]) for m, k in zip(scene.muscles, counts, strict=True)]
    bodies = [type(b)(b.name, b.shape, np.repeat(b.transforms[:1], 2, axis=0)) for b in scene.bodies]
    return Scene(np.zeros(2), bodies, muscles, [], scene.title, scene.up)


class PoseView:
    """The limb in a meshcat ``window`` (anything with ``.send(command)``), first at ``pose`` (joint →
    angle [rad]); :meth:`show` moves it to another pose."""

    def __init__(self, limb: Limb, window, pose: dict[str, float], up: str = "z"):
        self.limb, self.window, self.up = limb, window, up
        scene = pose_scene(limb, pose, up)
        for cmd in setup_commands(_with_every_point(scene, limb)) + camera_commands(scene):
            window.send(cmd)
        self.show(pose)

    def show(self, pose: dict[str, float]) -> None:
        """Put the limb at ``pose`` (joint → angle [rad]; joints not given at 0)."""
        scene = _with_every_point(pose_scene(self.limb, pose, self.up), self.limb)
        for cmd in frame_commands(scene, 0):
            self.window.send(cmd)


def view_pose(limb: Limb, pose: dict[str, float], up: str = "z", no_browser: bool = False,
              quiet: bool = False) -> int:
    """``inspect --view``: the limb at ``pose`` in a meshcat server's page until Ctrl-C
    (:func:`pipeline.viewer.meshcat_live.serve`)."""
    return serve(lambda window: PoseView(limb, window, pose, up), no_browser, quiet, "shown at the pose")
