"""The figure of a joint's curves, ``curves_<joint>.png``, drawn from its table (read back with
:func:`pipeline.io.tables.read_table`, a saved table gives the same figure).

Six panels against the joint's angle in degrees, as OpenSim's GUI plots them: path length, L/L0 (the
band of :data:`pipeline.inspection.checks.SHORTEST_FIBER` – :data:`~pipeline.inspection.checks.LONGEST_FIBER`
shaded), moment arm; the force capacity F̂_CE cos α, the torque capacity (that force times the moment
arm: the product of the two panels above and to its left) and the passive moment. SI units.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from pipeline.inspection.checks import LONGEST_FIBER, SHORTEST_FIBER
from pipeline.inspection.tables import table_muscles
from pipeline.io.tables import Table
from pipeline.studies.plots import new_figure

PANELS = (("path_length", "path length $L_p$ [m]"),
          ("normalized_fiber_length", "fiber length $L/L_0$ [-]"),
          ("moment_arm", "moment arm $r = -\\partial L_p/\\partial\\theta$ [m]"),
          ("force_capacity", "active force along the path $\\hat F_{CE}\\cos\\alpha$ [N]"),
          ("torque_capacity", "torque capacity $\\hat F_{CE}\\cos\\alpha \\cdot r$ [N·m]"),
          ("passive_moment", "passive moment $F_{PE}\\cos\\alpha \\cdot r$ [N·m]"))
"""The quantities drawn, panel by panel (row by row), and their axis labels."""

_STYLES = ("-", "--", "-.", ":")


def curves_figure(table: Table, joint: str, title: str) -> Figure:
    """The six panels of :data:`PANELS` for every muscle of a curves table over the angle of ``joint``."""
    angle = np.degrees(table[joint])
    names = table_muscles(table)
    fig = new_figure(figsize=(15, 8.5), layout="constrained")
    axes = fig.subplots(2, 3, sharex=True)
    for ax, (quantity, label) in zip(axes.flat, PANELS, strict=True):
        for k, name in enumerate(names):
            ax.plot(angle, table[f"{name}.{quantity}"], lw=1.4, ls=_STYLES[(k // 10) % len(_STYLES)], label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if quantity in ("moment_arm", "torque_capacity", "passive_moment"):
            ax.axhline(0.0, color="k", lw=0.8)
    band = axes.flat[1]
    band.axhspan(SHORTEST_FIBER, LONGEST_FIBER, color="tab:green", alpha=0.08, lw=0)
    for level in (SHORTEST_FIBER, 1.0, LONGEST_FIBER):
        band.axhline(level, color="tab:green" if level == 1.0 else "tab:red", lw=0.8, ls=":")
    for ax in axes[-1]:
        ax.set_xlabel(f"{joint} [deg]")
    axes.flat[0].set_xlim(angle[0], angle[-1])
    fig.legend(*axes.flat[0].get_legend_handles_labels(), loc="outside right upper", fontsize=8,
               ncol=1 + len(names) // 30)
    fig.suptitle(title, fontsize=11, parse_math=False)
    return fig
