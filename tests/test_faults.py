"""Issue 14, "nothing wrong looks right": every numbered case, with the exact message a user sees.

The workflow cases run the real workflow (``_workflow``: the small cohort p01, p03, p07 and its two
uninterrupted reference runs, shared with test_workflow): killed in the middle by SIGKILL and by
SIGTERM and rerun, compared file for file with a reference; on a full disk (a small tmpfs, where
the machine allows mounting one); with a participant whose every file is rejected; and with
mistakes in the config and in participants.tsv, which stop it at start. The command-line cases run
``carefulness.cli.main`` in this process and check the whole of stderr.

Case 2 of the issue (condition folder names) belongs to the conditions table and is tested there.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import polars as pl
import pytest

from _tmpfs import fill, small_tmpfs
from _workflow import (  # noqa: F401 - workflow_runs is a fixture
    REPO,
    SPLIT,
    differing,
    env,
    make_cohort,
    result_files,
    snakemake,
    snakemake_cmd,
    targets,
    workflow_runs,
)
from carefulness.cli import main

pytestmark = pytest.mark.xdist_group("workflow")

CONFIG = REPO / "workflow" / "config.yaml"
ENOSPC = "no space left on device (free some space, or point results: at a larger disk)"


def one_error(capsys: pytest.CaptureFixture[str], *args: object) -> str:
    """Run the CLI; it must fail with exactly one line on stderr, ``error: ...``; return that line."""
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert code != 0, out
    assert "Traceback" not in err + out
    assert len(err.splitlines()) == 1, err
    return err.splitlines()[0]


def start_errors(res: subprocess.CompletedProcess) -> list[str]:
    """The ``error:`` lines of a workflow that stopped at start (and nothing else went wrong)."""
    assert res.returncode != 0
    assert "Traceback" not in res.stdout + res.stderr
    assert "rule " not in res.stdout  # no job was even planned
    return [ln for ln in res.stderr.splitlines() if ln.startswith("error: ")]


# --------------------------------------------------------------------------- 1. implausible data


def _offset_copy(src: Path, dst: Path, *, column: int, first: int, offset: float) -> float:
    """Copy a CSV log adding ``offset`` to one column from line ``first`` on; return the first changed value."""
    out, changed = [], None
    for i, line in enumerate(src.read_text(encoding="utf-8").split("\n"), start=1):
        fields = line.split(",")
        if i >= first and len(fields) > column and fields[column]:
            value = float(fields[column]) + offset
            changed = value if changed is None else changed
            fields[column] = f"{value:.6f}"
        out.append(",".join(fields))
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.write_text("\n".join(out), encoding="utf-8")
    assert changed is not None
    return changed


def test_1_files_offset_by_1e9_m_are_rejected_and_never_reach_the_trials(capsys, tmp_path: Path) -> None:
    """A Motive export and a legacy CSV with coordinates offset by 1e9 m: rejected in the manifest with the
    file, the line, the value and the limit; the participant's other files go on."""
    logs = tmp_path / "logs"
    shutil.copytree(REPO / "logs" / "p03" / "red-cup", logs / "p98" / "red-cup")
    motive = logs / "p98" / "red-cup" / "full" / "motive.csv"
    x_motive = _offset_copy(REPO / "logs" / "p01" / "red-cup" / "full" / "1.csv", motive, column=6, first=8,
                            offset=1e9)
    legacy = logs / "p98" / "red-cup" / "empty" / "1_right.csv"
    x_legacy = _offset_copy(REPO / "logs" / "p03" / "red-cup" / "empty" / "1_right.csv", legacy, column=1,
                            first=1, offset=1e9)
    (logs / "participants.tsv").write_text("participant\ttask\tsynthetic\tnotes\np98\thandover\tyes\t\n")
    manifest = tmp_path / "ingest.tsv"
    assert main(["stage", "ingest", "p98", "--logs", str(logs), "--task", "handover", "--out-dir",
                 str(tmp_path / "mcap"), "--manifest", str(manifest), "--config", str(CONFIG)]) == 0
    _out, err = capsys.readouterr()
    volume = ("is outside the capture volume (|x|, |y|, |z| <= ingest.max_abs_position_m = 20 m); "
              "is the file offset, or in a length unit it does not state?")
    assert sorted(ln for ln in err.splitlines() if ln.startswith("rejected: ")) == sorted([
        f"rejected: {motive}:8: position x = {x_motive:.3f} m {volume}",
        f"rejected: {legacy}:1: position x = {x_legacy:.3f} m {volume}",
    ])
    rows = {r["source"]: r for r in pl.read_csv(manifest, separator="\t").iter_rows(named=True)}
    assert rows["p98/red-cup/full/motive.csv"]["status"] == "rejected"
    assert rows["p98/red-cup/empty/1_right.csv"]["status"] == "rejected"
    assert sum(r["status"] == "accepted" for r in rows.values()) == len(rows) - 2 >= 8
    assert not (tmp_path / "mcap" / "red-cup" / "full" / "motive.mcap").exists()


# --------------------------------------------------------------------------- 3. no empty success


def test_3_robot_on_a_missing_replay_folder_fails(capsys, tmp_path: Path, workflow_runs) -> None:
    a = workflow_runs["a"]
    missing = tmp_path / "replay" / "p01"
    line = one_error(capsys, "stage", "robot", missing, "--predictions", a / "predictions" / "p01.parquet",
                     "--rrd-dir", tmp_path / "rrd", "--outcomes", tmp_path / "o.parquet", "--config", CONFIG)
    assert line == f"error: {missing}: no such replay folder (the replay stage writes results/replay/<participant>)"
    assert not (tmp_path / "o.parquet").exists()


def test_3_robot_outcomes_have_the_rows_of_their_predictions(capsys, tmp_path: Path, workflow_runs) -> None:
    """A replay folder that lacks trials of the predictions is refused before any simulation."""
    a = workflow_runs["a"]
    replay = tmp_path / "replay" / "p01"
    shutil.copytree(a / "replay" / "p01", replay)
    gone = sorted(replay.glob("red-cup/full/*.parquet"))
    for f in gone:
        f.unlink()
    predictions = a / "predictions" / "p01.parquet"
    n = pl.read_parquet(predictions).select("object", "condition", "trial").unique().height
    line = one_error(capsys, "stage", "robot", replay, "--predictions", predictions, "--rrd-dir", tmp_path / "rrd",
                     "--outcomes", tmp_path / "o.parquet", "--config", CONFIG)
    assert line == (f"error: {replay}: holds replay tables of {n - len(gone)} trials, {predictions} predicts {n} "
                    f"(missing: {len(gone)}, not predicted: 0); rerun the replay stage")
    assert not (tmp_path / "o.parquet").exists() and not (tmp_path / "rrd").exists()


def test_3_replay_and_robot_on_empty_inputs_fail(capsys, tmp_path: Path, workflow_runs) -> None:
    a = workflow_runs["a"]
    steps = tmp_path / "steps.parquet"
    pl.read_parquet(a / "kinematics" / "p01.parquet").head(0).write_parquet(steps)
    line = one_error(capsys, "stage", "replay", steps, "--stream", a / "kinematics" / "p01.stream.parquet",
                     "--fold", a / "folds" / "paper", "--out-dir", tmp_path / "replay", "--predictions",
                     tmp_path / "p.parquet", "--anticipation", tmp_path / "a.parquet", "--config", CONFIG)
    assert line == (f"error: {steps}: no trials in the table: nothing to replay (an empty input is accepted only "
                    "with the participant's manifests, --manifest, showing that every one of its files was rejected)")
    predictions = tmp_path / "predictions.parquet"
    pl.read_parquet(a / "predictions" / "p01.parquet").head(0).write_parquet(predictions)
    (tmp_path / "empty_replay").mkdir()
    line = one_error(capsys, "stage", "robot", tmp_path / "empty_replay", "--predictions", predictions,
                     "--rrd-dir", tmp_path / "rrd", "--outcomes", tmp_path / "o.parquet", "--config", CONFIG)
    assert line == (f"error: {predictions}: no trials in the table: nothing to handle by the robot (empty "
                    "predictions are accepted only when the replay stage found every file of the participant "
                    f"rejected, and wrote {tmp_path / 'empty_replay' / 'NO_TRIALS.txt'})")
    assert not (tmp_path / "p.parquet").exists() and not (tmp_path / "o.parquet").exists()


def test_3_replay_refuses_steps_that_are_not_the_accepted_trials(capsys, tmp_path: Path, workflow_runs) -> None:
    a = workflow_runs["a"]
    steps = a / "kinematics" / "p03.parquet"
    manifests = [a / "ingest" / "p03.tsv", a / "kinematics" / "p03.tsv"]
    kept = pl.read_parquet(steps).filter(pl.col("object") != "champagne")
    partial = tmp_path / "p03.parquet"
    kept.write_parquet(partial)
    dropped = sorted(pl.read_parquet(steps).filter(pl.col("object") == "champagne")
                     .select("participant", "object", "condition", "trial").unique().iter_rows())
    shown = ", ".join("/".join(k) for k in dropped[:3]) + f" and {len(dropped) - 3} more"
    line = one_error(capsys, "stage", "replay", partial, "--stream", a / "kinematics" / "p03.stream.parquet",
                     "--fold", a / "folds" / "paper", "--out-dir", tmp_path / "replay", "--predictions",
                     tmp_path / "p.parquet", "--anticipation", tmp_path / "a.parquet",
                     "--manifest", manifests[0], "--manifest", manifests[1], "--config", CONFIG)
    assert line == (f"error: {partial}: lacks {len(dropped)} accepted trial(s) ({shown}), by "
                    f"{manifests[0]}, {manifests[1]}; rerun the stage that wrote it")


def test_3_a_training_set_without_a_trial_fails(capsys, tmp_path: Path, workflow_runs) -> None:
    """The paper's fold without a trial of a label stops (nothing could be trained); a leave-one-participant-out
    fold in the same state is written as it is, and the fit stage marks it untrained (test below)."""
    a = workflow_runs["a"]
    args = ("--participant", "p07", "--steps", a / "kinematics" / "p07.parquet", "--stream",
            a / "kinematics" / "p07.stream.parquet", "--object", "blue-mug")
    line = one_error(capsys, "stage", "fold-data", "paper", *args, "-o", tmp_path / "t.parquet",
                     "--stream-out", tmp_path / "s.parquet")
    assert line == ("error: fold paper: no training trial with label 'not_careful', 'careful' among participants p07 "
                    "and objects blue-mug (their files rejected? results/ingest/rejected.tsv lists each with its "
                    "reason)")
    assert not (tmp_path / "t.parquet").exists()


def test_3_the_trials_a_stage_must_find_are_those_no_stage_rejected(tmp_path: Path) -> None:
    from carefulness.errors import StageError
    from carefulness.pipeline.manifest import ManifestRow, check_trials, usable_trials, write_manifest

    ingest, kin = tmp_path / "ingest.tsv", tmp_path / "kinematics.tsv"
    write_manifest(ingest, [ManifestRow("p", "o", "full", "1", "p/o/full/1.csv", "ingest", "accepted"),
                            ManifestRow("p", "o", "full", "2", "p/o/full/2.csv", "ingest", "rejected", "truncated"),
                            ManifestRow("p", "o", "empty", "1", "p/o/empty/1.csv", "ingest", "accepted")])
    write_manifest(kin, [ManifestRow("p", "o", "full", "1", "p/o/full/1.csv", "kinematics", "accepted"),
                         ManifestRow("p", "o", "empty", "1", "p/o/empty/1.csv", "kinematics", "rejected", "still")])
    assert usable_trials([ingest, kin]) == (3, {("p", "o", "full", "1")})
    check_trials({("p", "o", "full", "1")}, "t.parquet", [ingest, kin], "replay")
    with pytest.raises(StageError) as info:
        check_trials({("p", "o", "full", "1"), ("p", "o", "empty", "1")}, "t.parquet", [ingest, kin], "replay")
    assert str(info.value) == (f"t.parquet: holds 1 trial(s) no manifest accepted (p/o/empty/1), by {ingest}, {kin}; "
                               "rerun the stage that wrote it")
    # every file rejected: an empty input is right, and only then
    write_manifest(kin, [ManifestRow("p", "o", "full", "1", "p/o/full/1.csv", "kinematics", "rejected", "still"),
                         ManifestRow("p", "o", "empty", "1", "p/o/empty/1.csv", "kinematics", "rejected", "still")])
    check_trials(set(), "t.parquet", [ingest, kin], "replay")
    write_manifest(ingest, [])
    write_manifest(kin, [])
    with pytest.raises(StageError, match=rf"^{ingest}: the manifest lists no file: nothing to replay$"):
        check_trials(set(), "t.parquet", [ingest, kin], "replay")


@pytest.fixture(scope="module")
def all_rejected(workflow_runs):
    """The workflow on p01 and a participant p98 whose every file is rejected (truncated, one row, empty)."""
    base = workflow_runs["base"] / "all_rejected"
    logs = make_cohort(base / "logs", ("p01",))
    bad = logs / "p98" / "red-cup"
    (bad / "full").mkdir(parents=True)
    (bad / "empty").mkdir(parents=True)
    shutil.copy(REPO / "logs" / "p01" / "plastic-cup" / "full" / "5.csv", bad / "full" / "1.csv")  # truncated
    shutil.copy(REPO / "logs" / "p03" / "champagne" / "empty" / "2_right.csv", bad / "empty" / "1.csv")  # one row
    (bad / "empty" / "2.csv").write_bytes(b"")
    with (logs / "participants.tsv").open("a", encoding="utf-8") as fh:
        fh.write("p98\thandover\tyes\tevery file broken\n")
    results = base / "results"
    want = [str(results / "report" / "predictions.csv"), str(results / "robot" / "p98.parquet"),
            str(results / "ingest" / "rejected.tsv")]
    res = snakemake(logs, results, target=want)
    return {"res": res, "results": results, "logs": logs}


def test_3_a_participant_whose_every_file_is_rejected_is_reported_and_the_rest_runs(all_rejected) -> None:
    res, results = all_rejected["res"], all_rejected["results"]
    assert res.returncode == 0, res.stderr[-4000:]
    rejected = pl.read_csv(results / "ingest" / "rejected.tsv", separator="\t")
    assert sorted(rejected.filter(pl.col("participant") == "p98")["source"]) == [
        "p98/red-cup/empty/1.csv", "p98/red-cup/empty/2.csv", "p98/red-cup/full/1.csv"]
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith(("note: ", "warning: "))]
    assert lines == [
        f"note: {rejected.height} of {rejected.height + pl.read_parquet(results / 'trial_summary.parquet').height}"
        f" log files were rejected; {results / 'ingest' / 'rejected.tsv'} lists each with its reason",
        f"warning: participant p98 has no usable trial: all 3 of its files were rejected (each with its reason in "
        f"{results / 'ingest' / 'rejected.tsv'}); it is in no model, prediction or report",
        "warning: fold lopo-p01 was not trained (no training trial with label 'not_careful', 'careful' among "
        "participants p98); its trials have no prediction from it (summary.md lists it)",
    ]
    hyper = pl.read_csv(results / "report" / "hyperparameters.csv")
    assert hyper.filter(pl.col("fold") == "lopo-p01")["untrained"].to_list() == [
        "no training trial with label 'not_careful', 'careful' among participants p98"]
    pred = pl.read_csv(results / "report" / "predictions.csv", schema_overrides={"trial": pl.String})
    assert set(pred["participant"]) == {"p01"} and pred.height > 0
    assert pl.read_parquet(results / "robot" / "p98.parquet").height == 0
    assert "every file of the participant was rejected" in (results / "logs" / "replay" / "p98.log").read_text()
    assert (results / "replay" / "p98" / "NO_TRIALS.txt").read_text() == (
        f"no trials: all 3 files of the participant were rejected; their reasons are in {results / 'ingest' / 'p98.tsv'}, "
        f"{results / 'kinematics' / 'p98.tsv'} (and results/ingest/rejected.tsv)\n")


# --------------------------------------------------------------------------- 4. a full disk


def test_4_stage_errors_are_one_line_for_empty_and_wrong_schema_tables_and_missing_models(
        capsys, tmp_path: Path, workflow_runs) -> None:
    from carefulness.schema import TRIALS, names

    a = workflow_runs["a"]
    fit = ("stage", "fit", "paper", "--participant", "p01", "--stream", a / "folds" / "paper" / "train_stream.parquet",
           "-o", tmp_path / "m", "--config", CONFIG)
    empty = tmp_path / "empty.parquet"
    empty.write_bytes(b"")
    assert one_error(capsys, *fit, "--train", empty) == f"error: {empty}: empty file (0 bytes), not a Parquet table"
    wrong = a / "trial_summary.parquet"
    missing = [c for c in names(TRIALS) if c not in pl.read_parquet(wrong).columns]
    assert one_error(capsys, *fit, "--train", wrong) == (
        f"error: {wrong}: lacks the column(s) {', '.join(missing)}; it is not the table this step reads "
        "(was it written by another version or another stage?)")
    text = a / "ingest" / "rejected.tsv"
    assert one_error(capsys, *fit, "--train", text) == f"error: {text}: not a Parquet table (it starts with b'part')"
    nomodels = tmp_path / "fold"
    (nomodels / "models").mkdir(parents=True)
    assert one_error(capsys, "stage", "replay", a / "kinematics" / "p01.parquet", "--stream",
                     a / "kinematics" / "p01.stream.parquet", "--fold", nomodels, "--out-dir", tmp_path / "r",
                     "--predictions", tmp_path / "p.parquet", "--anticipation", tmp_path / "a.parquet",
                     "--config", CONFIG) == (
        f"error: {nomodels / 'models' / 'not_careful.json'}: no such model file (run the fit stage first?)")
    assert not (tmp_path / "m").exists() and not (tmp_path / "p.parquet").exists()


def _failing_run(results: Path, logs: Path) -> subprocess.CompletedProcess:
    return snakemake(logs, results, target=[str(results / "ingest" / "p01.tsv")], cores="-c1")


def test_4_a_full_disk_is_one_line_naming_the_file_on_the_terminal(tmp_path: Path, workflow_runs) -> None:
    """The results folder on a 1 MB disk: p01's MCAP logs fill it; the job's error line reaches the terminal."""
    with small_tmpfs(tmp_path / "disk", "1m") as disk:
        results = disk / "results"
        res = _failing_run(results, workflow_runs["logs"])
        assert res.returncode != 0
        terminal = res.stdout + res.stderr
        # Snakemake still says "CalledProcessError ... returned non-zero exit status 1" for the job; the job's
        # own line follows it, and no Python traceback.
        assert "Traceback" not in terminal
        errors = [ln for ln in terminal.splitlines() if ln.startswith("error: ")]
        assert len(errors) == 1, terminal[-3000:]
        assert re.fullmatch(rf"error: {re.escape(str(results))}/mcap/p01/[a-z-]+/(empty|full)/\d+\.mcap: "
                            rf"{re.escape(ENOSPC)}", errors[0]), errors[0]
        log = (results / "logs" / "ingest" / "p01.log").read_text(encoding="utf-8")
        assert [ln for ln in log.splitlines() if ln.startswith("error: ")] == errors
        assert not (results / "ingest" / "p01.tsv").exists()
        assert not any(p.name.startswith(".") and ".tmp" in p.name for p in results.rglob("*"))


def test_4_a_job_whose_log_is_on_the_full_disk_still_reports_to_the_terminal(tmp_path: Path,
                                                                              workflow_runs) -> None:
    """The disk is full before the run: the job's log stays empty, and its error line reaches the terminal."""
    with small_tmpfs(tmp_path / "disk", "256k") as disk:
        results = disk / "results"
        (results / "logs" / "ingest").mkdir(parents=True)
        fill(disk)
        res = _failing_run(results, workflow_runs["logs"])
        assert res.returncode != 0
        terminal = res.stdout + res.stderr
        assert "Traceback" not in terminal
        first = results / "mcap" / "p01" / "champagne" / "empty" / "1.mcap"  # the first file ingest writes
        errors = [ln for ln in terminal.splitlines() if ln.startswith("error: ")]
        assert errors == [f"error: {first}: {ENOSPC}"], terminal[-3000:]
        assert (results / "logs" / "ingest" / "p01.log").stat().st_size == 0


# --------------------------------------------------------------------------- 5. config mistakes, at start


def _dry(workflow_runs, *config: str, logs: Path | None = None) -> subprocess.CompletedProcess:
    results = workflow_runs["base"] / "results_never"
    res = snakemake(logs or workflow_runs["logs"], results, "-n", config=config)
    assert not results.exists()
    return res


def test_5_a_training_split_that_matches_no_trial_stops_at_start(workflow_runs) -> None:
    tsv = workflow_runs["logs"] / "participants.tsv"
    assert start_errors(_dry(workflow_runs, "split={train: {participants: [p1], objects: [red-cup]}}")) == [
        f"error: config key 'split.train.participants': 'p1' is not a participant of {tsv} "
        "(its participants: p01, p03, p07)"]
    assert start_errors(_dry(workflow_runs, "split={train: {participants: [p01], objects: [red_cup]}}")) == [
        "error: config key 'split.train.objects': 'red_cup' is not an object of the training participants p01 "
        "(their objects: champagne, plastic-cup, red-cup)"]
    assert start_errors(_dry(workflow_runs, "split={train: {participants: [p07], objects: [red-cup]}}")) == [
        "error: config key 'split.train.participants': 'p07' has the task 'pick-place'; only handover trials "
        "train the models (pick-and-place trials are their own set, never trained on)"]
    assert start_errors(_dry(workflow_runs, "split={train: {participants: [p01], objects: []}}")) == [
        "error: config key 'split.train.objects': [] should be non-empty"]


def test_5_a_split_without_one_label_stops_at_start(workflow_runs, tmp_path: Path) -> None:
    logs = make_cohort(tmp_path / "logs", ("p01", "p03"))
    shutil.rmtree(logs / "p01" / "red-cup" / "full")
    assert start_errors(_dry(workflow_runs, logs=logs)) == [
        "error: config key 'split.train': the training split (participants p01; objects red-cup) has no "
        "'careful' trial: no log file in a 'full' folder; the models need both labels"]


def test_5_other_config_mistakes_stop_at_start_naming_the_key(workflow_runs) -> None:
    assert start_errors(_dry(workflow_runs, "kinematics={rate: 60}", "selection={objective: [mle]}", "seed=-3")) == [
        "error: config key 'kinematics.rate' (did you mean 'kinematics.rate_hz'?) is unknown; the keys of "
        "'kinematics' are causal_order, causal_window_s, frozen_frames, glitch_frames, glitch_jump_m, main_fraction, "
        "merge_gap_s, min_duration_s, min_reach_m, offset_speed, onset_speed, rate_hz, reversal_window_s, "
        "savgol_order, savgol_window_s",
        "error: config key 'seed': -3 is less than the minimum of 0",
        "error: config key 'selection.objective[0]': 'mle' is not one of likelihood, mse",
    ]
    logs = workflow_runs["logs"]
    assert start_errors(_dry(workflow_runs, f"results={logs / 'out'}")) == [
        f"error: config keys 'logs' ({logs}) and 'results' ({logs / 'out'}) overlap: the outputs would be written "
        "among the inputs (or the inputs read from the outputs); use two separate folders"]
    assert start_errors(_dry(workflow_runs, "kinematics={onset_speed: 0.02}")) == [
        "error: config keys 'kinematics.offset_speed' (0.03 m/s) and 'kinematics.onset_speed' (0.02 m/s): a "
        "movement ends below offset_speed after starting above onset_speed, so offset_speed must not be above "
        "onset_speed"]


# --------------------------------------------------------------------------- 6. unreadable files, named


@pytest.mark.parametrize("kind", ["zero-byte", "truncated", "not-mcap"])
def test_6_a_broken_mcap_says_why(capsys, tmp_path: Path, workflow_runs, kind: str) -> None:
    good = workflow_runs["a"] / "mcap" / "p01" / "red-cup" / "full" / "1.mcap"
    bad = tmp_path / "p01" / "red-cup" / "full" / "1.mcap"
    bad.parent.mkdir(parents=True)
    data = good.read_bytes()
    bad.write_bytes({"zero-byte": b"", "truncated": data[: len(data) // 2], "not-mcap": b"frame,x,y,z\n"}[kind])
    manifest = tmp_path / "ingest" / "p01.tsv"
    manifest.parent.mkdir()
    manifest.write_text("participant\tobject\tcondition\ttrial\tsource\tstage\tstatus\treason\toutput\n"
                        "p01\tred-cup\tfull\t1\tp01/red-cup/full/1.csv\tingest\taccepted\t\t../p01/red-cup/full/1.mcap\n")
    lines = {
        "inspect": one_error(capsys, "inspect", bad),
        "export": one_error(capsys, "export", bad, "-o", tmp_path / "x.csv"),
        "kinematics": one_error(capsys, "stage", "kinematics", manifest, "--steps", tmp_path / "s.parquet",
                                "--summary", tmp_path / "u.parquet", "--manifest", tmp_path / "k.tsv",
                                "--config", CONFIG),
    }
    for command, line in lines.items():
        where = bad if command != "kinematics" else manifest.parent / "../p01/red-cup/full/1.mcap"
        if kind == "zero-byte":
            assert line == f"error: {where}: empty file (0 bytes), not an MCAP trial log; rerun the ingest that wrote it"
        elif kind == "truncated":
            assert re.fullmatch(rf"error: {re.escape(str(where))}: truncated or corrupt MCAP file \(.+\); "
                                "rerun the ingest that wrote it", line), line
        else:
            assert line == f"error: {where}: not an MCAP file (it starts with b'frame,x,', not the MCAP magic)"


def test_6_a_participants_tsv_error_names_the_file_and_its_real_line(workflow_runs, tmp_path: Path) -> None:
    logs = make_cohort(tmp_path / "logs", ("p01", "p03", "p07"))
    tsv = logs / "participants.tsv"
    lines = tsv.read_text(encoding="utf-8").splitlines()
    # a comment and a blank line before the rows: the line numbers are the file's, not a data frame's
    lines = [lines[0], "# p01: trained on", "", lines[1], lines[2], lines[3].replace("pick-place", "pickplace")]
    tsv.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert start_errors(_dry(workflow_runs, logs=logs)) == [
        f"error: {tsv}:6: task 'pickplace' of 'p07' is not one of handover, pick-place"]
    os.rename(logs / "p03", logs / "p 03")
    lines[4] = lines[4].replace("p03", "p 03", 1)
    lines[5] = lines[5].replace("pickplace", "pick-place")
    tsv.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert start_errors(_dry(workflow_runs, logs=logs)) == [
        f"error: {tsv}:5: column participant: 'p 03' does not match '^[A-Za-z0-9][A-Za-z0-9_.-]*$' "
        "(participant: the folder name under logs/)"]


# --------------------------------------------------------------------------- 7, 8. the profile and the overrides


def test_7_a_plain_snakemake_from_the_project_root_loads_the_default_profile(workflow_runs) -> None:
    res = snakemake(workflow_runs["logs"], workflow_runs["a"], "-n")
    assert res.returncode == 0, res.stderr
    assert "Using workflow specific profile workflow/profiles/default for setting default command line arguments." \
        in res.stderr


def test_8_nested_config_overrides_arrive_typed(workflow_runs) -> None:
    """--config kinematics='{rate_hz: 60}' reaches the jobs as the number 60 (snakemake alone makes it '60')."""
    res = _dry(workflow_runs, "kinematics={rate_hz: 60}", "classifier={dt: 0.016666666666666666}", "strict=true")
    assert res.returncode == 0, res.stderr
    res = snakemake(workflow_runs["logs"], workflow_runs["base"] / "results_never", "-n", "-p",
                    config=("kinematics={rate_hz: 60}", "classifier={dt: 0.016666666666666666}"))
    assert res.returncode == 0, res.stderr
    settings = re.findall(r"--settings '(\{[^']*\"kinematics\"[^']*\})'", res.stdout)
    assert settings, res.stdout[-3000:]
    for s in settings:
        kin = json.loads(s)["kinematics"]
        assert kin["rate_hz"] == 60 and isinstance(kin["rate_hz"], int) and kin["savgol_order"] == 3
    # the dt check sees a number: the message quotes it as one
    assert start_errors(_dry(workflow_runs, "kinematics={rate_hz: 60}")) == [
        "error: config keys 'classifier.dt' (0.00833333 s) and 'kinematics.rate_hz' (60 Hz): the classifiers step "
        "through the trials' samples, one every 1 / rate_hz = 0.0166666666667 s; set classifier.dt to that"]


# --------------------------------------------------------------------------- kill in the middle, rerun


def _mid_ingest(results: Path) -> bool:
    """An ingest job is writing: some MCAP log exists while a participant's ingest manifest does not."""
    manifests = {p.stem for p in (results / "ingest").glob("p*.tsv")}
    return any((results / "mcap" / p).is_dir() and any((results / "mcap" / p).rglob("*.mcap"))
               for p in ("p01", "p03", "p07") if p not in manifests)


def _mid_run(results: Path) -> bool:
    """Past ingest, before the end: a participant's kinematics table exists, the predictions do not."""
    return any((results / "kinematics").glob("p*.parquet")) and not (results / "report" / "predictions.csv").exists()


def _interrupt(logs: Path, results: Path, sig: int, when, whole_group: bool) -> dict:
    proc = subprocess.Popen(snakemake_cmd(logs, results), cwd=REPO, env=env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    deadline = time.monotonic() + 600
    while proc.poll() is None and not when(results) and time.monotonic() < deadline:
        time.sleep(0.02)
    seen = {Path(t).relative_to(results) for t in targets(results) if Path(t).exists()}
    alive = proc.poll() is None
    if alive:
        if whole_group:  # a power loss, the OOM killer taking the session: every job dies at once
            os.killpg(proc.pid, sig)
        else:  # `kill <pid>` of snakemake: it stops its jobs itself
            proc.send_signal(sig)
    # SIGTERM: snakemake finishes its running jobs before it exits ("Will exit after finishing currently running
    # jobs"); a fit job can take minutes on two cores under the rest of the suite, and once took over 300 s
    out = proc.communicate(timeout=900)[0]
    if whole_group:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    time.sleep(0.5)  # let killed jobs' last writes land before the folder is looked at
    return {"alive": alive, "code": proc.returncode, "out": out, "targets_seen": seen}


@pytest.fixture(scope="module")
def interrupted(workflow_runs):
    """Two runs interrupted in the middle, at once (both cores): SIGKILL of the whole process group while an
    ingest job writes its MCAP logs, and SIGTERM of snakemake while the kinematics run. Then, for each,
    the state left behind, what a rerun without the default profile says, and a plain rerun."""
    base, logs = workflow_runs["base"], workflow_runs["logs"]
    cases = {"sigkill": (signal.SIGKILL, _mid_ingest, True), "sigterm": (signal.SIGTERM, _mid_run, False)}
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as pool:
        futures = {name: pool.submit(_interrupt, logs, base / f"results_{name}", sig, when, group)
                   for name, (sig, when, group) in cases.items()}
        runs = {name: f.result() for name, f in futures.items()}
    for name, run in runs.items():
        results = base / f"results_{name}"
        run["results"] = results
        run["left"] = {f: (results / f).read_bytes() for f in result_files(results)}
        run["no_profile"] = snakemake(logs, results, "-n", "--workflow-profile", "none")
    with ThreadPoolExecutor(2) as pool:
        futures = {name: pool.submit(snakemake, logs, runs[name]["results"]) for name in runs}
        for name, f in futures.items():
            runs[name]["rerun"] = f.result()
    return runs


@pytest.mark.parametrize("case", ["sigkill", "sigterm"])
def test_kill_leaves_no_corrupt_file_looking_complete(interrupted, workflow_runs, case: str) -> None:
    run = interrupted[case]
    assert run["alive"], f"the run ended before it could be interrupted:\n{run['out'][-2000:]}"
    assert run["code"] != 0
    assert set(run["targets_seen"]) != {Path(t).relative_to(workflow_runs["a"]) for t in targets(workflow_runs["a"])}
    a = workflow_runs["a"]
    # Every file under its final name is exactly what the uninterrupted run wrote: complete, or absent.
    complete = {f: data for f, data in run["left"].items() if not (f.name.startswith(".") and ".tmp" in f.name)}
    corrupt = sorted(str(f) for f, data in complete.items() if not (a / f).is_file() or (a / f).read_bytes() != data)
    assert corrupt == [], f"{case}: files that differ from an uninterrupted run after the kill: {corrupt}"


def test_after_sigkill_snakemake_alone_would_stop_on_the_incomplete_files(interrupted) -> None:
    """Without the default profile (rerun-incomplete), the rerun after a SIGKILL stops; with it, it runs."""
    res = interrupted["sigkill"]["no_profile"]
    assert res.returncode != 0 and "IncompleteFilesException" in res.stdout + res.stderr


@pytest.mark.parametrize("case", ["sigkill", "sigterm"])
def test_a_plain_rerun_after_a_kill_matches_an_uninterrupted_run_file_for_file(interrupted, workflow_runs,
                                                                              case: str) -> None:
    run = interrupted[case]
    res = run["rerun"]
    assert res.returncode == 0, f"{case} rerun failed:\n{res.stderr[-4000:]}"
    assert "Using workflow specific profile workflow/profiles/default" in res.stderr
    assert differing(workflow_runs["a"], run["results"]) == ([], [])
    hidden = [str(p) for p in run["results"].rglob(".*") if p.name != ".snakemake_timestamp"]
    assert hidden == []  # no temporary of a killed writer is left behind
