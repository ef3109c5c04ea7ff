"""robot/modes.py: the handling modes, read from workflow/config.yaml (robot.modes) and checked by its schema."""

import copy
from pathlib import Path

import jsonschema
import pytest
import yaml

from carefulness.errors import ConfigError, RobotModelError
from carefulness.robot.modes import CAREFUL, NOT_CAREFUL, ModeParams, modes_from_config

REPO = Path(__file__).resolve().parents[1]


def config() -> dict:
    return yaml.safe_load((REPO / "workflow" / "config.yaml").read_text(encoding="utf-8"))


def test_library_defaults_are_the_config_values():
    # One source of truth: CAREFUL / NOT_CAREFUL (tests, benches) equal workflow/config.yaml's robot.modes.
    modes = modes_from_config(config()["robot"])
    assert modes == {"careful": CAREFUL, "not_careful": NOT_CAREFUL}
    assert all(isinstance(getattr(m, k), float) for m in modes.values() for k in ("kp_pos", "w_tau", "duration_scale"))


def test_careful_holds_the_orientation_and_is_slower():
    assert CAREFUL.hold_orientation and not NOT_CAREFUL.hold_orientation
    assert CAREFUL.duration_scale > NOT_CAREFUL.duration_scale
    assert CAREFUL.kp_pos < NOT_CAREFUL.kp_pos


def test_damping_defaults_to_critical():
    assert CAREFUL.kd("pos") == pytest.approx(20.0)
    assert NOT_CAREFUL.kd("pos") == pytest.approx(40.0)
    assert ModeParams(kd_rot=3.0).kd("rot") == 3.0
    with pytest.raises(RobotModelError, match="kp_pos"):
        ModeParams(kp_pos=-1.0)
    with pytest.raises(RobotModelError, match="kd_pos"):
        ModeParams(kd_pos=float("inf"))


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda m: m.pop("not_careful"), "missing \\['not_careful'\\]"),
        (lambda m: m.update(fast={}), "unknown \\['fast'\\]"),
        (lambda m: m["careful"].pop("w_tau"), "missing under 'robot.modes.careful': w_tau"),
        (lambda m: m["careful"].update(gain=1.0), "unknown config keys under 'robot.modes.careful': gain"),
        (lambda m: m["careful"].update(kp_pos="100"), "robot.modes.careful.kp_pos must be a number"),
        (lambda m: m["careful"].update(kd_pos=True), "robot.modes.careful.kd_pos must be a number or null"),
        (lambda m: m["not_careful"].update(hold_orientation=0), "hold_orientation must be true or false"),
        (lambda m: m["not_careful"].update(kp_rot=-5.0), "robot.modes.not_careful: ModeParams.kp_rot"),
    ],
)
def test_bad_modes_config_names_the_key(edit, match):
    cfg = config()["robot"]
    edit(cfg["modes"])
    with pytest.raises(ConfigError, match=match):
        modes_from_config(cfg)


def test_missing_modes_section():
    with pytest.raises(ConfigError, match="robot.modes"):
        modes_from_config({"classifier": "paper"})


def test_schema_checks_the_robot_modes_and_task():
    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text(encoding="utf-8"))
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    validator = cls(schema)
    cfg = config()
    validator.validate(cfg)
    for path, value in ((("modes", "careful", "kp_pos"), -1.0), (("modes", "not_careful", "kd_rot"), "x"),
                        (("modes", "careful", "extra"), 1.0), (("modes", "other"), {}),
                        (("modes", "careful", "duration_scale"), 0.0), (("task", "mean_speed"), 0.0),
                        (("task", "lift"), -0.01), (("task", "extra"), 1.0)):
        bad = copy.deepcopy(cfg)
        node = bad["robot"]
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
        with pytest.raises(jsonschema.ValidationError):
            validator.validate(bad)
    bad = copy.deepcopy(cfg)
    del bad["robot"]["modes"]["careful"]["w_tau"]
    with pytest.raises(jsonschema.ValidationError, match="w_tau"):
        validator.validate(bad)
