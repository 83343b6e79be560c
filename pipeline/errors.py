"""The errors a user sees, the exit codes of the command line, and the two checks every reader
shares: a path that must be a file (:func:`require_file`: missing, or a folder, said as such) and a
name the result tables can carry (:func:`check_name`).

:class:`InputError` is the one error type for bad input: every message names the file (when
there is one), the item inside it, what is wrong and how to fix it, so that the command line can
print it as one line. :class:`SolverFailure` is a solver that did not converge on a problem that
has a solution: it is never reported as a result.

A study that ends because the muscles cannot hold the load is a result (exit 0, ``status``
"cannot_hold" and the failure in ``summary.json``), not an error. One that ends because the
solvers failed on a frame writes its folder with the frames before it and ``status``
"solver_failure" in ``summary.json``, and ``run`` then exits with :data:`EXIT_SOLVER_FAILURE`.
"""

from __future__ import annotations

import signal
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path


class InputError(ValueError):
    """Bad input: a study file, URDF, muscle set, motion table or parameter.

    ``str(error)`` reads ``<file>: <item>: <problem> (<fix>)``.
    """

    def __init__(self, problem: str, *, file: str | Path | None = None,
                 item: str | None = None, fix: str | None = None):
        self.problem = problem
        self.file = None if file is None else str(file)
        self.item = item
        self.fix = fix
        parts = [p for p in (self.file, item) if p]
        text = ": ".join(parts + [problem])
        if fix:
            text += f" ({fix})"
        super().__init__(text)

    def in_file(self, file: str | Path) -> InputError:
        """The same error, attributed to ``file`` if it names none yet."""
        if self.file is not None:
            return self
        return InputError(self.problem, file=file, item=self.item, fix=self.fix)


class InputWarning(UserWarning):
    """Input that is read, but differs from what it says about itself (an OpenSim header that
    miscounts its rows): the run goes on, and the command line prints the warning as one line.

    ``str(warning)`` reads ``<file>: <item>: <problem> (<what is done>)``, as :class:`InputError`.
    """

    def __init__(self, problem: str, *, file: str | Path | None = None,
                 item: str | None = None, fix: str | None = None):
        super().__init__(str(InputError(problem, file=file, item=item, fix=fix)))


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """``warnings.showwarning`` of the command line: an :class:`InputWarning` as one line
    ``warning: <file>: <item>: <problem>`` on stderr; other warnings as Python shows them."""
    stream = sys.stderr if file is None else file
    if issubclass(category, InputWarning):
        print(f"warning: {message}", file=stream)
    else:
        stream.write(warnings.formatwarning(message, category, filename, lineno, line))


class SolverFailure(RuntimeError):
    """A solver failed where the problem has a solution (a QP or an integrator did not converge).

    ``str(error)`` names the study, the frame's time, what failed and where the frames before it
    were written; the command line prints it as one line and exits with :data:`EXIT_SOLVER_FAILURE`.
    ``run`` raises it after writing the results folder, whose ``summary.json`` says
    ``"status": "solver_failure"``.
    """


EXIT_OK = 0
"""The command did what was asked (a study whose muscles cannot hold the load included)."""
EXIT_BAD_INPUT = 2
"""Bad input (:class:`InputError`): nothing was written."""
EXIT_SOLVER_FAILURE = 3
"""A solver failed (:class:`SolverFailure`): an inverse ``run`` wrote its folder with the frames solved
before the failure, and ``summary.json`` says ``"status": "solver_failure"``, the frame's time and the
reason; a forward run whose integration failed wrote nothing."""
EXIT_INTERRUPTED = 130
"""Interrupted by Ctrl-C (SIGINT, 128 + 2): nothing was written. SIGTERM and SIGHUP end a command the
same way, with 128 + their number (143, 129), as a shell reports a signal."""

TERMINATIONS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))
"""The signals that end a command: Ctrl-C, a kill, a closed terminal."""


@contextmanager
def terminations_handled_by(handler: Callable, enabled: bool = True) -> Iterator[None]:
    """Inside the block, :data:`TERMINATIONS` call ``handler(signum, frame)`` (if ``enabled``, and in
    the main thread: elsewhere Python cannot take signals and they keep their handlers); the previous
    handlers come back after it. A signal the command was started to ignore stays ignored (``nohup``
    ignores SIGHUP, a shell ignores SIGINT for a job it puts in the background)."""
    try:
        previous = {s: signal.signal(s, handler) for s in TERMINATIONS
                    if enabled and signal.getsignal(s) is not signal.SIG_IGN}
    except ValueError:           # not the main thread
        previous = {}
    try:
        yield
    finally:
        for s, old_handler in previous.items():
            signal.signal(s, old_handler)


def require_file(path: str | Path, what: str, suffixes: tuple[str, ...] = ()) -> Path:
    """``path`` if it is a file; else the :class:`InputError` that says it is missing or a folder.

    ``what`` names the file in the message ("URDF file"); ``suffixes`` are the endings of the files
    a folder given instead might hold, listed in the fix (".urdf")."""
    path = Path(path)
    if path.is_file():
        return path
    if path.is_dir():
        inside = sorted(p.name for p in path.iterdir() if p.is_file() and p.suffix.lower() in suffixes)
        shown = ", ".join(inside[:6]) + (", …" if len(inside) > 6 else "")
        raise InputError("is a folder, not a file", file=path,
                         fix=f"give the {what} inside it" + (f": {shown}" if shown else ""))
    raise InputError(f"{what} not found", file=path, fix="check the path")


NAME_FORBIDDEN = {",": "','", '"': "'\"'", "'": '"\'"', "#": "'#'", "=": "'='", "$": "'$'", "/": "'/'",
                  "\\": "'\\\\'"}
"""Characters a name may not hold, as the message shows them: they would split or end a CSV cell or a
header line of the result tables (``,`` ``"`` ``'`` ``#`` ``=``), start mathematics in a plot label
(``$``) or a path of a file or of the 3D scene (``/`` ``\\``)."""

NAME_RULE = ("name it with letters, digits and punctuation such as _ - . : ( ) [ ], without spaces, "
             "line breaks, commas, quotes, #, =, $, / or \\")
"""The fix of a bad name."""


def name_problem(name: object) -> str | None:
    """What is wrong with ``name`` as the name of a link, joint, muscle or fiber type (None: nothing).

    A name becomes part of column labels (``<muscle>.force``), ``# name [unit]`` header lines, .sto
    labels, plot legends and scene paths, so it is one word: not empty, no whitespace or control
    character, none of :data:`NAME_FORBIDDEN`. Letters of any script are allowed (the tables are UTF-8),
    and so is the punctuation OpenSim and URDF files use (``_ - . : ( ) [ ] + *``)."""
    if not isinstance(name, str):
        return f"the name must be a string, got {name!r}"
    if not name:
        return "the name is empty"
    for ch in name:
        if ch in NAME_FORBIDDEN:
            return f"the name holds {NAME_FORBIDDEN[ch]}"
        if ch in "\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029":
            return "the name holds a line break"
        if ch.isspace():
            return "the name holds a space" if ch == " " else f"the name holds the white space U+{ord(ch):04X}"
        if not ch.isprintable():
            return f"the name holds the control character U+{ord(ch):04X}"
    return None


def check_name(name: object, *, file: str | Path | None, item: str) -> str:
    """``name`` if :func:`name_problem` finds nothing wrong with it, else the :class:`InputError` naming
    ``file`` and ``item``."""
    problem = name_problem(name)
    if problem is not None:
        raise InputError(problem, file=file, item=item, fix=NAME_RULE)
    return name
