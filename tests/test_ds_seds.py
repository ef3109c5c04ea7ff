"""SEDS: gradients, stability constraints (property-based), determinism, estimator API, model files."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import approx_fprime
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.utils.estimator_checks import parametrize_with_checks

from _ds_data import reaching_1d, spiral
from carefulness.ds import SEDS, dumps_model, load_model, rollout, save_model, select_n_components_bic
from carefulness.ds.seds import _Layout, _objective

# --------------------------------------------------------------------------- gradients


@pytest.mark.parametrize("objective", ["likelihood", "mse"])
@pytest.mark.parametrize("d,K", [(1, 3), (2, 2), (3, 2)])
def test_analytic_gradient_matches_finite_differences(objective, d, K):
    rng = np.random.default_rng(d * 10 + K)
    lay = _Layout(K, d, objective == "likelihood")
    X = rng.normal(size=(40, d))
    V = -X + 0.3 * rng.normal(size=(40, d))
    theta = 0.5 * rng.normal(size=lay.size)
    J, g = _objective(theta, lay, X, V, objective, 1e-4, 1e-3)
    gn = approx_fprime(theta, lambda t: _objective(t, lay, X, V, objective, 1e-4, 1e-3)[0], 1e-7)
    np.testing.assert_allclose(g, gn, rtol=1e-4, atol=2e-6 * max(1.0, np.abs(g).max()))


# --------------------------------------------------------------------------- stability, property-based


def _check_constraints(m: SEDS) -> None:
    d = m.n_features_in_
    for k in range(m.n_components):
        A = m.A_[k]
        assert np.max(np.linalg.eigvalsh(A + A.T)) < 0
        np.testing.assert_allclose(m.means_[k, d:], A @ m.means_[k, :d], rtol=1e-12, atol=1e-12)
        assert np.min(np.linalg.eigvalsh(m.covariances_[k])) > 0
        # A is the GMR regression matrix of the joint covariance
        c = m.covariances_[k]
        np.testing.assert_allclose(c[d:, :d] @ np.linalg.inv(c[:d, :d]), A, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(m.priors_.sum(), 1.0)
    assert np.all(m.priors_ > 0)


def _random_demos(seed: int, d: int, n: int = 80):
    """Arbitrary (not necessarily stable-looking) data: random points and velocities."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d)) * rng.uniform(0.1, 50)
    V = rng.normal(size=(n, d)) * rng.uniform(0.1, 50) + rng.normal() * X
    return X, V


_fit_settings = settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@_fit_settings
@given(
    seed=st.integers(0, 10_000),
    d=st.integers(1, 3),
    K=st.integers(1, 3),
    objective=st.sampled_from(["likelihood", "mse"]),
)
def test_fitted_model_is_stable(seed, d, K, objective):
    X, V = _random_demos(seed, d)
    m = SEDS(n_components=K, objective=objective, max_iter=60, random_state=seed).fit(X, V)
    _check_constraints(m)
    rng = np.random.default_rng(seed + 1)
    scale = np.abs(X).max()
    # Lyapunov: V(x) = |x|^2, dV/dt = 2 x . f(x) < 0 away from the origin, everywhere sampled
    P = rng.uniform(-3, 3, size=(500, d)) * scale
    assert np.all(np.sum(P * m.velocity(P), axis=1) < 0)
    # rollouts from random starts in a box reach the target: with lam the smallest
    # contraction rate min_k -max eig((A_k + A_k^T) / 2), |x(t)| <= |x0| exp(-lam t).
    # (An error-controlled integrator: fitted to random data, the gating can be sharp.)
    lam = min(-np.max(np.linalg.eigvalsh(0.5 * (A + A.T))) for A in m.A_)
    assert lam > 0
    x0 = rng.uniform(-1, 1, size=(6, d)) * scale
    T = min(np.log(1e3) / lam, 200.0 / np.max(np.abs(m.A_)))
    sol = solve_ivp(
        lambda t, y: m._velocity(y.reshape(-1, d)).ravel(), (0, T), x0.ravel(), rtol=1e-7, atol=1e-10 * scale
    )
    assert sol.success
    norms = np.linalg.norm(sol.y.T.reshape(len(sol.t), -1, d), axis=2)
    assert np.all(np.diff(norms, axis=0) <= 1e-6 * norms[:-1] + 1e-9 * scale)  # |x| never increases
    assert np.all(norms[-1] <= norms[0] * np.exp(-lam * T) * 1.001 + 1e-8 * scale)


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 10_000), objective=st.sampled_from(["likelihood", "mse"]))
def test_fit_is_deterministic_for_a_seed(seed, objective):
    X, V = _random_demos(seed, 2, n=60)
    kw = dict(n_components=2, objective=objective, max_iter=40, random_state=seed)
    a, b = SEDS(**kw).fit(X, V), SEDS(**kw).fit(X, V)
    for attr in ("priors_", "means_", "covariances_", "A_"):
        np.testing.assert_array_equal(getattr(a, attr), getattr(b, attr))
    assert dumps_model(a, provenance={}) == dumps_model(b, provenance={})


# --------------------------------------------------------------------------- fits on demonstrations


@pytest.mark.parametrize("objective,K,min_r2", [("likelihood", 4, 0.6), ("mse", 3, 0.9)])
def test_fits_1d_reaching(objective, K, min_r2):
    X, V = reaching_1d(x0_range=(0.45, 0.5), T_range=(1.0, 1.1))
    m = SEDS(K, objective=objective, random_state=0).fit(X, V)
    _check_constraints(m)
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
    assert k in (1, 2, 3) and [r["k"] for r in table] == [1, 2, 3]
    assert table[k - 1]["bic"] == min(r["bic"] for r in table)
    k2, table2 = select_n_components_bic(X, V, range(1, 4), criterion_model="gmm", random_state=0)
    assert k2 in (1, 2, 3) and len(table2) == 3


# --------------------------------------------------------------------------- estimator API


def test_params_and_errors():
    m = SEDS(n_components=4, objective="mse", max_iter=7, tol=1e-5, reg=1e-3, random_state=3)
    assert m.get_params() == dict(
        n_components=4, objective="mse", max_iter=7, tol=1e-5, reg=1e-3, eps=1e-3, init="gmm", n_init=1, random_state=3
    )
    assert clone(m).set_params(n_components=2).n_components == 2
    with pytest.raises(NotFittedError):
        m.predict(np.zeros((2, 1)))
    X, V = reaching_1d()
    with pytest.raises(ValueError, match="objective"):
        SEDS(objective="bogus").fit(X, V)
    with pytest.raises(ValueError, match="columns"):
        SEDS(1).fit(np.hstack([X, X]), V)
    m = SEDS(2, max_iter=20, random_state=0).fit(X, V)
    with pytest.raises(ValueError):
        m.predict(np.zeros((3, 2)))
    assert pickle.loads(pickle.dumps(m)).predict(X).tolist() == m.predict(X).tolist()


#: scikit-learn checks that cannot apply, with the reason. They generate generic
#: regression data with X of p > 1 columns and a 1-D y; a dynamical system
#: xdot = f(x) needs Xdot with exactly X's columns, so SEDS refuses such data.
_Y_SHAPE = "generic data with X (n, p>1) and 1-D y; SEDS needs Xdot with X's shape (a velocity per state dimension)"
SKIPPED_CHECKS = {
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
    [SEDS(n_components=2, max_iter=30, random_state=0)], expected_failed_checks=lambda est: SKIPPED_CHECKS
)
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


def test_sklearn_checks_that_apply_pass_on_ds_data():
    """The substance of the skipped checks, on data SEDS accepts (X and Xdot of the same shape)."""
    X, V = spiral(2, n=40, seed=5)
    m = SEDS(2, max_iter=30, random_state=0)
    assert m.fit(X, V) is m  # fit returns self
    assert m.n_features_in_ == 2
    p = m.predict(X)
    # sample order / subset invariance, idempotent fit, pickling
    perm = np.random.default_rng(0).permutation(len(X))
    np.testing.assert_allclose(m.predict(X[perm]), p[perm], rtol=1e-12)
    np.testing.assert_allclose(m.predict(X[:7]), p[:7], rtol=1e-12)
    np.testing.assert_array_equal(clone(m).fit(X, V).predict(X), p)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(m)).predict(X), p)
    # read-only / F-contiguous / list input
    Xr = np.asfortranarray(X.copy())
    Xr.flags.writeable = False
    np.testing.assert_array_equal(m.predict(Xr), p)
    np.testing.assert_array_equal(m.predict(X.tolist()), p)
    with pytest.raises(ValueError):
        m.predict(np.where(np.arange(len(X))[:, None] == 0, np.nan, X))
    assert np.isfinite(m.score(X, V))


# --------------------------------------------------------------------------- model files


def test_model_file_round_trip_is_exact(tmp_path):
    X, V = spiral(2, seed=2)
    m = SEDS(3, objective="mse", max_iter=100, random_state=1).fit(X, V)
    prov = {"trials": ["p1/red/full/1", "p1/red/full/2"], "data_sha256": "ab" * 32}
    path = tmp_path / "models" / "careful.json"
    save_model(m, path, provenance=prov)
    text = path.read_text()
    assert text == dumps_model(m, provenance=prov)
    doc = json.loads(text)
    assert list(doc) == sorted(doc) and doc["provenance"] == prov
    assert "fit_time" not in text and doc["estimator_params"]["objective"] == "mse"
    m2 = load_model(path)
    Xq = np.random.default_rng(0).normal(size=(200, 2)) * 20
    np.testing.assert_array_equal(m2.predict(Xq), m.predict(Xq))
    np.testing.assert_array_equal(m2.conditional_logpdf(Xq, Xq), m.conditional_logpdf(Xq, Xq))
    np.testing.assert_array_equal(m2.joint_logpdf(Xq, Xq), m.joint_logpdf(Xq, Xq))
    for attr in ("priors_", "means_", "covariances_", "A_"):
        np.testing.assert_array_equal(getattr(m2, attr), getattr(m, attr))
    assert dumps_model(m2, provenance=prov) == text  # byte-identical re-save
    assert not list(path.parent.glob(".*tmp*"))  # no temporary left behind


def test_model_file_1d_y(tmp_path):
    X, V = reaching_1d()
    m = SEDS(2, max_iter=40, random_state=0).fit(X, V[:, 0])
    save_model(m, tmp_path / "m.json", provenance={})
    m2 = load_model(tmp_path / "m.json")
    assert m2.predict(X).shape == (len(X),)
    np.testing.assert_array_equal(m2.predict(X), m.predict(X))


# --------------------------------------------------------------------------- rollout


def test_rollout_shapes_and_methods():
    X, V = spiral(2, seed=4)
    m = SEDS(2, max_iter=60, random_state=0).fit(X, V)
    t = rollout(m, X[0], 0.01, n_steps=50)
    assert t.shape == (51, 1, 2) and np.array_equal(t[0, 0], X[0])
    t2 = rollout(m, X[:5], 0.01, n_steps=20, method="euler")
    assert t2.shape == (21, 5, 2)
    t3 = rollout(m.velocity, X[:2], 0.01, tol=1e-2)
    assert np.all(np.linalg.norm(t3[-1], axis=1) < 1e-2)
    # RK4 agrees with a fine Euler integration
    fine = rollout(m, X[0], 0.0005, n_steps=400, method="euler")[-1]
    np.testing.assert_allclose(rollout(m, X[0], 0.01, n_steps=20)[-1], fine, rtol=1e-2, atol=1e-2)
    with pytest.raises(ValueError):
        rollout(m, X[0], 0.01)


def test_n_init_keeps_the_best_start():
    X, V = spiral(2, seed=3)
    one = SEDS(3, objective="mse", max_iter=80, random_state=0).fit(X, V)
    three = SEDS(3, objective="mse", max_iter=80, n_init=3, random_state=0).fit(X, V)
    _check_constraints(three)
    assert three.mse_ <= one.mse_ * (1 + 1e-9)  # the first start is the n_init=1 fit
    with pytest.raises(ValueError, match="n_init"):
        SEDS(n_init=0).fit(X, V)
