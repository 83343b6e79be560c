"""The limb ``inspect`` looks at: a URDF and its muscle set, and the joint angles it is asked for.

A limb folder (``robots/<limb>/``) holds one ``*.urdf`` and, beside it, ``muscles.toml``;
``--urdf`` and ``--muscles`` name other files (a folder with several URDFs, a second muscle set).
A URDF without a muscle set is a limb too: the first step of authoring one.

Angles are given in degrees (``elbow=90``) and must lie within the joint's URDF ``<limit>``
(give or take :data:`pipeline.studies.inputs.LIMIT_TOLERANCE`); a joint not given stays at 0, or at
the limit nearest to 0 when 0 is outside its range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.multibody.natural_coordinates import Model, load_model
from pipeline.musculoskeletal.curves import joint_range
from pipeline.musculoskeletal.muscle_set import MuscleSet, load_muscle_set
from pipeline.musculoskeletal.paths import MusclePaths
from pipeline.studies.inputs import LIMIT_TOLERANCE

MUSCLE_SET_FILE = "muscles.toml"
"""The muscle set of a limb folder."""


@dataclass(frozen=True)
class Limb:
    """A URDF (``model``) and its muscle set (``muscle_set`` and its ``paths`` bound to the model; None
    for a URDF alone), read and checked; ``urdf`` and ``muscle_file`` the files."""

    urdf: Path
    model: Model
    muscle_file: Path | None = None
    muscle_set: MuscleSet | None = None
    paths: MusclePaths | None = None

    @property
    def files(self) -> list[Path]:
        """The files the limb is read from: the URDF, its meshes and the muscle set."""
        meshes = [v.mesh for link in self.model.spec.links.values() for v in link.visuals if v.geometry == "mesh"]
        return [self.urdf, *meshes] + ([self.muscle_file] if self.muscle_file else [])

    @property
    def muscle_names(self) -> list[str]:
        return [] if self.muscle_set is None else self.muscle_set.names


def _folder_urdf(folder: Path) -> Path:
    if not folder.is_dir():
        what = "is a file, not a limb folder" if folder.exists() else "limb folder not found"
        raise InputError(what, file=folder, item="LIMB",
                         fix="give the folder that holds the URDF and muscles.toml, or --urdf FILE")
    urdfs = sorted(folder.glob("*.urdf"))
    if len(urdfs) != 1:
        names = ", ".join(p.name for p in urdfs)
        found = f"holds {len(urdfs)} URDF files ({names})" if urdfs else "holds no .urdf file"
        raise InputError(found, file=folder, item="LIMB", fix="name the URDF with --urdf FILE")
    return urdfs[0]


def load_limb(folder: str | Path | None = None, urdf: str | Path | None = None,
              muscles: str | Path | None = None) -> Limb:
    """The limb of ``folder`` (its one URDF and its ``muscles.toml`` if it has one), or of the files
    ``urdf`` and ``muscles``, which replace the folder's; every problem is an :class:`InputError`."""
    folder = None if folder is None else Path(folder)
    if urdf is None:
        if folder is None:
            raise InputError("no limb given", item="LIMB", fix="give a limb folder, or --urdf FILE [--muscles FILE]")
        urdf = _folder_urdf(folder)
    elif folder is not None and not folder.is_dir():
        _folder_urdf(folder)
    if muscles is None and folder is not None and (folder / MUSCLE_SET_FILE).is_file():
        muscles = folder / MUSCLE_SET_FILE
    model = load_model(urdf)
    if muscles is None:
        return Limb(Path(urdf), model)
    muscle_set = load_muscle_set(muscles)
    return Limb(Path(urdf), model, Path(muscles), muscle_set, MusclePaths(model, muscle_set))


def default_angle(model: Model, joint: str) -> float:
    """0, or the limit of ``joint`` nearest to 0 when 0 lies outside its range [rad]."""
    lower, upper = joint_range(model, joint)
    return float(np.clip(0.0, lower, upper))


def checked_joint(model: Model, joint: str, item: str) -> str:
    """``joint``, a revolute or continuous joint of the model (else the :class:`InputError` about ``item``)."""
    if joint not in model.moving_joints:
        kind = next((j.type for j in model.joints if j.name == joint), None)
        problem = (f"'{joint}' is a {kind} joint: it has no angle" if kind else
                   f"no joint '{joint}' in {model.file.name}")
        raise InputError(problem, file=model.file, item=item, fix="use one of: " + ", ".join(model.moving_joints))
    return joint


def _within(model: Model, joint: str, degrees: float, item: str) -> float:
    """``degrees`` in radians, checked to be finite and within the joint's range."""
    if isinstance(degrees, bool) or not isinstance(degrees, (int, float)) or not math.isfinite(degrees):
        raise InputError(f"{degrees!r} is not a finite number of degrees", file=model.file, item=item,
                         fix="give the angle in degrees, e.g. elbow=90")
    lower, upper = joint_range(model, joint)
    angle = math.radians(degrees)
    if not lower - LIMIT_TOLERANCE <= angle <= upper + LIMIT_TOLERANCE:
        raise InputError(f"{degrees:g}° is outside the range of joint '{joint}' in {model.file.name}, "
                         f"[{math.degrees(lower):.6g}, {math.degrees(upper):.6g}]°", file=model.file, item=item,
                         fix="give an angle within the joint's <limit>, or widen the <limit> in the URDF")
    return float(np.clip(angle, lower, upper))


def checked_pose(model: Model, degrees: dict[str, float] | None = None, what: str = "pose") -> dict[str, float]:
    """Every revolute or continuous joint's angle [rad]: those of ``degrees`` (joint → angle [deg]), each
    within its joint's range, the others at :func:`default_angle`; ``what`` names the angles in messages
    (``--pose``)."""
    pose = {j: default_angle(model, j) for j in model.moving_joints}
    for joint, value in (degrees or {}).items():
        item = f"{what} {joint}={value}"
        checked_joint(model, joint, item)
        pose[joint] = _within(model, joint, value, item)
    return pose


def checked_ranges(model: Model, degrees: dict[str, tuple[float, float]] | None = None,
                   what: str = "range") -> dict[str, tuple[float, float]]:
    """Every revolute or continuous joint's sweep (lower, upper) [rad]: those of ``degrees`` (joint →
    (lower, upper) [deg]), within the joint's range and not empty, the others its whole range
    (:func:`pipeline.musculoskeletal.curves.joint_range`)."""
    ranges = {j: joint_range(model, j) for j in model.moving_joints}
    for joint, (lower, upper) in (degrees or {}).items():
        item = f"{what} {joint}={lower}:{upper}"
        checked_joint(model, joint, item)
        lo, hi = (_within(model, joint, v, item) for v in (lower, upper))
        if not lo < hi:
            raise InputError(f"the range {lower}:{upper}° is empty", file=model.file, item=item,
                             fix="give LOWER < UPPER")
        ranges[joint] = (lo, hi)
    return ranges
