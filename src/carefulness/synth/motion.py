"""The motion model of the virtual participants: one reach, the noise on top, one trial's bodies.

Job: turn what one file's motion depends on (:class:`MotionSpec`, resolved by
:mod:`carefulness.synth.cohort`) into the noise-added position and orientation
of every body on the file's time axis (:class:`Simulation`), with the
noise-free figures of its reach (:class:`ReachTruth`). No file is written here
and nothing is damaged (that is :mod:`carefulness.synth.defects`).

Units and frame: metres, seconds, metres per second; angles in radians inside
(degrees only in :class:`Style` and :attr:`MotionSpec.yaw_deg`); orientations
are unit quaternions ``(x, y, z, w)``; capture frame Z up, sampled at
:data:`RATE_HZ` (120 Hz): frame ``k`` is at ``t = k / RATE_HZ``.

The model, word for word as ``logs/README.md`` states it, is :data:`MODEL_TEXT`.
Determinism: every random number of a trial's motion comes from
:func:`trial_rng` of the seed and the trial key.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np

#: The virtual-participant motion model (copied into ``logs/README.md``).
MODEL_TEXT = """A reach (handover: the wrist from its start to the meeting point; pick and place:
the cup from the pick to the place location) is a straight line of length ``d``
travelled with the progress ``g(tau) = I_tau(alpha + 1, beta + 1)``, ``tau = t / T``
(regularised incomplete beta; speed ``~ tau**alpha (1 - tau)**beta``).
``alpha = beta = 2`` is exactly the minimum-jerk profile; ``beta > alpha`` is a
time warp that moves the speed peak to ``alpha / (alpha + beta)`` and lengthens
the deceleration. Careful (full cup) motions are slower (larger ``T``) and more
skewed (larger ``beta``); they also leave a share ``c`` of the distance to a
slow minimum-jerk corrective sub-movement of duration ``T2`` that starts at 40
to 60 % of ``T`` and blends into the main stroke: the long, low-speed end of the deceleration seen in careful
approaches (``T`` plus the tail is the reach's nominal duration). Pick and
place adds a lift ``h * 4 g (1 - g)`` (3 to 6 cm) and ends within 2 cm of the
place location.

Per trial, from the participant's style for the condition (``T50``, ``beta0``,
``c0``, ``T2_50``) and the object's effect (duration factor, beta offset)::

    T     = T50 * object_factor * exp(N(0, 0.18))
    beta  = beta0 + object_beta + N(0, 0.25)      (>= 1.8)
    alpha = 2 + N(0, 0.15)                        (in [1.6, 2.4])
    d     = N(d0, 0.035)                          (handover [0.10, 0.35] m, pick-place [0.18, 0.35] m)
    c     = c0 * U(0.6, 1.4)                      (0 when c0 = 0)
    T2    = T2_50 * object_factor * exp(N(0, 0.25))

redrawn until the noise-free motion meets the figures measured on real
handovers: peak speed 0.3 to 1.1 m/s, and a segmented duration (speed above
0.05 m/s at onset, until below 0.03 m/s) of 0.4 to 1.5 s (empty) or 0.7 to
3.8 s (full); cells with no difference between conditions use 0.7 to 1.5 s for
both. On top: postural sway (up to 1.5 to 3 mm, 0.2 to 0.9 Hz), physiological
tremor (8 to 12 Hz, up to 0.2 to 0.6 mm), capture noise (0.2 mm per axis). Wrist orientation is a
quaternion (x, y, z, w): a participant yaw, a slow 1 degree wander and a tilt of
``tilt * sin(pi g)`` about a random horizontal axis during each reach (wrist,
careful: 3 to 5 degrees, more level; not careful: 12 to 18 degrees; p06 tilts
12 degrees anyway; the cup in pick and place: 2 to 2.5 versus 5 to 10 degrees).
In handovers the cup
rides in the hand (rigid offset); in pick and place the wrist approaches the
cup, carries it, lets go and retracts.

Per-participant styles are in :data:`PARTICIPANTS`; the hard cases in
:data:`HARD_CASES` (explicit, per file) and, at random per file, dropouts (1 to 3
gaps of 2 to 18 empty frames), marker glitches (single-frame jumps of 0.1 to
0.4 m) and frozen samples (6 to 20 repeated frames). :data:`EXPECTED_REJECTS`
lists the files a reader must reject, with why."""

RATE_HZ = 120.0  # capture (and export) rate [Hz]
PLACE_TARGET = (0.45, 0.0, 0.78)  # pick and place: where the cup is put down [m]
#: Ground-truth figures (measured on real handover captures) the generator meets:
#: segmented duration [s] per condition (``same``: a cell with no difference between conditions) ...
SEG_RANGE = {"empty": (0.4, 1.5), "full": (0.7, 3.8), "same": (0.7, 1.5)}
#: ... and peak speed [m/s].
PEAK_SPEED_RANGE = (0.3, 1.1)
ONSET_SPEED, OFFSET_SPEED = 0.05, 0.03  # segmentation thresholds of the ground truth [m/s]


@dataclass(frozen=True)
class Style:
    """Motion style of one participant in one condition."""

    duration_s: float  # median nominal reach duration T50 [s]
    beta: float  # deceleration exponent beta0 (alpha = 2): larger = longer deceleration
    tilt_deg: float  # wrist (or cup) tilt amplitude during the reach [deg]
    sub_frac: float = 0.0  # mean share of the distance left to a slow corrective sub-movement (careful)
    sub_s: float = 1.0  # median duration of that sub-movement [s]


@dataclass(frozen=True)
class MotionSpec:
    """Everything the motion of one file depends on (the cohort resolves it from its plan)."""

    key: str  # trial key participant/object/condition/trial: with the seed, it seeds the motion
    task: str  # handover | pick-place
    style: Style  # the participant's style for this condition (and object)
    seg_range: tuple[float, float]  # segmented duration [s] the reach must fall in
    duration_factor: float  # object effect on T and T2
    beta_offset: float  # object effect on beta
    distance_m: float  # mean reach distance d0 [m]
    yaw_deg: float  # the participant's wrist yaw [deg]
    hard: tuple[str, ...] = ()  # hard cases that change the motion: long-idle, multi-reach, run-on, mid-reach


@dataclass
class ReachTruth:
    """Noise-free figures of the trial's reach (the last one, before any run-on retraction)."""

    distance_m: float
    duration_s: float  # nominal duration of the whole reach (main stroke and corrective sub-movement) [s]
    alpha: float
    beta: float
    peak_speed: float  # noise-free peak speed of the tracked point [m/s]
    seg_duration_s: float  # noise-free segmented duration (onset 0.05, offset 0.03 m/s)
    peak_fraction: float  # time of peak speed / T
    onset_t: float  # time of the (last) reach onset on the file's time axis [s]
    start: tuple[float, float, float]  # [m]
    end: tuple[float, float, float]  # [m]
    reaches: list[tuple[float, float]] = field(default_factory=list)  # (t_start, t_end) of every reach [s]
    sub_frac: float = 0.0  # share of the distance covered by the corrective sub-movement
    main_duration_s: float = 0.0  # T of the main stroke [s]


@dataclass
class Sampled:
    """One file's motion at its samples, before it is written (what the writers and defects take)."""

    t: np.ndarray  # (N,) file time axis [s]
    frame: np.ndarray  # (N,) int, capture frame numbers
    bodies: dict[str, tuple[np.ndarray, np.ndarray]]  # name -> (position (N, 3) [m], quaternion xyzw (N, 4)), with noise
    clean: np.ndarray  # (N, 3) noise-free position of the tracked point [m]


@dataclass
class Simulation(Sampled):
    """One file's motion in the easy profile, with the ground truth of its reach (before file defects)."""

    reach: ReachTruth


def trial_rng(seed: int, key: str) -> np.random.Generator:
    """The generator of one file's stream: ``SeedSequence((seed, sha256(key) as uint32 words))``."""
    words = np.frombuffer(hashlib.sha256(key.encode("utf-8")).digest(), dtype="<u4")
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), *map(int, words)])))


# ----------------------------------------------------------------- the reach

_TAU = np.linspace(0.0, 1.0, 2001)


def beta_profile(alpha: float, beta: float) -> tuple[np.ndarray, np.ndarray]:
    """Progress g(tau) and its derivative dg/dtau on _TAU (beta speed profile, unit area)."""
    v = _TAU**alpha * (1.0 - _TAU) ** beta
    g = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(_TAU))])
    area = g[-1]
    return g / area, v / area


@dataclass
class Move:
    """A straight move from p0 to p1 starting at t0: a main beta-profile stroke of duration T covering
    (1 - sub_frac) of the way, plus (careful) a slow minimum-jerk corrective sub-movement covering
    sub_frac, starting at t0 + sub_start * T and lasting sub_T."""

    t0: float
    T: float
    p0: np.ndarray
    p1: np.ndarray
    alpha: float
    beta: float
    lift: float = 0.0
    tilt_axis: np.ndarray | None = None
    tilt_rad: float = 0.0
    sub_frac: float = 0.0
    sub_start: float = 0.0
    sub_T: float = 1.0

    @property
    def total(self) -> float:
        return max(self.T, self.sub_start * self.T + self.sub_T) if self.sub_frac else self.T

    def progress(self, t: np.ndarray) -> np.ndarray:
        g, _ = beta_profile(self.alpha, self.beta)
        out = (1.0 - self.sub_frac) * np.interp(np.clip((t - self.t0) / self.T, 0.0, 1.0), _TAU, g)
        if self.sub_frac:
            g2, _ = beta_profile(2.0, 2.0)
            tau2 = np.clip((t - self.t0 - self.sub_start * self.T) / self.sub_T, 0.0, 1.0)
            out = out + self.sub_frac * np.interp(tau2, _TAU, g2)
        return out

    def position(self, t: np.ndarray) -> np.ndarray:
        g = self.progress(t)
        p = self.p0 + np.outer(g, self.p1 - self.p0)
        p[:, 2] += self.lift * 4.0 * g * (1.0 - g)
        return p


def _speed_figures(m: Move) -> tuple[float, float, float]:
    """Noise-free (peak speed [m/s], segmented duration [s], peak time / total) of one move."""
    dt = 0.001
    t = m.t0 + np.arange(-0.01, m.total + 0.01 + dt / 2, dt)
    speed = np.linalg.norm(np.diff(m.position(t), axis=0), axis=1) / dt
    tm = 0.5 * (t[1:] + t[:-1]) - m.t0
    k = int(np.argmax(speed))
    above = np.nonzero(speed[: k + 1] >= ONSET_SPEED)[0]
    below = np.nonzero(speed[k:] < OFFSET_SPEED)[0]
    t_on = tm[above[0]] if above.size else 0.0
    t_off = tm[k + below[0]] if below.size else m.total
    return float(speed[k]), float(t_off - t_on), float(tm[k] / m.total)


def _draw_reach(m: MotionSpec, rng: np.random.Generator, d_axis: np.ndarray) -> tuple[dict, float]:
    """Parameters of the trial's reach (kwargs of Move) and its distance [m], redrawn until within the
    target figures."""
    style = m.style
    fac, badd = m.duration_factor, m.beta_offset
    lo_d = 0.10 if m.task == "handover" else 0.18
    lo, hi = m.seg_range
    for _ in range(500):
        kw = dict(
            T=style.duration_s * fac * math.exp(rng.normal(0.0, 0.18)),
            beta=max(1.8, style.beta + badd + rng.normal(0.0, 0.25)),
            alpha=min(2.4, max(1.6, 2.0 + rng.normal(0.0, 0.15))),
            lift=rng.uniform(0.03, 0.06) if m.task == "pick-place" else 0.0,
        )
        d = min(0.35, max(lo_d, rng.normal(m.distance_m, 0.035)))
        if style.sub_frac:
            kw.update(sub_frac=style.sub_frac * rng.uniform(0.6, 1.4), sub_start=rng.uniform(0.4, 0.6),
                      sub_T=style.sub_s * fac * math.exp(rng.normal(0.0, 0.25)))
        move = Move(0.0, p0=np.zeros(3), p1=d * d_axis, **kw)
        vpk, seg, _ = _speed_figures(move)
        if PEAK_SPEED_RANGE[0] <= vpk <= PEAK_SPEED_RANGE[1] and lo <= seg <= hi:
            return kw, d
    raise RuntimeError(f"{m.key}: cannot draw a reach within the target figures")


# --------------------------------------------------------------- geometry

def unit(v: np.ndarray) -> np.ndarray:
    """``v`` scaled to length 1."""
    return v / np.linalg.norm(v)


def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions (x, y, z, w), broadcasting over leading axes."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ], axis=-1)


def qexp(rv: np.ndarray) -> np.ndarray:
    """Rotation vector(s) [rad] -> unit quaternion(s) (x, y, z, w)."""
    rv = np.atleast_2d(rv)
    ang = np.linalg.norm(rv, axis=1)
    s = np.where(ang > 1e-12, np.sin(ang / 2) / np.where(ang > 1e-12, ang, 1.0), 0.5)
    return np.concatenate([rv * s[:, None], np.cos(ang / 2)[:, None]], axis=1)


def qrot(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vector v (3,) by quaternions q (N, 4) (x, y, z, w); returns (N, 3)."""
    u, w = q[:, :3], q[:, 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


# ------------------------------------------------------------- one trial

def sines(rng: np.random.Generator, t: np.ndarray, amp: float, f_lo: float, f_hi: float, n: int = 2) -> np.ndarray:
    """Sway, tremor or wander: sum of ``n`` sines per axis, frequencies in [f_lo, f_hi] Hz, amplitude up to ``amp``; (N, 3)."""
    out = np.zeros((t.size, 3))
    for _ in range(n):
        f = rng.uniform(f_lo, f_hi)
        ph = rng.uniform(0, 2 * np.pi, 3)
        a = amp * rng.uniform(0.5, 1.0, 3) / n
        out += a * np.sin(2 * np.pi * f * t[:, None] + ph)
    return out


def simulate(spec: MotionSpec, seed: int) -> Simulation:
    """The noise-added motion of every body (``wrist``, ``cup``, ``table``) in one file, with the
    ground truth of its reach (before file defects); random numbers from ``trial_rng(seed, spec.key)``."""
    rng = trial_rng(seed, spec.key)
    rp, d = _draw_reach(spec, rng, np.array([1.0, 0.0, 0.0]))
    T = rp["T"]
    hard = spec.hard
    tilt = math.radians(spec.style.tilt_deg) * rng.uniform(0.8, 1.2)
    yaw = math.radians(spec.yaw_deg + rng.normal(0, 3))
    q_yaw = qexp(np.array([0.0, 0.0, yaw]))[0]
    axis = unit(np.array([*rng.normal(0, 1, 2), 0.0]))
    moves: list[Move] = []
    wrist_moves: list[Move] = []
    if spec.task == "handover":
        start = np.array([0.0, -0.25, 0.95]) + rng.normal(0, 0.015, 3)
        u = unit(np.array([1.0, rng.normal(0, 0.15), rng.normal(0.25, 0.08)]))
        end = start + d * u
        pre = rng.uniform(2.6, 3.4) if "long-idle" in hard else rng.uniform(0.2, 0.5)
        hold = rng.uniform(0.15, 0.35)
        t_on = pre
        if "multi-reach" in hard:
            t = rng.uniform(0.8, 1.2)
            for _k in range(2):
                T_ret = rng.uniform(0.7, 1.0)
                moves.append(Move(t, p0=start, p1=end, tilt_axis=axis, tilt_rad=tilt, **rp))
                t += moves[-1].total + rng.uniform(0.4, 0.7)
                moves.append(Move(t, T_ret, end, start + rng.normal(0, 0.01, 3), 2.0, 2.0, 0.0, axis, 0.3 * tilt))
                start = moves[-1].p1
                end = start + d * u
                t += T_ret + rng.uniform(1.0, 1.6)
            t_on = t
        moves.append(Move(t_on, p0=start, p1=end, tilt_axis=axis, tilt_rad=tilt, **rp))
        t_end = t_on + moves[-1].total + hold
        if "run-on" in hard:
            T_ret = rng.uniform(0.6, 0.9)
            moves.append(Move(t_end, T_ret, end, end - 0.8 * d * u + rng.normal(0, 0.01, 3), 2.0, 2.0, 0.0, axis, 0.3 * tilt))
            t_end += T_ret + rng.uniform(0.2, 0.4)
        wrist_moves = moves
    else:
        tgt = np.array(PLACE_TARGET)
        ang = math.radians(rng.uniform(-150, -110))
        start = tgt + np.array([d * math.cos(ang), d * math.sin(ang), 0.0])
        off = rng.normal(0, 0.008, 2)
        off *= min(1.0, 0.018 / max(float(np.linalg.norm(off)), 1e-9))
        end = tgt + np.array([off[0], off[1], rng.normal(0, 0.0005)])
        # horizontal distance so that |start - end| = d
        dirv = unit(start - end)
        start = end + d * dirv
        start[2] = tgt[2]
        pre = rng.uniform(3.0, 3.5) if "long-idle" in hard else rng.uniform(0.7, 0.9)
        hold = rng.uniform(0.3, 0.5)
        t_on = pre
        moves.append(Move(t_on, p0=start, p1=end, tilt_axis=axis, tilt_rad=tilt, **rp))
        t_total = moves[-1].total
        t_end = t_on + t_total + hold
        grasp = np.array([-0.06, -0.03, 0.05])
        rest = start + np.array([-0.12, -0.10, 0.12]) + rng.normal(0, 0.01, 3)
        T_app = rng.uniform(0.45, 0.6)
        wrist_moves = [
            Move(t_on - T_app - 0.08, T_app, rest, start + grasp, 2.0, 2.0),
            Move(t_on, p0=start + grasp, p1=end + grasp, **rp),
            Move(t_on + t_total + 0.12, 0.5, end + grasp, end + grasp + np.array([-0.1, -0.08, 0.1]), 2.0, 2.0),
        ]
    t_start = 0.0
    if "mid-reach" in hard:
        t_start = t_on + rng.uniform(0.2, 0.45) * T
    f0 = int(round(t_start * RATE_HZ))
    f1 = int(round(t_end * RATE_HZ))
    frame = np.arange(f0, f1 + 1, dtype=np.int64)
    t = frame / RATE_HZ

    def path(ms: list[Move], first: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pos = np.repeat(first[None, :], t.size, axis=0)
        rv = np.zeros((t.size, 3))
        for m in ms:
            sel = t >= m.t0
            pos[sel] = m.position(t[sel])
            if m.tilt_axis is not None and m.tilt_rad:
                g = m.progress(t)
                rv += np.outer(np.sin(np.pi * g) * m.tilt_rad, m.tilt_axis)
        return pos, rv

    noise = 0.0002
    tremor = sines(rng, t, rng.uniform(0.0002, 0.0006), 8.0, 12.0, 2)
    sway = sines(rng, t, rng.uniform(0.0015, 0.003), 0.2, 0.9, 2)
    wander = sines(rng, t, math.radians(1.0), 0.1, 0.4, 2)
    bodies: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if spec.task == "handover":
        wpos, rv = path(wrist_moves, wrist_moves[0].p0)
        wq = qmul(np.broadcast_to(q_yaw, (t.size, 4)), qexp(rv + wander))
        wpos_n = wpos + tremor + sway
        cup_off = np.array([0.06, 0.0, 0.05])
        cpos = wpos_n + qrot(wq, cup_off)
        cq = qmul(wq, np.broadcast_to(qexp(np.array([0.0, 0.0, 0.4]))[0], (t.size, 4)))
        if "run-on" in hard:
            rel = t >= moves[-1].t0
            away = np.outer(np.clip((t[rel] - moves[-1].t0) / 0.8, 0, 1), np.array([0.15, 0.0, 0.02]))
            cpos[rel] = cpos[np.argmax(rel)] + away
            cq[rel] = cq[np.argmax(rel)]
        truth_pos = wpos
        bodies["wrist"] = (wpos_n + rng.normal(0, noise, wpos.shape), wq)
        bodies["cup"] = (cpos + rng.normal(0, noise, cpos.shape), cq)
    else:
        cpos, rv = path(moves, moves[0].p0)
        cq = qmul(np.broadcast_to(q_yaw, (t.size, 4)), qexp(rv + 0.3 * wander))
        moving = (t >= t_on - 0.05) & (t <= t_on + t_total + 0.1)
        cpos_n = cpos + (tremor + 0.5 * sway) * moving[:, None]
        wpos, wrv = path(wrist_moves, wrist_moves[0].p0)
        wq = qmul(np.broadcast_to(q_yaw, (t.size, 4)), qexp(wrv + wander + rv))
        truth_pos = cpos
        bodies["cup"] = (cpos_n + rng.normal(0, noise, cpos.shape), cq)
        bodies["wrist"] = (wpos + tremor + sway + rng.normal(0, noise, wpos.shape), wq)
    for name in ("wrist", "cup"):
        pos, q = bodies[name]
        q = q + rng.normal(0, 0.0003, q.shape)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        bodies[name] = (pos, q)
    tpos = np.array([0.45, 0.0, 0.73]) + np.zeros((t.size, 3))
    bodies["table"] = (tpos + rng.normal(0, 0.00015, tpos.shape), qexp(np.tile([0.0, 0.0, 0.01], (t.size, 1))))
    last = moves[-1] if "run-on" not in hard else moves[-2]
    vpk, seg, frac = _speed_figures(last)
    reach = ReachTruth(
        distance_m=d, duration_s=last.total, alpha=last.alpha, beta=last.beta, peak_speed=vpk,
        seg_duration_s=seg, peak_fraction=frac, onset_t=last.t0,
        start=tuple(float(v) for v in last.p0), end=tuple(float(v) for v in last.p1),
        reaches=[(m.t0, m.t0 + m.total) for m in moves if m.tilt_rad == tilt],
        sub_frac=last.sub_frac, main_duration_s=last.T,
    )
    return Simulation(t=t, frame=frame, bodies=bodies, clean=truth_pos, reach=reach)
