"""Benchmark: the gait study (robots/lower_limb/walk*.toml) against OpenSim's StaticOptimization.

With ``--whole-body``: the whole gait2392 (robots/whole_body/walk*.toml, 92 muscles, OpenSim's
semantics) against OpenSim's StaticOptimization of the same problem, physiology on and off.

Ours, for the study's 91 frames (t = 0.5–2.0 s at 60 Hz): study set-up (files, filter,
splines, loads), kinematics, path kinematics and inverse dynamics with muscles (one QP a
frame), each timed after a warm-up run, best of ``--repeat``. Physiological and
non-physiological muscles (§4.4).

OpenSim (only if ``import opensim`` works; ``pip install opensim==4.6``): the scaled
subject01 model reduced to the twelve muscles, a CoordinateActuator reserve of optimal
force 1e6 on every coordinate but knee_angle_r and ankle_angle_r (costing nothing),
StaticOptimization with muscle physiology off and activation exponent 2, through
AnalyzeTool on the same IK file, 6 Hz filter and external loads, t = 0.5–2.0 s (the same
frames). Thelen2003Muscle cannot go below activation 0.01, so our comparison run uses
a_min = 0.01 too. The run is also timed without the analysis (model, states and filter
and a Kinematics analysis only) to split OpenSim's time into set-up and the per-frame optimisation.

Prints ``name: value`` lines.

    python benchmarks/gait.py [--repeat 5] [--no-opensim] [--whole-body]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.analyses.muscle_inverse_dynamics import muscle_inverse_dynamics  # noqa: E402
from pipeline.io.tables import read_table  # noqa: E402
from pipeline.multibody.kinematics import solve_kinematics  # noqa: E402
from pipeline.musculoskeletal.muscle_set import load_muscle_set  # noqa: E402
from pipeline.musculoskeletal.paths import MusclePaths  # noqa: E402
from pipeline.studies import inverse  # noqa: E402
from pipeline.studies.study_file import load_study  # noqa: E402

LIMB = ROOT / "robots" / "lower_limb"
WHOLE = ROOT / "robots" / "whole_body"
GAIT = ROOT / "robots" / "gait2392"
WHOLE_BODY_HELD = ("hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r",
                   "subtalar_angle_r", "mtp_angle_r", "hip_flexion_l", "hip_adduction_l", "hip_rotation_l",
                   "knee_angle_l", "ankle_angle_l", "subtalar_angle_l", "mtp_angle_l", "lumbar_extension",
                   "lumbar_bending", "lumbar_rotation")
"""The coordinates the 92 muscles hold in robots/whole_body (every one but the pelvis's six)."""
START, END = 0.5, 2.0
OPENSIM_MIN_ACTIVATION = 0.01   # Thelen2003Muscle refuses less


def line(name: str, value) -> None:
    print(f"{name}: {value:.6g}" if isinstance(value, float) else f"{name}: {value}")


def ours(study_file: Path, repeat: int, a_min: float | None = None):
    """Best times [s] of each stage and the last result."""
    study = load_study(study_file)
    best = {}
    for _ in range(repeat + 1):         # the first run warms imports and caches up
        t0 = time.perf_counter()
        setup = inverse.build(study)
        t1 = time.perf_counter()
        kin = solve_kinematics(setup.cs, setup.motion)
        t2 = time.perf_counter()
        pk = setup.paths.kinematics(kin.q, kin.qd)
        t3 = time.perf_counter()
        paths = setup.paths
        if a_min is not None:
            paths = MusclePaths(setup.model, setup.muscle_set.with_parameters(a_min=a_min))
        res = muscle_inverse_dynamics(setup.cs, kin, setup.loads, paths, setup.options, path_kinematics=pk)
        t4 = time.perf_counter()
        for key, dt in (("setup", t1 - t0), ("kinematics", t2 - t1), ("paths", t3 - t2), ("qp", t4 - t3),
                        ("compute", t4 - t1)):
            best[key] = min(best.get(key, np.inf), dt)
    return best, setup, kin, res


def opensim_model(work: Path, muscles: list[str] | None = None,
                  held: tuple[str, ...] = ("knee_angle_r", "ankle_angle_r")) -> Path:
    """``work/model.osim``: subject01 with only ``muscles`` (None: all 92) and a CoordinateActuator reserve
    of optimal force 1e6 (costing nothing) on every coordinate not in ``held``; the trial's files beside it."""
    import opensim as osim

    osim.Logger.removeFileSink()        # no opensim.log beside the data files
    model = osim.Model(str(GAIT / "subject01_simbody.osim"))
    if muscles is not None:
        keep = set(muscles)
        forces = model.updForceSet()
        for i in reversed(range(forces.getSize())):
            if forces.get(i).getName() not in keep:
                forces.remove(i)
    coords = model.getCoordinateSet()
    for i in range(coords.getSize()):
        name = coords.get(i).getName()
        if name in held:
            continue
        reserve = osim.CoordinateActuator(name)
        reserve.setName(f"reserve_{name}")
        reserve.setOptimalForce(1e6)
        reserve.setMinControl(-np.inf)
        reserve.setMaxControl(np.inf)
        model.addForce(reserve)
    model.finalizeConnections()
    model.printToXML(str(work / "model.osim"))
    for name in ("subject01_walk1_grf.xml", "subject01_walk1_grf.mot", "subject01_walk1_ik.mot"):
        shutil.copy(GAIT / name, work / name)
    return work / "model.osim"


def analyze_setup(work: Path, name: str, static_optimization: bool, physiology: bool = False) -> Path:
    """An AnalyzeTool setup on ``work/model.osim``: the IK file, 6 Hz, the external loads, t = 0.5–2.0 s,
    with StaticOptimization (exponent 2, muscle physiology on or off) or only a Kinematics analysis."""
    import opensim as osim

    tool = osim.AnalyzeTool()
    tool.setName(name)
    tool.setModelFilename("model.osim")
    tool.setCoordinatesFileName("subject01_walk1_ik.mot")
    tool.setLowpassCutoffFrequency(6.0)
    tool.setExternalLoadsFileName("subject01_walk1_grf.xml")
    tool.setInitialTime(START)
    tool.setFinalTime(END)
    tool.setResultsDir("results")
    if static_optimization:
        so = osim.StaticOptimization()
        so.setStartTime(START)
        so.setEndTime(END)
        so.setUseMusclePhysiology(physiology)
        so.setActivationExponent(2.0)
        so.setUseModelForceSet(True)
        tool.getAnalysisSet().cloneAndAppend(so)
    else:   # AnalyzeTool needs an analysis: the cheapest records the coordinates
        tool.getAnalysisSet().cloneAndAppend(osim.Kinematics())
    path = work / f"setup_{name}.xml"
    tool.printToXML(str(path))
    return path


def opensim_problem(work: Path):
    """The twelve-muscle OpenSim model and AnalyzeTool setups with and without StaticOptimization
    (physiology off)."""
    opensim_model(work, inverse_names())
    return {with_so: analyze_setup(work, "so" if with_so else "bare", with_so) for with_so in (True, False)}


def inverse_names():
    return load_muscle_set(LIMB / "muscles.toml").names


@contextlib.contextmanager
def console_silenced():
    """OpenSim's console output (its C++ logger writes to the process's stdout) sent to /dev/null; the
    log sinks added with ``Logger.addSink`` still receive every message."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def run_opensim(setup: Path) -> float:
    """Run an AnalyzeTool setup from its folder, its console output silenced; its wall time [s]."""
    import opensim as osim

    cwd = os.getcwd()
    os.chdir(setup.parent)
    try:
        with console_silenced():
            tool = osim.AnalyzeTool(str(setup.name))
            t0 = time.perf_counter()
            tool.run()
            return time.perf_counter() - t0
    finally:
        os.chdir(cwd)


FAILED_FRAME = re.compile(r"could not find a solution at time = ([-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)")
"""StaticOptimization's warning for a frame its optimizer did not solve."""


def static_optimization(setup: Path):
    """Run a StaticOptimization setup: its activation table and the times of the frames its optimizer
    could not solve (read from OpenSim's log)."""
    import opensim as osim

    log = osim.StringLogSink()
    osim.Logger.addSink(log)
    try:
        run_opensim(setup)
    finally:
        osim.Logger.removeSink(log)
    name = setup.stem.removeprefix("setup_")
    table = read_table(setup.parent / "results" / f"{name}_StaticOptimization_activation.sto")
    return table, [float(t) for t in FAILED_FRAME.findall(log.getString())]


def whole_body(repeat: int, with_opensim: bool) -> int:
    """The whole gait2392 (robots/whole_body/walk*.toml, OpenSim's semantics) against OpenSim's
    StaticOptimization of all 92 muscles with pelvis reserves, physiology on and off: wall times."""
    for physiology, name in ((True, "walk.toml"), (False, "walk_nonphysiological.toml")):
        tag = f"whole_body_physiology_{'on' if physiology else 'off'}"
        best, _, kin, res = ours(WHOLE / name, repeat)
        ours_wall = best["setup"] + best["compute"]
        line(f"ours_{tag}_frames", len(kin.time))
        line(f"ours_{tag}_reserve_frames", sum(s in ("infeasible", "reserve") for s in res.status))
        for key in ("setup", "kinematics", "paths", "qp"):
            line(f"ours_{tag}_{key}_s", best[key])
        line(f"ours_{tag}_wall_s", ours_wall)
        if not with_opensim:
            continue
        walls = []
        for _ in range(max(1, min(repeat, 3))):
            work = Path(tempfile.mkdtemp(prefix="gait_opensim_"))
            try:
                opensim_model(work, None, WHOLE_BODY_HELD)
                t0 = time.perf_counter()
                _, failed = static_optimization(analyze_setup(work, "so", True, physiology))
                walls.append(time.perf_counter() - t0)
            finally:
                shutil.rmtree(work, ignore_errors=True)
        line(f"opensim_{tag}_wall_s", min(walls))
        line(f"opensim_{tag}_frames_not_solved", len(failed))
        line(f"ratio_{tag}_wall_opensim_over_ours", min(walls) / ours_wall)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-opensim", action="store_true")
    parser.add_argument("--whole-body", action="store_true",
                        help="time the whole gait2392 (robots/whole_body) against OpenSim instead")
    args = parser.parse_args(argv)
    if args.whole_body:
        try:
            import opensim  # noqa: F401
            available = True
        except ImportError:
            available = False
            line("opensim", "not installed (pip install opensim==4.6): comparison skipped")
        return whole_body(args.repeat, available and not args.no_opensim)

    results = {}
    for tag, name in (("physiological", "walk.toml"), ("nonphysiological", "walk_nonphysiological.toml")):
        best, setup, kin, res = ours(LIMB / name, args.repeat)
        n = len(kin.time)
        results[tag] = (setup, kin, res)
        line(f"ours_{tag}_frames", n)
        line(f"ours_{tag}_frames_solved", res.n_solved)
        line(f"ours_{tag}_infeasible_frames", sum(s in ("infeasible", "reserve") for s in res.status))
        for key in ("setup", "kinematics", "paths", "qp", "compute"):
            line(f"ours_{tag}_{key}_s", best[key])
        line(f"ours_{tag}_wall_s", best["setup"] + best["compute"])
        line(f"ours_{tag}_frames_per_s", n / best["compute"])
    best, _, kin, res = ours(LIMB / "walk_nonphysiological.toml", args.repeat, a_min=OPENSIM_MIN_ACTIVATION)
    n = len(kin.time)
    line("ours_compare_a_min", OPENSIM_MIN_ACTIVATION)
    line("ours_compare_compute_s", best["compute"])
    line("ours_compare_wall_s", best["setup"] + best["compute"])

    try:
        import opensim  # noqa: F401
    except ImportError:
        line("opensim", "not installed (pip install opensim==4.6): comparison skipped")
        return 0
    if args.no_opensim:
        return 0
    work = Path(tempfile.mkdtemp(prefix="gait_opensim_"))
    try:
        setups = opensim_problem(work)
        so_wall = min(run_opensim(setups[True]) for _ in range(max(1, min(args.repeat, 3))))
        bare_wall = min(run_opensim(setups[False]) for _ in range(max(1, min(args.repeat, 3))))
        table = read_table(work / "results" / "so_StaticOptimization_activation.sto")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    t_os = table["time"]
    line("opensim_frames", len(t_os))
    line("opensim_frame_times_max_difference_s", float(np.max(np.abs(t_os - kin.time))) if len(t_os) == n
         else float("nan"))
    line("opensim_wall_s", so_wall)
    line("opensim_setup_s", bare_wall)
    line("opensim_static_optimization_s", so_wall - bare_wall)
    line("opensim_frames_per_s", len(t_os) / so_wall)
    line("opensim_so_frames_per_s", len(t_os) / max(so_wall - bare_wall, 1e-9))
    ours_total = best["setup"] + best["compute"]
    line("ratio_wall_opensim_over_ours", so_wall / ours_total)
    line("ratio_per_frame_opensim_so_over_ours_compute", (so_wall - bare_wall) / best["compute"])
    names = inverse_names()
    params = results["nonphysiological"][0].muscle_set.parameters
    rms = {}
    for k, m in enumerate(names):
        ours_a = np.interp(t_os, kin.time, res.activation[:, k])
        rms[m] = float(np.sqrt(np.mean((ours_a - table[m]) ** 2)))
        line(f"activation_rms_difference_{m}", rms[m])
        # our path force is F·cos(pennation) (rigid tendon, constant pennation); OpenSim's a·F0
        scaled = ours_a * np.cos(params[k].pennation)
        line(f"activation_rms_difference_cos_pennation_{m}", float(np.sqrt(np.mean((scaled - table[m]) ** 2))))
    line("activation_rms_difference_max", max(rms.values()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
