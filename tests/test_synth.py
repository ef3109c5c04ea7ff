"""The synthetic demo cohort: reproducible byte for byte, complete, small, and with the intended figures.

Kinematic checks use the generator's ground truth (not the readers).
"""

from __future__ import annotations

import csv
import hashlib
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from carefulness import synth
from carefulness.synth import cohort, defects, motion

ROOT = Path(__file__).resolve().parents[1]
LOGS = ROOT / "logs"
# A real Motive 1.21 export (licence beside it), copied into the project: tests never read ../shared/.
FIXTURE = ROOT / "tests" / "fixtures" / "motive" / "take_format_1.21_meters.csv"


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tree(root: Path) -> dict[str, str]:
    return {p.relative_to(root).as_posix(): _sha(p) for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    out = tmp_path_factory.mktemp("cohort")
    return out, synth.generate(out, seed=synth.SEED)


@pytest.fixture(scope="module")
def truths() -> list[synth.TrialTruth]:
    return synth.ground_truth(synth.SEED)


def test_committed_logs_are_the_generators_output(fresh: tuple[Path, list[Path]]) -> None:
    out, paths = fresh
    assert LOGS.is_dir(), "logs/ is missing: run `carefulness synth --out logs`"
    got, want = _tree(out), _tree(LOGS)
    assert sorted(got) == sorted(want), "file sets differ: regenerate logs/ with `carefulness synth --out logs`"
    diff = [k for k in got if got[k] != want[k]]
    assert not diff, f"{len(diff)} files differ from a fresh generation, e.g. {diff[:5]}"
    assert sorted(p.relative_to(out).as_posix() for p in paths) == sorted(got)


def test_same_seed_same_bytes_other_seed_other_bytes(tmp_path: Path, fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    some = [s for s in synth.plan() if s.trial == 1 and s.condition == "full"][:6]
    for spec in some:
        synth.write_file(spec, tmp_path / "again", synth.SEED)
        synth.write_file(spec, tmp_path / "other", synth.SEED + 1)
        assert _sha(tmp_path / "again" / spec.relpath) == _sha(out / spec.relpath)
        assert _sha(tmp_path / "other" / spec.relpath) != _sha(out / spec.relpath)


def test_cohort_counts(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    cells = Counter()
    for p in out.rglob("*"):
        if p.is_file() and len(p.relative_to(out).parts) == 4:
            part, obj, cond, _ = p.relative_to(out).parts
            cells[(part, obj, cond)] += 1
    want = {}
    for i in range(1, 7):
        for obj in ("red-cup", "plastic-cup", "champagne"):
            for cond in ("empty", "full"):
                want[(f"p{i:02d}", obj, cond)] = 5
    for i in range(7, 11):
        for cond in ("empty", "full"):
            want[(f"p{i:02d}", "blue-mug", cond)] = 10
    assert dict(cells) == want
    # after the intended rejects, every handover cell keeps at least 4 trials
    rejected = Counter(tuple(k.split("/")[:3]) for k in synth.EXPECTED_REJECTS)
    assert all(n - rejected.get(c, 0) >= 4 for c, n in want.items())


def test_participants_tsv(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    with open(out / "participants.tsv", encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    assert list(rows[0]) == ["participant", "task", "synthetic", "notes"]
    assert [r["participant"] for r in rows] == [f"p{i:02d}" for i in range(1, 11)]
    assert {r["participant"]: r["task"] for r in rows} == {
        **{f"p{i:02d}": "handover" for i in range(1, 7)}, **{f"p{i:02d}": "pick-place" for i in range(7, 11)}}
    assert all(r["synthetic"] == "yes" and "SYNTHETIC virtual participant" in r["notes"] for r in rows)


def test_sizes(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    sizes = [p.stat().st_size for p in out.rglob("*") if p.is_file()]
    assert sum(sizes) < 14e6
    assert max(sizes) < 400e3


def _motive_header(path: Path) -> list[list[str]]:
    lines = path.read_bytes().decode("utf-8").split("\r\n")
    return [ln.split(",") for ln in lines[:7]]


def test_motive_layout_like_the_real_export(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    real = _motive_header(FIXTURE)
    formats = Counter()
    for spec in synth.plan():
        if not spec.fmt.startswith("motive") or spec.relpath in synth.EXPECTED_REJECTS:
            continue
        path = out / spec.relpath
        data = path.read_bytes()
        assert b"\r\n" in data and data.endswith(b"\r\n")
        h = _motive_header(path)
        head = dict(zip(h[0][0::2], h[0][1::2]))
        version = head["Format Version"]
        formats[(version, head["Length Units"])] += 1
        assert "SYNTHETIC" in head["Take Name"]
        assert head["Capture Frame Rate"] == "120.000000" and head["Rotation Type"] == "Quaternion"
        assert h[1] == [""]
        n = len(h[2])
        assert all(len(r) == n for r in h[2:7])
        if version == "1.23":
            assert "SYNTHETIC" in head["Take Notes"]
            assert h[2][:2] == ["", "Type"] and h[3][:2] == ["", "Name"] and h[4][:2] == ["", "ID"]
            assert h[6][:2] == ["Frame", "Time (Seconds)"]
        else:
            assert all(r[:2] == ["", ""] for r in h[2:5]) and h[6][:2] == ["Frame", "Time"]
            assert [k for k in head] == real[0][0::2]
        assert h[5][:2] == ["", ""]
        cols = [i for i in range(n) if h[2][i] == "Rigid Body" and h[3][i] == spec.body]
        assert [h[5][i] for i in cols] == ["Rotation"] * 4 + ["Position"] * 3 + [h[5][cols[-1]]]
        assert [h[6][i] for i in cols] == ["X", "Y", "Z", "W", "X", "Y", "Z", ""]
        rows = data.decode("utf-8").split("\r\n")[7:-1]
        assert len(rows) == int(head["Total Exported Frames"])
        assert all(r.count(",") == n - 1 for r in rows)
    assert formats[("1.21", "Meters")] and formats[("1.21", "Millimeters")]
    assert formats[("1.23", "Meters")] and formats[("1.23", "Millimeters")]


def test_non_ascii_headers(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    assert "Sessão" in (out / "p05/red-cup/full/1.csv").read_text(encoding="utf-8").splitlines()[0]
    assert "Müller" in (out / "p06/red-cup/full/1.csv").read_text(encoding="utf-8").splitlines()[0]


def test_legacy_and_c3d(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    t_rows = (out / "p03/red-cup/full/1_right.csv").read_text().splitlines()
    t = np.array([float(r.split(",")[0]) for r in t_rows])
    assert all(len(r.split(",")) == 4 for r in t_rows) and np.all(np.diff(t) > 0)
    assert 1 / 130 < np.median(np.diff(t)) < 1 / 110
    f_rows = [r for p in (out / "p03/plastic-cup").rglob("*_right.csv") for r in p.read_text().splitlines()]
    assert any(r.endswith(",,,") for r in f_rows) and all(r.split(",")[0].isdigit() for r in f_rows)
    ezc3d = pytest.importorskip("ezc3d")
    c = ezc3d.c3d(str(out / "p05/plastic-cup/full/1.c3d"))
    assert list(c["parameters"]["POINT"]["LABELS"]["value"]) == ["wrist", "cup"]
    assert c["parameters"]["POINT"]["UNITS"]["value"] == ["mm"]
    assert float(c["parameters"]["POINT"]["RATE"]["value"][0]) == 120.0
    assert "SYNTHETIC" in c["parameters"]["SUBJECTS"]["NAMES"]["value"][0]
    assert len(list((out / "p05/plastic-cup").rglob("*.c3d"))) == 10


def test_intended_rejects_are_there(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    assert 3 <= len(synth.EXPECTED_REJECTS) <= 5
    for rel in synth.EXPECTED_REJECTS:
        assert (out / rel).is_file(), rel
    trunc = (out / "p01/plastic-cup/full/5.csv").read_bytes()
    assert not trunc.endswith(b"\n")
    head = dict(zip(*(lambda f: (f[0::2], f[1::2]))(trunc.split(b"\r\n")[0].decode().split(","))))
    assert len(trunc.split(b"\r\n")) - 7 < int(head["Total Exported Frames"])
    renamed = _motive_header(out / "p04/red-cup/empty/3.csv")
    assert "wrist" not in renamed[3] and "Rigid Body 1" in renamed[3]
    assert len((out / "p03/champagne/empty/2_right.csv").read_text().splitlines()) == 1
    assert len((out / "p03/plastic-cup/full/4_right.csv").read_text().splitlines()) < 24
    gap = (out / "p05/champagne/full/2.csv").read_text(encoding="utf-8").split("\n")
    h = gap[3].split(",")
    col = [i for i in range(len(h)) if h[i] == "wrist"][4]
    empty = np.array([r.split(",")[col] == "" for r in gap[7:-1]])
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], empty.astype(int), [0]]))))[::2]
    assert runs.max() / motion.RATE_HZ > 3 * defects.MAX_GAP_S
    # every other file has only short gaps in the tracked body
    for spec in synth.plan():
        if spec.fmt != "motive-1.23" or spec.relpath in synth.EXPECTED_REJECTS:
            continue
        lines = (out / spec.relpath).read_bytes().decode("utf-8").split("\r\n")
        h = lines[3].split(",")
        col = [i for i in range(len(h)) if h[i] == spec.body][4]
        empty = np.array([r.split(",")[col] == "" for r in lines[7:-1]], dtype=int)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], empty, [0]])))
        assert (edges[1::2] - edges[0::2]).max(initial=0) / motion.RATE_HZ <= defects.MAX_GAP_S, spec.relpath


def test_ground_truth_figures(truths: list[synth.TrialTruth]) -> None:
    lo_v, hi_v = motion.PEAK_SPEED_RANGE
    for t in truths:
        assert lo_v <= t.reach.peak_speed <= hi_v, t.spec.key
        lo, hi = motion.SEG_RANGE[t.spec.condition]
        assert lo <= t.reach.seg_duration_s <= hi, t.spec.key
        if t.spec.task == "handover":
            assert 0.10 <= t.reach.distance_m <= 0.35
        else:
            end = np.array(t.reach.end)
            assert np.linalg.norm(end - np.array(motion.PLACE_TARGET)) <= 0.02
    by = lambda **kw: [t for t in truths if all(getattr(t.spec, k) == v for k, v in kw.items())]  # noqa: E731
    for p in synth.PARTICIPANTS:
        for obj in p.objects:
            e = np.mean([t.reach.seg_duration_s for t in by(participant=p.id, object=obj, condition="empty")])
            f = np.mean([t.reach.seg_duration_s for t in by(participant=p.id, object=obj, condition="full")])
            fe = np.mean([t.reach.peak_fraction for t in by(participant=p.id, object=obj, condition="empty")])
            ff = np.mean([t.reach.peak_fraction for t in by(participant=p.id, object=obj, condition="full")])
            if obj in p.same_style:  # no difference at all: both from one distribution
                assert abs(f - e) < 0.35 * (e + f) / 2
            elif p.id in ("p06", "p10"):
                assert 1.0 < f / e < 1.8  # barely slows down / conditions overlap
            else:
                assert f / e > 1.25 and ff < fe  # careful: slower, speed peak earlier (longer deceleration)
    # conditions overlap for some people and objects
    e_all = [t.reach.seg_duration_s for t in truths if t.spec.condition == "empty"]
    f_all = [t.reach.seg_duration_s for t in truths if t.spec.condition == "full"]
    assert max(e_all) > min(f_all) + 0.3


def test_simulated_motion_matches_its_truth() -> None:
    spec = next(s for s in synth.plan() if s.key == "p01/red-cup/full/1")
    sim = motion.simulate(cohort.motion_spec(spec), synth.SEED)
    v = np.linalg.norm(np.diff(sim.clean, axis=0), axis=1) * motion.RATE_HZ
    assert abs(v.max() - sim.reach.peak_speed) < 0.03
    assert np.allclose(sim.clean[-1], sim.reach.end, atol=1e-4)
    q = sim.bodies["wrist"][1]
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0) and np.all(np.abs(np.diff(q, axis=0)) < 0.02)
    pos = sim.bodies["wrist"][0]
    idle = sim.t < sim.reach.onset_t - 0.05
    assert np.ptp(pos[idle], axis=0).max() < 0.01
    # careful keeps the wrist more level than not careful (same participant, object)
    tilt = {}
    for cond in ("empty", "full"):
        s = next(x for x in synth.plan() if x.key == f"p01/red-cup/{cond}/2")
        qq = motion.simulate(cohort.motion_spec(s), synth.SEED).bodies["wrist"][1]
        tilt[cond] = np.degrees(2 * np.arcsin(np.clip(np.linalg.norm(qq[:, :2], axis=1), 0, 1))).max()
    assert tilt["full"] < tilt["empty"]
