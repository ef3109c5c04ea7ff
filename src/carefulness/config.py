"""Loading the workflow configuration for CLI commands.

The workflow's ``workflow/config.yaml`` is the one place for split, gains, rates
and thresholds. Snakemake validates it against ``workflow/schemas/`` at start
and passes each job the sections it needs as JSON (``--settings``); a user
running a command by hand points it at a config file (``--config``, default
``workflow/config.yaml`` under the current folder). No defaults are repeated
in code: a missing key is an error that names it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from carefulness.errors import ConfigError

DEFAULT_CONFIG = Path("workflow/config.yaml")


def load(config: str | Path | None = None, settings: str | None = None) -> dict[str, Any]:
    """Return the configuration: ``settings`` (a JSON object) if given, else the YAML file.

    Args:
        config: path of a YAML (or JSON) config file; default ``workflow/config.yaml``.
        settings: a JSON object string, as the workflow passes it; wins over ``config``.
    """
    if settings:
        try:
            out = json.loads(settings)
        except json.JSONDecodeError as exc:
            raise ConfigError(f"--settings is not valid JSON: {exc}") from None
        if not isinstance(out, dict):
            raise ConfigError("--settings must be a JSON object")
        return out
    path = Path(config) if config is not None else DEFAULT_CONFIG
    if not path.is_file():
        raise ConfigError(
            f"config file {path} not found; run from the repository root or pass --config FILE"
        )
    import yaml

    with path.open(encoding="utf-8") as fh:
        out = yaml.safe_load(fh)
    if not isinstance(out, dict):
        raise ConfigError(f"{path}: the config must be a mapping of keys")
    return out


def get(cfg: dict[str, Any], dotted: str) -> Any:
    """``get(cfg, "ingest.max_gap_s")``: a nested key, or a ConfigError naming it."""
    node: Any = cfg
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            raise ConfigError(f"config key {dotted!r} is missing (see workflow/config.yaml)")
        node = node[part]
    return node
