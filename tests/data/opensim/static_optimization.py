"""Compute the StaticOptimization tables of tests/data/opensim/ with OpenSim 4.6 (``pip install opensim==4.6``).

    python tests/data/opensim/static_optimization.py [problem ...]

OpenSim's AnalyzeTool with StaticOptimization on ``robots/gait2392/subject01_simbody.osim``: the IK of
walk1 low-passed at 6 Hz, its ExternalLoads, t = 0.5–2.0 s (91 frames), activation exponent 2, each
muscle's bounds its control bounds (Thelen2003Muscle: [0.01, 1]), CoordinateActuator reserves of
optimal force 1e6 (costing nothing: free drivers) on the coordinates the muscles need not hold
(``benchmarks/gait.py``: ``opensim_model``, ``analyze_setup``, ``static_optimization``), muscle
physiology on and off:

- ``gait2392_walk1_static_optimization_whole_body_physiology_{on,off}.csv``: all 92 muscles, reserves
  on the six pelvis coordinates only (robots/whole_body/walk*.toml);
- ``gait2392_walk1_static_optimization_right_leg_physiology_{on,off}.csv``: the twelve muscles of
  robots/lower_limb, reserves on every coordinate but knee_angle_r and ankle_angle_r;
- ``gait2392_walk1_static_optimization_right_leg_millard2012_physiology_{on,off}.csv``: the same problem with each
  of the twelve muscles replaced by a Millard2012EquilibriumMuscle of OpenSim 4.6's default properties and curves
  (``millard2012_model.py``: the same five parameters and paths, ignore_tendon_compliance true, control bounds the
  class's [0.01, 1]).

Columns: ``time`` [s], ``solved`` (1, or 0 where OpenSim's optimizer reported "could not find a
solution"; its values there are where it stopped), then each muscle's activation [-].
"""

from __future__ import annotations

import csv
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[2]))

from benchmarks import gait  # noqa: E402
from tests.data.opensim.millard2012_model import millard2012_model  # noqa: E402


def write(path: Path, table, failed: list[float]) -> None:
    names = [n for n in table.names if n != "time"]
    time = np.asarray(table["time"])
    solved = np.array([not any(abs(t - f) < 1e-6 for f in failed) for t in time])
    with path.open("w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["time", "solved", *names])
        for k, t in enumerate(time):
            out.writerow([repr(float(t)), int(solved[k]), *(repr(float(table[n][k])) for n in names)])


def main() -> int:
    problems = {"whole_body": (None, gait.WHOLE_BODY_HELD, False),
                "right_leg": (gait.inverse_names(), ("knee_angle_r", "ankle_angle_r"), False),
                "right_leg_millard2012": (gait.inverse_names(), ("knee_angle_r", "ankle_angle_r"), True)}
    only = set(sys.argv[1:])            # problem names to compute (all when none is given)
    for name, (muscles, held, millard) in problems.items():
        if only and name not in only:
            continue
        for physiology in (True, False):
            work = Path(tempfile.mkdtemp(prefix="opensim_so_"))
            try:
                model_path = gait.opensim_model(work, muscles, held)
                if millard:
                    millard2012_model(model_path, model_path)
                table, failed = gait.static_optimization(gait.analyze_setup(work, "so", True, physiology))
                switch = "on" if physiology else "off"
                target = HERE / f"gait2392_walk1_static_optimization_{name}_physiology_{switch}.csv"
                write(target, table, failed)
                print(f"{target.name}: {len(table['time'])} frames, {len(failed)} not solved {failed}")
            finally:
                shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
