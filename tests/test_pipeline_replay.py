"""Tests of carefulness.pipeline.replay: every trial of a participant through every classifier, fold and mode.

On the tiny cohort of tests/_cohort.py with its fitted folds (the paper's and lopo-p03): p03 (handovers, in the
paper's training set with the red cup) and p07 (pick and place, never trained on).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl
import pytest

from carefulness.errors import StageError
from carefulness.pipeline.classify import CLASSIFIERS, MODES
from carefulness.pipeline.replay import ANTICIPATION_HORIZON_S, ANTICIPATION_STEP_S, replay_participant
from carefulness.report import tables
from carefulness.schema import ANTICIPATION, PREDICTIONS, TRIAL_KEY, names
from carefulness.trial import LABELS

#: What a recording (carefulness.record) and the robot stage read from a replay table.
RECORDING_COLUMNS = ("step", "t", "x", "xdot", "px", "py", "pz", "f_not_careful", "f_careful", "b_not_careful",
                     "b_careful", "p_careful_llr", "p_careful_baseline", "label", "task", "synthetic")


@pytest.fixture(scope="module")
def replayed(tiny_replay):
    return tiny_replay


def _trials(df: pl.DataFrame) -> set[tuple[str, ...]]:
    return set(df.select(*TRIAL_KEY).unique().iter_rows())


@pytest.mark.parametrize("p", ["p03", "p07"])
def test_one_row_per_trial_fold_mode_and_classifier(replayed, p: str) -> None:
    r = replayed[p]
    pred = r["pred"]
    assert pred.columns == names(PREDICTIONS)
    trials = _trials(r["steps"])
    assert r["n"] == len(trials) and _trials(pred) == trials
    assert pred.height == len(trials) * 2 * len(MODES) * len(CLASSIFIERS)
    assert pred.select(*TRIAL_KEY, "fold", "mode", "classifier").is_unique().all()
    assert set(pred["fold"]) == {"paper", "lopo"} and set(pred["mode"]) == set(MODES)
    assert set(pred["classifier"]) == set(CLASSIFIERS)
    # the truth from the condition; the set within each fold
    assert (pred["true_label"] == pred["condition"].replace_strict({"full": "careful", "empty": "not_careful"})).all()
    if p == "p03":
        paper = pred.filter(pl.col("fold") == "paper")
        assert set(paper.filter(pl.col("object") == "red-cup")["split"]) == {"train"}
        assert set(paper.filter(pl.col("object") != "red-cup")["split"]) == {"test"}
        assert set(pred.filter(pl.col("fold") == "lopo")["split"]) == {"lopo"}
    else:
        assert set(pred["split"]) == {"pick-place"} and set(pred["task"]) == {"pick-place"}


@pytest.mark.parametrize("p", ["p03", "p07"])
def test_predictions_agree_with_themselves_and_the_streams(replayed, p: str) -> None:
    r = replayed[p]
    pred, stream = r["pred"], r["stream"]
    for row in pred.iter_rows(named=True):
        pc = row["p_careful"]
        assert row["predicted_label"] == ("careful" if pc > 0.5 else "not_careful" if pc < 0.5 else None)
        assert row["decided"] == (row["decision_step"] is not None) == (row["decision_time_s"] is not None)
        if row["decided"]:
            assert row["decision_label"] in LABELS
            assert max(row["decision_p"], 1 - row["decision_p"]) >= 0.5
            assert row["decision_time_s"] <= row["motion_s"] + 1e-12
        else:
            assert row["decision_label"] is None and row["decision_p"] is None
        assert row["lock_in_time_s"] <= row["motion_s"] + 1e-12
    # causal: steps are rows of the stream, times since the recording's first sample, up to the causal stop
    causal = pred.filter((pl.col("mode") == "causal") & pl.col("decided"))
    t_of = {(*k, s): t for *k, s, t in stream.select(*TRIAL_KEY, "step", "t").iter_rows()}
    for row in causal.iter_rows(named=True):
        key = tuple(row[k] for k in TRIAL_KEY)
        assert t_of[(*key, row["decision_step"])] == pytest.approx(row["decision_time_s"], abs=1e-12)
    last_t = dict(stream.group_by(*TRIAL_KEY).agg(pl.col("t").max()).select(
        pl.concat_list(*TRIAL_KEY).list.join("/"), "t").iter_rows())
    for row in pred.filter(pl.col("mode") == "causal").iter_rows(named=True):
        assert row["motion_s"] == pytest.approx(last_t["/".join(row[k] for k in TRIAL_KEY)], abs=1e-12)


def test_the_majority_is_decided_at_its_first_step_and_the_thresholds_always(replayed) -> None:
    pred = pl.concat([replayed["p03"]["pred"], replayed["p07"]["pred"]])
    for name in ("majority", "elapsed_threshold", "peak_speed_threshold"):
        assert pred.filter(pl.col("classifier") == name)["decided"].all(), name

def test_the_majority_is_the_folds_training_majority(replayed, tiny_folds) -> None:
    pred = pl.concat([replayed["p03"]["pred"], replayed["p07"]["pred"]]).filter(pl.col("classifier") == "majority")
    for fold, folder in (("paper", "paper"), ("lopo", "lopo-p03")):
        train = pl.read_parquet(tiny_folds["fold_dir"][folder] / "train.parquet").select(*TRIAL_KEY, "label").unique()
        share = float((train["label"] == "careful").mean())
        want = "careful" if share >= 0.5 else "not_careful"
        d = pred.filter(pl.col("fold") == fold)
        assert set(d["decision_label"]) == {want} and set(d["predicted_label"]) == {want}, (fold, share)
        assert (d["decision_p"] == (1.0 if want == "careful" else 0.0)).all()


def test_decision_table_counts_decisions_at_the_first_classified_step(replayed) -> None:
    """The majority decides at the first step it classifies, in either mode; in causal mode that step is the
    causal onset, a row of the stream after the recording's start: 'decided at the first step' must still say 1."""
    pred = replayed["p03"]["pred"]
    dec = tables.decision_table(pred).filter(pl.col("classifier") == "majority")
    assert dec.height == 3 * 2  # sets (train and test in the paper's fold, lopo) x modes
    assert dec["share_decided_at_first_step"].to_list() == [1.0] * dec.height, dec


@pytest.mark.parametrize("p", ["p03", "p07"])
def test_anticipation_on_the_common_grid(replayed, p: str) -> None:
    r = replayed[p]
    ant, pred = r["ant"], r["pred"]
    assert ant.columns == names(ANTICIPATION)
    horizon = np.round(np.arange(0.0, ANTICIPATION_HORIZON_S + 1e-9, ANTICIPATION_STEP_S), 6)
    info = {tuple(row[k] for k in (*TRIAL_KEY, "fold", "mode", "classifier")): row
            for row in pred.iter_rows(named=True)}
    groups = ant.group_by(*TRIAL_KEY, "fold", "mode", "classifier", maintain_order=True)
    n_groups = 0
    for key, g in groups:
        n_groups += 1
        row = info[tuple(key)]
        g = g.sort("t_s")
        t = g["t_s"].to_numpy()
        # every trial on the same grid from 0 to the horizon, and on past it until its motion ends
        assert np.allclose(t[: horizon.size], horizon) and np.allclose(np.diff(t), ANTICIPATION_STEP_S)
        assert t[-1] >= max(ANTICIPATION_HORIZON_S, row["motion_s"]) - ANTICIPATION_STEP_S - 1e-9
        dec = g["decided_by_t"].to_numpy()
        assert np.all(np.diff(dec.astype(int)) >= 0)  # once decided, decided
        if row["decided"]:
            np.testing.assert_array_equal(dec, t >= row["decision_time_s"] - 1e-9)
            assert set(g.filter(pl.col("decided_by_t"))["decision_label"]) <= {row["decision_label"]}
        else:
            assert not dec.any()
        moving = g["still_moving"].to_numpy()
        assert np.all(np.diff(moving.astype(int)) <= 0)
        # once the motion is over, the prediction is the final one
        after = g.filter(~pl.col("still_moving"))
        assert set(after["predicted_label"].to_list()) <= {row["predicted_label"]}
        assert set(g["split"]) == {row["split"]} and set(g["true_label"]) == {row["true_label"]}
    assert n_groups == pred.height


@pytest.mark.parametrize("p", ["p03", "p07"])
def test_the_grid_reaches_every_motions_end(replayed, p: str) -> None:
    """'A trial whose motion ended before t keeps its last prediction': the grid must go on until every trial has
    ended, else the longest trials never show their final prediction on it (and the curve's last points hold
    only trials still being watched)."""
    ant = replayed[p]["ant"]
    last = ant.sort("t_s").group_by(*TRIAL_KEY, "fold", "mode", "classifier", maintain_order=True).last()
    unfinished = last.filter(pl.col("still_moving"))
    assert unfinished.height == 0, unfinished.select(*TRIAL_KEY, "mode", "t_s").unique().sort(list(TRIAL_KEY))


def test_causal_anticipation_sees_nothing_before_the_onset(replayed) -> None:
    """In causal mode the grid counts from the recording's start: before the causal onset there is no prediction."""
    r = replayed["p03"]
    onset_t = dict(r["stream"].filter(pl.col("active")).group_by(*TRIAL_KEY).agg(pl.col("t").min()).select(
        pl.concat_list(*TRIAL_KEY).list.join("/"), "t").iter_rows())
    causal = r["ant"].filter(pl.col("mode") == "causal")
    for row in causal.iter_rows(named=True):
        t0 = onset_t["/".join(row[k] for k in TRIAL_KEY)]
        if row["t_s"] < t0 - 1e-9:
            assert row["predicted_label"] is None and not row["decided_by_t"]


@pytest.mark.parametrize("p", ["p03", "p07"])
def test_one_replay_table_per_trial_with_the_recordings_columns(replayed, p: str) -> None:
    r = replayed[p]
    files = sorted(r["dir"].glob("*/*/*.parquet"))
    keys = {(p, f.parent.parent.name, f.parent.name, f.stem) for f in files}
    assert keys == _trials(r["stream"]) and len(files) == len(keys)
    paper_causal = r["pred"].filter((pl.col("fold") == "paper") & (pl.col("mode") == "causal"))
    for f in files:
        key = (p, f.parent.parent.name, f.parent.name, f.stem)
        g = pl.read_parquet(f)
        s = r["stream"].filter(pl.all_horizontal(pl.col(k) == v for k, v in zip(TRIAL_KEY, key))).sort("step")
        for c in RECORDING_COLUMNS:
            assert c in g.columns, (f, c)
        for clf in CLASSIFIERS:
            assert f"label_{clf}" in g.columns and (clf == "paper" or f"p_careful_{clf}" in g.columns)
        # every stream row from the recording's start to the causal stop
        assert g["step"].to_list() == s["step"].to_list()
        np.testing.assert_array_equal(g["t"].to_numpy(), s["t"].to_numpy())
        active = s["active"].to_numpy()
        b = g["b_careful"].to_numpy()
        if active.any():
            assert np.isnan(b[~active]).all() and np.isfinite(b[active]).all()
        np.testing.assert_allclose(g["b_not_careful"].to_numpy()[active], 1.0 - b[active])
        # the last classified step is what the predictions say (the paper's fold, causal)
        for clf in CLASSIFIERS:
            row = paper_causal.filter(pl.all_horizontal(pl.col(k) == v for k, v in zip(TRIAL_KEY, key))
                                      & (pl.col("classifier") == clf)).row(0, named=True)
            col = "b_careful" if clf == "paper" else f"p_careful_{clf}"
            assert g[col][-1] == pytest.approx(row["p_careful"], abs=1e-12)
            lab = g[f"label_{clf}"][-1]
            assert lab == {"careful": 1, "not_careful": 0, None: -1}[row["predicted_label"]]


def test_replay_refuses_missing_folds(tiny_folds, tmp_path: Path) -> None:
    res = tiny_folds["res"]
    args = (res / "kinematics" / "p07.parquet", res / "kinematics" / "p07.stream.parquet")
    outs = (tmp_path / "replay", tmp_path / "p.parquet", tmp_path / "a.parquet")
    with pytest.raises(StageError, match="no fold to replay with"):
        replay_participant(*args, [], tiny_folds["cfg"], *outs)
    missing = tmp_path / "folds" / "lopo-p99"
    with pytest.raises(StageError, match=rf"^{missing}: no such fold folder"):
        replay_participant(*args, [missing], tiny_folds["cfg"], *outs)
    half = tmp_path / "folds" / "paper"
    (half / "models").mkdir(parents=True)
    for label in LABELS:
        (half / "models" / f"{label}.json").write_bytes(
            (tiny_folds["fold_dir"]["paper"] / "models" / f"{label}.json").read_bytes())
    with pytest.raises(StageError, match=rf"^{half / 'selection.json'}: no such selection file"):
        replay_participant(*args, [half], tiny_folds["cfg"], *outs)
    assert not outs[1].exists() and not outs[2].exists()


def test_the_stage_commands_write_the_same(replayed, tiny_folds, tmp_path: Path) -> None:
    """`carefulness stage fold-data` and `stage replay`, as the rules call them (repeated --participant,
    --steps, --stream, --fold), write what the functions wrote, byte for byte (so the replay is reproducible)."""
    import yaml

    from carefulness.cli import main

    res = tiny_folds["res"]
    cfg_file = tmp_path / "config.yaml"
    cfg_file.write_text(yaml.safe_dump(tiny_folds["cfg"]), encoding="utf-8")
    fold = tiny_folds["folds"]["paper"]
    args = ["stage", "fold-data", "paper"]
    for p in fold.participants:
        args += ["--participant", p]
    for o in fold.objects:
        args += ["--object", o]
    for p in fold.participants:
        args += ["--steps", str(res / "kinematics" / f"{p}.parquet"), "--stream",
                 str(res / "kinematics" / f"{p}.stream.parquet")]
    args += ["-o", str(tmp_path / "train.parquet"), "--stream-out", str(tmp_path / "train_stream.parquet")]
    assert main(args) == 0
    for f in ("train.parquet", "train_stream.parquet"):
        assert (tmp_path / f).read_bytes() == (tiny_folds["fold_dir"]["paper"] / f).read_bytes()
    assert main(["stage", "replay", str(res / "kinematics" / "p07.parquet"), "--stream",
                 str(res / "kinematics" / "p07.stream.parquet"), "--fold", str(tiny_folds["fold_dir"]["paper"]),
                 "--fold", str(tiny_folds["fold_dir"]["lopo-p03"]), "--out-dir", str(tmp_path / "replay"),
                 "--predictions", str(tmp_path / "p.parquet"), "--anticipation", str(tmp_path / "a.parquet"),
                 "--config", str(cfg_file)]) == 0
    assert (tmp_path / "p.parquet").read_bytes() == (replayed["out"] / "p07.parquet").read_bytes()
    assert (tmp_path / "a.parquet").read_bytes() == (replayed["out"] / "p07.anticipation.parquet").read_bytes()
    for f in sorted((tmp_path / "replay").glob("*/*/*.parquet")):
        assert f.read_bytes() == (replayed["p07"]["dir"] / f.relative_to(tmp_path / "replay")).read_bytes()
    assert len(list((tmp_path / "replay").glob("*/*/*.parquet"))) == len(_trials(replayed["p07"]["stream"]))
