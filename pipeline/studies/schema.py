"""Declared study-file keys: one declaration per key validates, parses and documents it.

A table of a study file is a frozen dataclass whose fields are declared with :func:`key`: the
field's annotation is the key's type, :func:`key` gives its meaning, unit, default and the
values it allows. From these declarations alone,

- :func:`parse` turns a TOML table into an instance, refusing an unknown or misspelt key (with
  the nearest valid one), a value of the wrong type or outside its bounds, and a missing key,
  each as one :class:`pipeline.errors.InputError` naming the file and the dotted key;
- :func:`reference` writes the reference page of every key (``docs/study_files.md``).

Types a key may have: ``bool``, ``float`` (a TOML integer is taken as a number), ``str``,
``Path`` (a file, relative to the study file's folder, that must exist), ``tuple[float, float,
float]`` (three numbers), ``tuple[str, ...]`` (strings), ``dict[str, float]`` and ``dict[str,
tuple[str, ...]]`` (tables of those), ``X | None`` (optional), and for nested tables another
such dataclass ``T`` (``[t]``), ``dict[str, T]`` (``[t.<name>]``) or ``tuple[T, ...]``
(``[[t]]``). A dataclass declared elsewhere (e.g.
:class:`pipeline.multibody.forward_dynamics.IntegratorSettings`) becomes a table through
:func:`declare_fields`, its types and defaults read from the dataclass itself.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import types
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pipeline.errors import InputError

REQUIRED = dataclasses.MISSING
"""The default of a key that the study file must give."""

_EXTERNAL: dict[type, dict[str, dict]] = {}    # dataclasses declared elsewhere: field → key metadata


def key(meaning: str, default: Any = REQUIRED, *, unit: str = "", choices: tuple = (),
        minimum: float | None = None, above: float | None = None, below: float | None = None,
        maximum: float | None = None, length: int | None = None, default_factory: Callable | None = None,
        default_text: str | None = None, type_text: str | None = None, entry: str = "name",
        parse: Callable | None = None) -> dataclasses.Field:
    """A dataclass field that is a study-file key.

    ``meaning`` and ``unit`` document it; ``default`` (or ``default_factory``) is used when the key
    is absent, :data:`REQUIRED` makes it compulsory. ``choices`` are the allowed strings;
    ``minimum``/``maximum`` bound a number inclusively, ``above``/``below`` strictly; ``length``
    fixes the number of items of a list. ``default_text`` and ``type_text`` replace the
    generated words on the reference page, ``entry`` names the entries of a table of tables there
    (``[drivers.<joint>]``); ``parse(file, item, value)`` reads a value of a type this module does
    not know.
    """
    metadata = dict(meaning=meaning, unit=unit, choices=tuple(choices), minimum=minimum, above=above, below=below,
                    maximum=maximum, length=length, default_text=default_text, type_text=type_text, entry=entry,
                    parse=parse)
    if default_factory is not None:
        return dataclasses.field(default_factory=default_factory, metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def declare_fields(cls: type, **keys: dataclasses.Field) -> None:
    """Make the dataclass ``cls`` (declared elsewhere) a study-file table: one :func:`key` per field
    for its meaning, unit and bounds; its types and defaults stay the dataclass's."""
    names = [f.name for f in dataclasses.fields(cls)]
    if sorted(keys) != sorted(names):
        raise TypeError(f"{cls.__name__}: declare exactly its fields {names}, got {sorted(keys)}")
    _EXTERNAL[cls] = {name: dict(keys[name].metadata) for name in names}


@dataclasses.dataclass(frozen=True)
class _Key:
    name: str
    annotation: Any
    default: Any          # REQUIRED, a value, or the default_factory's value
    metadata: dict


def keys_of(cls: type) -> list[_Key]:
    """The declared keys of a table, in declaration order."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        metadata = _EXTERNAL[cls][f.name] if cls in _EXTERNAL else f.metadata
        if "meaning" not in metadata:
            continue                                  # a field that is not a key (the study file's path)
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        out.append(_Key(f.name, hints[f.name], default, metadata))
    return out


def is_table(annotation) -> bool:
    return isinstance(annotation, type) and dataclasses.is_dataclass(annotation)


def _optional(annotation):
    """``X`` of ``X | None``, else None."""
    if typing.get_origin(annotation) in (types.UnionType, typing.Union):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return None


def _join(item: str, name: str) -> str:
    return f"{item}.{name}" if item else name


def _fail(file, item, problem, fix=None):
    raise InputError(problem, file=file, item=item or None, fix=fix)


def _toml(value) -> str:
    """``value`` as the study file spells it (for messages)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def parse(cls: type, value, item: str, file: Path, folder: Path | None = None, fixed: dict | None = None):
    """An instance of the table ``cls`` from the TOML table ``value`` found at ``item`` (dotted,
    "" for the whole file) of ``file``; ``fixed`` gives the fields that are not keys (e.g. the
    file's path). Relative paths resolve against ``folder`` (default: the file's folder)."""
    folder = Path(file).parent if folder is None else folder
    if not isinstance(value, dict):
        array = item.endswith("]")                   # an element of [[item]]
        _fail(file, item, f"must be a table, got {_toml(value)}",
              f"write [[{item.rsplit('[', 1)[0]}]] tables" if array else f"write [{item}] with its keys")
    declared = {k.name: k for k in keys_of(cls)}
    values = {}
    for name, given in value.items():          # in the file's order: the first mistake is reported
        if name not in declared:
            close = difflib.get_close_matches(name, list(declared), n=1)
            tables = isinstance(given, list) and given and all(isinstance(v, dict) for v in given)
            kind = "table" if isinstance(given, dict) or tables else "key"
            where = f"[{item}]" if item else "the top level"
            _fail(file, _join(item, name), f"unknown {kind}",
                  f"did you mean '{close[0]}'?" if close else f"the keys of {where} are: " + ", ".join(declared))
        k = declared[name]
        values[name] = _value(k.annotation, given, _join(item, name), k.metadata, file, folder)
    for k in declared.values():
        if k.name not in values and k.default is REQUIRED:
            _fail(file, _join(item, k.name), "missing",
                  f"add '{k.name}' to [{item}]" if item else f"add '{k.name}' to the study file")
    settings = cls(**values, **(fixed or {}))
    check = getattr(settings, "check", None)
    if check is not None:
        try:
            check()
        except InputError as exc:     # a check names the key relative to its table
            _fail(file, _join(item, exc.item) if exc.item else item, exc.problem, exc.fix)
    return settings


def _number(value, item, metadata, file) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(file, item, f"must be a number, got {_toml(value)}")
    value = float(value)
    if not math.isfinite(value):
        _fail(file, item, f"must be a finite number, got {value}")
    for bound, holds, sign in (("minimum", value.__ge__, ">="), ("above", value.__gt__, ">"),
                               ("below", value.__lt__, "<"), ("maximum", value.__le__, "<=")):
        limit = metadata.get(bound)
        if limit is not None and not holds(limit):
            _fail(file, item, f"must be {sign} {limit:g}, got {value:g}")
    return value


def _strings(value, item, metadata, file) -> tuple[str, ...]:
    length = metadata.get("length")
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value) \
            or (length is not None and len(value) != length):
        count = f"{length} " if length else ""
        _fail(file, item, f"must be a list of {count}strings, got {_toml(value)}")
    return tuple(value)


def _value(annotation, value, item: str, metadata: dict, file: Path, folder: Path):
    """``value`` read as ``annotation``, checked against the key's ``metadata``."""
    if metadata.get("parse") is not None:
        return metadata["parse"](file, item, value)
    inner = _optional(annotation)
    if inner is not None:
        annotation = inner
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if is_table(annotation):
        return parse(annotation, value, item, file, folder)
    if annotation is bool:
        if not isinstance(value, bool):
            _fail(file, item, f"must be true or false, got {_toml(value)}")
        return value
    if annotation is float:
        return _number(value, item, metadata, file)
    if annotation is str:
        if not isinstance(value, str):
            _fail(file, item, f"must be a string, got {_toml(value)}")
        choices = metadata.get("choices")
        if choices and value not in choices:
            close = difflib.get_close_matches(value, choices, n=1)
            _fail(file, item, f"unknown {item.rsplit('.', 1)[-1]} {value!r}",
                  (f"did you mean '{close[0]}'? " if close else "") + "use one of: " + ", ".join(choices))
        return value
    if annotation is Path:
        if not isinstance(value, str):
            _fail(file, item, f"must be a file name (a string), got {_toml(value)}")
        path = (folder / value).resolve()
        if not path.exists():
            _fail(file, item, f"file not found: {path}", "check the path, relative to the study file")
        if not path.is_file():
            _fail(file, item, f"{path} is a folder, not a file", "name the file inside it")
        return path
    if origin is tuple and args == (float, float, float):
        if not isinstance(value, list) or len(value) != 3:
            _fail(file, item, f"must be three numbers, got {_toml(value)}")
        return tuple(_number(v, item, metadata, file) for v in value)
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        if is_table(args[0]):
            if not isinstance(value, list):
                _fail(file, item, f"must be an array of tables, got {_toml(value)}", f"write [[{item}]] tables")
            return tuple(parse(args[0], v, f"{item}[{k + 1}]", file, folder) for k, v in enumerate(value))
        return _strings(value, item, metadata, file)
    if origin is dict:
        if not isinstance(value, dict):
            _fail(file, item, f"must be a table, got {_toml(value)}", f"write [{item}] with its entries")
        of = args[1]
        if is_table(of):
            return {name: parse(of, v, _join(item, name), file, folder) for name, v in value.items()}
        if of is float:
            return {name: _number(v, _join(item, name), metadata, file) for name, v in value.items()}
        return {name: _strings(v, _join(item, name), metadata, file) for name, v in value.items()}
    raise TypeError(f"{item}: no reader for {annotation!r}")


# ---------------------------------------------------------------------------
# The reference page
# ---------------------------------------------------------------------------

def _type_text(annotation, metadata) -> str:
    if metadata.get("type_text"):
        return metadata["type_text"]
    inner = _optional(annotation)
    annotation = annotation if inner is None else inner
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if is_table(annotation):
        return "table"
    if annotation is bool:
        return "boolean"
    if annotation is float:
        return "number"
    if annotation is str:
        return "string"
    if annotation is Path:
        return "file"
    if origin is tuple and args == (float, float, float):
        return "3 numbers"
    if origin is tuple and is_table(args[0]):
        return "array of tables"
    if origin is tuple:
        return f"{metadata['length']} strings" if metadata.get("length") else "list of strings"
    if origin is dict:
        if is_table(args[1]):
            return "tables"
        return "table of numbers" if args[1] is float else "table of string lists"
    return str(annotation)


def _default_text(k: _Key) -> str:
    if k.metadata.get("default_text"):
        return k.metadata["default_text"]
    d = k.default
    if d is REQUIRED:
        return "**required**"
    if d is None or d == {} or d == ():
        return "none"
    if is_table(type(d)):
        return "the table's defaults"
    if isinstance(d, bool):
        return "true" if d else "false"
    if isinstance(d, float):
        return f"{d:g}"
    if isinstance(d, str):
        return f'`"{d}"`'
    if isinstance(d, tuple):
        return "[" + ", ".join(f"{v:g}" for v in d) + "]"
    return str(d)


def _allowed_text(k: _Key) -> str:
    m = k.metadata
    parts = []
    if m.get("choices"):
        parts.append(" \\| ".join(f'`"{c}"`' for c in m["choices"]))
    for bound, sign in (("minimum", "≥"), ("above", ">"), ("below", "<"), ("maximum", "≤")):
        if m.get(bound) is not None:
            parts.append(f"{sign} {m[bound]:g}")
    return ", ".join(parts)


def _row(k: _Key) -> str:
    unit = k.metadata.get("unit") or ""
    cells = [f"`{k.name}`", _type_text(k.annotation, k.metadata), unit, _default_text(k), _allowed_text(k),
             k.metadata["meaning"].replace("|", "\\|")]
    return "| " + " | ".join(cells) + " |"


def tables_of(cls: type, heading: str = "") -> list[tuple[str, type]]:
    """(heading, table class) of ``cls`` and of every table below it, depth first: ``""`` for the top
    level, ``[time]``, ``[drivers.<joint>]``, ``[[load]]``, …"""
    found = [(heading, cls)]
    for k in keys_of(cls):
        if k.metadata.get("parse") is not None:
            continue                                  # read by its own reader, documented by its key
        inner = _optional(k.annotation) or k.annotation
        origin, args = typing.get_origin(inner), typing.get_args(inner)
        prefix = heading.strip("[]") + "." if heading else ""
        if is_table(inner):
            found += tables_of(inner, f"[{prefix}{k.name}]")
        elif origin is dict and is_table(args[1]):
            found += tables_of(args[1], f"[{prefix}{k.name}.<{k.metadata['entry']}>]")
        elif origin is tuple and args and is_table(args[0]):
            found += tables_of(args[0], f"[[{prefix}{k.name}]]")
    return found


def _prose(doc: str | None) -> str:
    """The first paragraph of a docstring as one Markdown line."""
    text = " ".join((doc or "").strip().split("\n\n")[0].split())
    text = re.sub(r":\w+:`~?([^`]+)`", r"`\1`", text)
    return text.replace("``", "`")


def reference(analyses: dict[str, type], preamble: str) -> str:
    """The reference page (Markdown) of every key of every analysis: ``preamble``, then per
    analysis one table of keys per study-file table."""
    lines = [preamble.rstrip(), ""]
    for name, cls in analyses.items():
        lines += [f'## `analysis = "{name}"`', "", _prose(cls.__doc__), ""]
        lines += key_tables(cls)
    return "\n".join(lines).rstrip() + "\n"


def key_tables(cls: type) -> list[str]:
    """Markdown lines: one table of keys (key, type, unit, default, allowed values, meaning) for ``cls``
    and one for every table below it (:func:`tables_of`), each under a ``###`` heading."""
    lines = []
    for heading, table in tables_of(cls):
        lines += [f"### `{heading}`", "", _prose(table.__doc__), ""] if heading else ["### top level", ""]
        lines += ["| key | type | unit | default | allowed | meaning |", "|---|---|---|---|---|---|"]
        lines += [_row(k) for k in keys_of(table)]
        lines.append("")
    return lines
