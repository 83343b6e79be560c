"""Benchmark: ``python -m pipeline run`` end to end, as a user runs it, against the bare start of the command.

For each study, the wall time of the whole command (interpreter, imports, set-up, solve, tables,
scene, figures) with ``--plots all`` and ``--plots none``, median of ``--repeat`` runs into a
temporary folder, and its CPU time (user + system: what it costs whatever else the machine
runs); the baseline, in the same run, is ``python -m pipeline --version`` (interpreter
and the command line's own start). Where the time goes: the imports (``python -X importtime``,
summed over the top-level modules, one run), and from the run's ``summary.json`` the set-up and
solve (``solve_time_s``) and the outputs (``wall_time_s − solve_time_s``: tables, scene, figures).

    python benchmarks/command_line.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDIES = {
    "walk": ROOT / "robots" / "lower_limb" / "walk_nonphysiological.toml",   # aim ≤ 1 s with plots
    "hold": ROOT / "robots" / "upper_limb" / "hold_150N.toml",               # aim ≤ 1.5 s with plots
}
AIMS = {"walk": 1.0, "hold": 1.5}


def line(name: str, value) -> None:
    print(f"{name}: {value:.4g}" if isinstance(value, float) else f"{name}: {value}")


def timed(args: list[str]) -> tuple[float, float]:
    """Wall and CPU time [s] of ``python -m pipeline args``, which must succeed (CPU: user + system of the
    child, which other processes on a busy machine do not inflate)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "pipeline", *args], check=True, cwd=ROOT,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def import_time(args: list[str]) -> float:
    """Seconds spent importing modules in one run (``-X importtime``, top-level entries summed)."""
    done = subprocess.run([sys.executable, "-X", "importtime", "-m", "pipeline", *args], check=True, cwd=ROOT,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    total = 0
    for row in done.stderr.splitlines():
        match = re.match(r"import time:\s+\d+ \|\s+(\d+) \| (\S.*)$", row)   # one space: a top-level import
        if match:
            total += int(match[1])
    return total / 1e6


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--plots", nargs="+", choices=("all", "none"), default=["all", "none"],
                        help="the --plots settings to time (default both)")
    args = parser.parse_args(argv)
    base_runs = [timed(["--version"]) for _ in range(args.repeat)]
    base = statistics.median(w for w, _ in base_runs)
    base_cpu = statistics.median(c for _, c in base_runs)
    line("baseline_version_s", base)
    line("baseline_version_cpu_s", base_cpu)
    with tempfile.TemporaryDirectory(prefix="natmus_cli_") as tmp:
        for name, study in STUDIES.items():
            for plots in args.plots:
                out = Path(tmp, f"{name}_{plots}")
                command = ["-q", "run", str(study), "--out", str(out), "--overwrite"]
                command += ["--plots", plots] if plots != "all" else []     # all: the default
                runs = [timed(command) for _ in range(args.repeat)]
                summary = json.loads((out / "summary.json").read_text())
                median = statistics.median(w for w, _ in runs)
                cpu = statistics.median(c for _, c in runs)
                tag = f"{name}_plots_{plots}"
                line(f"{tag}_wall_s", median)
                line(f"{tag}_wall_min_s", min(w for w, _ in runs))
                line(f"{tag}_cpu_s", cpu)
                line(f"{tag}_ratio_to_baseline", median / base)
                line(f"{tag}_cpu_ratio_to_baseline", cpu / base_cpu)
                line(f"{tag}_imports_s", import_time(command))
                line(f"{tag}_setup_and_solve_s", float(summary["solve_time_s"]))
                line(f"{tag}_outputs_s", float(summary["wall_time_s"] - summary["solve_time_s"]))
                if plots == "all":
                    line(f"{tag}_aim_s", AIMS[name])
                    line(f"{tag}_ratio_to_aim", median / AIMS[name])
                    line(f"{tag}_cpu_ratio_to_aim", cpu / AIMS[name])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
