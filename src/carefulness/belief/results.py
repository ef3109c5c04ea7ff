"""What a classifier returns: one trial (:class:`TrialResult`) or many, padded (:class:`BatchResult`).

Also the helpers every classifier shares to get there: padding ragged trials
(:func:`pad_trials`), the per-step leading label (:func:`leader_labels`),
the lock-in decision step (:func:`lock_in_step`), assembling a result
(:func:`assemble_batch`) and reading labels given as names or indices
(:func:`label_index`).

Units: ``x`` [m], ``xdot`` [m/s], time [s] since the trial's first sample
(motion onset). A label is an index into the result's ``labels`` tuple,
``-1`` meaning *no leader* (an exact tie, or padding). No file I/O.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BatchResult",
    "FloatArray",
    "TrialResult",
    "assemble_batch",
    "label_index",
    "leader_labels",
    "lock_in_step",
    "pad_trials",
]

FloatArray = NDArray[np.float64]


@dataclass
class TrialResult:
    """One trial through one classifier.

    Attributes:
        classifier: name of the classifier.
        labels: label names, in model order.
        time: time since motion onset of each step [s], (T,).
        proba: per-step probability (the paper's classifier: belief) of each
            label, (T, n_labels).
        label: per-step prediction, (T,), index into ``labels``, -1 = none.
        final_label: prediction after the last step (-1 = exact tie).
        decision_step: step index from which the prediction never changes
            (:func:`lock_in_step`), or the LLR's threshold crossing.
        decision_time: ``time[decision_step]`` [s] since onset.
        f: per-step ``f_i(x)`` [m/s], (T, n_labels) (paper classifier only).
        error: per-step ``e = xdot - sum_i b_i f_i(x)`` [m/s], (T,) (paper only;
            the ``b`` used is the belief *before* the step's update).
        llr: per-step log-likelihood ratio careful vs not careful (LLR only).
        committed: whether the LLR crossed its threshold (LLR only).
    """

    classifier: str
    labels: tuple[str, ...]
    time: FloatArray
    proba: FloatArray
    label: NDArray[np.int8]
    final_label: int
    decision_step: int
    decision_time: float
    f: FloatArray | None = None
    error: FloatArray | None = None
    llr: FloatArray | None = None
    committed: bool | None = None

    @property
    def final_proba(self) -> FloatArray:
        """Per-label probability after the last step, (n_labels,)."""
        return self.proba[-1]

    @property
    def final_label_name(self) -> str | None:
        """Name of the final label, or None on a tie."""
        return None if self.final_label < 0 else self.labels[self.final_label]


@dataclass
class BatchResult:
    """Many trials through one classifier, padded to ``(n_trials, T_max)``.

    Padding (``~mask``) holds NaN in float arrays and -1 in ``label``. Fields
    as in :class:`TrialResult`, with a leading trial axis; ``lengths`` (N,)
    gives each trial's number of steps.
    """

    classifier: str
    labels: tuple[str, ...]
    lengths: NDArray[np.int64]
    mask: NDArray[np.bool_]
    time: FloatArray
    proba: FloatArray
    label: NDArray[np.int8]
    final_label: NDArray[np.int64]
    final_proba: FloatArray
    decision_step: NDArray[np.int64]
    decision_time: FloatArray
    f: FloatArray | None = None
    error: FloatArray | None = None
    llr: FloatArray | None = None
    committed: NDArray[np.bool_] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def n_trials(self) -> int:
        """Number of trials."""
        return int(self.lengths.size)

    @property
    def p_careful(self) -> FloatArray:
        """Final probability of ``careful`` per trial, (N,)."""
        return self.final_proba[:, self.labels.index("careful")]

    def trial(self, i: int) -> TrialResult:
        """Trial ``i`` as a :class:`TrialResult` (copies, padding removed)."""
        n = int(self.lengths[i])
        sl = slice(0, n)
        return TrialResult(
            classifier=self.classifier,
            labels=self.labels,
            time=self.time[i, sl].copy(),
            proba=self.proba[i, sl].copy(),
            label=self.label[i, sl].copy(),
            final_label=int(self.final_label[i]),
            decision_step=int(self.decision_step[i]),
            decision_time=float(self.decision_time[i]),
            f=None if self.f is None else self.f[i, sl].copy(),
            error=None if self.error is None else self.error[i, sl].copy(),
            llr=None if self.llr is None else self.llr[i, sl].copy(),
            committed=None if self.committed is None else bool(self.committed[i]),
        )


def pad_trials(
    xs: Sequence[ArrayLike] | FloatArray,
    xdots: Sequence[ArrayLike] | FloatArray,
    times: Sequence[ArrayLike] | FloatArray | None,
    dt: float,
    lengths: ArrayLike | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_], NDArray[np.int64]]:
    """Pad ragged trials to ``(N, T_max)``; return x, xdot, time since onset, mask, lengths.

    ``xs``/``xdots``: a sequence of 1-D arrays, or 2-D arrays ``(N, T_max)``
    with ``lengths`` (default: all ``T_max``). ``times``: per-step timestamps
    [s] in the same layout (only differences from the trial's first sample are
    used), or None for ``k * dt`` (``dt`` [s]). Padding is filled with 0 (x,
    xdot) and NaN (time).

    Raises:
        ValueError: no trials, an empty trial, unequal lengths, or a
            non-finite x or xdot.
    """
    if isinstance(xs, np.ndarray) and xs.ndim == 2:
        n, tmax = xs.shape
        lens = np.full(n, tmax, np.int64) if lengths is None else np.asarray(lengths, np.int64)
        xs_l = [xs[i, : lens[i]] for i in range(n)]
        xd_l = [np.asarray(xdots)[i, : lens[i]] for i in range(n)]
        t_l = None if times is None else [np.asarray(times)[i, : lens[i]] for i in range(n)]
    else:
        xs_l = [np.asarray(a, float).ravel() for a in xs]
        xd_l = [np.asarray(a, float).ravel() for a in xdots]
        t_l = None if times is None else [np.asarray(a, float).ravel() for a in times]
        lens = np.array([a.size for a in xs_l], np.int64)
    n = len(xs_l)
    if len(xd_l) != n or (t_l is not None and len(t_l) != n):
        raise ValueError("xs, xdots (and times) must hold the same number of trials")
    if n == 0:
        raise ValueError("no trials")
    if np.any(lens < 1):
        raise ValueError("every trial needs at least one sample")
    tmax = int(lens.max())
    X = np.zeros((n, tmax))
    XD = np.zeros((n, tmax))
    TT = np.full((n, tmax), np.nan)
    mask = np.arange(tmax)[None, :] < lens[:, None]
    for i in range(n):
        L = int(lens[i])
        if xd_l[i].size != L or (t_l is not None and t_l[i].size != L):
            raise ValueError(f"trial {i}: x, xdot (and t) must have equal lengths")
        X[i, :L] = xs_l[i]
        XD[i, :L] = xd_l[i]
        TT[i, :L] = (t_l[i] - t_l[i][0]) if t_l is not None else np.arange(L) * dt
    if not (np.all(np.isfinite(X[mask])) and np.all(np.isfinite(XD[mask]))):
        raise ValueError("x and xdot must be finite (gaps are handled in kinematics)")
    return X, XD, TT, mask, lens


def leader_labels(proba: ArrayLike) -> NDArray[np.int8]:
    """Per-step leading label: argmax over the last axis, -1 on an exact tie or NaN.

    Args:
        proba: (..., n_labels) beliefs or probabilities.
    """
    proba = np.asarray(proba, float)
    am = np.argmax(np.nan_to_num(proba, nan=-np.inf), axis=-1)
    mx = np.take_along_axis(proba, am[..., None], axis=-1)
    ties = np.sum(proba == mx, axis=-1) > 1
    out = am.astype(np.int8)
    out[ties | np.isnan(mx[..., 0])] = -1
    return out


def lock_in_step(labels: ArrayLike, lengths: ArrayLike | None = None) -> NDArray[np.int64]:
    """First step after which the per-step label never changes (0-based).

    ``s`` is the smallest index with ``labels[t] == labels[L-1]`` for every
    ``s <= t < L``. A leader sequence ``[-1, 1, 0, 0, 1, 1]`` gives 4; a
    constant one gives 0. Steps labelled -1 (no leader) count as a different
    label, so a trial that ends in a tie locks in at its last run of ties.

    Args:
        labels: per-step labels, (T,) or (N, T_max).
        lengths: (N,) steps per trial (default: all of T_max).

    Returns:
        (N,) int64 (or a 0-d array for 1-D input).
    """
    lab = np.asarray(labels)
    one = lab.ndim == 1
    lab = np.atleast_2d(lab)
    n, tmax = lab.shape
    lens = np.full(n, tmax, np.int64) if lengths is None else np.asarray(lengths, np.int64)
    final = lab[np.arange(n), lens - 1]
    valid = np.arange(tmax)[None, :] < lens[:, None]
    diff = (lab != final[:, None]) & valid
    anyd = diff.any(axis=1)
    last = tmax - 1 - np.argmax(diff[:, ::-1], axis=1)
    out = np.where(anyd, last + 1, 0).astype(np.int64)
    return out[0] if one else out


def assemble_batch(
    name: str,
    labels: tuple[str, ...],
    proba: FloatArray,
    label: NDArray[np.int8],
    TT: FloatArray,
    mask: NDArray[np.bool_],
    lens: NDArray[np.int64],
    decision_step: NDArray[np.int64] | None = None,
    **extras: Any,
) -> BatchResult:
    """Assemble a :class:`BatchResult` from padded ``(N, T_max, ...)`` arrays.

    Pads ``proba`` with NaN and ``label`` with -1 outside ``mask``; takes the
    final label and probability at each trial's last step; decision steps by
    :func:`lock_in_step` unless given. ``extras``: the optional fields
    (``f``, ``error``, ``llr``, ``committed``), stored as given.
    """
    n = lens.size
    proba = np.where(mask[..., None], proba, np.nan)
    label = np.where(mask, label, -1).astype(np.int8)
    last = lens - 1
    rows = np.arange(n)
    ds = lock_in_step(label, lens) if decision_step is None else decision_step
    return BatchResult(
        classifier=name,
        labels=tuple(labels),
        lengths=lens,
        mask=mask,
        time=TT,
        proba=proba,
        label=label,
        final_label=label[rows, last].astype(np.int64),
        final_proba=proba[rows, last].copy(),
        decision_step=ds.astype(np.int64),
        decision_time=TT[rows, ds],
        **extras,
    )


def label_index(y: ArrayLike, labels: tuple[str, ...]) -> NDArray[np.int64]:
    """Labels as indices into ``labels`` (accepts names or indices)."""
    arr = np.asarray(y)
    if arr.dtype.kind in "USO":
        return np.array([labels.index(str(v)) for v in arr], np.int64)
    return arr.astype(np.int64)
