r"""Tables of results over time: CSV with units in the header, OpenSim .sto.

A table is a mapping ``column name -> 1-D array`` (all the same length, the
first column usually ``time``) plus a unit per column. CSV files (UTF-8) carry a
``# <title>`` line and one ``# <column> [<unit>]: <description>`` comment line
per column above the header row; :func:`read_table` and
``pandas.read_csv(..., comment='#')`` read them back (numpy's
``genfromtxt(names=True)`` would take the first ``#`` line for the header: skip
the comment lines first).

Free text (the title, the descriptions) is written on one line whatever it holds:
a backslash is written ``\\``, a line break ``\n`` (``\r``, or ``\uXXXX`` for the
other line separators), and :func:`read_table` undoes it (:func:`one_line`,
:func:`from_one_line`); commas and quotes in a ``#`` line need nothing, since CSV
readers skip the line. The header row is written by the :mod:`csv` module (a
label with a comma or a quote would be quoted; the names the studies write never
need it: :func:`pipeline.errors.name_problem`).

Readers (:func:`read_table`) accept

- our CSV (the ``# name [unit]: description`` lines restore units and
  descriptions, a first ``#`` line that is not of that form is the title);
- plain CSV (one header row of names, then numbers);
- OpenSim storage files ``.sto`` / ``.mot``: header lines up to
  ``endheader`` (the first line is the name; ``key=value`` lines such as
  ``version``, ``nRows``, ``nColumns``, ``inDegrees``; older SIMM-style
  ``datarows``/``datacolumns``/``name``/``range`` lines with a space instead of
  ``=``; free text), then a row of column labels and rows of numbers separated
  by tabs or any whitespace. ``inDegrees`` becomes :attr:`Table.in_degrees`,
  ``units.<column>=`` lines (written by :func:`write_sto`) the units, every
  other header entry :attr:`Table.header`.

Every problem raises :class:`~pipeline.errors.InputError` naming the file and
the item: unreadable or malformed file, a cell that is not a number (line and
column), NaN or infinity (column and time), time not increasing (line), a requested column
missing (with the nearest names), a header whose column count is not the labels'. A header whose
row count (``nRows``, ``datarows``) or SIMM ``range`` is not what the rows hold (old files often
keep a template's header) gives one :class:`~pipeline.errors.InputWarning` and every row there
is is read, as OpenSim's TimeSeriesTable does.
"""

from __future__ import annotations

import csv
import difflib
import io
import re
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.errors import InputError, InputWarning, require_file


@dataclass
class Table:
    """Columns of equal length, each with a unit and an optional description."""

    columns: dict[str, np.ndarray]
    units: dict[str, str] = field(default_factory=dict)
    descriptions: dict[str, str] = field(default_factory=dict)
    title: str = ""
    in_degrees: bool | None = None
    """OpenSim ``inDegrees`` header: True/False, or None if the file does not say."""
    header: dict[str, str] = field(default_factory=dict)
    """Other header entries of a .sto/.mot file (``version``, ``nRows``, …), as text."""
    source: str = ""
    """The file the table was read from (for error messages)."""
    in_degrees_line: int | None = None
    """The line of the file that gives ``inDegrees`` (1-based), None if none does."""

    def __post_init__(self):
        lengths = {len(np.atleast_1d(v)) for v in self.columns.values()}
        if len(lengths) > 1:
            raise ValueError(f"table '{self.title}': columns differ in length {sorted(lengths)}")
        self.columns = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in self.columns.items()}

    @property
    def names(self) -> list[str]:
        return list(self.columns)

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def column(self, name: str) -> np.ndarray:
        """The column ``name``; InputError naming the file and the nearest names if absent."""
        if name not in self.columns:
            raise missing_column_error(name, self.names, self.source or self.title or None)
        return self.columns[name]

    def select(self, names: Iterable[str]) -> Table:
        """A table of ``time`` (if present) and the columns ``names``, in that order."""
        names = list(names)
        for n in names:
            self.column(n)
        keep = ([TIME] if TIME in self.columns and TIME not in names else []) + names
        return Table({n: self.columns[n] for n in keep},
                     {n: self.units[n] for n in keep if n in self.units},
                     {n: self.descriptions[n] for n in keep if n in self.descriptions},
                     self.title, self.in_degrees, dict(self.header), self.source, self.in_degrees_line)


_LINE_SEPARATORS = "\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029"
"""Every character :meth:`str.splitlines` breaks a line at."""
_ESCAPES = {"\\": "\\\\", "\n": "\\n", "\r": "\\r"}
_UNESCAPE = re.compile(r"\\(\\|n|r|u[0-9a-fA-F]{4})")


def one_line(text: str, also: str = "") -> str:
    r"""``text`` as one line of a file header: ``\\`` for a backslash, ``\n`` and ``\r`` for line breaks,
    ``\uXXXX`` for the other line separators, for the characters ``also`` and for white space at either
    end (which readers strip); :func:`from_one_line` gives ``text`` back."""
    def escaped(k: int, ch: str) -> str:
        if ch in _ESCAPES:
            return _ESCAPES[ch]
        if ch in _LINE_SEPARATORS or ch in also or (ch.isspace() and k in (0, len(text) - 1)):
            return f"\\u{ord(ch):04x}"
        return ch
    return "".join(escaped(k, ch) for k, ch in enumerate(text))


def from_one_line(line: str) -> str:
    """The text that :func:`one_line` wrote as ``line``."""
    def unescape(match: re.Match) -> str:
        code = match[1]
        return {"\\": "\\", "n": "\n", "r": "\r"}.get(code) or chr(int(code[1:], 16))
    return _UNESCAPE.sub(unescape, line)


def _csv_row(cells: Iterable[str]) -> str:
    """One CSV record (the :mod:`csv` module's quoting), without its line end."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="").writerow(list(cells))
    return buf.getvalue()


def _rows(data: np.ndarray, sep: str) -> list[str]:
    """Rows of ``data`` as text, 17 significant digits (round-trips a double exactly)."""
    if data.size == 0:
        return []
    buf = io.StringIO()
    np.savetxt(buf, data, fmt="%.17g", delimiter=sep)
    return buf.getvalue().splitlines()


def write_csv(path: str | Path, table: Table) -> None:
    """Write ``table`` as CSV (UTF-8), full double precision, units in ``#`` lines, free text on one line
    each (:func:`one_line`)."""
    path = Path(path)
    lines = []
    if table.title:
        lines.append(f"# {one_line(table.title)}")
    for name in table.names:
        unit = table.units.get(name, "-")
        desc = table.descriptions.get(name, "")
        lines.append(f"# {one_line(name)} [{one_line(unit)}]" + (f": {one_line(desc)}" if desc else ""))
    lines.append(_csv_row(table.names))
    data = np.column_stack([table.columns[n] for n in table.names]) if table.names else np.zeros((0, 0))
    lines += _rows(data, ",")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def write_sto(path: str | Path, table: Table, in_degrees: bool = False) -> None:
    """Write ``table`` as an OpenSim storage file (version 1, tab separated).

    OpenSim has no per-column units; they are written as ``units.<column>=``
    header lines, which OpenSim ignores and our reader restores. The first line is the title, on one
    line (:func:`one_line`, with ``=`` and a first word that is a SIMM header key escaped too, so that it
    never reads as a header entry).
    """
    path = Path(path)
    names = table.names
    title = one_line(table.title or path.stem, also="=")
    if title.split(" ", 1)[0] in _SIMM_KEYS:
        title = f"\\u{ord(title[0]):04x}{title[1:]}"
    header = [title, "version=1", f"nRows={len(table)}",
              f"nColumns={len(names)}", f"inDegrees={'yes' if in_degrees else 'no'}"]
    header += [f"units.{n}={one_line(table.units[n])}" for n in names if n in table.units]
    header.append("endheader")
    lines = header + ["\t".join(names)]
    data = np.column_stack([table.columns[n] for n in names]) if names else np.zeros((0, 0))
    lines += _rows(data, "\t")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def table_from(columns: Mapping[str, np.ndarray], units: Mapping[str, str],
               title: str = "", descriptions: Mapping[str, str] | None = None) -> Table:
    return Table(dict(columns), dict(units), dict(descriptions or {}), title)


# ---------------------------------------------------------------------------
# Readers
# ---------------------------------------------------------------------------

TIME = "time"

_UNIT_LINE = re.compile(r"^#\s*(?P<name>\S+) \[(?P<unit>[^\]]*)\](?::\s?(?P<desc>.*))?$")
# SIMM motion-file keys that are followed by a space, not '=' (OpenSim Storage knows these too).
_SIMM_KEYS = {"name", "datarows", "datacolumns", "range", "otherdata", "wrap", "event",
              "enforce_loops", "enforce_constraints", "calc_derivatives", "units"}
_ROW_KEYS = ("nRows", "nr", "datarows")
_COLUMN_KEYS = ("nColumns", "nc", "datacolumns")


def missing_column_error(name: str, available: Iterable[str], file: str | Path | None) -> InputError:
    """The InputError for a column ``name`` that is not among ``available``."""
    available = list(available)
    near = difflib.get_close_matches(name, available, n=5, cutoff=0.5)
    if near:
        fix = "nearest: " + ", ".join(near)
    else:
        shown = ", ".join(available[:12]) + (", …" if len(available) > 12 else "")
        fix = f"columns are: {shown}"
    return InputError("no such column", file=file, item=f"column '{name}'", fix=fix)


def read_table(path: str | Path, columns: Iterable[str] | None = None, *,
               allow_nan: bool = False) -> Table:
    """Read a CSV (ours or plain) or OpenSim .sto/.mot file into a :class:`Table`.

    ``columns``: keep only these (plus ``time``), in this order; a missing one
    raises InputError naming it with the nearest names. A first column called
    ``time`` (any case) is named ``time`` and must increase strictly. NaN and
    infinite cells are an error unless ``allow_nan``.
    """
    path = require_file(path, "table", (".csv", ".sto", ".mot"))
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot be read as text ({exc.__class__.__name__})", file=path) from None
    lines = text.splitlines()
    if _is_storage(path, lines):
        table = _parse_storage(path, lines)
    else:
        table = _parse_delimited(path, lines)
    _check_values(path, table, allow_nan)
    if columns is not None:
        table = table.select(columns)
    return table


def _is_storage(path: Path, lines: list[str]) -> bool:
    if path.suffix.lower() in (".sto", ".mot"):
        return True
    return any(line.strip().lower() == "endheader" for line in lines[:500])


def _numbers(path: Path, names: list[str], rows: list[list[str]], line_numbers: list[int]) -> np.ndarray:
    """Rows of text cells -> float array; InputError naming the line and column of a bad cell."""
    if not rows:
        raise InputError("no data rows", file=path, fix="the file needs at least one row of numbers")
    for tokens, ln in zip(rows, line_numbers):
        if len(tokens) != len(names):
            raise InputError(f"{len(tokens)} values but {len(names)} column labels",
                             file=path, item=f"line {ln}", fix="every row needs one value per column")
    try:
        return np.array(rows, dtype=float)
    except ValueError:
        pass
    for tokens, ln in zip(rows, line_numbers):
        for name, cell in zip(names, tokens):
            try:
                float(cell)
            except ValueError:
                raise InputError(f"'{cell}' is not a number", file=path,
                                 item=f"line {ln}, column '{name}'") from None
    raise InputError("cells are not numbers", file=path)  # pragma: no cover


def _unique_names(path: Path, names: list[str], line: int) -> list[str]:
    if not names:
        raise InputError("no column labels", file=path, item=f"line {line}")
    seen = set()
    for n in names:
        if n in seen:
            raise InputError("column label appears twice", file=path, item=f"column '{n}'",
                             fix="give each column its own label")
        seen.add(n)
    if names[0].lower() == TIME:
        names = [TIME] + names[1:]
    return names


def _parse_delimited(path: Path, lines: list[str]) -> Table:
    comments, header, header_line, rows, line_numbers = [], None, 0, [], []
    sep = None
    for ln, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            if header is None:
                comments.append(raw.lstrip()[1:])
            continue
        if header is None:
            sep = "," if "," in line else None
            header = [c.strip() for c in (next(csv.reader([line])) if sep else line.split())]
            header_line = ln
            continue
        cells = [c.strip() for c in line.split(sep)] if sep else line.split()
        if sep and cells and cells[-1] == "" and len(cells) == len(header) + 1:
            cells = cells[:-1]  # trailing comma
        rows.append(cells)
        line_numbers.append(ln)
    if header is None:
        raise InputError("no header row of column names", file=path,
                         fix="the first non-comment line must name the columns")
    names = _unique_names(path, header, header_line)
    data = _numbers(path, names, rows, line_numbers)
    units, descriptions, title = _comment_lines(comments, names)
    return Table({n: data[:, k] for k, n in enumerate(names)}, units, descriptions, title,
                 source=str(path))


def _comment_lines(comments: list[str], names: list[str]) -> tuple[dict, dict, str]:
    """(units, descriptions, title) of the ``#`` lines above a CSV header (their text after the ``#``).

    :func:`write_csv` writes the title, then one ``name [unit]: description`` line per column in column
    order: when the last lines are those, whatever the title says it stays the title. Otherwise (CSV
    written by hand) every line that is the unit line of a column counts, and the first other line is
    the title."""
    parsed = [_UNIT_LINE.match("#" + c.strip()) for c in comments]

    def column(m):
        name = from_one_line(m["name"]) if m else None
        if m and name.lower() == TIME and TIME in names:
            return TIME
        return name if m and name in names else None

    tail = len(names)
    if len(comments) >= tail and [column(m) for m in parsed[len(comments) - tail:]] == names:
        unit_lines = set(range(len(comments) - tail, len(comments)))
    else:
        unit_lines = {k for k, m in enumerate(parsed) if column(m) is not None}
    units, descriptions, title = {}, {}, ""
    for k, (text, m) in enumerate(zip(comments, parsed, strict=True)):
        if k in unit_lines:
            name = column(m)
            units[name] = from_one_line(m["unit"])
            if m["desc"]:
                descriptions[name] = from_one_line(m["desc"])
        elif not title:
            title = from_one_line(text[1:] if text.startswith(" ") else text)
    return units, descriptions, title


def _yes_no(path: Path, key: str, value: str) -> bool:
    v = value.strip().lower()
    if v in ("yes", "true", "1"):
        return True
    if v in ("no", "false", "0"):
        return False
    raise InputError(f"'{value}' is not yes or no", file=path, item=f"header {key}")


def _header_int(path: Path, key: str, value: str) -> int:
    try:
        return int(value.split()[0])
    except (ValueError, IndexError):
        raise InputError(f"'{value}' is not a whole number", file=path, item=f"header {key}") from None


def _parse_storage(path: Path, lines: list[str]) -> Table:
    end = next((k for k, line in enumerate(lines) if line.strip().lower() == "endheader"), None)
    if end is None:
        raise InputError("no 'endheader' line", file=path,
                         fix="an OpenSim .sto/.mot header ends with a line 'endheader'")
    title, header, units, free_text = "", {}, {}, []
    in_degrees, in_degrees_line = None, None
    first = True
    for ln, raw in enumerate(lines[:end], start=1):
        line = raw.strip()
        if not line:
            continue
        if "=" in line:
            key, value = (s.strip() for s in line.split("=", 1))
        elif line.split()[0] in _SIMM_KEYS:
            parts = line.split(None, 1)
            key, value = parts[0], (parts[1].strip() if len(parts) > 1 else "")
        elif first:
            title, first = from_one_line(line), False
            continue
        else:
            free_text.append(line)
            continue
        first = False
        if key == "inDegrees":
            in_degrees, in_degrees_line = _yes_no(path, key, value), ln
        elif key.startswith("units."):
            units[key[len("units."):]] = value
        elif key == "name" and not title:
            title = value
        else:
            header[key] = value
    if free_text:
        header["description"] = "\n".join(free_text)
    label_line = next((k for k in range(end + 1, len(lines)) if lines[k].strip()), None)
    if label_line is None:
        raise InputError("no column labels after 'endheader'", file=path)
    raw_labels = lines[label_line]
    labels = [c.strip() for c in raw_labels.split("\t")] if "\t" in raw_labels else raw_labels.split()
    names = _unique_names(path, [c for c in labels if c], label_line + 1)
    rows, line_numbers = [], []
    for ln in range(label_line + 1, len(lines)):
        cells = lines[ln].split()
        if cells:
            rows.append(cells)
            line_numbers.append(ln + 1)
    data = _numbers(path, names, rows, line_numbers)
    key = next((k for k in _COLUMN_KEYS if k in header), None)
    if key is not None and _header_int(path, key, header[key]) != len(names):
        raise InputError(f"header says {key}={header[key]} but the file has {len(names)} columns",
                         file=path, item=f"header {key}", fix="fix the column labels or the header")
    _warn_about_row_header(path, header, len(rows), data[:, names.index(TIME)] if TIME in names else None)
    if TIME in units or any(k.lower() == TIME for k in units):
        units = {(TIME if k.lower() == TIME else k): v for k, v in units.items()}
    return Table({n: data[:, k] for k, n in enumerate(names)},
                 {n: u for n, u in units.items() if n in names}, {}, title, in_degrees, header,
                 str(path), in_degrees_line)


def _warn_about_row_header(path: Path, header: dict[str, str], n: int, time: np.ndarray | None) -> None:
    """One :class:`InputWarning` if the header's row count (``nRows``, ``datarows``…) or SIMM time
    ``range`` differs from the rows there are: OpenSim's TimeSeriesTable reads every row whatever
    the header says (its older Storage reads at most the header's count), and so do we."""
    said = []
    key = next((k for k in _ROW_KEYS if k in header), None)
    if key is not None and _header_int(path, key, header[key]) != n:
        said.append(f"{key} {header[key]}")
    if "range" in header and time is not None:
        try:
            lo, hi = (float(v) for v in header["range"].split()[:2])
        except ValueError:
            raise InputError(f"'{header['range']}' is not two numbers", file=path, item="header range") from None
        if not (np.isclose(lo, time[0], rtol=0, atol=1e-9) and np.isclose(hi, time[-1], rtol=0, atol=1e-9)):
            said.append(f"range {lo:g} {hi:g}")
    if said:
        found = f"{n} rows" + (f", t = {time[0]:.10g} … {time[-1]:.10g} s" if time is not None else "")
        warnings.warn(InputWarning(f"says {' and '.join(said)}, but the file has {found}",
                                   file=path, item="header", fix=f"reading the {n} rows there are"),
                      stacklevel=2)


def _check_values(path: Path, table: Table, allow_nan: bool) -> None:
    time = table.columns.get(TIME)
    if not allow_nan:
        for name, values in table.columns.items():
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                k = int(bad[0])
                what = "NaN" if np.isnan(values[k]) else f"{values[k]:g}"
                where = f"at time {time[k]:.10g} s" if time is not None and np.isfinite(time[k]) \
                    else f"in data row {k + 1}"
                raise InputError(f"{what} {where} ({bad.size} non-finite cells in this column)",
                                 file=path, item=f"column '{name}'",
                                 fix="fill the gap (interpolate) or cut the time range")
    if time is not None and len(time) > 1:
        step = np.diff(time)
        bad = np.flatnonzero(~(step > 0))
        if bad.size:
            k = int(bad[0]) + 1
            raise InputError(f"time does not increase: {time[k]:.10g} s follows {time[k - 1]:.10g} s",
                             file=path, item=f"data row {k + 1}",
                             fix="sort the rows by time and remove repeated frames")
