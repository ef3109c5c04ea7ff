"""Robot (``workflow/rules/robot.smk``): after each trial the simulated iiwa handles the cup as the classifier decided.

When the recorded motion ends, the simulated KUKA iiwa 14 (1 kHz physics,
one QP per step) picks the cup, filled as in the trial, where the person left
it (:func:`cup_position`) and places it at ``robot.place``, in the mode the
``robot.classifier`` decided. One Rerun recording per trial (the person, the
beliefs and the robot on one timeline) and one outcome row per trial.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from carefulness.config import get
from carefulness.errors import StageError
from carefulness.io.tables import read_parquet, write_parquet
from carefulness.progress import progress
from carefulness.record import BLUEPRINT_FILE, ObjectShape, RobotTrack, record_trial, write_blueprint
from carefulness.robot.modes import modes_from_config
from carefulness.robot.pick_place import FILL_LEVELS, simulate_pick_place
from carefulness.robot.scene import SHELF_TOP_Z, TABLE_TOP_Z
from carefulness.robot.trajectory import TaskParams
from carefulness.schema import PREDICTIONS, ROBOT_OUTCOME_FIELDS, names

__all__ = ["cup_position", "robot_participant", "trial_decisions"]


def cup_position(final_xy: np.ndarray, task: str, cfg: dict[str, Any]) -> tuple[float, float, float]:
    """Where the robot finds the cup [m, robot base frame]: the person's final point, mapped.

    ``robot.mocap_origin[task]`` (capture frame, m) maps to the centre of the
    robot's pick region ``robot.pick_center``; offsets from it carry over
    one to one, clipped to ``robot.pick_half_extent``. The height is the
    table's top in the robot scene.
    """
    origin = np.asarray(get(cfg, f"robot.mocap_origin.{task}"), float)
    centre = np.asarray(get(cfg, "robot.pick_center"), float)
    half = np.asarray(get(cfg, "robot.pick_half_extent"), float)
    xy = centre + np.clip(np.asarray(final_xy, float)[:2] - origin, -half, half)
    return (float(xy[0]), float(xy[1]), TABLE_TOP_Z)


def trial_decisions(pred: pl.DataFrame, obj: str, condition: str, trial: str) -> tuple[pl.DataFrame, dict[str, dict[str, Any]]]:
    """One trial's prediction rows and its decisions by classifier (for the recordings)."""
    mine = pred.filter((pl.col("object") == obj) & (pl.col("condition") == condition) & (pl.col("trial") == trial))
    decisions = {
        r["classifier"]: {
            "label": r["predicted_label"],
            "decision_step": r["decision_step"],
            "decision_time_s": r["decision_time_s"],
        }
        for r in mine.iter_rows(named=True)
    }
    return mine, decisions


def robot_participant(
    replay_dir: Path, predictions: Path, cfg: dict[str, Any], rrd_dir: Path, outcomes: Path
) -> int:
    """Every trial of one participant: the robot handles the cup as the classifier decided.

    Writes one Rerun recording per trial under ``rrd_dir`` (with the layout
    of all of them, ``trials.rbl``) and one outcome row per trial to
    ``outcomes``. Returns the number of trials.
    """
    replay_dir, rrd_dir = Path(replay_dir), Path(rrd_dir)
    if not replay_dir.is_dir():
        raise StageError("no such replay folder (the replay stage writes results/replay/<participant>)",
                         path=replay_dir)
    pred = read_parquet(predictions, names(PREDICTIONS))
    chooser = str(get(cfg, "robot.classifier"))
    modes: Mapping[str, Any] = modes_from_config(get(cfg, "robot"))
    task_params = TaskParams.from_config(get(cfg, "robot"))
    place = tuple(float(v) for v in get(cfg, "robot.place")) + (SHELF_TOP_Z,)
    record_every = int(get(cfg, "robot.record_every"))
    objects = {name: ObjectShape.from_config(name, entry) for name, entry in (cfg.get("objects") or {}).items()}
    rrd_dir.mkdir(parents=True, exist_ok=True)
    write_blueprint(rrd_dir / BLUEPRINT_FILE)  # the layout of all the participant's recordings, once
    rows = []
    files = sorted(replay_dir.glob("*/*/*.parquet"))
    with progress(f"robot {replay_dir.name}", len(files)) as bar:
        for f in files:
            p, o, c, t = replay_dir.name, f.parent.parent.name, f.parent.name, f.stem
            steps = read_parquet(f)
            mine, decisions = trial_decisions(pred, o, c, t)
            decided = decisions.get(chooser, {}).get("label")
            # A tie (no label) is handled carefully: the safe default for a robot.
            mode = "not_careful" if decided == "not_careful" else "careful"
            fill = c if c in FILL_LEVELS else "empty"
            task = str(steps["task"][0])
            final_xy = np.array([steps["px"][-1], steps["py"][-1]])
            cup = cup_position(final_xy, task, cfg)
            res = simulate_pick_place(modes[mode], FILL_LEVELS[fill], cup, place, task_params=task_params,
                                      record_every=record_every, with_track=True)
            t_end = float(steps["t"][-1])
            record_trial(
                rrd_dir / o / c / f"{t}.rrd",
                trial_key=f"{p}/{o}/{c}/{t}",
                steps=steps,
                decisions=decisions,
                synthetic=bool(steps["synthetic"][0]),
                robot=(RobotTrack.from_track(res.track, time_offset_s=t_end, fill=FILL_LEVELS[fill])
                       if res.track is not None else None),
                obj=objects.get(o),
            )
            summary = res.summary()
            bar.advance(f"{p}/{o}/{c}/{t}: {mode}, spilled {res.spilled_fraction:.2f}, "
                        f"QP median {res.qp_median_us:.0f} us, p99 {res.qp_p99_us:.0f} us, {res.wall_time_s:.2f} s")
            rows.append(
                {
                    "participant": p, "object": o, "condition": c, "trial": t, "task": task,
                    "synthetic": bool(steps["synthetic"][0]),
                    "split": mine["split"][0] if mine.height else "",
                    "true_label": mine["true_label"][0] if mine.height else None,
                    "classifier": chooser, "mode": mode,
                    "decision_time_s": decisions.get(chooser, {}).get("decision_time_s"),
                    "cup_x": cup[0], "cup_y": cup[1],
                    **{k: summary[k] for k in ROBOT_OUTCOME_FIELDS},
                }
            )
    frame = pl.DataFrame(rows) if rows else pl.DataFrame()
    write_parquet(frame, outcomes)
    return len(rows)
