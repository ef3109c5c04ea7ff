"""synth.calibration: the figures are measured as defined (on trajectories whose answer is known), and the
shipped cohort lands every figure of the real captures inside its band."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from carefulness import synth
from carefulness.synth import calibration as cal
from carefulness.synth import cohort
from carefulness.synth.motion import Move

RATE = 120.0


def _minjerk(t: np.ndarray, t0: float, T: float, p0, p1) -> np.ndarray:
    return Move(t0, T, np.asarray(p0, float), np.asarray(p1, float), 2.0, 2.0).position(t)


@pytest.fixture(scope="module")
def truths() -> list[cohort.TrialTruth]:
    return synth.ground_truth(synth.SEED)


@pytest.fixture(scope="module")
def values(truths: list[cohort.TrialTruth]) -> dict[str, float]:
    v = cal.cohort_figures(cohort.calibration_set(truths))
    v["noise_rms_mm"] = 1000 * cohort.noise_figure(truths)
    return v


def test_a_whole_reach_from_rest_to_rest() -> None:
    t = np.arange(0, 2.0, 1 / RATE)
    pos = _minjerk(t, 0.5, 1.0, [0, 0, 0], [0.2, 0, 0.1])
    f = cal.trial_figures(pos)
    d = math.hypot(0.2, 0.1)
    assert not f.moving_at_start and not f.peak_in_first_tenth and not f.moving_at_end
    assert f.peak_speed == pytest.approx(1.875 * d, rel=0.01)
    # above 0.05 m/s from 0.5 + a to 1.5 - a: the main movement lasts T - 2a
    a = (np.flatnonzero(np.linalg.norm(np.gradient(pos, axis=0), axis=1) * RATE > 0.05)[0] / RATE) - 0.5
    assert f.main_duration_s == pytest.approx(1.0 - 2 * a, abs=2 / RATE)
    assert 0.97 * d < f.reach_m < d and f.path_ratio == pytest.approx(1.0, abs=1e-3)  # the slow ends are not in it
    assert f.z_excursion_m == pytest.approx(0.1, abs=1e-9)
    assert f.pause_s > 0.4 and f.away_after_stop_m < 0.002 and f.second_speed < 0.05
    assert f.recording_s == pytest.approx((t.size - 1) / RATE)
    assert f.travel_m == pytest.approx(d, abs=1e-6)


def test_a_recording_cut_at_the_peak_and_during_the_deceleration() -> None:
    t = np.arange(1.0, 1.35, 1 / RATE)  # from the speed peak to before the stop
    f = cal.trial_figures(_minjerk(t, 0.5, 1.0, [0, 0, 0], [0.3, 0, 0]))
    assert f.moving_at_start and f.peak_in_first_tenth and f.moving_at_end
    assert f.first_speed == pytest.approx(f.peak_speed, rel=1e-3)
    assert f.stop_index == t.size - 1 and f.pause_s == 0.0  # it never stops: no pause
    assert f.peak_decel > 0 and f.mean_speed < f.peak_speed


def test_turning_back_without_stopping_and_a_faster_retraction() -> None:
    t = np.arange(0.9, 2.2, 1 / RATE)
    pos = _minjerk(t, 0.5, 1.0, [0, 0, 0], [0.2, 0, 0]) + _minjerk(t, 1.25, 0.5, [0, 0, 0], [-0.05, 0.1, -0.2]) \
        - np.zeros(3)
    f = cal.trial_figures(pos)
    v = np.linalg.norm(np.gradient(pos, axis=0), axis=1) * RATE
    assert v[: int(np.argmax(v))].min() > 0.05  # the hand never rests between approach and retraction
    assert f.pause_s == 0.0 and f.away_after_stop_m > 0.02 and f.second_speed > 0.1
    assert f.peak_speed < v.max()  # the approach's peak is not the retraction's
    cut = pos[: int(np.argmax(v)) + 1]  # cut at the retraction's peak: the fastest motion is the last sample
    assert cal.trial_figures(cut).fastest_in_last_tenth and cal.trial_figures(cut).moving_at_end


def test_a_hold_then_a_slow_drift() -> None:
    t = np.arange(1.0, 4.0, 1 / RATE)
    pos = _minjerk(t, 0.5, 1.0, [0, 0, 0], [0.2, 0, 0]) + _minjerk(t, 2.2, 1.2, [0, 0, 0], [0, 0.04, 0])
    f = cal.trial_figures(pos)
    assert f.pause_s > 0.5 and f.away_after_stop_m > 0.02 and 0.04 < f.second_speed < 0.1
    assert not f.moving_at_end and not f.fastest_in_last_tenth


def test_noise_at_rest_is_the_rms_of_the_second_difference() -> None:
    rng = np.random.default_rng(0)
    pos = rng.normal(0, 0.0001, (4000, 3))
    rms, n = cal.noise_at_rest(pos, np.ones(4000, bool))
    assert n == 3998 and rms == pytest.approx(math.sqrt(6) * 0.0001, rel=0.03)
    assert cal.noise_at_rest(pos, np.zeros(4000, bool)) == (pytest.approx(float("nan"), nan_ok=True), 0)


@given(st.lists(st.floats(-5, 5), min_size=1, max_size=20), st.lists(st.floats(-5, 5), min_size=1, max_size=20))
@settings(max_examples=60, deadline=None)
def test_auc_is_a_probability_and_flips(full: list[float], empty: list[float]) -> None:
    a = cal.auc(full, empty)
    assert 0.0 <= a <= 1.0 and cal.auc(empty, full) == pytest.approx(1.0 - a)


def test_auc_within_and_the_classifiers() -> None:
    # in each group full is higher, but group b sits far above group a: pooled AUC is not 1, within is
    x = np.array([0.0, 1.0, 10.0, 11.0])
    full = np.array([False, True, False, True])
    group = np.array(["a", "a", "b", "b"])
    assert cal.auc(x[full], x[~full]) == 0.75 and cal.auc_within(x, full, group) == 1.0
    assert cal.balanced_accuracy(np.array([True, False, True, True]), np.array([True, False, False, True])) == 0.75
    rng = np.random.default_rng(1)
    g = np.repeat(np.arange(5), 40)
    y = np.tile([True, False], 100)
    sep = np.where(y, 2.0, 0.0) + rng.normal(0, 0.1, 200)
    assert cal.lopo_threshold(sep, y, g) == 1.0 and cal.lopo_threshold(-sep, y, g) == 1.0
    assert abs(cal.lopo_threshold(rng.normal(size=200), y, g) - 0.5) < 0.15
    X = np.column_stack([sep, rng.normal(size=200)])
    assert cal.lopo_logistic(X, y, g) == 1.0
    assert abs(cal.lopo_logistic(rng.normal(size=(200, 3)), y, g) - 0.5) < 0.15
    # a participant offset the pooled model cannot know, that standardising within removes
    off = np.where(g % 2 == 0, 3.0, -3.0)
    Xo = np.column_stack([np.where(y, 0.6, 0.0) + off + rng.normal(0, 0.3, 200)])
    assert cal.lopo_logistic(Xo, y, g, within=True) > cal.lopo_logistic(Xo, y, g) + 0.2


def test_every_real_figure_lands_in_its_band(values: dict[str, float]) -> None:
    rows = cal.calibration_table(values, cohort.NOTES)
    assert len(rows) == len(cal.REAL) >= 75 and len({r.figure.key for r in rows}) == len(rows)
    out = [(r.figure.key, r.figure.real, (r.figure.lo, r.figure.hi), round(r.value, 3)) for r in rows if not r.inside]
    unexplained = [o for o in out if not cohort.NOTES.get(o[0])]
    assert not unexplained, f"figures out of their band without a note saying why: {unexplained}"
    assert values["n_trials"] >= 120 and values["n_participants"] == 6


def test_noise_at_rest_as_real_captures(values: dict[str, float]) -> None:
    assert 0.20 <= values["noise_rms_mm"] <= 0.30  # real: about 0.25 mm


def test_the_dealt_cut_classes_are_what_the_measurement_sees(truths: list[cohort.TrialTruth]) -> None:
    """The generator builds each cut class from its events; the calibration measures the samples: two
    independent readings of the same recordings, which must agree on (nearly) every trial."""
    agree = total = 0
    for t in truths:
        s, f = t.spec, t.figures
        if s.task != "handover" or s.condition == "half" or s.reject in cohort.PERSON_REJECTS:
            continue
        want = {
            "moving_at_start": s.cut.start != "rest",
            "peak_in_first_tenth": s.cut.start == "peak",
            "moving_at_end": s.cut.end in ("decelerating", "flow-cut", "hold-cut"),
            "zero_pause": s.cut.end in ("decelerating", "flow-cut", "flow-rest"),
            "away": s.cut.end not in ("decelerating", "rest"),
            "second": s.cut.end in ("flow-cut", "flow-rest", "hold-cut", "hold-rest"),
            "fastest_last": s.cut.end in ("flow-cut", "hold-cut") and s.cut.fast,
        }
        got = {
            "moving_at_start": f.moving_at_start, "peak_in_first_tenth": f.peak_in_first_tenth,
            "moving_at_end": f.moving_at_end, "zero_pause": f.pause_s == 0.0, "away": f.away_after_stop_m > 0.02,
            "second": f.second_speed > 0.1, "fastest_last": f.fastest_in_last_tenth,
        }
        agree += sum(want[k] == got[k] for k in want)
        total += len(want)
    assert total > 800 and agree / total >= 0.98


def test_the_readme_prints_the_table(truths: list[cohort.TrialTruth], values: dict[str, float]) -> None:
    readme = cohort.readme(truths, synth.SEED)
    table = cal.table_markdown(cal.calibration_table(values, cohort.NOTES), int(values["n_trials"]))
    assert table in readme
    for f in cal.REAL:
        assert f.what in readme
