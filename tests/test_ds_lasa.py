"""Tests of carefulness.ds.lasa (the LASA loader), and of the LASA benchmark plumbing
(carefulness.bench.lasa: one shape, tiny settings; the full run is a bench)."""

from __future__ import annotations

import numpy as np
import pytest

from carefulness.bench import lasa as bench
from carefulness.ds.lasa import SHAPES, load_shape


def test_shapes_are_the_26_single_patterns():
    assert len(SHAPES) == 26 and len(set(SHAPES)) == 26
    assert not any(s.startswith("Multi_Models") for s in SHAPES)
    with pytest.raises(ValueError):
        load_shape("Multi_Models_1")


def test_load_shape(capsys):
    demos = load_shape("Line")
    assert capsys.readouterr().out == ""  # the package's import banner is swallowed
    assert len(demos) == 7
    for d in demos:
        assert d.pos.shape == (1000, 2) and d.vel.shape == (1000, 2) and d.t.shape == (1000,)
        np.testing.assert_allclose(d.pos[-1], 0.0, atol=1e-9)  # target at the origin
        assert d.dt > 0


def test_dtw_distance():
    a = np.stack([np.linspace(0, 1, 30), np.zeros(30)], axis=1)
    assert bench.dtw_distance(a, a) == 0.0
    # time-warped copy (each sample repeated) is at distance 0
    assert bench.dtw_distance(a, np.repeat(a, 2, axis=0)) == 0.0
    # a constant offset of 0.5 gives mean matched distance 0.5 (normalised by the path length)
    assert bench.dtw_distance(a, a + [0.0, 0.5]) == pytest.approx(0.5)
    b = np.random.default_rng(0).normal(size=(17, 2))
    assert bench.dtw_distance(a, b) == pytest.approx(bench.dtw_distance(b, a))
    # brute-force DP on a small case
    x, y = np.random.default_rng(1).normal(size=(6, 2)), np.random.default_rng(2).normal(size=(5, 2))
    C = np.linalg.norm(x[:, None] - y[None], axis=-1)
    D = np.full((7, 6), np.inf)
    Ln = np.zeros((7, 6))
    D[0, 0] = 0
    for i in range(1, 7):
        for j in range(1, 6):
            c = [(D[i - 1, j - 1], Ln[i - 1, j - 1]), (D[i - 1, j], Ln[i - 1, j]), (D[i, j - 1], Ln[i, j - 1])]
            best = min(range(3), key=lambda q: c[q][0])
            D[i, j] = C[i - 1, j - 1] + c[best][0]
            Ln[i, j] = c[best][1] + 1
    assert bench.dtw_distance(x, y) == pytest.approx(D[6, 5] / Ln[6, 5])


def test_metrics():
    v = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]])
    assert bench.edot(v, v) == pytest.approx(0.0)
    assert bench.edot(-v, v) == pytest.approx(2.0)
    assert bench.velocity_rmse(v + [1.0, 2.0], v) == pytest.approx(1.5)


def test_run_one_shape():
    res = bench.run(["Line"], objective="mse", k=2, step=50, max_iter=60)
    assert set(res) >= {"config", "rows", "aggregate", "reference", "total_time_s"}
    (row,) = res["rows"]
    assert row["shape"] == "Line" and row["k"] == 2
    for key in ("train_rmse", "test_rmse", "train_edot", "test_edot", "test_dtw", "fit_time_s"):
        assert np.isfinite(row[key]) and row[key] >= 0
    assert res["aggregate"]["test_rmse"]["mean"] == row["test_rmse"]
    assert "Line" in bench.format_table(res)


def test_select_n_components_cv_one_shape():
    train = load_shape("Line")[:4]
    kw = dict(step=50, random_state=0, reg=1e-3, max_iter=40)
    k, table = bench.select_n_components_cv(train, range(2, 4), "likelihood", **kw)
    assert [r["k"] for r in table] == [2, 3]
    for r in table:
        assert len(r["fold_rmse"]) == 4 and np.isfinite(r["cv_rmse"]) and r["cv_rmse"] > 0
    assert k == min(table, key=lambda r: (r["cv_rmse"], r["k"]))["k"]
    k2, table2 = bench.select_n_components_cv(train, range(2, 4), "likelihood", **kw)
    assert k2 == k and [r["cv_rmse"] for r in table2] == [r["cv_rmse"] for r in table]


def test_run_one_shape_k_cv():
    res = bench.run(
        ["Line"], objective="likelihood", k="cv", step=50, cv_step=50, cv_k_range=range(2, 4),
        cv_kw={"max_iter": 30}, max_iter=60,
    )  # fmt: skip
    (row,) = res["rows"]
    assert np.isfinite(row["test_rmse"])
    assert res["config"]["k"] == "cv" and res["config"]["cv_k_range"] == [2, 4]
