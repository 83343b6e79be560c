"""Benchmark: ``python -m pipeline sweep`` over 200 variants of the upper-limb hold (robots/upper_limb/
hold_150N.toml, frames every 0.01 s: 20 fatigue rates F × 10 flexor strengths), on a local cluster of
one worker and of two, against a shell loop of ``python -m pipeline run`` over the same variants (one
study file and muscle set each, written beforehand), in the same run. Prints ``name: value`` lines.

    python benchmarks/sweep.py [--repeat 3] [--loop-every 10] [--step 0.01]

Timed for the sweep: the whole command as a user runs it (start-up of the cluster, the variants, the
table, the figure), median of ``--repeat`` runs into fresh folders, one worker and two alternated so that
a change in the machine's load falls on both. The loop is measured on a subset, every ``--loop-every``-th
variant (20 of the 200 by default), ``run --plots none`` each (its tables, summary and scene, no figures:
the loop's fastest form, so the ratio is conservative); its per-variant time stands for the 200 variants'
loop, and its throughput (variants per second) is compared with the sweep's on two workers. The CPU time of
each command and of every process it waited for (the cluster's) is printed too, and the machine's load
average: on a shared machine the wall times move with the load, the CPU times much less.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import tomli_w

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))    # this checkout's code, not an installed one

from pipeline.sweeps.sweep_file import load_sweep  # noqa: E402
from pipeline.sweeps.variants import plan_sweep, variant_documents  # noqa: E402

HOLD = ROOT / "robots" / "upper_limb" / "hold_150N.toml"

SWEEP = """title = "200 variants of the hold"
study = "{study}"

[changes]
"time.step" = {step}

[[scale]]
name = "flexors"
muscles = ["BIClong", "BICshort", "BRA", "BRD"]

[grid]
"muscles.defaults.fatigue.F" = {{ start = 0.01, stop = 0.04, count = 20 }}
"scale.flexors" = {{ start = 0.7, stop = 1.0, count = 10 }}
"""


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(command: list[str]) -> tuple[float, float]:
    """The wall time and the CPU time of ``command`` and every process it started and waited for (the
    cluster's nannies and workers) [s]."""
    cpu, started = _children_cpu_s(), time.perf_counter()
    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - started, _children_cpu_s() - cpu


def write_variant_files(plan, folder: Path, every: int) -> list[Path]:
    """A study file and a muscle set per ``every``-th variant, as a user of ``run`` would write them."""
    studies = []
    for variant in plan.variants[::every]:
        document, _, muscles = variant_documents(plan.base, variant)
        where = folder / variant.id
        where.mkdir(parents=True)
        (where / "muscles.toml").write_text(tomli_w.dumps(muscles), encoding="utf-8")
        document = dict(document, urdf=str(HOLD.parent / document["urdf"]), muscles="muscles.toml")
        (where / "study.toml").write_text(tomli_w.dumps(document), encoding="utf-8")
        studies.append(where / "study.toml")
    return studies


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=3, help="sweeps of each size, median reported")
    parser.add_argument("--loop-every", type=int, default=10, help="the loop of run takes every k-th variant")
    parser.add_argument("--step", type=float, default=0.01, help="frame step of the hold [s]")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory(prefix="natmus-sweep-benchmark-") as tmp:
        tmp = Path(tmp)
        sweep = tmp / "sweep.toml"
        sweep.write_text(SWEEP.format(study=HOLD, step=args.step), encoding="utf-8")
        plan = plan_sweep(load_sweep(sweep))
        n = len(plan.variants)
        print(f"load_average_1min_before: {os.getloadavg()[0]:.2f}")
        runs, cpus = {1: [], 2: []}, {1: [], 2: []}
        for k in range(args.repeat):
            for workers in (1, 2):
                wall, cpu = timed([sys.executable, "-m", "pipeline", "-q", "sweep", str(sweep), "--out",
                                   str(tmp / f"out-{workers}-{k}"), "--workers", str(workers)])
                runs[workers].append(wall)
                cpus[workers].append(cpu)
        times = {workers: statistics.median(t) for workers, t in runs.items()}
        cpu = {workers: statistics.median(t) for workers, t in cpus.items()}
        print(f"sweep_variants: {n}")
        for workers, label in ((1, "1_worker"), (2, "2_workers")):
            print(f"sweep_{label}_s: {times[workers]:.2f} (runs: {', '.join(f'{t:.1f}' for t in runs[workers])}; "
                  f"{times[workers] / n:.3f} s per variant)")
            print(f"sweep_{label}_cpu_s: {cpu[workers]:.2f} (the command, its nannies and workers)")
        print(f"sweep_speedup_2_over_1_workers: {times[1] / times[2]:.2f} (aim >= 1.8)")
        print(f"sweep_cpu_2_over_1_workers: {cpu[2] / cpu[1]:.2f} (the work that two workers add: 1.0 is none)")

        studies = write_variant_files(plan, tmp / "studies", args.loop_every)
        loop = " ; ".join(f"{sys.executable} -m pipeline -q run {s} --out {s.parent / 'out'} --plots none"
                          for s in studies)
        loop_s, loop_cpu = timed(["bash", "-c", loop])
        loop_rate, sweep_rate = len(studies) / loop_s, n / times[2]
        print(f"loop_of_run_variants: {len(studies)} of {n} (every {args.loop_every}th; its per-variant time "
              f"stands for all {n})")
        print(f"loop_of_run_s: {loop_s:.2f} ({loop_s / len(studies):.2f} s per variant; {n} variants: "
              f"{n * loop_s / len(studies):.0f} s)")
        print(f"loop_of_run_cpu_s: {loop_cpu:.2f} ({loop_cpu / len(studies):.2f} s per variant)")
        print(f"loop_of_run_variants_per_s: {loop_rate:.3f}")
        print(f"sweep_2_workers_variants_per_s: {sweep_rate:.3f}")
        print(f"sweep_throughput_over_loop: {sweep_rate / loop_rate:.1f} (aim >= 10)")
        print(f"sweep_cpu_per_variant_over_loop: {(loop_cpu / len(studies)) / (cpu[2] / n):.1f} "
              "(the loop's CPU time per variant over the 2-worker sweep's)")
        print(f"load_average_1min_after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
