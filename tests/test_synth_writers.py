"""synth.writers: Motive CSV laid out like a real export, the legacy t,x,y,z layout as the real files are
(8.3 ms, no untracked rows), the frame,x,y,z layout as the lab's tick logger wrote it, C3D."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from carefulness import synth
from carefulness.synth import cohort, writers
from carefulness.synth.motion import trial_rng

ROOT = Path(__file__).resolve().parents[1]
# A real Motive 1.21 export (licence beside it), copied into the project, which a fresh clone has.
FIXTURE = ROOT / "tests" / "fixtures" / "motive" / "take_format_1.21_meters.csv"


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    out = tmp_path_factory.mktemp("cohort")
    return out, synth.generate(out, seed=synth.SEED)


def _motive_header(path: Path) -> list[list[str]]:
    lines = path.read_bytes().decode("utf-8").split("\r\n")
    return [ln.split(",") for ln in lines[:7]]


def test_motive_layout_like_the_real_export(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    real = _motive_header(FIXTURE)
    formats, starts = Counter(), Counter()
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
        frames = [int(r.split(",", 1)[0]) for r in rows]
        assert frames == list(range(frames[0], frames[0] + len(rows)))
        assert int(head["Total Frames in Take"]) >= frames[-1] + 1
        starts["sub-range" if frames[0] > 0 else "from 0"] += 1
    assert formats[("1.21", "Meters")] and formats[("1.21", "Millimeters")]
    assert formats[("1.23", "Meters")] and formats[("1.23", "Millimeters")]
    # takes cut like the real recordings: sub-range exports of a longer take, or started by hand mid-reach
    assert starts["sub-range"] > 40 and starts["from 0"] > 40


def test_non_ascii_headers(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    assert "Sessão" in (out / "p05/red-cup/full/1.csv").read_text(encoding="utf-8").splitlines()[0]
    assert "Sessão" in (out / "p08/blue-mug/full/1.csv").read_text(encoding="utf-8").splitlines()[0]
    assert "Müller" in (out / "p06/red-cup/full/1.csv").read_text(encoding="utf-8").splitlines()[0]


def test_legacy_t_layout_as_the_real_files(fresh: tuple[Path, list[Path]]) -> None:
    """t,x,y,z: sample period 8.3 ms, no untracked rows, the worst gap under one missing sample."""
    out, _ = fresh
    n = 0
    for spec in synth.plan():
        if spec.fmt != "legacy-t" or spec.relpath in synth.EXPECTED_REJECTS:
            continue
        rows = (out / spec.relpath).read_text(encoding="ascii").splitlines()
        assert all(len(r.split(",")) == 4 and ",," not in r and not r.endswith(",") for r in rows)
        t = np.array([float(r.split(",")[0]) for r in rows])
        dt = np.diff(t)
        assert np.all(dt > 0) and 0.0082 < np.median(dt) < 0.0085 and dt.max() < 2 / 120
        n += 1
    assert n >= 20


def _frame_file(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frame column, tracked mask, positions of the tracked rows) of a frame,x,y,z file."""
    lines = path.read_text(encoding="ascii").splitlines()
    frame = np.array([int(ln.split(",", 1)[0]) for ln in lines])
    tracked = np.array([not ln.endswith(",,,") for ln in lines])
    pos = np.array([[float(v) for v in ln.split(",")[1:]] for ln, k in zip(lines, tracked) if k])
    return frame, tracked, pos


def test_frame_layout_as_the_tick_logger_wrote_it(fresh: tuple[Path, list[Path]]) -> None:
    """frame,x,y,z: 916 to 5030 rows of which 80 to 437 (median 9 %) carry a position; frame numbers between
    tracked rows irregular (median 10, 1 to 71); the tracked rows are consecutive 120 Hz samples."""
    out, _ = fresh
    specs = [s for s in synth.plan() if s.fmt == "legacy-frame"]
    assert len(specs) >= 13 and {s.participant for s in specs} == {"p04"}
    rows, shares, gaps = [], [], []
    for spec in specs:
        frame, tracked, pos = _frame_file(out / spec.relpath)
        assert np.array_equal(np.diff(frame), np.ones(frame.size - 1))  # one row per logger tick
        rows.append(frame.size)
        shares.append(tracked.mean())
        gaps.append(np.diff(frame[tracked]))
        assert 80 <= tracked.sum() <= 437
        # the tracked rows are the generator's consecutive samples, in order
        rec = cohort.simulate_file(spec, synth.SEED)
        _, applied = cohort.defects.damage_realistic(rec, "wrist", trial_rng(synth.SEED, spec.key + "#file"),
                                                     dropouts=False)
        assert np.abs(pos - rec.bodies["wrist"][0]).max() < 1e-6
        clean_rows = np.ones(len(pos), bool)  # rows no defect touched (with the 6-row window)
        for a in applied:
            k, L = (int(x) for x in (a.split("@")[1].split("+") + ["1"])[:2])
            clean_rows[max(0, k - 7): k + L + 1] = False
        # read as consecutive 120 Hz samples, the speed (over 6 rows, 50 ms) is the motion's; as frame / 120 not
        ft = frame[tracked]
        v_true = np.linalg.norm(rec.clean[6:] - rec.clean[:-6], axis=1) * 20
        v_ticks = np.linalg.norm(pos[6:] - pos[:-6], axis=1) * 20
        v_frames = np.linalg.norm(pos[6:] - pos[:-6], axis=1) / ((ft[6:] - ft[:-6]) / 120)
        moving = (v_true > 0.1) & clean_rows[6:] & clean_rows[:-6]
        assert np.median(np.abs(v_ticks[moving] - v_true[moving]) / v_true[moving]) < 0.05
        assert np.median(v_frames[moving] / v_true[moving]) < 0.2
    g = np.concatenate(gaps)
    assert 800 <= min(rows) and max(rows) <= 5500
    assert 0.08 <= float(np.median(shares)) <= 0.10
    assert np.median(g) == 10 and g.min() == 1 and 50 <= g.max() <= 71
    assert np.mean(g > 25) > 0.005  # now and then a long pause of the logger: frame / 120 leaves gaps


def test_tick_gaps() -> None:
    g = writers.tick_gaps(20000, trial_rng(1, "ticks"))
    assert g.size == 19999 and g.min() >= 1 and g.max() <= 71 and np.median(g) == 10
    assert 10.5 < g.mean() < 12.5  # about one row in 11 tracked


def test_c3d(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    ezc3d = pytest.importorskip("ezc3d")
    files = sorted((out / "p05/plastic-cup").rglob("*.c3d"))
    assert len(files) == 9
    c = ezc3d.c3d(str(files[0]))
    assert list(c["parameters"]["POINT"]["LABELS"]["value"]) == ["wrist", "cup"]
    assert c["parameters"]["POINT"]["UNITS"]["value"] == ["mm"]
    assert float(c["parameters"]["POINT"]["RATE"]["value"][0]) == 120.0
    assert "SYNTHETIC" in c["parameters"]["SUBJECTS"]["NAMES"]["value"][0]
