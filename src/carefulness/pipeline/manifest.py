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

from carefulness.errors import StrictModeError, TableError
from carefulness.io.tables import write_text
from carefulness.schema import MANIFEST_COLUMNS

__all__ = ["ManifestRow", "read_manifest", "reject", "write_manifest"]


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
