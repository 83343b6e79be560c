"""What a worker does with a batch of variants: each variant's study made, solved and summed up in one
row of the sweep's table; a variant that fails is a row with its status and its error line.

Variants that share a set-up share it within the worker process (:data:`_SHARED`, kept across tasks,
so once per worker rather than once per variant): an inverse study's model, constraints, drivers'
motion, loads and options (:func:`pipeline.studies.inverse.build`) and its kinematics are made once
for each distinct study document, and its muscle paths' kinematics once for each distinct path
geometry; a variant that changes only muscle parameters (F0, the fatigue rates, …) then costs only its
frames' static optimisation. Variants of other analyses run their study's runner whole, into a
temporary folder unless the sweep writes per-variant results folders.

Inverse studies' figures (:func:`inverse_figures`) are those of ``summary.json`` (``failure_time_s``,
``frames``, ``frames_solved``, ``infeasible_frames``, ``max_reserve_Nm``, ``full_activation_time_s``)
and, per muscle, its peak activation and its RC at the last solved frame; other analyses' figures are
the numbers of their summary.
"""

from __future__ import annotations

import json
import os
import socket
import tempfile
import time as clock
import warnings
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline import progress
from pipeline.blas_threads import limited_blas_threads
from pipeline.errors import InputError, SolverFailure
from pipeline.io.results_folder import output_folder
from pipeline.io.tables import one_line
from pipeline.multibody.kinematics import KinematicsResult, solve_kinematics
from pipeline.musculoskeletal.paths import MusclePaths, PathKinematics
from pipeline.studies import inverse, run_study
from pipeline.studies.settings import AnySettings, InverseSettings
from pipeline.sweeps.variants import SweepBase, Variant, variant_study

STATUSES = ("done", "bad_input", "solver_failure", "error")
"""A row's ``status``: solved (a study whose muscles cannot hold the load included); a value that makes the
study or its muscle set invalid; a solver that failed; anything else (a bug, a worker lost)."""

SHARED_SETUPS = 4
"""How many distinct set-ups a worker keeps (the least recently used is dropped)."""
_SHARED: OrderedDict[tuple, _SharedSetup] = OrderedDict()


@dataclass
class _SharedSetup:
    """A built inverse study and its kinematics, and its path kinematics per path geometry."""

    setup: inverse.InverseSetup
    kinematics: KinematicsResult
    path_kinematics: dict[tuple, PathKinematics] = field(default_factory=dict)


def _shared(key: tuple, study: InverseSettings) -> _SharedSetup:
    shared = _SHARED.get(key)
    if shared is None:
        setup = inverse.build(study)
        shared = _SharedSetup(setup, solve_kinematics(setup.cs, setup.motion))
        _SHARED[key] = shared
        while len(_SHARED) > SHARED_SETUPS:
            _SHARED.popitem(last=False)
    _SHARED.move_to_end(key)
    return shared


def solve_inverse(study: InverseSettings, fingerprint: str) -> inverse.InverseRun:
    """:func:`pipeline.studies.inverse.solve` of the study, its set-up shared with the variants of the
    same sweep (``fingerprint``) and study document solved before on this worker."""
    key = (fingerprint, str(study.file), json.dumps(study.document, sort_keys=True, default=str))
    shared = _shared(key, study)
    muscle_set = inverse.study_muscle_set(study)
    setup = shared.setup
    if muscle_set is not setup.muscle_set:
        setup = inverse.InverseSetup(**{**setup.__dict__, "muscle_set": muscle_set,
                                        "paths": MusclePaths(setup.model, muscle_set) if muscle_set else None})
    geometry = tuple(m.path for m in muscle_set.muscles) if muscle_set else ()
    pk = shared.path_kinematics.get(geometry)
    if pk is None and setup.paths is not None:
        pk = setup.paths.kinematics(shared.kinematics.q, shared.kinematics.qd)
        if len(shared.path_kinematics) >= SHARED_SETUPS:
            shared.path_kinematics.pop(next(iter(shared.path_kinematics)))
        shared.path_kinematics[geometry] = pk
    return inverse.solve(setup, kinematics=shared.kinematics, path_kinematics=pk)


def _number(value):
    return None if value is None or not np.isfinite(value) else float(value)


def inverse_figures(solved: inverse.InverseRun) -> dict:
    """The figures of a solved inverse study (see the module docstring)."""
    res, setup = solved.result, solved.setup
    n = res.n_solved
    figures = {
        "failure_time_s": res.failure.time if res.failure else None,
        "frames": len(res.time),
        "frames_solved": n,
        "infeasible_frames": sum(s in ("infeasible", "reserve") for s in res.status),
        "max_reserve_Nm": _number(np.nanmax(res.reserve[:n])) if res.reserve.size and n else 0.0,
    }
    full = inverse.full_activation_times(res, setup.muscle_set)
    for m, name in enumerate(setup.names):
        figures[f"peak_activation.{name}"] = _number(np.max(res.activation[:n, m])) if n else None
        figures[f"full_activation_time_s.{name}"] = full[name]
        figures[f"final_RC.{name}"] = _number(res.rc[n - 1, m]) if n else None
    return figures


def summary_figures(summary: dict) -> dict:
    """The numbers of a runner's summary (its own wall time aside: the row has the variant's), nested
    tables flattened to ``<key>.<entry>``."""
    figures = {}
    for k, v in summary.items():
        if k == "wall_time_s":
            continue
        if isinstance(v, dict):
            figures.update({f"{k}.{e}": x for e, x in v.items() if isinstance(x, (int, float, type(None)))})
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            figures[k] = v
    return figures


def _figures(study: AnySettings, base: SweepBase, folder: Path | None, command: str) -> dict:
    """Solve the variant's study and return its figures; with ``folder``, write its results folder there."""
    if study.analysis == "inverse":
        started = clock.perf_counter()
        solved = solve_inverse(study, base.fingerprint)
        if folder is not None:
            with output_folder(folder, overwrite=True, command=command) as tmp:
                inverse.write_results(study, solved, tmp, started)
        return inverse_figures(solved)
    if folder is not None:
        with output_folder(folder, overwrite=True, command=command) as tmp:
            return summary_figures(run_study(study, tmp))
    with tempfile.TemporaryDirectory(prefix="natmus-variant-") as tmp:
        return summary_figures(run_study(study, Path(tmp)))


def run_variant(base: SweepBase, variant: Variant, folders: Path | None = None, command: str = "") -> dict:
    """The table row of one variant: ``variant``, ``index``, ``case``, its parameter values, ``status``
    (:data:`STATUSES`), ``error`` (one line, or None), ``warnings``, ``wall_time_s``, ``worker`` and
    its figures. Never raises for the variant's own failure."""
    started = clock.perf_counter()
    row = {"variant": variant.id, "index": variant.index, "case": variant.case, **variant.values,
           "status": "done", "error": None, "warnings": None}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            study = variant_study(base, variant)
            row.update(_figures(study, base, None if folders is None else folders / variant.id, command))
        except InputError as exc:
            row.update(status="bad_input", error=one_line(str(exc)))
        except SolverFailure as exc:
            row.update(status="solver_failure", error=one_line(str(exc)))
        except Exception as exc:             # a variant's failure never stops the sweep
            row.update(status="error", error=one_line(f"{type(exc).__name__}: {exc}"))
    if caught:
        row["warnings"] = one_line(" | ".join(dict.fromkeys(str(w.message) for w in caught)))
    row["wall_time_s"] = clock.perf_counter() - started
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row


def run_batch(base: SweepBase, variants: list[Variant], folders: str | None = None, command: str = "") -> list[dict]:
    """The rows of a batch of variants, solved one after the other (a Dask task), without progress output,
    BLAS limited as in ``run`` (:func:`pipeline.blas_threads.limited_blas_threads`: one thread by default)."""
    progress.set_quiet(True)
    with limited_blas_threads():
        return [run_variant(base, v, None if folders is None else Path(folders), command) for v in variants]
