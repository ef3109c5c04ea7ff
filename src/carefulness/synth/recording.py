"""One recording cut like the real ones: the motion of a trial and where the logger cut it.

Job: the motion model of the shipped (``realistic``) cohort. A real handover
recording is a window that an operator cut out of a longer motion: it starts
mid-reach (the hand already moving, mostly near its highest speed), holds the
deceleration to the handover point, and often runs on: the hand holds, or turns
straight back, or retracts faster than it came, and the logger stops at some
point of that. :func:`simulate` draws the underlying motion of one trial
(:class:`RecordingSpec`, resolved by :mod:`carefulness.synth.cohort` from the
participant, object and condition) and cuts it as its :class:`Cut` says, into
the positions and orientations of every body at the file's samples
(:class:`Recording`) with the ground truth (:class:`RecordingTruth`). No file
is written and nothing is damaged here.

Units and frame: metres, seconds, m/s; angles in degrees in the specs, radians
inside; orientations unit quaternions ``(x, y, z, w)``; capture frame Z up,
120 Hz (:data:`RATE_HZ`); sample ``k`` of the underlying motion is at
``t = k / RATE_HZ``, ``t = 0`` the approach's onset. The model, as
``logs/README.md`` states it, is :data:`MODEL_TEXT`.

Determinism: every random number of a trial comes from
:func:`carefulness.synth.motion.trial_rng` of the seed and the trial key, drawn
in a fixed order; a draw that misses its cut class is redrawn from the same stream.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from carefulness.synth.motion import Move, Sampled, qexp, qmul, qrot, sines, trial_rng, unit

RATE_HZ = 120.0
MOVING = 0.05  # moving / at rest [m/s], as in the real figures
PLACE_TARGET = (0.45, 0.0, 0.78)  # pick and place: where the cup is put down [m]
HAND_POINT = (0.22, -0.22, 1.08)  # handover: mean meeting point of the wrist [m]

#: How a recording starts: at rest before the reach (1 in 77 real ones), early in the
#: acceleration (the speed peak later than the first 10 % of samples), or near / after the peak.
START_TEXT = {
    "rest": "starts at rest, before the reach",
    "early": "starts early in the reach (its speed peak lies after the first 10 % of samples)",
    "peak": "starts mid-reach, near or after the speed peak (within the first 10 % of samples)",
}
#: How a recording ends, after the approach (the main movement).
END_TEXT = {
    "decelerating": "cut while still decelerating, before the hand stops (still moving at the last sample)",
    "flow-cut": "the hand turns back without stopping and is cut during the retraction (still moving)",
    "flow-rest": "the hand turns back without stopping, retracts and comes to rest",
    "hold-cut": "the hand holds, then retracts and is cut during the retraction (still moving)",
    "hold-rest": "the hand holds, retracts and comes to rest",
    "drift": "the hand holds, then drifts 2.5 to 5 cm slowly (under 0.1 m/s) and rests",
    "rest": "the hand stops at the handover point and rests until the end",
}
#: Pick and place has no retraction of the tracked cup: it ends at rest, adjusted, or decelerating.
PICKPLACE_ENDS = ("decelerating", "drift", "rest")

TEMPO_SPEED = 0.4  # a trial faster than its mean by a factor f also lasts f ** 0.4 longer (it reaches farther)
ELEVATION_SD = 13.0  # trial-to-trial s.d. of the approach elevation [deg]
BOW = 0.12  # mean sideways bow of an approach, as a share of its distance (path / chord about 1.02)
SWAY_M = (0.001, 0.0025)  # postural sway amplitude (0.2 to 0.9 Hz) [m]
TREMOR_M = (0.00005, 0.00015)  # physiological tremor amplitude (8 to 12 Hz) [m]
NOISE_M = 0.0001  # capture noise per axis [m]: RMS of the second difference at rest about 0.25 mm

MODEL_TEXT = f"""Every recording is a window cut out of a longer motion, as the lab's logger cut
the real ones (an operator started and stopped it by hand).

The underlying approach (handover: the wrist towards the meeting point; pick and
place: the cup from the pick to the place location) has a peak speed ``V`` and a
duration ``T`` drawn per trial, and covers the distance ``D`` that makes them
(people who move faster reach farther rather than longer). Its progress is
``g(tau) = I_tau(alpha + 1, beta + 1)`` of a speed profile ``~ tau**alpha (1 - tau)**beta``
(``alpha = beta = 2`` is minimum jerk, ``beta > alpha`` a longer deceleration), plus
a share ``c`` of the way left to a slow minimum-jerk corrective tail that starts at
45 to 65 % of ``T``. The path rises at an elevation ``theta`` above the horizontal
(trial to trial s.d. {ELEVATION_SD:g} degrees) and bows sideways by ``b 6.75 g^2 (1 - g)``
(``b`` about {100 * BOW:.0f} % of ``D``, largest at two thirds of the way: path / chord
about 1.02 over the part a recording holds). Pick and place adds a lift
``h 4 g (1 - g)`` (2 to 5 cm) and ends within 1.5 cm of the place location. A
trial faster than its mean by a factor ``f`` also lasts ``f ** {TEMPO_SPEED:g}`` longer.

The cut: the start and the end class of each file (below) are dealt to the trials
in the proportions of the real recordings; the window is then solved for: a start
near the speed peak (within the first 10 % of the samples), early in the reach, or
at rest before it; a run-on time ``E`` after the approach stops (drawn per trial,
longer and more variable with a full cup) that sets the hold; a retraction (12 to
28 cm back and down, minimum jerk, 1.3 to 2.5 times the approach's visible peak
speed when it is faster) that starts before the approach has stopped when the
hand turns back without resting (the speed stays above 0.05 m/s); the logger stops
during the retraction, after it, or while the hand still decelerates. A draw that
misses its class is redrawn from the same stream. On top: postural sway
({1000 * SWAY_M[0]:g} to {1000 * SWAY_M[1]:g} mm, 0.2 to 0.9 Hz), physiological tremor (8 to 12 Hz,
{1000 * TREMOR_M[0]:g} to {1000 * TREMOR_M[1]:g} mm) and capture noise ({1000 * NOISE_M:g} mm per axis): the RMS
of the second difference at rest is about 0.25 mm, as on real captures. The wrist
tilts by ``tilt sin(pi g)`` during the approach (careful: less); in handovers the
cup rides in the hand until the receiver takes it and carries it away."""


@dataclass(frozen=True)
class Cut:
    """Where the logger cut a recording: its start and end class, and (for a cut during a
    retraction) whether the retraction is faster than the approach by then."""

    start: str = "peak"  # rest | early | peak
    end: str = "rest"  # END_TEXT keys
    fast: bool = True


@dataclass(frozen=True)
class RecordingSpec:
    """Everything one recording depends on (the cohort resolves it from its plan)."""

    key: str  # trial key participant/object/condition/trial: with the seed, it seeds the motion
    task: str  # handover | pick-place
    log_speed: float  # mean log underlying peak approach speed [log m/s]
    speed_sd: float  # its trial-to-trial s.d.
    log_duration: float  # mean log underlying approach duration T [log s]
    duration_sd: float  # its s.d.
    elevation_deg: float  # mean approach elevation [deg]
    log_post: float  # mean log time the recording runs on after the approach stops [log s]
    post_sd: float  # its s.d.
    beta: float  # deceleration skew of the approach profile (alpha = 2)
    tail: float  # mean share of the distance left to the corrective tail (0: none)
    tail_ratio: float  # the tail's duration / T
    tilt_deg: float  # wrist (cup) tilt amplitude during the approach [deg]
    yaw_deg: float  # the participant's wrist yaw [deg]
    cut: Cut = Cut()
    strata: tuple[float, float, float] | None = None  # (speed, duration, length) z-scores dealt by the plan, or drawn
    special: str = ""  # "" | near-static | damaged
    samples: tuple[int, int] = (2, 100_000)  # the recording must have this many samples (min, max)


@dataclass
class RecordingTruth:
    """The generator's truth of one recording (on the underlying time axis: t = 0 at the approach onset)."""

    cut: Cut
    special: str
    t_start: float  # first sample [s]
    t_end: float  # last sample [s]
    n: int  # samples
    distance_m: float  # D [m]
    duration_s: float  # the approach's nominal duration (with its tail) [s]
    alpha: float
    beta: float
    tail: float  # share of D in the corrective tail
    peak_speed: float  # the underlying approach's peak speed [m/s]
    elevation_deg: float
    t_peak: float  # time of the approach's speed peak [s]
    t_stop: float  # the approach's speed falls below 0.05 m/s for good [s]
    hold_s: float  # hold between the approach's stop and the next movement (negative: overlap) [s]
    next_m: float  # distance of the movement after the approach (retraction, drift; 0: none) [m]
    next_peak: float  # its peak speed [m/s]
    run_on_s: float  # the drawn time the logger runs on after the approach stops [s]


@dataclass
class Recording(Sampled):
    """One recording at its samples (before file defects), with its truth."""

    truth: RecordingTruth
    at_rest: np.ndarray  # (N,) bool: the tracked point's clean speed is under 0.01 m/s (for the noise figure)


# ------------------------------------------------------------------ drawing

def _speed(move_pos: Callable[[np.ndarray], np.ndarray], t: np.ndarray) -> np.ndarray:
    """Speed [m/s] of a position function of time, by central differences on ``t``."""
    return np.linalg.norm(np.gradient(move_pos(t), t, axis=0), axis=1)


def _last_above(v: np.ndarray, t: np.ndarray, thr: float) -> float:
    """The last time the speed ``v`` is at least ``thr``."""
    above = np.flatnonzero(v >= thr)
    return float(t[above[-1]]) if above.size else float(t[0])


@dataclass
class _Stroke:
    """A displacement d * g(t) along a direction (a Move from 0), plus a sideways bow
    b * 6.75 g^2 (1 - g) (largest, b, at two thirds of the way: the hand curves in to the target)."""

    move: Move
    bow: np.ndarray  # (3,) bow vector [m] (0: none)

    def disp(self, t: np.ndarray) -> np.ndarray:
        g = self.move.progress(t)
        p = np.outer(g, self.move.p1) + np.outer(6.75 * g**2 * (1.0 - g), self.bow)
        p[:, 2] += self.move.lift * 4.0 * g * (1.0 - g)
        return p


def _approach(spec: RecordingSpec, rng: np.random.Generator) -> tuple[_Stroke, dict]:
    """The underlying approach (from 0) and its drawn parameters: a duration and a peak speed, and the
    distance that makes them (people reach farther rather than longer when they move faster)."""
    zv, zt = rng.normal(0.0, 1.0, 2)
    if spec.strata is not None:
        zv, zt = spec.strata[0], spec.strata[1]
    V = math.exp(spec.log_speed + spec.speed_sd * zv)
    V = min(1.4, max(0.07, V))
    T = math.exp(spec.log_duration + spec.duration_sd * zt + TEMPO_SPEED * spec.speed_sd * zv)
    T = min(3.0, max(0.35, T))
    alpha = min(2.4, max(1.6, 2.0 + rng.normal(0.0, 0.15)))
    beta = max(1.6, spec.beta + rng.normal(0.0, 0.3))
    tail = min(0.45, spec.tail * rng.uniform(0.6, 1.4)) if spec.tail else 0.0
    sub_start = rng.uniform(0.45, 0.65)
    sub_ratio = spec.tail_ratio * rng.uniform(0.8, 1.2)
    elev = spec.elevation_deg + rng.normal(0.0, ELEVATION_SD)
    elev = min(75.0, max(-10.0, elev))
    azim = rng.normal(0.0, 12.0)
    th, ph = math.radians(elev), math.radians(azim)
    if spec.task == "handover":
        u = np.array([math.cos(th) * math.cos(ph), math.cos(th) * math.sin(ph), math.sin(th)])
        lift = 0.0
    else:  # the cup slides along the table towards the place location, lifted on the way
        ang = math.radians(rng.uniform(-150, -110)) + math.pi
        u = np.array([math.cos(ang), math.sin(ang), 0.0])
        lift = rng.uniform(0.02, 0.05)
    side = unit(np.cross(u, rng.normal(0, 1, 3)))
    bow_frac = min(0.25, max(0.03, rng.normal(BOW, 0.04)))
    # the distance that gives the peak speed V in the duration T (the profile and the bow scale with D,
    # the lift does not: a few corrections)
    D = 0.25
    for _ in range(4):
        m = Move(0.0, T, np.zeros(3), D * u, alpha, beta, lift, None, 0.0, tail, sub_start, sub_ratio * T)
        tt = np.linspace(0.0, m.total, 1500)
        D *= V / float(_speed(_Stroke(m, side * bow_frac * D).disp, tt).max())
    m = Move(0.0, T, np.zeros(3), D * u, alpha, beta, lift, None, 0.0, tail, sub_start, sub_ratio * T)
    return _Stroke(m, side * bow_frac * D), dict(V=V, D=D, alpha=alpha, beta=beta, tail=tail, elev=elev, u=u, T=T)


def _retraction(u: np.ndarray, rng: np.random.Generator, peak: float, d_lo: float = 0.12,
                d_hi: float = 0.28, turn: bool = False) -> tuple[np.ndarray, float, float]:
    """A retraction back towards the body and down: (displacement [m], duration [s], peak speed).
    ``turn``: the hand turns back without stopping, so it drops and swings aside more than it
    goes straight back (a loop, not a reversal)."""
    horiz = unit(np.array([u[0], u[1], 0.0]) + 1e-9)
    side = np.array([-horiz[1], horiz[0], 0.0]) * rng.choice([-1.0, 1.0])
    if turn:
        r = unit(-horiz * rng.uniform(0.1, 0.4) + side * rng.uniform(0.3, 0.7) - np.array([0, 0, rng.uniform(0.7, 1.0)]))
    else:
        r = unit(-horiz * rng.uniform(0.6, 1.0) + side * rng.normal(0, 0.3) - np.array([0, 0, rng.uniform(0.4, 0.9)]))
    d = rng.uniform(d_lo, d_hi)
    T = 1.875 * d / peak
    return d * r, T, peak


def jump_windows(clean: np.ndarray, lo: float, hi: float, n_lo: int, n_hi: int) -> list[tuple[int, int]]:
    """Every (k, L), L in [n_lo, n_hi], with ``clean[k + L]`` lying lo to hi metres from ``clean[k - 1]``:
    freezing samples k .. k + L - 1 at ``clean[k - 1]`` makes a lo-to-hi jump back at k + L."""
    out = []
    n = len(clean)
    for L in range(n_lo, n_hi + 1):
        if n - L - 1 < 1:
            break
        k = np.arange(1, n - L)
        d = np.linalg.norm(clean[k + L] - clean[k - 1], axis=1)
        out.extend((int(a), L) for a in k[(d >= lo) & (d <= hi)])
    return out


def simulate(spec: RecordingSpec, seed: int) -> Recording:
    """The motion of every body (``wrist``, ``cup``, ``table``) in one recording, cut as ``spec.cut`` says."""
    rng = trial_rng(seed, spec.key)
    missed: dict[str, int] = {}
    for attempt in range(400):
        if attempt == 200 and spec.strata is not None:  # the dealt z-scores cannot make this class: draw them
            spec = replace(spec, strata=None)
        got = _draw(spec, rng)
        if not isinstance(got, str):
            return _bodies(spec, rng, *got)
        missed[got] = missed.get(got, 0) + 1
    raise RuntimeError(f"{spec.key}: cannot draw a recording of class {spec.cut} ({spec.special or 'usable'}); "
                       f"missed: {missed}")


_Next = tuple[float, np.ndarray, float]  # the movement after the approach: (start [s], displacement [m], duration [s])
_Drawn = tuple[_Stroke, dict, _Next | None, tuple[int, int], dict]  # approach, its draws, next, window, events


def _draw(spec: RecordingSpec, rng: np.random.Generator) -> _Drawn | str:
    """One attempt: the underlying motion and the window, or why it misses the class.

    Every random number of the attempt is drawn first, in a fixed order; the window is then
    solved for (a start that puts the speed peak where the start class wants it, given the
    length the end class makes), so that few draws miss and the misses do not select fast
    or slow motions."""
    cut = spec.cut
    app, par = _approach(spec, rng)
    zl = rng.normal(0.0, 1.0) if spec.strata is None else (rng.normal(0.0, 1.0), spec.strata[2])[1]
    E = min(4.0, math.exp(spec.log_post + spec.post_sd * zl))  # how long the logger runs on after the approach stops
    u = rng.random(8)  # the window's uniforms: start, before/after the peak, end, hold, rest...
    fac_fast, fac_slow = rng.uniform(1.3, 2.5), rng.uniform(0.45, 0.85)
    big = spec.special == "damaged"
    r_disp, _, _ = _retraction(par["u"], rng, 1.0, 0.2 if big else 0.12, 0.28,
                               turn=cut.end.startswith("flow") and not big)
    drift_pk, drift_d = rng.uniform(0.04, 0.085), rng.uniform(0.025, 0.05)
    drift_dir = unit(rng.normal(0, 1, 3) * np.array([1.0, 1.0, 0.5 if spec.task == "handover" else 0.0]))
    if spec.task == "pick-place":
        drift_d = 0.022 + 0.013 * (drift_d - 0.025) / 0.025
    total = app.move.total
    tt = np.arange(-0.5, total + 0.5, 0.002)
    va = _speed(app.disp, tt)
    k_pk = int(np.argmax(va))
    t_pk, v_pk = float(tt[k_pk]), float(va[k_pk])
    t_stop = _last_above(va, tt, MOVING)
    if t_stop <= t_pk + 0.1:
        return "stop-before-peak"
    dec = (tt >= t_pk) & (tt <= t_stop)
    moving = np.flatnonzero(va > 1.2 * MOVING)
    t_moving = float(tt[moving[0]])  # the first instant the approach moves clearly

    def t_at_speed(speed: float) -> float:  # first time after the peak the approach is this slow
        sel = np.flatnonzero(dec & (va <= speed))
        return float(tt[sel[0]]) if sel.size else t_stop

    if cut.start == "early" and not spec.special:  # a recording that starts early in the reach is not long
        E = min(E, max(0.1, (t_pk - t_moving) / 0.14 - (t_stop - t_pk)))
    end = cut.end if spec.task == "handover" or cut.end in PICKPLACE_ENDS else "rest"
    if big:
        end = "hold-rest"

    def window(t0: float) -> tuple[float, _Next | None, float] | str:
        """(t1, next movement, hold) for a start at t0, or a reason."""
        v_vis = v_pk if t0 <= t_pk else float(np.interp(t0, tt, va))
        A = t_stop - t0
        E_ = min(max(E, spec.samples[0] / RATE_HZ - A), 0.9 * spec.samples[1] / RATE_HZ - A)
        if spec.special == "near-static":
            return t0 + min(2.0, max(0.5, 1.5 * E_)), None, 0.0
        if end == "decelerating":
            lo_t, hi_t = max(t0 + 0.2, t_at_speed(max(0.6 * v_vis, 0.08))), t_at_speed(0.06)
            if hi_t <= lo_t:
                return "decel-window"
            return lo_t + u[3] * (hi_t - lo_t), None, 0.0
        if end == "rest":
            return t_stop + max(0.08 + 0.12 * u[3], E_), None, 0.0
        if end == "drift":
            hold = max(0.1, min(1.5, 0.4 * E_))
            T_n = 1.875 * drift_d / drift_pk
            return t_stop + hold + T_n + 0.1 + 0.3 * u[5], (t_stop + hold, drift_d * drift_dir, T_n), hold
        fast = cut.fast
        peak = v_vis * (fac_fast if fast else fac_slow)
        peak = min(1.5, max(0.3 if fast else 0.16, peak))
        if not fast and peak >= 0.9 * v_vis:
            return "slow-not-slower"
        d = float(np.linalg.norm(r_disp))
        T_n = 1.875 * d / peak
        if end.startswith("flow"):
            # the hand turns back without resting: the latest turn at 0.3 to 0.5 of the peak speed or
            # earlier that keeps the speed above 0.05 m/s throughout
            t_r = t_at_speed(max(0.12, v_pk * (0.3 + 0.2 * u[4])))
            while True:
                m2 = Move(t_r, T_n, np.zeros(3), r_disp, 2.0, 2.0)
                tj = np.arange(t_pk, t_r + 0.5 * T_n, 0.004)
                if _speed(lambda x: app.disp(x) + m2.position(x), tj).min() >= 1.2 * MOVING:
                    break
                t_r -= 0.02
                if t_r < max(t0, t_pk) + 0.04:
                    return "flow-rests"
            hold = t_r - t_stop
        else:
            hold = max(0.12, min(2.5, E_ * (0.3 + 0.5 * u[4])))
            t_r = t_stop + hold
        nxt = (t_r, r_disp, T_n)
        if end.endswith("-cut"):
            # cut between the moment the retraction outruns the approach's visible peak and its own peak
            tr = np.arange(0.0, T_n, 0.002)
            vr = 1.875 * (d / T_n) * 16 * (tr / T_n) ** 2 * (1 - tr / T_n) ** 2
            far = np.cumsum(vr) * 0.002 >= 0.025  # and the hand is more than 2 cm away by then
            if fast:
                ok = np.flatnonzero((vr >= 1.08 * v_vis) & far)
                if not ok.size or tr[ok[0]] >= 0.5 * T_n:
                    return "never-outruns"
                return t_r + tr[ok[0]] + u[5] * (0.5 * T_n - tr[ok[0]]), nxt, hold
            return t_r + max(float(tr[np.argmax(far)]), (0.3 + 0.2 * u[5]) * T_n), nxt, hold
        return t_r + T_n + max(0.1 + 0.2 * u[5], min(2.0, E_ - hold - T_n)), nxt, hold

    # the start
    if spec.special == "near-static":
        t0 = t_stop + 0.3 + 0.5 * u[0]
    elif cut.start == "rest":
        t0 = -(0.12 + 0.28 * u[0])
    elif cut.start == "early":
        t0 = max(t_moving, t_pk * (0.15 + 0.55 * u[0]))
    elif u[1] < 0.4:
        t0 = t_pk
    else:
        t0 = t_pk + (t_at_speed(0.6 * v_pk) - t_pk) * u[0] ** 1.4
    got = window(t0)
    for _ in range(4):  # solve the start for the class given the length the end makes
        if isinstance(got, str) or spec.special:
            break
        L = got[0] - t0
        if cut.start == "peak" and u[1] < 0.4:
            t0_new = t_pk - 0.06 * u[2] * L
        elif cut.start == "early":
            t0_new = max(t_moving, min(t0, t_pk - (0.18 + 0.2 * u[2]) * L))
        elif cut.start == "rest":
            t0_new = min(t0, t_pk - (0.18 + 0.2 * u[2]) * L)
        else:
            break
        if abs(t0_new - t0) < 1e-4:
            break
        t0 = t0_new
        got = window(t0)
    if isinstance(got, str):
        return got
    t1, nxt, hold = got
    k0 = int(math.floor(t0 * RATE_HZ))
    k1 = int(math.ceil(t1 * RATE_HZ))
    n = k1 - k0 + 1
    if not spec.samples[0] <= n <= spec.samples[1]:
        return "samples"
    L = (n - 1) / RATE_HZ
    if spec.special == "" and spec.task == "handover":
        if cut.start == "peak" and t_pk - t0 > 0.08 * L:
            return "peak-start"
        if cut.start in ("early", "rest") and t_pk - t0 < 0.12 * L:
            return "early-start"
    return app, par, nxt, (k0, k1), dict(t_pk=t_pk, v_pk=v_pk, t_stop=t_stop, hold=hold, run_on=E, end=end)


def _bodies(spec: RecordingSpec, rng: np.random.Generator, app: _Stroke, par: dict, nxt: _Next | None,
            ks: tuple[int, int], ev: dict) -> Recording:
    """Positions and orientations of every body on the window's samples."""
    k0, k1 = ks
    k = np.arange(k0, k1 + 1, dtype=np.int64)
    t = k / RATE_HZ
    n = t.size
    if spec.task == "handover":
        start = np.array(HAND_POINT) + rng.normal(0, 0.02, 3) - app.move.p1
    else:
        end = np.array(PLACE_TARGET)
        off = rng.normal(0, 0.006, 2)
        off *= min(1.0, 0.015 / max(float(np.linalg.norm(off)), 1e-9))
        start = end + np.array([off[0], off[1], 0.0]) - app.move.p1
    disp = app.disp(t)
    if nxt is not None:
        t_n, d_n, T_n = nxt
        m2 = Move(t_n, T_n, np.zeros(3), d_n, 2.0, 2.0)
        disp = disp + m2.position(t)
    sway_amp = rng.uniform(*SWAY_M)
    sway = sines(rng, t, sway_amp, 0.2, 0.9, 2)
    if spec.task == "pick-place":  # a cup on the table does not sway
        moving = (t >= -0.05) & (t <= app.move.total + 0.1)
        sway = sway * moving[:, None] * 0.4
    clean = start + disp + sway
    tremor = sines(rng, t, rng.uniform(*TREMOR_M), 8.0, 12.0, 2)
    noise = NOISE_M
    # orientation: yaw, a slow wander and a tilt during the approach (careful: less)
    tilt = math.radians(spec.tilt_deg) * rng.uniform(0.8, 1.2)
    axis = unit(np.array([*rng.normal(0, 1, 2), 0.0]))
    g = app.move.progress(t)
    rv = np.outer(np.sin(np.pi * g) * tilt, axis)
    wander = sines(rng, t, math.radians(1.0), 0.1, 0.4, 2)
    q_yaw = qexp(np.array([0.0, 0.0, math.radians(spec.yaw_deg + rng.normal(0, 3))]))[0]
    bodies: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if spec.task == "handover":
        wq = qmul(np.broadcast_to(q_yaw, (n, 4)), qexp(rv + wander))
        wpos = clean + tremor
        cup_off = np.array([0.06, 0.0, 0.05])
        cpos = wpos + qrot(wq, cup_off)
        cq = qmul(wq, np.broadcast_to(qexp(np.array([0.0, 0.0, 0.4]))[0], (n, 4)))
        # the receiver takes the cup during the hold, or as the hand turns back without one
        u_rel = rng.uniform(0.3, 0.8) if nxt is not None else rng.uniform(0.1, 0.5)
        if nxt is None:
            t_rel = ev["t_stop"] + u_rel
        else:
            t_rel = ev["t_stop"] + ev["hold"] * u_rel if ev["hold"] > 0 else nxt[0]
        rel = t >= t_rel
        if rel.any():  # the receiver takes the cup and carries it away
            i = int(np.argmax(rel))
            away = np.outer(np.clip((t[rel] - t_rel) / 0.9, 0, 1), np.array([0.14, 0.02, 0.03]))
            cpos[rel] = cpos[i] + away
            cq[rel] = cq[i]
        bodies["wrist"] = (wpos + rng.normal(0, noise, wpos.shape), wq)
        bodies["cup"] = (cpos + rng.normal(0, noise, cpos.shape), cq)
    else:
        cq = qmul(np.broadcast_to(q_yaw, (n, 4)), qexp(rv + 0.3 * wander))
        cpos = clean + tremor * 0.5
        grasp = np.array([-0.06, -0.03, 0.05])
        t_go = app.move.total + rng.uniform(0.1, 0.25)
        ret = Move(t_go, 0.5, np.zeros(3), np.array([-0.1, -0.08, 0.1]), 2.0, 2.0)
        wpos = clean + grasp + ret.position(t) + sines(rng, t, sway_amp, 0.2, 0.9, 2) * (t >= t_go)[:, None]
        wq = qmul(np.broadcast_to(q_yaw, (n, 4)), qexp(rv + wander))
        bodies["cup"] = (cpos + rng.normal(0, noise, cpos.shape), cq)
        bodies["wrist"] = (wpos + tremor + rng.normal(0, noise, wpos.shape), wq)
    for name in ("wrist", "cup"):
        pos, q = bodies[name]
        q = q + rng.normal(0, 0.0003, q.shape)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        bodies[name] = (pos, q)
    tpos = np.array([0.45, 0.0, 0.73]) + np.zeros((n, 3))
    bodies["table"] = (tpos + rng.normal(0, 0.00015, tpos.shape), qexp(np.tile([0.0, 0.0, 0.01], (n, 1))))
    v = np.linalg.norm(np.gradient(clean, axis=0), axis=1) * RATE_HZ
    truth = RecordingTruth(
        cut=spec.cut, special=spec.special, t_start=float(t[0]), t_end=float(t[-1]), n=n,
        distance_m=par["D"], duration_s=app.move.total, alpha=par["alpha"], beta=par["beta"], tail=par["tail"],
        peak_speed=ev["v_pk"], elevation_deg=par["elev"], t_peak=ev["t_pk"], t_stop=ev["t_stop"],
        hold_s=ev["hold"] if nxt is not None else float(t[-1]) - ev["t_stop"],
        next_m=float(np.linalg.norm(nxt[1])) if nxt is not None else 0.0,
        next_peak=1.875 * float(np.linalg.norm(nxt[1])) / nxt[2] if nxt is not None else 0.0,
        run_on_s=ev["run_on"],
    )
    return Recording(t=t, frame=k, bodies=bodies, clean=clean, truth=truth, at_rest=v < 0.01)
