"""synth.recording: a recording is cut as its class says (measured independently on its samples), its
motion is what the spec draws, and it is the same for the same seed."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from carefulness.synth import calibration, recording
from carefulness.synth.recording import Cut, RecordingSpec

BASE = RecordingSpec(
    key="x/red-cup/empty/1", task="handover", log_speed=math.log(0.45), speed_sd=0.2, log_duration=math.log(0.9),
    duration_sd=0.15, elevation_deg=25.0, log_post=math.log(0.5), post_sd=0.5, beta=2.1, tail=0.15,
    tail_ratio=1.0, tilt_deg=15.0, yaw_deg=0.0,
)


def _figures(rec: recording.Recording) -> calibration.TrialFigures:
    return calibration.trial_figures(rec.clean)


@pytest.mark.parametrize("start", ["rest", "early", "peak"])
def test_the_start_class(start: str) -> None:
    for i in range(6):
        f = _figures(recording.simulate(replace(BASE, key=f"x/{start}/{i}", cut=Cut(start, "rest")), 1))
        assert f.moving_at_start == (start != "rest")
        assert f.peak_in_first_tenth == (start == "peak")


@pytest.mark.parametrize("end", list(recording.END_TEXT))
def test_the_end_class(end: str) -> None:
    for i in range(6):
        rec = recording.simulate(replace(BASE, key=f"x/{end}/{i}", cut=Cut("peak", end)), 2)
        f = _figures(rec)
        assert f.moving_at_end == (end in ("decelerating", "flow-cut", "hold-cut")), (end, i)
        assert (f.pause_s == 0.0) == (end in ("decelerating", "flow-cut", "flow-rest")), (end, i)
        assert (f.second_speed > 0.1) == (end in ("flow-cut", "flow-rest", "hold-cut", "hold-rest")), (end, i)
        assert (f.away_after_stop_m > 0.02) == (end not in ("decelerating", "rest")), (end, i)
        if end in ("flow-cut", "hold-cut"):
            assert f.fastest_in_last_tenth  # the retraction outran the approach before the cut
        assert rec.truth.cut.end == end and rec.truth.n == rec.t.size


def test_a_slow_retraction_is_slower_than_the_approach() -> None:
    for i in range(4):
        rec = recording.simulate(replace(BASE, key=f"x/slow/{i}", cut=Cut("peak", "hold-cut", fast=False)), 3)
        f = _figures(rec)
        assert not f.fastest_in_last_tenth and f.second_speed < f.peak_speed and f.moving_at_end


def test_the_dealt_z_scores_set_the_speed_and_the_run_on() -> None:
    for z in (-1.0, 0.0, 1.2):
        rec = recording.simulate(replace(BASE, strata=(z, 0.0, z)), 4)
        assert rec.truth.peak_speed == pytest.approx(math.exp(BASE.log_speed + BASE.speed_sd * z), rel=0.01)
        assert rec.truth.run_on_s == pytest.approx(math.exp(BASE.log_post + BASE.post_sd * z), rel=1e-9)


def test_same_seed_same_motion_other_seed_other_motion() -> None:
    a, b, c = recording.simulate(BASE, 5), recording.simulate(BASE, 5), recording.simulate(BASE, 6)
    assert np.array_equal(a.bodies["wrist"][0], b.bodies["wrist"][0]) and np.array_equal(a.frame, b.frame)
    assert a.t.size != c.t.size or not np.array_equal(a.bodies["wrist"][0], c.bodies["wrist"][0])


def test_bodies_and_the_cup_leaves_with_the_receiver() -> None:
    rec = recording.simulate(replace(BASE, cut=Cut("peak", "rest"), strata=(0.0, 0.0, 1.5)), 7)
    assert set(rec.bodies) == {"wrist", "cup", "table"}
    for pos, q in rec.bodies.values():
        assert pos.shape == (rec.t.size, 3) and np.allclose(np.linalg.norm(q, axis=1), 1.0)
    assert np.array_equal(rec.t, rec.frame / recording.RATE_HZ) and np.all(np.diff(rec.frame) == 1)
    gap = np.linalg.norm(rec.bodies["cup"][0] - rec.bodies["wrist"][0], axis=1)
    assert gap[0] < 0.1 and gap[-1] > 0.12  # in the hand at first, taken away at the end
    assert rec.at_rest[-10:].all() and not rec.at_rest[:3].any()


def test_pick_and_place_ends_at_the_place_location() -> None:
    spec = replace(BASE, key="x/blue-mug/full/1", task="pick-place", elevation_deg=0.0)
    for i in range(5):
        rec = recording.simulate(replace(spec, key=f"x/blue-mug/full/{i}"), 8)
        f = _figures(rec)
        assert np.linalg.norm(rec.clean[f.stop_index] - np.array(recording.PLACE_TARGET)) < 0.02
        assert np.ptp(rec.clean[:, 2]) > 0.005  # lifted on the way


def test_special_recordings() -> None:
    still = recording.simulate(replace(BASE, special="near-static"), 9)
    assert calibration.travel(still.clean) < 0.008 and still.t.size >= 60
    damaged = recording.simulate(replace(BASE, special="damaged"), 9)
    assert recording.jump_windows(damaged.clean, 0.14, 0.17, 55, 106)


def test_jump_windows() -> None:
    line = np.outer(np.arange(200) * 0.002, [1.0, 0.0, 0.0])  # 2 mm per sample
    wins = recording.jump_windows(line, 0.14, 0.17, 55, 106)
    # clean[k + L] - clean[k - 1] = (L + 1) * 2 mm: L from 69 to 84
    assert {L for _, L in wins} == set(range(69, 85)) and all(1 <= k and k + L < 200 for k, L in wins)


def test_a_class_that_cannot_be_drawn_fails_with_the_key_and_why() -> None:
    with pytest.raises(RuntimeError, match=r"x/red-cup/empty/1: cannot draw a recording .*missed: \{'samples'"):
        recording.simulate(replace(BASE, samples=(2, 10)), 1)
