"""The figures of the studies, drawn from their written result tables (never from a solver).

Each function takes the tables a run wrote (:mod:`pipeline.studies.tables`, read back with
:func:`pipeline.io.tables.read_table` they give the same figure) and the few summary values it
shows, so a saved run can be plotted again, or compared with another (:func:`compare_figures`).
Figures are matplotlib ``Figure`` objects on the Agg canvas, outside pyplot.

A run draws its figures unless it runs inside :func:`figures_skipped` (``python -m pipeline run
--plots none``): the study figures (:func:`muscle_figures`, :func:`group_figures`,
:func:`motion_figure`, :func:`cardioid_figure`, :func:`fatigue_figure`) then write nothing, and
matplotlib is never imported (it is imported on the first figure: 0.5–0.9 s of start-up on the
2-core machine, ``python -X importtime``).
"""

from __future__ import annotations

import contextvars
import functools
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from muscles import hill
from muscles.parameters import MuscleParameters
from pipeline.io.tables import Table

if TYPE_CHECKING:
    from matplotlib.figure import Figure

PNG_COMPRESSION = 1
"""zlib level of the PNG files (1: a few per cent larger than matplotlib's 6, encoded several times faster)."""

_DRAWING = contextvars.ContextVar("natmus_figures_drawn", default=True)


@contextmanager
def figures_skipped() -> Iterator[None]:
    """Within the block the study figures are not drawn (``run --plots none``)."""
    token = _DRAWING.set(False)
    try:
        yield
    finally:
        _DRAWING.reset(token)


def _study_figure(draw):
    """``draw`` (a study figure) does nothing inside :func:`figures_skipped`."""
    @functools.wraps(draw)
    def drawn(*args, **kwargs):
        if _DRAWING.get():
            return draw(*args, **kwargs)
        return None
    return drawn


def new_figure(**kwargs) -> Figure:
    """A matplotlib Figure on the Agg canvas, outside pyplot: no global backend switch, no
    window, nothing left open (so studies run the same from a notebook)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | Path) -> None:
    """Save a figure of :func:`new_figure` as PNG (120 dpi, tight bounding box, :data:`PNG_COMPRESSION`)."""
    fig.savefig(path, dpi=120, bbox_inches="tight", pil_kwargs={"compress_level": PNG_COMPRESSION})


def _subplots(*grid, figsize, **kwargs):
    fig = new_figure(figsize=figsize)
    return fig, fig.subplots(*grid, **kwargs)


def _column_block(muscles: Table, names, quantity: str) -> np.ndarray:
    """(n, len(names)) of the muscles table's ``<name>.<quantity>`` columns."""
    return np.column_stack([muscles[f"{name}.{quantity}"] for name in names])


def _shade(ax, contact):
    for k, (a, b, link) in enumerate(contact):
        ax.axvspan(a, b, color="0.9", zorder=0, label=f"contact ({link})" if k == 0 else None)


@_study_figure
def muscle_figures(out: Path, muscles: Table, names, title: str, failure_time: float | None) -> None:
    """``forces.png`` (F_CE) and ``activations.png`` of every muscle over time, the time the muscles
    could no longer hold the load marked (inverse studies)."""
    t = muscles["time"]
    for fname, quantity, ylabel in (("forces.png", "f_ce", "contractile force $F_{CE}$ [N]"),
                                    ("activations.png", "activation", "activation [-]")):
        fig, ax = _subplots(figsize=(8, 4.5))
        for name in names:
            ax.plot(t, muscles[f"{name}.{quantity}"], label=name, lw=1.6)
        if failure_time is not None:
            ax.axvline(failure_time, color="k", ls="--", lw=1)
            ax.annotate(f"cannot hold: t = {failure_time:.2f} s", (failure_time, ax.get_ylim()[1]),
                        xytext=(-4, -12), textcoords="offset points", ha="right", fontsize=9)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10, parse_math=False)
        ax.grid(alpha=0.3)
        # below the axes: it hides no line, and matplotlib's "best" place costs 0.3 s over 7,645 frames
        ax.legend(ncol=min(len(names), 6) or 1, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14),
                  frameon=False)
        save_figure(fig, Path(out, fname))


def group_force(muscles: Table, members) -> np.ndarray:
    """Σ of the total fiber forces F_PE + F_CE [N] of ``members`` per frame (thesis Fig. 4.18)."""
    return _column_block(muscles, members, "force").sum(axis=1)


@_study_figure
def group_figures(out: Path, muscles: Table, groups: dict, contact, title: str) -> None:
    """``group_activations.png`` (one panel per group, Fig. 4.17) and ``group_forces.png`` (Fig. 4.18),
    the ``contact`` spans (start, end, link) shaded."""
    t = muscles["time"]
    fig, axes = _subplots(len(groups), 1, figsize=(8, 2.3 * len(groups) + 0.6), sharex=True, squeeze=False)
    for ax, (group, members) in zip(axes[:, 0], groups.items()):
        _shade(ax, contact)
        for m in members:
            ax.plot(t, muscles[f"{m}.activation"], lw=1.5, label=m)
        ax.set_ylabel("activation [-]")
        ax.set_title(group.replace("_", " "), fontsize=10, loc="left")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=2, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10, parse_math=False)
    save_figure(fig, Path(out, "group_activations.png"))

    fig, ax = _subplots(figsize=(8, 4.5))
    _shade(ax, contact)
    for group, members in groups.items():
        ax.plot(t, group_force(muscles, members), lw=1.8, label=group.replace("_", " "))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("total muscle force of the group $\\sum (F_{CE} + F_{PE})$ [N]")
    ax.set_title(title, fontsize=10, parse_math=False)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, Path(out, "group_forces.png"))


def compare_figures(out: Path, muscles: list[str], first: Table, second: Table, labels: tuple[str, str],
                    stops: tuple[tuple[float, str] | None, tuple[float, str] | None], contact) -> list[Path]:
    """``compare_<muscle>.png`` for each of ``muscles``: total force and activation of two runs over
    their common frames (thesis Figures 4.19–4.20), the first solid, the second dashed; ``stops``
    gives, per run, (time, study name) of the frame it stopped at, or None; ``contact`` is shaded."""
    n = min(len(first), len(second))
    t = first["time"][:n]
    written = []
    for m in muscles:
        fig, axes = _subplots(2, 1, figsize=(8, 6.5), sharex=True)
        for ax, quantity, ylabel in ((axes[0], "force", "total force $F_{CE} + F_{PE}$ [N]"),
                                     (axes[1], "activation", "activation [-]")):
            _shade(ax, contact)
            ax.plot(t, first[f"{m}.{quantity}"][:n], lw=1.8, label=labels[0])
            ax.plot(t, second[f"{m}.{quantity}"][:n], lw=1.8, ls="--", label=labels[1])
            for stop in stops:
                if stop is not None:
                    ax.axvline(stop[0], color="k", ls=":", lw=1)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        for stop in stops:
            if stop is not None:
                axes[0].annotate(f"{stop[1]} stops: t = {stop[0]:.2f} s", (stop[0], axes[0].get_ylim()[1]),
                                 xytext=(4, -12), textcoords="offset points", fontsize=8)
        axes[0].set_title(m, fontsize=10)
        axes[1].set_xlabel("time [s]")
        path = Path(out, f"compare_{m}.png")
        save_figure(fig, path)
        written.append(path)
    return written


@_study_figure
def motion_figure(out: Path, coordinates: Table, muscles: Table, joints, names, title: str) -> None:
    """``motion.png``: joint angles and activations over time (forward studies)."""
    fig = new_figure(figsize=(8, 6))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for j in joints:
        ax1.plot(coordinates["time"], coordinates[j], lw=1.6, label=j)
    ax1.set_ylabel("joint angle [rad]")
    ax1.legend(fontsize=8)
    ax1.grid(alpha=0.3)
    for name in names:
        ax2.plot(muscles["time"], muscles[f"{name}.activation"], lw=1.4, label=name)
    ax2.set_ylabel("activation [-]")
    ax2.set_xlabel("time [s]")
    ax2.legend(fontsize=8, ncol=4)
    ax2.grid(alpha=0.3)
    ax1.set_title(title, fontsize=10, parse_math=False)
    save_figure(fig, Path(out, "motion.png"))


@_study_figure
def cardioid_figure(out: Path, muscles: Table, p: MuscleParameters, f_ce_loop: np.ndarray, distance_max: float,
                    title: str) -> None:
    """``cardioid.png`` (thesis Figure 4.4): the muscle's (L, L̇, F_CE) loop on its F_CE(L, L̇, a)
    surface (a: the median of a·RC), and the loop in the (L/L0, L̇/L̇0) plane over F_CE."""
    name = p.name
    L, Ld = muscles[f"{name}.length"], muscles[f"{name}.velocity"]
    a, rc = muscles[f"{name}.activation"], muscles[f"{name}.RC"]
    lo_L, hi_L = L.min(), L.max()
    lo_v, hi_v = Ld.min(), Ld.max()
    padL, padv = 0.15 * (hi_L - lo_L) + 1e-6, 0.15 * (hi_v - lo_v) + 1e-6
    gL = np.linspace(lo_L - padL, hi_L + padL, 61)
    gv = np.linspace(lo_v - padv, hi_v + padv, 61)
    GL, GV = np.meshgrid(gL, gv)
    level = float(np.median(a * rc))
    GF = level * hill.fhat_ce(GL, GV, p.L0, p.Ldot0, p.F0)

    fig = new_figure(figsize=(13, 5.6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(GL, GV, GF, cmap="viridis", alpha=0.55, linewidth=0, antialiased=True, rstride=2, cstride=2)
    ax.plot(L, Ld, f_ce_loop, color="k", lw=2.2, label=f"{name}: $F_{{CE}}(t)$")
    ax.scatter([L[0]], [Ld[0]], [f_ce_loop[0]], color="red", s=30, depthshade=False, label="start = end")
    ax.set_xlabel("fiber length L [m]")
    ax.set_ylabel("fiber velocity $\\dot L$ [m/s]")
    ax.set_zlabel("$F_{CE}$ [N]")
    ax.view_init(elev=28, azim=-130)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"{name}: $F_{{CE}}(L, \\dot L, {level:g})$ surface and the loop", fontsize=10)

    ax2 = fig.add_subplot(1, 2, 2)
    contours = ax2.contourf(GL / p.L0, GV / p.Ldot0, GF, levels=20, cmap="viridis")
    fig.colorbar(contours, ax=ax2, label="$F_{CE}$ [N]")
    ax2.plot(L / p.L0, Ld / p.Ldot0, color="k", lw=2)
    step = max(1, len(L) // 12)
    for k in range(step, len(L) - 1, step):
        ax2.annotate("", xy=(L[k + 1] / p.L0, Ld[k + 1] / p.Ldot0), xytext=(L[k] / p.L0, Ld[k] / p.Ldot0),
                     arrowprops=dict(arrowstyle="->", color="k", lw=1.4))
    ax2.plot(L[0] / p.L0, Ld[0] / p.Ldot0, "o", color="red")
    ax2.axhline(0.0, color="w", lw=0.8, ls="--")
    ax2.set_xlabel("$L / L_0$")
    ax2.set_ylabel("$\\dot L / \\dot L_0$  (positive: lengthening, eccentric)")
    ax2.set_title(f"(L, $\\dot L$) loop; largest distance from the surface {distance_max:.2e} N", fontsize=10)
    fig.suptitle(title, fontsize=11, parse_math=False)
    save_figure(fig, Path(out, "cardioid.png"))


@_study_figure
def fatigue_figure(out: Path, timeseries: Table, F0: float, intervals, title: str) -> None:
    """``fatigue.png`` (thesis Figure 4.5): target and delivered force, RC, MF and the activation
    (scaled by F0) of the isolated test, its shortfall ``intervals`` shaded."""
    t = timeseries["time"]
    fig = new_figure(figsize=(9, 4.5))
    ax = fig.add_subplot()
    for lo, hi in intervals:
        ax.axvspan(lo, hi, color="0.9", lw=0)
    ax.plot(t, timeseries["target_force"], color="k", lw=1.2, label="target force P")
    ax.plot(t, timeseries["delivered_force"], color="tab:red", lw=1.2, label="delivered force F0·ΣMA")
    ax.plot(t, timeseries["RC"] * F0, color="navy", lw=1.2, label="RC·F0 (MA + MR)")
    ax.plot(t, timeseries["MF"] * F0, color="tab:purple", lw=1.0, label="MF·F0")
    ax.plot(t, timeseries["activation"] * F0, color="tab:green", lw=1.0, label="a·F0")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(0, 1.05 * F0)
    ax.set_title(title, fontsize=10, parse_math=False)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=5, fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    save_figure(fig, Path(out, "fatigue.png"))
