"""``summary.md``: every headline number of the paper beside ours, and which data it came from."""

from __future__ import annotations

from typing import Any

import numpy as np
import polars as pl

from carefulness.report.tables import CLASSIFIER_NAMES, SPLIT_NAMES, accuracy

#: Paper headline numbers quoted in summary.md (Duarte et al. 2020).
PAPER = {
    "table_i": "empty: 0.80 not careful / 0.20 careful; full: 0.07 not careful / 0.93 careful",
    "convergence": "20 to 40 steps",
    "fig2": "careful (full) reaches last longer and peak lower than not careful (empty)",
    "fig6": "confusion matrices of the training set (3 participants, red cup) and the test set (3 new participants, 2 new cups)",
}


def _p(p: float) -> str:
    """A p-value for a table: 2 significant digits, or an upper bound below 1e-4."""
    if not np.isfinite(p):
        return "n/a"
    return "< 1e-4" if p < 1e-4 else f"{p:.2g}"


def summary_markdown(
    *,
    synthetic: bool,
    data_source: str,
    n_trials: int,
    n_rejected: int,
    fig2: pl.DataFrame,
    pred: pl.DataFrame,
    table1: pl.DataFrame,
    outcomes: pl.DataFrame,
    anticipation_: pl.DataFrame,
    models: dict[str, Any],
    decisions: pl.DataFrame,
    calibration: pl.DataFrame | None = None,
) -> str:
    """Every headline number of the paper beside ours, and which data they came from."""
    L = ["# carefulness: summary", ""]
    if synthetic:
        L += ["> **All numbers below come from the SYNTHETIC demo cohort bundled in logs/ "
              "(virtual participants from `carefulness synth`), not from real captures.** "
              "They show the pipeline works; they are not evidence about people.", ""]
    L += [f"Data: {data_source}. Accepted trials: {n_trials}; rejected files: {n_rejected} "
          "(see ingest/rejected.tsv).", ""]
    L += ["## Fig. 2: duration and peak speed (handovers, all objects)", "",
          f"Paper: {PAPER['fig2']}.", "",
          "| measure | not careful: mean ± s.d. (n) | careful: mean ± s.d. (n) | Welch p |", "|---|---|---|---|"]
    for r in fig2.filter(pl.col("object") == "all").iter_rows(named=True):
        L.append(f"| {r['measure']} | {r['mean_not_careful']:.3f} ± {r['std_not_careful']:.3f} ({r['n_not_careful']}) | "
                 f"{r['mean_careful']:.3f} ± {r['std_careful']:.3f} ({r['n_careful']}) | {_p(r['welch_p'])} |")
    L += ["", "## Models (Fig. 4)", ""]
    for label, m in models.items():
        L.append(f"- {label}: SEDS, K = {m['n_components']}, objective {m['objective']}, "
                 f"{m['n_trials']} training trials, {m['n_samples']} samples")
    L += ["", "## Fig. 6: accuracy by classifier and split", "",
          "| classifier | training | test | pick and place |", "|---|---|---|---|"]
    for clf, name in CLASSIFIER_NAMES.items():
        cells = []
        for split in SPLIT_NAMES:
            ok, n = accuracy(pred, clf, split)  # a tie counts as wrong, as in confusion.md
            cells.append(f"{ok / n:.2f} ({ok}/{n})" if n else "n/a")
        L.append(f"| {name} | " + " | ".join(cells) + " |")
    L += ["", "## Table I: pick and place", "", f"Paper: {PAPER['table_i']}.", "",
          "| true | predicted | ours (count) | paper |", "|---|---|---|---|"]
    for r in table1.iter_rows(named=True):
        rate = "n/a" if r["rate"] is None else f"{r['rate']:.2f}"
        L.append(f"| {r['true']} | {r['predicted'].replace('_', ' ')} | {rate} ({r['count']}) | {r['paper_rate']:.2f} |")
    L += ["", "## Decision time", "", f"Paper: the belief converges in {PAPER['convergence']} (at 120 Hz: 0.17 to 0.33 s).", "",
          "| classifier | median decision step | median decision time [s] |", "|---|---|---|"]
    for r in decisions.iter_rows(named=True):
        L.append(f"| {CLASSIFIER_NAMES[r['classifier']]} | {r['median_step']:.0f} | {r['median_time_s']:.3f} |")
    if calibration is not None and calibration.height:
        L += ["", "## Calibration: Brier score of the final P(careful) (lower is better)", "",
              "| classifier | training | test | pick and place |", "|---|---|---|---|"]
        for clf, name in CLASSIFIER_NAMES.items():
            cells = []
            for split in SPLIT_NAMES:
                d = calibration.filter((pl.col("classifier") == clf) & (pl.col("split") == split))
                cells.append(f"{d['brier'][0]:.3f}" if d.height else "n/a")
            L.append(f"| {name} | " + " | ".join(cells) + " |")
    if anticipation_.height:
        L += ["", "## Anticipation (test set): accuracy from the motion observed so far", "",
              "| t [s] | " + " | ".join(CLASSIFIER_NAMES) + " |", "|---|" + "---|" * len(CLASSIFIER_NAMES)]
        d = anticipation_.filter((pl.col("split") == "test") & pl.col("t_s").is_in([0.1, 0.2, 0.3, 0.5, 0.8, 1.0]))
        for r in d.iter_rows(named=True):
            L.append(f"| {r['t_s']:.1f} | " + " | ".join(f"{r[c]:.2f}" for c in CLASSIFIER_NAMES) + " |")
    if outcomes.height:
        L += ["", "## Robot outcomes (what a decision costs)", "",
              "| cup | mode | trials | mean spilled | mean completion [s] | torque violations |", "|---|---|---|---|---|---|"]
        for r in outcomes.iter_rows(named=True):
            L.append(f"| {r['condition']} | {r['mode'].replace('_', ' ')} | {r['n_trials']} | "
                     f"{r['mean_spilled_fraction']:.3f} | {r['mean_completion_time_s']:.2f} | {r['torque_violations']} |")
    return "\n".join(L) + "\n"


