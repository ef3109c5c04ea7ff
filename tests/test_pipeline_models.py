"""Tests of carefulness.pipeline.models: the settings chosen inside a fold, and its models.

On the tiny cohort of tests/_cohort.py (p01, p02, p03 handing over two cups, p07 pick and place), with tiny
selection grids (some settings chosen among two values, the others set by a grid of one).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from _cohort import TINY_SELECTION, kinematics_tables
from carefulness.errors import ModelFileError
from carefulness.io.modelfile import load_model, read_provenance
from carefulness.pipeline.folds import fold_data
from carefulness.pipeline.models import fit_sedss, select_and_fit
from carefulness.schema import TRIAL_KEY
from carefulness.split import Fold
from carefulness.trial import LABELS

SETTINGS = ("objective", "n_components", "eps", "paper_commit", "llr_commit", "baseline_C", "baseline_commit",
            "transfer_C", "transfer_calibration", "transfer_commit")


def _keys(df: pl.DataFrame) -> set[tuple[str, ...]]:
    return set(df.select(*TRIAL_KEY).unique().iter_rows())


def test_a_lopo_fold_without_a_label_is_written_and_fitted_as_untrained(tiny_folds, tmp_path: Path, capsys) -> None:
    """A participant whose every file is rejected leaves a LOPO fold without a label: the run goes on without it."""
    res = tiny_folds["res"]
    fold = Fold("lopo-p02", (), None, "p02")  # every training participant's files rejected: no table at all
    d = tmp_path / "lopo-p02"
    n = fold_data(fold, [], [], d / "train.parquet", d / "train_stream.parquet")
    assert n == 0 and pl.read_parquet(d / "train.parquet").height == 0
    assert "warning: fold lopo-p02 cannot be trained (no training trial with label 'not_careful', 'careful' " \
           "among participants (none))" in capsys.readouterr().err
    chosen = select_and_fit(fold, d / "train.parquet", d / "train_stream.parquet", tiny_folds["cfg"], d)
    why = "no training trial with label 'not_careful', 'careful' among participants (none)"
    assert chosen["untrained"] == why
    assert json.loads((d / "selection.json").read_text())["untrained"] == why
    assert pl.read_csv(d / "selection.csv").height == 0
    for label in LABELS:
        with pytest.raises(ModelFileError, match=r"its fold was not trained \(no training trial"):
            load_model(d / "models" / f"{label}.json")
    # a fold with one label only (the other label's trials all rejected) is untrained the same way
    only_full = tmp_path / "p01.parquet"
    pl.read_parquet(res / "kinematics" / "p01.parquet").filter(pl.col("label") == "careful").write_parquet(only_full)
    fold = Fold("lopo-p03", ("p01",), None, "p03")
    d = tmp_path / "lopo-p03"
    fold_data(fold, [only_full], kinematics_tables(res, ("p01",), "stream"), d / "train.parquet",
              d / "train_stream.parquet")
    chosen = select_and_fit(fold, d / "train.parquet", d / "train_stream.parquet", tiny_folds["cfg"], d)
    assert chosen["untrained"] == "no training trial with label 'not_careful' among participants p01"


# --------------------------------------------------------------------------------------------------- select_and_fit


def test_select_and_fit_writes_models_and_the_chosen_values(tiny_folds) -> None:
    for name in ("paper", "lopo-p03"):
        d = tiny_folds["fold_dir"][name]
        fold = tiny_folds["folds"][name]
        chosen = json.loads((d / "selection.json").read_text(encoding="utf-8"))
        assert chosen == tiny_folds["chosen"][name]
        assert chosen["fold"] == name and chosen["participants"] == list(fold.participants)
        assert chosen["objects"] == (None if fold.objects is None else list(fold.objects))
        assert chosen["selected_by"] == "leave-one-participant-out over the fold's training participants"
        for key in SETTINGS:
            assert chosen[key] in TINY_SELECTION[key], key
        assert chosen["set_not_chosen"] == sorted(k for k in SETTINGS if len(TINY_SELECTION[k]) == 1)
        # every inner score, and the chosen value is the best of its grid (the first on a tie)
        scores = pl.read_csv(d / "selection.csv")
        assert scores.columns == ["fold", "setting", "value", "given", "score", "result"]
        assert set(scores["fold"]) == {name}
        k_rows = scores.filter(pl.col("setting") == "objective, n_components")
        assert k_rows["value"].to_list() == ["likelihood, 1", "likelihood, 2"]
        assert set(k_rows["score"]) == {"heldout_mean_cond_logdensity"}
        best = k_rows.row(int(np.argmax(k_rows["result"].to_numpy())), named=True)
        assert best["value"] == f"likelihood, {chosen['n_components']}"
        for key in ("eps", "paper_commit"):
            rows = scores.filter(pl.col("setting") == key)
            assert [float(v) for v in rows["value"]] == TINY_SELECTION[key]
            assert float(rows["value"][int(np.argmax(rows["result"].to_numpy()))]) == chosen[key], key
        # a setting chosen after others names them; the first ones chosen are given nothing
        assert set(k_rows["given"].fill_null("")) == {""}
        assert set(scores.filter(pl.col("setting") == "paper_commit")["given"]) == {f"eps {chosen['eps']}"}
        for cal_value in ("none", "participant"):
            c_rows = scores.filter((pl.col("setting") == "transfer_C")
                                   & (pl.col("given") == f"transfer_calibration {cal_value}"))
            assert c_rows.height == len(TINY_SELECTION["transfer_C"]), cal_value
        cal = scores.filter(pl.col("setting") == "transfer_calibration")
        assert cal["value"].to_list() == ["none", "participant"]
        assert np.isfinite(cal["result"].to_numpy()).all()  # each calibration is scored, even with one C
        assert cal["value"][int(np.argmax(cal["result"].to_numpy()))] == chosen["transfer_calibration"]
        # the models: one per label, fitted on the fold's trials only, with the chosen K and objective
        for label in LABELS:
            m = load_model(d / "models" / f"{label}.json")
            assert m.n_components == chosen["n_components"] and m.objective == chosen["objective"]
            prov = read_provenance(d / "models" / f"{label}.json")["provenance"]
            assert prov["fold"] == name and prov["label"] == label
            assert {t.split("/")[0] for t in prov["training_trials"]} == set(fold.participants)
            assert all(t.split("/")[2] == {"careful": "full", "not_careful": "empty"}[label]
                       for t in prov["training_trials"])


def test_select_and_fit_never_reads_a_held_out_participant(tiny_folds, tmp_path: Path) -> None:
    """lopo-p03's choices and models stay byte for byte the same when p03's (and p07's) data are changed beyond
    recognition and handed to the fold anyway: nothing of them gets in."""
    res = tiny_folds["res"]
    fold = tiny_folds["folds"]["lopo-p03"]
    bad = {}
    for p in ("p03", "p07"):
        for suffix in ("parquet", "stream.parquet"):
            t = pl.read_parquet(res / "kinematics" / f"{p}.{suffix}")
            flipped = pl.when(pl.col("label") == "careful").then(pl.lit("not_careful")).otherwise(pl.lit("careful"))
            t = t.with_columns(flipped.alias("label"), (pl.col("x") * 3.0 + 0.1).alias("x"),
                               (pl.col("xdot") * -2.0).alias("xdot"), (pl.col("speed") * 5.0).alias("speed"))
            bad[(p, suffix)] = tmp_path / f"{p}.{suffix}"
            t.write_parquet(bad[(p, suffix)])
    d = tmp_path / "lopo-p03"
    fold_data(fold, [*kinematics_tables(res, ("p01", "p02"), "steps"), bad[("p03", "parquet")],
                     bad[("p07", "parquet")]],
              [*kinematics_tables(res, ("p01", "p02"), "stream"), bad[("p03", "stream.parquet")],
               bad[("p07", "stream.parquet")]], d / "train.parquet", d / "train_stream.parquet")
    ref = tiny_folds["fold_dir"]["lopo-p03"]
    for f in ("train.parquet", "train_stream.parquet"):
        assert (d / f).read_bytes() == (ref / f).read_bytes(), f
    chosen = select_and_fit(fold, d / "train.parquet", d / "train_stream.parquet", tiny_folds["cfg"], d)
    assert chosen == tiny_folds["chosen"]["lopo-p03"]
    for f in ("selection.json", "selection.csv", "models/careful.json", "models/not_careful.json"):
        assert (d / f).read_bytes() == (ref / f).read_bytes(), f


def test_a_single_training_participant_sets_the_grids_first_values(tiny_folds, tmp_path: Path) -> None:
    res = tiny_folds["res"]
    fold = Fold("paper", ("p03",), ("red-cup",), None)
    d = tmp_path / "paper"
    fold_data(fold, kinematics_tables(res, ("p03",), "steps"), kinematics_tables(res, ("p03",), "stream"),
              d / "train.parquet", d / "train_stream.parquet")
    chosen = select_and_fit(fold, d / "train.parquet", d / "train_stream.parquet", tiny_folds["cfg"], d)
    assert chosen["selected_by"] == "the grids' first values (fewer than two participants to hold out)"
    for key in SETTINGS:
        assert chosen[key] == TINY_SELECTION[key][0], key
    # nothing to hold out: no inner score
    assert pl.read_csv(d / "selection.csv")["result"].is_nan().all()


def test_fit_sedss_one_model_per_label_and_reproducible(tiny_folds) -> None:
    steps = pl.read_parquet(tiny_folds["fold_dir"]["paper"] / "train.parquet")
    a = fit_sedss(steps, 2, "likelihood", seed=5, subsample=12)
    b = fit_sedss(steps.sample(fraction=1.0, shuffle=True, seed=1), 2, "likelihood", seed=5, subsample=12)
    assert len(a) == len(LABELS)
    for m, n, label in zip(a, b, LABELS):
        assert m.n_components == 2
        np.testing.assert_array_equal(m.means_, n.means_)  # row order does not matter: sorted by trial and step
        n_samples = steps.filter((pl.col("label") == label) & (pl.col("step") % 12 == 0)).height
        assert m.n_samples_ == n_samples


def test_select_and_fit_output_folder_is_complete(tiny_folds) -> None:
    d = tiny_folds["fold_dir"]["paper"]
    assert sorted(p.relative_to(d).as_posix() for p in d.rglob("*") if p.is_file()) == [
        "models/careful.json", "models/not_careful.json", "selection.csv", "selection.json", "train.parquet",
        "train_stream.parquet"]
    assert not list(d.rglob("*.tmp*"))
