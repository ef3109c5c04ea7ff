"""When a classifier commits: the causal commitment rule shared by every classifier.

A decision is announced at the first step at which the classifier's
probability of its leading label reaches ``threshold``: ``max(p, 1 - p) >=
threshold`` with ``p = P(careful)`` after that step. It is known then, from
the samples up to that step only. A classifier that never reaches it by the
end of the motion is *undecided* (a robot then handles the cup carefully).
For the paper's classifier ``p`` is the belief ``b_careful``; for the
sequential likelihood ratio, ``|LLR| >= log(threshold / (1 - threshold))``.

This is the online counterpart of :func:`carefulness.belief.results.lock_in_step`
(the step after which the label never changes, known only in hindsight).
No file I/O.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Decisions", "commit"]


@dataclass(frozen=True)
class Decisions:
    """Per trial: ``step`` of the commitment (-1: undecided), ``label`` (1 careful, 0 not careful, -1 none)
    and ``proba`` (P(careful) at the commitment, NaN when undecided)."""

    step: NDArray[np.int64]
    label: NDArray[np.int8]
    proba: NDArray[np.float64]

    @property
    def decided(self) -> NDArray[np.bool_]:
        return self.step >= 0


def commit(p_careful: ArrayLike, threshold: float, lengths: ArrayLike | None = None) -> Decisions:
    """The causal decisions of padded per-step probabilities.

    Args:
        p_careful: (N, T_max) P(careful) after each step (NaN or anything past
            a trial's length is ignored), or (T,) for one trial.
        threshold: in [0.5, 1]; 1 commits only on certainty (P of 0 or 1).
        lengths: (N,) steps per trial (default: all of T_max).
    """
    if not 0.5 <= threshold <= 1.0:
        raise ValueError(f"a commitment threshold is in [0.5, 1], got {threshold!r}")
    p = np.atleast_2d(np.asarray(p_careful, float))
    n, tmax = p.shape
    lens = np.full(n, tmax, np.int64) if lengths is None else np.asarray(lengths, np.int64)
    valid = np.arange(tmax)[None, :] < lens[:, None]
    conf = np.where(valid, np.maximum(p, 1.0 - p), -np.inf)
    # a tie (p = 0.5) has no leading label: it never commits, whatever the threshold
    hit = (np.nan_to_num(conf, nan=-np.inf) >= threshold - 1e-12) & (p != 0.5)
    any_hit = hit.any(axis=1)
    first = np.argmax(hit, axis=1)
    rows = np.arange(n)
    step = np.where(any_hit, first, -1).astype(np.int64)
    at = p[rows, first]
    label = np.where(any_hit, np.where(at >= 0.5, 1, 0), -1).astype(np.int8)
    proba = np.where(any_hit, at, np.nan)
    return Decisions(step=step, label=label, proba=proba)
