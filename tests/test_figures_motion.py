"""Fig. 2 statistics against numpy/scipy; Fig. 2 and Fig. 4 files, deterministic."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from scipy import stats

from carefulness.figures import motion as figures
from carefulness.ds import SEDS
from carefulness.trial import LABELS

NC, C = LABELS


@pytest.fixture(scope="module")
def summary() -> pl.DataFrame:
    rng = np.random.default_rng(7)
    rows = []
    spec = {  # object: (n empty, n full)
        "red-cup": (5, 4),
        "champagne": (3, 3),
        "mug": (1, 2),  # one empty trial: no std, no test
    }
    for obj, (ne, nf) in spec.items():
        for label, n, dur, speed in ((NC, ne, 0.8, 0.7), (C, nf, 1.4, 0.45)):
            for i in range(n):
                rows.append({
                    "participant": f"p0{i % 3 + 1}", "object": obj,
                    "condition": "empty" if label == NC else "full", "trial": str(i), "label": label,
                    "task": "handover", "synthetic": True,
                    "duration_s": float(dur + 0.1 * rng.normal()), "peak_speed": float(speed + 0.05 * rng.normal()),
                })
    return pl.DataFrame(rows)


def _expected(a: np.ndarray, b: np.ndarray) -> dict:
    return {
        "n_not_careful": len(a), "n_careful": len(b),
        "mean_not_careful": np.mean(a) if len(a) else math.nan,
        "mean_careful": np.mean(b) if len(b) else math.nan,
        "std_not_careful": np.std(a, ddof=1) if len(a) > 1 else math.nan,
        "std_careful": np.std(b, ddof=1) if len(b) > 1 else math.nan,
        "welch_p": stats.ttest_ind(a, b, equal_var=False).pvalue if len(a) > 1 and len(b) > 1 else math.nan,
    }


def test_fig2_statistics_against_numpy_scipy(summary: pl.DataFrame) -> None:
    table = figures.fig2_statistics(summary)
    assert table.columns == ["object", "measure", "n_not_careful", "mean_not_careful", "std_not_careful",
                             "n_careful", "mean_careful", "std_careful", "welch_p"]
    # "all" first, then the objects in sorted order; two measures each
    assert table["object"].to_list() == ["all", "all", "champagne", "champagne", "mug", "mug", "red-cup", "red-cup"]
    assert table["measure"].to_list() == ["duration_s", "peak_speed_m_s"] * 4
    for r in table.iter_rows(named=True):
        g = summary if r["object"] == "all" else summary.filter(pl.col("object") == r["object"])
        col = {"duration_s": "duration_s", "peak_speed_m_s": "peak_speed"}[r["measure"]]
        a = g.filter(pl.col("label") == NC)[col].to_numpy()
        b = g.filter(pl.col("label") == C)[col].to_numpy()
        for k, want in _expected(a, b).items():
            got = r[k]
            if isinstance(want, float) and math.isnan(want):
                assert math.isnan(got), (r["object"], r["measure"], k)
            else:
                assert got == pytest.approx(want, rel=1e-12), (r["object"], r["measure"], k)


def test_fig2_statistics_known_values() -> None:
    df = pl.DataFrame({
        "object": ["c"] * 6, "label": [NC] * 3 + [C] * 3,
        "duration_s": [1.0, 2.0, 3.0, 4.0, 6.0, 8.0], "peak_speed": [1.0, 1.1, 0.9, 2.0, 2.2, 1.8],
    })
    t = figures.fig2_statistics(df)
    dur = t.filter((pl.col("object") == "all") & (pl.col("measure") == "duration_s")).row(0, named=True)
    assert (dur["mean_not_careful"], dur["std_not_careful"]) == (2.0, 1.0)
    assert (dur["mean_careful"], dur["std_careful"]) == (6.0, 2.0)
    # Welch: t = -4 / sqrt(1/3 + 4/3), df = (5/3)^2 / ((1/3)^2/2 + (4/3)^2/2)
    tval = -4 / math.sqrt(5 / 3)
    dof = (5 / 3) ** 2 / ((1 / 9) / 2 + (16 / 9) / 2)
    assert dur["welch_p"] == pytest.approx(2 * stats.t.sf(abs(tval), dof), rel=1e-10)
    speed = t.filter((pl.col("object") == "c") & (pl.col("measure") == "peak_speed_m_s")).row(0, named=True)
    assert speed["std_not_careful"] == pytest.approx(0.1) and speed["std_careful"] == pytest.approx(0.2)
    assert speed["mean_careful"] == pytest.approx(2.0)


def test_fig2_statistics_one_label_only() -> None:
    df = pl.DataFrame({"object": ["c", "c"], "label": [C, C], "duration_s": [1.0, 2.0], "peak_speed": [0.5, 0.6]})
    r = figures.fig2_statistics(df).row(0, named=True)
    assert r["n_not_careful"] == 0 and math.isnan(r["mean_not_careful"]) and math.isnan(r["welch_p"])
    assert r["mean_careful"] == 1.5


def test_fig2_writes_png_svg_and_is_deterministic(summary: pl.DataFrame, tmp_path: Path) -> None:
    t1 = figures.fig2(summary, tmp_path / "a" / "fig2", True)
    t2 = figures.fig2(summary, tmp_path / "b" / "fig2", True)
    assert t1.equals(t2)
    for ext in ("png", "svg"):
        a, b = (tmp_path / d / f"fig2.{ext}" for d in ("a", "b"))
        assert a.is_file() and a.stat().st_size > 1000
        assert a.read_bytes() == b.read_bytes()
    assert (tmp_path / "a" / "fig2.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["fig2.png", "fig2.svg"]


def test_fig2_synthetic_mark_changes_output(summary: pl.DataFrame, tmp_path: Path) -> None:
    figures.fig2(summary, tmp_path / "real", False)
    figures.fig2(summary, tmp_path / "synth", True)
    assert (tmp_path / "real.png").read_bytes() != (tmp_path / "synth.png").read_bytes()


# --------------------------------------------------------------------------- fig4


def _reaches(label: str, n_trials: int, T: float, seed: int) -> list[dict]:
    """Minimum-jerk 1-D approaches x: x0 -> 0 (distance to target), xdot <= 0."""
    rng = np.random.default_rng(seed)
    rows = []
    for k in range(n_trials):
        x0 = rng.uniform(0.2, 0.3)
        s = np.linspace(0.0, 1.0, 40)
        x = x0 * (1 - (10 * s**3 - 15 * s**4 + 6 * s**5))
        xd = -x0 * (30 * s**2 - 60 * s**3 + 30 * s**4) / T + 0.002 * rng.normal(size=s.size)
        for i in range(s.size):
            rows.append({"participant": "p01", "object": "red-cup", "condition": "full" if label == C else "empty",
                         "trial": str(k), "label": label, "step": i, "x": float(x[i]), "xdot": float(xd[i])})
    return rows


@pytest.fixture(scope="module")
def fitted():
    steps = pl.DataFrame(_reaches(NC, 3, 0.8, 1) + _reaches(C, 3, 1.6, 2))
    models = {}
    for label in LABELS:
        d = steps.filter(pl.col("label") == label)
        X, V = d["x"].to_numpy()[:, None], d["xdot"].to_numpy()[:, None]
        models[label] = SEDS(n_components=2, objective="likelihood", max_iter=80, random_state=0).fit(X, V)
    return steps, models


def test_tiny_models_are_stable_and_differ(fitted) -> None:
    steps, models = fitted
    grid = np.linspace(0.01, 0.3, 20)[:, None]
    f = {label: models[label].predict(grid)[:, 0] for label in LABELS}
    for label in LABELS:
        assert np.all(f[label] < 0), label  # moves toward the target everywhere on (0, 0.3]
    # the careful demonstrations are twice as slow: so is their model at mid-range
    mid = slice(5, 15)
    assert np.mean(f[C][mid]) > np.mean(f[NC][mid])


def test_fig4_writes_png_svg_and_is_deterministic(fitted, tmp_path: Path) -> None:
    steps, models = fitted
    figures.fig4(steps, models, tmp_path / "a" / "fig4", True)
    figures.fig4(steps, models, tmp_path / "b" / "fig4", True)
    for ext in ("png", "svg"):
        a, b = (tmp_path / d / f"fig4.{ext}" for d in ("a", "b"))
        assert a.is_file() and a.stat().st_size > 1000
        assert a.read_bytes() == b.read_bytes(), f"fig4.{ext} differs between two writes"
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["fig4.png", "fig4.svg"]
