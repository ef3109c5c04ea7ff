"""Figures of the motion data: Fig. 2 (duration and peak speed by condition) and Fig. 4 (demonstrations and models).

Each function takes data already loaded (polars frames, fitted models) and a
path stem, and writes ``<stem>.png`` and ``<stem>.svg``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from carefulness.figures.style import COLORS, NAMES, mark_synthetic, pyplot, save
from carefulness.trial import LABELS


def fig2_statistics(summary: pl.DataFrame) -> pl.DataFrame:
    """Per object and overall: mean, std, n of duration and peak speed by label, Welch's t-test p.

    ``summary``: the per-trial summary (polars), handover trials with a label.
    Returns a polars frame with one row per (object, measure).
    """
    from scipy import stats

    rows = []
    groups = [("all", summary)] + [
        (obj, summary.filter(pl.col("object") == obj)) for obj in sorted(summary["object"].unique().to_list())
    ]
    for obj, g in groups:
        for measure, col in (("duration_s", "duration_s"), ("peak_speed_m_s", "peak_speed")):
            a = g.filter(pl.col("label") == "not_careful")[col].to_numpy()
            b = g.filter(pl.col("label") == "careful")[col].to_numpy()
            p = float(stats.ttest_ind(a, b, equal_var=False).pvalue) if len(a) > 1 and len(b) > 1 else float("nan")
            rows.append(
                {
                    "object": obj,
                    "measure": measure,
                    "n_not_careful": len(a),
                    "mean_not_careful": float(np.mean(a)) if len(a) else float("nan"),
                    "std_not_careful": float(np.std(a, ddof=1)) if len(a) > 1 else float("nan"),
                    "n_careful": len(b),
                    "mean_careful": float(np.mean(b)) if len(b) else float("nan"),
                    "std_careful": float(np.std(b, ddof=1)) if len(b) > 1 else float("nan"),
                    "welch_p": p,
                }
            )
    return pl.DataFrame(rows)


def fig2(summary: pl.DataFrame, stem: str | Path, synthetic: bool) -> pl.DataFrame:
    """Fig. 2: duration and peak speed, mean and standard deviation, careful vs not careful."""
    table = fig2_statistics(summary)
    plt = pyplot()
    objects = [o for o in table["object"].unique(maintain_order=True).to_list()]
    fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.6))
    fig.subplots_adjust(top=0.8)
    width = 0.38
    for ax, measure, ylabel in (
        (axes[0], "duration_s", "reach duration [s]"),
        (axes[1], "peak_speed_m_s", "peak speed [m/s]"),
    ):
        t = table.filter(table["measure"] == measure)
        xs = np.arange(len(objects))
        for j, label in enumerate(LABELS):
            ax.bar(
                xs + (j - 0.5) * width,
                t[f"mean_{label}"].to_numpy(),
                width,
                yerr=t[f"std_{label}"].to_numpy(),
                color=COLORS[label],
                label=NAMES[label],
                capsize=3,
            )
        for x, p in zip(xs, t["welch_p"].to_list()):
            top = np.nanmax(
                [t[f"mean_{lb}"].to_numpy()[x] + np.nan_to_num(t[f"std_{lb}"].to_numpy()[x]) for lb in LABELS]
            )
            ax.text(x, top * 1.03, "p<0.001" if p < 1e-3 else f"p={p:.3f}", ha="center", va="bottom", fontsize=7)
        ax.set_xticks(xs, objects, rotation=20)
        ax.set_ylabel(ylabel)
        ax.margins(y=0.15)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, frameon=False, fontsize=8, loc="upper center", ncol=2, bbox_to_anchor=(0.5, 0.955))
    fig.suptitle("Fig. 2: reach duration and peak speed by condition (mean ± s.d., Welch's t-test)", fontsize=9)
    mark_synthetic(fig, synthetic)
    save(fig, stem)
    return table


def fig4(steps: pl.DataFrame, models: dict[str, Any], stem: str | Path, synthetic: bool) -> None:
    """Fig. 4: training demonstrations in (x, xdot) with each learned f_i(x) and its Gaussians.

    ``steps``: per-step rows of the training trials (columns label, participant,
    object, condition, trial, x, xdot). ``models``: label -> fitted SEDS (1-D).
    """
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(8.5, 3.4), sharex=True, sharey=True)
    xmax = float(steps["x"].max()) * 1.05
    grid = np.linspace(0.0, xmax, 300)[:, None]
    for ax, label in zip(axes, LABELS):
        demo = steps.filter(pl.col("label") == label)
        for _, g in demo.group_by(["participant", "object", "condition", "trial"], maintain_order=True):
            ax.plot(g["x"].to_numpy(), g["xdot"].to_numpy(), color=COLORS[label], alpha=0.25, lw=0.7)
        model = models[label]
        for k in range(model.means_.shape[0]):
            mu = model.means_[k]
            cov = model.covariances_[k]
            vals, vecs = np.linalg.eigh(cov)
            angle = np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1]))
            from matplotlib.patches import Ellipse

            for nsig in (1.0, 2.0):
                ax.add_patch(
                    Ellipse(
                        (mu[0], mu[1]),
                        2 * nsig * np.sqrt(vals[1]),
                        2 * nsig * np.sqrt(vals[0]),
                        angle=angle,
                        fill=False,
                        lw=0.8,
                        ls="-" if nsig == 1 else ":",
                        color="0.25",
                    )
                )
        for other in LABELS:
            f = models[other].predict(grid)[:, 0]
            ax.plot(
                grid[:, 0],
                f,
                color=COLORS[other],
                lw=2.2 if other == label else 1.0,
                ls="-" if other == label else "--",
                label=f"f_{other}(x)",
            )
        ax.axhline(0, color="0.6", lw=0.5)
        ax.set_title(NAMES[label], fontsize=9)
        ax.set_xlabel("x: distance to target [m]")
    axes[0].set_ylabel("ẋ [m/s]")
    axes[1].legend(frameon=False, fontsize=7, loc="lower right")
    fig.suptitle("Fig. 4: training demonstrations and the learned SEDS dynamics (ellipses: components, 1 and 2 s.d.)", fontsize=9)
    mark_synthetic(fig, synthetic)
    save(fig, stem)
