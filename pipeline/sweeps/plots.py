"""The figure of a sweep, drawn from its table's rows (so a saved table can be drawn again): a heat map of
one figure over two grid parameters (the median over any other parameter), the figure against the one
grid parameter that varies (each variant and the median), or, without grid parameters (a Monte Carlo
sweep), its distribution over the variants."""

from __future__ import annotations

import numpy as np
from matplotlib.ticker import NullLocator

from pipeline.studies.plots import new_figure

MAX_ANNOTATED = 144
"""A heat map of at most this many cells prints each cell's value."""


def _varying(rows: list[dict], parameters: list[str]) -> list[str]:
    return [p for p in parameters if len({repr(r.get(p)) for r in rows}) > 1]


def _positions(values: list) -> tuple[np.ndarray, list, bool]:
    """The sorted distinct values of a parameter, their positions along an axis, and whether they are
    numbers (else categories at 0, 1, …)."""
    distinct = list(dict.fromkeys(values))
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in distinct)
    if numeric:
        distinct = sorted(distinct)
        return np.asarray(distinct, float), distinct, True
    return np.arange(len(distinct), dtype=float), distinct, False


def is_geometric(centres: np.ndarray) -> bool:
    """Whether three or more values are positive and evenly spaced in log (a ``spacing = "log"`` range):
    such an axis is drawn in log."""
    if len(centres) < 3 or np.any(centres <= 0):
        return False
    ratios = centres[1:] / centres[:-1]
    return bool(np.allclose(ratios, ratios[0], rtol=1e-6) and not np.isclose(ratios[0], 1.0))


def _edges(centres: np.ndarray, log: bool = False) -> np.ndarray:
    """The cell edges around sorted ``centres``: midway between them (in log with ``log``)."""
    if log:
        return np.exp(_edges(np.log(centres)))
    if len(centres) == 1:
        half = 0.5 if centres[0] == 0 else 0.05 * abs(centres[0])
        return np.array([centres[0] - half, centres[0] + half])
    mid = (centres[1:] + centres[:-1]) / 2
    return np.concatenate([[2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]])


def _label(name: str, units: dict[str, str]) -> str:
    unit = units.get(name, "")
    return f"{name} [{unit}]" if unit and unit != "-" else name


def sweep_figure(rows: list[dict], parameters: list[str], figure: str, x: str | None, y: str | None,
                 title: str, units: dict[str, str]):
    """The matplotlib Figure of ``figure`` (a column) over the ``done`` rows (see the module docstring);
    ``parameters``: the grid's; ``x``/``y``: the parameters of a heat map (default: the first two grid
    parameters that vary), the others are medianed over; ``units``: column → unit.
    A cell or point whose variants lack the figure (a failure time of a study that held to its end) is
    left blank and counted in the title."""
    done = [r for r in rows if r.get("status") == "done"]
    varying = _varying(done, parameters)
    x = x or (varying[0] if varying else None)
    y = y or next((p for p in varying if p != x), None)
    fig = new_figure(figsize=(7.5, 5.2))
    ax = fig.add_subplot()
    missing = sum(r.get(figure) is None for r in done)
    note = f" ({missing} of {len(done)} without {figure})" if missing else ""
    if x is not None and y is not None:
        xs, xv, xnum = _positions([r.get(x) for r in done])
        ys, yv, ynum = _positions([r.get(y) for r in done])
        cells = np.full((len(yv), len(xv)), np.nan)
        for i, b in enumerate(yv):
            for j, a in enumerate(xv):
                values = [r[figure] for r in done if r.get(x) == a and r.get(y) == b and r.get(figure) is not None]
                if values:
                    cells[i, j] = float(np.median(values))
        xlog, ylog = is_geometric(xs), is_geometric(ys)
        mesh = ax.pcolormesh(_edges(xs, xlog), _edges(ys, ylog), np.ma.masked_invalid(cells), cmap="viridis",
                             shading="flat")
        if xlog:
            ax.set_xscale("log")
        if ylog:
            ax.set_yscale("log")
        fig.colorbar(mesh, ax=ax, label=_label(figure, units))
        if cells.size <= MAX_ANNOTATED:
            for i in range(len(yv)):
                for j in range(len(xv)):
                    if np.isfinite(cells[i, j]):
                        light = mesh.norm(cells[i, j]) > 0.6          # viridis is light at the top
                        ax.text(xs[j], ys[i], f"{cells[i, j]:.3g}", ha="center", va="center", fontsize=7,
                                color="k" if light else "w")
        for axis, positions, values, numeric in ((ax.xaxis, xs, xv, xnum), (ax.yaxis, ys, yv, ynum)):
            if not numeric or len(values) <= 12:
                axis.set_ticks(positions, [f"{v:.3g}" if numeric else str(v) for v in values])
                axis.set_minor_locator(NullLocator())
        ax.set_xlabel(_label(x, units))
        ax.set_ylabel(_label(y, units))
        others = [p for p in varying if p not in (x, y)]
        if others:
            note += f"; median over {', '.join(others)}"
    elif x is not None:
        positions, values, numeric = _positions([r.get(x) for r in done])
        at = dict(zip(values, positions, strict=True))
        points = [(at[r[x]], r[figure]) for r in done if r.get(figure) is not None]
        ax.plot([p[0] for p in points], [p[1] for p in points], "o", ms=3, alpha=0.4, color="C0")
        medians = [(at[v], np.median([f for a, f in points if a == at[v]])) for v in values
                   if any(a == at[v] for a, _ in points)]
        ax.plot([m[0] for m in medians], [m[1] for m in medians], "-", color="C1", label="median")
        if not numeric:
            ax.xaxis.set_ticks(positions, [str(v) for v in values])
        ax.set_xlabel(_label(x, units))
        ax.set_ylabel(_label(figure, units))
    else:
        values = [r[figure] for r in done if r.get(figure) is not None]
        ax.hist(values, bins=max(1, min(40, len(values) // 5)), color="C0")
        ax.set_xlabel(_label(figure, units))
        ax.set_ylabel("variants")
    ax.set_title(f"{title}\n{figure} over {len(done)} variants{note}", fontsize=10)
    return fig
