"""Tests of carefulness.bench.outcomes, and the robot's outcomes before and after the speed work.

``tests/fixtures/robot_outcomes_before.csv`` holds 8 trials of the robot
stage's table made before the speed work (14-variable QP solved by ProxSuite
at every step, no sleeping bodies); the same trials are simulated now and
must agree within :data:`carefulness.bench.outcomes.TOLERANCES`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import polars as pl
import pytest
import yaml

from carefulness.bench.outcomes import CAPS, KEY, MAX_SPILL_CHANGES, TOLERANCES, compare
from carefulness.errors import CarefulnessError
from carefulness.robot.modes import modes_from_config
from carefulness.robot.pick_place import FILL_LEVELS, record_steps, simulate_pick_place
from carefulness.robot.scene import SHELF_TOP_Z, TABLE_TOP_Z
from carefulness.robot.trajectory import TaskParams
from carefulness.schema import ROBOT_OUTCOME_FIELDS

REPO = Path(__file__).resolve().parents[1]
BEFORE = REPO / "tests" / "fixtures" / "robot_outcomes_before.csv"


def _read(path: Path) -> pl.DataFrame:
    return pl.read_csv(path, infer_schema_length=None, schema_overrides={k: pl.String for k in KEY})


@pytest.fixture(scope="module")
def after(tmp_path_factory) -> Path:
    cfg = yaml.safe_load((REPO / "workflow" / "config.yaml").read_text(encoding="utf-8"))["robot"]
    # The task and the physics step of the day the fixture was made (its grasp 5.5 cm above the cup's base, a
    # 0.2 s reorient pause, 1 ms steps, a QP every step): the comparison is of the code, not of the settings,
    # which have changed since (test_robot_pick_place compares the 2 ms step and the 4 ms control period with
    # 1 ms and a QP every step).
    modes = modes_from_config(cfg)
    task = dataclasses.replace(TaskParams.from_config(cfg), grasp_height=0.055, reorient_time=0.2)
    timestep = 0.001
    place = (*cfg["place"], SHELF_TOP_Z)
    rows = []
    for r in _read(BEFORE).iter_rows(named=True):
        res = simulate_pick_place(modes[r["mode"]], FILL_LEVELS[r["condition"]], (r["cup_x"], r["cup_y"], TABLE_TOP_Z),
                                  place, task_params=task, with_track=False, timestep=timestep, control_period=timestep,
                                  record_every=record_steps(cfg["record_period"], timestep))
        s = res.summary()
        rows.append({**{k: r[k] for k in (*KEY, "mode")}, **{k: s[k] for k in ROBOT_OUTCOME_FIELDS}})
    out = tmp_path_factory.mktemp("outcomes") / "after.csv"
    pl.DataFrame(rows).write_csv(out)
    return out


def test_the_same_trials_have_the_same_outcomes_as_before_the_speed_work(after):
    result = compare(BEFORE, after)
    assert result["ok"], result["failures"]
    assert result["n_trials"] == 8
    # spills of 2 to 4 spheres in the careless full-cup trials are among them: the comparison has teeth
    assert result["spilled_fraction_mean"]["full/not_careful"]["before"] > 0.1


def test_a_changed_outcome_fails_the_comparison(tmp_path, after):
    df = _read(after)
    tilt = df.with_columns(pl.col("peak_cup_tilt_deg") + TOLERANCES["peak_cup_tilt_deg"] * 2)  # every trial beyond
    tilt.write_csv(tmp_path / "tilt.csv")
    assert not compare(BEFORE, tmp_path / "tilt.csv")["ok"]
    spill = df.with_columns(pl.col("n_spilled") + 1, pl.col("spilled_fraction") + 0.05)
    spill.write_csv(tmp_path / "spill.csv")
    r = compare(BEFORE, tmp_path / "spill.csv")
    assert not r["ok"] and len(r["spill_or_placed_changed"]) > MAX_SPILL_CHANGES
    one = df.with_columns(pl.when(pl.int_range(pl.len()) == 0).then(pl.col("cup_error_m") + CAPS["cup_error_m"] * 1.5)
                          .otherwise(pl.col("cup_error_m")).alias("cup_error_m"))
    one.write_csv(tmp_path / "one.csv")
    assert any("cup_error_m" in f and "> 0.03" in f for f in compare(BEFORE, tmp_path / "one.csv")["failures"])
    df.with_columns(pl.lit("careful").alias("mode")).write_csv(tmp_path / "mode.csv")
    assert any("mode" in f for f in compare(BEFORE, tmp_path / "mode.csv")["failures"])
    touched = df.with_columns(pl.lit(0).alias("env_contact_steps"))
    touched.write_csv(tmp_path / "clean.csv")
    touched.with_columns(pl.when(pl.int_range(pl.len()) == 2).then(7).otherwise(0).alias("env_contact_steps")) \
        .write_csv(tmp_path / "touched.csv")
    assert compare(tmp_path / "clean.csv", tmp_path / "clean.csv")["ok"]
    assert any("touched the furniture" in f for f in compare(tmp_path / "clean.csv", tmp_path / "touched.csv")["failures"])
    df.head(3).write_csv(tmp_path / "short.csv")
    with pytest.raises(CarefulnessError, match="same trials"):
        compare(BEFORE, tmp_path / "short.csv")
