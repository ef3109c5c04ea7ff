"""Tests of carefulness.bench.replay: the per-trial cost of the closed loop (two synthetic trials)."""

from __future__ import annotations

import pytest

from carefulness.bench import replay as bench
from carefulness.robot.model import TIMESTEP


def test_replay_splits_each_trial_against_its_own_mj_steps():
    out = bench.run(n_trials=2, seed=0)
    assert out["n_trials"] == 2
    for r in out["rows"]:
        assert r["robot_total_s"] == pytest.approx(r["controller_s"] + r["physics_s"] + r["other_s"])
        assert r["physics_s"] > 0 and r["controller_s"] > 0 and r["physics_steps"] * TIMESTEP > 3.0  # a task of over 3 s
        assert r["baseline_bare_mj_step_s"] > 0
    assert {r["fill"] for r in out["rows"]} == {"empty", "full"}
    ratio = out["ratio_to_physics_of_same_task"]
    assert ratio["robot_total_s"] > 1.0  # the trial costs its physics and more
    shares = out["share_of_trial"]
    assert sum(shares.values()) == pytest.approx(1.0)
