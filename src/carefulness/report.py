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
from carefulness.trial import CONDITION_LABELS, LABELS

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
    import polars as pl

    out = ["# Fig. 6: confusion matrices", ""]
    if synthetic:
        out += ["**Data: the SYNTHETIC demo cohort, not real captures.**", ""]
    out += ["Rows: true condition; columns: predicted label; each cell: rate (count).", ""]
    for clf, cname in CLASSIFIER_NAMES.items():
        for split, sname in SPLIT_NAMES.items():
            counts, rates = confusion(pred, clf, split)
            n = pred.filter(
                (pl.col("classifier") == clf) & (pl.col("split") == split) & pl.col("true_label").is_in(list(LABELS))
            ).height
            if n == 0:
                continue
            acc = np.trace(counts) / n  # a tie counts as wrong
            out.append(f"## {cname}: {sname} ({n} trials, accuracy {acc:.2f})")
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
            ax.set_ylim(0.5 - half, 0.5 + half)
            if i == 0:
                ax.set_title(f"true: {NAMES[label]}", fontsize=9)
            if j == 0:
                ax.set_ylabel(f"{SPLIT_NAMES[split]}\nb_careful", fontsize=8)
            if i == len(splits) - 1:
                ax.set_xlabel("time from motion onset [s]")
        axes[i, 1].text(0.98, 0.04, f"misclassified: {n_wrong[split]} (red)", transform=axes[i, 1].transAxes,
                        ha="right", fontsize=7, color="#d62728")
    fig.suptitle("Fig. 5: belief in 'careful' over time, every trial (paper Eq. 3); "
                 f"y axis 0.5 ± {half:.2f}", fontsize=9)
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
        truth = [CONDITION_LABELS[k[2]] for k in keys]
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
    fig, axes = plt.subplots(1, max(1, len(splits)), figsize=(3.0 * max(1, len(splits)), 2.8), sharey=True,
                             squeeze=False)
    if not splits:
        axes[0, 0].text(0.5, 0.5, "no trials", ha="center", va="center")
        axes[0, 0].axis("off")
    styles = {"paper": ("#2ca02c", "-"), "llr": ("#9467bd", "-"), "baseline": ("0.4", "--")}
    for ax, split in zip(axes[0], splits):
        d = curve.filter(pl.col("split") == split)
        for clf, (color, ls) in styles.items():
            ax.plot(d["t_s"].to_numpy(), d[clf].to_numpy(), color=color, ls=ls, label=CLASSIFIER_NAMES[clf])
        ax.axhline(0.5, color="0.7", lw=0.5, ls=":")
        ax.set_ylim(0, 1.02)
        ax.set_title(f"{SPLIT_NAMES[split]} ({int(d['n_trials'][0])} trials)", fontsize=9)
        ax.set_xlabel("time observed since onset [s]")
    if splits:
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
            # eq_missing: a tie (no predicted label) counts as wrong, not as missing.
            pl.col("predicted_label").eq_missing(pl.col("true_label")).mean().round(4).alias("accuracy"),
            pl.col("decision_time_s").median().round(4).alias("median_decision_time_s"),
        )
        .sort([by, "split", "classifier"])
    )


def write_csv(frame: Any, path: str | Path, float_precision: int = 6) -> None:
    """CSV atomically, floats with fixed precision."""
    with atomic.atomic_path(path) as tmp:
        frame.write_csv(tmp, float_precision=float_precision)


def write_text(path: str | Path, text: str) -> None:
    atomic.write_text(path, text)


#: Paper Table I (pick and place, 4 new participants, a new cup, 10 trials per condition).
PAPER_TABLE_I = {("not_careful", "not_careful"): 0.80, ("not_careful", "careful"): 0.20,
                 ("careful", "not_careful"): 0.07, ("careful", "careful"): 0.93}


def table_i(pred: Any, classifier: str, synthetic: bool) -> tuple[Any, str]:
    """Table I: the pick-and-place confusion matrix beside the paper's figures (CSV frame, Markdown)."""
    import polars as pl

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


def outcome_table(outcomes: Any) -> Any:
    """Spill and completion time by true condition and the robot's mode: what a wrong decision costs."""
    import polars as pl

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


def outcome_markdown(table: Any, synthetic: bool) -> str:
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


def rulegraph_figure(dot: str, stem: str | Path) -> None:
    """Fig. 3: the workflow's rule graph (``snakemake --rulegraph``), laid out in layers.

    Parses the DOT text snakemake prints (nodes with ``label = "rule"``, edges
    ``a -> b``) and draws it with matplotlib, so no graphviz install is needed.
    """
    import re

    skip = {"all", "rulegraph"}  # the target list and this figure's own input
    labels = {n: lb for n, lb in re.findall(r'^\s*(\d+)\[label = "([^"]+)"', dot, flags=re.M) if lb not in skip}
    edges = sorted({(a, b) for a, b in re.findall(r"^\s*(\d+) -> (\d+)", dot, flags=re.M)
                    if a in labels and b in labels})
    depth = {n: 0 for n in labels}
    for _ in range(len(labels)):
        for a, b in edges:
            depth[b] = max(depth[b], depth[a] + 1)
    layers: dict[int, list[str]] = {}
    for n in sorted(labels, key=lambda n: (depth[n], labels[n])):
        layers.setdefault(depth[n], []).append(n)
    pos = {}
    for d, nodes in layers.items():
        for i, n in enumerate(nodes):
            pos[n] = ((i - (len(nodes) - 1) / 2) * 1.9, -d)
    plt = pyplot()
    width = max(len(v) for v in layers.values()) * 1.9 + 1
    fig, ax = plt.subplots(figsize=(max(6.0, width * 1.1), 0.9 * (len(layers) + 1)))
    for a, b in edges:
        (x0, y0), (x1, y1) = pos[a], pos[b]
        ax.annotate("", xy=(x1, y1 + 0.18), xytext=(x0, y0 - 0.18),
                    arrowprops=dict(arrowstyle="->", color="0.45", lw=0.8))
    for n, (x, y) in pos.items():
        ax.text(x, y, labels[n], ha="center", va="center", fontsize=8,
                bbox=dict(boxstyle="round,pad=0.35", fc="#eef3fb", ec="#4a6fa5"))
    ax.set_xlim(-width / 2, width / 2)
    ax.set_ylim(-len(layers), 0.6)
    ax.axis("off")
    fig.suptitle("Fig. 3: the pipeline (snakemake --rulegraph)", fontsize=9)
    save(fig, stem)


def render_setup(stem: str | Path, width: int = 640, height: int = 480) -> None:
    """Fig. 7: an offscreen MuJoCo rendering of the simulated pick-and-place setup (full cup).

    Uses ``MUJOCO_GL`` (default ``egl``; ``osmesa`` where there is no EGL).
    """
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    from carefulness.robot.liquid import LiquidParams
    from carefulness.robot.scene import build_scene

    scene = build_scene(liquid=LiquidParams(fill_fraction=0.9))
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    mujoco.mj_forward(m, d)
    renderer = mujoco.Renderer(m, height, width)
    cam = mujoco.MjvCamera()
    cam.lookat[:] = [0.6, 0.05, 0.45]
    cam.distance, cam.azimuth, cam.elevation = 1.9, 215.0, -25.0
    renderer.update_scene(d, cam)
    img = renderer.render()
    renderer.close()
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(width / 150, height / 150))
    ax.imshow(img)
    ax.axis("off")
    ax.set_title("Fig. 7: the simulated setup: iiwa 14 + Robotiq 2F-85, cup on the table, place spot on the shelf",
                 fontsize=7)
    save(fig, stem, formats=("png",))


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
    fig2: Any,
    confusion_rows_: Any,
    table1: Any,
    outcomes: Any,
    anticipation_: Any,
    models: dict[str, Any],
    decisions: Any,
    calibration: Any = None,
) -> str:
    """Every headline number of the paper beside ours, and which data they came from."""
    import polars as pl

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
            d = confusion_rows_.filter((pl.col("classifier") == clf) & (pl.col("split") == split))
            n = int(d["count"].sum())
            ok = int(d.filter(pl.col("true_label") == pl.col("predicted_label"))["count"].sum())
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


def calibration_table(pred: Any, n_bins: int = 5) -> tuple[Any, Any]:
    """Brier score of the final P(careful) per classifier and split, and a reliability table.

    For the paper's classifier the "probability" is its final belief b_careful.
    Returns (scores, reliability) polars frames.
    """
    import polars as pl

    from carefulness.belief import brier_score, reliability_table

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


def decision_table(pred: Any) -> Any:
    """How early each classifier commits: decision step and time quantiles per classifier and split."""
    import polars as pl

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
