"""Benchmark: the whole upper-limb hold (robots/upper_limb/hold_150N.toml, fatigue in the loop)
with frames every 0.01 s, against scipy's SLSQP (a general SQP like the thesis's DNCONG) on the
very same frame problems, in the same run. Prints ``name: value`` lines.

    python benchmarks/hold_150N.py [--step 0.01] [--slsqp-every 1] [--repeat 3] [--clock wall|cpu]

Timed (best of ``--repeat``, after a warm-up): the study's set-up (files, paths), kinematics and
the per-frame loop (QP + fatigue step), i.e. everything but file output. The per-frame cost by
part (CPU time, best of ``--repeat``) replays the run's frames: the optimizer's update alone,
update + solve (the QP and the solution's unpacking), the exact fatigue step alone over the run's
target loads; the loop's own bookkeeping is what remains of the loop's CPU time. The SLSQP
baseline, under the same BLAS thread limit, solves every ``--slsqp-every``-th frame problem our
run met (same RC), warm-started from the previous SLSQP solution (the fair comparison for a
slowly changing hold), and, on a tenth of those, from its default start (no warm start).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))    # this checkout's code, not an installed one

from muscles import fatigue as fat  # noqa: E402
from pipeline.analyses.muscle_inverse_dynamics import fatigue_steps, muscle_inverse_dynamics  # noqa: E402
from pipeline.blas_threads import limited_blas_threads  # noqa: E402
from pipeline.multibody.kinematics import solve_kinematics  # noqa: E402
from pipeline.optimization.proxsuite_solver import ProblemDefinition, StaticOptimizer  # noqa: E402
from pipeline.optimization.reference_solvers import solve_with_slsqp  # noqa: E402
from pipeline.studies.inverse import build  # noqa: E402
from pipeline.studies.study_file import load_study  # noqa: E402


def best_of(repeat: int, run, clock=time.perf_counter) -> float:
    """The shortest of ``repeat`` times [s] of ``run()`` on ``clock`` (wall by default)."""
    times = []
    for _ in range(repeat):
        t0 = clock()
        run()
        times.append(clock() - t0)
    return min(times)


def part_costs(recorded, setup, kin, steps, repeat: int) -> dict[str, float]:
    """CPU seconds over all frames: update alone, update + solve, and the fatigue step alone (the run's frames),
    and the loop as the run makes it. CPU time: on a shared machine, other processes inflate wall times by
    different amounts at different moments, and the parts are subtracted from the loop."""
    problems = recorded.problems[:recorded.n_solved]
    p0 = problems[0]
    definition = ProblemDefinition(p0.n_q, p0.n_lambda, p0.n_muscles, cost=p0.cost, bounded=p0.bounded,
                                   driver_names=p0.driver_names, epsilon=p0.epsilon, mode=setup.options.mode,
                                   a_min=p0.a_min, a_max=p0.a_max)

    def updates(solve: bool):
        opt = StaticOptimizer(definition)
        for p in problems:
            opt.update(p.Phi_q_T, p.chi, p.b)
            if solve:
                opt.solve()

    params = setup.paths.muscle_set.parameters
    fib = fat.fiber_arrays(params)
    loads = recorded.activation[:recorded.n_solved] * recorded.rc[:recorded.n_solved]

    def fatigue():
        state = fat.fresh_state(fib)
        for f in range(len(loads) - 1):
            state = fat.advance(state, loads[f], steps[f], fib, ceiling=setup.options.ceiling,
                                rest_recovery=setup.options.rest_recovery)

    def loop():
        muscle_inverse_dynamics(setup.cs, kin, setup.loads, setup.paths, setup.options)

    cpu = time.process_time
    with limited_blas_threads():
        return {"update": best_of(repeat, lambda: updates(False), cpu),
                "update_and_solve": best_of(repeat, lambda: updates(True), cpu),
                "fatigue_step": best_of(repeat, fatigue, cpu), "loop": best_of(repeat, loop, cpu)}


def slsqp_times(chosen, n: int, clock):
    """SLSQP's time [s] over the ``chosen`` (problem, our solution) pairs, warm-started, and from its default
    start on a tenth of them, both extrapolated to ``n`` frames; the tenth, and the activation differences."""
    t0 = clock()
    x0 = None
    diffs = []
    for problem, sol in chosen:
        ref = solve_with_slsqp(problem, x0=x0)
        x0 = np.concatenate([ref.lam, ref.a])
        diffs.append(np.max(np.abs(ref.a - sol.a)))
    slsqp = (clock() - t0) * n / max(len(chosen), 1)
    cold_set = chosen[::10]
    t0 = clock()
    for problem, sol in cold_set:
        diffs.append(np.max(np.abs(solve_with_slsqp(problem).a - sol.a)))
    cold = (clock() - t0) * n / max(len(cold_set), 1)
    return slsqp, cold, cold_set, diffs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--step", type=float, default=0.01, help="frame step [s]")
    parser.add_argument("--slsqp-every", type=int, default=1, help="SLSQP on every k-th frame")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs (the best is reported)")
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                        help="time ours and SLSQP by wall clock, or by this process's CPU time (on a busy machine)")
    args = parser.parse_args()
    clock = time.perf_counter if args.clock == "wall" else time.process_time

    study = load_study(ROOT / "robots" / "upper_limb" / "hold_150N.toml")
    study = dataclasses.replace(study, time=dataclasses.replace(study.time, step=args.step))
    build(study)  # warm imports and caches outside the timing

    stages = {}

    def whole():
        t0 = clock()
        setup = build(study)
        t1 = clock()
        kin = solve_kinematics(setup.cs, setup.motion)
        t2 = clock()
        res = muscle_inverse_dynamics(setup.cs, kin, setup.loads, setup.paths, setup.options)
        t3 = clock()
        for key, dt in (("setup", t1 - t0), ("kinematics", t2 - t1), ("frames", t3 - t2)):
            stages[key] = min(stages.get(key, np.inf), dt)
        stages["result"] = (setup, kin, res)

    whole()   # warm-up
    ours = best_of(args.repeat, whole, clock)
    setup, kin, res = stages["result"]
    n = res.n_solved

    recorded = muscle_inverse_dynamics(setup.cs, kin, setup.loads, setup.paths,
                                       dataclasses.replace(setup.options, record_problems=True))
    parts = part_costs(recorded, setup, kin, fatigue_steps(kin.time), args.repeat)
    problems = list(zip(recorded.problems, recorded.solutions, strict=True))
    chosen = problems[:n][:: args.slsqp_every]
    with limited_blas_threads():     # the same BLAS threads as ours (its default two spin and wait on a busy machine)
        slsqp, cold, cold_set, diffs = slsqp_times(chosen, len(problems[:n]), clock)
    us = 1e6 / n
    print(f"frames: {n}")
    print(f"frame_step_s: {args.step}")
    print(f"clock: {args.clock}")
    print(f"failure_time_s: {res.failure[0] if res.failure else None}")
    print(f"wall_time_s: {ours:.4f}")
    print(f"setup_s: {stages['setup']:.4f}")
    print(f"kinematics_s: {stages['kinematics']:.4f}")
    print(f"frames_s: {stages['frames']:.4f}")
    print(f"frames_per_second: {n / ours:.0f}")
    print(f"per_frame_us: {stages['frames'] * us:.1f}")
    print(f"per_frame_cpu_us: {parts['loop'] * us:.1f}")
    print(f"per_frame_update_us: {parts['update'] * us:.1f}")
    print(f"per_frame_qp_solve_and_unpacking_us: {(parts['update_and_solve'] - parts['update']) * us:.1f}")
    print(f"per_frame_fatigue_step_us: {parts['fatigue_step'] * us:.1f}")
    rest = parts["loop"] - parts["update_and_solve"] - parts["fatigue_step"]
    print(f"per_frame_loop_bookkeeping_us: {rest * us:.1f}")
    print(f"slsqp_wall_time_s: {slsqp:.4f}" + ("" if args.slsqp_every == 1 else " (extrapolated)"))
    print(f"slsqp_frames_per_second: {n / slsqp:.0f}")
    print(f"speedup_vs_slsqp: {slsqp / ours:.1f}")
    print(f"slsqp_cold_wall_time_s: {cold:.4f} (extrapolated from {len(cold_set)} frames, default start)")
    print(f"speedup_vs_slsqp_cold: {cold / ours:.1f}")
    print(f"max_activation_difference: {max(diffs):.2e}")


if __name__ == "__main__":
    main()
