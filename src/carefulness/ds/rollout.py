"""Integrate ``xdot = f(x)`` from one or many starting states."""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _field(model) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """(m, d) -> (m, d) velocity function of a fitted SEDS, any object with ``velocity``/``predict``, or a callable."""
    if hasattr(model, "velocity_function"):
        return model.velocity_function()  # checks it is fitted, once; no checks per call
    if hasattr(model, "velocity"):
        return lambda x: np.asarray(model.velocity(x), dtype=float).reshape(x.shape)
    if hasattr(model, "predict"):
        return lambda x: np.asarray(model.predict(x), dtype=float).reshape(x.shape)
    if callable(model):
        return lambda x: np.asarray(model(x), dtype=float).reshape(x.shape)
    raise TypeError("model must be a fitted SEDS, have velocity()/predict(), or be callable")


def rollout(
    model,
    x0: ArrayLike,
    dt: float,
    n_steps: int | None = None,
    *,
    tol: float | None = None,
    max_steps: int = 100_000,
    method: str = "rk4",
) -> NDArray[np.float64]:
    """Integrate ``xdot = f(x)`` with fixed step ``dt`` [s].

    Parameters
    ----------
    model : fitted SEDS (or anything with ``predict``, or a callable (m, d) -> (m, d)).
    x0 : (d,) or (m, d) starting state(s).
    dt : time step [s].
    n_steps : number of steps; if None, integrate until every ``|x| < tol``
        (Euclidean norm) or ``max_steps``.
    tol : stop early once every trajectory is within ``tol`` of the origin.
    method : "rk4" (classical Runge-Kutta) or "euler" (explicit).

    Returns
    -------
    (T, m, d) array, ``T - 1`` steps taken; row 0 is ``x0``. With a 1-D ``x0``,
    ``m = 1``.
    """
    if dt <= 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    if n_steps is None and tol is None:
        raise ValueError("give n_steps, tol, or both")
    if method not in ("rk4", "euler"):
        raise ValueError(f"method must be 'rk4' or 'euler', got {method!r}")
    f = _field(model)
    x = np.atleast_2d(np.asarray(x0, dtype=float)).copy()
    limit = max_steps if n_steps is None else int(n_steps)
    out = [x.copy()]
    for _ in range(limit):
        if tol is not None and np.all(np.linalg.norm(x, axis=1) < tol):
            break
        if method == "euler":
            x = x + dt * f(x)
        else:
            k1 = f(x)
            k2 = f(x + 0.5 * dt * k1)
            k3 = f(x + 0.5 * dt * k2)
            k4 = f(x + dt * k3)
            x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out.append(x.copy())
    return np.stack(out)
