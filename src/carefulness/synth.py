"""The virtual cohort: a SYNTHETIC demo of the lab's recordings, byte for byte from a seed.

Everything this module writes is synthetic and says so (Motive take names and
notes hold ``SYNTHETIC``, C3D files a ``SYNTHETIC`` subject, ``participants.tsv``
``synthetic=yes``, ``README.md``). Nothing here was measured on a person.

Cohort (after the paper's protocol)
-----------------------------------
* Handovers: ``p01``..``p06`` x cups ``red-cup``, ``plastic-cup``, ``champagne``
  x ``empty``/``full`` x 5 trials. Tracked: rigid body ``wrist``.
* Pick and place: ``p07``..``p10`` x ``blue-mug`` x ``empty``/``full`` x 10
  trials. Tracked: rigid body ``cup``, placed near ``[0.45, 0.0, 0.78]`` m.

Layout ``<out>/<participant>/<object>/<condition>/<trial>.<ext>``; legacy CSV
trials are ``<n>_right.csv``. Capture frame: metres, Z up, 120 Hz.

Virtual-participant motion model
--------------------------------
A reach (handover: the wrist from its start to the meeting point; pick and place:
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
lists the files a reader must reject, with why.

Determinism: every file has its own numpy ``SeedSequence`` spawned from
``(seed, sha256("participant/object/condition/trial"))``; numbers are written
with fixed formats (``%.6f``); no clock, no dict-order or ``hash()`` dependence.
"""

from __future__ import annotations

import hashlib
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from carefulness.atomic import atomic_path, write_bytes

SEED = 20201026
RATE_HZ = 120.0
PLACE_TARGET = (0.45, 0.0, 0.78)
HANDOVER_OBJECTS = ("red-cup", "plastic-cup", "champagne")
PICKPLACE_OBJECTS = ("blue-mug",)
CONDITIONS = ("empty", "full")
MAX_GAP_S = 0.25
#: Ground-truth figures (measured on real handover captures) the generator meets.
SEG_RANGE = {"empty": (0.4, 1.5), "full": (0.7, 3.8), "same": (0.7, 1.5)}
PEAK_SPEED_RANGE = (0.3, 1.1)
ONSET_SPEED, OFFSET_SPEED = 0.05, 0.03


@dataclass(frozen=True)
class Style:
    """Motion style of one participant in one condition."""

    duration_s: float  # median nominal reach duration T50 [s]
    beta: float  # deceleration exponent beta0 (alpha = 2): larger = longer deceleration
    tilt_deg: float  # wrist (or cup) tilt amplitude during the reach [deg]
    sub_frac: float = 0.0  # mean share of the distance left to a slow corrective sub-movement (careful)
    sub_s: float = 1.0  # median duration of that sub-movement [s]


@dataclass(frozen=True)
class VirtualParticipant:
    id: str
    task: str  # handover | pick-place
    objects: tuple[str, ...]
    trials: int
    distance_m: float  # mean reach distance d0 [m]
    empty: Style
    full: Style
    formats: str  # human description
    traits: str
    same_style: tuple[str, ...] = ()  # objects with no difference between conditions
    same: Style | None = None  # the style they use in both conditions there
    yaw_deg: float = 0.0
    # column layout of Motive exports
    bodies: tuple[str, ...] = ("wrist", "cup")
    rb_markers: tuple[str, ...] = ()  # bodies whose rigid-body markers are exported
    labelled: tuple[str, ...] = ()  # bodies whose labelled markers (type Marker) are exported
    unlabelled: int = 1
    marker_trials: tuple[int, ...] | None = None  # trials whose exports hold the markers (None: all)
    non_ascii: str = ""  # text with non-ASCII characters in the take name / notes


PARTICIPANTS: tuple[VirtualParticipant, ...] = (
    VirtualParticipant(
        "p01", "handover", HANDOVER_OBJECTS, 5, 0.25,
        Style(0.85, 2.2, 16.0), Style(1.35, 3.6, 4.0, 0.15, 1.1),
        "Motive 1.23 (metres; wrist, cup)",
        "typical: full cup about 2x slower with a longer deceleration",
        yaw_deg=10.0,
    ),
    VirtualParticipant(
        "p02", "handover", HANDOVER_OBJECTS, 5, 0.22,
        Style(0.95, 2.0, 14.0), Style(1.5, 4.0, 3.0, 0.20, 1.3),
        "Motive 1.21 (old header, metres; wrist, cup; trials 1 to 3 also the wrist's rigid-body markers)",
        "typical, slow and very skewed with a full cup",
        yaw_deg=-8.0, rb_markers=("wrist",), marker_trials=(1, 2, 3),
    ),
    VirtualParticipant(
        "p03", "handover", HANDOVER_OBJECTS, 5, 0.28,
        Style(0.85, 2.3, 18.0), Style(1.3, 3.4, 5.0, 0.10, 0.9),
        "legacy CSV: red-cup and champagne t,x,y,z; plastic-cup frame,x,y,z",
        "typical; the paper's own legacy recording layout",
        yaw_deg=0.0,
    ),
    VirtualParticipant(
        "p04", "handover", HANDOVER_OBJECTS, 5, 0.20,
        Style(0.8, 2.1, 15.0), Style(1.3, 3.5, 4.0, 0.16, 1.0),
        "Motive 1.23 (metres; wrist, cup; trials 1 to 3 also labelled wrist markers)",
        "typical with red-cup and plastic-cup; NO difference between empty and full "
        "with the champagne glass (fragile: careful in both conditions)",
        same_style=("champagne",), same=Style(1.1, 3.0, 5.0, 0.06, 0.6),
        yaw_deg=20.0, labelled=("wrist",), marker_trials=(1, 2, 3),
    ),
    VirtualParticipant(
        "p05", "handover", HANDOVER_OBJECTS, 5, 0.30,
        Style(1.0, 2.4, 12.0), Style(1.7, 4.3, 3.0, 0.22, 1.8),
        "Motive 1.21 (old header, millimetres; wrist, cup); plastic-cup as C3D (mm; markers wrist, cup)",
        "slow and deliberate; full cup much slower",
        yaw_deg=-15.0, non_ascii="Sessão",
    ),
    VirtualParticipant(
        "p06", "handover", HANDOVER_OBJECTS, 5, 0.24,
        Style(0.7, 2.1, 17.0), Style(0.9, 2.5, 12.0),
        "Motive 1.23 (millimetres; wrist, cup)",
        "barely slows down with a full cup (small duration and skew difference, tilts anyway)",
        yaw_deg=5.0, non_ascii="Müller",
    ),
    VirtualParticipant(
        "p07", "pick-place", PICKPLACE_OBJECTS, 10, 0.28,
        Style(0.95, 2.2, 8.0), Style(1.5, 3.6, 2.0, 0.15, 1.2),
        "Motive 1.23 (metres; cup, wrist, and a table body in trials 1 to 3)",
        "typical pick and place",
        yaw_deg=0.0, bodies=("cup", "wrist", "table"),
    ),
    VirtualParticipant(
        "p08", "pick-place", PICKPLACE_OBJECTS, 10, 0.25,
        Style(1.0, 2.3, 9.0), Style(1.5, 3.8, 2.0, 0.18, 1.3),
        "Motive 1.21 (old header, millimetres; cup, wrist; odd trials also the cup's rigid-body markers)",
        "typical pick and place",
        yaw_deg=12.0, bodies=("cup", "wrist"), rb_markers=("cup",), marker_trials=(1, 3, 5, 7, 9), non_ascii="Sessão",
    ),
    VirtualParticipant(
        "p09", "pick-place", PICKPLACE_OBJECTS, 10, 0.30,
        Style(0.9, 2.2, 10.0), Style(1.4, 3.4, 2.5, 0.12, 1.0),
        "Motive 1.23 (metres; wrist, cup)",
        "typical pick and place",
        yaw_deg=-10.0, bodies=("wrist", "cup"), unlabelled=2,
    ),
    VirtualParticipant(
        "p10", "pick-place", PICKPLACE_OBJECTS, 10, 0.26,
        Style(1.2, 2.8, 5.0, 0.08, 0.8), Style(1.4, 3.3, 2.0, 0.13, 1.0),
        "Motive 1.23, odd trials in millimetres, even trials in metres (cup, wrist)",
        "careful-ish even with an empty cup: conditions overlap a lot",
        yaw_deg=25.0, bodies=("cup", "wrist"),
    ),
)
PARTICIPANT = {p.id: p for p in PARTICIPANTS}

#: Object effect on every participant: (duration factor, beta offset).
OBJECT_EFFECT = {"red-cup": (1.0, 0.0), "plastic-cup": (0.92, -0.1), "champagne": (1.12, 0.3), "blue-mug": (1.0, 0.0)}

#: Explicit hard cases, per trial key ``participant/object/condition/trial``.
HARD_CASES: dict[str, tuple[str, ...]] = {
    "p01/red-cup/empty/4": ("run-on",),
    "p01/red-cup/full/2": ("long-idle",),
    "p01/plastic-cup/full/3": ("run-on",),
    "p01/plastic-cup/full/5": ("reject-truncated",),
    "p01/champagne/full/1": ("run-on",),
    "p02/red-cup/empty/5": ("mid-reach",),
    "p02/champagne/full/3": ("long-idle",),
    "p03/red-cup/empty/5": ("multi-reach",),
    "p03/plastic-cup/full/2": ("run-on",),
    "p03/plastic-cup/full/4": ("reject-too-short",),
    "p03/champagne/empty/2": ("reject-single-row",),
    "p03/champagne/full/4": ("mid-reach",),
    "p04/red-cup/empty/3": ("reject-body-renamed",),
    "p04/red-cup/full/1": ("mid-reach",),
    "p04/plastic-cup/empty/2": ("mid-reach",),
    "p04/champagne/full/3": ("mid-reach",),
    "p05/red-cup/full/5": ("run-on",),
    "p05/plastic-cup/empty/3": ("run-on",),
    "p05/champagne/full/2": ("reject-long-gap",),
    "p06/red-cup/full/4": ("mid-reach",),
    "p06/champagne/empty/1": ("run-on",),
    "p07/blue-mug/empty/7": ("long-idle",),
    "p08/blue-mug/full/6": ("mid-reach",),
    "p09/blue-mug/full/3": ("mid-reach",),
    "p10/blue-mug/empty/9": ("long-idle",),
}
HARD_CASE_TEXT = {
    "run-on": "recording runs on past the handover: the wrist retracts (x grows again) and the cup leaves with the receiver",
    "long-idle": "about 3 s of idle before the reach",
    "mid-reach": "recording starts mid-reach (20 to 45 % into the motion; Motive: a sub-range export whose frames do not start at 0)",
    "multi-reach": "one long unsegmented recording (about 10 s): three reaches, the first two each followed by a hold, a return to the start and idle; the trial's reach is the last (its end is the final point)",
    "reject-truncated": "file truncated mid-line (copy interrupted): fewer rows than the header says, last row cut",
    "reject-body-renamed": "the wrist rigid body was left as `Rigid Body 1`: the tracked body `wrist` is missing",
    "reject-single-row": "a single row",
    "reject-too-short": "15 rows, fewer than the 24 valid samples a trial needs",
    "reject-long-gap": "the wrist is untracked for 0.8 s mid-reach, far longer than the 0.25 s that may be interpolated",
    "dropout": "short gaps of empty fields / missing rows (2 to 18 frames)",
    "glitch": "single-frame jump of the tracked point by 0.1 to 0.4 m",
    "frozen": "the tracked point repeats its value for 6 to 20 frames",
}
#: Files a reader or the ingest stage must reject: relative path -> reason.
EXPECTED_REJECTS: dict[str, str] = {
    "p01/plastic-cup/full/5.csv": "truncated mid-line",
    "p03/plastic-cup/full/4_right.csv": "too few samples (15 rows)",
    "p03/champagne/empty/2_right.csv": "single row",
    "p04/red-cup/empty/3.csv": "tracked body `wrist` missing (renamed `Rigid Body 1`)",
    "p05/champagne/full/2.csv": "gap of 0.8 s > max_gap_s 0.25 s",
}


@dataclass(frozen=True)
class FileSpec:
    participant: str
    object: str
    condition: str
    trial: int
    task: str
    fmt: str  # motive-1.23 | motive-1.21 | legacy-t | legacy-frame | c3d
    unit: str  # m | mm
    hard: tuple[str, ...]

    @property
    def key(self) -> str:
        return f"{self.participant}/{self.object}/{self.condition}/{self.trial}"

    @property
    def relpath(self) -> str:
        d = f"{self.participant}/{self.object}/{self.condition}"
        if self.fmt.startswith("legacy"):
            return f"{d}/{self.trial}_right.csv"
        return f"{d}/{self.trial}.{'c3d' if self.fmt == 'c3d' else 'csv'}"

    @property
    def body(self) -> str:
        return "wrist" if self.task == "handover" else "cup"


@dataclass
class TrialTruth:
    """Ground truth of one generated file (noise-free motion parameters and what was done to it)."""

    spec: FileSpec
    distance_m: float
    duration_s: float  # nominal duration of the whole reach (main stroke and corrective sub-movement) [s]
    alpha: float
    beta: float
    peak_speed: float  # noise-free peak speed of the tracked point [m/s]
    seg_duration_s: float  # noise-free segmented duration (onset 0.05, offset 0.03 m/s)
    peak_fraction: float  # time of peak speed / T
    onset_t: float  # time of the (last) reach onset on the file's time axis [s]
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    reaches: list[tuple[float, float]] = field(default_factory=list)  # (t_start, t_end) of every reach
    defects: list[str] = field(default_factory=list)  # applied defects (with where)
    n_rows: int = 0
    reject: str = ""
    sub_frac: float = 0.0  # share of the distance covered by the corrective sub-movement
    main_duration_s: float = 0.0  # T of the main stroke [s]


def plan() -> list[FileSpec]:
    """Every file of the cohort, in a fixed order."""
    out = []
    for p in PARTICIPANTS:
        for obj in p.objects:
            for cond in CONDITIONS:
                for n in range(1, p.trials + 1):
                    key = f"{p.id}/{obj}/{cond}/{n}"
                    out.append(FileSpec(p.id, obj, cond, n, p.task, *_format_of(p.id, obj, n), HARD_CASES.get(key, ())))
    return out


def _format_of(pid: str, obj: str, n: int) -> tuple[str, str]:
    if pid == "p01" or pid in ("p04", "p07", "p09"):
        return "motive-1.23", "m"
    if pid == "p02":
        return "motive-1.21", "m"
    if pid == "p08":
        return "motive-1.21", "mm"
    if pid == "p03":
        return ("legacy-frame" if obj == "plastic-cup" else "legacy-t"), "m"
    if pid == "p05":
        return ("c3d", "mm") if obj == "plastic-cup" else ("motive-1.21", "mm")
    if pid == "p06":
        return "motive-1.23", "mm"
    if pid == "p10":
        return "motive-1.23", ("mm" if n % 2 else "m")
    raise KeyError(pid)


def _rng(seed: int, key: str) -> np.random.Generator:
    words = np.frombuffer(hashlib.sha256(key.encode("utf-8")).digest(), dtype="<u4")
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), *map(int, words)])))


# --------------------------------------------------------------------- motion

_TAU = np.linspace(0.0, 1.0, 2001)


def _profile(alpha: float, beta: float) -> tuple[np.ndarray, np.ndarray]:
    """Progress g(tau) and its derivative dg/dtau on _TAU (beta speed profile, unit area)."""
    v = _TAU**alpha * (1.0 - _TAU) ** beta
    g = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(_TAU))])
    area = g[-1]
    return g / area, v / area


@dataclass
class _Move:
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
        g, _ = _profile(self.alpha, self.beta)
        out = (1.0 - self.sub_frac) * np.interp(np.clip((t - self.t0) / self.T, 0.0, 1.0), _TAU, g)
        if self.sub_frac:
            g2, _ = _profile(2.0, 2.0)
            tau2 = np.clip((t - self.t0 - self.sub_start * self.T) / self.sub_T, 0.0, 1.0)
            out = out + self.sub_frac * np.interp(tau2, _TAU, g2)
        return out

    def position(self, t: np.ndarray) -> np.ndarray:
        g = self.progress(t)
        p = self.p0 + np.outer(g, self.p1 - self.p0)
        p[:, 2] += self.lift * 4.0 * g * (1.0 - g)
        return p


def _speed_figures(m: _Move) -> tuple[float, float, float]:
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


def _draw_reach(p: VirtualParticipant, spec: FileSpec, rng: np.random.Generator, d_axis: np.ndarray) -> tuple[dict, Style]:
    """Parameters of the trial's reach (kwargs of _Move), redrawn until within the target figures."""
    same = spec.object in p.same_style
    style = p.same if same else (p.full if spec.condition == "full" else p.empty)
    assert style is not None
    fac, badd = OBJECT_EFFECT[spec.object]
    lo_d = 0.10 if p.task == "handover" else 0.18
    lo, hi = SEG_RANGE["same" if same else spec.condition]
    for _ in range(500):
        kw = dict(
            T=style.duration_s * fac * math.exp(rng.normal(0.0, 0.18)),
            beta=max(1.8, style.beta + badd + rng.normal(0.0, 0.25)),
            alpha=min(2.4, max(1.6, 2.0 + rng.normal(0.0, 0.15))),
            lift=rng.uniform(0.03, 0.06) if p.task == "pick-place" else 0.0,
        )
        d = min(0.35, max(lo_d, rng.normal(p.distance_m, 0.035)))
        if style.sub_frac:
            kw.update(sub_frac=style.sub_frac * rng.uniform(0.6, 1.4), sub_start=rng.uniform(0.4, 0.6),
                      sub_T=style.sub_s * fac * math.exp(rng.normal(0.0, 0.25)))
        m = _Move(0.0, p0=np.zeros(3), p1=d * d_axis, **kw)
        vpk, seg, _ = _speed_figures(m)
        if PEAK_SPEED_RANGE[0] <= vpk <= PEAK_SPEED_RANGE[1] and lo <= seg <= hi:
            kw["d"] = d
            return kw, style
    raise RuntimeError(f"{spec.key}: cannot draw a reach within the target figures")


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ], axis=-1)


def _qexp(rv: np.ndarray) -> np.ndarray:
    """Rotation vector(s) -> unit quaternion(s) (x, y, z, w)."""
    rv = np.atleast_2d(rv)
    ang = np.linalg.norm(rv, axis=1)
    s = np.where(ang > 1e-12, np.sin(ang / 2) / np.where(ang > 1e-12, ang, 1.0), 0.5)
    return np.concatenate([rv * s[:, None], np.cos(ang / 2)[:, None]], axis=1)


def _qrot(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vector v (3,) by quaternions q (N, 4)."""
    u, w = q[:, :3], q[:, 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


@dataclass
class Simulation:
    """One file's motion before it is written (before the random file defects)."""

    t: np.ndarray  # (N,) file time axis [s]
    frame: np.ndarray  # (N,) int, capture frame numbers
    bodies: dict[str, tuple[np.ndarray, np.ndarray]]  # name -> (position (N, 3) [m], quaternion xyzw (N, 4)), with noise
    clean: np.ndarray  # (N, 3) noise-free position of the tracked point [m]
    truth: TrialTruth


def _sway(rng: np.random.Generator, t: np.ndarray, amp: float, f_lo: float, f_hi: float, n: int = 2) -> np.ndarray:
    out = np.zeros((t.size, 3))
    for _ in range(n):
        f = rng.uniform(f_lo, f_hi)
        ph = rng.uniform(0, 2 * np.pi, 3)
        a = amp * rng.uniform(0.5, 1.0, 3) / n
        out += a * np.sin(2 * np.pi * f * t[:, None] + ph)
    return out


def simulate(spec: FileSpec, seed: int = SEED) -> Simulation:
    """The noise-added motion of every body in one file, with its ground truth (before file defects)."""
    p = PARTICIPANT[spec.participant]
    rng = _rng(seed, spec.key)
    rp, style = _draw_reach(p, spec, rng, np.array([1.0, 0.0, 0.0]))
    d = rp.pop("d")
    T = rp["T"]
    hard = spec.hard
    tilt = math.radians(style.tilt_deg) * rng.uniform(0.8, 1.2)
    yaw = math.radians(p.yaw_deg + rng.normal(0, 3))
    q_yaw = _qexp(np.array([0.0, 0.0, yaw]))[0]
    axis = _unit(np.array([*rng.normal(0, 1, 2), 0.0]))
    moves: list[_Move] = []
    wrist_moves: list[_Move] = []
    if p.task == "handover":
        start = np.array([0.0, -0.25, 0.95]) + rng.normal(0, 0.015, 3)
        u = _unit(np.array([1.0, rng.normal(0, 0.15), rng.normal(0.25, 0.08)]))
        end = start + d * u
        pre = rng.uniform(2.6, 3.4) if "long-idle" in hard else rng.uniform(0.2, 0.5)
        hold = rng.uniform(0.15, 0.35)
        t_on = pre
        if "multi-reach" in hard:
            t = rng.uniform(0.8, 1.2)
            for _k in range(2):
                T_ret = rng.uniform(0.7, 1.0)
                moves.append(_Move(t, p0=start, p1=end, tilt_axis=axis, tilt_rad=tilt, **rp))
                t += moves[-1].total + rng.uniform(0.4, 0.7)
                moves.append(_Move(t, T_ret, end, start + rng.normal(0, 0.01, 3), 2.0, 2.0, 0.0, axis, 0.3 * tilt))
                start = moves[-1].p1
                end = start + d * u
                t += T_ret + rng.uniform(1.0, 1.6)
            t_on = t
        moves.append(_Move(t_on, p0=start, p1=end, tilt_axis=axis, tilt_rad=tilt, **rp))
        t_end = t_on + moves[-1].total + hold
        if "run-on" in hard:
            T_ret = rng.uniform(0.6, 0.9)
            moves.append(_Move(t_end, T_ret, end, end - 0.8 * d * u + rng.normal(0, 0.01, 3), 2.0, 2.0, 0.0, axis, 0.3 * tilt))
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
        dirv = _unit(start - end)
        start = end + d * dirv
        start[2] = tgt[2]
        pre = rng.uniform(3.0, 3.5) if "long-idle" in hard else rng.uniform(0.7, 0.9)
        hold = rng.uniform(0.3, 0.5)
        t_on = pre
        moves.append(_Move(t_on, p0=start, p1=end, tilt_axis=axis, tilt_rad=tilt, **rp))
        t_total = moves[-1].total
        t_end = t_on + t_total + hold
        grasp = np.array([-0.06, -0.03, 0.05])
        rest = start + np.array([-0.12, -0.10, 0.12]) + rng.normal(0, 0.01, 3)
        T_app = rng.uniform(0.45, 0.6)
        wrist_moves = [
            _Move(t_on - T_app - 0.08, T_app, rest, start + grasp, 2.0, 2.0),
            _Move(t_on, p0=start + grasp, p1=end + grasp, **rp),
            _Move(t_on + t_total + 0.12, 0.5, end + grasp, end + grasp + np.array([-0.1, -0.08, 0.1]), 2.0, 2.0),
        ]
    t_start = 0.0
    if "mid-reach" in hard:
        t_start = t_on + rng.uniform(0.2, 0.45) * T
    f0 = int(round(t_start * RATE_HZ))
    f1 = int(round(t_end * RATE_HZ))
    frame = np.arange(f0, f1 + 1, dtype=np.int64)
    t = frame / RATE_HZ

    def path(ms: list[_Move], first: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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
    tremor = _sway(rng, t, rng.uniform(0.0002, 0.0006), 8.0, 12.0, 2)
    sway = _sway(rng, t, rng.uniform(0.0015, 0.003), 0.2, 0.9, 2)
    wander = _sway(rng, t, math.radians(1.0), 0.1, 0.4, 2)
    bodies: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if p.task == "handover":
        wpos, rv = path(wrist_moves, wrist_moves[0].p0)
        wq = _qmul(np.broadcast_to(q_yaw, (t.size, 4)), _qexp(rv + wander))
        wpos_n = wpos + tremor + sway
        cup_off = np.array([0.06, 0.0, 0.05])
        cpos = wpos_n + _qrot(wq, cup_off)
        cq = _qmul(wq, np.broadcast_to(_qexp(np.array([0.0, 0.0, 0.4]))[0], (t.size, 4)))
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
        cq = _qmul(np.broadcast_to(q_yaw, (t.size, 4)), _qexp(rv + 0.3 * wander))
        moving = (t >= t_on - 0.05) & (t <= t_on + t_total + 0.1)
        cpos_n = cpos + (tremor + 0.5 * sway) * moving[:, None]
        wpos, wrv = path(wrist_moves, wrist_moves[0].p0)
        wq = _qmul(np.broadcast_to(q_yaw, (t.size, 4)), _qexp(wrv + wander + rv))
        truth_pos = cpos
        bodies["cup"] = (cpos_n + rng.normal(0, noise, cpos.shape), cq)
        bodies["wrist"] = (wpos + tremor + sway + rng.normal(0, noise, wpos.shape), wq)
    for name in ("wrist", "cup"):
        pos, q = bodies[name]
        q = q + rng.normal(0, 0.0003, q.shape)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        bodies[name] = (pos, q)
    tpos = np.array([0.45, 0.0, 0.73]) + np.zeros((t.size, 3))
    bodies["table"] = (tpos + rng.normal(0, 0.00015, tpos.shape), _qexp(np.tile([0.0, 0.0, 0.01], (t.size, 1))))
    last = moves[-1] if "run-on" not in hard else moves[-2]
    vpk, seg, frac = _speed_figures(last)
    truth = TrialTruth(
        spec=spec, distance_m=d, duration_s=last.total, alpha=last.alpha, beta=last.beta, peak_speed=vpk,
        seg_duration_s=seg, peak_fraction=frac, onset_t=last.t0,
        start=tuple(float(v) for v in last.p0), end=tuple(float(v) for v in last.p1),
        reaches=[(m.t0, m.t0 + m.total) for m in moves if m.tilt_rad == tilt],
        sub_frac=last.sub_frac, main_duration_s=last.T,
    )
    return Simulation(t=t, frame=frame, bodies=bodies, clean=truth_pos, truth=truth)


# -------------------------------------------------------------------- defects

def _defects(sim: Simulation, rng: np.random.Generator, fmt: str) -> np.ndarray:
    """Apply random dropouts / glitches / frozen runs to the tracked body; return the untracked mask."""
    spec = sim.truth.spec
    n = sim.t.size
    missing = np.zeros(n, dtype=bool)
    pos, q = sim.bodies[spec.body]
    pos, q = pos.copy(), q.copy()
    p_drop, p_glitch, p_frozen = (0.35, 0.2, 0.15) if not fmt.startswith("legacy") else (0.45, 0.3, 0.35)
    if rng.random() < p_drop:
        for _ in range(int(rng.integers(1, 4))):
            L = int(rng.integers(2, 19))
            k = int(rng.integers(0, max(1, n - L)))
            if missing[max(0, k - 40): k + L + 40].any():
                continue
            missing[k: k + L] = True
            sim.truth.defects.append(f"dropout@{k}+{L}")
    if rng.random() < p_glitch:
        for _ in range(int(rng.integers(1, 3))):
            k = int(rng.integers(1, n - 1))
            if missing[k]:
                continue
            jump = _unit(rng.normal(0, 1, 3)) * rng.uniform(0.1, 0.4)
            pos[k] += jump
            sim.truth.defects.append(f"glitch@{k}")
    if rng.random() < p_frozen and n > 60:
        L = int(rng.integers(6, 21))
        k = int(rng.integers(1, n - L - 1))
        pos[k + 1: k + 1 + L] = pos[k]
        q[k + 1: k + 1 + L] = q[k]
        sim.truth.defects.append(f"frozen@{k + 1}+{L}")
    if "reject-long-gap" in spec.hard:
        k = int(round((sim.truth.onset_t + 0.2 * sim.truth.duration_s) * RATE_HZ)) - int(sim.frame[0])
        missing[k: k + 96] = True
        sim.truth.defects.append(f"gap@{k}+96")
    sim.bodies[spec.body] = (pos, q)
    return missing


# -------------------------------------------------------------------- writers

def _fmt_cols(cols: list[np.ndarray]) -> list[list[str]]:
    f = "%.6f".__mod__
    return [[f(v) if v == v else "" for v in c.tolist()] for c in cols]


def _rows(first: list[list[str]], cols: list[list[str]]) -> list[str]:
    return [",".join(r) for r in zip(*first, *cols)]


def _clock(spec: FileSpec) -> str:
    pi = int(spec.participant[1:])
    oi = (HANDOVER_OBJECTS + PICKPLACE_OBJECTS).index(spec.object)
    secs = 9 * 3600 + (pi - 1) * 2700 + oi * 900 + CONDITIONS.index(spec.condition) * 420 + spec.trial * 41
    h, m, s = secs // 3600, secs // 60 % 60, secs % 60
    return f"2020-10-26 {(h - 1) % 12 + 1:02d}.{m:02d}.{s:02d}.{(spec.trial * 137) % 1000:03d} {'AM' if h < 12 else 'PM'}"


def _motive(sim: Simulation, missing: np.ndarray, rng: np.random.Generator, seed: int) -> bytes:
    spec, p = sim.truth.spec, PARTICIPANT[sim.truth.spec.participant]
    new = spec.fmt == "motive-1.23"
    scale = 1000.0 if spec.unit == "mm" else 1.0
    n = sim.t.size
    bodies = tuple(b for b in p.bodies if not (b == "table" and spec.trial > 3))  # export preset changed mid-session
    names = {b: b for b in bodies}
    if "reject-body-renamed" in spec.hard:
        names["wrist"] = "Rigid Body 1"
    types, bnames, ids, kinds, axes, cols = [], [], [], [], [], []

    def add(typ: str, name: str, ident: str, kind_axes: list[tuple[str, str]], data: list[np.ndarray]) -> None:
        for (k, a), c in zip(kind_axes, data):
            types.append(typ), bnames.append(name), ids.append(ident), kinds.append(k), axes.append(a), cols.append(c)

    lost = {b: (missing if b == spec.body else np.zeros(n, bool)) for b in bodies}
    for b in bodies:
        if b != spec.body and b != "table" and rng.random() < 0.5:  # the other body drops out too, briefly
            L = int(rng.integers(2, 12))
            k = int(rng.integers(0, n - L))
            lost[b] = lost[b].copy()
            lost[b][k: k + L] = True
    mk_local = {"wrist": np.array([[0.03, 0.0, 0.01], [-0.02, 0.025, 0.0], [-0.01, -0.03, 0.015]]),
                "cup": np.array([[0.04, 0.0, 0.04], [-0.02, 0.035, 0.06], [-0.02, -0.035, 0.02]]),
                "table": np.array([[0.4, 0.3, 0.0], [-0.4, 0.3, 0.0], [0.0, -0.3, 0.0]])}
    for bi, b in enumerate(bodies):
        pos, q = sim.bodies[b]
        nm = names[b]
        lb = lost[b][:, None]
        qq = np.where(lb, np.nan, q)
        pp = np.where(lb, np.nan, pos * scale)
        err = np.where(lost[b], np.nan, np.abs(rng.normal(0.00022, 0.00006, n)) * scale)
        ident = f'"{hashlib.sha256(f"{seed}:{spec.key}:{b}".encode()).hexdigest()[:32].upper()}"' if not new else str(bi + 1)
        add("Rigid Body", nm, ident,
            [("Rotation", "X"), ("Rotation", "Y"), ("Rotation", "Z"), ("Rotation", "W"),
             ("Position", "X"), ("Position", "Y"), ("Position", "Z"),
             ("Error Per Marker" if not new else "Mean Marker Error", "")],
            [qq[:, 0], qq[:, 1], qq[:, 2], qq[:, 3], pp[:, 0], pp[:, 1], pp[:, 2], err])
    with_markers = p.marker_trials is None or spec.trial in p.marker_trials
    for b in p.rb_markers if with_markers else ():
        pos, q = sim.bodies[b]
        for j, loc in enumerate(mk_local[b]):
            mp = (pos + _qrot(q, loc) + rng.normal(0, 0.0002, pos.shape)) * scale
            mp[lost[b]] = np.nan
            qual = np.where(lost[b], np.nan, np.minimum(1.0, rng.normal(0.9985, 0.001, n)))
            nm = f"{names[b]}_{j + 1}" if not new else f"{names[b]}:Marker{j + 1}"
            ident = f"{bodies.index(b) + 1}:{j + 1}" if new else f'"{bodies.index(b) + 1:X}{j + 1:04d}"'
            add("Rigid Body Marker", nm, ident,
                [("Position", "X"), ("Position", "Y"), ("Position", "Z"), ("Marker Quality", "")],
                [mp[:, 0], mp[:, 1], mp[:, 2], qual])
    for b in p.labelled if with_markers else ():
        pos, q = sim.bodies[b]
        for j, loc in enumerate(mk_local[b]):
            mp = (pos + _qrot(q, loc) + rng.normal(0, 0.0002, pos.shape)) * scale
            mp[lost[b]] = np.nan
            add("Marker", f"{names[b]}:Marker{j + 1}", f"{bodies.index(b) + 1}:{j + 1}" if new else f"{j + 1:X}",
                [("Position", "X"), ("Position", "Y"), ("Position", "Z")], [mp[:, 0], mp[:, 1], mp[:, 2]])
    for j in range(p.unlabelled):
        mp = np.full((n, 3), np.nan)
        k = int(rng.integers(0, n - 10))
        L = int(rng.integers(3, min(40, n - k)))
        mp[k: k + L] = (np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.0, 2.0)]) + rng.normal(0, 0.0003, (L, 3))) * scale
        mid = 1000 + 7 * j + int(rng.integers(0, 7))
        add("Marker", f"Unlabeled {mid}" if new else f"Unlabeled:{mid}", str(mid) if new else f"8392B20CF49E3570{mid:X}",
            [("Position", "X"), ("Position", "Y"), ("Position", "Z")], [mp[:, 0], mp[:, 1], mp[:, 2]])

    take = f"SYNTHETIC {spec.participant} {spec.object} {spec.condition} {spec.trial}"
    if p.non_ascii == "Sessão":
        take = f"SYNTHETIC Sessão {int(spec.participant[1:])} {spec.participant} {spec.object} {spec.condition} {spec.trial}"
    notes = (f"SYNTHETIC virtual participant {spec.participant} (carefulness.synth seed {seed}); "
             f"{spec.task}; {spec.condition} {spec.object}; not a real recording")
    if p.non_ascii == "Müller":
        notes += "; operador: Müller"
    total = int(sim.frame[-1]) + 1 + (int(rng.integers(20, 200)) if "mid-reach" in spec.hard else 0)
    unit = "Millimeters" if spec.unit == "mm" else "Meters"
    head = ["Format Version", spec.fmt.split("-")[1], "Take Name", take]
    if new:
        head += ["Take Notes", notes]
    head += ["Capture Frame Rate", "120.000000", "Export Frame Rate", "120.000000",
             "Capture Start Time", _clock(spec), "Total Frames in Take", str(total),
             "Total Exported Frames", str(n), "Rotation Type", "Quaternion",
             "Length Units", unit, "Coordinate Space", "Global"]
    lab = (["", "Type"], ["", "Name"], ["", "ID"]) if new else (["", ""], ["", ""], ["", ""])
    lines = [",".join(head), "",
             ",".join(lab[0] + types), ",".join(lab[1] + bnames), ",".join(lab[2] + ids),
             ",".join(["", ""] + kinds),
             ",".join(["Frame", "Time (Seconds)" if new else "Time"] + axes)]
    first = [[str(int(f)) for f in sim.frame], ["%.6f" % v for v in sim.t.tolist()]]
    lines += _rows(first, _fmt_cols(cols))
    text = "\r\n".join(lines) + "\r\n"
    data = text.encode("utf-8")
    if "reject-truncated" in spec.hard:
        cut = len(data) * 2 // 5
        data = data[:cut]
        while data[-1:] in (b"\n", b"\r", b","):
            data = data[:-1]
    return data


def _legacy(sim: Simulation, missing: np.ndarray, rng: np.random.Generator) -> bytes:
    spec = sim.truth.spec
    pos = sim.bodies["wrist"][0].copy()
    frame = sim.frame - sim.frame[0] + (int(rng.integers(0, 5000)) if spec.fmt == "legacy-frame" else 0)
    if spec.fmt == "legacy-t":
        t0 = float(rng.uniform(0.0, 30.0)) if rng.random() < 0.5 else 0.0
        t = t0 + (sim.frame - sim.frame[0]) / RATE_HZ + rng.normal(0, 0.0002, sim.t.size)
        t = np.maximum.accumulate(t)
        keep = ~missing
        cols = _fmt_cols([t[keep], pos[keep, 0], pos[keep, 1], pos[keep, 2]])
        rows = [",".join(r) for r in zip(*cols)]
    else:
        pos[missing] = np.nan
        cols = _fmt_cols([pos[:, 0], pos[:, 1], pos[:, 2]])
        rows = [",".join(r) for r in zip([str(int(f)) for f in frame], *cols)]
    if "reject-single-row" in spec.hard:
        rows = rows[len(rows) // 2: len(rows) // 2 + 1]
    if "reject-too-short" in spec.hard:
        rows = rows[:15]
    sim.truth.n_rows = len(rows)
    return ("\n".join(rows) + "\n").encode("ascii")


def _c3d(sim: Simulation, missing: np.ndarray, path: Path, seed: int) -> None:
    import ezc3d

    spec = sim.truth.spec
    n = sim.t.size
    labels = ("wrist", "cup")
    pts = np.ones((4, len(labels), n))
    res = np.zeros((1, len(labels), n))
    for i, b in enumerate(labels):
        pts[:3, i, :] = sim.bodies[b][0].T * 1000.0
        res[0, i, :] = 0.25
    pts[:3, 0, missing] = 0.0
    res[0, 0, missing] = -1.0
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [RATE_HZ]
    c["parameters"]["POINT"]["LABELS"]["value"] = labels
    c["parameters"]["POINT"]["DESCRIPTIONS"]["value"] = ("SYNTHETIC wrist", "SYNTHETIC cup")
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c["data"]["points"] = pts
    c["data"]["meta_points"] = {"residuals": res, "camera_masks": np.zeros((7, len(labels), n), dtype=bool)}
    c.add_parameter("SUBJECTS", "NAMES", [f"SYNTHETIC {spec.participant}"])
    c.add_parameter("TRIAL", "DESCRIPTION", [f"SYNTHETIC {spec.key} seed {seed}"])
    with atomic_path(path) as tmp:
        c.write(str(tmp))


# ------------------------------------------------------------------ generate

def cohort(seed: int = SEED) -> list[TrialTruth]:
    """Ground truth of every file (simulates the motions; writes nothing)."""
    return [simulate(s, seed).truth for s in plan()]


def _write_one(spec: FileSpec, out: Path, seed: int) -> TrialTruth:
    sim = simulate(spec, seed)
    rng = _rng(seed, spec.key + "#file")
    missing = _defects(sim, rng, spec.fmt)
    sim.truth.n_rows = sim.t.size
    path = out / spec.relpath
    if spec.fmt.startswith("motive"):
        data = _motive(sim, missing, rng, seed)
        sim.truth.n_rows = data.count(b"\n") - 7 + (0 if data.endswith(b"\n") else 1)
        write_bytes(path, data)
    elif spec.fmt.startswith("legacy"):
        write_bytes(path, _legacy(sim, missing, rng))
    else:
        _c3d(sim, missing, path, seed)
    sim.truth.reject = EXPECTED_REJECTS.get(spec.relpath, "")
    sim.truth.defects[:0] = list(spec.hard)
    return sim.truth


def generate(out_dir: str | Path, seed: int = SEED) -> list[Path]:
    """Write the whole cohort under ``out_dir`` (deterministic in ``seed``); return the paths written."""
    out = Path(out_dir)
    truths = [_write_one(s, out, seed) for s in plan()]
    paths = [out / t.spec.relpath for t in truths]
    write_bytes(out / "participants.tsv", _participants_tsv(seed).encode("utf-8"))
    write_bytes(out / "synthetic_truth.tsv", _truth_tsv(truths).encode("utf-8"))
    write_bytes(out / "README.md", _readme(truths, seed).encode("utf-8"))
    return paths + [out / "participants.tsv", out / "synthetic_truth.tsv", out / "README.md"]


def _participants_tsv(seed: int) -> str:
    lines = ["participant\ttask\tsynthetic\tnotes"]
    for p in PARTICIPANTS:
        lines.append(f"{p.id}\t{p.task}\tyes\tSYNTHETIC virtual participant (carefulness.synth, seed {seed}); "
                     f"{p.traits}; formats: {p.formats}")
    return "\n".join(lines) + "\n"


TRUTH_COLUMNS = ("path", "participant", "task", "object", "condition", "trial", "format", "length_unit", "body",
                 "distance_m", "duration_s", "alpha", "beta", "peak_speed_mps", "seg_duration_s", "peak_fraction",
                 "onset_t_s", "n_rows", "hard_cases", "reject")


def _truth_tsv(truths: list[TrialTruth]) -> str:
    lines = ["\t".join(TRUTH_COLUMNS)]
    for t in truths:
        s = t.spec
        lines.append("\t".join([
            s.relpath, s.participant, s.task, s.object, s.condition, str(s.trial), s.fmt, s.unit, s.body,
            "%.4f" % t.distance_m, "%.4f" % t.duration_s, "%.3f" % t.alpha, "%.3f" % t.beta,
            "%.4f" % t.peak_speed, "%.4f" % t.seg_duration_s, "%.3f" % t.peak_fraction, "%.4f" % t.onset_t,
            str(t.n_rows), " ".join(t.defects), t.reject]))
    return "\n".join(lines) + "\n"


def _readme(truths: list[TrialTruth], seed: int) -> str:
    b = io.StringIO()
    w = b.write
    w("# logs/: the SYNTHETIC demo cohort\n\n")
    w("Every file here is **synthetic**: written by `carefulness.synth.generate(\"logs\", seed=%d)` " % seed)
    w("(`uv run python -m carefulness.synth logs --seed %d`), byte for byte the same on every run. " % seed)
    w("No person was recorded. It mimics the lab's formats (OptiTrack Motive CSV 1.21 and 1.23, the legacy "
      "per-trial CSV, C3D) and the figures measured on real handover captures, to exercise the pipeline.\n\n")
    w("Layout: `<participant>/<object>/<condition>/<trial>.{csv,c3d}` (legacy: `<n>_right.csv`), "
      "condition `empty` (not careful) or `full` (careful); `participants.tsv` (participant, task, synthetic, notes); "
      "`synthetic_truth.tsv` is the generator's ground truth per file (motion parameters, hard cases, expected "
      "rejection) and is not read by the pipeline. Capture frame: Z up, metres (or millimetres where the file "
      "says so), 120 Hz.\n\n")
    w("## Motion model\n\n")
    doc = (__doc__ or "").split("Virtual-participant motion model\n--------------------------------\n")[1]
    w(doc.split("Determinism:")[0].strip() + "\n\n")
    w("## Virtual participants\n\n")
    w("| participant | task | objects x conditions x trials | formats | d0 [m] | empty: T50 [s] / beta0 / c0 / T2_50 [s] / "
      "tilt [deg] | full: T50 [s] / beta0 / c0 / T2_50 [s] / tilt [deg] | traits |\n|---|---|---|---|---|---|---|---|\n")

    def st(x: Style) -> str:
        return f"{x.duration_s} / {x.beta} / {x.sub_frac} / {x.sub_s if x.sub_frac else '-'} / {x.tilt_deg}"

    for p in PARTICIPANTS:
        extra = ""
        if p.same_style and p.same:
            extra = f" ({', '.join(p.same_style)}, both conditions: {st(p.same)})"
        w(f"| {p.id} | {p.task} | {len(p.objects)} x 2 x {p.trials} | {p.formats} | {p.distance_m} | "
          f"{st(p.empty)} | {st(p.full)}{extra} | {p.traits} |\n")
    w("\nObject effects (duration factor, beta offset): "
      + ", ".join(f"`{k}` {v[0]}, {v[1]:+}" for k, v in OBJECT_EFFECT.items()) + ".\n\n")
    w("The one cup with no difference between conditions: `champagne` for `p04` (both conditions drawn from the "
      "same careful-like style: a fragile glass is handled carefully even when empty). Every other participant "
      "and object has a difference; it is small for `p06`, and `p10`'s conditions overlap a lot.\n\n")
    w("## Summary of the ground truth\n\n| task | condition | files | segmented duration [s] min / median / max | "
      "peak speed [m/s] min / median / max | speed peak at (fraction of the duration) median |\n|---|---|---|---|---|---|\n")
    for task in ("handover", "pick-place"):
        for cond in CONDITIONS:
            sel = [t for t in truths if t.spec.task == task and t.spec.condition == cond]
            sd = np.array([t.seg_duration_s for t in sel])
            pk = np.array([t.peak_speed for t in sel])
            fr = np.array([t.peak_fraction for t in sel])
            w(f"| {task} | {cond} | {len(sel)} | {sd.min():.2f} / {np.median(sd):.2f} / {sd.max():.2f} | "
              f"{pk.min():.2f} / {np.median(pk):.2f} / {pk.max():.2f} | {np.median(fr):.2f} |\n")
    w("\n## Hard cases\n\n| file | case | what |\n|---|---|---|\n")
    for t in truths:
        for h in t.spec.hard:
            w(f"| `{t.spec.relpath}` | {h} | {HARD_CASE_TEXT[h]} |\n")
    w("\nAt random (see `synthetic_truth.tsv`, column `hard_cases`, with the frame index): ")
    for kind in ("dropout", "glitch", "frozen"):
        nfiles = sum(any(d.startswith(kind + "@") for d in t.defects) for t in truths)
        w(f"{kind} in {nfiles} files ({HARD_CASE_TEXT[kind]}); ")
    w("other bodies (the cup in handovers, the wrist in pick and place) also drop out briefly; unlabelled markers "
      "appear for a few frames. Motive files have CRLF line ends; several have non-ASCII header text "
      "(`Sessão` in p05's and p08's take names, `Müller` in p06's take notes).\n\n")
    w("## Files that must be rejected\n\n| file | why |\n|---|---|\n")
    for k, v in EXPECTED_REJECTS.items():
        w(f"| `{k}` | {v} |\n")
    w("\nEvery other file must read. Do not edit files here by hand: change `src/carefulness/synth.py` and "
      "regenerate (the tests compare every file's SHA-256 with a fresh generation).\n")
    return b.getvalue()

