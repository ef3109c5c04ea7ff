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


def _error(message: str) -> None:
    typer.echo(f"error: {message}", err=True)


def _os_error(exc: OSError) -> str:
    """``<file>: <reason>`` of an OSError (ENOSPC included), or its reason alone."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    if exc.errno == errno.ENOSPC:
        reason = "no space left on device (free some space, or point results: at a larger disk)"
    if exc.filename is not None:
        where = f"{exc.filename} -> {exc.filename2}" if exc.filename2 is not None else str(exc.filename)
        return f"{where}: {reason}"
    return reason


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    from carefulness.errors import CarefulnessError

    command = typer.main.get_command(app)
    try:
        rv = command.main(args=list(argv) if argv is not None else None, prog_name="carefulness",
                          standalone_mode=False)
    except CarefulnessError as exc:
        _error(str(exc))
        return 1
    except _ClickException as exc:
        message = exc.format_message()  # type: ignore[attr-defined]
        if not message:  # "carefulness" or a group alone: the help was shown
            return 0
        ctx = getattr(exc, "ctx", None)
        _error(f"{ctx.command_path}: {message}" if ctx is not None else message)
        return int(getattr(exc, "exit_code", 2))
    except OSError as exc:
        _error(_os_error(exc))
        return 1
    except (KeyboardInterrupt, typer.Abort):
        _error("interrupted")
        return 130
    return rv if isinstance(rv, int) else 0


def run() -> None:  # pragma: no cover - the console-script entry point
    """The ``carefulness`` console script."""
    sys.exit(main())
