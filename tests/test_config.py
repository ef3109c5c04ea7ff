"""Config loading for CLI commands, and the workflow config schema."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from carefulness.config import ConfigError, get, load

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "workflow" / "config.yaml"
SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"


@pytest.fixture(scope="module")
def shipped() -> dict:
    return yaml.safe_load(CONFIG.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def validator() -> jsonschema.protocols.Validator:
    schema = yaml.safe_load(SCHEMA.read_text(encoding="utf-8"))
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


# --------------------------------------------------------------------------- load


def test_load_yaml_file(tmp_path: Path) -> None:
    f = tmp_path / "c.yaml"
    f.write_text("ingest:\n  max_gap_s: 0.5\nstrict: true\n", encoding="utf-8")
    cfg = load(f)
    assert cfg == {"ingest": {"max_gap_s": 0.5}, "strict": True}
    assert get(cfg, "ingest.max_gap_s") == 0.5


def test_load_shipped_config(shipped: dict) -> None:
    assert load(CONFIG) == shipped


def test_load_default_is_workflow_config_under_cwd(monkeypatch: pytest.MonkeyPatch, shipped: dict) -> None:
    monkeypatch.chdir(REPO)
    assert load() == shipped


def test_load_default_missing_names_file(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=r"workflow/config\.yaml"):
        load()


def test_load_missing_file_names_it(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="nope.yaml"):
        load(tmp_path / "nope.yaml")


def test_load_non_mapping_yaml(tmp_path: Path) -> None:
    f = tmp_path / "list.yaml"
    f.write_text("- a\n- b\n")
    with pytest.raises(ConfigError, match="mapping"):
        load(f)


def test_settings_json_wins_over_file(tmp_path: Path) -> None:
    f = tmp_path / "c.yaml"
    f.write_text("strict: false\n")
    cfg = load(f, json.dumps({"strict": True, "split": {"train": {"participants": ["p01"]}}}))
    assert cfg == {"strict": True, "split": {"train": {"participants": ["p01"]}}}


def test_settings_without_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # no workflow/config.yaml here: --settings alone suffices
    assert load(None, '{"seed": 3}') == {"seed": 3}


def test_settings_bad_json_is_config_error() -> None:
    with pytest.raises(ConfigError, match="--settings is not valid JSON"):
        load(None, '{"seed": 3')


@pytest.mark.parametrize("text", ["[1, 2]", '"x"', "3"])
def test_settings_must_be_object(text: str) -> None:
    with pytest.raises(ConfigError, match="JSON object"):
        load(None, text)


def test_config_error_is_value_error() -> None:
    assert issubclass(ConfigError, ValueError)


def test_get_names_missing_key() -> None:
    cfg = {"ingest": {"max_gap_s": 0.25}, "tasks": {"handover": "wrist"}}
    with pytest.raises(ConfigError, match=r"'ingest\.min_samples'"):
        get(cfg, "ingest.min_samples")
    with pytest.raises(ConfigError, match=r"'kinematics\.rate_hz'"):
        get(cfg, "kinematics.rate_hz")
    # descending into a non-mapping names the full key too
    with pytest.raises(ConfigError, match=r"'tasks\.handover\.body'"):
        get(cfg, "tasks.handover.body")


def test_get_returns_falsy_values() -> None:
    cfg = {"strict": False, "a": {"b": 0, "c": None}}
    assert get(cfg, "strict") is False
    assert get(cfg, "a.b") == 0
    assert get(cfg, "a.c") is None


# --------------------------------------------------------------------------- schema


def test_shipped_config_validates(validator, shipped: dict) -> None:
    validator.validate(shipped)


def test_every_key_the_code_reads_is_in_the_shipped_config(shipped: dict) -> None:
    for key in (
        "tasks.handover.body", "tasks.pick-place.body", "tasks.pick-place.target",
        "ingest.max_gap_s", "ingest.min_samples", "ingest.max_file_mb",
        "kinematics.rate_hz", "split.train.participants", "split.train.objects",
        "models.n_components", "models.max_components", "models.objective",
        "classifier.eps", "classifier.dt", "classifier.llr_threshold",
        "classifier.llr_correlation_time_s", "classifier.baseline_C", "seed", "strict",
    ):
        get(shipped, key)


def _mutated(cfg: dict, dotted: str, value) -> dict:
    out = copy.deepcopy(cfg)
    node = out
    *parents, last = dotted.split(".")
    for p in parents:
        node = node[p]
    node[last] = value
    return out


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("strict", "yes"),
        ("seed", 1.5),
        ("seed", -1),
        ("ingest.max_gap_s", "0.25"),
        ("ingest.min_samples", 1),
        ("kinematics.rate_hz", 0),
        ("kinematics.main_fraction", 1.5),
        ("split.train.participants", "p01"),
        ("split.train.participants", []),
        ("split.train.objects", ["red-cup", "red-cup"]),
        ("models.n_components", "aic"),
        ("models.objective", "mle"),
        ("tasks.pick-place.target", [0.45, 0.0]),
        ("tasks.handover.target", "start"),
        ("tasks.handover.body", ""),
        ("classifier.eps", -4.0),
    ],
)
def test_wrong_type_or_value_fails(validator, shipped: dict, key: str, value) -> None:
    with pytest.raises(jsonschema.ValidationError):
        validator.validate(_mutated(shipped, key, value))


@pytest.mark.parametrize("where", ["", "ingest.", "kinematics.", "split.train.", "tasks.handover."])
def test_unknown_key_fails(validator, shipped: dict, where: str) -> None:
    bad = _mutated(shipped, where + "max_gap", 1.0)
    with pytest.raises(jsonschema.ValidationError, match="max_gap"):
        validator.validate(bad)


@pytest.mark.parametrize("section", ["logs", "tasks", "ingest", "kinematics", "split", "models", "classifier"])
def test_missing_section_fails(validator, shipped: dict, section: str) -> None:
    bad = copy.deepcopy(shipped)
    del bad[section]
    with pytest.raises(jsonschema.ValidationError, match=section):
        validator.validate(bad)


def test_bic_components_valid(validator, shipped: dict) -> None:
    validator.validate(_mutated(shipped, "models.n_components", "bic"))
    validator.validate(_mutated(shipped, "tasks.pick-place.target", "final"))
