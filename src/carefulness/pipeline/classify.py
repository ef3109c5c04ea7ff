"""Every classifier on a set of trials, in either mode: the engine the replay and the model selection share.

A *mode* says what the classifiers see:

* ``causal`` (the default, what a robot would know): each trial's causal
  stream (:func:`carefulness.kinematics.causal_stream`) from its causal onset
  to its causal stop, ``x`` towards a target known before the motion, times
  since the recording's first sample; decisions by the causal commitment rule
  (:mod:`carefulness.belief.decision`), announced at the step they are made.
* ``offline`` (the hindsight analysis, labelled so): the reach segmented with
  the whole recording, centred filters, ``x`` towards the trial's own final
  point, times since the reach's onset; besides the commitment rule, the
  lock-in step (the step after which the label never changes).

The classifiers: the paper's Eq. 3 (``paper``), the sequential likelihood
ratio over the same models (``llr``), logistic regression on 1-D prefix
features (``baseline``), on 3-D prefix features with per-participant
calibration (``transfer``), and three reference rules: the training majority
(``majority``), the time elapsed so far against a threshold
(``elapsed_threshold``: recording length so far) and the peak speed so far
(``peak_speed_threshold``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import polars as pl

from carefulness.belief import PaperClassifier, PrefixFeatureBaseline, SequentialLLRClassifier
from carefulness.belief.decision import commit
from carefulness.belief.results import lock_in_step
from carefulness.belief.threshold import MajorityClassifier, ThresholdClassifier
from carefulness.belief.transfer import TransferClassifier
from carefulness.features import prefix_features
from carefulness.schema import TRIAL_KEY
from carefulness.trial import LABELS

__all__ = [
    "CLASSIFIERS", "MODES", "ClassifierOutput", "Hyperparameters", "TrialInput", "balanced_accuracy",
    "inputs_from", "output_of", "run_classifiers",
]

#: Every classifier, in report order.
CLASSIFIERS = ("paper", "llr", "baseline", "transfer", "majority", "elapsed_threshold", "peak_speed_threshold")
#: The modes: causal (the default) and the labelled hindsight analysis.
MODES = ("causal", "offline")


@dataclass(frozen=True)
class TrialInput:
    """One trial as one mode's classifiers see it (SI units, capture frame).

    ``t`` [s]: since the recording's first sample (causal) or the reach's
    onset (offline); ``step0``: the row of the mode's table the first step
    is (causal: the causal onset); ``recording_s``: the whole recording's
    length [s] up to the causal stop (causal) or of the reach (offline).
    """

    key: tuple[str, str, str, str]
    label: str | None
    task: str
    t: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    position: np.ndarray
    speed: np.ndarray
    step0: int

    @property
    def participant(self) -> str:
        return self.key[0]

    @property
    def n_steps(self) -> int:
        return int(self.t.size)


def inputs_from(df: pl.DataFrame, mode: str) -> list[TrialInput]:
    """Per trial (sorted by key), the inputs of ``mode`` from its table (trials or streams)."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if df.height == 0:
        return []
    keys = list(TRIAL_KEY)
    out = []
    for key, g in df.sort([*keys, "step"]).group_by(keys, maintain_order=True):
        if mode == "causal":
            active = g["active"].to_numpy()
            # a stream whose speed never reached onset_speed: the classifiers see all of it (never dropped)
            first = int(np.argmax(active)) if active.any() else 0
            if active.any():
                g = g.filter(pl.col("active"))
        else:
            first = 0
        out.append(TrialInput(
            key=tuple(str(k) for k in key), label=g["label"][0], task=str(g["task"][0]),
            t=g["t"].to_numpy(), x=g["x"].to_numpy(), xdot=g["xdot"].to_numpy(),
            position=g.select("px", "py", "pz").to_numpy(), speed=g["speed"].to_numpy(), step0=first,
        ))
    return out


@dataclass(frozen=True)
class Hyperparameters:
    """Every classifier setting the model selection chooses (``selection.json``).

    ``*_commit``: commitment thresholds on the probability of the leading
    label (:func:`carefulness.belief.decision.commit`).
    """

    n_components: int = 4
    eps: float = 4.0
    paper_commit: float = 0.6
    llr_commit: float = 0.99
    baseline_C: float = 1.0
    baseline_commit: float = 0.8
    transfer_C: float = 1.0
    transfer_calibration: str = "participant"
    transfer_commit: float = 0.8

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Hyperparameters:
        return cls(**{k: d[k] for k in cls.__dataclass_fields__})


@dataclass
class ClassifierOutput:
    """One classifier on a list of trials: per trial P(careful) after each step, and its decisions.

    ``final_label``: the leading label after the last step (1 careful, 0 not
    careful, -1 tie); ``decision_step``/``decision_label``/``decision_p``: the
    causal commitment (-1: undecided); ``lock_in``: the hindsight lock-in step.
    ``extra``: per trial arrays some classifiers keep (paper: beliefs and f).
    """

    p: list[np.ndarray]
    final_label: np.ndarray
    decision_step: np.ndarray
    decision_label: np.ndarray
    decision_p: np.ndarray
    lock_in: np.ndarray
    extra: dict[str, list[np.ndarray]] = field(default_factory=dict)


def _pad(p: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    lens = np.array([a.size for a in p], np.int64)
    out = np.full((len(p), int(lens.max()) if len(p) else 0), np.nan)
    for i, a in enumerate(p):
        out[i, : a.size] = a
    return out, lens


def output_of(p: list[np.ndarray], threshold: float, extra: dict[str, list[np.ndarray]] | None = None) -> ClassifierOutput:
    """Decisions and labels of per-step P(careful) (commitment at ``threshold``)."""
    P, lens = _pad(p)
    d = commit(P, threshold, lens)
    last = np.array([a[-1] for a in p])
    final = np.where(last > 0.5, 1, np.where(last < 0.5, 0, -1)).astype(np.int8)
    labels = np.where(P > 0.5, 1, np.where(P < 0.5, 0, -1)).astype(np.int8)
    return ClassifierOutput(p=p, final_label=final, decision_step=d.step, decision_label=d.label,
                            decision_p=d.proba, lock_in=lock_in_step(labels, lens), extra=extra or {})


def _y(trials: Sequence[TrialInput]) -> list[str]:
    return [str(t.label) for t in trials]


def _features(trials: Sequence[TrialInput], rate_hz: float) -> list[np.ndarray]:
    return [prefix_features(t.t, t.position, t.speed, rate_hz) for t in trials]


def run_classifiers(
    models: Sequence[Any],
    hp: Hyperparameters,
    train: Sequence[TrialInput],
    test: Sequence[TrialInput],
    *,
    dt: float,
    correlation_time_s: float,
    which: Sequence[str] = CLASSIFIERS,
) -> dict[str, ClassifierOutput]:
    """Fit what needs fitting on ``train`` (labelled trials only), run every classifier of ``which`` on ``test``.

    ``models``: the fold's (not_careful, careful) SEDS models. ``dt`` [s]:
    the step of the paper's update and the LLR; ``correlation_time_s``: the
    LLR's sample weighting.
    """
    train = [t for t in train if t.label in LABELS]
    out: dict[str, ClassifierOutput] = {}
    if not test:
        return out
    xs = [t.x for t in test]
    xds = [t.xdot for t in test]
    ts = [t.t - t.t[0] for t in test]
    if "paper" in which:
        r = PaperClassifier(models, eps=hp.eps, dt=dt).replay_batch(xs, xds, times=ts)
        p = [r.proba[i, : r.lengths[i], 1] for i in range(r.n_trials)]
        out["paper"] = output_of(p, hp.paper_commit, {
            "f_not_careful": [r.f[i, : r.lengths[i], 0] for i in range(r.n_trials)],
            "f_careful": [r.f[i, : r.lengths[i], 1] for i in range(r.n_trials)],
        })
    if "llr" in which:
        th = math.log(hp.llr_commit / (1.0 - hp.llr_commit))
        r = SequentialLLRClassifier(models, threshold=th, dt=dt, correlation_time_s=correlation_time_s).replay_batch(
            xs, xds, times=ts)
        out["llr"] = output_of([r.proba[i, : r.lengths[i], 1] for i in range(r.n_trials)], hp.llr_commit,
                               {"llr": [r.llr[i, : r.lengths[i]] for i in range(r.n_trials)]})
    if "baseline" in which:
        b = PrefixFeatureBaseline(C=hp.baseline_C, dt=dt).fit(
            [t.x for t in train], [t.xdot for t in train], _y(train), times=[t.t - t.t[0] for t in train])
        r = b.replay_batch(xs, xds, times=ts)
        out["baseline"] = output_of([r.proba[i, : r.lengths[i], 1] for i in range(r.n_trials)], hp.baseline_commit)
    if "transfer" in which:
        rate = 1.0 / dt
        clf = TransferClassifier(C=hp.transfer_C, calibration=hp.transfer_calibration, rate_hz=rate).fit(
            _features(train, rate), _y(train), [t.participant for t in train])
        p = clf.predict_proba_trials(_features(test, rate), [t.participant for t in test])
        out["transfer"] = output_of(p, hp.transfer_commit)
    if "majority" in which:
        m = MajorityClassifier().fit(_y(train))
        out["majority"] = output_of(m.predict_proba_trials([t.n_steps for t in test]), 1.0)
    if "elapsed_threshold" in which:
        c = ThresholdClassifier("elapsed").fit([t.t[-1] for t in train], _y(train))
        out["elapsed_threshold"] = output_of(c.predict_proba_trials([t.t for t in test]), 1.0)
    if "peak_speed_threshold" in which:
        c = ThresholdClassifier("peak_speed").fit([float(t.speed.max()) for t in train], _y(train))
        out["peak_speed_threshold"] = output_of(
            c.predict_proba_trials([np.maximum.accumulate(t.speed) for t in test]), 1.0)
    return out


def balanced_accuracy(pred: np.ndarray, truth: np.ndarray) -> float:
    """Mean over the two labels of the share predicted right; a prediction of -1 (none) counts as wrong."""
    pred, truth = np.asarray(pred), np.asarray(truth)
    rates = [float(np.mean(pred[truth == c] == c)) for c in (0, 1) if np.any(truth == c)]
    return float(np.mean(rates)) if rates else math.nan
