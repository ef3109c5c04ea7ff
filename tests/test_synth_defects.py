"""synth.defects: the files a reader must reject are damaged as intended, the others only a little."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from carefulness import synth
from carefulness.synth import cohort, defects, motion


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    out = tmp_path_factory.mktemp("cohort")
    return out, synth.generate(out, seed=synth.SEED)


def _runs(empty: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True in a boolean array."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], empty.astype(int), [0]])))
    return edges[1::2] - edges[0::2]


def _column(lines: list[str], body: str) -> np.ndarray:
    """Motive rows whose Position X of rigid body ``body`` is empty."""
    h = lines[3].split(",")
    col = [i for i in range(len(h)) if h[i] == body][4]
    return np.array([r.split(",")[col] == "" for r in lines[7:-1]])


def test_truncated_file_is_cut_mid_line(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    trunc = (out / "p01/plastic-cup/full/5.csv").read_bytes()
    assert not trunc.endswith(b"\n")
    head = dict(zip(*(lambda f: (f[0::2], f[1::2]))(trunc.split(b"\r\n")[0].decode().split(","))))
    assert len(trunc.split(b"\r\n")) - 7 < int(head["Total Exported Frames"])


def test_renamed_body(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    renamed = (out / "p04/red-cup/empty/3.csv").read_bytes().decode("utf-8").split("\r\n")[3].split(",")
    assert "wrist" not in renamed and "Rigid Body 1" in renamed


def test_legacy_files_with_too_few_rows(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    assert len((out / "p03/champagne/empty/2_right.csv").read_text().splitlines()) == 1
    assert len((out / "p03/plastic-cup/full/4_right.csv").read_text().splitlines()) < 24


def test_long_gap_and_only_short_gaps_elsewhere(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    gap = (out / "p05/champagne/full/2.csv").read_text(encoding="utf-8").split("\n")
    assert _runs(_column(gap, "wrist")).max() / motion.RATE_HZ > 3 * defects.MAX_GAP_S
    # every other file has only short gaps in the tracked body
    for spec in synth.plan():
        if spec.fmt != "motive-1.23" or spec.relpath in synth.EXPECTED_REJECTS:
            continue
        lines = (out / spec.relpath).read_bytes().decode("utf-8").split("\r\n")
        assert _runs(_column(lines, spec.body)).max(initial=0) / motion.RATE_HZ <= defects.MAX_GAP_S, spec.relpath


def _sim(key: str) -> motion.Simulation:
    spec = next(s for s in synth.plan() if s.key == key)
    return motion.simulate(cohort.motion_spec(spec), synth.SEED)


def test_damage_tracked_masks_what_it_names_on_copies() -> None:
    sim = _sim("p05/champagne/full/2")
    pos, q = sim.bodies["wrist"]
    pos0, q0 = pos.copy(), q.copy()
    cup = sim.bodies["cup"]
    rng = motion.trial_rng(synth.SEED, "test6")  # a stream that draws every kind of defect
    missing, applied = defects.damage_tracked(sim, "wrist", rng, legacy=True, hard=("reject-long-gap",))
    assert [a.split("@")[0] for a in applied] == ["dropout", "glitch", "frozen", "gap"]
    assert applied[-1].endswith(f"+{defects.LONG_GAP_FRAMES}")
    assert missing.shape == sim.t.shape
    masked = np.zeros_like(missing)
    for a in applied:
        kind, where = a.split("@")
        if kind in ("dropout", "gap"):
            k, L = map(int, where.split("+"))
            masked[k: k + L] = True
    assert np.array_equal(missing, masked)  # the mask is exactly the named dropouts and gap
    # the input arrays are left as they were; only the tracked body is replaced
    assert np.array_equal(pos, pos0) and np.array_equal(q, q0) and sim.bodies["cup"] is cup
    new_pos, new_q = sim.bodies["wrist"]
    k = int(applied[1].split("@")[1])
    assert 0.1 <= np.linalg.norm(new_pos[k] - pos0[k]) <= 0.4  # the glitch jumps
    k, L = map(int, applied[2].split("@")[1].split("+"))
    assert np.all(new_pos[k: k + L] == new_pos[k - 1]) and np.all(new_q[k: k + L] == new_q[k - 1])  # frozen


def test_brief_dropouts() -> None:
    n = 200
    missing = np.zeros(n, bool)
    missing[50:60] = True
    ref = missing.copy()
    for i in range(20):
        lost = defects.brief_dropouts(("cup", "wrist", "table"), "cup", missing, motion.trial_rng(i, "x"))
        assert lost["cup"] is missing and not lost["table"].any()
        assert lost["wrist"].sum() == 0 or 2 <= _runs(lost["wrist"]).max() <= 11
        assert np.array_equal(missing, ref)  # the tracked mask is not changed


def test_names_rows_and_truncation() -> None:
    assert defects.export_names(("wrist", "cup")) == {"wrist": "wrist", "cup": "cup"}
    assert defects.export_names(("wrist", "cup"), ("reject-body-renamed",)) == {"wrist": "Rigid Body 1", "cup": "cup"}
    rows = [str(i) for i in range(40)]
    assert defects.cut_rows(rows) == rows
    assert defects.cut_rows(rows, ("reject-single-row",)) == ["20"]
    assert defects.cut_rows(rows, ("reject-too-short",)) == rows[:15]
    data = b"a,b\r\n1,2\r\n3,4\r\n5,6\r\n"
    assert defects.truncate(data) == data
    cut = defects.truncate(data, ("reject-truncated",))
    assert data.startswith(cut) and len(cut) <= len(data) * 2 // 5 and cut[-1:] not in (b"\n", b"\r", b",")
