"""The sweep's table: one row per variant, written as Parquet (``variants.parquet``) and CSV
(``variants.csv``), each replaced whole (written beside, then renamed), so that a reader or an
interrupted sweep only ever sees a complete table.

Columns, in order: ``variant``, ``index``, ``case`` (with ``[[case]]``), the swept parameters (their
dotted names), ``status``, ``error``, ``warnings``, ``wall_time_s``, ``worker``, then the figures
(:mod:`pipeline.sweeps.worker`). Units and descriptions: in each Parquet field's metadata (``unit``,
``description``) and in the CSV's ``# <column> [<unit>]: <description>`` lines above its header, as
the results folders' tables have them. Read them with ``pandas.read_parquet(f)``,
``pyarrow.parquet.read_table(f)``, or ``pandas.read_csv(f, comment="#")``; an empty cell (null) is
a figure a variant does not have (a failure time of a study that held to its end, any figure of a
failed variant).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from pipeline import __version__
from pipeline.errors import InputError
from pipeline.io.tables import one_line

PARQUET_FILE = "variants.parquet"
CSV_FILE = "variants.csv"

LEADING = {
    "variant": ("", "the variant's id: 12 hexadecimal digits from its case and parameter values"),
    "index": ("-", "its position in the sweep (cases × grid points × sample points, from 0)"),
    "case": ("", "its [[case]]"),
}
TRAILING = {
    "status": ("", "done | bad_input (a value makes the study or its muscle set invalid) | solver_failure | "
                   "error (anything else: the error line says what)"),
    "error": ("", "the error line of a variant that failed"),
    "warnings": ("", "the warnings its inputs gave, joined by ' | '"),
    "wall_time_s": ("s", "its wall time on its worker: its share of the set-up, the solve, its figures and folder"),
    "worker": ("", "the worker process that ran it (host:pid)"),
}
FIGURES = {
    "failure_time_s": ("s", "the first frame the muscles could not hold (empty: held to the last frame)"),
    "frames": ("-", "frames of the study"),
    "frames_solved": ("-", "frames solved (up to the failure)"),
    "infeasible_frames": ("-", "frames the muscles could not hold (with reserves, those given reserve torque)"),
    "max_reserve_Nm": ("N*m", "largest reserve torque"),
}
PER_MUSCLE = {
    "peak_activation": ("-", "the muscle's largest activation over the solved frames"),
    "full_activation_time_s": ("s", "the first time its activation reaches a_max (empty: never)"),
    "final_RC": ("-", "its residual capacity RC at the last solved frame"),
}
"""Per-muscle figures: the column ``<figure>.<muscle>``."""


def _unit_of_figure(column: str) -> tuple[str, str]:
    if column in FIGURES:
        return FIGURES[column]
    head, _, muscle = column.partition(".")
    if head in PER_MUSCLE:
        unit, text = PER_MUSCLE[head]
        return unit, f"{muscle}: {text}"
    unit = "s" if head.endswith("_s") else "N*m" if head.endswith("_Nm") else ""
    return unit, "from the study's summary.json"


class SweepTable:
    """The rows of a sweep's variants, by variant id, and how to write them.

    ``parameters``: dotted name → (unit, description) of each swept parameter, in column order."""

    def __init__(self, title: str, parameters: dict[str, tuple[str, str]], fingerprint: str,
                 rows: list[dict] | None = None):
        self.title, self.parameters, self.fingerprint = title, parameters, fingerprint
        self.rows: dict[str, dict] = {r["variant"]: r for r in rows or ()}

    def add(self, rows: list[dict]) -> None:
        for row in rows:
            self.rows[row["variant"]] = row

    def columns(self) -> dict[str, tuple[str, str]]:
        """column → (unit, description), in order."""
        rows = list(self.rows.values())
        leading = {k: v for k, v in LEADING.items() if k != "case" or any(r.get("case") for r in rows)}
        known = set(LEADING) | set(self.parameters) | set(TRAILING)
        seen = list(dict.fromkeys(k for r in rows for k in r if k not in known))
        figures = [c for c in FIGURES if c in seen]
        per_muscle = [c for head in PER_MUSCLE for c in seen if c.partition(".")[0] == head]
        others = sorted(c for c in seen if c not in figures and c not in per_muscle)
        out = dict(leading) | self.parameters | TRAILING
        return out | {c: _unit_of_figure(c) for c in figures + per_muscle + others}

    def sorted_rows(self) -> list[dict]:
        return sorted(self.rows.values(), key=lambda r: r["index"])

    def arrow(self) -> pa.Table:
        """The table as Arrow: numbers as float64 (whole-number columns as int64), text as strings."""
        columns, rows = self.columns(), self.sorted_rows()
        fields, arrays = [], []
        for name, (unit, description) in columns.items():
            values = [_cell(r.get(name)) for r in rows]
            present = [v for v in values if v is not None]
            if present and all(isinstance(v, bool) for v in present):
                kind = pa.bool_()
            elif present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
                kind = pa.int64()
            elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
                kind = pa.float64()
                values = [None if v is None else float(v) for v in values]
            else:
                kind = pa.string()
                values = [None if v is None else str(v) for v in values]
            fields.append(pa.field(name, kind, metadata={"unit": unit, "description": description}))
            arrays.append(pa.array(values, type=kind))
        schema = pa.schema(fields, metadata={"title": self.title, "natmus": __version__,
                                             "sweep": self.fingerprint})
        return pa.Table.from_arrays(arrays, schema=schema)

    def csv_text(self) -> str:
        """The table as CSV: a ``# <title>`` line, a ``# <column> [<unit>]: <description>`` line per
        column, the header row, one row per variant (numbers to 17 significant digits, empty cells for
        nulls, text on one line)."""
        table = self.arrow()
        lines = [f"# {one_line(self.title)}"]
        for f in table.schema:
            unit, description = f.metadata[b"unit"].decode(), f.metadata[b"description"].decode()
            lines.append(f"# {one_line(f.name)} [{one_line(unit) or '-'}]: {one_line(description)}")
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(table.column_names)
        for row in zip(*(c.to_pylist() for c in table.columns), strict=True):
            writer.writerow(["" if v is None else repr(v) if isinstance(v, float) else one_line(str(v))
                             if isinstance(v, str) else str(v).lower() if isinstance(v, bool) else v for v in row])
        return "\n".join(lines) + "\n" + buf.getvalue()

    def write(self, folder: Path) -> None:
        """Replace ``variants.parquet`` and ``variants.csv`` in ``folder``, each whole."""
        table = self.arrow()
        parquet, text = folder / f".{PARQUET_FILE}.partial", folder / f".{CSV_FILE}.partial"
        try:
            pq.write_table(table, parquet)
            text.write_text(self.csv_text(), encoding="utf-8")
            os.replace(parquet, folder / PARQUET_FILE)
            os.replace(text, folder / CSV_FILE)
        finally:
            parquet.unlink(missing_ok=True)
            text.unlink(missing_ok=True)


def _cell(value):
    """A row's value as a table cell: a vector (list) as its JSON text, NaN and inf as null."""
    if isinstance(value, list):
        return json.dumps(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def read_rows(folder: Path) -> tuple[list[dict], str | None]:
    """The rows of ``folder/variants.parquet`` and the fingerprint of the sweep that wrote them ([] and
    None if there is no table yet)."""
    path = folder / PARQUET_FILE
    if not path.is_file():
        return [], None
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        raise InputError(f"cannot be read ({exc})", file=path,
                         fix="remove the folder, or give --overwrite to start the sweep again") from None
    metadata = table.schema.metadata or {}
    rows = [{k: v for k, v in r.items() if v is not None} for r in table.to_pylist()]
    return rows, metadata.get(b"sweep", b"").decode() or None
