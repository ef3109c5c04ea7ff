"""Test-wide settings: headless MuJoCo rendering (EGL) before any test imports mujoco; shared session fixtures."""

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session")
def tiny_folds(tmp_path_factory):
    """A tiny cohort (tests/_cohort.py) through ingest, kinematics, fold data and selection + models of the paper's
    fold and lopo-p03: shared by the models and replay tests (built once per test process)."""
    from _cohort import fit_folds

    return fit_folds(tmp_path_factory.mktemp("tiny_folds"))


@pytest.fixture(scope="session")
def tiny_replay(tiny_folds, tmp_path_factory):
    """p03 (handovers) and p07 (pick and place) of the tiny cohort replayed with the paper's fold and lopo-p03 (which
    never saw either): per participant the replay's return value, predictions, anticipation, replay folder and the
    kinematics tables it read."""
    import polars as pl

    from carefulness.pipeline.replay import replay_participant

    res = tiny_folds["res"]
    out = tmp_path_factory.mktemp("tiny_replay")
    folds = [tiny_folds["fold_dir"]["paper"], tiny_folds["fold_dir"]["lopo-p03"]]
    got = {}
    for p in ("p03", "p07"):
        n = replay_participant(res / "kinematics" / f"{p}.parquet", res / "kinematics" / f"{p}.stream.parquet",
                               folds, tiny_folds["cfg"], out / "replay" / p, out / f"{p}.parquet",
                               out / f"{p}.anticipation.parquet")
        got[p] = {"n": n, "pred": pl.read_parquet(out / f"{p}.parquet"),
                  "ant": pl.read_parquet(out / f"{p}.anticipation.parquet"), "dir": out / "replay" / p,
                  "steps": pl.read_parquet(res / "kinematics" / f"{p}.parquet"),
                  "stream": pl.read_parquet(res / "kinematics" / f"{p}.stream.parquet")}
    got["out"] = out
    return got
