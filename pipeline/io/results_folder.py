"""Output folders written whole or not at all, that replace only results, and their summary file.

A command that writes a folder (``run``, ``compare``) writes into a temporary sibling of the
requested folder (:func:`output_folder`); only when every file is written is the marker file
:data:`RESULTS_MARKER` (the natmus version, the command, the files written) added and the folder
renamed into place. On any error or :class:`KeyboardInterrupt` the temporary folder is removed, with
any parent folder made for it, so a failed run leaves nothing behind; the command line's handler of
SIGINT, SIGTERM and SIGHUP removes them too (:func:`discard_unfinished`) and ends the process.

Before anything is solved, :func:`check_output_folder` refuses an output path that would lose
anything: an existing file, a path under a file, the working directory or one of its parents, a
folder holding an input of the command, an existing non-empty folder without ``--overwrite`` and,
with it, a folder that is not a results folder natmus wrote (no marker, or files the marker does
not list besides pages ``export-html`` wrote). A folder that cannot be written (read-only, no
space) is refused as soon as the temporary folder cannot be made, else when a file cannot be
written: one :class:`~pipeline.errors.InputError`, nothing left.

An importer or ``export-html`` adds files to a folder that may hold others (:func:`write_files`):
all of them or none, replacing an existing file only with ``--overwrite`` and only if a natmus
command wrote it (its first lines hold the command's marker: :data:`IMPORT_MARKER`,
:data:`PAGE_MARKER`).
"""

from __future__ import annotations

import errno
import json
import math
import os
import secrets
import shutil
import signal
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from pipeline import __version__
from pipeline.errors import InputError

SUMMARY_FILE = "summary.json"
RESULTS_MARKER = ".natmus-results"
"""The marker file of a results folder: JSON ``{"format": "natmus.results", "natmus": version,
"command": the command line, "files": [the files written, relative paths]}``."""
_MARKER_FORMAT = "natmus.results"
IMPORT_MARKER = "python -m pipeline import-"
"""In the first lines of every file ``import-osim`` and ``import-apollo`` write."""
PAGE_MARKER = '<meta name="generator" content="natmus">'
"""In the ``<head>`` of every page ``export-html`` writes."""
_MARKER_SPAN = 4096                 # bytes at the start of a file searched for a marker
_OUTPUT_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS}
"""OS errors that are the output's, whichever file they name."""
_INTERRUPTS = tuple(s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s)


def _within(folder: Path, path: Path) -> bool:
    """Whether ``path`` is ``folder`` or lies inside it (both resolved)."""
    return folder == path or folder in path.parents


def _files(folder: Path) -> list[str]:
    """The files under ``folder``, as sorted relative POSIX paths."""
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if not p.is_dir())


def written_by_natmus(path: str | Path, marker: str) -> bool:
    """Whether the file ``path`` holds ``marker`` in its first 4 KB (a file a natmus command wrote)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(_MARKER_SPAN)
    except OSError:
        return False
    return marker.encode() in head


def results_marker(folder: str | Path) -> dict | None:
    """The :data:`RESULTS_MARKER` of ``folder``, None if it has none (not a results folder natmus wrote)."""
    try:
        doc = json.loads(Path(folder, RESULTS_MARKER).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(doc, dict) or doc.get("format") != _MARKER_FORMAT or not isinstance(doc.get("files"), list):
        return None
    return doc


def _first_existing_ancestor(path: Path) -> Path | None:
    return next((a for a in path.parents if a.exists() or a.is_symlink()), None)


def check_output_place(out: str | Path, inputs=()) -> None:
    """Refuse, with an :class:`InputError` naming ``out`` and the fix, an output folder that is a file, lies
    under a file, is or holds the working directory, or holds one of ``inputs`` (the files and folders the
    command reads), whatever it holds."""
    out = Path(out)
    where = out.resolve()
    if (out.exists() or out.is_symlink()) and not out.is_dir():
        raise InputError("is a file, not a folder", file=out, item="--out",
                         fix="give a folder path for the results, e.g. --out results/NAME")
    cwd = Path.cwd().resolve()
    if _within(where, cwd):
        raise InputError("is the working directory" if where == cwd else f"holds the working directory {cwd}",
                         file=out, item="--out", fix="give a new folder for the results, e.g. --out results/NAME")
    for path in inputs:
        path = Path(path).resolve()
        if _within(where, path):
            raise InputError(f"{'is' if where == path else 'holds'} {path}, an input of this command", file=out,
                             item="--out", fix="give a folder that holds no input, e.g. --out results/NAME")
    ancestor = _first_existing_ancestor(where)
    if ancestor is not None and not ancestor.is_dir():
        raise InputError(f"{ancestor} is a file, not a folder", file=out, item="--out",
                         fix="give an --out whose parent folders are folders")


def check_output_folder(out: str | Path, overwrite: bool = False, inputs=()) -> None:
    """Refuse, with an :class:`InputError` naming ``out`` and the fix, an output folder whose writing
    could lose anything (see the module docstring). ``inputs``: the files and folders the command
    reads; ``out`` may not hold any of them."""
    out = Path(out)
    check_output_place(out, inputs)
    if not out.is_dir() or not any(out.iterdir()):
        return
    if not overwrite:
        raise InputError("output folder exists and is not empty", file=out,
                         fix="choose another --out or pass --overwrite")
    marker = results_marker(out)
    if marker is None:
        raise InputError(f"not a results folder natmus wrote (no {RESULTS_MARKER}): --overwrite replaces only those",
                         file=out, item="--out", fix="choose another --out, or move the folder away yourself")
    foreign = [f for f in _files(out) if f != RESULTS_MARKER and f not in marker["files"]
               and not written_by_natmus(out / f, PAGE_MARKER)]
    if foreign:
        shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
        raise InputError(f"holds files natmus did not write ({shown}): --overwrite would delete them", file=out,
                         item="--out", fix="move them out of the folder, or choose another --out")


_UNFINISHED: list[tuple[Path, bool]] = []
"""What outputs being written have made so far, outermost first: (path, whole): a temporary folder
or file (whole), or a folder made to hold one (removed if empty)."""


@contextmanager
def _being_written(made: list[Path]):
    """Record ``made`` (the folders about to be made for an output, deepest first) as unfinished for
    the block, which receives a function recording a temporary folder or file (before it is made)."""
    entries = [(p, False) for p in reversed(made)]
    _UNFINISHED.extend(entries)

    def record(path: Path) -> Path:
        entries.append((path, True))
        _UNFINISHED.append((path, True))
        return path

    try:
        yield record
    finally:
        for entry in entries:
            _UNFINISHED.remove(entry)


def discard_unfinished() -> None:
    """Remove what outputs being written have made so far (temporary folders and files, and the
    folders made for them if empty), innermost first. For a termination-signal handler that then ends
    the process at once: nothing half-written is left, without unwinding the stack."""
    for path, whole in reversed(_UNFINISHED):
        try:
            if not whole:
                path.rmdir()
            elif path.is_dir() and not path.is_symlink():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
        except OSError:
            pass
    _UNFINISHED.clear()


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and its ancestors that do not exist yet, deepest first."""
    return [p for p in (folder, *folder.parents) if not (p.exists() or p.is_symlink())]


def _remove_empty(folders: list[Path]) -> None:
    """Remove the folders of :func:`_missing_folders` that are (still) empty, deepest first."""
    for p in folders:
        try:
            p.rmdir()
        except OSError:
            return


def _write_error(out: Path, exc: OSError, what: str = "the results") -> InputError:
    """The one-line error of an output that cannot be written."""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
        fix = "free some space, or give an --out on another disk"
    elif exc.errno in (errno.ENOTDIR, errno.EEXIST):
        fix = "give an --out whose parent folders are folders"
    else:
        fix = "give an --out in a folder you can write"
    return InputError(f"cannot write {what} ({exc.strerror or type(exc).__name__})", file=out, item="--out", fix=fix)


@contextmanager
def interrupts_deferred():
    """Hold SIGINT, SIGTERM and SIGHUP back (POSIX) while a folder is swapped into place (or a sweep's table
    and marker are replaced)."""
    block = getattr(signal, "pthread_sigmask", None)
    if block is None:
        yield
        return
    previous = block(signal.SIG_BLOCK, _INTERRUPTS)
    try:
        yield
    finally:
        block(signal.SIG_SETMASK, previous)


def _put_in_place(tmp: Path, target: Path) -> None:
    """Rename ``tmp`` to ``target``, replacing the (checked) folder there."""
    with interrupts_deferred():
        if not (target.exists() or target.is_symlink()):
            os.replace(tmp, target)
            return
        trash = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
        os.replace(target, trash / target.name)
        try:
            os.replace(tmp, target)
        except OSError:
            os.replace(trash / target.name, target)
            os.rmdir(trash)
            raise
        shutil.rmtree(trash, ignore_errors=True)


def write_marker(folder: Path, command: str, files: list[str] | None = None, **extra) -> None:
    """Write the :data:`RESULTS_MARKER` of ``folder``: ``files`` (relative paths; default every file
    under it) and the ``extra`` keys besides the format, the natmus version and the command."""
    doc = {"format": _MARKER_FORMAT, "natmus": __version__, "command": command,
           "files": _files(folder) if files is None else files, **extra}
    Path(folder, RESULTS_MARKER).write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")


@contextmanager
def output_folder(out: str | Path, overwrite: bool = False, inputs=(), command: str = ""):
    """Yield a temporary folder that becomes ``out`` when the block succeeds, with its
    :data:`RESULTS_MARKER` (``command``: the command line that wrote it).

    ``out`` is checked first (:func:`check_output_folder`, with ``inputs`` the files the command
    reads) and again before it is replaced; the temporary folder is made at once beside it, which
    tells early whether the place can be written. Any error leaves nothing behind.
    """
    out = Path(out)
    check_output_folder(out, overwrite, inputs)
    target = Path(os.path.abspath(out))
    made = _missing_folders(target.parent)
    with _being_written(made) as record:
        tmp = record(target.parent / f".{target.name}.partial-{os.getpid()}-{secrets.token_hex(4)}")
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            tmp.mkdir()                 # with the usual permissions (the umask applies)
        except OSError as exc:
            _remove_empty(made)
            raise _write_error(out, exc) from None
        try:
            yield tmp
            write_marker(tmp, command)
            check_output_folder(out, overwrite, inputs)       # the place may have changed during the run
            _put_in_place(tmp, target)
        except BaseException as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            _remove_empty(made)
            if isinstance(exc, OSError) and (exc.errno in _OUTPUT_ERRNOS or
                                             (exc.filename and _within(tmp, Path(os.path.abspath(exc.filename))))):
                raise _write_error(out, exc) from None
            raise


def write_files(out: str | Path, files: dict[str, str], overwrite: bool = False,
                marker: str = IMPORT_MARKER, writer: str = "an import") -> None:
    """Write the texts ``files`` (name → text; a name may hold sub-folders, ``meshes/femur.obj``) into
    the folder ``out``: all of them or none.

    Other files in ``out`` are left alone; an existing one among ``files`` is replaced only with
    ``overwrite`` and only if it holds ``marker`` (``writer``, the command, wrote it). The files get
    the usual permissions (the umask applies); any folder made for them is removed if they cannot be.
    """
    out = Path(out)
    if (out.exists() or out.is_symlink()) and not out.is_dir():
        raise InputError("is a file, not a folder", file=out, item="--out", fix="give an --out in a folder")
    ancestor = _first_existing_ancestor(out.resolve())
    if ancestor is not None and not ancestor.is_dir():
        raise InputError(f"{ancestor} is a file, not a folder", file=out, item="--out",
                         fix="give an --out whose parent folders are folders")
    existing = [n for n in files if (out / n).exists() or (out / n).is_symlink()]
    if existing and not overwrite:
        one = len(existing) == 1
        raise InputError(f"{', '.join(existing)} already exist{'s' if one else ''}", file=out,
                         fix=f"pass --overwrite to replace {'it' if one else 'them'}, or choose another --out")
    foreign = [n for n in existing if not (out / n).is_file() or not written_by_natmus(out / n, marker)]
    if foreign:
        raise InputError(f"{', '.join(foreign)} {'was' if len(foreign) == 1 else 'were'} not written by {writer}: "
                         "--overwrite replaces only what it wrote", file=out, fix="choose another --out")
    made = sorted({folder for name in files for folder in _missing_folders((out / name).parent.resolve())},
                  key=lambda folder: len(folder.parts), reverse=True)     # deepest first
    with _being_written(made) as record:
        temps = {name: record((out / name).with_name(f".{Path(name).name}.{os.getpid()}.partial")) for name in files}
        try:
            for folder in {(out / name).parent for name in files} | {out}:
                folder.mkdir(parents=True, exist_ok=True)
            for name, text in files.items():
                # os.open with mode 0o666 applies the umask (tempfile.mkstemp would leave 0600)
                with os.fdopen(os.open(temps[name], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666), "w",
                               encoding="utf-8") as fh:
                    fh.write(text)
            with interrupts_deferred():
                for name, tmp in temps.items():
                    os.replace(tmp, out / name)
        except OSError as exc:
            raise _write_error(out, exc, "the files") from None
        finally:
            for tmp in temps.values():
                tmp.unlink(missing_ok=True)
            _remove_empty(made)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return None if math.isnan(x) or math.isinf(x) else x
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, Path):
        return str(x)
    return x


def write_summary(folder: str | Path, summary: dict) -> None:
    """Write ``summary.json`` (NaN and inf become null)."""
    Path(folder, SUMMARY_FILE).write_text(json.dumps(_jsonable(summary), indent=2) + "\n")


def read_summary(folder: str | Path) -> dict:
    """The ``summary.json`` of a results folder; a folder without one is an :class:`InputError`."""
    path = Path(folder, SUMMARY_FILE)
    if not path.is_file():
        raise InputError(f"no {SUMMARY_FILE}: not a results folder", file=folder,
                         fix="give a folder written by 'python -m pipeline run'")
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"not a summary written by 'run' ({exc})", file=path, fix="run the study again") from None
    if not isinstance(summary, dict):
        raise InputError("not a summary written by 'run'", file=path, fix="run the study again")
    return summary
