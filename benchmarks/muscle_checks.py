"""Benchmark: what the argument checks of ``muscles/`` cost. Prints ``name: value`` lines.

    python benchmarks/muscle_checks.py [--runs 7] [--calls 20000]

1. The 150 N hold (``robots/upper_limb/hold_150N.toml``, 7,645 frames, fatigue in the loop), its
   timed part as in ``benchmarks/hold_150N.py`` (set-up, kinematics, the per-frame loop): the loop
   as shipped (``check=False`` on the per-frame fatigue calls) against the same loop with the
   checks forced on, runs interleaved, medians of ``--runs``. (Against main, run
   ``benchmarks/hold_150N.py`` on both trees: there is no check to switch off there.)
2. Micro-benchmarks, µs per call (median of 5 batches of ``--calls``), checked against unchecked,
   on the hold's seven muscles: ``fatigue.advance`` and ``fatigue.residual_capacity`` (with
   ``check=False``), ``activation.activation_step`` (``check=False``), and ``hill.fiber_force``
   against the same formula through :class:`muscles.hill.MuscleArrays` (the unchecked path).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))       # this tree's packages, not an installed copy

from muscles import activation, fatigue, hill  # noqa: E402
from pipeline.analyses import muscle_inverse_dynamics as mid  # noqa: E402
from pipeline.multibody.kinematics import solve_kinematics  # noqa: E402
from pipeline.studies.inverse import build  # noqa: E402
from pipeline.studies.study_file import load_study  # noqa: E402


class _CheckedFatigue:
    """``muscles.fatigue`` with the per-frame calls' ``check=False`` overridden to True."""

    def __getattr__(self, name):
        return getattr(fatigue, name)

    @staticmethod
    def advance(*args, check=True, **kw):
        return fatigue.advance(*args, check=True, **kw)

    @staticmethod
    def residual_capacity(state, check=True):
        return fatigue.residual_capacity(state, check=True)


def hold_seconds(study, checked: bool) -> tuple[float, float | None]:
    """Wall time [s] of set-up, kinematics and the per-frame loop; the failure time [s]."""
    mid.fat = _CheckedFatigue() if checked else fatigue
    try:
        t0 = time.perf_counter()
        setup = build(study)
        kin = solve_kinematics(setup.cs, setup.motion)
        res = mid.muscle_inverse_dynamics(setup.cs, kin, setup.loads, setup.paths, setup.options)
        return time.perf_counter() - t0, (res.failure[0] if res.failure else None)
    finally:
        mid.fat = fatigue


def per_call_us(call, calls: int) -> float:
    """Median over 5 batches of the time of one ``call()`` [µs]."""
    batches = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(calls):
            call()
        batches.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(batches)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=7, help="hold runs per variant")
    parser.add_argument("--calls", type=int, default=20000, help="calls per micro-benchmark batch")
    args = parser.parse_args()

    study = load_study(ROOT / "robots" / "upper_limb" / "hold_150N.toml")
    hold_seconds(study, False)          # imports and caches outside the timing
    times = {False: [], True: []}
    failure = {}
    for _ in range(args.runs):
        for checked in (False, True):
            seconds, failure[checked] = hold_seconds(study, checked)
            times[checked].append(seconds)
    shipped, checked = statistics.median(times[False]), statistics.median(times[True])
    print(f"hold_runs: {args.runs}")
    print(f"hold_failure_time_s: {failure[False]} (checks forced on: {failure[True]})")
    print(f"hold_wall_time_s_median: {shipped:.4f}")
    print(f"hold_wall_time_s_median_checks_forced_on: {checked:.4f}")
    print(f"hold_checks_forced_on_ratio: {checked / shipped:.3f}")

    params = build(study).muscle_set.parameters
    arrays = fatigue.fiber_arrays(params)
    state = fatigue.fresh_state(arrays)
    for _ in range(200):                                    # a partly fatigued state, as in the hold
        state = fatigue.advance(state, 0.3, 0.01, arrays)
    tl = np.full(len(params), 0.3)
    m = hill.muscle_arrays(params)
    L, Ld, a = 1.05 * m.L0, np.full(len(params), -0.1), np.full(len(params), 0.3)
    a_prev = np.full(len(params), 0.2)
    cases = {
        "fatigue_advance": (lambda: fatigue.advance(state, tl, 0.01, arrays),
                            lambda: fatigue.advance(state, tl, 0.01, arrays, check=False)),
        "fatigue_residual_capacity": (lambda: fatigue.residual_capacity(state),
                                      lambda: fatigue.residual_capacity(state, check=False)),
        "activation_step": (lambda: activation.activation_step(a_prev, a, 0.01, 0.015, 0.05),
                            lambda: activation.activation_step(a_prev, a, 0.01, 0.015, 0.05, check=False)),
        "hill_fiber_force": (lambda: hill.fiber_force(a, L, Ld, m.L0, m.Ldot0, m.F0),
                             lambda: m.passive_force(L) + a * m.fhat_ce(L, Ld)),
    }
    for name, (with_checks, without) in cases.items():
        c, u = per_call_us(with_checks, args.calls), per_call_us(without, args.calls)
        print(f"{name}_checked_us: {c:.2f}")
        print(f"{name}_unchecked_us: {u:.2f}")
        print(f"{name}_check_cost_us: {c - u:.2f}")
        print(f"{name}_checked_ratio: {c / u:.2f}")


if __name__ == "__main__":
    main()
