"""``python -m pipeline sweep SWEEP.toml --out DIR``: the variants of a sweep on a Dask cluster.

By default a local cluster (:class:`dask.distributed.LocalCluster`): one worker process per core this
process may use (``--workers N`` to choose), one thread per worker and one BLAS thread per worker
(Dask's nanny sets ``OMP_NUM_THREADS=1`` and the like before a worker starts, and on any cluster a task
runs inside :func:`pipeline.blas_threads.limited_blas_threads`, as ``run`` does). ``--scheduler
ADDRESS`` connects to a running cluster instead, on the same code path: the variants are grouped into
tasks (:func:`batches`), submitted with ``Client.submit`` and gathered with ``as_completed``; Dask does
the scheduling. The workers of such a cluster must import the same natmus and, with ``--folders``,
write to DIR (a shared file system).

SIGINT, SIGTERM and SIGHUP stop the sweep: the table keeps every variant finished, the cluster is
closed, and the command exits with 128 + the signal's number; the same command goes on from there.
"""

from __future__ import annotations

import logging
import math
import os
import signal
import sys
import time
from collections import Counter
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from dask.distributed import Client, LocalCluster, as_completed

from pipeline import progress
from pipeline.blas_threads import blas_thread_limit
from pipeline.errors import InputError, terminations_handled_by
from pipeline.io.tables import one_line
from pipeline.sweeps.sweep_file import load_sweep
from pipeline.sweeps.sweep_folder import SweepFolder
from pipeline.sweeps.variants import SweepPlan, Variant, plan_sweep
from pipeline.sweeps.worker import run_batch

TASKS_PER_WORKER = 25
"""With ``batch = 0``, variants are grouped so that each worker gets about this many tasks (a short tail
at the end, few round trips for small variants) …"""
MAX_BATCH = 64
"""… and at most this many variants in one task."""
CONNECT_TIMEOUT_S = 10.0
"""How long ``--scheduler`` waits for the scheduler, and for its first worker [s]."""

NO_DASHBOARD = {"dashboard_address": ":0", "scheduler_kwargs": {"dashboard": False}}
"""A local cluster without a dashboard, its scheduler's HTTP server on a free port (Dask's default 8787,
taken by another cluster, gives a warning on stderr)."""


class SweepInterrupted(BaseException):
    """A termination signal arrived: the sweep stops, its table kept."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _interrupt(signum, frame):
    raise SweepInterrupted(signum)


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity), the default size of the local cluster."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:           # not on Linux
        return os.cpu_count() or 1


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A Dask client of a new local cluster of ``workers`` processes (default :func:`available_cores`),
    or of the running cluster at ``scheduler``; closed (and the local cluster with it) on leaving."""
    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"no Dask scheduler answers at {scheduler!r} ({one_line(str(exc))})", item="--scheduler",
                             fix="start one (dask scheduler, dask worker ADDRESS), or omit --scheduler for a local "
                                 "cluster") from None
    else:
        cluster = LocalCluster(n_workers=workers or available_cores(), threads_per_worker=1, processes=True,
                               silence_logs=logging.ERROR, **NO_DASHBOARD)
        client = Client(cluster)
    try:
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
        except TimeoutError:
            raise InputError(f"the scheduler at {scheduler!r} has no worker", item="--scheduler",
                             fix="start workers: dask worker ADDRESS --nthreads 1") from None
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _setup_group(plan: SweepPlan, variant: Variant) -> tuple:
    """What decides a variant's set-up on a worker (its case and its study-file values, not its
    muscle-set values): variants sorted by it share set-ups within their tasks."""
    study = [(n, repr(v)) for n, v in variant.values.items() if plan.base.targets[n].kind == "study"]
    return (variant.case or "", study)


def batches(plan: SweepPlan, variants: list[Variant], workers: int) -> list[list[Variant]]:
    """The tasks: ``variants`` grouped by set-up (:func:`_setup_group`), ``batch`` of them per task
    (the sweep's ``batch``, or about :data:`TASKS_PER_WORKER` tasks per worker, at most :data:`MAX_BATCH`)."""
    size = int(plan.sweep.batch) or min(MAX_BATCH, max(1, math.ceil(len(variants) / (TASKS_PER_WORKER * workers))))
    ordered = sorted(variants, key=lambda v: (_setup_group(plan, v), v.index))
    return [ordered[k:k + size] for k in range(0, len(ordered), size)]


def _lost_row(variant: Variant, exc: BaseException) -> dict:
    """The row of a variant whose task failed as a whole (a worker lost: a crash, out of memory)."""
    return {"variant": variant.id, "index": variant.index, "case": variant.case, **variant.values,
            "status": "error", "error": one_line(f"{type(exc).__name__}: {exc}")}


def _figure_statistics(rows: list[dict], figure: str) -> dict:
    values = [r[figure] for r in rows if r.get("status") == "done" and isinstance(r.get(figure), (int, float))]
    if not values:
        return {"figure": figure, "variants_with_it": 0}
    return {"figure": figure, "variants_with_it": len(values), "min": float(np.min(values)),
            "median": float(np.median(values)), "max": float(np.max(values))}


def run_sweep(sweep_file: str | Path, out: str | Path, *, workers: int | None = None, scheduler: str | None = None,
              folders: bool = False, overwrite: bool = False, command: str = "") -> dict:
    """Run the sweep file's variants not yet in ``out`` (see the module docstring) and write ``out``;
    the sweep's summary (also ``out/summary.json``). ``folders``: each variant's results folder in
    ``out/variants/<variant>/``. Raises :class:`InputError` for a bad sweep file, folder or cluster
    address, and :class:`SweepInterrupted` after a termination signal (the table kept)."""
    if workers is not None and workers < 1:
        raise InputError(f"must be at least 1, got {workers}", item="--workers", fix="give --workers 1 or more")
    if scheduler and workers:
        raise InputError("is for the local cluster: the scheduler's cluster has its own workers", item="--workers",
                         fix="give --workers or --scheduler, not both")
    blas_thread_limit()              # a bad NATMUS_BLAS_THREADS is refused before anything starts
    started = time.perf_counter()
    plan = plan_sweep(load_sweep(sweep_file))
    folder = SweepFolder.open(out, plan, overwrite=overwrite, command=command)
    todo = [v for v in plan.variants if v.id not in folder.done]
    n_workers = 0
    with terminations_handled_by(_interrupt):
        try:
            if todo:
                with dask_client(scheduler, workers) as client:
                    n_workers = len(client.scheduler_info()["workers"])
                    folder.start()
                    tasks = batches(plan, todo, n_workers)
                    base = client.scatter(plan.base, broadcast=True, hash=False)
                    where = str(Path(out).resolve() / "variants") if folders else None
                    futures = {client.submit(run_batch, base, batch, where, command, pure=False): batch
                               for batch in tasks}
                    with progress.progress(len(todo), "sweep", unit="variant") as bar:
                        for future in as_completed(futures):
                            try:
                                rows = future.result()
                            except Exception as exc:           # the task's worker was lost
                                rows = [_lost_row(v, exc) for v in futures[future]]
                            folder.add(rows)
                            bar.update(len(rows))
            else:
                folder.start()
        except SweepInterrupted:
            if folder.table.rows:
                folder.flush(force=True)
            folder.abandon()
            raise
    rows = folder.table.sorted_rows()
    wall = time.perf_counter() - started
    summary = {
        "title": plan.sweep.title, "sweep": plan.sweep.file.name, "variants": len(plan.variants),
        "ran": len(todo), "skipped_as_done_before": folder.resumed,
        "status": dict(Counter(r["status"] for r in rows)), "workers": n_workers,
        "scheduler": scheduler or "local", "wall_time_s": wall,
        "variants_per_s": len(todo) / wall if todo else None,
        **_figure_statistics(rows, plan.sweep.plot.figure),
    }
    summary["plot"] = folder.finish(summary).name
    return summary


def _summary_lines(summary: dict, out: Path) -> list[str]:
    status = ", ".join(f"{n} {s}" for s, n in summary["status"].items())
    speed = f" ({summary['variants_per_s']:.3g} variants/s)" if summary["variants_per_s"] else ""
    workers = f"{summary['workers']} worker" + ("s" if summary["workers"] != 1 else "")
    lines = [f"{summary['title']}: {summary['variants']} variants in {out} ({status}); ran {summary['ran']} in "
             f"{summary['wall_time_s']:.1f} s on {workers}{speed}, "
             f"{summary['skipped_as_done_before']} done before"]
    if summary["variants_with_it"]:
        lines.append(f"  {summary['figure']}: min {summary['min']:.4g}, median {summary['median']:.4g}, "
                     f"max {summary['max']:.4g} over {summary['variants_with_it']} variants")
    lines.append(f"  table: {out / 'variants.parquet'}, {out / 'variants.csv'}; figure: {out / summary['plot']}")
    return lines


def sweep_command(args) -> int:
    """``python -m pipeline sweep``: 0 when every variant has a row (a failed variant is a row, its error
    line in the table), 2 for bad input, 128 + the signal's number when interrupted."""
    try:
        summary = run_sweep(args.sweep, args.out, workers=args.workers, scheduler=args.scheduler,
                            folders=args.folders, overwrite=args.overwrite,
                            command=getattr(args, "command_line", ""))
    except SweepInterrupted as exc:
        print(f"interrupted ({exc}): the finished variants are in {args.out}; the same command goes on from there",
              file=sys.stderr)
        return 128 + exc.signum
    if not args.quiet:
        print("\n".join(_summary_lines(summary, Path(args.out))))
    return 0
