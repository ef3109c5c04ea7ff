"""C3D marker file reader (via ezc3d).

The marker is chosen by its POINT:LABELS label; coordinates are converted
from POINT:UNITS (usually ``mm``; C3D's default when the parameter is empty)
to metres; the rate is the header's point rate. A sample with a negative
residual, or exactly (0, 0, 0), is untracked (NaN). ``t`` is time since the
first frame [s]; ``frame`` is the C3D frame number.

ezc3d is a C++ library that can crash the interpreter on a malformed file.
The file's structure (header, parameter records, data section size) is
checked here first, and ezc3d then reads the file in a forked child process,
so that a crash or a hang on a malformed file is a LogFormatError, not the
end of the run.
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import struct
import time
from pathlib import Path
from typing import Any

import numpy as np

from carefulness.errors import LogFormatError
from carefulness.io.validate import Samples

FORMAT = "c3d"
BLOCK = 512
#: POINT:UNITS -> (factor to metres, unit name).
UNITS: dict[str, tuple[float, str]] = {"mm": (1e-3, "mm"), "cm": (1e-2, "cm"), "m": (1.0, "m")}
_PROCESSORS = {84: "<", 85: "<", 86: ">"}  # Intel, DEC, MIPS (SGI)
_PARAM_TYPES = {-1, 1, 2, 4}
#: Longest time ezc3d may take on one file [s] before it is taken as hung.
LOAD_TIMEOUT_S = 60.0


def _float(raw: bytes, processor: int) -> float:
    """A 4-byte C3D float in the file's processor format (DEC floats are word-swapped, scaled by 4)."""
    if processor == 85:
        return struct.unpack("<f", raw[2:4] + raw[0:2])[0] / 4.0
    return struct.unpack(_PROCESSORS[processor] + "f", raw)[0]


def _walk_parameters(data: bytes, start: int, end: int, endian: str, path: str | Path) -> dict[str, tuple[int, bytes]]:
    """Check every group/parameter record of the parameter section; return ``{GROUP:NAME: (type, data)}``."""
    groups: dict[int, str] = {}
    params: dict[int, list[tuple[str, int, bytes]]] = {}
    pos = start + 4
    while pos + 2 <= end:
        n_chars, gid = struct.unpack_from("bb", data, pos)
        if n_chars == 0 or gid == 0:
            break
        name_end = pos + 2 + abs(n_chars)
        if name_end + 2 > end:
            raise LogFormatError(path, f"malformed C3D parameter record at byte {pos} (runs past the section)")
        name = data[pos + 2:name_end].decode("latin-1").strip().upper()
        (step,) = struct.unpack_from(endian + "h", data, name_end)
        nxt = name_end + step
        if step != 0 and not name_end < nxt <= end:
            raise LogFormatError(path, f"malformed C3D parameter record {name!r} (bad offset to the next record)")
        rec_end = end if step == 0 else nxt
        p = name_end + 2
        if gid < 0:
            groups[-gid] = name
        else:
            if p + 2 > rec_end:
                raise LogFormatError(path, f"malformed C3D parameter {name!r} (record too short)")
            ptype, ndims = struct.unpack_from("bB", data, p)
            if ptype not in _PARAM_TYPES or ndims > 7 or p + 2 + ndims > rec_end:
                raise LogFormatError(path, f"malformed C3D parameter {name!r} (type {ptype}, {ndims} dimensions)")
            dims = data[p + 2:p + 2 + ndims]
            size = abs(ptype) * int(np.prod(list(dims), dtype=np.int64))
            vstart = p + 2 + ndims
            if vstart + size + 1 > rec_end:
                raise LogFormatError(path, f"malformed C3D parameter {name!r} (its values run past the record)")
            desc = data[vstart + size]
            if vstart + size + 1 + desc > rec_end:
                raise LogFormatError(path, f"malformed C3D parameter {name!r} (description runs past the record)")
            params.setdefault(gid, []).append((name, ptype, data[vstart:vstart + size]))
        if step == 0:
            break
        pos = nxt
    out: dict[str, tuple[int, bytes]] = {}
    for gid, plist in params.items():
        if gid not in groups:
            raise LogFormatError(path, f"malformed C3D parameters: parameter of an undefined group {gid}")
        for name, ptype, raw in plist:
            out[f"{groups[gid]}:{name}"] = (ptype, raw)
    return out


def check_structure(data: bytes, path: str | Path) -> None:
    """Refuse a C3D whose header, parameter section or data size is inconsistent.

    Raises:
        LogFormatError: naming what is inconsistent (e.g. a truncated file).
    """
    if len(data) < BLOCK:
        raise LogFormatError(path, f"too short for a C3D file ({len(data)} bytes; the header alone is 512)")
    pblock = data[0]
    pstart = (pblock - 1) * BLOCK
    if pblock < 2 or pstart + 4 > len(data):
        raise LogFormatError(path, f"C3D parameter section pointer {pblock} is outside the file")
    n_blocks, processor = data[pstart + 2], data[pstart + 3]
    if processor not in _PROCESSORS:
        raise LogFormatError(path, f"unknown C3D processor type {processor} (expected 84, 85 or 86)")
    endian = _PROCESSORS[processor]
    pend = pstart + n_blocks * BLOCK
    if n_blocks == 0 or pend > len(data):
        raise LogFormatError(path, "C3D parameter section runs past the end of the file (truncated?)")
    params = _walk_parameters(data, pstart, pend, endian, path)
    n_points, n_analog, first, last = struct.unpack_from(endian + "HHHH", data, 2)
    scale = _float(data[12:16], processor)
    (data_block,) = struct.unpack_from(endian + "H", data, 16)
    if not np.isfinite(scale):
        raise LogFormatError(path, "C3D header scale factor is not a number")
    n_frames = last - first + 1
    frames_param = params.get("POINT:FRAMES")
    if frames_param and frames_param[0] == 2 and len(frames_param[1]) >= 2:
        n_frames = max(n_frames, struct.unpack_from(endian + "H", frames_param[1])[0])
    if n_frames < 0 or data_block < 2 or (data_block - 1) * BLOCK < pend:
        raise LogFormatError(path, f"C3D header is inconsistent (frames {first}-{last}, data block {data_block})")
    word = 4 if scale < 0 else 2
    need = (data_block - 1) * BLOCK + n_frames * (4 * n_points + n_analog) * word
    if need > len(data):
        raise LogFormatError(path, f"C3D file is truncated: its header describes {need} bytes, the file has {len(data)}")


def parse_c3d(data: bytes, path: str | Path, *, body: str) -> Samples:
    """Read marker ``body`` from a C3D file into samples [s, m] (not yet validated).

    ``data`` are the file's bytes (structure-checked before ezc3d reads ``path``).

    Raises:
        LogFormatError: malformed file, unknown unit, no marker of that label.
    """
    check_structure(data, path)
    got = load_isolated(path)
    labels, units, rate, first = got["labels"], got["units"], got["rate"], got["first"]
    points, residuals = got["points"], got["residuals"]
    unit = (str(units[0]).strip().lower() if len(units) else "") or "mm"
    if unit not in UNITS:
        raise LogFormatError(path, f"unknown POINT:UNITS {unit!r} (expected mm, cm or m)")
    scale, unit_name = UNITS[unit]
    idx = _marker_index(labels, body, path)
    if idx >= points.shape[1]:
        raise LogFormatError(path, f"marker {body!r} is labelled but has no data (POINT:USED = {points.shape[1]})")
    xyz = points[:3, idx, :].T * scale
    res = residuals[0, idx, :] if residuals.shape[1:] == points.shape[1:] else np.zeros(xyz.shape[0])
    untracked = (res < 0) | (xyz == 0).all(axis=1) | ~np.isfinite(xyz).all(axis=1)
    xyz[untracked] = np.nan
    n = xyz.shape[0]
    frame = first + np.arange(n, dtype=np.int64)
    if not (np.isfinite(rate) and rate > 0):
        raise LogFormatError(path, f"C3D point rate {rate!r} Hz is not a positive number")
    meta = {"first_frame": str(first), "point_units": unit, "labels": ",".join(labels)}
    return Samples(t=np.arange(n) / rate, position=np.ascontiguousarray(xyz), orientation=None, frame=frame,
                   rate_hz=rate, body=body, source_format=FORMAT, length_unit=unit_name, meta=meta, lines=None)


def _load(path: str | Path) -> dict[str, Any]:
    """Labels, units, rate, first frame, points (4, n, N) and residuals (1, n, N) of a C3D, via ezc3d."""
    import ezc3d

    c = ezc3d.c3d(str(path), extract_forceplat_data=False)
    point = c["parameters"]["POINT"]
    return {
        "labels": [str(v).strip() for v in point["LABELS"]["value"]],
        "units": [str(v) for v in point.get("UNITS", {}).get("value", [])],
        "rate": float(c["header"]["points"]["frame_rate"]),
        "first": int(c["header"]["points"]["first_frame"]),
        "points": np.asarray(c["data"]["points"], dtype=np.float64),
        "residuals": np.asarray(c["data"]["meta_points"]["residuals"], dtype=np.float64),
    }


def load_isolated(path: str | Path, timeout_s: float = LOAD_TIMEOUT_S) -> dict[str, Any]:
    """:func:`_load` in a forked child process, so that a crash or hang inside ezc3d is a LogFormatError.

    Falls back to loading in-process where ``os.fork`` does not exist.
    """
    if not hasattr(os, "fork"):
        try:
            return _load(path)
        except Exception as exc:  # noqa: BLE001 - ezc3d raises several types; all are bad content
            raise LogFormatError(path, f"ezc3d cannot read this C3D file ({type(exc).__name__}: {exc})") from None
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: load, send the result, exit without any cleanup of the parent's state
        try:
            os.close(r)
            try:
                payload: tuple[str, Any] = ("ok", _load(path))
            except BaseException as exc:  # noqa: BLE001
                payload = ("error", f"{type(exc).__name__}: {exc}")
            with os.fdopen(w, "wb") as fh:
                fh.write(pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL))
        finally:
            os._exit(0)
    os.close(w)
    chunks = []
    deadline = time.monotonic() + timeout_s
    with os.fdopen(r, "rb", buffering=0) as fh:
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fh], [], [], left)[0]:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                raise LogFormatError(path, f"ezc3d did not finish reading this C3D file within {timeout_s:g} s")
            chunk = fh.read(1 << 20)
            if not chunk:
                break
            chunks.append(chunk)
    _, status = os.waitpid(pid, 0)
    raw = b"".join(chunks)
    if not raw:
        how = f"signal {os.WTERMSIG(status)}" if os.WIFSIGNALED(status) else f"exit status {os.WEXITSTATUS(status)}"
        raise LogFormatError(path, f"ezc3d crashed reading this C3D file ({how}); the file is malformed")
    kind, value = pickle.loads(raw)
    if kind != "ok":
        raise LogFormatError(path, f"ezc3d cannot read this C3D file ({value})")
    return value


def _marker_index(labels: list[str], body: str, path: str | Path) -> int:
    """Index of the marker labelled ``body`` (or, if unique, ``<subject>:body``)."""
    if body in labels:
        return labels.index(body)
    suffixed = [i for i, s in enumerate(labels) if s.rsplit(":", 1)[-1] == body]
    if len(suffixed) == 1:
        return suffixed[0]
    shown = ", ".join(repr(s) for s in labels[:30]) + (" ..." if len(labels) > 30 else "")
    raise LogFormatError(path, f"no marker labelled {body!r} (markers: {shown or 'none'})")
