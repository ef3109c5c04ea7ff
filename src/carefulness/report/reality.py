"""The data beside reality: the cohort's figures next to those measured on real handover captures.

Real figures: 77 wrist recordings of the paper's handover experiment (4
participants, 3 cups, empty and full, 120 Hz), as aggregated in the project's
notes on real captures. Only aggregates are known; each row here gives the
real figure, the same figure on this data (handover trials with a label, from
``trial_summary.parquet``), the range the real figure allows, and whether this
data lands inside it.

Ranges:

* shares of recordings: the Wilson 95 % interval of the real count out of 77;
* medians: a factor ``exp(+-0.2)`` around the real median (about its 95 %
  interval with some 38 trials per condition and a log-s.d. of 0.45), and
  ``exp(+-0.02)`` for the path-to-chord ratio (reported to two decimals);
* AUCs and balanced accuracies: +-0.10 around the real value (with 77 trials
  and 4 folds every such figure carries about +-0.10 at 95 %).

AUC is P(full higher than empty), ties counted half: pooled over all pairs,
or within participant (pairs of the same participant only). The threshold
classifiers are scored leave-one-participant-out: the threshold and its
direction are fitted on the other participants (maximum balanced accuracy),
then applied to the held-out one. No I/O here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import polars as pl

__all__ = ["N_REAL", "REAL_CONDITIONS", "REAL_CUTS", "REAL_THRESHOLDS", "WHY_OUT", "auc", "lopo_threshold_accuracy", "lopo_threshold_predictions",
           "reality_markdown", "reality_table"]

#: Number of real recordings the figures come from.
N_REAL = 77

#: Share of real recordings per cut statistic: (count of 77, what it says).
REAL_CUTS: dict[str, tuple[int, str]] = {
    "started_moving": (76, "already moving at the first sample (> 0.05 m/s)"),
    "peak_early": (65, "highest approach speed in the first 10 % of samples"),
    "still_moving": (22, "still moving at the last sample (> 0.05 m/s)"),
    "moves_away": (26, "moves more than 2 cm away again after the main stop"),
    "second_movement": (21, "a second movement above 0.1 m/s after the main stop"),
    "fastest_late": (15, "fastest motion in the last 10 % (retraction faster than the approach)"),
}


@dataclass(frozen=True)
class RealCondition:
    """A feature's real medians (empty, full) and AUCs (pooled, within participant); ``scale`` shows units."""

    label: str
    unit: str
    scale: float
    empty: float
    full: float
    auc_pooled: float
    auc_within: float
    band: float = 0.2  # log-ratio half-width of the range around a real median


#: Real medians and AUCs per whole-trial feature (columns of trial_summary.parquet).
REAL_CONDITIONS: dict[str, RealCondition] = {
    "recording_length_s": RealCondition("recording length", "s", 1.0, 1.10, 1.37, 0.63, 0.63),
    "duration_s": RealCondition("duration of the main movement", "s", 1.0, 0.56, 0.65, 0.55, 0.55),
    "peak_speed": RealCondition("peak approach speed", "m/s", 1.0, 0.43, 0.29, 0.32, 0.30),
    "first_speed": RealCondition("speed at the first sample", "m/s", 1.0, 0.39, 0.27, 0.31, 0.31),
    "mean_speed": RealCondition("mean speed, main movement", "m/s", 1.0, 0.20, 0.16, 0.37, 0.37),
    "peak_deceleration": RealCondition("peak deceleration", "m/s^2", 1.0, 1.23, 0.89, 0.33, 0.28),
    "z_excursion": RealCondition("vertical (z) excursion", "cm", 100.0, 6.3, 9.5, 0.67, 0.70),
    "straight_reach": RealCondition("straight-line reach", "cm", 100.0, 12.6, 10.1, 0.46, 0.51),
    # a ratio near 1 is reported to two decimals: the range is 1.00 to 1.04
    "path_chord": RealCondition("path length / chord", "", 1.0, 1.02, 1.02, 0.46, 0.47, band=0.02),
}

#: Real leave-one-participant-out balanced accuracies of the threshold classifiers.
REAL_THRESHOLDS: dict[str, float] = {"recording_length_s": 0.65, "peak_speed": 0.63}

_SCORE_BAND = 0.10  # half-width around a real AUC or balanced accuracy


def _wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


def auc(values: np.ndarray, full: np.ndarray, groups: np.ndarray | None = None) -> float:
    """P(a full trial's value > an empty trial's), ties half; within ``groups`` only when given (NaN: no pairs)."""
    values, full = np.asarray(values, float), np.asarray(full, bool)
    keys = [None] if groups is None else sorted(set(np.asarray(groups).tolist()))
    wins, pairs = 0.0, 0
    for g in keys:
        sel = np.ones(values.size, bool) if g is None else np.asarray(groups) == g
        a, b = values[sel & full], values[sel & ~full]
        if a.size == 0 or b.size == 0:
            continue
        diff = a[:, None] - b[None, :]
        wins += float((diff > 0).sum()) + 0.5 * float((diff == 0).sum())
        pairs += a.size * b.size
    return wins / pairs if pairs else math.nan


def _balanced_accuracy(pred_full: np.ndarray, full: np.ndarray) -> float:
    rates = [float(np.mean(pred_full[full == c] == c)) for c in (True, False) if np.any(full == c)]
    return float(np.mean(rates)) if rates else math.nan


def _fit_threshold(values: np.ndarray, full: np.ndarray) -> tuple[float, bool]:
    """The cut and direction (True: full above) with the best balanced accuracy on these trials."""
    cuts = np.unique(values)
    mids = np.concatenate([[cuts[0] - 1.0], (cuts[:-1] + cuts[1:]) / 2, [cuts[-1] + 1.0]])
    best = (-1.0, 0.0, True)
    for c in mids:
        for above in (True, False):
            pred = values > c if above else values <= c
            ba = _balanced_accuracy(pred, full)
            if ba > best[0] + 1e-12:
                best = (ba, float(c), above)
    return best[1], best[2]


def lopo_threshold_predictions(values: np.ndarray, full: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Per trial, "full" as predicted by a threshold fitted on the other participants' trials only."""
    values, full, groups = np.asarray(values, float), np.asarray(full, bool), np.asarray(groups)
    pred = np.zeros(values.size, bool)
    for g in sorted(set(groups.tolist())):
        test = groups == g
        cut, above = _fit_threshold(values[~test], full[~test])
        pred[test] = values[test] > cut if above else values[test] <= cut
    return pred


def lopo_threshold_accuracy(values: np.ndarray, full: np.ndarray, groups: np.ndarray) -> float:
    """Balanced accuracy of a one-feature threshold classifier, leave-one-participant-out (pooled predictions)."""
    if len(set(np.asarray(groups).tolist())) < 2:
        return math.nan
    return _balanced_accuracy(lopo_threshold_predictions(values, full, groups), np.asarray(full, bool))


#: Why a figure measured by this pipeline may differ from the real one although the data match it:
#: the definitions behind the real figures are known only in words. Shown under the table for a figure
#: that lands outside its range.
WHY_OUT: dict[str, str] = {
    "peak_early": "the pipeline finds the approach's peak on its Savitzky-Golay speed (0.1 s, centred), which "
                  "at a recording's first samples (a recording that starts near the peak) fits the edge and "
                  "can put the peak a few samples later, past the first 10 %",
    "moves_away": "the pipeline's main stop is where its speed falls under offset_speed (0.03 m/s, "
                  "hysteresis) or the path turns back: later than a stop at 0.05 m/s, so less of the motion "
                  "is after it",
    "duration_s": "the pipeline's main movement ends when its speed falls under offset_speed (0.03 m/s, "
                  "hysteresis), later than at 0.05 m/s: the slow end of a careful approach counts",
}


def _row(kind: str, figure: str, unit: str, real: float, ours: float, lo: float, hi: float, n: int,
         key: str = "") -> dict:
    inside = bool(np.isfinite(ours) and lo - 1e-12 <= ours <= hi + 1e-12)
    return {"kind": kind, "key": key, "figure": figure, "unit": unit, "real": real, "ours": ours, "range_lo": lo,
            "range_hi": hi, "inside": inside, "n_trials": n}


def reality_table(summary: pl.DataFrame) -> pl.DataFrame:
    """Cut statistics, condition medians and AUCs, and threshold classifiers: this data beside the real figures.

    ``summary``: ``trial_summary.parquet`` (one row per trial). Only handover
    trials labelled careful (full) or not careful (empty) count.
    """
    d = summary.filter((pl.col("task") == "handover") & pl.col("label").is_in(["careful", "not_careful"]))
    n = d.height
    full = (d["label"] == "careful").to_numpy() if n else np.zeros(0, bool)
    groups = d["participant"].to_numpy() if n else np.zeros(0, str)
    rows = []
    for name, (k, text) in REAL_CUTS.items():
        lo, hi = _wilson(k, N_REAL)
        ours = float(d[name].mean()) if n else math.nan
        rows.append(_row("cut", f"{text}", "share", k / N_REAL, ours, lo, hi, n, name))
    for name, rc in REAL_CONDITIONS.items():
        v = d[name].to_numpy().astype(float) * rc.scale if n else np.zeros(0)
        for cond, is_full, real in (("empty", False, rc.empty), ("full", True, rc.full)):
            sel = v[full == is_full]
            ours = float(np.median(sel)) if sel.size else math.nan
            rows.append(_row("median", f"{rc.label}, {cond}", rc.unit, real, ours,
                             real * math.exp(-rc.band), real * math.exp(rc.band), int(sel.size), name))
        for how, real, g in (("pooled", rc.auc_pooled, None), ("within participant", rc.auc_within, groups)):
            ours = auc(v, full, g) if n else math.nan
            rows.append(_row("auc", f"{rc.label}, AUC {how}", "", real, ours, real - _SCORE_BAND,
                             real + _SCORE_BAND, n, name))
    for name, real in REAL_THRESHOLDS.items():
        v = d[name].to_numpy().astype(float) if n else np.zeros(0)
        ours = lopo_threshold_accuracy(v, full, groups) if n else math.nan
        rows.append(_row("classifier", f"{REAL_CONDITIONS[name].label} threshold, balanced accuracy (LOPO)", "",
                         real, ours, real - _SCORE_BAND, real + _SCORE_BAND, n, name))
    return pl.DataFrame(rows).with_columns(
        *(pl.col(c).round(4) for c in ("real", "ours", "range_lo", "range_hi"))
    )


def _fmt(v: float, unit: str) -> str:
    if not np.isfinite(v):
        return "n/a"
    return f"{100 * v:.0f} %" if unit == "share" else f"{v:.2f}"


def reality_markdown(table: pl.DataFrame, synthetic: bool, notes: Sequence[str] = ()) -> str:
    """The table as Markdown: each figure, the real one, ours, the real range, inside or not."""
    out = ["## The data beside reality (handovers)", ""]
    if synthetic:
        out += ["The bundled cohort is synthetic; this table says how close it comes to real captures "
                "(77 real recordings, 4 participants). A figure outside the range says the cohort differs there.", ""]
    out += ["| figure | unit | real | ours | real range | inside |", "|---|---|---|---|---|---|"]
    for r in table.iter_rows(named=True):
        unit = "" if r["unit"] == "share" else r["unit"]
        rng = f"{_fmt(r['range_lo'], r['unit'])} to {_fmt(r['range_hi'], r['unit'])}"
        out.append(f"| {r['figure']} | {unit} | {_fmt(r['real'], r['unit'])} | {_fmt(r['ours'], r['unit'])} | "
                   f"{rng} | {'yes' if r['inside'] else '**no**'} |")
    n_in = int(table["inside"].sum()) if table.height else 0
    out += ["", f"{n_in} of {table.height} figures inside the real range."]
    why = []
    if table.height and "key" in table.columns:
        for r in table.filter(~pl.col("inside")).iter_rows(named=True):
            if r["key"] in WHY_OUT and WHY_OUT[r["key"]] not in why:
                why.append(WHY_OUT[r["key"]])
    if why:
        out += ["", "Why some figures fall outside (the real figures' definitions are known only in words):"]
        out += [f"- {w}." for w in why]
    out += [f"- {n}" for n in notes]
    return "\n".join(out) + "\n"
