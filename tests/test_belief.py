"""Tests of carefulness.belief: the paper's Eq. 3 classifier, the LLR classifier,
the prefix-feature baseline and the evaluation helpers.

The models here are small real 1-D dynamical systems (a hand-built GMR and a
linear DS with Gaussian noise), written independently of belief.py's own GMR
evaluation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.stats import norm
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from carefulness.belief import (
    BatchResult,
    DSModel,
    PaperClassifier,
    PrefixFeatureBaseline,
    SequentialLLRClassifier,
    anticipation_curve,
    brier_score,
    calibration,
    decision_step_distribution,
    ess_weight,
    lock_in_step,
    prefix_features,
    reliability_table,
    wta_update,
)

DT = 1.0 / 120.0


class LinearDS:
    """``xdot = -a x`` with Gaussian noise of s.d. ``sigma`` [m/s]; no gmr_params (slow path)."""

    def __init__(self, a: float, sigma: float = 0.1) -> None:
        self.a = a
        self.sigma = sigma

    def predict(self, X: np.ndarray) -> np.ndarray:
        return -self.a * np.asarray(X, float).reshape(-1, 1)

    def conditional_logpdf(self, X: np.ndarray, Xdot: np.ndarray) -> np.ndarray:
        mu = self.predict(X).ravel()
        return norm.logpdf(np.asarray(Xdot, float).ravel(), mu, self.sigma)


class HandGMR:
    """A 1-D GMR over (x, xdot) from explicit components (priors, means (K,2), covs (K,2,2))."""

    def __init__(self, priors, means, covs) -> None:
        self.priors = np.asarray(priors, float)
        self.means = np.asarray(means, float)
        self.covs = np.asarray(covs, float)

    def _h(self, x: np.ndarray) -> np.ndarray:
        dens = np.stack(
            [p * norm.pdf(x, m[0], math.sqrt(c[0, 0])) for p, m, c in zip(self.priors, self.means, self.covs)],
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


MODELS = [reach_gmr(0.9), reach_gmr(0.55)]  # (not_careful, careful)


def test_models_follow_protocol():
    assert isinstance(MODELS[0], DSModel)
    assert isinstance(LinearDS(1.0), DSModel)


# ---------------------------------------------------------------------------
# The paper's update, by hand
# ---------------------------------------------------------------------------


def test_paper_update_hand_computed():
    # f_nc(x) = -2 x, f_c(x) = -x; eps = 4, dt = 0.1.
    clf = PaperClassifier([LinearDS(2.0), LinearDS(1.0)], eps=4.0, dt=0.1)
    # Step 1: x = 1, xdot = -1.6. f = (-2, -1); xdot_d = 0.5*-2 + 0.5*-1 = -1.5;
    # e = -0.1; bhat = 4*(-0.1*-2 + 0, -0.1*-1 + 0) = (0.8, 0.4); mean 0.6;
    # u = (0.2, -0.2); b = (0.5 + 0.02, 0.5 - 0.02).
    b = clf.step(1.0, -1.6)
    np.testing.assert_allclose(b, [0.52, 0.48], atol=1e-14)
    np.testing.assert_allclose(clf.f, [-2.0, -1.0])
    assert clf.error == pytest.approx(-0.1, abs=1e-14)
    # Step 2: x = 0.8, xdot = -1.0. f = (-1.6, -0.8);
    # xdot_d = 0.52*-1.6 + 0.48*-0.8 = -0.832 - 0.384 = -1.216; e = 0.216;
    # bhat_nc = 4*(0.216*-1.6 + 0.02*2.56) = 4*(-0.3456 + 0.0512) = -1.1776;
    # bhat_c = 4*(0.216*-0.8 - 0.02*0.64) = 4*(-0.1728 - 0.0128) = -0.7424;
    # winner careful; mean -0.96; u = (-0.2176, 0.2176); b = (0.49824, 0.50176).
    b = clf.step(0.8, -1.0)
    assert clf.error == pytest.approx(0.216, abs=1e-14)
    np.testing.assert_allclose(b, [0.49824, 0.50176], atol=1e-14)
    # Step 3: x = 0.5, xdot = -0.5. f = (-1, -0.5);
    # xdot_d = -0.49824 - 0.25088 = -0.74912; e = 0.24912;
    # bhat_nc = 4*(-0.24912 + (-0.00176)*1) = -1.00352;
    # bhat_c = 4*(-0.12456 + 0.00176*0.25) = 4*(-0.12412) = -0.49648;
    # mean -0.75; u = (-0.25352, 0.25352); b = (0.472888, 0.527112).
    b = clf.step(0.5, -0.5)
    np.testing.assert_allclose(b, [0.472888, 0.527112], atol=1e-14)
    # Step 4 (saturation): x = 1, xdot = -12. f = (-2, -1);
    # xdot_d = 0.472888*-2 + 0.527112*-1 = -1.472888; e = -10.527112;
    # bhat_nc = 4*(21.054224 - 0.027112*4) = 83.783104; bhat_c = 4*(10.527112 + 0.027112) = 42.216896;
    # mean 63; u_nc = 20.783104; b + u*dt = (2.551198.., -1.551198..) -> clipped (1, 0).
    b = clf.step(1.0, -12.0)
    np.testing.assert_array_equal(b, [1.0, 0.0])
    # Step 5 (lock-in): the careful model's own motion x = 1, xdot = -1. e = -1 - (-2) = 1;
    # bhat_nc = 4*(1*-2 + 0.5*4) = 0; bhat_c = 4*(1*-1 - 0.5*1) = -6; winner not careful;
    # u_c = -6 - (-3) = -3 but b_c = 0 is exhausted -> 0; u_nc = 0: nothing moves.
    b = clf.step(1.0, -1.0)
    np.testing.assert_array_equal(b, [1.0, 0.0])
    assert clf.n_steps == 5
    clf.reset()
    np.testing.assert_array_equal(clf.beliefs, [0.5, 0.5])


def test_wta_update_rule():
    # Two labels: plain centring.
    assert wta_update([0.8, 0.4], [0.5, 0.5]) == pytest.approx([0.2, -0.2])
    # Three labels: centred, only the winner rises, exhausted beliefs give nothing.
    # bhat = (3, 1, 2), mean 2: u = (1, -1, 0) -> winner gets 1.
    assert wta_update([3.0, 1.0, 2.0], [0.4, 0.3, 0.3]) == pytest.approx([1.0, -1.0, 0.0])
    # bhat = (1, 4, 2.5): mean 2.5; non-winners (-1.5, 0) ; b_0 = 0 -> 0; winner 0.
    assert wta_update([1.0, 4.0, 2.5], [0.0, 0.5, 0.5]) == pytest.approx([0.0, 0.0, 0.0])
    # Tie goes to the first index.
    assert wta_update([1.0, 1.0], [0.5, 0.5]) == pytest.approx([0.0, 0.0])


# ---------------------------------------------------------------------------
# Streaming == batch; invariants
# ---------------------------------------------------------------------------


def _trials(models, n, rng, T_lo=30, T_hi=120):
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


@pytest.mark.parametrize("models", [MODELS, [LinearDS(2.0, 0.2), LinearDS(1.0, 0.2)]])
def test_streaming_equals_batch(models):
    rng = np.random.default_rng(1)
    xs, xds, _ = _trials(models, 6, rng)
    times = [np.arange(len(x)) * DT + 3.0 for x in xs]  # absolute timestamps: onset subtracted
    paper = PaperClassifier(models, eps=4.0, dt=DT)
    llr = SequentialLLRClassifier(models, threshold=4.6, dt=DT)
    for clf in (paper, llr):
        batch = clf.replay_batch(xs, xds, times)
        for i in range(len(xs)):
            tr = clf.run_trial(xs[i], xds[i], times[i])
            bt = batch.trial(i)
            np.testing.assert_allclose(bt.proba, tr.proba, rtol=0, atol=1e-12)
            np.testing.assert_array_equal(bt.label, tr.label)
            assert bt.final_label == tr.final_label
            assert bt.decision_step == tr.decision_step
            assert bt.decision_time == pytest.approx(tr.decision_time, abs=1e-12)
            if clf is paper:
                np.testing.assert_allclose(bt.f, tr.f, rtol=0, atol=1e-12)
                np.testing.assert_allclose(bt.error, tr.error, rtol=0, atol=1e-12)
            else:
                np.testing.assert_allclose(bt.llr, tr.llr, rtol=0, atol=1e-10)
                assert bt.committed == tr.committed
    # Padding is NaN / -1, lengths and mask consistent.
    b = paper.replay_batch(xs, xds)
    assert np.all(np.isnan(b.proba[~b.mask])) and np.all(b.label[~b.mask] == -1)
    assert np.array_equal(b.mask.sum(axis=1), b.lengths)


def test_padded_2d_input_equals_ragged():
    rng = np.random.default_rng(2)
    xs, xds, _ = _trials(MODELS, 4, rng)
    L = np.array([len(x) for x in xs])
    X = np.zeros((4, L.max()))
    XD = np.zeros((4, L.max()))
    for i in range(4):
        X[i, : L[i]] = xs[i]
        XD[i, : L[i]] = xds[i]
    clf = PaperClassifier(MODELS, eps=4.0, dt=DT)
    a = clf.replay_batch(xs, xds)
    b = clf.replay_batch(X, XD, lengths=L)
    np.testing.assert_array_equal(a.proba, b.proba)
    np.testing.assert_array_equal(a.decision_step, b.decision_step)


@st.composite
def gmr_and_traj(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    models = []
    for _ in range(2):
        K = int(rng.integers(1, 4))
        mx = rng.uniform(0.0, 0.6, K)
        mxd = -rng.uniform(0.05, 1.5, K)
        vx = rng.uniform(0.001, 0.05, K)
        slope = rng.uniform(-5, 5, K)
        cov = np.zeros((K, 2, 2))
        for k in range(K):
            cxy = slope[k] * vx[k]
            cov[k] = [[vx[k], cxy], [cxy, cxy**2 / vx[k] + rng.uniform(0.001, 0.05)]]
        models.append(HandGMR(rng.dirichlet(np.ones(K)), np.column_stack([mx, mxd]), cov))
    T = int(rng.integers(1, 150))
    x = rng.uniform(-0.2, 0.8, T)
    xd = rng.uniform(-3.0, 1.0, T)
    eps = float(rng.choice([0.5, 4.0, 50.0]))
    return models, x, xd, eps


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gmr_and_traj())
def test_beliefs_stay_a_distribution(case):
    models, x, xd, eps = case
    clf = PaperClassifier(models, eps=eps, dt=DT)
    res = clf.run_trial(x, xd)
    assert np.all(res.proba >= 0.0) and np.all(res.proba <= 1.0)
    np.testing.assert_allclose(res.proba.sum(axis=1), 1.0, atol=1e-12)
    batch = clf.replay_batch([x], [xd]).trial(0)
    np.testing.assert_allclose(batch.proba, res.proba, atol=1e-12)
    llr = SequentialLLRClassifier(models, threshold=4.6, dt=DT).run_trial(x, xd)
    assert np.all((llr.proba >= 0) & (llr.proba <= 1))
    np.testing.assert_allclose(llr.proba.sum(axis=1), 1.0, atol=1e-12)


# ---------------------------------------------------------------------------
# A model's own motion is recognised early
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("label", [0, 1])
def test_own_trajectory_classified_early(label):
    x, xd = integrate(MODELS[label], 0.5, 150)
    for eps in (4.0, 200.0):
        paper = PaperClassifier(MODELS, eps=eps, dt=DT).run_trial(x, xd)
        assert paper.final_label == label
        assert paper.decision_step <= 40
        assert np.all(np.diff(paper.proba[:, label]) >= -1e-15)  # never loses ground
    # At the config's eps = 4 s/m^2 (SI units) the belief moves slowly; a larger
    # rate saturates within the reach.
    assert paper.proba[-1, label] > 0.99
    llr = SequentialLLRClassifier(MODELS, threshold=4.6, dt=DT).run_trial(x, xd)
    assert llr.final_label == label and llr.committed
    assert llr.decision_step <= 40
    # Slow path (models without gmr_params) agrees on the linear DS.
    lin = [LinearDS(2.0, 0.2), LinearDS(1.0, 0.2)]
    x, xd = integrate(lin[label], 0.5, 60)
    assert PaperClassifier(lin, eps=4.0, dt=DT).run_trial(x, xd).final_label == label
    assert SequentialLLRClassifier(lin, threshold=4.6, dt=DT).run_trial(x, xd).final_label == label


def test_fast_path_used_and_checked():
    clf = PaperClassifier(MODELS, eps=4.0, dt=DT)
    assert all(ev.fast_f and ev.fast_logpdf for ev in clf._evals)

    class Wrong(HandGMR):
        def gmr_params(self):
            p = list(super().gmr_params())
            p[2] = p[2] * 2.0
            return tuple(p)

    m = MODELS[0]
    with pytest.warns(RuntimeWarning):
        clf = PaperClassifier([Wrong(m.priors, m.means, m.covs), MODELS[1]], eps=4.0, dt=DT)
    assert not clf._evals[0].fast_f
    clf.step(0.3, -0.5)
    assert clf.f[0] == pytest.approx(float(m.predict(np.array([[0.3]]))[0, 0]), rel=1e-12)


# ---------------------------------------------------------------------------
# Decision steps
# ---------------------------------------------------------------------------


def test_lock_in_step_constructed():
    assert lock_in_step([1, 1, 1]) == 0
    assert lock_in_step([-1, 1, 0, 0, 1, 1]) == 4
    assert lock_in_step([0, 1, 0]) == 2
    assert lock_in_step([1]) == 0
    lab = np.array([[0, 0, 1, 1, -1], [1, 0, 0, -1, -1], [-1, -1, -1, -1, -1]])
    np.testing.assert_array_equal(lock_in_step(lab, [4, 3, 5]), [2, 1, 0])


def test_decision_time_and_distribution():
    clf = PaperClassifier([LinearDS(2.0), LinearDS(1.0)], eps=4.0, dt=0.1)
    # Leaders after each step of the hand-computed sequence above: nc (0.52),
    # c (0.50176), c (0.527112), c -> decision step 1, at t = 10.1 - 10.0 s.
    x = [1.0, 0.8, 0.5, 0.5]
    xd = [-1.6, -1.0, -0.5, -0.5]
    r = clf.replay_batch([x], [xd], times=[[10.0, 10.1, 10.25, 10.3]])
    np.testing.assert_array_equal(r.label[0], [0, 1, 1, 1])
    assert r.decision_step[0] == 1
    assert r.decision_time[0] == pytest.approx(0.1)
    t1 = clf.run_trial(x, xd)
    assert t1.decision_time == pytest.approx(t1.decision_step * 0.1)
    rng = np.random.default_rng(3)
    xs, xds, _ = _trials(MODELS, 8, rng)
    d = decision_step_distribution(PaperClassifier(MODELS, eps=4.0, dt=DT).replay_batch(xs, xds))
    assert d["n"] == 8 and sum(d["hist"]) == 8
    assert d["quantiles"]["min"] <= d["quantiles"]["median"] <= d["quantiles"]["max"]
    assert 0.0 <= d["frac_within"][40] <= 1.0


def test_llr_threshold_and_weight():
    assert ess_weight(120.0, 0.1) == pytest.approx(1 / 12)
    assert ess_weight(120.0, 0.0) == 1.0
    lin = [LinearDS(2.0, 0.5), LinearDS(1.0, 0.5)]
    # Constant increments: x = 1, xdot = -1 (the careful mean): per step
    # log N(0; 0, .5) - log N(1; 0, .5) = 0.5 * (1/0.5)**2 = 2; weight 1 -> LLR_t = 2 (t+1).
    clf = SequentialLLRClassifier(lin, threshold=5.0, weight=1.0, dt=0.01)
    r = clf.run_trial(np.ones(6), -np.ones(6))
    np.testing.assert_allclose(r.llr, 2.0 * np.arange(1, 7), atol=1e-12)
    assert r.committed and r.decision_step == 2 and r.final_label == 1
    assert r.decision_time == pytest.approx(0.02)
    assert r.proba[0, 1] == pytest.approx(1 / (1 + math.exp(-2.0)))
    # A prior and no crossing: decided by sign at the end.
    clf = SequentialLLRClassifier(lin, threshold=50.0, weight=0.5, prior=0.2, dt=0.01)
    r = clf.run_trial(np.ones(6), -np.ones(6))
    np.testing.assert_allclose(r.llr, math.log(0.25) + np.arange(1, 7), atol=1e-12)
    assert not r.committed and r.decision_step == 5 and r.final_label == 1
    np.testing.assert_array_equal(r.label, [0, 1, 1, 1, 1, 1])


# ---------------------------------------------------------------------------
# Baseline
# ---------------------------------------------------------------------------


def test_prefix_features():
    F = prefix_features([0.5, 0.4, 0.2], [-1.0, -3.0, -2.0], [1.0, 1.1, 1.2])
    np.testing.assert_allclose(F[2], [2.0, 3.0, 0.2, 0.3, 0.2, -2.0])
    np.testing.assert_allclose(F[0], [1.0, 1.0, 0.0, 0.0, 0.5, -1.0])


def test_baseline_fits_and_predicts():
    rng = np.random.default_rng(4)
    xs, xds, y = _trials(MODELS, 20, rng, 60, 120)
    est = PrefixFeatureBaseline()
    with pytest.raises(NotFittedError):
        est.predict_proba_trial(xs[0], xds[0])
    assert est.fit(xs, xds, np.array(["not_careful", "careful"])[y]) is est
    assert est.n_features_in_ == 6 and est.n_training_rows_ > 20
    P = est.predict_proba_trial(xs[0], xds[0])
    assert P.shape == (len(xs[0]), 2)
    np.testing.assert_allclose(P.sum(axis=1), 1.0)
    r = est.replay_batch(xs, xds)
    assert np.mean(r.final_label == y) >= 0.8
    assert clone(est).get_params()["C"] == 1.0


# ---------------------------------------------------------------------------
# Anticipation and calibration
# ---------------------------------------------------------------------------


def _result(labels: list[list[int]], dt: float, p_careful=None) -> BatchResult:
    lens = np.array([len(lab) for lab in labels])
    T = lens.max()
    mask = np.arange(T)[None, :] < lens[:, None]
    lab = np.full((len(labels), T), -1, np.int8)
    for i, s in enumerate(labels):
        lab[i, : len(s)] = s
    tt = np.where(mask, np.arange(T)[None, :] * dt, np.nan)
    p = np.where(lab == 1, 0.8, 0.2)[..., None] * np.array([-1.0, 1.0]) + np.array([1.0, 0.0])
    rows = np.arange(len(labels))
    ds = lock_in_step(lab, lens)
    return BatchResult(
        classifier="constructed", labels=("not_careful", "careful"), lengths=lens, mask=mask,
        time=tt, proba=p, label=lab, final_label=lab[rows, lens - 1].astype(np.int64),
        final_proba=p[rows, lens - 1], decision_step=ds, decision_time=tt[rows, ds],
    )


def test_anticipation_curve_constructed():
    # dt = 0.05 s. Trial A (true careful=1): labels 0,0,1,1,1 (t = 0..0.2).
    # Trial B (true 0): 1,0 (t = 0, 0.05), ends early -> final 0 afterwards.
    r = _result([[0, 0, 1, 1, 1], [1, 0]], dt=0.05)
    curve = anticipation_curve({"c": r, "d": r}, ["careful", "not_careful"], times=[0.0, 0.05, 0.1, 0.2, 1.0])
    # t=0: A 0 (wrong), B 1 (wrong) -> 0; t=0.05: A 0 wrong, B 0 right -> .5;
    # t=0.1: A 1 right, B ended (final 0) right -> 1; t=0.2, 1.0 -> 1.
    np.testing.assert_allclose(curve.accuracy["c"], [0.0, 0.5, 1.0, 1.0, 1.0])
    np.testing.assert_array_equal(curve.n_still_moving, [2, 1, 1, 0, 0])
    rows = curve.rows()
    assert rows[1] == {"t_s": 0.05, "n_still_moving": 1, "c": 0.5, "d": 0.5}
    default = anticipation_curve({"c": r}, [1, 0], step_s=0.1)
    np.testing.assert_allclose(default.times, [0.0, 0.1, 0.2])


def test_calibration():
    assert brier_score([1.0, 0.0, 0.5], [1, 0, 1]) == pytest.approx(0.25 / 3)
    tab = reliability_table([0.05, 0.15, 0.95, 1.0], ["not_careful", "careful", "careful", "careful"], n_bins=10)
    assert len(tab) == 10 and tab[0]["n"] == 1 and tab[1]["observed_frac_careful"] == 1.0
    assert tab[9]["n"] == 2 and tab[9]["mean_predicted"] == pytest.approx(0.975)
    assert math.isnan(tab[5]["mean_predicted"])
    r = _result([[1, 1], [0, 0]], dt=0.1)
    c = calibration(r, [1, 0])
    assert c["brier"] == pytest.approx(0.04)


def test_three_models_generic_path_streaming_equals_batch():
    models = [LinearDS(3.0), LinearDS(2.0), LinearDS(1.0)]
    rng = np.random.default_rng(5)
    xs, xds = [], []
    for T in (40, 25):
        x, xd = integrate(models[int(rng.integers(3))], 0.5, T, noise=0.05, rng=rng)
        xs.append(x)
        xds.append(xd)
    clf = PaperClassifier(models, eps=400.0, dt=DT, labels=("a", "b", "c"))
    batch = clf.replay_batch(xs, xds)
    for i in range(2):
        tr = clf.run_trial(xs[i], xds[i])
        np.testing.assert_allclose(batch.trial(i).proba, tr.proba, atol=1e-12)
        np.testing.assert_allclose(tr.proba.sum(axis=1), 1.0, atol=1e-12)
        assert np.all(tr.proba >= 0)


def test_bench_smoke():
    from carefulness.bench.classifier import run

    out = run(n_trials=4, T=20, n_stream_trials=1)
    for k in ("paper_eq3", "sequential_llr"):
        assert out[k]["step_median_us"] > 0 and out[k]["batch_trial_steps_per_s"] > 0
    assert out["reference"]["model_predict_1pt_us"] > 0
