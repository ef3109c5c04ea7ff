"""Checks every reader's samples pass before they become a :class:`~carefulness.trial.Trial`.

A reader produces :class:`Samples` (SI units, NaN for untracked frames) and
the 1-based file line of each sample where the format has lines; the checks
here then name the line (or the frame, for binary formats) of a problem.

Two kinds of check:

* :func:`check_samples`: the samples make a trial at all (time stamps,
  finite values, unit quaternions, enough samples, no long gap).
* :func:`check_plausible`: what the samples show is something a human arm in
  a capture volume can do (:class:`Plausibility`, the config's ``ingest``
  limits). Positions are checked sample by sample; speed and acceleration on
  robust statistics, so that a marker glitch (a single-frame jump of tens of
  centimetres, which the kinematics repairs) is not a rejection while a
  length unit or a frame rate the file does not state, which scales every
  sample, is.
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


# --------------------------------------------------------------------------- plausibility


@dataclass(frozen=True)
class Plausibility:
    """What a human arm in a capture volume can do: the limits of :func:`check_plausible` (config ``ingest``).

    Attributes:
        max_abs_position_m: every tracked coordinate lies within +-this of the
            capture frame's origin [m] (``ingest.max_abs_position_m``).
        max_speed_m_s: the sustained speed of the tracked point stays below
            this [m/s] (``ingest.max_speed_m_s``).
        max_accel_m_s2: the sustained acceleration magnitude stays below this
            [m/s^2] (``ingest.max_accel_m_s2``).
        baseline_s: speed and acceleration are finite differences over this
            time [s], not over one frame: capture noise does not grow with the
            frame rate (``ingest.plausibility_baseline_s``).
        window_s: "sustained" means the median over a window of this length
            [s]; a limit is broken where more than half of a window's values
            exceed it (``ingest.plausibility_window_s``).
    """

    max_abs_position_m: float
    max_speed_m_s: float
    max_accel_m_s2: float
    baseline_s: float
    window_s: float



@dataclass(frozen=True)
class Motion:
    """Speed and acceleration of the tracked samples over a baseline (see :func:`motion_over_baseline`).

    Attributes:
        index: the sample (row of :class:`Samples`) each value starts at, shape (M,).
        t: its time [s], shape (M,).
        speed: mean speed over the baseline [m/s], shape (M,).
        accel: acceleration magnitude over two baselines [m/s^2], shape (M,); NaN where they do not fit.
    """

    index: np.ndarray
    t: np.ndarray
    speed: np.ndarray
    accel: np.ndarray


def motion_over_baseline(s: Samples, baseline_s: float, valid: np.ndarray | None = None) -> Motion:
    """Speed and acceleration of the tracked samples, as finite differences over ``baseline_s`` seconds.

    From tracked sample ``i`` to the first tracked sample ``j`` at least
    ``baseline_s`` later, and on to ``k`` as much later again:
    ``speed_i = |p_j - p_i| / (t_j - t_i)`` and
    ``accel_i = |2 (v_jk - v_ij) / (t_k - t_i)|`` with the mean velocities
    ``v``. Untracked samples are skipped (a gap widens the baseline);
    ``valid`` (tracked rows), if given, saves finding them again.
    """
    if valid is None:
        valid = np.isfinite(s.position).all(axis=1)
    idx = np.flatnonzero(valid)
    t = s.t[idx]
    p = s.position[idx]
    n = idx.size
    j = np.searchsorted(t, t + baseline_s * (1 - 1e-9), side="left")
    m = int(np.count_nonzero(j < n))  # j is non-decreasing: the first m samples have a partner
    if m == 0:
        empty = np.zeros(0)
        return Motion(idx[:0], empty, empty, empty)
    j = j[:m]
    v = (p[j] - p[:m]) / (t[j] - t[:m])[:, None]
    speed = np.sqrt(np.einsum("ij,ij->i", v, v))
    accel = np.full(m, np.nan)
    ok = j < m  # the second baseline starts where the first ended
    if ok.any():
        i2 = np.flatnonzero(ok)
        j2 = j[i2]
        k2 = j[j2]
        a = 2.0 * (v[j2] - v[i2]) / (t[k2] - t[i2])[:, None]
        accel[i2] = np.sqrt(np.einsum("ij,ij->i", a, a))
    return Motion(idx[:m], t[:m], speed, accel)


def sustained_excess(t: np.ndarray, values: np.ndarray, limit: float, window_s: float) -> tuple[int, float] | None:
    """The window in which more than half the values exceed ``limit`` by most: (its start, its median), or None.

    Windows are ``[t_i, t_i + window_s)`` that end within the values' span
    (a recording shorter than a window is one window); NaN values do not
    count. A value above the limit for a few frames (a marker glitch) never
    makes half of a window that holds many more samples than that.
    """
    ok = np.isfinite(values)
    if not ok.any():
        return None
    over = ok & (values > limit)
    if not over.any():
        return None
    cs_over = np.concatenate([[0], np.cumsum(over)])
    cs_ok = np.concatenate([[0], np.cumsum(ok)])
    # Only whole windows: the last few values alone would be no median (a recording shorter than
    # one window is one window).
    tf = t[ok]
    whole = np.flatnonzero(t + window_s <= tf[-1] + 1e-9)
    start = whole if whole.size else np.flatnonzero(ok)[:1]
    end = np.searchsorted(t, t[start] + window_s, side="left") if whole.size else np.array([t.size])
    n_over = cs_over[end] - cs_over[start]
    n_ok = cs_ok[end] - cs_ok[start]
    bad = np.flatnonzero(2 * n_over > n_ok)
    if not bad.size:
        return None
    # Of the windows that break the limit, the one with the highest median (at most 1000 looked at).
    best: tuple[int, float] | None = None
    for b in bad[:: max(1, bad.size // 1000)]:
        i, stop = int(start[b]), int(end[b])
        window = values[i:stop]
        median = float(np.median(window[np.isfinite(window)]))
        if best is None or median > best[1]:
            best = (i, median)
    return best


def check_plausible(s: Samples, path: str | Path, limits: Plausibility) -> None:
    """Raise :class:`LogFormatError` (file, line, value and limit) unless a human arm could have made the samples.

    * every tracked coordinate within ``+-max_abs_position_m`` (sample by
      sample: the first sample outside is named);
    * the speed and the acceleration, over ``baseline_s``, not above their
      limits for more than half of any ``window_s`` (the start of the window
      with the highest median is named, with that median).

    A length unit or a clock the file misstates scales every sample: the
    positions leave the volume (millimetres or centimetres read as metres),
    or the speed and acceleration of the whole motion go beyond an arm's. The
    finite differences see a motion as it is only where it changes more
    slowly than the baseline (periods of 4 baselines and more, on the file's
    clock); a recording shorter than a window is judged as one window.
    """
    pos = s.position
    valid = np.isfinite(pos).all(axis=1)
    with np.errstate(invalid="ignore"):
        outside = np.abs(pos) > limits.max_abs_position_m  # NaN (untracked) is not outside
    rows = np.flatnonzero(outside.any(axis=1))
    if rows.size:
        i = int(rows[0])
        axis = int(np.flatnonzero(outside[i])[0])
        line, at = _where(s, i)
        raise LogFormatError(
            path,
            f"position {'xyz'[axis]} = {pos[i, axis]:.3f} m{at} is outside the capture volume "
            f"(|x|, |y|, |z| <= ingest.max_abs_position_m = {limits.max_abs_position_m:g} m); "
            "is the file offset, or in a length unit it does not state?",
            line=line,
        )
    motion = motion_over_baseline(s, limits.baseline_s, valid)
    checks = (
        ("speed", motion.speed, limits.max_speed_m_s, "m/s", "ingest.max_speed_m_s"),
        ("acceleration", motion.accel, limits.max_accel_m_s2, "m/s^2", "ingest.max_accel_m_s2"),
    )
    for what, values, limit, unit, key in checks:
        found = sustained_excess(motion.t, values, limit, limits.window_s)
        if found is None:
            continue
        k, median = found
        line, at = _where(s, int(motion.index[k]))
        raise LogFormatError(
            path,
            f"{what} {median:.4g} {unit}{at} (median over the {limits.window_s:g} s from t = {motion.t[k]:.3f} s) "
            f"is above {key} = {limit:g} {unit}, more than a human arm does; "
            "is the file in a length unit or at a frame rate it does not state?",
            line=line,
        )
