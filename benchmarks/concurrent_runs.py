"""Benchmark: two studies at once (two processes) against one alone, with and without the BLAS thread limit.

Each study runs as a user runs it, ``python -m pipeline -q run STUDY --out DIR --plots none``:
first alone (median of ``--repeat``), then two copies started together, each copy's time against
the lone run (aim: within 1.5×). The time is the runner's own (``wall_time_s`` of summary.json:
set-up, solve, outputs), so the interpreter's start does not dilute it. Both with the default
limit (one BLAS thread, :mod:`pipeline.blas_threads`) and with ``NATMUS_BLAS_THREADS=default``
(OpenBLAS's own threads, one per core), where the small solves of two runs fight for the cores.

Studies: the 12-muscle physiological walk (robots/lower_limb/walk.toml, 35 frames with reserves)
and the whole gait2392 walk (92 muscles, imported into a temporary folder as in benchmarks/gait.py).

    python benchmarks/concurrent_runs.py [--repeat 3] [--no-whole]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from gait import whole_model  # noqa: E402

SETTINGS = {"limited": None, "unlimited": "default"}
"""Benchmark label → NATMUS_BLAS_THREADS (None: unset, the default of one thread)."""


def line(name: str, value) -> None:
    print(f"{name}: {value:.4g}" if isinstance(value, float) else f"{name}: {value}")


def start(study: Path, out: Path, threads: str | None) -> subprocess.Popen:
    env = dict(os.environ)
    env.pop("NATMUS_BLAS_THREADS", None)
    if threads is not None:
        env["NATMUS_BLAS_THREADS"] = threads
    return subprocess.Popen([sys.executable, "-m", "pipeline", "-q", "run", str(study), "--out", str(out),
                             "--overwrite", "--plots", "none"], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def runner_time(process: subprocess.Popen, out: Path) -> float:
    """The run's own wall time [s] (summary.json) once ``process`` has finished successfully."""
    if process.wait() != 0:
        raise RuntimeError(f"the run into {out} failed")
    return float(json.loads((out / "summary.json").read_text())["wall_time_s"])


def measure(tag: str, study: Path, tmp: Path, repeat: int) -> None:
    for label, threads in SETTINGS.items():
        alone = statistics.median(runner_time(start(study, tmp / "alone", threads), tmp / "alone")
                                  for _ in range(repeat))
        pairs = []
        for _ in range(repeat):
            outs = (tmp / "first", tmp / "second")
            processes = [start(study, out, threads) for out in outs]
            pairs.append([runner_time(p, out) for p, out in zip(processes, outs, strict=True)])
        first, second = (statistics.median(times) for times in zip(*pairs, strict=True))
        line(f"{tag}_{label}_alone_s", alone)
        line(f"{tag}_{label}_pair_first_s", first)
        line(f"{tag}_{label}_pair_second_s", second)
        line(f"{tag}_{label}_ratio_pair_over_alone", max(first, second) / alone)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-whole", action="store_true", help="skip the whole gait2392 (92 muscles)")
    args = parser.parse_args(argv)
    line("cores", os.cpu_count())
    with tempfile.TemporaryDirectory(prefix="natmus_pair_") as folder:
        tmp = Path(folder)
        measure("walk12", ROOT / "robots" / "lower_limb" / "walk.toml", tmp, args.repeat)
        if not args.no_whole:
            measure("whole92", whole_model(tmp), tmp, args.repeat)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
