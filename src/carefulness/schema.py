"""The trial key and the columns of every table the stages hand each other.

One place for each fact: a table's columns and their types are declared here,
as plain names (``"str"``, ``"bool"``, ``"i32"``, ``"i64"``, ``"f64"``), and
:func:`carefulness.io.tables.polars_schema` turns them into a polars schema.
This module imports nothing (every other module may import it).
"""

from __future__ import annotations

__all__ = [
    "ANTICIPATION",
    "MANIFEST_COLUMNS",
    "PREDICTIONS",
    "ROBOT_OUTCOME_FIELDS",
    "STREAM",
    "SUMMARY",
    "TRIALS",
    "TRIAL_ID",
    "TRIAL_KEY",
    "Columns",
    "names",
]

#: A table's columns in order: ``(name, type)`` with type one of ``str``,
#: ``bool``, ``i32``, ``i64``, ``f64``.
Columns = tuple[tuple[str, str], ...]

#: The four levels of ``logs/<participant>/<object>/<condition>/<trial>.<ext>``:
#: together they identify a trial everywhere (file paths, tables, recordings).
TRIAL_KEY: tuple[str, str, str, str] = ("participant", "object", "condition", "trial")

#: Identity columns every per-trial table starts with.
TRIAL_ID: Columns = (
    *((k, "str") for k in TRIAL_KEY),
    ("label", "str"),
    ("task", "str"),
    ("synthetic", "bool"),
)

#: ``results/trials.parquet`` and ``results/kinematics/<participant>.parquet``:
#: one row per step of the reach. ``t`` [s] since the reach's onset, ``x`` [m]
#: distance to the target, ``xdot`` [m/s] its derivative, ``p*`` [m] position
#: and ``v*`` [m/s] velocity in the capture frame, ``speed`` [m/s].
TRIALS: Columns = (
    *TRIAL_ID,
    ("step", "i32"),
    *((c, "f64") for c in ("t", "x", "xdot", "px", "py", "pz", "vx", "vy", "vz", "speed")),
)

#: ``results/kinematics/<participant>.stream.parquet``: the causal stream of each
#: trial (:func:`carefulness.kinematics.causal_stream`), one row per capture
#: sample from the recording's start to the causal stop. ``t`` [s] since the
#: recording's first sample; ``x`` [m] distance to the target known before the
#: motion (``target_source`` says how it was obtained); ``measured`` a fresh
#: accepted sample; ``active`` between the causal onset and stop.
STREAM: Columns = (
    *TRIAL_ID,
    ("step", "i32"),
    *((c, "f64") for c in ("t", "x", "xdot", "px", "py", "pz", "vx", "vy", "vz", "speed")),
    ("measured", "bool"),
    ("active", "bool"),
    ("stop_reason", "str"),
    ("target_source", "str"),
)

#: ``results/trial_summary.parquet``: one row per trial (SI units).
SUMMARY: Columns = (
    *TRIAL_ID,
    ("n_steps", "i32"),
    ("duration_s", "f64"),
    ("peak_speed", "f64"),
    ("path_length", "f64"),
    ("reach_distance", "f64"),
    ("onset_time_s", "f64"),
    ("started_mid_reach", "bool"),
    ("ended_mid_reach", "bool"),
    ("ran_on", "bool"),
    ("n_episodes", "i32"),
    ("n_glitches", "i32"),
    ("n_frozen", "i32"),
    ("n_interpolated", "i32"),
    # whole-trial features (carefulness.features.TRIAL_FEATURES not above)
    ("recording_length_s", "f64"),
    ("first_speed", "f64"),
    ("mean_speed", "f64"),
    ("peak_deceleration", "f64"),
    ("z_excursion", "f64"),
    ("straight_reach", "f64"),
    ("path_chord", "f64"),
    # how the recording is cut (carefulness.features.CUT_STATISTICS)
    ("started_moving", "bool"),
    ("peak_early", "bool"),
    ("still_moving", "bool"),
    ("moves_away", "bool"),
    ("second_movement", "bool"),
    ("fastest_late", "bool"),
)

#: ``results/predictions/<participant>.parquet`` and ``report/predictions.csv``:
#: one row per trial, fold, mode and classifier. ``fold``: ``paper`` (the
#: paper's split) or ``lopo`` (models and classifiers that never saw the
#: participant); ``mode``: ``causal`` (what a robot knows at each step) or
#: ``offline`` (the hindsight analysis); ``split``: the trial's set within the
#: fold (train, test, pick-place, lopo, unlabelled). ``predicted_label`` and
#: ``p_careful``: after the motion's last step; ``decided``, ``decision_*``: the
#: causal commitment (``decision_time_s`` [s] since the recording's first sample
#: in causal mode, since the reach's onset in offline mode; null when
#: undecided); ``lock_in_*``: the step after which the label never changes
#: (known only in hindsight). ``first_step``: the table step the classifier
#: first saw (causal: the onset); ``motion_s`` [s]: its last step's time.
PREDICTIONS: Columns = (
    *((k, "str") for k in TRIAL_KEY),
    ("task", "str"),
    ("synthetic", "bool"),
    ("fold", "str"),
    ("mode", "str"),
    ("split", "str"),
    ("true_label", "str"),
    ("classifier", "str"),
    ("predicted_label", "str"),
    ("p_careful", "f64"),
    ("decided", "bool"),
    ("decision_label", "str"),
    ("decision_step", "i64"),
    ("decision_time_s", "f64"),
    ("decision_p", "f64"),
    ("lock_in_step", "i64"),
    ("lock_in_time_s", "f64"),
    ("first_step", "i64"),
    ("n_steps", "i64"),
    ("motion_s", "f64"),
)

#: ``results/predictions/<participant>.anticipation.parquet``: per trial, fold,
#: mode and classifier, the prediction from the motion observed up to each
#: time ``t_s`` [s] of a grid (since the recording's start in causal mode),
#: and whether the classifier had committed by then.
ANTICIPATION: Columns = (
    *((k, "str") for k in TRIAL_KEY),
    ("fold", "str"),
    ("mode", "str"),
    ("split", "str"),
    ("true_label", "str"),
    ("classifier", "str"),
    ("t_s", "f64"),
    ("predicted_label", "str"),
    ("decided_by_t", "bool"),
    ("decision_label", "str"),
    ("still_moving", "bool"),
)

#: Columns of a stage manifest (``results/ingest/<participant>.tsv``, ...):
#: one row per input file, accepted or rejected with the reason; ``output`` is
#: the stage's output file relative to the manifest's folder.
MANIFEST_COLUMNS: tuple[str, ...] = (*TRIAL_KEY, "source", "stage", "status", "reason", "output")

#: Per-trial robot outcomes kept in ``results/robot/<participant>.parquet``:
#: only reproducible figures (QP wall-clock timings go to the job's log and to
#: ``carefulness bench``).
ROBOT_OUTCOME_FIELDS: tuple[str, ...] = (
    "completion_time_s",
    "planned_duration_s",
    "spilled_fraction",
    "n_spilled",
    "n_spheres",
    "peak_cup_tilt_deg",
    "peak_gripper_tilt_deg",
    "peak_cup_acc_m_s2",
    "cup_error_m",
    "cup_final_tilt_deg",
    "placed",
    "qp_iterations_mean",
    "qp_iterations_max",
    "n_fallbacks",
    "torque_violations",
    "env_contact_steps",
)


def names(columns: Columns) -> list[str]:
    """The column names of a table spec, in order."""
    return [name for name, _ in columns]
