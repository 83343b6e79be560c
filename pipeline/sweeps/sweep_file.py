"""Sweep files: a base study and how its variants differ from it (``docs/sweeps.md``).

A sweep file is a TOML file; every key is declared here with :func:`pipeline.studies.schema.key`,
as the study files' keys are, and :func:`load_sweep` refuses an unknown or misspelt key, a value of
the wrong type or out of bounds, in one line naming the file and the key. The tables that hold
parameters (``[changes]``, ``[grid]``, ``[sample.*]``, ``[case.changes]``) take *dotted names*
(``"time.step"``, ``"load[1].force[3]"``, ``"muscles.BIClong.F0"``, ``"scale.flexors"``), quoted
in TOML; :mod:`pipeline.sweeps.variants` checks each name against the base study and its muscle
set. Paths are relative to the sweep file's folder. The reference part of ``docs/sweeps.md`` is
generated from these declarations (:func:`reference_section`)::

    python -m pipeline.sweeps docs/sweeps.md
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from pipeline.errors import InputError, check_name
from pipeline.studies.schema import key, key_tables, parse
from pipeline.studies.study_file import toml_document

SPACINGS = ("linear", "log")
"""How a ``[grid]`` range ``{ start, stop, count }`` spaces its values."""

SCALE_PREFIX = "scale."
"""Parameter names ``scale.<name>`` are the factors of the ``[[scale]]`` groups."""

_RANGE_KEYS = ("start", "stop", "count", "spacing")
RANGE_DIGITS = 12
"""A range's values are rounded to this many significant digits (the round-off of start + k·step)."""


def _fail(file, item, problem, fix=None):
    raise InputError(problem, file=file, item=item, fix=fix)


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _names(file, item, value) -> dict:
    """A table of dotted names (``[changes]``, ``[grid]``, …), checked to be a non-empty TOML table
    whose keys are written as one quoted name each (``"time.step" = …``, not ``time.step = …``,
    which TOML reads as a table ``time``)."""
    if not isinstance(value, dict) or not value:
        _fail(file, item, f"must be a table of dotted names, got {value!r}",
              f'write [{item}] with lines such as "time.step" = 0.1')
    for name, given in value.items():
        if isinstance(given, dict) and not set(given) <= set(_RANGE_KEYS):
            inner = next(iter(given))
            _fail(file, f"{item}.{name}", "is a table: a dotted name must be quoted in TOML",
                  f'write "{name}.{inner}" = … (with the quotes)')
    return value


def _value(file, item, value):
    """One value a parameter takes: a number, string, boolean or list of numbers (a vector)."""
    if isinstance(value, (str, bool)) or _is_number(value):
        return float(value) if _is_number(value) else value
    if isinstance(value, list) and value and all(_is_number(v) for v in value):
        return [float(v) for v in value]
    _fail(file, item, f"must be a number, string, boolean or list of numbers, got {value!r}")


def _changes(file, item, value) -> dict:
    """``[changes]``, ``[case.changes]``: dotted name → the value every variant (or the case's) takes."""
    return {name: _value(file, f"{item}.{name}", v) for name, v in _names(file, item, value).items()}


def _range(file, item, spec: dict) -> list[float]:
    """The values of a range ``{ start, stop, count, spacing }``: ``count`` of them from start to stop
    inclusive, evenly spaced (``"linear"``) or in geometric progression (``"log"``)."""
    missing = [k for k in ("start", "stop", "count") if k not in spec]
    if missing:
        _fail(file, item, f"range lacks {', '.join(missing)}", "write { start = …, stop = …, count = … }")
    start, stop, count = spec["start"], spec["stop"], spec["count"]
    if not (_is_number(start) and _is_number(stop)):
        _fail(file, item, f"start and stop must be numbers, got {start!r} and {stop!r}")
    if not _is_number(count) or count != int(count) or count < 1:
        _fail(file, item, f"count must be a whole number >= 1, got {count!r}")
    spacing = spec.get("spacing", "linear")
    if spacing not in SPACINGS:
        _fail(file, item, f"unknown spacing {spacing!r}", "use one of: " + ", ".join(SPACINGS))
    n = int(count)
    if n == 1:
        return [float(start)]
    if spacing == "log":
        if not (start > 0 and stop > 0):
            _fail(file, item, f"a log range needs start and stop > 0, got {start:g} and {stop:g}")
        values = [start * (stop / start) ** (k / (n - 1)) for k in range(n)]
    else:
        values = [start + (stop - start) * k / (n - 1) for k in range(n)]
    return [float(f"{v:.{RANGE_DIGITS}g}") for v in values]      # 0.8, not 0.7999999999999999


def _grid(file, item, value) -> dict[str, tuple]:
    """``[grid]``: dotted name → its values, a list (numbers, strings or booleans) or a range."""
    out = {}
    for name, given in _names(file, item, value).items():
        where = f"{item}.{name}"
        if isinstance(given, dict):
            out[name] = tuple(_range(file, where, given))
        elif isinstance(given, list) and given:
            out[name] = tuple(_value(file, where, v) for v in given)
            if len(set(map(repr, out[name]))) < len(out[name]):
                _fail(file, where, "lists a value twice", "give each value once")
        else:
            _fail(file, where, f"must be a list of values or a range, got {given!r}",
                  "write [0.01, 0.02] or { start = 0.01, stop = 0.05, count = 5 }")
    return out


def _pairs(check, text):
    """A reader of ``[sample.<distribution>]``: dotted name → two numbers that ``check(a, b)`` accepts."""
    def read(file, item, value) -> dict[str, tuple[float, float]]:
        out = {}
        for name, given in _names(file, item, value).items():
            if not (isinstance(given, list) and len(given) == 2 and all(_is_number(v) for v in given)):
                _fail(file, f"{item}.{name}", f"must be two numbers, {text}, got {given!r}")
            a, b = (float(v) for v in given)
            if not check(a, b):
                _fail(file, f"{item}.{name}", f"[{a:g}, {b:g}] is not {text}")
            out[name] = (a, b)
        return out
    return read


def _whole(value: float, item: str) -> None:
    if value != int(value):
        raise InputError(f"must be a whole number, got {value:g}", item=item)


@dataclass(frozen=True, kw_only=True)
class SampleSettings:
    """Seeded random samples: ``count`` points, each drawing every parameter named below at once
    (numpy's PCG64 generator; a parameter's draws depend only on the seed, its name and its
    distribution, so adding a parameter leaves the others' draws as they were)."""

    count: float = key("how many points", minimum=1)
    seed: float = key("seed of the random generator (the same seed gives the same points)", minimum=0)
    uniform: dict = key("dotted name → [low, high]: uniform on [low, high)", default_factory=dict,
                        parse=_pairs(lambda a, b: a < b, "low < high"), type_text="table", default_text="none")
    log_uniform: dict = key("dotted name → [low, high]: log-uniform (uniform in log) on [low, high)",
                            default_factory=dict, parse=_pairs(lambda a, b: 0 < a < b, "0 < low < high"),
                            type_text="table", default_text="none")
    normal: dict = key("dotted name → [mean, sd]: normal", default_factory=dict,
                       parse=_pairs(lambda a, b: b > 0, "a mean and an sd > 0"), type_text="table",
                       default_text="none")

    def check(self) -> None:
        _whole(self.count, "count")
        _whole(self.seed, "seed")
        seen = {}
        for kind in ("uniform", "log_uniform", "normal"):
            for name in getattr(self, kind):
                if name in seen:
                    raise InputError(f"is drawn from {seen[name]} and from {kind}", item=f"{kind}.{name}",
                                     fix="give each parameter one distribution")
                seen[name] = kind
        if not seen:
            raise InputError("names no parameter", fix="add [sample.uniform], [sample.log_uniform] or [sample.normal]")

    @property
    def distributions(self) -> dict[str, tuple[str, tuple[float, float]]]:
        """dotted name → (distribution, its two numbers), in the file's order."""
        return {name: (kind, pair) for kind in ("uniform", "log_uniform", "normal")
                for name, pair in getattr(self, kind).items()}


def _scale_name(file, item, value) -> str:
    return check_name(value, file=file, item=item)


@dataclass(frozen=True, kw_only=True)
class ScaleSettings:
    """A group of muscles whose value ``field`` is multiplied by the factor ``scale.<name>`` (a
    parameter like any other: give its values in ``[grid]``, ``[sample.*]`` or ``[changes]``)."""

    name: str = key("the group's name; its factor is the parameter scale.<name>", parse=_scale_name,
                    type_text="string")
    muscles: tuple[str, ...] | None = key("the muscles of the group", None, default_text="every muscle of the set")
    field: str = key('the value scaled, a dotted name inside a muscle ("F0", "L0", "fatigue.F", …)', "F0")


@dataclass(frozen=True, kw_only=True)
class CaseSettings:
    """A named case (a motion, a trial, a subject): the values it sets, together (one ``[[case]]``
    table each; the cases are one more axis of the sweep)."""

    name: str = key("the case's name (the table's column case)", parse=_scale_name, type_text="string")
    changes: dict = key("dotted name → value, e.g. \"motion.file\" = \"walk2.mot\"", default_factory=dict,
                        parse=_changes, type_text="table", default_text="none")


@dataclass(frozen=True, kw_only=True)
class SweepPlotSettings:
    """The figure drawn at the end: a heat map of ``figure`` over the parameters ``x`` and ``y`` (the
    median over any other parameter), or its distribution when the sweep has fewer than two
    parameters of more than one value."""

    figure: str = key("the table's column drawn", "failure_time_s")
    x: str | None = key("the parameter along x", None, default_text="the first parameter of more than one value")
    y: str | None = key("the parameter along y", None, default_text="the second parameter of more than one value")


@dataclass(frozen=True, kw_only=True)
class SweepSettings:
    """A sweep: the variants of a base study. Their parameter values are the combinations of the
    axes: every point of ``[grid]`` (all combinations of its parameters), every point of ``[sample]``,
    every ``[[case]]``; a sweep with none of them is the base study once. Not keys: ``file``, the sweep
    file itself, and ``document``, the TOML it was read from."""

    file: Path
    document: dict = field(default_factory=dict, compare=False, repr=False)
    title: str = key("title of the table and the plot", "", default_text="the file's name")
    study: Path = key("the base study file, relative to the sweep file")
    changes: dict = key("dotted name → value that every variant takes", default_factory=dict, parse=_changes,
                        type_text="table", default_text="none")
    grid: dict = key("dotted name → list of values (or a range { start, stop, count, spacing }): every "
                     "combination", default_factory=dict, parse=_grid, type_text="table", default_text="none")
    sample: SampleSettings | None = key("seeded random samples", None)
    scale: tuple[ScaleSettings, ...] = key("scale factors over groups of muscles", ())
    case: tuple[CaseSettings, ...] = key("named cases: motions, trials, subjects", ())
    batch: float = key("variants per Dask task; 0: as many as give about 25 tasks per worker, at most 64", 0.0,
                       minimum=0.0)
    plot: SweepPlotSettings = key("the figure drawn at the end", default_factory=SweepPlotSettings)

    def check(self) -> None:
        _whole(self.batch, "batch")
        swept = {name: "grid" for name in self.grid}
        for name in self.sample.distributions if self.sample else ():
            if name in swept:
                raise InputError("is in [grid] and in [sample]", item=f"sample.{name}",
                                 fix="give each parameter one axis")
            swept[name] = "sample"
        for name in self.changes:
            if name in swept:
                raise InputError(f"is set by [changes] and swept by [{swept[name]}]", item=f"changes.{name}",
                                 fix="remove one of them")
        names = [c.name for c in self.case]
        for k, case in enumerate(self.case):
            if case.name in names[:k]:
                raise InputError(f"case {case.name!r} is given twice", item=f"case[{k + 1}].name",
                                 fix="give each case its own name")
            for name in case.changes:
                if name in swept:
                    raise InputError(f"is set by the case and swept by [{swept[name]}]",
                                     item=f"case[{k + 1}].changes.{name}", fix="remove one of them")
        groups = [s.name for s in self.scale]
        for k, s in enumerate(self.scale):
            if s.name in groups[:k]:
                raise InputError(f"scale {s.name!r} is given twice", item=f"scale[{k + 1}].name",
                                 fix="give each group its own name")
        for name in [*swept, *self.changes, *(n for c in self.case for n in c.changes)]:
            if name.startswith(SCALE_PREFIX) and name[len(SCALE_PREFIX):] not in groups:
                raise InputError(f"names no [[scale]] group ({', '.join(groups) or 'there is none'})",
                                 item=name, fix="declare it: [[scale]] name = …, muscles = […], field = …")

    @property
    def parameters(self) -> list[str]:
        """The swept parameters, in the file's order: [grid], then [sample]."""
        return [*self.grid, *(self.sample.distributions if self.sample else ())]


def read_sweep(file: Path, document: dict) -> SweepSettings:
    """The settings of the sweep file ``file`` whose parsed TOML is ``document``, validated."""
    settings = parse(SweepSettings, document, "", file, fixed={"file": file, "document": document})
    return settings if settings.title else replace(settings, title=file.stem)


def load_sweep(path: str | Path) -> SweepSettings:
    """Read and validate a sweep file; a missing file, bad TOML or a bad key is an :class:`InputError`."""
    return read_sweep(*toml_document(path, "sweep file"))


REFERENCE_HEADING = "## Every key"
"""The heading of ``docs/sweeps.md`` above which the page is prose and below which it is generated."""


def reference_section() -> str:
    """The generated part of ``docs/sweeps.md``: every key of a sweep file."""
    lines = [REFERENCE_HEADING, "",
             "Generated from the declarations in `pipeline/sweeps/sweep_file.py` by "
             "`python -m pipeline.sweeps docs/sweeps.md` (`tests/test_sweep_variants.py` fails while it is out "
             "of date).", ""]
    return "\n".join(lines + key_tables(SweepSettings)).rstrip() + "\n"
