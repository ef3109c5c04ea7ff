"""Synthetic demonstrations shared by the ds tests (no file I/O)."""

from __future__ import annotations

import numpy as np


def reaching_1d(n_trials: int = 6, n: int = 60, seed: int = 0, x0_range=(0.3, 0.6), T_range=(0.8, 1.5)) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-jerk 1-D reaches from x0 [m] to 0 in T [s] (uniform in the ranges): X, Xdot (n_trials * n, 1)."""
    rng = np.random.default_rng(seed)
    xs, vs = [], []
    for _ in range(n_trials):
        T, x0 = rng.uniform(*T_range), rng.uniform(*x0_range)
        s = np.linspace(0, 1, n)
        xs.append(x0 * (1 - (10 * s**3 - 15 * s**4 + 6 * s**5)))
        vs.append(-x0 * (30 * s**2 - 60 * s**3 + 30 * s**4) / T + 0.005 * rng.normal(size=n))
    return np.concatenate(xs)[:, None], np.concatenate(vs)[:, None]


def spiral(d: int, n_trials: int = 3, n: int = 60, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Demonstrations of a stable linear system with rotation in d dimensions, plus noise."""
    rng = np.random.default_rng(seed)
    A = -np.eye(d)
    if d >= 2:
        A[0, 1], A[1, 0] = 2.0, -2.0
    xs, vs = [], []
    for _ in range(n_trials):
        x = rng.uniform(-1, 1, size=d) * 10
        for _ in range(n):
            v = A @ x
            xs.append(x.copy())
            vs.append(v + 0.1 * rng.normal(size=d))
            x = x + 0.03 * v
    return np.array(xs), np.array(vs)
