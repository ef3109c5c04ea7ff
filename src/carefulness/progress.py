"""Progress of long commands: a bar on a terminal, plain log lines otherwise.

Workflow jobs write to log files, where a redrawn bar would be noise: there
each step is one line, ``<label> <i>/<n>: <detail> (<elapsed> s)``. On a
terminal the same steps drive a ``rich`` progress bar on stderr. The numeric
core never imports this module; stages and benchmarks do.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from contextlib import AbstractContextManager
from types import TracebackType
from typing import TextIO, TypeVar

__all__ = ["Progress", "progress", "track", "warn"]

T = TypeVar("T")


class Progress(AbstractContextManager["Progress"]):
    """Counts ``total`` steps of ``label``; call :meth:`advance` after each.

    Args:
        label: what is being done (``robot p01``, ``fit BIC``).
        total: number of steps (0 is allowed: nothing is shown).
        stream: where to report (default ``sys.stderr``).
        bar: force the terminal bar on or off (default: when ``stream`` is a terminal).
    """

    def __init__(self, label: str, total: int, *, stream: TextIO | None = None, bar: bool | None = None) -> None:
        self.label = label
        self.total = int(total)
        self.stream = stream if stream is not None else sys.stderr
        self.bar = bool(getattr(self.stream, "isatty", lambda: False)()) if bar is None else bar
        self.done = 0
        self._t0 = time.perf_counter()
        self._rich = None
        self._task = None

    def __enter__(self) -> Progress:
        if self.bar and self.total > 0:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress as RichProgress, TextColumn, TimeElapsedColumn

            self._rich = RichProgress(
                TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                TextColumn("{task.fields[detail]}"), console=Console(file=self.stream), transient=False,
            )
            self._rich.start()
            self._task = self._rich.add_task(self.label, total=self.total, detail="")
        return self

    def advance(self, detail: str = "") -> None:
        """One step done; ``detail`` says what it was (a trial key, a figure)."""
        self.done += 1
        if self._rich is not None:
            self._rich.update(self._task, advance=1, detail=detail)
            return
        elapsed = time.perf_counter() - self._t0
        tail = f": {detail}" if detail else ""
        print(f"{self.label} {self.done}/{self.total}{tail} ({elapsed:.1f} s)", file=self.stream, flush=True)

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if self._rich is not None:
            self._rich.stop()


def progress(label: str, total: int, *, stream: TextIO | None = None) -> Progress:
    """A :class:`Progress` for ``total`` steps of ``label`` (use it as a context manager)."""
    return Progress(label, total, stream=stream)


def track(items: Iterable[T], label: str, total: int | None = None, *, stream: TextIO | None = None) -> Iterator[T]:
    """Iterate over ``items``, reporting one step per item."""
    seq = list(items) if total is None else items
    n = len(seq) if total is None else total  # type: ignore[arg-type]
    with Progress(label, n, stream=stream) as p:
        for item in seq:
            yield item
            p.advance()


def warn(message: str, *, stream: TextIO | None = None) -> None:
    """One ``warning: <message>`` line on ``stream`` (default ``sys.stderr``: a job's log)."""
    print(f"warning: {message}", file=stream if stream is not None else sys.stderr, flush=True)
