"""Tests of carefulness.bench.lasa: metrics, DTW, the protocol on one shape (the full 26-shape run is a bench)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from carefulness.bench import lasa as bench
from carefulness.cli import main
from carefulness.ds.lasa import load_shape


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
    assert bench.edot(np.zeros_like(v), v) == pytest.approx(1.0)  # a zero prediction counts cos = 0
    assert bench.velocity_rmse(v + [1.0, 2.0], v) == pytest.approx(1.5)


def test_settings_with():
    s = bench.settings_with(bench.DEFAULTS, objective="mse", k=3, step=20, reg=1e-2, lyapunov=None)
    assert s["k"] == 3 and s["step"] == 20
    assert s["model"]["objective"] == "mse" and s["model"]["reg"] == 1e-2
    assert s["model"]["lyapunov"] == bench.DEFAULTS["model"]["lyapunov"]  # None keeps the default
    assert bench.DEFAULTS["model"]["objective"] != "mse" or bench.DEFAULTS["model"]["reg"] != 1e-2  # not mutated
    cv = bench.settings_with(bench.DEFAULTS, k="cv")
    assert cv["cv_k_range"] and cv["cv_step"] and cv["cv_model"]


def test_fit_shape_uses_only_the_training_demos():
    """fit_shape sees the demonstrations it is given and nothing else: the same 4 give the same model."""
    train = load_shape("Line")[:4]
    s = bench.settings_with(bench.DEFAULTS, k=2, step=50, max_iter=40)
    m1, facts = bench.fit_shape(train, s, seed=0)
    m2, _ = bench.fit_shape([d for d in train], s, seed=0)
    np.testing.assert_array_equal(m1.means_, m2.means_)
    assert facts["k"] == 2 and facts["fit_cpu_s"] > 0 and facts["fit_wall_s"] > 0
    # a different training set gives a different model
    m3, _ = bench.fit_shape(train[:3], s, seed=0)
    assert not np.array_equal(m1.means_, m3.means_)


def test_run_one_shape():
    res = bench.run(["Line"], n_jobs=1, k=2, step=50, max_iter=60)
    assert set(res) >= {"config", "rows", "aggregate", "reference", "baseline", "ratios", "fit_wall_s", "load"}
    (row,) = res["rows"]
    assert row["shape"] == "Line" and row["k"] == 2
    for key in ("train_rmse", "test_rmse", "train_edot", "test_edot", "test_dtw", "fit_cpu_s"):
        assert np.isfinite(row[key]) and row[key] >= 0
    assert res["aggregate"]["test_rmse"]["mean"] == row["test_rmse"]
    (brow,) = res["baseline"]["rows"]
    assert res["baseline"]["settings"] == bench.BASELINE
    assert res["ratios"]["vs_baseline"]["test_rmse"] == pytest.approx(row["test_rmse"] / brow["test_rmse"])
    assert res["ratios"]["vs_reference"]["test_rmse"] == pytest.approx(row["test_rmse"] / bench.REFERENCE["test_rmse"][0])
    assert "Line" in bench.format_table(res) and "baseline" in bench.format_table(res)
    table = bench.markdown_table(json.loads(json.dumps(res)))  # from the JSON, as the README's table is made
    lines = table.splitlines()
    assert len(lines) == 5 and all(line.count("|") == 9 for line in lines)
    assert f"{row['test_rmse']:.2f} ± 0.00" in lines[2] and f"{brow['test_rmse']:.2f} ± 0.00" in lines[3]
    assert "6.34 ± 6.71" in lines[4]
    assert bench.run(["Line"], n_jobs=1, baseline=False, k=2, step=50, max_iter=20)["baseline"] is None


def test_select_n_components_cv_one_shape():
    train = load_shape("Line")[:4]
    kw = dict(step=50, random_state=0, reg=1e-3, max_iter=40)
    k, table = bench.select_n_components_cv(train, range(2, 4), **kw)
    assert [r["k"] for r in table] == [2, 3]
    for r in table:
        assert len(r["fold_rmse"]) == 4 and np.isfinite(r["cv_rmse"]) and r["cv_rmse"] > 0
    assert k == min(table, key=lambda r: (r["cv_rmse"], r["k"]))["k"]
    k2, table2 = bench.select_n_components_cv(train, range(2, 4), **kw)
    assert k2 == k and [r["cv_rmse"] for r in table2] == [r["cv_rmse"] for r in table]
    with pytest.raises(ValueError, match="at least 2"):
        bench.select_n_components_cv(train[:1], range(2, 3))


def test_run_one_shape_k_cv():
    res = bench.run(["Line"], n_jobs=1, baseline=False, k="cv", step=50, cv_step=50, cv_k_range=(2, 4),
                    cv_model={"max_iter": 30}, max_iter=60)  # fmt: skip
    (row,) = res["rows"]
    assert np.isfinite(row["test_rmse"]) and row["k"] in (2, 3)
    assert res["config"]["k"] == "cv" and tuple(res["config"]["cv_k_range"]) == (2, 4)


def test_cli_one_shape_writes_the_figures_with_the_baseline(tmp_path, capsys):
    """What CI runs: the default settings on one shape, the JSON with the in-run baseline and the reference."""
    out = tmp_path / "lasa.json"
    assert main(["bench", "lasa", "--shape", "Line", "--n-jobs", "1", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["config"]["shapes"] == ["Line"] and doc["config"]["model"] == bench.DEFAULTS["model"]
    assert doc["baseline"]["settings"]["model"] == bench.BASELINE["model"]
    assert doc["reference"]["test_rmse"] == list(bench.REFERENCE["test_rmse"])
    for key in ("test_rmse", "test_edot", "test_dtw", "fit_cpu_s"):
        assert np.isfinite(doc["ratios"]["vs_baseline"][key])
    assert doc["fit_wall_s"] > 0 and doc["baseline"]["fit_wall_s"] > 0
