"""Benchmark: the elastic-tendon core (muscles/elastic_tendon.py) on arm26's six Thelen2003 muscles, beside OpenSim
4.6 doing the same in the same run.

- ``fiber_velocity_call_us``: one call of ``fiber_velocity(..., check=False)`` for the six muscles (an integrator's
  right-hand side), median over 2000 calls [µs].
- ``equilibrium_*``: the static fiber equilibrium at 256 poses × activations, ours (one vectorised call) and OpenSim's
  (``equilibrateMuscles`` pose by pose, its Python loop included) [s], and their ratio.
- ``relaxation_*``: 0.5 s of fiber dynamics with the arm locked (shoulder 0.4 rad, elbow 1 rad), excitation and
  activation 0.5, fibers started 2–5 % off equilibrium: ours (scipy LSODA on dL/dt) and OpenSim's Manager, both at
  the tolerance ``--accuracy`` [s], their ratio and the largest fiber-length difference [m].

Medians of ``--repeat`` runs. Needs ``opensim``. Prints ``name: value`` lines.

    python benchmarks/elastic_tendon.py [--repeat 5] [--accuracy 1e-8]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import opensim as osim
from scipy.integrate import solve_ivp

from muscles import elastic_tendon as et
from muscles import thelen2003 as th
from muscles.parameters import MuscleParameters

ARM26 = Path(__file__).resolve().parents[1] / "robots" / "arm26" / "arm26.osim"
OFF_EQUILIBRIUM = np.array([0.97, 1.03, 0.98, 1.02, 0.95, 1.05])


def line(name: str, value) -> None:
    print(f"{name}: {value:.6g}" if isinstance(value, float) else f"{name}: {value}")


def median_time(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def our_muscles(muscles) -> th.Thelen2003Arrays:
    """Our arrays of OpenSim's Thelen2003Muscle objects (their properties, read through the API)."""
    params = [MuscleParameters(m.getName(), m.getMaxIsometricForce(), m.getOptimalFiberLength(),
                               m.getTendonSlackLength(), m.getPennationAngleAtOptimalFiberLength(),
                               Ldot0=m.getMaxContractionVelocity() * m.getOptimalFiberLength()) for m in muscles]
    curves = [th.Thelen2003Parameters(**{n: getattr(m, f"get_{n}")() for n in th.PARAMETER_NAMES}) for m in muscles]
    return th.thelen2003_arrays(params, curves)


def locked_arm():
    """(model, state, muscles) of arm26 locked at (0.4, 1.0) rad, excitation 0.5 prescribed, activation 0.5."""
    model = osim.Model(str(ARM26))
    controller = osim.PrescribedController()
    for i in range(6):
        controller.addActuator(model.getMuscles().get(i))
        controller.prescribeControlForActuator(model.getMuscles().get(i).getName(), osim.Constant(0.5))
    model.addController(controller)
    for name, q in (("r_shoulder_elev", 0.4), ("r_elbow_flex", 1.0)):
        model.getCoordinateSet().get(name).setDefaultValue(q)
        model.getCoordinateSet().get(name).setDefaultLocked(True)
    state = model.initSystem()
    muscles = [osim.Thelen2003Muscle.safeDownCast(model.getMuscles().get(i)) for i in range(6)]
    for m in muscles:
        m.setActivation(state, 0.5)
    model.realizePosition(state)
    return model, state, muscles


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--accuracy", type=float, default=1e-8, help="OpenSim's integrator accuracy = our rtol")
    args = parser.parse_args()
    osim.Logger.setLevelString("error")

    # static equilibrium on a grid of poses and activations
    model = osim.Model(str(ARM26))
    state = model.initSystem()
    muscles = [osim.Thelen2003Muscle.safeDownCast(model.getMuscles().get(i)) for i in range(6)]
    ours = our_muscles(muscles)
    coordinates = model.getCoordinateSet()
    grid = [(s, e, a) for s in np.linspace(-0.5, 1.6, 4) for e in np.linspace(0.0, 2.0, 8)
            for a in np.geomspace(0.01, 1.0, 8)]

    def opensim_equilibria():
        out = []
        for shoulder, elbow, a in grid:
            coordinates.get("r_shoulder_elev").setValue(state, shoulder)
            coordinates.get("r_elbow_flex").setValue(state, elbow)
            for m in muscles:
                m.setActivation(state, a)
            model.equilibrateMuscles(state)
            out.append(([m.getLength(state) for m in muscles], [m.getFiberLength(state) for m in muscles]))
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])

    theirs_time, (mtu, theirs) = median_time(opensim_equilibria, args.repeat)
    activation = np.array([a for *_, a in grid])[:, None]
    ours_time, eq = median_time(lambda: et.static_equilibrium(ours, mtu, activation), args.repeat)
    line("equilibrium_poses", len(grid))
    line("equilibrium_ours_s", ours_time)
    line("equilibrium_opensim_s", theirs_time)
    line("equilibrium_ours_over_opensim", ours_time / theirs_time)
    line("equilibrium_max_fiber_length_difference_m", float(np.max(np.abs(eq.fiber_length - theirs))))

    # one right-hand side
    model, state, muscles = locked_arm()
    mtu = np.array([m.getLength(state) for m in muscles])
    start = et.static_equilibrium(ours, mtu, 0.5).fiber_length * OFF_EQUILIBRIUM
    calls = []
    for _ in range(2000):
        t0 = time.perf_counter()
        et.fiber_velocity(ours, start, mtu, 0.5, check=False)
        calls.append(time.perf_counter() - t0)
    line("fiber_velocity_call_us", 1e6 * statistics.median(calls))

    # relaxation with the arm locked
    def opensim_relaxation():
        s = osim.State(state)
        for m, length in zip(muscles, start):
            m.setFiberLength(s, float(length))
        manager = osim.Manager(model)
        manager.setIntegratorAccuracy(args.accuracy)
        s.setTime(0.0)
        manager.initialize(s)
        manager.integrate(0.5)
        table = manager.getStatesTable()
        return np.array(table.getIndependentColumn()), np.column_stack(
            [table.getDependentColumn(f"/forceset/{m.getName()}/fiber_length").to_numpy() for m in muscles])

    def our_relaxation():
        return solve_ivp(lambda _, L: et.fiber_velocity(ours, L, mtu, 0.5, check=False), (0.0, 0.5), start,
                         method="LSODA", rtol=args.accuracy, atol=args.accuracy * 1e-2, dense_output=True)

    theirs_time, (t, theirs) = median_time(opensim_relaxation, args.repeat)
    ours_time, solution = median_time(our_relaxation, args.repeat)
    line("relaxation_ours_s", ours_time)
    line("relaxation_opensim_s", theirs_time)
    line("relaxation_ours_over_opensim", ours_time / theirs_time)
    line("relaxation_right_hand_sides", int(solution.nfev))
    line("relaxation_max_fiber_length_difference_m", float(np.max(np.abs(solution.sol(t).T - theirs))))


if __name__ == "__main__":
    main()
