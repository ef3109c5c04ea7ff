"""Tests of carefulness.kinematics on generated minimum-jerk recordings."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from carefulness.errors import KinematicsError
from carefulness.kinematics import (
    causal_stream,
    KinematicsParams,
    distance_to_target,
    fill_gaps,
    process_trial,
    reject_frozen,
    reject_glitches,
    resample,
    savgol_window,
    smooth,
)

from _reaches import ONE, PARAMS, RATE, Reach, make_trial, min_jerk, recording  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "workflow" / "config.yaml"


def idx_of(t: float, t0: float = 0.0) -> float:
    return (t - t0) * RATE


# --------------------------------------------------------------------------
# step 1: glitches and frozen samples
# --------------------------------------------------------------------------


def test_reject_glitches_removes_exactly_the_single_frame_jumps():
    tr, p, _ = recording([ONE], 4.0)
    pos = tr.position.copy()
    bad = [0, 40, 200, 230, 300, pos.shape[0] - 1]  # idle, mid-reach, both ends
    for k, i in enumerate(bad):
        pos[i] += np.array([0.3, -0.2, 0.1]) * (1 + k % 2)
    pos[100:104] = np.nan
    pos[104] += 0.25  # a glitch right after a dropout: neighbours are 99 and 105
    out, n = reject_glitches(pos, 0.05)
    expected = sorted(bad + [104])
    assert n == len(expected)
    assert sorted(np.flatnonzero(np.isnan(out).any(axis=1) & ~np.isnan(pos).any(axis=1))) == expected
    keep = np.isfinite(out).all(axis=1)
    np.testing.assert_array_equal(out[keep], pos[keep])


def test_reject_glitches_keeps_a_real_step_and_fast_motion():
    # a step that stays (neighbours disagree) is not a glitch; nor is motion at 3 m/s
    pos = np.zeros((50, 3))
    pos[25:, 0] = 0.2
    out, n = reject_glitches(pos, 0.05)
    assert n == 0 and np.isfinite(out).all()
    fast = np.column_stack([np.arange(50) * 3.0 / RATE, np.zeros(50), np.zeros(50)])
    assert reject_glitches(fast, 0.05)[1] == 0


def test_reject_glitches_two_frame_excursions():
    tr, _, _ = recording([ONE], 4.0)
    pos = tr.position.copy()
    pos[50:52] += [0.2, 0.0, 0.0]  # idle
    pos[220:222] += [0.0, -0.3, 0.1]  # mid-reach
    pos[:2] += [0.0, 0.0, 0.2]  # at the start
    pos[300] += [0.2, 0.2, 0.0]  # and a single one
    out, n = reject_glitches(pos, 0.05, max_frames=2)
    nan_rows = np.flatnonzero(np.isnan(out).any(axis=1))
    np.testing.assert_array_equal(nan_rows, [0, 1, 50, 51, 220, 221, 300])
    assert n == 7
    assert reject_glitches(pos, 0.05, max_frames=1)[1] == 1  # single-frame rule only


def test_reject_glitches_at_a_dropout_during_fast_motion():
    # re-acquisition glitch: the sample after a 0.2 s dropout mid-reach (hand at ~0.8 m/s,
    # so the samples on either side of the dropout are 15 cm apart)
    tr, _, _ = recording([ONE], 4.0)
    pos = tr.position.copy()
    pos[220:244] = np.nan
    pos[244] += [0.15, 0.0, 0.0]
    pos[219] += [0.0, 0.0, -0.15]  # and the one before it
    out, n = reject_glitches(pos, 0.05)
    assert n == 2
    assert np.isnan(out[[219, 244]]).all()
    assert np.isfinite(out[[218, 245]]).all()
    seg = process_trial(tr.with_(position=pos), **PARAMS.as_kwargs())
    assert seg.n_glitches == 2 and seg.n_interpolated == 26


def test_reject_frozen_threshold_and_keeps_first():
    pos = np.cumsum(np.full((60, 3), 1e-3), axis=0)
    pos[11:16] = pos[10]  # 5 repeats: below frozen_frames = 6
    pos[31:37] = pos[30]  # 6 repeats: frozen
    out, n = reject_frozen(pos, 6)
    assert n == 6
    nan_rows = np.flatnonzero(np.isnan(out).any(axis=1))
    np.testing.assert_array_equal(nan_rows, np.arange(31, 37))
    np.testing.assert_array_equal(out[30], pos[30])  # the first of the run is kept
    np.testing.assert_array_equal(out[11:16], pos[11:16])


def test_glitches_and_frozen_do_not_change_the_segment():
    tr, _, _ = recording([ONE], 4.0)
    clean = process_trial(tr, **PARAMS.as_kwargs())
    pos = tr.position.copy()
    for i in (60, 210, 250, 400):
        pos[i, 2] += 0.4
    pos[231:239] = pos[230]  # 8 frozen repeats mid-reach
    seg = process_trial(tr.with_(position=pos), **PARAMS.as_kwargs())
    assert seg.n_glitches == 4
    assert seg.n_frozen == 8
    assert seg.n_interpolated == 12
    assert seg.onset_index == clean.onset_index
    assert abs(seg.offset_index - clean.offset_index) <= 1
    m = min(seg.n_steps, clean.n_steps)
    assert np.max(np.abs(seg.position[:m] - clean.position[:m])) < 2e-3
    assert abs(seg.peak_speed - clean.peak_speed) < 0.03


# --------------------------------------------------------------------------
# step 2: gaps
# --------------------------------------------------------------------------


def test_fill_gaps_interpolates_and_trims():
    tr, p, _ = recording([ONE], 4.0, noise=0.0)
    pos = tr.position.copy()
    pos[:7] = np.nan  # leading
    pos[-5:] = np.nan  # trailing
    pos[220:244] = np.nan  # 0.2 s mid-reach
    t, out, n = fill_gaps(tr.t, pos, 0.25, 1 / RATE, key="k")
    assert n == 24
    assert t[0] == tr.t[7] and t[-1] == tr.t[-6]
    assert np.isfinite(out).all()
    assert np.max(np.abs(out - p[7:-5])) < 1e-3


def test_long_gap_raises_naming_trial_and_time():
    tr, _, _ = recording([ONE], 4.0)
    pos = tr.position.copy()
    pos[240:280] = np.nan  # 40 frames = 0.333 s
    with pytest.raises(KinematicsError, match=r"p01/red-cup/full/1: gap of 0\.333 s .* t = 1\.992 s") as err:
        process_trial(tr.with_(position=pos), **PARAMS.as_kwargs())
    assert err.value.time_s == pytest.approx(239 / RATE)
    # 30 frames = 0.25 s is allowed
    pos = tr.position.copy()
    pos[240:270] = np.nan
    assert process_trial(tr.with_(position=pos), **PARAMS.as_kwargs()).n_interpolated == 30


def test_missing_rows_count_as_a_gap():
    tr, _, _ = recording([ONE], 4.0)
    keep = np.ones(tr.n_samples, bool)
    keep[240:280] = False  # rows absent from the file, not NaN
    short = make_trial(tr.t[keep], tr.position[keep])
    with pytest.raises(KinematicsError, match="gap of 0.333 s"):
        process_trial(short, **PARAMS.as_kwargs())
    keep[:] = True
    keep[240:260] = False  # 0.167 s: resampling bridges it
    seg = process_trial(make_trial(tr.t[keep], tr.position[keep]), **PARAMS.as_kwargs())
    np.testing.assert_allclose(np.diff(seg.t), 1 / RATE, rtol=0, atol=1e-12)


def test_end_fragments_are_trimmed():
    tr, _, _ = recording([ONE], 4.0)
    pos = tr.position.copy()
    pos[0] += [0.3, 0.0, 0.0]  # an isolated (glitched) sample, then a 0.15 s dropout
    pos[1:19] = np.nan
    pos[-20:-2] = np.nan  # and two samples alone at the end
    t, out, n = fill_gaps(tr.t, pos, 0.25, 1 / RATE)
    assert t[0] == tr.t[19] and t[-1] == tr.t[-21] and n == 0
    seg = process_trial(tr.with_(position=pos), **PARAMS.as_kwargs())
    assert abs(seg.onset_time_s - ONE.onset_offset(0.05, 0.03)[0]) <= 2 / RATE


def test_leading_nan_trimmed_keeps_the_clock():
    tr, _, _ = recording([ONE], 4.0)
    base = process_trial(tr, **PARAMS.as_kwargs())
    pos = tr.position.copy()
    pos[:30] = np.nan
    seg = process_trial(tr.with_(position=pos), **PARAMS.as_kwargs())
    assert seg.onset_time_s == pytest.approx(base.onset_time_s, abs=1e-9)
    assert seg.onset_index == base.onset_index - 30


# --------------------------------------------------------------------------
# steps 3 and 4: resampling and smoothing
# --------------------------------------------------------------------------


def test_resample_rate_is_exact_from_jittered_100hz():
    rng = np.random.default_rng(3)
    t = 0.37 + np.arange(400) / 100.0 + rng.uniform(-1e-3, 1e-3, 400)
    p, v = min_jerk(t, [ONE])
    grid, out = resample(t, p, 120.0)
    assert grid[0] == t[0] and grid[-1] <= t[-1]
    assert grid.size == int(np.floor((t[-1] - t[0]) * 120)) + 1
    np.testing.assert_allclose(np.diff(grid), 1 / 120, rtol=0, atol=1e-12)
    truth, _ = min_jerk(grid, [ONE])
    assert np.max(np.abs(out - truth)) < 1e-4
    noisy = p + rng.normal(0.0, 2e-4, p.shape)  # noiseless idle would be frozen output
    seg = process_trial(make_trial(t, noisy, rate_hz=100.0), **PARAMS.as_kwargs())
    np.testing.assert_array_equal(seg.t, np.arange(seg.n_steps) / 120.0)
    assert seg.rate_hz == 120.0


def test_resample_on_grid_is_identity():
    t = 2.0 + np.arange(100) / RATE
    p = np.random.default_rng(0).normal(size=(100, 3))
    grid, out = resample(t, p, RATE)
    np.testing.assert_array_equal(out, p)
    np.testing.assert_allclose(grid, t, atol=1e-12)


def test_savgol_window_is_odd_and_long_enough():
    assert savgol_window(0.1, 120.0, 3) == 13
    assert savgol_window(0.1, 50.0, 3) == 5
    assert savgol_window(0.01, 120.0, 3) == 5
    assert savgol_window(0.1, 120.0, 4) == 13


def test_smooth_derivative_of_a_polynomial_is_exact():
    t = np.arange(200) / RATE
    p = np.column_stack([t**3, 2 * t**2 - t, np.full_like(t, 0.5)])
    ps, v, speed = smooth(p, RATE, 0.1, 3)
    np.testing.assert_allclose(ps, p, atol=1e-9)
    np.testing.assert_allclose(v, np.column_stack([3 * t**2, 4 * t - 1, 0 * t]), atol=1e-8)
    np.testing.assert_allclose(speed, np.linalg.norm(v, axis=1))


# --------------------------------------------------------------------------
# steps 5 and 6: segmentation, x, xdot
# --------------------------------------------------------------------------


def test_single_reach_with_idle_periods():
    tr, p, v = recording([ONE], 4.0)
    seg = process_trial(tr, **PARAMS.as_kwargs())
    on, off = ONE.onset_offset(0.05, 0.03)
    assert abs(seg.onset_index - idx_of(on)) <= 2
    assert abs(seg.offset_index - idx_of(off)) <= 2
    assert seg.onset_time_s == pytest.approx(seg.onset_index / RATE)
    assert not (seg.started_mid_reach or seg.ended_mid_reach or seg.ran_on)
    assert seg.n_episodes == 1 and seg.n_glitches == seg.n_frozen == seg.n_interpolated == 0
    # x ends at 0 (target = the offset position), starts near the reach distance
    assert seg.x[-1] == 0.0
    np.testing.assert_array_equal(seg.target, seg.position[-1])
    assert seg.reach_distance == pytest.approx(np.linalg.norm(ONE.delta), abs=0.01)
    # xdot against the analytic derivative: x = |p - target|, xdot = -|v| on a straight approach
    i = np.arange(seg.onset_index, seg.offset_index + 1)
    dist = np.linalg.norm(p[i] - p[seg.offset_index], axis=1)
    np.testing.assert_allclose(seg.x, dist, atol=1.5e-3)
    np.testing.assert_allclose(seg.xdot, -np.linalg.norm(v[i], axis=1), atol=0.02)
    assert np.all(seg.xdot[:-1] < 0)
    assert seg.peak_speed == pytest.approx(1.875 * np.linalg.norm(ONE.delta), rel=0.02)
    assert seg.duration_s == pytest.approx(off - on, abs=3 / RATE)


def test_fixed_target():
    tr, p, v = recording([ONE], 4.0)
    target = np.array([0.45, 0.0, 0.78])
    seg = process_trial(tr, **replace(PARAMS, target=(0.45, 0.0, 0.78)).as_kwargs())
    np.testing.assert_allclose(seg.x, np.linalg.norm(seg.position - target, axis=1))
    i = np.arange(seg.onset_index, seg.offset_index + 1)
    d = p[i] - target
    xdot_true = np.einsum("ij,ij->i", d, v[i]) / np.linalg.norm(d, axis=1)
    np.testing.assert_allclose(seg.xdot, xdot_true, atol=0.02)
    assert seg.x[-1] == pytest.approx(np.linalg.norm(p[-1] - target), abs=2e-3)


def test_distance_to_target_at_the_target_takes_the_approach_limit():
    p = np.array([[1.0, 0, 0], [0.0, 0, 0]])
    v = np.array([[-2.0, 0, 0], [-0.5, 0, 0]])
    x, xdot = distance_to_target(p, v, np.zeros(3))
    np.testing.assert_array_equal(x, [1.0, 0.0])
    np.testing.assert_array_equal(xdot, [-2.0, -0.5])


def test_started_mid_reach():
    tr, _, _ = recording([Reach(t0=-0.3, T=1.0, delta=(0.4, 0.1, 0.05))], 3.0)
    seg = process_trial(tr, **PARAMS.as_kwargs())
    assert seg.started_mid_reach and not seg.ended_mid_reach
    assert seg.onset_index == 0 and seg.onset_time_s == tr.t[0]
    _, off = Reach(t0=-0.3, T=1.0, delta=(0.4, 0.1, 0.05)).onset_offset(0.05, 0.03)
    assert abs(seg.offset_index - idx_of(off)) <= 2


def test_ended_mid_reach():
    tr, _, _ = recording([Reach(t0=1.0, T=1.0, delta=(0.4, 0.1, 0.05))], 1.7)
    seg = process_trial(tr, **PARAMS.as_kwargs())
    assert seg.ended_mid_reach and not seg.started_mid_reach
    assert seg.offset_index == tr.n_samples - 1
    assert seg.speed[-1] > 0.3


def test_run_on_past_the_handover_stops_at_the_offset():
    reach = Reach(t0=1.0, T=1.0, delta=(0.4, 0.1, 0.05))
    back = Reach(t0=2.3, T=0.8, delta=(-0.4, -0.1, -0.05))  # 0.3 s pause, then retract, recording ends moving
    tr, _, _ = recording([reach, back], 2.8)
    seg = process_trial(tr, **PARAMS.as_kwargs())
    on, off = reach.onset_offset(0.05, 0.03)
    assert abs(seg.onset_index - idx_of(on)) <= 2
    assert abs(seg.offset_index - idx_of(off)) <= 2
    assert seg.ran_on and not seg.ended_mid_reach and seg.n_episodes == 2


def test_short_dip_merges_only_when_the_motion_goes_on():
    # same direction after a 0.05 s pause: one reach
    a = Reach(t0=1.0, T=0.7, delta=(0.2, 0.0, 0.0))
    b = Reach(t0=1.75, T=0.7, delta=(0.2, 0.0, 0.0))
    tr, _, _ = recording([a, b], 3.5)
    seg = process_trial(tr, **PARAMS.as_kwargs())
    assert seg.n_episodes == 1
    assert abs(seg.onset_index - idx_of(a.onset_offset(0.05, 0.03)[0])) <= 2
    assert abs(seg.offset_index - idx_of(b.onset_offset(0.05, 0.03)[1])) <= 2
    assert seg.reach_distance == pytest.approx(0.4, abs=0.01)
    # reversal after the same pause: not merged, the reach ends at the reversal
    c = Reach(t0=1.75, T=0.7, delta=(-0.2, 0.0, 0.0))
    seg = process_trial(recording([a, c], 3.5)[0], **PARAMS.as_kwargs())
    assert seg.n_episodes == 2 and seg.ran_on
    assert abs(seg.offset_index - idx_of(a.onset_offset(0.05, 0.03)[1])) <= 2


@pytest.mark.parametrize(
    ("first", "fraction", "chosen"),
    [(0.3, 0.5, 0), (0.15, 0.5, 1), (0.3, 1.0, 1)],
)
def test_two_reaches_in_one_recording(first, fraction, chosen):
    r1 = Reach(t0=1.0, T=0.9, delta=(first, 0.0, 0.0))
    r2 = Reach(t0=3.0, T=1.1, delta=(0.0, 0.5, 0.0))
    tr, _, _ = recording([r1, r2], 5.5)
    seg = process_trial(tr, **replace(PARAMS, main_fraction=fraction).as_kwargs())
    truth = (r1, r2)[chosen]
    on, off = truth.onset_offset(0.05, 0.03)
    assert seg.n_episodes == 2
    assert abs(seg.onset_index - idx_of(on)) <= 2 and abs(seg.offset_index - idx_of(off)) <= 2
    assert seg.ran_on == (chosen == 0)


def test_no_movement_and_too_short_raise():
    tr, _, _ = recording([], 3.0, noise=5e-5)
    with pytest.raises(KinematicsError, match=r"near-static: .* less than min_reach_m = 2 cm") as info:
        process_trial(tr, **PARAMS.as_kwargs())
    assert info.value.time_s == 0.0
    with pytest.raises(KinematicsError, match="no movement"):
        process_trial(tr, **replace(PARAMS, min_reach_m=0.0).as_kwargs())
    tr, _, _ = recording([], 3.0, noise=5e-4)  # noise may poke above onset_speed, never for 0.2 s
    with pytest.raises(KinematicsError, match="near-static|no movement|no reach"):
        process_trial(tr, **PARAMS.as_kwargs())
    # a wrist that moves 8 mm in all: near-static, whatever its speed
    tr, _, _ = recording([Reach(t0=1.0, T=0.3, delta=(0.008, 0.0, 0.0))], 3.0)
    with pytest.raises(KinematicsError, match=r"stays within 0\.[89] cm"):
        process_trial(tr, **PARAMS.as_kwargs())
    tr, _, _ = recording([Reach(t0=1.0, T=0.2, delta=(0.05, 0.0, 0.0))], 3.0)  # ~0.16 s above threshold
    with pytest.raises(KinematicsError, match="min_duration_s"):
        process_trial(tr, **PARAMS.as_kwargs())
    with pytest.raises(KinematicsError, match="fewer than the 13-sample smoothing window"):
        process_trial(make_trial(np.arange(8) / RATE, np.random.default_rng(0).normal(0, 1e-4, (8, 3))), **PARAMS.as_kwargs())
    with pytest.raises(KinematicsError, match="target"):
        process_trial(tr, **replace(PARAMS, target="start").as_kwargs())


@pytest.mark.parametrize(("n_frozen", "repaired"), [(12, True), (25, True), (70, False)])
def test_frozen_marker_then_a_jump_back(n_frozen: int, repaired: bool):
    """The marker freezes during the reach, then jumps back to the hand: bridged when short, else rejected."""
    tr, p, v = recording([ONE], 4.0)
    pos = tr.position.copy()
    a = int(1.9 * RATE)
    pos[a : a + n_frozen] = pos[a - 1]  # frozen output: the last good sample, repeated
    jump = pos[a + n_frozen].copy()
    pos[a + n_frozen] = jump + np.array([0.15, 0.0, 0.0])  # a 15 cm single-frame glitch on the way back
    damaged = make_trial(tr.t, pos)
    if repaired:
        seg = process_trial(damaged, **PARAMS.as_kwargs())
        assert seg.n_frozen == n_frozen and seg.n_glitches == 1
        on, off = ONE.onset_offset(0.05, 0.03)
        assert abs(seg.onset_index - idx_of(on)) <= 2 and abs(seg.offset_index - idx_of(off)) <= 2
        truth = p[seg.onset_index : seg.offset_index + 1]
        assert float(np.max(np.abs(seg.position - truth))) < 0.01  # the bridge follows the reach within 1 cm
    else:
        with pytest.raises(KinematicsError, match=rf"the marker froze for {n_frozen} samples \(longest interpolated: "
                                                  r"max_gap_s = 0\.250 s\)") as info:
            process_trial(damaged, **PARAMS.as_kwargs())
        assert info.value.time_s == pytest.approx(tr.t[a - 1])


def test_retraction_straight_after_the_handover_is_cut_at_the_turn():
    """Approach, then at once (no pause, the speed never under offset_speed) a retraction back."""
    approach = Reach(t0=0.5, T=0.8, delta=(0.25, 0.05, 0.04))
    back = Reach(t0=1.2, T=0.6, delta=(-0.1, 0.2, -0.03))  # away and aside, before the approach has stopped
    tr, p, v = recording([approach, back], 2.5)
    speed = np.linalg.norm(v, axis=1)
    i_min = int(np.argmin(speed[int(1.1 * RATE):int(1.4 * RATE)])) + int(1.1 * RATE)
    assert speed[i_min] > 0.03  # hysteresis alone sees one movement
    seg = process_trial(tr, **PARAMS.as_kwargs())
    assert seg.ran_on and seg.n_episodes == 2
    assert abs(seg.offset_index - i_min) <= 3  # the main stop is the turn
    assert np.dot(seg.position[-1] - seg.position[0], approach.delta) > 0  # the approach, not the way back


def test_a_faster_retraction_is_not_taken_for_the_reach():
    """A recording that starts late in the approach (only its deceleration) and holds a faster, longer retraction."""
    approach = Reach(t0=-0.45, T=0.6, delta=(0.25, 0.0, 0.02))  # the recording starts at 75 % of it: 2.6 cm left
    back = Reach(t0=0.6, T=0.5, delta=(-0.3, 0.0, -0.05))
    tr, p, v = recording([approach, back], 1.6)
    seg = process_trial(tr, **PARAMS.as_kwargs())
    assert seg.started_mid_reach and seg.onset_index == 0 and seg.ran_on
    assert seg.offset_time_s < 0.6 and np.dot(seg.position[-1] - seg.position[0], approach.delta) > 0
    # the rule: the movement the recording starts in is the approach, even shorter than min_duration_s
    short = Reach(t0=-0.5, T=0.6, delta=(0.12, 0.0, 0.0))  # 0.1 s of it left, about 0.6 cm
    tr, _, _ = recording([short, replace(back, t0=0.4)], 1.4)
    seg = process_trial(tr, **replace(PARAMS, min_reach_m=0.003).as_kwargs())
    assert seg.started_mid_reach and seg.duration_s < 0.2


def test_a_twitch_does_not_win_over_the_reach():
    twitch = Reach(t0=0.5, T=0.15, delta=(0.0, 0.0, 0.06))  # short, but fast
    tr, _, _ = recording([twitch, ONE], 4.0)
    seg = process_trial(tr, **replace(PARAMS, main_fraction=0.1).as_kwargs())
    assert abs(seg.onset_index - idx_of(ONE.onset_offset(0.05, 0.03)[0])) <= 2


# --------------------------------------------------------------------------
# config and tables
# --------------------------------------------------------------------------


def test_from_config():
    yaml = pytest.importorskip("yaml")
    cfg = yaml.safe_load(CONFIG.read_text())
    assert KinematicsParams.from_config(cfg, "handover") == PARAMS
    pp = KinematicsParams.from_config(cfg, "pick-place")
    assert pp.target == (0.45, 0.0, 0.78)
    assert pp.online_target == (0.45, 0.0, 0.78)
    assert replace(pp, target="final", online_target="participant") == PARAMS
    with pytest.raises(ValueError, match="unknown task"):
        KinematicsParams.from_config(cfg, "juggling")
    assert (PARAMS.min_reach_m, PARAMS.reversal_window_s) == (0.02, 0.1)
    bad = {**cfg, "kinematics": {k: v for k, v in cfg["kinematics"].items() if k != "onset_speed"}}
    with pytest.raises(ValueError, match="onset_speed"):
        KinematicsParams.from_config(bad, "handover")


# --------------------------------------------------------------------------
# properties
# --------------------------------------------------------------------------


@st.composite
def recordings(draw):
    dist = draw(st.floats(0.2, 0.6))  # peak speed 0.31 to 2.25 m/s
    T = draw(st.floats(0.5, 1.2))
    theta = draw(st.floats(0, 2 * np.pi))
    idle_before = draw(st.floats(-0.4 * T, 1.5))  # negative: starts mid-reach
    idle_after = draw(st.floats(-0.2 * T, 1.5))  # negative: ends mid-reach
    t_start = draw(st.floats(-5.0, 100.0))
    seed = draw(st.integers(0, 2**16))
    n_drop = draw(st.integers(0, 3))
    n_glitch = draw(st.integers(0, 4))
    delta = (dist * np.cos(theta), dist * np.sin(theta), 0.05)
    reach = Reach(t0=t_start + idle_before, T=T, delta=delta)
    duration = idle_before + T + idle_after
    tr, _, _ = recording([reach], max(duration, 0.6), seed=seed, t_start=t_start)
    rng = np.random.default_rng(seed)
    pos = tr.position.copy()
    n = pos.shape[0]
    for _ in range(n_drop):
        i = int(rng.integers(1, n - 25))
        pos[i : i + int(rng.integers(1, 25))] = np.nan
    # glitches of 0.1 to 0.5 m, one or two frames long, never touching each other,
    # and not on a fragment of < 4 tracked samples between dropouts (undetectable there)
    tracked = np.isfinite(pos).all(axis=1)
    run_len = np.zeros(n, int)
    d = np.diff(np.r_[0, tracked.astype(int), 0])
    for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)):
        run_len[a:b] = b - a
    for c in rng.choice(n // 4, size=min(n_glitch, n // 4), replace=False):
        u = rng.normal(size=3)
        jump = u / np.linalg.norm(u) * rng.uniform(0.1, 0.5)
        i = 4 * int(c)
        length = int(rng.integers(1, 3))
        if run_len[i : i + length].min() >= 4 + length:
            pos[i : i + length] += jump
    return tr.with_(position=pos), reach


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(recordings(), st.sampled_from(["final", (0.45, 0.0, 0.78)]))
def test_properties(case, target):
    tr, reach = case
    kw = replace(PARAMS, target=target).as_kwargs()
    try:
        seg = process_trial(tr, **kw)
    except KinematicsError as err:
        # only the domain error, for a reason that the drawn recording can have:
        # overlapping dropouts, or a mid-reach start / early end leaving too little
        assert re.search(r"gap of|no reach|no movement", str(err))
        return
    again = process_trial(tr, **kw)
    # onset / offset near the analytic crossing when it is in the recording:
    # within 4 samples (noise on a shallow speed slope), plus half the number of
    # untracked samples within 0.25 s (a crossing inside a dropout is a guess)
    on, off = reach.onset_offset(PARAMS.onset_speed, PARAMS.offset_speed)
    untracked = tr.t[~tr.valid]

    def tol(t_true: float) -> float:
        return (4 + 0.5 * np.count_nonzero(np.abs(untracked - t_true) < 0.25)) / RATE

    t_first = seg.onset_time_s - seg.onset_index / RATE  # the cleaned, trimmed recording
    t_last = t_first + seg.recording_duration_s
    if on > t_first + 0.1:
        assert abs(seg.onset_time_s - on) <= tol(on)
    if off < t_last - 0.1:
        assert abs(seg.offset_time_s - off) <= tol(off)
    assert np.all(seg.x >= 0)
    assert np.all(np.diff(seg.t) > 0) and seg.t[0] == 0.0
    # a reach is at least min_duration_s long, except the movement the recording starts in (drop_twitches keeps
    # what is left of an approach the recording began late in, when it covers min_reach_m)
    assert seg.duration_s >= PARAMS.min_duration_s - 1e-9 or (seg.started_mid_reach and seg.onset_index == 0)
    assert tr.t[0] - 1e-9 <= seg.onset_time_s < seg.offset_time_s <= tr.t[-1] + 1e-9
    assert 0 <= seg.onset_index < seg.offset_index
    assert seg.n_steps == seg.offset_index - seg.onset_index + 1
    assert np.isfinite(seg.position).all() and np.isfinite(seg.xdot).all()
    assert seg.started_mid_reach == (seg.onset_index == 0 and seg.speed[0] >= PARAMS.onset_speed)
    if not seg.ended_mid_reach:
        assert seg.speed[-1] < PARAMS.offset_speed
    if target == "final":
        assert seg.x[-1] == 0.0
    for name in ("t", "position", "velocity", "speed", "x", "xdot"):
        assert getattr(seg, name).tobytes() == getattr(again, name).tobytes()
    assert seg.onset_index == again.onset_index and seg.offset_index == again.offset_index


# --------------------------------------------------------------------------
# the causal stream
# --------------------------------------------------------------------------

STREAM = dict(window_s=0.1, order=2, onset_speed=0.05, offset_speed=0.03, min_duration_s=0.2, min_reach_m=0.02,
              glitch_jump_m=0.05, glitch_frames=2, max_gap_s=0.25, reversal_window_s=0.1)


def test_stream_of_a_clean_reach_tracks_it_and_stops_where_it_stops():
    tr, p, v = recording([ONE], 4.0, noise=1e-4)
    st_ = causal_stream(tr, p[-1], **STREAM)
    on, off = ONE.onset_offset(0.05, 0.03)
    assert st_.stop_reason == "stop" and abs(st_.onset_index - idx_of(on)) <= 3
    assert -1 <= st_.stop_index - idx_of(off) <= 4  # causal: announced at the offset, or just after
    k = slice(st_.onset_index, st_.stop_index + 1)
    assert float(np.max(np.abs(st_.position[k] - p[k]))) < 1e-3
    assert float(np.sqrt(np.mean((st_.velocity[k] - v[k]) ** 2))) < 0.02  # m/s, RMS
    assert st_.active[k].all() and not st_.active[: st_.onset_index].any() and st_.lag_s == 0.0
    assert st_.x[-1] < 0.005 and (st_.xdot[k][5:-5] < 0).all()


def test_stream_stops_at_a_turn_without_a_stop():
    approach = Reach(t0=0.5, T=0.8, delta=(0.25, 0.05, 0.04))
    back = Reach(t0=1.2, T=0.6, delta=(-0.1, 0.2, -0.03))
    tr, p, v = recording([approach, back], 2.5)
    st_ = causal_stream(tr, p[-1], **STREAM)
    speed = np.linalg.norm(v, axis=1)
    turn = int(np.argmin(speed[int(1.1 * RATE):int(1.4 * RATE)])) + int(1.1 * RATE)
    assert st_.stop_reason == "turn" and turn <= st_.stop_index <= turn + 12 + 3


def test_stream_gates_glitches_and_frozen_samples():
    tr, p, v = recording([ONE], 4.0, noise=1e-4)
    pos = tr.position.copy()
    g = int(1.8 * RATE)
    pos[g] += np.array([0.15, 0.0, 0.0])  # a single-frame 15 cm glitch
    pos[g + 20 : g + 30] = pos[g + 19]  # ten frozen samples
    st_ = causal_stream(make_trial(tr.t, pos), p[-1], **STREAM)
    assert not st_.measured[g] and not st_.measured[g + 20 : g + 30].any()
    k = slice(st_.onset_index, st_.stop_index + 1)
    assert float(np.max(np.abs(st_.position[k] - p[k]))) < 0.01  # extrapolated through, within 1 cm


def test_stream_of_a_recording_that_starts_mid_reach():
    approach = Reach(t0=-0.3, T=0.7, delta=(0.25, 0.0, 0.03))
    tr, p, v = recording([approach], 1.2)
    st_ = causal_stream(tr, p[-1], **STREAM)
    assert st_.onset_index == 1 and st_.stop_reason == "stop" and st_.t[0] == 0.0


@given(seed=st.integers(0, 2**16), cut=st.floats(0.05, 0.95), n_glitch=st.integers(0, 3))
@settings(max_examples=40, deadline=None)
def test_stream_is_causal(seed: int, cut: float, n_glitch: int):
    """Changing every sample after step m changes no output at or before m."""
    rng = np.random.default_rng(seed)
    approach = Reach(t0=float(rng.uniform(-0.3, 0.5)), T=float(rng.uniform(0.5, 1.0)),
                     delta=tuple(rng.uniform(-0.3, 0.3, 3)))
    tr, p, _ = recording([approach], 2.0, seed=seed)
    pos = tr.position.copy()
    for _ in range(n_glitch):
        pos[int(rng.integers(5, pos.shape[0] - 5))] += rng.normal(0, 0.1, 3)
    a = causal_stream(make_trial(tr.t, pos), p[-1], **STREAM)
    m = int(cut * (pos.shape[0] - 1))
    other = pos.copy()
    other[m + 1 :] = rng.normal(0.0, 0.5, other[m + 1 :].shape)  # anything at all after m
    b = causal_stream(make_trial(tr.t, other), p[-1], **STREAM)
    upto = min(m, a.stop_index, b.stop_index) + 1
    for field in ("t", "position", "velocity", "speed", "x", "xdot", "measured", "active"):
        np.testing.assert_array_equal(getattr(a, field)[:upto], getattr(b, field)[:upto], err_msg=field)
    if a.stop_index <= m:  # announced before the change: the same stop
        assert (b.stop_index, b.stop_reason) == (a.stop_index, a.stop_reason)
    if a.onset_index <= m:
        assert b.onset_index == a.onset_index
