"""OptiTrack Motive CSV export (format 1.2x) reader.

Layout: line 1 holds ``key,value`` pairs (``Format Version,1.21,Take Name,...,
Capture Frame Rate,120.000000,...,Rotation Type,Quaternion,Length Units,Meters``),
then a blank line, then header rows giving for every column its type
(``Rigid Body``, ``Rigid Body Marker``, ``Marker``), name, ID and kind
(``Rotation``, ``Position``, ...), then ``Frame,Time (Seconds),X,Y,Z,W,...``,
then one row per frame. Newer exports label the type/name/ID rows in column 2
(``,Type,``, ``,Name,``, ``,ID,``); older ones leave it empty. Untracked
values are empty fields. Positions are converted to metres; rotations stay
quaternions ``(x, y, z, w)`` in the capture (global) frame.
"""

from __future__ import annotations

import csv
import math
import unicodedata
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from carefulness.io.csvblock import parse_block
from carefulness.errors import LogFormatError
from carefulness.io.validate import Samples, mark_untracked

FORMAT = "motive-csv"
#: Length Units value -> (factor to metres, short unit name).
LENGTH_UNITS: dict[str, tuple[float, str]] = {
    "meters": (1.0, "m"),
    "centimeters": (0.01, "cm"),
    "millimeters": (0.001, "mm"),
}
#: Most header lines looked at before giving up on finding the ``Frame,Time`` row.
MAX_HEADER_LINES = 32
_LABELS = {"type": "type", "name": "name", "id": "id"}


@dataclass
class MotiveHeader:
    """The parsed header of a Motive CSV export.

    ``types``, ``names``, ``ids``, ``kinds`` and ``axes`` have one entry per
    column of the data rows; ``name_line`` is the 1-based line of the names.
    """

    info: dict[str, str]
    types: list[str]
    names: list[str]
    ids: list[str]
    kinds: list[str]
    axes: list[str]
    name_line: int
    n_lines: int
    data_offset: int
    encoding: str
    meta: dict[str, str] = field(default_factory=dict)

    def bodies(self, kind: str) -> list[str]:
        """Distinct names of the columns of a type (e.g. ``Rigid Body``), in file order."""
        return list(dict.fromkeys(n for t, n in zip(self.types, self.names) if t == kind and n))


def _norm(s: str) -> str:
    return unicodedata.normalize("NFC", s.strip())


def _decode(raw: bytes) -> tuple[str, str]:
    """Header text and its encoding (UTF-8, else Windows-1252 as Motive on Windows writes)."""
    try:
        return raw.decode("utf-8"), "utf-8"
    except UnicodeDecodeError:
        return raw.decode("cp1252", "replace"), "cp1252"


def _fields(text: str, path: str | Path, line: int) -> list[str]:
    try:
        rows = list(csv.reader([text], strict=True))
    except csv.Error as exc:
        raise LogFormatError(path, f"header row cannot be split into fields ({exc})", line=line) from None
    return [_norm(f) for f in rows[0]] if rows else []


def _snake(key: str) -> str:
    return "_".join("".join(c if c.isalnum() else " " for c in key.lower()).split())


def _header_lines(data: bytes, path: str | Path) -> tuple[list[bytes], int]:
    """The raw header lines up to and including the ``Frame,...`` row, and the data offset."""
    lines: list[bytes] = []
    pos = 0
    while len(lines) < MAX_HEADER_LINES:
        end = data.find(b"\n", pos)
        raw = data[pos:] if end < 0 else data[pos:end]
        lines.append(raw.rstrip(b"\r"))
        pos = len(data) if end < 0 else end + 1
        if raw.startswith(b"Frame,") or raw.startswith(b"Frame\r") or raw == b"Frame":
            return lines, pos
        if end < 0:
            if not raw and len(lines) > 1:
                lines.pop()  # the file ends with a newline: no further line
            break
    raise LogFormatError(
        path,
        f"not a complete Motive header: no 'Frame,Time' row in the first {len(lines)} lines "
        "(expected line 1 'Format Version,...', a blank line, the Type/Name/ID/Position rows, "
        "then 'Frame,Time (Seconds),X,Y,Z,...')",
        line=len(lines),
    )


def parse_header(data: bytes, path: str | Path) -> MotiveHeader:
    """Parse a Motive export's header from the file's bytes.

    Raises:
        LogFormatError: line 1 is not a Motive header, a required entry
            (frame rate, length units) is missing or unknown, or the column
            rows are missing or disagree in length.
    """
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    raw_lines, offset = _header_lines(data, path)
    text, encoding = _decode(b"\n".join(raw_lines))
    lines = text.split("\n")
    first = _fields(lines[0], path, 1)
    if not first or first[0] != "Format Version":
        raise LogFormatError(path, "not a Motive export: line 1 does not start with 'Format Version'", line=1)
    info = {first[i]: first[i + 1] if i + 1 < len(first) else "" for i in range(0, len(first), 2) if first[i]}
    rows = _column_rows(lines, path)
    axes = _fields(lines[-1], path, len(lines))
    if len(axes) < 2 or not axes[1].startswith("Time"):
        raise LogFormatError(path, "the 'Frame' row's second column is not 'Time'", line=len(lines))
    for key, (line, vals) in rows.items():
        if len(vals) != len(axes):
            raise LogFormatError(
                path, f"the {key} row has {len(vals)} fields where the 'Frame,Time' row has {len(axes)}", line=line)
    ids = rows["id"][1] if "id" in rows else [""] * len(axes)
    head = MotiveHeader(info=info, types=rows["type"][1], names=rows["name"][1], ids=ids,
                        kinds=rows["kind"][1], axes=axes, name_line=rows["name"][0],
                        n_lines=len(lines), data_offset=offset, encoding=encoding)
    head.meta = {_snake(k): v for k, v in info.items()}
    head.meta["header_encoding"] = encoding
    return head


def _column_rows(lines: list[str], path: str | Path) -> dict[str, tuple[int, list[str]]]:
    """The type, name, (ID) and kind rows between line 1 and the ``Frame`` row, by role."""
    labelled: dict[str, tuple[int, list[str]]] = {}
    plain: list[tuple[int, list[str]]] = []
    for i, text in enumerate(lines[1:-1], start=2):
        if not text.strip().strip(","):
            continue
        vals = _fields(text, path, i)
        label = vals[1].lower() if len(vals) > 1 and not vals[0] else ""
        if label in _LABELS:
            labelled[_LABELS[label]] = (i, vals)
        elif len(vals) > 1 and not vals[0] and not vals[1]:
            plain.append((i, vals))
        else:
            raise LogFormatError(path, f"unexpected header row {text[:40]!r} in a Motive export", line=i)
    if labelled:
        roles = ["kind"]
    else:
        roles = {4: ["type", "name", "id", "kind"], 3: ["type", "name", "kind"]}.get(len(plain), [])
    if len(plain) != len(roles) or ("type" not in labelled and "type" not in roles) or \
            ("name" not in labelled and "name" not in roles):
        raise LogFormatError(
            path,
            "not a Motive header: expected the Type, Name, ID and Position/Rotation rows between "
            "line 1 and the 'Frame,Time' row",
            line=len(lines),
        )
    rows = dict(labelled)
    rows.update({role: row for role, row in zip(roles, plain)})
    return rows


def _rate(info: dict[str, str], path: str | Path) -> float:
    key = "Export Frame Rate" if "Export Frame Rate" in info else "Capture Frame Rate"
    if key not in info:
        raise LogFormatError(path, "line 1 has no 'Capture Frame Rate'", line=1)
    try:
        rate = float(info[key])
    except ValueError:
        rate = math.nan
    if not (math.isfinite(rate) and rate > 0):
        raise LogFormatError(path, f"{key} {info[key]!r} is not a positive number", line=1)
    return rate


def _unit(info: dict[str, str], path: str | Path) -> tuple[float, str]:
    if "Length Units" not in info:
        raise LogFormatError(path, "line 1 has no 'Length Units' (expected Meters or Millimeters)", line=1)
    unit = LENGTH_UNITS.get(info["Length Units"].strip().lower())
    if unit is None:
        raise LogFormatError(
            path, f"unknown length unit {info['Length Units']!r} (expected Meters, Centimeters or Millimeters)",
            line=1)
    return unit


def select_columns(head: MotiveHeader, body: str, path: str | Path) -> tuple[list[int], list[int] | None, str]:
    """Column indices of ``body``: position X,Y,Z, rotation X,Y,Z,W (or None) and its type.

    A rigid body of that name is preferred; else a marker (``Marker``, then
    ``Rigid Body Marker``) of exactly that name, which has no rotation.

    Raises:
        LogFormatError: no such body; the message lists the bodies that exist.
    """
    want = _norm(body)
    for kind in ("Rigid Body", "Marker", "Rigid Body Marker"):
        cols = [i for i, (t, n) in enumerate(zip(head.types, head.names)) if t == kind and n == want]
        if not cols:
            continue
        pos = _axes(head, cols, "Position", "XYZ", path, want)
        rot = None
        if kind == "Rigid Body" and head.info.get("Rotation Type", "").lower() == "quaternion":
            rot = _axes(head, cols, "Rotation", "XYZW", path, want)
        return pos, rot, kind
    listing = "; ".join(
        f"{label}: " + (", ".join(repr(n) for n in names[:20]) + (" ..." if len(names) > 20 else "") or "none")
        for label, names in (("rigid bodies", head.bodies("Rigid Body")), ("markers", head.bodies("Marker")))
    )
    raise LogFormatError(path, f"no rigid body or marker named {body!r} ({listing})", line=head.name_line)


def _axes(head: MotiveHeader, cols: list[int], kind: str, axes: str, path: str | Path, body: str) -> list[int]:
    found: dict[str, int] = {}
    for i in cols:
        if head.kinds[i] == kind and head.axes[i] in axes:
            if head.axes[i] in found:
                raise LogFormatError(path, f"{body!r} has two {kind} {head.axes[i]} columns "
                                     f"({found[head.axes[i]] + 1} and {i + 1})", line=head.name_line)
            found[head.axes[i]] = i
    missing = [a for a in axes if a not in found]
    if missing:
        raise LogFormatError(path, f"{body!r} has no {kind} {'/'.join(missing)} column", line=head.name_line)
    return [found[a] for a in axes]


def parse_motive(data: bytes, path: str | Path, *, body: str) -> Samples:
    """Read ``body`` from the bytes of a Motive CSV export, in metres and seconds.

    The rate is the header's export (else capture) frame rate. Untracked
    frames (empty fields) are NaN rows. Not yet validated: see
    :func:`carefulness.io.validate.check_samples`.
    """
    head = parse_header(data, path)
    rate = _rate(head.info, path)
    scale, unit = _unit(head.info, path)
    pos_cols, rot_cols, kind = select_columns(head, body, path)
    offset = head.data_offset + (3 if data.startswith(b"\xef\xbb\xbf") else 0)
    columns = [0, 1, *pos_cols, *(rot_cols or [])]
    names = [f"{t} {n} {k} {a}".strip() if t else a for t, n, k, a in
             zip(head.types, head.names, head.kinds, head.axes)]
    first_line = head.n_lines + 1
    values = parse_block(data, path, first_line=first_line, n_fields=len(head.axes), columns=columns,
                         names=names, offset=offset, skip_lines=head.n_lines)
    lines = np.arange(first_line, first_line + values.shape[0], dtype=np.int64)
    frame = _frames(values[:, 0], lines, path)
    position = values[:, 2:5] * scale
    orientation = np.ascontiguousarray(values[:, 5:9]) if rot_cols else None
    mark_untracked(position, orientation)
    meta = dict(head.meta)
    meta["body_type"] = kind
    return Samples(t=values[:, 1].copy(), position=position, orientation=orientation, frame=frame,
                   rate_hz=rate, body=_norm(body), source_format=FORMAT, length_unit=unit, meta=meta,
                   lines=lines)


def _frames(col: np.ndarray, lines: np.ndarray, path: str | Path) -> np.ndarray:
    """The Frame column as int64; empty or non-integer values are errors."""
    bad = np.flatnonzero(~np.isfinite(col) | (np.abs(col) > 2.0**53))
    if bad.size:
        raise LogFormatError(path, "Frame field is empty or out of range", line=int(lines[bad[0]]))
    bad = np.flatnonzero(col != np.round(col))
    if bad.size:
        raise LogFormatError(path, f"Frame value {col[bad[0]]!r} is not an integer", line=int(lines[bad[0]]))
    return col.astype(np.int64)
