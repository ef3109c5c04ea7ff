"""Tests of carefulness.pipeline.robot: the mode as decided, the fill from the condition, a recording per trial."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl
import pytest
import yaml

from carefulness.errors import StageError
from _predictions import frame, pred_row
from carefulness.pipeline.robot import cup_position, robot_participant
from carefulness.record import verify_rrd

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def cfg() -> dict:
    return yaml.safe_load((REPO / "workflow" / "config.yaml").read_text(encoding="utf-8"))


def _replay_table(participant: str, obj: str, condition: str, trial: str, final_xy: tuple[float, float]) -> pl.DataFrame:
    """A replay table as the replay stage writes it: a minimum-jerk reach with beliefs."""
    n = 90
    s = np.linspace(0.0, 1.0, n)
    g = 10 * s**3 - 15 * s**4 + 6 * s**5
    x = 0.2 * (1 - g)
    b = 0.5 + 0.3 * g * (1 if condition == "full" else -1)
    return pl.DataFrame({
        "participant": participant, "object": obj, "condition": condition, "trial": trial,
        "label": "careful" if condition == "full" else "not_careful", "task": "handover", "synthetic": True,
        "step": np.arange(n, dtype=np.int32), "t": s * 0.75, "x": x, "xdot": np.gradient(x, s * 0.75),
        "px": final_xy[0] - x, "py": np.full(n, final_xy[1]), "pz": np.full(n, 1.0), "speed": np.abs(np.gradient(x)),
        "f_not_careful": -x * 4, "f_careful": -x * 2, "b_not_careful": 1 - b, "b_careful": b, "error": np.zeros(n),
        "llr": np.zeros(n), "p_careful_llr": b, "p_careful_baseline": b,
        "label_paper": (b > 0.5).astype(np.int8), "label_llr": (b > 0.5).astype(np.int8),
        "label_baseline": (b > 0.5).astype(np.int8),
    })


def test_robot_participant_handles_each_trial_as_decided(tmp_path: Path, cfg) -> None:
    """The robot stage: mode from the decision, fill from the condition, one verified .rrd per trial."""
    replay = tmp_path / "replay" / "p01"
    origin = cfg["robot"]["mocap_origin"]["handover"]
    trials = {("red-cup", "empty", "1"): (origin[0] + 0.5, origin[1]), ("red-cup", "full", "1"): tuple(origin)}
    preds = []
    for (o, c, t), xy in trials.items():
        out = replay / o / c / f"{t}.parquet"
        out.parent.mkdir(parents=True, exist_ok=True)
        _replay_table("p01", o, c, t, xy).write_parquet(out)
        label = "careful" if c == "full" else "not_careful"
        for clf in ("paper", "llr", "baseline"):
            # the empty trial: decided not careful at 0.08 s; the full one: never decided (the robot stays careful
            # and starts when the motion ends)
            preds.append(pred_row("p01", o, c, t, clf, label, split="train", synthetic=True, decision_time=0.08,
                                  decided=c == "empty", motion_s=0.75))
            # what the robot must not act on: the offline analysis and the lopo fold, both decided the other way
            other = "careful" if label == "not_careful" else "not_careful"
            for extra in ({"mode": "offline"}, {"fold": "lopo", "split": "lopo"}):
                preds.append({**pred_row("p01", o, c, t, clf, other, split="train", synthetic=True,
                                         decision_time=0.01, motion_s=0.75), **extra})
    pred_path = tmp_path / "p01.predictions.parquet"
    frame(preds).write_parquet(pred_path)
    n = robot_participant(replay, pred_path, cfg, tmp_path / "rrd" / "p01", tmp_path / "robot.parquet")
    assert n == 2
    out = pl.read_parquet(tmp_path / "robot.parquet").sort("condition")
    assert out["mode"].to_list() == ["not_careful", "careful"]
    assert out["decided"].to_list() == [True, False]
    # the robot starts when the decision is announced, or (undecided) when the motion ends
    assert out["robot_start_s"].to_list() == [pytest.approx(0.08), pytest.approx(0.75)]
    assert (out["completion_time_s"] > 0).all()
    assert out["torque_violations"].to_list() == [0, 0] and out["placed"].all()
    assert out["env_contact_steps"].to_list() == [0, 0]  # the robot never touched the table or the shelf
    assert out.filter(pl.col("condition") == "empty")["n_spheres"][0] == 0
    assert out.filter(pl.col("condition") == "full")["spilled_fraction"][0] == 0.0  # careful never spills
    # the empty trial ended 0.5 m off: its cup is clipped to the edge of the pick region
    half = cfg["robot"]["pick_half_extent"][0]
    assert abs(out.filter(pl.col("condition") == "empty")["cup_x"][0] - (cfg["robot"]["pick_center"][0] + half)) < 1e-12
    assert cup_position(origin, "handover", cfg)[:2] == tuple(cfg["robot"]["pick_center"])
    rrd = tmp_path / "rrd" / "p01" / "red-cup" / "full" / "1.rrd"
    entities = verify_rrd(rrd)
    assert "/robot/object" in entities and "/plots/belief" in entities
    assert (tmp_path / "rrd" / "p01" / "trials.rbl").is_file()  # the layout of the participant's recordings



def test_robot_on_a_missing_replay_folder_fails_naming_it(tmp_path: Path, cfg) -> None:
    missing = tmp_path / "replay" / "p99"
    with pytest.raises(StageError, match=rf"^{missing}: no such replay folder"):
        robot_participant(missing, tmp_path / "p.parquet", cfg, tmp_path / "rrd", tmp_path / "o.parquet")
    assert not (tmp_path / "o.parquet").exists()
