"""The trial key and the columns of every table the stages hand each other.

One place for each fact: a table's columns and their types are declared here,
as plain names (``"str"``, ``"bool"``, ``"i32"``, ``"i64"``, ``"f64"``), and
:func:`carefulness.io.tables.polars_schema` turns them into a polars schema.
This module imports nothing (every other module may import it).
"""

from __future__ import annotations

__all__ = [
    "MANIFEST_COLUMNS",
    "PREDICTIONS",
    "ROBOT_OUTCOME_FIELDS",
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
)

#: ``results/predictions/<participant>.parquet`` and ``report/predictions.csv``:
#: one row per trial and classifier.
PREDICTIONS: Columns = (
    *((k, "str") for k in TRIAL_KEY),
    ("task", "str"),
    ("synthetic", "bool"),
    ("split", "str"),
    ("true_label", "str"),
    ("classifier", "str"),
    ("predicted_label", "str"),
    ("decision_step", "i64"),
    ("decision_time_s", "f64"),
    ("p_careful", "f64"),
    ("committed", "bool"),
    ("n_steps", "i64"),
    ("duration_s", "f64"),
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
)


def names(columns: Columns) -> list[str]:
    """The column names of a table spec, in order."""
    return [name for name, _ in columns]
