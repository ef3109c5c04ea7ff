"""synth.motion: a simulated trial matches its own ground truth; careful keeps the wrist level; a reach
meets the target figures or the draw fails."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from carefulness import synth
from carefulness.synth import easy as cohort, motion

SPEC = motion.MotionSpec(
    key="x/cup/full/1", task="handover", style=motion.Style(1.3, 3.5, 4.0, 0.15, 1.0), seg_range=(0.7, 3.8),
    duration_factor=1.0, beta_offset=0.0, distance_m=0.25, yaw_deg=0.0,
)


def test_simulated_motion_matches_its_truth() -> None:
    spec = next(s for s in cohort.plan() if s.key == "p01/red-cup/full/1")
    sim = motion.simulate(cohort.motion_spec(spec), synth.SEED)
    v = np.linalg.norm(np.diff(sim.clean, axis=0), axis=1) * motion.RATE_HZ
    assert abs(v.max() - sim.reach.peak_speed) < 0.03
    assert np.allclose(sim.clean[-1], sim.reach.end, atol=1e-4)
    q = sim.bodies["wrist"][1]
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0) and np.all(np.abs(np.diff(q, axis=0)) < 0.02)
    pos = sim.bodies["wrist"][0]
    idle = sim.t < sim.reach.onset_t - 0.05
    assert np.ptp(pos[idle], axis=0).max() < 0.01


def test_careful_keeps_the_wrist_level() -> None:
    # careful keeps the wrist more level than not careful (same participant, object)
    tilt = {}
    for cond in ("empty", "full"):
        s = next(x for x in cohort.plan() if x.key == f"p01/red-cup/{cond}/2")
        qq = motion.simulate(cohort.motion_spec(s), synth.SEED).bodies["wrist"][1]
        tilt[cond] = np.degrees(2 * np.arcsin(np.clip(np.linalg.norm(qq[:, :2], axis=1), 0, 1))).max()
    assert tilt["full"] < tilt["empty"]


def test_time_axis_and_bodies() -> None:
    sim = motion.simulate(SPEC, 1)
    assert np.array_equal(sim.t, sim.frame / motion.RATE_HZ) and np.all(np.diff(sim.frame) == 1)
    assert set(sim.bodies) == {"wrist", "cup", "table"}
    for pos, q in sim.bodies.values():
        assert pos.shape == (sim.t.size, 3) and q.shape == (sim.t.size, 4)
    r = sim.reach
    assert motion.PEAK_SPEED_RANGE[0] <= r.peak_speed <= motion.PEAK_SPEED_RANGE[1]
    assert SPEC.seg_range[0] <= r.seg_duration_s <= SPEC.seg_range[1]
    assert np.isclose(np.linalg.norm(np.subtract(r.end, r.start)), r.distance_m)
    assert r.duration_s >= r.main_duration_s > 0 and 0 < r.sub_frac < 1
    # the same seed and key give the same motion; another seed another one
    again, other = motion.simulate(SPEC, 1), motion.simulate(SPEC, 2)
    assert np.array_equal(again.bodies["wrist"][0], sim.bodies["wrist"][0])
    assert other.t.size != sim.t.size or not np.array_equal(other.bodies["wrist"][0], sim.bodies["wrist"][0])


def test_unreachable_figures_fail_with_the_key() -> None:
    with pytest.raises(RuntimeError, match="x/cup/full/1: cannot draw a reach"):
        motion.simulate(replace(SPEC, seg_range=(10.0, 11.0)), 1)
