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
from carefulness.kinematics import KinematicsParams, Segment, Stream
from carefulness.pipeline.manifest import ManifestRow, read_manifest, reject, write_manifest
from carefulness.schema import STREAM, SUMMARY, TRIAL_ID, TRIAL_KEY, TRIALS
from carefulness.trial import Trial

__all__ = ["collect", "kinematics_participant", "online_targets", "stream_frame", "summary_frame", "trials_frame"]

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


def online_targets(done: list[tuple[Trial, Segment]], params: dict[str, KinematicsParams]) -> list[tuple[np.ndarray, str]]:
    """The causal replay's target of each trial, known before its motion, and how it was obtained.

    ``participant``: the mean main-stop point of the participant's *other*
    trials of the same task (a robot that has watched this person's other
    handovers); a fixed point: as configured. A participant with a single
    trial has no other trial: its target is its own offline end point,
    said so in ``target_source``.
    """
    out = []
    for i, (trial, _seg) in enumerate(done):
        spec = params[trial.task].online_target
        if spec != "participant":
            out.append((np.asarray(spec, float), "fixed point from the config"))
            continue
        others = [s.position[-1] for j, (t, s) in enumerate(done) if j != i and t.task == trial.task]
        if others:
            out.append((np.mean(others, axis=0), f"mean end point of the participant's {len(others)} other trials"))
        else:
            out.append((done[i][1].position[-1].copy(), "its own end point (the participant has no other trial)"))
    return out


def stream_frame(done: list[tuple[Trial, Segment]], streams: list[tuple[Stream, str]]) -> pl.DataFrame:
    """One row per causal step of every trial (:data:`carefulness.schema.STREAM`), sorted like :func:`trials_frame`."""
    schema = polars_schema(STREAM)
    if not done:
        return pl.DataFrame(schema=schema)
    parts = []
    for (trial, _), (st, source) in zip(done, streams):
        n = st.n_steps
        cols: dict[str, Any] = {c: pl.Series(c, [v] * n, dtype=_ID_SCHEMA[c]) for c, v in _identity(trial).items()}
        cols["step"] = pl.Series("step", np.arange(n, dtype=np.int32))
        cols.update(
            t=st.t, x=st.x, xdot=st.xdot, px=st.position[:, 0], py=st.position[:, 1], pz=st.position[:, 2],
            vx=st.velocity[:, 0], vy=st.velocity[:, 1], vz=st.velocity[:, 2], speed=st.speed,
            measured=st.measured, active=st.active, stop_reason=[st.stop_reason] * n, target_source=[source] * n,
        )
        parts.append(pl.DataFrame(cols, schema=schema))
    return pl.concat(parts, how="vertical").sort([*_SORT, "step"])


def kinematics_participant(
    manifest: str | Path,
    cfg: dict[str, Any],
    steps_out: str | Path,
    summary_out: str | Path,
    manifest_out: str | Path,
    stream_out: str | Path | None = None,
) -> list[ManifestRow]:
    """Segment and differentiate every accepted trial of one ingest manifest.

    Writes the per-step table (offline: the hindsight segmentation), the
    per-trial summary, the causal streams (``stream_out``: what a robot
    watching the motion knows at each step, towards a target known before it)
    as Parquet, and a manifest row per trial (a trial the kinematics cannot
    use is rejected with the reason, never dropped). A participant whose every
    file was rejected gets empty tables (its manifests say why).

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
            rows.append(reject(row, f"{r.source}: {err.reason}", strict=strict))
            continue
        done.append((trial, seg))
        rows.append(row)
    steps = trials_frame(done) if done else pl.DataFrame()
    summary = summary_frame(done) if done else pl.DataFrame()
    write_parquet(steps, steps_out)
    write_parquet(summary, summary_out)
    if stream_out is not None:
        targets = online_targets(done, params_by_task)
        streams = [(params_by_task[t.task].stream(t, tgt), src) for (t, _), (tgt, src) in zip(done, targets)]
        write_parquet(stream_frame(done, streams) if done else pl.DataFrame(), stream_out)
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

