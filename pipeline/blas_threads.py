"""One BLAS thread around the per-frame linear algebra, by default (threadpoolctl).

The frames' systems are small (12–250 unknowns, a few to a hundred right-hand sides). OpenBLAS
splits even these over its threads, and on a busy machine a thread that waits for a core turns a
25 µs solve into milliseconds: on the shared 2-core machine one LU solve of a 72×72 system with
13 right-hand sides took 8 ms with OpenBLAS's default two threads under load, and two 92-muscle
runs at once 61–63 s each instead of 7.8 s with one thread. numpy and scipy each load their own
OpenBLAS (scipy's also serves ``scipy.linalg.expm`` in the fatigue step); both are limited.

The studies, the kinematic analysis, inverse dynamics and the muscle analyses run inside
:func:`limited_blas_threads`. ``NATMUS_BLAS_THREADS`` sets the limit: unset, one thread; a positive
integer, that many; ``default``, no limit (the libraries' own setting, e.g. for one very large model
on an otherwise idle machine).
"""

from __future__ import annotations

import functools
import os
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

import numpy  # noqa: F401  (its OpenBLAS, loaded before the controller lists the libraries)
import scipy.linalg  # noqa: F401  (scipy's own OpenBLAS, likewise)
from threadpoolctl import ThreadpoolController

from pipeline.errors import InputError

ENVIRONMENT_VARIABLE = "NATMUS_BLAS_THREADS"
"""The environment variable that sets the BLAS thread limit (unset: 1; ``default``: no limit)."""

F = TypeVar("F", bound=Callable)


@functools.cache
def _controller() -> ThreadpoolController:
    """The BLAS libraries of this process, listed once (2.5 ms); limiting them then costs 13 µs."""
    return ThreadpoolController()


def blas_thread_limit() -> int | None:
    """The limit ``NATMUS_BLAS_THREADS`` asks for: a thread count, or None for no limit."""
    value = os.environ.get(ENVIRONMENT_VARIABLE, "1").strip()
    if value.lower() == "default":
        return None
    if not value.isdigit() or int(value) < 1:
        raise InputError(f"is {value!r}", item=f"environment variable {ENVIRONMENT_VARIABLE}",
                         fix="give a positive number of threads, or 'default' for the libraries' own setting")
    return int(value)


_inside = threading.local()     # .depth: how many limited blocks this thread is in


@contextmanager
def limited_blas_threads() -> Iterator[None]:
    """Within the block, BLAS uses at most :func:`blas_thread_limit` threads (one unless told otherwise).

    Nested blocks cost nothing more (a counter): a function decorated with
    :func:`with_limited_blas_threads` may be called in a loop of another."""
    depth = getattr(_inside, "depth", 0)
    limit = None if depth else blas_thread_limit()
    _inside.depth = depth + 1
    try:
        if limit is None:
            yield
        else:
            with _controller().limit(limits=limit, user_api="blas"):
                yield
    finally:
        _inside.depth = depth


def with_limited_blas_threads(function: F) -> F:
    """``function`` run inside :func:`limited_blas_threads`."""
    @functools.wraps(function)
    def limited(*args, **kwargs):
        with limited_blas_threads():
            return function(*args, **kwargs)
    return limited  # type: ignore[return-value]
