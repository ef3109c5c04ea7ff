"""The ``carefulness`` command line: the only door the workflow uses.

* :mod:`~carefulness.cli.tools`: what a user runs (``ingest``, ``inspect``, ``export``, ``synth``).
* :mod:`~carefulness.cli.robot`: ``robot demo``.
* :mod:`~carefulness.cli.stage`: ``stage <name>``, one command per workflow rule.
* :mod:`~carefulness.cli.bench`: ``bench <name>``, each writing JSON.

Every command imports its heavy libraries inside the command, so ``--help``
and small commands start fast. Every failure a user can cause (a bad file, a
missing input, a bad option, a full disk) ends in one line on stderr,
``error: <file>[:<line>]: <reason>``, and a non-zero exit: :func:`main` is the
one place that turns exceptions into that line.
"""

from __future__ import annotations

import errno
import sys
from collections.abc import Sequence

import typer

from carefulness.cli import bench, robot, stage, tools

__all__ = ["app", "main", "run"]

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Careful or not careful? Motion-capture logs to SEDS models, an online classifier and a simulated iiwa 14.",
)
app.registered_commands += tools.app.registered_commands
app.add_typer(robot.app, name="robot")
app.add_typer(stage.app, name="stage")
app.add_typer(bench.app, name="bench")

#: click's base class of usage errors (typer vendors click; BadParameter is its public face).
_ClickException: type[Exception] = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")


#: The workflow's jobs write their output to a log file (``> log 2>&1``). Their rules also hand each job
#: the terminal's stderr as this file descriptor (``workflow/rules/common.smk``): when the error line
#: cannot be written to the log (the log sits on a full disk), it goes there instead.
ERROR_FD_ENV = "CAREFULNESS_ERROR_FD"
_FULL_DISK = (errno.ENOSPC, errno.EDQUOT)
_STREAMS = ((1, "stdout"), (2, "stderr"))


def _stream_target(fd: int) -> str | None:
    """The regular file an output stream (fd 1 or 2) writes to, if it is one (a job's log)."""
    import os
    import stat

    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        return os.readlink(f"/proc/self/fd/{fd}")
    except OSError:
        return None


def _full_stream(exc: OSError) -> str | None:
    """The log (stdout's or stderr's file) whose full disk raised ``exc``, when a write to it did."""
    import os

    from carefulness.io.atomic import FULL_DISK_BYTES

    if exc.filename is not None or exc.errno not in _FULL_DISK:
        return None
    for fd, _name in _STREAMS:
        target = _stream_target(fd)
        if target is None:
            continue
        try:
            st = os.fstatvfs(fd)
        except OSError:
            continue
        if st.f_bavail * st.f_frsize < FULL_DISK_BYTES or st.f_bfree * st.f_frsize < FULL_DISK_BYTES:
            return target
    return None


def _os_error(exc: OSError) -> str:
    """``<file>: <reason>`` of an OSError (ENOSPC included), or its reason alone."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    filename = exc.filename if exc.filename is not None else _full_stream(exc)
    if exc.errno in _FULL_DISK:
        reason = "no space left on device (free some space, or point results: at a larger disk)"
    if filename is not None:
        where = f"{filename} -> {exc.filename2}" if exc.filename2 is not None else str(filename)
        return f"{where}: {reason}"
    return reason


def _flush_streams() -> None:
    """Flush stdout and stderr, so that a log on a full disk fails here, inside the one error path."""
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()


def _silence_broken_streams() -> None:
    """Point stdout and stderr at /dev/null when they cannot be written (a full disk): Python's exit
    would otherwise try to flush them again and print 'Exception ignored' where nobody reads it."""
    import os

    for fd, name in _STREAMS:
        stream = getattr(sys, name)
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, fd)
            os.close(devnull)


def _error(message: str) -> None:
    """Print ``error: <message>`` on stderr; if stderr cannot take it, on the workflow's error descriptor."""
    import os

    line = f"error: {message}\n"
    try:
        sys.stderr.write(line)
        sys.stderr.flush()
        return
    except (OSError, ValueError):
        pass
    fd = os.environ.get(ERROR_FD_ENV, "")
    if fd.isdigit():
        try:
            os.write(int(fd), line.encode("utf-8", "replace"))
        except OSError:
            pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    from carefulness.errors import CarefulnessError

    command = typer.main.get_command(app)
    message: str | None = None
    code = 0
    try:
        rv = command.main(args=list(argv) if argv is not None else None, prog_name="carefulness",
                          standalone_mode=False)
        code = rv if isinstance(rv, int) else 0
        _flush_streams()
    except CarefulnessError as exc:
        message, code = str(exc), 1
    except _ClickException as exc:
        message = exc.format_message()  # type: ignore[attr-defined]
        if not message:  # "carefulness" or a group alone: the help was shown
            return 0
        ctx = getattr(exc, "ctx", None)
        if ctx is not None:
            message = f"{ctx.command_path}: {message}"
        code = int(getattr(exc, "exit_code", 2))
    except OSError as exc:
        message, code = _os_error(exc), 1
    except (KeyboardInterrupt, typer.Abort):
        message, code = "interrupted", 130
    if message is not None:
        _error(message)
        _silence_broken_streams()
    return code


def run() -> None:  # pragma: no cover - the console-script entry point
    """The ``carefulness`` console script."""
    sys.exit(main())
