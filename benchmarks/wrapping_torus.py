"""Muscle paths over a torus against the same via-point paths and the same paths over a cylinder, per frame:
arm26's triceps through the test torus of tests/test_wrapped_paths_torus.py (OpenSim's tangent cylinder placed by
a quartic's roots per frame, the cylinder's turning added to the gradient), against the same set without wraps and
with arm26's TRI cylinder instead, over an elbow-and-shoulder motion of ``--frames`` frames; alternated, median of
``--repeat``. Prints `name: value` lines (times per frame in µs; the ratios over via points and over the cylinder).

    python benchmarks/wrapping_torus.py [--frames 2000] [--repeat 7]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))    # this checkout's code, not an installed one

from pipeline.multibody.natural_coordinates import load_model  # noqa: E402
from pipeline.musculoskeletal.paths import MusclePaths  # noqa: E402
from tests.test_wrapped_paths import TRI, arm26_set  # noqa: E402
from tests.test_wrapped_paths_torus import TORUS, WRAPPED  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    model = load_model(ROOT / "robots" / "arm26" / "arm26.urdf")
    t = np.linspace(0.0, 2.0, args.frames)
    q = model.q_from_joint_angles({"r_shoulder_elev": 0.4 * np.sin(3 * t), "r_elbow_flex": 1.1 + np.sin(2 * t)})
    qd = np.gradient(q, t, axis=0)
    cases = {"via_points": MusclePaths(model, arm26_set(TORUS, ())),
             "cylinder": MusclePaths(model, arm26_set(TRI, WRAPPED)),
             "torus": MusclePaths(model, arm26_set(TORUS, WRAPPED))}
    times = {name: [] for name in cases}
    for _ in range(args.repeat):
        for name, paths in cases.items():
            t0 = time.perf_counter()
            paths.kinematics(q, qd)
            times[name].append(time.perf_counter() - t0)
    per_frame = {name: 1e6 * np.median(v) / args.frames for name, v in times.items()}
    print(f"frames: {args.frames}")
    for name, value in per_frame.items():
        print(f"{name}.us_per_frame: {value:.3f}")
    print(f"ratio.torus_over_via_points: {per_frame['torus'] / per_frame['via_points']:.2f}")
    print(f"ratio.torus_over_cylinder: {per_frame['torus'] / per_frame['cylinder']:.2f}")


if __name__ == "__main__":
    main()
