"""Tests of carefulness.features on generated minimum-jerk recordings with known figures."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _reaches import ONE, PARAMS, Reach, recording
from carefulness.features import (
    CUT_STATISTICS,
    PREFIX_FEATURES,
    TRIAL_FEATURES,
    PrefixAccumulator,
    cut_statistics,
    prefix_features,
    trial_features,
)
from carefulness.kinematics import process_trial


def test_whole_trial_features_of_a_minimum_jerk_reach() -> None:
    tr, _, _ = recording([ONE], 4.0, noise=1e-4)
    seg = process_trial(tr, **PARAMS.as_kwargs())
    f = trial_features(seg)
    assert tuple(f) == TRIAL_FEATURES
    d, T = float(np.linalg.norm(ONE.delta)), ONE.T
    assert f["peak_speed"] == pytest.approx(1.875 * d / T, rel=0.02)  # minimum jerk: 15/8 d/T
    # the deepest fall of a minimum-jerk speed profile: 10 / sqrt(3) d / T^2 (less a little smoothing)
    assert f["peak_deceleration"] == pytest.approx(10 / np.sqrt(3) * d / T**2, rel=0.06)
    assert f["straight_reach"] == pytest.approx(d, abs=0.005)
    assert f["z_excursion"] == pytest.approx(ONE.delta[2], abs=0.003)
    assert 1.0 <= f["path_chord"] < 1.01
    assert f["mean_speed"] == pytest.approx(f["straight_reach"] * f["path_chord"] / f["duration_s"], rel=1e-9)
    assert f["recording_length_s"] == pytest.approx(4.0, abs=0.01)
    assert f["first_speed"] < 0.03  # the hand rests before the reach (0.1 mm marker noise: about 1 cm/s)


def test_cut_statistics_of_a_recording_cut_like_a_real_one() -> None:
    """It starts late in the approach and runs on into a faster retraction that ends the recording."""
    approach = Reach(t0=-0.3, T=0.7, delta=(0.25, 0.0, 0.03))
    back = Reach(t0=0.75, T=0.4, delta=(-0.1, 0.25, -0.04))
    tr, _, _ = recording([approach, back], 1.0)
    seg = process_trial(tr, **PARAMS.as_kwargs())
    c = cut_statistics(seg)
    assert tuple(c) == CUT_STATISTICS
    assert c == {"started_moving": True, "peak_early": True, "still_moving": True, "moves_away": True,
                 "second_movement": True, "fastest_late": True}
    rest, _, _ = recording([ONE], 4.0)
    assert not any(cut_statistics(process_trial(rest, **PARAMS.as_kwargs())).values())
    assert replace(PARAMS).min_reach_m == 0.02


# --------------------------------------------------------------------------
# causal prefix features of a 3-D motion
# --------------------------------------------------------------------------


def test_prefix_features_by_hand() -> None:
    t = np.array([0.5, 0.6, 0.7, 0.8])
    pos = np.array([[0.0, 0.0, 1.0], [0.3, 0.0, 1.0], [0.3, 0.4, 1.2], [0.3, 0.4, 0.9]])
    speed = np.array([0.2, 2.0, 1.0, 0.5])
    rate = 10.0  # the deceleration lag: 0.05 s at 10 Hz is 1 step (at least one)
    F = prefix_features(t, pos, speed, rate)
    assert F.shape == (4, len(PREFIX_FEATURES))
    log = np.log
    np.testing.assert_allclose(F[:, 0], log(t))
    np.testing.assert_allclose(F[:, 1], log(0.2))
    np.testing.assert_allclose(F[:, 2], log([0.2, 2.0, 2.0, 2.0]))
    np.testing.assert_allclose(F[:, 3], log(np.cumsum(speed) / np.arange(1, 5)))
    # falls of the speed over one step (0.1 s): none, none, 10 m/s^2, 5 m/s^2 -> running max, floored at 0.01
    np.testing.assert_allclose(F[:, 4], log([0.01, 0.01, 10.0, 10.0]))
    np.testing.assert_allclose(F[:, 5], log([1e-3, 1e-3, 0.2, 0.3]))
    np.testing.assert_allclose(F[:, 6], log([1e-3, 0.3, 0.3 + np.sqrt(0.2), 0.6 + np.sqrt(0.2)]))
    np.testing.assert_allclose(F[:, 7], speed)
    # floors: a still start at t = 0
    G = prefix_features(np.zeros(2), np.zeros((2, 3)), np.zeros(2), 120.0)
    np.testing.assert_allclose(G[0, :7], log([1e-2, 1e-3, 1e-3, 1e-3, 1e-2, 1e-3, 1e-3]))
    assert prefix_features(np.zeros(0), np.zeros((0, 3)), np.zeros(0), 120.0).shape == (0, len(PREFIX_FEATURES))


def _motion(seed: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = 0.3 + np.arange(n) / 120.0
    pos = np.cumsum(rng.normal(0.0, 0.004, (n, 3)), axis=0) + [0.1, 0.2, 1.0]
    speed = np.abs(rng.normal(0.5, 0.3, n))
    return t, pos, speed


@pytest.mark.parametrize("rate", [120.0, 100.0, 10.0])
def test_prefix_accumulator_equals_batch_step_by_step(rate: float) -> None:
    t, pos, speed = _motion(3, 80)
    F = prefix_features(t, pos, speed, rate)
    acc = PrefixAccumulator(rate)
    rows = np.array([acc.step(float(a), p, float(s)) for a, p, s in zip(t, pos, speed)])
    np.testing.assert_allclose(rows, F, rtol=0, atol=1e-12)
    assert acc.n == t.size
    # reset: the same again
    acc.reset()
    np.testing.assert_allclose(acc.step(float(t[0]), pos[0], float(speed[0])), F[0], atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 90), k=st.integers(0, 89), scale=st.floats(0.1, 10.0))
def test_prefix_features_are_causal(seed: int, n: int, k: int, scale: float) -> None:
    """Row k uses steps 0..k only: changing every later sample (times, positions, speeds) changes no row up to k,
    and the motion cut at k gives the same rows."""
    k = min(k, n - 1)
    t, pos, speed = _motion(seed, n)
    F = prefix_features(t, pos, speed, 120.0)
    t2, pos2, speed2 = t.copy(), pos.copy(), speed.copy()
    rng = np.random.default_rng(seed + 1)
    t2[k + 1:] = t[k + 1:] + rng.uniform(0, 0.5, n - k - 1).cumsum()
    pos2[k + 1:] = pos[k + 1:] * scale + rng.normal(0, 0.3, (n - k - 1, 3))
    speed2[k + 1:] = speed[k + 1:] * scale
    G = prefix_features(t2, pos2, speed2, 120.0)
    np.testing.assert_array_equal(F[: k + 1], G[: k + 1])
    np.testing.assert_array_equal(prefix_features(t[: k + 1], pos[: k + 1], speed[: k + 1], 120.0), F[: k + 1])
    # the running figures never fall
    assert np.all(np.diff(F[:, 2]) >= 0) and np.all(np.diff(F[:, 4]) >= 0)
    assert np.all(np.diff(F[:, 5]) >= 0) and np.all(np.diff(F[:, 6]) >= 0)
