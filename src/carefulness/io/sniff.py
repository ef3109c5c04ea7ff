"""Format detection by content (not by file extension)."""

from __future__ import annotations

import re
from pathlib import Path

from carefulness.errors import LogFormatError

#: Bytes of a file's start that decide its format.
SNIFF_BYTES = 4096
_FIELD_SPLIT = re.compile(rb"[,;\t]")
_NUMBER = re.compile(rb"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NAN_INF = re.compile(rb"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)


def sniff_bytes(head: bytes, path: str | Path = "<bytes>") -> str:
    """Format of a file from its first bytes: ``motive-csv``, ``legacy-csv`` or ``c3d``.

    C3D: byte 2 is 0x50 and byte 1 (the parameter block pointer) is a small
    number. Motive: line 1 starts with ``Format Version``. Legacy: line 1 is a
    row of numeric (or empty) fields.

    Raises:
        LogFormatError: empty, or none of the three.
    """
    if not head:
        raise LogFormatError(path, "file is empty")
    if len(head) >= 2 and head[1] == 0x50 and 1 <= head[0] < 0x20:
        return "c3d"
    if head.startswith(b"\xef\xbb\xbf"):
        head = head[3:]
    if head.startswith(b"Format Version"):
        return "motive-csv"
    first = head.split(b"\n", 1)[0].rstrip(b"\r")
    if first.strip() and _is_numeric_row(first):
        return "legacy-csv"
    if b"\0" in head[:512]:
        why = "binary file that is not a C3D (its byte 2 is not 0x50)"
    elif not first.strip():
        why = "line 1 is blank; expected a Motive header ('Format Version,...') or a legacy row t,x,y,z / frame,x,y,z"
    else:
        text = first.decode("utf-8", "replace")
        text = text if len(text) <= 60 else text[:60] + "..."
        why = (f"unrecognised header {text!r}: neither a Motive CSV export (line 1 starting 'Format Version') "
               "nor a legacy CSV (no header, rows t,x,y,z or frame,x,y,z) nor a C3D file")
    raise LogFormatError(path, why, line=None if b"\0" in head[:512] else 1)


def _is_numeric_row(line: bytes) -> bool:
    """True if every field of a line is a number, empty, or a NaN/infinity literal."""
    fields = _FIELD_SPLIT.split(line) if _FIELD_SPLIT.search(line) else line.split()
    return all(not f.strip() or _NUMBER.fullmatch(f.strip()) or _NAN_INF.fullmatch(f.strip()) for f in fields)


def sniff_format(path: str | Path) -> str:
    """Format of the file at ``path``: ``motive-csv``, ``legacy-csv`` or ``c3d`` (reads its first 4 KB).

    Raises:
        LogFormatError: unreadable, empty, or none of the three formats.
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(SNIFF_BYTES)
    except OSError as exc:
        raise LogFormatError(path, f"cannot read the file ({exc.strerror or exc})") from None
    return sniff_bytes(head, path)
