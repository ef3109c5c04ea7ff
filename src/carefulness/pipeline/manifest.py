"""Stage manifests: one row per input file, accepted (with its output) or rejected (with the reason).

Manifests are TSV files with the columns :data:`carefulness.schema.MANIFEST_COLUMNS`,
written atomically in a stable order. ``results/ingest/rejected.tsv`` is the
union of every stage's rejected rows.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from carefulness.errors import StageError, StrictModeError, TableError
from carefulness.io.tables import write_text
from carefulness.schema import MANIFEST_COLUMNS

__all__ = [
    "NO_TRIALS",
    "ManifestRow",
    "check_trials",
    "read_manifest",
    "reject",
    "usable_trials",
    "write_manifest",
    "write_no_trials",
]

#: A per-participant output folder that holds this file is empty on purpose: every file of the participant
#: was rejected (it says so, and where the reasons are). The next stage may then take the folder's emptiness.
NO_TRIALS = "NO_TRIALS.txt"

TrialKey = tuple[str, str, str, str]


@dataclass
class ManifestRow:
    """One input file of a stage: ``status`` is ``accepted`` or ``rejected`` (then ``reason`` says why)."""

    participant: str
    object: str
    condition: str
    trial: str
    source: str
    stage: str
    status: str
    reason: str = ""
    output: str = ""

    @property
    def accepted(self) -> bool:
        return self.status == "accepted"

    def as_list(self) -> list[str]:
        """The row's fields as TSV-safe strings (tabs and line breaks become spaces)."""
        return [
            str(getattr(self, c)).replace("\t", " ").replace("\r", " ").replace("\n", " ") for c in MANIFEST_COLUMNS
        ]


def reject(row: ManifestRow, reason: str, *, strict: bool) -> ManifestRow:
    """Mark ``row`` rejected with ``reason``; in strict mode raise :class:`StrictModeError` instead."""
    if strict:
        raise StrictModeError(f"{reason} (strict: true makes every rejected file fatal)")
    row.status, row.reason = "rejected", reason
    return row


def write_manifest(path: str | Path, rows: Iterable[ManifestRow]) -> None:
    """Write manifest rows as TSV (header first), atomically, in a stable order."""
    buf = io.StringIO()
    w = csv.writer(buf, delimiter="\t", lineterminator="\n", quoting=csv.QUOTE_MINIMAL)
    w.writerow(MANIFEST_COLUMNS)
    for r in sorted(rows, key=lambda r: (r.participant, r.object, r.condition, r.trial, r.source, r.stage)):
        w.writerow(r.as_list())
    write_text(path, buf.getvalue())


def read_manifest(path: str | Path) -> list[ManifestRow]:
    """The rows of a manifest written by :func:`write_manifest`.

    Raises:
        TableError: missing, empty, or not a carefulness manifest.
    """
    path = Path(path)
    if not path.is_file():
        raise TableError("no such manifest" if not path.exists() else "not a file", path=path)
    with path.open(encoding="utf-8", newline="") as fh:
        r = csv.reader(fh, delimiter="\t")
        header = next(r, None)
        if header is None:
            raise TableError("empty file, not a carefulness manifest", path=path)
        if tuple(header) != MANIFEST_COLUMNS:
            raise TableError(f"not a carefulness manifest (header {header})", path=path, line=1)
        rows = []
        for line, fields in enumerate(r, start=2):
            if len(fields) != len(MANIFEST_COLUMNS):
                raise TableError(f"{len(fields)} fields, expected {len(MANIFEST_COLUMNS)}", path=path, line=line)
            rows.append(ManifestRow(*fields))
        return rows


def usable_trials(manifests: Iterable[str | Path]) -> tuple[int, set[TrialKey]]:
    """(number of files, trials accepted by every stage) from one participant's stage manifests.

    A file is usable when no manifest rejected it: with the ingest and the
    kinematics manifest, that is every trial the kinematics stage accepted.
    """
    rows = [r for m in manifests for r in read_manifest(m)]
    files = {r.source for r in rows}
    rejected = {r.source for r in rows if not r.accepted}
    usable = {(r.participant, r.object, r.condition, r.trial) for r in rows if r.source not in rejected}
    return len(files), usable


def _keys(keys: Iterable[TrialKey], n: int = 3) -> str:
    shown = ["/".join(k) for k in sorted(keys)]
    return ", ".join(shown[:n]) + (f" and {len(shown) - n} more" if len(shown) > n else "")


def check_trials(found: set[TrialKey], table: str | Path, manifests: list[Path] | None, action: str) -> None:
    """No empty success and nothing dropped: a stage's input trials are the trials its manifests accepted.

    Args:
        found: the trials in the stage's input ``table``.
        manifests: the participant's stage manifests (``--manifest``), or
            None (a stage run by hand on a table alone).
        action: what the stage does to the trials, for the message ("replay").

    Raises:
        StageError: ``found`` is empty and no manifest shows every file of
            the participant rejected; or it differs from the accepted trials.
    """
    if manifests is None:
        if not found:
            raise StageError(
                f"no trials in the table: nothing to {action} (an empty input is accepted only with the "
                "participant's manifests, --manifest, showing that every one of its files was rejected)",
                path=table)
        return
    n_files, usable = usable_trials(manifests)
    if n_files == 0:
        raise StageError(f"the manifest lists no file: nothing to {action}", path=manifests[0])
    if found != usable:
        missing, extra = usable - found, found - usable
        parts = []
        if missing:
            parts.append(f"lacks {len(missing)} accepted trial(s) ({_keys(missing)})")
        if extra:
            parts.append(f"holds {len(extra)} trial(s) no manifest accepted ({_keys(extra)})")
        raise StageError(f"{' and '.join(parts)}, by {', '.join(str(m) for m in manifests)}; rerun the stage "
                         "that wrote it", path=table)


def write_no_trials(folder: str | Path, manifests: list[Path]) -> Path:
    """Mark ``folder`` as empty on purpose (:data:`NO_TRIALS`), naming the manifests that rejected every file."""
    n_files, _ = usable_trials(manifests)
    path = Path(folder) / NO_TRIALS
    write_text(path, f"no trials: all {n_files} files of the participant were rejected; their reasons are in "
                     f"{', '.join(str(m) for m in manifests)} (and results/ingest/rejected.tsv)\n")
    return path
