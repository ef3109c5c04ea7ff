"""Kinematics: from a raw :class:`~carefulness.trial.Trial` to the reach's ``(x, xdot)``.

No file I/O happens here: functions take arrays or Trials and return arrays
or a :class:`Segment` (the tables are built in :mod:`carefulness.pipeline.kinematics`).

Pipeline (:func:`process_trial`), each step a small function:

1. :func:`reject_frozen` and :func:`reject_glitches`: frozen marker output and
   single-frame (by default also two-frame) jumps become NaN (untracked).
2. :func:`fill_gaps`: leading/trailing untracked samples are trimmed; interior
   runs of untracked samples no longer than ``max_gap_s`` are filled by a cubic
   Hermite curve matching local fits on both sides; a longer gap raises
   :class:`KinematicsError`.
3. :func:`resample`: onto the uniform grid ``t0 + k / rate_hz`` [s].
4. :func:`smooth`: Savitzky-Golay smoothing and first derivative, giving
   position [m], velocity [m/s] and speed [m/s].
5. :func:`find_episodes`, :func:`drop_twitches`, :func:`merge_episodes`,
   :func:`select_reach`: motion segmentation with speed hysteresis; the rule
   that picks *the* reach is documented in :func:`select_reach`.
6. :func:`distance_to_target`: ``x = |p - target|`` [m] and
   ``xdot = (p - target) . v / |p - target|`` [m/s] (negative while
   approaching).

Frames and units: positions are in metres in the capture system's global
frame (the Trial's frame); times are in seconds; ``Segment.t`` counts from the
reach onset, ``Segment.onset_time_s`` is the onset on the recording's clock.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import savgol_filter

from carefulness.errors import ConfigError, KinematicsError
from carefulness.trial import Trial

__all__ = [
    "KinematicsError",
    "Episode",
    "Segment",
    "KinematicsParams",
    "reject_frozen",
    "reject_glitches",
    "fill_gaps",
    "resample",
    "savgol_window",
    "smooth",
    "find_episodes",
    "merge_episodes",
    "drop_twitches",
    "split_reversals",
    "select_reach",
    "distance_to_target",
    "process_trial",
    "Stream",
    "causal_stream",
]

#: Target spec: ``"final"`` (the reach's own offset position) or a point [m].
Target = str | Sequence[float] | np.ndarray


# --------------------------------------------------------------------------
# 1. glitches and frozen samples
# --------------------------------------------------------------------------


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start (inclusive) and stop (exclusive) indices of the runs of True in a 1-D mask."""
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def reject_frozen(position: np.ndarray, frozen_frames: int) -> tuple[np.ndarray, int]:
    """Mark frozen marker output as untracked.

    A sample is a *repeat* when all three coordinates equal the previous
    sample's exactly. A run of ``frozen_frames`` or more consecutive repeats is
    frozen output: the repeats become NaN, the first sample of the run (the
    last genuine measurement) is kept. Shorter runs are left alone.

    Args:
        position: (N, 3) [m], NaN rows untracked (NaN never equals anything).
        frozen_frames: fewest consecutive repeats that count as frozen (>= 1).

    Returns:
        A new (N, 3) array and the number of samples set to NaN.
    """
    p = np.array(position, dtype=np.float64, copy=True)
    if p.shape[0] < 2 or frozen_frames < 1:
        return p, 0
    rep = np.all(p[1:] == p[:-1], axis=1)  # rep[i]: sample i+1 repeats sample i
    starts, stops = _runs(rep)
    long = (stops - starts) >= frozen_frames
    n = 0
    for a, b in zip(starts[long], stops[long]):
        p[a + 1 : b + 1] = np.nan
        n += int(b - a)
    return p, n


def reject_glitches(position: np.ndarray, jump_m: float, max_frames: int = 1) -> tuple[np.ndarray, int]:
    """Mark marker glitches (short excursions that come back) as untracked.

    A run of L consecutive tracked samples (L = 1 .. ``max_frames``; L = 1 is
    the classic single-frame glitch) is a glitch when every sample of the run
    is farther than ``jump_m`` [m] from its anchors, the samples just before
    and just after the run, and the anchors vouch for each other:

    - both anchors tracked: they are within ``jump_m`` of each other;
    - one anchor untracked (the run borders a dropout or an end of the
      recording, where re-acquisition glitches are common): the other anchor
      is within ``jump_m`` of its own next neighbour away from the run.

    Shorter runs are looked for first. A step that stays (anchors disagree) is
    not a glitch, nor is any motion slower than ``jump_m`` per frame.

    Args:
        position: (N, 3) [m], NaN rows untracked.
        jump_m: jump threshold [m] (Euclidean distance between samples).
        max_frames: longest excursion removed [samples], >= 1.

    Returns:
        A new (N, 3) array and the number of samples set to NaN.
    """
    n = position.shape[0]
    # two NaN rows of padding on each side make the recording's ends look like dropouts
    pad = np.full((n + 4, 3), np.nan)
    pad[2:-2] = position
    total = 0
    i = np.arange(2, n + 2)  # padded index of each candidate run's first sample

    def dist(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.sqrt(np.einsum("ij,ij->i", u - v, u - v))  # NaN when either is untracked

    # per run length: two-anchor runs first, then one-anchor runs re-evaluated
    # without them (so a two-frame glitch never serves as an anchor)
    for L in range(1, max(1, int(max_frames)) + 1):
        for one_sided in (False, True):
            fin = np.isfinite(pad).all(axis=1)
            j = i[: n - L + 1]  # runs pad[j .. j+L-1] inside the recording
            a, b = pad[j - 1], pad[j + L]
            far_a = np.ones(j.size, dtype=bool)
            far_b = np.ones(j.size, dtype=bool)
            tracked = np.ones(j.size, dtype=bool)
            for k in range(L):
                m = pad[j + k]
                tracked &= fin[j + k]
                far_a &= dist(m, a) > jump_m
                far_b &= dist(m, b) > jump_m
            if one_sided:
                left = ~fin[j + L] & (dist(a, pad[j - 2]) <= jump_m) & far_a
                right = ~fin[j - 1] & (dist(b, pad[j + L + 1]) <= jump_m) & far_b
                hit = tracked & (left | right)
            else:
                hit = tracked & (dist(a, b) <= jump_m) & far_a & far_b
            starts = j[hit]
            if starts.size:
                rows = np.unique((starts[:, None] + np.arange(L)).ravel())
                pad[rows] = np.nan
                total += int(rows.size)
    return pad[2:-2].copy(), total


# --------------------------------------------------------------------------
# 2. gaps
# --------------------------------------------------------------------------


#: Shortest tracked run kept at either end of a recording when a dropout separates it [samples].
_MIN_FRAGMENT = 4


def fill_gaps(
    t: np.ndarray,
    position: np.ndarray,
    max_gap_s: float,
    nominal_dt_s: float,
    *,
    fit_window_s: float = 0.1,
    key: str = "",
    frozen: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Trim leading/trailing untracked samples and fill interior gaps.

    Trimmed too: a run of fewer than 4 tracked samples at either end that a
    dropout separates from the rest (it can be neither checked for glitches
    nor differentiated).

    A gap is the stretch between two consecutive tracked samples; its length
    is the time without data, ``t_next - t_prev - nominal_dt_s`` [s] (for a
    uniform capture: number of missing frames x frame period). It covers both
    NaN rows and rows missing from the file. Untracked rows inside gaps of at
    most ``max_gap_s`` are filled by a cubic Hermite curve whose end positions
    and velocities come from quadratic least-squares fits to the tracked
    samples within ``fit_window_s`` [s] on each side (robust to marker noise,
    unlike an interpolating spline, whose end slopes follow the noise).

    Args:
        t: (N,) capture times [s], strictly increasing.
        position: (N, 3) [m], NaN rows untracked.
        max_gap_s: longest gap filled [s].
        nominal_dt_s: capture frame period [s].
        fit_window_s: one-sided fit window for the gap's end conditions [s].
        key: trial key, for error messages.
        frozen: (N,) True where a sample was untracked because the marker
            froze (:func:`reject_frozen`); only used to say so in the message.

    Returns:
        ``(t, position, n_interpolated)``: the trimmed times and positions
        (no NaN left) and the number of rows filled.

    Raises:
        KinematicsError: fewer than 2 tracked samples, or a gap longer than
            ``max_gap_s`` (the message gives the gap's start time and length).
    """
    t = np.asarray(t, dtype=np.float64)
    ok = np.isfinite(position).all(axis=1)
    r0, r1 = _runs(ok)
    if r0.size == 0 or int((r1 - r0).sum()) < 2:
        raise KinematicsError(key, f"only {int(ok.sum())} tracked sample(s)")
    # end fragments: fewer than 4 tracked samples cut off by a dropout carry no
    # velocity and cannot be checked for glitches; they are trimmed with the ends
    first, last = 0, r0.size - 1
    while first < last and r1[first] - r0[first] < _MIN_FRAGMENT:
        first += 1
    while last > first and r1[last] - r0[last] < _MIN_FRAGMENT:
        last -= 1
    lo, hi = int(r0[first]), int(r1[last])
    if hi - lo < 2:
        raise KinematicsError(key, f"only {hi - lo} tracked sample(s)")
    fz = None if frozen is None else np.asarray(frozen, bool)[lo:hi]
    t, p, ok = t[lo:hi], np.array(position[lo:hi], dtype=np.float64), ok[lo:hi]
    tv = t[ok]
    missing = np.diff(tv) - nominal_dt_s
    worst = int(np.argmax(missing))
    if missing[worst] > max_gap_s + 1e-9:
        why = ""
        if fz is not None:
            iv = np.flatnonzero(ok)
            n_fz = int(fz[iv[worst] + 1 : iv[worst + 1]].sum())
            if n_fz:
                why = f": the marker froze for {n_fz} samples"
        raise KinematicsError(
            key,
            f"gap of {missing[worst]:.3f} s without tracking after t = {tv[worst]:.3f} s{why} "
            f"(longest interpolated: max_gap_s = {max_gap_s:.3f} s)",
            time_s=float(tv[worst]),
        )
    holes = ~ok
    n = int(holes.sum())
    if n:
        pv = p[ok]
        a_run, b_run = _runs(holes)
        for a, b in zip(a_run, b_run):  # holes a..b-1; a-1 and b are tracked
            j0 = int(np.searchsorted(tv, t[a - 1]))  # index of sample a-1 among the tracked
            p0, v0 = _edge_fit(tv, pv, j0, fit_window_s, side=-1)
            p1, v1 = _edge_fit(tv, pv, j0 + 1, fit_window_s, side=+1)
            chord = (p1 - p0) / (t[b] - t[a - 1])
            p[a:b] = _hermite(t[a - 1], p0, chord if v0 is None else v0, t[b], p1, chord if v1 is None else v1, t[a:b])
    return t, p, n


def _edge_fit(
    tv: np.ndarray, pv: np.ndarray, j: int, window_s: float, side: int
) -> tuple[np.ndarray, np.ndarray | None]:
    """Position [m] and velocity [m/s] at tracked sample j, from a quadratic
    least-squares fit to the tracked samples within ``window_s`` of it on one
    side (side=-1: j and before; +1: j and after). With fewer than 4 such
    samples the velocity would follow the noise: it is None (the caller uses
    the chord across the gap) and the position is the sample itself."""
    if side < 0:
        lo = int(np.searchsorted(tv, tv[j] - window_s - 1e-12))
        sel = slice(lo, j + 1)
    else:
        hi = int(np.searchsorted(tv, tv[j] + window_s + 1e-12, side="right"))
        sel = slice(j, hi)
    tt = tv[sel] - tv[j]
    if tt.size < 4:
        return pv[j].copy(), None
    A = np.vander(tt, 3, increasing=True)  # columns 1, tt, tt^2
    coef, *_ = np.linalg.lstsq(A, pv[sel], rcond=None)
    return coef[0], coef[1]


def _hermite(
    t0: float, p0: np.ndarray, v0: np.ndarray, t1: float, p1: np.ndarray, v1: np.ndarray, tq: np.ndarray
) -> np.ndarray:
    """Cubic Hermite curve from (p0, v0) at t0 to (p1, v1) at t1, evaluated at tq."""
    h = t1 - t0
    s = ((tq - t0) / h)[:, None]
    s2, s3 = s * s, s * s * s
    return (
        (2 * s3 - 3 * s2 + 1) * p0
        + (s3 - 2 * s2 + s) * h * v0
        + (-2 * s3 + 3 * s2) * p1
        + (s3 - s2) * h * v1
    )


# --------------------------------------------------------------------------
# 3. resampling
# --------------------------------------------------------------------------


def resample(t: np.ndarray, position: np.ndarray, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample onto the uniform grid ``t[0] + k / rate_hz``, ``k = 0..K``.

    ``K = floor((t[-1] - t[0]) * rate_hz)`` (with a 1e-6 sample tolerance), so
    the grid never extends past the data. When the input already lies on that
    grid (within 1e-6 of a sample period) the positions are returned as they
    are; otherwise a not-a-knot cubic spline (linear below 4 samples) is used.

    Args:
        t: (N,) times [s], strictly increasing, no NaN.
        position: (N, 3) [m], no NaN.
        rate_hz: output rate [Hz].

    Returns:
        ``(t_uniform, position_uniform)``.
    """
    t = np.asarray(t, dtype=np.float64)
    dt = 1.0 / rate_hz
    k = int(np.floor((t[-1] - t[0]) * rate_hz + 1e-6))
    grid = t[0] + np.arange(k + 1, dtype=np.float64) * dt
    if grid.size == t.size and np.all(np.abs(t - grid) <= 1e-6 * dt):
        return grid, np.array(position, dtype=np.float64)
    if t.size >= 4:
        out = CubicSpline(t, position, axis=0)(grid)
    else:
        out = np.column_stack([np.interp(grid, t, position[:, j]) for j in range(3)])
    return grid, out


# --------------------------------------------------------------------------
# 4. smoothing
# --------------------------------------------------------------------------


def savgol_window(window_s: float, rate_hz: float, order: int) -> int:
    """Savitzky-Golay window length in samples: ``round(window_s * rate_hz)``
    made odd (even lengths go up by one) and at least ``order + 1`` rounded up to odd."""
    n = int(round(window_s * rate_hz))
    if n % 2 == 0:
        n += 1
    least = order + 2 if order % 2 == 1 else order + 1
    return max(n, least, 3)


def smooth(
    position: np.ndarray, rate_hz: float, window_s: float, order: int, *, key: str = ""
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Savitzky-Golay smoothing and differentiation of a uniformly sampled path.

    Args:
        position: (N, 3) [m] on a uniform grid at ``rate_hz``.
        rate_hz: sample rate [Hz].
        window_s: window length [s] (see :func:`savgol_window`).
        order: polynomial order.
        key: trial key, for error messages.

    Returns:
        ``(position, velocity, speed)``: smoothed (N, 3) [m], its derivative
        (N, 3) [m/s] in the same frame, and ``|velocity|`` (N,) [m/s].
        Edges use ``mode="interp"`` (polynomial fit to the edge window).

    Raises:
        KinematicsError: fewer samples than the window.
    """
    w = savgol_window(window_s, rate_hz, order)
    if position.shape[0] < w:
        raise KinematicsError(key, f"{position.shape[0]} samples after cleaning, fewer than the {w}-sample smoothing window")
    p = savgol_filter(position, w, order, deriv=0, axis=0, mode="interp")
    v = savgol_filter(position, w, order, deriv=1, delta=1.0 / rate_hz, axis=0, mode="interp")
    return p, v, np.sqrt(np.einsum("ij,ij->i", v, v))


# --------------------------------------------------------------------------
# 5. segmentation
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Episode:
    """One movement episode on the resampled grid.

    ``start`` is the first sample with speed >= onset_speed (0 when the
    recording starts moving); ``stop`` is the first later sample with speed <
    offset_speed, or the last sample when the recording ends moving
    (``open_end``). Both inclusive. ``path_length`` [m] is the smoothed path's
    length from start to stop, ``displacement`` (3,) [m] its net displacement.
    """

    start: int
    stop: int
    open_start: bool
    open_end: bool
    path_length: float
    displacement: tuple[float, float, float]


def _moving(speed: np.ndarray, onset_speed: float, offset_speed: float) -> np.ndarray:
    """Hysteresis state per sample: moving from the first sample with speed >=
    onset_speed until the first sample with speed < offset_speed (that sample
    is not moving). Initial state: moving iff speed[0] >= onset_speed."""
    n = speed.size
    on = speed >= onset_speed
    off = speed < offset_speed
    event = np.where(on, 1, np.where(off, 0, -1)).astype(np.int8)
    last = np.where(event >= 0, np.arange(n), -1)
    last = np.maximum.accumulate(last)
    state = np.zeros(n, dtype=bool)
    seen = last >= 0
    state[seen] = event[last[seen]] == 1
    return state


def _episode(position: np.ndarray, a: int, b: int, open_start: bool, open_end: bool, steps: np.ndarray) -> Episode:
    d = position[b] - position[a]
    return Episode(
        start=a,
        stop=b,
        open_start=open_start,
        open_end=open_end,
        path_length=float(steps[a:b].sum()),
        displacement=(float(d[0]), float(d[1]), float(d[2])),
    )


def find_episodes(
    position: np.ndarray, speed: np.ndarray, onset_speed: float, offset_speed: float
) -> list[Episode]:
    """Movement episodes by speed hysteresis (see :class:`Episode`), in time order.

    ``open_start`` is set when an episode starts at sample 0 with speed >=
    onset_speed (the recording starts mid-movement); ``open_end`` when it
    reaches the last sample without speed falling under offset_speed.
    """
    n = speed.size
    moving = _moving(speed, onset_speed, offset_speed)
    starts, stops = _runs(moving)  # stops: first non-moving sample, or n
    steps = np.linalg.norm(np.diff(position, axis=0), axis=1)
    return [
        _episode(position, int(a), int(min(b, n - 1)), bool(a == 0), bool(b == n), steps)
        for a, b in zip(starts, stops)
    ]


def merge_episodes(
    episodes: Sequence[Episode], position: np.ndarray, rate_hz: float, merge_gap_s: float
) -> list[Episode]:
    """Merge consecutive episodes across short dips in the same direction.

    Episodes ``e1`` then ``e2`` merge when the dip between them,
    ``(e2.start - e1.stop) / rate_hz`` [s], is at most ``merge_gap_s`` *and*
    their net displacements point the same way (positive dot product). A
    short stop followed by a reversal (reach, then retract) is not merged.
    """
    if not episodes:
        return []
    steps = np.linalg.norm(np.diff(position, axis=0), axis=1)
    out = [episodes[0]]
    for e in episodes[1:]:
        prev = out[-1]
        dip_s = (e.start - prev.stop) / rate_hz
        if dip_s <= merge_gap_s + 1e-9 and float(np.dot(prev.displacement, e.displacement)) > 0.0:
            out[-1] = _episode(position, prev.start, e.stop, prev.open_start, e.open_end, steps)
        else:
            out.append(e)
    return out


def split_reversals(
    episodes: Sequence[Episode], position: np.ndarray, speed: np.ndarray, rate_hz: float, window_s: float = 0.1
) -> list[Episode]:
    """Split episodes where the motion turns back without stopping.

    A handover is often followed at once by the retraction, with no pause
    (about 30 % of real recordings): the speed dips but never falls under
    ``offset_speed``, so hysteresis sees one movement. Within an episode, a
    local minimum of the speed at sample ``k`` is a *reversal* when the path
    over the ``window_s`` [s] before it and the path over the ``window_s`` after
    it point more than 90 degrees apart; the episode is cut there: the first
    part ends at ``k`` (the main stop), the second starts at ``k``.

    Args:
        episodes: from :func:`find_episodes`, in time order.
        position: (N, 3) smoothed path [m] on the uniform grid.
        speed: (N,) speed [m/s] on the same grid.
        rate_hz: grid rate [Hz].
        window_s: the look before and after a candidate [s].
    """
    w = max(1, int(round(window_s * rate_hz)))
    steps = np.linalg.norm(np.diff(position, axis=0), axis=1)
    out: list[Episode] = []
    for e in episodes:
        a, b = e.start, e.stop
        cuts = []
        last = a
        for k in range(a + w, b - w + 1):
            if not (speed[k] <= speed[k - 1] and speed[k] <= speed[k + 1]):
                continue
            u = position[k] - position[k - w]
            v = position[k + w] - position[k]
            nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
            if nu <= 1e-9 or nv <= 1e-9 or k - last < w:
                continue
            if float(np.dot(u, v)) < 0.0:
                cuts.append(k)
                last = k
        bounds = [a, *cuts, b]
        for j in range(len(bounds) - 1):
            out.append(_episode(position, bounds[j], bounds[j + 1], e.open_start and j == 0,
                                e.open_end and j == len(bounds) - 2, steps))
    return out


def drop_twitches(
    episodes: Sequence[Episode], rate_hz: float, min_duration_s: float, min_reach_m: float = 0.0
) -> list[Episode]:
    """The episodes lasting at least ``min_duration_s`` [s], ``(stop - start) / rate_hz``.

    Shorter ones are twitches (noise bursts, the jolt when the receiver takes
    the cup, an undetected glitch): they are neither merged nor selected. An
    episode the recording starts in (``open_start``) is kept whatever its
    duration when it covers at least ``min_reach_m`` [m]: the recording began
    late in the approach, and what is left of it is still the approach.
    """
    return [
        e for e in episodes
        if (e.stop - e.start) / rate_hz >= min_duration_s - 1e-9 or (e.open_start and e.path_length >= min_reach_m > 0)
    ]


def select_reach(episodes: Sequence[Episode], main_fraction: float = 0.5, min_reach_m: float = 0.0) -> int:
    """Index of the reach among ``episodes``: the segmentation rule.

    The full rule, as applied by :func:`process_trial`:

    1. episodes by speed hysteresis (:func:`find_episodes`): onset when the
       speed reaches ``onset_speed``, offset at the first later sample under
       ``offset_speed``; an episode that turns back without stopping is cut at
       the turn (:func:`split_reversals`);
    2. twitches shorter than ``min_duration_s`` are dropped, except the
       movement the recording starts in (:func:`drop_twitches`);
    3. the rest merge across dips of at most ``merge_gap_s`` that keep the
       direction of motion (:func:`merge_episodes`);
    4. the reach (this function): when the recording starts mid-movement (the
       common case in real captures: recordings start during the approach),
       that first movement, if it covers at least ``min_reach_m`` [m];
       otherwise the *earliest* episode whose path length is at least
       ``main_fraction`` times the longest one's (and ``min_reach_m``). So a
       retraction after the handover, even a longer or faster one, is never
       taken for the reach. ``main_fraction = 1`` selects the longest (ties:
       the earliest).

    Returns -1 when no episode covers ``min_reach_m``.
    """
    if not episodes:
        return -1
    first = episodes[0]
    if first.open_start and first.path_length >= min_reach_m:
        return 0
    longest = max(e.path_length for e in episodes)
    need = max(main_fraction * longest, min_reach_m)
    for i, e in enumerate(episodes):
        if e.path_length >= need - 1e-12:
            return i
    return -1


# --------------------------------------------------------------------------
# 6. x and xdot
# --------------------------------------------------------------------------


def distance_to_target(
    position: np.ndarray, velocity: np.ndarray, target: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Distance to the target and its time derivative.

    ``x = |p - target|`` [m]; ``xdot = (p - target) . v / x`` [m/s], negative
    while approaching. Where ``x == 0`` (the target is the sample itself)
    ``xdot`` takes its limit along an approach, ``-|v|``.
    """
    d = position - target
    x = np.sqrt(np.einsum("ij,ij->i", d, d))
    dot = np.einsum("ij,ij->i", d, velocity)
    zero = x <= 1e-12
    xdot = np.divide(dot, x, out=np.zeros_like(x), where=~zero)
    if zero.any():
        xdot[zero] = -np.sqrt(np.einsum("ij,ij->i", velocity[zero], velocity[zero]))
    return x, xdot


# --------------------------------------------------------------------------
# the whole chain
# --------------------------------------------------------------------------


@dataclass(eq=False)
class Segment:
    """The reach of one trial, on a uniform grid at ``rate_hz``.

    Arrays (length M = offset_index - onset_index + 1):
        t: time since onset [s], ``k / rate_hz``.
        position: smoothed tracked point [m], (M, 3), capture frame.
        velocity: its Savitzky-Golay derivative [m/s], (M, 3), capture frame.
        speed: ``|velocity|`` [m/s].
        x: distance to ``target`` [m], >= 0.
        xdot: d x / dt [m/s], negative while approaching.

    Scalars:
        onset_index, offset_index: onset and offset (inclusive) on the
            resampled grid of the cleaned recording (grid index 0 = first
            tracked sample).
        onset_time_s, offset_time_s: the same on the recording's clock [s].
        rate_hz: grid rate [Hz].
        target: target point [m], (3,), capture frame.
        started_mid_reach: the recording starts moving (onset = first sample).
        ended_mid_reach: the recording ends moving (offset = last sample).
        ran_on: another episode (>= min_duration_s) follows the offset.
        n_episodes: movement episodes of at least min_duration_s, after merging.
        n_glitches, n_frozen: raw samples removed as glitches / frozen output.
        n_interpolated: raw rows filled by gap interpolation.
        recording_duration_s: duration of the cleaned, trimmed recording [s].
        first_speed: speed at the recording's first sample [m/s] (real
            recordings start mid-reach: most hold only the deceleration).
        last_speed: speed at the recording's last sample [m/s].
        after_stop_excursion: farthest the tracked point goes from where the
            reach stopped, after the stop [m] (a retraction, a second motion).
        after_stop_peak_speed: fastest speed after the stop [m/s].
        peak_time_frac: time of the reach's peak speed, as a fraction of the
            recording (0 = its first sample).
        fastest_time_frac: time of the recording's fastest sample, as a
            fraction of the recording.
        recording_z_range: the recording's vertical range, max z - min z [m]
            (capture frame, Z up).
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    speed: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    onset_index: int
    offset_index: int
    onset_time_s: float
    offset_time_s: float
    rate_hz: float
    target: np.ndarray
    started_mid_reach: bool
    ended_mid_reach: bool
    ran_on: bool
    n_episodes: int
    n_glitches: int
    n_frozen: int
    n_interpolated: int
    recording_duration_s: float
    first_speed: float = 0.0
    last_speed: float = 0.0
    after_stop_excursion: float = 0.0
    after_stop_peak_speed: float = 0.0
    peak_time_frac: float = 0.0
    fastest_time_frac: float = 0.0
    recording_z_range: float = 0.0

    @property
    def n_steps(self) -> int:
        return int(self.t.size)

    @property
    def duration_s(self) -> float:
        """Onset to offset [s]."""
        return float(self.t[-1])

    @property
    def peak_speed(self) -> float:
        """Largest speed in the segment [m/s]."""
        return float(self.speed.max())

    @property
    def path_length(self) -> float:
        """Length of the smoothed path from onset to offset [m]."""
        return float(np.linalg.norm(np.diff(self.position, axis=0), axis=1).sum())

    @property
    def reach_distance(self) -> float:
        """x at onset [m]."""
        return float(self.x[0])


def _target_array(target: Target, key: str) -> np.ndarray | None:
    """None for "final", else a (3,) float array."""
    if isinstance(target, str):
        if target != "final":
            raise KinematicsError(key, f"target must be 'final' or [x, y, z], got {target!r}")
        return None
    a = np.asarray(target, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise KinematicsError(key, f"target must be 'final' or 3 finite numbers [m], got {target!r}")
    return a


def process_trial(
    trial: Trial,
    *,
    target: Target,
    rate_hz: float,
    glitch_jump_m: float,
    frozen_frames: int,
    savgol_window_s: float,
    savgol_order: int,
    onset_speed: float,
    offset_speed: float,
    min_duration_s: float,
    max_gap_s: float,
    glitch_frames: int = 2,
    merge_gap_s: float = 0.15,
    main_fraction: float = 0.5,
    min_reach_m: float = 0.0,
    reversal_window_s: float = 0.1,
) -> Segment:
    """Raw trial -> the reach's :class:`Segment` (see the module docstring).

    Args:
        trial: raw samples (t [s], position [m] with NaN rows, rate_hz).
        target: ``"final"`` (the reach's offset position, handovers) or a
            fixed point [x, y, z] [m] in the capture frame (pick and place).
        rate_hz: output grid rate [Hz].
        glitch_jump_m: glitch jump threshold [m] (:func:`reject_glitches`).
        glitch_frames: longest glitch removed [samples] (:func:`reject_glitches`).
        frozen_frames: fewest exact repeats that are frozen (:func:`reject_frozen`).
        savgol_window_s, savgol_order: Savitzky-Golay window [s] and order.
        onset_speed, offset_speed: hysteresis thresholds [m/s], onset >= offset.
        min_duration_s: shortest reach kept [s].
        max_gap_s: longest untracked stretch interpolated [s].
        merge_gap_s: longest same-direction dip merged [s] (:func:`merge_episodes`).
        main_fraction: reach selection rule (:func:`select_reach`).
        min_reach_m: shortest path a reach covers [m]; a recording whose
            tracked point never covers it is near-static and rejected.
        reversal_window_s: look before and after a turn back (:func:`split_reversals`) [s].

    Raises:
        KinematicsError: the trial has no usable reach (too few samples, long
            gap, no movement, near-static, reach shorter than
            ``min_duration_s``, bad target). The message names the time and
            the rule.
    """
    key = trial.id.key
    if not (onset_speed >= offset_speed > 0):
        raise KinematicsError(key, f"need onset_speed >= offset_speed > 0, got {onset_speed}, {offset_speed}")
    if rate_hz <= 0:
        raise KinematicsError(key, f"rate_hz must be > 0, got {rate_hz}")
    tgt = _target_array(target, key)
    t_raw = trial.t
    if t_raw.size < 2:
        raise KinematicsError(key, f"only {t_raw.size} sample(s)")
    if not np.all(np.isfinite(t_raw)) or np.any(np.diff(t_raw) <= 0):
        raise KinematicsError(key, "sample times are not finite and strictly increasing")
    if trial.rate_hz and np.isfinite(trial.rate_hz) and trial.rate_hz > 0:
        nominal_dt = 1.0 / float(trial.rate_hz)
    else:
        nominal_dt = float(np.median(np.diff(t_raw)))

    p, n_frozen = reject_frozen(trial.position, frozen_frames)
    frozen = np.isnan(p).any(axis=1) & np.isfinite(trial.position).all(axis=1)
    p, n_glitches = reject_glitches(p, glitch_jump_m, glitch_frames)
    t, p, n_interp = fill_gaps(t_raw, p, max_gap_s, nominal_dt, key=key, frozen=frozen)
    tg, pg = resample(t, p, rate_hz)
    ps, vs, speed = smooth(pg, rate_hz, savgol_window_s, savgol_order, key=key)

    travel = float(np.linalg.norm(ps.max(axis=0) - ps.min(axis=0)))
    if travel < min_reach_m:
        raise KinematicsError(
            key,
            f"near-static: the tracked point stays within {100 * travel:.1f} cm over the whole recording "
            f"(t = {tg[0]:.3f} to {tg[-1]:.3f} s), less than min_reach_m = {100 * min_reach_m:g} cm",
            time_s=float(tg[0]),
        )
    found = find_episodes(ps, speed, onset_speed, offset_speed)
    if not found:
        raise KinematicsError(key, f"no movement: speed never reaches onset_speed = {onset_speed} m/s "
                                   f"(peak {float(speed.max()):.3f} m/s)")
    found = split_reversals(found, ps, speed, rate_hz, reversal_window_s)
    kept = drop_twitches(found, rate_hz, min_duration_s, min_reach_m)
    if not kept:
        longest = max(found, key=lambda e: e.stop - e.start)
        raise KinematicsError(
            key,
            f"no reach of at least min_duration_s = {min_duration_s} s "
            f"(longest movement {(longest.stop - longest.start) / rate_hz:.3f} s at t = {tg[longest.start]:.3f} s)",
            time_s=float(tg[longest.start]),
        )
    eps = merge_episodes(kept, ps, rate_hz, merge_gap_s)
    i = select_reach(eps, main_fraction, min_reach_m)
    if i < 0:
        longest = max(eps, key=lambda e: e.path_length)
        raise KinematicsError(
            key,
            f"no reach covers min_reach_m = {100 * min_reach_m:g} cm (longest movement {100 * longest.path_length:.1f} cm "
            f"at t = {tg[longest.start]:.3f} s)",
            time_s=float(tg[longest.start]),
        )
    e = eps[i]
    a, b = e.start, e.stop
    pos, vel = ps[a : b + 1].copy(), vs[a : b + 1].copy()
    tgt = pos[-1].copy() if tgt is None else tgt
    x, xdot = distance_to_target(pos, vel, tgt)
    return Segment(
        t=np.arange(b - a + 1, dtype=np.float64) / rate_hz,
        position=pos,
        velocity=vel,
        speed=speed[a : b + 1].copy(),
        x=x,
        xdot=xdot,
        onset_index=a,
        offset_index=b,
        onset_time_s=float(tg[a]),
        offset_time_s=float(tg[b]),
        rate_hz=float(rate_hz),
        target=tgt,
        started_mid_reach=e.open_start,
        ended_mid_reach=e.open_end,
        ran_on=i < len(eps) - 1,
        n_episodes=len(eps),
        n_glitches=n_glitches,
        n_frozen=n_frozen,
        n_interpolated=n_interp,
        recording_duration_s=float(tg[-1] - tg[0]),
        first_speed=float(speed[0]),
        last_speed=float(speed[-1]),
        after_stop_excursion=float(np.linalg.norm(ps[b:] - ps[b], axis=1).max()),
        after_stop_peak_speed=float(speed[b:].max()),
        peak_time_frac=float((a + int(np.argmax(speed[a : b + 1]))) / max(1, speed.size - 1)),
        fastest_time_frac=float(int(np.argmax(speed)) / max(1, speed.size - 1)),
        recording_z_range=float(ps[:, 2].max() - ps[:, 2].min()),
    )


def _online_target(raw: Any, task: str) -> str | tuple[float, float, float]:
    """``tasks.<task>.online_target``: ``participant`` or a point [x, y, z] [m]."""
    if raw == "participant":
        return "participant"
    try:
        vals = tuple(float(v) for v in raw)
    except TypeError:
        raise ConfigError(f"config: tasks.{task}.online_target must be 'participant' or [x, y, z], got {raw!r}") from None
    if len(vals) != 3:
        raise ConfigError(f"config: tasks.{task}.online_target must have 3 coordinates, got {raw!r}")
    return (vals[0], vals[1], vals[2])


@dataclass(frozen=True)
class KinematicsParams:
    """All parameters of :func:`process_trial` (units as there)."""

    target: str | tuple[float, float, float]
    rate_hz: float
    glitch_jump_m: float
    frozen_frames: int
    savgol_window_s: float
    savgol_order: int
    onset_speed: float
    offset_speed: float
    min_duration_s: float
    max_gap_s: float
    glitch_frames: int = 2
    merge_gap_s: float = 0.15
    main_fraction: float = 0.5
    min_reach_m: float = 0.0
    reversal_window_s: float = 0.1
    causal_window_s: float = 0.1
    causal_order: int = 2
    online_target: str | tuple[float, float, float] = "participant"

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], task: str) -> "KinematicsParams":
        """Read ``kinematics.*``, ``ingest.max_gap_s`` and ``tasks[task].target``.

        Raises:
            ConfigError: unknown task, or a missing / malformed key.
        """
        tasks = cfg.get("tasks") or {}
        if task not in tasks:
            raise ConfigError(f"config: unknown task {task!r} (tasks: {sorted(tasks)})")
        raw_target = tasks[task].get("target")
        if raw_target == "final":
            target: str | tuple[float, float, float] = "final"
        else:
            try:
                vals = tuple(float(v) for v in raw_target)  # type: ignore[union-attr]
            except TypeError as err:
                raise ConfigError(f"config: tasks.{task}.target must be 'final' or [x, y, z], got {raw_target!r}") from err
            if len(vals) != 3:
                raise ConfigError(f"config: tasks.{task}.target must have 3 coordinates, got {raw_target!r}")
            target = (vals[0], vals[1], vals[2])
        k = cfg.get("kinematics") or {}
        try:
            return cls(
                target=target,
                rate_hz=float(k["rate_hz"]),
                glitch_jump_m=float(k["glitch_jump_m"]),
                frozen_frames=int(k["frozen_frames"]),
                savgol_window_s=float(k["savgol_window_s"]),
                savgol_order=int(k["savgol_order"]),
                onset_speed=float(k["onset_speed"]),
                offset_speed=float(k["offset_speed"]),
                min_duration_s=float(k["min_duration_s"]),
                max_gap_s=float(cfg["ingest"]["max_gap_s"]),
                glitch_frames=int(k["glitch_frames"]),
                merge_gap_s=float(k["merge_gap_s"]),
                main_fraction=float(k["main_fraction"]),
                min_reach_m=float(k["min_reach_m"]),
                reversal_window_s=float(k["reversal_window_s"]),
                causal_window_s=float(k["causal_window_s"]),
                causal_order=int(k["causal_order"]),
                online_target=_online_target(tasks[task].get("online_target"), task),
            )
        except KeyError as err:
            raise ConfigError(f"config: missing key {err.args[0]!r} for kinematics") from err

    def as_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for :func:`process_trial`."""
        out = asdict(self)
        for k in ("causal_window_s", "causal_order", "online_target"):
            out.pop(k)
        return out

    def stream(self, trial: Trial, target: np.ndarray) -> Stream:
        """:func:`causal_stream` of ``trial`` towards ``target`` [m] with these settings."""
        return causal_stream(
            trial, target, window_s=self.causal_window_s, order=self.causal_order, onset_speed=self.onset_speed,
            offset_speed=self.offset_speed, min_duration_s=self.min_duration_s, min_reach_m=self.min_reach_m,
            glitch_jump_m=self.glitch_jump_m, glitch_frames=self.glitch_frames, max_gap_s=self.max_gap_s,
            reversal_window_s=self.reversal_window_s,
        )

    def process(self, trial: Trial) -> Segment:
        """``process_trial(trial, **self.as_kwargs())``."""
        return process_trial(trial, **self.as_kwargs())


# --------------------------------------------------------------------------
# 7. the causal stream: what a robot watching the motion knows at each step
# --------------------------------------------------------------------------


@dataclass(eq=False)
class Stream:
    """A recording processed causally: every output at step k uses only samples up to k.

    One row per capture sample from the recording's first sample to the
    causal stop (inclusive). Arrays (length M):
        t: time since the recording's first sample [s] (capture clock).
        position: the causal estimate of the tracked point [m], (M, 3), capture frame.
        velocity: its causal derivative [m/s], (M, 3), capture frame.
        speed: ``|velocity|`` [m/s].
        x: distance to ``target`` [m].
        xdot: d x / dt [m/s], negative while approaching.
        measured: True where the sample was a fresh, accepted measurement
            (False: untracked, frozen or gated as a glitch; the estimate is
            extrapolated from the last fit).
        active: True from the causal onset to the causal stop, the steps a
            classifier updates on.

    Scalars:
        onset_index: first step whose speed reaches ``onset_speed`` (0 when
            the recording starts moving, after the first estimate), or -1.
        stop_index: the step the main stop is detected at (the last row).
        stop_reason: ``stop`` (speed under ``offset_speed``), ``turn`` (the
            motion turned back without stopping) or ``end`` (the recording
            ended first).
        target: the target point [m], (3,), known before the motion.
        lag_s: the estimator's delay for a steady motion (0: unbiased for
            motion quadratic within the window; see :func:`causal_stream`).
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    speed: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    measured: np.ndarray
    active: np.ndarray
    onset_index: int
    stop_index: int
    stop_reason: str
    target: np.ndarray
    lag_s: float

    @property
    def n_steps(self) -> int:
        return int(self.t.size)


def _local_poly(tt: np.ndarray, pp: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares polynomial in ``tt`` (times relative to the newest sample): (coef0, coef1, coef2) per axis."""
    q = min(order, tt.size - 1)
    A = np.vander(tt, q + 1, increasing=True)
    coef, *_ = np.linalg.lstsq(A, pp, rcond=None)
    zero = np.zeros(3)
    return coef[0], (coef[1] if q >= 1 else zero), (coef[2] if q >= 2 else zero)


def causal_stream(
    trial: Trial,
    target: np.ndarray,
    *,
    window_s: float,
    order: int,
    onset_speed: float,
    offset_speed: float,
    min_duration_s: float,
    min_reach_m: float,
    glitch_jump_m: float,
    glitch_frames: int,
    max_gap_s: float,
    reversal_window_s: float,
) -> Stream:
    """The recording as a robot watching it would know it: causal at every step.

    At each capture sample ``k``:

    1. *gate*: the sample is a measurement when it is tracked, not an exact
       repeat of the previous raw sample (frozen marker output), and within
       ``glitch_jump_m`` [m] of the position predicted from the samples before
       it; more than ``glitch_frames`` gated samples in a row that agree with
       each other are the marker's true place (re-acquisition), accepted;
    2. *estimate*: a least-squares polynomial of ``order`` over the accepted
       samples of the last ``window_s`` [s], evaluated at ``t_k``: position and
       velocity; where ``k`` is no measurement the last fit is extrapolated (at
       most ``max_gap_s``; longer, the estimate holds still). A one-sided fit
       evaluated at its newest sample is unbiased for motion of that order
       within the window, so ``lag_s`` is 0; the price is noise (a centred
       fit of the same window averages twice as many samples about the point);
    3. *onset*: the first step with speed >= ``onset_speed``;
    4. *stop*: after onset, the first step with speed < ``offset_speed`` once
       the movement has lasted ``min_duration_s`` or covered ``min_reach_m``
       (earlier, it was a twitch: onset is looked for again); or the step at
       which the path over the last ``reversal_window_s`` turns more than 90
       degrees from the path over the ``reversal_window_s`` before (a
       retraction straight after the handover); or the recording's end.

    ``target`` [m] is a point known before the motion (a meeting point, the
    mean end point of the participant's other trials, the place location):
    ``x = |p - target|``, ``xdot = (p - target) . v / x``.

    Raises:
        KinematicsError: no tracked sample, or bad settings.
    """
    key = trial.id.key
    if not (onset_speed >= offset_speed > 0) or window_s <= 0 or order < 1:
        raise KinematicsError(key, "causal stream: need onset_speed >= offset_speed > 0, window_s > 0, order >= 1")
    tgt = np.asarray(target, float).reshape(3)
    t_all = trial.t - trial.t[0]
    raw = trial.position
    n = t_all.size
    if not np.isfinite(raw).all(axis=1).any():
        raise KinematicsError(key, "causal stream: no tracked sample")
    pos = np.zeros((n, 3))
    vel = np.zeros((n, 3))
    measured = np.zeros(n, bool)
    hist_t: list[float] = []  # the accepted samples of the last window_s: times [s] and positions [m]
    hist_p: list[np.ndarray] = []
    suspects: list[int] = []  # consecutive gated samples
    fit: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None  # (t of the fit, c0, c1, c2)
    prev_raw = np.full(3, np.nan)

    def predict(tk: float) -> tuple[np.ndarray, np.ndarray]:
        assert fit is not None
        t0, c0, c1, c2 = fit
        h = min(tk - t0, max_gap_s)
        return c0 + c1 * h + c2 * h * h, c1 + 2 * c2 * h

    for k in range(n):
        tk = float(t_all[k])
        p = raw[k]
        tracked = bool(np.isfinite(p).all())
        fresh = tracked and not bool(np.all(p == prev_raw))
        if tracked:
            prev_raw = p.copy()
        reanchored = False
        if fresh and fit is not None:
            pred, _ = predict(tk)
            if float(np.linalg.norm(p - pred)) > glitch_jump_m:
                suspects.append(k)
                agree = all(float(np.linalg.norm(raw[j] - p)) <= glitch_jump_m for j in suspects)
                if len(suspects) > glitch_frames and agree:  # not a glitch: the marker is really there
                    hist_t = [float(t_all[j]) for j in suspects]
                    hist_p = [raw[j].copy() for j in suspects]
                    suspects, reanchored = [], True
                else:
                    fresh = False
            else:
                suspects = []
        if fresh:
            if not reanchored:
                hist_t.append(tk)
                hist_p.append(p.copy())
            while hist_t and tk - hist_t[0] > window_s + 1e-9:
                hist_t.pop(0)
                hist_p.pop(0)
            c0, c1, c2 = _local_poly(np.asarray(hist_t) - tk, np.asarray(hist_p), order)
            fit = (tk, c0, c1, c2)
            measured[k] = True
        if fit is None:  # nothing tracked yet: hold the first tracked sample still
            pos[k], vel[k] = raw[np.isfinite(raw).all(axis=1)][0], 0.0
            continue
        pos[k], vel[k] = predict(tk)
    speed = np.sqrt(np.einsum("ij,ij->i", vel, vel))
    # onset and stop, causally
    w = max(1, int(round(reversal_window_s * float(trial.rate_hz or 120.0))))
    first_fit = int(np.argmax(measured))
    onset, stop, reason = -1, n - 1, "end"
    for k in range(first_fit + 1, n):
        if onset < 0:
            if speed[k] >= onset_speed:
                onset = k
            continue
        moved = float(np.linalg.norm(pos[k] - pos[onset]))
        if speed[k] < offset_speed:
            lasted = float(t_all[k] - t_all[onset])
            started_moving = onset == first_fit + 1  # the movement the recording starts in: the approach
            if moved >= min_reach_m and (lasted >= min_duration_s - 1e-9 or started_moving):
                stop, reason = k, "stop"
                break
            onset = -1  # a twitch: look for the onset again
            continue
        if k - 2 * w >= onset:
            u = pos[k - w] - pos[k - 2 * w]
            v = pos[k] - pos[k - w]
            if float(np.dot(u, v)) < 0.0 and min(np.linalg.norm(u), np.linalg.norm(v)) > 1e-3:
                stop, reason = k, "turn"
                break
    rows = slice(0, stop + 1)
    d = pos[rows] - tgt
    x = np.sqrt(np.einsum("ij,ij->i", d, d))
    xdot = np.divide(np.einsum("ij,ij->i", d, vel[rows]), x, out=-speed[rows].copy(), where=x > 1e-12)
    active = np.zeros(stop + 1, bool)
    if onset >= 0:
        active[onset : stop + 1] = True
    return Stream(
        t=t_all[rows].copy(), position=pos[rows].copy(), velocity=vel[rows].copy(), speed=speed[rows].copy(),
        x=x, xdot=xdot, measured=measured[rows].copy(), active=active, onset_index=onset, stop_index=stop,
        stop_reason=reason, target=tgt, lag_s=0.0,
    )
