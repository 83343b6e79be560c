"""External loads: OpenSim ExternalLoads XML and its force data (ground reaction forces).

An ExternalLoads file (``subject01_walk1_grf.xml``) lists ``<ExternalForce>``
objects and names a data file (``<datafile>``, a .mot/.sto, relative to the
XML's folder). Each force says

- ``applied_to_body``: the body (link) that receives the load;
- ``force_expressed_in_body`` / ``point_expressed_in_body``: the frames of the
  force (and torque) and of the point, ``ground`` by default;
- ``force_identifier``, ``point_identifier``, ``torque_identifier``: column
  prefixes in the data file, completed by ``x``, ``y``, ``z``
  (``ground_force_v`` -> ``ground_force_vx/vy/vz``). As OpenSim's
  ``Storage::getDataForIdentifier`` does, a prefix that is not followed by
  x/y/z is accepted when exactly three columns start with it (in file order).

The torque columns carry the free moment (for force plates: about the
vertical axis at the centre of pressure). A force without a point acts at the
body origin; a missing force or torque identifier means zero.

Sampling: OpenSim fits each column with a cubic GCVSpline of error variance 0
(an interpolating natural cubic spline; linear for 2–3 samples, constant for
one) and evaluates it at the solver's times. :func:`read_external_loads` does
the same at ``times``. OpenSim does **not** filter the force data in inverse
dynamics; ``lowpass_cutoff_frequency_for_load_kinematics`` filters only the
model kinematics used to carry body-expressed points (reported here as
:attr:`ExternalLoadsSetup.kinematics_cutoff_hz`). ``lowpass_hz=`` filters the
force data with :func:`pipeline.io.signals.lowpass` (zero-lag Butterworth, order
4) before sampling, if asked.

Frames: forces expressed in ground are returned as they are. A force or point
expressed in a body is returned in that body's frame and flagged by
``force_expressed_in`` / ``point_expressed_in``; carrying it to ground needs
the kinematics and is the caller's (inverse dynamics') job.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.osim.model import OSIM_GROUND
from pipeline.io.osim.reader import parse_xml
from pipeline.io.signals import lowpass, natural_spline
from pipeline.io.tables import TIME, Table, missing_column_error, read_table


@dataclass(frozen=True)
class ExternalForceSpec:
    """One ``<ExternalForce>`` of the XML: where it acts and where its data are."""

    name: str
    body: str
    force_expressed_in: str = OSIM_GROUND
    point_expressed_in: str = OSIM_GROUND
    force_identifier: str = ""
    point_identifier: str = ""
    torque_identifier: str = ""


@dataclass(frozen=True)
class ExternalLoadsSetup:
    """The parsed ExternalLoads XML (no data read yet)."""

    name: str
    forces: tuple[ExternalForceSpec, ...]
    data_file: Path | None
    kinematics_file: Path | None = None
    kinematics_cutoff_hz: float | None = None
    source: str = ""


@dataclass(frozen=True, eq=False)
class ExternalForce:
    """A load on ``body`` sampled at ``time`` [s].

    ``force`` (n, 3) [N] and ``torque`` (n, 3) [N·m] in ``force_expressed_in``;
    ``point`` (n, 3) [m] in ``point_expressed_in``; the torque is the free
    moment, applied in addition to the force at the point.
    """

    name: str
    body: str
    force_identifier: str
    point_identifier: str
    torque_identifier: str
    force_expressed_in: str
    point_expressed_in: str
    time: np.ndarray
    force: np.ndarray
    point: np.ndarray
    torque: np.ndarray

    @property
    def in_ground(self) -> bool:
        """True if force, torque and point are all expressed in ground."""
        return self.force_expressed_in == OSIM_GROUND and self.point_expressed_in == OSIM_GROUND

    def moment_about(self, origin) -> np.ndarray:
        """Moment [N·m] (n, 3) about ``origin`` (3,) or (n, 3): (p − o) × F + T (in ground)."""
        return np.cross(self.point - np.asarray(origin, dtype=float), self.force) + self.torque


def _text(element: ET.Element, tag: str, default: str = "") -> str:
    child = element.find(tag)
    if child is None or child.text is None:
        return default
    return child.text.strip()


def read_external_loads_setup(path: str | Path) -> ExternalLoadsSetup:
    """Parse an OpenSim ExternalLoads XML file; errors name the file and the element."""
    path = Path(path)
    root = parse_xml(path, "external loads file")
    loads = root if root.tag == "ExternalLoads" else root.find(".//ExternalLoads")
    if loads is None:
        raise InputError("no <ExternalLoads> element", file=path,
                         fix="give an OpenSim ExternalLoads file (e.g. subject01_walk1_grf.xml)")
    specs = []
    for k, ef in enumerate(loads.iter("ExternalForce")):
        name = ef.get("name") or f"ExternalForce_{k + 1}"
        if _text(ef, "isDisabled").lower() == "true" or _text(ef, "appliesForce").lower() == "false":
            continue
        body = _text(ef, "applied_to_body")
        if not body:
            raise InputError("has no applied_to_body", file=path, item=f"ExternalForce '{name}'",
                             fix="name the body the force is applied to")
        spec = ExternalForceSpec(
            name, body,
            _text(ef, "force_expressed_in_body") or OSIM_GROUND,
            _text(ef, "point_expressed_in_body") or OSIM_GROUND,
            _text(ef, "force_identifier"), _text(ef, "point_identifier"), _text(ef, "torque_identifier"))
        if not spec.force_identifier and not spec.torque_identifier:
            raise InputError("has neither a force_identifier nor a torque_identifier", file=path,
                             item=f"ExternalForce '{name}'")
        if spec.point_identifier and not spec.force_identifier:
            raise InputError("has a point but no force", file=path, item=f"ExternalForce '{name}'")
        specs.append(spec)
    if not specs:
        raise InputError("no enabled <ExternalForce>", file=path)

    def relative(text: str) -> Path | None:
        if not text or text == "Unassigned":
            return None
        p = Path(text)
        return p if p.is_absolute() else path.parent / p

    cutoff_text = _text(loads, "lowpass_cutoff_frequency_for_load_kinematics")
    cutoff = None
    if cutoff_text:
        try:
            cutoff = float(cutoff_text)
        except ValueError:
            raise InputError(f"'{cutoff_text}' is not a number", file=path,
                             item="lowpass_cutoff_frequency_for_load_kinematics") from None
        cutoff = cutoff if cutoff > 0 else None
    return ExternalLoadsSetup(loads.get("name", path.stem), tuple(specs), relative(_text(loads, "datafile")),
                              relative(_text(loads, "external_loads_model_kinematics_file")), cutoff, str(path))


def _columns_for(table: Table, spec: ExternalForceSpec, kind: str, identifier: str, setup_file: str) -> list[str]:
    names = table.names
    for suffixes in ("xyz", "XYZ"):
        cols = [identifier + s for s in suffixes]
        if all(c in table.columns for c in cols):
            return cols
    starting = [n for n in names if n.startswith(identifier) and n != TIME]
    if len(starting) == 3:
        return starting
    wanted = identifier + "x"
    err = missing_column_error(wanted, names, table.source)
    raise InputError(f"{kind}_identifier '{identifier}' needs columns {identifier}x, {identifier}y, "
                     f"{identifier}z in {table.source}", file=setup_file,
                     item=f"ExternalForce '{spec.name}'", fix=err.fix)


def _check_body(name: str, role: str, spec: ExternalForceSpec, bodies: set[str] | None, file: str) -> None:
    if bodies is None or name == OSIM_GROUND or name in bodies:
        return
    err = missing_column_error(name, sorted(bodies), None)
    raise InputError(f"{role} '{name}' is not a body of the model", file=file,
                     item=f"ExternalForce '{spec.name}'", fix=err.fix.replace("columns are", "bodies are"))


def _sampler(time: np.ndarray, data: np.ndarray):
    """OpenSim's GCVSpline of error variance 0: cubic for >= 4 samples, linear for 2–3, constant for one."""
    n = len(time)
    if n == 1:
        return lambda t: np.repeat(data[:1], len(t), axis=0)
    return natural_spline(time, data, 3 if n >= 4 else 1)


def external_forces_from_table(setup: ExternalLoadsSetup, table: Table, times=None, *,
                               lowpass_hz: float | None = None,
                               bodies: Iterable[str] | None = None) -> list[ExternalForce]:
    """The forces of ``setup`` with data from ``table``, sampled at ``times`` (default: the data times)."""
    if TIME not in table.columns:
        raise InputError("no 'time' column", file=table.source, item="column 'time'")
    body_set = None if bodies is None else set(bodies)
    t_data = table[TIME]
    t = t_data if times is None else np.atleast_1d(np.asarray(times, dtype=float))
    if times is not None and t.size and (t.min() < t_data[0] - 1e-9 or t.max() > t_data[-1] + 1e-9):
        raise InputError(f"times {t.min():.6g}–{t.max():.6g} s lie outside the load data "
                         f"({t_data[0]:.6g}–{t_data[-1]:.6g} s)", file=table.source, item="time",
                         fix="choose a time range covered by the force data")
    n = len(t)
    out = []
    for spec in setup.forces:
        for role, body in (("applied_to_body", spec.body),
                           ("force_expressed_in_body", spec.force_expressed_in),
                           ("point_expressed_in_body", spec.point_expressed_in)):
            _check_body(body, role, spec, body_set, setup.source)
        blocks = {}
        for kind, ident in (("force", spec.force_identifier), ("point", spec.point_identifier),
                            ("torque", spec.torque_identifier)):
            if not ident:
                blocks[kind] = None
                continue
            cols = _columns_for(table, spec, kind, ident, setup.source)
            data = np.column_stack([table[c] for c in cols])
            if lowpass_hz is not None:
                data = lowpass(t_data, data, lowpass_hz, 4)
            blocks[kind] = data
        sampled = {k: (np.zeros((n, 3)) if d is None else _sampler(t_data, d)(t)) for k, d in blocks.items()}
        point_frame = spec.point_expressed_in if spec.point_identifier else spec.body
        out.append(ExternalForce(spec.name, spec.body, spec.force_identifier, spec.point_identifier,
                                 spec.torque_identifier, spec.force_expressed_in, point_frame,
                                 np.array(t, dtype=float), sampled["force"], sampled["point"],
                                 sampled["torque"]))
    return out


def read_external_loads_data(path: str | Path, data_file: str | Path | None = None
                             ) -> tuple[ExternalLoadsSetup, Table]:
    """The ExternalLoads XML ``path`` and its data table (``data_file`` overrides ``<datafile>``)."""
    setup = read_external_loads_setup(path)
    data = Path(data_file) if data_file is not None else setup.data_file
    if data is None:
        raise InputError("names no <datafile>", file=path, item="datafile",
                         fix="add <datafile>forces.mot</datafile> or pass data_file=")
    if data.is_dir():
        raise InputError(f"'{data}' is a folder, not a file", file=path, item="datafile",
                         fix="name the force data file (.mot/.sto), relative to the XML file's folder")
    if not data.is_file():
        raise InputError(f"data file '{data}' not found", file=path, item="datafile",
                         fix="paths are relative to the XML file's folder")
    return setup, read_table(data)


def read_external_loads(path: str | Path, times=None, *, lowpass_hz: float | None = None,
                        data_file: str | Path | None = None,
                        bodies: Iterable[str] | None = None) -> list[ExternalForce]:
    """Read an ExternalLoads XML and its data; one :class:`ExternalForce` per enabled force.

    ``times`` [s]: sample there (natural cubic spline, as OpenSim); default the
    data file's times. ``data_file`` overrides ``<datafile>``. ``bodies``:
    the model's body names, to check ``applied_to_body`` and the frames.
    ``lowpass_hz``: zero-lag Butterworth on the data first (OpenSim does not).
    """
    setup, table = read_external_loads_data(path, data_file)
    return external_forces_from_table(setup, table, times, lowpass_hz=lowpass_hz, bodies=bodies)
