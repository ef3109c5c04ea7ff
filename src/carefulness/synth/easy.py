"""The easy profile: the SYNTHETIC demo cohort of earlier versions, byte for byte from a seed.

Kept for tests that want clearly separable conditions: straight reaches from rest,
rarely cut, conditions told apart by duration. ``carefulness.synth.generate(out,
seed, profile="easy")`` writes it; the shipped ``logs/`` is the realistic cohort
(:mod:`carefulness.synth.cohort`).

Job: who the virtual participants are (:data:`PARTICIPANTS`, their styles and
export layouts), what the objects do (:data:`OBJECT_EFFECT`), the plan of files
(:func:`plan`: format, unit and hard cases of each), the hard cases
(:data:`HARD_CASES`) and the files a reader must reject (:data:`EXPECTED_REJECTS`);
:func:`generate` writes every file (motion from :mod:`carefulness.synth.motion`,
damage from :mod:`carefulness.synth.defects`, bytes from
:mod:`carefulness.synth.writers`) and the cohort's ``participants.tsv``,
``synthetic_truth.tsv`` (the ground truth, :class:`TrialTruth`) and ``README.md``.

Everything this package writes is synthetic and says so (Motive take names and
notes hold ``SYNTHETIC``, C3D files a ``SYNTHETIC`` subject, ``participants.tsv``
``synthetic=yes``, ``README.md``). Nothing here was measured on a person.

Cohort (after the paper's protocol)
-----------------------------------
* Handovers: ``p01``..``p06`` x cups ``red-cup``, ``plastic-cup``, ``champagne``
  x ``empty``/``full`` x 5 trials. Tracked: rigid body ``wrist``.
* Pick and place: ``p07``..``p10`` x ``blue-mug`` x ``empty``/``full`` x 10
  trials. Tracked: rigid body ``cup``, placed near ``[0.45, 0.0, 0.78]`` m.

Layout ``<out>/<participant>/<object>/<condition>/<trial>.<ext>``; legacy CSV
trials are ``<n>_right.csv``. Capture frame: metres, Z up, 120 Hz. The motion
model is :data:`carefulness.synth.motion.MODEL_TEXT`.

Determinism: every file has its own numpy ``SeedSequence`` spawned from
``(seed, sha256("participant/object/condition/trial"))``; numbers are written
with fixed formats (``%.6f``); no clock, no dict-order or ``hash()`` dependence.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from carefulness.io.atomic import write_bytes
from carefulness.synth import defects, writers
from carefulness.synth.motion import MODEL_TEXT, SEG_RANGE, MotionSpec, ReachTruth, Style, simulate, trial_rng

SEED = 20201026
HANDOVER_OBJECTS = ("red-cup", "plastic-cup", "champagne")
PICKPLACE_OBJECTS = ("blue-mug",)
CONDITIONS = ("empty", "full")


@dataclass(frozen=True)
class VirtualParticipant:
    """One virtual participant: task, objects, motion styles and the layout of their exports."""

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
class FileSpec(writers.FileLayout):
    """The plan of one file: whose trial, its format and unit, its hard cases."""

    participant: str
    object: str
    condition: str
    trial: int
    task: str
    fmt: str  # motive-1.23 | motive-1.21 | legacy-t | legacy-frame | c3d
    unit: str  # m | mm
    hard: tuple[str, ...]


@dataclass
class TrialTruth:
    """Ground truth of one generated file: its plan, its reach's noise-free figures, what was done to it."""

    spec: FileSpec
    reach: ReachTruth
    defects: list[str] = field(default_factory=list)  # hard cases, then the random defects applied (with where)
    n_rows: int = 0  # data rows in the file (a C3D: frames)
    reject: str = ""  # why a reader must reject the file (EXPECTED_REJECTS), or ""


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
    """(format, length unit) of participant ``pid``'s trial ``n`` with ``obj``."""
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


def motion_spec(spec: FileSpec) -> MotionSpec:
    """What the motion of the file depends on: the participant's style for the condition (and object),
    the object's effect, the hard cases."""
    p = PARTICIPANT[spec.participant]
    same = spec.object in p.same_style
    style = p.same if same else (p.full if spec.condition == "full" else p.empty)
    assert style is not None
    fac, badd = OBJECT_EFFECT[spec.object]
    return MotionSpec(
        key=spec.key, task=p.task, style=style, seg_range=SEG_RANGE["same" if same else spec.condition],
        duration_factor=fac, beta_offset=badd, distance_m=p.distance_m, yaw_deg=p.yaw_deg, hard=spec.hard,
    )


def _capture_start(spec: FileSpec) -> str:
    """Motive's Capture Start Time of the take: a fixed session schedule on 2020-10-26."""
    pi = int(spec.participant[1:])
    oi = (HANDOVER_OBJECTS + PICKPLACE_OBJECTS).index(spec.object)
    secs = 9 * 3600 + (pi - 1) * 2700 + oi * 900 + CONDITIONS.index(spec.condition) * 420 + spec.trial * 41
    h, m, s = secs // 3600, secs // 60 % 60, secs % 60
    return f"2020-10-26 {(h - 1) % 12 + 1:02d}.{m:02d}.{s:02d}.{(spec.trial * 137) % 1000:03d} {'AM' if h < 12 else 'PM'}"


def motive_take(spec: FileSpec, seed: int = SEED) -> writers.MotiveTake:
    """What the file's Motive export holds besides the motion: the participant's layout, the take's text."""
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
        version=spec.fmt.split("-")[1], unit=spec.unit, bodies=bodies, names=defects.export_names(bodies, spec.hard),
        rb_markers=p.rb_markers if with_markers else (), labelled=p.labelled if with_markers else (),
        unlabelled=p.unlabelled, id_salt=f"{seed}:{spec.key}", take_name=take, notes=notes,
        start_time=_capture_start(spec), subrange="mid-reach" in spec.hard,
    )


# ------------------------------------------------------------------ generate

def ground_truth(seed: int = SEED) -> list[TrialTruth]:
    """Ground truth of every file's motion, in plan order (simulates the motions; writes nothing,
    so ``defects``, ``n_rows`` and ``reject`` are left empty)."""
    return [TrialTruth(spec=s, reach=simulate(motion_spec(s), seed).reach) for s in plan()]


def write_file(spec: FileSpec, out: Path, seed: int = SEED) -> TrialTruth:
    """Simulate, damage and write one file under ``out``; return its ground truth."""
    sim = simulate(motion_spec(spec), seed)
    rng = trial_rng(seed, spec.key + "#file")
    missing, applied = defects.damage_tracked(sim, spec.body, rng, legacy=spec.fmt.startswith("legacy"), hard=spec.hard)
    n_rows = sim.t.size
    path = out / spec.relpath
    if spec.fmt.startswith("motive"):
        take = motive_take(spec, seed)
        lost = defects.brief_dropouts(take.bodies, spec.body, missing, rng)
        data = defects.truncate(writers.motive_csv(sim, take, lost, rng), spec.hard)
        n_rows = data.count(b"\n") - 7 + (0 if data.endswith(b"\n") else 1)
        write_bytes(path, data)
    elif spec.fmt.startswith("legacy"):
        rows = defects.cut_rows(writers.legacy_rows(sim, missing, rng, frame_column=spec.fmt == "legacy-frame"), spec.hard)
        n_rows = len(rows)
        write_bytes(path, writers.legacy_csv(rows))
    else:
        writers.write_c3d(path, sim, missing, subject=f"SYNTHETIC {spec.participant}",
                          description=f"SYNTHETIC {spec.key} seed {seed}")
    return TrialTruth(spec=spec, reach=sim.reach, defects=[*spec.hard, *applied], n_rows=n_rows,
                      reject=EXPECTED_REJECTS.get(spec.relpath, ""))


def generate(out_dir: str | Path, seed: int = SEED) -> list[Path]:
    """Write the whole cohort under ``out_dir`` (deterministic in ``seed``); return the paths written."""
    out = Path(out_dir)
    truths = [write_file(s, out, seed) for s in plan()]
    return writers.write_cohort_index(out, [out / t.spec.relpath for t in truths], PARTICIPANTS, seed,
                                      truth_tsv=_truth_tsv(truths), readme=_readme(truths, seed))


TRUTH_COLUMNS = ("path", "participant", "task", "object", "condition", "trial", "format", "length_unit", "body",
                 "distance_m", "duration_s", "alpha", "beta", "peak_speed_mps", "seg_duration_s", "peak_fraction",
                 "onset_t_s", "n_rows", "hard_cases", "reject")


def _truth_tsv(truths: list[TrialTruth]) -> str:
    lines = ["\t".join(TRUTH_COLUMNS)]
    for t in truths:
        s, r = t.spec, t.reach
        lines.append("\t".join([
            s.relpath, s.participant, s.task, s.object, s.condition, str(s.trial), s.fmt, s.unit, s.body,
            "%.4f" % r.distance_m, "%.4f" % r.duration_s, "%.3f" % r.alpha, "%.3f" % r.beta,
            "%.4f" % r.peak_speed, "%.4f" % r.seg_duration_s, "%.3f" % r.peak_fraction, "%.4f" % r.onset_t,
            str(t.n_rows), " ".join(t.defects), t.reject]))
    return "\n".join(lines) + "\n"


def _readme(truths: list[TrialTruth], seed: int) -> str:
    b = io.StringIO()
    w = b.write
    w("# The SYNTHETIC demo cohort, easy profile\n\n")
    w("This is the *easy* profile (`carefulness.synth.generate(out, seed, profile=\"easy\")`): straight reaches "
      "from rest, rarely cut, conditions told apart by duration; far easier than real captures. The shipped "
      "`logs/` is the realistic cohort.\n\n")
    w("Every file here is **synthetic**: written by `carefulness.synth.generate(\"logs\", seed=%d)` " % seed)
    w("(`uv run carefulness synth --out logs --seed %d`), byte for byte the same on every run. " % seed)
    w("No person was recorded. It mimics the lab's formats (OptiTrack Motive CSV 1.21 and 1.23, the legacy "
      "per-trial CSV, C3D) and the figures measured on real handover captures, to exercise the pipeline.\n\n")
    w("Layout: `<participant>/<object>/<condition>/<trial>.{csv,c3d}` (legacy: `<n>_right.csv`), "
      "condition `empty` (not careful) or `full` (careful); `participants.tsv` (participant, task, synthetic, notes); "
      "`synthetic_truth.tsv` is the generator's ground truth per file (motion parameters, hard cases, expected "
      "rejection) and is not read by the pipeline. Capture frame: Z up, metres (or millimetres where the file "
      "says so), 120 Hz.\n\n")
    w("## Motion model\n\n")
    w(MODEL_TEXT + "\n\n")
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
            sd = np.array([t.reach.seg_duration_s for t in sel])
            pk = np.array([t.reach.peak_speed for t in sel])
            fr = np.array([t.reach.peak_fraction for t in sel])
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
    w("\nEvery other file must read. Do not edit files here by hand: change `src/carefulness/synth/` and "
      "regenerate (the tests compare every file's SHA-256 with a fresh generation).\n")
    return b.getvalue()

