"""Tests of carefulness.belief.paper: the paper's Eq. 3 classifier, streaming and batch.

The models are small real 1-D dynamical systems (a hand-built GMR and a
linear DS with Gaussian noise, tests/_ds_data.py), written independently of
the package's GMR evaluation.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _ds_data import DT, MODELS, LinearDS, integrate, random_hand_gmr, trials
from carefulness.belief import PaperClassifier


def test_update_hand_computed():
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


def test_arguments_checked():
    with pytest.raises(ValueError, match="one model per label"):
        PaperClassifier([LinearDS(1.0)], eps=4.0, dt=DT, labels=("a",))
    with pytest.raises(ValueError, match="positive"):
        PaperClassifier(MODELS, eps=0.0, dt=DT)
    with pytest.raises(ValueError, match="b0"):
        PaperClassifier(MODELS, eps=4.0, dt=DT, b0=(0.7, 0.7))


@pytest.mark.parametrize("models", [MODELS, [LinearDS(2.0, 0.2), LinearDS(1.0, 0.2)]])
def test_streaming_equals_batch(models):
    rng = np.random.default_rng(1)
    xs, xds, _ = trials(models, 6, rng)
    times = [np.arange(len(x)) * DT + 3.0 for x in xs]  # absolute timestamps: onset subtracted
    paper = PaperClassifier(models, eps=4.0, dt=DT)
    batch = paper.replay_batch(xs, xds, times)
    for i in range(len(xs)):
        tr = paper.run_trial(xs[i], xds[i], times[i])
        bt = batch.trial(i)
        np.testing.assert_allclose(bt.proba, tr.proba, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(bt.label, tr.label)
        assert bt.final_label == tr.final_label
        assert bt.decision_step == tr.decision_step
        assert bt.decision_time == pytest.approx(tr.decision_time, abs=1e-12)
        np.testing.assert_allclose(bt.f, tr.f, rtol=0, atol=1e-12)
        np.testing.assert_allclose(bt.error, tr.error, rtol=0, atol=1e-12)
        if isinstance(models[0], LinearDS):
            # f_i(x) is the same product in both faces: then the rule gives the same bits.
            np.testing.assert_array_equal(bt.proba.view(np.uint64), tr.proba.view(np.uint64))
            np.testing.assert_array_equal(bt.error.view(np.uint64), tr.error.view(np.uint64))
    # Padding is NaN / -1, lengths and mask consistent.
    b = paper.replay_batch(xs, xds)
    assert np.all(np.isnan(b.proba[~b.mask])) and np.all(b.label[~b.mask] == -1)
    assert np.all(np.isnan(b.f[~b.mask])) and np.all(np.isnan(b.error[~b.mask]))
    assert np.array_equal(b.mask.sum(axis=1), b.lengths)


def test_padded_2d_input_equals_ragged():
    rng = np.random.default_rng(2)
    xs, xds, _ = trials(MODELS, 4, rng)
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
    models = [random_hand_gmr(rng), random_hand_gmr(rng)]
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
    # Slow path (models without gmr_params) agrees on the linear DS.
    lin = [LinearDS(2.0, 0.2), LinearDS(1.0, 0.2)]
    x, xd = integrate(lin[label], 0.5, 60)
    assert PaperClassifier(lin, eps=4.0, dt=DT).run_trial(x, xd).final_label == label


def test_decision_time():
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


def test_fast_path_flags():
    clf = PaperClassifier(MODELS, eps=4.0, dt=DT)
    assert all(ev.fast_f and ev.fast_logpdf for ev in clf.evaluators)
    clf = PaperClassifier([LinearDS(2.0), LinearDS(1.0)], eps=4.0, dt=DT)
    assert not any(ev.fast_f for ev in clf.evaluators)
