"""Muscle paths over wrapping surfaces against the same via-point paths, per frame: arm26's six muscles
with TRI, TRIlat, TRImed and BRA over its TRI cylinder (or a sphere in its place; the set-up of
tests/test_wrapped_paths.py, restated here: benchmarks do not import tests), the triceps through a torus against
the same three over the cylinder (tests/test_wrapped_paths_torus.py), and arm26 imported from its .osim
with all its wrap objects (two cylinders, two ellipsoids), each against the same set without wraps, over an
elbow-and-shoulder motion of ``--frames`` frames (1: one pose, what forward dynamics asks on every evaluation);
each call repeated to fill about 1000 frames, alternated, median of ``--repeat``. Prints `name: value` lines
(times per frame and per call in µs; the ratios wrapped / via points).

    python benchmarks/wrapping.py [--frames 2000] [--repeat 7]
"""

from __future__ import annotations

import argparse
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))    # this checkout's code, not an installed one

from pipeline.io.osim.limb import import_limb  # noqa: E402
from pipeline.io.osim.reader import read_osim  # noqa: E402
from pipeline.multibody.natural_coordinates import load_model  # noqa: E402
from pipeline.musculoskeletal.muscle_set import muscle_set_from_dict  # noqa: E402
from pipeline.musculoskeletal.paths import MusclePaths  # noqa: E402

TRI = {"name": "TRI", "kind": "cylinder", "link": "r_humerus", "xyz": [0.0028, -0.2919, -0.0069],
       "rotation": [-0.14015, -0.00628319, 0.154985], "radius": 0.016, "length": 0.05}
"""arm26's WrapCylinder TRI (arm26.osim), on the humerus at the elbow."""

BALL = {"name": "ball", "kind": "sphere", "link": "r_humerus", "xyz": [0.0028, -0.2919, -0.0069],
        "rotation": [0.0, 0.0, 0.0], "radius": 0.018}
"""A sphere in TRI's place (no counterpart in arm26)."""

TORUS_INNER, TORUS_OUTER = 0.016, 0.03
TORUS = {"name": "TOR", "kind": "torus", "link": "r_humerus", "xyz": [0.0028 - TORUS_OUTER, -0.2919, -0.0069],
         "rotation": [-np.pi / 2, 0.0, 0.0], "inner_radius": TORUS_INNER, "outer_radius": TORUS_OUTER}
"""[m, rad] The test torus of tests/test_wrapped_paths_torus.py: its axis along the humerus's y, its tube's centre
circle through TRI's centre; the triceps pass through its hole (BRA, in front of the elbow, is left straight)."""

TRICEPS = ("TRIlong", "TRIlat", "TRImed")

WRAPPED = ("TRIlong", "TRIlat", "TRImed", "BRA")


def arm26_set(surface, muscles=WRAPPED):
    """arm26's muscle set (robots/arm26/muscles.toml) with ``surface`` added and wrapped by ``muscles``."""
    data = tomllib.loads((ROOT / "robots" / "arm26" / "muscles.toml").read_text())
    data["surface"] = [surface]
    for m in data["muscle"]:
        if m["name"] in muscles:
            m["wraps"] = [{"surface": surface["name"]}]
    return muscle_set_from_dict(data, "arm26_wrapped.toml")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    model = load_model(ROOT / "robots" / "arm26" / "arm26.urdf")
    t = np.linspace(0.0, 2.0, args.frames)
    q = model.q_from_joint_angles({"r_shoulder_elev": 0.4 * np.sin(3 * t), "r_elbow_flex": 1.1 + np.sin(2 * t)})
    rates = {"r_shoulder_elev": 1.2 * np.cos(3 * t), "r_elbow_flex": 2.0 * np.cos(2 * t)}       # [rad/s]
    qd = sum(model.joint_tangent(q, joint) * rate[:, None] for joint, rate in rates.items())
    calls = max(1, 1000 // args.frames)
    cases = {"via_points": MusclePaths(model, arm26_set(TRI, ())),
             "one_muscle_via_points": MusclePaths(model, arm26_set(TRI, ()).subset(["TRIlat"])),
             "cylinder": MusclePaths(model, arm26_set(TRI)),
             "one_muscle_cylinder": MusclePaths(model, arm26_set(TRI).subset(["TRIlat"])),
             "sphere": MusclePaths(model, arm26_set(BALL)),
             "triceps_cylinder": MusclePaths(model, arm26_set(TRI, TRICEPS)),
             "triceps_torus": MusclePaths(model, arm26_set(TORUS, TRICEPS))}
    osim = read_osim(ROOT / "robots" / "arm26" / "arm26.osim")
    bodies, names = ["base", "r_humerus", "r_ulna_radius_hand"], arm26_set(TRI).names
    cases["osim_via_points"] = MusclePaths(model, import_limb(osim, bodies, names, drop_wrap=True).muscle_set)
    cases["osim_all_wraps"] = MusclePaths(model, import_limb(osim, bodies, names).muscle_set)
    times = {name: [] for name in cases}
    for _ in range(args.repeat):
        for name, paths in cases.items():
            t0 = time.perf_counter()
            for _ in range(calls):
                paths.kinematics(q, qd)
            times[name].append((time.perf_counter() - t0) / calls)
    per_call = {name: 1e6 * np.median(v) for name, v in times.items()}
    per_frame = {name: value / args.frames for name, value in per_call.items()}
    print(f"frames: {args.frames}")
    for name, value in per_frame.items():
        print(f"{name}.us_per_frame: {value:.3f}")
    for name, value in per_call.items():
        print(f"{name}.us_per_call: {value:.1f}")
    print(f"ratio.cylinder_over_via_points: {per_frame['cylinder'] / per_frame['via_points']:.2f}")
    print(f"ratio.sphere_over_via_points: {per_frame['sphere'] / per_frame['via_points']:.2f}")
    print(f"ratio.osim_all_wraps_over_via_points: {per_frame['osim_all_wraps'] / per_frame['osim_via_points']:.2f}")
    print(f"ratio.torus_over_via_points: {per_frame['triceps_torus'] / per_frame['via_points']:.2f}")
    print(f"ratio.torus_over_cylinder: {per_frame['triceps_torus'] / per_frame['triceps_cylinder']:.2f}")
    print(f"ratio.one_muscle_cylinder_over_via_points: "
          f"{per_frame['one_muscle_cylinder'] / per_frame['one_muscle_via_points']:.2f}")


if __name__ == "__main__":
    main()
