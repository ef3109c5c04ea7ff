"""The bytes of each capture format: OptiTrack Motive CSV (1.21 and 1.23), the legacy CSV, C3D.

Job: lay a simulated trial (:class:`~carefulness.synth.motion.Simulation`, already
damaged by :mod:`carefulness.synth.defects`) out as a file, the way each exporter
does. What a file holds besides the motion (names, units, header text) comes
resolved from the cohort: :class:`MotiveTake` for Motive, arguments for the others.

Units: the simulation is in metres and seconds; Motive files in metres or
millimetres (``Length Units``), the legacy CSV in metres, C3D in millimetres;
all at :data:`~carefulness.synth.motion.RATE_HZ`. Numbers are written with
``%.6f``; an untracked field is empty (C3D: a point at 0 with residual -1).
Motive files have CRLF line ends and UTF-8 text; legacy files LF and ASCII.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from carefulness.io.atomic import atomic_path, write_bytes
from carefulness.synth.motion import RATE_HZ, Sampled, qrot

#: Marker positions in each rigid body's frame [m].
_MARKERS_LOCAL = {"wrist": np.array([[0.03, 0.0, 0.01], [-0.02, 0.025, 0.0], [-0.01, -0.03, 0.015]]),
                  "cup": np.array([[0.04, 0.0, 0.04], [-0.02, 0.035, 0.06], [-0.02, -0.035, 0.02]]),
                  "table": np.array([[0.4, 0.3, 0.0], [-0.4, 0.3, 0.0], [0.0, -0.3, 0.0]])}


class FileLayout:
    """Where a planned file goes in the ``logs/`` layout, and the body it tracks.

    The base of each profile's ``FileSpec``, which has the ``participant``,
    ``object``, ``condition``, ``trial``, ``task`` and ``fmt`` fields.
    """

    # the fields a FileSpec has (annotations only: this base is no dataclass, so they are not its fields)
    participant: str
    object: str
    condition: str
    trial: int
    task: str
    fmt: str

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


@dataclass(frozen=True)
class MotiveTake:
    """What one Motive CSV export holds besides the motion."""

    version: str  # Format Version: "1.21" (old header) | "1.23"
    unit: str  # m | mm (Length Units Meters | Millimeters)
    bodies: tuple[str, ...]  # rigid bodies exported, in column order
    names: Mapping[str, str]  # each body's name in the export
    rb_markers: tuple[str, ...]  # bodies whose rigid-body markers are exported
    labelled: tuple[str, ...]  # bodies whose labelled markers (type Marker) are exported
    unlabelled: int  # unlabelled markers, each seen for a few frames
    id_salt: str  # 1.21 rigid-body IDs: the first 32 hex digits of sha256(f"{id_salt}:{body}")
    take_name: str
    notes: str  # Take Notes (written by 1.23 only)
    start_time: str  # Capture Start Time
    subrange: bool = False  # a sub-range export: the take has 20 to 199 frames after the last exported one


def _fmt_cols(cols: list[np.ndarray]) -> list[list[str]]:
    f = "%.6f".__mod__
    return [[f(v) if v == v else "" for v in c.tolist()] for c in cols]


def _rows(first: list[list[str]], cols: list[list[str]]) -> list[str]:
    return [",".join(r) for r in zip(*first, *cols)]


def motive_csv(sim: Sampled, take: MotiveTake, lost: Mapping[str, np.ndarray], rng: np.random.Generator) -> bytes:
    """The bytes of a Motive CSV export of ``take.bodies`` (their untracked masks in ``lost``).

    ``rng`` draws the marker noise, the unlabelled markers and (sub-range) the take's length.
    """
    new = take.version == "1.23"
    scale = 1000.0 if take.unit == "mm" else 1.0
    n = sim.t.size
    bodies = take.bodies
    names = take.names
    types: list[str] = []
    bnames: list[str] = []
    ids: list[str] = []
    kinds: list[str] = []
    axes: list[str] = []
    cols: list[np.ndarray] = []

    def add(typ: str, name: str, ident: str, kind_axes: list[tuple[str, str]], data: list[np.ndarray]) -> None:
        for (k, a), c in zip(kind_axes, data):
            types.append(typ), bnames.append(name), ids.append(ident), kinds.append(k), axes.append(a), cols.append(c)

    for bi, b in enumerate(bodies):
        pos, q = sim.bodies[b]
        nm = names[b]
        lb = lost[b][:, None]
        qq = np.where(lb, np.nan, q)
        pp = np.where(lb, np.nan, pos * scale)
        err = np.where(lost[b], np.nan, np.abs(rng.normal(0.00022, 0.00006, n)) * scale)
        ident = f'"{hashlib.sha256(f"{take.id_salt}:{b}".encode()).hexdigest()[:32].upper()}"' if not new else str(bi + 1)
        add("Rigid Body", nm, ident,
            [("Rotation", "X"), ("Rotation", "Y"), ("Rotation", "Z"), ("Rotation", "W"),
             ("Position", "X"), ("Position", "Y"), ("Position", "Z"),
             ("Error Per Marker" if not new else "Mean Marker Error", "")],
            [qq[:, 0], qq[:, 1], qq[:, 2], qq[:, 3], pp[:, 0], pp[:, 1], pp[:, 2], err])
    for b in take.rb_markers:
        pos, q = sim.bodies[b]
        for j, loc in enumerate(_MARKERS_LOCAL[b]):
            mp = (pos + qrot(q, loc) + rng.normal(0, 0.0002, pos.shape)) * scale
            mp[lost[b]] = np.nan
            qual = np.where(lost[b], np.nan, np.minimum(1.0, rng.normal(0.9985, 0.001, n)))
            nm = f"{names[b]}_{j + 1}" if not new else f"{names[b]}:Marker{j + 1}"
            ident = f"{bodies.index(b) + 1}:{j + 1}" if new else f'"{bodies.index(b) + 1:X}{j + 1:04d}"'
            add("Rigid Body Marker", nm, ident,
                [("Position", "X"), ("Position", "Y"), ("Position", "Z"), ("Marker Quality", "")],
                [mp[:, 0], mp[:, 1], mp[:, 2], qual])
    for b in take.labelled:
        pos, q = sim.bodies[b]
        for j, loc in enumerate(_MARKERS_LOCAL[b]):
            mp = (pos + qrot(q, loc) + rng.normal(0, 0.0002, pos.shape)) * scale
            mp[lost[b]] = np.nan
            add("Marker", f"{names[b]}:Marker{j + 1}", f"{bodies.index(b) + 1}:{j + 1}" if new else f"{j + 1:X}",
                [("Position", "X"), ("Position", "Y"), ("Position", "Z")], [mp[:, 0], mp[:, 1], mp[:, 2]])
    for j in range(take.unlabelled):
        mp = np.full((n, 3), np.nan)
        k = int(rng.integers(0, n - 10))
        L = int(rng.integers(3, min(40, n - k)))
        mp[k: k + L] = (np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.0, 2.0)]) + rng.normal(0, 0.0003, (L, 3))) * scale
        mid = 1000 + 7 * j + int(rng.integers(0, 7))
        add("Marker", f"Unlabeled {mid}" if new else f"Unlabeled:{mid}", str(mid) if new else f"8392B20CF49E3570{mid:X}",
            [("Position", "X"), ("Position", "Y"), ("Position", "Z")], [mp[:, 0], mp[:, 1], mp[:, 2]])

    total = int(sim.frame[-1]) + 1 + (int(rng.integers(20, 200)) if take.subrange else 0)
    unit = "Millimeters" if take.unit == "mm" else "Meters"
    head = ["Format Version", take.version, "Take Name", take.take_name]
    if new:
        head += ["Take Notes", take.notes]
    head += ["Capture Frame Rate", "120.000000", "Export Frame Rate", "120.000000",
             "Capture Start Time", take.start_time, "Total Frames in Take", str(total),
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
    return text.encode("utf-8")


def legacy_rows(sim: Sampled, missing: np.ndarray, rng: np.random.Generator, *, frame_column: bool) -> list[str]:
    """The rows of a legacy per-trial CSV of the wrist (no header).

    ``frame_column``: ``frame,x,y,z`` (frames from a random offset; untracked fields empty);
    otherwise ``t,x,y,z`` (time from 0 or a random offset, with 0.2 ms jitter; untracked rows left out).
    """
    pos = sim.bodies["wrist"][0].copy()
    frame = sim.frame - sim.frame[0] + (int(rng.integers(0, 5000)) if frame_column else 0)
    if not frame_column:
        t0 = float(rng.uniform(0.0, 30.0)) if rng.random() < 0.5 else 0.0
        t = t0 + (sim.frame - sim.frame[0]) / RATE_HZ + rng.normal(0, 0.0002, sim.t.size)
        t = np.maximum.accumulate(t)
        keep = ~missing
        cols = _fmt_cols([t[keep], pos[keep, 0], pos[keep, 1], pos[keep, 2]])
        return [",".join(r) for r in zip(*cols)]
    pos[missing] = np.nan
    cols = _fmt_cols([pos[:, 0], pos[:, 1], pos[:, 2]])
    return [",".join(r) for r in zip([str(int(f)) for f in frame], *cols)]


#: The ``frame`` column of the real ``frame,x,y,z`` files counts logger ticks: between two tracked
#: rows (consecutive 120 Hz samples) lie ``gap - 1`` empty rows, the gap irregular (median 10, 1 to 71).
TICK_GAP_MEDIAN = 10.0
TICK_GAP_RANGE = (1, 71)


def tick_gaps(n: int, rng: np.random.Generator) -> np.ndarray:
    """Logger ticks between ``n`` consecutive tracked samples (``n - 1`` gaps): mostly
    ``round(10 * exp(N(0, 0.33)))``, 3 % short (1 to 3 ticks), 2 % long (25 to 71 ticks)."""
    g = np.rint(TICK_GAP_MEDIAN * np.exp(rng.normal(0.0, 0.33, n - 1))).astype(np.int64)
    u = rng.random(n - 1)
    g = np.where(u < 0.03, rng.integers(1, 4, n - 1), g)
    g = np.where(u > 0.98, rng.integers(25, TICK_GAP_RANGE[1] + 1, n - 1), g)
    return np.clip(g, *TICK_GAP_RANGE)


def legacy_tick_rows(sim: Sampled, rng: np.random.Generator) -> list[str]:
    """The rows of a ``frame,x,y,z`` file as the lab's logger wrote them (no header).

    Every sample of ``sim`` (consecutive 120 Hz samples) is one tracked row; the logger
    wrote a row on every tick of its own clock, so between two tracked rows lie
    :func:`tick_gaps` ``- 1`` rows with empty x, y, z; 0 to 30 empty rows before the first
    and after the last. The first column counts the ticks from a random offset. Positions [m].
    """
    pos = sim.bodies["wrist"][0]
    n = sim.t.size
    lead, trail = int(rng.integers(0, 31)), int(rng.integers(0, 31))
    gaps = tick_gaps(n, rng)
    at = lead + np.concatenate([[0], np.cumsum(gaps)])
    total = int(at[-1]) + 1 + trail
    first = int(rng.integers(0, 60000))
    fields = [",,,"] * total
    cols = _fmt_cols([pos[:, 0], pos[:, 1], pos[:, 2]])
    for i, (x, y, z) in enumerate(zip(*cols)):
        fields[int(at[i])] = f",{x},{y},{z}"
    return [f"{first + j}{f}" for j, f in enumerate(fields)]


def legacy_csv(rows: list[str]) -> bytes:
    """The bytes of a legacy CSV: ``rows``, LF line ends, ASCII."""
    return ("\n".join(rows) + "\n").encode("ascii")


def write_c3d(path: Path, sim: Sampled, missing: np.ndarray, *, subject: str, description: str) -> None:
    """Write a C3D file (atomically) of the points ``wrist`` and ``cup`` [mm]; the wrist is
    untracked where ``missing`` (point 0, residual -1). ``subject``: SUBJECTS:NAMES;
    ``description``: TRIAL:DESCRIPTION."""
    import ezc3d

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
    c.add_parameter("SUBJECTS", "NAMES", [subject])
    c.add_parameter("TRIAL", "DESCRIPTION", [description])
    with atomic_path(path) as tmp:
        c.write(str(tmp))


def participants_tsv(participants: Iterable, seed: int) -> str:
    """``participants.tsv`` of a synthetic cohort: one row per virtual participant (``id``, ``task``,
    ``traits``, ``formats``), every row saying it is synthetic."""
    lines = ["participant\ttask\tsynthetic\tnotes"]
    for p in participants:
        lines.append(f"{p.id}\t{p.task}\tyes\tSYNTHETIC virtual participant (carefulness.synth, seed {seed}); "
                     f"{p.traits}; formats: {p.formats}")
    return "\n".join(lines) + "\n"


def write_cohort_index(out: Path, trial_files: list[Path], participants: Iterable, seed: int, *, truth_tsv: str,
                       readme: str) -> list[Path]:
    """Beside a cohort's trial files, its ``participants.tsv``, ``synthetic_truth.tsv`` and ``README.md``
    (each written atomically); returns the trial files and these three."""
    index = {"participants.tsv": participants_tsv(participants, seed), "synthetic_truth.tsv": truth_tsv,
             "README.md": readme}
    for name, text in index.items():
        write_bytes(out / name, text.encode("utf-8"))
    return [*trial_files, *(out / name for name in index)]
