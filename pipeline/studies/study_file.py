"""Study files: TOML documents that say what to run, on what, with which options.

Every study file has an ``analysis`` key naming its runner; the keys it may have are declared in
:mod:`pipeline.studies.settings` and listed in ``docs/study_files.md``. :func:`load_study` reads
and validates a study file at once and returns its typed, frozen settings. Paths inside a study
file are relative to the study file's folder.
"""

from __future__ import annotations

import tomllib
from dataclasses import replace
from pathlib import Path

from pipeline.errors import InputError, require_file
from pipeline.studies.schema import parse
from pipeline.studies.settings import ANALYSES, AnySettings


def read_study(file: Path, document: dict) -> AnySettings:
    """The settings of the study file ``file`` whose parsed TOML is ``document``, validated against the
    declaration of its ``analysis``: an unknown or misspelt key, a wrong type, a value out of bounds
    or a missing key is an :class:`InputError` naming the file and the key."""
    analysis = document.get("analysis")
    if not isinstance(analysis, str) or analysis not in ANALYSES:
        problem = "missing" if analysis is None else f"unknown analysis {analysis!r}"
        raise InputError(problem, file=file, item="analysis", fix="use one of: " + ", ".join(ANALYSES))
    settings = parse(ANALYSES[analysis], document, "", file, fixed={"file": file, "document": document})
    return settings if settings.title else replace(settings, title=file.stem)


def toml_document(path: str | Path, what: str) -> tuple[Path, dict]:
    """The resolved path and the parsed TOML of the ``what`` file (``"study file"``, ``"sweep file"``, …) at
    ``path``; a missing file, bad TOML or a file not in UTF-8 is an :class:`InputError`."""
    path = require_file(path, what, (".toml",))
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc}", file=path,
                         fix="correct the TOML syntax at that line") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"not a UTF-8 text file (byte {exc.start})", file=path,
                         fix=f"give a TOML {what}, saved as UTF-8") from None
    return path.resolve(), document


def load_study(path: str | Path) -> AnySettings:
    """Read and validate a study file; a missing file, bad TOML or a bad key is an :class:`InputError`."""
    path, document = toml_document(path, "study file")
    return read_study(path, document)
