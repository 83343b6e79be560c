"""Benchmark: muscle-driven forward dynamics of the verification rig (robots/verification_rig/),
simulated seconds per wall second, beside Pinocchio's ABA integration of the same rig in the
same run (pipeline.multibody.pinocchio_bridge.pinocchio_forward_dynamics, the reference of
tests/test_verification_rig.py: joint space, muscle tensions along paths through Pinocchio's frame
placements, the same activations, scipy integrator and tolerances).

Timed: the integration with output at the study's frames (ours: muscle_forward_dynamics, including the
per-frame muscle quantities; Pinocchio: solve_ivp on (θ, θ̇)), best of ``--repeat``, after the
model, muscles and activation table are loaded. Prints ``name: value`` lines.

With ``opensim`` importable, also arm26 (robots/arm26) with Thelen2003's elastic tendons beside OpenSim 4.6's
Manager in the same run (tests/test_elastic_forward.py): 1 s from the default state at excitation 0.5 on all six
muscles, OpenSim's wrap objects inactive (muscles.toml has none). Timed, medians of ``--repeat`` with the load average
printed before and after: OpenSim's Manager at ``--arm26-accuracy`` and ours (``muscle_forward_dynamics(tendon=
"elastic")``) with LSODA (ELASTIC_INTEGRATOR) and DOP853 at each of ``--arm26-rtol`` (atol = rtol/100), each from
its model loaded to the states at 0.1, 0.25, 0.5 and 1 s; per run its right-hand-side evaluations and wall time per
evaluation (OpenSim: its accepted steps, from its states table, and 5 evaluations a step, RungeKuttaMerson's four
stages and the derivative at the step's end, a lower bound that leaves out rejected steps), its wall time over
OpenSim's, and the errors at those times [rad, m] against OpenSim at accuracy 1e-10 (integrated interval by interval
to those times), and the largest angle error. Then our right-hand side's parts at arm26's default state [µs]: the
paths, the muscles (fiber velocity, tendon force, activation rate), the whole muscle term, the constraint terms Φ, Φq,
ν, γ, the KKT solve.
Then the same run with the wrap objects active on both sides (``arm26_wrapped_*`` lines: OpenSim's arm26.osim as it
is, our muscles_wrapped.toml; tests/test_elastic_forward_wrapped.py), ours with DOP853 only (``--no-wrapped``: not).

    python benchmarks/forward_rig.py [--repeat 3] [--rtol 1e-10] [--max-step 0.005] [--arm26-accuracy 1e-8]
                                     [--arm26-rtol 1e-8 1e-6] [--no-wrapped]
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import os
import statistics
import sys
import time
import timeit
from pathlib import Path

import numpy as np
from scipy.linalg import lapack

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))    # this checkout's code, not an installed one

from muscles import hill  # noqa: E402
from pipeline.analyses.muscle_forward_dynamics import (  # noqa: E402
    ELASTIC_INTEGRATOR,
    ElasticTendonMuscles,
    muscle_forward_dynamics,
)
from pipeline.multibody.constraints import ConstraintSet  # noqa: E402
from pipeline.multibody.loads import Loads  # noqa: E402
from pipeline.multibody.natural_coordinates import load_model  # noqa: E402
from pipeline.multibody.pinocchio_bridge import pinocchio_forward_dynamics  # noqa: E402
from pipeline.musculoskeletal.activation_sources import ActivationSource  # noqa: E402
from pipeline.musculoskeletal.muscle_set import load_muscle_set  # noqa: E402
from pipeline.musculoskeletal.paths import MusclePaths  # noqa: E402
from pipeline.studies.forward import build  # noqa: E402
from pipeline.studies.study_file import load_study  # noqa: E402

STUDY = ROOT / "robots" / "verification_rig" / "cardioid.toml"

ARM26 = ROOT / "robots" / "arm26"
ARM26_TIMES = (0.1, 0.25, 0.5, 1.0)
"""The times [s] at which arm26's states are compared."""
ARM26_JOINTS = (("r_shoulder", "r_shoulder_elev"), ("r_elbow", "r_elbow_flex"))


def line(name: str, value) -> None:
    print(f"{name}: {value:.6g}" if isinstance(value, float) else f"{name}: {value}")


def best(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return min(times), out


def opensim_arm26(osim, accuracy, wrapped=False):
    """OpenSim's arm26 (wrap objects inactive unless ``wrapped``, excitation 0.5 on every muscle) from its default
    state with fibers equilibrated, integrated by the Manager at ``accuracy`` interval by interval: (angles (4, 2)
    [rad], fibers (4, 6) [m], accepted integration steps) at :data:`ARM26_TIMES`."""
    model = osim.Model(str(ARM26 / "arm26.osim"))
    for b in range(model.getBodySet().getSize()):
        wraps = model.getBodySet().get(b).getWrapObjectSet()
        for k in range(wraps.getSize()):
            wraps.get(k).set_active(wrapped)
    controller = osim.PrescribedController()
    muscles = [model.getMuscles().get(i) for i in range(model.getMuscles().getSize())]
    for muscle in muscles:
        controller.addActuator(muscle)
        controller.prescribeControlForActuator(muscle.getName(), osim.Constant(0.5))
    model.addController(controller)
    state = model.initSystem()
    model.equilibrateMuscles(state)
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(accuracy)
    state.setTime(0.0)
    manager.initialize(state)
    angles, fibers = [], []
    coordinates = [model.getCoordinateSet().get(c) for _, c in ARM26_JOINTS]
    for t in ARM26_TIMES:
        state = manager.integrate(t)
        angles.append([c.getValue(state) for c in coordinates])
        fibers.append([osim.Muscle.safeDownCast(m).getFiberLength(state) for m in muscles])
    steps = manager.getStatesTable().getNumRows() - 1      # a row per accepted step, after the initial state's
    return np.array(angles), np.array(fibers), steps


OPENSIM_EVALUATIONS_PER_STEP = 5
"""RungeKuttaMerson (the Manager's default integrator): four derivative stages per attempted step and the derivative
at the accepted step's end (Simbody's RungeKuttaMersonIntegrator)."""


def arm26_paths(muscles="muscles.toml"):
    """(model, its :class:`MusclePaths` of the muscle set ``muscles``, the excitation source: 0.5 on every muscle
    from the activations 0.05 of arm26's default state)."""
    model = load_model(ARM26 / "arm26.urdf")
    paths = MusclePaths(model, load_muscle_set(ARM26 / muscles))
    excitation = ActivationSource(tuple(paths.names), np.array([0.0]), np.full((1, 6), 0.05), "excitation",
                                  np.full((1, 6), 0.5))
    return model, paths, excitation


def ours_arm26(settings, muscles="muscles.toml"):
    """Ours on the same run with the muscle set ``muscles``, elastic tendons: (angles (4, 2) [rad], fibers (4, 6) [m],
    rhs evaluations)."""
    model, paths, excitation = arm26_paths(muscles)
    q0 = model.q_from_joint_angles({c: 0.0 for _, c in ARM26_JOINTS})
    res = muscle_forward_dynamics(ConstraintSet(model, []), paths, excitation, q0, np.zeros_like(q0),
                                  np.array((0.0,) + ARM26_TIMES), loads=Loads(gravity=(0.0, -9.8066, 0.0)),
                                  settings=settings, tendon="elastic")
    return (np.column_stack([res.angles[c][1:] for _, c in ARM26_JOINTS]), res.fibers.length[1:],
            res.n_evaluations)


def load_average_line(name: str) -> None:
    line(name, " ".join(f"{x:.2f}" for x in os.getloadavg()))


def arm26_lines(repeat, accuracy, rtols, wrapped=False):
    """The arm26 lines (module docstring), ``arm26_wrapped_*`` with the wrap objects."""
    import opensim as osim  # optional: only this part needs it

    prefix, muscles = ("arm26_wrapped", "muscles_wrapped.toml") if wrapped else ("arm26", "muscles.toml")
    reference = opensim_arm26(osim, 1e-10, wrapped)
    runs = {"opensim": lambda: opensim_arm26(osim, accuracy, wrapped)}
    for rtol in rtols:
        for method in ("DOP853",) if wrapped else ("LSODA", "DOP853"):
            settings = dataclasses.replace(ELASTIC_INTEGRATOR, method=method, rtol=rtol, atol=1e-2 * rtol)
            runs[f"ours_{method.lower()}_rtol_{rtol:g}"] = lambda settings=settings: ours_arm26(settings, muscles)
    line(f"{prefix}_opensim_accuracy", accuracy)
    load_average_line(f"{prefix}_load_average_before")
    timings, outputs = {name: [] for name in runs}, {}
    for _ in range(repeat):                 # round robin: a change of the machine's load falls on every run alike
        for name, run in runs.items():
            start = time.perf_counter()
            outputs[name] = run()
            timings[name].append(time.perf_counter() - start)
    walls = {}
    for name in runs:
        out = outputs[name]
        walls[name] = statistics.median(timings[name])
        line(f"{prefix}_{name}_wall_s", walls[name])
        if name == "opensim":
            evaluations = OPENSIM_EVALUATIONS_PER_STEP * out[2]
            line(f"{prefix}_opensim_steps", out[2])
            line(f"{prefix}_opensim_rhs_evaluations_at_least", evaluations)
            line(f"{prefix}_opensim_wall_us_per_evaluation_at_most", 1e6 * walls[name] / evaluations)
        else:
            line(f"{prefix}_{name}_rhs_evaluations", out[2])
            line(f"{prefix}_{name}_wall_us_per_evaluation", 1e6 * walls[name] / out[2])
            line(f"{prefix}_{name}_wall_over_opensim", walls[name] / walls["opensim"])
            line(f"{prefix}_{name}_us_per_evaluation_over_opensim_at_least",
                 walls[name] / out[2] / (walls["opensim"] / (OPENSIM_EVALUATIONS_PER_STEP * outputs["opensim"][2])))
        line(f"{prefix}_{name}_max_angle_error_rad", float(np.max(np.abs(out[0] - reference[0]))))
        for k, t in enumerate(ARM26_TIMES):
            for j, (_, coordinate) in enumerate(ARM26_JOINTS):
                line(f"{prefix}_{name}_{coordinate}_error_rad_at_{t:g}s",
                     float(abs(out[0][k, j] - reference[0][k, j])))
            line(f"{prefix}_{name}_max_fiber_error_m_at_{t:g}s", float(np.max(np.abs(out[1][k] - reference[1][k]))))
    load_average_line(f"{prefix}_load_average_after")
    if not wrapped:
        rhs_part_lines(repeat)


def rhs_part_lines(repeat, calls=2000):
    """Our right-hand side's parts at arm26's default state (activations 0.05, fibers in equilibrium, at rest) [µs
    a call, the median of ``repeat`` timings of ``calls`` calls]: the paths, the muscles' fiber and activation rates,
    the whole muscle term (those and the generalised force), the constraint terms, and an LU solve of the KKT matrix
    of Eq. 3.57 as forward_dynamics makes it (LAPACK's dgesv)."""
    model, paths, excitation = arm26_paths()
    muscles = ElasticTendonMuscles(paths, paths.muscle_set.thelen2003_arrays(), excitation)
    cs = ConstraintSet(model, [])
    q = model.q_from_joint_angles({c: 0.0 for _, c in ARM26_JOINTS})
    qd = np.zeros_like(q)
    z = muscles.initial_states(0.0, q, qd)
    n = len(paths.names)
    length = paths.kinematics(q[None]).length[0]
    jacobian = cs.frame_terms(q, qd)[1]
    kkt = np.block([[model.mass_matrix(), jacobian.T], [jacobian, np.zeros((cs.n_rows, cs.n_rows))]])
    rhs = np.ones(len(kkt))
    parts = {"paths": lambda: paths.kinematics(q[None]),
             "fiber_rates": lambda: muscles.rates(z[:n], length, z[n:]),
             "activation_rates": lambda: muscles.rates.activation_derivative(z[n:], z[n:]),
             "muscle_term": lambda: muscles.forces(0.0, q, qd, z),
             "constraint_terms": lambda: cs.frame_terms(q, qd),
             "kkt_solve": lambda: lapack.dgesv(kkt, rhs)}
    for name, part in parts.items():
        seconds = statistics.median(timeit.repeat(part, number=calls, repeat=repeat)) / calls
        line(f"arm26_rhs_{name}_us", 1e6 * seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--rtol", type=float, default=None, help="override the study's rtol = atol")
    parser.add_argument("--max-step", type=float, default=None, help="override the study's max_step [s] (inf: none)")
    parser.add_argument("--arm26-accuracy", type=float, default=1e-8, help="OpenSim's Manager accuracy on arm26")
    parser.add_argument("--arm26-rtol", type=float, nargs="+", default=[1e-8, 1e-6],
                        help="our rtols on arm26 (atol = rtol/100)")
    parser.add_argument("--no-wrapped", action="store_true", help="leave out arm26 with its wrap objects")
    args = parser.parse_args()

    study = load_study(STUDY)
    setup = build(study)
    model, muscle_set, times, source, q0, qd0, loads = (setup.model, setup.muscle_set, setup.times,
                                                         setup.activation, setup.q0, setup.qd0, setup.loads)
    settings = study.integrator
    if args.rtol is not None:
        settings = dataclasses.replace(settings, rtol=args.rtol, atol=args.rtol)
    if args.max_step is not None:
        settings = dataclasses.replace(settings, max_step=args.max_step)
    span = float(times[-1] - times[0])

    def ours():
        return muscle_forward_dynamics(setup.cs, setup.paths, source, q0, qd0, times, loads=loads, settings=settings)

    arrays = hill.muscle_arrays(muscle_set.parameters)

    def tension(t, length, rate):                   # F·cos α along each path [N] (Eq. 2.4)
        L, Ld = arrays.fiber_length(length), arrays.fiber_velocity(rate)
        F = hill.fiber_force(source(t), L, Ld, arrays.L0, arrays.Ldot0, arrays.F0)
        return hill.path_force(F, arrays.pennation)

    def pinocchio():
        return pinocchio_forward_dynamics(model.file, [model.joint_angle(q0, "hinge")],
                                          [model.joint_angle_gradient(q0, "hinge") @ qd0], times,
                                          paths=[[(p.link, p.xyz) for p in m.path] for m in muscle_set.muscles],
                                          tension=tension, gravity=loads.gravity, settings=settings)[:, 0]

    t_ours, res = best(ours, args.repeat)
    t_pin, theta = best(pinocchio, args.repeat)
    line("rig_simulated_s", span)
    line("integrator", settings.method)
    line("rtol", settings.rtol)
    line("max_step_s", settings.max_step)
    line("natural_coordinates_wall_s", t_ours)
    line("natural_coordinates_sim_s_per_wall_s", span / t_ours)
    line("natural_coordinates_rhs_evaluations", res.n_evaluations)
    line("natural_coordinates_us_per_evaluation", 1e6 * t_ours / max(res.n_evaluations, 1))
    line("pinocchio_aba_wall_s", t_pin)
    line("pinocchio_aba_sim_s_per_wall_s", span / t_pin)
    line("speed_ratio_natural_over_pinocchio", t_pin / t_ours)
    line("max_joint_angle_difference_rad", float(np.max(np.abs(res.angles["hinge"] - theta))))
    if importlib.util.find_spec("opensim") is not None:
        arm26_lines(args.repeat, args.arm26_accuracy, args.arm26_rtol)
        if not args.no_wrapped:
            arm26_lines(args.repeat, args.arm26_accuracy, args.arm26_rtol[:1], wrapped=True)


if __name__ == "__main__":
    main()
