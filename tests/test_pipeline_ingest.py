"""Tests of carefulness.pipeline.ingest on a tiny copy of the demo cohort."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from _cohort import PARTICIPANTS, REPO, run_stages, truth_rejects
from carefulness.errors import StageError, StrictModeError
from carefulness.io import mcap
from carefulness.io.layout import discover_trials
from carefulness.pipeline.ingest import ingest_participant
from carefulness.pipeline.manifest import ManifestRow, read_manifest


@pytest.fixture(scope="module")
def cfg() -> dict:
    return yaml.safe_load((REPO / "workflow" / "config.yaml").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def run(tmp_path_factory, cfg):
    """Ingest and kinematics of p03 and p07, then collect."""
    return run_stages(tmp_path_factory.mktemp("stages"), cfg)


def _key(r: ManifestRow) -> tuple[str, str, str, str]:
    return (r.participant, r.object, r.condition, r.trial)


def test_every_file_in_manifest_exactly_once(run) -> None:
    logs = run["logs"]
    for p in PARTICIPANTS:
        rows = run["ingest"][p]
        files = [f.relative_to(logs).as_posix() for f in discover_trials(logs, p)]
        assert sorted(r.source for r in rows) == sorted(files)  # none dropped, none twice
        assert {r.status for r in rows} <= {"accepted", "rejected"}
        assert all(r.stage == "ingest" for r in rows)
        assert read_manifest(run["res"] / "ingest" / f"{p}.tsv") == sorted(
            rows, key=lambda r: (r.participant, r.object, r.condition, r.trial, r.source, r.stage))


def test_intended_bad_files_rejected_with_reason(run) -> None:
    rejected = {r.source: r for p in PARTICIPANTS for r in run["ingest"][p] if r.status == "rejected"}
    want = truth_rejects(PARTICIPANTS, "ingest")
    assert want, "the demo cohort has bad files for p03"
    assert set(rejected) == want
    for src, r in rejected.items():
        assert src in r.reason  # the reason names the file
        assert r.output == ""
        assert not (run["res"] / "mcap" / r.participant / r.object / r.condition / f"{r.trial}.mcap").exists()


def test_accepted_files_have_mcap_with_identity(run, cfg) -> None:
    n = 0
    for p in PARTICIPANTS:
        for r in run["ingest"][p]:
            if r.status != "accepted":
                continue
            assert not Path(r.output).is_absolute()  # relative to the manifest's folder
            out = (run["res"] / "ingest" / r.output).resolve()
            assert out == (run["res"] / "mcap" / p / r.object / r.condition / f"{r.trial}.mcap").resolve()
            assert out.is_file() and r.reason == ""
            n += 1
    n_files = sum(len(discover_trials(run["logs"], p)) for p in PARTICIPANTS)
    assert n_files > 40 and n == n_files - len(truth_rejects(PARTICIPANTS, "ingest"))
    # spot-check the contents of one of each task
    tr = mcap.read_trial(run["res"] / "mcap" / "p07" / "blue-mug" / "full" / "3.mcap")
    assert (tr.id.participant, tr.id.object, tr.id.condition, tr.id.trial) == ("p07", "blue-mug", "full", "3")
    assert tr.task == "pick-place" and tr.body == cfg["tasks"]["pick-place"]["body"]
    assert tr.label == "careful" and tr.synthetic
    assert tr.source_path == "p07/blue-mug/full/3.csv"  # relative: outputs do not depend on where logs live
    tr = mcap.read_trial(run["res"] / "mcap" / "p03" / "red-cup" / "empty" / "1_right.mcap")
    assert tr.task == "handover" and tr.body == "wrist" and tr.label == "not_careful"


def test_no_temporaries_left(run) -> None:
    leftovers = [p for p in run["res"].rglob(".*") if p.is_file()]
    assert leftovers == []


def _one_p07_file(tmp_path: Path, synthetic: str) -> Path:
    logs = tmp_path / "logs"
    (logs / "p07" / "blue-mug" / "empty").mkdir(parents=True)
    shutil.copy(REPO / "logs" / "p07" / "blue-mug" / "empty" / "1.csv", logs / "p07" / "blue-mug" / "empty" / "1.csv")
    (logs / "participants.tsv").write_text(f"participant\ttask\tsynthetic\tnotes\np07\tpick-place\t{synthetic}\t\n")
    return logs


def test_task_from_participants_tsv(tmp_path: Path, cfg) -> None:
    logs = _one_p07_file(tmp_path, "no")
    rows = ingest_participant(logs, "p07", cfg, tmp_path / "mcap", tmp_path / "m.tsv")
    assert [r.status for r in rows] == ["accepted"]
    tr = mcap.read_trial(tmp_path / rows[0].output)
    assert tr.task == "pick-place" and tr.body == "cup" and tr.synthetic is False


def test_synthetic_from_participants_tsv(tmp_path: Path, cfg) -> None:
    logs = _one_p07_file(tmp_path, "yes")
    rows = ingest_participant(logs, "p07", cfg, tmp_path / "mcap", tmp_path / "m.tsv")
    assert mcap.read_trial(tmp_path / rows[0].output).synthetic is True


def test_strict_mode_raises_naming_the_file(tmp_path: Path, cfg) -> None:
    logs = tmp_path / "logs"
    (logs / "p03" / "plastic-cup" / "full").mkdir(parents=True)
    for name in ("3_right.csv", "4_right.csv"):  # 4_right is too short
        src = REPO / "logs" / "p03" / "plastic-cup" / "full" / name
        shutil.copy(src, logs / "p03" / "plastic-cup" / "full" / name)
    (logs / "participants.tsv").write_text("participant\ttask\tsynthetic\tnotes\np03\thandover\tyes\t\n")
    manifest = tmp_path / "m.tsv"
    with pytest.raises(StrictModeError, match=r"p03/plastic-cup/full/4_right\.csv"):
        ingest_participant(logs, "p03", {**cfg, "strict": True}, tmp_path / "mcap", manifest)
    assert not manifest.exists()  # no manifest claiming success
    # the same files without strict: one accepted, one rejected
    rows = ingest_participant(logs, "p03", cfg, tmp_path / "mcap", manifest)
    assert [(r.trial, r.status) for r in rows] == [("3_right", "accepted"), ("4_right", "rejected")]



def test_missing_or_empty_participant_folder_fails_naming_it(tmp_path: Path, cfg) -> None:
    logs = tmp_path / "logs"
    logs.mkdir()
    with pytest.raises(StageError, match=rf"^{logs / 'p01'}: no such participant folder"):
        ingest_participant(logs, "p01", cfg, tmp_path / "mcap", tmp_path / "m.tsv", task="handover", synthetic=False)
    (logs / "p01" / "red-cup" / "full").mkdir(parents=True)
    with pytest.raises(StageError, match=rf"^{logs / 'p01'}: no log files at p01/<object>/<condition>/<trial>"):
        ingest_participant(logs, "p01", cfg, tmp_path / "mcap", tmp_path / "m.tsv", task="handover", synthetic=False)
    assert not (tmp_path / "m.tsv").exists()
