"""The folder a sweep writes (``--out DIR``), kept consistent at every moment so that an interrupted
sweep goes on where it stopped.

DIR holds ``variants.parquet`` and ``variants.csv`` (:mod:`pipeline.sweeps.table`, replaced whole
after each finished task, at most every :data:`FLUSH_INTERVAL_S`), ``sweep.toml`` (a copy of the sweep
file), at the end ``summary.json`` and the figure, with ``--folders`` ``variants/<variant>/`` (each a
results folder of ``run``, written whole by its worker), and the marker ``.natmus-results`` (the files
written and the sweep's fingerprint: :attr:`pipeline.sweeps.variants.SweepBase.fingerprint`).

Running the same sweep into the same DIR again skips the variants its table holds; a sweep whose base
differs (its study, muscle sets or the files they read, ``[changes]``, cases or scale groups) is refused
there unless ``--overwrite``, which replaces a folder natmus wrote and nothing else. More grid values or
samples are the same sweep: only the new variants run.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

from pipeline.errors import InputError
from pipeline.io.results_folder import (
    RESULTS_MARKER,
    SUMMARY_FILE,
    check_output_folder,
    check_output_place,
    interrupts_deferred,
    results_marker,
    write_marker,
)
from pipeline.studies.plots import save_figure
from pipeline.sweeps.plots import sweep_figure
from pipeline.sweeps.table import CSV_FILE, PARQUET_FILE, SweepTable, read_rows
from pipeline.sweeps.variants import SweepPlan

SWEEP_COPY = "sweep.toml"
VARIANT_FOLDERS = "variants"
FLUSH_INTERVAL_S = 2.0
"""The table is written after a finished task at most this often [s] (and always at the end)."""


def _kept(rel: Path) -> bool:
    """Whether a path under DIR is one of the sweep's files (not a temporary one: ``.…partial…``)."""
    return not any(part.startswith(".") and part != RESULTS_MARKER for part in rel.parts)


def _files(folder: Path) -> list[str]:
    """The sweep's files under ``folder`` (its own marker aside), as sorted relative POSIX paths."""
    return sorted(rel.as_posix() for rel in (p.relative_to(folder) for p in folder.rglob("*") if p.is_file())
                  if _kept(rel) and rel != Path(RESULTS_MARKER))


def _remove_partials(folder: Path) -> None:
    """Remove what an interrupted sweep was writing: temporary tables and variant folders."""
    for parent in (folder, folder / VARIANT_FOLDERS):
        if parent.is_dir():
            for p in parent.iterdir():
                if p.name.startswith(".") and "partial" in p.name:
                    shutil.rmtree(p) if p.is_dir() else p.unlink()


class SweepFolder:
    """An open sweep folder: its table (the rows already there when resuming) and how to update it."""

    def __init__(self, path: Path, plan: SweepPlan, command: str, rows: list[dict], created: bool):
        self.path, self.plan, self.command = path, plan, command
        base = plan.base
        parameters = {n: (base.targets[n].unit, "swept parameter") for n in plan.parameters}
        self.table = SweepTable(plan.sweep.title, parameters, base.fingerprint, rows)
        self.resumed = len(rows)
        self._created = created
        self._flushed = 0.0

    @classmethod
    def open(cls, out: str | Path, plan: SweepPlan, overwrite: bool = False, command: str = "") -> SweepFolder:
        """Check ``out`` (see the module docstring) and read the rows of a sweep to resume; nothing is
        written yet (:meth:`start`)."""
        out = Path(out)
        check_output_place(out, plan.inputs)
        if out.is_dir() and any(out.iterdir()):
            marker = results_marker(out)
            if marker is not None and marker.get("sweep") == plan.base.fingerprint and not overwrite:
                rows, fingerprint = read_rows(out)
                if fingerprint not in (None, plan.base.fingerprint):
                    raise InputError("its table belongs to another sweep", file=out / PARQUET_FILE, item="--out",
                                     fix="give another --out, or --overwrite to start again")
                known = {v.id for v in plan.variants}
                return cls(out, plan, command, [r for r in rows if r["variant"] in known], created=False)
            if marker is not None and "sweep" in marker and not overwrite:
                raise InputError("holds the results of another sweep (its base study, muscle sets, the files they "
                                 "read, [changes], cases or scale groups differ)", file=out, item="--out",
                                 fix="give another --out, or --overwrite to replace them")
            if marker is not None and "sweep" in marker:
                foreign = [f for f in _files(out) if f not in marker["files"]
                           and not f.startswith(VARIANT_FOLDERS + "/")]
                if foreign:
                    raise InputError(f"holds files natmus did not write ({', '.join(foreign[:3])}): --overwrite "
                                     "would delete them", file=out, item="--out",
                                     fix="move them out of the folder, or choose another --out")
            else:
                check_output_folder(out, overwrite, plan.inputs)
            return cls(out, plan, command, [], created=True)
        return cls(out, plan, command, [], created=True)

    def start(self) -> None:
        """Make the folder (replacing the one ``open`` allowed to be replaced) and write the sweep file's
        copy, the marker and the table so far."""
        out = self.path
        if self._created and out.is_dir() and any(out.iterdir()):
            trash = out.parent / f".{out.name}.old-{os.getpid()}"
            os.replace(out, trash)
            shutil.rmtree(trash)
        out.mkdir(parents=True, exist_ok=True)
        _remove_partials(out)
        (out / SWEEP_COPY).write_bytes(self.plan.sweep.file.read_bytes())
        self.flush(force=True)

    def add(self, rows: list[dict]) -> None:
        """Add finished rows; the table is written if :data:`FLUSH_INTERVAL_S` has passed."""
        self.table.add(rows)
        self.flush()

    def flush(self, force: bool = False) -> None:
        """Write the table and the marker (signals held back meanwhile)."""
        if not force and time.monotonic() - self._flushed < FLUSH_INTERVAL_S:
            return
        with interrupts_deferred():
            self.table.write(self.path)
            write_marker(self.path, self.command, files=_files(self.path), sweep=self.plan.base.fingerprint)
        self._flushed = time.monotonic()

    @property
    def done(self) -> set[str]:
        """The ids of the variants the table holds."""
        return set(self.table.rows)

    def abandon(self) -> None:
        """After an interruption: remove temporary files, and the folder itself if this run made it and no
        variant finished."""
        _remove_partials(self.path)
        if self._created and not self.table.rows and self.path.is_dir():
            shutil.rmtree(self.path)

    def finish(self, summary: dict) -> Path:
        """Write the figure, ``summary.json`` and the final table; the figure's path."""
        plot = self.plan.sweep.plot
        units = {name: unit for name, (unit, _) in self.table.columns().items()}
        fig = sweep_figure(self.table.sorted_rows(), list(self.plan.sweep.grid), plot.figure, plot.x, plot.y,
                           self.plan.sweep.title, units)
        figure = self.path / f"{plot.figure}.png"
        save_figure(fig, figure)
        (self.path / SUMMARY_FILE).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        self.flush(force=True)
        return figure

    @property
    def tables(self) -> tuple[Path, Path]:
        return self.path / PARQUET_FILE, self.path / CSV_FILE
