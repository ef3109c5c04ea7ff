"""``summary.md``: every headline number of the paper beside ours, and which data it came from.

The first section is the one that matters for people: how each classifier
does on participants it never saw (leave-one-participant-out) and on the
paper's split, causal (what a robot knows at each step) and offline (the
hindsight analysis) side by side, at the end of the motion and early
(correct and decided within ``early_s`` of the recording's start), each with
its 95 % bootstrap interval. :func:`headline_block` is also what the README's
results block is made of. No file I/O here.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import polars as pl

from carefulness.report.tables import CLASSIFIER_NAMES, MAIN_CLASSIFIERS, SPLIT_NAMES, accuracy

__all__ = ["HEADLINE_BEGIN", "HEADLINE_END", "PAPER", "headline_block", "summary_markdown"]

#: Paper headline numbers quoted in summary.md (Duarte et al. 2020).
PAPER = {
    "table_i": "empty: 0.80 not careful / 0.20 careful; full: 0.07 not careful / 0.93 careful",
    "convergence": "20 to 40 steps",
    "fig2": "careful (full) reaches last longer and peak lower than not careful (empty)",
    "fig6": "confusion matrices of the training set (3 participants, red cup) and the test set (3 new participants, 2 new cups)",
}

#: Markers around the headline block (in summary.md and in the README).
HEADLINE_BEGIN = "<!-- headline:begin (generated from results/report/summary.md; do not edit by hand) -->"
HEADLINE_END = "<!-- headline:end -->"


def _p(p: float) -> str:
    """A p-value for a table: 2 significant digits, or an upper bound below 1e-4."""
    if not np.isfinite(p):
        return "n/a"
    return "< 1e-4" if p < 1e-4 else f"{p:.2g}"


def _ci(r: dict[str, Any] | None, key: str, lo: str, hi: str) -> str:
    if r is None or r.get(key) is None or not np.isfinite(r[key]):
        return "n/a"
    return f"{r[key]:.2f} [{r[lo]:.2f}, {r[hi]:.2f}]"


def headline_block(headline: pl.DataFrame, early_s: float, synthetic: bool) -> str:
    """The headline tables: balanced accuracy at the end and early, LOPO and paper test, causal beside offline."""
    L = [HEADLINE_BEGIN, ""]
    if synthetic:
        L += ["On the bundled **synthetic** demo cohort (not real captures). "]
    L += [f"Balanced accuracy [95 % bootstrap interval, participants then trials] at the end of the motion, and "
          f"the balanced share of trials correct *and decided* within {early_s:g} s of the recording's start. "
          "Causal: what a robot watching the motion knows at each step (the default). Offline: the hindsight "
          "analysis (the trial's own final point as the target, centred filters, the whole recording to find the "
          "reach; early counted from the reach's onset).", ""]
    for fold, split, title in (("lopo", "lopo", "Leave-one-participant-out (every handover trial, by models and "
                                "classifiers that never saw its participant)"),
                               ("paper", "test", "The paper's split: test set (new participants and new cups)")):
        d = headline.filter((pl.col("fold") == fold) & (pl.col("set") == split)) if headline.height else headline
        if d.height == 0:
            continue
        n = int(d["n_trials"].max())
        k = int(d["n_participants"].max())
        L += [f"**{title}**: {n} trials, {k} participants.", "",
              "| classifier | end, causal | end, offline | early, causal | early, offline |",
              "|---|---|---|---|---|"]
        for clf, name in CLASSIFIER_NAMES.items():
            rows = {m: next(iter(d.filter((pl.col("classifier") == clf) & (pl.col("mode") == m))
                                 .iter_rows(named=True)), None) for m in ("causal", "offline")}
            if rows["causal"] is None and rows["offline"] is None:
                continue
            L.append(f"| {name} | {_ci(rows['causal'], 'balanced_accuracy_end', 'end_lo', 'end_hi')} | "
                     f"{_ci(rows['offline'], 'balanced_accuracy_end', 'end_lo', 'end_hi')} | "
                     f"{_ci(rows['causal'], 'correct_decided_early', 'early_lo', 'early_hi')} | "
                     f"{_ci(rows['offline'], 'correct_decided_early', 'early_lo', 'early_hi')} |")
        L.append("")
    L.append(HEADLINE_END)
    return "\n".join(L) + "\n"


def summary_markdown(
    *,
    synthetic: bool,
    data_source: str,
    n_trials: int,
    n_rejected: int,
    unlabelled: list[str],
    fig2: pl.DataFrame,
    pred: pl.DataFrame,
    headline: pl.DataFrame,
    hyperparameters: pl.DataFrame,
    table1: pl.DataFrame,
    outcomes: pl.DataFrame,
    anticipation_: pl.DataFrame,
    models: dict[str, Any],
    decisions: pl.DataFrame,
    early_s: float,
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
    if unlabelled:
        L += [f"Trials of conditions without a label (replayed, never trained on or scored): {len(unlabelled)}: "
              + ", ".join(f"`{u}`" for u in unlabelled) + ".", ""]
    L += ["## How the classifiers do on people", "", headline_block(headline, early_s, synthetic)]
    if hyperparameters.height:
        set_not_chosen = [v for v in hyperparameters["set_not_chosen"].to_list() if v] \
            if "set_not_chosen" in hyperparameters.columns else []
        L += ["## Settings selected inside the workflow", "",
              "Per fold, by leave-one-participant-out over the fold's training participants only "
              "(`results/folds/<fold>/selection.json`; every inner score in `report/selection.csv`). "
              + (f"Set by the config, not chosen (a grid of one value): {set_not_chosen[0]}."
                 if set_not_chosen else ""), "",
              "| fold | objective | K | eps | paper commit | LLR commit | baseline C | baseline commit | "
              "transfer C | calibration | transfer commit |", "|---|---|---|---|---|---|---|---|---|---|---|"]
        untrained = hyperparameters.filter(pl.col("untrained").is_not_null()) \
            if "untrained" in hyperparameters.columns else hyperparameters.clear()
        for r in hyperparameters.iter_rows(named=True):
            if r.get("untrained") is not None:
                continue
            L.append(f"| {r['fold']} | {r['objective']} | {r['n_components']} | {r['eps']:g} | {r['paper_commit']:g} | "
                     f"{r['llr_commit']:g} | {r['baseline_C']:g} | {r['baseline_commit']:g} | {r['transfer_C']:g} | "
                     f"{r['transfer_calibration']} | {r['transfer_commit']:g} |")
        L.append("")
        if untrained.height:
            L += ["Folds not trained (their trials have no prediction from them; the scores leave them out): "
                  + "; ".join(f"`{r['fold']}`: {r['untrained']}" for r in untrained.iter_rows(named=True)) + ".", ""]
    L += ["## Fig. 2: duration and peak speed (handovers, all objects)", "",
          f"Paper: {PAPER['fig2']}.", "",
          "| measure | not careful: mean ± s.d. (n) | careful: mean ± s.d. (n) | Welch p |", "|---|---|---|---|"]
    for r in fig2.filter(pl.col("object") == "all").iter_rows(named=True):
        L.append(f"| {r['measure']} | {r['mean_not_careful']:.3f} ± {r['std_not_careful']:.3f} ({r['n_not_careful']}) | "
                 f"{r['mean_careful']:.3f} ± {r['std_careful']:.3f} ({r['n_careful']}) | {_p(r['welch_p'])} |")
    L += ["", "## Models (Fig. 4, the paper's fold)", ""]
    for label, m in models.items():
        L.append(f"- {label}: SEDS, K = {m['n_components']}, objective {m['objective']}, "
                 f"{m['n_trials']} training trials, {m['n_samples']} samples")
    L += ["", "## Fig. 6: accuracy by classifier and set (causal replay, label at the motion's end)", "",
          "| classifier | " + " | ".join(SPLIT_NAMES.values()) + " |", "|---|" + "---|" * len(SPLIT_NAMES)]
    for clf in MAIN_CLASSIFIERS:
        cells = []
        for split in SPLIT_NAMES:
            ok, n = accuracy(pred, clf, split)  # a tie counts as wrong, as in confusion.md
            cells.append(f"{ok / n:.2f} ({ok}/{n})" if n else "n/a")
        L.append(f"| {CLASSIFIER_NAMES[clf]} | " + " | ".join(cells) + " |")
    L += ["", "## Table I: pick and place", "", f"Paper: {PAPER['table_i']}.", "",
          "| true | predicted | ours (count) | paper |", "|---|---|---|---|"]
    for r in table1.iter_rows(named=True):
        rate = "n/a" if r["rate"] is None else f"{r['rate']:.2f}"
        L.append(f"| {r['true']} | {r['predicted'].replace('_', ' ')} | {rate} ({r['count']}) | {r['paper_rate']:.2f} |")
    L += ["", "## When the classifiers commit (causal replay)", "",
          f"Paper: the belief converges in {PAPER['convergence']} (at 120 Hz: 0.17 to 0.33 s). A decision is "
          "announced at the first step the commitment rule fires; undecided trials leave the robot careful.", "",
          "| classifier | set | decided | median decision time [s] | decided at the first step | decided and right |",
          "|---|---|---|---|---|---|"]
    for r in decisions.filter(pl.col("mode") == "causal").iter_rows(named=True):
        if r["split"] not in ("test", "lopo") or r["fold"] != ("lopo" if r["split"] == "lopo" else "paper"):
            continue
        t = "n/a" if r["decision_time_median_s"] is None else f"{r['decision_time_median_s']:.3f}"
        L.append(f"| {CLASSIFIER_NAMES.get(r['classifier'], r['classifier'])} | {SPLIT_NAMES[r['split']]} | "
                 f"{r['share_decided']:.2f} | {t} | {r['share_decided_at_first_step']:.2f} | "
                 f"{r['share_decided_and_right']:.2f} |")
    if calibration is not None and calibration.height:
        c = calibration.filter(pl.col("mode") == "causal")
        L += ["", "## Calibration: Brier score of the final P(careful), causal (lower is better)", "",
              "| classifier | " + " | ".join(SPLIT_NAMES.values()) + " |", "|---|" + "---|" * len(SPLIT_NAMES)]
        for clf, name in CLASSIFIER_NAMES.items():
            cells = []
            for split in SPLIT_NAMES:
                d = c.filter((pl.col("classifier") == clf) & (pl.col("split") == split))
                cells.append(f"{d['brier'][0]:.3f}" if d.height else "n/a")
            L.append(f"| {name} | " + " | ".join(cells) + " |")
    if anticipation_.height:
        times = [0.1, 0.2, 0.3, 0.5, 0.8, 1.0]
        d = anticipation_.filter((pl.col("fold") == "lopo") & (pl.col("set") == "lopo") & (pl.col("mode") == "causal")
                                 & pl.col("t_s").is_in(times))
        if d.height:
            L += ["", "## Anticipation, leave-one-participant-out, causal: balanced accuracy from the motion "
                  "observed so far", "",
                  "| classifier | " + " | ".join(f"{t:g} s" for t in times) + " |", "|---|" + "---|" * len(times)]
            for clf, name in CLASSIFIER_NAMES.items():
                e = d.filter(pl.col("classifier") == clf)
                if e.height:
                    by_t = {round(r["t_s"], 3): r["balanced_accuracy"] for r in e.iter_rows(named=True)}
                    L.append(f"| {name} | " + " | ".join(f"{by_t[t]:.2f}" if t in by_t else "n/a" for t in times) + " |")
    if outcomes.height:
        L += ["", "## Robot outcomes (what a decision costs)", "",
              "| cup | mode | trials | mean spilled | mean completion [s] | torque violations |", "|---|---|---|---|---|---|"]
        for r in outcomes.iter_rows(named=True):
            L.append(f"| {r['condition']} | {r['mode'].replace('_', ' ')} | {r['n_trials']} | "
                     f"{r['mean_spilled_fraction']:.3f} | {r['mean_completion_time_s']:.2f} | {r['torque_violations']} |")
    return "\n".join(L) + "\n"
