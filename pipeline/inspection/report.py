"""The text ``inspect`` prints (and writes as ``report.txt``): what the limb holds and what its curves
show, in aligned columns.

- the links with their masses, centres of mass and inertias about them (link frame), by body;
- the joints with their type, parent and child, axis, range and the muscles crossing them;
- the muscles with their parameters, fatigue, path and the joints they cross;
- for each joint swept, per muscle the extremes of its curves (path length, L/L0, moment arm, torque
  capacity).

Warnings are not part of it: the command prints them as ``warning:`` lines
(:class:`pipeline.inspection.checks.LimbWarning`), the report counts them.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from muscles.thelen2003 import Thelen2003Parameters
from pipeline.inspection.limb import Limb
from pipeline.multibody.natural_coordinates import GROUND_BODY
from pipeline.musculoskeletal.curves import JointCurves


def columns(header: list[str], rows: list[list[str]], indent: str = "  ") -> list[str]:
    """``rows`` under ``header``, each column as wide as its widest cell (left-aligned)."""
    widths = [max(len(r[c]) for r in [header, *rows]) for c in range(len(header))]
    return [indent + "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
            for row in [header, *rows]]


def _vector(v) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in np.asarray(v, float)) + ")"


def _degrees(angle: float) -> str:
    return f"{math.degrees(angle):.4g}"


def body_lines(limb: Limb) -> list[str]:
    """The links that have a mass, with the body (natural-coordinate body, or ground) they belong to."""
    model = limb.model
    rows = []
    for name, link in model.spec.links.items():
        if link.mass == 0:
            continue
        body = model.link_body(name)
        inertia = link.inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]           # xx yy zz xy xz yz
        rows.append([name, "ground" if body == GROUND_BODY else model.bodies[body].link, f"{link.mass:.6g}",
                     _vector(link.com), " ".join(f"{x:.4g}" for x in inertia)])
    return ["links with a mass (link frames):"] + columns(
        ["link", "body", "mass [kg]", "centre of mass [m]", "inertia about it [kg m^2]: xx yy zz xy xz yz"], rows)


def joint_lines(limb: Limb, crossings: dict[str, tuple[str, ...]], pose: dict[str, float]) -> list[str]:
    """Every joint; the revolute and continuous ones with their range, the pose and the muscles crossing."""
    model = limb.model
    limits = {j.name: j.limits for j in model.spec.joints}
    rows = []
    for j in model.spec.joints:
        moving = j.name in model.moving_joints
        range_text = "" if not moving else ("unlimited" if limits[j.name] is None else
                                            f"[{_degrees(limits[j.name][0])}, {_degrees(limits[j.name][1])}]")
        count = sum(j.name in c for c in crossings.values())
        rows.append([j.name, j.type + (" (coupled)" if j.coupling is not None else ""), f"{j.parent} -> {j.child}",
                     _vector(j.axis) if moving else "", range_text, _degrees(pose[j.name]) if moving else "",
                     str(count) if moving else ""])
    return ["joints:"] + columns(["joint", "type", "parent -> child", "axis", "range [deg]", "pose [deg]",
                                  "muscles"], rows)


def _fatigue(types) -> str:
    if not types:
        return "none"
    return ", ".join(f"{t.name} {t.share:g}: F {t.F:g} R {t.R:g} LD {t.LD:g} LR {t.LR:g}" for t in types)


def _thelen_changes(parameters: Thelen2003Parameters | None) -> str:
    if parameters is None:
        return ""
    default = Thelen2003Parameters()
    changed = [f"{f.name} {getattr(parameters, f.name):g}" for f in fields(parameters)
               if getattr(parameters, f.name) != getattr(default, f.name)]
    return ", ".join(changed) or "OpenSim's defaults"


def muscle_lines(limb: Limb, crossings: dict[str, tuple[str, ...]]) -> list[str]:
    """Every muscle: parameters, fatigue, path (links of its points) and the joints it crosses."""
    s = limb.muscle_set
    if s is None:
        return ["muscles: none (no muscle set)"]
    thelen = s.model == "thelen2003"
    rows = []
    for m in s.muscles:
        p = m.parameters
        links = []
        for point in m.path:
            if not links or links[-1] != point.link:
                links.append(point.link)
        special = sum(point.active is not None or point.moving is not None for point in m.path)
        rows.append([p.name, f"{p.F0:.6g}", f"{p.L0:.4g}", f"{p.tendon_length:.4g}", f"{p.pennation:.4g}",
                     f"{p.Ldot0:.4g}", f"{p.a_min:g}-{p.a_max:g}", f"{len(m.path)}" + (f" ({special} cond./moving)"
                                                                                     if special else ""),
                     " > ".join(links), ", ".join(crossings[p.name]) or "none",
                     _thelen_changes(m.thelen2003) if thelen else _fatigue(p.fiber_types)])
    last = "thelen2003 parameters" if thelen else "fatigue [1/s]"
    return [f"muscles ({len(s)}, model {s.model}):"] + columns(
        ["muscle", "F0 [N]", "L0 [m]", "LT [m]", "alpha [rad]", "Ldot0 [m/s]", "a", "points", "path over links",
         "crosses", last], rows)


def curve_lines(curves: JointCurves) -> list[str]:
    """The extremes of each muscle's curves over the joint's range."""
    def span(values, k, scale=1.0, digits=4):
        return f"{scale * values[:, k].min():.{digits}g} .. {scale * values[:, k].max():.{digits}g}"

    rows = [[m, span(curves.path_length, k), span(curves.normalized_fiber_length, k, digits=3),
             span(curves.moment_arm, k, 1e3, 3), span(curves.torque_capacity, k)] for k, m in enumerate(curves.muscles)]
    head = (f"joint {curves.joint}: {len(curves.angle)} angles over [{_degrees(curves.angle[0])}, "
            f"{_degrees(curves.angle[-1])}] deg")
    return [head] + columns(["muscle", "path length [m]", "L/L0 [-]", "moment arm [mm]", "torque capacity [N m]"],
                            rows)


def report(limb: Limb, crossings, pose, curves: dict[str, JointCurves], n_warnings: int) -> str:
    """The whole report (module docstring)."""
    s = limb.muscle_set
    lines = [f"limb {limb.model.name}: {limb.urdf}" + (f", muscles {limb.muscle_file}" if s else ", no muscle set"),
             ""]
    lines += body_lines(limb) + [""] + joint_lines(limb, crossings, pose) + [""] + muscle_lines(limb, crossings)
    if curves:
        lines += ["", "curves over each joint's range, the other joints at the pose:"]
        for c in curves.values():
            lines += [""] + curve_lines(c)
    lines += ["", f"{n_warnings} warning{'s' if n_warnings != 1 else ''}"]
    return "\n".join(lines) + "\n"
