"""The result tables of the studies: which columns each holds, with its unit and meaning.

- ``muscles.csv`` / ``muscles.sto`` (inverse and forward): ``time`` then ``<muscle>.<quantity>`` for
  every quantity of :data:`MUSCLE_QUANTITIES`;
- ``coordinates.csv``: ``<joint>`` [rad] (and ``<joint>_rate`` [rad/s] in forward studies);
- ``reactions.csv`` (inverse): joint reactions, driver efforts and reserves;
- ``joint_moments.csv`` (inverse): per coordinate its generalized force (``.net``, as inverse dynamics
  gives it) and the shares of the muscles, the driver and the reserve; ``inverse_dynamics.sto``, the
  net generalized forces under OpenSim InverseDynamics's column names;
- ``moment_arms.csv`` (inverse): per muscle its moment arm about each joint it crosses;
- ``timeseries.csv`` (isolated): target and delivered force, compartments per fiber type.

SI units, written by :mod:`pipeline.io.tables` (units and descriptions in ``#`` lines).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pipeline.io.tables import Table, write_csv, write_sto

if TYPE_CHECKING:     # annotations only: the isolated study writes its table without a model
    from pipeline.multibody.constraints import ConstraintSet
    from pipeline.multibody.natural_coordinates import Model

MUSCLE_QUANTITIES = {
    "length": ("m", "fiber length L"),
    "velocity": ("m/s", "fiber lengthening rate dL/dt (positive eccentric)"),
    "activation": ("-", "activation a"),
    "excitation": ("-", "neural excitation u held from this frame to the next that carries the activation there "
                        "(inverse activation dynamics, Eq. 2.1 or Thelen2003's; the last frame repeats the one "
                        "before); outside [0, 1] where no physiological excitation reaches the next activation"),
    "force": ("N", "total fiber force F = F_PE + F_CE (Eq. 2.4)"),
    "fhat_ce": ("N", "fresh available contractile force Fhat_CE (thesis: F_L F_V / F0, Eq. 2.7; thelen2003: "
                     "F0 f_L f_V at full activation; with elastic tendons f_V at the muscle's activation), "
                     "along the fiber"),
    "f_ce": ("N", "contractile force F_CE = a RC Fhat_CE (Eq. 2.13)"),
    "f_pe": ("N", "passive force F_PE (thesis Eq. 2.11; thelen2003: F0 f_PE; 0 in OpenSim's semantics)"),
    "MA": ("-", "active motor units, fraction of the muscle"),
    "MR": ("-", "resting motor units"),
    "MF": ("-", "fatigued motor units"),
    "RC": ("-", "residual capacity RC = MA + MR = 1 - MF (Eq. 2.12)"),
    "tendon_force": ("N", "tension along the path, force times the transmission (cos(pennation); 1 in OpenSim's "
                          "semantics without physiology; a millard2012 set in OpenSim's semantics: OpenSim's "
                          "cos of the pennation at the normalised fiber length)"),
    "path_length": ("m", "musculotendon (path) length Lp"),
    "tendon_length": ("m", "tendon length Lp - L cos(pennation) (rigid tendon: the tendon slack length)"),
    "pennation": ("rad", "pennation angle (thesis: constant; thelen2003: fixed-width, asin(L0 sin(alpha0) / L))"),
    "tendon_strain": ("-", "tendon strain l_T / l_Ts - 1 (elastic tendons only)"),
}


def muscle_table(title: str, result, names, n: int | None = None) -> Table:
    """The muscles table of the first ``n`` frames (all by default) of an inverse or forward result
    (:class:`~pipeline.analyses.muscle_inverse_dynamics.MuscleIDResult` or
    :class:`~pipeline.analyses.muscle_forward_dynamics.MuscleForwardResult`: both carry ``time``,
    ``fibers``, ``activation``, ``excitation`` (None: no column), ``force``, ``f_ce``, ``MA``, ``MR``, ``MF``
    and ``rc``)."""
    fib = result.fibers
    values = {"length": fib.length, "velocity": fib.velocity, "activation": result.activation,
              "excitation": result.excitation,
              "force": result.force, "fhat_ce": fib.fhat_ce, "f_ce": result.f_ce, "f_pe": fib.f_pe,
              "tendon_force": result.force * fib.transmission, "path_length": fib.path_length,
              "tendon_length": fib.tendon_length, "pennation": fib.pennation,
              "MA": result.MA, "MR": result.MR, "MF": result.MF, "RC": result.rc,
              "tendon_strain": None if getattr(result, "tendons", None) is None else result.tendons.tendon_strain}
    columns = {"time": np.asarray(result.time[:n], float)}
    units = {"time": "s"}
    desc = {"time": "time"}
    for m, name in enumerate(names):
        for q, (unit, text) in MUSCLE_QUANTITIES.items():
            if values[q] is None:
                continue
            column = f"{name}.{q}"
            columns[column] = np.asarray(values[q])[:n, m]
            units[column] = unit
            desc[column] = f"{name}: {text}"
    return Table(columns, units, desc, f"{title}: muscles")


def write_muscles(folder: Path, table: Table) -> None:
    """``muscles.csv`` and the same as an OpenSim ``muscles.sto``."""
    write_csv(Path(folder, "muscles.csv"), table)
    write_sto(Path(folder, "muscles.sto"), table)


def coordinates_table(title: str, time, angles: dict, rates: dict | None = None) -> Table:
    """Joint angles ``<joint>`` [rad] (and rates ``<joint>_rate`` [rad/s]) over ``time``."""
    cols, units, desc = {"time": np.asarray(time, float)}, {"time": "s"}, {"time": "time"}
    for j, angle in angles.items():
        cols[j], units[j], desc[j] = angle, "rad", f"angle of joint {j}"
        if rates is not None:
            cols[f"{j}_rate"], units[f"{j}_rate"], desc[f"{j}_rate"] = rates[j], "rad/s", f"rate of joint {j}"
    what = "joint angles and rates" if rates is not None else "joint angles"
    return Table(cols, units, desc, f"{title}: {what}")


def reactions_table(title: str, model: Model, cs: ConstraintSet, q: np.ndarray, result, n: int) -> Table:
    """Joint reactions (in ground and in the child link frame) [N], driver efforts [N·m], the pose
    driver's residual force [N] and moment [N·m], and the reserves [N·m] of the first ``n`` frames
    of an inverse result at the coordinates ``q``."""
    cols = {"time": result.time[:n]}
    units = {"time": "s"}
    desc = {"time": "time"}
    lam = result.lam[:n]
    reactions = cs.joint_reactions(q[:n], lam)
    for joint, (force, _moment) in reactions.items():
        R = np.asarray(model.link_rotation(q[:n], model.joint(joint).child)).reshape(n, 3, 3)
        local = np.einsum("nji,nj->ni", R, force)
        for k, axis in enumerate("xyz"):
            cols[f"{joint}.force_{axis}"] = force[:, k]
            units[f"{joint}.force_{axis}"] = "N"
            desc[f"{joint}.force_{axis}"] = f"reaction force of the parent on the child at {joint}, ground {axis}"
        for k, axis in enumerate("xyz"):
            cols[f"{joint}.force_child_{axis}"] = local[:, k]
            units[f"{joint}.force_child_{axis}"] = "N"
            desc[f"{joint}.force_child_{axis}"] = f"same, in the child link frame, {axis}"
    for b in cs.blocks:
        if b.kind == "angle_driver":
            column = f"{b.joint}.driver_torque"
            cols[column] = lam[:, b.slice.start]
            units[column] = "N*m"
            bounded = " (bounded, ±ε)" if b.joint in result.bounded else " (free)"
            desc[column] = f"driver effort at {b.joint}: torque of the parent on the child about the axis{bounded}"
        elif b.kind == "pose_driver":
            link = b.name.removesuffix(".pose_driver")
            effort = lam[:, b.slice]
            for k, (kind, unit) in enumerate((("force", "N"), ("moment", "N*m"))):
                for c, axis in enumerate("xyz"):
                    column = f"{b.name}.{kind}_{axis}"
                    cols[column] = effort[:, 3 * k + c]
                    units[column] = unit
                    desc[column] = (f"residual {kind} of the pose driver on {link}"
                                    f"{' at its frame origin' if kind == 'force' else ''}, ground {axis}")
    for k, joint in enumerate(result.bounded):
        column = f"{joint}.reserve"
        cols[column] = result.reserve[:n, k]
        units[column] = "N*m"
        desc[column] = f"reserve torque at {joint} beyond ε (0 when the muscles hold the joint)"
    return Table(cols, units, desc, f"{title}: reactions")


COORDINATE_FORCE_PARTS = {
    "net": "generalized force of the coordinate, as inverse dynamics gives it (= muscles + driver + reserve)",
    "muscles": "the muscles' share: sum of moment arm times tendon force",
    "driver": "the driver's share (within +-epsilon when bounded)",
    "reserve": "the reserve's share: a bounded driver's effort beyond epsilon",
}
"""The columns ``<coordinate>.<part>`` of ``joint_moments.csv``."""


def coordinate_forces_table(title: str, time, forces: dict) -> Table:
    """``joint_moments.csv``: ``<coordinate>.<part>`` [N*m or N] for every part of :data:`COORDINATE_FORCE_PARTS`
    (``forces``: coordinate → :class:`pipeline.studies.inverse.CoordinateForces`)."""
    cols, units, desc = {"time": np.asarray(time, float)}, {"time": "s"}, {"time": "time"}
    for name, f in forces.items():
        for part, text in COORDINATE_FORCE_PARTS.items():
            column = f"{name}.{part}"
            cols[column], units[column], desc[column] = getattr(f, part), f.unit, f"{name}: {text}"
    return Table(cols, units, desc, f"{title}: generalized forces")


def inverse_dynamics_table(title: str, time, forces: dict) -> Table:
    """``inverse_dynamics.sto``: the net generalized forces under OpenSim InverseDynamics's names,
    ``<coordinate>_moment`` [N*m] and ``<coordinate>_force`` [N]."""
    cols, units, desc = {"time": np.asarray(time, float)}, {"time": "s"}, {"time": "time"}
    for name, f in forces.items():
        column = f"{name}_{'force' if f.unit == 'N' else 'moment'}"
        cols[column], units[column], desc[column] = f.net, f.unit, f"net generalized force of {name}"
    return Table(cols, units, desc, f"{title}: inverse dynamics")


def moment_arms_table(title: str, time, arms: dict) -> Table:
    """``moment_arms.csv``: ``<muscle>.<joint>`` [m], the moment arm −∂Lp/∂θ of each muscle about each joint
    it crosses (``arms``: muscle → joint → (n,) values; as OpenSim's MuscleAnalysis, positive when the
    tension turns the child positively about the axis)."""
    cols, units, desc = {"time": np.asarray(time, float)}, {"time": "s"}, {"time": "time"}
    for muscle, joints in arms.items():
        for joint, values in joints.items():
            column = f"{muscle}.{joint}"
            cols[column], units[column], desc[column] = values, "m", f"moment arm of {muscle} about {joint}"
    return Table(cols, units, desc, f"{title}: moment arms")


def fatigue_timeseries_table(title: str, history, target, delivered, target_load, activation) -> Table:
    """``timeseries.csv`` of the isolated test: target P and delivered force [N], the target load and
    the activation [-], the compartments of the muscle and of each fiber type [-]
    (``history``: :class:`pipeline.studies.isolated.CompartmentHistory`)."""
    MA, MR, MF = history.MA, history.MR, history.MF
    rc = 1.0 - MF.sum(axis=1)
    columns = {"time": history.time, "target_force": target, "delivered_force": delivered,
               "target_load": target_load, "activation": activation, "MA": MA.sum(axis=1),
               "MR": MR.sum(axis=1), "MF": MF.sum(axis=1), "RC": rc}
    units = {"time": "s", "target_force": "N", "delivered_force": "N"}
    descriptions = {
        "time": "time",
        "target_force": "target force P(t) = F0·(mean + amplitude·g(2πt/period)) (Eq. 4.1)",
        "delivered_force": "force of the active motor units, Fhat_CE·ΣMA",
        "target_load": "TL = min(P/Fhat_CE, 1)",
        "activation": "a = min(ΣMA/RC, 1), so that F_CE = a·RC·Fhat_CE (Eq. 2.13)",
        "MA": "active motor units, fraction of the muscle",
        "MR": "resting motor units, fraction of the muscle",
        "MF": "fatigued motor units, fraction of the muscle",
        "RC": "residual capacity MA + MR = 1 − MF (Eq. 2.12)",
    }
    for k, name in enumerate(history.fiber_types):
        rck = MA[:, k] + MR[:, k]
        columns[f"{name}.MA"], columns[f"{name}.MR"], columns[f"{name}.MF"] = MA[:, k], MR[:, k], MF[:, k]
        columns[f"{name}.activation"] = np.divide(MA[:, k], rck, out=np.ones_like(rck), where=rck > 0)
        for q, what in (("MA", "active"), ("MR", "resting"), ("MF", "fatigued")):
            descriptions[f"{name}.{q}"] = f"{what} motor units of fiber type {name}, fraction of the muscle"
        descriptions[f"{name}.activation"] = f"activation of fiber type {name}, MA/(MA + MR)"
    for column in columns:
        units.setdefault(column, "-")
    return Table(columns, units, descriptions, title=title)
