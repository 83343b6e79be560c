"""Activation and excitation tables for forward studies: CSV, OpenSim .sto/.mot or Apollo .act.

A muscle's column is ``<muscle>`` or ``<muscle>.activation`` (so the ``muscles.csv`` of an
inverse study can be fed back); the first column is time [s]. Values must lie in [0, 1].
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.io.apollo import read_activations
from pipeline.io.tables import TIME, missing_column_error, read_table


def activation_columns(table, names: Sequence[str], file=None) -> np.ndarray:
    """The (n, n_m) activation columns of ``table`` for the muscles ``names``.

    A muscle's column is ``<muscle>`` or ``<muscle>.activation`` (so a ``muscles.csv`` written by
    an inverse study can be fed back). Missing muscles and values outside [0, 1] are InputErrors.
    """
    file = file or table.source or None
    cols = []
    for name in names:
        for key in (name, f"{name}.activation"):
            if key in table.columns:
                cols.append(table.columns[key])
                break
        else:
            raise missing_column_error(name, table.names, file)
    values = np.column_stack(cols) if cols else np.zeros((len(table), 0))
    bad = np.argwhere(~((values >= 0.0) & (values <= 1.0)))
    if bad.size:
        r, c = bad[0]
        t = table.columns.get(TIME, np.arange(len(table)))[r]
        raise InputError(f"activation {values[r, c]:g} at t = {t:g} s is outside [0, 1]", file=file,
                         item=f"muscle '{names[c]}'", fix="activations must lie in [0, 1]")
    return values


def read_activation_table(path: str | Path, names: Sequence[str]):
    """(time (n,), values (n, n_m)) for the muscles ``names`` from a CSV, OpenSim .sto/.mot or
    Apollo .act file (Appendix A.2). An .act file without a name line gives its columns in the
    muscle set's order (muscles 1 … N)."""
    path = Path(path)
    if path.suffix.lower() == ".act":
        table = read_activations(path)
        cols = [c for c in table.names if c != TIME]
        if not all(n in cols for n in names):
            if cols == [f"muscle{k}" for k in range(1, len(cols) + 1)] and len(cols) == len(names):
                table = read_activations(path, muscles=list(names))
            else:
                raise InputError(f"the file's muscles {cols} are not the muscle set's {list(names)}",
                                 file=path, fix="name the columns after the muscles, or give one column "
                                                 "per muscle in the muscle set's order")
    else:
        table = read_table(path)
    if TIME not in table.columns:
        raise InputError("no 'time' column", file=path, fix="the first column must be time [s]")
    return table.columns[TIME], activation_columns(table, list(names), path)
