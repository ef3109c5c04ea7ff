"""Errors raised by the log readers."""

from __future__ import annotations

from pathlib import Path


class LogFormatError(ValueError):
    """A log file cannot be made into a trial.

    ``str(err)`` is ``<file>[:<line>]: <reason>``: the file, the 1-based line
    where the problem is (when there is one) and what is wrong, in words a
    user can act on.
    """

    def __init__(self, path: str | Path, reason: str, line: int | None = None) -> None:
        self.path = str(path)
        self.line = line
        self.reason = reason
        where = self.path if line is None else f"{self.path}:{line}"
        super().__init__(f"{where}: {reason}")
