"""Reports from the per-trial predictions and replays: Fig. 5, Fig. 6, anticipation, tables.

``predictions`` (one row per trial and classifier, see
:func:`carefulness.stages.prediction_schema`) is the table every other report
is computed from. Functions take loaded frames and write files atomically;
numbers are rounded in text outputs so reports are byte-identical across runs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from carefulness import atomic
from carefulness.plotting import COLORS, NAMES, mark_synthetic, pyplot, save
from carefulness.trial import LABELS

CLASSIFIER_NAMES = {
    "paper": "paper Eq. 3 (belief adaptation)",
    "llr": "sequential likelihood ratio",
    "baseline": "prefix-feature logistic regression",
}
SPLIT_NAMES = {"train": "training set", "test": "test set", "pick-place": "pick and place"}
ROW_NAMES = {"not_careful": "empty (not careful)", "careful": "full (careful)"}


def confusion(pred: Any, classifier: str, split: str) -> tuple[np.ndarray, np.ndarray]:
    """Counts (2, 2) and row-normalised rates (2, 2): rows true, columns predicted (LABELS order).

    A trial whose prediction is a tie counts in neither column (its row sum is
    then below the row's trial count; the counts show it).
    """
    import polars as pl

    d = pred.filter((pl.col("classifier") == classifier) & (pl.col("split") == split))
    counts = np.zeros((2, 2), dtype=np.int64)
    for true, p in d.select("true_label", "predicted_label").iter_rows():
        if true in LABELS and p in LABELS:
            counts[LABELS.index(true), LABELS.index(p)] += 1
    n_true = np.array([(d["true_label"] == lb).sum() for lb in LABELS], dtype=np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        rates = counts / np.where(n_true[:, None] > 0, n_true[:, None], np.nan)
    return counts, rates


def confusion_rows(pred: Any) -> list[dict[str, Any]]:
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


def confusion_markdown(pred: Any, synthetic: bool, paper: dict[str, Any] | None = None) -> str:
    """Markdown: one row-normalised confusion matrix (with counts) per classifier and split."""
    out = ["# Fig. 6: confusion matrices", ""]
    if synthetic:
        out += ["**Data: the SYNTHETIC demo cohort, not real captures.**", ""]
    out += ["Rows: true condition; columns: predicted label; each cell: rate (count).", ""]
    for clf, cname in CLASSIFIER_NAMES.items():
        for split, sname in SPLIT_NAMES.items():
            counts, rates = confusion(pred, clf, split)
            if counts.sum() == 0:
                continue
            acc = np.trace(counts) / max(1, counts.sum())
            out.append(f"## {cname}: {sname} ({int(counts.sum())} trials, accuracy {acc:.2f})")
            out.append("")
            out.append("| true \\ predicted | not careful | careful |")
            out.append("|---|---|---|")
            for i, true in enumerate(LABELS):
                cells = [f"{rates[i, j]:.2f} ({counts[i, j]})" for j in range(2)]
                out.append(f"| {ROW_NAMES[true]} | {cells[0]} | {cells[1]} |")
            out.append("")
    return "\n".join(out) + "\n"


def confusion_figure(pred: Any, stem: str | Path, synthetic: bool) -> None:
    """Fig. 6: a grid of confusion matrices, classifiers x splits."""
    plt = pyplot()
    splits = list(SPLIT_NAMES)
    clfs = list(CLASSIFIER_NAMES)
    fig, axes = plt.subplots(len(clfs), len(splits), figsize=(2.6 * len(splits), 2.4 * len(clfs)))
    for r, clf in enumerate(clfs):
        for c, split in enumerate(splits):
            ax = axes[r, c]
            counts, rates = confusion(pred, clf, split)
            ax.imshow(np.nan_to_num(rates), vmin=0, vmax=1, cmap="Blues")
            for i in range(2):
                for j in range(2):
                    v = rates[i, j]
                    txt = "n/a" if not np.isfinite(v) else f"{v:.2f}\n({counts[i, j]})"
                    ax.text(j, i, txt, ha="center", va="center", fontsize=8,
                            color="white" if np.isfinite(v) and v > 0.6 else "black")
            ax.set_xticks([0, 1], ["not careful", "careful"], fontsize=7)
            ax.set_yticks([0, 1], ["empty", "full"], fontsize=7)
            ax.spines[:].set_visible(False)
            if r == 0:
                ax.set_title(SPLIT_NAMES[split], fontsize=9)
            if c == 0:
                ax.set_ylabel(CLASSIFIER_NAMES[clf], fontsize=7)
    fig.suptitle("Fig. 6: confusion matrices (rows true, columns predicted; rate and count)", fontsize=9)
    fig.tight_layout()
    mark_synthetic(fig, synthetic)
    save(fig, stem)


def fig5(replays: dict[tuple[str, str, str, str], Any], pred: Any, stem: str | Path, synthetic: bool) -> None:
    """Fig. 5: the paper classifier's belief b_careful over time for every trial.

    Panels: rows = split (training, test, pick and place), columns = true
    condition. Misclassified trials are drawn in red with a cross at the end.
    """
    import polars as pl

    plt = pyplot()
    splits = list(SPLIT_NAMES)
    fig, axes = plt.subplots(len(splits), 2, figsize=(8.0, 2.2 * len(splits)), sharex=True, sharey=True)
    pp = pred.filter(pl.col("classifier") == "paper")
    info = {
        (r["participant"], r["object"], r["condition"], r["trial"]): r for r in pp.iter_rows(named=True)
    }
    n_wrong = {s: 0 for s in splits}
    for key in sorted(replays):
        r = info.get(key)
        if r is None or r["true_label"] not in LABELS:
            continue
        split = r["split"]
        ax = axes[splits.index(split), LABELS.index(r["true_label"])]
        g = replays[key]
        wrong = r["predicted_label"] != r["true_label"]
        n_wrong[split] += int(wrong)
        t = g["t"].to_numpy()
        b = g["b_careful"].to_numpy()
        ax.plot(t, b, color="#d62728" if wrong else COLORS[r["true_label"]], lw=1.1 if wrong else 0.6,
                alpha=0.95 if wrong else 0.45, zorder=3 if wrong else 2)
        if wrong:
            ax.plot(t[-1], b[-1], "x", color="#d62728", ms=5, zorder=4)
    for i, split in enumerate(splits):
        for j, label in enumerate(LABELS):
            ax = axes[i, j]
            ax.axhline(0.5, color="0.6", lw=0.5, ls=":")
            ax.set_ylim(-0.03, 1.03)
            if i == 0:
                ax.set_title(f"true: {NAMES[label]}", fontsize=9)
            if j == 0:
                ax.set_ylabel(f"{SPLIT_NAMES[split]}\nb_careful", fontsize=8)
            if i == len(splits) - 1:
                ax.set_xlabel("time from motion onset [s]")
        axes[i, 1].text(0.98, 0.04, f"misclassified: {n_wrong[split]} (red)", transform=axes[i, 1].transAxes,
                        ha="right", fontsize=7, color="#d62728")
    fig.suptitle("Fig. 5: belief in 'careful' over time, every trial (paper Eq. 3)", fontsize=9)
    fig.tight_layout()
    mark_synthetic(fig, synthetic)
    save(fig, stem)


def anticipation(replays: dict[tuple[str, str, str, str], Any], pred: Any, step_s: float = 0.1) -> Any:
    """Accuracy against observed time since onset, every classifier, per split.

    Uses :func:`carefulness.belief.anticipation_curve` on the per-step labels
    stored in the replays. Returns a polars frame: split, t_s, n_trials,
    n_still_moving and one accuracy column per classifier.
    """
    import polars as pl

    from carefulness.belief import BatchResult, anticipation_curve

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
        truth = [{"empty": "not_careful", "full": "careful"}[k[2]] for k in keys]
        curve = anticipation_curve(results, truth, step_s=step_s)
        for row in curve.rows():
            out.append({"split": split, "n_trials": len(keys), **row})
    frame = pl.DataFrame(out)
    if frame.height:
        frame = frame.with_columns(pl.col("t_s").round(3), *(pl.col(c).round(4) for c in CLASSIFIER_NAMES))
    return frame


def anticipation_figure(curve: Any, stem: str | Path, synthetic: bool) -> None:
    """The anticipation curve: accuracy vs time observed since onset, per split."""
    import polars as pl

    plt = pyplot()
    splits = [s for s in SPLIT_NAMES if curve.height and (curve["split"] == s).any()]
    fig, axes = plt.subplots(1, len(splits), figsize=(3.0 * len(splits), 2.8), sharey=True, squeeze=False)
    styles = {"paper": ("#2ca02c", "-"), "llr": ("#9467bd", "-"), "baseline": ("0.4", "--")}
    for ax, split in zip(axes[0], splits):
        d = curve.filter(pl.col("split") == split)
        for clf, (color, ls) in styles.items():
            ax.plot(d["t_s"].to_numpy(), d[clf].to_numpy(), color=color, ls=ls, label=CLASSIFIER_NAMES[clf])
        ax.axhline(0.5, color="0.7", lw=0.5, ls=":")
        ax.set_ylim(0, 1.02)
        ax.set_title(f"{SPLIT_NAMES[split]} ({int(d['n_trials'][0])} trials)", fontsize=9)
        ax.set_xlabel("time observed since onset [s]")
    axes[0, 0].set_ylabel("accuracy")
    axes[0, -1].legend(frameon=False, fontsize=7, loc="lower right")
    fig.suptitle("Anticipation: accuracy from the motion observed so far", fontsize=9)
    fig.tight_layout()
    mark_synthetic(fig, synthetic)
    save(fig, stem)


def group_table(pred: Any, by: str) -> Any:
    """Accuracy, trials and median decision time per ``by`` (participant or object), classifier and split."""
    import polars as pl

    d = pred.filter(pl.col("true_label").is_in(list(LABELS)))
    return (
        d.group_by([by, "split", "classifier"])
        .agg(
            pl.len().alias("n_trials"),
            (pl.col("predicted_label") == pl.col("true_label")).mean().round(4).alias("accuracy"),
            pl.col("decision_time_s").median().round(4).alias("median_decision_time_s"),
        )
        .sort([by, "split", "classifier"])
    )


def write_csv(frame: Any, path: str | Path) -> None:
    """CSV atomically, floats with fixed precision."""
    with atomic.atomic_path(path) as tmp:
        frame.write_csv(tmp, float_precision=6)


def write_text(path: str | Path, text: str) -> None:
    atomic.write_text(path, text)
