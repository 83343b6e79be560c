"""Forward dynamics driven by muscle activations: the thesis's "MOTION" analysis (§3.6, §4.1).

``analysis = "forward"``: the keys are :class:`pipeline.studies.settings.ForwardSettings`
(``docs/study_files.md``). Set-up (:func:`build`: model, muscles, activations, fatigue along them,
loads, initial state: its angles within the joints' URDF limits unless ``[initial] limits = "ignore"``,
and every tendon shorter than its path there),
solve (:func:`pipeline.analyses.muscle_forward_dynamics.muscle_forward_dynamics`),
write: ``summary.json``, ``muscles.csv`` and ``muscles.sto``, ``coordinates.csv`` (``<joint>``
[rad], ``<joint>_rate`` [rad/s]), ``motion.png``, ``scene.json`` and, with ``[cardioid]``,
``cardioid.png``.

A round trip (``[inverse]``, :func:`build_round_trip`) drives the forward run with the excitations (or the
activations) an inverse study solved, read from its results folder, on that study's limb and muscles, with
its gravity, point loads, measured ground reactions (sampled during the run), prescribed base (the floating
joint's pose driver, if any) and, by default, its drivers' efforts as joint torques, from the state of its
kinematics at the first frame; ``round_trip.csv`` compares the joints' angles with the inverse run's input
motion, and the summary gives the largest difference per joint (docs/mso.md).

The summary gives the constraint drift (max |Φ|, max |Φq q̇ − ν| over the frames), the energy
error when no energy enters (every F_CE = 0: then E must stay constant), otherwise the
work–energy balance error max |E − E(0) − W_CE| (W_CE by quadrature of the frames, so bounded by
the frame rate), and with ``[cardioid]`` the loop's largest distance from the F_CE(L, L̇, a) surface:
the muscle forces are recovered from the equations of motion at each frame
(M q̈ + Φqᵀλ − g_ext = Σ d_m F_m, least squares over the muscles), not recomputed.
"""

from __future__ import annotations

import math
import time as clock
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import make_interp_spline

from muscles import hill
from pipeline.analyses.muscle_forward_dynamics import (
    FatigueHistory,
    MuscleForwardResult,
    fatigue_history,
    muscle_forward_dynamics,
)
from pipeline.errors import SolverFailure
from pipeline.io.activations import read_activation_table
from pipeline.io.results_folder import write_summary
from pipeline.io.tables import TIME, Table, read_table, write_csv
from pipeline.multibody.constraints import ConstraintSet, PoseDriver
from pipeline.multibody.kinematics import DriverMotion, solve_kinematics
from pipeline.multibody.loads import Loads
from pipeline.multibody.natural_coordinates import Model, load_model
from pipeline.musculoskeletal.activation_dynamics import muscle_set_dynamics
from pipeline.musculoskeletal.activation_sources import ActivationSource
from pipeline.musculoskeletal.muscle_set import MuscleSet, check_fiber_lengths, load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths
from pipeline.studies import inverse, plots, tables
from pipeline.studies.inputs import (
    frame_bytes,
    frame_times,
    joint_limits,
    limits_fix,
    limits_text,
    link_name,
    outside_limits,
    point_loads,
)
from pipeline.studies.scenes import capsule_shapes, check_meshes, write_model_scene
from pipeline.studies.settings import ForwardSettings, InverseSettings
from pipeline.studies.study_file import load_study


@dataclass(frozen=True)
class ForwardSetup:
    """What :func:`build` makes of a forward study's settings (validated against the model)."""

    model: Model
    cs: ConstraintSet
    muscle_set: MuscleSet
    paths: MusclePaths
    times: np.ndarray
    """The output frames [s]."""
    activation: ActivationSource
    fatigue: FatigueHistory
    """The compartments along the activations (fresh throughout without ``[fatigue] enabled``)."""
    q0: np.ndarray
    qd0: np.ndarray
    """The initial state guesses (made consistent by the integrator)."""
    loads: Loads
    extra_shapes: dict
    """``[[scene.capsule]]`` shapes per link."""
    physiological: bool
    """False: F̂_CE = F0 and F_PE = 0 (the study's ``physiological``, or the inverse study's in a round trip)."""
    round_trip: RoundTrip | None = None
    """What a round trip (``[inverse]``) adds; None otherwise."""
    tendon: str = "rigid"
    """The tendons, "rigid" or "elastic" (the study's ``tendon``, or the inverse study's in a round trip)."""


@dataclass(frozen=True)
class RoundTrip:
    """The inverse run a round trip follows (:func:`build_round_trip`)."""

    inverse_study: Path
    use: str
    """"excitation" or "activation": what drives the forward run."""
    motion: DriverMotion | None
    """The prescribed base's driver (the inverse study's pose driver, as a function of time); None: a fixed base."""
    joint_torques: dict
    """joint → callable(t, q, q̇) → the inverse run's driver effort + reserve [N·m]
    (none with driver_torques = false)."""
    ground_reactions: Callable | None
    """t → the inverse study's measured ground reactions at t; None without [external_loads]."""
    angles: dict
    """joint → (n,) [rad]: the inverse run's input motion at the frames."""
    fatigue: bool
    """True: the muscles fatigue along the inverse run's compartments (its ``[fatigue] enabled``)."""


def _joint_values(study: ForwardSettings, key: str, values: dict[str, float], model: Model) -> dict[str, float]:
    """``values`` (joint → number of ``[initial] key``), the joints checked against the model."""
    for joint in values:
        if joint not in model.moving_joints:
            raise study.error(f"{key}.{joint}", f"joint '{joint}' is not in {model.file.name}",
                              fix="use one of: " + ", ".join(model.moving_joints))
    return values


def _check_initial_limits(study: ForwardSettings, model: Model, angles: dict[str, float]) -> None:
    """Refuse an initial angle [rad] outside its joint's URDF limits (joints not named start at 0)."""
    for joint, limits in joint_limits(model).items():
        value = angles.get(joint, 0.0)
        if outside_limits(np.array([value]), limits).size:
            if joint in study.initial.angles_deg:
                item, given = f"initial.angles_deg.{joint}", f"{study.initial.angles_deg[joint]:g}° ({value:.5g} rad)"
            elif joint in study.initial.angles:
                item, given = f"initial.angles.{joint}", f"{value:.5g} rad"
            else:
                item, given = "initial.angles", f"joint '{joint}' starts at 0 rad (not named)"
            raise study.error(item, f"{given} is outside {limits_text(joint, limits, model)}",
                              fix=limits_fix("initial"))


def _activation_source(study: ForwardSettings, names) -> ActivationSource:
    """a(t) of the muscles ``names`` from ``[activations]``: the table interpolated, or the
    activations its excitations produce (Eq. 2.1)."""
    spec = study.activations
    time, values = read_activation_table(spec.file, names)
    if spec.kind == "activation":
        return ActivationSource(tuple(names), time, values, spec.interpolation)
    if len(time) < 2:
        raise study.error("activations.file", "an excitation table needs at least two rows")
    return ActivationSource.from_excitations(names, time, values, spec.tau_rise, spec.tau_fall, spec.initial)


def _check_elastic_tendons(study: ForwardSettings, muscle_set) -> None:
    """Elastic tendons are Thelen2003's, without fatigue or the cardioid, with each muscle's own activation
    dynamics: refuse what does not fit (one line naming the key)."""
    if muscle_set.model != "thelen2003":
        raise study.error("tendon", f"elastic tendons are Thelen2003's; the muscle set's model is "
                          f"'{muscle_set.model}'",
                          fix='use a muscle set with model = "thelen2003", or tendon = "rigid"')
    for name, given in (("fatigue.enabled", study.fatigue.enabled), ("cardioid", study.cardioid is not None),
                        ("physiological", not study.physiological)):
        if given:
            raise study.error(name, "is not available with elastic tendons", fix=f"remove '{name}' or use rigid "
                              "tendons")
    for name in ("tau_rise", "tau_fall"):
        if name in study.document.get("activations", {}):
            raise study.error(f"activations.{name}", "with elastic tendons each Thelen2003 muscle has its own "
                              "activation time constants (the muscle set's)", fix=f"remove '{name}'")


def build(study: ForwardSettings) -> ForwardSetup:
    """Model, constraints, paths, muscles, activations, fatigue, loads and the initial state (validated); a round
    trip's from its inverse study (:func:`build_round_trip`)."""
    if study.inverse is not None:
        return build_round_trip(study)
    model = load_model(study.urdf)
    check_meshes(model)
    if model.floating_joint is not None:
        raise study.error("urdf", "forward studies need a fixed base",
                          fix="use a URDF whose root link is ground (no floating joint)")
    muscle_set = load_muscle_set(study.muscles) if study.muscle_set is None else study.muscle_set
    if study.tendon == "elastic":
        _check_elastic_tendons(study, muscle_set)
    elif muscle_set.model != "thesis":     # rigid tendons: the thesis's muscle model only
        raise study.error("muscles", f"the muscle set's model is '{muscle_set.model}'; forward studies with rigid "
                          "tendons use the thesis's muscle model",
                          fix='use a muscle set with model = "thesis", or tendon = "elastic"')
    paths = MusclePaths(model, muscle_set)
    times = frame_times(study, bytes_per_frame=frame_bytes(model.n_q, len(muscle_set)))
    source = _activation_source(study, muscle_set.names)
    if study.cardioid is not None and study.cardioid.muscle not in muscle_set.names:
        raise study.error("cardioid.muscle", f"muscle '{study.cardioid.muscle}' is not in the muscle set",
                          fix="use one of: " + ", ".join(muscle_set.names))
    for k, capsule in enumerate(study.scene.capsule):
        link_name(study, f"scene.capsule[{k + 1}].link", capsule.link, model)
    fatigue = fatigue_history(source, muscle_set.parameters, (times[0], times[-1]), step=study.fatigue.step,
                              ceiling=study.fatigue.ceiling, rest_recovery=study.fatigue.rest_recovery,
                              enabled=study.fatigue.enabled)

    angles = dict(_joint_values(study, "initial.angles", study.initial.angles, model))
    angles.update({j: math.radians(v) for j, v in
                   _joint_values(study, "initial.angles_deg", study.initial.angles_deg, model).items()})
    rates = _joint_values(study, "initial.rates", study.initial.rates, model)
    if study.initial.limits == "enforce":
        _check_initial_limits(study, model, angles)
    q0 = model.q_from_joint_angles({j: angles.get(j, 0.0) for j in model.moving_joints})
    qd0 = np.zeros(model.n_q)
    for joint, rate in rates.items():
        qd0 += model.joint_tangent(q0, joint) * rate
    check_fiber_lengths(muscle_set, paths.kinematics(q0).length, times[:1])

    loads = Loads(gravity=study.gravity, point_loads=point_loads(study, model))
    return ForwardSetup(model, ConstraintSet(model, []), muscle_set, paths, times, source, fatigue, q0, qd0, loads,
                        capsule_shapes(study.scene.capsule), study.physiological, tendon=study.tendon)


def _results_table(study: ForwardSettings, name: str) -> Table:
    """``name`` of the round trip's results folder, which must exist."""
    path = study.inverse.results / name
    if not path.is_file():
        raise study.error("inverse.results", f"{path.parent} holds no {name}",
                          fix=f"name the folder a run of {study.inverse.study.name} wrote "
                              "(python -m pipeline run STUDY --out DIR)")
    return read_table(path, allow_nan=True)


def _results_columns(study: ForwardSettings, table: Table, columns, rows) -> np.ndarray:
    """(len(rows), len(columns)) of ``table``, each column required."""
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise study.error("inverse.results", f"{Path(table.source).name} has no column '{missing[0]}'",
                          fix=f"run {study.inverse.study.name} again into that folder with this version of natmus "
                              "(it writes the excitations beside the activations)")
    return np.column_stack([table[c][rows] for c in columns])


def _spline(t: np.ndarray, values: np.ndarray):
    """A cubic spline through (t, values) (linear for fewer than four samples), held beyond the ends."""
    spline = make_interp_spline(t, values, k=3 if len(t) >= 4 else 1)
    return lambda time, q=None, qd=None: float(spline(np.clip(time, t[0], t[-1])))


ROUND_TRIP_MODELS = (("thesis", "thesis", "rigid"), ("thelen2003", "thesis", "elastic"))
"""(muscle model, semantics, tendon) of the inverse studies a round trip follows: those a forward run simulates."""


def build_round_trip(study: ForwardSettings) -> ForwardSetup:
    """A round trip's set-up (``[inverse]``): the inverse study's model, muscles, loads and prescribed base (built
    and checked by :func:`pipeline.studies.inverse.build`), its kinematics' state at the first frame, and the
    excitations or activations (and, with fatigue, the compartments) its run wrote, at its solved frames within
    [start, end]."""
    spec = study.inverse
    inverse_study = load_study(spec.study)
    if not isinstance(inverse_study, InverseSettings):
        raise study.error("inverse.study", f"{spec.study.name} is not an inverse study "
                          f"(analysis = {inverse_study.document.get('analysis')!r})",
                          fix='name a study file with analysis = "inverse"')
    setup = inverse.build(inverse_study)
    if setup.muscle_set is None:
        raise study.error("inverse.study", f"{spec.study.name} has no muscles",
                          fix="name an inverse study with muscles")
    followed = (setup.muscle_set.model, inverse_study.optimization.semantics, inverse_study.tendon)
    if followed not in ROUND_TRIP_MODELS:
        raise study.error("inverse.study", f"{spec.study.name} uses the '{followed[0]}' muscle model with the "
                          f"'{followed[1]}' semantics and {followed[2]} tendons; round trips follow the thesis's model "
                          "with rigid tendons or Thelen2003's with elastic ones, in the thesis's semantics",
                          fix='name an inverse study of a muscle set with model = "thesis" and semantics = "thesis", '
                              'or a thelen2003 set with tendon = "elastic"')
    kin = solve_kinematics(setup.cs, setup.motion)
    names = setup.muscle_set.names
    muscles = _results_table(study, "muscles.csv")
    t_all = muscles[TIME]
    if len(t_all) != len(kin.time) or np.max(np.abs(t_all - kin.time)) > 1e-9 * max(1.0, abs(kin.time[-1])):
        raise study.error("inverse.results", f"{muscles.source} does not hold the frames of {spec.study.name} "
                          f"({len(t_all)} rows, {len(kin.time)} frames)",
                          fix=f"run {spec.study.name} again into that folder, or name the folder its run wrote")
    activation = _results_columns(study, muscles, [f"{m}.activation" for m in names], slice(None))
    solved = np.flatnonzero(np.all(np.isfinite(activation), axis=1))
    lo = -np.inf if spec.start is None else spec.start - 1e-9
    hi = np.inf if spec.end is None else spec.end + 1e-9
    rows = solved[(t_all[solved] >= lo) & (t_all[solved] <= hi)]
    if len(rows) < 2 or np.any(np.diff(rows) != 1):
        raise study.error("inverse" if spec.start is None and spec.end is None else "inverse.start",
                          f"the inverse run solved {len(solved)} frames, {len(rows)} of them within [start, end]"
                          + (" with gaps" if len(rows) >= 2 else ""),
                          fix="choose start and end within the frames it solved "
                              f"({t_all[solved[0]]:.6g}–{t_all[solved[-1]]:.6g} s)" if len(solved) else
                              "make the inverse study solvable first")
    times = t_all[rows]
    a = np.clip(activation[rows], 0.0, 1.0)
    if spec.use == "excitation":
        u = _results_columns(study, muscles, [f"{m}.excitation" for m in names], rows)
        dynamics = muscle_set_dynamics(setup.muscle_set, setup.options.tau_rise, setup.options.tau_fall)
        source = ActivationSource.from_excitations(names, times, u, float(dynamics.tau_rise[0]),
                                                   float(dynamics.tau_fall[0]), a0=a[0])
    else:
        source = ActivationSource(tuple(names), times, a, spec.interpolation)
    if inverse_study.fatigue.enabled:
        MA, MR, MF = (_results_columns(study, muscles, [f"{m}.{c}" for m in names], rows) for c in ("MA", "MR", "MF"))
        fatigue = FatigueHistory(times, MA, MR, MF)
    else:
        fatigue = fatigue_history(source, setup.muscle_set.parameters, (times[0], times[-1]), enabled=False)

    model = setup.model
    poses = inverse.prescribed_base(inverse_study, model)
    cs = ConstraintSet(model, [PoseDriver(link) for link in poses])
    motion = DriverMotion(times, poses=poses, source=str(spec.study)) if poses else None
    torques = {}
    if spec.driver_torques:
        moments = _results_table(study, "joint_moments.csv")
        for joint in model.moving_joints:
            effort = _results_columns(study, moments, [f"{joint}.driver", f"{joint}.reserve"], rows)
            effort = np.nan_to_num(effort).sum(axis=1)
            if np.any(effort != 0.0):
                torques[joint] = _spline(times, effort)
    reactions = None
    if inverse_study.external_loads is not None:
        reactions = inverse.ground_reaction_sampler(inverse_study, model, times)[0]
    loads = Loads(gravity=inverse_study.gravity, point_loads=setup.loads.point_loads)
    first = rows[0]
    angles = {j: np.atleast_1d(model.joint_angle(kin.q[rows], j)) for j in model.moving_joints}
    round_trip = RoundTrip(spec.study, spec.use, motion, torques, reactions, angles, inverse_study.fatigue.enabled)
    return ForwardSetup(model, cs, setup.muscle_set, setup.paths, times, source, fatigue, kin.q[first],
                        kin.qd[first], loads, capsule_shapes(study.scene.capsule),
                        inverse_study.optimization.physiological, round_trip, tendon=inverse_study.tendon)


def solve(study: ForwardSettings, setup: ForwardSetup) -> MuscleForwardResult:
    """The muscle-driven motion at the output frames. A failed integration is a :class:`SolverFailure`
    (nothing is written); a motion along which a tendon becomes as long as its path (the rigid tendon
    would be slack) is refused as the inverse studies refuse it (:func:`check_fiber_lengths`)."""
    trip = setup.round_trip
    driven = {} if trip is None else dict(motion=trip.motion, joint_torques=trip.joint_torques,
                                          ground_reactions=trip.ground_reactions)
    try:
        res = muscle_forward_dynamics(setup.cs, setup.paths, setup.activation, setup.q0, setup.qd0, setup.times,
                                      loads=setup.loads, fatigue=setup.fatigue,
                                      physiological=setup.physiological, settings=study.integrator,
                                      tendon=setup.tendon, **driven)
    except RuntimeError as exc:
        raise SolverFailure(f"{study.file}: integrator: {exc} (check the activations and the initial state, "
                            "or change [integrator] method, rtol or atol)") from None
    check_fiber_lengths(setup.muscle_set, res.fibers.path_length, res.time)
    return res


def recovered_muscle_forces(res: MuscleForwardResult, cs: ConstraintSet, loads: Loads) -> np.ndarray | None:
    """Fiber forces F (n, n_m) [N] recovered from the equations of motion at each frame:
    Σ_m d_m F_m = M q̈ + Φqᵀ λ − g_ext (least squares), None if the directions are dependent."""
    model = cs.model
    D = res.fibers.direction                                       # (n, n_m, n_q)
    lhs = res.qdd @ model.mass_matrix() + np.einsum("nrq,nr->nq", cs.jacobian(res.q), res.lam)
    g_muscle = lhs - loads.generalized_forces(model, res.q)
    out = np.empty(D.shape[:2])
    for f in range(len(res.time)):
        A = D[f].T
        if np.linalg.matrix_rank(A) < A.shape[1]:
            return None
        out[f] = np.linalg.lstsq(A, g_muscle[f], rcond=None)[0]
    return out


def _cardioid_summary(out: Path, study: ForwardSettings, setup: ForwardSetup, res: MuscleForwardResult,
                      muscles) -> dict:
    """cardioid.png (Figure 4.4) and the summary of the loop: its distance from the F_CE(L, L̇, a) surface,
    the ranges it sweeps and how well it closes."""
    name = study.cardioid.muscle
    m = setup.muscle_set.names.index(name)
    p = setup.muscle_set.parameters[m]
    L, Ld = res.fibers.length[:, m], res.fibers.velocity[:, m]
    a, rc = res.activation[:, m], res.rc[:, m]
    forces = recovered_muscle_forces(res, setup.cs, setup.loads)
    if forces is None:
        f_ce_loop, source = res.f_ce[:, m], "recomputed from the state"
    else:
        f_ce_loop, source = forces[:, m] - res.fibers.f_pe[:, m], "recovered from the equations of motion"
    distance = np.abs(f_ce_loop - a * rc * hill.fhat_ce(L, Ld, p.L0, p.Ldot0, p.F0))
    plots.cardioid_figure(out, muscles, p, f_ce_loop, float(distance.max()), study.title)
    k_short = int(np.argmin(Ld))
    return {
        "cardioid_muscle": name,
        "cardioid_force_source": source,
        "loop_surface_distance_max_N": float(distance.max()),
        "loop_length_range_L0": [float(L.min() / p.L0), float(L.max() / p.L0)],
        "loop_velocity_range_Ldot0": [float(Ld.min() / p.Ldot0), float(Ld.max() / p.Ldot0)],
        "loop_force_range_N": [float(f_ce_loop.min()), float(f_ce_loop.max())],
        "loop_largest_shortening_speed_m_s": float(-Ld[k_short]),
        "loop_largest_shortening_time_s": float(res.time[k_short]),
        "loop_closure_length_m": float(abs(L[-1] - L[0])),
        "loop_closure_velocity_m_s": float(abs(Ld[-1] - Ld[0])),
    }


def _round_trip_summary(out: Path, study: ForwardSettings, trip: RoundTrip, res: MuscleForwardResult) -> dict:
    """round_trip.csv (the joints' angles of the inverse run's input motion and of the forward run, and their
    difference) and the summary's figures: the largest difference per joint and over all of them [deg]."""
    columns, units, desc = {TIME: res.time}, {TIME: "s"}, {TIME: "time"}
    for j, reference in trip.angles.items():
        for part, values, text in (("inverse", reference, "the inverse run's input angle"),
                                   ("forward", res.angles[j], "the forward run's angle"),
                                   ("error", res.angles[j] - reference, "forward − inverse")):
            columns[f"{j}.{part}"], units[f"{j}.{part}"], desc[f"{j}.{part}"] = values, "rad", f"{j}: {text}"
    write_csv(Path(out, "round_trip.csv"), Table(columns, units, desc, title=study.title))
    worst = {j: float(np.degrees(np.max(np.abs(res.angles[j] - ref)))) for j, ref in trip.angles.items()}
    return {
        "round_trip_inverse_study": trip.inverse_study.name,
        "round_trip_driver_torques": sorted(trip.joint_torques),
        "round_trip_prescribed_base": trip.motion is not None,
        "round_trip_max_error_deg": worst,
        "round_trip_max_error_deg_all": max(worst.values()) if worst else 0.0,
    }


def run(study: ForwardSettings, out: Path) -> dict:
    """Set up, solve and write the results of a forward study into the folder ``out``; the summary."""
    started = clock.perf_counter()
    setup = build(study)
    res = solve(study, setup)
    solve_time = clock.perf_counter() - started
    model, names, times = setup.model, setup.muscle_set.names, setup.times

    muscles = tables.muscle_table(study.title, res, names)
    coordinates = tables.coordinates_table(study.title, res.time, res.angles, res.rates)
    tables.write_muscles(out, muscles)
    write_csv(Path(out, "coordinates.csv"), coordinates)
    plots.motion_figure(out, coordinates, muscles, model.moving_joints, names, study.title)
    write_model_scene(out, study.title, model, res.time, res.q, setup.loads, names, res.path_points,
                      setup.extra_shapes, setup.muscle_set, res.path_arcs)

    trip = setup.round_trip
    if trip is None:
        spec, fatigue = study.activations, study.fatigue
        kind = spec.kind
        interpolation = spec.interpolation if kind == "activation" else "excitation (held per sample)"
        fatigued, ceiling = fatigue.enabled, fatigue.ceiling if fatigue.enabled else None
    else:
        kind = trip.use
        interpolation = study.inverse.interpolation if kind == "activation" else "excitation (held per sample)"
        fatigued, ceiling = trip.fatigue, None
    summary = {
        "title": study.title,
        "analysis": "forward",
        "study": study.file.name,
        "activation_kind": kind,
        "interpolation": interpolation,
        "physiological": setup.physiological,
        "tendon": setup.tendon,
        "fatigue": fatigued,
        "ceiling": ceiling,
        "integrator": study.integrator.method,
        "rtol": study.integrator.rtol,
        "atol": study.integrator.atol,
        "frames": len(times),
        "first_frame_s": float(times[0]),
        "last_frame_s": float(times[-1]),
        "rhs_evaluations": res.n_evaluations,
        "drift_position_max": float(np.max(res.drift_position)),
        "drift_velocity_max": float(np.max(res.drift_velocity)),
        "no_energy_enters": res.no_energy_enters,
        "energy_error_J": res.energy_error if res.no_energy_enters else None,
        "work_energy_error_J": None if res.no_energy_enters else res.energy_error,
        "energy_range_J": None if res.energy is None else float(np.ptp(res.energy)),
        "contractile_work_J": float(res.active_work[-1]),
    }
    for j in model.moving_joints:
        summary[f"{j}_initial_rad"] = float(res.angles[j][0])
        summary[f"{j}_final_rad"] = float(res.angles[j][-1])
        summary[f"{j}_final_rate_rad_s"] = float(res.rates[j][-1])
        summary[f"{j}_range_rad"] = [float(res.angles[j].min()), float(res.angles[j].max())]
    if study.cardioid is not None:
        summary.update(_cardioid_summary(out, study, setup, res, muscles))
    if trip is not None:
        summary.update(_round_trip_summary(out, study, trip, res))
    summary["solve_time_s"] = solve_time
    summary["wall_time_s"] = clock.perf_counter() - started
    write_summary(out, summary)
    return summary
