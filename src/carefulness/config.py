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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from carefulness.errors import ConfigError
from carefulness.trial import LABELS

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


@dataclass(frozen=True)
class Condition:
    """One condition folder name of the logs/ layout: its classifier label (None: unlabelled) and cup fill."""

    name: str
    label: str | None
    fill: float


def conditions(cfg: dict[str, Any]) -> dict[str, Condition]:
    """The config's ``conditions`` table: folder name -> :class:`Condition`.

    A condition with ``label: null`` (the paper's ``half``) is known but
    unlabelled: its trials are read and replayed, kept out of training and
    scoring, and listed as unlabelled.

    Raises:
        ConfigError: the table is missing or a row is malformed.
    """
    table = get(cfg, "conditions")
    if not isinstance(table, dict) or not table:
        raise ConfigError("config key 'conditions' must map condition folder names to {label, fill}")
    out = {}
    for name, row in table.items():
        if not isinstance(row, dict) or "label" not in row or "fill" not in row:
            raise ConfigError(f"config key 'conditions.{name}' needs a label (careful, not_careful or null) and a fill")
        label = row["label"]
        if label not in (*LABELS, None):
            raise ConfigError(f"config key 'conditions.{name}.label' is {label!r}; use careful, not_careful or null")
        fill = float(row["fill"])
        if not 0.0 <= fill <= 1.0:
            raise ConfigError(f"config key 'conditions.{name}.fill' is {fill}; a fill is a fraction from 0 to 1")
        out[str(name)] = Condition(str(name), label, fill)
    return out


def condition(cfg: dict[str, Any], name: str) -> Condition:
    """The :class:`Condition` of a folder name, or a ConfigError naming the known ones."""
    table = conditions(cfg)
    if name not in table:
        raise ConfigError(f"unknown condition {name!r}; the known condition folders are {', '.join(sorted(table))} "
                          "(the conditions table of workflow/config.yaml)")
    return table[name]
