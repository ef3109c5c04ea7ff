"""Config loading for CLI commands, and the workflow config schema."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import jsonschema
import pytest
import yaml

from carefulness.config import (
    ConfigError,
    coerce_overrides,
    get,
    load,
    load_schema,
    participants_problems,
    schema_problems,
    workflow_problems,
)
from carefulness.io.layout import read_participants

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
        "ingest.max_abs_position_m", "ingest.max_speed_m_s", "ingest.max_accel_m_s2", "ingest.plausibility_baseline_s",
        "ingest.plausibility_window_s",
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


@pytest.mark.parametrize("key", ["ingest.max_abs_position_m", "ingest.max_speed_m_s", "ingest.max_accel_m_s2",
                                 "ingest.plausibility_baseline_s", "ingest.plausibility_window_s"])
def test_plausibility_limits_are_positive_numbers(validator, shipped: dict, key: str) -> None:
    for bad in (0, -1.0, "10"):
        with pytest.raises(jsonschema.ValidationError):
            validator.validate(_mutated(shipped, key, bad))


# --------------------------------------------------------------------------- messages at the workflow's start


@pytest.fixture(scope="module")
def schema() -> dict:
    return load_schema(SCHEMA)


def _messages(problems) -> list[str]:
    return [str(p) for p in problems]


def test_schema_problems_of_the_shipped_config_are_none(shipped: dict, schema: dict) -> None:
    assert schema_problems(shipped, schema) == []


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("split.train.participants", [], "config key 'split.train.participants': [] should be non-empty"),
        ("split.train.objects", ["red-cup", "red-cup"],
         "config key 'split.train.objects': ['red-cup', 'red-cup'] has non-unique elements"),
        ("strict", "yes", "config key 'strict': 'yes' is not of type boolean (a quoted value in YAML is text; on the "
                          "command line write strict=True, not strict=true)"),
        ("seed", 1.5, "config key 'seed': 1.5 is not of type integer"),
        ("ingest.max_gap_s", "0.25", "config key 'ingest.max_gap_s': '0.25' is not of type number (a quoted value "
                                     "in YAML is text)"),
        ("tasks.handover.online_target", "final", "config key 'tasks.handover.online_target': 'final' is not valid: "
         "it must be \"participant\" (the mean end point of the participant's other trials) or a fixed [x, y, z] in metres"),
        ("kinematics.main_fraction", 1.5, "config key 'kinematics.main_fraction': 1.5 is greater than the maximum of 1"),
        ("ingest.max_speed_m_s", 0, "config key 'ingest.max_speed_m_s': 0 is less than or equal to the minimum of 0"),
        ("tasks.pick-place.target", [0.45, 0.0],
         "config key 'tasks.pick-place.target': [0.45, 0.0] is not valid: it must be \"final\" (the trial's own final "
         "point) or a fixed [x, y, z] in metres"),
        ("robot.classifier", "svm", "config key 'robot.classifier': 'svm' is not one of paper, llr, baseline, "
                                    "transfer, majority, elapsed_threshold, peak_speed_threshold"),
    ],
)
def test_each_schema_problem_is_one_line_naming_the_key(shipped: dict, schema: dict, key: str, value,
                                                        message: str) -> None:
    assert _messages(schema_problems(_mutated(shipped, key, value), schema)) == [message]


def test_unknown_and_missing_keys_are_named_with_a_suggestion(shipped: dict, schema: dict) -> None:
    bad = _mutated(shipped, "ingest.max_gap", 1.0)
    del bad["ingest"]["max_gap_s"]
    del bad["models"]
    bad["classifer"] = {}
    assert _messages(schema_problems(bad, schema)) == [
        "config key 'classifer' (did you mean 'classifier'?) is unknown; the keys at the top level are classifier, "
        "conditions, evaluation, ingest, kinematics, logs, models, objects, results, robot, seed, selection, split, strict, "
        "tasks",
        "config key 'models' is missing (see workflow/config.yaml)",
        "config key 'ingest.max_gap' (did you mean 'ingest.max_gap_s'?) is unknown; the keys of 'ingest' are "
        + ", ".join(sorted(shipped["ingest"])),
        "config key 'ingest.max_gap_s' is missing (see workflow/config.yaml)",
    ]


def _overridden(shipped: dict, overrides: dict) -> dict:
    """The config as snakemake makes it: overrides merged in, nested values left as text (YAML BaseLoader)."""
    import yaml as _yaml
    from snakemake.utils import update_config

    cfg = copy.deepcopy(shipped)
    update_config(cfg, _yaml.load(_yaml.safe_dump(overrides), Loader=_yaml.BaseLoader))
    return cfg


def test_command_line_overrides_get_the_schema_types(shipped: dict, schema: dict) -> None:
    overrides = {"kinematics": {"rate_hz": 60, "savgol_order": 2}, "strict": "true",
                 "tasks": {"pick-place": {"target": [0.4, 0.0, 0.7]}},
                 "split": {"train": {"participants": ["01", "p02"], "objects": ["1"]}},
                 "selection": {"transfer_calibration": ["none"]}}
    cfg = _overridden(shipped, overrides)
    assert cfg["kinematics"]["rate_hz"] == "60" and cfg["split"]["train"]["participants"] == ["01", "p02"]
    changed = coerce_overrides(cfg, _overridden({}, overrides), schema)
    assert sorted(changed) == ["kinematics.rate_hz", "kinematics.savgol_order", "strict", "tasks.pick-place.target"]
    assert cfg["kinematics"]["rate_hz"] == 60 and cfg["kinematics"]["savgol_order"] == 2 and cfg["strict"] is True
    assert cfg["tasks"]["pick-place"]["target"] == [0.4, 0.0, 0.7]
    # where the schema wants text, text stays text, even when it reads as a number
    assert cfg["split"]["train"] == {"participants": ["01", "p02"], "objects": ["1"]}
    assert cfg["selection"]["transfer_calibration"] == ["none"]
    assert schema_problems(cfg, schema) == []


def test_an_override_that_is_wrong_whatever_its_type_stays_and_is_reported(shipped: dict, schema: dict) -> None:
    overrides = {"kinematics": {"rate_hz": "fast"}, "evaluation": {"early_s": -1}}
    cfg = _overridden(shipped, overrides)
    assert coerce_overrides(cfg, _overridden({}, overrides), schema) == ["evaluation.early_s"]
    assert _messages(schema_problems(cfg, schema)) == [
        "config key 'evaluation.early_s': -1 is less than or equal to the minimum of 0",
        "config key 'kinematics.rate_hz': 'fast' is not of type number (a quoted value in YAML is text)",
    ]


def test_participants_schema_names_the_file_and_line(tmp_path: Path) -> None:
    tsv = tmp_path / "participants.tsv"
    tsv.write_text("participant\ttask\tsynthetic\tnotes\n# a comment\n\np01\thandover\tno\t\np 02\thandover\tno\t\n")
    rows = read_participants(tsv)
    assert _messages(participants_problems(tsv, rows, load_schema(REPO / "workflow" / "schemas" /
                                                                   "participants.schema.yaml"))) == [
        f"{tsv}:5: column participant: 'p 02' does not match '^[A-Za-z0-9][A-Za-z0-9_.-]*$' "
        "(participant: the folder name under logs/)"]


def _logs(tmp_path: Path, layout: dict[str, tuple[str, list[str]]]) -> tuple[Path, list[dict]]:
    """A logs folder: participant -> (task, [object/condition/trial.csv, ...]) with empty files."""
    logs = tmp_path / "logs"
    rows = ["participant\ttask\tsynthetic\tnotes"]
    for p, (task, files) in layout.items():
        rows.append(f"{p}\t{task}\tno\t")
        for f in files:
            (logs / p / f).parent.mkdir(parents=True, exist_ok=True)
            (logs / p / f).write_text("0,0,0,0\n")
    (logs / "participants.tsv").write_text("\n".join(rows) + "\n")
    return logs, read_participants(logs / "participants.tsv")


def test_workflow_problems_of_a_sound_config_are_none(tmp_path: Path, shipped: dict) -> None:
    logs, rows = _logs(tmp_path, {"p01": ("handover", ["red-cup/empty/1.csv", "red-cup/full/1.csv"]),
                                  "p02": ("handover", ["red-cup/empty/1.csv", "red-cup/full/1.csv"]),
                                  "p03": ("handover", ["red-cup/empty/1.csv", "red-cup/full/1.csv"])})
    assert workflow_problems(shipped, rows, logs, tmp_path / "results") == []


def test_workflow_problems_name_the_split_keys(tmp_path: Path, shipped: dict) -> None:
    logs, rows = _logs(tmp_path, {"p01": ("handover", ["red-cup/empty/1.csv", "mug/full/1.csv"]),
                                  "p07": ("pick-place", ["red-cup/empty/1.csv", "red-cup/full/1.csv"])})
    tsv = logs / "participants.tsv"
    cfg = _mutated(shipped, "split.train", {"participants": ["p01", "p07", "p99"], "objects": ["red-cup"]})
    assert _messages(workflow_problems(cfg, rows, logs, tmp_path / "results")) == [
        "config key 'split.train.participants': 'p07' has the task 'pick-place'; only handover trials train the "
        "models (pick-and-place trials are their own set, never trained on)",
        f"config key 'split.train.participants': 'p99' is not a participant of {tsv} (its participants: p01, p07)",
        "config key 'split.train': the training split (participants p01; objects red-cup) has no 'careful' trial: "
        "no log file in a 'full' folder; the models need both labels",
    ]
    cfg = _mutated(shipped, "split.train", {"participants": ["p01"], "objects": ["red-cup", "cup"]})
    assert _messages(workflow_problems(cfg, rows, logs, tmp_path / "results")) == [
        "config key 'split.train.objects': 'cup' is not an object of the training participants p01 "
        "(their objects: mug, red-cup)"]


def test_workflow_problems_name_contradicting_keys(tmp_path: Path, shipped: dict) -> None:
    logs, rows = _logs(tmp_path, {p: ("handover", ["red-cup/empty/1.csv", "red-cup/full/1.csv"])
                                  for p in ("p01", "p02", "p03")})
    cfg = _mutated(shipped, "kinematics.offset_speed", 0.06)
    cfg = _mutated(cfg, "kinematics.rate_hz", 100.0)
    cfg = _mutated(cfg, "ingest.plausibility_window_s", 0.1)
    assert _messages(workflow_problems(cfg, rows, logs, logs)) == [
        f"config keys 'logs' ({logs}) and 'results' ({logs}) overlap: the outputs would be written among the "
        "inputs (or the inputs read from the outputs); use two separate folders",
        "config keys 'kinematics.offset_speed' (0.06 m/s) and 'kinematics.onset_speed' (0.05 m/s): a movement ends "
        "below offset_speed after starting above onset_speed, so offset_speed must not be above onset_speed",
        "config keys 'classifier.dt' (0.00833333 s) and 'kinematics.rate_hz' (100 Hz): the classifiers step through "
        "the trials' samples, one every 1 / rate_hz = 0.01 s; set classifier.dt to that",
        "config keys 'ingest.plausibility_window_s' (0.1 s) and 'ingest.plausibility_baseline_s' (0.05 s): a window "
        "must hold at least 4 baselines, or a marker glitch fills half of it",
    ]
    assert workflow_problems(shipped, rows, logs, tmp_path / "elsewhere") == []
    assert len(workflow_problems(shipped, rows, logs, tmp_path)) == 1  # results above logs: also an overlap
@pytest.mark.parametrize("key", ["classifier.eps", "classifier.llr_threshold", "models.n_components"])
def test_keys_moved_to_the_selection_grids_are_refused(validator, shipped: dict, key: str) -> None:
    """The values the selection chooses are no longer set by hand: the old keys are unknown keys now."""
    with pytest.raises(jsonschema.ValidationError, match=key.split(".")[1]):
        validator.validate(_mutated(shipped, key, 4.0))
