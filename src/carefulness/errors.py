"""Every error the package raises on purpose: :class:`CarefulnessError` and its subclasses.

``str(err)`` is always one line a user can act on: ``<file>[:<line>]: <reason>``
when a file is at fault, else ``<reason>``. The command line prints exactly
that line after ``error:`` and exits non-zero; nothing else is shown.

The classes say *what kind* of thing is wrong, so callers catch what they can
handle (a reader error rejects one trial; a config error stops a run):

* :class:`LogFormatError`: a log file cannot be made into a trial (readers).
* :class:`McapFormatError`: an MCAP trial log is not one this package wrote.
* :class:`ConfigError`: the configuration is missing, malformed or lacks a key.
* :class:`TableError`: a results table (Parquet, CSV, TSV) is missing or has
  the wrong columns.
* :class:`ModelFileError`: a model file is not a readable SEDS model.
* :class:`KinematicsError`: a trial's motion cannot be segmented.
* :class:`StrictModeError`: a file was rejected while ``strict: true``.
* :class:`StageError`: a workflow stage cannot run on what it was given (no
  input trials, a missing folder, outputs that would be empty).
* :class:`RobotModelError`: the robot facts, scene or a robot argument are
  invalid.

This module imports nothing from the package (every other module may import it).
"""

from __future__ import annotations

from pathlib import Path

__all__ = [
    "CarefulnessError",
    "ConfigError",
    "KinematicsError",
    "LogFormatError",
    "McapFormatError",
    "ModelFileError",
    "RobotModelError",
    "StageError",
    "StrictModeError",
    "TableError",
]


class CarefulnessError(Exception):
    """Base class: a problem with the inputs or settings, explained in one line.

    Args:
        reason: what is wrong, in words a user can act on.
        path: the file at fault, if any.
        line: the 1-based line of ``path`` where the problem is, if known.
    """

    def __init__(self, reason: str, *, path: str | Path | None = None, line: int | None = None) -> None:
        self.reason = str(reason)
        self.path = None if path is None else str(path)
        self.line = line
        super().__init__(self._message())

    def _message(self) -> str:
        if self.path is None:
            return self.reason
        where = self.path if self.line is None else f"{self.path}:{self.line}"
        return f"{where}: {self.reason}"


class LogFormatError(CarefulnessError, ValueError):
    """A log file cannot be made into a trial: ``<file>[:<line>]: <reason>``."""

    def __init__(self, path: str | Path, reason: str, line: int | None = None) -> None:
        super().__init__(reason, path=path, line=line)


class McapFormatError(LogFormatError):
    """An ``.mcap`` file is not a readable carefulness trial log (``<file>: <reason>``)."""


class ConfigError(CarefulnessError, ValueError):
    """The configuration is missing, malformed or lacks a key a command needs."""


class TableError(CarefulnessError, ValueError):
    """A results table is missing, unreadable or lacks the columns a stage needs."""


class ModelFileError(CarefulnessError, ValueError):
    """A model file is missing or is not a carefulness SEDS model file."""


class KinematicsError(CarefulnessError, ValueError):
    """A trial cannot be made into a reach segment.

    ``str(err)`` is ``<trial key>: <reason>``; ``time_s`` is the time on the
    recording's clock [s] where the problem is, when there is one.
    """

    def __init__(self, key: str, reason: str, time_s: float | None = None) -> None:
        self.key = key
        self.time_s = time_s
        super().__init__(f"{key or '<trial>'}: {reason}")
        # The trial key is not a file: keep ``reason`` as the bare reason.
        self.reason = reason


class StrictModeError(CarefulnessError):
    """A file was rejected while ``strict: true``; fix or remove the file, or set ``strict: false``."""


class StageError(CarefulnessError):
    """A workflow stage cannot run on its inputs (no trials, a missing folder, an empty result)."""


class RobotModelError(CarefulnessError, ValueError):
    """The robot facts, the scene or a robot argument are invalid; the message says which and why."""
