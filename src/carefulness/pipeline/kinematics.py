"""Kinematics (``workflow/rules/kinematics.smk``): MCAP trial logs -> the reach's per-step and per-trial tables.

:func:`kinematics_participant` runs :mod:`carefulness.kinematics` on every
accepted trial of one participant; :func:`collect` merges the participants'
tables and lists every rejected file. The tables' columns are
:data:`carefulness.schema.TRIALS` and :data:`carefulness.schema.SUMMARY`.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from carefulness.errors import KinematicsError, StageError
from carefulness.features import cut_statistics, trial_features
from carefulness.io import mcap
from carefulness.io.tables import concat_parquet, polars_schema, write_parquet
from carefulness.kinematics import KinematicsParams, Segment
from carefulness.pipeline.manifest import ManifestRow, read_manifest, reject, write_manifest
from carefulness.schema import SUMMARY, TRIAL_ID, TRIAL_KEY, TRIALS
from carefulness.trial import Trial

__all__ = ["collect", "kinematics_participant", "summary_frame", "trials_frame"]

_ID_SCHEMA = polars_schema(TRIAL_ID)
_SORT = list(TRIAL_KEY)


def _identity(trial: Trial) -> dict[str, Any]:
    i = trial.id
    return {
        "participant": i.participant,
        "object": i.object,
        "condition": i.condition,
        "trial": i.trial,
        "label": trial.label,
        "task": trial.task,
        "synthetic": bool(trial.synthetic),
    }


def _check_unique(pairs: list[tuple[Trial, Segment]]) -> None:
    keys = [t.id.key for t, _ in pairs]
    if len(set(keys)) != len(keys):
        dup = sorted({k for k in keys if keys.count(k) > 1})
        raise ValueError(f"duplicate trials: {dup}")


def trials_frame(trials_and_segments: Iterable[tuple[Trial, Segment]]) -> pl.DataFrame:
    """One row per reach step of every trial (the ``results/trials.parquet`` table).

    Columns (:data:`carefulness.schema.TRIALS`): identity ``participant, object,
    condition, trial`` (strings), ``label`` (``careful`` / ``not_careful`` /
    null), ``task``, ``synthetic``; ``step`` (int32 from 0); ``t`` [s from
    onset]; ``x`` [m]; ``xdot`` [m/s]; ``px, py, pz`` [m] and ``vx, vy, vz``
    [m/s] in the capture frame; ``speed`` [m/s]. Rows are sorted by
    participant, object, condition, trial (string order) and step, so equal
    inputs give equal frames whatever the input order.

    Raises:
        ValueError: the same trial key appears twice.
    """
    pairs = list(trials_and_segments)
    _check_unique(pairs)
    schema = polars_schema(TRIALS)
    if not pairs:
        return pl.DataFrame(schema=schema)
    parts = []
    for trial, s in pairs:
        n = s.n_steps
        ident = _identity(trial)
        cols: dict[str, Any] = {c: pl.Series(c, [v] * n, dtype=_ID_SCHEMA[c]) for c, v in ident.items()}
        cols["step"] = pl.Series("step", np.arange(n, dtype=np.int32))
        cols.update(
            t=s.t, x=s.x, xdot=s.xdot,
            px=s.position[:, 0], py=s.position[:, 1], pz=s.position[:, 2],
            vx=s.velocity[:, 0], vy=s.velocity[:, 1], vz=s.velocity[:, 2],
            speed=s.speed,
        )
        parts.append(pl.DataFrame(cols, schema=schema))
    return pl.concat(parts, how="vertical").sort([*_SORT, "step"])


def summary_frame(trials_and_segments: Iterable[tuple[Trial, Segment]]) -> pl.DataFrame:
    """One row per trial (:data:`carefulness.schema.SUMMARY`), sorted like :func:`trials_frame`.

    ``duration_s`` onset to offset [s]; ``peak_speed`` [m/s]; ``path_length``
    [m]; ``reach_distance`` = x at onset [m]; ``onset_time_s`` on the
    recording's clock [s]; the Segment's flags and cleaning counts.

    Raises:
        ValueError: the same trial key appears twice.
    """
    pairs = list(trials_and_segments)
    _check_unique(pairs)
    schema = polars_schema(SUMMARY)
    rows = []
    for trial, s in pairs:
        rows.append(
            {
                **_identity(trial),
                "n_steps": s.n_steps,
                "duration_s": s.duration_s,
                "peak_speed": s.peak_speed,
                "path_length": s.path_length,
                "reach_distance": s.reach_distance,
                "onset_time_s": s.onset_time_s,
                "started_mid_reach": s.started_mid_reach,
                "ended_mid_reach": s.ended_mid_reach,
                "ran_on": s.ran_on,
                "n_episodes": s.n_episodes,
                "n_glitches": s.n_glitches,
                "n_frozen": s.n_frozen,
                "n_interpolated": s.n_interpolated,
                **{k: v for k, v in trial_features(s).items() if k not in ("duration_s", "peak_speed")},
                **cut_statistics(s),
            }
        )
    if not rows:
        return pl.DataFrame(schema=schema)
    return pl.DataFrame(rows, schema=schema).sort(_SORT)


def kinematics_participant(
    manifest: str | Path,
    cfg: dict[str, Any],
    steps_out: str | Path,
    summary_out: str | Path,
    manifest_out: str | Path,
) -> list[ManifestRow]:
    """Segment and differentiate every accepted trial of one ingest manifest.

    Writes the per-step table and the per-trial summary as Parquet and a
    manifest row per trial (a trial the kinematics cannot use is rejected with
    the reason, never dropped). A participant whose every file was rejected
    gets empty tables (its manifests say why).

    Raises:
        StageError: the ingest manifest lists no file.
    """
    strict = bool(cfg.get("strict", False))
    rows: list[ManifestRow] = []
    done = []
    params_by_task: dict[str, KinematicsParams] = {}
    listed = read_manifest(manifest)
    if not listed:
        raise StageError("the manifest lists no file: nothing to segment", path=manifest)
    for r in listed:
        if not r.accepted:
            continue
        trial = mcap.read_trial(Path(manifest).parent / r.output)
        if trial.task not in params_by_task:
            params_by_task[trial.task] = KinematicsParams.from_config(cfg, trial.task)
        row = ManifestRow(r.participant, r.object, r.condition, r.trial, r.source, "kinematics", "accepted", "", "")
        try:
            seg = params_by_task[trial.task].process(trial)
        except KinematicsError as err:
            rows.append(reject(row, f"{r.source}: {err}", strict=strict))
            continue
        done.append((trial, seg))
        rows.append(row)
    steps = trials_frame(done) if done else pl.DataFrame()
    summary = summary_frame(done) if done else pl.DataFrame()
    write_parquet(steps, steps_out)
    write_parquet(summary, summary_out)
    write_manifest(manifest_out, rows)
    return rows


def collect(
    steps: list[Path],
    summaries: list[Path],
    manifests: list[Path],
    trials_out: Path,
    summary_out: Path,
    rejected_out: Path,
) -> tuple[int, int]:
    """Concatenate the per-participant tables; list every rejected file in one TSV.

    Returns (number of accepted trials, number of rejected files).
    """
    trials, summary = concat_parquet(steps), concat_parquet(summaries)
    write_parquet(trials, trials_out)
    write_parquet(summary, summary_out)
    rejected = [r for m in manifests for r in read_manifest(m) if not r.accepted]
    write_manifest(rejected_out, rejected)
    return summary.height, len(rejected)

