"""The table of a joint's curves, ``curves_<joint>.csv``: the joint's angle, then for each muscle that
crosses it ``<muscle>.<quantity>`` for every quantity of :data:`CURVE_QUANTITIES`.

Written by :func:`pipeline.io.tables.write_csv` (SI units and descriptions in ``#`` lines; read back with
:func:`pipeline.io.tables.read_table` or ``pandas.read_csv(f, comment="#")``). Its first column is the
joint's angle, not ``time``: the viewer leaves it out of its time tables.
"""

from __future__ import annotations

import numpy as np

from pipeline.io.tables import Table
from pipeline.musculoskeletal.curves import JointCurves

CURVE_QUANTITIES = {
    "path_length": ("m", "musculotendon (path) length Lp"),
    "fiber_length": ("m", "fiber length L, rigid tendon, in the set's muscle model"),
    "normalized_fiber_length": ("-", "fiber length over the optimal fiber length, L/L0"),
    "pennation": ("rad", "pennation angle alpha (thesis: constant; thelen2003: fixed-width)"),
    "moment_arm": ("m", "moment arm r = -dLp/d(angle) about the joint (OpenSim's sign), the other joints held"),
    "fhat_ce": ("N", "isometric active fiber force at full activation Fhat_CE(L, 0) (thesis: F_L(L), Eq. 2.7; "
                     "thelen2003: F0 f_L(L/L0))"),
    "force_capacity": ("N", "Fhat_CE cos(alpha): the active force at full activation along the path"),
    "torque_capacity": ("N*m", "force_capacity times moment_arm: the moment about the joint at full activation"),
    "f_pe": ("N", "passive fiber force F_PE (thesis Eq. 2.11; thelen2003: F0 f_PE)"),
    "passive_moment": ("N*m", "F_PE cos(alpha) times moment_arm: the moment of the passive force about the joint"),
}
"""The columns of each muscle: unit and meaning."""


def _values(curves: JointCurves) -> dict[str, np.ndarray]:
    return {"path_length": curves.path_length, "fiber_length": curves.fiber_length,
            "normalized_fiber_length": curves.normalized_fiber_length, "pennation": curves.pennation,
            "moment_arm": curves.moment_arm, "fhat_ce": curves.fhat_ce, "force_capacity": curves.force_capacity,
            "torque_capacity": curves.torque_capacity, "f_pe": curves.f_pe, "passive_moment": curves.passive_moment}


def curves_table(curves: JointCurves, title: str) -> Table:
    """The table of ``curves``: ``<joint>`` [rad], then ``<muscle>.<quantity>`` (:data:`CURVE_QUANTITIES`)."""
    pose = ", ".join(f"{j} {np.degrees(a):.6g}°" for j, a in curves.pose.items()) or "none"
    columns = {curves.joint: curves.angle}
    units = {curves.joint: "rad"}
    descriptions = {curves.joint: f"angle of {curves.joint}; the other joints at {pose}"}
    values = _values(curves)
    for m, name in enumerate(curves.muscles):
        for quantity, (unit, text) in CURVE_QUANTITIES.items():
            column = f"{name}.{quantity}"
            columns[column] = values[quantity][:, m]
            units[column] = unit
            descriptions[column] = f"{name}: {text}"
    return Table(columns, units, descriptions, title)


def table_muscles(table: Table) -> list[str]:
    """The muscles of a curves table, in its order."""
    return [c.removesuffix(".path_length") for c in table.names if c.endswith(".path_length")]
