"""Tests of carefulness.ds.rollout: integrating xdot = f(x) from one or many starts."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from _ds_data import spiral
from carefulness.ds import SEDS, rollout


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


def test_rollout_of_a_linear_system_by_hand():
    # xdot = -2 x: Euler x_k = x0 (1 - 2 dt)^k; RK4 x_k = x0 R(z)^k with z = -2 dt and
    # R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 (close to exp(-2 t)).
    f = lambda x: -2.0 * x  # noqa: E731
    e = rollout(f, [1.0, -0.5], 0.1, n_steps=3, method="euler")
    np.testing.assert_allclose(e[:, 0, 0], 0.8 ** np.arange(4))
    np.testing.assert_allclose(e[:, 0, 1], -0.5 * 0.8 ** np.arange(4))
    r = rollout(f, [1.0], 0.1, n_steps=10)
    z = -0.2
    np.testing.assert_allclose(r[:, 0, 0], (1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) ** np.arange(11), rtol=1e-13)
    np.testing.assert_allclose(r[-1, 0, 0], np.exp(-2.0), rtol=1e-4)

    class WithPredict:
        def predict(self, x):
            return -2.0 * x

    np.testing.assert_array_equal(rollout(WithPredict(), [1.0], 0.1, n_steps=10), r)
    stop = rollout(f, [1.0], 0.1, tol=0.5, max_steps=100)
    assert np.linalg.norm(stop[-1]) < 0.5 <= np.linalg.norm(stop[-2])


def test_rollout_refuses():
    f = lambda x: -x  # noqa: E731
    with pytest.raises(ValueError, match="dt"):
        rollout(f, [1.0], 0.0, n_steps=3)
    with pytest.raises(ValueError, match="method"):
        rollout(f, [1.0], 0.1, n_steps=3, method="midpoint")
    with pytest.raises(TypeError):
        rollout(object(), [1.0], 0.1, n_steps=3)
    with pytest.raises(NotFittedError):
        rollout(SEDS(2), [1.0], 0.1, n_steps=3)
