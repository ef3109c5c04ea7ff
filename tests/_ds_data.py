"""Synthetic demonstrations and small hand-built 1-D models shared by the ds and belief tests (no file I/O)."""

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


# --------------------------------------------------------------------------
# Small 1-D dynamical systems for the classifier tests, written independently
# of carefulness.ds.gmr.GMR1D (scipy densities, no shared code).
# --------------------------------------------------------------------------

DT = 1.0 / 120.0


class LinearDS:
    """``xdot = -a x`` with Gaussian noise of s.d. ``sigma`` [m/s]; no gmr_params (slow path)."""

    def __init__(self, a: float, sigma: float = 0.1) -> None:
        self.a = a
        self.sigma = sigma

    def predict(self, X: np.ndarray) -> np.ndarray:
        return -self.a * np.asarray(X, float).reshape(-1, 1)

    def conditional_logpdf(self, X: np.ndarray, Xdot: np.ndarray) -> np.ndarray:
        from scipy.stats import norm

        mu = self.predict(X).ravel()
        return norm.logpdf(np.asarray(Xdot, float).ravel(), mu, self.sigma)


class HandGMR:
    """A 1-D GMR over (x, xdot) from explicit components (priors, means (K,2), covs (K,2,2))."""

    def __init__(self, priors, means, covs) -> None:
        self.priors = np.asarray(priors, float)
        self.means = np.asarray(means, float)
        self.covs = np.asarray(covs, float)

    def _h(self, x: np.ndarray) -> np.ndarray:
        from scipy.stats import norm

        dens = np.stack(
            [p * norm.pdf(x, m[0], np.sqrt(c[0, 0])) for p, m, c in zip(self.priors, self.means, self.covs)],
            axis=1,
        )
        return dens / dens.sum(axis=1, keepdims=True)

    def _cond(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mus = np.stack([m[1] + c[1, 0] / c[0, 0] * (x - m[0]) for m, c in zip(self.means, self.covs)], axis=1)
        var = np.array([c[1, 1] - c[1, 0] ** 2 / c[0, 0] for c in self.covs])
        return mus, var

    def predict(self, X: np.ndarray) -> np.ndarray:
        x = np.asarray(X, float).ravel()
        mus, _ = self._cond(x)
        return (self._h(x) * mus).sum(axis=1)[:, None]

    def conditional_logpdf(self, X: np.ndarray, Xdot: np.ndarray) -> np.ndarray:
        from scipy.stats import norm

        x = np.asarray(X, float).ravel()
        xd = np.asarray(Xdot, float).ravel()
        mus, var = self._cond(x)
        p = (self._h(x) * norm.pdf(xd[:, None], mus, np.sqrt(var)[None, :])).sum(axis=1)
        return np.log(p)

    def gmr_params(self):
        c = self.covs
        return (
            self.priors, self.means[:, 0], self.means[:, 1], c[:, 0, 0],
            c[:, 1, 0] / c[:, 0, 0], c[:, 1, 1] - c[:, 1, 0] ** 2 / c[:, 0, 0],
        )


def reach_gmr(peak: float) -> HandGMR:
    """A bell-shaped reach toward x = 0 from x ~ 0.5 m with peak speed ``peak`` [m/s]."""
    mx = np.array([0.08, 0.25, 0.42])
    mxd = -peak * np.array([0.35, 1.0, 0.55])
    vx = np.array([0.004, 0.006, 0.004])
    slope = np.array([-3.0, 0.0, 2.5]) * peak
    cov = np.zeros((3, 2, 2))
    for k in range(3):
        cov[k] = [[vx[k], slope[k] * vx[k]], [slope[k] * vx[k], slope[k] ** 2 * vx[k] + (0.05 * peak) ** 2]]
    return HandGMR([0.3, 0.4, 0.3], np.column_stack([mx, mxd]), cov)


def random_hand_gmr(rng: np.random.Generator) -> HandGMR:
    """A random 1-D GMR with 1 to 3 components, x in [0, 0.6] m, velocities toward 0."""
    K = int(rng.integers(1, 4))
    mx = rng.uniform(0.0, 0.6, K)
    mxd = -rng.uniform(0.05, 1.5, K)
    vx = rng.uniform(0.001, 0.05, K)
    slope = rng.uniform(-5, 5, K)
    cov = np.zeros((K, 2, 2))
    for k in range(K):
        cxy = slope[k] * vx[k]
        cov[k] = [[vx[k], cxy], [cxy, cxy**2 / vx[k] + rng.uniform(0.001, 0.05)]]
    return HandGMR(rng.dirichlet(np.ones(K)), np.column_stack([mx, mxd]), cov)


def integrate(model, x0: float, T: int, dt: float = DT, gain: float = 1.0, noise: float = 0.0, rng=None):
    """Euler-integrate ``xdot = gain * f(x) (+ noise)``; returns x, xdot (T,)."""
    x = np.empty(T)
    xd = np.empty(T)
    xc = x0
    for k in range(T):
        v = gain * float(model.predict(np.array([[xc]]))[0, 0])
        if noise:
            v += noise * rng.standard_normal()
        x[k] = xc
        xd[k] = v
        xc = xc + v * dt
    return x, xd


def trials(models, n, rng, T_lo=30, T_hi=120):
    """``n`` noisy, speed-scaled reaches alternating between the models: xs, xdots, labels."""
    xs, xds, labels = [], [], []
    for i in range(n):
        lab = i % 2
        T = int(rng.integers(T_lo, T_hi))
        x, xd = integrate(models[lab], 0.5 + 0.05 * rng.standard_normal(), T,
                          gain=1.0 + 0.15 * rng.standard_normal(), noise=0.03, rng=rng)
        xs.append(x)
        xds.append(xd)
        labels.append(lab)
    return xs, xds, np.array(labels)


#: (not_careful, careful) hand-built models.
MODELS = [reach_gmr(0.9), reach_gmr(0.55)]
