"""Study runners, one module per analysis.

A study file (:func:`pipeline.studies.study_file.load_study`) becomes the typed settings of its
analysis (:mod:`pipeline.studies.settings`); the runner of that analysis,
``run(settings, out) -> dict``, sets the problem up, solves it, writes its files into the folder
``out`` (a temporary folder that :func:`pipeline.io.results_folder.output_folder` renames into
place when the run succeeds) and returns the summary it wrote. Result tables, figures and the 3D
scene have their own modules (:mod:`~pipeline.studies.tables`, :mod:`~pipeline.studies.plots`,
:mod:`~pipeline.studies.scenes`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
from pathlib import Path

from pipeline.blas_threads import blas_thread_limit, limited_blas_threads
from pipeline.errors import InputError, SolverFailure
from pipeline.io.results_folder import output_folder
from pipeline.studies import plots
from pipeline.studies.settings import AnySettings
from pipeline.studies.study_file import load_study

RUNNERS = {
    "isolated": "pipeline.studies.isolated",   # one muscle, no bodies (fatigue test)
    "inverse": "pipeline.studies.inverse",     # static optimisation on a prescribed motion
    "forward": "pipeline.studies.forward",     # motion produced by prescribed activations
}
"""The runner module of each analysis, imported when a study of that analysis runs (see
:mod:`pipeline.cli` for what that saves)."""


def run_study(study: AnySettings, out: Path) -> dict:
    """Run ``study`` with the runner its ``analysis`` names, writing into ``out``; the summary (BLAS
    limited to one thread unless ``NATMUS_BLAS_THREADS`` says otherwise: :mod:`pipeline.blas_threads`)."""
    with limited_blas_threads():
        try:
            return importlib.import_module(RUNNERS[study.analysis]).run(study, out)
        except InputError as exc:   # a check below the study layer that names no file: the study's input
            raise exc.in_file(study.file) from None


def study_inputs(settings) -> list[Path]:
    """Every file a study reads: the study file and each file its settings name (URDF, muscle set,
    motion, loads, activations), found by walking the settings' dataclasses."""
    if isinstance(settings, Path):
        return [settings]
    if dataclasses.is_dataclass(settings):
        return [p for f in dataclasses.fields(settings) if f.name != "document"
                for p in study_inputs(getattr(settings, f.name))]
    if isinstance(settings, dict):
        settings = list(settings.values())
    if isinstance(settings, (list, tuple)):
        return [p for v in settings for p in study_inputs(v)]
    return []


def run_command(args) -> int:
    """``python -m pipeline run``: the study file is validated before the folder ``args.out`` is made,
    and that folder is written whole or not at all; it may not hold an input of the study;
    ``args.plots == "none"`` draws no figures. A run whose summary has ``status`` "solver_failure"
    (the frames before the failure are in the folder) raises :class:`SolverFailure` once it is written."""
    study = load_study(args.study)
    blas_thread_limit()                  # a bad NATMUS_BLAS_THREADS is refused before the folder is made
    with output_folder(args.out, overwrite=args.overwrite, inputs=study_inputs(study),
                       command=getattr(args, "command_line", "")) as tmp, \
            (plots.figures_skipped() if args.plots == "none" else contextlib.nullcontext()):
        summary = run_study(study, tmp)
    if summary.get("status") == "solver_failure":
        raise SolverFailure(f"{study.file}: frame t = {summary['failure_time_s']:g} s: {summary['failure_reason']} "
                            f"(the {summary['frames_solved']} frames before it are in {args.out}, and its "
                            f"summary.json says so)")
    if not args.quiet:
        print(f"{study.title}: results in {args.out}")
        for key, value in summary.items():
            if isinstance(value, (int, float, str, type(None))):
                print(f"  {key}: {value}")
    return 0
