"""Muscle sets written as the TOML that :func:`pipeline.musculoskeletal.muscle_set.load_muscle_set` reads.

:func:`muscle_set_toml` writes a :class:`~pipeline.musculoskeletal.muscle_set.MuscleSet` with
``tomli_w``: the set's ``model`` unless it is ``thesis`` (the default), one ``[[muscle]]`` table per
muscle (``F0``, ``L0``, ``tendon_length``, ``pennation``, ``Ldot0``; ``a_min``, ``a_max`` when not 0
and 1; ``fatigue`` for one fiber type of share 1, else ``fiber_types``; in a ``thelen2003`` set its
``thelen2003`` table, every parameter) and one ``[[muscle.path]]`` table per point (``link``,
``xyz``; ``active`` or ``moving``, with its slopes ``dx``, ``dy``, ``dz`` when it has them); a muscle's
``wraps`` (``surface``, ``range`` when it has one) and one ``[[surface]]`` table per wrapping surface
(``name``, ``kind``, ``link``, ``xyz``, ``rotation``, ``radius`` or an ellipsoid's ``dimensions``, a
cylinder's ``length``, ``quadrant``). TOML written
this way has no comments: what a comment
would say about the file's origin goes into its ``[source]`` table, which the loader does not
read. Reading the file back gives the same muscle set, numbers to the bit, except magnitudes below
:data:`ZERO` [SI units], written as 0 (the round-off of frame changes).
"""

from __future__ import annotations

import textwrap
from dataclasses import fields

import tomli_w

from pipeline.musculoskeletal.muscle_set import MuscleDefinition, MuscleSet, PathPoint, WrapSurface

ZERO = 1e-15
"""Numbers of smaller magnitude are written as 0.0."""

TEXT_WIDTH = 100
"""Long texts of the ``[source]`` table are wrapped into lines of this many characters."""


def number(value: float) -> float:
    """``value`` as written: a float, 0.0 below :data:`ZERO`."""
    value = float(value)
    return 0.0 if abs(value) < ZERO else value


def _numbers(values) -> list[float]:
    return [number(v) for v in values]


def _point_table(p: PathPoint) -> dict:
    table = {"link": p.link}
    if p.moving is None:
        table["xyz"] = _numbers(p.xyz)
    else:
        joint, q, xyz = p.moving
        table["moving"] = {"joint": joint, "q": _numbers(q), **{axis: _numbers(row[k] for row in xyz)
                                                                 for k, axis in enumerate("xyz")}}
        if p.moving_slopes is not None:
            table["moving"] |= {f"d{axis}": _numbers(row[k] for row in p.moving_slopes) for k, axis in enumerate("xyz")}
    if p.active is not None:
        joint, lo, hi = p.active
        table["active"] = {"joint": joint, "range": _numbers((lo, hi))}
    return table


def _muscle_table(m: MuscleDefinition) -> dict:
    p = m.parameters
    table = {"name": p.name, "F0": number(p.F0), "L0": number(p.L0), "tendon_length": number(p.tendon_length),
             "pennation": number(p.pennation), "Ldot0": number(p.Ldot0)}
    if p.a_min != 0.0:
        table["a_min"] = number(p.a_min)
    if p.a_max != 1.0:
        table["a_max"] = number(p.a_max)
    rates = ("F", "R", "LD", "LR")
    if len(p.fiber_types) == 1 and p.fiber_types[0].share == 1.0 and p.fiber_types[0].name == "all":
        table["fatigue"] = {r: number(getattr(p.fiber_types[0], r)) for r in rates}
    elif p.fiber_types:
        table["fiber_types"] = [{"name": t.name, "share": number(t.share), **{r: number(getattr(t, r)) for r in rates}}
                                for t in p.fiber_types]
    if m.thelen2003 is not None:
        table["thelen2003"] = {f.name: number(getattr(m.thelen2003, f.name)) for f in fields(m.thelen2003)}
    if m.millard2012 is not None:
        own = {f.name: getattr(m.millard2012, f.name) for f in fields(m.millard2012)}
        table["millard2012"] = {k: (v if isinstance(v, bool) else dict((n, number(x)) for n, x in v)
                                    if isinstance(v, tuple) else number(v)) for k, v in own.items() if v != ()}
    table["path"] = [_point_table(q) for q in m.path]
    if m.wraps:
        table["wraps"] = [{"surface": w.surface} | ({"range": list(w.range)} if w.range else {}) for w in m.wraps]
    return table


def _surface_table(s: WrapSurface) -> dict:
    table = {"name": s.name, "kind": s.kind, "link": s.link, "xyz": _numbers(s.xyz), "rotation": _numbers(s.rotation)}
    if s.kind == "ellipsoid":
        table["dimensions"] = _numbers(s.dimensions)
    elif s.kind == "torus":
        table |= {"inner_radius": number(s.inner_radius), "outer_radius": number(s.outer_radius)}
    else:
        table["radius"] = number(s.radius)
    if s.kind == "cylinder":
        table["length"] = number(s.length)
    return table | {"quadrant": s.quadrant}


def wrapped(text: str) -> str:
    """``text`` in lines of at most :data:`TEXT_WIDTH` characters (a multi-line TOML string)."""
    lines = textwrap.wrap(text, TEXT_WIDTH, break_on_hyphens=False, break_long_words=False)
    return "\n".join(lines) if len(lines) > 1 else text


def muscle_set_toml(muscle_set: MuscleSet, source: dict | None = None) -> str:
    """The TOML text of ``muscle_set``; ``source``: the ``[source]`` table (provenance), first in the file."""
    document = {"source": source} if source else {}
    if muscle_set.model != "thesis":
        document["model"] = muscle_set.model
    if muscle_set.surfaces:
        document["surface"] = [_surface_table(s) for s in muscle_set.surfaces]
    document["muscle"] = [_muscle_table(m) for m in muscle_set.muscles]
    return tomli_w.dumps(document, multiline_strings=True, indent=2)
