"""The variants of a sweep: its parameter names resolved, its axes expanded, and a variant's study made
from the base study's documents edited in memory (no file is written).

A *dotted name* addresses one value:

- a study-file key, as ``docs/study_files.md`` lists it: ``time.step``, ``fatigue.rest_recovery``,
  ``drivers.elbow.angle_deg``, an element of an array of tables or of a vector by its 1-based index
  (``load[1].force[3]``, the z component of the first ``[[load]]``'s force);
- a value of the study's muscle set (``muscles = …``): ``muscles.defaults.<field>`` (the set's
  ``[defaults]``) or ``muscles.<muscle>.<field>``, where ``<field>`` is a muscle's field as the muscle
  set writes it (``F0``, ``L0``, ``tendon_length``, ``fatigue.F``, ``fiber_types.FR.R`` (a fiber type
  by its name), ``thelen2003.KshapeActive``, ``path[2].xyz[1]``). A muscle that inherits the field
  from ``[defaults]`` gets its own copy, changed;
- ``scale.<group>``: the factor of a ``[[scale]]`` group, multiplying the field of each of its
  muscles (after every other change, so ``scale.flexors = 0.8`` is 80 % of whatever F0 the variant has).

A variant's study is :func:`pipeline.studies.study_file.read_study` of the edited study document,
validated as a study file is, carrying its muscle set (:func:`~pipeline.musculoskeletal.muscle_set.
muscle_set_from_dict` of the edited muscle-set document, validated as a muscle-set file is) in its
``muscle_set`` field. A value that makes either invalid is that variant's error, not the sweep's.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
import re
import types
import typing
import zlib
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from muscles.parameters import MuscleParameters
from pipeline.errors import InputError
from pipeline.musculoskeletal.muscle_set import muscle_set_from_dict
from pipeline.studies import study_inputs
from pipeline.studies.schema import is_table, keys_of
from pipeline.studies.settings import ANALYSES, AnySettings
from pipeline.studies.study_file import load_study, read_study, toml_document
from pipeline.sweeps.sweep_file import SCALE_PREFIX, SweepSettings

MUSCLES_KEY = "muscles"
"""The study-file key that names the muscle set; ``muscles.…`` names address values inside the set."""
DEFAULTS = "defaults"
"""``muscles.defaults.…``: the muscle set's ``[defaults]`` table."""

OPTIONAL_MUSCLE_FIELDS = tuple(f.name for f in fields(MuscleParameters) if f.name not in ("name", "fiber_types"))
"""Numeric fields of a muscle that a variant may set even where the muscle set does not give them."""

MUSCLE_UNITS = {"F0": "N", "L0": "m", "tendon_length": "m", "pennation": "rad", "Ldot0": "m/s", "a_min": "-",
                "a_max": "-", "F": "1/s", "R": "1/s", "LD": "1/s", "LR": "1/s", "share": "-", "xyz": "m"}
"""The unit of a muscle-set value, by its last field."""

_PART = re.compile(r"^([^.\[\]]+)(?:\[(\d+)\])?$")


@dataclass(frozen=True)
class Step:
    """One part of a dotted name: a key and, for an array or a vector, a 1-based index."""

    key: str
    index: int | None = None


@dataclass(frozen=True)
class Target:
    """What a dotted name addresses. ``kind``: ``"study"`` (``steps`` in the study document),
    ``"muscle"`` (``steps`` inside the muscle ``muscle``'s table, or ``[defaults]``) or ``"scale"``
    (the factor of the group ``muscle``). ``unit`` for the table; ``numeric``: the value is a number;
    ``file``: the value is a file name (relative to the sweep file)."""

    name: str
    kind: str
    steps: tuple[Step, ...] = ()
    muscle: str = ""
    unit: str = ""
    numeric: bool = True
    file: bool = False


def _steps(text: str, file: Path, item: str) -> tuple[Step, ...]:
    """``"load[1].force[3]"`` → (Step("load", 1), Step("force", 3)); a malformed name is an InputError."""
    steps = []
    for part in text.split("."):
        match = _PART.match(part)
        if not match or (match.group(2) is not None and int(match.group(2)) < 1):
            raise InputError(f"'{part}' is not a key or key[index] (index from 1)", file=file, item=item,
                             fix='write names such as "time.step", "load[1].force[3]", "muscles.BRA.F0"')
        steps.append(Step(match.group(1), None if match.group(2) is None else int(match.group(2))))
    return tuple(steps)


def _unwrap(annotation):
    """``X`` of ``X | None``; ``annotation`` otherwise."""
    if typing.get_origin(annotation) in (types.UnionType, typing.Union):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return annotation


def _study_target(name: str, analysis: str, file: Path) -> Target:
    """The study key ``name`` addresses, checked against the declarations of ``analysis``."""
    steps = _steps(name, file, name)
    cls, k, done = ANALYSES[analysis], 0, []
    while k < len(steps):
        step = steps[k]
        declared = {d.name: d for d in keys_of(cls)}
        if step.key not in declared:
            close = difflib.get_close_matches(step.key, list(declared), n=1)
            where = f"[{'.'.join(done)}]" if done else "the top level"
            raise InputError(f"'{step.key}' is not a key of {where} of an {analysis} study", file=file, item=name,
                             fix=f"did you mean '{close[0]}'?" if close else "the keys are: " + ", ".join(declared))
        d = declared[step.key]
        annotation = _unwrap(d.annotation)
        origin, args = typing.get_origin(annotation), typing.get_args(annotation)
        done.append(step.key)
        last = k == len(steps) - 1
        if d.metadata.get("parse") is not None:          # read by its own reader, which checks the value
            return Target(name, "study", steps, unit=d.metadata.get("unit", ""), numeric=not last)
        if is_table(annotation):
            cls = annotation
        elif origin is tuple and args and is_table(args[0]):
            if step.index is None:
                raise InputError(f"'{step.key}' is an array of tables: say which one", file=file, item=name,
                                 fix=f"write {step.key}[1]…")
            cls = args[0]
        elif origin is dict and is_table(args[1]):
            if last:
                raise InputError(f"'{step.key}' holds a table per {d.metadata['entry']}: name one", file=file,
                                 item=name, fix=f"write {step.key}.<{d.metadata['entry']}>.<key>")
            k += 1
            done.append(steps[k].key)
            cls = args[1]
        elif origin is dict:                             # a table of numbers or of string lists
            if k + 2 != len(steps):
                raise InputError(f"'{step.key}' is a table of values: name one entry", file=file, item=name,
                                 fix=f"write {'.'.join(done)}.<name>")
            return Target(name, "study", steps, unit=d.metadata.get("unit", ""), numeric=args[1] is float)
        else:
            if not last:
                raise InputError(f"'{step.key}' is a value, not a table", file=file, item=name,
                                 fix=f"end the name at {'.'.join(done)}")
            vector = origin is tuple and args == (float, float, float)
            return Target(name, "study", steps, unit=d.metadata.get("unit", ""),
                          numeric=annotation is float or (vector and step.index is not None),
                          file=annotation is Path)
        if step.index is not None and not (origin is tuple and args and is_table(args[0])):
            raise InputError(f"'{step.key}' is a table, not an array", file=file, item=name,
                             fix=f"remove [{step.index}]")
        k += 1
    raise InputError("names a table, not a value", file=file, item=name,
                     fix="name one of its keys: " + ", ".join(d.name for d in keys_of(cls)))


def _muscle_entries(document: dict) -> dict[str, dict]:
    """muscle name → its ``[[muscle]]`` table."""
    return {e["name"]: e for e in document.get("muscle", []) if isinstance(e, dict) and isinstance(e.get("name"), str)}


def _muscle_target(name: str, documents: dict[str, dict], file: Path) -> Target:
    """The muscle-set value ``name`` (``muscles.<muscle or defaults>.<field>``) addresses, checked in
    every muscle set the sweep uses."""
    rest = name[len(MUSCLES_KEY) + 1:]
    known = sorted({m for doc in documents.values() for m in _muscle_entries(doc)} | {DEFAULTS}, key=len,
                   reverse=True)
    muscle = next((m for m in known if rest.startswith(m + ".")), None)
    if muscle is None:
        head = rest.split(".")[0]
        close = difflib.get_close_matches(head, known, n=1)
        raise InputError(f"'{head}' is not a muscle of the study's muscle set", file=file, item=name,
                         fix=f"did you mean '{close[0]}'?" if close else "use muscles.defaults.<field> or "
                             "muscles.<muscle>.<field>, with one of: " + ", ".join(sorted(known)))
    steps = _steps(rest[len(muscle) + 1:], file, name)
    for source, doc in documents.items():
        _muscle_value(doc, muscle, steps, name, file, source)
    return Target(name, "muscle", steps, muscle=muscle, unit=MUSCLE_UNITS.get(steps[-1].key, ""))


def _effective(document: dict, muscle: str, name: str = "", file: Path | None = None, source: str = "") -> dict:
    """A muscle's table as the set reads it (its keys over ``[defaults]``), or ``[defaults]`` itself."""
    defaults = document.get(DEFAULTS, {})
    if muscle == DEFAULTS:
        return dict(defaults)
    entries = _muscle_entries(document)
    if muscle not in entries:
        raise InputError(f"no muscle '{muscle}' in {Path(source).name}", file=file, item=name,
                         fix="use muscles of every set the sweep uses: " + ", ".join(entries))
    return {**defaults, **entries[muscle]}


def _child(node, step: Step, name: str = "", file: Path | None = None, source: str = ""):
    """``node[step]``: a table's key, an element of a list by index, or a fiber type by its name; what is
    not there is an :class:`InputError` about the dotted ``name`` of the sweep ``file``, in the muscle set
    ``source``."""
    where = f" in {Path(source).name}" if source else ""
    if isinstance(node, list) and step.index is None and all(isinstance(t, dict) and "name" in t for t in node):
        named = {t["name"]: t for t in node}
        if step.key not in named:
            raise InputError(f"no fiber type '{step.key}'{where}", file=file, item=name,
                             fix="use one of: " + ", ".join(named))
        return named[step.key]
    if not isinstance(node, dict) or step.key not in node:
        keys = list(node) if isinstance(node, dict) else []
        close = difflib.get_close_matches(step.key, keys, n=1)
        fix = (f"did you mean '{close[0]}'?" if close else
               "name a value the muscle set gives: " + ", ".join(keys) if keys else "see docs/sweeps.md")
        raise InputError(f"'{step.key}' is not given there{where}", file=file, item=name, fix=fix)
    value = node[step.key]
    if step.index is not None:
        if not isinstance(value, list) or step.index > len(value):
            count = len(value) if isinstance(value, list) else 0
            raise InputError(f"'{step.key}' has {count} element(s){where}, not {step.index}", file=file, item=name)
        value = value[step.index - 1]
    return value


def _muscle_value(document: dict, muscle: str, steps: tuple[Step, ...], name: str = "", file: Path | None = None,
                  source: str = ""):
    """The value ``steps`` address in ``muscle``'s effective table; a missing optional numeric field
    (:data:`OPTIONAL_MUSCLE_FIELDS`) is None. Errors as :func:`_child`'s."""
    node = _effective(document, muscle, name, file, source)
    if len(steps) == 1 and steps[0].index is None and steps[0].key not in node:
        if steps[0].key in OPTIONAL_MUSCLE_FIELDS:
            return None
    for step in steps:
        node = _child(node, step, name, file, source)
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise InputError(f"is {node!r} in {Path(source).name}, not a number", file=file, item=name,
                         fix="name a numeric value")
    return node


def set_muscle_value(document: dict, muscle: str, steps: tuple[Step, ...], value) -> None:
    """Set the value ``steps`` address in ``muscle``'s table (or ``[defaults]``) of a muscle-set document,
    in place; a field the muscle inherits from ``[defaults]`` is copied into its table first."""
    if muscle == DEFAULTS:
        node = document.setdefault(DEFAULTS, {})
    else:
        node = _muscle_entries(document)[muscle]
        first = steps[0].key
        if first not in node and first in document.get(DEFAULTS, {}):
            node[first] = copy.deepcopy(document[DEFAULTS][first])
    for step in steps[:-1]:
        node = _child(node, step)
    last = steps[-1]
    if last.index is None:
        node[last.key] = value
    else:
        node[last.key][last.index - 1] = value


def _check_study_path(document: dict, steps: tuple[Step, ...], name: str, file: Path) -> None:
    """Refuse an index (``load[3]``) that the base study's document does not have."""
    node = document
    for k, step in enumerate(steps):
        if not isinstance(node, dict) or step.key not in node:
            if all(s.index is None for s in steps[k:]):
                return                                   # a key the study does not give yet: it is added
            raise InputError(f"the study gives no '{step.key}' to index", file=file, item=name,
                             fix=f"add it to the study, or name a {step.key} it has")
        node = node[step.key]
        if step.index is not None:
            if not isinstance(node, list) or step.index > len(node):
                count = len(node) if isinstance(node, list) else 0
                raise InputError(f"'{step.key}' has {count} element(s), not {step.index}", file=file, item=name,
                                 fix=f"index from 1 to {count}")
            node = node[step.index - 1]


def set_study_value(document: dict, steps: tuple[Step, ...], value) -> None:
    """Set the value ``steps`` address in a study document, in place (making the tables it needs)."""
    node = document
    for step in steps[:-1]:
        node = node.setdefault(step.key, {}) if step.index is None else node[step.key][step.index - 1]
    last = steps[-1]
    if last.index is None:
        node[last.key] = value
    else:
        node[last.key][last.index - 1] = value


@dataclass(frozen=True)
class Variant:
    """One variant: its position in the sweep, its case (None without ``[[case]]``) and the values
    of the swept parameters (dotted name → value)."""

    index: int
    case: str | None
    values: dict[str, Any]

    @property
    def id(self) -> str:
        """12 hexadecimal digits naming the variant by its case and values (not its position), so that
        a sweep extended with more values keeps the ids of the variants it had."""
        text = json.dumps([self.case, sorted(self.values.items())], default=str)
        return hashlib.sha1(text.encode()).hexdigest()[:12]

    def label(self) -> str:
        """The variant in words: its case and values."""
        parts = ([f"case {self.case}"] if self.case else []) + [f"{k} = {v:g}" if isinstance(v, float) else
                                                                 f"{k} = {v!r}" for k, v in self.values.items()]
        return ", ".join(parts) or "the base study"


@dataclass(frozen=True)
class SweepBase:
    """What every variant is made from (sent once to each worker): the base study's file and TOML
    document, the muscle-set documents the variants may use (by resolved file), the targets of every
    dotted name, the values every variant takes, the cases and the scale groups. ``fingerprint``: a
    digest of all of it and of the contents of every file the studies read."""

    fingerprint: str
    study_file: Path
    study_document: dict
    analysis: str
    muscle_documents: dict[str, dict]
    targets: dict[str, Target]
    changes: dict[str, Any]
    cases: dict[str, dict[str, Any]]
    scales: dict[str, tuple[tuple[str, ...] | None, tuple[Step, ...]]]
    """group → (its muscles, None for all; the steps of its field)."""


@dataclass(frozen=True)
class SweepPlan:
    """A sweep made ready to run: its settings, its base, its variants in order, and every file it reads."""

    sweep: SweepSettings
    base: SweepBase
    variants: tuple[Variant, ...]
    inputs: tuple[Path, ...]

    @property
    def parameters(self) -> list[str]:
        """The parameters that vary, in the sweep's order."""
        return self.sweep.parameters


def _muscles_file(study_file: Path, document: dict) -> Path | None:
    value = document.get(MUSCLES_KEY)
    return None if not isinstance(value, str) else (study_file.parent / value).resolve()


def _resolved(sweep: SweepSettings, target: Target, value):
    """A file name given in the sweep file, made absolute (relative to the sweep file's folder)."""
    if target.file and isinstance(value, str):
        return str((sweep.file.parent / value).resolve())
    return value


def _draws(sweep: SweepSettings) -> list[dict[str, float]]:
    """The ``[sample]`` points: one dict of values per point. Each parameter has its own stream,
    seeded by (seed, crc32 of its name)."""
    if sweep.sample is None:
        return [{}]
    s, count = sweep.sample, int(sweep.sample.count)
    columns = {}
    for name, (kind, (a, b)) in s.distributions.items():
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(s.seed), zlib.crc32(name.encode())])))
        if kind == "uniform":
            columns[name] = rng.uniform(a, b, count)
        elif kind == "log_uniform":
            columns[name] = np.exp(rng.uniform(np.log(a), np.log(b), count))
        else:
            columns[name] = rng.normal(a, b, count)
    return [{name: float(v[k]) for name, v in columns.items()} for k in range(count)]


def _variants(sweep: SweepSettings, targets: dict[str, Target]) -> tuple[Variant, ...]:
    """Every combination of the axes: cases × grid points × sample points, in that nesting order."""
    cases = [c.name for c in sweep.case] or [None]
    names = list(sweep.grid)
    points = [{n: _resolved(sweep, targets[n], v) for n, v in zip(names, values, strict=True)}
              for values in itertools.product(*sweep.grid.values())]
    combos = itertools.product(cases, points, _draws(sweep))
    return tuple(Variant(k, case, {**point, **draw}) for k, (case, point, draw) in enumerate(combos))


def _target(name: str, sweep: SweepSettings, analysis: str, document: dict, documents: dict[str, dict]) -> Target:
    """The target of ``name`` (:class:`Target`), checked against the study ``document`` and the muscle sets."""
    if name.startswith(SCALE_PREFIX):
        return Target(name, "scale", muscle=name[len(SCALE_PREFIX):], unit="-")
    if name.startswith(MUSCLES_KEY + "."):
        if not documents:
            raise InputError("the study has no muscle set", file=sweep.file, item=name,
                             fix="name a study key, or give the study a muscle set")
        return _muscle_target(name, documents, sweep.file)
    target = _study_target(name, analysis, sweep.file)
    _check_study_path(document, target.steps, name, sweep.file)
    return target


def _fingerprint(parts: list, files: list[Path]) -> str:
    digest = hashlib.sha1(json.dumps(parts, sort_keys=True, default=str).encode())
    for path in sorted(set(files)):
        digest.update(str(path).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def plan_sweep(sweep: SweepSettings) -> SweepPlan:
    """The base, targets and variants of ``sweep``, every dotted name checked against the base study
    (an :class:`InputError` naming the sweep file and the name), and the study with ``[changes]`` and
    each case's changes alone validated."""
    study = load_study(sweep.study)
    document = copy.deepcopy(study.document)
    names = [*sweep.changes, *(n for c in sweep.case for n in c.changes), *sweep.parameters]
    muscle_files = {p for p in [_muscles_file(study.file, document)] if p}
    for name in (n for n in names if n == MUSCLES_KEY):        # other muscle sets a variant may take
        values = [sweep.changes.get(name), *(c.changes.get(name) for c in sweep.case), *sweep.grid.get(name, ())]
        muscle_files |= {(sweep.file.parent / v).resolve() for v in values if isinstance(v, str)}
    documents = {str(p): toml_document(p, "muscle set")[1] for p in sorted(muscle_files)}
    targets = {name: _target(name, sweep, study.analysis, document, documents) for name in dict.fromkeys(names)}
    for name in sweep.parameters:
        if sweep.sample and name in sweep.sample.distributions and not targets[name].numeric:
            raise InputError("is not a number: only numbers are sampled", file=sweep.file, item=f"sample.{name}",
                             fix="put it in [grid] with its values, or sample a numeric key")
    scales = {}
    for k, s in enumerate(sweep.scale):
        steps = _steps(s.field, sweep.file, f"scale[{k + 1}].field")
        if not documents:
            raise InputError("the study has no muscle set", file=sweep.file, item=f"scale[{k + 1}]")
        for source, doc in documents.items():
            for m in s.muscles or list(_muscle_entries(doc)):
                if m not in _muscle_entries(doc):
                    raise InputError(f"'{m}' is not a muscle of the set", file=sweep.file,
                                     item=f"scale[{k + 1}].muscles",
                                     fix="use: " + ", ".join(_muscle_entries(doc)))
                if _muscle_value(doc, m, steps, f"scale[{k + 1}].field", sweep.file, source) is None:
                    raise InputError(f"muscle '{m}' gives no {s.field} in {Path(source).name} to scale",
                                     file=sweep.file, item=f"scale[{k + 1}].field", fix=f"give {s.field} in the set")
        scales[s.name] = (s.muscles, steps)
    changes = {n: _resolved(sweep, targets[n], v) for n, v in sweep.changes.items()}
    cases = {c.name: {n: _resolved(sweep, targets[n], v) for n, v in c.changes.items()} for c in sweep.case}
    inputs = [sweep.file, *study_inputs(study), *map(Path, documents)]
    inputs += [Path(v) for values in [changes, *cases.values()] for n, v in values.items() if targets[n].file]
    inputs += [Path(v) for n, values in sweep.grid.items() if targets[n].file
               for v in (_resolved(sweep, targets[n], x) for x in values)]
    unread = [p for p in inputs if not p.is_file()]
    if unread:
        raise InputError(f"file not found: {unread[0]}", file=sweep.file,
                         fix="check the path, relative to the sweep file")
    parts = [str(study.file), document, documents, changes, cases, {n: [m, [s.__dict__ for s in st]]
                                                                    for n, (m, st) in scales.items()}]
    base = SweepBase(_fingerprint(parts, inputs[1:]), study.file, document, study.analysis, documents, targets,
                     changes, cases, scales)
    for case in [None, *cases]:
        try:
            variant_study(base, Variant(0, case, {}))
        except InputError as exc:
            raise InputError(f"the study is invalid with these changes alone: {exc}", file=sweep.file,
                             item=f"case {case}" if case else "changes") from None
    return SweepPlan(sweep, base, _variants(sweep, targets), tuple(dict.fromkeys(inputs)))


def variant_documents(base: SweepBase, variant: Variant) -> tuple[dict, Path | None, dict | None]:
    """The variant's study document, its muscle set's file and the muscle-set document as the variant
    edits it (None without a muscle set); the base's documents are left as they were."""
    assignments = {**base.changes, **(base.cases[variant.case] if variant.case else {}), **variant.values}
    study = copy.deepcopy(base.study_document)
    for name, value in assignments.items():
        target = base.targets[name]
        if target.kind == "study":
            set_study_value(study, target.steps, copy.deepcopy(value))
    path = _muscles_file(base.study_file, study)
    if path is None:
        return study, None, None
    muscles = copy.deepcopy(base.muscle_documents[str(path)])
    for name, value in assignments.items():
        target = base.targets[name]
        if target.kind == "muscle":
            set_muscle_value(muscles, target.muscle, target.steps, value)
    for group, (members, steps) in base.scales.items():
        factor = assignments.get(SCALE_PREFIX + group)
        if factor is None:
            continue
        for m in members or list(_muscle_entries(muscles)):
            set_muscle_value(muscles, m, steps, _muscle_value(muscles, m, steps) * factor)
    return study, path, muscles


def variant_study(base: SweepBase, variant: Variant) -> AnySettings:
    """The variant's study settings, validated, with its muscle set built in memory."""
    document, path, muscles = variant_documents(base, variant)
    study = read_study(base.study_file, document)
    if muscles is None:
        return study
    return replace(study, muscle_set=muscle_set_from_dict(muscles, path))
