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

from carefulness.belief import brier_score, reliability_table
from carefulness.trial import LABELS

#: Every classifier's name in reports, in report order.
CLASSIFIER_NAMES = {
    "paper": "paper Eq. 3 (belief adaptation)",
    "llr": "sequential likelihood ratio",
    "baseline": "1-D prefix-feature logistic regression",
    "transfer": "3-D prefix features, calibrated per participant",
    "majority": "majority class",
    "elapsed_threshold": "recording length so far (threshold)",
    "peak_speed_threshold": "peak speed so far (threshold)",
}
#: The classifiers of the confusion matrices and Fig. 5 / Fig. 6 (the models' and the transfer classifier).
MAIN_CLASSIFIERS = ("paper", "llr", "baseline", "transfer")

#: Sets of the paper's fold, and the leave-one-participant-out set.
SPLIT_NAMES = {"train": "training set", "test": "test set", "pick-place": "pick and place",
               "lopo": "leave-one-participant-out"}


ROW_NAMES = {"not_careful": "empty (not careful)", "careful": "full (careful)"}


def _fold_of(split: str) -> str:
    """The fold a set is reported from: leave-one-participant-out for ``lopo``, else the paper's."""
    return "lopo" if split == "lopo" else "paper"


def select(pred: pl.DataFrame, classifier: str, split: str, mode: str = "causal") -> pl.DataFrame:
    """One classifier's rows on one set (from its fold, :func:`_fold_of`) in one mode."""
    return pred.filter((pl.col("classifier") == classifier) & (pl.col("split") == split)
                       & (pl.col("fold") == _fold_of(split)) & (pl.col("mode") == mode))


def confusion(pred: pl.DataFrame, classifier: str, split: str, mode: str = "causal") -> tuple[np.ndarray, np.ndarray]:
    """Counts (2, 2) and row-normalised rates (2, 2): rows true, columns predicted (LABELS order).

    The label after the motion's last step. A trial whose prediction is a tie
    counts in neither column (its row sum is then below the row's trial
    count; the counts show it).
    """
    d = select(pred, classifier, split, mode)
    counts = np.zeros((2, 2), dtype=np.int64)
    for true, p in d.select("true_label", "predicted_label").iter_rows():
        if true in LABELS and p in LABELS:
            counts[LABELS.index(true), LABELS.index(p)] += 1
    n_true = np.array([(d["true_label"] == lb).sum() for lb in LABELS], dtype=np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        rates = counts / np.where(n_true[:, None] > 0, n_true[:, None], np.nan)
    return counts, rates


def accuracy(pred: pl.DataFrame, classifier: str, split: str, mode: str = "causal") -> tuple[int, int]:
    """(correct, trials) of one classifier on one set's labelled trials; a tie (no label) counts as wrong."""
    d = select(pred, classifier, split, mode).filter(pl.col("true_label").is_in(list(LABELS)))
    return int((d["predicted_label"] == d["true_label"]).sum()), d.height


def confusion_rows(pred: pl.DataFrame) -> list[dict[str, Any]]:
    """Every (classifier, split) confusion matrix as long-format rows."""
    rows = []
    for clf in MAIN_CLASSIFIERS:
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
    out += ["Causal replay: the label after the motion's last step. Rows: true condition; columns: predicted "
            "label; each cell: rate (count). Training, test and pick and place: the paper's split; "
            "leave-one-participant-out: every handover trial, by models and classifiers that never saw its participant.",
            ""]
    for clf in MAIN_CLASSIFIERS:
        cname = CLASSIFIER_NAMES[clf]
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


#: Paper Table I (pick and place, 4 new participants, a new cup, 10 trials per condition).
PAPER_TABLE_I = {("not_careful", "not_careful"): 0.80, ("not_careful", "careful"): 0.20,
                 ("careful", "not_careful"): 0.07, ("careful", "careful"): 0.93}


def table_i(pred: pl.DataFrame, classifier: str, synthetic: bool) -> tuple[pl.DataFrame, str]:
    """Table I: the pick-and-place confusion matrix beside the paper's figures (CSV frame, Markdown).

    The paper's fold, causal replay, the label after the motion's last step.
    """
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
    md += [f"Classifier: {CLASSIFIER_NAMES[classifier]}, causal replay, the label after the motion's last step. "
           "Rows true condition, columns predicted; ours: rate (count) | paper.", "",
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
            (pl.col("env_contact_steps") > 0).sum().alias("trials_touching_furniture"),
        )
        .sort(["condition", "mode"])
    )


def outcome_markdown(table: pl.DataFrame, synthetic: bool) -> str:
    md = ["# Robot outcomes: what each decision costs", ""]
    if synthetic:
        md += ["**Data: the SYNTHETIC demo cohort, not real captures.**", ""]
    md += ["| cup | robot mode | trials | mean spilled fraction | trials spilling | mean completion [s] | "
           "mean peak tilt [deg] | placed | QP fallbacks | torque violations | robot touched the furniture |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in table.iter_rows(named=True):
        md.append(
            f"| {r['condition']} | {r['mode'].replace('_', ' ')} | {r['n_trials']} | {r['mean_spilled_fraction']:.3f} | "
            f"{r['frac_trials_spilling']:.2f} | {r['mean_completion_time_s']:.2f} | {r['mean_peak_cup_tilt_deg']:.1f} | "
            f"{r['frac_placed']:.2f} | {r['qp_fallbacks']} | {r['torque_violations']} | {r['trials_touching_furniture']} |"
        )
    return "\n".join(md) + "\n"


def calibration_table(pred: pl.DataFrame, n_bins: int = 5) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Brier score of the final P(careful) per classifier, set and mode, and a reliability table.

    For the paper's classifier the "probability" is its final belief b_careful.
    Returns (scores, reliability) polars frames.
    """
    scores, rel = [], []
    for clf in CLASSIFIER_NAMES:
        for split in SPLIT_NAMES:
            for mode in ("causal", "offline"):
                d = select(pred, clf, split, mode).filter(pl.col("true_label").is_in(list(LABELS)))
                if d.height == 0:
                    continue
                p = d["p_careful"].to_numpy()
                y = d["true_label"].to_list()
                scores.append({"classifier": clf, "split": split, "mode": mode, "n_trials": d.height,
                               "brier": round(brier_score(p, y), 4),
                               "mean_p_careful_when_full": round(float(p[np.array(y) == "careful"].mean()), 4)
                               if "careful" in y else None,
                               "mean_p_careful_when_empty": round(float(p[np.array(y) == "not_careful"].mean()), 4)
                               if "not_careful" in y else None})
                for row in reliability_table(p, y, n_bins=n_bins):
                    rel.append({"classifier": clf, "split": split, "mode": mode,
                                **{k: (round(float(v), 4) if isinstance(v, float) and np.isfinite(v) else
                                       (None if isinstance(v, float) else v)) for k, v in row.items()}})
    return pl.DataFrame(scores), pl.DataFrame(rel)


def decision_table(pred: pl.DataFrame) -> pl.DataFrame:
    """When each classifier commits, per fold, mode, classifier and set: share decided, and when.

    Causal decisions are announced at the step the commitment rule fires;
    ``lock_in_*`` is the hindsight step after which the label never changes
    (what an offline analysis would call the decision).
    """
    d = pred.filter(pl.col("true_label").is_in(list(LABELS)))
    return (
        d.group_by(["fold", "mode", "classifier", "split"])
        .agg(
            pl.len().alias("n_trials"),
            pl.col("decided").mean().round(4).alias("share_decided"),
            (pl.col("decision_step") == pl.col("first_step")).fill_null(False).mean().round(4)
            .alias("share_decided_at_first_step"),
            pl.col("decision_time_s").median().round(4).alias("decision_time_median_s"),
            (pl.col("decision_time_s") / pl.col("motion_s")).median().round(4).alias("decision_at_fraction_of_motion"),
            (pl.col("decision_label") == pl.col("true_label")).fill_null(False).mean().round(4)
            .alias("share_decided_and_right"),
            (pl.col("lock_in_step") == pl.col("first_step")).mean().round(4).alias("share_locked_in_at_first_step"),
            pl.col("lock_in_time_s").median().round(4).alias("lock_in_time_median_s"),
        )
        .sort(["fold", "mode", "classifier", "split"])
    )
