"""The paper's classifier: belief adaptation of Duarte et al. 2020, Eq. 3.

Streaming (:meth:`PaperClassifier.step`) and batched replay
(:meth:`PaperClassifier.replay_batch`) over the one implementation of the
rule in :mod:`carefulness.belief.rule`. No file I/O.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from carefulness.belief.model import DSModel, ModelEvaluator
from carefulness.belief.results import (
    BatchResult,
    FloatArray,
    TrialResult,
    assemble_batch,
    leader_labels,
    pad_trials,
)
from carefulness.belief.rule import ARRAY_OPS, SCALAR_OPS, eq3_update
from carefulness.trial import LABELS

__all__ = ["PaperClassifier"]


class PaperClassifier:
    """Belief adaptation of Duarte et al. 2020, Eq. 3 (after Khoramshahi and Billard 2019).

    State: beliefs ``b = (b_not_careful, b_careful)``, initially ``b0``
    (default uniform, (0.5, 0.5)). At each step, given ``x`` [m], ``xdot``
    [m/s], with ``b`` the belief before the update::

        f_i     = f_i(x)                                       [m/s]
        xdot_d  = sum_i b_i f_i                                [m/s]
        e       = xdot - xdot_d                                [m/s]
        bhat_i  = eps * (e * f_i + (b_i - 0.5) * f_i**2)       [1/s]

    Winner-take-all (WTA), as implemented by
    :func:`carefulness.belief.rule.winner_take_all`::

        w       = argmax_i bhat_i            (first index on an exact tie)
        u_i     = bhat_i - (1/n) sum_j bhat_j                      (centring)
        u_i     = 0  if i != w and (u_i > 0 or (b_i <= 0 and u_i < 0))
        u_w     = - sum_{i != w} u_i         (sum u = 0; only the winner rises)

    then ``b_i <- clip(b_i + u_i * dt, 0, 1)`` and ``b <- b / sum(b)``
    (:func:`carefulness.belief.rule.eq3_update`).

    For the two labels used here the WTA reduces to plain centring,
    ``u_careful = -u_not_careful = (bhat_careful - bhat_not_careful) / 2``
    (up to rounding: computed as ``-(bhat_loser - mean)``); the other clauses
    matter only for more than two models or an exhausted loser. "The winner" is
    the label with the largest raw update, not the label with the largest
    belief: the belief leader is favoured through the ``(b_i - 0.5) f_i^2``
    term of ``bhat``, which makes Eq. 3 lock in early (see
    :func:`carefulness.belief.evaluation.decision_step_distribution`).

    Args:
        models: one :class:`DSModel` per label, in ``labels`` order.
        eps: adaptation rate ``eps`` [s/m^2] (selected per fold from the config grid ``selection.eps``).
        dt: step [s] (config ``classifier.dt``).
        labels: label names, default ``("not_careful", "careful")``.
        b0: initial beliefs, default uniform.

    Attributes:
        evaluators: one :class:`~carefulness.belief.model.ModelEvaluator` per
            model (``fast_f`` tells whether the fast 1-D GMR is used).
    """

    name = "paper_eq3"

    def __init__(
        self,
        models: Sequence[DSModel],
        eps: float,
        dt: float,
        labels: Sequence[str] = LABELS,
        b0: Sequence[float] | None = None,
    ) -> None:
        if len(models) != len(labels) or len(models) < 2:
            raise ValueError("need one model per label, at least two")
        if not (eps > 0 and dt > 0):
            raise ValueError("eps and dt must be positive")
        self.models = list(models)
        self.labels = tuple(labels)
        self.eps = float(eps)
        self.dt = float(dt)
        self.n = len(models)
        self.evaluators = tuple(ModelEvaluator(m) for m in self.models)
        b0 = [1.0 / self.n] * self.n if b0 is None else [float(v) for v in b0]
        if len(b0) != self.n or abs(sum(b0) - 1.0) > 1e-12 or min(b0) < 0:
            raise ValueError("b0 must be n non-negative beliefs summing to 1")
        self.b0 = b0
        self._fs = [ev.f_scalar for ev in self.evaluators]
        self._rng = range(self.n)
        self._out = np.empty(self.n)
        self._f_out = np.empty(self.n)
        self.reset()

    # -- streaming -------------------------------------------------------------
    def reset(self) -> None:
        """Back to the initial beliefs, before the first step."""
        self._b = list(self.b0)
        self._f = [0.0] * self.n
        self.error = math.nan
        self.n_steps = 0
        self._out[:] = self._b

    @property
    def beliefs(self) -> FloatArray:
        """Current beliefs (n,) (a buffer overwritten by the next step)."""
        return self._out

    @property
    def f(self) -> FloatArray:
        """``f_i(x)`` of the last step [m/s], (n,) (a buffer, overwritten)."""
        self._f_out[:] = self._f
        return self._f_out

    def step(self, x: float, xdot: float) -> FloatArray:
        """One update with the sample ``(x [m], xdot [m/s])``; returns the beliefs.

        The returned array is an internal buffer, overwritten by the next step
        (copy it to keep it). The step's ``f_i(x)`` and ``e`` are available as
        :attr:`f` and :attr:`error`.
        """
        f, fs = self._f, self._fs
        for i in self._rng:
            f[i] = fs[i](x)
        b, self.error = eq3_update(self._b, f, xdot, self.eps, self.dt, SCALAR_OPS)
        self._b = b
        out = self._out
        for i in self._rng:
            out[i] = b[i]
        self.n_steps += 1
        return out

    def run_trial(self, x: ArrayLike, xdot: ArrayLike, t: ArrayLike | None = None) -> TrialResult:
        """One trial through the streaming face (``reset`` then ``step`` per sample)."""
        x = np.asarray(x, float).ravel()
        xdot = np.asarray(xdot, float).ravel()
        T = x.size
        P = np.empty((T, self.n))
        F = np.empty((T, self.n))
        E = np.empty(T)
        self.reset()
        for k in range(T):
            P[k] = self.step(float(x[k]), float(xdot[k]))
            F[k] = self._f
            E[k] = self.error
        _, _, TT, mask, lens = pad_trials([x], [xdot], None if t is None else [t], self.dt)
        res = assemble_batch(self.name, self.labels, P[None], leader_labels(P)[None], TT, mask, lens,
                             f=F[None], error=E[None])
        return res.trial(0)

    # -- batch -----------------------------------------------------------------
    def replay_batch(
        self,
        xs: Sequence[ArrayLike] | FloatArray,
        xdots: Sequence[ArrayLike] | FloatArray,
        times: Sequence[ArrayLike] | FloatArray | None = None,
        lengths: ArrayLike | None = None,
    ) -> BatchResult:
        """Replay many trials at once, vectorised over trials.

        The same rule as :meth:`step` (:func:`~carefulness.belief.rule.eq3_update`
        on arrays over trials); ``f_i(x)`` is evaluated for all samples up
        front, since it does not depend on the beliefs. Results equal the
        streaming face's to ~1e-15; bitwise where ``np.exp`` and ``math.exp``
        agree (the only difference is in evaluating ``f_i(x)``).

        Args:
            xs, xdots: per-trial x [m] and xdot [m/s]: a sequence of 1-D arrays,
                or 2-D ``(N, T_max)`` with ``lengths``.
            times: per-trial timestamps [s] (default ``k * dt``); decision times
                are measured from each trial's first sample (motion onset).
            lengths: steps per trial for 2-D input.
        """
        X, XD, TT, mask, lens = pad_trials(xs, xdots, times, self.dt, lengths)
        N, Tm = X.shape
        n, eps, dt = self.n, self.eps, self.dt
        F = np.stack([ev.f_vec(X) for ev in self.evaluators], axis=-1)  # (N, Tm, n)
        F = np.ascontiguousarray(F.transpose(1, 2, 0))  # (Tm, n, N)
        P = np.empty((Tm, n, N))
        E = np.empty((Tm, N))
        M = np.ascontiguousarray(mask.T)
        full = M.all(axis=1)
        XDT = np.ascontiguousarray(XD.T)
        b = [np.full(N, v) for v in self.b0]
        for k in range(Tm):
            nb, E[k] = eq3_update(b, F[k], XDT[k], eps, dt, ARRAY_OPS)
            if full[k]:
                b = nb
            else:  # finished trials keep their beliefs
                m = M[k]
                b = [np.where(m, nb[i], b[i]) for i in range(n)]
            for i in range(n):
                P[k, i] = b[i]
        P = P.transpose(2, 0, 1)
        return assemble_batch(
            self.name, self.labels, P, leader_labels(P), TT, mask, lens,
            f=np.where(mask[..., None], F.transpose(2, 0, 1), np.nan), error=np.where(mask, E.T, np.nan),
        )
