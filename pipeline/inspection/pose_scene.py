"""The limb at a pose as a one-frame 3D scene: what ``inspect`` writes as ``scene.json`` and what
``inspect --view`` shows (:mod:`pipeline.inspection.pose_view`).

The scene is a study's (:func:`pipeline.studies.scenes.model_scene`): the URDF's visuals, or capsules
between the joints where a link has none, and the muscle paths through their present points."""

from __future__ import annotations

import numpy as np

from pipeline.inspection.limb import Limb
from pipeline.io.scene import Scene
from pipeline.studies.scenes import model_scene


def pose_scene(limb: Limb, pose: dict[str, float], up: str = "z", title: str = "") -> Scene:
    """The one-frame :class:`~pipeline.io.scene.Scene` of the limb at ``pose`` (joint → angle [rad]);
    ``up`` the vertical axis of the URDF's ground ("z"; "y" for a model imported from OpenSim)."""
    q = limb.model.q_from_joint_angles(pose)[None]
    points = limb.paths.kinematics(q).points if limb.paths is not None else []
    bodies, muscles, _ = model_scene(limb.model, q, points, limb.muscle_names)
    return Scene(np.zeros(1), bodies, muscles, [], title, up)
