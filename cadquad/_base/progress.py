"""Progress of long meshing work, reported to whoever asked for it.

The meshers call :func:`report` at their stages (each CAD face, each smoothing sweep,
each step of the general mesher); it does nothing unless a caller installed a
reporter with :func:`reporting` (``cadquad.mesh(..., progress=True)``, and the
command line when stderr is a terminal). Reporters are per thread and per task
(a :class:`contextvars.ContextVar`), so concurrent meshes do not mix their reports.
"""

from __future__ import annotations

import contextlib
import contextvars
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any, TextIO

__all__ = ["report", "reporting", "StderrReporter"]

Reporter = Callable[[str, int, int], None]

_current: contextvars.ContextVar[Reporter | None] = contextvars.ContextVar("cadquad_progress", default=None)


def report(stage: str, done: int, total: int) -> None:
    """Tell the installed reporter (if any) that ``done`` of ``total`` steps of ``stage``
    are done."""
    reporter = _current.get()
    if reporter is not None:
        reporter(stage, done, total)


@contextlib.contextmanager
def reporting(progress: Any) -> Iterator[None]:
    """Install a reporter for the block: ``True`` (a line on stderr), a callable
    ``f(stage, done, total)``, or ``None`` / ``False`` (nothing)."""
    if progress is None or progress is False:
        yield
        return
    reporter: Reporter = StderrReporter() if progress is True else progress
    token = _current.set(reporter)
    try:
        yield
    finally:
        _current.reset(token)
        if isinstance(reporter, StderrReporter):
            reporter.close()


class StderrReporter:
    """One status line on stderr, redrawn in place on a terminal (at most ten times a
    second), or a plain line at most every two seconds when stderr is a file or pipe.
    Nothing is shown for work that ends within the first second."""

    def __init__(self, stream: TextIO | None = None, delay: float = 1.0) -> None:
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()
        self.delay = delay
        self.last = 0.0
        self.shown = False

    def __call__(self, stage: str, done: int, total: int) -> None:
        now = time.perf_counter()
        if now - self.start < self.delay or now - self.last < (0.1 if self.tty else 2.0):
            return
        self.last = now
        share = f" {done}/{total}" if total > 1 else ""
        line = f"cadquad: {stage}{share} ({now - self.start:.0f} s)"
        if self.tty:
            self.stream.write("\r\033[K" + line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown and self.tty:
            self.stream.write("\r\033[K")
            self.stream.flush()
