"""The workflow configuration: loading it for CLI commands, and checking it at the workflow's start.

The workflow's ``workflow/config.yaml`` is the one place for split, gains, rates
and thresholds. The workflow checks it at start (``workflow/rules/common.smk``:
:func:`coerce_overrides`, :func:`schema_problems` against
``workflow/schemas/config.schema.yaml``, :func:`participants_problems`,
:func:`workflow_problems`), every problem one line naming the key, and
passes each job the sections it needs as JSON (``--settings``); a user
running a command by hand points it at a config file (``--config``, default
``workflow/config.yaml`` under the current folder). No defaults are repeated
in code: a missing key is an error that names it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from carefulness.errors import CarefulnessError, ConfigError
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
        raise ConfigError("no such config file; run from the repository root or pass --config FILE", path=path)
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


# --------------------------------------------------------------------------- checks at the workflow's start


def load_schema(path: str | Path) -> dict[str, Any]:
    """A JSON schema written as YAML (``workflow/schemas/*.schema.yaml``)."""
    import yaml

    with Path(path).open(encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def _validator(schema: dict[str, Any]) -> Any:
    import jsonschema

    cls = jsonschema.validators.validator_for(schema)
    return cls(schema)


def _dotted(path: Any) -> str:
    """A config key path as a user writes it: ``selection.objective[0]``."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _known(schema: dict[str, Any]) -> list[str]:
    return sorted((schema.get("properties") or {}).keys())


def _format_schema_error(error: Any) -> str:
    """One line for one jsonschema error, naming the config key."""
    import difflib

    key = _dotted(error.absolute_path)
    sub = error.schema if isinstance(error.schema, dict) else {}  # the (resolved) schema that failed
    kind = error.validator
    if kind == "required":
        missing = [p for p in error.validator_value if isinstance(error.instance, dict) and p not in error.instance]
        full = ", ".join(repr(_dotted([*error.absolute_path, m])) for m in missing)
        return f"config key {full} is missing (see workflow/config.yaml)"
    if kind == "additionalProperties":
        known = _known(sub)
        extra = sorted(k for k in error.instance if k not in known) if isinstance(error.instance, dict) else []
        parts = []
        for k in extra:
            close = difflib.get_close_matches(k, known, n=1)
            hint = f" (did you mean {_dotted([*error.absolute_path, close[0]])!r}?)" if close else ""
            parts.append(f"{_dotted([*error.absolute_path, k])!r}{hint}")
        where = f"of {key!r}" if key else "at the top level"
        return f"config key {', '.join(parts)} is unknown; the keys {where} are {', '.join(known)}"
    value = repr(error.instance)
    if len(value) > 60:
        value = value[:57] + "..."
    if kind == "type":
        want = error.validator_value
        want = " or ".join(want) if isinstance(want, list) else want
        hint = ""
        if isinstance(error.instance, str) and want in ("number", "integer", "boolean"):
            hint = " (a quoted value in YAML is text; on the command line write strict=True, not strict=true)" \
                if want == "boolean" else " (a quoted value in YAML is text)"
        return f"config key {key!r}: {value} is not of type {want}{hint}"
    if kind == "enum":
        return f"config key {key!r}: {value} is not one of {', '.join(map(str, error.validator_value))}"
    if kind in ("oneOf", "anyOf"):
        what = sub.get("description")
        return f"config key {key!r}: {value} is not valid" + (f": it must be {what}" if what else "")
    message = error.message
    if message.startswith(repr(error.instance)):
        message = message[len(repr(error.instance)):].strip()
    return f"config key {key!r}: {value} {message}"


def schema_problems(cfg: dict[str, Any], schema: dict[str, Any]) -> list[ConfigError]:
    """Every way ``cfg`` breaks ``schema``: one :class:`ConfigError` per problem, naming the key, in key order."""
    errors = sorted(_validator(schema).iter_errors(cfg), key=lambda e: (_dotted(e.absolute_path), e.validator))
    out: list[ConfigError] = []
    seen: set[str] = set()
    for e in errors:
        text = _format_schema_error(e)
        if text not in seen:
            seen.add(text)
            out.append(ConfigError(text))
    return out


def _leaves(tree: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Paths of the values of a nested mapping (lists are one value)."""
    if isinstance(tree, dict):
        return [p for k, v in tree.items() for p in _leaves(v, (*prefix, k))]
    return [prefix]


def _get_path(cfg: Any, path: tuple[Any, ...]) -> Any:
    for p in path:
        cfg = cfg[p]
    return cfg


def _set_path(cfg: Any, path: tuple[Any, ...], value: Any) -> None:
    _get_path(cfg, path[:-1])[path[-1]] = value


def _typed(value: Any) -> Any:
    """``value`` read as YAML if it is text (or a list of texts), else as it is; None where YAML cannot read it."""
    import yaml

    try:
        if isinstance(value, str):
            return yaml.safe_load(value)
        if isinstance(value, list) and all(isinstance(v, str) for v in value):
            return [yaml.safe_load(v) for v in value]
    except yaml.YAMLError:
        return None
    return None


def coerce_overrides(cfg: dict[str, Any], overrides: dict[str, Any], schema: dict[str, Any]) -> list[str]:
    """Give the values set on the command line the types the schema asks for; return the keys changed.

    Snakemake reads ``--config key=value`` with YAML's BaseLoader, which keeps
    every nested value as text: ``--config kinematics='{rate_hz: 60}'``
    arrives as ``{"rate_hz": "60"}`` and ``strict=true`` as ``"true"``. Each
    overridden value that breaks the schema is read again as YAML and kept
    where that removes the problem, so ``60`` becomes a number where a number
    is wanted while ``"01"`` stays a participant's name where text is wanted.
    """
    validator = _validator(schema)

    def problems_at(path: tuple[Any, ...]) -> list[Any]:
        out = []
        for e in validator.iter_errors(cfg):
            p = tuple(e.absolute_path)
            if p[: len(path)] == path or path[: len(p)] == p:
                out.append(e)
        return out

    changed = []
    for path in _leaves(overrides):
        try:
            original = _get_path(cfg, path)
        except (KeyError, IndexError, TypeError):
            continue
        typed = _typed(original)
        if typed is None or typed == original:
            continue
        before = problems_at(path)
        if not before:
            continue
        _set_path(cfg, path, typed)
        after = problems_at(path)
        # Keep the typed value unless the schema wants text there (a type error now) or it is worse.
        wants_text = any(e.validator == "type" and tuple(e.absolute_path)[: len(path)] == path for e in after)
        if wants_text or len(after) > len(before):
            _set_path(cfg, path, original)
        else:
            changed.append(_dotted(path))
    return changed


def participants_problems(tsv: str | Path, participants: list[dict[str, Any]],
                          schema: dict[str, Any]) -> list[CarefulnessError]:
    """Rows of ``participants.tsv`` that break ``workflow/schemas/participants.schema.yaml``, by file and line.

    ``participants`` are the rows :func:`carefulness.io.layout.read_participants`
    read (it already names the file and line of a wrong column count, task or
    synthetic value); the schema adds what a folder name may be.
    """
    from carefulness.errors import LogFormatError

    validator = _validator(schema)
    out: list[CarefulnessError] = []
    for r in participants:
        row = {"participant": r["participant"], "task": r["task"], "synthetic": "yes" if r["synthetic"] else "no",
               "notes": r.get("notes", "")}
        for e in sorted(validator.iter_errors(row), key=lambda e: _dotted(e.absolute_path)):
            column = _dotted(e.absolute_path) or "row"
            what = (e.schema or {}).get("description") if isinstance(e.schema, dict) else None
            hint = f" ({column}: {what})" if what else ""
            out.append(LogFormatError(tsv, f"column {column}: {e.message}{hint}", line=r.get("line")))
    return out


def workflow_problems(cfg: dict[str, Any], participants: list[dict[str, Any]], logs_root: str | Path,
                      results: str | Path) -> list[ConfigError]:
    """Mistakes that the schema cannot see: keys that contradict each other or the logs folder.

    ``cfg`` has passed the schema; ``participants`` are the rows of
    ``participants.tsv`` (:func:`carefulness.io.layout.read_participants`).
    Checks: results and logs are separate folders; every training
    participant is listed and has the handover task; every training object
    is a folder of a training participant; each label has a training file;
    the kinematics' hysteresis; the classifier's step is the kinematics'
    sample period; the plausibility window holds several baselines.
    """
    from carefulness.io.layout import discover_trials

    out: list[ConfigError] = []
    table = {name: c.label for name, c in conditions(cfg).items()}
    logs, res = Path(logs_root).resolve(), Path(results).resolve()
    if logs == res or logs in res.parents or res in logs.parents:
        out.append(ConfigError(
            f"config keys 'logs' ({logs_root}) and 'results' ({results}) overlap: the outputs would be written "
            "among the inputs (or the inputs read from the outputs); use two separate folders"))

    by_name = {r["participant"]: r for r in participants}
    train = cfg["split"]["train"]
    known = sorted(by_name)
    people = []
    for p in train["participants"]:
        if p not in by_name:
            out.append(ConfigError(
                f"config key 'split.train.participants': {p!r} is not a participant of "
                f"{Path(logs_root) / 'participants.tsv'} (its participants: {', '.join(known) or 'none'})"))
        elif by_name[p]["task"] != "handover":
            out.append(ConfigError(
                f"config key 'split.train.participants': {p!r} has the task {by_name[p]['task']!r}; only handover "
                "trials train the models (pick-and-place trials are their own set, never trained on)"))
        elif (Path(logs_root) / p).is_dir():  # a row without a folder is reported by check_layout
            people.append(p)
    files = [f for p in people for f in discover_trials(logs_root, p)]
    objects = sorted({f.parent.parent.name for f in files})
    unknown = [o for o in train["objects"] if people and o not in objects]
    for o in unknown:
        out.append(ConfigError(
            f"config key 'split.train.objects': {o!r} is not an object of the training participants "
            f"{', '.join(people)} (their objects: {', '.join(objects) or 'none'})"))
    if people and not unknown:
        chosen = [f for f in files if f.parent.parent.name in train["objects"]]
        for label in LABELS:
            folders = sorted(c for c, lab in table.items() if lab == label)
            if not any(f.parent.name in folders for f in chosen):
                out.append(ConfigError(
                    f"config key 'split.train': the training split (participants {', '.join(people)}; objects "
                    f"{', '.join(train['objects'])}) has no {label!r} trial: no log file in a "
                    f"{' or '.join(repr(c) for c in folders) or 'labelled'} folder; the models need both labels"))

    kin = cfg["kinematics"]
    if kin["offset_speed"] > kin["onset_speed"]:
        out.append(ConfigError(
            f"config keys 'kinematics.offset_speed' ({kin['offset_speed']:g} m/s) and 'kinematics.onset_speed' "
            f"({kin['onset_speed']:g} m/s): a movement ends below offset_speed after starting above onset_speed, "
            "so offset_speed must not be above onset_speed"))
    dt, rate = float(cfg["classifier"]["dt"]), float(kin["rate_hz"])
    if abs(dt * rate - 1.0) > 1e-6:
        out.append(ConfigError(
            f"config keys 'classifier.dt' ({dt:g} s) and 'kinematics.rate_hz' ({rate:g} Hz): the classifiers step "
            f"through the trials' samples, one every 1 / rate_hz = {1.0 / rate:.12g} s; set classifier.dt to that"))
    ing = cfg["ingest"]
    if ing["plausibility_window_s"] < 4 * ing["plausibility_baseline_s"]:
        out.append(ConfigError(
            f"config keys 'ingest.plausibility_window_s' ({ing['plausibility_window_s']:g} s) and "
            f"'ingest.plausibility_baseline_s' ({ing['plausibility_baseline_s']:g} s): a window must hold at least "
            "4 baselines, or a marker glitch fills half of it"))
    return out
