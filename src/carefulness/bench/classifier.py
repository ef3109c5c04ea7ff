"""Speed of the classifiers: streaming step latency and batched replay throughput.

``run()`` times :class:`carefulness.belief.PaperClassifier` and
:class:`carefulness.belief.SequentialLLRClassifier` on synthetic 1-D reaches
and, for ratios, a few same-process reference operations (timer overhead, a
numpy scalar ufunc call, one ``predict`` call of the model). No file I/O.
"""

from __future__ import annotations

import math
import platform
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from carefulness.belief import DSModel, PaperClassifier, SequentialLLRClassifier


class ReachGMR:
    """A hand-built 1-D GMR over (x, xdot): a bell-shaped reach to x = 0 with peak speed ``peak`` [m/s]."""

    def __init__(self, peak: float) -> None:
        self.priors = np.array([0.3, 0.4, 0.3])
        self.mu_x = np.array([0.08, 0.25, 0.42])
        self.mu_xdot = -peak * np.array([0.35, 1.0, 0.55])
        self.var_x = np.array([0.004, 0.006, 0.004])
        self.A = np.array([-3.0, 0.0, 2.5]) * peak
        self.cond_var = np.full(3, (0.05 * peak) ** 2)

    def _h(self, x: np.ndarray) -> np.ndarray:
        lw = np.log(self.priors) - 0.5 * np.log(self.var_x) - 0.5 * (x[:, None] - self.mu_x) ** 2 / self.var_x
        w = np.exp(lw - lw.max(axis=1, keepdims=True))
        return w / w.sum(axis=1, keepdims=True)

    def predict(self, X: np.ndarray) -> np.ndarray:
        x = np.asarray(X, float).ravel()
        m = self.mu_xdot + self.A * (x[:, None] - self.mu_x)
        return (self._h(x) * m).sum(axis=1)[:, None]

    def conditional_logpdf(self, X: np.ndarray, Xdot: np.ndarray) -> np.ndarray:
        x = np.asarray(X, float).ravel()
        xd = np.asarray(Xdot, float).ravel()
        m = self.mu_xdot + self.A * (x[:, None] - self.mu_x)
        dens = np.exp(-0.5 * (xd[:, None] - m) ** 2 / self.cond_var) / np.sqrt(2 * math.pi * self.cond_var)
        return np.log((self._h(x) * dens).sum(axis=1))

    def gmr_params(self) -> tuple[np.ndarray, ...]:
        return self.priors, self.mu_x, self.mu_xdot, self.var_x, self.A, self.cond_var


def _synthetic_trials(
    models: Sequence[DSModel], n_trials: int, T: int, dt: float, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(n_trials, T)`` x [m] and xdot [m/s]: Euler reaches of alternating models, speed-scaled, noisy."""
    rng = np.random.default_rng(seed)
    X = np.empty((n_trials, T))
    XD = np.empty((n_trials, T))
    x = 0.5 + 0.05 * rng.standard_normal(n_trials)
    gain = 1.0 + 0.15 * rng.standard_normal(n_trials)
    lab = np.arange(n_trials) % 2
    for k in range(T):
        v = np.empty(n_trials)
        for i in (0, 1):
            sel = lab == i
            v[sel] = np.asarray(models[i].predict(x[sel, None]), float).ravel()
        v = gain * v + 0.02 * rng.standard_normal(n_trials)
        X[:, k] = x
        XD[:, k] = v
        x = x + v * dt
    return X, XD


def _per_call_ns(fn: Any, n: int) -> float:
    """Median over 5 runs of the mean time per call of ``fn()`` [ns]."""
    runs = []
    for _ in range(5):
        t0 = time.perf_counter_ns()
        for _ in range(n):
            fn()
        runs.append((time.perf_counter_ns() - t0) / n)
    return float(np.median(runs))


def _stream_latency(clf: Any, X: np.ndarray, XD: np.ndarray, n_trials: int) -> dict[str, float]:
    """Per-step latency of ``clf.step`` over ``n_trials`` trials [us] (median, p99, mean)."""
    lat = []
    pc = time.perf_counter_ns
    step = clf.step
    for i in range(n_trials):
        clf.reset()
        xs = X[i].tolist()
        xds = XD[i].tolist()
        for k in range(len(xs)):
            a, v = xs[k], xds[k]
            t0 = pc()
            step(a, v)
            lat.append(pc() - t0)
    arr = np.asarray(lat, float) / 1e3
    return {
        "step_median_us": float(np.median(arr)),
        "step_p99_us": float(np.percentile(arr, 99)),
        "step_mean_us": float(arr.mean()),
        "n_steps_timed": int(arr.size),
    }


def _batch_throughput(clf: Any, X: np.ndarray, XD: np.ndarray, repeats: int = 3) -> dict[str, float]:
    """Best-of-``repeats`` wall time of ``clf.replay_batch`` and trial-steps per second."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        clf.replay_batch(X, XD)
        best = min(best, time.perf_counter() - t0)
    return {"batch_s": best, "batch_trial_steps_per_s": X.size / best}


def run(
    models: Sequence[DSModel] | None = None,
    n_trials: int = 200,
    T: int = 240,
    seed: int = 0,
    eps: float = 4.0,
    dt: float = 1.0 / 120.0,
    llr_threshold: float = 4.6,
    n_stream_trials: int = 20,
) -> dict[str, Any]:
    """Time the classifiers' streaming and batch faces.

    Args:
        models: (not_careful, careful) models; default: two hand-built 1-D GMRs
            (peak speeds 0.9 and 0.55 m/s).
        n_trials, T: batch size and steps per trial (synthetic reaches).
        seed: seed of the synthetic trials.
        eps, dt, llr_threshold: classifier parameters (config defaults).
        n_stream_trials: trials stepped one sample at a time for latencies.

    Returns:
        A dict: ``setup`` (sizes, fast-path flags, python/numpy versions);
        ``reference`` (timer overhead, a numpy scalar ``np.exp`` call and one
        ``model.predict`` of a single point [us]); per classifier
        (``paper_eq3``, ``sequential_llr``) streaming ``step_median_us``,
        ``step_p99_us``, ``step_mean_us``, batch ``batch_s`` and
        ``batch_trial_steps_per_s``, and ratios of the step median to the
        references; ``decision_step_median`` on the synthetic trials.
    """
    if models is None:
        models = [ReachGMR(0.9), ReachGMR(0.55)]
    X, XD = _synthetic_trials(models, n_trials, T, dt, seed)
    paper = PaperClassifier(models, eps=eps, dt=dt)
    llr = SequentialLLRClassifier(models, threshold=llr_threshold, dt=dt)

    pc = time.perf_counter_ns
    timer_ns = _per_call_ns(pc, 20000)
    x1 = np.array([[0.3]])
    z = np.float64(0.3)
    ref = {
        "timer_overhead_us": timer_ns / 1e3,
        "numpy_scalar_exp_us": _per_call_ns(lambda: np.exp(z), 20000) / 1e3,
        "math_exp_us": _per_call_ns(lambda: math.exp(0.3), 20000) / 1e3,
        "model_predict_1pt_us": _per_call_ns(lambda: models[0].predict(x1), 2000) / 1e3,
    }
    out: dict[str, Any] = {
        "setup": {
            "n_trials": n_trials,
            "T": T,
            "n_stream_trials": min(n_stream_trials, n_trials),
            "fast_f": [ev.fast_f for ev in paper.evaluators],
            "fast_logpdf": [ev.fast_logpdf for ev in llr.evaluators],
            "python": platform.python_version(),
            "numpy": np.__version__,
        },
        "reference": ref,
    }
    ns = min(n_stream_trials, n_trials)
    for name, clf in (("paper_eq3", paper), ("sequential_llr", llr)):
        d = _stream_latency(clf, X, XD, ns)
        d.update(_batch_throughput(clf, X, XD))
        d["step_over_predict_call"] = d["step_median_us"] / ref["model_predict_1pt_us"]
        d["step_over_numpy_scalar_exp"] = d["step_median_us"] / ref["numpy_scalar_exp_us"]
        d["decision_step_median"] = float(np.median(clf.replay_batch(X, XD).decision_step))
        out[name] = d
    return out


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(run(), indent=2))
