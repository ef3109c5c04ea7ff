"""Robot (``workflow/rules/robot.smk``): after each trial the simulated iiwa handles the cup as the classifier decided.

When the recorded motion ends, the simulated KUKA iiwa 14 (MuJoCo physics
every ``robot.timestep``, one QP every ``robot.control_period``) picks the
cup, filled as in the trial, where the person left it (:func:`cup_position`)
and places it at ``robot.place``, in the mode the ``robot.classifier``
decided. One Rerun recording per trial (the person, the
beliefs and the robot on one timeline) and one outcome row per trial.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from carefulness.config import conditions, get
from carefulness.errors import StageError
from carefulness.io.tables import read_parquet, write_parquet
from carefulness.progress import progress
from carefulness.record import BLUEPRINT_FILE, ObjectShape, RobotTrack, record_trial, write_blueprint
from carefulness.robot.modes import modes_from_config
from carefulness.robot.pick_place import simulate_pick_place, timing_from_config
from carefulness.robot.scene import SHELF_TOP_Z, TABLE_TOP_Z
from carefulness.robot.trajectory import TaskParams
from carefulness.pipeline.manifest import NO_TRIALS
from carefulness.schema import PREDICTIONS, ROBOT_OUTCOME_FIELDS, TRIAL_KEY, names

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
    """One trial's causal prediction rows of the paper's fold, and its decisions by classifier (for the recordings).

    Per classifier: ``label`` (the label after the motion's end), ``decided``,
    ``decision_label``, ``decision_time_s`` [s since the recording's start]
    and ``decision_p`` (P(careful) when it committed).
    """
    mine = pred.filter((pl.col("object") == obj) & (pl.col("condition") == condition) & (pl.col("trial") == trial)
                       & (pl.col("fold") == "paper") & (pl.col("mode") == "causal"))
    decisions = {
        r["classifier"]: {
            "label": r["predicted_label"],
            "decided": r["decided"],
            "decision_label": r["decision_label"],
            "decision_step": r["decision_step"],
            "decision_time_s": r["decision_time_s"],
            "decision_p": r["decision_p"],
        }
        for r in mine.iter_rows(named=True)
    }
    return mine, decisions


def robot_participant(
    replay_dir: Path, predictions: Path, cfg: dict[str, Any], rrd_dir: Path, outcomes: Path
) -> int:
    """Every trial of one participant: the robot handles the cup as the classifier decided.

    Writes one Rerun recording per trial under ``rrd_dir`` (with the layout
    of all of them, ``trials.rbl``) and one outcome row per trial to ``outcomes``: exactly the trials of ``predictions``.
    Returns the number of trials.

    Raises:
        StageError: no replay folder; the predictions hold no trial while the
            replay folder does not say that every file of the participant was
            rejected (:data:`~carefulness.pipeline.manifest.NO_TRIALS`); the
            replay folder's trials are not the predictions'; the outcomes would
            not have a row per trial.
    """
    replay_dir, rrd_dir = Path(replay_dir), Path(rrd_dir)
    if not replay_dir.is_dir():
        raise StageError("no such replay folder (the replay stage writes results/replay/<participant>)",
                         path=replay_dir)
    pred = read_parquet(predictions, names(PREDICTIONS))
    predicted = set(pred.select(*TRIAL_KEY).unique().iter_rows()) if pred.height else set()
    if not predicted and not (replay_dir / NO_TRIALS).is_file():
        raise StageError(
            "no trials in the table: nothing to handle by the robot (empty predictions are accepted only when the "
            f"replay stage found every file of the participant rejected, and wrote {replay_dir / NO_TRIALS})",
            path=predictions)
    replayed = {(replay_dir.name, f.parent.parent.name, f.parent.name, f.stem)
                for f in replay_dir.glob("*/*/*.parquet")}
    if replayed != predicted:
        raise StageError(
            f"holds replay tables of {len(replayed)} trials, {predictions} predicts {len(predicted)} "
            f"(missing: {len(predicted - replayed)}, not predicted: {len(replayed - predicted)}); "
            "rerun the replay stage", path=replay_dir)
    chooser = str(get(cfg, "robot.classifier"))
    modes: Mapping[str, Any] = modes_from_config(get(cfg, "robot"))
    task_params = TaskParams.from_config(get(cfg, "robot"))
    place = tuple(float(v) for v in get(cfg, "robot.place")) + (SHELF_TOP_Z,)
    timing = timing_from_config(get(cfg, "robot"))
    fills = {name: c.fill for name, c in conditions(cfg).items()}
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
            mine_d = decisions.get(chooser, {})
            # The robot acts on the causal decision when it is announced; undecided, it is careful (the safe
            # default) and starts when the motion ends.
            decided = bool(mine_d.get("decided"))
            mode = "not_careful" if decided and mine_d.get("decision_label") == "not_careful" else "careful"
            t_start = float(mine_d["decision_time_s"]) if decided else float(steps["t"][-1])
            task = str(steps["task"][0])
            final_xy = np.array([steps["px"][-1], steps["py"][-1]])
            cup = cup_position(final_xy, task, cfg)
            t0 = time.perf_counter()
            res = simulate_pick_place(modes[mode], fills[c], cup, place, task_params=task_params,
                                      with_track=True, **timing)
            t_sim = time.perf_counter() - t0
            record_trial(
                rrd_dir / o / c / f"{t}.rrd",
                trial_key=f"{p}/{o}/{c}/{t}",
                steps=steps,
                decisions=decisions,
                synthetic=bool(steps["synthetic"][0]),
                robot=(RobotTrack.from_track(res.track, time_offset_s=t_start, fill=fills[c])
                       if res.track is not None else None),
                obj=objects.get(o),
            )
            t_rec = time.perf_counter() - t0 - t_sim
            summary = res.summary()
            # the per-trial split of the stage's time (wall clock; the job's log, not an output)
            bar.advance(f"{p}/{o}/{c}/{t}: {mode}, spilled {res.spilled_fraction:.2f}, "
                        f"control median {res.control_median_us:.0f} us (mj_step {res.physics_median_us:.0f} us), "
                        f"simulation {t_sim:.2f} s (controller {res.controller_time_s:.2f}, physics "
                        f"{res.physics_time_s:.2f}), recording {t_rec:.2f} s")
            rows.append(
                {
                    "participant": p, "object": o, "condition": c, "trial": t, "task": task,
                    "synthetic": bool(steps["synthetic"][0]),
                    "split": mine["split"][0] if mine.height else "",
                    "true_label": mine["true_label"][0] if mine.height else None,
                    "classifier": chooser, "mode": mode, "decided": decided,
                    "robot_start_s": t_start,
                    "cup_x": cup[0], "cup_y": cup[1],
                    **{k: summary[k] for k in ROBOT_OUTCOME_FIELDS},
                }
            )
    handled = {(r["participant"], r["object"], r["condition"], r["trial"]) for r in rows}
    if handled != predicted or len(rows) != len(predicted):  # an outcome table has the rows of its predictions
        raise StageError(f"{len(rows)} outcomes for the {len(predicted)} trials of {predictions}", path=outcomes)
    frame = pl.DataFrame(rows) if rows else pl.DataFrame()
    write_parquet(frame, outcomes)
    return len(rows)
