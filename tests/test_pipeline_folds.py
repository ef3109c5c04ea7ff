"""Tests of carefulness.pipeline.folds: a fold's training data, from its training participants' tables only.

On the tiny cohort of tests/_cohort.py (p01, p02, p03 handing over two cups, p07 pick and place).
"""

from __future__ import annotations

import sys
from pathlib import Path

import polars as pl
import pytest

from _cohort import kinematics_tables
from carefulness.errors import StageError
from carefulness.pipeline.folds import fold_data
from carefulness.schema import TRIAL_KEY
from carefulness.split import Fold
from carefulness.trial import LABELS


def _keys(df: pl.DataFrame) -> set[tuple[str, ...]]:
    return set(df.select(*TRIAL_KEY).unique().iter_rows())


# -------------------------------------------------------------------------------------------------------- fold_data


def test_fold_data_is_the_folds_labelled_trials(tiny_folds) -> None:
    res = tiny_folds["res"]
    everyone = pl.concat([pl.read_parquet(p) for p in kinematics_tables(res, ("p01", "p02", "p03", "p07"), "steps")])
    for name, people, objects in (("paper", {"p01", "p02", "p03"}, {"red-cup"}),
                                  ("lopo-p03", {"p01", "p02"}, {"red-cup", "plastic-cup"})):
        d = tiny_folds["fold_dir"][name]
        steps, stream = pl.read_parquet(d / "train.parquet"), pl.read_parquet(d / "train_stream.parquet")
        assert set(steps["participant"].unique()) == people
        assert set(steps["object"].unique()) == objects
        assert set(steps["label"].unique()) == set(LABELS) and set(steps["task"].unique()) == {"handover"}
        # exactly the trials of the fold's participants and objects, no more
        want = everyone.filter(pl.col("participant").is_in(list(people)) & pl.col("object").is_in(list(objects))
                               & pl.col("label").is_not_null())
        assert _keys(steps) == _keys(want) and steps.height == want.height
        assert _keys(stream) == _keys(steps)  # the causal streams of the same trials
        assert tiny_folds["n_train"][name] == len(_keys(steps))
    assert "p03" not in pl.read_parquet(tiny_folds["fold_dir"]["lopo-p03"] / "train.parquet")["participant"]


def test_fold_data_ignores_tables_of_other_participants_and_unlabelled_trials(tiny_folds, tmp_path: Path) -> None:
    """Tables of people outside the fold, passed in anyway, change nothing; a trial without a label is left out;
    the paper's fold never trains on pick and place."""
    res = tiny_folds["res"]
    fold = tiny_folds["folds"]["lopo-p03"]
    # p01's first trial relabelled as a half-full cup (no label)
    p01 = pl.read_parquet(res / "kinematics" / "p01.parquet")
    first = p01.select(*TRIAL_KEY).unique().sort(list(TRIAL_KEY)).row(0)
    half = pl.col("trial") == first[3]
    for c, v in zip(TRIAL_KEY[:3], first[:3]):
        half = half & (pl.col(c) == v)
    relabelled = {}
    for kind, suffix in (("steps", "parquet"), ("stream", "stream.parquet")):
        t = pl.read_parquet(res / "kinematics" / f"p01.{suffix}")
        relabelled[kind] = tmp_path / f"p01.{suffix}"
        t.with_columns(pl.when(half).then(None).otherwise(pl.col("label")).alias("label")).write_parquet(
            relabelled[kind])
    n = fold_data(fold, [relabelled["steps"], *kinematics_tables(res, ("p02", "p03", "p07"), "steps")],
                  [relabelled["stream"], *kinematics_tables(res, ("p02", "p03", "p07"), "stream")],
                  tmp_path / "t.parquet", tmp_path / "s.parquet")
    steps = pl.read_parquet(tmp_path / "t.parquet")
    assert set(steps["participant"].unique()) == {"p01", "p02"}
    assert first not in _keys(steps) and first not in _keys(pl.read_parquet(tmp_path / "s.parquet"))
    assert n == tiny_folds["n_train"]["lopo-p03"] - 1
    # pick and place is never the paper's training data, whoever the config names
    with pytest.raises(StageError, match="no training trial with label"):
        fold_data(Fold("paper", ("p07",), ("blue-mug",), None), kinematics_tables(res, ("p07",), "steps"),
                  kinematics_tables(res, ("p07",), "stream"), tmp_path / "pp.parquet", tmp_path / "pps.parquet")


def test_fold_data_refuses_a_paper_fold_without_a_label(tiny_folds, tmp_path: Path) -> None:
    res = tiny_folds["res"]
    only_full = tmp_path / "p01.parquet"
    pl.read_parquet(res / "kinematics" / "p01.parquet").filter(pl.col("label") == "careful").write_parquet(only_full)
    out, out_s = tmp_path / "t.parquet", tmp_path / "s.parquet"
    with pytest.raises(StageError) as err:
        fold_data(Fold("paper", ("p01",), ("red-cup",), None), [only_full],
                  kinematics_tables(res, ("p01",), "stream"), out, out_s)
    assert str(err.value) == ("fold paper: no training trial with label 'not_careful' among participants p01 "
                              "and objects red-cup (their files rejected? results/ingest/rejected.tsv lists each "
                              "with its reason)")
    assert not out.exists() and not out_s.exists()


def test_fold_data_starts_without_the_model_libraries() -> None:
    """Its jobs (one per fold) import neither scikit-learn nor the SEDS module."""
    import subprocess

    code = ("import sys; import carefulness.pipeline.folds; "
            "print(sorted(m for m in ('sklearn', 'scipy', 'carefulness.ds.seds') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
