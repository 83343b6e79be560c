"""Benchmark: static optimisation with elastic tendons against rigid tendons on the same study, in the same run.

For arm26 (``robots/arm26/so_elastic.toml``: 101 frames, six Thelen2003 muscles) the solve time (kinematics, paths
and every frame's QP; with elastic tendons the QP ↔ equilibrium iterations too), median of ``--repeat`` runs of
each, their ratio, and the iterations per frame (median, largest). The machine's load average is printed beside:
the timings are only comparable within one run.

    python benchmarks/elastic_static_optimization.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time
from pathlib import Path

import numpy as np

from pipeline.studies import inverse
from pipeline.studies.study_file import load_study

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "robots" / "arm26" / "so_elastic.toml"


def line(name: str, value) -> None:
    print(f"{name}: {value:.4g}" if isinstance(value, float) else f"{name}: {value}")


def solve_time(setup) -> tuple[float, object]:
    """Wall time [s] of :func:`pipeline.studies.inverse.solve` on ``setup``, and its result."""
    started = time.perf_counter()
    run = inverse.solve(setup)
    return time.perf_counter() - started, run.result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    study = load_study(STUDY)
    setups = {tendon: inverse.build(dataclasses.replace(study, tendon=tendon)) for tendon in ("rigid", "elastic")}
    times = {tendon: [] for tendon in setups}
    for _ in range(args.repeat):
        for tendon, setup in setups.items():
            seconds, result = solve_time(setup)
            times[tendon].append(seconds)
    medians = {tendon: statistics.median(t) for tendon, t in times.items()}
    line("load_average_1min", os.getloadavg()[0])
    line("frames", len(result.time))
    for tendon, seconds in medians.items():
        line(f"arm26_{tendon}_solve_s", seconds)
    line("arm26_elastic_over_rigid", medians["elastic"] / medians["rigid"])
    line("arm26_elastic_ms_per_frame", 1e3 * medians["elastic"] / len(result.time))
    line("tendon_iterations_median", float(np.median(result.tendon_iterations)))
    line("tendon_iterations_max", int(result.tendon_iterations.max()))


if __name__ == "__main__":
    main()
