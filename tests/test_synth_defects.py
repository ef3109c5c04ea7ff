"""synth.defects: the files a person or a reader must reject are damaged as intended, the others only as
real captures are (bridgeable)."""

from __future__ import annotations

import csv
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from carefulness import synth
from carefulness.io import identity_from_path, read_trial
from carefulness.synth import calibration, cohort, defects, easy, motion


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    out = tmp_path_factory.mktemp("cohort")
    return out, synth.generate(out, seed=synth.SEED)


def _runs(empty: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True in a boolean array."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], empty.astype(int), [0]])))
    return edges[1::2] - edges[0::2]


def _spec(rel: str) -> cohort.FileSpec:
    return next(s for s in synth.plan() if s.relpath == rel)


def _truth(out: Path) -> list[dict[str, str]]:
    with open(out / "synthetic_truth.tsv", encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f, delimiter="\t"))


def _positions(out: Path, rel: str, body: str = "wrist") -> np.ndarray:
    path = out / rel
    return read_trial(path, body=body, identity=identity_from_path(path, out)).position


def _frozen_runs(pos: np.ndarray) -> list[tuple[int, int]]:
    """(first repeated sample, length) of every run of samples equal to the one before."""
    same = np.concatenate([[False], np.all(pos[1:] == pos[:-1], axis=1)])
    edges = np.flatnonzero(np.diff(np.concatenate([[0], same.astype(int), [0]])))
    return [(int(a), int(b - a)) for a, b in zip(edges[0::2], edges[1::2])]


def test_truncated_file_is_cut_mid_line(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    trunc = (out / "p01/plastic-cup/full/5.csv").read_bytes()
    assert not trunc.endswith(b"\n")
    head = dict(zip(*(lambda f: (f[0::2], f[1::2]))(trunc.split(b"\r\n")[0].decode().split(","))))
    assert len(trunc.split(b"\r\n")) - 7 < int(head["Total Exported Frames"])


def test_renamed_body(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    renamed = (out / "p06/red-cup/empty/3.csv").read_bytes().decode("utf-8").split("\r\n")[3].split(",")
    assert "wrist" not in renamed and "Rigid Body 1" in renamed


def test_legacy_files_with_one_and_sixteen_rows(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    assert len((out / "p03/champagne/empty/2_right.csv").read_text().splitlines()) == 1
    assert len((out / "p03/plastic-cup/full/4_right.csv").read_text().splitlines()) == 16


def test_damaged_files_freeze_then_jump_back(fresh: tuple[Path, list[Path]]) -> None:
    """A damaged file: 55 to 106 frozen samples, then a 14 to 17 cm single-frame jump back; the truth
    table says how many and how far."""
    out, _ = fresh
    reasons = {r["path"]: r["reject"] for r in _truth(out)}
    damaged = [k for k, v in synth.EXPECTED_REJECTS.items() if v == "damaged"]
    assert len(damaged) == 2 and {_spec(k).fmt for k in damaged} == {"motive-1.21", "legacy-t"}
    for rel in damaged:
        pos = _positions(out, rel)
        k, L = max(_frozen_runs(pos), key=lambda r: r[1])
        jump = float(np.linalg.norm(pos[k + L] - pos[k + L - 1]))
        assert defects.DAMAGE_FROZEN[0] <= L <= defects.DAMAGE_FROZEN[1]
        assert defects.DAMAGE_JUMP_M[0] <= jump <= defects.DAMAGE_JUMP_M[1] + 0.003  # + noise
        assert f"{L} frozen samples, then a {100 * jump:.1f} cm single-frame jump back" in reasons[rel]


def test_near_static_files_travel_under_a_centimetre(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    static = [k for k, v in synth.EXPECTED_REJECTS.items() if v == "near-static"]
    assert len(static) == 2
    for rel in static:
        pos = _positions(out, rel)
        assert len(pos) >= 60 and calibration.travel(pos) < 0.01
    # no file a person keeps is that still
    for r in _truth(out):
        if r["path"] not in synth.EXPECTED_REJECTS and r["condition"] != "half":
            assert float(r["travel_m"]) > 0.03, r["path"]


def test_usable_files_have_only_bridgeable_defects(fresh: tuple[Path, list[Path]]) -> None:
    """Frozen runs of at most 20 samples (0.17 s < max_gap_s), no untracked rows in the legacy layouts,
    short dropouts in Motive files."""
    out, _ = fresh
    kinds = Counter()
    for spec in synth.plan():
        if spec.relpath in synth.EXPECTED_REJECTS or spec.fmt == "legacy-frame":
            continue
        pos = _positions(out, spec.relpath, spec.body)
        runs = [L for _, L in _frozen_runs(pos[np.isfinite(pos).all(axis=1)])]
        assert max(runs, default=0) <= defects.FROZEN_USABLE[1], spec.relpath
        missing = ~np.isfinite(pos).all(axis=1)
        if spec.fmt == "legacy-t":
            assert not missing.any()
        assert _runs(missing).max(initial=0) / motion.RATE_HZ <= defects.MAX_GAP_S, spec.relpath
    for r in _truth(out):
        for d in r["defects"].split():
            kinds[d.split("@")[0]] += 1
    assert kinds["dropout"] > 20 and kinds["frozen"] > 10 and kinds["glitch"] > 5 and kinds["damaged"] == 2


def test_damage_realistic_names_what_it_does() -> None:
    spec = _spec("p02/champagne/empty/4.csv")
    rec = cohort.simulate_file(spec)
    pos0 = rec.bodies["wrist"][0].copy()
    missing, applied = defects.damage_realistic(rec, "wrist", motion.trial_rng(1, "x"), dropouts=True, damaged=True)
    assert not missing.any() and len(applied) == 1 and applied[0].startswith("damaged@")
    k, L = (int(x) for x in applied[0].split("@")[1].split(":")[0].split("+"))
    pos = rec.bodies["wrist"][0]
    assert np.all(pos[k: k + L] == pos0[k - 1]) and np.array_equal(pos[k + L:], pos0[k + L:])
    # a motion that never moves 14 cm has no window for the damage
    still = cohort.simulate_file(_spec("p06/champagne/full/5.csv"))
    with pytest.raises(RuntimeError, match="no window"):
        defects.damage_realistic(still, "wrist", motion.trial_rng(1, "x"), dropouts=False, damaged=True)
    # usable: the mask is exactly the named dropouts
    for i in range(30):
        rec = cohort.simulate_file(spec)
        missing, applied = defects.damage_realistic(rec, "wrist", motion.trial_rng(i, "y"), dropouts=True)
        want = np.zeros_like(missing)
        for a in applied:
            if a.startswith("dropout@"):
                k, L = map(int, a.split("@")[1].split("+"))
                want[k: k + L] = True
        assert np.array_equal(missing, want)
        missing, applied = defects.damage_realistic(rec, "wrist", motion.trial_rng(i, "y"), dropouts=False)
        assert not missing.any() and not any(a.startswith("dropout") for a in applied)


def _sim(key: str) -> motion.Simulation:
    spec = next(s for s in easy.plan() if s.key == key)
    return motion.simulate(easy.motion_spec(spec), synth.SEED)


def test_damage_tracked_masks_what_it_names_on_copies() -> None:  # the easy profile's defects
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
