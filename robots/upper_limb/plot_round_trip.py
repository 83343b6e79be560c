"""Draws flexion_extension_round_trip.png: the elbow error of round trips (docs/mso.md) over time.

Each argument is a results folder of a forward round trip (``[inverse]``) and its legend label:

    python robots/upper_limb/plot_round_trip.py DIR_A "label A" [DIR_B "label B" ...]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from pipeline.io.tables import read_table

HERE = Path(__file__).resolve().parent


def main(argv: list[str]) -> None:
    if len(argv) < 2 or len(argv) % 2:
        raise SystemExit(__doc__)
    fig = Figure(figsize=(8, 5.5), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    for folder, label in zip(argv[::2], argv[1::2]):
        table = read_table(Path(folder) / "round_trip.csv")
        bottom.plot(table["time"], np.degrees(table["elbow.error"]), label=label)
    top.plot(table["time"], np.degrees(table["elbow.inverse"]), "k", label="inverse run's input motion")
    top.set_ylabel("elbow angle [deg]")
    top.legend(loc="upper right")
    bottom.set_ylabel("forward − inverse [deg]")
    bottom.set_xlabel("time [s]")
    bottom.legend(loc="lower left", fontsize="small")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    top.set_title("Upper limb flexion–extension, round trip (MSO excitations → forward dynamics)")
    fig.savefig(HERE / "flexion_extension_round_trip.png", dpi=110)


if __name__ == "__main__":
    main(sys.argv[1:])
