"""Figures of the classifiers: Fig. 5 (belief over time), Fig. 6 (confusion matrices) and the anticipation curve.

Each function takes loaded data (the predictions frame, per-trial replay
frames, the anticipation table) and a path stem, and writes ``<stem>.png``
and ``<stem>.svg`` (deterministic bytes, see :mod:`carefulness.figures.style`).
"""

from __future__ import annotations

from pathlib import Path
import numpy as np
import polars as pl

from carefulness.figures.style import COLORS, NAMES, mark_synthetic, pyplot, save
from carefulness.report.tables import CLASSIFIER_NAMES, MAIN_CLASSIFIERS, SPLIT_NAMES, confusion
from carefulness.trial import LABELS

__all__ = ["CLASSIFIER_STYLE", "anticipation_figure", "confusion_figure", "fig5"]

#: Colour and line style of each classifier in every figure (one colour per classifier).
CLASSIFIER_STYLE: dict[str, tuple[str, str]] = {
    "paper": ("#2ca02c", "-"),
    "llr": ("#9467bd", "-"),
    "baseline": ("#8c564b", "-"),
    "transfer": ("#d62728", "-"),
    "majority": ("0.55", ":"),
    "elapsed_threshold": ("#17becf", "--"),
    "peak_speed_threshold": ("#bcbd22", "--"),
}


def confusion_figure(pred: pl.DataFrame, stem: str | Path, synthetic: bool) -> None:
    """Fig. 6: a grid of confusion matrices, classifiers x sets (causal replay, label at the motion's end)."""
    plt = pyplot()
    splits = list(SPLIT_NAMES)
    clfs = list(MAIN_CLASSIFIERS)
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
                ax.set_ylabel(CLASSIFIER_NAMES[clf].replace(", ", ",\n"), fontsize=7)
    fig.suptitle("Fig. 6: confusion matrices, causal replay (rows true, columns predicted; rate and count)",
                 fontsize=9)
    fig.tight_layout()
    mark_synthetic(fig, synthetic)
    save(fig, stem)


def fig5(replays: dict[tuple[str, str, str, str], pl.DataFrame], pred: pl.DataFrame, stem: str | Path, synthetic: bool) -> None:
    """Fig. 5: the paper classifier's belief b_careful over time for every trial.

    The causal replay of the paper's fold: time from the recording's start.
    Panels: rows = set (training, test, pick and place), columns = true
    condition. Misclassified trials are drawn in red with a cross at the end.
    """
    plt = pyplot()
    splits = [s_ for s_ in SPLIT_NAMES if s_ != "lopo"]
    fig, axes = plt.subplots(len(splits), 2, figsize=(8.0, 2.2 * len(splits)), sharex=True, sharey=True)
    pp = pred.filter((pl.col("classifier") == "paper") & (pl.col("fold") == "paper") & (pl.col("mode") == "causal"))
    info = {
        (r["participant"], r["object"], r["condition"], r["trial"]): r for r in pp.iter_rows(named=True)
    }
    n_wrong = {s: 0 for s in splits}
    dev = max([float(np.nanmax(np.abs(g["b_careful"].to_numpy() - 0.5))) for g in replays.values()] or [0.5])
    half = min(0.52, max(0.02, 1.1 * dev))  # zoom on the beliefs' range: Eq. 3 may stay near 0.5
    for key in sorted(replays):
        r = info.get(key)
        if r is None or r["true_label"] not in LABELS:
            continue
        split = r["split"]
        ax = axes[splits.index(split), LABELS.index(r["true_label"])]
        g = replays[key]
        wrong = r["predicted_label"] != r["true_label"]
        n_wrong[split] += int(wrong)
        live = g["b_careful"].is_not_nan().to_numpy()
        t = g["t"].to_numpy()[live]
        b = g["b_careful"].to_numpy()[live]
        if b.size == 0:
            continue
        ax.plot(t, b, color="#d62728" if wrong else COLORS[r["true_label"]], lw=1.1 if wrong else 0.6,
                alpha=0.95 if wrong else 0.45, zorder=3 if wrong else 2)
        if wrong:
            ax.plot(t[-1], b[-1], "x", color="#d62728", ms=5, zorder=4)
    for i, split in enumerate(splits):
        for j, label in enumerate(LABELS):
            ax = axes[i, j]
            ax.axhline(0.5, color="0.6", lw=0.5, ls=":")
            ax.set_ylim(0.5 - half, 0.5 + half)
            if i == 0:
                ax.set_title(f"true: {NAMES[label]}", fontsize=9)
            if j == 0:
                ax.set_ylabel(f"{SPLIT_NAMES[split]}\nb_careful", fontsize=8)
            if i == len(splits) - 1:
                ax.set_xlabel("time from the recording's start [s]")
        axes[i, 1].text(0.98, 0.04, f"misclassified: {n_wrong[split]} (red)", transform=axes[i, 1].transAxes,
                        ha="right", fontsize=7, color="#d62728")
    fig.suptitle("Fig. 5: belief in 'careful' over time, every trial (paper Eq. 3); "
                 f"y axis 0.5 ± {half:.2f}", fontsize=9)
    fig.tight_layout()
    mark_synthetic(fig, synthetic)
    save(fig, stem)


def anticipation_figure(curve: pl.DataFrame, stem: str | Path, synthetic: bool) -> None:
    """Anticipation: balanced accuracy from the motion observed so far, causal replay, per set and classifier."""
    plt = pyplot()
    sets = [("paper", "test", "paper's split: test set"), ("lopo", "lopo", "leave-one-participant-out"),
            ("paper", "pick-place", "pick and place (paper's fold)")]
    c = curve.filter(pl.col("mode") == "causal") if curve.height else curve
    present = [s_ for s_ in sets if c.height and c.filter((pl.col("fold") == s_[0]) & (pl.col("set") == s_[1])).height]
    fig, axes = plt.subplots(1, max(1, len(present)), figsize=(3.3 * max(1, len(present)), 3.2), sharey=True,
                             squeeze=False)
    if not present:
        axes[0, 0].text(0.5, 0.5, "no trials", ha="center", va="center")
        axes[0, 0].axis("off")
    for ax, (fold, split, title) in zip(axes[0], present):
        d = c.filter((pl.col("fold") == fold) & (pl.col("set") == split))
        for clf, name in CLASSIFIER_NAMES.items():
            e = d.filter(pl.col("classifier") == clf).sort("t_s")
            if e.height == 0:
                continue
            color, ls = CLASSIFIER_STYLE[clf]
            ax.plot(e["t_s"].to_numpy(), e["balanced_accuracy"].to_numpy(), color=color, ls=ls, lw=1.2, label=name)
        ax.axhline(0.5, color="0.7", lw=0.5, ls=":")
        ax.axvline(0.5, color="0.8", lw=0.5)
        ax.set_ylim(0, 1.02)
        n = int(d["n_trials"].max()) if d.height else 0
        ax.set_title(f"{title} ({n} trials)", fontsize=8)
        ax.set_xlabel("time observed since the recording's start [s]")
    if present:
        axes[0, 0].set_ylabel("balanced accuracy")
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=4, frameon=False, fontsize=7, bbox_to_anchor=(0.5, -0.02))
    fig.suptitle("Anticipation (causal replay): balanced accuracy of the prediction from the motion observed so far",
                 fontsize=9)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    mark_synthetic(fig, synthetic)
    save(fig, stem)
