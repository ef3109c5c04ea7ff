"""synth.easy: the easy profile (the cohort of earlier versions) is reproducible, complete and small, and its
ground truth has the intended figures (kinematic checks use the generator's truth, not the readers)."""

from __future__ import annotations

import hashlib
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from _synth import check_participants_tsv
from carefulness import synth
from carefulness.synth import easy, motion


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tree(root: Path) -> dict[str, str]:
    return {p.relative_to(root).as_posix(): _sha(p) for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    out = tmp_path_factory.mktemp("easy")
    return out, synth.generate(out, seed=synth.SEED, profile="easy")


@pytest.fixture(scope="module")
def truths() -> list[easy.TrialTruth]:
    return easy.ground_truth(synth.SEED)


def test_the_profile_writes_the_easy_cohort(fresh: tuple[Path, list[Path]]) -> None:
    out, paths = fresh
    assert sorted(p.relative_to(out).as_posix() for p in paths) == sorted(_tree(out))
    assert (out / "README.md").read_text(encoding="utf-8").startswith("# The SYNTHETIC demo cohort, easy profile")
    with pytest.raises(ValueError, match="unknown cohort profile 'hard'"):
        synth.generate(out / "x", profile="hard")


def test_same_seed_same_bytes_other_seed_other_bytes(tmp_path: Path, fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    some = [s for s in easy.plan() if s.trial == 1 and s.condition == "full"][:6]
    for spec in some:
        easy.write_file(spec, tmp_path / "again", synth.SEED)
        easy.write_file(spec, tmp_path / "other", synth.SEED + 1)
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
    rejected = Counter(tuple(k.split("/")[:3]) for k in easy.EXPECTED_REJECTS)
    assert all(n - rejected.get(c, 0) >= 4 for c, n in want.items())


def test_participants_tsv(fresh: tuple[Path, list[Path]]) -> None:
    check_participants_tsv(fresh[0])


def test_sizes(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    sizes = [p.stat().st_size for p in out.rglob("*") if p.is_file()]
    assert sum(sizes) < 14e6
    assert max(sizes) < 400e3


def test_intended_rejects_are_there(fresh: tuple[Path, list[Path]]) -> None:
    out, _ = fresh
    assert 3 <= len(easy.EXPECTED_REJECTS) <= 5
    for rel in easy.EXPECTED_REJECTS:
        assert (out / rel).is_file(), rel


def test_ground_truth_figures(truths: list[easy.TrialTruth]) -> None:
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
    for p in easy.PARTICIPANTS:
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
