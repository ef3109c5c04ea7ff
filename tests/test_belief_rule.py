"""Tests of carefulness.belief.rule: the Eq. 3 update with winner-take-all, on floats and on arrays."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from carefulness.belief.rule import ARRAY_OPS, SCALAR_OPS, eq3_update, winner_take_all


def test_winner_take_all_by_hand():
    # Two labels: plain centring.
    assert winner_take_all([0.8, 0.4], [0.5, 0.5]) == pytest.approx([0.2, -0.2])
    # Three labels: centred, only the winner rises, exhausted beliefs give nothing.
    # bhat = (3, 1, 2), mean 2: u = (1, -1, 0) -> winner gets 1.
    assert winner_take_all([3.0, 1.0, 2.0], [0.4, 0.3, 0.3]) == pytest.approx([1.0, -1.0, 0.0])
    # bhat = (1, 4, 2.5): mean 2.5; non-winners (-1.5, 0) ; b_0 = 0 -> 0; winner 0.
    assert winner_take_all([1.0, 4.0, 2.5], [0.0, 0.5, 0.5]) == pytest.approx([0.0, 0.0, 0.0])
    # A non-winner above the mean gives nothing: bhat = (4, 1, 3.5), mean 2.833..;
    # u = (winner, -1.833.., 0 (clipped from +0.667)) -> winner +1.833...
    assert winner_take_all([4.0, 1.0, 3.5], [0.3, 0.3, 0.4]) == pytest.approx([11 / 6, -11 / 6, 0.0])
    # Tie goes to the first index.
    assert winner_take_all([1.0, 1.0], [0.5, 0.5]) == pytest.approx([0.0, 0.0])
    u = winner_take_all([2.0, 5.0, 5.0], [0.2, 0.4, 0.4])
    assert u[1] > 0 and u[2] == 0.0


def test_winner_take_all_on_arrays_is_per_trial():
    bhat = [np.array([0.8, 3.0, 1.0]), np.array([0.4, 1.0, 4.0]), np.array([0.0, 2.0, 2.5])]
    b = [np.array([0.3, 0.4, 0.0]), np.array([0.3, 0.3, 0.5]), np.array([0.4, 0.3, 0.5])]
    u = np.array(winner_take_all(bhat, b, ARRAY_OPS))
    for j in range(3):
        ref = winner_take_all([float(v[j]) for v in bhat], [float(v[j]) for v in b], SCALAR_OPS)
        np.testing.assert_array_equal(u[:, j], ref)


def test_eq3_update_by_hand():
    # f = (-2, -1), b = (0.5, 0.5), xdot = -1.6, eps = 4, dt = 0.1:
    # xdot_d = -1.5, e = -0.1, bhat = (0.8, 0.4), u = (0.2, -0.2), b = (0.52, 0.48).
    b, e = eq3_update([0.5, 0.5], [-2.0, -1.0], -1.6, 4.0, 0.1)
    assert e == pytest.approx(-0.1, abs=1e-14)
    assert b == pytest.approx([0.52, 0.48], abs=1e-14)
    # Saturation: clipped to [0, 1] then normalised.
    b, _ = eq3_update([0.472888, 0.527112], [-2.0, -1.0], -12.0, 4.0, 0.1)
    assert b == [1.0, 0.0]


def _bits(a: np.ndarray) -> np.ndarray:
    """The float64 bit patterns (so -0.0 != 0.0 and the comparison is exact)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


@st.composite
def rule_case(draw):
    n = draw(st.integers(2, 4))
    N = draw(st.integers(1, 4))
    T = draw(st.integers(1, 30))
    val = st.floats(-5.0, 5.0, allow_nan=False, allow_infinity=False, allow_subnormal=False)
    F = draw(hnp.arrays(np.float64, (T, n, N), elements=val))
    XD = draw(hnp.arrays(np.float64, (T, N), elements=val))
    w = draw(hnp.arrays(np.float64, n, elements=st.sampled_from([0.0, 0.25, 1.0, 3.0])).filter(lambda a: a.sum() > 0))
    b0 = w / w.sum()
    eps = draw(st.sampled_from([1e-3, 0.5, 4.0, 50.0, 1e4]))
    dt = draw(st.sampled_from([1.0 / 120.0, 0.1]))
    return F, XD, [float(v) for v in b0], eps, dt


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rule_case())
def test_beliefs_stay_a_distribution_and_streaming_equals_batch(case):
    """The one rule: beliefs in [0, 1] summing to 1; floats one trial at a time == arrays over trials, bitwise."""
    F, XD, b0, eps, dt = case
    T, n, N = F.shape
    P_stream = np.empty((T, n, N))
    E_stream = np.empty((T, N))
    for j in range(N):
        b = list(b0)
        for k in range(T):
            b, e = eq3_update(b, [float(v) for v in F[k, :, j]], float(XD[k, j]), eps, dt, SCALAR_OPS)
            assert all(type(v) is float for v in b)
            P_stream[k, :, j] = b
            E_stream[k, j] = e
    b = [np.full(N, v) for v in b0]
    P_batch = np.empty((T, n, N))
    E_batch = np.empty((T, N))
    for k in range(T):
        b, E_batch[k] = eq3_update(b, F[k], XD[k], eps, dt, ARRAY_OPS)
        P_batch[k] = b
    assert np.all((P_stream >= 0.0) & (P_stream <= 1.0))
    np.testing.assert_allclose(P_stream.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(_bits(P_batch), _bits(P_stream))
    np.testing.assert_array_equal(_bits(E_batch), _bits(E_stream))
