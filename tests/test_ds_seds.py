"""Tests of carefulness.ds.seds: gradients, stability constraints (property-based), determinism, estimator API."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import approx_fprime
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.pipeline import make_pipeline
from sklearn.utils.estimator_checks import parametrize_with_checks

from _ds_data import reaching_1d, spiral
from carefulness.ds import SEDS, GMRParams, rollout, select_n_components_bic

# The analytic gradient is checked on the private objective itself (no public face has it).
from carefulness.ds.seds import VAR_CAP, _Layout, _objective, lyapunov_from_data, lyapunov_violation

# --------------------------------------------------------------------------- gradients


@pytest.mark.parametrize("w_mse,w_nll", [(0.0, 1.0), (1.0, 0.0), (0.7, 0.3)])
@pytest.mark.parametrize("d,K", [(1, 3), (2, 2), (3, 2)])
def test_analytic_gradient_matches_finite_differences(w_mse, w_nll, d, K):
    rng = np.random.default_rng(d * 10 + K)
    lay = _Layout(K, d, w_nll > 0)
    X = rng.normal(size=(40, d))
    V = -X + 0.3 * rng.normal(size=(40, d))
    theta = 0.5 * rng.normal(size=lay.size)

    def f(t):
        return _objective(t, lay, X.T.copy(), V.T.copy(), w_mse, w_nll, 1e-4, 1e-3)

    J, g = f(theta)
    gn = approx_fprime(theta, lambda t: f(t)[0], 1e-7)
    np.testing.assert_allclose(g, gn, rtol=1e-4, atol=2e-6 * max(1.0, np.abs(g).max()))


# --------------------------------------------------------------------------- stability, property-based


def _sqrtm(P):
    lam, U = np.linalg.eigh(P)
    return (U * np.sqrt(lam)) @ U.T


def _check_constraints(m: SEDS, X=None, V=None) -> None:
    """The SEDS constraints under V(x) = x^T P x; with the training data, also the documented bounds."""
    d = m.n_features_in_
    P = m.lyapunov_
    np.testing.assert_allclose(np.linalg.det(P), 1.0, rtol=1e-9)
    T = _sqrtm(P)
    Ti = np.linalg.inv(T)
    for k in range(m.n_components):
        A = m.A_[k]
        assert np.max(np.linalg.eigvalsh(A.T @ P + P @ A)) < 0
        np.testing.assert_allclose(m.means_[k, d:], A @ m.means_[k, :d], rtol=1e-12, atol=1e-12)
        # Sigma_k = [[Sx, Sx A^T], [A Sx, A Sx A^T + Q]] with Sx, Q (the conditional covariance) positive definite
        c, Sx, Q = m.covariances_[k], m.covariances_[k, :d, :d], m.conditional_covariances_[k]
        assert np.min(np.linalg.eigvalsh(Sx)) > 0 and np.min(np.linalg.eigvalsh(Q)) > 0
        assert np.min(np.linalg.eigvalsh(c)) > 0
        assembled = np.block([[Sx, Sx @ A.T], [A @ Sx, A @ Sx @ A.T + Q]])
        np.testing.assert_allclose(c, assembled, rtol=1e-9, atol=1e-12 * np.abs(assembled).max())
        # A is the GMR regression matrix of the joint covariance
        np.testing.assert_allclose(c[d:, :d] @ np.linalg.inv(c[:d, :d]), A, rtol=1e-6, atol=1e-8)
        if X is not None:
            # bounded and well-conditioned, in the coordinates of the fit: y = T x, rescaled to RMS 1
            sx, sv = np.sqrt(np.mean(np.square(X @ T))), np.sqrt(np.mean(np.square(V @ T)))
            cap, reg = VAR_CAP * d, m.reg
            for S, s in ((T @ Sx @ T, sx), (T @ Q @ T, sv)):
                lam = np.linalg.eigvalsh(S) / s**2
                assert lam.min() >= reg * (1 - 1e-9) and lam.max() <= (reg + cap) * (1 + 1e-9), lam
            Ay = T @ A @ Ti * (sx / sv)
            a = np.linalg.norm(Ay, 2)
            assert a <= (m.eps + 2 * m.max_rate) * (1 + 1e-9)
            assert np.max(np.linalg.eigvalsh(0.5 * (Ay + Ay.T))) <= -m.eps * (1 - 1e-9)
            M = np.block([[T / sx, np.zeros((d, d))], [np.zeros((d, d)), T / sv]])
            lam = np.linalg.eigvalsh(M @ c @ M.T)
            assert lam.min() >= reg / (1 + a) ** 2 * (1 - 1e-9) and lam.max() <= (reg + cap) * (1 + a) ** 2
    np.testing.assert_allclose(m.priors_.sum(), 1.0)
    assert np.all(m.priors_ > 0)
    assert m.constraint_report()["max_eig_sym_A"] < 0


def _random_demos(seed: int, d: int, n: int = 80):
    """Arbitrary (not necessarily stable-looking) data: random points and velocities."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d)) * rng.uniform(0.1, 50)
    V = rng.normal(size=(n, d)) * rng.uniform(0.1, 50) + rng.normal() * X
    return X, V


_fit_settings = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@_fit_settings
@example(seed=10000, d=1, K=2, objective="mse", lyapunov="identity", max_rate=100.0)  # Sigma_x reached ~1e30
@given(
    seed=st.integers(0, 10_000),
    d=st.integers(1, 3),
    K=st.integers(1, 3),
    objective=st.sampled_from(["likelihood", "mse", "mixed"]),
    lyapunov=st.sampled_from(["identity", "data"]),
    max_rate=st.sampled_from([1.0, 100.0]),
)
def test_fitted_model_is_stable(seed, d, K, objective, lyapunov, max_rate):
    X, V = _random_demos(seed, d)
    m = SEDS(n_components=K, objective=objective, lyapunov=lyapunov, max_rate=max_rate, max_iter=60,
             random_state=seed).fit(X, V)  # fmt: skip
    _check_constraints(m, X, V)
    P = m.lyapunov_
    if lyapunov == "identity" or d == 1:
        np.testing.assert_array_equal(P, np.eye(d))
    rng = np.random.default_rng(seed + 1)
    scale = np.abs(X).max()
    # Lyapunov: V(x) = x^T P x, dV/dt = 2 x^T P f(x) < 0 away from the origin, everywhere sampled
    Z = rng.uniform(-3, 3, size=(500, d)) * scale
    assert np.all(np.sum((Z @ P) * m.velocity(Z), axis=1) < 0)
    # rollouts from random starts in a box reach the target: with T = P^1/2 and lam the smallest
    # contraction rate min_k -max eig(sym(T A_k T^-1)), |T x(t)| <= |T x0| exp(-lam t).
    # (An error-controlled integrator: fitted to random data, the gating can be sharp.)
    T = _sqrtm(P)
    Ti = np.linalg.inv(T)
    lam = min(-np.max(np.linalg.eigvalsh(0.5 * (T @ A @ Ti + (T @ A @ Ti).T))) for A in m.A_)
    assert lam > 0
    x0 = rng.uniform(-1, 1, size=(6, d)) * scale
    t_end = min(np.log(1e3) / lam, 200.0 / np.max(np.abs(m.A_)))
    sol = solve_ivp(
        lambda t, y, f=m.velocity_function(): f(y.reshape(-1, d)).ravel(), (0, t_end), x0.ravel(), rtol=1e-7,
        atol=1e-10 * scale,
    )
    assert sol.success
    norms = np.linalg.norm(sol.y.T.reshape(len(sol.t), -1, d) @ T, axis=2)
    assert np.all(np.diff(norms, axis=0) <= 1e-6 * norms[:-1] + 1e-9 * scale)  # |T x| never increases
    assert np.all(norms[-1] <= norms[0] * np.exp(-lam * t_end) * 1.001 + 1e-8 * scale)


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 10_000), objective=st.sampled_from(["likelihood", "mse", "mixed"]),
       lyapunov=st.sampled_from(["identity", "data"]))  # fmt: skip
def test_fit_is_deterministic_for_a_seed(seed, objective, lyapunov):
    X, V = _random_demos(seed, 2, n=60)
    kw = dict(n_components=2, objective=objective, lyapunov=lyapunov, max_iter=40, random_state=seed)
    a, b = SEDS(**kw).fit(X, V), SEDS(**kw).fit(X, V)
    for attr in ("priors_", "means_", "covariances_", "A_", "conditional_covariances_", "lyapunov_"):
        np.testing.assert_array_equal(getattr(a, attr), getattr(b, attr))
    for attr in ("loglik_", "mse_", "bic_", "n_iter_", "converged_"):
        assert getattr(a, attr) == getattr(b, attr)


# --------------------------------------------------------------------------- fits on demonstrations


@pytest.mark.parametrize("objective,K,min_r2", [("likelihood", 4, 0.6), ("mse", 3, 0.9)])
def test_fits_1d_reaching(objective, K, min_r2):
    X, V = reaching_1d(x0_range=(0.45, 0.5), T_range=(1.0, 1.1))
    m = SEDS(K, objective=objective, random_state=0).fit(X, V)
    _check_constraints(m, X, V)
    assert m.score(X, V) > min_r2
    traj = rollout(m, X[0], 0.01, tol=1e-3, max_steps=20_000)
    assert np.linalg.norm(traj[-1]) < 1e-3
    assert m.n_iter_ >= 1 and isinstance(m.converged_, bool)
    assert np.isfinite(m.loglik_) and m.mse_ >= 0 and np.isfinite(m.bic_)


def test_mse_objective_beats_likelihood_on_mse():
    X, V = spiral(2, seed=1)
    lik = SEDS(2, objective="likelihood", random_state=0).fit(X, V)
    mse = SEDS(2, objective="mse", random_state=0).fit(X, V)
    assert mse.mse_ <= lik.mse_ * 1.01
    assert lik.loglik_ >= mse.loglik_ - 1e-6


def test_select_n_components_bic():
    X, V = reaching_1d()
    k, table = select_n_components_bic(X, V, range(1, 4), max_iter=80, random_state=0)
    assert [r["k"] for r in table] == [1, 2, 3]
    assert table[k - 1]["bic"] == min(r["bic"] for r in table)
    assert all(np.isfinite(r["bic"]) and np.isfinite(r["loglik"]) for r in table)
    k2, table2 = select_n_components_bic(X, V, range(1, 4), criterion_model="gmm", random_state=0)
    assert [r["k"] for r in table2] == [1, 2, 3]
    assert table2[k2 - 1]["bic"] == min(r["bic"] for r in table2)
    with pytest.raises(ValueError, match="criterion_model"):
        select_n_components_bic(X, V, range(1, 2), criterion_model="aic")
    with pytest.raises(ValueError, match="no admissible K"):
        select_n_components_bic(X[:3], V[:3], range(5, 7))


def test_n_init_keeps_the_best_start():
    X, V = spiral(2, seed=3)
    one = SEDS(3, objective="mse", max_iter=80, random_state=0).fit(X, V)
    three = SEDS(3, objective="mse", max_iter=80, n_init=3, random_state=0).fit(X, V)
    _check_constraints(three, X, V)
    assert three.mse_ <= one.mse_ * (1 + 1e-9)  # the first start is the n_init=1 fit
    with pytest.raises(ValueError, match="n_init"):
        SEDS(n_init=0).fit(X, V)


def _non_normal_demos(seed: int = 0):
    """Demonstrations of xdot = A x with A Hurwitz but A + A^T indefinite: |x| grows at first, x^T P x does not."""
    A = np.array([[-1.0, 6.0], [0.0, -1.5]])
    rng = np.random.default_rng(seed)
    xs, vs = [], []
    for _ in range(4):
        x = rng.uniform(-1, 1, size=2) * 10
        for _ in range(150):
            xs.append(x.copy())
            vs.append(A @ x)
            x = x + 0.02 * (A @ x)
    return np.array(xs), np.array(vs), A


def test_lyapunov_from_data_finds_a_certificate_the_identity_misses():
    X, V, A = _non_normal_demos()
    assert lyapunov_violation(np.eye(2), X, V) > 0.05  # many samples move away from the origin
    P = lyapunov_from_data(X, V, max_cond=1e3)
    np.testing.assert_allclose(P, P.T)
    lam = np.linalg.eigvalsh(P)
    assert lam.min() > 0 and np.prod(lam) == pytest.approx(1.0) and lam.max() / lam.min() <= 1e3 * (1 + 1e-9)
    assert lyapunov_violation(P, X, V) < 1e-3
    # the cap binds: an eigenvalue ratio of at most 2 cannot certify this system
    P2 = lyapunov_from_data(X, V, max_cond=2.0)
    lam2 = np.linalg.eigvalsh(P2)
    assert lam2.max() / lam2.min() <= 2.0 * (1 + 1e-9)
    assert lyapunov_violation(P2, X, V) > lyapunov_violation(P, X, V)
    # the penalty shrinks P towards I; d = 1 gives [[1]]
    P3 = lyapunov_from_data(X, V, max_cond=1e3, penalty=1.0)
    assert np.sum(np.log(np.linalg.eigvalsh(P3)) ** 2) < np.sum(np.log(lam) ** 2)
    np.testing.assert_array_equal(lyapunov_from_data(X[:, :1], V[:, :1]), np.eye(1))
    # contraction loses nothing; pure expansion loses all the velocity energy
    assert lyapunov_violation(np.eye(2), X, -X) == 0.0
    assert lyapunov_violation(np.eye(2), X, X) == pytest.approx(1.0)


def test_lyapunov_data_fits_what_the_identity_cannot():
    X, V, _ = _non_normal_demos()
    ident = SEDS(3, random_state=0, reg=1e-2).fit(X, V)
    learned = SEDS(3, random_state=0, reg=1e-2, lyapunov="data", lyapunov_max_cond=1e3).fit(X, V)
    _check_constraints(ident, X, V)
    _check_constraints(learned, X, V)
    assert not np.allclose(learned.lyapunov_, np.eye(2))
    # with |x|^2 as the certificate, f can follow none of the samples that move away from the origin
    assert learned.mse_ < 0.5 * ident.mse_
    rep = learned.constraint_report()
    assert rep["max_eig_sym_A"] < 0 and rep["min_eig_cov"] > 0
    # A_k + A_k^T alone need not be negative definite any more; A_k^T P + P A_k is
    P = learned.lyapunov_
    assert all(np.max(np.linalg.eigvalsh(Ak.T @ P + P @ Ak)) < 0 for Ak in learned.A_)


# --------------------------------------------------------------------------- estimator API


def test_params_and_errors():
    m = SEDS(n_components=4, objective="mse", max_iter=7, tol=1e-5, reg=1e-3, random_state=3)
    assert m.get_params() == dict(
        n_components=4, objective="mse", max_iter=7, tol=1e-5, reg=1e-3, eps=1e-3, init="gmm", n_init=1, random_state=3,
        likelihood_weight=0.1, lyapunov="identity", lyapunov_max_cond=100.0, lyapunov_penalty=0.0, max_rate=100.0,
    )
    assert clone(m).set_params(n_components=2).n_components == 2
    with pytest.raises(NotFittedError):
        m.predict(np.zeros((2, 1)))
    X, V = reaching_1d()
    with pytest.raises(ValueError, match="objective"):
        SEDS(objective="bogus").fit(X, V)
    with pytest.raises(ValueError, match="lyapunov must"):
        SEDS(lyapunov="bogus").fit(X, V)
    with pytest.raises(ValueError, match="lyapunov_max_cond"):
        SEDS(lyapunov_max_cond=0.5).fit(X, V)
    with pytest.raises(ValueError, match="lyapunov_penalty"):
        SEDS(lyapunov_penalty=-1.0).fit(X, V)
    with pytest.raises(ValueError, match="likelihood_weight"):
        SEDS(objective="mixed", likelihood_weight=-1.0).fit(X, V)
    with pytest.raises(ValueError, match="columns"):
        SEDS(1).fit(np.hstack([X, X]), V)
    m = SEDS(2, max_iter=20, random_state=0).fit(X, V)
    with pytest.raises(ValueError):
        m.predict(np.zeros((3, 2)))
    assert pickle.loads(pickle.dumps(m)).predict(X).tolist() == m.predict(X).tolist()


#: scikit-learn's generic checks that FAIL on SEDS, with the reason. They all
#: generate generic regression data: X with p > 1 columns and a 1-D y (or a y
#: with another number of columns). A dynamical system xdot = f(x) needs Xdot
#: with exactly X's columns (a velocity per state dimension), so SEDS refuses
#: such data with a ValueError, and each check fails at its first fit. They
#: run as strict xfails: one that starts passing fails the suite (then remove
#: it from here). What they would check is tested below on data SEDS accepts
#: (test_sklearn_checks_that_apply_pass_on_ds_data and the tests after it).
_Y_SHAPE = "generic data with X (n, p>1) and 1-D y; SEDS needs Xdot with X's shape (a velocity per state dimension)"
EXPECTED_FAILING_SKLEARN_CHECKS = {
    name: _Y_SHAPE
    for name in [
        "check_fit_score_takes_y",
        "check_estimators_overwrite_params",
        "check_dont_overwrite_parameters",
        "check_estimators_fit_returns_self",
        "check_readonly_memmap_input",
        "check_n_features_in_after_fitting",
        "check_positive_only_tag_during_fit",
        "check_estimators_dtypes",
        "check_dtype_object",
        "check_pipeline_consistency",
        "check_estimators_nan_inf",
        "check_estimators_pickle",
        "check_f_contiguous_array_estimator",
        "check_regressors_train",
        "check_regressor_data_not_an_array",
        "check_regressor_multioutput",
        "check_regressors_no_decision_function",
        "check_supervised_y_2d",
        "check_regressors_int",
        "check_non_transformer_estimators_n_iter",
        "check_methods_sample_order_invariance",
        "check_methods_subset_invariance",
        "check_dict_unchanged",
        "check_fit_idempotent",
        "check_fit_check_is_fitted",
        "check_n_features_in",
        "check_fit2d_predict1d",
    ]
}


@parametrize_with_checks(
    [SEDS(n_components=2, max_iter=30, random_state=0)],
    expected_failed_checks=lambda est: EXPECTED_FAILING_SKLEARN_CHECKS,
    xfail_strict=True,
)
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


def test_sklearn_checks_that_apply_pass_on_ds_data():
    """The substance of the failing checks, on data SEDS accepts (X and Xdot of the same shape)."""
    X, V = spiral(2, n=40, seed=5)
    m = SEDS(2, max_iter=30, random_state=0)
    assert m.fit(X, V) is m  # fit returns self
    assert m.n_features_in_ == 2 and m.n_iter_ >= 1
    p = m.predict(X)
    # sample order / subset invariance, idempotent fit, pickling
    perm = np.random.default_rng(0).permutation(len(X))
    np.testing.assert_allclose(m.predict(X[perm]), p[perm], rtol=1e-12)
    np.testing.assert_allclose(m.predict(X[:7]), p[:7], rtol=1e-12)
    np.testing.assert_array_equal(clone(m).fit(X, V).predict(X), p)
    np.testing.assert_array_equal(m.fit(X, V).predict(X), p)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(m)).predict(X), p)
    # read-only / F-contiguous / list input, in fit and predict
    Xr = np.asfortranarray(X.copy())
    Xr.flags.writeable = False
    Vr = np.asfortranarray(V.copy())
    Vr.flags.writeable = False
    np.testing.assert_array_equal(m.predict(Xr), p)
    np.testing.assert_array_equal(m.predict(X.tolist()), p)
    # (F order changes the summation order of the fit's reductions: equal to rounding)
    np.testing.assert_allclose(clone(m).fit(Xr, Vr).predict(X), p, rtol=1e-8, atol=1e-10)
    np.testing.assert_array_equal(clone(m).fit(X.tolist(), V.tolist()).predict(X), p)
    with pytest.raises(ValueError):
        m.predict(np.where(np.arange(len(X))[:, None] == 0, np.nan, X))
    assert np.isfinite(m.score(X, V))
    # in a pipeline: same predictions and score
    pipe = make_pipeline(clone(m)).fit(X, V)
    np.testing.assert_array_equal(pipe.predict(X), p)
    assert pipe.score(X, V) == m.score(X, V)
    assert not hasattr(m, "decision_function") and not hasattr(m, "predict_proba")


def test_fit_leaves_params_and_inputs_untouched():
    """check_estimators_overwrite_params, check_dont_overwrite_parameters, check_dict_unchanged."""
    X, V = spiral(2, n=40, seed=6)
    X0, V0 = X.copy(), V.copy()
    m = SEDS(2, objective="mse", max_iter=20, reg=1e-3, random_state=np.int64(4))
    params = m.get_params(deep=True)
    before = set(vars(m))
    m.fit(X, V)
    after = m.get_params(deep=True)
    assert after.keys() == params.keys()
    for k in params:
        assert after[k] is params[k] or after[k] == params[k], k
    np.testing.assert_array_equal(X, X0)
    np.testing.assert_array_equal(V, V0)
    added = set(vars(m)) - before
    assert added and all(a.endswith("_") or a.startswith("_") for a in added), added
    assert {"priors_", "means_", "covariances_", "A_", "conditional_covariances_", "n_features_in_"} <= added
    state = pickle.dumps(vars(m))
    for method in (m.predict, m.velocity):
        method(X)
    m.score(X, V)
    m.conditional_logpdf(X, V)
    m.joint_logpdf(X, V)
    m.gmr_terms(X)
    assert pickle.dumps(vars(m)) == state  # predicting changes nothing


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_and_inf_refused(bad):
    """check_estimators_nan_inf: in X or Xdot for fit, in X for every prediction method."""
    X, V = spiral(2, n=30, seed=7)
    m = SEDS(2, max_iter=20, random_state=0).fit(X, V)
    for which in ("X", "V"):
        Xb, Vb = X.copy(), V.copy()
        (Xb if which == "X" else Vb)[4, 1] = bad
        with pytest.raises(ValueError, match="NaN|infinity"):
            SEDS(2, max_iter=5, random_state=0).fit(Xb, Vb)
    Xb = X.copy()
    Xb[2, 0] = bad
    for method in (m.predict, m.velocity):
        with pytest.raises(ValueError, match="NaN|infinity"):
            method(Xb)
    for method in (m.score, m.conditional_logpdf, m.joint_logpdf):
        with pytest.raises(ValueError, match="NaN|infinity"):
            method(Xb, V)


def test_dtypes():
    """check_estimators_dtypes, check_dtype_object, check_regressors_int: inputs are read as float64."""
    X, V = spiral(2, n=40, seed=8)
    kw = dict(n_components=2, max_iter=30, random_state=0)
    for dtype in (np.float32, np.int64, np.int32):
        Xd, Vd = X.astype(dtype), V.astype(dtype)
        a = SEDS(**kw).fit(Xd, Vd)
        b = SEDS(**kw).fit(Xd.astype(np.float64), Vd.astype(np.float64))
        np.testing.assert_array_equal(a.means_, b.means_)
        assert a.predict(Xd).dtype == np.float64
        np.testing.assert_array_equal(a.predict(Xd), b.predict(Xd.astype(np.float64)))
    ref = SEDS(**kw).fit(X, V)
    np.testing.assert_array_equal(SEDS(**kw).fit(X.astype(object), V.astype(object)).means_, ref.means_)
    np.testing.assert_array_equal(ref.predict(X.astype(object)), ref.predict(X))
    with pytest.raises(ValueError, match="could not convert string"):
        SEDS(**kw).fit(np.full(X.shape, "a", dtype=object), V)
    with pytest.raises(ValueError, match="could not convert string"):
        ref.predict(np.full(X.shape, "a", dtype=object))


def test_predict_needs_2d_input_with_the_fitted_features():
    """check_fit2d_predict1d, check_n_features_in(_after_fitting), check_fit_check_is_fitted."""
    X, V = spiral(2, n=30, seed=9)
    m = SEDS(2, max_iter=20, random_state=0)
    for call in (lambda: m.predict(X), lambda: m.velocity(X), lambda: m.velocity_function(),
                 lambda: m.conditional_logpdf(X, V), lambda: m.joint_logpdf(X, V), lambda: m.gmr_terms(X),
                 lambda: m.constraint_report(), lambda: m.n_parameters(), lambda: m.gmr_params()):  # fmt: skip
        with pytest.raises(NotFittedError):
            call()
    assert not hasattr(m, "n_features_in_")
    m.fit(X, V)
    for method in (m.predict, m.velocity):
        with pytest.raises(ValueError, match="2D array"):
            method(X[0])
        with pytest.raises(ValueError, match="3 features, but SEDS is expecting 2"):
            method(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="2D array"):
        m.score(X[0], V[0])
    m1 = SEDS(2, max_iter=20, random_state=0).fit(X[:, :1], V[:, :1])
    with pytest.raises(ValueError, match="2D array"):
        m1.predict(X[:, 0])  # even with one feature, a 1-D X is refused


# --------------------------------------------------------------------------- 1-D models


def test_shapes_1d():
    X, V = reaching_1d()
    m2 = SEDS(2, max_iter=50, random_state=0).fit(X, V)
    m1 = SEDS(2, max_iter=50, random_state=0).fit(X, V[:, 0])
    assert m2.predict(X).shape == (len(X), 1)
    assert m1.predict(X).shape == (len(X),)  # mirrors y, as scikit-learn regressors do
    assert m1.velocity(X).shape == (len(X), 1)
    np.testing.assert_array_equal(m1.velocity(X), m2.predict(X))
    assert m1.conditional_logpdf(X, V[:, 0]).shape == (len(X),)
    assert m1.joint_logpdf(X, V).shape == (len(X),)
    with pytest.raises(ValueError):
        m2.conditional_logpdf(X, np.hstack([V, V]))


def test_gmr_params_1d():
    X, V = reaching_1d()
    m = SEDS(3, max_iter=60, random_state=0).fit(X, V)
    params = m.gmr_params()
    assert isinstance(params, GMRParams)
    pri, mx, mv, vx, A, cv = params
    x = X[:, 0]
    w = pri * np.exp(-0.5 * (x[:, None] - mx) ** 2 / vx) / np.sqrt(2 * np.pi * vx)
    h = w / w.sum(1, keepdims=True)
    np.testing.assert_allclose(np.sum(h * (mv + A * (x[:, None] - mx)), 1), m.predict(X)[:, 0], rtol=1e-7, atol=1e-10)
    dens = np.sum(h * np.exp(-0.5 * (V[:, 0, None] - mv - A * (x[:, None] - mx)) ** 2 / cv) / np.sqrt(2 * np.pi * cv), 1)
    np.testing.assert_allclose(np.log(dens), m.conditional_logpdf(X, V), rtol=1e-7, atol=1e-9)
    with pytest.raises(ValueError):
        SEDS(1, max_iter=5).fit(np.ones((5, 2)) * [1, 2], np.ones((5, 2))).gmr_params()
