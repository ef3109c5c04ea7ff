"""Config loading for CLI commands, and the workflow config schema."""

from __future__ import annotations

import copy
import json
import re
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
        "tasks.handover.body", "tasks.pick-place.body", "tasks.pick-place.target", "tasks.handover.online_target",
        "ingest.max_gap_s", "ingest.min_samples", "ingest.max_file_mb", "ingest.legacy_frame_column",
        "kinematics.rate_hz", "kinematics.causal_window_s", "kinematics.causal_order",
        "split.train.participants", "split.train.objects", "models.subsample",
        "classifier.dt", "classifier.llr_correlation_time_s", "seed", "strict",
        *(f"selection.{k}" for k in ("objective", "n_components", "eps", "paper_commit", "llr_commit", "baseline_C",
                                     "baseline_commit", "transfer_C", "transfer_calibration", "transfer_commit")),
        "evaluation.lopo", "evaluation.lopo_train_tasks", "evaluation.early_s", "evaluation.bootstrap",
        "robot.classifier",
    ):
        get(shipped, key)


#: ``get(cfg, "a.b")`` with a literal key, anywhere in the package.
_LITERAL_GET = re.compile(r"""\bget\(\s*cfg\s*,\s*"([A-Za-z0-9_.-]+)"\s*\)""")


def test_every_literal_key_in_the_source_is_in_the_shipped_config(shipped: dict) -> None:
    """A key the code reads and the config no longer has fails at run time with 'config key ... is missing'."""
    missing = []
    for path in sorted((REPO / "src" / "carefulness").rglob("*.py")):
        for m in _LITERAL_GET.finditer(path.read_text(encoding="utf-8")):
            try:
                get(shipped, m.group(1))
            except ConfigError:
                line = path.read_text(encoding="utf-8")[: m.start()].count("\n") + 1
                missing.append(f"{path.relative_to(REPO)}:{line}: {m.group(1)}")
    assert not missing, "keys read by the code but absent from workflow/config.yaml:\n" + "\n".join(missing)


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
        ("models.subsample", 0),
        ("selection.n_components", ["aic"]),
        ("selection.n_components", 4),
        ("selection.n_components", []),
        ("selection.objective", ["mle"]),
        ("selection.eps", [-4.0]),
        ("selection.eps", [4.0, 4.0]),
        ("selection.paper_commit", [0.4]),
        ("selection.llr_commit", [1.5]),
        ("selection.transfer_calibration", ["global"]),
        ("evaluation.lopo", "yes"),
        ("evaluation.lopo_train_tasks", []),
        ("evaluation.bootstrap", 10),
        ("evaluation.early_s", 0),
        ("tasks.pick-place.target", [0.45, 0.0]),
        ("tasks.handover.target", "start"),
        ("tasks.handover.body", ""),
        ("classifier.dt", -0.01),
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


@pytest.mark.parametrize(
    "section", ["logs", "tasks", "ingest", "kinematics", "split", "models", "classifier", "selection", "evaluation"]
)
def test_missing_section_fails(validator, shipped: dict, section: str) -> None:
    bad = copy.deepcopy(shipped)
    del bad[section]
    with pytest.raises(jsonschema.ValidationError, match=section):
        validator.validate(bad)


def test_other_valid_values(validator, shipped: dict) -> None:
    validator.validate(_mutated(shipped, "selection.n_components", [3]))  # a grid of one value: set, not chosen
    validator.validate(_mutated(shipped, "selection.objective", ["likelihood", "mse"]))
    validator.validate(_mutated(shipped, "selection.paper_commit", [0.5, 1.0]))  # both ends of a commitment
    validator.validate(_mutated(shipped, "evaluation.lopo", False))
    validator.validate(_mutated(shipped, "tasks.pick-place.target", "final"))


@pytest.mark.parametrize("key", ["classifier.eps", "classifier.llr_threshold", "models.n_components"])
def test_keys_moved_to_the_selection_grids_are_refused(validator, shipped: dict, key: str) -> None:
    """The values the selection chooses are no longer set by hand: the old keys are unknown keys now."""
    with pytest.raises(jsonschema.ValidationError, match=key.split(".")[1]):
        validator.validate(_mutated(shipped, key, 4.0))
