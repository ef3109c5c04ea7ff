"""Legacy per-trial CSV reader (the layout of the paper's own recordings).

No header; four fields per row, either ``t,x,y,z`` (time [s], position [m]) at
about 120 Hz, or ``frame,x,y,z`` where rows without a position have empty x,
y, z. The two are told apart by content: a first column of integers that step
by one or more is a frame column; anything else is time in seconds (rate from
the caller, else estimated from the median time step).

The ``frame`` column of the paper's own recordings counts *logger ticks*, not
capture frames: most rows carry no position, the ticks between two tracked
rows are irregular (1 to 71), yet the displacement from one tracked row to
the next is that of one 120 Hz capture frame. So by default
(``frame_column="ticks"``) the tracked rows are read as consecutive samples at
the capture rate (caller's, default 120 Hz) and the other rows are dropped;
``frame_column="capture"`` reads the column as capture frames instead
(``t = frame / rate``; rows without a position become untracked samples), for
labs whose frame column is the capture clock. Each trial's metadata says how
its clock was obtained (``clock``).

Commas are the separator; files separated by semicolons or tabs are accepted
too, and blanks around fields are ignored.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from carefulness.io.csvblock import parse_block
from carefulness.errors import LogFormatError
from carefulness.io.validate import Samples, mark_untracked

FORMAT = "legacy-csv"
#: Readings of a ``frame,x,y,z`` file's first column (see the module docstring).
FRAME_COLUMN_READINGS = ("ticks", "capture")
DEFAULT_RATE_HZ = 120.0
N_FIELDS = 4
#: Largest |time| [s] or |frame| accepted (beyond any real capture clock).
MAX_ABS_TIME = 1e11
_BLANKS = re.compile(rb"[ \t]*(,|\r?\n)[ \t]*")


def normalise(data: bytes) -> bytes:
    """Comma-separated bytes: BOM dropped, ``;`` or tab separators made commas, blanks around fields removed."""
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    first = data.split(b"\n", 1)[0]
    if b"," not in first:
        if b";" in first:
            data = data.replace(b";", b",")
        elif b"\t" in first:
            data = data.replace(b"\t", b",")
    if b" " in data or b"\t" in data:
        data = _BLANKS.sub(rb"\1", data)
        data = re.sub(rb"(?m)^[ \t]+", b"", data)
    return data


def is_frame_column(col: np.ndarray) -> bool:
    """True if a first column is a frame index: integer-valued, increasing by whole steps of at least 1."""
    if not np.isfinite(col).all() or not np.array_equal(col, np.round(col)):
        return False
    return col.size < 2 or bool(np.median(np.diff(col)) >= 1)


def parse_legacy(
    data: bytes, path: str | Path, *, body: str = "", rate_hz: float | None = None, frame_column: str = "ticks"
) -> Samples:
    """Read a legacy CSV's bytes into samples [s, m] (not yet validated).

    Args:
        data: the file's bytes.
        path: the file, for messages.
        body: name recorded as the tracked body (the file does not say).
        rate_hz: capture rate [Hz]; for ``frame,x,y,z`` files the capture
            rate (default 120 Hz), for ``t,x,y,z`` files the nominal rate
            (None: estimated from the time stamps).
        frame_column: how to read a ``frame,x,y,z`` file's first column:
            ``ticks`` (logger ticks: the tracked rows are consecutive samples)
            or ``capture`` (capture frames: ``t = frame / rate``).
    """
    if frame_column not in FRAME_COLUMN_READINGS:
        raise LogFormatError(path, f"frame_column {frame_column!r} is not one of {', '.join(FRAME_COLUMN_READINGS)}")
    block = normalise(data)
    values = parse_block(block, path, first_line=1, n_fields=N_FIELDS, columns=[0, 1, 2, 3],
                         names=["t or frame", "x", "y", "z"])
    lines = np.arange(1, values.shape[0] + 1, dtype=np.int64)
    col = values[:, 0]
    bad = np.flatnonzero(~np.isfinite(col) | (np.abs(col) > MAX_ABS_TIME))
    if bad.size:
        raise LogFormatError(path, "first field (time or frame) is empty or out of range", line=int(bad[0]) + 1)
    if rate_hz is not None and not (np.isfinite(rate_hz) and rate_hz > 0):
        raise LogFormatError(path, f"rate_hz {rate_hz!r} is not a positive number")
    meta: dict[str, str] = {}
    position = np.ascontiguousarray(values[:, 1:4])
    mark_untracked(position, None)
    if is_frame_column(col):
        rate = float(rate_hz) if rate_hz is not None else DEFAULT_RATE_HZ
        meta["layout"] = "frame,x,y,z"
        meta["rate_source"] = "given" if rate_hz is not None else "default"
        if frame_column == "ticks":
            tracked = np.flatnonzero(np.isfinite(position).all(axis=1))
            if tracked.size == 0:
                raise LogFormatError(path, f"no row of its {col.size} carries a position (x, y, z are empty)")
            ticks = col[tracked].astype(np.int64)
            position, lines = np.ascontiguousarray(position[tracked]), lines[tracked]
            frame = np.arange(tracked.size, dtype=np.int64)
            t = frame / rate
            meta["clock"] = (f"inferred: the {tracked.size} tracked rows (of {col.size}) read as consecutive "
                             f"{rate:g} Hz samples; the frame column counts logger ticks "
                             f"({int(ticks[0])} to {int(ticks[-1])})")
        else:
            frame = col.astype(np.int64)
            t = frame / rate
            meta["clock"] = f"frame column read as capture frames at {rate:g} Hz (t = frame / rate)"
    else:
        t = col.copy()
        rate = float(rate_hz) if rate_hz is not None else _estimate_rate(t)
        frame = np.rint((t - t[0]) * rate).astype(np.int64)
        meta["layout"] = "t,x,y,z"
        meta["rate_source"] = "given" if rate_hz is not None else "estimated from time stamps"
        meta["clock"] = "time column [s]"
    return Samples(t=t, position=position, orientation=None, frame=frame, rate_hz=rate, body=body,
                   source_format=FORMAT, length_unit="m", meta=meta, lines=lines)


def _estimate_rate(t: np.ndarray) -> float:
    """Nominal rate [Hz] from the time stamps (default 120 Hz if they do not tell).

    Each positive step is counted as a whole number of median steps (missing
    samples count as several), and the rate is steps / duration, which is
    insensitive to the rounding of the printed time stamps.
    """
    dt = np.diff(t)
    dt = dt[dt > 0]
    if dt.size == 0:
        return DEFAULT_RATE_HZ
    med = float(np.median(dt))
    steps = float(np.maximum(np.rint(dt / med), 1).sum())
    rate = steps / float(dt.sum())
    return float(f"{rate:.6g}") if np.isfinite(rate) and rate > 0 else DEFAULT_RATE_HZ
