"""Tests of carefulness.report.reality: AUCs, LOPO threshold classifiers and the table beside real captures."""

from __future__ import annotations

import math

import numpy as np
import polars as pl
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from carefulness.io.tables import polars_schema
from carefulness.report.reality import (
    N_REAL,
    REAL_CONDITIONS,
    REAL_CUTS,
    auc,
    lopo_threshold_accuracy,
    lopo_threshold_predictions,
    reality_markdown,
    reality_table,
)
from carefulness.schema import SUMMARY, names


def test_auc_by_hand() -> None:
    v = np.array([1.0, 2.0, 3.0, 3.0])
    full = np.array([False, False, True, True])
    assert auc(v, full) == 1.0 and auc(-v, full) == 0.0
    assert auc(np.array([1.0, 1.0]), np.array([True, False])) == 0.5  # a tie counts half
    groups = np.array(["a", "b", "a", "b"])
    # within participant only: (3 vs 1) in a, (3 vs 2) in b
    assert auc(np.array([1.0, 5.0, 3.0, 3.0]), full, groups) == 0.5
    assert auc(np.array([1.0, 5.0, 3.0, 3.0]), full) == 0.5
    assert math.isnan(auc(v, np.zeros(4, bool)))


@given(st.lists(st.floats(-10, 10), min_size=4, max_size=30), st.integers(0, 2**16))
@settings(max_examples=50, deadline=None)
def test_auc_is_mann_whitney(values: list[float], seed: int) -> None:
    from scipy.stats import mannwhitneyu

    v = np.array(values)
    full = np.random.default_rng(seed).random(v.size) < 0.5
    if full.all() or not full.any():
        full[0] = not full[0]
    u = mannwhitneyu(v[full], v[~full]).statistic
    assert auc(v, full) == pytest.approx(u / (full.sum() * (~full).sum()))


def test_lopo_threshold_uses_only_the_other_participants() -> None:
    # full trials higher for a, b and d, lower for c: held out, c is read the wrong way round
    low, high = [1.0, 1.1, 1.2], [2.0, 2.1, 2.2]
    v = np.array([*low, *high] * 2 + [*high, *low] + [*low, *high]) + np.repeat([0.0, 0.01, 0.02, 0.03], 6)
    full = np.array(([False] * 3 + [True] * 3) * 4)
    groups = np.repeat(["a", "b", "c", "d"], 6)
    pred = lopo_threshold_predictions(v, full, groups)
    assert (pred[groups == "c"] != full[groups == "c"]).all()  # c, held out, is read the wrong way round
    assert (pred[groups == "a"] == full[groups == "a"]).all()
    assert lopo_threshold_accuracy(v, full, groups) == pytest.approx(np.mean([np.mean(pred[full] == 1),
                                                                               np.mean(pred[~full] == 0)]))
    assert lopo_threshold_accuracy(v[groups != "c"], full[groups != "c"], groups[groups != "c"]) == 1.0
    assert math.isnan(lopo_threshold_accuracy(v, full, np.array(["a"] * 6)))


def _summary(n_per: int = 6, seed: int = 0) -> pl.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for p in ("p01", "p02", "p03"):
        for cond, label, slow in (("empty", "not_careful", 1.0), ("full", "careful", 1.3), ("half", None, 1.1)):
            for k in range(n_per):
                row = {c: None for c in names(SUMMARY)}
                row.update(participant=p, object="red-cup", condition=cond, trial=str(k), label=label,
                           task="handover", synthetic=True, n_steps=80, duration_s=0.6 * slow,
                           peak_speed=0.43 / slow * math.exp(rng.normal(0, 0.2)), path_length=0.13,
                           reach_distance=0.12, onset_time_s=0.0, started_mid_reach=True, ended_mid_reach=False,
                           ran_on=k % 3 == 0, n_episodes=1, n_glitches=0, n_frozen=0, n_interpolated=0,
                           recording_length_s=1.1 * slow * math.exp(rng.normal(0, 0.3)), first_speed=0.35 / slow,
                           mean_speed=0.2 / slow, peak_deceleration=1.2 / slow, z_excursion=0.06 * slow,
                           straight_reach=0.12, path_chord=1.02, started_moving=k > 0, peak_early=True,
                           still_moving=k % 4 == 0, moves_away=k % 3 == 0, second_movement=k % 3 == 0,
                           fastest_late=False)
                rows.append(row)
    return pl.DataFrame(rows, schema=polars_schema(SUMMARY))


def test_reality_table_rows_and_ranges() -> None:
    table = reality_table(_summary())
    assert table.height == len(REAL_CUTS) + 4 * len(REAL_CONDITIONS) + 2
    assert set(table["n_trials"].unique()) >= {36}  # half and pick-place trials do not count
    cut = table.filter(pl.col("figure").str.starts_with("already moving")).row(0, named=True)
    assert cut["real"] == round(76 / N_REAL, 4) and cut["ours"] == round(5 / 6, 4)
    assert cut["range_lo"] < cut["real"] <= cut["range_hi"] and not cut["inside"]  # Wilson interval of 76/77
    z = table.filter(pl.col("figure") == "vertical (z) excursion, full").row(0, named=True)
    assert (z["unit"], z["real"], z["ours"]) == ("cm", 9.5, pytest.approx(7.8, abs=1e-9))
    assert z["range_lo"] == pytest.approx(9.5 * math.exp(-0.2), abs=1e-4) and z["inside"]
    a = table.filter(pl.col("figure") == "peak approach speed, AUC pooled").row(0, named=True)
    assert a["ours"] < 0.5 and (a["range_lo"], a["range_hi"]) == (pytest.approx(0.22), pytest.approx(0.42))
    md = reality_markdown(table, synthetic=True)
    assert "| already moving at the first sample (> 0.05 m/s) |  | 99 % | 83 % | 93 % to 100 % | **no** |" in md
    assert md.count("\n|") == table.height + 2
    assert f"of {table.height} figures inside the real range." in md
