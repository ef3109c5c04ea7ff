"""synth.writers: Motive CSV laid out like a real export, the legacy CSV layouts, C3D."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from carefulness import synth
from carefulness.synth import cohort, motion, writers

ROOT = Path(__file__).resolve().parents[1]
# A real Motive 1.21 export (licence beside it), copied into the project: tests never read ../shared/.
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


def _take(**kw: object) -> writers.MotiveTake:
    base = dict(version="1.23", unit="m", bodies=("wrist", "cup"), names={"wrist": "wrist", "cup": "cup"},
                rb_markers=(), labelled=(), unlabelled=0, id_salt="s", take_name="T", notes="N", start_time="S")
    return writers.MotiveTake(**{**base, **kw})


def test_motive_csv_units_ids_and_subrange() -> None:
    spec = next(s for s in synth.plan() if s.key == "p01/red-cup/full/1")
    sim = motion.simulate(cohort.motion_spec(spec), synth.SEED)
    lost = {b: np.zeros(sim.t.size, bool) for b in ("wrist", "cup")}

    def table(take: writers.MotiveTake) -> tuple[dict[str, str], list[list[str]], np.ndarray]:
        lines = writers.motive_csv(sim, take, lost, np.random.default_rng(0)).decode("utf-8").split("\r\n")
        h = lines[0].split(",")
        rows = [r.split(",") for r in lines[2:7]]
        return dict(zip(h[0::2], h[1::2])), rows, np.array([[float(v) for v in r.split(",")] for r in lines[7:-1]])

    head_m, rows_m, m = table(_take())
    head_mm, _, mm = table(_take(unit="mm"))
    assert head_m["Length Units"] == "Meters" and head_mm["Length Units"] == "Millimeters"
    pos = [i for i in range(len(rows_m[3])) if rows_m[3][i] == "Position"]  # rigid-body position columns
    assert np.allclose(mm[:, pos], 1000 * m[:, pos], atol=1e-3)  # both written %.6f
    assert np.allclose(m[:, pos[:3]], sim.bodies["wrist"][0], atol=1e-6)
    assert head_m["Total Frames in Take"] == str(int(sim.frame[-1]) + 1) == head_m["Total Exported Frames"]
    head_sub, _, _ = table(_take(subrange=True))
    assert int(head_sub["Total Frames in Take"]) - int(sim.frame[-1]) - 1 in range(20, 200)
    head_old, rows_old, _ = table(_take(version="1.21"))
    assert "Take Notes" not in head_old and "Take Notes" in head_m
    ident = rows_old[2][2]
    assert ident.startswith('"') and len(ident) == 34 and ident != table(_take(version="1.21", id_salt="t"))[1][2][2]


def test_legacy_layouts() -> None:
    spec = next(s for s in synth.plan() if s.key == "p03/red-cup/full/1")
    sim = motion.simulate(cohort.motion_spec(spec), synth.SEED)
    missing = np.zeros(sim.t.size, bool)
    missing[10:14] = True
    t_rows = writers.legacy_rows(sim, missing, np.random.default_rng(0), frame_column=False)
    f_rows = writers.legacy_rows(sim, missing, np.random.default_rng(0), frame_column=True)
    assert len(t_rows) == sim.t.size - 4 and len(f_rows) == sim.t.size  # untracked rows left out / left empty
    assert f_rows[10:14] == [f"{int(r.split(',')[0])},,," for r in f_rows[10:14]]
    assert writers.legacy_csv(["1,2", "3,4"]) == b"1,2\n3,4\n"
