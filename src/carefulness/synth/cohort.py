"""The shipped demo cohort: SYNTHETIC recordings as hard as real ones, byte for byte from a seed.

Job: who the virtual participants are (:data:`PARTICIPANTS`: how fast they move,
how much a full cup slows them, how long their recordings run, their export
layouts), what the objects do (:data:`OBJECT_EFFECT`), the plan of files
(:func:`plan`: format, unit, cut class and defects of each), the files a person
would reject (:data:`EXPECTED_REJECTS`); :func:`generate` writes every file
(motion from :mod:`carefulness.synth.recording`, damage from
:mod:`carefulness.synth.defects`, bytes from :mod:`carefulness.synth.writers`)
and ``participants.tsv``, ``synthetic_truth.tsv`` and ``README.md``, whose
calibration table :mod:`carefulness.synth.calibration` measures. The easy
cohort of earlier versions (straight reaches, rarely cut) is the ``easy``
profile (:mod:`carefulness.synth.easy`).

Calibrated to aggregate figures measured on 77 real wrist recordings of the
paper's handover experiment (the project's notes on real captures): cut
mid-reach and run on at the real rates, participants who differ more than the
conditions do, objects that differ, the vertical component that carries the
signal, noise at rest, the legacy layouts as the lab's logger wrote them, and
the kinds of files a person rejects.

Everything this package writes is synthetic and says so (Motive take names and
notes hold ``SYNTHETIC``, C3D files a ``SYNTHETIC`` subject, ``participants.tsv``
``synthetic=yes``, ``README.md``). Nothing here was measured on a person.

Cohort
------
* Handovers: ``p01``..``p06`` x ``red-cup``, ``plastic-cup``, ``champagne`` x
  ``empty``/``full``, 3 to 6 trials per cell (``counts`` of each participant); 3 ``half`` trials
  (cup half full: known, unlabelled) of ``p02`` with the red cup. Tracked: rigid body ``wrist``.
* Pick and place: ``p07``..``p10`` x ``blue-mug`` x ``empty``/``full`` x 10
  trials. Tracked: rigid body ``cup``, placed near ``[0.45, 0.0, 0.78]`` m.

Layout ``<out>/<participant>/<object>/<condition>/<trial>.<ext>``; legacy CSV
trials are ``<n>_right.csv``. Capture frame: metres, Z up, 120 Hz.

Determinism: every file has its own numpy ``SeedSequence`` spawned from
``(seed, sha256(key))``; the cut classes are dealt to the trials by a
permutation drawn from ``(seed, "cut classes")``; numbers are written with fixed
formats (``%.6f``); no clock, no dict-order or ``hash()`` dependence.
"""

from __future__ import annotations

import io
import math
from dataclasses import KW_ONLY, dataclass, field, replace
from pathlib import Path

import numpy as np

from carefulness.io.atomic import write_bytes
from carefulness.synth import calibration, defects, writers
from carefulness.synth.motion import trial_rng
from carefulness.synth.recording import (
    END_TEXT, MODEL_TEXT, START_TEXT, TEMPO_SPEED, Cut, Recording, RecordingSpec, simulate,
)

SEED = 20201026
HANDOVER_OBJECTS = ("red-cup", "plastic-cup", "champagne")
PICKPLACE_OBJECTS = ("blue-mug",)
CONDITIONS = ("empty", "full")


@dataclass(frozen=True)
class VirtualParticipant:
    """One virtual participant: how they move, how many trials, and the layout of their exports."""

    id: str
    task: str  # handover | pick-place
    counts: dict[str, tuple[int, int]]  # object -> (empty trials, full trials)
    _: KW_ONLY
    speed: float  # offset of the log peak approach speed [log m/s]
    slow: float  # log full/empty peak approach speed, averaged over the objects
    linger: float  # log full/empty run-on time after the approach stops (the recording length follows)
    length: float  # offset of the log run-on time
    tempo: float  # offset of the log approach duration [log s]
    brisk: float  # log full/empty approach duration (negative: quicker with the full cup)
    elevation_deg: float  # offset of the approach elevation [deg]
    formats: str  # human description
    traits: str
    yaw_deg: float = 0.0
    half: int = 0  # trials of the half-full red cup
    bodies: tuple[str, ...] = ("wrist", "cup")
    rb_markers: tuple[str, ...] = ()  # bodies whose rigid-body markers are exported
    labelled: tuple[str, ...] = ()  # bodies whose labelled markers (type Marker) are exported
    unlabelled: int = 1
    marker_trials: tuple[int, ...] | None = None  # trials whose exports hold the markers (None: all)
    non_ascii: str = ""  # text with non-ASCII characters in the take name / notes

    @property
    def objects(self) -> tuple[str, ...]:
        return tuple(self.counts)


def _h(red: tuple[int, int], plastic: tuple[int, int], champagne: tuple[int, int]) -> dict[str, tuple[int, int]]:
    return {"red-cup": red, "plastic-cup": plastic, "champagne": champagne}


PARTICIPANTS: tuple[VirtualParticipant, ...] = (
    VirtualParticipant(
        "p01", "handover", _h((4, 5), (4, 5), (3, 4)), speed=0.10, slow=-0.35, linger=0.45, length=0.0,
        tempo=0.0, brisk=0.0, elevation_deg=0.0,
        formats="Motive 1.23 (metres; wrist, cup)", traits="typical: clearly slower with a full cup", yaw_deg=10.0,
    ),
    VirtualParticipant(
        "p02", "handover", _h((4, 4), (3, 4), (4, 3)), speed=-0.30, slow=-0.45, linger=0.60, length=0.15,
        tempo=0.05, brisk=0.0, elevation_deg=8.0,
        formats="Motive 1.21 (old header, metres; wrist, cup; trials 1 to 3 also the wrist's rigid-body markers)",
        traits="slow, and slower still with a full cup; 3 trials with a half-full red cup (unlabelled)",
        yaw_deg=-8.0, half=3, rb_markers=("wrist",), marker_trials=(1, 2, 3),
    ),
    VirtualParticipant(
        "p03", "handover", _h((5, 4), (4, 5), (4, 3)), speed=0.40, slow=-0.79, linger=0.80, length=-0.10,
        tempo=-0.05, brisk=0.0, elevation_deg=-8.0,
        formats="legacy CSV t,x,y,z", traits="fast, and slows down a lot with a full cup (the paper's own legacy layout)",
    ),
    VirtualParticipant(
        "p04", "handover", _h((3, 4), (4, 3), (4, 4)), speed=-0.20, slow=-0.25, linger=0.30, length=0.05,
        tempo=0.0, brisk=0.0, elevation_deg=5.0,
        formats="legacy CSV frame,x,y,z (the frame column counts logger ticks; about one row in ten tracked)",
        traits="typical; recorded with the lab's tick logger", yaw_deg=20.0,
    ),
    VirtualParticipant(
        "p05", "handover", _h((4, 4), (5, 4), (3, 4)), speed=-0.45, slow=-0.09, linger=0.35, length=0.15,
        tempo=0.08, brisk=0.0, elevation_deg=-6.0,
        formats="Motive 1.21 (old header, millimetres; wrist, cup); plastic-cup as C3D (mm; markers wrist, cup)",
        traits="slow and deliberate; barely slows down with a full cup", yaw_deg=-15.0, non_ascii="Sessão",
    ),
    VirtualParticipant(
        "p06", "handover", _h((4, 3), (4, 4), (4, 5)), speed=0.45, slow=-0.09, linger=-0.70, length=0.0,
        tempo=-0.05, brisk=-0.3, elevation_deg=3.0,
        formats="Motive 1.23 (millimetres; wrist, cup; trials 1 to 3 also labelled wrist markers)",
        traits="fast; barely slows down with a full cup, and is quicker with it: shorter recordings",
        yaw_deg=5.0, labelled=("wrist",), marker_trials=(1, 2, 3), non_ascii="Müller",
    ),
    VirtualParticipant(
        "p07", "pick-place", {"blue-mug": (10, 10)}, speed=0.05, slow=-0.45, linger=0.30, length=0.0,
        tempo=0.0, brisk=0.0, elevation_deg=0.0,
        formats="Motive 1.23 (metres; cup, wrist, and a table body in trials 1 to 3)", traits="typical pick and place",
        bodies=("cup", "wrist", "table"),
    ),
    VirtualParticipant(
        "p08", "pick-place", {"blue-mug": (10, 10)}, speed=-0.25, slow=-0.35, linger=0.25, length=0.1,
        tempo=0.05, brisk=0.0, elevation_deg=0.0,
        formats="Motive 1.21 (old header, millimetres; cup, wrist; odd trials also the cup's rigid-body markers)",
        traits="slow pick and place", yaw_deg=12.0, bodies=("cup", "wrist"), rb_markers=("cup",),
        marker_trials=(1, 3, 5, 7, 9), non_ascii="Sessão",
    ),
    VirtualParticipant(
        "p09", "pick-place", {"blue-mug": (10, 10)}, speed=0.30, slow=-0.25, linger=0.15, length=-0.05,
        tempo=-0.05, brisk=0.0, elevation_deg=0.0,
        formats="Motive 1.23 (metres; wrist, cup)", traits="fast pick and place", yaw_deg=-10.0,
        bodies=("wrist", "cup"), unlabelled=2,
    ),
    VirtualParticipant(
        "p10", "pick-place", {"blue-mug": (10, 10)}, speed=-0.10, slow=-0.08, linger=0.05, length=0.0,
        tempo=0.0, brisk=0.0, elevation_deg=0.0,
        formats="Motive 1.23, odd trials in millimetres, even trials in metres (cup, wrist)",
        traits="careful even with an empty cup: the conditions barely differ", yaw_deg=25.0, bodies=("cup", "wrist"),
    ),
)
PARTICIPANT = {p.id: p for p in PARTICIPANTS}

#: What each object adds to a participant's slow-down with a full cup [log] (about 0 over the cups).
OBJECT_EFFECT = {"red-cup": -0.30, "champagne": 0.08, "plastic-cup": 0.30, "blue-mug": 0.0}
#: Object offset of the log peak speed (the glass is handled a little more slowly in both conditions).
OBJECT_SPEED = {"red-cup": 0.0, "champagne": -0.06, "plastic-cup": 0.04, "blue-mug": 0.0}
# The cohort's constants, tuned until every figure of calibration.REAL lands in its band (the README
# prints the per-trial draws they enter). Per condition where a dict says so.
LOG_SPEED = -0.78  # mean log underlying peak approach speed, before the participant's offset [log m/s]
SPEED_SD = 0.24  # its trial-to-trial s.d. within a cell
LOG_DURATION = {"empty": math.log(0.86), "full": math.log(1.08)}  # mean log approach duration T [log s]
DURATION_SD = {"empty": 0.16, "full": 0.24}
ELEVATION = {"empty": 20.0, "full": 52.0}  # approach elevation above the horizontal [deg]: the vertical signal
BETA = {"empty": 2.1, "full": 3.0}  # deceleration skew of the speed profile
TAIL = {"empty": 0.15, "full": 0.2}  # share of the distance in the slow corrective tail
TAIL_RATIO = {"empty": 1.0, "full": 0.85}  # the tail's duration / T
TILT = {"handover": {"empty": 15.0, "full": 4.0}, "pick-place": {"empty": 8.0, "full": 2.0}}  # [deg]
LOG_POST = {"handover": math.log(0.42), "pick-place": math.log(0.6)}  # mean log run-on time E [log s]
POST_SD = {"empty": 0.48, "full": 1.35}  # its s.d. (a full cup: some very long recordings)
FRAME_SAMPLES = (80, 437)  # the tick-logger participant's recordings hold this many samples

#: Cut classes of the real recordings (out of 77): how they start and end (recording.START_TEXT, END_TEXT).
START_SHARE = {"rest": 1, "early": 11, "peak": 65}
END_SHARE = {"decelerating": 6, "flow-cut": 14, "flow-rest": 3, "hold-cut": 2, "hold-rest": 2, "drift": 5, "rest": 45}
SLOW_RETRACTION_SHARE = 1 / 16  # of the trials cut during a retraction, the retraction is slower than the approach
PICKPLACE_END_SHARE = {"decelerating": 8, "drift": 10, "rest": 82}
RUN_ON_ENDS = ("rest", "drift", "hold-cut", "hold-rest", "flow-rest")  # the end classes whose length the run-on time sets

#: The files a person would reject (and why), and the format-level rejects that exercise the readers.
#: key -> (kind, reason)
REJECTS: dict[str, tuple[str, str]] = {
    "p03/champagne/empty/2": ("one-row", "a single row"),
    "p03/plastic-cup/full/4": ("16-rows", "16 rows, fewer than the 24 valid samples a trial needs"),
    "p03/red-cup/empty/5": ("near-static", "near-static: the wrist travels under 1 cm (the logger ran after the handover)"),
    "p06/champagne/full/5": ("near-static", "near-static: the wrist travels under 1 cm (the logger ran after the handover)"),
    "p02/champagne/empty/4": ("damaged", "damaged: {frozen} frozen samples, then a {jump} cm single-frame jump back"),
    "p03/plastic-cup/empty/4": ("damaged", "damaged: {frozen} frozen samples, then a {jump} cm single-frame jump back"),
    "p01/plastic-cup/full/5": ("truncated", "truncated mid-line (copy interrupted): fewer rows than the header says"),
    "p06/red-cup/empty/3": ("body-renamed", "tracked body `wrist` missing (left as `Rigid Body 1`)"),
}
REJECT_KINDS = ("one-row", "16-rows", "near-static", "damaged", "truncated", "body-renamed")
PERSON_REJECTS = ("one-row", "16-rows", "near-static", "damaged")  # the kinds a person rejects on sight
_HARD = {"one-row": "reject-single-row", "16-rows": "reject-too-short", "truncated": "reject-truncated",
         "body-renamed": "reject-body-renamed"}


@dataclass(frozen=True)
class FileSpec(writers.FileLayout):
    """The plan of one file: whose trial, its format and unit, its cut, what makes it a reject."""

    participant: str
    object: str
    condition: str  # empty | full | half
    trial: int
    task: str
    fmt: str  # motive-1.23 | motive-1.21 | legacy-t | legacy-frame | c3d
    unit: str  # m | mm
    cut: Cut = Cut()
    reject: str = ""  # REJECT_KINDS, or ""
    strata: tuple[float, float, float] | None = None  # z-scores of speed, duration, recording length

    @property
    def hard(self) -> tuple[str, ...]:
        """The easy profile's names of what is done to the file (used by the shared defects)."""
        return (_HARD[self.reject],) if self.reject in _HARD else ()


@dataclass
class TrialTruth:
    """Ground truth of one generated file: its plan, its recording's truth and figures, what was done to it."""

    spec: FileSpec
    rec: Recording
    figures: calibration.TrialFigures
    defects: list[str] = field(default_factory=list)  # the defects applied (with where)
    n_rows: int = 0  # data rows in the file (a C3D: frames)
    reject: str = ""  # why a person or a reader rejects the file, or ""


def _format_of(pid: str, obj: str, n: int) -> tuple[str, str]:
    """(format, length unit) of participant ``pid``'s trial ``n`` with ``obj``."""
    table = {"p01": ("motive-1.23", "m"), "p02": ("motive-1.21", "m"), "p03": ("legacy-t", "m"),
             "p04": ("legacy-frame", "m"), "p06": ("motive-1.23", "mm"), "p07": ("motive-1.23", "m"),
             "p08": ("motive-1.21", "mm"), "p09": ("motive-1.23", "m")}
    if pid in table:
        return table[pid]
    if pid == "p05":
        return ("c3d", "mm") if obj == "plastic-cup" else ("motive-1.21", "mm")
    if pid == "p10":
        return "motive-1.23", ("mm" if n % 2 else "m")
    raise KeyError(pid)


def _relpath(key: str) -> str:
    pid, obj, cond, n = key.split("/")
    fmt, _ = _format_of(pid, obj, int(n))
    return f"{pid}/{obj}/{cond}/{n}" + ("_right.csv" if fmt.startswith("legacy") else ".c3d" if fmt == "c3d" else ".csv")


#: The rejected files by path: relative path -> kind.
EXPECTED_REJECTS: dict[str, str] = {_relpath(k): kind for k, (kind, _) in REJECTS.items()}


def _deal(n: int, shares: dict[str, int], rng: np.random.Generator) -> list[str]:
    """``n`` class names in the proportions of ``shares`` (largest remainders), spread evenly
    along the list (the j-th of a class's c instances near position (j + offset) / c, the
    offsets random): consecutive stretches of the list, one participant's trials, get close to
    the proportions too."""
    tot = sum(shares.values())
    raw = {k: n * v / tot for k, v in shares.items()}
    cnt = {k: int(math.floor(x)) for k, x in raw.items()}
    for k in sorted(raw, key=lambda k: (cnt[k] - raw[k], list(shares).index(k)))[: n - sum(cnt.values())]:
        cnt[k] += 1
    keyed = []
    for k in shares:
        off = float(rng.random())
        keyed += [((j + off) / cnt[k], list(shares).index(k), k) for j in range(cnt[k])]
    return [k for _, _, k in sorted(keyed)]


def _grouped(idx: list[int], specs: list[FileSpec], rng: np.random.Generator) -> list[int]:
    """``idx`` ordered participant by participant, each participant's trials in a random order."""
    out = []
    for p in PARTICIPANTS:
        mine = [i for i in idx if specs[i].participant == p.id]
        out += [mine[j] for j in rng.permutation(len(mine))]
    return out


def _quantiles(n: int, rng: np.random.Generator) -> list[float]:
    """``n`` standard-normal quantiles ``Phi^-1((i + 1/2) / n)`` scaled to s.d. 1, in a random order."""
    from statistics import NormalDist

    q = np.array([NormalDist().inv_cdf((i + 0.5) / n) for i in range(n)])
    if n > 1:
        q = q / q.std()
    return [float(round(x, 12)) for x in q[rng.permutation(n)]]


def plan(seed: int = SEED) -> list[FileSpec]:
    """Every file of the cohort, in a fixed order, with its format, cut class and reject kind."""
    base: list[FileSpec] = []
    for p in PARTICIPANTS:
        for obj, (ne, nf) in p.counts.items():
            for cond, count in (("empty", ne), ("full", nf)):
                for n in range(1, count + 1):
                    key = f"{p.id}/{obj}/{cond}/{n}"
                    base.append(FileSpec(p.id, obj, cond, n, p.task, *_format_of(p.id, obj, n),
                                         reject=REJECTS.get(key, ("", ""))[0]))
        for n in range(1, p.half + 1):
            base.append(FileSpec(p.id, "red-cup", "half", n, p.task, *_format_of(p.id, "red-cup", n)))
    rng = trial_rng(seed, "cut classes")
    out = list(base)
    for task in ("handover", "pick-place"):
        for cond in CONDITIONS:
            idx = [i for i, s in enumerate(base) if s.task == task and s.condition == cond
                   and s.reject not in ("near-static", "damaged")]
            starts = [c for _, c in sorted(zip(_grouped(idx, base, rng), _deal(len(idx), START_SHARE, rng)))]
            ends = [c for _, c in sorted(zip(_grouped(idx, base, rng),
                                             _deal(len(idx), END_SHARE if task == "handover" else PICKPLACE_END_SHARE, rng)))]
            cuts = [i for i, e in zip(idx, ends) if e.endswith("-cut")]
            fast = _deal(len(cuts), {"slow": 1, "fast": round(1 / SLOW_RETRACTION_SHARE) - 1}, rng)
            slow_at = {i for i, c in zip(cuts, fast) if c == "slow"}
            for i, st, en in zip(idx, starts, ends):
                out[i] = replace(base[i], cut=Cut(st, en, i not in slow_at))
            # the tick logger's recordings hold at least 80 samples: none of them is cut while still
            # decelerating (too short); each such class moves to another participant's resting trial
            for i in idx:
                if out[i].fmt == "legacy-frame" and out[i].cut.end == "decelerating":
                    j = next(j for j in idx if out[j].fmt != "legacy-frame" and out[j].cut.end == "rest")
                    out[i], out[j] = (replace(out[i], cut=replace(out[i].cut, end="rest")),
                                      replace(out[j], cut=replace(out[j].cut, end="decelerating")))
    # within each participant x object x condition cell, the trials' speed, duration and length
    # z-scores are a shuffled set of normal quantiles (mean 0, s.d. 1): the cells show the
    # participant's and the object's effects as designed, the trials vary as much as drawn ones
    # (speed and duration per cell; the run-on time per participant x condition over the trials whose
    # end class lets it set the length: rest, drift, hold-* and flow-rest)
    cells: dict[tuple[str, str, str], list[int]] = {}
    runs: dict[tuple[str, str], list[int]] = {}
    for i, s in enumerate(out):
        if s.condition in CONDITIONS and s.reject not in ("near-static", "damaged"):
            cells.setdefault((s.participant, s.object, s.condition), []).append(i)
            if s.cut.end in RUN_ON_ENDS:
                runs.setdefault((s.participant, s.condition), []).append(i)
    z_run = {}
    for idx in runs.values():
        z_run.update(zip(idx, _quantiles(len(idx), rng)))
    for idx in cells.values():
        zs = [_quantiles(len(idx), rng) for _ in range(2)]
        for j, i in enumerate(idx):
            out[i] = replace(out[i], strata=(zs[0][j], zs[1][j], z_run.get(i, 0.0)))
    for i, s in enumerate(out):
        if s.condition == "half":
            out[i] = replace(s, cut=Cut("peak", ("rest", "flow-cut", "hold-rest")[s.trial % 3]))
    return out


def recording_spec(spec: FileSpec) -> RecordingSpec:
    """What the recording of the file depends on: the participant, the object, the condition, the cut."""
    p = PARTICIPANT[spec.participant]
    cond = spec.condition
    effect = {"empty": 0.0, "full": 1.0, "half": 0.5}[cond]
    like = "empty" if cond == "empty" else "full"
    special = spec.reject if spec.reject in ("near-static", "damaged") else ""
    return RecordingSpec(
        key=spec.key, task=p.task,
        log_speed=LOG_SPEED + p.speed + OBJECT_SPEED[spec.object] + effect * (p.slow + OBJECT_EFFECT[spec.object]),
        speed_sd=SPEED_SD,
        log_duration=LOG_DURATION["empty"] + effect * (LOG_DURATION["full"] - LOG_DURATION["empty"] + p.brisk) + p.tempo,
        duration_sd=DURATION_SD[like],
        elevation_deg=ELEVATION["empty"] + effect * (ELEVATION["full"] - ELEVATION["empty"]) + p.elevation_deg,
        log_post=LOG_POST[p.task] + p.length + effect * p.linger, post_sd=POST_SD[like],
        beta=BETA["empty"] + effect * (BETA["full"] - BETA["empty"]),
        tail=TAIL["empty"] + effect * (TAIL["full"] - TAIL["empty"]),
        tail_ratio=TAIL_RATIO["empty"] + effect * (TAIL_RATIO["full"] - TAIL_RATIO["empty"]),
        tilt_deg=TILT[p.task][like], yaw_deg=p.yaw_deg, cut=spec.cut, strata=spec.strata, special=special,
        samples=FRAME_SAMPLES if spec.fmt == "legacy-frame" else (26, 100_000),
    )


def motive_take(spec: FileSpec, seed: int, rng: np.random.Generator) -> writers.MotiveTake:
    """What the file's Motive export holds besides the motion: the participant's layout, the take's text.
    Half the takes are sub-range exports (frames from the take's middle), half were started late."""
    p = PARTICIPANT[spec.participant]
    bodies = tuple(b for b in p.bodies if not (b == "table" and spec.trial > 3))  # export preset changed mid-session
    with_markers = p.marker_trials is None or spec.trial in p.marker_trials
    take = f"SYNTHETIC {spec.participant} {spec.object} {spec.condition} {spec.trial}"
    if p.non_ascii == "Sessão":
        take = f"SYNTHETIC Sessão {int(spec.participant[1:])} {spec.participant} {spec.object} {spec.condition} {spec.trial}"
    notes = (f"SYNTHETIC virtual participant {spec.participant} (carefulness.synth seed {seed}); "
             f"{spec.task}; {spec.condition} {spec.object}; not a real recording")
    if p.non_ascii == "Müller":
        notes += "; operador: Müller"
    return writers.MotiveTake(
        version=spec.fmt.split("-")[1], unit=spec.unit, bodies=bodies,
        names=defects.export_names(bodies, spec.hard),
        rb_markers=p.rb_markers if with_markers else (), labelled=p.labelled if with_markers else (),
        unlabelled=p.unlabelled, id_salt=f"{seed}:{spec.key}", take_name=take, notes=notes,
        start_time=_capture_start(spec), subrange=bool(rng.random() < 0.5),
    )


def _capture_start(spec: FileSpec) -> str:
    """Motive's Capture Start Time of the take: a fixed session schedule on 2020-10-26."""
    pi = int(spec.participant[1:])
    oi = (HANDOVER_OBJECTS + PICKPLACE_OBJECTS).index(spec.object)
    ci = ("empty", "full", "half").index(spec.condition)
    secs = 9 * 3600 + (pi - 1) * 2700 + oi * 900 + ci * 420 + spec.trial * 41
    h, m, s = secs // 3600, secs // 60 % 60, secs % 60
    return f"2020-10-26 {(h - 1) % 12 + 1:02d}.{m:02d}.{s:02d}.{(spec.trial * 137) % 1000:03d} {'AM' if h < 12 else 'PM'}"


# ------------------------------------------------------------------ generate

def simulate_file(spec: FileSpec, seed: int = SEED) -> Recording:
    """The recording of one file (before its defects)."""
    return simulate(recording_spec(spec), seed)


def ground_truth(seed: int = SEED) -> list[TrialTruth]:
    """Ground truth and figures of every file's recording, in plan order (simulates; writes nothing,
    so ``defects``, ``n_rows`` and ``reject`` are left empty)."""
    out = []
    for s in plan(seed):
        rec = simulate_file(s, seed)
        out.append(TrialTruth(spec=s, rec=rec, figures=calibration.trial_figures(rec.clean)))
    return out


def _reject_reason(spec: FileSpec, applied: list[str], n_rows: int) -> str:
    if not spec.reject:
        return ""
    reason = REJECTS[spec.key][1]
    if spec.reject == "damaged":
        d = next(a for a in applied if a.startswith("damaged@"))
        L = d.split("+")[1].split(":")[0]
        jump = d.split(":")[1].removesuffix("cm")
        reason = reason.format(frozen=L, jump=jump)
    return reason


def write_file(spec: FileSpec, out: Path, seed: int = SEED) -> TrialTruth:
    """Simulate, damage and write one file under ``out``; return its ground truth."""
    rec = simulate_file(spec, seed)
    figures = calibration.trial_figures(rec.clean)
    rng = trial_rng(seed, spec.key + "#file")
    missing, applied = defects.damage_realistic(rec, spec.body, rng, dropouts=spec.fmt.startswith(("motive", "c3d")),
                                                damaged=spec.reject == "damaged")
    n_rows = rec.t.size
    path = out / spec.relpath
    if spec.fmt.startswith("motive"):
        take = motive_take(spec, seed, rng)
        lost = defects.brief_dropouts(take.bodies, spec.body, missing, rng)
        if not take.subrange:  # the take was started by hand mid-reach: its frames count from 0
            rec.frame = rec.frame - rec.frame[0]
        else:  # a sub-range export of a longer take
            rec.frame = rec.frame - rec.frame[0] + int(rng.integers(60, 600))
        rec.t = rec.frame / 120.0
        data = defects.truncate(writers.motive_csv(rec, take, lost, rng), spec.hard)
        n_rows = data.count(b"\n") - 7 + (0 if data.endswith(b"\n") else 1)
        write_bytes(path, data)
    elif spec.fmt == "legacy-t":
        rows = defects.cut_rows(writers.legacy_rows(rec, missing, rng, frame_column=False), spec.hard, short_rows=16)
        n_rows = len(rows)
        write_bytes(path, writers.legacy_csv(rows))
    elif spec.fmt == "legacy-frame":
        rows = writers.legacy_tick_rows(rec, rng)
        n_rows = len(rows)
        write_bytes(path, writers.legacy_csv(rows))
    else:
        writers.write_c3d(path, rec, missing, subject=f"SYNTHETIC {spec.participant}",
                          description=f"SYNTHETIC {spec.key} seed {seed}")
    return TrialTruth(spec=spec, rec=rec, figures=figures, defects=applied, n_rows=n_rows,
                      reject=_reject_reason(spec, applied, n_rows))


def calibration_set(truths: list[TrialTruth]) -> list[calibration.Measured]:
    """The trials the real figures are compared with: handovers, empty or full, every file a person keeps
    (the format-level rejects are usable recordings: their motion counts)."""
    return [calibration.Measured(t.spec.participant, t.spec.object, t.spec.condition, t.figures) for t in truths
            if t.spec.task == "handover" and t.spec.condition in CONDITIONS and t.spec.reject not in PERSON_REJECTS]


def generate(out_dir: str | Path, seed: int = SEED, profile: str = "realistic") -> list[Path]:
    """Write the whole cohort under ``out_dir`` (deterministic in ``seed``); return the paths written.
    ``profile``: ``realistic`` (this cohort, the shipped ``logs/``) or ``easy`` (:mod:`carefulness.synth.easy`)."""
    if profile == "easy":
        from carefulness.synth import easy

        return easy.generate(out_dir, seed)
    if profile != "realistic":
        raise ValueError(f"unknown cohort profile {profile!r} (realistic, easy)")
    out = Path(out_dir)
    truths = [write_file(s, out, seed) for s in plan(seed)]
    return writers.write_cohort_index(out, [out / t.spec.relpath for t in truths], PARTICIPANTS, seed,
                                      truth_tsv=_truth_tsv(truths), readme=readme(truths, seed, out))


TRUTH_COLUMNS = ("path", "participant", "task", "object", "condition", "trial", "format", "length_unit", "body",
                 "start", "end", "retraction_faster", "n_samples", "n_rows", "recording_s", "distance_m",
                 "duration_s", "alpha", "beta", "tail", "underlying_peak_mps", "elevation_deg", "hold_s",
                 "next_m", "next_peak_mps", "first_speed_mps", "peak_speed_mps", "main_duration_s", "reach_m",
                 "z_excursion_m", "travel_m", "defects", "reject")


def _truth_tsv(truths: list[TrialTruth]) -> str:
    lines = ["\t".join(TRUTH_COLUMNS)]
    for t in truths:
        s, r, f = t.spec, t.rec.truth, t.figures
        special = s.reject in ("near-static", "damaged")
        lines.append("\t".join([
            s.relpath, s.participant, s.task, s.object, s.condition, str(s.trial), s.fmt, s.unit, s.body,
            "-" if special else s.cut.start, s.reject if special else s.cut.end,
            ("yes" if s.cut.fast else "no") if s.cut.end.endswith("-cut") and not special else "-",
            str(r.n), str(t.n_rows), "%.4f" % f.recording_s, "%.4f" % r.distance_m, "%.4f" % r.duration_s,
            "%.3f" % r.alpha, "%.3f" % r.beta, "%.3f" % r.tail, "%.4f" % r.peak_speed, "%.1f" % r.elevation_deg,
            "%.3f" % r.hold_s, "%.4f" % r.next_m, "%.4f" % r.next_peak, "%.4f" % f.first_speed,
            "%.4f" % f.peak_speed, "%.4f" % f.main_duration_s, "%.4f" % f.reach_m, "%.4f" % f.z_excursion_m,
            "%.4f" % f.travel_m, " ".join(t.defects), t.reject]))
    return "\n".join(lines) + "\n"


#: Why a figure of the calibration table is where it is (printed in its note column).
NOTES: dict[str, str] = {}


def noise_figure(truths: list[TrialTruth]) -> float:
    """RMS of the second difference at rest [m], over the usable handover files' tracked point (the
    written samples' noisy positions, before defects are applied is not needed: defects are excluded)."""
    num, cnt = 0.0, 0
    for t in truths:
        if t.spec.task != "handover" or t.spec.reject in PERSON_REJECTS:
            continue
        pos = t.rec.bodies["wrist"][0]
        mask = t.rec.at_rest.copy()
        for d in t.defects:  # leave out the samples a defect touched
            kind, where = d.split("@")
            k = int(where.split("+")[0].split(":")[0])
            L = int(where.split("+")[1].split(":")[0]) if "+" in where else 1
            mask[max(0, k - 2): k + L + 2] = False
        rms, m = calibration.noise_at_rest(pos, mask)
        if m:
            num += rms**2 * m
            cnt += m
    return math.sqrt(num / cnt)


def readme(truths: list[TrialTruth], seed: int, out: Path | None = None) -> str:
    """The cohort's README.md (``out``: where the files are, for their sizes)."""
    b = io.StringIO()
    w = b.write
    w("# logs/: the SYNTHETIC demo cohort\n\n")
    w("Every file here is **synthetic**: written by `carefulness.synth.generate(\"logs\", seed=%d)` " % seed)
    w("(`uv run carefulness synth --out logs --seed %d`), byte for byte the same on every run. " % seed)
    w("No person was recorded. It mimics the lab's formats (OptiTrack Motive CSV 1.21 and 1.23, the legacy "
      "per-trial CSV in both its layouts, C3D) and is calibrated to the aggregate figures measured on 77 real "
      "wrist recordings of the paper's handover experiment, so that it is as hard as real data: recordings cut "
      "mid-reach that run on past the handover, participants who differ more than the conditions do, objects that "
      "differ, and the files a person would reject. The calibration table below is measured on the cohort by "
      "`carefulness.synth.calibration`; expect every figure the workflow shows to be much lower than on the easy "
      "cohort of earlier versions (still available as `generate(out, seed, profile=\"easy\")`).\n\n")
    w("Layout: `<participant>/<object>/<condition>/<trial>.{csv,c3d}` (legacy: `<n>_right.csv`), "
      "condition `empty` (not careful), `full` (careful) or `half` (cup half full: a real condition of the "
      "paper's recordings, known but unlabelled); `participants.tsv` (participant, task, synthetic, notes); "
      "`synthetic_truth.tsv` is the generator's ground truth per file (cut class, motion parameters, measured "
      "figures, defects, why a file must be rejected) and is not read by the pipeline. Capture frame: Z up, "
      "metres (or millimetres where the file says so), 120 Hz.\n\n")
    w("## Motion model\n\n" + MODEL_TEXT + "\n\n" + _parameters_text() + "\n\n")
    w("## How the recordings are cut\n\nEach usable handover trial gets a start and an end class, dealt in the "
      "proportions of the 77 real recordings (per condition; pick and place: its own end shares):\n\n"
      "| class | what | real (of 77) | handover files | pick-place files |\n|---|---|---|---|---|\n")
    usable = [t for t in truths if t.spec.condition in CONDITIONS and t.spec.reject not in ("near-static", "damaged")]
    for name, text in START_TEXT.items():
        nh = sum(t.spec.cut.start == name for t in usable if t.spec.task == "handover")
        npp = sum(t.spec.cut.start == name for t in usable if t.spec.task == "pick-place")
        w(f"| start: {name} | {text} | {START_SHARE[name]} | {nh} | {npp} |\n")
    for name, text in END_TEXT.items():
        nh = sum(t.spec.cut.end == name for t in usable if t.spec.task == "handover")
        npp = sum(t.spec.cut.end == name for t in usable if t.spec.task == "pick-place")
        w(f"| end: {name} | {text} | {END_SHARE[name]} | {nh} | {npp} |\n")
    nslow = sum(t.spec.cut.end.endswith("-cut") and not t.spec.cut.fast for t in usable)
    w(f"\nOf the trials cut during a retraction, {nslow} retract more slowly than they approached; the others are "
      "cut after the retraction outran the approach (their fastest motion is in the last 10 %). Motive takes are "
      "cut the same way: half are sub-range exports (frames from the middle of a longer take), half were started "
      "by hand mid-reach (frames from 0).\n\n")
    w("## Virtual participants\n\n| participant | task | trials (empty / full per object) | formats | "
      "speed[p] | slow[p] | linger[p] | length[p] | tempo[p] | brisk[p] | elevation[p] [deg] | traits |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    for p in PARTICIPANTS:
        cells = ", ".join(f"{o} {e}/{f}" for o, (e, f) in p.counts.items()) + (f", red-cup half {p.half}" if p.half else "")
        w(f"| {p.id} | {p.task} | {cells} | {p.formats} | {p.speed:+.2f} | {p.slow:+.2f} | {p.linger:+.2f} | "
          f"{p.length:+.2f} | {p.tempo:+.2f} | {p.brisk:+.2f} | {p.elevation_deg:+g} | {p.traits} |\n")
    w("\nIn logs: speed[p] offsets the peak speed, slow[p] is the slow-down with a full cup (averaged over the cups), "
      "linger[p] the full/empty run-on time, tempo[p] and brisk[p] the duration offset and its full/empty change "
      "(negative: quicker with a full cup). The slow-down with a full cup is the participant's plus the object's: "
      + ", ".join(f"`{k}` {v:+.2f}" for k, v in OBJECT_EFFECT.items())
      + " (strong with the red cup, weak with the champagne glass, absent with the plastic cup; the blue mug is "
        "the pick-and-place object). The paper's training split is p01 to p03 with the red cup "
        "(`workflow/config.yaml`); every other handover trial is the test set.\n\n")
    cal = calibration_set(truths)
    values = calibration.cohort_figures(cal)
    values["noise_rms_mm"] = 1000 * noise_figure(truths)
    rows = calibration.calibration_table(values, NOTES)
    w("## The cohort beside reality\n\nMeasured by `carefulness.synth.calibration` on the noise-free motion of the "
      f"{len(cal)} handover trials a person keeps (empty and full; definitions in that module), beside the figures "
      "of the 77 real recordings, with the band each must land in (`tests/test_synth_calibration.py` checks them).\n\n")
    w(calibration.table_markdown(rows, len(cal)))
    w(f"\nNoise at rest (RMS of the second difference of the written positions, per axis, where the wrist rests): "
      f"{values['noise_rms_mm']:.3f} mm (real: about 0.25 mm).\n\n")
    w(_pickplace_text(truths))
    frame = [t for t in truths if t.spec.fmt == "legacy-frame"]
    if frame and out is not None:
        w(_frame_figures(frame, out))
    w("## Defects\n\nAt random (see `synthetic_truth.tsv`, column `defects`, with the sample index): ")
    for kind, text in (("dropout", "short runs of 2 to 18 untracked frames (Motive and C3D only: the real legacy "
                        "files have no untracked rows)"),
                       ("frozen", "3 to 20 frozen samples while the hand moves, then a jump back (bridgeable)"),
                       ("glitch", "a single-frame marker glitch of 5 to 15 cm")):
        nfiles = sum(any(d.startswith(kind + "@") for d in t.defects) for t in truths)
        w(f"{kind} in {nfiles} files ({text}); ")
    w("the cup (in handovers) and the wrist (in pick and place) also drop out briefly in Motive files; unlabelled "
      "markers appear for a few frames. Motive files have CRLF line ends; several have non-ASCII header text "
      "(`Sessão` in p05's and p08's take names, `Müller` in p06's take notes).\n\n")
    w("## Files that must be rejected\n\nThe kinds a person rejects on sight, as in the real recordings (one "
      "one-row file, one 16-row file, two near-static, two damaged), and two format-level rejects that exercise "
      "the readers:\n\n| file | kind | why |\n|---|---|---|\n")
    for t in truths:
        if t.reject:
            w(f"| `{t.spec.relpath}` | {t.spec.reject} | {t.reject} |\n")
    w("\nEvery other file must be read and used as a trial. Do not edit files here by hand: change "
      "`src/carefulness/synth/` and regenerate (the tests compare every file's SHA-256 with a fresh generation).\n")
    if out is not None:
        w(_sizes(truths, out))
    return b.getvalue()


def _pickplace_text(truths: list[TrialTruth]) -> str:
    """Pick and place measured the same way (no real figures to compare with)."""
    pp = [calibration.Measured(t.spec.participant, t.spec.object, t.spec.condition, t.figures) for t in truths
          if t.spec.task == "pick-place" and t.spec.condition in CONDITIONS]
    if not pp:
        return ""
    v = calibration.cohort_figures(pp)
    ratios = ", ".join(f"{p.id} {v[p.id + '.log_speed_ratio']:+.2f}" for p in PARTICIPANTS if p.task == "pick-place")
    return (f"Pick and place (the cup, {len(pp)} trials; no real figures to compare with, measured the same way): "
            f"{100 * v['moving_at_start']:.0f} % already moving at the first sample, "
            f"{100 * v['peak_in_first_tenth']:.0f} % with the peak speed in the first 10 %, "
            f"{100 * v['moving_at_end']:.0f} % still moving at the end, {100 * v['away_after_stop']:.0f} % adjusted more "
            f"than 2 cm after the place; recording length median {v['recording_length.median_empty']:.2f} s empty, "
            f"{v['recording_length.median_full']:.2f} s full; peak speed median {v['peak_speed.median_empty']:.2f} "
            f"vs {v['peak_speed.median_full']:.2f} m/s (AUC {v['peak_speed.auc']:.2f} pooled, "
            f"{v['peak_speed.auc_within']:.2f} within participant); log full/empty peak speed per participant: "
            f"{ratios}; peak-speed threshold leave-one-participant-out {v['lopo.peak_speed']:.2f}, recording length "
            f"{v['lopo.recording_length']:.2f}.\n\n")


def _parameters_text() -> str:
    """The per-trial draws with the cohort's constants (participants' values in the table below)."""
    e, f = CONDITIONS
    return (
        "Per trial (``p`` the participant, ``o`` the object; ``f`` = 0 empty, 1 full, 1/2 half)::\n\n"
        f"    log V = {LOG_SPEED:g} + speed[p] + offset[o] + f (slow[p] + effect[o]) + {SPEED_SD:g} z_v   [m/s]\n"
        f"    log T = log {math.exp(LOG_DURATION[e]):.2f} + f log({math.exp(LOG_DURATION[f]):.2f} / "
        f"{math.exp(LOG_DURATION[e]):.2f}) + tempo[p] + f brisk[p] + s_T z_T + {TEMPO_SPEED:g} {SPEED_SD:g} z_v   "
        f"(s_T {DURATION_SD[e]:g} empty, {DURATION_SD[f]:g} full)\n"
        f"    theta = {ELEVATION[e]:g} + f {ELEVATION[f] - ELEVATION[e]:g} + elevation[p] deg (+ trial noise)\n"
        f"    beta  = {BETA[e]:g} + f {BETA[f] - BETA[e]:g};  c = {TAIL[e]:g} + f {TAIL[f] - TAIL[e]:g};  "
        f"tail duration / T = {TAIL_RATIO[e]:g} + f ({TAIL_RATIO[f] - TAIL_RATIO[e]:g})\n"
        f"    log E = log {math.exp(LOG_POST['handover']):.2f} + length[p] + f linger[p] + s_E z_E   (s_E "
        f"{POST_SD[e]:g} empty, {POST_SD[f]:g} full; pick and place: log {math.exp(LOG_POST['pick-place']):.2f})\n\n"
        "``offset[o]``: " + ", ".join(f"`{k}` {v:+.2f}" for k, v in OBJECT_SPEED.items()) + ". The z-scores "
        "``z_v``, ``z_T`` are normal quantiles dealt within each participant x object x condition cell, and ``z_E`` "
        "within each participant x condition over the trials whose end class the run-on time sets: each cell shows "
        "the designed effects, the trials vary as much as drawn ones.")


def _frame_figures(frame: list[TrialTruth], out: Path) -> str:
    rows, tracked, gaps = [], [], []
    for t in frame:
        lines = (out / t.spec.relpath).read_text(encoding="ascii").splitlines()
        fr = np.array([int(ln.split(",", 1)[0]) for ln in lines])
        has = np.array([not ln.endswith(",,,") for ln in lines])
        rows.append(len(lines))
        tracked.append(int(has.sum()))
        gaps.append(np.diff(fr[has]))
    g = np.concatenate(gaps)
    share = np.array(tracked) / np.array(rows)
    return ("## The `frame,x,y,z` layout as the logger wrote it\n\n"
            f"p04's {len(frame)} files: {min(rows)} to {max(rows)} rows (real: 916 to 5030), of which "
            f"{min(tracked)} to {max(tracked)} carry a position (real: 80 to 437), median {100 * np.median(share):.1f} % "
            f"(real: 9 %); the frame numbers between tracked rows: median {np.median(g):.0f}, {g.min()} to {g.max()} "
            "(real: median 10, 1 to 71). The tracked rows are consecutive 120 Hz samples (the frame column counts "
            "logger ticks): read as such, the displacement from one tracked row to the next is a 120 Hz capture's; "
            "read as `frame / 120` the trial becomes a slow motion full of gaps.\n\n")


def _sizes(truths: list[TrialTruth], out: Path) -> str:
    by: dict[str, list[int]] = {}
    for t in truths:
        by.setdefault(t.spec.fmt, []).append((out / t.spec.relpath).stat().st_size)
    total = sum(sum(v) for v in by.values())
    parts = ", ".join(f"{k} {len(v)} files {sum(v) / 1e6:.2f} MB" for k, v in sorted(by.items()))
    return f"\nSizes: {len(truths)} data files, {total / 1e6:.2f} MB ({parts}).\n"
