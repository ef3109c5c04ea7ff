"""The report's tables from the predictions (one row per trial and classifier) and the robot outcomes.

``predictions`` (columns :data:`carefulness.schema.PREDICTIONS`) is the table
every classifier table is computed from. Functions take loaded polars frames
and return frames or Markdown text; numbers are rounded so reports are
byte-identical across runs. No file I/O here.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import polars as pl

from carefulness.belief import BatchResult, anticipation_curve, brier_score, reliability_table
from carefulness.trial import LABELS

CLASSIFIER_NAMES = {
    "paper": "paper Eq. 3 (belief adaptation)",
    "llr": "sequential likelihood ratio",
    "baseline": "prefix-feature logistic regression",
}


SPLIT_NAMES = {"train": "training set", "test": "test set", "pick-place": "pick and place"}


ROW_NAMES = {"not_careful": "empty (not careful)", "careful": "full (careful)"}


def confusion(pred: pl.DataFrame, classifier: str, split: str) -> tuple[np.ndarray, np.ndarray]:
    """Counts (2, 2) and row-normalised rates (2, 2): rows true, columns predicted (LABELS order).

    A trial whose prediction is a tie counts in neither column (its row sum is
    then below the row's trial count; the counts show it).
    """
    d = pred.filter((pl.col("classifier") == classifier) & (pl.col("split") == split))
    counts = np.zeros((2, 2), dtype=np.int64)
    for true, p in d.select("true_label", "predicted_label").iter_rows():
        if true in LABELS and p in LABELS:
            counts[LABELS.index(true), LABELS.index(p)] += 1
    n_true = np.array([(d["true_label"] == lb).sum() for lb in LABELS], dtype=np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        rates = counts / np.where(n_true[:, None] > 0, n_true[:, None], np.nan)
    return counts, rates


def accuracy(pred: pl.DataFrame, classifier: str, split: str) -> tuple[int, int]:
    """(correct, trials) of one classifier on one split's labelled trials; a tie (no label) counts as wrong."""
    d = pred.filter(
        (pl.col("classifier") == classifier) & (pl.col("split") == split) & pl.col("true_label").is_in(list(LABELS))
    )
    return int((d["predicted_label"] == d["true_label"]).sum()), d.height


def confusion_rows(pred: pl.DataFrame) -> list[dict[str, Any]]:
    """Every (classifier, split) confusion matrix as long-format rows."""
    rows = []
    for clf in CLASSIFIER_NAMES:
        for split in SPLIT_NAMES:
            counts, rates = confusion(pred, clf, split)
            for i, true in enumerate(LABELS):
                for j, p in enumerate(LABELS):
                    rows.append(
                        {
                            "classifier": clf,
                            "split": split,
                            "true_label": true,
                            "predicted_label": p,
                            "count": int(counts[i, j]),
                            "rate": round(float(rates[i, j]), 4) if np.isfinite(rates[i, j]) else None,
                        }
                    )
    return rows


def confusion_markdown(pred: pl.DataFrame, synthetic: bool, paper: dict[str, Any] | None = None) -> str:
    """Markdown: one row-normalised confusion matrix (with counts) per classifier and split."""
    out = ["# Fig. 6: confusion matrices", ""]
    if synthetic:
        out += ["**Data: the SYNTHETIC demo cohort, not real captures.**", ""]
    out += ["Rows: true condition; columns: predicted label; each cell: rate (count).", ""]
    for clf, cname in CLASSIFIER_NAMES.items():
        for split, sname in SPLIT_NAMES.items():
            counts, rates = confusion(pred, clf, split)
            ok, n = accuracy(pred, clf, split)
            if n == 0:
                continue
            acc = ok / n  # a tie counts as wrong
            out.append(f"## {cname}: {sname} ({n} trials, accuracy {acc:.2f})")
            out.append("")
            out.append("| true \\ predicted | not careful | careful |")
            out.append("|---|---|---|")
            for i, true in enumerate(LABELS):
                cells = [f"{rates[i, j]:.2f} ({counts[i, j]})" for j in range(2)]
                out.append(f"| {ROW_NAMES[true]} | {cells[0]} | {cells[1]} |")
            out.append("")
    return "\n".join(out) + "\n"


def anticipation(replays: dict[tuple[str, str, str, str], pl.DataFrame], pred: pl.DataFrame, step_s: float = 0.1) -> pl.DataFrame:
    """Accuracy against observed time since onset, every classifier, per split.

    Uses :func:`carefulness.belief.anticipation_curve` on the per-step labels
    stored in the replays. Returns a polars frame: split, t_s, n_trials,
    n_still_moving and one accuracy column per classifier.
    """

    pp = pred.filter(pl.col("classifier") == "paper")
    out = []
    for split in SPLIT_NAMES:
        keys = sorted(
            (r["participant"], r["object"], r["condition"], r["trial"])
            for r in pp.filter((pl.col("split") == split) & pl.col("true_label").is_in(list(LABELS))).iter_rows(named=True)
        )
        keys = [k for k in keys if k in replays]
        if not keys:
            continue
        lens = np.array([replays[k].height for k in keys], dtype=np.int64)
        tmax = int(lens.max())
        TT = np.full((len(keys), tmax), np.nan)
        mask = np.zeros((len(keys), tmax), dtype=bool)
        for i, k in enumerate(keys):
            TT[i, : lens[i]] = replays[k]["t"].to_numpy()
            mask[i, : lens[i]] = True
        results = {}
        for clf in CLASSIFIER_NAMES:
            lab = np.full((len(keys), tmax), -1, dtype=np.int8)
            for i, k in enumerate(keys):
                lab[i, : lens[i]] = replays[k][f"label_{clf}"].to_numpy()
            zeros = np.zeros(len(keys))
            results[clf] = BatchResult(
                classifier=clf, labels=LABELS, lengths=lens, mask=mask, time=TT,
                proba=np.zeros((len(keys), tmax, 2)), label=lab,
                final_label=lab[np.arange(len(keys)), lens - 1].astype(np.int64),
                final_proba=np.zeros((len(keys), 2)), decision_step=zeros.astype(np.int64), decision_time=zeros,
            )
        label_of = {(r["participant"], r["object"], r["condition"], r["trial"]): r["true_label"]
                    for r in pp.iter_rows(named=True)}
        truth = [label_of[k] for k in keys]
        curve = anticipation_curve(results, truth, step_s=step_s)
        for row in curve.rows():
            out.append({"split": split, "n_trials": len(keys), **row})
    frame = pl.DataFrame(out)
    if frame.height:
        frame = frame.with_columns(pl.col("t_s").round(3), *(pl.col(c).round(4) for c in CLASSIFIER_NAMES))
    return frame


def group_table(pred: pl.DataFrame, by: str) -> pl.DataFrame:
    """Accuracy, trials and median decision time per ``by`` (participant or object), classifier and split."""
    d = pred.filter(pl.col("true_label").is_in(list(LABELS)))
    return (
        d.group_by([by, "split", "classifier"])
        .agg(
            pl.len().alias("n_trials"),
            # eq_missing: a tie (no predicted label) counts as wrong, not as missing.
            pl.col("predicted_label").eq_missing(pl.col("true_label")).mean().round(4).alias("accuracy"),
            pl.col("decision_time_s").median().round(4).alias("median_decision_time_s"),
        )
        .sort([by, "split", "classifier"])
    )


#: Paper Table I (pick and place, 4 new participants, a new cup, 10 trials per condition).
PAPER_TABLE_I = {("not_careful", "not_careful"): 0.80, ("not_careful", "careful"): 0.20,
                 ("careful", "not_careful"): 0.07, ("careful", "careful"): 0.93}


def table_i(pred: pl.DataFrame, classifier: str, synthetic: bool) -> tuple[pl.DataFrame, str]:
    """Table I: the pick-and-place confusion matrix beside the paper's figures (CSV frame, Markdown)."""
    counts, rates = confusion(pred, classifier, "pick-place")
    rows = []
    for i, true in enumerate(LABELS):
        for j, p in enumerate(LABELS):
            rows.append({"true": ROW_NAMES[true], "predicted": p, "count": int(counts[i, j]),
                         "rate": round(float(rates[i, j]), 4) if np.isfinite(rates[i, j]) else None,
                         "paper_rate": PAPER_TABLE_I[(true, p)]})
    md = ["# Table I: pick and place", ""]
    if synthetic:
        md += ["**Data: the SYNTHETIC demo cohort, not real captures.**", ""]
    md += [f"Classifier: {CLASSIFIER_NAMES[classifier]}. Rows true condition, columns predicted; "
           "ours: rate (count) | paper.", "",
           "| true \\ predicted | not careful | careful |", "|---|---|---|"]
    for i, true in enumerate(LABELS):
        cells = [f"{rates[i, j]:.2f} ({counts[i, j]}) \\| {PAPER_TABLE_I[(true, LABELS[j])]:.2f}" for j in range(2)]
        md.append(f"| {ROW_NAMES[true]} | {cells[0]} | {cells[1]} |")
    return pl.DataFrame(rows), "\n".join(md) + "\n"


def outcome_table(outcomes: pl.DataFrame) -> pl.DataFrame:
    """Spill and completion time by true condition and the robot's mode: what a wrong decision costs."""
    return (
        outcomes.group_by(["condition", "mode"])
        .agg(
            pl.len().alias("n_trials"),
            pl.col("spilled_fraction").mean().round(4).alias("mean_spilled_fraction"),
            (pl.col("n_spilled") > 0).mean().round(4).alias("frac_trials_spilling"),
            pl.col("completion_time_s").mean().round(4).alias("mean_completion_time_s"),
            pl.col("peak_cup_tilt_deg").mean().round(3).alias("mean_peak_cup_tilt_deg"),
            pl.col("placed").mean().round(4).alias("frac_placed"),
            pl.col("n_fallbacks").sum().alias("qp_fallbacks"),
            pl.col("torque_violations").sum().alias("torque_violations"),
        )
        .sort(["condition", "mode"])
    )


def outcome_markdown(table: pl.DataFrame, synthetic: bool) -> str:
    md = ["# Robot outcomes: what each decision costs", ""]
    if synthetic:
        md += ["**Data: the SYNTHETIC demo cohort, not real captures.**", ""]
    md += ["| cup | robot mode | trials | mean spilled fraction | trials spilling | mean completion [s] | "
           "mean peak tilt [deg] | placed | QP fallbacks | torque violations |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in table.iter_rows(named=True):
        md.append(
            f"| {r['condition']} | {r['mode'].replace('_', ' ')} | {r['n_trials']} | {r['mean_spilled_fraction']:.3f} | "
            f"{r['frac_trials_spilling']:.2f} | {r['mean_completion_time_s']:.2f} | {r['mean_peak_cup_tilt_deg']:.1f} | "
            f"{r['frac_placed']:.2f} | {r['qp_fallbacks']} | {r['torque_violations']} |"
        )
    return "\n".join(md) + "\n"


def calibration_table(pred: pl.DataFrame, n_bins: int = 5) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Brier score of the final P(careful) per classifier and split, and a reliability table.

    For the paper's classifier the "probability" is its final belief b_careful.
    Returns (scores, reliability) polars frames.
    """

    scores, rel = [], []
    for clf in CLASSIFIER_NAMES:
        for split in SPLIT_NAMES:
            d = pred.filter((pl.col("classifier") == clf) & (pl.col("split") == split)
                            & pl.col("true_label").is_in(list(LABELS)))
            if d.height == 0:
                continue
            p = d["p_careful"].to_numpy()
            y = d["true_label"].to_list()
            scores.append({"classifier": clf, "split": split, "n_trials": d.height,
                           "brier": round(brier_score(p, y), 4),
                           "mean_p_careful_when_full": round(float(p[np.array(y) == "careful"].mean()), 4)
                           if "careful" in y else None,
                           "mean_p_careful_when_empty": round(float(p[np.array(y) == "not_careful"].mean()), 4)
                           if "not_careful" in y else None})
            for row in reliability_table(p, y, n_bins=n_bins):
                rel.append({"classifier": clf, "split": split,
                            **{k: (round(float(v), 4) if isinstance(v, float) and np.isfinite(v) else
                                   (None if isinstance(v, float) else v)) for k, v in row.items()}})
    return pl.DataFrame(scores), pl.DataFrame(rel)


def decision_table(pred: pl.DataFrame) -> pl.DataFrame:
    """How early each classifier commits: decision step and time quantiles per classifier and split."""
    d = pred.filter(pl.col("true_label").is_in(list(LABELS)))
    return (
        d.group_by(["classifier", "split"])
        .agg(
            pl.len().alias("n_trials"),
            (pl.col("decision_step") == 0).mean().round(4).alias("frac_decided_at_first_step"),
            (pl.col("decision_step") < 5).mean().round(4).alias("frac_decided_within_5_steps"),
            pl.col("decision_step").quantile(0.25, "nearest").alias("decision_step_p25"),
            pl.col("decision_step").median().alias("decision_step_median"),
            pl.col("decision_step").quantile(0.75, "nearest").alias("decision_step_p75"),
            pl.col("decision_time_s").median().round(4).alias("decision_time_median_s"),
            (pl.col("decision_time_s") / pl.col("duration_s")).median().round(4).alias("decision_at_fraction_of_motion"),
        )
        .sort(["classifier", "split"])
    )


