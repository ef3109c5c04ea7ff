"""What every command shares: the config options, loading the config, JSON output.

Errors are not handled here: a command raises (a
:class:`carefulness.errors.CarefulnessError`, an ``OSError``, a usage error)
and :func:`carefulness.cli.main` turns it into the one line
``error: <file>[:<line>]: <reason>`` and a non-zero exit.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

__all__ = ["ConfigOpt", "JsonOpt", "SettingsOpt", "echo", "load_config", "simulation_only", "write_json"]

ConfigOpt = Annotated[
    Optional[Path],
    typer.Option("--config", help="The workflow's config file (default: workflow/config.yaml in the current folder)."),
]
SettingsOpt = Annotated[
    Optional[str],
    typer.Option("--settings", help="The config sections a job needs, as one JSON object (the workflow passes this)."),
]
JsonOpt = Annotated[Path, typer.Option("--json", help="Where to write the benchmark's results (JSON).")]


def simulation_only() -> None:
    """Say, before MuJoCo is imported, that this command simulates but never renders.

    MuJoCo then skips loading an OpenGL backend at import (about 70 ms of a
    robot job's start-up here). A ``MUJOCO_GL`` the user set is left alone.
    """
    os.environ.setdefault("MUJOCO_GL", "disable")


def load_config(config: Optional[Path], settings: Optional[str]) -> dict[str, Any]:
    """The config from ``--settings`` (JSON) if given, else from the YAML file ``--config``."""
    from carefulness.config import load

    return load(config, settings)


def write_json(path: Path, payload: dict[str, Any]) -> None:
    """Write ``payload`` as indented, key-sorted JSON, atomically."""
    from carefulness.io import atomic

    atomic.write_text(path, json.dumps(payload, indent=2, sort_keys=True) + "\n")


def echo(message: str) -> None:
    """One line of normal output (stdout)."""
    typer.echo(message)
