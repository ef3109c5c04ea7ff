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


MCAP_MAGIC = b"\x89MCAP0\r\n"
SQLITE_MAGIC = b"SQLite format 3\x00"


def _mcap_profile(head: bytes) -> str | None:
    """The profile of an MCAP file's header record (opcode 0x01 right after the magic), or None if unreadable."""
    rec = head[len(MCAP_MAGIC):]
    if len(rec) < 13 or rec[0] != 0x01:
        return None
    n = int.from_bytes(rec[9:13], "little")
    if len(rec) < 13 + n:
        return None
    return rec[13:13 + n].decode("utf-8", "replace")


def sniff_bytes(head: bytes, path: str | Path = "<bytes>") -> str:
    """Format of a file from its first bytes: ``motive-csv``, ``legacy-csv``, ``c3d``, ``rosbag2-mcap`` or ``rosbag2-sqlite3``.

    C3D: byte 2 is 0x50 and byte 1 (the parameter block pointer) is a small
    number. ROS 2 bag, MCAP storage: the MCAP magic and a header whose profile
    is ``ros2``. ROS 2 bag, SQLite3 storage: the SQLite magic (the reader
    checks it is a bag). Motive: line 1 starts with ``Format Version``.
    Legacy: line 1 is a row of numeric (or empty) fields.

    Raises:
        LogFormatError: empty, or none of these.
    """
    if not head:
        raise LogFormatError(path, "file is empty")
    if head.startswith(MCAP_MAGIC):
        profile = _mcap_profile(head)
        if profile == "ros2":
            return "rosbag2-mcap"
        why = ("an MCAP file that is not a ROS 2 bag (its profile is "
               f"{profile!r}, not 'ros2'); a carefulness trial log belongs in results/, not in logs/"
               if profile is not None else "an MCAP file whose header cannot be read (truncated?)")
        raise LogFormatError(path, why)
    if head.startswith(SQLITE_MAGIC):
        return "rosbag2-sqlite3"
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
               "nor a legacy CSV (no header, rows t,x,y,z or frame,x,y,z) nor a C3D file nor a ROS 2 bag")
    raise LogFormatError(path, why, line=None if b"\0" in head[:512] else 1)


def _is_numeric_row(line: bytes) -> bool:
    """True if every field of a line is a number, empty, or a NaN/infinity literal."""
    fields = _FIELD_SPLIT.split(line) if _FIELD_SPLIT.search(line) else line.split()
    return all(not f.strip() or _NUMBER.fullmatch(f.strip()) or _NAN_INF.fullmatch(f.strip()) for f in fields)


def sniff_format(path: str | Path) -> str:
    """Format of the file at ``path`` (see :func:`sniff_bytes`; reads its first 4 KB).

    Raises:
        LogFormatError: unreadable, empty, or none of the three formats.
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(SNIFF_BYTES)
    except OSError as exc:
        raise LogFormatError(path, f"cannot read the file ({exc.strerror or exc})") from None
    return sniff_bytes(head, path)
