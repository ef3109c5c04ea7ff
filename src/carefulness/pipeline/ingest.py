"""Ingest (``workflow/rules/ingest.smk``): every log file of a participant -> one MCAP trial log each."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from carefulness.config import conditions, get
from carefulness.errors import LogFormatError, StageError
from carefulness.io import mcap, read_trial
from carefulness.io.layout import discover_trials, identity_from_path, read_participants
from carefulness.io.validate import Plausibility
from carefulness.pipeline.manifest import ManifestRow, reject, write_manifest

__all__ = ["ingest_participant", "participant_row", "plausibility_limits", "reader_limits"]


def plausibility_limits(cfg: dict[str, Any]) -> Plausibility:
    """The limits of what a human arm in a capture volume does, from the config's ``ingest`` section."""
    return Plausibility(
        max_abs_position_m=float(get(cfg, "ingest.max_abs_position_m")),
        max_speed_m_s=float(get(cfg, "ingest.max_speed_m_s")),
        max_accel_m_s2=float(get(cfg, "ingest.max_accel_m_s2")),
        baseline_s=float(get(cfg, "ingest.plausibility_baseline_s")),
        window_s=float(get(cfg, "ingest.plausibility_window_s")),
    )


def reader_limits(cfg: dict[str, Any]) -> dict[str, Any]:
    """The readers' validation bounds from the config's ``ingest`` section (keyword arguments of read_trial)."""
    return {
        "max_gap_s": float(get(cfg, "ingest.max_gap_s")),
        "min_samples": int(get(cfg, "ingest.min_samples")),
        "max_file_mb": float(get(cfg, "ingest.max_file_mb")),
        "legacy_frame_column": str(get(cfg, "ingest.legacy_frame_column")),
        "plausibility": plausibility_limits(cfg),
    }


def participant_row(logs_root: Path, participant: str) -> dict[str, Any]:
    """The participant's row of ``<logs>/participants.tsv``."""
    tsv = logs_root / "participants.tsv"
    for row in read_participants(tsv):
        if row["participant"] == participant:
            return row
    raise LogFormatError(tsv, f"no row for participant {participant!r}; add one")


def ingest_participant(
    logs_root: str | Path,
    participant: str,
    cfg: dict[str, Any],
    out_dir: str | Path,
    manifest: str | Path,
    *,
    task: str | None = None,
    synthetic: bool | None = None,
) -> list[ManifestRow]:
    """Read every log file of one participant into ``<out_dir>/<object>/<condition>/<trial>.mcap``.

    ``task`` and ``synthetic`` default to the participant's row of
    ``participants.tsv`` (the workflow passes them, so editing another row
    does not rerun this participant).

    Returns (and writes to ``manifest``) one row per file: accepted with its
    MCAP path, or rejected with the reader's message.

    Raises:
        StageError: the participant's folder does not exist or holds no log file.
    """
    logs_root = Path(logs_root)
    folder = logs_root / participant
    if not folder.is_dir():
        raise StageError("no such participant folder (check --logs and the participant's name)", path=folder)
    files = discover_trials(logs_root, participant)
    if not files:
        raise StageError(f"no log files at {participant}/<object>/<condition>/<trial>.csv|c3d|txt", path=folder)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if task is None or synthetic is None:
        row = participant_row(logs_root, participant)
        task = row["task"] if task is None else task
        synthetic = bool(row.get("synthetic", False)) if synthetic is None else synthetic
    body = get(cfg, f"tasks.{task}.body")
    strict = bool(cfg.get("strict", False))
    limits = reader_limits(cfg)
    known = conditions(cfg)
    rows: list[ManifestRow] = []
    for path in files:
        rel = path.relative_to(logs_root).as_posix()
        ident = identity_from_path(path, logs_root)
        if ident is None:
            err = LogFormatError(path, "path does not follow <participant>/<object>/<condition>/<trial>.<ext>")
            rows.append(reject(ManifestRow(participant, "", "", path.stem, rel, "ingest", "rejected"), str(err),
                               strict=strict))
            continue
        base = ManifestRow(ident.participant, ident.object, ident.condition, ident.trial, rel, "ingest", "accepted")
        if ident.condition not in known:
            err = LogFormatError(path, f"unknown condition folder {ident.condition!r}; the known ones are "
                                       f"{', '.join(sorted(known))} (the conditions table of the config)")
            rows.append(reject(base, str(err), strict=strict))
            continue
        try:
            trial = read_trial(path, body=body, identity=ident, task=task, synthetic=synthetic,
                               label=known[ident.condition].label,
                               ros_topic=get(cfg, f"tasks.{task}").get("ros_topic"), **limits)
        except LogFormatError as err:
            rows.append(reject(base, str(err), strict=strict))
            continue
        # Store the path relative to the logs root, so the outputs do not
        # depend on where the logs folder is.
        trial = trial.with_(source_path=rel)
        out = out_dir / ident.object / ident.condition / f"{ident.trial}.mcap"
        try:
            mcap.write_trial(trial, out, raw=path.read_bytes(), raw_name=path.name)
        except ValueError as err:  # e.g. times an MCAP log cannot hold
            rows.append(reject(base, f"{path}: cannot be stored as an MCAP trial: {err}", strict=strict))
            continue
        # Relative to the manifest's folder, so the manifest does not depend on
        # where the results folder is.
        base.output = Path(os.path.relpath(out, Path(manifest).parent)).as_posix()
        rows.append(base)
    write_manifest(manifest, rows)
    return rows
