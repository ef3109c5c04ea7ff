"""Classifier reports on constructed predictions and replays: confusion, markdown, anticipation, groups, figures."""

from __future__ import annotations

import csv
import itertools
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from carefulness import report
from carefulness.plotting import SYNTHETIC_MARK
from carefulness.stages import prediction_schema
from carefulness.trial import LABELS

NC, C = LABELS  # not_careful, careful
TRUE_OF = {"empty": NC, "full": C}


def pred_row(participant, obj, condition, trial, classifier, predicted, *, split, task="handover",
             synthetic=False, decision_time=0.5, true=None):
    return {
        "participant": participant, "object": obj, "condition": condition, "trial": str(trial),
        "task": task, "synthetic": synthetic, "split": split,
        "true_label": true if true is not None else TRUE_OF.get(condition),
        "classifier": classifier, "predicted_label": predicted,
        "decision_step": int(decision_time * 120), "decision_time_s": float(decision_time),
        "p_careful": 0.9 if predicted == C else 0.1, "committed": None, "n_steps": 100, "duration_s": 0.8,
    }


def frame(rows) -> pl.DataFrame:
    return pl.DataFrame(rows, schema=prediction_schema())


@pytest.fixture()
def pred() -> pl.DataFrame:
    """Paper classifier, training split: empty 5 trials (3 right, 1 wrong, 1 tie), full 4 (all right).

    Test split: empty 2 (both wrong), full 2 (1 right, 1 wrong). LLR: all training trials right.
    A 'half' trial (no true label) and a pick-place trial are thrown in.
    """
    rows = []
    emp = [NC, NC, NC, C, None]
    for i, p in enumerate(emp):
        rows.append(pred_row("p01", "red-cup", "empty", i, "paper", p, split="train", decision_time=0.1 * (i + 1)))
        rows.append(pred_row("p01", "red-cup", "empty", i, "llr", NC, split="train"))
    for i in range(4):
        rows.append(pred_row("p02", "red-cup", "full", i, "paper", C, split="train", decision_time=1.0))
        rows.append(pred_row("p02", "red-cup", "full", i, "llr", C, split="train"))
    rows += [
        pred_row("p04", "mug", "empty", 0, "paper", C, split="test"),
        pred_row("p04", "mug", "empty", 1, "paper", C, split="test"),
        pred_row("p04", "mug", "full", 0, "paper", C, split="test"),
        pred_row("p05", "red-cup", "full", 1, "paper", NC, split="test"),
        pred_row("p05", "red-cup", "half", 0, "paper", C, split="test"),
        pred_row("p07", "blue-mug", "full", 0, "paper", C, split="pick-place", task="pick-place"),
    ]
    return frame(rows)


# --------------------------------------------------------------------------- confusion


def test_confusion_counts_and_rates(pred: pl.DataFrame) -> None:
    counts, rates = report.confusion(pred, "paper", "train")
    assert counts.tolist() == [[3, 1], [0, 4]]
    # Rates are over the row's trials, ties included in the denominator.
    np.testing.assert_allclose(rates, [[3 / 5, 1 / 5], [0.0, 1.0]])
    counts, rates = report.confusion(pred, "paper", "test")
    assert counts.tolist() == [[0, 2], [1, 1]]  # the 'half' trial counts nowhere
    np.testing.assert_allclose(rates, [[0.0, 1.0], [0.5, 0.5]])


def test_confusion_ties_excluded_from_columns(pred: pl.DataFrame) -> None:
    counts, rates = report.confusion(pred, "paper", "train")
    n_empty = pred.filter((pl.col("classifier") == "paper") & (pl.col("split") == "train")
                          & (pl.col("true_label") == NC)).height
    assert n_empty == 5
    assert counts[0].sum() == n_empty - 1  # the tie is in neither column
    assert rates[0].sum() == pytest.approx(0.8)


def test_confusion_empty_split_is_nan(pred: pl.DataFrame) -> None:
    counts, rates = report.confusion(pred, "baseline", "train")
    assert counts.sum() == 0
    assert np.isnan(rates).all()
    counts, rates = report.confusion(pred, "paper", "pick-place")
    assert counts.tolist() == [[0, 0], [0, 1]]
    assert np.isnan(rates[0]).all() and rates[1].tolist() == [0.0, 1.0]


def test_confusion_rows_long_format(pred: pl.DataFrame) -> None:
    rows = report.confusion_rows(pred)
    assert len(rows) == len(report.CLASSIFIER_NAMES) * len(report.SPLIT_NAMES) * 4
    keys = {(r["classifier"], r["split"], r["true_label"], r["predicted_label"]) for r in rows}
    assert len(keys) == len(rows)
    by = {(r["classifier"], r["split"], r["true_label"], r["predicted_label"]): r for r in rows}
    assert by[("paper", "train", NC, NC)] == {**by[("paper", "train", NC, NC)], "count": 3, "rate": 0.6}
    assert by[("paper", "train", NC, C)]["count"] == 1 and by[("paper", "train", NC, C)]["rate"] == 0.2
    assert by[("baseline", "test", C, C)]["rate"] is None  # no trials: no rate, not 0 and not NaN
    for r in rows:
        counts, _ = report.confusion(pred, r["classifier"], r["split"])
        assert r["count"] == counts[LABELS.index(r["true_label"]), LABELS.index(r["predicted_label"])]


def test_confusion_rows_write_as_csv(pred: pl.DataFrame, tmp_path: Path) -> None:
    out = tmp_path / "confusion.csv"
    report.write_csv(pl.DataFrame(report.confusion_rows(pred)), out)
    with out.open() as fh:
        got = list(csv.DictReader(fh))
    assert got[0]["classifier"] == "paper" and got[0]["count"] == "3" and float(got[0]["rate"]) == 0.6
    assert [r["rate"] for r in got if r["classifier"] == "baseline"] == [""] * 12


# --------------------------------------------------------------------------- markdown


def test_markdown_synthetic_line_only_when_synthetic(pred: pl.DataFrame) -> None:
    real = report.confusion_markdown(pred, False)
    synth = report.confusion_markdown(pred, True)
    assert "SYNTHETIC" not in real
    assert synth.count("SYNTHETIC") == 1
    assert synth.replace("**Data: the SYNTHETIC demo cohort, not real captures.**\n\n", "") == real


def test_markdown_sections_and_cells(pred: pl.DataFrame) -> None:
    md = report.confusion_markdown(pred, False)
    assert md.startswith("# Fig. 6")
    assert md.endswith("\n") and not md.endswith("\n\n\n")
    heads = [line for line in md.splitlines() if line.startswith("## ")]
    # paper: train, test, pick-place; llr: train. Nothing for the baseline (no predictions).
    assert len(heads) == 4
    assert all("prefix-feature" not in h for h in heads)
    assert "| empty (not careful) | 0.60 (3) | 0.20 (1) |" in md
    assert "| full (careful) | 0.00 (0) | 1.00 (4) |" in md
    llr = [h for h in heads if h.startswith("## sequential likelihood ratio: training set")]
    assert llr == ["## sequential likelihood ratio: training set (9 trials, accuracy 1.00)"]


def test_markdown_accuracy_counts_ties_as_trials(pred: pl.DataFrame) -> None:
    md = report.confusion_markdown(pred, False)
    # paper, training: 9 trials, 7 right (the tie is not right) -> 0.78
    assert "## paper Eq. 3 (belief adaptation): training set (9 trials, accuracy 0.78)" in md


def test_markdown_is_deterministic(pred: pl.DataFrame) -> None:
    shuffled = pred.sample(fraction=1.0, shuffle=True, seed=3)
    assert report.confusion_markdown(shuffled, True) == report.confusion_markdown(pred, True)


# --------------------------------------------------------------------------- anticipation


def replay_table(t, labels_by_clf) -> pl.DataFrame:
    t = np.asarray(t, float)
    cols = {"t": t, "b_careful": np.linspace(0.5, 0.9, t.size)}
    for clf in report.CLASSIFIER_NAMES:
        cols[f"label_{clf}"] = np.asarray(labels_by_clf.get(clf, labels_by_clf["paper"]), np.int8)
    return pl.DataFrame(cols)


@pytest.fixture()
def small_replays():
    """Train: empty trial A (4 steps) and full trial B (2 steps); test: full trial D (3 steps)."""
    A = ("p01", "red-cup", "empty", "1")
    B = ("p01", "red-cup", "full", "1")
    D = ("p04", "mug", "full", "1")
    replays = {
        A: replay_table([0.0, 0.1, 0.2, 0.3], {"paper": [-1, 1, 0, 0], "llr": [0, 0, 0, 0], "baseline": [1, 1, 1, 1]}),
        B: replay_table([0.0, 0.1], {"paper": [0, 1], "llr": [-1, -1], "baseline": [1, 1]}),
        D: replay_table([0.0, 0.1, 0.2], {"paper": [1, 1, 1], "llr": [0, 1, 1], "baseline": [0, 0, 0]}),
    }
    rows = []
    for key, split in ((A, "train"), (B, "train"), (D, "test")):
        for clf in report.CLASSIFIER_NAMES:
            rows.append(pred_row(*key, clf, None, split=split))
    # In the predictions but without a replay: ignored, not a crash.
    rows.append(pred_row("p09", "mug", "full", "9", "paper", C, split="test"))
    # A 'half' trial has a replay but no true label: left out.
    H = ("p04", "mug", "half", "1")
    replays[H] = replay_table([0.0, 0.1], {"paper": [1, 1]})
    rows.append(pred_row(*H, "paper", C, split="test"))
    return replays, frame(rows)


def test_anticipation_curve_by_hand(small_replays) -> None:
    replays, pred = small_replays
    curve = report.anticipation(replays, pred)
    assert curve.columns[:4] == ["split", "n_trials", "t_s", "n_still_moving"]
    assert set(curve.columns) == {"split", "n_trials", "t_s", "n_still_moving", *report.CLASSIFIER_NAMES}
    train = curve.filter(pl.col("split") == "train")
    assert train["t_s"].to_list() == [0.0, 0.1, 0.2, 0.3]
    assert train["n_trials"].to_list() == [2] * 4
    # B ends at step 1 (t=0.1); A at step 3 (t=0.3).
    assert train["n_still_moving"].to_list() == [2, 1, 1, 0]
    # paper: t=0 A tie (wrong), B 0 (wrong); t=0.1 A 1 wrong, B right; then A right, B keeps its final label.
    assert train["paper"].to_list() == [0.0, 0.5, 1.0, 1.0]
    # llr: A always right, B never decides (-1 counts as wrong)
    assert train["llr"].to_list() == [0.5] * 4
    # baseline: always careful -> B right, A wrong
    assert train["baseline"].to_list() == [0.5] * 4
    test = curve.filter(pl.col("split") == "test")
    assert test["n_trials"].to_list() == [1] * 3  # the half trial and the trial without replay are out
    assert test["llr"].to_list() == [0.0, 1.0, 1.0]
    assert test["paper"].to_list() == [1.0, 1.0, 1.0]
    assert test["baseline"].to_list() == [0.0, 0.0, 0.0]
    assert "pick-place" not in curve["split"].to_list()


def test_anticipation_uses_only_past_samples(small_replays) -> None:
    """The prediction at time t is the label at the last sample with time <= t."""
    replays, pred = small_replays
    key = ("p04", "mug", "full", "1")
    replays = dict(replays)
    replays[key] = replay_table([0.0, 0.15, 0.25], {"paper": [0, 1, 1]})
    curve = report.anticipation(replays, pred).filter(pl.col("split") == "test")
    assert curve["t_s"].to_list() == [0.0, 0.1, 0.2, 0.3]
    assert curve["paper"].to_list() == [0.0, 0.0, 1.0, 1.0]


def test_anticipation_empty() -> None:
    curve = report.anticipation({}, frame([]))
    assert curve.height == 0


def test_anticipation_figure_with_no_trials(tmp_path: Path) -> None:
    report.anticipation_figure(report.anticipation({}, frame([])), tmp_path / "a", False)
    assert (tmp_path / "a.png").is_file()


# --------------------------------------------------------------------------- group tables


def test_group_table_by_participant(pred: pl.DataFrame) -> None:
    g = report.group_table(pred, "participant")
    assert g.columns == ["participant", "split", "classifier", "n_trials", "accuracy", "median_decision_time_s"]
    assert g.sort(["participant", "split", "classifier"]).equals(g)
    rows = {(r["participant"], r["split"], r["classifier"]): r for r in g.iter_rows(named=True)}
    p02 = rows[("p02", "train", "paper")]
    assert (p02["n_trials"], p02["accuracy"], p02["median_decision_time_s"]) == (4, 1.0, 1.0)
    p04 = rows[("p04", "test", "paper")]
    assert (p04["n_trials"], p04["accuracy"]) == (3, pytest.approx(1 / 3, abs=1e-4))
    # the 'half' trial has no true label: p05 has one labelled trial
    assert rows[("p05", "test", "paper")]["n_trials"] == 1
    assert rows[("p05", "test", "paper")]["accuracy"] == 0.0
    assert rows[("p01", "train", "paper")]["median_decision_time_s"] == pytest.approx(0.3)
    assert rows[("p01", "train", "paper")]["n_trials"] == 5


def test_group_table_counts_tie_as_wrong(pred: pl.DataFrame) -> None:
    g = report.group_table(pred, "participant")
    r = g.filter((pl.col("participant") == "p01") & (pl.col("classifier") == "paper")).row(0, named=True)
    assert r["accuracy"] == pytest.approx(3 / 5)  # 3 right out of 5 trials, the tie is not right


def test_group_table_by_object(pred: pl.DataFrame) -> None:
    g = report.group_table(pred, "object")
    rows = {(r["object"], r["split"], r["classifier"]): r for r in g.iter_rows(named=True)}
    rc = rows[("red-cup", "test", "paper")]
    assert (rc["n_trials"], rc["accuracy"]) == (1, 0.0)
    assert rows[("red-cup", "train", "llr")]["n_trials"] == 9
    assert rows[("blue-mug", "pick-place", "paper")]["accuracy"] == 1.0
    total = g["n_trials"].sum()
    assert total == pred.filter(pl.col("true_label").is_in(list(LABELS))).height


# --------------------------------------------------------------------------- figures


def _write_all(pred, replays, out: Path, synthetic: bool) -> list[Path]:
    report.confusion_figure(pred, out / "fig6", synthetic)
    report.fig5(replays, pred, out / "fig5", synthetic)
    report.anticipation_figure(report.anticipation(replays, pred), out / "anticipation", synthetic)
    return [out / f"{stem}.{ext}" for stem, ext in itertools.product(("fig6", "fig5", "anticipation"), ("png", "svg"))]


def test_figures_png_svg_and_deterministic(small_replays, pred: pl.DataFrame, tmp_path: Path) -> None:
    replays, p = small_replays
    both = pl.concat([p, pred])
    a = _write_all(both, replays, tmp_path / "a", True)
    b = _write_all(both, replays, tmp_path / "b", True)
    for fa, fb in zip(a, b):
        assert fa.is_file() and fa.stat().st_size > 0
        data = fa.read_bytes()
        if fa.suffix == ".png":
            assert data.startswith(b"\x89PNG\r\n\x1a\n")
        else:
            assert b"<svg" in data[:2000] and data.rstrip().endswith(b"</svg>")
            assert b"<dc:date>" not in data  # no timestamp
        assert data == fb.read_bytes(), f"{fa.name} differs between two writes"
    # no temporaries left behind
    assert sorted(x.name for x in (tmp_path / "a").iterdir()) == sorted(f.name for f in a)


def test_synthetic_mark_changes_figure(small_replays, tmp_path: Path) -> None:
    replays, p = small_replays
    report.confusion_figure(p, tmp_path / "real", False)
    report.confusion_figure(p, tmp_path / "synth", True)
    assert (tmp_path / "real.png").read_bytes() != (tmp_path / "synth.png").read_bytes()
    # svg.fonttype=path: the text is drawn as paths, so compare sizes rather than grep the words
    assert (tmp_path / "synth.svg").stat().st_size > (tmp_path / "real.svg").stat().st_size
    assert SYNTHETIC_MARK  # the mark exists and is non-empty


def test_write_csv_fixed_precision(tmp_path: Path) -> None:
    out = tmp_path / "x.csv"
    report.write_csv(pl.DataFrame({"a": [1 / 3], "b": ["z"]}), out)
    assert out.read_text() == "a,b\n0.333333,z\n"


def test_outcome_table_matches_per_trial_records():
    """The outcome table is exactly the per-trial robot records, grouped."""
    import numpy as np
    import polars as pl

    from carefulness import report

    rng = np.random.default_rng(3)
    n = 40
    recs = pl.DataFrame(
        {
            "condition": rng.choice(["empty", "full"], n).tolist(),
            "mode": rng.choice(["careful", "not_careful"], n).tolist(),
            "spilled_fraction": rng.uniform(0, 0.3, n).round(3),
            "n_spilled": rng.integers(0, 4, n),
            "completion_time_s": rng.uniform(3, 5, n),
            "peak_cup_tilt_deg": rng.uniform(1, 40, n),
            "placed": rng.random(n) > 0.1,
            "n_fallbacks": rng.integers(0, 2, n),
            "torque_violations": np.zeros(n, dtype=np.int64),
        }
    )
    table = report.outcome_table(recs)
    assert table["n_trials"].sum() == n
    for row in table.iter_rows(named=True):
        g = recs.filter((pl.col("condition") == row["condition"]) & (pl.col("mode") == row["mode"]))
        assert row["n_trials"] == g.height
        assert row["mean_spilled_fraction"] == round(float(g["spilled_fraction"].mean()), 4)
        assert row["frac_trials_spilling"] == round(float((g["n_spilled"] > 0).mean()), 4)
        assert row["mean_completion_time_s"] == round(float(g["completion_time_s"].mean()), 4)
        assert row["qp_fallbacks"] == int(g["n_fallbacks"].sum())
    md = report.outcome_markdown(table, synthetic=True)
    assert "SYNTHETIC" in md and md.count("\n| ") == table.height + 1


def test_table_i_beside_the_paper():
    import polars as pl

    from carefulness import report
    from carefulness.stages import prediction_schema

    rows = []
    for i in range(10):
        for cond, true in (("empty", "not_careful"), ("full", "careful")):
            pred = true if i < 8 else ("careful" if true == "not_careful" else "not_careful")
            rows.append({"participant": "p07", "object": "mug", "condition": cond, "trial": str(i), "task": "pick-place",
                         "synthetic": False, "split": "pick-place", "true_label": true, "classifier": "paper",
                         "predicted_label": pred, "decision_step": 3, "decision_time_s": 0.025, "p_careful": 0.5,
                         "committed": None, "n_steps": 100, "duration_s": 0.8})
    frame, md = report.table_i(pl.DataFrame(rows, schema=prediction_schema()), "paper", synthetic=False)
    rates = {(r["true"], r["predicted"]): r["rate"] for r in frame.iter_rows(named=True)}
    assert rates[("empty (not careful)", "not_careful")] == 0.8
    assert rates[("full (careful)", "careful")] == 0.8
    assert "0.93" in md and "0.07" in md and "SYNTHETIC" not in md


def test_fig7_renders_offscreen(tmp_path):
    """Fig. 7 is a real offscreen MuJoCo rendering (EGL): not blank, same pixels twice."""
    import matplotlib.image as mpimg
    import numpy as np

    from carefulness import report

    report.render_setup(tmp_path / "a")
    report.render_setup(tmp_path / "b")
    img = mpimg.imread(tmp_path / "a.png")
    assert img.ndim == 3 and img.shape[0] > 200
    assert float(np.std(img[..., :3])) > 0.05  # a scene, not a blank frame
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_calibration_and_decision_tables():
    import polars as pl

    from carefulness import report
    from carefulness.stages import prediction_schema

    rows = []
    for i, (true, p, step) in enumerate([("careful", 0.9, 0), ("careful", 0.6, 10), ("not_careful", 0.2, 0),
                                          ("not_careful", 0.7, 30)]):
        rows.append({"participant": "p01", "object": "red-cup", "condition": "full" if true == "careful" else "empty",
                     "trial": str(i), "task": "handover", "synthetic": False, "split": "train", "true_label": true,
                     "classifier": "llr", "predicted_label": "careful" if p > 0.5 else "not_careful",
                     "decision_step": step, "decision_time_s": step / 120, "p_careful": p, "committed": True,
                     "n_steps": 120, "duration_s": 1.0})
    pred = pl.DataFrame(rows, schema=prediction_schema())
    scores, rel = report.calibration_table(pred)
    expected = ((0.9 - 1) ** 2 + (0.6 - 1) ** 2 + 0.2**2 + 0.7**2) / 4
    assert abs(scores["brier"][0] - round(expected, 4)) < 1e-9
    assert scores["mean_p_careful_when_full"][0] == 0.75
    assert rel["n"].sum() == 4
    dec = report.decision_table(pred)
    assert dec["frac_decided_at_first_step"][0] == 0.5
    assert dec["decision_step_median"][0] == 5.0
