"""Inverse dynamics with muscles on a prescribed motion (thesis §3.4–3.5, §4.2–4.4).

``analysis = "inverse"``: the keys are :class:`pipeline.studies.settings.InverseSettings`
(``docs/study_files.md``). Set-up (:func:`build`: model, drivers from constant angles, motion
columns and the floating joint's pose, checked against the joints' URDF limits and the measured
samples (:mod:`pipeline.studies.inputs`), loads, muscle paths, options), solve (:func:`solve`:
kinematics, path kinematics and the fiber lengths they give (a tendon as long as its path is refused
before the first QP: :func:`pipeline.musculoskeletal.muscle_set.check_fiber_lengths`), one QP per
frame), write: ``summary.json``, ``muscles.csv`` and
``muscles.sto``, ``coordinates.csv``, ``reactions.csv``, ``joint_moments.csv`` and
``inverse_dynamics.sto`` (every coordinate's generalized force and its parts: :func:`coordinate_forces`),
``moment_arms.csv`` (:func:`moment_arms`) (:mod:`pipeline.studies.tables`),
``forces.png``, ``activations.png`` and with ``[plots] groups`` ``group_activations.png`` and
``group_forces.png`` (:mod:`pipeline.studies.plots`), and ``scene.json``
(:mod:`pipeline.studies.scenes`).

The summary's ``status`` says how the run ended (:data:`RUN_STATUSES`): every frame solved, stopped
at a frame the muscles cannot hold (a result: ``failure_time_s``, ``failure_reason``), or stopped
at a frame the solvers failed on (not a result: the files hold the frames before it, and
``python -m pipeline run`` exits with :data:`pipeline.errors.EXIT_SOLVER_FAILURE`).
"""

from __future__ import annotations

import math
import time as clock
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from muscles.parameters import ParameterError
from pipeline.analyses.muscle_inverse_dynamics import MuscleIDOptions, MuscleIDResult, muscle_inverse_dynamics
from pipeline.errors import InputError, check_name
from pipeline.io.external_loads import external_force_samplers, read_external_loads_data
from pipeline.io.motion import MeasuredMotion, load_motion
from pipeline.io.results_folder import write_summary
from pipeline.io.tables import TIME, write_csv, write_sto
from pipeline.multibody.constraints import AngleDriver, ConstraintSet, PoseDriver
from pipeline.multibody.kinematics import DriverMotion, KinematicsResult, solve_kinematics
from pipeline.multibody.loads import GroundReaction, Loads
from pipeline.multibody.natural_coordinates import Model, load_model
from pipeline.multibody.rotations import body_fixed_motion
from pipeline.musculoskeletal.activation_dynamics import muscle_set_dynamics
from pipeline.musculoskeletal.muscle_set import MuscleDefinition, MuscleSet, check_fiber_lengths, load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths, PathKinematics
from pipeline.studies import plots, tables
from pipeline.studies.inputs import (
    ROTATION_BEYOND_REACH,
    check_load_window,
    frame_bytes,
    frame_times,
    joint_limits,
    limits_fix,
    limits_text,
    outside_limits,
    point_loads,
)
from pipeline.studies.scenes import check_meshes, write_model_scene
from pipeline.studies.settings import InverseSettings, PoseDriverSettings

CONTACT_FORCE_N = 20.0
"""A ground reaction above this [N] is contact (shaded in the plots)."""

RUN_STATUSES = {
    "completed": "every frame solved (with reserves where the muscles fell short, in reserves mode)",
    "cannot_hold": "stopped at failure_time_s: the muscles cannot hold the load there (strict mode); a result",
    "solver_failure": "stopped at failure_time_s: the solvers failed on that frame (failure_reason); not a result",
}
"""The values of ``status`` in an inverse study's summary, and what each means."""


@dataclass(frozen=True)
class InverseSetup:
    """What :func:`build` makes of an inverse study's settings (validated against the model)."""

    model: Model
    cs: ConstraintSet
    motion: DriverMotion
    loads: Loads
    muscle_set: MuscleSet | None
    paths: MusclePaths | None
    options: MuscleIDOptions
    skipped_loads: tuple[str, ...] = ()
    """The ExternalLoads forces on bodies the model lacks, as "name (body)"."""
    groups: dict[str, tuple[str, ...]] = field(default_factory=dict)
    """``[plots] groups``, checked against the muscle set."""
    pose_coordinates: PoseCoordinates | None = None
    """The floating joint's coordinates, if the model has one."""

    @property
    def names(self) -> list[str]:
        """The muscles (none without a muscle set)."""
        return self.muscle_set.names if self.muscle_set else []


@dataclass(frozen=True)
class InverseRun:
    """A solved study: its set-up, kinematics, path kinematics and the per-frame solution."""

    setup: InverseSetup
    kinematics: KinematicsResult
    path_kinematics: PathKinematics | None
    result: MuscleIDResult


def _measured_motion(study: InverseSettings) -> MeasuredMotion | None:
    """``[motion]``, low-pass filtered as it says."""
    if study.motion is None:
        return None
    measured = load_motion(study.motion.file)
    if study.motion.lowpass_hz > 0:
        try:
            measured = measured.filtered(study.motion.lowpass_hz, method=study.motion.filter)
        except InputError as exc:
            raise study.error("motion.lowpass_hz", exc.problem, exc.fix) from None
    return measured


def _angle_drivers(study: InverseSettings, model: Model, measured: MeasuredMotion | None, times) -> dict:
    """joint → (q, q̇, q̈) per frame of each ``[drivers.<joint>]``: a constant angle or a motion column."""
    unknown = [j for j in study.drivers if j not in model.moving_joints]   # first: a typo also shows as missing
    if unknown:
        raise study.error("drivers", f"unknown joint(s) {', '.join(unknown)} in {model.file.name}",
                          fix="use joints of the URDF: " + ", ".join(model.moving_joints))
    missing = [j for j in model.moving_joints if j not in study.drivers]
    if missing:
        raise study.error("drivers", "no driver for joint(s) " + ", ".join(missing),
                          fix="add a [drivers.<joint>] table with angle_deg, angle or column")
    n = len(times)
    angles = {}
    for joint, driver in study.drivers.items():
        if driver.angle_deg is not None or driver.angle is not None:
            value = math.radians(driver.angle_deg) if driver.angle_deg is not None else driver.angle
            angles[joint] = (np.full(n, value), np.zeros(n), np.zeros(n))
            continue
        if measured is None:
            raise study.error(f"drivers.{joint}", "takes its angle from the motion but the study has no [motion]",
                              fix="add [motion] file = …, or give angle_deg")
        q, qd, qdd = measured.sample(times, [driver.column or joint])
        angles[joint] = (q[:, 0], qd[:, 0], qdd[:, 0])
    _check_limits(study, model, angles, measured, times)
    return angles


def _check_limits(study: InverseSettings, model: Model, angles: dict, measured: MeasuredMotion | None, times) -> None:
    """Refuse driver angles outside their joints' URDF limits (unless ``limits = "ignore"``), and
    whatever ``limits`` says, measured angles in degrees read as radians (:mod:`pipeline.studies.inputs`)."""
    limits = joint_limits(model)
    outside = {}
    for joint in model.moving_joints:
        if joint not in limits:
            continue
        q = angles[joint][0]
        bad = outside_limits(q, limits[joint])
        if not bad.size:
            continue
        outside[joint] = bad
        column = study.drivers[joint].column or joint
        k = int(np.argmax(np.abs(q)))
        if _from_motion(study, joint) and column in measured.read_as_radians and abs(q[k]) > ROTATION_BEYOND_REACH:
            where, fix = measured.read_as_radians[column]
            raise InputError(f"column '{column}' reaches {q[k]:.5g} rad ({q[k] / (2 * math.pi):.3g} turns) at "
                             f"t = {times[k]:.6g} s, far outside {limits_text(joint, limits[joint], model)}: "
                             "these angles are in degrees", file=measured.source, item=where, fix=fix)
    enforced = [j for j in outside if study.drivers[j].limits == "enforce"]
    if not enforced:
        return
    joint, others = enforced[0], enforced[1:]
    driver, bad, q = study.drivers[joint], outside[joint], angles[joint][0]
    also = "" if not others else (f"; {others[0]} also leaves its limits" if len(others) == 1
                                  else f"; {', '.join(others)} also leave theirs")
    fix = limits_fix(f"drivers.{joint}")
    if not _from_motion(study, joint):
        given = f"angle_deg = {driver.angle_deg:g} ({q[0]:.5g} rad)" if driver.angle_deg is not None \
            else f"angle = {driver.angle:g} rad"
        if driver.angle is not None and abs(driver.angle) > math.pi \
                and not outside_limits(np.radians([driver.angle]), limits[joint]).size:
            fix = f"angle is in radians: for {driver.angle:g}° write angle_deg = {driver.angle:g}"
        raise study.error(f"drivers.{joint}", f"{given} is outside {limits_text(joint, limits[joint], model)}{also}",
                          fix=fix)
    column, k = driver.column or joint, int(bad[0])
    if column in measured.read_as_radians and abs(q[k]) > math.pi:
        fix += f"; if the motion is in degrees, {measured.read_as_radians[column][1]}"
    raise study.error(f"drivers.{joint}", f"the motion's column '{column}' is {q[k]:.5g} rad at t = {times[k]:.6g} s, "
                                         f"outside {limits_text(joint, limits[joint], model)} (the first of "
                                         f"{bad.size} frames outside of {len(q)}){also}", fix=fix)


def _from_motion(study: InverseSettings, joint: str) -> bool:
    """Whether the driver of ``joint`` takes its angle from the motion (not a constant)."""
    driver = study.drivers[joint]
    return driver.angle_deg is None and driver.angle is None


@dataclass(frozen=True)
class PoseCoordinates:
    """The floating joint's six coordinates, named after their motion columns (translation, then
    rotation), and per frame the ground direction each moves its link along or about: the link
    origin moves along ``Ro e_k`` with translation k, the link turns about ``Ro h_k`` with rotation k
    (``h_k``: the body-fixed sequence's axes, :func:`pipeline.multibody.rotations.body_fixed_motion`;
    ``Ro``: the joint origin's rotation). The generalized force of a coordinate is the pose driver's
    force (translations) or moment about the link origin (rotations) along its direction."""

    link: str
    names: tuple[str, ...]
    directions: np.ndarray
    """(n_frames, 6, 3): the three translation directions, then the three rotation axes, in ground."""


def _pose_motion(study: InverseSettings, model: Model, joint: str, pose: PoseDriverSettings,
                 measured: MeasuredMotion | None, times):
    """(p, R, v, ω, a, α) of the floating joint's child link frame from motion columns, and its
    :class:`PoseCoordinates`."""
    if measured is None:
        raise study.error(f"pose_drivers.{joint}", "takes its pose from the motion but the study has no [motion]",
                          fix="add [motion] file = …")
    q, qd, qdd = measured.sample(times, list(pose.translation + pose.rotation))
    R, omega, alpha = body_fixed_motion(pose.axes, q[:, 3:], qd[:, 3:], qdd[:, 3:])
    p, v, a = q[:, :3], qd[:, :3], qdd[:, :3]
    # the child link frame is the joint frame: X_link = origin · X(q) (origin constant, in the parent)
    origin = np.asarray(model.joint(joint).origin, float)
    Ro, po = origin[:3, :3], origin[:3, 3]
    n, zero = len(times), np.zeros((len(times), 3))
    axes = [body_fixed_motion(pose.axes, q[:, 3:], np.tile(e, (n, 1)), zero)[1] for e in np.eye(3)]   # h_k
    directions = np.concatenate([np.broadcast_to(Ro.T, (n, 3, 3)), np.stack(axes, axis=1) @ Ro.T], axis=1)
    coordinates = PoseCoordinates(model.joint(joint).child, tuple(pose.translation + pose.rotation), directions)
    return (po + p @ Ro.T, Ro @ R, v @ Ro.T, omega @ Ro.T, a @ Ro.T, alpha @ Ro.T), coordinates


def _pose_drivers(study: InverseSettings, model: Model, measured: MeasuredMotion | None, times
                  ) -> tuple[dict, PoseCoordinates | None]:
    """link → pose per frame of the floating joint's ``[pose_drivers.<joint>]`` (none without one), and its
    :class:`PoseCoordinates`."""
    floating = model.floating_joint
    for joint in study.pose_drivers:
        if joint != floating:
            raise study.error(f"pose_drivers.{joint}", f"'{joint}' is not the floating joint of {model.file.name}",
                              fix=f"use [pose_drivers.{floating}]" if floating else "remove the table")
    if floating is None:
        return {}, None
    if floating not in study.pose_drivers:
        raise study.error("pose_drivers", f"no pose driver for the floating joint '{floating}'",
                          fix=f"add [pose_drivers.{floating}] with translation and rotation columns")
    pose, coordinates = _pose_motion(study, model, floating, study.pose_drivers[floating], measured, times)
    return {model.joint(floating).child: pose}, coordinates


def prescribed_base(study: InverseSettings, model: Model) -> dict[str, Callable]:
    """link → the pose of the floating joint's child link as a function of time (``times`` [s] →
    (p, R, v, ω, a, α), as :class:`pipeline.multibody.kinematics.DriverMotion` takes a callable), from
    ``[pose_drivers]`` and the measured, filtered motion: the prescribed base of a forward run that follows
    this study (a round trip). {} for a model without a floating joint."""
    floating = model.floating_joint
    if floating is None:
        return {}
    pose_settings = study.pose_drivers[floating]
    measured = _measured_motion(study)

    def pose(times):
        return _pose_motion(study, model, floating, pose_settings, measured, np.atleast_1d(times))[0]
    return {model.joint(floating).child: pose}


def ground_reaction_sampler(study: InverseSettings, model: Model, times
                            ) -> tuple[Callable[[np.ndarray], tuple[GroundReaction, ...]], tuple[str, ...]]:
    """The ground reactions of ``[external_loads]`` on the model's links as a function of time (``times``
    [s] → one :class:`GroundReaction` per force, sampled there from the splines of the data, built once),
    and the forces skipped (on bodies the model lacks). ``times``: the frames, which must lie within the
    data. Without ``[external_loads]``: no reactions."""
    if study.external_loads is None:
        return (lambda t: ()), ()
    setup, table = read_external_loads_data(study.external_loads.file)
    check_load_window(study, times, table.column(TIME), table.source)
    samplers = external_force_samplers(setup, table, lowpass_hz=study.external_loads.lowpass_hz or None)
    applied, skipped = [], []
    for spec, sample in zip(setup.forces, samplers):
        if spec.body not in model.link_names:
            skipped.append(f"{spec.name} ({spec.body})")
            continue
        f = sample(times[:1])
        if not f.in_ground:
            raise study.error("external_loads.file", f"{f.name}: force or point expressed in "
                              f"'{f.force_expressed_in}'/'{f.point_expressed_in}'; only ground is supported",
                              fix="express force and point in ground in the ExternalLoads file")
        applied.append((spec.body, sample))
    if not applied:
        raise study.error("external_loads.file", "none of its forces acts on a link of "
                          f"{model.file.name} (skipped: {', '.join(skipped)})",
                          fix="use one of: " + ", ".join(model.link_names))

    def reactions(t) -> tuple[GroundReaction, ...]:
        forces = [(link, sample(t)) for link, sample in applied]
        return tuple(GroundReaction(link, f.force, f.point, f.torque) for link, f in forces)
    return reactions, tuple(skipped)


def _muscle_groups(study: InverseSettings, muscle_set: MuscleSet | None) -> dict[str, tuple[str, ...]]:
    """``[plots] groups``, their muscles checked against the set."""
    groups = study.plots.groups
    if groups and muscle_set is None:
        raise study.error("plots.groups", "needs muscles", fix="add muscles = … or remove [plots] groups")
    for name, members in groups.items():
        check_name(name, file=study.file, item=f"plots.groups {name!r}")
        for m in members:
            if m not in muscle_set.names:
                raise study.error(f"plots.groups.{name}", f"unknown muscle {m!r}",
                                  fix="use muscles of the set: " + ", ".join(muscle_set.names))
    return groups


def study_muscle_set(study: InverseSettings) -> MuscleSet | None:
    """The study's muscle set (its ``muscle_set``, else its file), with ``[optimization] minimum_activation``
    as every muscle's a_min if given."""
    if study.muscles is None:
        return None
    muscle_set = load_muscle_set(study.muscles) if study.muscle_set is None else study.muscle_set
    floor = study.optimization.minimum_activation
    if floor is None:
        return muscle_set
    try:
        return muscle_set.with_parameters(a_min=floor)
    except ParameterError as exc:
        raise study.error("optimization.minimum_activation", f"{exc} in {Path(study.muscles).name}",
                          fix="give a floor at most every muscle's a_max") from None


def _check_activation_dynamics(study: InverseSettings, muscle_set: MuscleSet | None) -> None:
    """Refuse ``[optimization] activation_dynamics = true`` without muscles, and ``tau_rise`` or ``tau_fall``
    for a thelen2003 or millard2012 muscle set (its muscles have their own time constants)."""
    opt = study.optimization
    if muscle_set is None:
        if opt.activation_dynamics:
            raise study.error("optimization.activation_dynamics", "needs muscles",
                              fix="add muscles = …, or remove activation_dynamics")
        return
    if muscle_set.model in ("thelen2003", "millard2012"):
        model = muscle_set.model
        for name in ("tau_rise", "tau_fall"):
            if getattr(opt, name) is not None:
                raise study.error(f"optimization.{name}", f"{Path(study.muscles).name} is a {model} muscle set: "
                                  "each muscle's activation_time_constant and deactivation_time_constant apply",
                                  fix=f"remove {name} (or change the muscles' time constants in their {model} "
                                      "tables)")


def _check_elastic_tendons(study: InverseSettings, muscle_set: MuscleSet | None) -> None:
    """``tendon = "elastic"`` needs a thelen2003 muscle set, the thesis's semantics, the muscles' physiology and no
    fatigue (:mod:`pipeline.analyses.elastic_tendon_frames`): refuse what does not fit, naming the key."""
    if study.tendon != "elastic":
        return
    if muscle_set is None:
        raise study.error("tendon", "elastic tendons need muscles", fix="add muscles = …, or remove tendon")
    if muscle_set.model != "thelen2003":
        raise study.error("tendon", f"elastic tendons are Thelen2003's; {Path(study.muscles).name}'s model is "
                          f"'{muscle_set.model}'",
                          fix='use a muscle set with model = "thelen2003", or tendon = "rigid"')
    opt = study.optimization
    if opt.semantics == "opensim":
        raise study.error("optimization.semantics", "OpenSim's StaticOptimization keeps every tendon rigid "
                          "(calcInextensibleTendonActiveFiberForce), so it has no elastic tendons",
                          fix='use semantics = "thesis" with tendon = "elastic", or tendon = "rigid"')
    if not opt.physiological:
        raise study.error("optimization.physiological", "false is not available with elastic tendons (the tendon "
                          "balances the fiber's force-length-velocity curves)",
                          fix='set physiological = true, or tendon = "rigid"')
    if study.fatigue.enabled:
        raise study.error("fatigue.enabled", "is not available with elastic tendons",
                          fix='set [fatigue] enabled = false, or tendon = "rigid"')


def build(study: InverseSettings) -> InverseSetup:
    """Model, constraints, motion, loads, paths and options of an inverse study (validated).

    Without a muscle set the study is inverse dynamics: no driver is bounded (there are no muscles to
    hold a joint), so every driver takes its joint's generalized force."""
    model = load_model(study.urdf)
    check_meshes(model)
    muscle_set = study_muscle_set(study)
    paths = MusclePaths(model, muscle_set) if muscle_set else None
    measured = _measured_motion(study)
    times = frame_times(study, measured, bytes_per_frame=frame_bytes(model.n_q, len(muscle_set or ())))
    angles = _angle_drivers(study, model, measured, times)
    poses, pose_coordinates = _pose_drivers(study, model, measured, times)
    drivers = [AngleDriver(j) for j in model.moving_joints] + [PoseDriver(link) for link in poses]
    cs = ConstraintSet(model, drivers)
    motion = DriverMotion(times, angles=angles, poses=poses, source=str(study.file))
    reactions, skipped = ground_reaction_sampler(study, model, times)
    ground_reactions = reactions(times)
    loads = Loads(gravity=study.gravity, point_loads=point_loads(study, model), ground_reactions=ground_reactions)
    _check_elastic_tendons(study, muscle_set)
    _check_activation_dynamics(study, muscle_set)
    opt, fatigue = study.optimization, study.fatigue
    bounded = tuple(j for j, d in study.drivers.items() if d.bounded) if muscle_set else ()
    options = MuscleIDOptions(
        cost=opt.cost, epsilon=opt.epsilon, bounded=bounded, physiological=opt.physiological,
        semantics=opt.semantics, mode="reserves" if opt.reserves else "strict",
        fatigue=fatigue.enabled, ceiling=fatigue.ceiling, rest_recovery=fatigue.rest_recovery,
        rate_bounds=opt.activation_dynamics, tau_rise=opt.tau_rise, tau_fall=opt.tau_fall,
        initial_activation=opt.initial_activation, tendon=study.tendon)
    return InverseSetup(model, cs, motion, loads, muscle_set, paths, options, skipped,
                        _muscle_groups(study, muscle_set), pose_coordinates)


def solve(setup: InverseSetup, kinematics: KinematicsResult | None = None,
          path_kinematics: PathKinematics | None = None) -> InverseRun:
    """Kinematics, path kinematics and every frame's inverse dynamics with muscles (no files written).
    ``kinematics`` and ``path_kinematics``: those of this set-up's motion and muscle paths, if computed
    already (a sweep's variants that differ only in muscle parameters share them)."""
    kin = solve_kinematics(setup.cs, setup.motion) if kinematics is None else kinematics
    pk = path_kinematics
    if pk is None and setup.paths:
        pk = setup.paths.kinematics(kin.q, kin.qd)
    if pk is not None:
        check_fiber_lengths(setup.muscle_set, pk.length, kin.time)
    res = muscle_inverse_dynamics(setup.cs, kin, setup.loads, setup.paths, setup.options, path_kinematics=pk)
    return InverseRun(setup, kin, pk, res)


def contact_spans(time, loads: Loads) -> list[tuple[float, float, str]]:
    """Time spans [s] where a ground reaction exceeds :data:`CONTACT_FORCE_N`, per link."""
    spans = []
    for grf in loads.ground_reactions:
        on = np.linalg.norm(np.asarray(grf.force)[:len(time)], axis=1) > CONTACT_FORCE_N
        edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2]):
            spans.append((float(time[a]), float(time[b - 1]), grf.link))
    return spans


def full_activation_times(result: MuscleIDResult, muscle_set: MuscleSet | None) -> dict[str, float | None]:
    """muscle → the first time [s] its activation reaches a_max (None if never)."""
    n = result.n_solved
    full = {}
    for m, p in enumerate(muscle_set.parameters if muscle_set else []):
        hit = np.flatnonzero(result.activation[:n, m] >= p.a_max - 1e-6)
        full[p.name] = float(result.time[hit[0]]) if hit.size else None
    return full


@dataclass(frozen=True)
class CoordinateForces:
    """The generalized force of one coordinate at each solved frame, and its parts (as OpenSim's
    InverseDynamics and the actuators of its StaticOptimization would give them).

    ``net``: what inverse dynamics gives, = ``muscles + driver + reserve``; ``muscles``: Σ_m r_m T_m
    (moment arm −∂Lp/∂θ times tendon force, passive included); ``driver``: the driver's effort, within
    ±ε when bounded; ``reserve``: a bounded driver's effort beyond ε; ``unit``: "N*m" or "N"."""

    net: np.ndarray
    muscles: np.ndarray
    driver: np.ndarray
    reserve: np.ndarray
    unit: str


def _parent_bodies(model: Model) -> dict[int, int]:
    """body → its parent body (−1: ground), from the model's joints."""
    return {j.child_body: j.parent_body for j in model.joints if j.child_body != j.parent_body}


def crossed_joints(model: Model, muscle: MuscleDefinition) -> tuple[str, ...]:
    """The moving joints a muscle crosses, in model order: those with points of its path both in the
    joint's child subtree and outside it."""
    parents = _parent_bodies(model)

    def chain(body: int) -> set[int]:
        out = set()
        while body in parents:
            out.add(body)
            body = parents[body]
        return out

    chains = [chain(model.link_body(p.link)) for p in muscle.path]
    crossed = []
    for name in model.moving_joints:
        below = [model.joint(name).child_body in c for c in chains]
        if any(below) and not all(below):
            crossed.append(name)
    return tuple(crossed)


def _moment_arm_table(run: InverseRun) -> dict[str, np.ndarray]:
    """joint → moment arms −∂Lp/∂θ [m] of every muscle, (n_solved, n_muscles)."""
    n, setup = run.result.n_solved, run.setup
    if setup.paths is None:
        return {}
    return {j: setup.paths.moment_arms(run.kinematics.q, j, run.path_kinematics)[:n] for j in setup.model.moving_joints}


def moment_arms(run: InverseRun, arms: dict[str, np.ndarray] | None = None) -> dict[str, dict[str, np.ndarray]]:
    """muscle → joint it crosses (:func:`crossed_joints`) → moment arm [m] at each solved frame."""
    arms = _moment_arm_table(run) if arms is None else arms
    setup = run.setup
    return {m.name: {j: arms[j][:, k] for j in crossed_joints(setup.model, m)}
            for k, m in enumerate(setup.muscle_set.muscles if setup.muscle_set else ())}


def coordinate_forces(run: InverseRun, arms: dict[str, np.ndarray] | None = None) -> dict[str, CoordinateForces]:
    """coordinate → :class:`CoordinateForces` at each solved frame: every angle-driven joint, then the
    floating joint's six coordinates (the muscles, internal forces, have no share there)."""
    setup, res = run.setup, run.result
    n, eps = res.n_solved, setup.options.epsilon
    arms = _moment_arm_table(run) if arms is None else arms
    tendon = res.force[:n] * res.fibers.transmission[:n] if setup.paths else np.zeros((n, 0))
    out = {}
    for b in setup.cs.blocks:
        if b.kind != "angle_driver":
            continue
        lam = res.lam[:n, b.slice.start]
        muscles = np.einsum("fm,fm->f", arms[b.joint], tendon) if setup.paths else np.zeros(n)
        driver = np.clip(lam, -eps, eps) if b.joint in res.bounded else lam
        out[b.joint] = CoordinateForces(lam + muscles, muscles, driver, lam - driver, "N*m")
    pose = setup.pose_coordinates
    if pose is not None:
        effort = res.lam[:n, setup.cs.block(f"{pose.link}.pose_driver").slice]       # force, moment (ground)
        for k, name in enumerate(pose.names):
            part = effort[:, :3] if k < 3 else effort[:, 3:]
            value = np.einsum("fi,fi->f", part, pose.directions[:n, k])
            out[name] = CoordinateForces(value, np.zeros(n), value, np.zeros(n), "N" if k < 3 else "N*m")
    return out


def _time_constants(setup: InverseSetup) -> list[float] | None:
    """[tau_rise, tau_fall] [s] of a thesis muscle set's activation dynamics (one pair for every muscle); None for a
    thelen2003 or millard2012 set (each muscle's own) or without muscles."""
    if setup.muscle_set is None or setup.muscle_set.model != "thesis":
        return None
    dynamics = muscle_set_dynamics(setup.muscle_set, setup.options.tau_rise, setup.options.tau_fall)
    return [float(dynamics.tau_rise[0]), float(dynamics.tau_fall[0])]


def _unreachable_frames(result: MuscleIDResult) -> int:
    """The solved frames whose excitation to the next frame lies outside [0, 1] (by more than 1e-6): the activations
    no physiological excitation produces (never with activation_dynamics, always possible without)."""
    if result.excitation is None or result.n_solved < 2:
        return 0
    u = result.excitation[:result.n_solved - 1]
    return int(np.count_nonzero(np.any((u < -1e-6) | (u > 1 + 1e-6), axis=1)))


def _tendon_iteration_summary(result: MuscleIDResult) -> dict:
    """With elastic tendons, the QP ↔ equilibrium iterations of the solved frames (median and largest); {}
    otherwise."""
    if result.tendon_iterations is None:
        return {}
    its = result.tendon_iterations[:result.n_solved]
    return {"tendon_iterations_median": float(np.median(its)) if its.size else 0.0,
            "tendon_iterations_max": int(its.max(initial=0))}


def run_status(result: MuscleIDResult) -> str:
    """How the run ended: a key of :data:`RUN_STATUSES`."""
    if result.failure is None:
        return "completed"
    return "solver_failure" if result.solver_failed else "cannot_hold"


def run(study: InverseSettings, out: Path) -> dict:
    """Set up, solve and write the results of an inverse study into the folder ``out``; the summary."""
    started = clock.perf_counter()
    return write_results(study, solve(build(study)), out, started)


def write_results(study: InverseSettings, solved: InverseRun, out: Path, started: float) -> dict:
    """Write the tables, figures, scene and summary of a solved inverse study into the folder ``out``;
    the summary. ``started``: the ``time.perf_counter()`` at which its set-up began."""
    solve_time = clock.perf_counter() - started
    setup = solved.setup
    kin, res, model, loads, options = solved.kinematics, solved.result, setup.model, setup.loads, setup.options
    n, names = res.n_solved, setup.names
    contact = contact_spans(kin.time[:n], loads)
    failure_time = res.failure[0] if res.failure else None

    coordinates = {j: np.atleast_1d(model.joint_angle(kin.q[:n], j)) for j in model.moving_joints}
    write_csv(Path(out, "coordinates.csv"), tables.coordinates_table(study.title, kin.time[:n], coordinates))
    write_csv(Path(out, "reactions.csv"), tables.reactions_table(study.title, model, setup.cs, kin.q, res, n))
    arms = _moment_arm_table(solved)
    forces = coordinate_forces(solved, arms)
    write_csv(Path(out, "joint_moments.csv"), tables.coordinate_forces_table(study.title, kin.time[:n], forces))
    write_sto(Path(out, "inverse_dynamics.sto"), tables.inverse_dynamics_table(study.title, kin.time[:n], forces))
    if names:
        write_csv(Path(out, "moment_arms.csv"),
                  tables.moment_arms_table(study.title, kin.time[:n], moment_arms(solved, arms)))
        muscles = tables.muscle_table(study.title, res, names, n)
        tables.write_muscles(out, muscles)
        plots.muscle_figures(out, muscles, names, study.title, failure_time)
        if setup.groups:
            plots.group_figures(out, muscles, setup.groups, contact, study.title)
    if n:   # a run that fails on its first frame has nothing to play back (tables, plots, summary say why)
        path_kin = solved.path_kinematics
        path_points = [p[:n] for p in path_kin.points] if path_kin else None
        path_arcs = [a[:n] for a in path_kin.arcs] if path_kin else None
        write_model_scene(out, study.title, model, kin.time[:n], kin.q[:n], loads, names, path_points,
                          muscle_set=setup.muscle_set, path_arcs=path_arcs)

    summary = {
        "title": study.title,
        "analysis": "inverse",
        "study": study.file.name,
        "cost": options.cost,
        "epsilon_Nm": options.epsilon,
        "physiological": options.physiological,
        "semantics": options.semantics,
        "tendon": options.tendon,
        "muscle_model": setup.muscle_set.model if setup.muscle_set else None,
        "inverse_dynamics_only": setup.muscle_set is None,
        "fatigue": options.fatigue,
        "ceiling": options.ceiling if options.fatigue else None,
        "bounded_drivers": list(options.bounded),
        "pose_drivers": [b.name for b in setup.cs.blocks if b.kind == "pose_driver"],
        "external_loads_applied": [g.link for g in loads.ground_reactions],
        "external_loads_skipped": list(setup.skipped_loads),
        "contact_spans_s": [list(span) for span in contact],
        "frames": len(kin.time),
        "first_frame_s": float(kin.time[0]),
        "last_frame_s": float(kin.time[-1]),
        "frames_solved": n,
        "status": run_status(res),
        "failure_time_s": failure_time,
        "failure_reason": res.failure[2] if res.failure else None,
        "infeasible_frames": sum(s in ("infeasible", "reserve") for s in res.status),
        "activation_dynamics": options.rate_bounds,
        "activation_time_constants_s": _time_constants(setup),
        "unreachable_excitation_frames": _unreachable_frames(res),
        "full_activation_time_s": full_activation_times(res, setup.muscle_set),
        "max_reserve_Nm": float(np.nanmax(res.reserve[:n])) if res.reserve.size and n else 0.0,
        "qp_iterations_mean": float(np.mean(res.iterations[:n])) if n else 0.0,
        **_tendon_iteration_summary(res),
        "solve_time_s": solve_time,
        "wall_time_s": clock.perf_counter() - started,
    }
    write_summary(out, summary)
    return summary
