"""The generator's self-check: the aggregate figures of real handover captures, measured on the cohort.

Job: measure on the synthetic cohort, with the definitions written here, the
figures that the project's notes on real captures (``real-captures.md``: 77
real wrist recordings of the paper's handover experiment, 4 participants, 120 Hz)
give, and set each beside the real value and the band it must land in
(:data:`REAL`, :func:`calibration_table`). The cohort's README prints the table;
``tests/test_synth_calibration.py`` checks every band.

What is measured. Per trial (:func:`trial_figures`): the *noise-free* position
of the tracked point at the file's samples (the voluntary motion plus postural
sway; no tremor, capture noise or file defect), at 120 Hz, in metres, capture
frame Z up. Speed is the norm of the central-difference velocity
(``np.gradient``) [m/s]. One threshold, :data:`MOVING` = 0.05 m/s, tells moving
from resting everywhere, as the real figures do. The noise at rest
(:func:`noise_at_rest`) is measured on the written samples' noisy positions.

Definitions, per trial of ``n`` samples (indices 0 .. n-1):

* recording length: ``(n - 1) / rate`` [s]; moving at the first sample: speed[0] > 0.05.
* onset: 0 if moving at the first sample, else the first sample above 0.05.
* approach direction ``u``: the unit displacement over the first 50 ms (6 samples) after the onset;
  progress speed: velocity . u.
* main stop: the first sample after the first local maximum of the progress speed where the
  speed is below 0.05 or the progress speed is below 0 (the hand turns back); the last sample
  if there is none (the recording ends before the approach stops).
* main movement: onset .. main stop; its duration [s], its path length / chord (path/chord),
  its chord = the straight-line reach [m], mean speed = path length / duration [m/s].
* peak approach speed: the highest speed in the main movement; "in the first 10 %" if its
  index is below 0.1 n. Speed at the first sample: speed[0].
* peak deceleration: the largest rate of speed decrease (``-d speed / dt``, central
  differences) between the approach peak and the main stop [m/s^2].
* vertical (z) excursion: max z - min z over the whole recording [m].
* still moving at the last sample: speed[n-1] > 0.05.
* after the main stop: moved more than 2 cm away (max distance from the main-stop position
  > 0.02 m); a second movement above 0.1 m/s (max speed after the stop > 0.1).
* fastest motion in the last 10 %: the index of the highest speed of the recording >= 0.9 n.
* pause after the main stop: 0 if the speed at the main stop is still above 0.05 (the hand
  turned back without resting, or the recording ended before it stopped); else the time the
  speed stays below 0.05 from the main stop on [s]. "Zero pause" is the share with 0.

Across trials (:func:`cohort_figures`): shares over all trials; medians per condition;
AUC = P(a full trial's value > an empty trial's) + P(tie) / 2, pooled over all pairs
(``pooled``) or over the pairs within each participant (``within``: the sum of the
participants' Mann-Whitney U over the sum of their n_empty * n_full). Log peak speed:
the between-participant s.d. is that of the participants' mean log peak speed (ddof 1);
the within-participant s.d. that of each trial around its participant's mean (pooled,
both conditions, ddof = number of participants); the condition effect is the mean over
participants of (mean over full - mean over empty). Per participant: log of the ratio of
the full to the empty median (peak speed, recording length). Per object: the mean over
participants of the condition effect on log peak speed with that object. Correlations are
Pearson's on the logs over all trials. Classifiers are scored leave-one-participant-out
with the balanced accuracy of the pooled held-out predictions: a threshold (and its side)
chosen on the other participants' trials to maximise their balanced accuracy; a logistic
regression (L2, C = 1, features standardised on the training folds, or within each
participant on all of that participant's trials, unlabelled).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

MOVING = 0.05  # speed threshold moving / at rest [m/s]
AWAY_M = 0.02  # "moves more than 2 cm away again" [m]
SECOND_SPEED = 0.1  # "a second movement above 0.1 m/s" [m/s]
DIRECTION_S = 0.05  # the approach direction is taken over this long after the onset [s]


@dataclass(frozen=True)
class TrialFigures:
    """The figures of one recording (module docstring for the definitions); SI units."""

    n: int
    recording_s: float
    moving_at_start: bool
    first_speed: float
    peak_speed: float
    peak_in_first_tenth: bool
    main_duration_s: float
    mean_speed: float
    peak_decel: float
    z_excursion_m: float
    reach_m: float
    path_ratio: float
    moving_at_end: bool
    away_after_stop_m: float
    second_speed: float
    fastest_in_last_tenth: bool
    pause_s: float
    stop_index: int
    travel_m: float  # largest distance between any two samples (near-static: under 0.01 m)


def speeds(pos: np.ndarray, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Velocity (N, 3) [m/s] by central differences and its norm (N,)."""
    vel = np.gradient(pos, axis=0) * rate_hz
    return vel, np.linalg.norm(vel, axis=1)


def travel(pos: np.ndarray) -> float:
    """The largest distance between any two samples [m] (exact, in blocks of 256 rows)."""
    best = 0.0
    for i in range(0, len(pos), 256):
        d = pos[i: i + 256, None, :] - pos[None, :, :]
        best = max(best, float(np.sqrt((d**2).sum(-1)).max(initial=0.0)))
    return best


def trial_figures(pos: np.ndarray, rate_hz: float = 120.0) -> TrialFigures:
    """The figures of one recording of positions ``pos`` (N, 3) [m] at ``rate_hz``."""
    pos = np.asarray(pos, dtype=float)
    n = len(pos)
    vel, v = speeds(pos, rate_hz)
    moving0 = bool(v[0] > MOVING)
    above = np.flatnonzero(v > MOVING)
    onset = 0 if moving0 else (int(above[0]) if above.size else 0)
    k6 = min(n - 1, onset + max(1, int(round(DIRECTION_S * rate_hz))))
    d = pos[k6] - pos[onset]
    u = d / max(float(np.linalg.norm(d)), 1e-12)
    prog = vel @ u
    k = onset
    while k + 1 < n and prog[k + 1] >= prog[k]:
        k += 1
    stop = n - 1
    for j in range(k + 1, n):
        if v[j] < MOVING or prog[j] < 0.0:
            stop = j
            break
    seg = slice(onset, stop + 1)
    a = onset + int(np.argmax(v[seg]))
    dv = -np.gradient(v) * rate_hz
    decel = float(dv[a: stop + 1].max()) if stop > a else 0.0
    steps = np.linalg.norm(np.diff(pos[seg], axis=0), axis=1)
    path = float(steps.sum())
    chord = float(np.linalg.norm(pos[stop] - pos[onset]))
    dur = (stop - onset) / rate_hz
    after = pos[stop:]
    away = float(np.linalg.norm(after - pos[stop], axis=1).max()) if len(after) else 0.0
    second = float(v[stop + 1:].max()) if stop + 1 < n else 0.0
    if v[stop] >= MOVING:
        pause = 0.0
    else:
        j = stop
        while j < n and v[j] < MOVING:
            j += 1
        pause = (j - stop) / rate_hz
    return TrialFigures(
        n=n, recording_s=(n - 1) / rate_hz, moving_at_start=moving0, first_speed=float(v[0]),
        peak_speed=float(v[a]), peak_in_first_tenth=bool(a < 0.1 * n), main_duration_s=dur,
        mean_speed=path / dur if dur > 0 else 0.0, peak_decel=decel, z_excursion_m=float(np.ptp(pos[:, 2])),
        reach_m=chord, path_ratio=path / chord if chord > 0 else float("nan"),
        moving_at_end=bool(v[-1] > MOVING), away_after_stop_m=away, second_speed=second,
        fastest_in_last_tenth=bool(int(np.argmax(v)) >= 0.9 * n), pause_s=pause, stop_index=stop,
        travel_m=travel(pos),
    )


def noise_at_rest(pos: np.ndarray, at_rest: np.ndarray) -> tuple[float, int]:
    """RMS over samples and axes of the second difference of ``pos`` (N, 3) [m] where three
    consecutive samples are all ``at_rest``; returns (RMS [m], number of second differences)."""
    d2 = pos[2:] - 2 * pos[1:-1] + pos[:-2]
    ok = at_rest[2:] & at_rest[1:-1] & at_rest[:-2]
    if not ok.any():
        return float("nan"), 0
    return float(np.sqrt(np.mean(d2[ok] ** 2))), int(ok.sum())


# ------------------------------------------------------------- statistics

def auc(full: Sequence[float], empty: Sequence[float]) -> float:
    """P(full > empty) + P(tie) / 2 over all pairs."""
    f, e = np.asarray(full, float), np.asarray(empty, float)
    if not f.size or not e.size:
        return float("nan")
    gt = (f[:, None] > e[None, :]).sum()
    eq = (f[:, None] == e[None, :]).sum()
    return float((gt + 0.5 * eq) / (f.size * e.size))


def auc_within(values: np.ndarray, full: np.ndarray, group: np.ndarray) -> float:
    """AUC over the pairs (full, empty) of the same group: sum of U over sum of n_f * n_e."""
    num = den = 0.0
    for g in np.unique(group):
        s = group == g
        f, e = values[s & full], values[s & ~full]
        if f.size and e.size:
            num += auc(f, e) * f.size * e.size
            den += f.size * e.size
    return num / den if den else float("nan")


def balanced_accuracy(pred: np.ndarray, truth: np.ndarray) -> float:
    """Mean of the recall of each class (``truth`` boolean)."""
    return 0.5 * (float(np.mean(pred[truth])) + float(np.mean(~pred[~truth])))


def _best_threshold(x: np.ndarray, y: np.ndarray) -> tuple[float, bool]:
    """Threshold and side (True: predict y where x > threshold) with the highest balanced accuracy."""
    u = np.unique(x)
    cands = (u[1:] + u[:-1]) / 2 if u.size > 1 else u
    best = (-1.0, float(cands[0]), True)
    for th in cands:
        for side in (True, False):
            pred = (x > th) if side else (x <= th)
            ba = balanced_accuracy(pred, y)
            if ba > best[0] + 1e-12:
                best = (ba, float(th), side)
    return best[1], best[2]


def lopo_threshold(x: np.ndarray, y: np.ndarray, group: np.ndarray) -> float:
    """Leave-one-group-out balanced accuracy of a one-feature threshold classifier."""
    pred = np.zeros_like(y)
    for g in np.unique(group):
        test = group == g
        th, side = _best_threshold(x[~test], y[~test])
        pred[test] = (x[test] > th) if side else (x[test] <= th)
    return balanced_accuracy(pred, y)


def _logistic_fit(X: np.ndarray, y: np.ndarray, C: float = 1.0, iters: int = 50) -> np.ndarray:
    """L2-penalised logistic regression (penalty 1/2 |w|^2, loss C * sum log-loss; intercept free)
    by Newton steps; returns (w_0, w)."""
    A = np.column_stack([np.ones(len(X)), X])
    w = np.zeros(A.shape[1])
    pen = np.eye(A.shape[1]) / C
    pen[0, 0] = 0.0
    t = y.astype(float)
    for _ in range(iters):
        p = 1.0 / (1.0 + np.exp(-(A @ w)))
        g = A.T @ (p - t) + pen @ w
        H = (A * (p * (1 - p))[:, None]).T @ A + pen + 1e-9 * np.eye(A.shape[1])
        step = np.linalg.solve(H, g)
        w -= step
        if np.abs(step).max() < 1e-10:
            break
    return w


def lopo_logistic(X: np.ndarray, y: np.ndarray, group: np.ndarray, *, within: bool = False) -> float:
    """Leave-one-group-out balanced accuracy of a logistic regression on the columns of ``X``;
    ``within``: each column standardised within each group first (unlabelled)."""
    X = np.array(X, float)
    if within:
        for g in np.unique(group):
            s = group == g
            sd = X[s].std(0)
            X[s] = (X[s] - X[s].mean(0)) / np.where(sd > 0, sd, 1.0)
    pred = np.zeros_like(y)
    for g in np.unique(group):
        test = group == g
        mu, sd = X[~test].mean(0), X[~test].std(0)
        sd = np.where(sd > 0, sd, 1.0)
        w = _logistic_fit((X[~test] - mu) / sd, y[~test])
        z = w[0] + ((X[test] - mu) / sd) @ w[1:]
        pred[test] = z > 0
    return balanced_accuracy(pred, y)


# --------------------------------------------------------------- the cohort

@dataclass(frozen=True)
class Measured:
    """One trial of the cohort as measured: who, which object and condition, its figures."""

    participant: str
    object: str
    condition: str  # empty | full
    figures: TrialFigures


#: The condition-table features: name -> (what, getter, unit scale for display).
FEATURES: dict[str, tuple[str, Callable[[TrialFigures], float], float, str]] = {
    "recording_length": ("recording length", lambda f: f.recording_s, 1.0, "s"),
    "main_duration": ("duration of the main movement", lambda f: f.main_duration_s, 1.0, "s"),
    "peak_speed": ("peak approach speed", lambda f: f.peak_speed, 1.0, "m/s"),
    "first_speed": ("speed at the first sample", lambda f: f.first_speed, 1.0, "m/s"),
    "mean_speed": ("mean speed, main movement", lambda f: f.mean_speed, 1.0, "m/s"),
    "peak_decel": ("peak deceleration", lambda f: f.peak_decel, 1.0, "m/s^2"),
    "z_excursion": ("vertical (z) excursion", lambda f: f.z_excursion_m, 100.0, "cm"),
    "reach": ("straight-line reach", lambda f: f.reach_m, 100.0, "cm"),
    "path_ratio": ("path length / chord", lambda f: f.path_ratio, 1.0, ""),
}
LOG_FEATURES = ("recording_length", "main_duration", "peak_speed", "reach")
LR_FEATURES = ("recording_length", "main_duration", "peak_speed", "mean_speed", "reach", "path_ratio", "z_excursion")


def cohort_figures(trials: Sequence[Measured]) -> dict[str, float]:
    """Every figure of :data:`REAL`, measured on ``trials`` (handovers, empty and full)."""
    F = [t.figures for t in trials]
    n = len(F)
    out: dict[str, float] = {"n_trials": float(n), "n_participants": float(len({t.participant for t in trials}))}
    share = lambda fn: float(np.mean([bool(fn(f)) for f in F]))  # noqa: E731
    out["moving_at_start"] = share(lambda f: f.moving_at_start)
    out["peak_in_first_tenth"] = share(lambda f: f.peak_in_first_tenth)
    out["moving_at_end"] = share(lambda f: f.moving_at_end)
    out["away_after_stop"] = share(lambda f: f.away_after_stop_m > AWAY_M)
    out["second_movement"] = share(lambda f: f.second_speed > SECOND_SPEED)
    out["fastest_in_last_tenth"] = share(lambda f: f.fastest_in_last_tenth)
    out["zero_pause"] = share(lambda f: f.pause_s == 0.0)
    full = np.array([t.condition == "full" for t in trials])
    group = np.array([t.participant for t in trials])
    obj = np.array([t.object for t in trials])
    for name, (_, get, scale, _) in FEATURES.items():
        x = np.array([get(f) for f in F])
        out[f"{name}.median_empty"] = float(np.median(x[~full])) * scale
        out[f"{name}.median_full"] = float(np.median(x[full])) * scale
        out[f"{name}.auc"] = auc(x[full], x[~full])
        out[f"{name}.auc_within"] = auc_within(x, full, group)
    rl = np.array([f.recording_s for f in F])
    out["recording_length.q25_empty"], out["recording_length.q75_empty"] = map(float, np.quantile(rl[~full], [0.25, 0.75]))
    out["recording_length.q25_full"], out["recording_length.q75_full"] = map(float, np.quantile(rl[full], [0.25, 0.75]))
    for name in LOG_FEATURES:
        get = FEATURES[name][1]
        lx = np.log([get(f) for f in F])
        for cond, sel in (("empty", ~full), ("full", full)):
            out[f"log_{name}.mean_{cond}"] = float(lx[sel].mean())
            out[f"log_{name}.sd_{cond}"] = float(lx[sel].std(ddof=1))
    lv = np.log([f.peak_speed for f in F])
    people = sorted(set(group))
    means = np.array([lv[group == p].mean() for p in people])
    out["log_peak_speed.sd_between"] = float(means.std(ddof=1))
    resid = np.concatenate([lv[group == p] - lv[group == p].mean() for p in people])
    out["log_peak_speed.sd_within"] = float(math.sqrt((resid**2).sum() / (n - len(people))))
    eff = [lv[(group == p) & full].mean() - lv[(group == p) & ~full].mean() for p in people]
    out["log_peak_speed.condition_effect"] = float(np.mean(eff))
    for p in people:
        s = group == p
        out[f"{p}.log_speed_ratio"] = float(np.log(np.median(np.exp(lv[s & full])) / np.median(np.exp(lv[s & ~full]))))
        out[f"{p}.log_length_ratio"] = float(np.log(np.median(rl[s & full]) / np.median(rl[s & ~full])))
    ratios = sorted(out[f"{p}.log_speed_ratio"] for p in people)
    lratios = sorted(out[f"{p}.log_length_ratio"] for p in people)
    out["speed_ratio.min"], out["speed_ratio.max"] = ratios[0], ratios[-1]
    out["speed_ratio.n_barely"] = float(sum(-0.2 <= r <= 0.0 for r in ratios))
    out["length_ratio.min"], out["length_ratio.max"] = lratios[0], lratios[-1]
    for o in sorted(set(obj)):
        e = [lv[(group == p) & full & (obj == o)].mean() - lv[(group == p) & ~full & (obj == o)].mean()
             for p in people if ((group == p) & (obj == o) & full).any() and ((group == p) & (obj == o) & ~full).any()]
        out[f"object.{o}.condition_effect"] = float(np.mean(e))
    lr = np.log([f.reach_m for f in F])
    ld = np.log([f.main_duration_s for f in F])
    out["corr.log_speed_log_reach"] = float(np.corrcoef(lv, lr)[0, 1])
    out["corr.log_speed_log_duration"] = float(np.corrcoef(lv, ld)[0, 1])
    out["lopo.recording_length"] = lopo_threshold(rl, full, group)
    out["lopo.peak_speed"] = lopo_threshold(np.exp(lv), full, group)
    X = np.column_stack([np.log([f.recording_s for f in F]), ld, lv, np.log([f.mean_speed for f in F]), lr,
                         [f.path_ratio for f in F], [f.z_excursion_m for f in F]])
    out["lopo.logistic"] = lopo_logistic(X, full, group)
    out["lopo.logistic_within"] = lopo_logistic(X, full, group, within=True)
    out["majority"] = 0.5
    return out


@dataclass(frozen=True)
class Figure:
    """One figure of the real captures: its key in :func:`cohort_figures`, what it is, the real
    value as the notes give it, and the band [lo, hi] the cohort's value must land in."""

    key: str
    what: str
    real: str
    lo: float
    hi: float
    why_band: str = ""


def _wilson(k: int, n: int = 77, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson interval of a share k / n (the band of a real share measured on n trials)."""
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return round(c - h, 3), round(c + h, 3)


_SHARE = "the 95 % interval of the real share on 77 trials"
_MED = "+-20 % around the real median"
_AUC = "+-0.08 around the real AUC (its 95 % uncertainty on 77 trials is about +-0.065)"
_LOPO = "+-0.10: the notes give +-0.10 (95 %) for 77 trials and 4 folds"


def _med(key: str, what: str, real: float, unit: str) -> Figure:
    text = f"{real:.1f}" if unit == "cm" else f"{real:.2f}"
    return Figure(key, what, f"{text} {unit}", round(real * 0.8, 4), round(real * 1.2, 4), _MED)


def _auc(key: str, what: str, real: float) -> Figure:
    return Figure(key, what, f"{real:.2f}", round(real - 0.08, 3), round(real + 0.08, 3), _AUC)


#: The figures of the real captures and the band the cohort must land in.
REAL: tuple[Figure, ...] = (
    Figure("moving_at_start", "already moving at the first sample (speed > 0.05 m/s)", "76 of 77", *_wilson(76), _SHARE),
    Figure("peak_in_first_tenth", "highest approach speed in the first 10 % of samples", "65 of 77", *_wilson(65), _SHARE),
    Figure("moving_at_end", "still moving at the last sample", "22 of 77", *_wilson(22), _SHARE),
    Figure("away_after_stop", "moves more than 2 cm away again after the main stop", "26 of 77", *_wilson(26), _SHARE),
    Figure("second_movement", "a second movement above 0.1 m/s after the main stop", "21 of 77", *_wilson(21), _SHARE),
    Figure("fastest_in_last_tenth", "fastest motion in the last 10 % (retraction faster than the approach)", "15 of 77",
           *_wilson(15), _SHARE),
    Figure("zero_pause", "no pause after the main stop", "about 30 %", 0.20, 0.40, "+-0.10 around 30 %"),
    _med("recording_length.median_empty", "recording length, median, empty", 1.10, "s"),
    _med("recording_length.median_full", "recording length, median, full", 1.37, "s"),
    Figure("recording_length.q25_empty", "recording length, 25th percentile, empty", "0.70 s", 0.56, 0.84, _MED),
    Figure("recording_length.q75_empty", "recording length, 75th percentile, empty", "1.30 s", 1.04, 1.56, _MED),
    Figure("recording_length.q25_full", "recording length, 25th percentile, full", "0.72 s", 0.58, 0.86, _MED),
    Figure("recording_length.q75_full", "recording length, 75th percentile, full", "2.37 s", 1.90, 2.84, _MED),
    _auc("recording_length.auc", "recording length, AUC pooled", 0.63),
    _auc("recording_length.auc_within", "recording length, AUC within participant", 0.63),
    _med("main_duration.median_empty", "duration of the main movement, median, empty", 0.56, "s"),
    _med("main_duration.median_full", "duration of the main movement, median, full", 0.65, "s"),
    _auc("main_duration.auc", "duration of the main movement, AUC pooled", 0.55),
    _auc("main_duration.auc_within", "duration of the main movement, AUC within participant", 0.55),
    _med("peak_speed.median_empty", "peak approach speed, median, empty", 0.43, "m/s"),
    _med("peak_speed.median_full", "peak approach speed, median, full", 0.29, "m/s"),
    _auc("peak_speed.auc", "peak approach speed, AUC pooled", 0.32),
    _auc("peak_speed.auc_within", "peak approach speed, AUC within participant", 0.30),
    _med("first_speed.median_empty", "speed at the first sample, median, empty", 0.39, "m/s"),
    _med("first_speed.median_full", "speed at the first sample, median, full", 0.27, "m/s"),
    _auc("first_speed.auc", "speed at the first sample, AUC pooled", 0.31),
    _auc("first_speed.auc_within", "speed at the first sample, AUC within participant", 0.31),
    _med("mean_speed.median_empty", "mean speed of the main movement, median, empty", 0.20, "m/s"),
    _med("mean_speed.median_full", "mean speed of the main movement, median, full", 0.16, "m/s"),
    _auc("mean_speed.auc", "mean speed of the main movement, AUC pooled", 0.37),
    _auc("mean_speed.auc_within", "mean speed of the main movement, AUC within participant", 0.37),
    _med("peak_decel.median_empty", "peak deceleration, median, empty", 1.23, "m/s^2"),
    _med("peak_decel.median_full", "peak deceleration, median, full", 0.89, "m/s^2"),
    _auc("peak_decel.auc", "peak deceleration, AUC pooled", 0.33),
    _auc("peak_decel.auc_within", "peak deceleration, AUC within participant", 0.28),
    _med("z_excursion.median_empty", "vertical (z) excursion, median, empty", 6.3, "cm"),
    _med("z_excursion.median_full", "vertical (z) excursion, median, full", 9.5, "cm"),
    _auc("z_excursion.auc", "vertical (z) excursion, AUC pooled", 0.67),
    _auc("z_excursion.auc_within", "vertical (z) excursion, AUC within participant", 0.70),
    _med("reach.median_empty", "straight-line reach, median, empty", 12.6, "cm"),
    _med("reach.median_full", "straight-line reach, median, full", 10.1, "cm"),
    _auc("reach.auc", "straight-line reach, AUC pooled", 0.46),
    _auc("reach.auc_within", "straight-line reach, AUC within participant", 0.51),
    Figure("path_ratio.median_empty", "path length / chord, median, empty", "1.02", 1.005, 1.05, "1.005 to 1.05: curved, not straight"),
    Figure("path_ratio.median_full", "path length / chord, median, full", "1.02", 1.005, 1.05, "1.005 to 1.05: curved, not straight"),
    _auc("path_ratio.auc", "path length / chord, AUC pooled", 0.46),
    _auc("path_ratio.auc_within", "path length / chord, AUC within participant", 0.47),
    Figure("log_peak_speed.sd_between", "log peak speed, between-participant s.d.", "0.35 to 0.42", 0.30, 0.47,
           "the real range +-0.05"),
    Figure("log_peak_speed.sd_within", "log peak speed, within-participant s.d.", "0.35 to 0.42", 0.30, 0.47,
           "the real range +-0.05"),
    Figure("log_peak_speed.condition_effect", "log peak speed, condition effect (full - empty)", "-0.34", -0.44, -0.24,
           "+-0.10"),
    Figure("speed_ratio.min", "per participant log(full/empty median peak speed), the lowest",
           "-0.79 (one slows down a lot)", -0.95, -0.60, "one participant slows down a lot: -0.79 +-0.15 or more"),
    Figure("speed_ratio.n_barely", "participants with a log speed ratio in [-0.2, 0] (barely slow down)",
           "2 of 4 (-0.09, -0.09)", 2, 3, "at least two, and not most"),
    Figure("length_ratio.min", "per participant log(full/empty median recording length), the lowest",
           "-0.30 (one is faster with the full cup)", -0.50, -0.10, "one participant below -0.10"),
    Figure("length_ratio.max", "per participant log(full/empty median recording length), the highest",
           "+0.55", 0.35, 0.80, "+0.55 -0.20 / +0.25"),
    Figure("object.red-cup.condition_effect", "condition effect on log peak speed, red cup", "strong", -1.2, -0.45,
           "strong: clearly more than the -0.34 average"),
    Figure("object.champagne.condition_effect", "condition effect on log peak speed, champagne glass", "weak",
           -0.40, -0.08, "weak: a fraction of the red cup's"),
    Figure("object.plastic-cup.condition_effect", "condition effect on log peak speed, plastic cup", "absent",
           -0.10, 0.10, "absent: within +-0.10"),
    Figure("corr.log_speed_log_reach", "correlation of log peak speed and log reach", "0.84", 0.74, 0.92, "+-0.10 (0.92 at most)"),
    Figure("corr.log_speed_log_duration", "correlation of log peak speed and log main-movement duration",
           "0.3 to 0.45", 0.20, 0.55, "the real range +-0.10"),
    Figure("log_recording_length.mean_empty", "log recording length, mean, empty", "-0.05", -0.20, 0.10, "+-0.15"),
    Figure("log_recording_length.sd_empty", "log recording length, s.d., empty", "0.44", 0.32, 0.56, "+-0.12"),
    Figure("log_recording_length.mean_full", "log recording length, mean, full", "0.22", 0.07, 0.37, "+-0.15"),
    Figure("log_recording_length.sd_full", "log recording length, s.d., full", "0.78", 0.60, 0.96, "+-0.18"),
    Figure("log_main_duration.mean_empty", "log main-movement duration, mean, empty", "-0.54", -0.69, -0.39, "+-0.15"),
    Figure("log_main_duration.sd_empty", "log main-movement duration, s.d., empty", "0.42", 0.30, 0.54, "+-0.12"),
    Figure("log_main_duration.mean_full", "log main-movement duration, mean, full", "-0.48", -0.63, -0.33, "+-0.15"),
    Figure("log_main_duration.sd_full", "log main-movement duration, s.d., full", "0.49", 0.37, 0.61, "+-0.12"),
    Figure("log_peak_speed.mean_empty", "log peak speed, mean, empty", "-0.88", -1.03, -0.73, "+-0.15"),
    Figure("log_peak_speed.sd_empty", "log peak speed, s.d., empty", "0.50", 0.38, 0.62, "+-0.12"),
    Figure("log_peak_speed.mean_full", "log peak speed, mean, full", "-1.22", -1.37, -1.07, "+-0.15"),
    Figure("log_peak_speed.sd_full", "log peak speed, s.d., full", "0.50", 0.38, 0.62, "+-0.12"),
    Figure("log_reach.mean_empty", "log reach, mean, empty", "-2.16", -2.31, -2.01, "+-0.15"),
    Figure("log_reach.sd_empty", "log reach, s.d., empty", "0.60", 0.45, 0.75, "+-0.15"),
    Figure("log_reach.mean_full", "log reach, mean, full", "-2.32", -2.47, -2.17, "+-0.15"),
    Figure("log_reach.sd_full", "log reach, s.d., full", "0.86", 0.66, 1.06, "+-0.20"),
    Figure("lopo.recording_length", "recording-length threshold, balanced accuracy LOPO", "0.65", 0.55, 0.75, _LOPO),
    Figure("lopo.peak_speed", "peak-speed threshold, balanced accuracy LOPO", "0.63", 0.53, 0.73, _LOPO),
    Figure("lopo.logistic", "logistic regression, 7 whole-trial features, balanced accuracy LOPO", "0.72", 0.62, 0.82, _LOPO),
    Figure("lopo.logistic_within", "the same, features standardised within the participant", "0.76", 0.66, 0.86, _LOPO),
)


@dataclass(frozen=True)
class Row:
    """One line of the calibration table."""

    figure: Figure
    value: float
    inside: bool
    note: str


def calibration_table(values: Mapping[str, float], notes: Mapping[str, str] | None = None) -> list[Row]:
    """Each figure of :data:`REAL` with the cohort's value, whether it lands in the band, and
    ``notes[key]`` (why a figure is out, or a remark)."""
    notes = notes or {}
    rows = []
    for f in REAL:
        v = values[f.key]
        rows.append(Row(f, v, bool(f.lo <= v <= f.hi), notes.get(f.key, "")))
    return rows


def fmt_value(key: str, v: float) -> str:
    """A figure's value as the table prints it."""
    if key in ("moving_at_start", "peak_in_first_tenth", "moving_at_end", "away_after_stop", "second_movement",
               "fastest_in_last_tenth", "zero_pause"):
        return f"{100 * v:.0f} %"
    if key == "speed_ratio.n_barely":
        return f"{v:.0f}"
    return f"{v:.3g}" if abs(v) < 10 else f"{v:.1f}"


def table_markdown(rows: Sequence[Row], n_trials: int) -> str:
    """The calibration table as Markdown."""
    out = [f"| figure | real (77 trials) | band | cohort ({n_trials} trials) | in band | note |",
           "|---|---|---|---|---|---|"]
    for r in rows:
        f = r.figure
        share = f.key in ("moving_at_start", "peak_in_first_tenth", "moving_at_end", "away_after_stop",
                          "second_movement", "fastest_in_last_tenth", "zero_pause")
        band = f"{100 * f.lo:.0f} to {100 * f.hi:.0f} %" if share else f"{f.lo:g} to {f.hi:g}"
        out.append(f"| {f.what} | {f.real} | {band} | {fmt_value(f.key, r.value)} | {'yes' if r.inside else '**no**'} | "
                   f"{r.note} |")
    return "\n".join(out) + "\n"
