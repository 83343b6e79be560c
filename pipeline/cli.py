"""The command line: ``python -m pipeline COMMAND …`` (or ``natmus COMMAND …``).

Bad input ends the command with one line on stderr naming the file, the item
and the fix, exit status 2; nothing half-written is left behind.

Lazy imports (everything else in cli.py and pipeline/studies/ is imported at the top): each
command's module is imported when that command runs (:func:`_call`), and ``run`` imports only the
runner of the study's analysis (:data:`pipeline.studies.RUNNERS`). Measured on a shared 2-core
machine (load ≈ 2.5, best of 7; ``python -X importtime`` shows where the time goes): ``--help``
takes 0.1 s instead of 2.0 s with every command's module (scipy, matplotlib, the solvers), ``view``
and ``export-html`` start in 0.25 s instead of 2.0 s, and an isolated study's imports take 1.0 s
instead of 1.46 s with all three runners (it needs neither scipy.signal nor the multibody solvers).
``pipeline/studies/inputs.py`` and ``tables.py`` import two model types for annotations only
(``TYPE_CHECKING``) for the same reason. Below, the modules a run may not need are imported where
they are used, each with its measurement: matplotlib (the figures, :mod:`pipeline.studies.plots`:
``run --plots none`` never loads it), scipy.signal (the filters), scipy.integrate (forward
dynamics) and scipy.optimize (two root finders of ``muscles``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import shlex
import signal
import sys
import warnings
from contextlib import suppress
from pathlib import Path

from pipeline import __version__, progress
from pipeline.errors import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    EXIT_SOLVER_FAILURE,
    InputError,
    SolverFailure,
    show_warning,
    terminations_handled_by,
)
from pipeline.io.results_folder import discard_unfinished


def _call(module: str, function: str):
    """A handler that imports ``module`` and calls its ``function(args)`` (0 if it returns None)."""
    def handler(args) -> int:
        return getattr(importlib.import_module(module), function)(args) or 0
    return handler


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m pipeline",
        description="Hill-type muscles with fatigue in natural-coordinate multibody dynamics: "
                    "run studies, import OpenSim models, view results.")
    parser.add_argument("--version", action="version", version=f"natmus {__version__}")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bars or messages")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                        help="no progress bars or messages")
    results_folder = argparse.ArgumentParser(add_help=False)    # the folder a command writes whole
    results_folder.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    results_folder.add_argument("--overwrite", action="store_true",
                                help="replace DIR if it is a results folder natmus wrote (it holds .natmus-results)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("run", parents=[common, results_folder],
                       help="run a study file and write its results into a folder",
                       description="Run STUDY.toml (its 'analysis' key says which analysis) and "
                                   "write its tables, plots and summary into DIR, created whole "
                                   "or not at all.")
    p.add_argument("study", type=Path, metavar="STUDY.toml")
    p.add_argument("--plots", choices=("all", "none"), default="all",
                   help="'none': write the tables, summary and scene but no figures (faster; matplotlib is "
                        "not loaded); 'python -m pipeline compare' or the tables draw them later (default: all)")
    p.set_defaults(handler=_call("pipeline.studies", "run_command"))

    p = sub.add_parser("sweep", parents=[common], help="run the variants of a study on Dask into one table",
                       description="Run the variants SWEEP.toml makes of a study (grids, seeded samples, scale "
                                   "factors, cases; docs/sweeps.md) on a Dask cluster, into DIR: one row per "
                                   "variant in variants.parquet and variants.csv, a summary and a figure. Run "
                                   "again into the same DIR, it runs only the variants not done yet.")
    p.add_argument("sweep", type=Path, metavar="SWEEP.toml")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="the sweep's folder")
    p.add_argument("--overwrite", action="store_true",
                   help="start again: replace DIR if natmus wrote it, even if it holds this sweep's results")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local cluster (default: one per core this process may use)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="use the running Dask cluster at ADDRESS (tcp://host:8786) instead of a local one")
    p.add_argument("--folders", action="store_true",
                   help="also write each variant's results folder, as 'run' writes it, into DIR/variants/<variant>")
    p.set_defaults(handler=_call("pipeline.sweeps.command", "sweep_command"), handles_interrupts=True)

    p = sub.add_parser("compare", parents=[common, results_folder],
                       help="draw a muscle of two results folders against each other",
                       description="Draw each MUSCLE's total force and activation in two finished runs over "
                                   "their common frames, DIR_A solid, DIR_B dashed, into DIR/compare_<muscle>.png "
                                   "(written whole or not at all). Nothing is solved again.")
    p.add_argument("first", type=Path, metavar="DIR_A", help="results folder written by 'run'")
    p.add_argument("second", type=Path, metavar="DIR_B", help="results folder written by 'run'")
    p.add_argument("--muscles", nargs="+", required=True, metavar="MUSCLE")
    p.add_argument("--labels", nargs=2, default=None, metavar=("LABEL_A", "LABEL_B"),
                   help="legend entries (default: the runs' titles)")
    p.set_defaults(handler=_call("pipeline.studies.compare", "compare_command"))

    p = sub.add_parser("inspect", parents=[common], help="show a limb and its muscles' curves before a study",
                       description="Print the bodies, joints and muscles of a limb (a folder with one URDF and "
                                   "muscles.toml, or --urdf and --muscles), sweep each joint over its range with the "
                                   "other joints at --pose, and warn of what a study would trip on. With --out, "
                                   "write each joint's curves (path length, fiber length over L0, moment arm, torque "
                                   "capacity) as CSV and PNG, the report and the limb's scene at the pose.")
    p.add_argument("limb", type=Path, nargs="?", default=None, metavar="LIMB", help="limb folder (robots/<limb>)")
    p.add_argument("--urdf", type=Path, default=None, metavar="FILE", help="the URDF (default: the folder's *.urdf)")
    p.add_argument("--muscles", type=Path, default=None, metavar="FILE",
                   help="the muscle set (default: the folder's muscles.toml, if any)")
    p.add_argument("--pose", nargs="+", default=[], metavar="JOINT=DEG",
                   help="the other joints' angles while one is swept, and the pose --view shows (default 0, "
                        "or the limit nearest to 0)")
    p.add_argument("--range", nargs="+", default=[], metavar="JOINT=LO:HI",
                   help="sweep these joints over [LO, HI] degrees instead of their whole <limit>")
    p.add_argument("--joints", nargs="+", default=None, metavar="JOINT", help="sweep only these joints")
    p.add_argument("--step", type=float, default=1.0, metavar="DEG", help="angle between samples (default 1)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="write the curves (CSV, PNG), report, warnings, summary and scene into DIR")
    p.add_argument("--overwrite", action="store_true",
                   help="replace DIR if it is a results folder natmus wrote (it holds .natmus-results)")
    p.add_argument("--up", choices=("z", "y"), default="z",
                   help="the vertical axis of the URDF's ground for the scene (z; y for an OpenSim import)")
    p.add_argument("--view", action="store_true", help="then show the limb at the pose in meshcat until Ctrl-C")
    p.add_argument("--no-browser", action="store_true", help="with --view: print the URL, do not open a browser")
    p.set_defaults(handler=_call("pipeline.inspection.command", "inspect_command"))

    p = sub.add_parser("view", parents=[common], help="play a results folder back in meshcat (live)",
                       description="Open a meshcat server and play back the motion and muscles "
                                   "of a results folder written by 'run'.")
    p.add_argument("results", type=Path, metavar="DIR")
    p.add_argument("--no-browser", action="store_true", help="print the URL, do not open a browser")
    p.add_argument("--loop", action="store_true", help="replay until interrupted")
    p.set_defaults(handler=_call("pipeline.viewer.meshcat_live", "view_command"), handles_interrupts=True)

    p = sub.add_parser("export-html", parents=[common], help="write a standalone page: 3D playback and data viewer",
                       description="Write one HTML file that opens from disk with no network: the "
                                   "animation of a results folder and a data viewer for its muscles.")
    p.add_argument("results", type=Path, metavar="DIR")
    p.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="page to write (default DIR/viewer.html)")
    p.add_argument("--overwrite", action="store_true", help="replace FILE if it is a page export-html wrote")
    p.set_defaults(handler=_call("pipeline.viewer.page", "export_html_command"))

    p = sub.add_parser("import-osim", parents=[common], help="write a URDF and a muscle set from an OpenSim model",
                       description="Convert bodies, joints and muscles of an OpenSim 4 .osim model "
                                   "into robots/NAME/: a URDF and a muscles.toml.")
    p.add_argument("model", type=Path, metavar="MODEL.osim")
    p.add_argument("--bodies", nargs="+", required=True, metavar="BODY",
                   help="bodies to keep, root first (the root's parent becomes the base)")
    p.add_argument("--muscles", nargs="+", required=True, metavar="MUSCLE")
    p.add_argument("--out", type=Path, required=True, metavar="DIR")
    p.add_argument("--motion", type=Path, default=None, metavar="FILE.mot",
                   help="a trial (.mot/.sto): its coordinate ranges set the fit range of the fixed-centre "
                        "revolute of coupled joints (the knee) and its mean values the welded coordinates")
    p.add_argument("--weld", nargs="+", default=[], metavar="COORD",
                   help="coordinates to weld (fixed joint) at their motion mean, else default value")
    p.add_argument("--drop-wrap", action="store_true",
                   help="import every path as straight segments, its wrap objects left out (wrapping off); "
                        "without it WrapCylinder, WrapSphere, WrapEllipsoid and WrapTorus are imported, other wrap "
                        "objects refused")
    p.add_argument("--coupled", choices=("exact", "fixed-centre"), default="exact",
                   help="joints whose translations follow their rotation (gait2392's knee): exact (default; a "
                        "URDF extension natmus reads, a fitted fixed-centre revolute for other URDF readers) "
                        "or fixed-centre (the fitted revolute alone)")
    p.add_argument("--geometry", nargs="+", type=Path, default=[], metavar="DIR",
                   help="folders holding the model's .vtp bone meshes, if not beside it or in its Geometry/ "
                        "folder (e.g. OpenSim's own Geometry folder)")
    p.add_argument("--muscle-model", choices=("thesis", "thelen2003", "millard2012"), default=None,
                   help="the muscle set's model (default: thelen2003, with every Thelen2003Muscle property, "
                        "when all the muscles are Thelen2003Muscles; millard2012, with every "
                        "Millard2012EquilibriumMuscle property and its curves, when all are those; else thesis)")
    p.add_argument("--overwrite", action="store_true", help="replace the files if they exist and an import wrote them")
    p.set_defaults(handler=_call("pipeline.io.osim.command", "import_command"))

    p = sub.add_parser("import-apollo", parents=[common], help="write a muscle set from an Apollo .mdl model file",
                       description="Convert the *MUSCLE PARAMETERS section of an Apollo model file (the "
                                   "thesis's format, Appendix A.1) into a muscles.toml for a URDF limb.")
    p.add_argument("model", type=Path, metavar="MODEL.mdl")
    p.add_argument("--links", nargs="+", required=True, metavar="NUMBER=LINK",
                   help="the URDF link of each Apollo body number, e.g. 1=torso 2=arm 3=forearm")
    p.add_argument("--names", nargs="+", default=None, metavar="MUSCLE",
                   help="muscle names in block order, for blocks that do not name their muscle")
    p.add_argument("--out", type=Path, required=True, metavar="FILE.toml")
    p.add_argument("--overwrite", action="store_true", help="replace the file if it exists and an import wrote it")
    p.set_defaults(handler=_call("pipeline.io.apollo", "import_apollo_command"))
    return parser


def _end_at_once(signum, frame):
    """End the command on a termination signal: remove what it was writing
    (:func:`pipeline.io.results_folder.discard_unfinished`), say so in one line and exit with 128 +
    the signal's number, at once. Not by raising: an exception raised inside the import of a compiled
    module can abort the interpreter (SIGABRT from nanobind, SIGSEGV, or a kill by SIGINT at exit: 4 to 9
    times in 30 signals sent as a run started, when a signal raised KeyboardInterrupt), and the partial
    folder would stay."""
    discard_unfinished()
    with suppress(OSError, ValueError):        # a closed pipe must not stop the exit
        sys.stdout.flush()
        print(f"interrupted ({signal.Signals(signum).name})", file=sys.stderr, flush=True)
    os._exit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    """Run one command line; the exit code (:mod:`pipeline.errors`): 0 done, 2 bad input, 3 solver
    failure, 128 + the signal's number when interrupted (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP; ``view``
    stops its server and exits 0 on Ctrl-C)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    args.command_line = shlex.join(["python", "-m", "pipeline", *argv])
    progress.set_quiet(args.quiet)
    try:
        at_once = not getattr(args, "handles_interrupts", False)      # sweep and view handle their own
        with warnings.catch_warnings(), terminations_handled_by(_end_at_once, at_once):
            warnings.showwarning = show_warning        # an InputWarning is one line on stderr
            return args.handler(args)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SolverFailure as exc:
        print(f"solver failure: {exc}", file=sys.stderr)
        return EXIT_SOLVER_FAILURE
    except KeyboardInterrupt:    # Ctrl-C where the handler above could not be set
        print("interrupted (SIGINT)", file=sys.stderr)
        return EXIT_INTERRUPTED
