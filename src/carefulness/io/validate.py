"""Checks every reader's samples pass before they become a :class:`~carefulness.trial.Trial`.

A reader produces :class:`Samples` (SI units, NaN for untracked frames) and
the 1-based file line of each sample where the format has lines; the checks
here then name the line (or the frame, for binary formats) of a problem.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from carefulness.errors import LogFormatError

#: Largest tolerated deviation of a rotation quaternion's norm from 1.
QUATERNION_NORM_TOL = 1e-2


@dataclass
class Samples:
    """A reader's output, before validation.

    Attributes:
        t: sample times [s], shape (N,).
        position: tracked point [m], shape (N, 3), capture frame; NaN rows untracked.
        orientation: quaternions (x, y, z, w), shape (N, 4), or None.
        frame: capture frame index per sample, shape (N,), int64.
        rate_hz: nominal rate [Hz].
        body: tracked rigid body or marker name.
        source_format: ``motive-csv``, ``legacy-csv`` or ``c3d``.
        length_unit: the source's length unit before conversion (``m``, ``cm``, ``mm``).
        meta: header facts as strings.
        lines: 1-based file line of each sample, shape (N,), or None (binary formats).
    """

    t: np.ndarray
    position: np.ndarray
    orientation: np.ndarray | None
    frame: np.ndarray
    rate_hz: float
    body: str
    source_format: str
    length_unit: str = "m"
    meta: dict[str, str] = field(default_factory=dict)
    lines: np.ndarray | None = None


def _where(s: Samples, i: int) -> tuple[int | None, str]:
    """(line, text) locating sample ``i``: a line number, else its frame in the text."""
    if s.lines is not None:
        return int(s.lines[i]), ""
    return None, f" at frame {int(s.frame[i])}"


def mark_untracked(position: np.ndarray, orientation: np.ndarray | None) -> None:
    """In place: a row with any NaN coordinate becomes all NaN (untracked)."""
    position[np.isnan(position).any(axis=1)] = np.nan
    if orientation is not None:
        orientation[np.isnan(orientation).any(axis=1)] = np.nan


def check_samples(s: Samples, path: str | Path, *, max_gap_s: float = 0.25, min_samples: int = 24) -> None:
    """Raise :class:`LogFormatError` unless the samples make a trial.

    Checks: finite, strictly increasing time stamps; finite positions where
    tracked; unit quaternions; at least ``min_samples`` tracked samples; no
    run of untracked (or missing) samples between two tracked ones longer
    than ``max_gap_s`` seconds. Leading and trailing untracked runs are kept
    (segmentation is kinematics' job).
    """
    n = s.t.shape[0]
    if n == 0:
        raise LogFormatError(path, "no samples")
    if not (np.isfinite(s.rate_hz) and s.rate_hz > 0):
        raise LogFormatError(path, f"frame rate {s.rate_hz!r} Hz is not a positive number")
    _check_time(s, path)
    inf = np.flatnonzero(np.isinf(s.position).any(axis=1))
    if inf.size:
        line, at = _where(s, int(inf[0]))
        raise LogFormatError(path, f"infinite position value{at}", line=line)
    _check_quaternions(s, path)
    valid = np.isfinite(s.position).all(axis=1)
    n_valid = int(valid.sum())
    if n_valid < min_samples:
        raise LogFormatError(
            path,
            f"too few tracked samples of '{s.body}': {n_valid} of {n} rows "
            f"(a trial needs at least min_samples = {min_samples})",
        )
    _check_gaps(s, path, valid, max_gap_s)


def _check_time(s: Samples, path: str | Path) -> None:
    bad = np.flatnonzero(~np.isfinite(s.t))
    if bad.size:
        line, at = _where(s, int(bad[0]))
        raise LogFormatError(path, f"time stamp is empty or not finite{at}", line=line)
    dt = np.diff(s.t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        line, at = _where(s, i)
        prev, _ = _where(s, i - 1)
        before = f"line {prev}" if prev is not None else "the previous sample"
        if dt[i - 1] == 0:
            why = f"duplicated time stamp {s.t[i]:.6f} s{at} (same as on {before}); time stamps must increase"
        else:
            why = (f"time goes backwards{at}: {s.t[i]:.6f} s after {s.t[i - 1]:.6f} s on {before}; "
                   "time stamps must increase")
        raise LogFormatError(path, why, line=line)


def _check_quaternions(s: Samples, path: str | Path) -> None:
    if s.orientation is None:
        return
    q = s.orientation
    if np.isinf(q).any():
        i = int(np.flatnonzero(np.isinf(q).any(axis=1))[0])
        line, at = _where(s, i)
        raise LogFormatError(path, f"infinite rotation value{at}", line=line)
    norm = np.sqrt(np.sum(q * q, axis=1))
    bad = np.flatnonzero(np.isfinite(norm) & (np.abs(norm - 1.0) > QUATERNION_NORM_TOL))
    if bad.size:
        i = int(bad[0])
        line, at = _where(s, i)
        raise LogFormatError(path, f"rotation is not a unit quaternion (norm {norm[i]:.4f}){at}", line=line)


def _check_gaps(s: Samples, path: str | Path, valid: np.ndarray, max_gap_s: float) -> None:
    idx = np.flatnonzero(valid)
    if idx.size < 2:
        return
    gap = np.diff(s.t[idx]) - 1.0 / s.rate_hz
    bad = np.flatnonzero(gap > max_gap_s + 1e-9)
    if not bad.size:
        return
    k = int(bad[0])
    a, b = int(idx[k]), int(idx[k + 1])
    first = a + 1 if b > a + 1 else b
    line, at = _where(s, first)
    span = f" (lines {int(s.lines[a + 1])}-{int(s.lines[b - 1])})" if s.lines is not None and b > a + 1 else at
    raise LogFormatError(
        path,
        f"gap of {gap[k]:.3f} s in the tracking of '{s.body}' between {s.t[a]:.3f} s and {s.t[b]:.3f} s"
        f"{span}, longer than max_gap_s = {max_gap_s:g} s",
        line=line,
    )
