"""Tests of carefulness.features on generated minimum-jerk recordings with known figures."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from _reaches import ONE, PARAMS, Reach, recording
from carefulness.features import CUT_STATISTICS, TRIAL_FEATURES, cut_statistics, trial_features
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
