"""``python -m pipeline inspect LIMB [--pose JOINT=DEG …] [--out DIR] [--view]``.

:func:`inspect_limb` computes what the command shows: the pose, each muscle's crossings, the curves
of every joint over its range (:mod:`pipeline.musculoskeletal.curves`) and the warnings
(:mod:`pipeline.inspection.checks`). The command prints the report (:mod:`pipeline.inspection.report`)
on stdout and each warning as one ``warning:`` line on stderr (even with ``-q``); with ``--out`` it
writes a results folder, whole or not at all (:func:`pipeline.io.results_folder.output_folder`):

- ``curves_<joint>.csv`` and ``curves_<joint>.png`` for each joint a muscle crosses
  (:mod:`~pipeline.inspection.tables`, :mod:`~pipeline.inspection.figures`);
- ``report.txt``, the printed report, and ``warnings.txt``, the warning lines;
- ``summary.json``: ``title``, ``analysis`` (``"inspect"``), ``wall_time_s``, ``urdf``, ``muscles``,
  ``muscle_model``, ``pose_deg``, ``ranges_deg``, ``step_deg``, ``crossings`` (muscle → joints),
  ``warnings`` (kind, file, item, problem, hint, muscle, joint) and ``warning_counts`` (by kind);
- ``scene.json`` and ``meshes/``: the limb at the pose, for ``view`` and ``export-html``.

With ``--view`` the limb is then shown at the pose in meshcat until Ctrl-C
(:func:`pipeline.inspection.pose_view.view_pose`).
"""

from __future__ import annotations

import math
import sys
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

from pipeline.errors import InputError
from pipeline.inspection.checks import LimbWarning, limb_warnings
from pipeline.inspection.figures import curves_figure
from pipeline.inspection.limb import Limb, checked_joint, checked_pose, checked_ranges, load_limb
from pipeline.inspection.pose_scene import pose_scene
from pipeline.inspection.report import report
from pipeline.inspection.tables import curves_table
from pipeline.io.results_folder import check_output_folder, output_folder, write_summary
from pipeline.io.scene import write_scene
from pipeline.io.tables import write_csv
from pipeline.musculoskeletal.curves import JointCurves, crossings, joint_curves, sweep
from pipeline.studies.plots import save_figure

STEP = 1.0
"""[deg] the default spacing of the angles of a sweep."""


@dataclass(frozen=True)
class Inspection:
    """What ``inspect`` found: the ``limb``, the ``pose`` (every revolute or continuous joint → angle
    [rad]), the ``ranges`` swept [rad] and their ``step`` [rad], the joints each muscle crosses
    (``crossings``), the ``curves`` of each swept joint that a muscle crosses, and the ``warnings``."""

    limb: Limb
    pose: dict[str, float]
    ranges: dict[str, tuple[float, float]]
    step: float
    crossings: dict[str, tuple[str, ...]]
    curves: dict[str, JointCurves]
    warnings: tuple[LimbWarning, ...]

    @property
    def title(self) -> str:
        return f"{self.limb.model.name}: inspect"

    def report(self) -> str:
        """The printed report (:func:`pipeline.inspection.report.report`)."""
        return report(self.limb, self.crossings, self.pose, self.curves, len(self.warnings))


def inspect_limb(limb: Limb, pose: dict[str, float] | None = None, ranges: dict[str, tuple[float, float]] | None = None,
                 joints: list[str] | None = None, step: float = STEP, what: tuple[str, str] = ("pose", "range")
                 ) -> Inspection:
    """Inspect ``limb`` at ``pose`` (joint → angle [deg]; the others at 0, or the limit nearest to 0),
    sweeping each of ``joints`` (default: every revolute or continuous joint) over its range, or over
    ``ranges`` (joint → (lower, upper) [deg]), at angles ``step`` [deg] apart; ``what`` names the pose and
    the ranges in messages (the command line's ``--pose``, ``--range``)."""
    model = limb.model
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not 0 < step <= 90:
        raise InputError(f"{step!r} is not a step in (0, 90] degrees", item="--step", fix="give e.g. --step 1")
    angles = checked_pose(model, pose, what[0])
    sweeps = checked_ranges(model, ranges, what[1])
    joints = [checked_joint(model, j, f"--joints {j}") for j in joints] if joints else list(model.moving_joints)
    crossed = crossings(limb.paths) if limb.paths is not None else {}
    curves = {}
    for j in joints:
        names = [m for m, js in crossed.items() if j in js]
        if names:
            curves[j] = joint_curves(limb.paths, j, sweep(*sweeps[j], math.radians(step)), angles, names)
    return Inspection(limb, angles, {j: sweeps[j] for j in joints}, math.radians(step), crossed, curves,
                      tuple(limb_warnings(limb, crossed, curves)))


def summary(inspection: Inspection, wall_time: float) -> dict:
    """The ``summary.json`` of an inspection (module docstring)."""
    limb = inspection.limb
    return {"title": inspection.title, "analysis": "inspect", "wall_time_s": wall_time, "urdf": str(limb.urdf),
            "muscles": None if limb.muscle_file is None else str(limb.muscle_file),
            "muscle_model": None if limb.muscle_set is None else limb.muscle_set.model,
            "pose_deg": {j: math.degrees(a) for j, a in inspection.pose.items()},
            "ranges_deg": {j: [math.degrees(lo), math.degrees(hi)] for j, (lo, hi) in inspection.ranges.items()},
            "step_deg": math.degrees(inspection.step),
            "crossings": {m: list(js) for m, js in inspection.crossings.items()},
            "warnings": [asdict(w) for w in inspection.warnings],
            "warning_counts": {k: n for k, n in Counter(w.kind for w in inspection.warnings).items()}}


def write_inspection(inspection: Inspection, folder: Path, up: str = "z", wall_time: float = 0.0) -> list[Path]:
    """Write the files of an inspection into ``folder`` (module docstring); the figures written."""
    figures = []
    for j, c in inspection.curves.items():
        table = curves_table(c, f"{inspection.title}: curves over {j}")
        write_csv(folder / f"curves_{j}.csv", table)
        others = ", ".join(f"{k} {math.degrees(a):.4g}°" for k, a in inspection.pose.items() if k != j)
        path = folder / f"curves_{j}.png"
        save_figure(curves_figure(table, j, f"{inspection.limb.model.name}: the muscles crossing {j}"
                                            + (f", the other joints at {others}" if others else "")), path)
        figures.append(path)
    (folder / "report.txt").write_text(inspection.report(), encoding="utf-8")
    (folder / "warnings.txt").write_text("".join(f"warning: {w}\n" for w in inspection.warnings), encoding="utf-8")
    scene = pose_scene(inspection.limb, inspection.pose, up, inspection.title)
    write_scene(folder, scene.time, scene.bodies, scene.muscles, title=scene.title, up=up)
    write_summary(folder, summary(inspection, wall_time))
    return figures


def _assignments(texts: list[str] | None, what: str, value) -> dict:
    """``JOINT=VALUE`` command-line texts as joint → ``value(text, item)``."""
    out = {}
    for text in texts or []:
        joint, sep, rest = text.partition("=")
        item = f"{what} {text}"
        if not sep or not joint:
            raise InputError(f"{text!r} is not JOINT=…", item=item, fix=f"write e.g. {what} elbow="
                                                                        + ("90" if what == "--pose" else "0:120"))
        if joint in out:
            raise InputError(f"joint '{joint}' is given twice", item=item, fix="give each joint once")
        out[joint] = value(rest, item)
    return out


def _degrees(text: str, item: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{text!r} is not a number of degrees", item=item, fix="give the angle in degrees") from None


def _interval(text: str, item: str) -> tuple[float, float]:
    lower, colon, upper = text.partition(":")
    if not colon:
        raise InputError(f"{text!r} is not LOWER:UPPER", item=item, fix="write the range in degrees, e.g. 0:120")
    return _degrees(lower, item), _degrees(upper, item)


def inspect_command(args) -> int:
    """``python -m pipeline inspect``: the limb and its muscle set are read and checked, and ``--out``
    too, before anything is computed; the folder is written whole or not at all."""
    started = time.perf_counter()
    limb = load_limb(args.limb, args.urdf, args.muscles)
    pose = _assignments(args.pose, "--pose", _degrees)
    ranges = _assignments(args.range, "--range", _interval)
    if args.out is not None:
        check_output_folder(args.out, args.overwrite, limb.files)
    inspection = inspect_limb(limb, pose, ranges, args.joints, args.step, ("--pose", "--range"))
    if args.out is not None:
        with output_folder(args.out, overwrite=args.overwrite, inputs=limb.files,
                           command=getattr(args, "command_line", "")) as tmp:
            write_inspection(inspection, tmp, args.up, time.perf_counter() - started)
    if not args.quiet:
        sys.stdout.write(inspection.report())
        if args.out is not None:
            print(f"curves, figures, report and scene in {args.out}")
    sys.stdout.flush()                 # the report before the warnings, on a terminal
    for w in inspection.warnings:
        print(f"warning: {w}", file=sys.stderr)
    if args.view:
        # imported here: meshcat and the viewer add 0.23 s to inspect's start (python -X importtime), for --view only
        from pipeline.inspection.pose_view import view_pose

        return view_pose(limb, inspection.pose, args.up, args.no_browser, args.quiet)
    return 0

