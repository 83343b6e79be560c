"""Motions: joint coordinates over time, low-pass filtered, with velocities and accelerations.

A :class:`MeasuredMotion` holds the time [s] and the values of named coordinates,
radians for rotations and metres for translations. It is read from our CSV
or an OpenSim ``.mot``/``.sto`` file by :func:`load_motion`.

Rotations and translations
    ``inDegrees=yes`` (or a CSV unit ``deg``) converts rotations to radians
    and leaves translations alone. A coordinate is a translation if it is
    listed in ``translations=``; without that list, OpenSim's naming
    convention decides: names ending in ``_tx``, ``_ty`` or ``_tz`` (gait2392:
    ``pelvis_tx/ty/tz``) are translations, every other coordinate a rotation.
    Pass the list when a model names its translations otherwise.
    :attr:`MeasuredMotion.read_as_radians` keeps, for each rotation read as
    radians, where the file says so (the header line ``inDegrees=no``, the
    column's unit, or no unit at all) and how to say degrees instead: a study
    whose angles no joint can take names that line
    (:mod:`pipeline.studies.inputs`).

Velocities and accelerations
    :meth:`MeasuredMotion.sample` evaluates a quintic interpolating spline through the
    (filtered) samples, with natural end conditions (3rd and 4th derivatives
    zero at both ends), and its first two derivatives. This is the function
    OpenSim's ``GCVSplineSet(5, storage)`` builds with its default error
    variance 0 ("fit the data points exactly"): Woltring's smoothing spline of
    half-order 3 in the limit of no smoothing is the natural quintic
    interpolant. The smoothing is done by the filter, not by the spline.

Filtering (:meth:`MeasuredMotion.filtered`) and the splines are in :mod:`pipeline.io.signals`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.signals import QUINTIC_POINTS, lowpass, natural_spline, opensim_lowpass, resample_uniform, uniform_step
from pipeline.io.tables import TIME, Table, missing_column_error, read_table

TRANSLATION_SUFFIXES = ("_tx", "_ty", "_tz")
_DEGREE_UNITS = {"deg", "degree", "degrees", "°"}
_RADIAN_UNITS = {"rad", "radian", "radians", "", "-"}
_METRE_UNITS = {"m", "", "-"}


def is_translation(name: str) -> bool:
    """OpenSim's convention: coordinates named ``*_tx``, ``*_ty``, ``*_tz`` are translations."""
    return name.endswith(TRANSLATION_SUFFIXES)


@dataclass(frozen=True, eq=False)
class MeasuredMotion:
    """Coordinates over time: ``values[:, k]`` is ``coordinates[k]`` [rad or m] at ``time`` [s].

    ``translations``: the coordinates in metres (the others are rotations in rad).
    ``data_range``: the time span of the measured data; wider grids (OpenSim
    padding) extend beyond it. ``processing`` says how the values were made.
    ``read_as_radians``: rotation column → (where the file says it is in radians, how to say degrees).
    """

    time: np.ndarray
    values: np.ndarray
    coordinates: tuple[str, ...]
    translations: frozenset[str] = frozenset()
    source: str = ""
    processing: str = "raw"
    data_range: tuple[float, float] | None = None
    read_as_radians: dict[str, tuple[str, str]] = field(default_factory=dict)
    _spline: object = field(default=None, init=False, repr=False)

    def __post_init__(self):
        time = np.asarray(self.time, dtype=float).reshape(-1)
        values = np.asarray(self.values, dtype=float)
        if values.ndim == 1:
            values = values[:, None]
        coords = tuple(self.coordinates)
        if values.shape != (len(time), len(coords)):
            raise InputError(f"values have shape {values.shape}, expected ({len(time)}, {len(coords)})",
                             file=self.source or None, item="motion")
        if len(time) < QUINTIC_POINTS:
            raise InputError(f"{len(time)} frames; at least {QUINTIC_POINTS} are needed for velocities "
                             "and accelerations", file=self.source or None, item="time")
        if np.any(np.diff(time) <= 0):
            raise InputError("time does not increase", file=self.source or None, item="time")
        if not np.all(np.isfinite(values)):
            i, k = np.argwhere(~np.isfinite(values))[0]
            raise InputError(f"{values[i, k]:g} at time {time[i]:.10g} s", file=self.source or None,
                             item=f"column '{coords[k]}'", fix="fill the gap (interpolate) or cut the time range")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "coordinates", coords)
        object.__setattr__(self, "translations", frozenset(self.translations) & set(coords))
        if self.data_range is None:
            object.__setattr__(self, "data_range", (float(time[0]), float(time[-1])))
        object.__setattr__(self, "_spline", natural_spline(time, values, 5))

    def __len__(self) -> int:
        return len(self.time)

    def index(self, name: str) -> int:
        """Column of coordinate ``name``; InputError with the nearest names if absent."""
        try:
            return self.coordinates.index(name)
        except ValueError:
            raise missing_column_error(name, self.coordinates, self.source or None) from None

    def select(self, coordinates: Sequence[str]) -> MeasuredMotion:
        """The same motion with only ``coordinates``, in that order."""
        idx = [self.index(c) for c in coordinates]
        return MeasuredMotion(self.time, self.values[:, idx], tuple(coordinates), self.translations,
                              self.source, self.processing, self.data_range,
                              {c: r for c, r in self.read_as_radians.items() if c in coordinates})

    def sample(self, times, coordinates: Sequence[str] | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at ``times`` [s], each of shape (len(times), n_coordinates).

        Columns follow ``coordinates`` (default: :attr:`coordinates`); units
        rad, rad/s, rad/s² (m, m/s, m/s² for translations). From the natural
        quintic spline through the samples (module docstring).
        """
        t = np.atleast_1d(np.asarray(times, dtype=float))
        lo, hi = self.time[0], self.time[-1]
        slack = 1e-9 * max(1.0, abs(hi - lo))
        if t.size and (t.min() < lo - slack or t.max() > hi + slack):
            raise InputError(f"times {t.min():.6g}–{t.max():.6g} s lie outside the motion "
                             f"({lo:.6g}–{hi:.6g} s)", file=self.source or None, item="time",
                             fix="sample within the motion's time range")
        t = np.clip(t, lo, hi)
        spline = self._spline
        q, qd, qdd = spline(t), spline(t, 1), spline(t, 2)
        if coordinates is not None:
            idx = [self.index(c) for c in coordinates]
            q, qd, qdd = q[:, idx], qd[:, idx], qdd[:, idx]
        return q, qd, qdd

    def filtered(self, cutoff_hz: float = 6.0, method: str = "butterworth", order: int = 4) -> MeasuredMotion:
        """Low-pass filtered copy.

        ``method="butterworth"``: :func:`lowpass` (zero-lag, total ``order``) on
        the motion's samples, resampled first onto a uniform grid (mean step,
        quintic interpolation) if they are not uniform.
        ``method="opensim"``: :func:`opensim_lowpass`, OpenSim's
        InverseDynamicsTool filtering; the result lives on OpenSim's padded
        grid (``data_range`` keeps the measured span).
        """
        if method == "butterworth":
            time, values = self.time, self.values
            try:
                uniform_step(time)
            except InputError:
                time, values = resample_uniform(time, values)
            out = lowpass(time, values, cutoff_hz, order)
            note = f"butterworth zero-lag order {order}, {cutoff_hz:g} Hz"
        elif method == "opensim":
            time, out = opensim_lowpass(self.time, self.values, cutoff_hz)
            note = f"opensim IIR (3rd order, forward-backward, padded), {cutoff_hz:g} Hz"
        else:
            raise InputError(f"unknown filter method '{method}'", item="method",
                             fix="use 'butterworth' or 'opensim'")
        return MeasuredMotion(time, out, self.coordinates, self.translations, self.source, note, self.data_range,
                              self.read_as_radians)

    def opensim_times(self, start: float, end: float) -> np.ndarray:
        """The frames OpenSim's InverseDynamicsTool solves for ``time_range = start end``.

        The grid times from the last one <= max(start, first time) to the last
        one <= min(end, last time) (``Storage::findIndex``).
        """
        t = self.time
        t0, t1 = max(start, t[0]), min(end, t[-1])
        i0 = max(int(np.searchsorted(t, t0, side="right")) - 1, 0)
        i1 = max(int(np.searchsorted(t, t1, side="right")) - 1, 0)
        return t[i0:i1 + 1].copy()


def motion_from_table(table: Table, coordinates: Iterable[str] | None = None, *,
                      translations: Iterable[str] | None = None,
                      in_degrees: bool | None = None) -> MeasuredMotion:
    """A :class:`MeasuredMotion` from a table with a ``time`` column (units as in :func:`load_motion`)."""
    file = table.source or None
    if TIME not in table.columns:
        raise InputError("no 'time' column", file=file, item="column 'time'",
                         fix="the first column must be time [s]")
    names = [n for n in table.names if n != TIME] if coordinates is None else list(coordinates)
    if not names:
        raise InputError("no coordinate columns besides time", file=file)
    columns = [table.column(n) for n in names]
    trans = {n for n in names if is_translation(n)} if translations is None else set(translations)
    storage = (bool(table.header) or table.in_degrees is not None
               or Path(table.source).suffix.lower() in (".sto", ".mot"))
    degrees = table.in_degrees if in_degrees is None else in_degrees
    values = np.column_stack(columns).astype(float)
    radians = {}
    for k, name in enumerate(names):
        unit = table.units.get(name, "").strip()
        ulow = unit.lower()
        if name in trans:
            if ulow not in _METRE_UNITS:
                raise InputError(f"translation in unit '{unit}'", file=file, item=f"column '{name}'",
                                 fix="give translations in m")
            continue
        if ulow in _DEGREE_UNITS:
            convert = True if in_degrees is None else in_degrees
        elif unit and ulow not in _RADIAN_UNITS:
            raise InputError(f"rotation in unit '{unit}'", file=file, item=f"column '{name}'",
                             fix="give rotations in rad or deg (or list the column in translations=)")
        elif degrees is None:
            if storage:
                raise InputError("the header does not say whether angles are in degrees",
                                 file=file, item="header inDegrees",
                                 fix="add 'inDegrees=yes' or 'inDegrees=no' before endheader, "
                                     "or pass in_degrees=")
            convert = False  # CSV without a unit: radians, the project convention
        else:
            convert = degrees
        if convert:
            values[:, k] = np.deg2rad(values[:, k])
        else:
            radians[name] = _radians_declaration(table, name, unit, in_degrees)
    return MeasuredMotion(table[TIME], values, tuple(names), frozenset(trans), table.source, read_as_radians=radians)


def _radians_declaration(table: Table, name: str, unit: str, in_degrees: bool | None) -> tuple[str, str]:
    """(where ``table`` says its column ``name`` is in radians, how to say degrees instead)."""
    if in_degrees is False:
        return "read with in_degrees=False", "pass in_degrees=True"
    if table.in_degrees is False:
        return (f"header line {table.in_degrees_line} 'inDegrees=no'",
                f"set inDegrees=yes in the header of {Path(table.source).name}")
    if unit:
        return f"unit '{unit}'", f"give the column the unit deg ('# {name} [deg]')"
    return ("no unit (radians, the CSV convention)",
            f"give the column the unit deg: a line '# {name} [deg]' above the header row")


def load_motion(path: str | Path, coordinates: Iterable[str] | None = None, *,
                translations: Iterable[str] | None = None, in_degrees: bool | None = None,
                lowpass_hz: float | None = None, method: str = "butterworth") -> MeasuredMotion:
    """Read a motion from CSV or OpenSim .mot/.sto; rotations to rad, translations in m.

    ``coordinates``: the columns to keep (default all but time); a missing
    one raises InputError with the nearest names. ``translations``: the
    coordinates in metres (default: names ending in _tx/_ty/_tz).
    ``in_degrees``: overrides the header (.sto/.mot ``inDegrees``; CSV columns
    with unit ``deg`` are converted, others are radians). ``lowpass_hz``:
    filter with :meth:`MeasuredMotion.filtered` (``method`` "butterworth" or "opensim").
    """
    table = read_table(path)
    motion = motion_from_table(table, coordinates, translations=translations, in_degrees=in_degrees)
    if lowpass_hz is not None:
        motion = motion.filtered(lowpass_hz, method=method)
    return motion
