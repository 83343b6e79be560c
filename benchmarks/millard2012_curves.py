"""The force capacities of Millard2012 muscles against Thelen2003's, per frame: OpenSim 4.6's default curves of
``--muscles`` muscles (each curve shared, as an import of one model gives) at ``--frames`` random fiber lengths and
velocities, and Thelen2003's closed forms on the same states; median of ``--repeat``. Prints `name: value` lines
(times per call in ms; the ratio Millard2012 / Thelen2003).

    python benchmarks/millard2012_curves.py [--muscles 92] [--frames 91] [--repeat 9]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))    # this checkout's code, not an installed one

from muscles import millard2012, thelen2003  # noqa: E402
from muscles.parameters import MuscleParameters  # noqa: E402


def median_ms(call, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--muscles", type=int, default=92)
    parser.add_argument("--frames", type=int, default=91)
    parser.add_argument("--repeat", type=int, default=9)
    args = parser.parse_args(argv)
    muscles = [MuscleParameters(f"m{k}", 800.0, 0.1, 0.2, 0.2, Ldot0=1.0) for k in range(args.muscles)]
    millard = millard2012.millard2012_parameter_arrays(muscles, [millard2012.Millard2012Parameters()] * len(muscles))
    thelen = thelen2003.thelen2003_arrays(muscles, [thelen2003.Thelen2003Parameters()] * len(muscles))
    rng = np.random.default_rng(0)
    L = rng.uniform(0.06, 0.15, (args.frames, args.muscles))
    Ldot = rng.uniform(-0.5, 0.5, L.shape)
    times = {}
    for name, arrays in (("millard2012", millard), ("thelen2003", thelen)):
        times[name] = median_ms(lambda a=arrays: (a.active_force(L, Ldot), a.passive_force(L)), args.repeat)
        print(f"{name}_active_and_passive_ms: {times[name]:.3f}")
    print(f"millard2012_over_thelen2003: {times['millard2012'] / times['thelen2003']:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
