"""The warnings a modeller wants before a study, each one line: ``<file>: <item>: <problem> (<hint>)``.

On the curves of each joint (:class:`pipeline.musculoskeletal.curves.JointCurves`, the other joints at
the inspected pose):

- ``moment_arm_sign``: a muscle's moment arm about the joint takes both signs within the range,
  beyond ±:data:`ZERO_MOMENT_ARM` (a flexor turning extensor: often a via point missing or misplaced);
- ``fiber_too_long`` / ``fiber_too_short``: its fiber length beyond :data:`LONGEST_FIBER` or below
  :data:`SHORTEST_FIBER` times L0 somewhere in the range (the force–length curve is nearly zero there,
  the passive force large beyond 1.5 L0; often L0 or tendon_length off);
- ``tendon_longer_than_path``: the path no longer than tendon_length somewhere in the range (a study
  refuses such frames: a rigid tendon cannot be slack); the fiber-too-short warning of the same muscle
  and joint is then left out;

on the limb:

- ``point_off_mesh``: a path point more than :data:`FAR_FROM_MESH` from the surface of its link's
  meshes, where the link has meshes (a moving point over its joint's range; often a point given in
  another link's frame);
- ``joint_not_crossed``: a revolute or continuous joint no muscle crosses (a study must hold it with
  a driver);
- ``muscle_crosses_no_joint``: a muscle whose points all lie on one body (its length never changes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from pipeline.inspection.limb import Limb
from pipeline.io.scene import read_mesh_file
from pipeline.musculoskeletal.curves import JointCurves, joint_range, sweep
from pipeline.studies.scenes import check_meshes

ZERO_MOMENT_ARM = 1e-4
"""[m] a moment arm of smaller magnitude counts as zero in the sign test (a path through the axis)."""
LONGEST_FIBER = 1.5
"""[L0] a fiber longer than this is warned of."""
SHORTEST_FIBER = 0.5
"""[L0] a fiber shorter than this is warned of."""
FAR_FROM_MESH = 0.03
"""[m] a path point farther than this from its link's mesh surface is warned of. On the shipped
OpenSim limbs every attachment and via point lies within 2.8 cm of its bone (arm26 and the leg's
fixed points), except points that sit on soft tissue the meshes do not draw (a patella, the abdomen)."""
MOVING_POINT_STEP = math.radians(1.0)
"""[rad] a moving point is checked against its link's meshes at its joint's angles this far apart."""

KINDS = ("moment_arm_sign", "fiber_too_long", "fiber_too_short", "tendon_longer_than_path", "point_off_mesh",
         "joint_not_crossed", "muscle_crosses_no_joint")
"""The kinds of warning, in the order they are reported."""


@dataclass(frozen=True)
class LimbWarning:
    """One warning about the limb: its ``kind`` (one of :data:`KINDS`), the ``file`` and the ``item``
    it is about, what is the matter (``problem``) and what to look at (``hint``); ``muscle``, ``joint``
    when it concerns one."""

    kind: str
    file: str | None
    item: str
    problem: str
    hint: str
    muscle: str | None = None
    joint: str | None = None

    def __str__(self) -> str:
        return ": ".join(p for p in (self.file, self.item, self.problem) if p) + f" ({self.hint})"


def _deg(angle: float) -> str:
    return f"{math.degrees(angle):.4g}°"


def _sign_changes(angle: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The angles [rad] where ``r`` crosses from beyond +tolerance to beyond −tolerance or back (linear
    interpolation between the last sample on one side and the first on the other)."""
    side = np.where(r > ZERO_MOMENT_ARM, 1, np.where(r < -ZERO_MOMENT_ARM, -1, 0))
    kept = np.flatnonzero(side)
    flips = kept[1:][np.diff(side[kept]) != 0]
    before = kept[np.searchsorted(kept, flips) - 1]
    # where the straight line between the two samples crosses zero
    return angle[before] + (angle[flips] - angle[before]) * r[before] / (r[before] - r[flips])


def curve_warnings(curves: JointCurves, file: str | None) -> list[LimbWarning]:
    """The warnings of the curves of one joint, muscle by muscle (module docstring); ``file`` the muscle set."""
    out = []
    j = curves.joint
    norm = curves.normalized_fiber_length
    for k, m in enumerate(curves.muscles):
        item = f"muscle '{m}'"
        r = curves.moment_arm[:, k]
        crossings = _sign_changes(curves.angle, r)
        if crossings.size:
            at = ", ".join(_deg(a) for a in crossings[:3]) + (", …" if crossings.size > 3 else "")
            span = f"[{_deg(curves.angle[0])}, {_deg(curves.angle[-1])}]"
            out.append(LimbWarning("moment_arm_sign", file, item,
                                   f"its moment arm about '{j}' changes sign at {j} = {at} (from {1e3 * r.min():.3g} "
                                   f"to {1e3 * r.max():.3g} mm over {span})",
                                   "check the via points around the joint, unless the muscle does change role there",
                                   m, j))
        slack = np.flatnonzero(~(curves.path_length[:, k] > curves.tendon_length[k]))
        if slack.size:
            s = slack[np.argmin(curves.path_length[slack, k])]
            out.append(LimbWarning("tendon_longer_than_path", file, item,
                                   f"tendon_length {curves.tendon_length[k]:.4g} m is not shorter than the path at "
                                   f"{j} in [{_deg(curves.angle[slack[0]])}, {_deg(curves.angle[slack[-1]])}] (path "
                                   f"{curves.path_length[s, k]:.4g} m at {j} = {_deg(curves.angle[s])})",
                                   "a study refuses those frames: shorten tendon_length, or check the path points",
                                   m, j))
        longest, shortest = int(np.argmax(norm[:, k])), int(np.argmin(norm[:, k]))
        if norm[longest, k] > LONGEST_FIBER:
            out.append(LimbWarning("fiber_too_long", file, item,
                                   f"its fiber reaches {norm[longest, k]:.3g} L0 at {j} = "
                                   f"{_deg(curves.angle[longest])} (passive force {curves.f_pe[longest, k]:.4g} N)",
                                   f"beyond {LONGEST_FIBER:g} L0: check L0 and tendon_length against the path length",
                                   m, j))
        if norm[shortest, k] < SHORTEST_FIBER and not slack.size:
            fraction = curves.fhat_ce[shortest, k] / curves.max_isometric_force[k]
            out.append(LimbWarning("fiber_too_short", file, item,
                                   f"its fiber falls to {norm[shortest, k]:.3g} L0 at {j} = "
                                   f"{_deg(curves.angle[shortest])} (active force at full activation "
                                   f"{100 * fraction:.3g} % of F0)",
                                   f"below {SHORTEST_FIBER:g} L0: check L0 and tendon_length against the path length",
                                   m, j))
    return out


def link_triangles(limb: Limb) -> dict[str, np.ndarray]:
    """The triangles (T, 3, 3) [m] of each link's ``<visual>`` meshes, in the link's frame (scaled and
    placed as the URDF says), for the links that have meshes."""
    model = limb.model
    check_meshes(model)                 # a missing or unreadable mesh: one line naming the URDF and the link
    out = {}
    for name, link in model.spec.links.items():
        triangles = []
        for v in link.visuals:
            if v.geometry == "mesh":
                vertices, faces = read_mesh_file(v.mesh)
                vertices = (vertices * np.asarray(v.scale, float)) @ v.origin[:3, :3].T + v.origin[:3, 3]
                triangles.append(vertices[faces])
        if triangles:
            out[name] = np.concatenate(triangles)
    return out


def surface_distance(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The distance [m] of each of ``points`` (n, 3) to the nearest of ``triangles`` (T, 3, 3)
    (:func:`trimesh.triangles.closest_point` on every triangle)."""
    out = np.empty(len(points))
    for k, p in enumerate(np.asarray(points, float)):
        nearest = trimesh.triangles.closest_point(triangles, np.broadcast_to(p, (len(triangles), 3)))
        out[k] = np.sqrt(((nearest - p) ** 2).sum(axis=1).min())
    return out


def mesh_warnings(limb: Limb) -> list[LimbWarning]:
    """``point_off_mesh`` warnings: the path points farther than :data:`FAR_FROM_MESH` from their link's
    meshes (a moving point: its farthest position over its joint's range)."""
    if limb.muscle_set is None:
        return []
    triangles = link_triangles(limb)
    out = []
    for m in limb.muscle_set.muscles:
        for k, p in enumerate(m.path):
            if p.link not in triangles:
                continue
            if p.moving is None:
                where, positions = "", np.asarray([p.xyz], float)
            else:
                joint, q, _ = p.moving
                angles = sweep(*joint_range(limb.model, joint), MOVING_POINT_STEP)
                positions = p.table()(np.clip(angles, q[0], q[-1]))
            distance = surface_distance(triangles[p.link], positions)
            farthest = int(np.argmax(distance))
            if p.moving is not None:
                where = f" at {p.moving[0]} = {_deg(angles[farthest])}"
            if distance[farthest] > FAR_FROM_MESH:
                out.append(LimbWarning(
                    "point_off_mesh", str(limb.muscle_file), f"muscle '{m.name}': path point {k + 1}",
                    f"lies {1e3 * distance[farthest]:.3g} mm from the meshes of link '{p.link}'{where}",
                    f"more than {1e3 * FAR_FROM_MESH:g} mm: check its xyz and the link it is given in", m.name))
    return out


def limb_warnings(limb: Limb, crossings: dict[str, tuple[str, ...]], curves: dict[str, JointCurves]
                  ) -> list[LimbWarning]:
    """Every warning of the limb (module docstring), by kind in the order of :data:`KINDS`: those of the
    ``curves`` of each joint swept, the path points far from their meshes, the joints no muscle crosses
    and the muscles that cross no joint (``crossings``: muscle → joints)."""
    muscle_file = None if limb.muscle_file is None else str(limb.muscle_file)
    out = [w for c in curves.values() for w in curve_warnings(c, muscle_file)] + mesh_warnings(limb)
    crossed = {j for joints in crossings.values() for j in joints}
    for j in limb.model.moving_joints:
        if j not in crossed:
            out.append(LimbWarning("joint_not_crossed", str(limb.urdf), f"joint '{j}'",
                                   "no muscle crosses it" + ("" if limb.muscle_set else " (no muscle set)"),
                                   "a study must hold it with a driver that is not bounded, or give it muscles",
                                   joint=j))
    for m, joints in crossings.items():
        if not joints:
            out.append(LimbWarning("muscle_crosses_no_joint", muscle_file, f"muscle '{m}'",
                                   "crosses no joint: its path points all lie on one body, so its length never changes",
                                   "check the links of its path points", m))
    return sorted(out, key=lambda w: KINDS.index(w.kind))
