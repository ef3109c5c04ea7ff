"""The paper's belief update (Duarte et al. 2020, Eq. 3) with winner-take-all, written once.

At each step, with ``b`` the beliefs before the update, ``f_i = f_i(x)``
[m/s] the models' velocities at the sample's ``x`` [m], ``xdot`` [m/s] the
sample's velocity, ``eps`` [s/m^2] the adaptation rate and ``dt`` [s] the
step::

    xdot_d  = sum_i b_i f_i                                [m/s]
    e       = xdot - xdot_d                                [m/s]
    bhat_i  = eps * (e * f_i + (b_i - 0.5) * f_i**2)       [1/s]

winner-take-all (:func:`winner_take_all`)::

    w       = argmax_i bhat_i            (first index on an exact tie)
    u_i     = bhat_i - (1/n) sum_j bhat_j                      (centring)
    u_i     = 0  if i != w and (u_i > 0 or (b_i <= 0 and u_i < 0))
    u_w     = - sum_{i != w} u_i         (sum u = 0; only the winner rises)

then ``b_i <- clip(b_i + u_i * dt, 0, 1)`` and ``b <- b / sum(b)``.

One implementation serves both faces of :class:`~carefulness.belief.paper.PaperClassifier`:
the streaming step (``b``, ``f`` lists of Python floats, ``xdot`` a float)
and the batch replay (lists of numpy arrays, one entry per trial). The code
is written with arithmetic and comparison operators, which perform the same
IEEE-754 operation on a Python float as on each element of a float64 array,
and with two operations taken from ``ops`` (:data:`SCALAR_OPS` or
:data:`ARRAY_OPS`): an elementwise select and a clip to [0, 1]. So both faces
perform the same floating-point operations in the same order; on the same
inputs they give bitwise the same beliefs. (The classifier's two faces can
still differ by a few ulp where ``f_i(x)`` itself is evaluated with
``math.exp`` one sample at a time and with ``np.exp`` over arrays.)

Every sum runs over the labels in order starting from its first term, the
operation order of the batch replay before this module existed, so the
replayed beliefs, errors and everything derived from them are bitwise what
they were; the streaming step also gives its former beliefs bitwise.

No file I/O.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, TypeVar

import numpy as np

__all__ = ["ARRAY_OPS", "SCALAR_OPS", "Ops", "eq3_update", "winner_take_all"]

#: A Python float (streaming) or a float64 array over trials (batch).
V = TypeVar("V")


class Ops(NamedTuple):
    """The two operations the update needs beyond arithmetic, for one kind of value.

    Attributes:
        where: ``where(cond, a, b)``: ``a`` where ``cond`` holds, else ``b``
            (elementwise for arrays).
        clip01: clip to [0, 1] (NaN stays NaN).
    """

    where: Callable[[Any, Any, Any], Any]
    clip01: Callable[[Any], Any]


def _where_scalar(cond: bool, a: Any, b: Any) -> Any:
    return a if cond else b


def _clip01_scalar(v: float) -> float:
    if v < 0.0:
        return 0.0
    if v > 1.0:
        return 1.0
    return v


def _clip01_array(v: np.ndarray) -> np.ndarray:
    return np.minimum(np.maximum(v, 0.0), 1.0)


#: Operations on Python floats (the streaming step).
SCALAR_OPS = Ops(where=_where_scalar, clip01=_clip01_scalar)
#: Operations on float64 arrays, one element per trial (the batch replay).
ARRAY_OPS = Ops(where=np.where, clip01=_clip01_array)


def winner_take_all(bhat: Sequence[V], b: Sequence[V], ops: Ops = SCALAR_OPS) -> list[V]:
    """Winner-take-all on the raw updates ``bhat`` [1/s] given the beliefs ``b``.

    Returns the updates ``u`` [1/s] (see the module docstring): centred on the
    mean, the non-winners' clipped to ``<= 0`` (and to 0 for an exhausted
    belief ``b_i <= 0``), the winner's ``-sum`` of the others, so ``sum u =
    0``. For two labels this is plain centring, ``u_winner = -u_loser =
    (bhat_winner - bhat_loser) / 2`` (up to rounding). "The winner" is the
    label with the largest raw update, not the largest belief.

    Args:
        bhat: raw updates, one per label (floats, or arrays over trials).
        b: beliefs before the update, same layout.
        ops: :data:`SCALAR_OPS` for floats, :data:`ARRAY_OPS` for arrays.
    """
    where = ops.where
    n = len(bhat)
    s = bhat[0]
    w: Any = 0
    best = bhat[0]
    for i in range(1, n):
        v = bhat[i]
        s = s + v
        gt = v > best
        w = where(gt, i, w)
        best = where(gt, v, best)
    mean = s / n
    u = []
    tot: Any = 0.0
    for i in range(n):
        ui = bhat[i] - mean
        ui = where((w == i) | (ui > 0.0) | ((b[i] <= 0.0) & (ui < 0.0)), 0.0, ui)
        u.append(ui)
        tot = tot + ui
    neg = -tot
    for i in range(n):
        u[i] = where(w == i, neg, u[i])
    return u


def eq3_update(
    b: Sequence[V], f: Sequence[V], xdot: V, eps: float, dt: float, ops: Ops = SCALAR_OPS
) -> tuple[list[V], V]:
    """One step of Eq. 3: the beliefs after the update, and the error ``e`` [m/s].

    Args:
        b: beliefs before the update, one per label (floats, or arrays over
            trials).
        f: ``f_i(x)`` [m/s] of each label's model at the step's ``x``, same
            layout (a sequence, or an (n, N) array for the batch).
        xdot: the step's velocity [m/s] (a float, or an (N,) array).
        eps: adaptation rate [s/m^2].
        dt: step [s].
        ops: :data:`SCALAR_OPS` for floats, :data:`ARRAY_OPS` for arrays.

    Returns:
        ``(b_new, e)``: the new beliefs (each in [0, 1], summing to 1 up to
        rounding) and ``e = xdot - sum_i b_i f_i`` with the beliefs before
        the update.
    """
    n = len(b)
    xd = b[0] * f[0]
    for i in range(1, n):
        xd = xd + b[i] * f[i]
    e = xdot - xd
    bhat = []
    for i in range(n):
        fi = f[i]
        bhat.append(eps * (e * fi + (b[i] - 0.5) * fi * fi))
    u = winner_take_all(bhat, b, ops)
    clip01 = ops.clip01
    v = []
    s: Any = 0.0
    for i in range(n):
        vi = clip01(b[i] + u[i] * dt)
        v.append(vi)
        s = vi if i == 0 else s + vi  # v_0 + v_1 + ..., in label order
    for i in range(n):
        v[i] = v[i] / s
    return v, e
