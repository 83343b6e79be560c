"""The thesis's own Apollo input formats (Appendix A): muscle parameters and activations.

``*MUSCLE PARAMETERS`` (in the .mdl model file)
-----------------------------------------------
The template of Appendix A.1, as read here::

    *MUSCLE PARAMETERS            (optionally followed by FATIGUE, see OptFT)
    OptFT                         0: no fatigue; 1: fatigue (F R LD LR given)
    MUSCLE=1                      one block per muscle, numbered 1, 2, …
    L0 Ldot0 Ltendon F0 alpha amin amax
    Nmp
    1 xi eta zeta body            Nmp point lines: number, local coordinates [m], body number
    2 xi eta zeta body
    …
    [F R LD LR]                   fatigue rates [1/s], when OptFT = 1

Units: L0 (resting = optimal fiber length) [m], Ldot0 (maximum contraction
velocity) [m/s], Ltendon (constant tendon length) [m], F0 [N], alpha
(pennation) [rad], amin/amax [-] (the thesis's Table 4.4 gives pennation
angles such as 0.21 and 0.157, which are radians).

Ambiguities in the PDF-extracted appendix, and how they are read:

- ``FATIGUE`` / ``OptFT``: the template shows ``*MUSCLE PARAMETERS FATIGUE``
  then ``OptFT``. Accepted: the keyword line alone or with a trailing
  ``FATIGUE``, and OptFT as a bare 0/1 on the next line, or as
  ``FATIGUE=v`` / ``FATIGUE v`` on the keyword line or the next line.
- ``MUSCLE=Nmuscle``: read as the muscle's number (1 … N), written
  ``MUSCLE=k``, ``MUSCLE = k`` or ``MUSCLE k``. Extension: a name may follow
  (``MUSCLE=1 BRA``); otherwise names come from ``names=`` or are ``muscle<k>``.
- Point fields: the template box orders them ``Pnumber Pξ Pη Pζ Pbody``
  while the list below it describes number, body, ξ, η, ζ. The box order is
  used. Points are put in order of their number (1 = origin, Nmp =
  insertion); numbers must be 1 … Nmp, each once.
- ``[F R LD LR]``: "must be provided in the last line of the section". Read
  leniently: a muscle block may end with its own four fatigue numbers; the
  last such line of the section applies to every muscle without one (so one
  line at the end, as in the thesis's Table 4.5, serves all muscles). One
  fiber type (share 1) is made per muscle.
- Numbers may be spread over lines; what matters is the order. Blank lines and
  lines starting with ``!``, ``#`` or ``//`` are skipped (an extension: the
  appendix shows no comment syntax). The section ends at the next ``*`` line.
- ``*MAIN PARAMETERS``: if present with at least 20 numbers, its 20th is the
  number of muscles, checked against the blocks.

Body numbers map to link names through ``body_links`` (default
``body<number>``), e.g. ``{1: "torso", 2: "arm", 3: "forearm"}`` for the
thesis's upper limb (Table 4.2). :func:`read_apollo_muscle_set` returns the
section as a :class:`~pipeline.musculoskeletal.muscle_set.MuscleSet`;
``python -m pipeline import-apollo MODEL.mdl --links 1=torso 2=arm 3=forearm --out
robots/NAME/muscles.toml`` writes it as the muscle-set TOML that studies read (a
study needs a URDF whose links carry those names and frames).

``.act`` activation files (Appendix A.2)
----------------------------------------
Tab- (or whitespace-) separated::

    nt  Nmuscle                   number of time instants, number of muscles
    t0  a_1(t0)  a_2(t0) … a_N(t0)
    t1  a_1(t1)  …
    …

(the PDF's ``total``, ``m1 m2 m`` are the super- and subscripts of n_t^total
and act^m_t). The activations are of muscles 1 … N in order; their names come
from ``muscles=`` (names or a MuscleSet), else from an optional line of N
names after the first line (an extension), else ``muscle<k>``.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from muscles.parameters import FiberType, MuscleParameters, ParameterError
from pipeline.errors import InputError
from pipeline.io.muscle_set_toml import muscle_set_toml
from pipeline.io.results_folder import write_files
from pipeline.io.tables import TIME, Table
from pipeline.musculoskeletal.muscle_set import MuscleDefinition, MuscleSet, PathPoint

_COMMENT = ("!", "#", "//")
_MUSCLE = re.compile(r"^MUSCLE\s*(?:=\s*|\s+)(?P<number>[-+]?\d+)(?:\s+(?P<name>\S+))?\s*$", re.IGNORECASE)
_FATIGUE = re.compile(r"^FATIGUE(?:\s*=\s*|\s+)?(?P<value>\S+)?\s*$", re.IGNORECASE)
_PARAMETER_NAMES = ("L0", "Ldot0", "Ltendon", "F0", "alpha", "amin", "amax")
_RATE_NAMES = ("F", "R", "LD", "LR")


def _source(path_or_text: str | Path) -> tuple[str, str]:
    """(text, label) of a path or of literal text (a str with a newline or starting with '*')."""
    if isinstance(path_or_text, str) and ("\n" in path_or_text or path_or_text.lstrip().startswith("*")):
        return path_or_text, "<text>"
    path = Path(path_or_text)
    if not path.is_file():
        raise InputError("file not found", file=path)
    try:
        return path.read_text(), str(path)
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot be read as text ({exc.__class__.__name__})", file=path) from None


def _lines(text: str) -> list[tuple[int, str]]:
    out = []
    for ln, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if line and not line.startswith(_COMMENT):
            out.append((ln, line))
    return out


def _number(file: str, item: str, token: str, ln: int) -> float:
    try:
        value = float(token.replace("D", "E").replace("d", "e"))  # FORTRAN exponents
    except ValueError:
        raise InputError(f"'{token}' is not a number", file=file, item=f"line {ln}: {item}") from None
    if not np.isfinite(value):
        raise InputError(f"'{token}' is not a finite number", file=file, item=f"line {ln}: {item}")
    return value


def _whole(file: str, item: str, token: str, ln: int) -> int:
    value = _number(file, item, token, ln)
    if value != int(value):
        raise InputError(f"'{token}' is not a whole number", file=file, item=f"line {ln}: {item}")
    return int(value)


def _section(lines: list[tuple[int, str]], keyword: str) -> tuple[int, str, list[tuple[int, str]]] | None:
    """(line, keyword line, body lines) of the first ``*keyword`` section, or None."""
    for k, (ln, line) in enumerate(lines):
        if line.startswith("*") and re.match(r"^\*\s*" + keyword + r"\b", line, re.IGNORECASE):
            body = []
            for ln2, line2 in lines[k + 1:]:
                if line2.startswith("*"):
                    break
                body.append((ln2, line2))
            return ln, line, body
    return None


def _main_muscle_count(lines, file) -> int | None:
    found = _section(lines, r"MAIN\s+PARAMETERS")
    if found is None:
        return None
    _, _, body = found
    tokens = [(ln, tok) for ln, line in body for tok in line.split()]
    if len(tokens) < 20:
        return None
    ln, tok = tokens[19]
    return _whole(file, "*MAIN PARAMETERS, parameter 20 (number of muscles)", tok, ln)


def _opt_ft(file: str, keyword_ln: int, keyword_line: str, body: list[tuple[int, str]]):
    """(OptFT, remaining body lines)."""
    rest = re.sub(r"^\*\s*MUSCLE\s+PARAMETERS", "", keyword_line, flags=re.IGNORECASE).strip()
    candidates = []
    if rest:
        candidates.append((keyword_ln, rest, False))
    if body:
        candidates.append((body[0][0], body[0][1], True))
    value, consumed = None, False
    for ln, text, from_body in candidates:
        m = _FATIGUE.match(text)
        if m:
            if m["value"] is not None:
                value = (ln, m["value"])
                consumed = from_body
                break
            continue  # bare FATIGUE: the value follows
        if from_body and re.fullmatch(r"[-+]?\d+(\.0*)?", text):
            value, consumed = (ln, text), True
            break
        if not from_body:
            raise InputError(f"unexpected '{text}' after *MUSCLE PARAMETERS", file=file,
                             item=f"line {ln}", fix="write *MUSCLE PARAMETERS, then OptFT (0 or 1)")
    if value is None:
        ln = body[0][0] if body else keyword_ln
        raise InputError("missing OptFT (0: no fatigue, 1: fatigue)", file=file, item=f"line {ln}",
                         fix="put 0 or 1 on the line after *MUSCLE PARAMETERS")
    ln, token = value
    opt = _whole(file, "OptFT", token, ln)
    if opt not in (0, 1):
        raise InputError(f"OptFT = {opt} must be 0 or 1", file=file, item=f"line {ln}")
    return opt, (body[1:] if consumed else body)


@dataclass(frozen=True)
class _Block:
    """The numbers of one ``MUSCLE=`` block: (line, token) pairs after its keyword line."""

    line: int
    number: int
    name: str | None
    tokens: list[tuple[int, str]] = field(default_factory=list)


@dataclass(frozen=True)
class _ApolloMuscle:
    """One block read: its parameters by Apollo name, its own fatigue rates (or None) and its path."""

    item: str
    name: str
    values: dict[str, float]
    fatigue: tuple[float, float, float, float] | None
    path: tuple[PathPoint, ...]


def _blocks(file: str, body: list[tuple[int, str]]) -> list[_Block]:
    blocks: list[_Block] = []
    for ln, line in body:
        m = _MUSCLE.match(line)
        if m:
            blocks.append(_Block(ln, int(m["number"]), m["name"]))
        elif not blocks:
            raise InputError(f"expected MUSCLE=1, found '{line}'", file=file, item=f"line {ln}",
                             fix="start each muscle with a line MUSCLE=<number>")
        else:
            blocks[-1].tokens.extend((ln, tok) for tok in line.split())
    if not blocks:
        raise InputError("no MUSCLE= blocks", file=file, item="*MUSCLE PARAMETERS")
    return blocks


def _path(file: str, item: str, tokens: list[tuple[int, str]], nmp: int,
          body_links: dict[int, str] | None) -> tuple[PathPoint, ...]:
    """The ``nmp`` point lines (number xi eta zeta body), in the order of their numbers."""
    points = {}
    for j in range(nmp):
        chunk = tokens[5 * j:5 * j + 5]
        pl = chunk[0][0]
        pnum = _whole(file, f"{item} point number", chunk[0][1], pl)
        xyz = tuple(_number(file, f"{item} point {pnum} {c}", tok, tl)
                    for c, (tl, tok) in zip(("xi", "eta", "zeta"), chunk[1:4]))
        bnum = _whole(file, f"{item} point {pnum} body", chunk[4][1], chunk[4][0])
        if pnum in points:
            raise InputError(f"point number {pnum} appears twice", file=file, item=f"line {pl}: {item}")
        if body_links is None:
            link = f"body{bnum}"
        elif bnum in body_links:
            link = body_links[bnum]
        else:
            raise InputError(f"point {pnum} is on body {bnum}, which body_links does not name",
                             file=file, item=f"line {pl}: {item}", fix=f"body numbers known: {sorted(body_links)}")
        points[pnum] = PathPoint(link, xyz)
    if sorted(points) != list(range(1, nmp + 1)):
        raise InputError(f"point numbers {sorted(points)} are not 1 … {nmp}", file=file, item=item)
    return tuple(points[i] for i in range(1, nmp + 1))


def _muscle(file: str, block: _Block, name: str, opt_ft: int, body_links: dict[int, str] | None) -> _ApolloMuscle:
    """A block's parameters, Nmp and points, and its own F R LD LR if it ends with them."""
    item = f"muscle {block.number} ('{name}')"
    tokens = block.tokens
    need = len(_PARAMETER_NAMES) + 1
    if len(tokens) < need:
        raise InputError(f"has {len(tokens)} numbers; needs {', '.join(_PARAMETER_NAMES)} and Nmp",
                         file=file, item=item)
    values = {p: _number(file, f"{item} {p}", tok, tl) for p, (tl, tok) in zip(_PARAMETER_NAMES, tokens)}
    nl, nt = tokens[len(_PARAMETER_NAMES)]
    nmp = _whole(file, f"{item} Nmp", nt, nl)
    if nmp < 2:
        raise InputError(f"Nmp = {nmp}: a path needs at least 2 points", file=file, item=f"line {nl}: {item}")
    rest = tokens[need:]
    expected = 5 * nmp
    if len(rest) not in (expected, expected + 4):
        raise InputError(f"has {len(rest)} numbers after Nmp = {nmp}; expected {expected} "
                         f"(5 per point){' or ' + str(expected + 4) + ' (with F R LD LR)' if opt_ft else ''}",
                         file=file, item=item, fix="each point is: number xi eta zeta body")
    fatigue = None
    if len(rest) == expected + 4:
        if not opt_ft:
            raise InputError("has four extra numbers (F R LD LR?) but OptFT = 0", file=file, item=item,
                             fix="set OptFT to 1 or remove the fatigue line")
        fatigue = tuple(_number(file, f"{item} {p}", tok, tl) for p, (tl, tok) in zip(_RATE_NAMES, rest[expected:]))
    return _ApolloMuscle(item, name, values, fatigue, _path(file, item, rest[:expected], nmp, body_links))


def read_apollo_muscle_set(path_or_text: str | Path, body_links: dict[int, str] | None = None,
                           names: Sequence[str] | None = None) -> MuscleSet:
    """The muscle set of the ``*MUSCLE PARAMETERS`` section of an Apollo .mdl file (or text).

    ``body_links``: body number -> link name (default ``body<n>``); a point
    on a body not in it raises InputError. ``names``: muscle names in block
    order, where the blocks do not name them. See the module docstring for
    the format and how its ambiguities are read; ``python -m pipeline import-apollo``
    writes the set as a muscles.toml (:func:`import_apollo_command`).
    """
    text, file = _source(path_or_text)
    lines = _lines(text)
    found = _section(lines, r"MUSCLE\s+PARAMETERS")
    if found is None:
        raise InputError("no *MUSCLE PARAMETERS section", file=file,
                         fix="add the section of Appendix A.1 (*MUSCLE PARAMETERS, OptFT, MUSCLE=1, …)")
    keyword_ln, keyword_line, body = found
    opt_ft, body = _opt_ft(file, keyword_ln, keyword_line, body)
    parsed, numbers_seen = [], set()
    for k, block in enumerate(_blocks(file, body)):
        if block.number in numbers_seen:
            raise InputError(f"muscle number {block.number} appears twice", file=file, item=f"line {block.line}")
        numbers_seen.add(block.number)
        name = block.name
        if name is None:
            name = names[k] if names is not None and k < len(names) else f"muscle{block.number}"
        parsed.append(_muscle(file, block, name, opt_ft, body_links))

    shared = next((m.fatigue for m in reversed(parsed) if m.fatigue is not None), None)
    if opt_ft and shared is None:
        raise InputError("OptFT = 1 but no F R LD LR line", file=file, item="*MUSCLE PARAMETERS",
                         fix="end the section with the four fatigue rates [1/s]")
    expected_count = _main_muscle_count(lines, file)
    if expected_count is not None and expected_count != len(parsed):
        raise InputError(f"*MAIN PARAMETERS says {expected_count} muscles but *MUSCLE PARAMETERS has "
                         f"{len(parsed)}", file=file, item="*MAIN PARAMETERS parameter 20")

    muscles, seen_names = [], set()
    for m in parsed:
        if m.name in seen_names:
            raise InputError(f"muscle name '{m.name}' used twice", file=file, item=m.item)
        seen_names.add(m.name)
        rates = m.fatigue if m.fatigue is not None else shared
        types = (FiberType("all", 1.0, *rates),) if opt_ft else ()
        v = m.values
        try:
            params = MuscleParameters(name=m.name, F0=v["F0"], L0=v["L0"], tendon_length=v["Ltendon"],
                                      pennation=v["alpha"], Ldot0=v["Ldot0"], a_min=v["amin"],
                                      a_max=v["amax"], fiber_types=types)
        except ParameterError as exc:
            raise InputError(str(exc).split(": ", 1)[1], file=file, item=m.item) from None
        muscles.append(MuscleDefinition(params, m.path))
    return MuscleSet(tuple(muscles), file)


def body_links_from_arguments(arguments: Sequence[str]) -> dict[int, str]:
    """``["1=torso", "2=arm"]`` → ``{1: "torso", 2: "arm"}`` (the ``--links`` of ``import-apollo``)."""
    links = {}
    for argument in arguments:
        number, sep, link = argument.partition("=")
        if not sep or not link or not number.strip().isdigit():
            raise InputError(f"'{argument}' is not NUMBER=LINK", item="--links",
                             fix="give each Apollo body number its URDF link, e.g. --links 1=torso 2=arm 3=forearm")
        if int(number) in links:
            raise InputError(f"body {int(number)} is named twice", item="--links")
        links[int(number)] = link.strip()
    return links


def import_apollo_command(args) -> int:
    """``python -m pipeline import-apollo MODEL.mdl --links 1=torso 2=arm … --out muscles.toml``.

    Writes the ``*MUSCLE PARAMETERS`` section as a muscle-set TOML; its ``[source]`` table
    names the Apollo file and the body → link map.
    """
    links = body_links_from_arguments(args.links)
    muscle_set = read_apollo_muscle_set(args.model, links, args.names)
    out = Path(args.out)
    source = {"generated_by": "python -m pipeline import-apollo", "apollo_file": Path(args.model).name,
              "links": {str(k): v for k, v in links.items()},
              "fields": {"F0": "F0 [N]", "L0": "L0 [m]", "tendon_length": "Ltendon [m]", "pennation": "alpha [rad]",
                         "Ldot0": "Ldot0 [m/s]", "a_min": "amin [-]", "a_max": "amax [-]",
                         "fatigue": "F R LD LR [1/s] (OptFT = 1)", "xyz": "xi eta zeta [m] in the body's frame"}}
    write_files(out.parent, {out.name: muscle_set_toml(muscle_set, source)}, args.overwrite)
    if not getattr(args, "quiet", False):
        print(f"{len(muscle_set)} muscles ({', '.join(muscle_set.names)}) written to {out}")
    return 0


def read_activations(path: str | Path, muscles: Sequence[str] | MuscleSet | None = None) -> Table:
    """Read an Apollo ``.act`` file: a Table of ``time`` [s] and one activation column [-] per muscle.

    ``muscles``: the names of muscles 1 … N (or a MuscleSet, in its order).
    Activations must lie in [0, 1]; time must increase; the counts on the
    first line must match the data.
    """
    text, file = _source(path)
    lines = _lines(text)
    if not lines:
        raise InputError("empty activations file", file=file)
    ln, first = lines[0]
    head = first.split()
    if len(head) != 2:
        raise InputError(f"first line has {len(head)} values; expected 'nt Nmuscle'", file=file,
                         item=f"line {ln}")
    nt = _whole(file, "nt (number of time instants)", head[0], ln)
    nm = _whole(file, "Nmuscle (number of muscles)", head[1], ln)
    if nt < 1 or nm < 1:
        raise InputError(f"nt = {nt} and Nmuscle = {nm} must be >= 1", file=file, item=f"line {ln}")
    rows = lines[1:]
    names: list[str] | None = None
    if muscles is not None:
        names = list(muscles.names if isinstance(muscles, MuscleSet) else muscles)
        if len(names) != nm:
            raise InputError(f"{len(names)} muscle names given for Nmuscle = {nm}", file=file,
                             item=f"line {ln}", fix="give one name per activation column")
    if rows:
        tokens = rows[0][1].split()
        try:
            [float(t) for t in tokens]
        except ValueError:
            if len(tokens) != nm:
                raise InputError(f"name line has {len(tokens)} names for Nmuscle = {nm}", file=file,
                                 item=f"line {rows[0][0]}") from None
            names = names or tokens
            rows = rows[1:]
    if names is None:
        names = [f"muscle{k}" for k in range(1, nm + 1)]
    if len(set(names)) != len(names):
        raise InputError("muscle names repeat", file=file, fix="give each muscle its own name")
    if len(rows) != nt:
        raise InputError(f"nt = {nt} but the file has {len(rows)} rows of activations", file=file,
                         item=f"line {ln}", fix="the file may be truncated; fix the data or nt")
    data = np.empty((nt, nm + 1))
    columns = [TIME] + names
    for r, (rl, line) in enumerate(rows):
        cells = line.split()
        if len(cells) != nm + 1:
            raise InputError(f"{len(cells)} values; expected time and {nm} activations", file=file,
                             item=f"line {rl}")
        for c, (col, cell) in enumerate(zip(columns, cells)):
            data[r, c] = _number(file, f"column '{col}'", cell, rl)
    time = data[:, 0]
    step = np.diff(time)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0]) + 1
        raise InputError(f"time does not increase: {time[k]:.10g} s follows {time[k - 1]:.10g} s",
                         file=file, item=f"line {rows[k][0]}")
    acts = data[:, 1:]
    bad = np.argwhere((acts < 0) | (acts > 1))
    if bad.size:
        r, c = bad[0]
        raise InputError(f"activation {acts[r, c]:g} at t = {time[r]:g} s is outside [0, 1]", file=file,
                         item=f"line {rows[r][0]}, muscle '{names[c]}'")
    units = {TIME: "s", **{n: "-" for n in names}}
    return Table({n: data[:, k] for k, n in enumerate(columns)}, units, {}, "activations", source=file)


def write_activations(path: str | Path, table: Table, muscles: Iterable[str] | None = None) -> None:
    """Write ``table`` (``time`` and activation columns) as an Apollo ``.act`` file, tab separated."""
    names = [n for n in table.names if n != TIME] if muscles is None else list(muscles)
    rows = np.column_stack([table.column(TIME)] + [table.column(n) for n in names])
    lines = [f"{len(rows)}\t{len(names)}"]
    lines += ["\t".join(repr(float(x)) for x in row) for row in rows]
    Path(path).write_text("\n".join(lines) + "\n")
