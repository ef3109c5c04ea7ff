"""synth.cohort: the shipped logs/ is the generator's output byte for byte; the cohort is complete, small,
marked synthetic; the files other tests rely on keep their roles; every file a reader must read reads, and
holds the positions the generator simulated."""

from __future__ import annotations

import csv
import hashlib
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from _synth import check_participants_tsv
from carefulness import synth
from carefulness.errors import LogFormatError
from carefulness.io import identity_from_path, read_trial
from carefulness.synth import cohort
from carefulness.synth.motion import trial_rng

ROOT = Path(__file__).resolve().parents[1]
LOGS = ROOT / "logs"


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tree(root: Path) -> dict[str, str]:
    return {p.relative_to(root).as_posix(): _sha(p) for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    out = tmp_path_factory.mktemp("cohort")
    return out, synth.generate(out, seed=synth.SEED)


@pytest.fixture(scope="module")
def truth_rows() -> list[dict[str, str]]:
    with open(LOGS / "synthetic_truth.tsv", encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f, delimiter="\t"))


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
    firsts = [s for s in synth.plan() if s.trial == 1 and s.condition == "full"]
    some = list({s.fmt: s for s in reversed(firsts)}.values()) + [s for s in firsts if s.participant == "p07"]
    assert {s.fmt for s in some} == {"motive-1.23", "motive-1.21", "legacy-t", "legacy-frame", "c3d"}
    other = {s.key: s for s in synth.plan(synth.SEED + 1)}
    for spec in some:
        synth.write_file(spec, tmp_path / "again", synth.SEED)
        synth.write_file(other[spec.key], tmp_path / "other", synth.SEED + 1)
        assert _sha(tmp_path / "again" / spec.relpath) == _sha(out / spec.relpath), spec.relpath
        assert _sha(tmp_path / "other" / spec.relpath) != _sha(out / spec.relpath), spec.relpath


def test_cohort_counts(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    cells = Counter()
    for p in out.rglob("*"):
        if p.is_file() and len(p.relative_to(out).parts) == 4:
            part, obj, cond, _ = p.relative_to(out).parts
            cells[(part, obj, cond)] += 1
    hand = {k: n for k, n in cells.items() if k[0] <= "p06" and k[2] != "half"}
    assert {k[0] for k in hand} == {f"p{i:02d}" for i in range(1, 7)}
    assert {k[1] for k in hand} == {"red-cup", "plastic-cup", "champagne"} and len(hand) == 36
    assert all(3 <= n <= 6 for n in hand.values())  # 3 to 6 trials per participant x cup x condition
    rejected = Counter(tuple(k.split("/")[:3]) for k in synth.EXPECTED_REJECTS)
    assert all(n - rejected.get(c, 0) >= 3 for c, n in hand.items())  # and still 3 after the rejects
    assert {k: n for k, n in cells.items() if k[2] == "half"} == {("p02", "red-cup", "half"): 3}
    assert {k: n for k, n in cells.items() if k[0] >= "p07"} == {
        (f"p{i:02d}", "blue-mug", c): 10 for i in range(7, 11) for c in ("empty", "full")}


def test_participants_tsv(fresh: tuple[Path, list[Path]]) -> None:
    check_participants_tsv(fresh[0])


def test_sizes(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    sizes = [p.stat().st_size for p in out.rglob("*") if p.is_file()]
    assert sum(sizes) < 15e6
    assert max(sizes) < 400e3


def test_everything_says_synthetic(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    readme = (out / "README.md").read_text(encoding="utf-8")
    assert readme.splitlines()[0] == "# logs/: the SYNTHETIC demo cohort" and "No person was recorded" in readme
    for spec in synth.plan():
        data = (out / spec.relpath).read_bytes()
        if spec.fmt.startswith("motive"):
            assert b"SYNTHETIC" in data.split(b"\r\n", 1)[0], spec.relpath  # take name (and notes)
        elif spec.fmt == "c3d":
            ezc3d = pytest.importorskip("ezc3d")
            c = ezc3d.c3d(str(out / spec.relpath))
            assert c["parameters"]["SUBJECTS"]["NAMES"]["value"][0].startswith("SYNTHETIC")
    # the legacy layouts have no header to say so: participants.tsv, README and the truth table do
    assert "legacy CSV" in (out / "participants.tsv").read_text(encoding="utf-8")


def test_roles_other_tests_rely_on(fresh: tuple[Path, list[Path]], truth_rows: list[dict[str, str]]) -> None:
    out, _ = fresh
    by = {r["path"]: r for r in truth_rows}
    good = by["p01/red-cup/full/1.csv"]
    assert good["format"] == "motive-1.23" and not good["reject"] and not good["defects"]
    trial = read_trial(out / good["path"], body="wrist", identity=identity_from_path(out / good["path"], out))
    assert trial.source_format == "motive-csv" and trial.body == "wrist" and np.isfinite(trial.position).all()
    assert by["p01/plastic-cup/full/5.csv"]["reject"].startswith("truncated")
    assert {r["format"] for r in truth_rows if r["participant"] == "p03"} == {"legacy-t"}
    assert {r["format"] for r in truth_rows if r["participant"] == "p04"} == {"legacy-frame"}
    assert {r["task"] for r in truth_rows if r["participant"] == "p07"} == {"pick-place"}
    assert not by["p03/plastic-cup/full/3_right.csv"]["reject"]
    assert by["p03/plastic-cup/full/4_right.csv"]["reject"].startswith("16 rows")


def test_truth_table_lists_every_reject_with_why(truth_rows: list[dict[str, str]]) -> None:
    rejects = {r["path"]: r["reject"] for r in truth_rows if r["reject"]}
    assert set(rejects) == set(synth.EXPECTED_REJECTS)
    kinds = Counter(synth.EXPECTED_REJECTS.values())
    assert kinds == {"one-row": 1, "16-rows": 1, "near-static": 2, "damaged": 2, "truncated": 1, "body-renamed": 1}
    for path, why in rejects.items():
        assert len(why) > 10, path
    assert all("frozen samples, then a" in rejects[p] for p, k in synth.EXPECTED_REJECTS.items() if k == "damaged")


def test_readers_read_every_file_but_the_rejects(fresh: tuple[Path, list[Path]]) -> None:
    """Every Motive, C3D and t,x,y,z file that is not a format-level reject reads (the frame,x,y,z files
    need the tick-clock reading of the legacy reader: checked in test_synth_writers); the format-level
    rejects do not."""
    out, _ = fresh
    format_rejects = {k for k, v in synth.EXPECTED_REJECTS.items() if v in ("one-row", "16-rows", "truncated",
                                                                           "body-renamed")}
    n = 0
    for spec in synth.plan():
        if spec.fmt == "legacy-frame":
            continue
        path = out / spec.relpath
        if spec.relpath in format_rejects:
            with pytest.raises(LogFormatError, match=str(path)):
                read_trial(path, body=spec.body, identity=identity_from_path(path, out))
            continue
        read_trial(path, body=spec.body, identity=identity_from_path(path, out))
        n += 1
    assert n == len(synth.plan()) - 22 - len(format_rejects)


@pytest.mark.parametrize("key", ["p01/red-cup/full/1", "p02/champagne/full/2", "p03/red-cup/full/2",
                                 "p05/red-cup/empty/1", "p05/plastic-cup/full/1", "p06/plastic-cup/empty/2",
                                 "p08/blue-mug/full/4", "p10/blue-mug/empty/1", "p10/blue-mug/empty/2"])
def test_files_hold_the_simulated_positions(fresh: tuple[Path, list[Path]], key: str) -> None:
    """What a reader gets from a file is the generator's noisy position of the tracked point, in metres,
    sample for sample (the damage applied, written to 1 um or 1e-3 mm)."""
    out, _ = fresh
    spec = next(s for s in synth.plan() if s.key == key)
    rec = cohort.simulate_file(spec, synth.SEED)
    cohort.defects.damage_realistic(rec, spec.body, trial_rng(synth.SEED, spec.key + "#file"),
                                    dropouts=spec.fmt.startswith(("motive", "c3d")))
    path = out / spec.relpath
    trial = read_trial(path, body=spec.body, identity=identity_from_path(path, out))
    got = trial.position
    want = rec.bodies[spec.body][0]
    assert got.shape == want.shape
    ok = np.isfinite(got).all(axis=1)
    assert ok.mean() > 0.8
    assert np.abs(got[ok] - want[ok]).max() < 2e-6


@pytest.mark.parametrize("seed", [synth.SEED, 1, 2])
def test_the_plan_deals_the_real_proportions(seed: int) -> None:
    """Cut classes in the proportions of the 77 real recordings, per condition (to within one trial) and
    roughly per participant; the z-scores of each cell have mean 0 and s.d. 1."""
    specs = synth.plan(seed)
    for cond in ("empty", "full"):
        usable = [s for s in specs if s.task == "handover" and s.condition == cond
                  and s.reject not in ("near-static", "damaged")]
        n = len(usable)
        ends = Counter(s.cut.end for s in usable)
        starts = Counter(s.cut.start for s in usable)
        for name, share in cohort.END_SHARE.items():
            assert abs(ends[name] - n * share / 77) <= 1, (cond, name)
        for name, share in cohort.START_SHARE.items():
            assert abs(starts[name] - n * share / 77) <= 1, (cond, name)
        for p in cohort.PARTICIPANTS[:6]:
            mine = [s for s in usable if s.participant == p.id]
            rest = sum(s.cut.end == "rest" for s in mine)
            assert abs(rest - len(mine) * 45 / 77) <= 2.5, (p.id, cond)
    cells: dict[tuple[str, str, str], list[tuple[float, float, float]]] = {}
    for s in specs:
        if s.strata is not None:
            cells.setdefault((s.participant, s.object, s.condition), []).append(s.strata)
    for z in cells.values():
        zv = np.array([x[0] for x in z])
        assert abs(zv.mean()) < 1e-9 and (len(zv) < 2 or abs(zv.std() - 1) < 1e-9)
    assert all(s.strata is None for s in specs if s.condition == "half" or s.reject in ("near-static", "damaged"))
